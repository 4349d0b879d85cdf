"""Nothing lost: a sweep killed with SIGKILL (or stopped by Ctrl-C) resumes without recomputing
finished runs, without losing or duplicating any, and ends identical to an uninterrupted one."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tbi.cli import EXIT_FAIL, EXIT_OK
from tbi.sweep.runner import run_sweep
from tbi.sweep.store import DATABASE, RecordStore, StoreError, count_records, iter_records

REPO = Path(__file__).resolve().parents[1]
BENCH_MODES = REPO / "benches" / "data" / "bench_3x25.modes"
SS25 = REPO / "examples" / "ss25" / "ss25.modes"

#: HSLM-A1..A5 × 43 speeds on the benchmark bridge, one thread: long enough (~1–2 s) to be
#: killed in the middle.
BENCH_CONFIG = f"""
title = "kill and resume"
[bridge]
modes = "{BENCH_MODES}"
damping = 0.01
[track]
left = "track1_rail_left"
right = "track1_rail_right"
[trains]
names = ["HSLM-A1", "HSLM-A2", "HSLM-A3", "HSLM-A4", "HSLM-A5"]
[speeds]
start_kmh = 144
stop_kmh = 450
step_kmh = 7.2
[outputs]
points = ["deck"]
lowpass_hz = "en1990"
[execution]
threads = 1
"""
N_RUNS = 5 * 43


def write_config(folder: Path, text: str, name="sweep.toml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / name
    p.write_text(text)
    return p


def default_sigint_in_child() -> None:
    """``preexec_fn``: SIGINT at its default in the child, so that its Python installs the
    KeyboardInterrupt handler even if this process was started with SIGINT ignored (a shell's
    background job); see the ``python_sigint`` fixture in conftest.py."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def cli(*args, **kw):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([sys.executable, "-m", "tbi.cli", "sweep", *map(str, args)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def records(out: Path) -> list[dict]:
    """The stored records of a results folder, in run-id order."""
    return [rec for _, rec in iter_records(out)]


def wait_for_records(proc, out: Path, n: int, timeout=120.0) -> int:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        k = count_records(out)
        if k >= n:
            return k
        if proc.poll() is not None:
            pytest.fail(f"the sweep ended before {n} records: {proc.stderr.read()}")
        time.sleep(0.005)
    pytest.fail("no records appeared")


def snapshot(out: Path) -> dict[str, tuple[int, bytes]]:
    """Per run id: the record's row (it changes if the record is written again) and its
    canonical text (``json.dumps`` of the stored record, the exported form compared)."""
    return {rec["run_id"]: (seq, json.dumps(rec).encode()) for seq, rec in iter_records(out)}


