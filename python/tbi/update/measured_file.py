"""Measured-modes files: the documented TOML layout (optionally with a CSV table) and UFF 55.

TOML layout (docs/updating.md, "Measured-modes file")::

    format = "tbi.measured-modes/1"
    source = "SSI-cov, 12 accelerometers, 2024-05-01"

    [[sensor]]
    name = "A1"
    x = 4.5          # m along the deck from the first support
    y = -3.0         # m transverse (+y left looking towards +x); default 0

    [[mode]]
    label = "V1"               # optional
    frequency_hz = 4.21
    damping = 0.012            # optional
    shape = [0.31, 0.59, …]    # one value per [[sensor]], in order; nan = not measured
    # or: shape = { A1 = 0.31, A2 = 0.59 }   by sensor name; a missing sensor = not measured
    # optional per mode: e_f, e_mac, alpha, beta, modal_mass

Instead of ``[[mode]]`` tables the modes may come from a CSV table (``table = "oma.csv"``,
relative to the TOML file) with a header row ``label, frequency_hz, damping, <sensor
names…>`` (``label`` and ``damping`` optional, empty cell = not measured), i.e. the usual
result table of an operational modal analysis. Shapes are vertical displacements (uz) of
any scale; a shape's sign and scale do not matter to the MAC.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .._files.toml import KeyPlace, Place, TomlFile, dumps
from ..errors import InputError, ModeFileError
from .measured import MeasuredModes, Sensor

#: Layout version written by :func:`write_measured_modes` and accepted by the reader.
FORMAT = "tbi.measured-modes/1"

_TOP_KEYS = ("format", "source", "component", "table", "sensor", "mode")
_SENSOR_KEYS = ("name", "x", "y")
_MODE_KEYS = ("label", "frequency_hz", "damping", "shape", "modal_mass", "e_f", "e_mac", "alpha", "beta")
_OPTIONAL_PER_MODE = ("damping", "modal_mass", "e_f", "e_mac", "alpha", "beta")


def read_measured_modes(path: str | Path) -> MeasuredModes:
    """Read a measured-modes TOML file (and its CSV table, if it names one).

    Parameters
    ----------
    path : the ``.toml`` file.

    Returns
    -------
    MeasuredModes

    Raises
    ------
    ModeFileError
        Naming the file, line and field: invalid TOML, unknown keys, missing or non-numeric
        values, duplicate sensors, shape lengths that do not match the sensors, unknown
        sensor names, non-positive frequencies, a table and ``[[mode]]`` both or neither.
    """
    doc = TomlFile(path, ModeFileError)
    data = doc.data
    doc.check_keys(data, _TOP_KEYS)
    doc.check_format(FORMAT)
    component = data.get("component", "uz")
    if component != "uz":
        raise doc.error(f"only vertical shapes (component = \"uz\") are supported, got {component!r}",
                        key="component", field="component")
    source = doc.string(data.get("source", f"measured modes {doc.file}"), key="source", field="source", non_empty=True)
    sensors = _sensors(doc)
    if ("table" in data) == ("mode" in data):
        raise doc.error("give the modes either as [[mode]] tables or as table = \"file.csv\", exactly one",
                        key="table" if "table" in data else None, field="mode")
    if "table" in data:
        csv_path = Path(doc.file).parent / doc.string(data["table"], key="table", field="table", non_empty=True)
        modes = _csv_modes(csv_path, sensors)
    else:
        modes = _toml_modes(doc, sensors)
    try:
        return MeasuredModes(sensors=tuple(sensors), source=source, file=doc.file, **modes)
    except ModeFileError:
        raise
    except InputError as exc:
        raise ModeFileError(exc.reason, file=doc.file, line=_line_of_field(doc, exc.field),
                            field=exc.field) from None


def _line_of_field(doc: TomlFile, fld: str | None) -> int | None:
    """Best line for a MeasuredModes validation field like ``mode[2].shape``."""
    if not fld or not fld.startswith(("mode[", "sensor[")):
        return None
    table, rest = fld.split("[", 1)
    index, _, key = rest.partition("].")
    try:
        return doc.lines.line(key or None, table, int(index))
    except ValueError:
        return None


def _sensors(doc: TomlFile) -> list[Sensor]:
    tables = doc.tables(doc.data, "sensor")
    if not tables:
        raise doc.error("no [[sensor]] tables: the sensor positions are required", field="sensor")
    sensors: list[Sensor] = []
    seen: dict[str, int] = {}
    for i, t in enumerate(tables):
        doc.check_keys(t, _SENSOR_KEYS, table="sensor", index=i, prefix=f"sensor[{i}].")
        kw = Place(table="sensor", index=i)
        if "name" not in t or "x" not in t:
            missing = "name" if "name" not in t else "x"
            raise doc.error("missing", field=f"sensor[{i}].{missing}", **kw)
        name = doc.string(t["name"], key="name", field=f"sensor[{i}].name", **kw, non_empty=True)
        if name in seen:
            raise doc.error(f"duplicate sensor name {name!r} (also sensor[{seen[name]}])", key="name",
                            field=f"sensor[{i}].name", **kw)
        seen[name] = i
        x = doc.number(t["x"], key="x", field=f"sensor[{i}].x", **kw)
        y = doc.number(t.get("y", 0.0), key="y", field=f"sensor[{i}].y", **kw)
        sensors.append(Sensor(name, x, y))
    return sensors


def _toml_modes(doc: TomlFile, sensors: list[Sensor]) -> dict:
    tables = doc.tables(doc.data, "mode")
    if not tables:
        raise doc.error("no [[mode]] tables", key="mode", field="mode")
    names = [s.name for s in sensors]
    freqs, shapes, labels = [], [], []
    optional: dict[str, list[float]] = {k: [] for k in _OPTIONAL_PER_MODE}
    for j, t in enumerate(tables):
        kw = Place(table="mode", index=j)
        doc.check_keys(t, _MODE_KEYS, prefix=f"mode[{j}].", **kw)
        for required in ("frequency_hz", "shape"):
            if required not in t:
                raise doc.error("missing", field=f"mode[{j}].{required}", **kw)
        freqs.append(doc.number(t["frequency_hz"], key="frequency_hz", field=f"mode[{j}].frequency_hz",
                                above=0.0, **kw))
        labels.append(doc.string(t["label"], key="label", field=f"mode[{j}].label", **kw, non_empty=True)
                      if "label" in t else str(j + 1))
        shapes.append(_shape(doc, t["shape"], names, j))
        for k in _OPTIONAL_PER_MODE:
            optional[k].append(doc.number(t[k], key=k, field=f"mode[{j}].{k}", **kw) if k in t else math.nan)
    out = dict(frequencies_hz=np.array(freqs), shapes=np.array(shapes), labels=tuple(labels))
    for k, values in optional.items():
        out[k] = np.array(values) if any(not math.isnan(v) for v in values) else None
    return out


def _shape(doc: TomlFile, value, names: list[str], j: int) -> np.ndarray:
    kw = KeyPlace(table="mode", index=j, key="shape")
    fld = f"mode[{j}].shape"
    row = np.full(len(names), math.nan)
    if isinstance(value, dict):
        for name, v in value.items():
            if name not in names:
                raise doc.error(f"unknown sensor {name!r}; sensors are {names}", field=f"{fld}.{name}", **kw)
            row[names.index(name)] = _shape_value(doc, v, f"{fld}.{name}", kw)
    elif isinstance(value, list):
        if len(value) != len(names):
            raise doc.error(f"{len(value)} values for {len(names)} sensors (one per [[sensor]], in order)",
                            field=fld, **kw)
        for i, v in enumerate(value):
            row[i] = _shape_value(doc, v, f"{fld}[{i}]", kw)
    else:
        raise doc.error("must be an array (one value per sensor) or a table {sensor = value}", field=fld, **kw)
    return row


def _shape_value(doc: TomlFile, v: Any, fld: str, kw: KeyPlace) -> float:
    if isinstance(v, float) and math.isnan(v):
        return math.nan  # not measured
    return doc.number(v, field=fld, **kw)


def _csv_modes(path: Path, sensors: list[Sensor]) -> dict:
    file = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ModeFileError(f"cannot read the mode table: {exc.strerror or exc}", file=file) from exc
    rows = [(n, r) for n, r in enumerate(csv.reader(text.splitlines()), start=1)
            if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    if not rows:
        raise ModeFileError("empty table: expected a header row and one row per mode", file=file)
    header_line, header = rows[0]
    header = [h.strip() for h in header]
    names = [s.name for s in sensors]
    known = {"label", "frequency_hz", "damping"}
    if "frequency_hz" not in header:
        raise ModeFileError("the header has no 'frequency_hz' column", file=file, line=header_line,
                            field="frequency_hz")
    for h in header:
        if h not in known and h not in names:
            raise ModeFileError(f"column {h!r} is neither label/frequency_hz/damping nor a sensor {names}",
                                file=file, line=header_line, field=h)
    if len(set(header)) != len(header):
        raise ModeFileError("duplicate column names", file=file, line=header_line, field="header")
    sensor_cols = [(names.index(h), c) for c, h in enumerate(header) if h in names]
    if len(sensor_cols) < 2:
        raise ModeFileError("need at least 2 sensor columns", file=file, line=header_line, field="header")
    freqs: list[float] = []
    shapes: list[np.ndarray] = []
    labels: list[str] = []
    damping: list[float] = []
    for line, r in rows[1:]:
        if len(r) != len(header):
            raise ModeFileError(f"{len(r)} cells, the header has {len(header)}", file=file, line=line,
                                field="row")
        cells = dict(zip(header, (c.strip() for c in r)))
        freqs.append(_csv_number(cells["frequency_hz"], file, line, "frequency_hz", required=True))
        damping.append(_csv_number(cells.get("damping", ""), file, line, "damping", required=False))
        labels.append(cells.get("label") or str(len(labels) + 1))
        row = np.full(len(names), math.nan)
        for i, c in sensor_cols:
            row[i] = _csv_number(r[c].strip(), file, line, header[c], required=False)
        shapes.append(row)
    if not freqs:
        raise ModeFileError("no mode rows below the header", file=file, line=header_line)
    d = np.array(damping)
    return dict(frequencies_hz=np.array(freqs), shapes=np.array(shapes), labels=tuple(labels),
                damping=d if np.any(~np.isnan(d)) else None)


def _csv_number(cell: str, file: str, line: int, fld: str, *, required: bool) -> float:
    if cell == "":
        if required:
            raise ModeFileError("missing value", file=file, line=line, field=fld)
        return math.nan
    try:
        v = float(cell)
    except ValueError:
        raise ModeFileError(f"not a number: {cell!r}", file=file, line=line, field=fld) from None
    if not math.isfinite(v):
        raise ModeFileError(f"must be finite, got {cell!r}", file=file, line=line, field=fld)
    return v


def write_measured_modes(path: str | Path, measured: MeasuredModes, *, overwrite: bool = False) -> Path:
    """Write ``measured`` in the TOML layout (shapes as arrays, ``nan`` = not measured).

    Raises ``FileExistsError`` if ``path`` exists and ``overwrite`` is False.
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists (pass overwrite=True)")
    doc: dict = {"format": FORMAT, "source": measured.source or "tbi",
                 "sensor": [{"name": s.name, "x": float(s.x), "y": float(s.y)} for s in measured.sensors]}
    modes = []
    for j in range(measured.n_modes):
        mode: dict = {"label": measured.labels[j], "frequency_hz": float(measured.frequencies_hz[j])}
        for k in _OPTIONAL_PER_MODE:
            arr = getattr(measured, k)
            if arr is not None and not math.isnan(arr[j]):
                mode[k] = float(arr[j])
        mode["shape"] = [float(v) for v in measured.shapes[j]]
        modes.append(mode)
    doc["mode"] = modes
    path.write_text(dumps(doc), encoding="utf-8")
    return path


def read_measured_uff(path: str | Path, *, units: str = "SI", node_ids: Sequence[int] | None = None,
                      scaled: bool = False) -> MeasuredModes:
    """Measured modes from UFF datasets 2411 (sensor nodes) + 55 (modes), via pyuff.

    Sensors are the 2411 nodes (named ``"N<id>"``), at their x, y; the shapes are the 55
    ``uz`` values. Parameters as :func:`tbi.io.uff.read_uff`; ``scaled=True`` says that the
    55 vectors are mass-normalised (modal_m given), so that ``modal_mass = 1`` is recorded —
    otherwise the shapes are taken as unscaled (a 55 with ``modal_m = 0`` is accepted).
    """
    from ..io.uff import read_uff

    modes = read_uff(path, units=units, missing_modal_mass="assume-normalised")
    if "uz" not in modes.shapes:
        raise ModeFileError("the 55 datasets carry no uz (vertical) values", file=str(path), field="data_ch")
    return MeasuredModes.from_modedata(modes, node_ids=node_ids, scaled=scaled, source=f"UFF 55 {path}")
