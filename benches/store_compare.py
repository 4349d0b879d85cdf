"""Which embedded store for sweep records: the measurements behind the choice of SQLite (WAL).

Candidates, each storing records of the real shape (a TLM record of the benchmark bridge:
75 output points, max |a| and max |w| at each, run id, bridge, train, speed, steps, t_exit;
synthetic values), every record committed as it arrives unless a batch size says otherwise:

- ``json-files``: one JSON file per record, temp file + fsync + rename + fsync of the folder
  (the store before SQLite);
- ``sqlite-json`` / ``sqlite-binary``: one SQLite database in WAL mode, one transaction per
  record, ``synchronous=NORMAL`` (a commit is in the WAL before it returns: it survives SIGKILL
  of the writer; the WAL is fsync'ed at checkpoints); the record as its JSON text, or as a JSON
  header with the float arrays as one float64 blob;
- ``sqlite-full``: as sqlite-binary with ``synchronous=FULL`` (an fsync per commit: survives
  power loss too);
- ``parquet-B``: one Parquet file per batch of B records (temp file, fsync, rename), the only way
  to commit without rewriting a file; B = 1 has the guarantee of the others, B > 1 loses up to
  B − 1 finished runs on a kill (needs pyarrow, not a tbi dependency; skipped without it).

Write rate (records/s), resume cost (open the store and list the stored run ids) and disk size.
The JSON-file write rate is measured on ``--n-json`` records (its fsyncs make 10⁵ take a long
time); its resume cost and size on ``--n`` files written without fsync (the listing does not
depend on how they were written). Run::

    nice python benches/store_compare.py [--n 20000] [--n-json 2000]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sqlite3
import tempfile
import time
from pathlib import Path

import numpy as np

from tbi.sweep.plan import RunKey
from tbi.sweep.runner import record_of

N_POINTS = 75


def records(n: int, seed: int = 0):
    """``n`` records of the real TLM shape with random peaks."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        key = RunKey(f"bridge-{i // 1000:04d}", (i // 100) % 10, f"HSLM-A{(i // 100) % 10 + 1}",
                     144.0 + 3.06 * (i % 100), 0)
        yield record_of(key, rng.random(N_POINTS) * 5, rng.random(N_POINTS) * 1e-3, 2500 + i % 100,
                        1.2345 + i * 1e-6, "tlm")


def du(path: Path) -> int:
    return sum(f.stat().st_blocks * 512 for f in path.rglob("*") if f.is_file())


def fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def json_write(folder: Path, recs, fsync=True) -> None:
    d = folder / "records"
    d.mkdir(parents=True)
    for rec in recs:
        tmp = d / f".tmp-{rec['run_id']}"
        with open(tmp, "w") as fh:
            fh.write(json.dumps(rec))
            if fsync:
                fh.flush()
                os.fsync(fh.fileno())
        os.replace(tmp, d / f"{rec['run_id']}.json")
        if fsync:
            fsync_dir(d)


def json_resume(folder: Path) -> int:
    return len({f.stem for f in (folder / "records").glob("*.json")})


def encode_binary(rec: dict) -> tuple[str, bytes]:
    head, arrays = {}, []
    for k, v in rec.items():
        if isinstance(v, list):
            head[k] = len(v)
            arrays.append(np.asarray(v, "<f8"))
        else:
            head[k] = [v]
    return json.dumps(head), np.concatenate(arrays).tobytes() if arrays else b""


def sqlite_write(folder: Path, recs, binary: bool, synchronous: str) -> None:
    folder.mkdir(parents=True)
    con = sqlite3.connect(folder / "records.sqlite", isolation_level=None)
    con.execute("PRAGMA journal_mode=WAL")
    con.execute(f"PRAGMA synchronous={synchronous}")
    con.execute("CREATE TABLE records (run_id TEXT PRIMARY KEY, head TEXT NOT NULL, data BLOB)"
                if binary else "CREATE TABLE records (run_id TEXT PRIMARY KEY, record TEXT NOT NULL)")
    for rec in recs:
        if binary:
            head, data = encode_binary(rec)
            con.execute("INSERT INTO records VALUES (?, ?, ?)", (rec["run_id"], head, data))
        else:
            con.execute("INSERT INTO records VALUES (?, ?)", (rec["run_id"], json.dumps(rec)))
    con.close()


