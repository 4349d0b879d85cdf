"""Train files: a small documented TOML layout for user-defined axle lists.

The layout is described in docs/trains.md. A file names the train and its source and
gives its axles in exactly one of three ways::

    name = "My train"
    source = "where the numbers come from"
    positions_m = [0.0, 3.0, 14.0, 17.0]     # from any origin, front to back
    loads_kn = [170, 170, 170, 170]

or one ``[[axle]]`` table per axle (``position_m``, ``load_kn``), or ``[[car]]`` tables
(``length_m``, ``axle_positions_m`` from the car front, ``axle_loads_kn`` or ``mass_kg``,
optional ``count``) laid one behind the other. Errors name the file, the line of the
offending key (found by scanning the text, since ``tomllib`` reports lines only for
syntax errors) and the field, e.g. ``axle[3].load_kn``.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10 with the tomli backport
    import tomli as tomllib  # type: ignore[no-redef]

from tbi.errors import TrainFileError
from tbi.trains.axle_train import EQUAL_RAIL_SHARE, AxleTrain, find_axle_problem
from tbi.trains.toml_lines import TomlKeyLines

#: Version of the train-file layout written by :func:`train_to_toml` and accepted on read.
FORMAT_VERSION = 1

#: Gravity used to turn a car's ``mass_kg`` into axle loads unless the file sets
#: ``gravity_m_s2``; 9.81 m/s² is the value of the reference formulation (seed 002, Table 4).
DEFAULT_GRAVITY_M_S2 = 9.81

_TOP_KEYS = ("format_version", "name", "source", "notes", "rail_share", "gravity_m_s2",
             "positions_m", "loads_kn", "axle", "car", "provenance")
_AXLE_KEYS = ("position_m", "load_kn")
_CAR_KEYS = ("name", "count", "length_m", "axle_positions_m", "axle_loads_kn", "mass_kg")

_DECODE_LINE_RE = re.compile(r"at line (\d+)")


@dataclass(frozen=True)
class _Origin:
    """Where one axle was written: table, index, keys and field names for messages."""

    table: str
    index: int | None
    position_key: str
    load_key: str
    position_field: str
    load_field: str


class _Reader:
    """Validating reader of one parsed train document; every error names file/line/field."""

    def __init__(self, file: str, text: str) -> None:
        self.file = file
        self.lines = TomlKeyLines(text)

    def error(self, reason: str, *, key: str | None, field: str | None, table: str = "",
              index: int | None = None) -> TrainFileError:
        return TrainFileError(reason, file=self.file, line=self.lines.line(key, table, index),
                              field=field)

    def check_keys(self, mapping: dict, allowed: tuple[str, ...], *, table: str = "",
                   index: int | None = None, prefix: str = "") -> None:
        for key in mapping:
            if key not in allowed:
                raise self.error(f"unknown key (allowed: {', '.join(allowed)})", key=key,
                                 field=prefix + key, table=table, index=index)

    def number(self, value: object, *, key: str, field: str, table: str = "",
               index: int | None = None, positive: bool = False) -> float:
        # bool is an int subclass in Python, but `true` is never a valid number here.
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(f"must be a number, got {value!r}", key=key, field=field,
                             table=table, index=index)
        number = float(value)
        if not math.isfinite(number):
            raise self.error(f"must be a finite number, got {value!r}", key=key, field=field,
                             table=table, index=index)
        if positive and number <= 0.0:
            raise self.error(f"must be positive, got {value!r}", key=key, field=field,
                             table=table, index=index)
        return number

    def numbers(self, value: object, *, key: str, field: str, table: str = "",
                index: int | None = None, positive: bool = False) -> list[float]:
        if not isinstance(value, list) or not value:
            raise self.error(f"must be a non-empty array of numbers, got {value!r}", key=key,
                             field=field, table=table, index=index)
        return [self.number(item, key=key, field=f"{field}[{i}]", table=table, index=index,
                            positive=positive)
                for i, item in enumerate(value)]

    def text(self, value: object, *, key: str, field: str, non_empty: bool) -> str:
        if not isinstance(value, str) or (non_empty and not value.strip()):
            kind = "a non-empty string" if non_empty else "a string"
            raise self.error(f"must be {kind}, got {value!r}", key=key, field=field)
        return value

    def tables(self, value: object, *, key: str) -> list[dict]:
        if not isinstance(value, list) or not value or not all(isinstance(t, dict) for t in value):
            raise self.error(f"must be one or more [[{key}]] tables", key=key, field=key)
        return value


def _arrays_form(reader: _Reader, doc: dict) -> tuple[list[float], list[float], list[_Origin]]:
    """``positions_m = [...]`` and ``loads_kn = [...]`` at top level."""
    for key in ("positions_m", "loads_kn"):
        if key not in doc:
            raise reader.error("positions_m and loads_kn must be given together", key=None,
                               field=key)
    positions = reader.numbers(doc["positions_m"], key="positions_m", field="positions_m")
    loads_kn = reader.numbers(doc["loads_kn"], key="loads_kn", field="loads_kn", positive=True)
    if len(loads_kn) != len(positions):
        raise reader.error(f"has {len(loads_kn)} entries but positions_m has "
                           f"{len(positions)}: one load per axle is needed",
                           key="loads_kn", field="loads_kn")
    origins = [_Origin("", None, "positions_m", "loads_kn", f"positions_m[{i}]",
                       f"loads_kn[{i}]") for i in range(len(positions))]
    return positions, [1e3 * p for p in loads_kn], origins


def _axle_tables_form(reader: _Reader, doc: dict) -> tuple[list[float], list[float],
                                                              list[_Origin]]:
    """One ``[[axle]]`` table per axle with ``position_m`` and ``load_kn``."""
    positions, loads, origins = [], [], []
    for i, axle in enumerate(reader.tables(doc["axle"], key="axle")):
        prefix = f"axle[{i}]."
        reader.check_keys(axle, _AXLE_KEYS, table="axle", index=i, prefix=prefix)
        for key in _AXLE_KEYS:
            if key not in axle:
                raise reader.error("missing", key=None, field=prefix + key, table="axle",
                                   index=i)
        positions.append(reader.number(axle["position_m"], key="position_m",
                                       field=prefix + "position_m", table="axle", index=i))
        loads.append(1e3 * reader.number(axle["load_kn"], key="load_kn",
                                         field=prefix + "load_kn", table="axle", index=i,
                                         positive=True))
        origins.append(_Origin("axle", i, "position_m", "load_kn", prefix + "position_m",
                               prefix + "load_kn"))
    return positions, loads, origins


#: Most cars a train file may lay out (the longest freight trains have a few hundred).
MAX_CARS = 1000


def _car_tables_form(reader: _Reader, doc: dict, gravity_m_s2: float,
                     ) -> tuple[list[float], list[float], list[_Origin]]:
    """``[[car]]`` tables laid front to back, each repeated ``count`` times.

    A car occupies ``length_m`` (coupling to coupling); its axles sit at
    ``axle_positions_m`` from its front end. Loads are ``axle_loads_kn`` or, from the
    car's total mass, ``mass_kg * g / n_axles`` each (equal shares).
    """
    positions, loads, origins = [], [], []
    car_front_m = 0.0
    n_cars = 0
    for i, car in enumerate(reader.tables(doc["car"], key="car")):
        prefix = f"car[{i}]."
        where = {"table": "car", "index": i}
        reader.check_keys(car, _CAR_KEYS, prefix=prefix, **where)
        for key in ("length_m", "axle_positions_m"):
            if key not in car:
                raise reader.error("missing", key=None, field=prefix + key, **where)
        if car.get("name") is not None and not isinstance(car["name"], str):
            raise reader.error(f"must be a string, got {car['name']!r}", key="name",
                               field=prefix + "name", **where)
        count = car.get("count", 1)
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise reader.error(f"must be a whole number >= 1, got {count!r}", key="count",
                               field=prefix + "count", **where)
        n_cars += count
        if n_cars > MAX_CARS:
            raise reader.error(f"{count!r} cars make {n_cars} in the train, more than {MAX_CARS}",
                               key="count", field=prefix + "count", **where)
        length = reader.number(car["length_m"], key="length_m", field=prefix + "length_m",
                               positive=True, **where)
        in_car = reader.numbers(car["axle_positions_m"], key="axle_positions_m",
                                field=prefix + "axle_positions_m", **where)
        for a, offset in enumerate(in_car):
            if not 0.0 <= offset <= length:
                raise reader.error(f"{offset!r} lies outside the car (0 to length_m = "
                                   f"{length!r} from its front end)", key="axle_positions_m",
                                   field=f"{prefix}axle_positions_m[{a}]", **where)
        has_loads, has_mass = "axle_loads_kn" in car, "mass_kg" in car
        if has_loads == has_mass:
            raise reader.error("give exactly one of axle_loads_kn and mass_kg", key=None,
                               field=prefix + ("mass_kg" if has_mass else "axle_loads_kn"),
                               **where)
        if has_loads:
            car_loads_kn = reader.numbers(car["axle_loads_kn"], key="axle_loads_kn",
                                          field=prefix + "axle_loads_kn", positive=True,
                                          **where)
            if len(car_loads_kn) != len(in_car):
                raise reader.error(f"has {len(car_loads_kn)} entries but axle_positions_m "
                                   f"has {len(in_car)}", key="axle_loads_kn",
                                   field=prefix + "axle_loads_kn", **where)
            car_loads = [1e3 * p for p in car_loads_kn]
        else:
            mass = reader.number(car["mass_kg"], key="mass_kg", field=prefix + "mass_kg",
                                 positive=True, **where)
            car_loads = [mass * gravity_m_s2 / len(in_car)] * len(in_car)
        for _ in range(count):
            for a, (offset, load) in enumerate(zip(in_car, car_loads)):
                positions.append(car_front_m + offset)
                loads.append(load)
                origins.append(_Origin("car", i, "axle_positions_m",
                                       "axle_loads_kn" if has_loads else "mass_kg",
                                       f"{prefix}axle_positions_m[{a}]",
                                       f"{prefix}axle_loads_kn[{a}]" if has_loads
                                       else prefix + "mass_kg"))
            car_front_m += length
    return positions, loads, origins


def parse_train(text: str, *, file: str = "<string>") -> AxleTrain:
    """Read a train from the text of a train file.

    Parameters
    ----------
    text : str
        TOML text in the layout of docs/trains.md.
    file : str
        Name used in error messages.

    Returns
    -------
    AxleTrain
        Positions shifted so that the first axle is at 0; loads in N.

    Raises
    ------
    tbi.errors.TrainFileError
        Invalid TOML (with its line), unknown or missing keys, wrong types, non-finite
        or non-positive values, axles out of order, or inconsistent counts; the message
        names the file, the line of the key and the field (e.g. ``axle[2].load_kn``).
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        found = _DECODE_LINE_RE.search(str(exc))
        raise TrainFileError(f"not valid TOML ({exc})", file=file,
                             line=int(found.group(1)) if found else None) from exc
    reader = _Reader(file, text)
    reader.check_keys(doc, _TOP_KEYS)

    version = doc.get("format_version", FORMAT_VERSION)
    if isinstance(version, bool) or not isinstance(version, int) or version != FORMAT_VERSION:
        raise reader.error(f"this reader understands format_version {FORMAT_VERSION}, got "
                           f"{version!r}", key="format_version", field="format_version")
    if "name" not in doc:
        raise reader.error("missing: every train needs a name", key=None, field="name")
    name = reader.text(doc["name"], key="name", field="name", non_empty=True)
    source = reader.text(doc.get("source", f"train file {file}"), key="source",
                         field="source", non_empty=True)
    if "notes" in doc:
        reader.text(doc["notes"], key="notes", field="notes", non_empty=False)
    if "provenance" in doc and not isinstance(doc["provenance"], dict):
        raise reader.error("must be a table of free-form provenance data", key="provenance",
                           field="provenance")
    rail_share = EQUAL_RAIL_SHARE
    if "rail_share" in doc:
        rail_share = reader.number(doc["rail_share"], key="rail_share", field="rail_share")
        if not 0.0 <= rail_share <= 1.0:
            raise reader.error(f"must lie in [0, 1] (fraction on the left rail), got "
                               f"{rail_share!r}", key="rail_share", field="rail_share")
    gravity = DEFAULT_GRAVITY_M_S2
    if "gravity_m_s2" in doc:
        gravity = reader.number(doc["gravity_m_s2"], key="gravity_m_s2", field="gravity_m_s2",
                                positive=True)

    forms = [form for form, present in (
        ("positions_m/loads_kn", "positions_m" in doc or "loads_kn" in doc),
        ("[[axle]]", "axle" in doc), ("[[car]]", "car" in doc)) if present]
    if not forms:
        raise reader.error("no axles: give positions_m and loads_kn, [[axle]] tables or "
                           "[[car]] tables", key=None, field="axle")
    if len(forms) > 1:
        raise reader.error(f"axles are given in more than one way ({' and '.join(forms)}): "
                           "use exactly one", key=None, field=forms[1].strip("[]"))
    if forms[0] == "[[axle]]":
        positions, loads, origins = _axle_tables_form(reader, doc)
    elif forms[0] == "[[car]]":
        positions, loads, origins = _car_tables_form(reader, doc, gravity)
    else:
        positions, loads, origins = _arrays_form(reader, doc)

    positions_m = np.asarray(positions, dtype=np.float64)
    loads_n = np.asarray(loads, dtype=np.float64)
    problem = find_axle_problem(positions_m, loads_n)
    if problem is not None:
        # Per-value checks above already caught non-finite and non-positive entries;
        # what is left here is axle order, which names the offending axle.
        origin = origins[problem.index] if problem.index is not None else origins[0]
        is_load = problem.field == "axle_loads_n"
        raise reader.error(problem.reason, key=origin.load_key if is_load else origin.position_key,
                           field=origin.load_field if is_load else origin.position_field,
                           table=origin.table, index=origin.index)
    return AxleTrain(name=name, axle_positions_m=positions_m - positions_m[0],
                     axle_loads_n=loads_n, source=source, rail_share=rail_share)


