#!/usr/bin/env bash
# Builds the release wheel (abi3, CPython >= 3.11, manylinux_2_28 through zig: no container),
# installs it into a fresh virtualenv and runs the bundled example from the installed package,
# first without matplotlib (results and verdict, the plots skipped with one warning), then with
# it (the envelope plot too). Prints the wheel, its tags and the time of each step.
#   bash scripts/wheel.sh [WORK_DIR]     (default: a new temporary folder, kept for inspection)
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
work=${1:-$(mktemp -d -t tbi-wheel.XXXXXX)}
mkdir -p "$work"
step() { echo "wheel.sh: $* (${SECONDS} s)"; }

# The build tools in a virtualenv of their own: maturin, and zig (from PyPI's ziglang) to link
# against glibc 2.28 whatever the build machine's glibc.
python3 -m venv "$work/build"
"$work/build/bin/python" -m pip install -q --disable-pip-version-check "maturin>=1.7,<2" "ziglang>=0.11"
step "build tools installed"
rm -rf "$work/dist"
PATH="$work/build/bin:$PATH" nice maturin build --release --zig --compatibility manylinux_2_28 \
  --out "$work/dist" --manifest-path crates/tbi-py/Cargo.toml >"$work/build.log" 2>&1 \
  || { tail -n 40 "$work/build.log"; exit 1; }
wheel=$(ls "$work"/dist/tbi-*.whl)
step "built $(basename "$wheel") ($(du -k "$wheel" | cut -f1) kB)"
case "$(basename "$wheel")" in
  *-cp311-abi3-manylinux_2_28_*) ;;
  *) echo "wheel.sh: expected a cp311-abi3 manylinux_2_28 wheel, got $(basename "$wheel")" >&2; exit 1 ;;
esac
python3 - "$wheel" <<'PY'
import sys, zipfile
names = zipfile.ZipFile(sys.argv[1]).namelist()
need = ["tbi/examples/ss25/scenario.toml", "tbi/examples/ss25/ss25.modes", "tbi/py.typed", "tbi/_core.pyi"]
missing = [n for n in need if n not in names]
licences = [n for n in names if "LICENSE-" in n]
if missing or len(licences) < 2:
    sys.exit(f"wheel.sh: the wheel lacks {missing} / licence files {licences}")
print("wheel.sh: wheel holds the example, the stubs and", ", ".join(licences))
PY

# A clean virtualenv (no system site-packages), the wheel and its dependencies only.
rm -rf "$work/venv" "$work/run"
python3 -m venv "$work/venv"
"$work/venv/bin/python" -m pip install -q --disable-pip-version-check "$wheel"
step "installed into a fresh virtualenv"
mkdir -p "$work/run"
cd "$work/run"
tbi="$work/venv/bin/tbi"
"$tbi" --version
"$tbi" example ss25 ss25
# The bundled example FAILs the deck check (25.1 m/s² > 3.5 m/s²): exit code 3 by contract.
set +e
"$tbi" run ss25/scenario.toml -q 2>"$work/no_plot.err"; code=$?
set -e
cat "$work/no_plot.err"
[ "$code" = 3 ] || { echo "wheel.sh: tbi run without matplotlib exited $code, expected 3" >&2; exit 1; }
[ -s ss25/out/summary.json ] && [ -s ss25/out/max_response.csv ] && [ ! -e ss25/out/envelope.png ]
grep -q "plots skipped: matplotlib is not installed" "$work/no_plot.err"
step "tbi run without matplotlib: verdict, summary and table written, plot skipped"

"$work/venv/bin/python" -m pip install -q --disable-pip-version-check "matplotlib>=3.6"
set +e
"$tbi" run ss25/scenario.toml -q --overwrite; code=$?
set -e
[ "$code" = 3 ] || { echo "wheel.sh: tbi run with matplotlib exited $code, expected 3" >&2; exit 1; }
[ -s ss25/out/envelope.png ]
step "tbi run with matplotlib: envelope.png written"
cd "$repo"
echo "wheel.sh: ok: $wheel (work folder $work)"