def sqlite_resume(folder: Path) -> int:
    con = sqlite3.connect(folder / "records.sqlite")
    try:
        return len({r for (r,) in con.execute("SELECT run_id FROM records")})
    finally:
        con.close()


def parquet_write(folder: Path, recs, batch: int) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    d = folder / "records"
    d.mkdir(parents=True)
    buf: list[dict] = []

    def flush(k: int) -> None:
        table = pa.table({"run_id": [r["run_id"] for r in buf],
                          "acc": [r["max_acceleration_m_s2"] for r in buf],
                          "disp": [r["max_displacement_m"] for r in buf],
                          "n_steps": [r["n_steps"] for r in buf], "t_exit_s": [r["t_exit_s"] for r in buf]})
        tmp = d / f".tmp-{k:08d}.parquet"
        pq.write_table(table, tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, d / f"part-{k:08d}.parquet")
        fsync_dir(d)
        buf.clear()

    k = 0
    for rec in recs:
        buf.append(rec)
        if len(buf) == batch:
            flush(k)
            k += 1
    if buf:
        flush(k)


def parquet_resume(folder: Path) -> int:
    import pyarrow.parquet as pq

    return len(set(pq.read_table(folder / "records", columns=["run_id"]).column("run_id").to_pylist()))


def measure(name: str, write, resume, n: int, root: Path, n_write: int | None = None, fill=None) -> dict:
    folder = root / name
    t = time.perf_counter()
    write(folder, records(n_write or n))
    rate = (n_write or n) / (time.perf_counter() - t)
    if fill is not None:  # resume and size on n records written faster
        shutil.rmtree(folder)
        fill(folder, records(n))
    t = time.perf_counter()
    got = resume(folder)
    resume_s = time.perf_counter() - t
    assert got == n, (name, got, n)
    size = du(folder)
    shutil.rmtree(folder)
    return {"store": name, "n": n, "rate": rate, "resume_s": resume_s, "bytes_per_record": size / n,
            "size_mb": size / 1e6}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=20000)
    ap.add_argument("--n-json", type=int, default=2000)
    ap.add_argument("--dir", help="where to write (default: a temporary folder)")
    args = ap.parse_args()
    root = Path(tempfile.mkdtemp(prefix="tbi-store-compare-", dir=args.dir))
    rows = []
    try:
        rows.append(measure("json-files", json_write, json_resume, args.n, root, n_write=args.n_json,
                            fill=lambda f, r: json_write(f, r, fsync=False)))
        rows.append(measure("sqlite-json", lambda f, r: sqlite_write(f, r, False, "NORMAL"), sqlite_resume, args.n,
                            root))
        rows.append(measure("sqlite-binary", lambda f, r: sqlite_write(f, r, True, "NORMAL"), sqlite_resume, args.n,
                            root))
        rows.append(measure("sqlite-full", lambda f, r: sqlite_write(f, r, True, "FULL"), sqlite_resume,
                            args.n_json, root))
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            print("pyarrow not installed: Parquet skipped")
        else:
            rows.append(measure("parquet-1", lambda f, r: parquet_write(f, r, 1), parquet_resume, args.n_json, root))
            rows.append(measure("parquet-256", lambda f, r: parquet_write(f, r, 256), parquet_resume, args.n, root))
    finally:
        shutil.rmtree(root, ignore_errors=True)
    print("| store | records | write rate [records/s] | resume (list stored ids) [s] | disk [bytes/record] |")
    print("| --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['store']} | {r['n']} | {r['rate']:.0f} | {r['resume_s']:.3f} | {r['bytes_per_record']:.0f} |")


if __name__ == "__main__":
    main()
