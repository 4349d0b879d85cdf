"""The native passage layout: a TOML sidecar describing a data file (CSV or UFF 58).

Layout (format ``tbi.passage/1``, documented in docs/measurements.md)::

    format = "tbi.passage/1"
    id = "P07"                                # optional, default: the file stem
    bridge = "Viaduct km 12.3"                # optional free text
    data = "P07.csv"                          # CSV (.csv/.txt) or UFF 58 (.uff/.unv), relative path
    fs_hz = 500.0
    t0_utc = 2024-05-01T10:22:31.125Z         # optional: time of the first sample
    time_column = "t_s"                       # optional (CSV): default t_s / time_s / time / t if present

    [train]
    name = "RENFE-S100"                       # a catalogue name or a train of the model file
    speed_kmh = 251.3
    direction = "+X"                          # "+X" (default) or "-X"
    entry_time_s = 1.52                       # first axle crosses the bridge start (on the CSV time axis)
    speed_source = "axle detectors, 12 m base"

    [extra]                                   # optional: anything (temperature_c = 14.2, ...)

    [[sensor]]
    id = "A1"
    quantity = "acceleration"                 # acceleration | velocity | displacement | strain
    unit = "m/s^2"                            # units of the numbers in the data file
    direction = "+Z"                          # as mounted: +Z up, -Z = upside down
    position_m = [10.0, 0.0]                  # x along the track from the bridge start, y transverse
    column = "A1"                             # optional: data column / UFF record name, default id
    node = 1001                               # optional: node id in the mode file
    description = "MEMS, 2 V/g"               # optional

    [[sensor]]                                # a vehicle channel: rides on the train
    id = "CB3"
    quantity = "acceleration"
    unit = "m/s^2"
    vehicle = "A3"                            # the car, by its label in the multibody train
    body = "body"                             # "body" (default) or a bogie label ("bogie_front")
    position_m = [2.0, 0.8]                   # on that body: forward, left of its reference point

Every problem raises :class:`tbi.errors.InputError` naming the file, line and field.
"""

from __future__ import annotations

import datetime as dt
import logging
from pathlib import Path

import numpy as np

from .._files.toml import TomlFile, dumps
from ..errors import InputError
from .csv_data import read_csv_channels, write_csv_channels
from .passage import Passage, Sensor, TrainInfo, unsafe_name_reason
from .uff58 import read_uff_channels, write_uff_channels
from .units import DIRECTIONS, QUANTITIES, direction_sign, to_si_factor

log = logging.getLogger(__name__)

FORMAT = "tbi.passage/1"
CSV_SUFFIXES = (".csv", ".txt")
UFF_SUFFIXES = (".uff", ".unv")

_TOP_KEYS = {"format", "id", "bridge", "data", "fs_hz", "t0_utc", "time_column", "train", "extra", "sensor"}
_TRAIN_KEYS = {"name", "speed_kmh", "direction", "entry_time_s", "track", "speed_source"}
_SENSOR_KEYS = {"id", "quantity", "unit", "direction", "position_m", "column", "node", "description", "vehicle",
                "body"}


