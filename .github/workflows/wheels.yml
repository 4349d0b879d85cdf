# Release wheels for Linux, macOS and Windows: one abi3 wheel per platform (CPython >= 3.11),
# each installed into a fresh virtualenv and run on the bundled example. Not run by .ci/run
# (scripts/wheel.sh does the Linux build there); this file is for a CI that has macOS and
# Windows runners.
name: wheels

on:
  push:
    tags: ["v*"]
  workflow_dispatch:

jobs:
  wheel:
    name: ${{ matrix.os }} ${{ matrix.target }}
    runs-on: ${{ matrix.os }}
    strategy:
      fail-fast: false
      matrix:
        include:
          - { os: ubuntu-latest, target: x86_64, manylinux: "2_28" }
          - { os: ubuntu-latest, target: aarch64, manylinux: "2_28" }
          - { os: macos-13, target: x86_64 }
          - { os: macos-14, target: aarch64 }
          - { os: windows-latest, target: x64 }
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Build the wheel
        uses: PyO3/maturin-action@v1
        with:
          target: ${{ matrix.target }}
          manylinux: ${{ matrix.manylinux || 'auto' }}
          args: --release --out dist
      - name: Install into a fresh virtualenv and run the bundled example
        if: matrix.target != 'aarch64' || runner.os == 'macOS'
        shell: bash
        run: |
          python -m venv venv
          if [ "$RUNNER_OS" = Windows ]; then bin=venv/Scripts; else bin=venv/bin; fi
          "$bin/python" -m pip install dist/*.whl
          "$bin/tbi" example ss25 ss25
          # The bundled example FAILs the deck check: exit code 3 by contract.
          set +e; "$bin/tbi" run ss25/scenario.toml -q; code=$?; set -e
          test "$code" = 3 && test -s ss25/out/summary.json
          "$bin/python" -m pip install matplotlib
          set +e; "$bin/tbi" run ss25/scenario.toml -q --overwrite; code=$?; set -e
          test "$code" = 3 && test -s ss25/out/envelope.png
      - uses: actions/upload-artifact@v4
        with:
          name: wheel-${{ matrix.os }}-${{ matrix.target }}
          path: dist/*.whl

  sdist:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: PyO3/maturin-action@v1
        with:
          command: sdist
          args: --out dist
      - uses: actions/upload-artifact@v4
        with:
          name: sdist
          path: dist/*.tar.gz
