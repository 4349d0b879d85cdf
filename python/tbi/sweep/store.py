"""The records store of a sweep: one JSON file per finished run, written atomically, and a manifest.

Layout of a results folder::

    manifest.json          the sweep's config hash, its runs and the tbi version
    records/<run_id>.json  one record per finished run

A record is written to a temporary file in ``records/``, flushed and fsync'ed, then renamed
over its final name (atomic on POSIX) and the directory fsync'ed: a sweep killed at any
instant (SIGKILL, power loss after the fsync) leaves every record either complete or absent,
never half-written. Run ids are derived from the run's parameters, so a resumed sweep skips
exactly the runs already stored and can never store one twice. Floats go through JSON as
their shortest round-trip repr, so records read back bit for bit.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

from ..errors import TbiError

log = logging.getLogger(__name__)

MANIFEST = "manifest.json"
RECORDS = "records"
_TMP_PREFIX = ".tmp-"
FORMAT_VERSION = 1


class StoreError(TbiError):
    """A results folder that cannot be used for this sweep (another sweep's, or damaged)."""


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically: temp file, fsync, rename, fsync of the folder."""
    tmp = path.with_name(f"{_TMP_PREFIX}{path.name}.{os.getpid()}")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class RecordStore:
    """The records of one sweep in ``folder``.

    Use :meth:`open` to start or resume; :meth:`write` stores one record, refusing a run id
    it already holds (so nothing is ever duplicated); :meth:`read` loads records back.
    """

    def __init__(self, folder: Path, manifest: dict, done: set[str]):
        self.folder = folder
        self.manifest = manifest
        self._done = done
        self.written = 0

    @property
    def records_dir(self) -> Path:
        return self.folder / RECORDS

    @classmethod
    def open(cls, folder: str | os.PathLike, manifest: dict, *, resume: bool, overwrite: bool = False) -> "RecordStore":
        """Start a sweep in ``folder`` or resume the one there.

        ``manifest`` must hold ``config_hash`` and ``run_ids``. A folder holding another
        sweep's records is refused unless ``overwrite`` (which deletes them); a folder holding
        this sweep's records is refused unless ``resume``.
        """
        folder = Path(folder)
        path = folder / MANIFEST
        records = folder / RECORDS
        if path.exists():
            try:
                old = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError) as e:
                raise StoreError(f"{path}: unreadable manifest ({e}); move the folder away or use --overwrite") from None
            same = old.get("config_hash") == manifest["config_hash"]
            if overwrite:
                _remove_records(folder)
            elif not same:
                raise StoreError(
                    f"{folder} holds another sweep (config hash {str(old.get('config_hash'))[:12]}…, this one "
                    f"{manifest['config_hash'][:12]}…): its inputs differ ({_differences(old, manifest)}). "
                    "Choose another results folder, or --overwrite to delete its records")
            elif not resume:
                n = sum(1 for _ in records.glob("*.json")) if records.exists() else 0
                raise StoreError(f"{folder} holds this sweep already ({n} records): use --resume to continue it, "
                                 "or --overwrite to start again")
        records.mkdir(parents=True, exist_ok=True)
        for stale in records.glob(f"{_TMP_PREFIX}*"):
            # A record the previous process did not finish writing: it was never renamed in.
            stale.unlink()
        if not path.exists() or overwrite:
            write_atomic(path, json.dumps({"format": FORMAT_VERSION, **manifest}, indent=1))
        wanted = set(manifest["run_ids"])
        done = set()
        for f in records.glob("*.json"):
            run_id = f.stem
            if run_id not in wanted:
                raise StoreError(f"{f}: a record of no run of this sweep")
            done.add(run_id)
        return cls(folder, manifest, done)

    def done(self) -> set[str]:
        """Run ids already stored."""
        return set(self._done)

    def write(self, record: dict) -> None:
        """Store one record (a JSON-able dict with a ``run_id``), atomically."""
        run_id = record["run_id"]
        if run_id in self._done:
            raise StoreError(f"run {run_id} is already stored: a sweep never computes a run twice")
        write_atomic(self.records_dir / f"{run_id}.json", json.dumps(record))
        self._done.add(run_id)
        self.written += 1

    def add(self, key, record: dict) -> None:
        """:meth:`write` (``key``, the run's :class:`~tbi.sweep.plan.RunKey`, is in the record)."""
        self.write(record)

    def record(self, key) -> dict:
        """The record of a run (:class:`~tbi.sweep.plan.RunKey`)."""
        return self.read(key.run_id)

    def read(self, run_id: str) -> dict:
        path = self.records_dir / f"{run_id}.json"
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as e:
            raise StoreError(f"{path}: damaged record ({e}); delete it and --resume to recompute it") from None


def _remove_records(folder: Path) -> None:
    records = folder / RECORDS
    if records.exists():
        for f in records.iterdir():
            f.unlink()
    log.warning("%s: deleted the previous sweep's records (--overwrite)", folder)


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

    def add(self, key, record: dict) -> None:
        self._records[key] = record

    def record(self, key) -> dict:
        return self._records[key]
