"""HDF5 archives of passages (h5py): many passages in one file, same content as the sidecars.

Layout (format ``tbi.passages/1``, docs/measurements.md)::

    /                        attrs: format = "tbi.passages/1"
    /passages/<id>           attrs: fs_hz, t0_utc (ISO 8601 text, optional), bridge, extra (JSON text)
    /passages/<id>/train     attrs: name, speed_kmh, direction, entry_time_s, track, speed_source
    /passages/<id>/data      (n_samples, n_sensors) float, in the sensors' units and mounting signs;
                             NaN = missing; attr sensors = ids in column order
    /passages/<id>/sensors/<sensor id>
                             attrs: quantity, unit, direction, position_m (x, y), node, description,
                             and for a vehicle channel vehicle, body (position_m on the body)

Errors name the file and the HDF5 path of the offending attribute or dataset.
"""

from __future__ import annotations

import datetime as dt
import json
import os
import select
import signal
from pathlib import Path
from typing import Iterable

import numpy as np

from tbi.errors import InputError
from tbi.measure.passage import Passage, Sensor, TrainInfo, unsafe_name_reason
from tbi.measure.units import QUANTITIES, direction_sign, to_si_factor

FORMAT = "tbi.passages/1"


def _h5py():
    try:
        import h5py
    except ImportError:  # pragma: no cover - h5py is a test dependency
        raise InputError("reading HDF5 archives needs the optional dependency h5py (pip install h5py)") from None
    return h5py


# libhdf5 can spin for ever decoding a corrupt attribute (a variable-length string whose
# global heap is damaged) and cannot be interrupted from Python; the attributes are therefore
# first read in a forked child that is killed if it does not finish in time.
METADATA_TIMEOUT_S = 1.0

# The largest passage data set read into memory (float64 after conversion): 2 GiB, e.g. 100
# sensors at 1 kHz for 45 min. Larger archives are refused before any data is read.
MAX_DATA_BYTES = 2 * 1024**3
# deflate expands at most ~1032:1; a data set claiming more than this many times the bytes it
# stores is corrupt, whatever its filters.
MAX_EXPANSION = 1100
# Reading one chunk costs a B-tree look-up (~20 µs on a loaded 2-core machine): a data set cut
# into more chunks than this is refused, so that no read takes more than ~0.5 s of look-ups (a
# damaged chunk shape of (1, 1) would otherwise take minutes).
MAX_CHUNKS = 20_000


def _read_all_attributes(path: Path) -> None:
    h5py = _h5py()
    with h5py.File(path, "r") as fh:
        def visit(_name, node):
            for key in node.attrs:
                node.attrs[key]
            if isinstance(node, h5py.Dataset):
                # Shape, type, chunks and filters: the header fields _check_data_size reads.
                _ = (node.shape, node.dtype, node.chunks, node.compression)
        for key in fh.attrs:
            fh.attrs[key]
        fh.visititems(visit)


def _check_metadata_reads(path: Path, timeout_s: float = METADATA_TIMEOUT_S) -> None:
    """Refuses an archive whose groups and attributes cannot be read within ``timeout_s``.

    The child is forked with ``os.fork`` (not multiprocessing) so that this also works inside
    daemonic worker processes; it reports nothing, only whether it finished.
    """
    if not hasattr(os, "fork"):  # pragma: no cover - Windows: read without the guard
        return
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # child: read, then leave without running the parent's cleanup
        os.close(read_end)
        try:
            _read_all_attributes(path)
        except BaseException:  # the parent's own read reports it with its named error
            pass
        finally:
            os.write(write_end, b"1")
            os._exit(0)
    os.close(write_end)
    try:
        finished = bool(select.select([read_end], [], [], timeout_s)[0])
        if not finished:
            os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    finally:
        os.close(read_end)
    if not finished:
        raise InputError(f"corrupt HDF5 file: reading its groups and attributes did not finish in {timeout_s:g} s",
                         file=str(path))


def _text(v) -> str:
    return v.decode() if isinstance(v, bytes) else str(v)


def read_hdf5(path: str | Path, ids: Iterable[str] | None = None) -> list[Passage]:
    """Every passage of an archive (or those named in ``ids``), in the archive's order."""
    h5py = _h5py()
    path = Path(path)
    if not path.exists():
        raise InputError("file not found", file=str(path))
    _check_metadata_reads(path)
    try:
        fh = h5py.File(path, "r")
    except OSError as e:
        raise InputError(f"not an HDF5 file ({e})", file=str(path)) from None
    try:
        with fh:
            return _read_archive(path, fh, ids)
    except InputError:
        raise
    except (OSError, RuntimeError, KeyError, ValueError, TypeError, UnicodeDecodeError) as e:
        # libhdf5 reports damaged headers, heaps and B-trees as any of these.
        raise InputError(f"corrupt HDF5 file ({type(e).__name__}: {e})", file=str(path)) from None


