"""The records store of a sweep: one SQLite database in WAL mode, one transaction per finished run.

Layout of a results folder::

    manifest.json     the sweep's config hash and per-input hashes, the run count, tbi version
    records.sqlite    one row per finished run (with records.sqlite-wal while a sweep writes)
    records.lock      held (flock) by the one process writing the sweep

Why SQLite and not one file per run or Parquet (``benches/store_compare.py``): a commit is one
append to the write-ahead log, not two fsyncs and a rename (≈ 30× the write rate on this
machine), opening a store of 10⁶ runs and listing its ids takes ≈ 1.5 s of CPU
(``benches/store_bench.py``), and a row can be committed alone, which Parquet cannot do without
a file per row.

Guarantees:

- **A kill loses nothing committed.** :meth:`RecordStore.write` returns after its transaction is
  in the WAL (``synchronous=NORMAL``): a SIGKILL of the writer at any instant leaves every
  record either complete or absent, and the next open recovers the WAL. Against power loss
  (the operating system's cache lost) a commit every ``sync_interval_s`` (default 1 s) and the
  last one run with ``synchronous=FULL``, which fsyncs the WAL: at most the runs of the last
  second are lost, and the database stays consistent (SQLite's WAL recovery).
- **One writer.** The process that opens the store holds an exclusive lock on ``records.lock``
  until it closes (released by the kernel when the process dies, however it dies); a second
  writer is refused. On a Dask cluster only the client writes (workers return their records to
  it), so no busy timeout arbitrates between writers; readers (:func:`count_records`,
  :func:`iter_records`) never block it (WAL) and wait up to ``BUSY_TIMEOUT_S`` for a checkpoint.
- **No run twice.** Run ids come from the run's parameters (:class:`~tbi.sweep.plan.RunKey`),
  ``run_id`` is UNIQUE, and :meth:`RecordStore.write` refuses an id it holds: a resumed sweep
  computes exactly the runs that are not stored.
- **Bit-exact records.** A record is a JSON-able dict; its lists of floats are stored as one
  float64 blob and everything else as JSON text (floats as their shortest round-trip repr), so
  :meth:`RecordStore.read` gives back a dict equal to the one written, bit for bit, in the same
  key order: ``json.dumps`` of it is the record's canonical text, the exported form of a record
  (:func:`iter_records`).
- **Bounded memory.** Records are written as they arrive and read back one at a time; the
  store holds the set of stored run ids (≈ 120 bytes per run) and nothing of the records.

Folders of the earlier layout (``records/<run_id>.json``, manifest format 1) are read as they
are by :func:`iter_records` and :func:`count_records`, and are migrated into the database when
the sweep is resumed (one transaction; the JSON files are removed only after it is committed
and the new manifest is written).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import sqlite3
import threading
import time
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np

from ..errors import TbiError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no inter-process lock
    fcntl = None  # type: ignore[assignment]

log = logging.getLogger(__name__)

MANIFEST = "manifest.json"
DATABASE = "records.sqlite"
LOCK = "records.lock"
#: The folder of one JSON file per record of manifest format 1.
LEGACY_RECORDS = "records"
#: What a folder holding a sweep's results has (any of them).
SWEEP_FILES = (MANIFEST, DATABASE, LEGACY_RECORDS)
_TMP_PREFIX = ".tmp-"
FORMAT_VERSION = 2
BUSY_TIMEOUT_S = 10.0

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS layouts (id INTEGER PRIMARY KEY, spec TEXT NOT NULL UNIQUE);
CREATE TABLE IF NOT EXISTS records (
    seq INTEGER PRIMARY KEY,
    run_id TEXT NOT NULL UNIQUE,
    layout INTEGER NOT NULL REFERENCES layouts(id),
    head TEXT NOT NULL,
    data BLOB NOT NULL
);
"""