def load_train(path: str | os.PathLike[str]) -> AxleTrain:
    """Read a train file (TOML, layout in docs/trains.md).

    Parameters
    ----------
    path : str or path-like
        The train file.

    Returns
    -------
    AxleTrain

    Raises
    ------
    tbi.errors.TrainFileError
        The file cannot be read or its content is invalid (file, line and field named).
    """
    file = os.fspath(path)
    try:
        raw = Path(file).read_bytes()
    except OSError as exc:
        raise TrainFileError(f"cannot read the file ({exc.strerror or exc})", file=file) from exc
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise TrainFileError(f"not UTF-8 text (byte {exc.start})", file=file, line=line) from exc
    return parse_train(text, file=file)


def _toml_string(value: str) -> str:
    """A TOML basic string: quotes, backslashes and control characters escaped."""
    out = []
    for char in value:
        if char in ('"', "\\"):
            out.append("\\" + char)
        elif ord(char) < 0x20 or ord(char) == 0x7F:
            out.append(f"\\u{ord(char):04X}")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


def _toml_floats(values: np.ndarray, per_line: int = 6) -> str:
    """A multi-line TOML array of floats; ``repr`` keeps every float exactly."""
    items = [repr(float(v)) for v in values]
    rows = [", ".join(items[i:i + per_line]) for i in range(0, len(items), per_line)]
    return "[\n    " + ",\n    ".join(rows) + ",\n]"


def train_to_toml(train: AxleTrain) -> str:
    """The text of a train file describing ``train`` (arrays form, loads in kN).

    Reading it back with :func:`parse_train` gives the same positions exactly and the
    same loads up to the N→kN→N conversion (at most one rounding each way).
    """
    return "\n".join([
        "# tbi train file (layout: docs/trains.md)",
        f"format_version = {FORMAT_VERSION}",
        f"name = {_toml_string(train.name)}",
        f"source = {_toml_string(train.source)}",
        f"rail_share = {train.rail_share!r}",
        "# distance of each axle behind the first axle [m]",
        f"positions_m = {_toml_floats(train.axle_positions_m)}",
        "# static axle loads [kN], acting downward",
        f"loads_kn = {_toml_floats(train.axle_loads_n / 1e3)}",
        "",
    ])


def save_train(train: AxleTrain, path: str | os.PathLike[str]) -> None:
    """Write ``train`` to ``path`` as a train file (UTF-8 TOML)."""
    Path(path).write_text(train_to_toml(train), encoding="utf-8")
