#!/usr/bin/env bash
# The main job on the bundled example, set-up included: a 25 m simply supported span, all ten
# HSLM-A trains from 144 to 450 km/h by 3.6 km/h. Writes examples/ss25/out/envelope.png and
# summary.json (max deck acceleration vs speed with the EN 1990 3.5 m/s2 check).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# Exit code 3 means the run finished and the deck check FAILed: the light bundled span fails by
# design (25.1 m/s² > 3.5 m/s²), and its results are written all the same.
status=0
tbi run examples/ss25/scenario.toml --out examples/ss25/out --overwrite || status=$?
[ "$status" = 0 ] || [ "$status" = 3 ] || exit "$status"