def read_passage(path: str | Path) -> Passage:
    """Read a passage from its TOML sidecar and the data file it names.

    Data are converted to SI and signed along the positive bridge axis (a "-Z" sensor is
    negated). Missing samples stay NaN and are listed in ``passage.gaps``.
    """
    f = TomlFile(path)
    doc = f.data
    f.check_keys(doc, _TOP_KEYS)
    fmt = f.get_string(doc, "format")
    if fmt != FORMAT:
        raise f.error(f"{fmt!r}: expected {FORMAT!r}", "format")
    pid = f.get_string(doc, "id", default=f.path.stem)
    if (reason := unsafe_name_reason(pid)) is not None:
        raise f.error(reason, "id")
    fs = f.get_number(doc, "fs_hz", above=0.0)
    data_name = f.get_string(doc, "data")
    data_path = (f.path.parent / data_name).resolve()
    t0 = doc.get("t0_utc")
    if t0 is not None:
        if not isinstance(t0, dt.datetime):
            raise f.error(f"must be a TOML date-time such as 2024-05-01T10:22:31Z, got {t0!r}", "t0_utc")
        if t0.tzinfo is None:
            raise f.error("needs a time zone (Z or +hh:mm): a local time is ambiguous", "t0_utc")

    tr = f.table(doc, "train", required=True)
    f.check_keys(tr, _TRAIN_KEYS, table="train")
    track = tr.get("track")
    if track is not None and not isinstance(track, (str, int)):
        raise f.error(f"must be a string or an integer, got {track!r}", "track", "train")
    train = TrainInfo(name=f.get_string(tr, "name", table="train"),
                      speed_kmh=f.get_number(tr, "speed_kmh", table="train", above=0.0),
                      direction=f.get_string(tr, "direction", table="train", default="+X", choices=("+X", "-X")),
                      entry_time_s=f.get_number(tr, "entry_time_s", table="train"),
                      track=None if track is None else str(track),
                      speed_source=f.get_string(tr, "speed_source", table="train", default=""))

    extra = f.table(doc, "extra")
    sensors, columns, factors = [], [], []
    tables = f.tables(doc, "sensor")
    if not tables:
        raise f.error("no [[sensor]] tables: describe at least one channel", "sensor")
    for i, s in enumerate(tables):
        sensor, column, factor = _sensor(f, s, i)
        sensors.append(sensor)
        columns.append(column)
        factors.append(factor)
    ids = [s.id for s in sensors]
    for i, sid in enumerate(ids):
        if ids.index(sid) != i:
            raise f.error(f"duplicate sensor id {sid!r}", "id", "sensor", i)

    suffix = data_path.suffix.lower()
    t_first = None
    if suffix in CSV_SUFFIXES:
        raw, t_first = read_csv_channels(data_path, columns, fs, time_column=doc.get("time_column"))
    elif suffix in UFF_SUFFIXES:
        raw = read_uff_channels(data_path, columns, fs)
    else:
        raise f.error(f"data file {data_name!r}: unknown suffix {suffix!r} (expected "
                      f"{', '.join(CSV_SUFFIXES + UFF_SUFFIXES)}; HDF5 archives are read by tbi.measure.read_hdf5)", "data")
    data = raw * np.asarray(factors)[None, :]
    if t_first is not None:
        # entry_time_s is on the file's time axis; the passage counts from its first sample.
        train = TrainInfo(train.name, train.speed_kmh, train.direction, train.entry_time_s - t_first,
                          train.track, train.speed_source)
    passage = Passage(id=pid, fs_hz=fs, data=data, sensors=tuple(sensors), train=train, t0_utc=t0,
                      bridge=f.get_string(doc, "bridge", default=""), source=f"{f.path} + {data_path.name}",
                      extra=dict(extra))
    _check_entry_time(passage, f)
    for j, sensor in enumerate(sensors):
        if not np.isfinite(data[:, j]).any():
            log.warning("%s: sensor %s has no valid sample (all missing)", f.path, sensor.id)
    for g in passage.gaps:
        log.info("%s: %s", f.path, g)
    return passage


def _sensor(f: TomlFile, s: dict, i: int) -> tuple[Sensor, str, float]:
    f.check_keys(s, _SENSOR_KEYS, table="sensor", index=i)
    sid = f.get_string(s, "id", table="sensor", index=i)
    if (reason := unsafe_name_reason(sid)) is not None:
        raise f.error(reason, "id", "sensor", i)
    quantity = f.get_string(s, "quantity", table="sensor", index=i, choices=tuple(QUANTITIES))
    unit = f.get_string(s, "unit", table="sensor", index=i)
    try:
        factor = to_si_factor(quantity, unit)
    except KeyError as e:
        raise f.error(str(e).strip("'\""), "unit", "sensor", i) from None
    direction = f.get_string(s, "direction", table="sensor", index=i, default="+Z").upper()
    if direction not in DIRECTIONS:
        raise f.error(f"{direction!r} is not one of {', '.join(DIRECTIONS)}", "direction", "sensor", i)
    pos = f.get_numbers(s, "position_m", table="sensor", index=i, length=(2, 3))
    node = f.get_integer(s, "node", table="sensor", index=i, default=None)
    column = f.get_string(s, "column", table="sensor", index=i, default=sid)
    vehicle = f.get_string(s, "vehicle", table="sensor", index=i, default=None)
    body = f.get_string(s, "body", table="sensor", index=i, default="body")
    if vehicle is None and "body" in s:
        raise f.error("a body needs the vehicle it belongs to (vehicle = \"A3\")", "body", "sensor", i)
    if vehicle is not None and node is not None:
        raise f.error("a vehicle channel has no node of the bridge's mode file", "node", "sensor", i)
    try:
        sensor = Sensor(id=sid, quantity=quantity, direction=direction, x_m=pos[0], y_m=pos[1], unit=unit, node=node,
                        description=f.get_string(s, "description", table="sensor", index=i, default=""),
                        vehicle=vehicle, body=body)
    except ValueError as e:
        raise f.error(str(e), "vehicle" if vehicle is not None else "id", "sensor", i) from None
    return sensor, column, factor * direction_sign(direction)[1]


