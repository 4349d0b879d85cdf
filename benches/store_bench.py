"""Records store benchmark (tbi.sweep.store.RecordStore, SQLite in WAL mode): write rate, resume
time, read-back rate and disk size at N records of the real shape.

The runs are those of an inventory sweep, N = bridges × 10 trains × 100 speeds (10⁶ = 1000
bridges × HSLM-A1..A10 × 144–447 km/h); each record is a TLM record of the benchmark bridge
(75 output points: max |a| and max |w| at each, steps, t_exit) with random values, built by
tbi.sweep.runner.record_of as a sweep builds it.

- write: every record through RecordStore.write (one transaction each, as a sweep commits them);
- resume: in a fresh process, what ``--resume`` does before computing: the plan's N keys and
  their run ids (a fresh start computes them too), then the store: RecordStore.open with
  resume=True (manifest, config hash, listing of the stored ids) and the missing runs; wall and
  CPU time (on a shared machine the wall time follows the load), and the peak resident memory
  of that process; the store is
  complete, the worst case for the listing (the page cache holds the database, as after a
  kill on the same machine);
- read: every record back (iter_records), what the tables and reports read at the end;
- disk: the folder after the store is closed (database, manifest).

Run (the 10⁶ case takes a few minutes and ≈ 2 GB of disk)::

    nice python benches/store_bench.py [--n 100000 1000000] [--dir /tmp]

CI size: ``python benches/store_bench.py --n 2000``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from tbi.sweep.plan import RunKey, SweepPlan
from tbi.sweep.runner import record_of
from tbi.sweep.store import RecordStore, iter_records, run_ids_digest

N_POINTS = 75
TRAINS = 10
SPEEDS = 100
MANIFEST = {"config_hash": "store-bench", "parts": {}, "title": "store benchmark"}


def run_keys(n: int) -> list[RunKey]:
    """The first ``n`` runs of bridges × 10 trains × 100 speeds, made by SweepPlan.runs() as a
    sweep makes them (the jobs stand-ins: runs() reads only the names of their trains)."""
    fleet = SimpleNamespace(trains=[SimpleNamespace(name=f"HSLM-A{t + 1}") for t in range(TRAINS)])
    bridges = -(-n // (TRAINS * SPEEDS))
    plan = SweepPlan(jobs={f"bridge-{b:04d}": fleet for b in range(bridges)},  # type: ignore[misc]
                     speeds_kmh=[round(144.0 + 3.06 * v, 9) for v in range(SPEEDS)], realisations=1, model="tlm")
    return plan.runs()[:n]


def write(folder: Path, n: int) -> float:
    keys = run_keys(n)
    ids = [k.run_id for k in keys]
    rng = np.random.default_rng(1)
    manifest = {**MANIFEST, "n_runs": n, "run_ids_sha256": run_ids_digest(ids)}
    t = time.perf_counter()
    with RecordStore.open(folder, manifest, ids, resume=False) as store:
        for i, k in enumerate(keys):
            store.add(k, record_of(k, rng.random(N_POINTS) * 5.0, rng.random(N_POINTS) * 1e-3, 2500 + i % 97,
                                   1.2 + 1e-6 * i, "tlm"))
    return time.perf_counter() - t


def resume(folder: Path, n: int) -> dict:
    """The resume, timed in this process (run as a child: its peak memory is the resume's)."""
    t0, c0 = time.perf_counter(), time.process_time()
    keys = run_keys(n)
    ids = [k.run_id for k in keys]
    manifest = {**MANIFEST, "n_runs": n, "run_ids_sha256": run_ids_digest(ids)}
    t1, c1 = time.perf_counter(), time.process_time()
    with RecordStore.open(folder, manifest, ids, resume=True) as store:
        done = store.done()
        pending = [k for k in keys if k.run_id not in done]
        t2, c2 = time.perf_counter(), time.process_time()
        stored = len(store)
    assert stored == n and not pending, (stored, len(pending))
    return {"ids_s": t1 - t0, "open_s": t2 - t1, "total_s": t2 - t0, "ids_cpu_s": c1 - c0, "open_cpu_s": c2 - c1,
            "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def read_all(folder: Path, n: int) -> float:
    t = time.perf_counter()
    got = sum(1 for _ in iter_records(folder))
    assert got == n
    return time.perf_counter() - t


def du(folder: Path) -> int:
    return sum(f.stat().st_blocks * 512 for f in folder.rglob("*") if f.is_file())


def one(n: int, root: Path) -> dict:
    folder = root / f"n{n}"
    w = write(folder, n)
    size = du(folder)
    child = subprocess.run([sys.executable, __file__, "--resume-child", str(folder), str(n)], check=True,
                           capture_output=True, text=True)
    r = json.loads(child.stdout)
    rd = read_all(folder, n)
    shutil.rmtree(folder)
    return {"n": n, "write_rate": n / w, "write_s": w, **r, "read_rate": n / rd, "bytes": size}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[100_000, 1_000_000])
    ap.add_argument("--dir", help="where to write (default: the system's temporary folder)")
    ap.add_argument("--resume-child", nargs=2, metavar=("FOLDER", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.resume_child:
        print(json.dumps(resume(Path(args.resume_child[0]), int(args.resume_child[1]))))
        return
    load0 = f"{os.getloadavg()[0]:.1f}"
    root = Path(tempfile.mkdtemp(prefix="tbi-store-bench-", dir=args.dir))
    try:
        rows = [one(n, root) for n in args.n]
    finally:
        shutil.rmtree(root, ignore_errors=True)
    print(f"load average before/after: {load0} / {os.getloadavg()[0]:.1f} (2 cores)")
    print("| records | write [records/s] (total) | resume wall [s] = keys & run ids + store | resume CPU [s] = "
          "keys & run ids + store | resume peak RSS [MB] | read back [records/s] | disk [MB] (bytes/record) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['n']:,} | {r['write_rate']:.0f} ({r['write_s']:.0f} s) | {r['total_s']:.2f} = "
              f"{r['ids_s']:.2f} + {r['open_s']:.2f} | {r['ids_cpu_s'] + r['open_cpu_s']:.2f} = "
              f"{r['ids_cpu_s']:.2f} + {r['open_cpu_s']:.2f} | {r['max_rss_mb']:.0f} | {r['read_rate']:.0f} | "
              f"{r['bytes'] / 1e6:.0f} ({r['bytes'] / r['n']:.0f}) |")


if __name__ == "__main__":
    main()
