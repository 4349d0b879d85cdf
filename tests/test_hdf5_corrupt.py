"""Corrupt HDF5 passage archives (made here) fail fast with a named error, before any data is read.

Each read runs in a forked child that is killed if it hangs (libhdf5 cannot be interrupted from
Python); the limit is generous because it guards against hangs, not a speed.
"""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest

from test_fuzz_regressions import run_in_child
from tbi.measure import Passage, Sensor, TrainInfo, read_hdf5, write_hdf5

h5py = pytest.importorskip("h5py")

HANG_S = 30.0


def _archive(tmp_path, n=2000):
    rng = np.random.default_rng(1)
    sensors = (Sensor("A1", "acceleration", "+Z", 10.0, 0.0, "m/s^2"),
               Sensor("D1", "displacement", "+Z", 12.5, 0.0, "mm"))
    p = Passage("P1", 200.0, rng.standard_normal((n, 2)), sensors, TrainInfo("ICE", 200.0, "+X", 0.5),
                t0_utc=dt.datetime(2024, 1, 1, tzinfo=dt.timezone.utc))
    return write_hdf5(tmp_path / "a.h5", [p])


def _replace_data(path, **create):
    """Replaces /passages/P1/data by a data set made with ``create`` (its sensors kept)."""
    with h5py.File(path, "r+") as fh:
        g = fh["passages/P1"]
        sensors = g["data"].attrs["sensors"]
        del g["data"]
        data = create.pop("data", None)
        ds = g.create_dataset("data", data=data, **create)
        ds.attrs["sensors"] = sensors


def _read_error(path) -> tuple[str, str]:
    name, message, _ = run_in_child(lambda: read_hdf5(path), timeout_s=HANG_S)
    return name, message


def test_the_valid_archive_reads(tmp_path):
    (p,) = read_hdf5(_archive(tmp_path))
    assert p.data.shape == (2000, 2)


def test_a_huge_shape_is_refused_before_reading(tmp_path):
    path = _archive(tmp_path)
    _replace_data(path, shape=(10**10, 2), dtype="f8", chunks=(4096, 2), compression="gzip")
    name, message = _read_error(path)
    assert name == "InputError" and "GiB" in message and "/passages/P1/data" in message, (name, message)


def test_a_shape_larger_than_the_stored_bytes_is_refused(tmp_path):
    # 80 MB claimed, nothing stored: a header that lies about the data.
    path = _archive(tmp_path)
    _replace_data(path, shape=(5_000_000, 2), dtype="f8", chunks=(50_000, 2))
    name, message = _read_error(path)
    assert name == "InputError" and "corrupt data set" in message, (name, message)


def test_absurd_chunking_is_refused(tmp_path):
    path = _archive(tmp_path, n=30_000)
    data = np.ones((30_000, 2))
    _replace_data(path, data=data, chunks=(1, 1))
    name, message = _read_error(path)
    assert name == "InputError" and "chunks" in message and "h5repack" in message, (name, message)


def test_a_non_numeric_data_set_is_refused(tmp_path):
    path = _archive(tmp_path, n=3)
    _replace_data(path, data=np.array([[b"a", b"b"]] * 3))
    name, message = _read_error(path)
    assert name == "InputError" and "not numeric" in message, (name, message)


def test_damaged_compressed_bytes_give_a_named_error(tmp_path):
    path = _archive(tmp_path)
    with h5py.File(path, "r") as fh:
        ds = fh["passages/P1/data"]
        info = ds.id.get_chunk_info(0)
        offset, size = info.byte_offset, info.size
    raw = bytearray(path.read_bytes())
    raw[offset + 2 : offset + size] = bytes((b ^ 0x5A) for b in raw[offset + 2 : offset + size])
    path.write_bytes(bytes(raw))
    name, message = _read_error(path)
    assert name == "InputError" and "/passages/P1/data" in message, (name, message)


def test_a_truncated_archive_gives_a_named_error(tmp_path):
    path = _archive(tmp_path)
    raw = path.read_bytes()
    path.write_bytes(raw[: len(raw) // 2])
    name, message = _read_error(path)
    assert name == "InputError", (name, message)

