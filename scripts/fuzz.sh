#!/usr/bin/env bash
# Fuzzes tbi's readers: the cargo-fuzz targets of the Rust readers (fuzz/fuzz_targets/), then the
# Hypothesis property tests of the Python readers (tests/test_reader_properties.py).
#
#   bash scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]
#
# SECONDS_PER_TARGET (default 20, the CI budget) bounds each cargo-fuzz target; the property
# tests then run TBI_FUZZ_EXAMPLES inputs per reader (default: 20 per second of budget, random
# seed; SECONDS_PER_TARGET=0 skips them). Campaigns grow the corpus in fuzz/corpus/<target>/
# (git-ignored); a crash, panic, abort or time-out (> 1 s for one input, > 1 GiB in one
# allocation) is saved in fuzz/artifacts/<target>/ and fails the script. Each found case goes
# into the regression corpus fuzz/regressions/<target>/ (committed), which every run replays
# first; `bash scripts/fuzz.sh --regressions` replays only that.
#
# Needs the nightly toolchain (rustup toolchain install nightly) and cargo-fuzz, installed here
# from crates.io when missing. Runs niced, one target at a time.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! cargo +nightly --version >/dev/null 2>&1; then
  echo "fuzz: needs the nightly toolchain: rustup toolchain install nightly" >&2
  exit 2
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "fuzz: installing cargo-fuzz (cargo install cargo-fuzz)" >&2
  cargo install --locked cargo-fuzz
fi

targets_all=(mode_file train_file measured_profile spectral_profile)

if [ "${1:-}" = "--regressions" ]; then
  shift
  seconds=0
else
  seconds=${1:-20}
  shift || true
fi
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=("${targets_all[@]}")

status=0
logs=fuzz/target/logs
mkdir -p "$logs"
if ! nice cargo +nightly fuzz build -O >"$logs/build.log" 2>&1; then
  cat "$logs/build.log" >&2
  exit 1
fi
for t in "${targets[@]}"; do
  # Limits of one input: 1 s, 1 GiB per allocation, 2 GiB resident. A spectral profile may
  # legitimately sum up to SpectralProfileOptions::MAX_TERMS cosine terms (2 s in release,
  # ~10 s with the fuzzer's instrumentation): 30 s for it.
  timeout=1
  [ "$t" = spectral_profile ] && timeout=30
  limits=(-timeout="$timeout" -malloc_limit_mb=1024 -rss_limit_mb=2048)
  mkdir -p "fuzz/corpus/$t" "fuzz/regressions/$t"
  # The found cases first: each must now end in Ok or Err.
  if [ -n "$(ls -A "fuzz/regressions/$t")" ]; then
    if ! nice cargo +nightly fuzz run -O "$t" "fuzz/regressions/$t" -- -runs=0 "${limits[@]}" \
        >"$logs/$t.log" 2>&1; then
      echo "fuzz: FAIL $t: a regression case fails again ($logs/$t.log)"
      status=1
    fi
  fi
  [ "$seconds" -gt 0 ] || continue
  start=$(date +%s)
  # Valid inputs to start from (fuzz/seeds/<target>/, committed), read but never written.
  seeds=()
  [ -d "fuzz/seeds/$t" ] && seeds=("fuzz/seeds/$t")
  if nice cargo +nightly fuzz run -O "$t" "fuzz/corpus/$t" "fuzz/regressions/$t" "${seeds[@]}" -- \
        -max_total_time="$seconds" "${limits[@]}" -print_final_stats=1 >"$logs/$t.log" 2>&1; then
    verdict=ok
  else
    verdict=FAIL
    status=1
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$logs/$t.log" | grep -o '[0-9]*$' || echo "?")
  echo "fuzz: $verdict $t: $runs inputs in $(( $(date +%s) - start )) s (log $logs/$t.log)"
done

if [ "$seconds" -gt 0 ]; then
  export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
  export TBI_FUZZ_EXAMPLES=${TBI_FUZZ_EXAMPLES:-$(( seconds * 20 ))}
  start=$(date +%s)
  if nice python3 -m pytest -q -p no:cacheprovider tests/test_reader_properties.py; then
    echo "fuzz: ok   python readers: $TBI_FUZZ_EXAMPLES inputs each in $(( $(date +%s) - start )) s"
  else
    echo "fuzz: FAIL python readers (Hypothesis prints the shrunk input above)"
    status=1
  fi
fi
exit "$status"