def assert_same_results(a: Path, b: Path) -> None:
    """Records byte for byte, tables byte for byte, peak arrays bit for bit."""
    ra, rb = snapshot(a), snapshot(b)
    assert sorted(ra) == sorted(rb)
    for name in ra:
        assert ra[name][1] == rb[name][1], name
    for f in ("max_response.csv", "verdicts.csv"):
        assert (a / f).read_bytes() == (b / f).read_bytes(), f
    for npz in a.glob("peaks_*.npz"):
        x, y = np.load(npz), np.load(b / npz.name)
        assert sorted(x.files) == sorted(y.files)
        for k in x.files:
            assert np.array_equal(x[k], y[k]), k


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted sweep."""
    folder = tmp_path_factory.mktemp("reference")
    cfg = write_config(folder, BENCH_CONFIG)
    outcome = run_sweep(cfg, folder / "out", threads=2, progress=False)
    assert outcome.runs_computed == N_RUNS
    return folder / "out"


@pytest.mark.slow
def test_sigkill_then_resume_is_identical(tmp_path, reference):
    cfg = write_config(tmp_path, BENCH_CONFIG)
    out = tmp_path / "out"
    proc = cli(cfg, "--out", out, "-q")
    wait_for_records(proc, out, 40)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    before = snapshot(out)
    assert 40 <= len(before) < N_RUNS, "the kill must land mid-sweep"
    for name, (_, data) in before.items():
        assert json.loads(data)["run_id"] == name  # every stored record is complete

    again = cli(cfg, "--out", out, "-q")  # without --resume: refused, nothing touched
    _, err = again.communicate(timeout=120)
    assert again.returncode == 1 and "--resume" in err
    assert snapshot(out) == before

    resumed = cli(cfg, "--out", out, "--resume", "-q")
    _, err = resumed.communicate(timeout=300)
    # The resumed sweep finishes and exits with its verdict: EXIT_FAIL when a check fails.
    expected = EXIT_FAIL if "FAIL" in (reference / "verdicts.csv").read_text() else EXIT_OK
    assert resumed.returncode == expected, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == {"total": N_RUNS, "stored_before": len(before), "computed": N_RUNS - len(before)}
    after = snapshot(out)
    assert len(after) == N_RUNS
    for name, old in before.items():
        assert after[name] == old, f"{name} was rewritten on resume"
    assert not (out / f"{DATABASE}-wal").exists()  # closed cleanly: every record in the database
    assert_same_results(out, reference)


@pytest.mark.slow
def test_ctrl_c_keeps_records_and_resumes(tmp_path, reference):
    cfg = write_config(tmp_path, BENCH_CONFIG)
    out = tmp_path / "out"
    proc = cli(cfg, "--out", out, "-q", preexec_fn=default_sigint_in_child)
    wait_for_records(proc, out, 20)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "--resume" in err
    n = count_records(out)
    assert 20 <= n < N_RUNS
    outcome = run_sweep(cfg, out, resume=True, threads=2, progress=False)
    assert outcome.runs_stored_before == n and outcome.runs_computed == N_RUNS - n
    assert_same_results(out, reference)


SMALL = f"""
title = "small"
[bridge]
modes = "{SS25}"
damping = 0.01
[trains]
names = ["HSLM-A1", "HSLM-A8"]
[speeds]
values_kmh = [200.0, 324.0, 450.0]
[solver]
dt = 0.001
[outputs]
points = ["midspan"]
"""


def test_resume_refuses_another_sweep_and_recomputes_only_missing(tmp_path):
    cfg = write_config(tmp_path, SMALL)
    out = tmp_path / "out"
    first = run_sweep(cfg, out, progress=False)
    assert first.runs_computed == 6
    ref = snapshot(out)
    # The same sweep again: refused without --resume, nothing to do with it.
    with pytest.raises(StoreError, match="--resume"):
        run_sweep(cfg, out, progress=False)
    assert run_sweep(cfg, out, resume=True, progress=False).runs_computed == 0
    # A changed input (the time step) is another sweep: refused even with --resume.
    other = write_config(tmp_path, SMALL.replace("dt = 0.001", "dt = 0.0005"), "other.toml")
    with pytest.raises(StoreError, match="another sweep"):
        run_sweep(other, out, resume=True, progress=False)
    # Missing records: resume recomputes exactly those runs, and rewrites none of the others.
    lost = sorted(ref)[:2]
    with sqlite3.connect(out / DATABASE) as con:
        con.executemany("DELETE FROM records WHERE run_id = ?", [(r,) for r in lost])
    con.close()
    computed = []
    again = run_sweep(cfg, out, resume=True, progress=False, on_record=lambda r: computed.append(r["run_id"]))
    assert (again.runs_stored_before, again.runs_computed) == (4, 2)
    assert sorted(computed) == lost
    after = snapshot(out)
    assert {k: v[1] for k, v in after.items()} == {k: v[1] for k, v in ref.items()}
    assert all(after[k] == ref[k] for k in ref if k not in lost)
    # --overwrite starts again.
    fresh = run_sweep(other, out, overwrite=True, progress=False)
    assert fresh.runs_computed == 6


def test_store_never_writes_a_run_twice(tmp_path):
    manifest = {"config_hash": "h"}
    store = RecordStore.open(tmp_path, manifest, ["a", "b"], resume=False)
    store.write({"run_id": "a", "x": [0.1]})
    with pytest.raises(StoreError, match="already stored"):
        store.write({"run_id": "a", "x": [0.2]})
    store.close()
    # A store of the same sweep whose plan lost run "a": its record is of no run of this sweep.
    with pytest.raises(StoreError, match="no run of this sweep"):
        RecordStore.open(tmp_path, manifest, ["b"], resume=True)
    with RecordStore.open(tmp_path, manifest, ["a", "b"], resume=True) as again:
        assert again.done() == {"a"} and again.read("a") == {"run_id": "a", "x": [0.1]}
