"""Measured channels in a Universal File (UFF dataset 58 / 58b), read and written with pyuff.

Dataset 58 carries one function per record — here a time history (function type 1) — but
neither the sensor position nor the train, so a UFF data file is always described by a TOML
sidecar (docs/measurements.md): a sidecar sensor matches the record whose response entity name
(``rsp_ent_name``) or first id line (``id1``) equals its ``column`` (default: its id).

Pitfalls handled (research/FORMATS.md §3.3): the abscissa increment is stored with six
significant digits, so the sidecar's ``fs_hz`` is authoritative and the record's Δt is only
checked against it (relative 1e-5); ``prepare_58`` has no defaults, so every field is given;
pyuff writes NaN as 0.0 (tried, pyuff 2.5.8), so channels with missing samples are refused.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import InputError

#: Relative agreement required between the record's Δt and 1/fs_hz (6 significant digits).
DT_TOLERANCE = 1e-5
#: UFF "specific data type" codes of the ordinate (dataset 58, record 9).
SPEC_DATA_TYPE = {"acceleration": 12, "velocity": 11, "displacement": 8, "strain": 3}
#: Response direction codes: +X/+Y/+Z = 1/2/3, negative for the opposite sense.
DIRECTION_CODE = {"+X": 1, "+Y": 2, "+Z": 3, "-X": -1, "-Y": -2, "-Z": -3}


def _import_pyuff():
    try:
        import pyuff
    except ImportError:  # pragma: no cover - pyuff is a test dependency
        raise InputError("reading UFF files needs the optional dependency pyuff (pip install pyuff)") from None
    return pyuff


def read_uff_channels(path: str | Path, columns: Sequence[str], fs_hz: float) -> np.ndarray:
    """The time histories named ``columns`` from a UFF file, (n_samples, len(columns)).

    Raises :class:`InputError` naming the file and dataset if a channel is missing, is not a
    time history, or disagrees with ``fs_hz`` or the other channels' length.
    """
    pyuff = _import_pyuff()
    path = Path(path)
    if not path.exists():
        raise InputError("data file not found", file=str(path))
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as e:  # pyuff raises bare Exceptions on malformed files
        raise InputError(f"not a readable UFF file ({e})", file=str(path)) from None
    if isinstance(sets, dict):
        sets = [sets]
    records = {}
    for i, s in enumerate(sets):
        if s.get("type") != 58:
            continue
        for key in ("rsp_ent_name", "id1"):
            name = str(s.get(key, "")).strip()
            if name and name not in records:
                records[name] = (i, s)
    out = []
    for c in columns:
        if c not in records:
            raise InputError(f"no dataset 58 with response name or id1 {c!r} (found: {', '.join(sorted(records)) or 'none'})",
                             file=str(path), field=c)
        i, s = records[c]
        # pyuff leaves out the fields of a record it could not parse.
        lacking = [k for k in ("abscissa_inc", "data") if k not in s]
        if lacking:
            raise InputError(f"dataset #{i} ({c}) is incomplete: no {', '.join(lacking)}", file=str(path),
                             field=f"dataset {i}.{lacking[0]}")
        if s.get("func_type", 1) != 1:
            raise InputError(f"dataset #{i} ({c}) is function type {s.get('func_type')}, not a time history (1)",
                             file=str(path), field=f"dataset {i}.func_type")
        dt = float(s["abscissa_inc"])
        if abs(dt * fs_hz - 1.0) > DT_TOLERANCE:
            raise InputError(f"dataset #{i} ({c}): abscissa increment {dt!r} s does not match fs_hz = {fs_hz:g} Hz",
                             file=str(path), field=f"dataset {i}.abscissa_inc")
        y = np.asarray(s["data"])
        if np.iscomplexobj(y):
            raise InputError(f"dataset #{i} ({c}) holds complex data, expected a real time history",
                             file=str(path), field=f"dataset {i}.data")
        out.append(np.asarray(y, dtype=float))
    n = {len(y) for y in out}
    if len(n) > 1:
        raise InputError(f"channels have different lengths {sorted(n)}", file=str(path))
    return np.column_stack(out)


def write_uff_channels(path: str | Path, columns: Sequence[str], data: np.ndarray, fs_hz: float, *,
                       quantities: Sequence[str], units: Sequence[str], directions: Sequence[str],
                       nodes: Sequence[int | None] | None = None, title: str = "tbi passage",
                       binary: bool = True, overwrite: bool = False) -> Path:
    """Write each column of ``data`` as one dataset 58 (binary 58b by default).

    UFF 58 has no missing-value convention and pyuff writes NaN as 0.0, so data with missing
    samples are refused (write CSV or HDF5 instead).
    """
    pyuff = _import_pyuff()
    path = Path(path)
    bad = [columns[j] for j in range(data.shape[1]) if not np.all(np.isfinite(data[:, j]))]
    if bad:
        raise ValueError(f"{path}: channels {bad} have missing samples (NaN); UFF 58 cannot store them "
                         "(pyuff would write 0.0) — use the CSV or HDF5 layout")
    if path.exists():
        if not overwrite:
            raise FileExistsError(f"{path}: exists; pass overwrite=True to replace it")
        path.unlink()
    nodes = nodes or [None] * len(columns)
    records = []
    for j, name in enumerate(columns):
        y = np.asarray(data[:, j], dtype=float)
        records.append(pyuff.prepare_58(
            binary=int(binary), id1=name, id2=title, id3="NONE", id4="NONE", id5="NONE",
            func_type=1, ver_num=0, load_case_id=0, rsp_ent_name=name, rsp_node=int(nodes[j] or j + 1),
            rsp_dir=DIRECTION_CODE.get(directions[j].upper(), 0), ref_ent_name="NONE", ref_node=0, ref_dir=0,
            ord_data_type=4, num_pts=y.size, abscissa_spacing=1, abscissa_min=0.0, abscissa_inc=1.0 / fs_hz,
            z_axis_value=0.0, abscissa_spec_data_type=17, abscissa_len_unit_exp=0, abscissa_force_unit_exp=0,
            abscissa_temp_unit_exp=0, abscissa_axis_units_lab="s",
            ordinate_spec_data_type=SPEC_DATA_TYPE.get(quantities[j], 0), ordinate_len_unit_exp=1,
            ordinate_force_unit_exp=0, ordinate_temp_unit_exp=0, ordinate_axis_units_lab=units[j],
            orddenom_spec_data_type=13, orddenom_len_unit_exp=0, orddenom_force_unit_exp=0,
            orddenom_temp_unit_exp=0, orddenom_axis_units_lab="NONE", z_axis_spec_data_type=0,
            z_axis_len_unit_exp=0, z_axis_force_unit_exp=0, z_axis_temp_unit_exp=0, z_axis_axis_units_lab="NONE",
            data=y, x=np.arange(y.size) / fs_hz))
    pyuff.UFF(str(path)).write_sets(records, mode="add")
    return path
