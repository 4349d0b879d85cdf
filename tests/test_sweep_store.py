"""The records store (records.sqlite): records read back bit for bit, one writer, folders of JSON
records read and migrated, and a store of 2·10⁴ records killed mid-write that resumes exactly."""

import functools
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tbi.sweep.plan import RunKey
from tbi.sweep.runner import run_sweep
from tbi.sweep.store import (DATABASE, LEGACY_RECORDS, MANIFEST, RecordStore, StoreError, count_records,
                             decode_record, encode_record, holds_sweep, iter_records)

from test_sweep_resume import SMALL, snapshot, write_config

REPO = Path(__file__).resolve().parents[1]


def test_run_ids_are_those_of_earlier_folders():
    """Stored folders are keyed by run id: the ids must never change (these are the ids the
    JSON-file store wrote)."""
    assert RunKey("ss25", 0, "HSLM-A1", 200.0, 0).run_id == "ss25.HSLM-A1.0200.0000kmh.r0.35b6af96db"
    assert RunKey("line 42/b'7", 1, "RENFE S-100", 324.0, 3).run_id == \
        "line-42-b-7.RENFE-S-100.0324.0000kmh.r3.70f9d7a5e7"
    assert RunKey("b", 0, "t", 0.0).run_id != RunKey("b", 0, "t", -0.0).run_id


def test_records_read_back_bit_for_bit(tmp_path):
    tiny = 5e-324
    recs = [
        {"run_id": "a", "bridge": "b", "speed_kmh": 0.1 + 0.2, "realisation": 0, "n_steps": 3, "t_exit_s": 1 / 3,
         "max_acceleration_m_s2": [1e-300, -0.0, tiny, math.pi, 1.7976931348623157e308, float("nan")],
         "max_displacement_m": [], "sperling_wz": None, "flag": True},
        # Lists that are not all floats stay JSON; key order is kept.
        {"run_id": "b", "z": [1, 2.5], "a": [[0.5]], "m": {"k": [0.25]}, "s": "ü"},
    ]
    with RecordStore.open(tmp_path, {"config_hash": "h"}, ["a", "b"], resume=False) as store:
        for r in recs:
            store.write(r)
        back = [store.read("a"), store.read("b")]
    for r, b in zip(recs, back):
        assert json.dumps(b) == json.dumps(r)
        assert list(b) == list(r)
    nan = back[0]["max_acceleration_m_s2"][-1]
    assert math.isnan(nan) and math.copysign(1.0, back[0]["max_acceleration_m_s2"][1]) == -1.0
    assert [json.dumps(r) for _, r in iter_records(tmp_path)] == [json.dumps(r) for r in recs]
    spec, head, data = encode_record(recs[0])
    assert len(data) == 6 * 8  # the floats as float64, nothing else
    assert json.dumps(decode_record("a", json.loads(spec), head, data)) == json.dumps(recs[0])


def test_one_writer_at_a_time(tmp_path):
    manifest = {"config_hash": "h"}
    store = RecordStore.open(tmp_path, manifest, ["a"], resume=False)
    with pytest.raises(StoreError, match="another process is writing"):
        RecordStore.open(tmp_path, manifest, ["a"], resume=True)
    assert count_records(tmp_path) == 0  # readers never wait for the writer
    store.write({"run_id": "a", "x": [1.0]})
    assert count_records(tmp_path) == 1
    store.close()
    with pytest.raises(StoreError, match="closed"):
        store.write({"run_id": "a", "x": [1.0]})
    RecordStore.open(tmp_path, manifest, ["a"], resume=True).close()


def test_records_without_a_manifest_are_refused(tmp_path):
    with RecordStore.open(tmp_path, {"config_hash": "h"}, ["a"], resume=False) as store:
        store.write({"run_id": "a", "x": [1.0]})
    (tmp_path / MANIFEST).unlink()
    assert holds_sweep(tmp_path)
    with pytest.raises(StoreError, match="no manifest.json"):
        RecordStore.open(tmp_path, {"config_hash": "h"}, ["a"], resume=True)
    with RecordStore.open(tmp_path, {"config_hash": "h"}, ["a"], resume=False, overwrite=True) as store:
        assert store.done() == set()
    assert not holds_sweep(tmp_path / "nothing")


def as_legacy_folder(out: Path, run_ids: list[str]) -> None:
    """Turn a results folder into the layout of the JSON-file store: manifest format 1 with the
    run ids, records/<run_id>.json holding json.dumps(record), no database."""
    recs = [rec for _, rec in iter_records(out)]
    manifest = json.loads((out / MANIFEST).read_text())
    manifest.pop("run_ids_sha256")
    manifest.update(format=1, run_ids=run_ids)
    (out / MANIFEST).write_text(json.dumps(manifest, indent=1))
    (out / DATABASE).unlink()
    (out / LEGACY_RECORDS).mkdir()
    for rec in recs:
        (out / LEGACY_RECORDS / f"{rec['run_id']}.json").write_text(json.dumps(rec))