def _read_archive(path: Path, fh, ids: Iterable[str] | None) -> list[Passage]:
    fmt = _text(fh.attrs.get("format", ""))
    if fmt != FORMAT:
        raise InputError(f"format attribute {fmt!r}, expected {FORMAT!r}", file=str(path), field="/.format")
    if "passages" not in fh:
        raise InputError("no /passages group", file=str(path), field="/passages")
    group = fh["passages"]
    names = list(group.keys()) if ids is None else list(ids)
    out = []
    for name in names:
        if name not in group:
            raise InputError(f"no passage {name!r} (has {', '.join(group.keys())})", file=str(path),
                             field=f"/passages/{name}")
        out.append(_read_one(path, group[name], name))
    return out


def _attr(path: Path, node, key: str, kind: type, *, default=...):
    where = f"{node.name}.{key}"
    if key not in node.attrs:
        if default is ...:
            raise InputError("missing attribute", file=str(path), field=where)
        return default
    v = node.attrs[key]
    if kind is str:
        return _text(v)
    if kind is float:
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise InputError(f"must be a number, got {v!r}", file=str(path), field=where) from None
        if not np.isfinite(x):
            raise InputError(f"must be finite, got {v!r}", file=str(path), field=where)
        return x
    return v


def _read_one(path: Path, g, name: str) -> Passage:
    if (reason := unsafe_name_reason(name)) is not None:
        raise InputError(f"passage id {reason}", file=str(path), field=g.name)
    fs = _attr(path, g, "fs_hz", float)
    if fs <= 0:
        raise InputError(f"must be > 0, got {fs}", file=str(path), field=f"{g.name}.fs_hz")
    t0 = None
    t0_text = _attr(path, g, "t0_utc", str, default="")
    if t0_text:
        try:
            t0 = dt.datetime.fromisoformat(t0_text.replace("Z", "+00:00"))
        except ValueError:
            raise InputError(f"not an ISO 8601 time: {t0_text!r}", file=str(path), field=f"{g.name}.t0_utc") from None
        if t0.tzinfo is None:
            raise InputError("needs a time zone (Z or +hh:mm)", file=str(path), field=f"{g.name}.t0_utc")
    try:
        extra = json.loads(_attr(path, g, "extra", str, default="{}"))
    except json.JSONDecodeError as e:
        raise InputError(f"not JSON: {e}", file=str(path), field=f"{g.name}.extra") from None
    if "train" not in g:
        raise InputError("missing train group", file=str(path), field=f"{g.name}/train")
    tg = g["train"]
    track = _attr(path, tg, "track", str, default="")
    try:
        train = TrainInfo(name=_attr(path, tg, "name", str), speed_kmh=_attr(path, tg, "speed_kmh", float),
                          direction=_attr(path, tg, "direction", str, default="+X"),
                          entry_time_s=_attr(path, tg, "entry_time_s", float), track=track or None,
                          speed_source=_attr(path, tg, "speed_source", str, default=""))
    except ValueError as e:
        raise InputError(str(e), file=str(path), field=tg.name) from None
    if "data" not in g:
        raise InputError("missing data set", file=str(path), field=f"{g.name}/data")
    ds = g["data"]
    order = [_text(s) for s in ds.attrs.get("sensors", [])]
    _check_data_size(path, ds, len(order))
    try:
        raw = np.asarray(ds[()], dtype=float)
    except (OSError, ValueError, TypeError) as e:
        raise InputError(f"cannot read the data set ({e})", file=str(path), field=ds.name) from None
    sensors, factors = [], []
    for sid in order:
        if (reason := unsafe_name_reason(sid)) is not None:
            raise InputError(f"sensor id {reason}", file=str(path), field=f"{ds.name}.sensors")
        if "sensors" not in g or sid not in g["sensors"]:
            raise InputError(f"no sensor group for column {sid!r}", file=str(path), field=f"{g.name}/sensors/{sid}")
        sg = g["sensors"][sid]
        quantity = _attr(path, sg, "quantity", str)
        unit = _attr(path, sg, "unit", str)
        direction = _attr(path, sg, "direction", str, default="+Z").upper()
        try:
            factor = to_si_factor(quantity, unit) * direction_sign(direction)[1]
        except KeyError as e:
            raise InputError(str(e).strip("'\""), file=str(path), field=sg.name) from None
        pos = np.asarray(_attr(path, sg, "position_m", object), dtype=float).ravel()
        if pos.size not in (2, 3) or not np.all(np.isfinite(pos)):
            raise InputError(f"position_m must be 2 or 3 finite numbers, got {pos.tolist()}", file=str(path),
                             field=f"{sg.name}.position_m")
        node = _attr(path, sg, "node", object, default=-1)
        vehicle = _attr(path, sg, "vehicle", str, default="")
        try:
            sensors.append(Sensor(id=sid, quantity=quantity, direction=direction, x_m=float(pos[0]),
                                  y_m=float(pos[1]), unit=unit, node=None if int(node) < 0 else int(node),
                                  description=_attr(path, sg, "description", str, default=""),
                                  vehicle=vehicle or None, body=_attr(path, sg, "body", str, default="body")))
        except ValueError as e:
            raise InputError(str(e), file=str(path), field=sg.name) from None
        factors.append(factor)
    try:
        return Passage(id=name, fs_hz=fs, data=raw * np.asarray(factors)[None, :], sensors=tuple(sensors),
                       train=train, t0_utc=t0, bridge=_attr(path, g, "bridge", str, default=""),
                       source=f"{path}:{g.name}", extra=extra)
    except ValueError as e:
        raise InputError(str(e), file=str(path), field=g.name) from None