def _check_entry_time(p: Passage, f: TomlFile) -> None:
    te = p.train.entry_time_s
    if not (0.0 <= te <= p.duration_s):
        raise f.error(f"the first axle enters at {te:.3f} s after the first sample, outside the record "
                      f"[0, {p.duration_s:.3f}] s: the passage must contain the train's entry", "entry_time_s", "train")


def write_passage(passage: Passage, directory: str | Path, *, data_format: str = "csv",
                  overwrite: bool = False, digits: int = 9) -> Path:
    """Write ``passage`` as ``<id>.toml`` + ``<id>.csv`` (or ``.uff``) in ``directory``.

    Channel values are written in each sensor's ``unit`` (SI when it has none) and with the
    sign of its mounting direction, so that :func:`read_passage` returns the same passage.

    Returns
    -------
    Path of the sidecar.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    suffix = {"csv": ".csv", "uff": ".uff"}.get(data_format)
    if suffix is None:
        raise ValueError(f"data_format: {data_format!r}, expected 'csv' or 'uff'")
    if (reason := unsafe_name_reason(passage.id)) is not None:
        raise InputError(f"passage id {reason}", field="id")
    sidecar = directory / f"{passage.id}.toml"
    data_path = directory / f"{passage.id}{suffix}"
    for p in (sidecar, data_path):
        if p.exists() and not overwrite:
            raise FileExistsError(f"{p}: exists; pass overwrite=True to replace it")
    units = [s.unit or QUANTITIES[s.quantity][0] for s in passage.sensors]
    scale = np.array([1.0 / (to_si_factor(s.quantity, u) * direction_sign(s.direction)[1])
                      for s, u in zip(passage.sensors, units)])
    raw = passage.data * scale[None, :]
    if data_format == "csv":
        write_csv_channels(data_path, passage.sensor_ids, raw, passage.fs_hz, digits=digits, overwrite=overwrite)
    else:
        write_uff_channels(data_path, passage.sensor_ids, raw, passage.fs_hz,
                           quantities=[s.quantity for s in passage.sensors], units=units,
                           directions=[s.direction for s in passage.sensors],
                           nodes=[s.node for s in passage.sensors], title=f"passage {passage.id}", overwrite=True)
    sidecar.write_text(sidecar_text(passage, data_path.name, units), encoding="utf-8")
    return sidecar


def sidecar_text(passage: Passage, data_name: str, units: list[str] | None = None) -> str:
    """The TOML sidecar of ``passage`` naming ``data_name`` as its data file."""
    units = units or [s.unit or QUANTITIES[s.quantity][0] for s in passage.sensors]
    tr = passage.train
    doc: dict = {"format": FORMAT, "id": passage.id}
    if passage.bridge:
        doc["bridge"] = passage.bridge
    doc.update(data=data_name, fs_hz=float(passage.fs_hz))
    if passage.t0_utc is not None:
        doc["t0_utc"] = passage.t0_utc
    train: dict = {"name": tr.name, "speed_kmh": float(tr.speed_kmh), "direction": tr.direction,
                   "entry_time_s": float(tr.entry_time_s)}
    if tr.track is not None:
        train["track"] = tr.track
    if tr.speed_source:
        train["speed_source"] = tr.speed_source
    doc["train"] = train
    if passage.extra:
        doc["extra"] = dict(passage.extra)
    sensors = []
    for s, u in zip(passage.sensors, units):
        sensor: dict = {"id": s.id, "quantity": s.quantity, "unit": u, "direction": s.direction,
                        "position_m": [float(s.x_m), float(s.y_m)]}
        if s.node is not None:
            sensor["node"] = int(s.node)
        if s.vehicle is not None:
            sensor["vehicle"] = s.vehicle
            sensor["body"] = s.body
        if s.description:
            sensor["description"] = s.description
        sensors.append(sensor)
    if sensors:
        doc["sensor"] = sensors
    return dumps(doc)
