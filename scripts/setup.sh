#!/usr/bin/env bash
# Installs everything tbi needs on a fresh Debian machine with Rust + Python 3.11:
# Debian packages (CalculiX for the importer tests), the Python package built from the
# Rust core (editable, so edits to python/tbi are live), and the test dependencies.
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(calculix-ccx)
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
  else
    echo "setup: please install Debian packages: ${missing[*]} (tests that need them are skipped)" >&2
  fi
fi

# --tests: also the optional ANSYS .rst reader (ansys-mapdl-reader, ~600 MB of wheels, ~15 s),
# so that the .rst importer is tested against the real result file the package ships.
# --tests also installs the tools of the static gates (scripts/lint.sh: ruff, mypy, import-linter
# and the stub packages; the `lint` extra of pyproject.toml).
extras="test,plot"
if [ "${1:-}" = "--tests" ]; then
  extras="test,plot,ansys,lint"
fi
python3 -m pip install -q --disable-pip-version-check --root-user-action=ignore -e ".[$extras]"