def _check_data_size(path: Path, ds, n_sensors: int) -> None:
    """Refuses a data set whose shape, type or storage cannot be a passage, before reading it."""
    shape = tuple(int(n) for n in ds.shape)
    if len(shape) != 2 or shape[1] != n_sensors:
        raise InputError(f"data shape {shape} does not match {n_sensors} sensor ids", file=str(path), field=ds.name)
    if ds.dtype.kind not in "fiu":
        raise InputError(f"data type {ds.dtype} is not numeric", file=str(path), field=ds.name)
    n_values = shape[0] * shape[1]
    wanted = n_values * 8
    if wanted > MAX_DATA_BYTES:
        raise InputError(f"data shape {shape} needs {wanted / 1024**3:.3g} GiB, more than the "
                         f"{MAX_DATA_BYTES / 1024**3:g} GiB limit", file=str(path), field=ds.name)
    if ds.chunks is not None and n_values:
        n_chunks = 1
        for n, c in zip(shape, ds.chunks):
            n_chunks *= -(-n // max(int(c), 1))
        if n_chunks > MAX_CHUNKS:
            raise InputError(f"data shape {shape} in chunks of {tuple(ds.chunks)} is {n_chunks} chunks, more than "
                             f"{MAX_CHUNKS} (re-chunk it, e.g. h5repack -l CHUNK=4096x{shape[1]})",
                             file=str(path), field=ds.name)
    # After the chunk count: the stored size is the sum over the chunk index.
    stored = ds.id.get_storage_size()
    if n_values and ds.dtype.itemsize * n_values > MAX_EXPANSION * max(stored, 1):
        raise InputError(f"data shape {shape} claims {ds.dtype.itemsize * n_values} bytes but the file stores "
                         f"{stored}: corrupt data set", file=str(path), field=ds.name)


def write_hdf5(path: str | Path, passages: Iterable[Passage], *, overwrite: bool = False) -> Path:
    """Write ``passages`` into a new archive (gzip-compressed data)."""
    h5py = _h5py()
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path}: exists; pass overwrite=True to replace it")
    with h5py.File(path, "w") as fh:
        fh.attrs["format"] = FORMAT
        root = fh.create_group("passages")
        for p in passages:
            g = root.create_group(p.id)
            g.attrs["fs_hz"] = p.fs_hz
            if p.t0_utc is not None:
                g.attrs["t0_utc"] = p.t0_utc.isoformat().replace("+00:00", "Z")
            g.attrs["bridge"] = p.bridge
            g.attrs["extra"] = json.dumps(p.extra)
            tg = g.create_group("train")
            tr = p.train
            for k, v in (("name", tr.name), ("speed_kmh", tr.speed_kmh), ("direction", tr.direction),
                         ("entry_time_s", tr.entry_time_s), ("track", tr.track or ""),
                         ("speed_source", tr.speed_source)):
                tg.attrs[k] = v
            units = [s.unit or QUANTITIES[s.quantity][0] for s in p.sensors]
            scale = np.array([1.0 / (to_si_factor(s.quantity, u) * direction_sign(s.direction)[1])
                              for s, u in zip(p.sensors, units)])
            ds = g.create_dataset("data", data=p.data * scale[None, :], compression="gzip")
            ds.attrs["sensors"] = p.sensor_ids
            sg = g.create_group("sensors")
            for s, u in zip(p.sensors, units):
                a = sg.create_group(s.id).attrs
                a["quantity"], a["unit"], a["direction"] = s.quantity, u, s.direction
                a["position_m"] = [s.x_m, s.y_m]
                a["node"] = -1 if s.node is None else int(s.node)
                a["description"] = s.description
                if s.vehicle is not None:
                    a["vehicle"], a["body"] = s.vehicle, s.body
    return path