class StoreError(TbiError):
    """A results folder that cannot be used for this sweep (another sweep's, busy, or damaged)."""


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically: temp file, fsync, rename, fsync of the folder."""
    tmp = path.with_name(f"{_TMP_PREFIX}{path.name}.{os.getpid()}")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def holds_sweep(folder: str | os.PathLike) -> bool:
    """Whether ``folder`` holds the results of a ``tbi sweep`` (a manifest, a records database
    or a folder of JSON records): what a command writing elsewhere must not replace silently."""
    folder = Path(folder)
    return any((folder / name).exists() for name in SWEEP_FILES)


def run_ids_digest(run_ids: Iterable[str]) -> str:
    """SHA-256 of the run ids in order (the manifest holds it instead of the ids themselves)."""
    return hashlib.sha256("".join(f"{r}\n" for r in run_ids).encode()).hexdigest()


# ---------------------------------------------------------------------------------------------
# The record codec: lists of floats as float64, everything else as JSON.

def _is_float_list(v) -> bool:
    return isinstance(v, list) and all(type(x) is float for x in v)


def encode_record(record: dict) -> tuple[str, str, bytes]:
    """``(layout, head, data)`` of a record: the layout names each key and how it is stored
    (``"i"`` the run id column, ``"a"`` a list of floats in ``data``, ``"j"`` a JSON value in
    ``head``); ``head`` is the JSON list of the JSON values then the list lengths."""
    spec, values, lengths, arrays = [], [], [], []
    for k, v in record.items():
        if k == "run_id":
            spec.append([k, "i"])
        elif _is_float_list(v):
            spec.append([k, "a"])
            lengths.append(len(v))
            arrays.append(np.array(v, dtype="<f8").tobytes())
        else:
            spec.append([k, "j"])
            values.append(v)
    return json.dumps(spec), json.dumps(values + lengths), b"".join(arrays)


def decode_record(run_id: str, spec: list, head: str, data: bytes) -> dict:
    """The record :func:`encode_record` encoded (equal bit for bit, same key order)."""
    items = json.loads(head)
    n_json = sum(1 for _, kind in spec if kind == "j")
    values, lengths = iter(items[:n_json]), iter(items[n_json:])
    floats = np.frombuffer(data, dtype="<f8")
    out, at = {}, 0
    for k, kind in spec:
        if kind == "i":
            out[k] = run_id
        elif kind == "a":
            n = next(lengths)
            out[k] = floats[at:at + n].tolist()
            at += n
        else:
            out[k] = next(values)
    return out


# ---------------------------------------------------------------------------------------------

def _connect(path: Path, *, readonly: bool) -> sqlite3.Connection:
    """A connection to the writer's database, or a reader's. A reader opens the file for writing
    when it can (``query_only``: it writes no record) so that, closing last, it removes the WAL
    as a writer does; on a read-only folder it opens it read-only."""
    try:
        if readonly:
            try:
                con = sqlite3.connect(f"{path.resolve().as_uri()}?mode=rw", uri=True, isolation_level=None,
                                      timeout=BUSY_TIMEOUT_S)
                con.execute("PRAGMA query_only=1")
                return con
            except sqlite3.OperationalError:
                return sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True, isolation_level=None,
                                       timeout=BUSY_TIMEOUT_S)
        con = sqlite3.connect(f"{path.resolve().as_uri()}?mode=rwc", uri=True, isolation_level=None,
                              timeout=BUSY_TIMEOUT_S, check_same_thread=False)
        mode = con.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        if mode != "wal":
            raise StoreError(f"{path}: the file system does not allow SQLite's WAL mode (got {mode!r})")
        con.execute("PRAGMA synchronous=NORMAL")
        con.executescript(_SCHEMA)
    except sqlite3.DatabaseError as e:
        raise StoreError(f"{path}: not a readable records database ({e}); move the folder away or use "
                         "--overwrite") from None
    return con


class _Layouts:
    """The layouts of a database by id, and ids by layout, cached."""

    def __init__(self, con: sqlite3.Connection):
        self.con = con
        self.by_id: dict[int, list] = {}
        self.by_spec: dict[str, int] = {}
        for i, spec in con.execute("SELECT id, spec FROM layouts"):
            self.by_id[i] = json.loads(spec)
            self.by_spec[spec] = i

    def id_of(self, spec: str) -> int:
        i = self.by_spec.get(spec)
        if i is None:
            row = self.con.execute("INSERT INTO layouts (spec) VALUES (?) RETURNING id", (spec,)).fetchone()
            i = int(row[0])
            self.by_spec[spec] = i
            self.by_id[i] = json.loads(spec)
        return i

    def spec(self, i: int) -> list:
        if i not in self.by_id:
            (spec,) = self.con.execute("SELECT spec FROM layouts WHERE id = ?", (i,)).fetchone()
            self.by_id[i] = json.loads(spec)
        return self.by_id[i]


class RecordStore:
    """The records of one sweep in ``folder`` (``records.sqlite``).

    Use :meth:`open` to start or resume; :meth:`write` stores one record, refusing a run id
    it already holds (so nothing is ever duplicated); :meth:`read` loads one back;
    :meth:`close` (or ``with``) makes the last records durable and releases the folder.
    """

    def __init__(self, folder: Path, manifest: dict, con: sqlite3.Connection, lock_fd: int | None,
                 done: set[str], *, sync_interval_s: float = 1.0):
        self.folder = folder
        self.manifest = manifest
        self.sync_interval_s = sync_interval_s
        self._con: sqlite3.Connection | None = con
        self._lock_fd = lock_fd
        self._done = done
        self._layouts = _Layouts(con)
        self._mutex = threading.Lock()
        self._synced = time.monotonic()
        self.written = 0

    @property
    def path(self) -> Path:
        return self.folder / DATABASE

    @classmethod
    def open(cls, folder: str | os.PathLike, manifest: dict, run_ids: Iterable[str], *, resume: bool,
             overwrite: bool = False, sync_interval_s: float = 1.0) -> "RecordStore":
        """Start a sweep in ``folder`` or resume the one there.

        ``manifest`` must hold ``config_hash``; ``run_ids`` are the ids of every run of the
        sweep. A folder holding another sweep's records is refused unless ``overwrite`` (which
        deletes them); a folder holding this sweep's records is refused unless ``resume``; a
        folder another process is writing is refused. Records of the earlier layout
        (``records/*.json``) are migrated into the database on resume.
        """
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        wanted = set(run_ids)
        lock_fd = _lock(folder)
        try:
            return cls._open_locked(folder, manifest, wanted, lock_fd, resume=resume, overwrite=overwrite,
                                    sync_interval_s=sync_interval_s)
        except BaseException:
            _unlock(lock_fd)
            raise

    @classmethod
    def _open_locked(cls, folder: Path, manifest: dict, wanted: set[str], lock_fd, *, resume: bool,
                     overwrite: bool, sync_interval_s: float) -> "RecordStore":
        path = folder / MANIFEST
        db = folder / DATABASE
        old = None
        if path.exists():
            try:
                old = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError, UnicodeDecodeError) as e:
                raise StoreError(f"{path}: unreadable manifest ({e}); move the folder away or use --overwrite") \
                    from None
            if not isinstance(old, dict):
                raise StoreError(f"{path}: not a sweep manifest; move the folder away or use --overwrite")
            if overwrite:
                _remove_records(folder)
                old = None
            elif old.get("config_hash") != manifest["config_hash"]:
                raise StoreError(
                    f"{folder} holds another sweep (config hash {str(old.get('config_hash'))[:12]}…, this one "
                    f"{manifest['config_hash'][:12]}…): its inputs differ ({_differences(old, manifest)}). "
                    "Choose another results folder, or --overwrite to delete its records")
            elif not resume:
                n = count_records(folder)
                raise StoreError(f"{folder} holds this sweep already ({n} records): use --resume to continue it, "
                                 "or --overwrite to start again")
        elif db.exists() or (folder / LEGACY_RECORDS).exists():
            # Records without a manifest are no sweep's: they cannot be trusted to belong here.
            if not overwrite:
                raise StoreError(f"{folder} holds records but no {MANIFEST}; move the folder away or use --overwrite")
            _remove_records(folder)
        legacy = old is not None and old.get("format", 1) == 1
        if old is None:
            # The manifest first: records are only ever written under a manifest.
            write_atomic(path, json.dumps({"format": FORMAT_VERSION, **manifest}, indent=1))
        con = _connect(db, readonly=False)
        try:
            stored_hash = con.execute("SELECT value FROM meta WHERE key = 'config_hash'").fetchone()
            if stored_hash is None:
                con.execute("INSERT INTO meta VALUES ('config_hash', ?)", (manifest["config_hash"],))
            elif stored_hash[0] != manifest["config_hash"]:
                raise StoreError(f"{db}: the records of another sweep (config hash {stored_hash[0][:12]}…) than "
                                 f"{path}; move the folder away or use --overwrite")
            store = cls(folder, manifest, con, lock_fd, set(), sync_interval_s=sync_interval_s)
            if legacy:
                store._migrate(wanted)
            elif (folder / LEGACY_RECORDS).exists():
                # A migration killed after its commit and the new manifest: the JSON files are
                # copies of committed records.
                _remove_legacy(folder)
            done = {run_id for (run_id,) in con.execute("SELECT run_id FROM records")}
            strays = done - wanted
            if strays:
                raise StoreError(f"{db}: record {min(strays)!r} is of no run of this sweep"
                                 + (f" (and {len(strays) - 1} more)" if len(strays) > 1 else ""))
            store._done = done
            return store
        except BaseException:
            con.close()
            raise

    def _migrate(self, wanted: set[str]) -> None:
        """Move the JSON records of manifest format 1 into the database (one transaction), then
        write the new manifest, then remove the JSON files: a kill at any point leaves either
        the old folder, or the records committed and the JSON files redundant."""
        legacy = self.folder / LEGACY_RECORDS
        files = sorted(legacy.glob("*.json")) if legacy.exists() else []
        con = self._live()
        con.execute("PRAGMA synchronous=FULL")  # the commit below fsyncs the WAL
        try:
            con.execute("BEGIN IMMEDIATE")
            try:
                for f in files:
                    rec = _read_json_record(f)
                    if f.stem not in wanted or rec.get("run_id") != f.stem:
                        raise StoreError(f"{f}: a record of no run of this sweep")
                    if con.execute("SELECT 1 FROM records WHERE run_id = ?", (f.stem,)).fetchone() is None:
                        self._insert(rec)
                con.execute("COMMIT")
            except BaseException:
                con.execute("ROLLBACK")
                raise
        finally:
            con.execute("PRAGMA synchronous=NORMAL")
        manifest = {"format": FORMAT_VERSION, **self.manifest}
        write_atomic(self.folder / MANIFEST, json.dumps(manifest, indent=1))
        _remove_legacy(self.folder)
        log.info("%s: %d JSON records moved into %s", self.folder, len(files), DATABASE)

    def done(self) -> set[str]:
        """Run ids already stored."""
        return set(self._done)

    def missing(self, run_ids: Iterable[str]) -> list[str]:
        """The ids of ``run_ids`` not stored yet, in order."""
        return [r for r in run_ids if r not in self._done]

    def __len__(self) -> int:
        return len(self._done)

    def _live(self) -> sqlite3.Connection:
        if self._con is None:
            raise StoreError(f"{self.path}: the store is closed")
        return self._con

    def _insert(self, record: dict) -> None:
        spec, head, data = encode_record(record)
        self._live().execute("INSERT INTO records (run_id, layout, head, data) VALUES (?, ?, ?, ?)",
                          (record["run_id"], self._layouts.id_of(spec), head, data))

    def write(self, record: dict) -> None:
        """Store one record (a JSON-able dict with a ``run_id``) in its own transaction: when
        this returns, a kill of this process no longer loses it."""
        run_id = record["run_id"]
        with self._mutex:
            con = self._live()
            if run_id in self._done:
                raise StoreError(f"run {run_id} is already stored: a sweep never computes a run twice")
            now = time.monotonic()
            durable = now - self._synced >= self.sync_interval_s
            if durable:
                con.execute("PRAGMA synchronous=FULL")
            try:
                self._insert(record)
            except sqlite3.IntegrityError as e:
                raise StoreError(f"run {run_id}: {e}") from None
            finally:
                if durable:
                    con.execute("PRAGMA synchronous=NORMAL")
                    self._synced = now
            self._done.add(run_id)
            self.written += 1

    def add(self, key, record: dict) -> None:
        """:meth:`write` (``key``, the run's :class:`~tbi.sweep.plan.RunKey`, is in the record)."""
        self.write(record)

    def record(self, key) -> dict:
        """The record of a run (:class:`~tbi.sweep.plan.RunKey`)."""
        return self.read(key.run_id)

    def read(self, run_id: str) -> dict:
        with self._mutex:
            row = self._live().execute("SELECT layout, head, data FROM records WHERE run_id = ?", (run_id,)).fetchone()
            if row is None:
                raise StoreError(f"{self.path}: no record of run {run_id}")
            return decode_record(run_id, self._layouts.spec(row[0]), row[1], row[2])

    def close(self) -> None:
        """Make every record durable (a last fsync'ed commit and checkpoint) and release the
        folder. Idempotent."""
        with self._mutex:
            if self._con is None:
                return
            try:
                self._con.execute("PRAGMA synchronous=FULL")
                self._con.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            finally:
                self._con.close()
                self._con = None
                _unlock(self._lock_fd)
                self._lock_fd = None

    def __enter__(self) -> "RecordStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _lock(folder: Path) -> int | None:
    if fcntl is None:  # pragma: no cover
        return None
    fd = os.open(folder / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise StoreError(f"{folder}: another process is writing this results folder; wait for it to finish, "
                         "or stop it and --resume") from None
    return fd


def _unlock(fd: int | None) -> None:
    if fd is not None:
        os.close(fd)  # releases the flock


def _read_json_record(f: Path) -> dict:
    try:
        rec = json.loads(f.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise StoreError(f"{f}: damaged record ({e}); delete it and --resume to recompute it") from None
    if not isinstance(rec, dict):
        raise StoreError(f"{f}: damaged record (not a JSON object); delete it and --resume to recompute it")
    return rec


def _is_legacy(folder: Path) -> bool:
    """Whether ``folder`` holds JSON records still to be migrated (manifest format 1)."""
    try:
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return not (folder / DATABASE).exists() and (folder / LEGACY_RECORDS).exists()
    return isinstance(manifest, dict) and manifest.get("format", 1) == 1


def count_records(folder: str | os.PathLike) -> int:
    """The records stored in ``folder`` (either layout), read-only: safe while a sweep writes."""
    folder = Path(folder)
    db = folder / DATABASE
    if db.exists() and not _is_legacy(folder):
        con = _connect(db, readonly=True)
        try:
            return con.execute("SELECT count(*) FROM records").fetchone()[0]
        except sqlite3.OperationalError:  # created, its tables not yet committed
            return 0
        finally:
            con.close()
    legacy = folder / LEGACY_RECORDS
    return sum(1 for _ in legacy.glob("*.json")) if legacy.exists() else 0


def iter_records(folder: str | os.PathLike) -> Iterator[tuple[int, dict]]:
    """Every record in ``folder`` (either layout), read-only, in run-id order, one at a time:
    ``(seq, record)``, ``seq`` the record's row (−1 for a JSON record), which changes only if
    the record is written again. ``json.dumps(record)`` is the record's canonical text."""
    folder = Path(folder)
    db = folder / DATABASE
    if db.exists() and not _is_legacy(folder):
        con = _connect(db, readonly=True)
        try:
            layouts = _Layouts(con)
            for seq, run_id, layout, head, data in con.execute(
                    "SELECT seq, run_id, layout, head, data FROM records ORDER BY run_id"):
                yield seq, decode_record(run_id, layouts.spec(layout), head, data)
        finally:
            con.close()
        return
    legacy = folder / LEGACY_RECORDS
    for f in sorted(legacy.glob("*.json"), key=lambda p: p.stem) if legacy.exists() else ():
        yield -1, _read_json_record(f)


def _remove_records(folder: Path) -> None:
    for name in (DATABASE, f"{DATABASE}-wal", f"{DATABASE}-shm"):
        (folder / name).unlink(missing_ok=True)
    _remove_legacy(folder)
    log.warning("%s: deleted the previous sweep's records (--overwrite)", folder)


def _remove_legacy(folder: Path) -> None:
    legacy = folder / LEGACY_RECORDS
    if legacy.exists():
        for f in legacy.iterdir():
            f.unlink()
        legacy.rmdir()


def _differences(old: dict, new: dict) -> str:
    """The manifest parts whose hashes differ, for the refusal message."""
    a, b = old.get("parts", {}), new.get("parts", {})
    diff = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
    return ", ".join(diff) if diff else "unknown"


class MemoryStore:
    """The records of a sweep kept in memory, by run (:class:`~tbi.sweep.plan.RunKey`): the
    store of ``tbi run`` and :func:`tbi.sweep.sweep_speeds`, nothing to resume."""

    def __init__(self) -> None:
        self._records: dict = {}

    def done(self) -> set[str]:
        return set()

    def missing(self, run_ids: Iterable[str]) -> list[str]:
        return list(run_ids)

    def add(self, key, record: dict) -> None:
        self._records[key] = record

    def record(self, key) -> dict:
        return self._records[key]

    def close(self) -> None:
        pass
