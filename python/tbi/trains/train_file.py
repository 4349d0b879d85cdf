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

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._files.toml import Place, TomlFile, dumps
from ..errors import TrainFileError
from .axle_train import EQUAL_RAIL_SHARE, AxleTrain, find_axle_problem

#: Version of the train-file layout written by :func:`train_to_toml` and accepted on read.
FORMAT_VERSION = 1

#: Gravity used to turn a car's ``mass_kg`` into axle loads unless the file sets
#: ``gravity_m_s2``; 9.81 m/s² is the value of the reference formulation (seed 002, Table 4).
DEFAULT_GRAVITY_M_S2 = 9.81

_TOP_KEYS = ("format_version", "name", "source", "notes", "rail_share", "gravity_m_s2",
             "positions_m", "loads_kn", "axle", "car", "provenance")
_AXLE_KEYS = ("position_m", "load_kn")
_CAR_KEYS = ("name", "count", "length_m", "axle_positions_m", "axle_loads_kn", "mass_kg")


@dataclass(frozen=True)
class _Origin:
    """Where one axle was written: table, index, keys and field names for messages."""

    table: str
    index: int | None
    position_key: str
    load_key: str
    position_field: str
    load_field: str


def _arrays_form(reader: TomlFile, doc: dict) -> tuple[list[float], list[float], list[_Origin]]:
    """``positions_m = [...]`` and ``loads_kn = [...]`` at top level."""
    for key in ("positions_m", "loads_kn"):
        if key not in doc:
            raise reader.error("positions_m and loads_kn must be given together", key=None,
                               field=key)
    positions = reader.numbers(doc["positions_m"], non_empty=True, key="positions_m", field="positions_m")
    loads_kn = reader.numbers(doc["loads_kn"], non_empty=True, key="loads_kn", field="loads_kn", positive=True)
    if len(loads_kn) != len(positions):
        raise reader.error(f"has {len(loads_kn)} entries but positions_m has "
                           f"{len(positions)}: one load per axle is needed",
                           key="loads_kn", field="loads_kn")
    origins = [_Origin("", None, "positions_m", "loads_kn", f"positions_m[{i}]",
                       f"loads_kn[{i}]") for i in range(len(positions))]
    return positions, [1e3 * p for p in loads_kn], origins


def _axle_tables_form(reader: TomlFile, doc: dict) -> tuple[list[float], list[float],
                                                              list[_Origin]]:
    """One ``[[axle]]`` table per axle with ``position_m`` and ``load_kn``."""
    positions, loads, origins = [], [], []
    for i, axle in enumerate(reader.tables(doc, "axle", non_empty=True)):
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


def _car_tables_form(reader: TomlFile, doc: dict, gravity_m_s2: float,
                     ) -> tuple[list[float], list[float], list[_Origin]]:
    """``[[car]]`` tables laid front to back, each repeated ``count`` times.

    A car occupies ``length_m`` (coupling to coupling); its axles sit at
    ``axle_positions_m`` from its front end. Loads are ``axle_loads_kn`` or, from the
    car's total mass, ``mass_kg * g / n_axles`` each (equal shares).
    """
    positions, loads, origins = [], [], []
    car_front_m = 0.0
    n_cars = 0
    for i, car in enumerate(reader.tables(doc, "car", non_empty=True)):
        prefix = f"car[{i}]."
        where: Place = {"table": "car", "index": i}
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
        in_car = reader.numbers(car["axle_positions_m"], non_empty=True, key="axle_positions_m",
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
            car_loads_kn = reader.numbers(car["axle_loads_kn"], non_empty=True, key="axle_loads_kn",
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
    return _train(TomlFile.from_text(text, file=file, error_type=TrainFileError))


def _train(reader: TomlFile) -> AxleTrain:
    doc, file = reader.data, reader.file
    reader.check_keys(doc, _TOP_KEYS)

    version = doc.get("format_version", FORMAT_VERSION)
    if isinstance(version, bool) or not isinstance(version, int) or version != FORMAT_VERSION:
        raise reader.error(f"this reader understands format_version {FORMAT_VERSION}, got "
                           f"{version!r}", key="format_version", field="format_version")
    if "name" not in doc:
        raise reader.error("missing: every train needs a name", key=None, field="name")
    name = reader.string(doc["name"], key="name", field="name", non_empty=True)
    source = reader.string(doc.get("source", f"train file {file}"), key="source",
                           field="source", non_empty=True)
    if "notes" in doc:
        reader.string(doc["notes"], key="notes", field="notes", non_empty=False)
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
    return _train(TomlFile(os.fspath(path), TrainFileError))


def train_to_toml(train: AxleTrain) -> str:
    """The text of a train file describing ``train`` (arrays form, loads in kN).

    Reading it back with :func:`parse_train` gives the same positions exactly and the
    same loads up to the N→kN→N conversion (at most one rounding each way).
    """
    doc = {"format_version": FORMAT_VERSION, "name": train.name, "source": train.source,
           "rail_share": float(train.rail_share),
           "positions_m": [float(x) for x in train.axle_positions_m],
           "loads_kn": [float(p) / 1e3 for p in train.axle_loads_n]}
    return dumps(doc, comment="tbi train file (layout: docs/trains.md)\n"
                              "positions_m: distance of each axle behind the first axle [m]\n"
                              "loads_kn: static axle loads [kN], acting downward")


def save_train(train: AxleTrain, path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write ``train`` to ``path`` as a train file (UTF-8 TOML); an existing file raises
    ``FileExistsError`` unless ``overwrite=True``."""
    target = Path(path)
    if target.exists() and not overwrite:
        raise FileExistsError(f"{target}: exists; pass overwrite=True to replace it")
    target.write_text(train_to_toml(train), encoding="utf-8")
