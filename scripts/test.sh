#!/usr/bin/env bash
# The whole test suite, set-up included: the static gates (scripts/lint.sh), Rust (cargo test),
# then Python (pytest, slow tests included). Extra arguments go to pytest. The tests run even
# when a lint gate fails, so one run reports both; the script then exits non-zero.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --tests
lint_status=0
bash scripts/lint.sh || lint_status=$?
# Small dense problems: threaded BLAS only adds contention on a 2-core machine.
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
cargo test --workspace --exclude tbi-py --release
python3 -m pytest tests -q --runslow "$@"
# TBI_FUZZ_SECONDS=N: also fuzz each Rust reader for N s and the Python readers with 20 N inputs
# each (scripts/fuzz.sh; needs the nightly toolchain). Off by default.
if [ "${TBI_FUZZ_SECONDS:-0}" -gt 0 ]; then
  bash scripts/fuzz.sh "$TBI_FUZZ_SECONDS"
fi
if [ "$lint_status" != 0 ]; then
  echo "test.sh: the tests passed but lint gates failed (see the 'lint: FAIL' lines above)" >&2
fi
exit "$lint_status"