def test_json_record_folders_are_read_and_migrated_on_resume(tmp_path):
    cfg = write_config(tmp_path, SMALL)
    out = tmp_path / "out"
    first = run_sweep(cfg, out, progress=False)
    ref = {k: v[1] for k, v in snapshot(out).items()}
    tables = {f: (out / f).read_bytes() for f in ("max_response.csv", "verdicts.csv")}
    as_legacy_folder(out, [k.run_id for k in first.plan.runs()])
    lost = sorted(ref)[:2]
    for r in lost:
        (out / LEGACY_RECORDS / f"{r}.json").unlink()
    (out / LEGACY_RECORDS / f".tmp-{lost[0]}.json.12345").write_text('{"run_id": "half')
    # Read as it is, without touching it.
    assert holds_sweep(out) and count_records(out) == 4
    assert {k: v[1] for k, v in snapshot(out).items()} == {k: v for k, v in ref.items() if k not in lost}
    assert not (out / DATABASE).exists()
    with pytest.raises(StoreError, match="--resume"):
        run_sweep(cfg, out, progress=False)
    assert (out / LEGACY_RECORDS).exists()
    # Resumed: migrated, exactly the two missing runs computed, the results those of the first sweep.
    computed = []
    again = run_sweep(cfg, out, resume=True, progress=False, on_record=lambda r: computed.append(r["run_id"]))
    assert (again.runs_stored_before, again.runs_computed) == (4, 2) and sorted(computed) == lost
    assert not (out / LEGACY_RECORDS).exists()
    assert json.loads((out / MANIFEST).read_text())["format"] == 2
    assert {k: v[1] for k, v in snapshot(out).items()} == ref
    assert {f: (out / f).read_bytes() for f in tables} == tables


def test_damaged_json_record_is_named(tmp_path):
    cfg = write_config(tmp_path, SMALL)
    out = tmp_path / "out"
    first = run_sweep(cfg, out, progress=False, report=False)
    as_legacy_folder(out, [k.run_id for k in first.plan.runs()])
    victim = sorted((out / LEGACY_RECORDS).glob("*.json"))[0]
    victim.write_text('{"run_id": ')
    with pytest.raises(StoreError, match=f"{victim.name}: damaged record"):
        run_sweep(cfg, out, resume=True, progress=False)
    # Nothing migrated, nothing removed: the folder reads as before.
    assert victim.exists() and count_records(out) == 6
    assert json.loads((out / MANIFEST).read_text())["format"] == 1


#: A writer of N synthetic records, each a function of its index (so the test knows every
#: record without storing a reference), one transaction each, as a sweep writes them.
WRITER = """
import sys
from tbi.sweep.store import RecordStore
folder, n = sys.argv[1], int(sys.argv[2])
from test_sweep_store import synthetic, ids
with RecordStore.open(folder, {"config_hash": "big"}, ids(n), resume=len(sys.argv) > 3) as store:
    done = store.done()
    for i in range(n):
        if ids(n)[i] not in done:
            store.write(synthetic(i))
"""

N_BIG = 20_000


@functools.cache
def ids(n: int) -> list[str]:
    return [f"run-{i:07d}" for i in range(n)]


def synthetic(i: int) -> dict:
    """Record ``i``: the real TLM shape (75 points), values that depend on ``i`` only."""
    return {"run_id": f"run-{i:07d}", "bridge": f"bridge-{i // 1000:04d}", "train": f"HSLM-A{i % 10 + 1}",
            "speed_kmh": 144.0 + 3.06 * (i % 100), "realisation": 0, "model": "tlm", "n_steps": 2500 + i % 97,
            "t_exit_s": 1.2 + i / 7.0, "max_acceleration_m_s2": [(i * 75 + p) / 3.0 for p in range(75)],
            "max_displacement_m": [1e-3 / (i + p + 1) for p in range(75)]}


def test_a_large_store_killed_mid_write_resumes_exactly(tmp_path):
    """2·10⁴ records: SIGKILL once at least half are committed; every committed record is
    complete, a resume writes exactly the missing ones, and the store ends equal, record by
    record, to the records of an uninterrupted writer."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO / "python"), str(REPO / "tests"),
                                                        os.environ.get("PYTHONPATH", "")])}
    out = tmp_path / "big"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(out), str(N_BIG)], env=env, stderr=subprocess.PIPE)
    t0 = time.monotonic()
    while not (out / DATABASE).exists() or count_records(out) < N_BIG // 2:
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() - t0 < 600, "the writer is too slow"
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    before = {rec["run_id"]: (seq, rec) for seq, rec in iter_records(out)}
    assert N_BIG // 2 <= len(before) < N_BIG, "the kill must land mid-write"
    for run_id, (_, rec) in before.items():
        assert json.dumps(rec) == json.dumps(synthetic(int(run_id[4:])))
    with RecordStore.open(out, {"config_hash": "big"}, ids(N_BIG), resume=True) as store:
        missing = store.missing(ids(N_BIG))
    assert sorted(set(ids(N_BIG)) - set(before)) == missing
    resumed = subprocess.run([sys.executable, "-c", WRITER, str(out), str(N_BIG), "resume"], env=env,
                             capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    after = list(iter_records(out))
    assert [rec["run_id"] for _, rec in after] == ids(N_BIG)
    for seq, rec in after:
        assert json.dumps(rec) == json.dumps(synthetic(int(rec["run_id"][4:])))
        if rec["run_id"] in before:
            assert before[rec["run_id"]][0] == seq, "a committed record was written again"
