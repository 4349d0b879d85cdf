#!/usr/bin/env bash
# The static gates: Rust format, lints and docs, the core's dependency rule, Python lints,
# types, stubs and import layers. Each gate prints one line saying what it checked; a failing
# gate prints its tool's output below that line. Every gate runs even after one fails, and the
# script exits 1 if any failed. Needs the tools of the `lint` extra (scripts/setup.sh installs
# them) and a built tbi._core in python/tbi (stubtest imports it).
set -uo pipefail
cd "$(dirname "$0")/.."
# The checkout's package, not whichever tbi an earlier install put on the path.
export PYTHONPATH="$PWD/python${PYTHONPATH:+:$PYTHONPATH}"

failed=()
log=$(mktemp)
trap 'rm -f "$log"' EXIT

# gate NAME DESCRIPTION COMMAND...
gate() {
  local name=$1 what=$2
  shift 2
  if "$@" >"$log" 2>&1; then
    echo "lint: ok   $name: $what"
  else
    echo "lint: FAIL $name: $what"
    sed 's/^/    /' "$log" | tail -n 300
    failed+=("$name")
  fi
}

no_pyo3_in_core() {
  # Every edge kind (normal, build, dev): the core must build and test without Python.
  local tree
  tree=$(cargo tree -p tbi-core -e all --prefix none) || return 1
  if grep -E '^pyo3(-[a-z-]+)? ' <<<"$tree"; then
    echo "tbi-core depends on pyo3 (lines above); the core must stay free of Python"
    return 1
  fi
}

gate rustfmt "cargo fmt --all --check (every crate of the workspace)" \
  cargo fmt --all --check
gate clippy "cargo clippy --workspace --all-targets -D warnings (core, binding, benches, tests)" \
  cargo clippy --workspace --all-targets --release -- -D warnings
gate rustdoc "cargo doc -p tbi-core --no-deps with RUSTDOCFLAGS=-D warnings (links, units in brackets)" \
  env RUSTDOCFLAGS="-D warnings" cargo doc -p tbi-core --no-deps --release
gate core-deps "cargo tree -p tbi-core (all edges) has no pyo3" \
  no_pyo3_in_core
gate ruff "ruff check python tests (rules in pyproject.toml [tool.ruff.lint])" \
  ruff check --quiet python tests
gate mypy "mypy on the tbi package: defaults + check_untyped_defs, strict_equality, no_implicit_reexport (pyproject.toml [tool.mypy])" \
  python3 -m mypy
gate stubtest-core "mypy.stubtest tbi._core: python/tbi/_core.pyi against the compiled binding" \
  python3 -m mypy.stubtest tbi._core
# The whole package: its annotations against the runtime objects. stubtest refuses to run while
# mypy reports errors. The allow-list holds only what cannot match (lru_cache wrappers, Literal
# aliases).
gate stubtest-package "mypy.stubtest tbi: every module's annotations against the runtime" \
  python3 -m mypy.stubtest tbi --mypy-config-file pyproject.toml --allowlist scripts/stubtest-allowlist.txt
if grep -q '^\[tool\.importlinter\]' pyproject.toml || [ -f .importlinter ]; then
  gate import-linter "lint-imports: the import-layer contracts of pyproject.toml [tool.importlinter]" \
    lint-imports
else
  echo "lint: skip import-linter: no contracts configured (pyproject.toml [tool.importlinter])"
fi

if [ ${#failed[@]} -gt 0 ]; then
  echo "lint: ${#failed[@]} gate(s) failed: ${failed[*]}"
  exit 1
fi
echo "lint: all gates passed"
