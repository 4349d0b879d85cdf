"""Beyond one machine: the same sweep on a Dask LocalCluster (two worker processes), one worker
killed mid-sweep; the sweep completes with every run stored once, identical to a local sweep."""

import logging
import os
import signal

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from tbi.sweep.runner import run_sweep  # noqa: E402

from test_sweep_resume import BENCH_MODES, snapshot, write_config  # noqa: E402

CONFIG = f"""
title = "dask"
[bridge]
modes = "{BENCH_MODES}"
damping = 0.01
[track]
left = "track1_rail_left"
right = "track1_rail_right"
[trains]
names = ["HSLM-A1", "HSLM-A4", "HSLM-A9"]
[speeds]
start_kmh = 144
stop_kmh = 450
step_kmh = 7.2
[outputs]
points = ["deck"]
[execution]
chunk_runs = 4
"""
N_RUNS = 3 * 43


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as c, Client(c) as client:
        yield client


@pytest.mark.slow
def test_dask_sweep_survives_a_killed_worker(tmp_path, cluster):
    cfg = write_config(tmp_path, CONFIG)
    local = run_sweep(cfg, tmp_path / "local", threads=2, progress=False, report=False)
    assert local.runs_computed == N_RUNS

    client = cluster
    killed = {}
    stored = []

    def kill_one_busy_worker(record):
        stored.append(record["run_id"])
        if killed or len(stored) < 12:
            return
        busy = [w for w, tasks in client.processing().items() if tasks]
        if not busy:  # between tasks: try again at the next record
            return
        pids = client.run(os.getpid, workers=busy[:1])
        (address, pid), = pids.items()
        os.kill(pid, signal.SIGKILL)
        killed.update(address=address, pid=pid, at=len(stored))

    out = tmp_path / "dask"
    outcome = run_sweep(cfg, out, dask=client, progress=False, on_record=kill_one_busy_worker, report=False)
    assert killed, "no worker was killed"
    assert killed["at"] < N_RUNS
    assert outcome.runs_computed == N_RUNS
    assert len(stored) == len(set(stored)) == N_RUNS  # nothing lost, nothing stored twice
    a, b = snapshot(out), snapshot(tmp_path / "local")
    assert sorted(a) == sorted(b)
    for name in a:
        assert a[name][1] == b[name][1], name
    for name in outcome.results:
        assert np.array_equal(outcome.results[name].max_acceleration, local.results[name].max_acceleration)


def test_dask_vbi_sweep_equals_the_local_one(tmp_path, cluster):
    """VBI jobs (multibody trains, irregularity realisations) travel to the workers too: the
    records equal the local sweep's byte for byte."""
    from test_sweep_vbi_config import VBI_CONFIG

    cfg = write_config(tmp_path, VBI_CONFIG.replace('names = ["HSLM-A1", "HSLM-A4"]', 'names = ["HSLM-A1"]')
                       .replace('realisations = 3', 'realisations = 2') + "chunk_runs = 1\n")
    local = run_sweep(cfg, tmp_path / "local", threads=2, progress=False, report=False)
    remote = run_sweep(cfg, tmp_path / "dask", dask=cluster, progress=False, report=False)
    assert local.runs_computed == remote.runs_computed == 4
    a, b = snapshot(tmp_path / "dask"), snapshot(tmp_path / "local")
    assert sorted(a) == sorted(b) and all(a[n][1] == b[n][1] for n in a)
