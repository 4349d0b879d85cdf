import json
import os
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
BENCH_JSON = SHARED / "bench" / "ss25_hslm_a1.json"
REPO = Path(__file__).resolve().parents[1]
TESTS_DATA = Path(__file__).parent / "data"


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False,
                     help="also run the tests marked slow (scripts/test.sh and CI do)")


def pytest_collection_modifyitems(config, items):
    """Tests marked slow (over ~20 s on 2 cores) are skipped unless --runslow, TBI_RUNSLOW=1 or a
    -m expression that names the marker (``-m slow`` runs only them)."""
    if config.getoption("--runslow") or os.environ.get("TBI_RUNSLOW") == "1" or "slow" in config.getoption("-m"):
        return
    skip = pytest.mark.skip(reason="slow: run with --runslow (or TBI_RUNSLOW=1, or -m slow)")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def bench():
    """The shared benchmark problem (25 m span, HSLM-A1), with its closed-form reference."""
    if BENCH_JSON.exists():
        return json.loads(BENCH_JSON.read_text())
    copy = TESTS_DATA / "bench" / "ss25_hslm_a1.json"
    return json.loads(copy.read_text())


@pytest.fixture(scope="session")
def bench_train(bench):
    tr = bench["train"]
    return SimpleNamespace(name="HSLM-A1 (benchmark list)", axle_positions_m=np.array(tr["axle_offsets_m"]),
                           axle_loads_n=np.array(tr["axle_loads_N"]))


@pytest.fixture
def python_sigint():
    """Python's own SIGINT handler for the test, whatever the test process inherited: a shell
    starts background jobs with SIGINT ignored, and Python then keeps it ignored, so Ctrl-C tests
    would test the shell, not tbi."""
    import signal

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)

