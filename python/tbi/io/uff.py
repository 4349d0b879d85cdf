"""Import and export modes as Universal File Format datasets 2411 (nodes) + 55 (modes), via pyuff.

Mapping (FORMATS.md §3):

* 2411 — node label → ``node_ids`` (pyuff returns labels as floats; cast to int), x y z →
  ``coords``. Export/displacement coordinate systems other than 0 (global) are refused.
* 55, analysis type 2 (normal mode), data type 2 (real), specific data type 8
  (displacement) — R7 ``mode_n``; R8 ``freq`` [Hz], ``modal_m`` (generalised mass of the
  stored vector, file units), ``modal_damp_vis`` (viscous damping ratio) → ``damping``;
  data characteristic 2 → ``ux uy uz`` (r1–r3), 3 → also ``rx ry rz`` (r4–r6), global axes.
  Vectors are always divided by √modal_m.
* 164 (units), if present, is checked against the ``units`` argument (its factors convert
  file units to SI by division: length factor 1000 means mm).

Pitfalls handled: pyuff writes 55 values with 6 significant digits (``E13.5`` as the format
prescribes), so a round trip keeps ~5e-6 relative accuracy; pyuff's own writer defaults
``modal_m`` to 0, which this reader rejects (``missing_modal_mass="assume-normalised"``
accepts it as 1); pyuff raises bare ``Exception``\\ s, which are turned into
:class:`~tbi.errors.ModeFileError` naming the dataset's line. UFF time is always seconds.
The PyPI package is ``pyuff`` (``uff`` is an unrelated placeholder).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Literal

import numpy as np

from tbi.errors import InputError, ModeFileError
from tbi.io._assembly import AxesSpec, RawModes, build_mode_data, match_nodes
from tbi.io._parsing import looks_numeric
from tbi.io.modedata import ModeData, NodeSet
from tbi.io.node_selection import NodeSelector
from tbi.io.units import UnitSystem, unit_system

__all__ = ["read_uff", "write_uff"]

log = logging.getLogger(__name__)

_TRANS = ("ux", "uy", "uz")
_ROTS = ("rx", "ry", "rz")
_SPEC_DATA = {0: "unknown", 8: "displacement", 11: "velocity", 12: "acceleration"}
# UFF 164 unit codes with an exact (length, force) meaning; everything else is written as 9
_UNIT_CODES = {"SI": 1, "in-lbf-s": 7, "ft-lbf-s": 2}


def _pyuff():
    try:
        import pyuff
    except ImportError as exc:  # pragma: no cover - pyuff is a test dependency
        raise ImportError("UFF import/export needs pyuff: pip install 'tbi[uff]'") from exc
    return pyuff


def read_uff(path: str | Path, *, units: str | UnitSystem,
             sets: Mapping[str, NodeSet | NodeSelector] | None = None,
             modes: Sequence[int] | None = None, axes: AxesSpec = "x,y,z",
             missing_modal_mass: Literal["error", "assume-normalised"] = "error") -> ModeData:
    """Read mass-normalised SI modes from UFF datasets 2411 and 55.

    Parameters
    ----------
    path : the ``.uff``/``.unv`` file.
    units : unit system of the numbers (length, and mass = force·s²/length); time must be s.
    sets, modes, axes : see :func:`tbi.io.abaqus.read_abaqus_dat`; mode numbers are 55's
        ``mode_n``.
    missing_modal_mass : a 55 with ``modal_m = 0`` (pyuff's default, "not given") raises
        unless ``"assume-normalised"`` is passed, which takes the vector as mass-normalised.

    Raises
    ------
    ModeFileError
        Naming file, line and field for an unparsable dataset, no 2411 or no normal-mode 55,
        a non-displacement or complex 55, a non-positive frequency or modal mass, non-finite
        values, nodes of a 55 without coordinates, 55s with different node lists, a 164
        unit system that contradicts ``units``.
    """
    pyuff = _pyuff()
    file = str(path)
    usys = _checked_units(units, file)
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise ModeFileError(f"cannot read file: {exc.strerror or exc}", file=file) from exc
    uff = pyuff.UFF(file)
    try:
        types = [int(t) for t in uff.get_set_types()]
    except Exception as exc:  # pyuff raises bare Exception
        raise ModeFileError(f"not a readable UFF file ({exc})", file=file, field="dataset") from exc
    starts = _dataset_lines(uff, data)

    node_ids: np.ndarray | None = None
    node_xyz: np.ndarray | None = None
    node_line = None
    mode_sets: list[tuple[dict, int | None]] = []
    for k, t in enumerate(types):
        if t not in (164, 2411, 15, 55):
            continue
        line = starts[k] if starts else None
        try:
            dset = uff.read_sets(k)
        except Exception as exc:
            bad = _first_bad_line(data, starts, k)
            raise ModeFileError(f"dataset {t} cannot be parsed ({exc})", file=file,
                                line=bad or line, field=f"dataset {t}") from exc
        if t == 164:
            _check_164(dset, usys, file, line)
        elif t == 15:
            raise ModeFileError("dataset 15 (single-precision nodes) is not supported; write 2411",
                                file=file, line=line, field="dataset 15")
        elif t == 2411:
            ids, xyz = _nodes_2411(dset, file, line)
            if node_ids is None or node_xyz is None:
                node_ids, node_xyz, node_line = ids, xyz, line
            else:
                node_ids = np.concatenate([node_ids, ids])
                node_xyz = np.vstack([node_xyz, xyz])
        else:
            if int(dset.get("analysis_type", -1)) != 2:
                log.warning("%s line %s: dataset 55 with analysis type %s skipped (not a normal mode)",
                            file, line, dset.get("analysis_type"))
                continue
            mode_sets.append((dset, line))
    if node_ids is None or node_xyz is None:
        raise ModeFileError("no dataset 2411 (nodes)", file=file, field="dataset 2411")
    if len(np.unique(node_ids)) != node_ids.size:
        dup = node_ids[np.nonzero(np.bincount(np.unique(node_ids, return_inverse=True)[1]) > 1)[0][0]]
        raise ModeFileError(f"node {int(dup)} defined twice in dataset 2411", file=file, line=node_line,
                            field="dataset 2411")
    if not mode_sets:
        raise ModeFileError("no dataset 55 with normal modes (analysis type 2)", file=file,
                            field="dataset 55")

    mode_numbers: list[int] = []
    freqs: list[float] = []
    masses: list[float] = []
    damping: list[float] = []
    freq_lines: list[int | None] = []
    first_nodes: np.ndarray | None = None
    comps: tuple[str, ...] = ()
    values: list[np.ndarray] = []
    for dset, line in mode_sets:
        n, f, mgen, zeta, nodes, vals, cs = _mode_55(dset, file, line, missing_modal_mass)
        if n in mode_numbers:
            raise ModeFileError(f"mode {n} appears twice", file=file,
                                line=None if line is None else line + 8, field="mode_n")
        if first_nodes is None:
            first_nodes, comps = nodes, cs
        else:
            if not np.array_equal(np.sort(nodes), np.sort(first_nodes)):
                raise ModeFileError(f"mode {n} has other nodes than mode {mode_numbers[0]}", file=file,
                                    line=line, field="node_nums")
            if cs != comps:
                raise ModeFileError(f"mode {n} has data characteristic {len(cs)} DOF, mode "
                                    f"{mode_numbers[0]} {len(comps)}", file=file,
                                    line=None if line is None else line + 7,
                                    field="data_ch")
            order = {int(v): i for i, v in enumerate(nodes)}
            vals = vals[[order[int(v)] for v in first_nodes]]
        mode_numbers.append(n)
        freqs.append(f)
        masses.append(mgen)
        damping.append(zeta)
        freq_lines.append(None if line is None else line + 9)
        values.append(vals)

    assert first_nodes is not None
    # every 55 of pyuff's layout: node k's label at line start+10+2k
    line0 = mode_sets[0][1]
    rows = match_nodes(first_nodes, [None if line0 is None else line0 + 10 + 2 * k
                                     for k in range(first_nodes.size)], node_ids, file=file,
                       field="node_nums")
    stack = np.stack(values)  # (m, n, ndof)
    shapes = {c: stack[:, :, j] for j, c in enumerate(comps)}
    raw = RawModes(
        file=file, solver="UFF 2411+55", node_ids=first_nodes.astype(np.int64), coords=node_xyz[rows],
        mode_numbers=np.array(mode_numbers), frequencies=np.array(freqs), shapes=shapes,
        generalized_mass=np.array(masses), damping=np.array(damping) if any(damping) else None,
        frequency_lines=freq_lines, mass_lines=freq_lines, frequency_field="freq",
        mass_field="modal_m", note="re-normalised by 55's modal_m")
    # UFF frequencies are Hz whatever the units; _checked_units guarantees time_s == 1
    return build_mode_data(raw, units=usys, axes=axes, sets=sets, modes=modes)


def write_uff(path: str | Path, modes: ModeData, *, units: str | UnitSystem = "SI",
              missing: Literal["error", "zero"] = "error", overwrite: bool = False) -> None:
    """Write modes as UFF datasets 164 + 2411 + 55 (one per mode) to ``path``.

    Parameters
    ----------
    path : output file; an existing one raises ``FileExistsError`` unless ``overwrite=True``.
    modes : mass-normalised SI modes; written mass-normalised (``modal_m = 1``) in ``units``.
    units : unit system of the file; its 164 record says which.
    missing : 55 holds ux, uy, uz (and rx, ry, rz for 6-DOF data); components absent from
        ``modes`` raise unless ``"zero"``, which writes zeros for them.

    Notes
    -----
    Values are written by pyuff with 6 significant digits (UFF's ``E13.5``).
    """
    if Path(path).exists() and not overwrite:
        raise FileExistsError(f"{path}: exists; pass overwrite=True to replace it")
    pyuff = _pyuff()
    usys = _checked_units(units, str(path))
    modes.validate()
    rot_present = [c for c in _ROTS if c in modes.shapes]
    comps = _TRANS + (_ROTS if rot_present else ())
    absent = [c for c in comps if c not in modes.shapes]
    if absent and missing != "zero":
        raise ValueError(f"write_uff: components {absent} are not in the modes; UFF 55 stores "
                         f"{' '.join(comps)} - pass missing='zero' to write zeros")
    t_scale = 1.0 / usys.translation_to_si
    r_scale = 1.0 / usys.rotation_to_si
    ids = np.asarray(modes.node_ids, dtype=int)
    datasets = [pyuff.prepare_164(
        units_code=_UNIT_CODES.get(usys.name, 9), units_description=usys.name[:20], temp_mode=1,
        length=1.0 / usys.length_m, force=1.0 / usys.force_n, temp=1.0, temp_offset=273.15)]
    xyz = modes.coords / usys.length_m
    datasets.append(pyuff.prepare_2411(
        node_nums=ids, def_cs=np.zeros(ids.size, dtype=int), disp_cs=np.zeros(ids.size, dtype=int),
        color=np.ones(ids.size, dtype=int), x=xyz[:, 0], y=xyz[:, 1], z=xyz[:, 2]))
    zeros = np.zeros(ids.size)
    for j in range(modes.n_modes):
        r = {}
        for k, c in enumerate(comps):
            scale = t_scale if c in _TRANS else r_scale
            r[f"r{k + 1}"] = modes.shapes[c][j] * scale if c in modes.shapes else zeros
        zeta = 0.0 if modes.damping is None else float(modes.damping[j])
        datasets.append(pyuff.prepare_55(
            id1=f"Mode {j + 1}", id2=(modes.source or "tbi")[:80], id3="NONE", id4="NONE", id5="NONE",
            model_type=1, analysis_type=2, data_ch=3 if rot_present else 2, spec_data_type=8,
            data_type=2, load_case=1, mode_n=j + 1, freq=float(modes.frequencies_hz[j]), modal_m=1.0,
            modal_damp_vis=zeta, modal_damp_his=0.0, node_nums=ids, **r))
    Path(path).unlink(missing_ok=True)
    pyuff.UFF(str(path)).write_sets(datasets, mode="add")


# --------------------------------------------------------------------------------------------

def _checked_units(units: str | UnitSystem, file: str) -> UnitSystem:
    try:
        usys = unit_system(units)
    except ValueError as exc:
        raise InputError(str(exc), file=file, field="units") from exc
    if not math.isclose(usys.time_s, 1.0):
        raise InputError(f"UFF files use seconds; unit system {usys.name} has a time unit of "
                         f"{usys.time_s} s", file=file, field="units")
    return usys


def _dataset_lines(uff, data: bytes) -> list[int] | None:
    """1-based line of each dataset's opening ``-1`` (pyuff keeps byte offsets privately)."""
    blocks = getattr(uff, "_block_ind", None)
    if blocks is None or len(blocks) == 0:
        return None
    return [data.count(b"\n", 0, int(start)) + 1 for start, _ in blocks]


def _first_bad_line(data: bytes, starts: list[int] | None, k: int) -> int | None:
    """Line of the first non-numeric token in a dataset body (after its 2 delimiter lines)."""
    if not starts:
        return None
    lines = data.decode("latin-1").splitlines()
    first = starts[k] - 1
    end = starts[k + 1] - 1 if k + 1 < len(starts) else len(lines)
    kind = lines[first + 1].strip()
    header = {"55": 7, "164": 3}.get(kind, 2)  # skip the free-text id lines
    for i in range(first + header, end):
        if lines[i].strip() == "-1":
            break
        if any(not looks_numeric(tok) for tok in lines[i].split()):
            return i + 1
    return None


def _check_164(dset: dict, usys: UnitSystem, file: str, line: int | None) -> None:
    for key in ("length", "force"):
        factor = float(dset[key])
        if not (math.isfinite(factor) and factor > 0.0):
            raise ModeFileError(f"dataset 164 {key} factor {factor:g} must be finite and positive", file=file,
                                line=None if line is None else line + 3, field=f"164 {key}")
    length_m = 1.0 / float(dset["length"])
    force_n = 1.0 / float(dset["force"])
    if not math.isclose(length_m, usys.length_m, rel_tol=1e-6):
        raise ModeFileError(f"dataset 164 says 1 length unit = {length_m:g} m but units={usys.name!r} "
                            f"has {usys.length_m:g} m", file=file, line=None if line is None else line + 3,
                            field="164 length")
    if not math.isclose(force_n, usys.force_n, rel_tol=1e-6):
        raise ModeFileError(f"dataset 164 says 1 force unit = {force_n:g} N but units={usys.name!r} "
                            f"has {usys.force_n:g} N", file=file, line=None if line is None else line + 3,
                            field="164 force")


def _labels(values, file: str, line: int | None, field: str) -> np.ndarray:
    """Node labels from pyuff's floats: whole numbers in the int64 range, or a ModeFileError."""
    labels = np.asarray(values, dtype=float).ravel()
    ok = np.isfinite(labels) & (labels == np.round(labels)) & (np.abs(labels) < 2.0**63)
    if not np.all(ok):
        k = int(np.nonzero(~ok)[0][0])
        raise ModeFileError(f"node label {labels[k]!r} is not a 64-bit integer", file=file, line=line, field=field)
    return labels.astype(np.int64)


def _same_lengths(dset: dict, keys: list[str], file: str, line: int | None, what: str) -> None:
    """Refuses per-node columns of unequal length (a node record cut short)."""
    lengths = {k: np.asarray(dset[k]).size for k in keys}
    if len(set(lengths.values())) > 1:
        detail = ", ".join(f"{k} {n}" for k, n in lengths.items())
        raise ModeFileError(f"{what}: the node records are incomplete (values per column: {detail}); the file "
                            "is truncated or a record is cut short", file=file, line=line, field=what)


def _nodes_2411(dset: dict, file: str, line: int | None) -> tuple[np.ndarray, np.ndarray]:
    _same_lengths(dset, ["node_nums", "x", "y", "z", "def_cs", "disp_cs"], file, line, "2411")
    ids = _labels(dset["node_nums"], file, line, "node_nums")  # pyuff returns labels as floats
    xyz = np.column_stack([dset["x"], dset["y"], dset["z"]]).astype(float)
    for key in ("def_cs", "disp_cs"):
        cs = np.asarray(dset[key], dtype=float)
        if np.any(cs != 0):
            k = int(np.nonzero(cs != 0)[0][0])
            raise ModeFileError(f"node {ids[k]} uses coordinate system {cs[k]:g}; only the global "
                                "system (0) is supported", file=file,
                                line=None if line is None else line + 2 + 2 * k, field=key)
    bad = np.nonzero(~np.all(np.isfinite(xyz), axis=1))[0]
    if bad.size:
        k = int(bad[0])
        raise ModeFileError(f"node {ids[k]}: non-finite coordinate", file=file,
                            line=None if line is None else line + 3 + 2 * k, field="x y z")
    return ids, xyz


def _mode_55(dset: dict, file: str, line: int | None, missing_modal_mass: str):
    """Checked fields of one normal-mode 55: (mode_n, freq, modal_m, ζ, nodes, values, comps)."""
    at = (lambda off: None if line is None else line + off)
    spec = int(dset["spec_data_type"])
    if spec != 8:
        raise ModeFileError(f"specific data type {spec} ({_SPEC_DATA.get(spec, 'other')}); mode shapes "
                            "must be displacements (8)", file=file, line=at(7), field="spec_data_type")
    if int(dset["data_type"]) != 2:
        raise ModeFileError(f"data type {int(dset['data_type'])}: complex modes are not supported",
                            file=file, line=at(7), field="data_type")
    data_ch = int(dset["data_ch"])
    comps: tuple[str, ...]
    if data_ch == 2:
        comps = _TRANS
    elif data_ch == 3:
        comps = _TRANS + _ROTS
    else:
        raise ModeFileError(f"data characteristic {data_ch}; expected 2 (3 DOF translation) or "
                            "3 (6 DOF)", file=file, line=at(7), field="data_ch")
    n = int(dset["mode_n"])
    f = float(dset["freq"])
    mgen = float(dset["modal_m"])
    if mgen == 0.0 and missing_modal_mass == "assume-normalised":
        mgen = 1.0
    elif mgen == 0.0:
        raise ModeFileError(f"mode {n}: modal mass 0 (not given?); pass missing_modal_mass="
                            "'assume-normalised' if the vectors are mass-normalised", file=file,
                            line=at(9), field="modal_m")
    if not math.isfinite(f):
        raise ModeFileError(f"mode {n}: non-finite frequency", file=file, line=at(9), field="freq")
    if not math.isfinite(mgen):
        raise ModeFileError(f"mode {n}: non-finite modal mass", file=file, line=at(9), field="modal_m")
    zeta = float(dset.get("modal_damp_vis", 0.0))
    if not (math.isfinite(zeta) and zeta >= 0.0):
        raise ModeFileError(f"mode {n}: viscous damping ratio {zeta:g} must be finite and >= 0",
                            file=file, line=at(9), field="modal_damp_vis")
    if float(dset.get("modal_damp_his", 0.0)) != 0.0:
        log.warning("%s: mode %d hysteretic damping %g ignored (only the viscous ratio is used)",
                    file, n, float(dset["modal_damp_his"]))
    _same_lengths(dset, ["node_nums"] + [f"r{k + 1}" for k in range(len(comps))], file, line, f"55 mode {n}")
    nodes = _labels(dset["node_nums"], file, line, "node_nums")
    vals = np.column_stack([np.asarray(dset[f"r{k + 1}"], dtype=float) for k in range(len(comps))])
    bad = np.nonzero(~np.all(np.isfinite(vals), axis=1))[0]
    if bad.size:
        k = int(bad[0])
        j = int(np.nonzero(~np.isfinite(vals[k]))[0][0])
        raise ModeFileError(f"mode {n}, node {int(nodes[k])}: non-finite value", file=file,
                            line=at(11 + 2 * k), field=f"r{j + 1}")
    if len(np.unique(nodes)) != nodes.size:
        raise ModeFileError(f"mode {n}: a node is listed twice", file=file, line=line, field="node_nums")
    return n, f, mgen, zeta, nodes, vals, comps
