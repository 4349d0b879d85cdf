"""From modes as a file states them to a :class:`~tbi.io.modedata.ModeData` in tbi conventions.

Every importer parses its format into :class:`RawModes` (file units, file normalisation,
file axes, with the line of each frequency and generalised-mass entry) and calls
:func:`build_mode_data`, which in this order

1. keeps the requested modes,
2. checks frequencies (finite, > 0) and generalised masses (finite, > 0),
3. mass-normalises, φ ← φ / √m_gen (m_gen = φᵀ M φ of the vectors as stored, file units),
4. converts to SI (factors from :mod:`tbi.io.units`),
5. maps the file's axes onto tbi's (x along the track, y transverse, z up),
6. resolves the node sets (user rules and explicit lists, and sets read from the file).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from tbi.errors import InputError, ModeFileError
from tbi.io.modedata import COMPONENTS, ModeData, NodeSet
from tbi.io.node_selection import NodeSelector, resolve_set
from tbi.io.units import UnitSystem, unit_system

log = logging.getLogger(__name__)

TRANSLATIONS = ("ux", "uy", "uz")
ROTATIONS = ("rx", "ry", "rz")
AxesSpec = str | Sequence[str]


@dataclass
class RawModes:
    """Modes as read from a file, before any conversion.

    Attributes
    ----------
    file : path of the file the modes come from (used in messages).
    solver : short description of the format, e.g. ``"ABAQUS .dat"``.
    node_ids : (n,) int64 ids of the nodes that have shapes.
    coords : (n, 3) coordinates in file length units and file axes.
    mode_numbers : (m,) int mode numbers as the file numbers them.
    frequencies : (m,) cycles per file time unit.
    shapes : component -> (m, n) values in file units (translations in length per unit
        of the stored vector, rotations in rad per unit of the stored vector).
    generalized_mass : (m,) φᵀ M φ of the stored vectors in file mass units, or None if the
        stored vectors are mass-normalised by assumption (documented per format).
    damping : (m,) modal damping ratios, or None.
    frequency_lines, mass_lines : 1-based line of each mode's frequency / generalised-mass
        entry (None where unknown), for error messages.
    frequency_field, mass_field : names of those fields in the file, for error messages.
    file_sets : node sets defined by the file itself (e.g. an input deck's ``*NSET``).
    note : how the normalisation was established, recorded in ``ModeData.source``.
    frequency_file : file that ``frequency_lines`` refer to, if not ``file``.
    """

    file: str
    solver: str
    node_ids: np.ndarray
    coords: np.ndarray
    mode_numbers: np.ndarray
    frequencies: np.ndarray
    shapes: dict[str, np.ndarray]
    generalized_mass: np.ndarray | None = None
    damping: np.ndarray | None = None
    frequency_lines: Sequence[int | None] | None = None
    mass_lines: Sequence[int | None] | None = None
    frequency_field: str = "frequency"
    mass_field: str = "generalized mass"
    file_sets: dict[str, NodeSet] = field(default_factory=dict)
    note: str = ""
    frequency_file: str | None = None


def axis_map(axes: AxesSpec) -> list[tuple[int, float]]:
    """Parse an axis mapping: for each tbi axis x, y, z, the file axis and sign it comes from.

    ``axes="x,y,z"`` is the identity; ``"x,-z,y"`` reads a model whose vertical is +y
    (tbi y = −file z, tbi z = file y). Only proper rotations (determinant +1) are accepted,
    because rotation components transform like the translations only then.

    Returns
    -------
    list of 3 ``(file_axis_index, sign)`` pairs.
    """
    if isinstance(axes, str):
        tokens = [t for t in axes.replace(",", " ").split() if t]
        if len(tokens) == 1 and len(tokens[0]) in (3, 4, 5, 6):
            # compact form "xyz" / "x-zy"
            compact, tokens, sign = tokens[0], [], ""
            for ch in compact:
                if ch in "+-":
                    sign = ch
                else:
                    tokens.append(sign + ch)
                    sign = ""
    else:
        tokens = list(axes)
    if len(tokens) != 3:
        raise ValueError(f"axes: expected three signed axis names such as 'x,-z,y', got {axes!r}")
    pairs: list[tuple[int, float]] = []
    for tok in tokens:
        tok = tok.strip().lower()
        factor = -1.0 if tok.startswith("-") else 1.0
        letter = tok.lstrip("+-")
        if letter not in ("x", "y", "z"):
            raise ValueError(f"axes: {tok!r} is not one of x, y, z (optionally signed)")
        pairs.append(("xyz".index(letter), factor))
    matrix = np.zeros((3, 3))
    for row, (col, factor) in enumerate(pairs):
        matrix[row, col] = factor
    if sorted(c for c, _ in pairs) != [0, 1, 2] or not np.isclose(np.linalg.det(matrix), 1.0):
        raise ValueError(f"axes: {axes!r} is not a proper rotation of x, y, z "
                         "(each axis once, determinant +1)")
    return pairs


def build_mode_data(raw: RawModes, *, units: str | UnitSystem, axes: AxesSpec = "x,y,z",
                    sets: Mapping[str, NodeSet | NodeSelector] | None = None,
                    modes: Sequence[int] | None = None) -> ModeData:
    """Convert :class:`RawModes` to a validated, mass-normalised SI :class:`ModeData`.

    Parameters
    ----------
    raw : the parsed file.
    units : unit system of the file (name or :class:`~tbi.io.units.UnitSystem`).
    axes : how the file's axes map onto tbi's, see :func:`axis_map`.
    sets : user node sets: explicit :class:`NodeSet` lists or :class:`NodeSelector` rules,
        evaluated on SI coordinates in tbi axes. They override file sets of the same name.
    modes : mode numbers (as numbered in the file) to keep, in that order; None = all.

    Raises
    ------
    ModeFileError
        For a non-positive frequency or generalised mass (naming file, line and field), a
        requested mode that the file lacks, or arrays that fail ``ModeData.validate``.
    InputError
        For a node set that cannot be resolved, or bad ``units``/``axes`` arguments.
    """
    try:
        usys = unit_system(units)
        pairs = axis_map(axes)
    except ValueError as exc:
        raise InputError(str(exc), file=raw.file) from exc

    mode_numbers = np.asarray(raw.mode_numbers, dtype=np.int64)
    position = {int(k): i for i, k in enumerate(mode_numbers)}
    if modes is None:
        keep = list(range(mode_numbers.size))
    else:
        keep = []
        for k in modes:
            if int(k) not in position:
                raise ModeFileError(
                    f"mode {int(k)} was requested but the file has modes "
                    f"{_ranges(mode_numbers)}", file=raw.file, field="modes")
            keep.append(position[int(k)])
    if not keep:
        raise ModeFileError("no modes to import", file=raw.file, field="modes")

    def line_of(lines: Sequence[int | None] | None, i: int) -> int | None:
        return None if lines is None else lines[i]

    freq = np.asarray(raw.frequencies, dtype=float)[keep]
    for j, i in enumerate(keep):
        if not (np.isfinite(freq[j]) and freq[j] > 0.0):
            raise ModeFileError(
                f"mode {int(mode_numbers[i])}: frequency {float(freq[j]):g} is not positive "
                "(a rigid-body or mechanism mode? select modes with modes=[...])",
                file=raw.frequency_file or raw.file, line=line_of(raw.frequency_lines, i),
                field=raw.frequency_field)

    shapes = {c: np.asarray(a, dtype=float)[keep, :] for c, a in raw.shapes.items()}
    if raw.generalized_mass is not None:
        mgen = np.asarray(raw.generalized_mass, dtype=float)[keep]
        for j, i in enumerate(keep):
            if not (np.isfinite(mgen[j]) and mgen[j] > 0.0):
                raise ModeFileError(
                    f"mode {int(mode_numbers[i])}: generalised mass {float(mgen[j]):g} must be > 0",
                    file=raw.file, line=line_of(raw.mass_lines, i), field=raw.mass_field)
        scale = 1.0 / np.sqrt(mgen)
        shapes = {c: a * scale[:, None] for c, a in shapes.items()}

    coords_file = np.asarray(raw.coords, dtype=float) * usys.length_m
    coords = np.empty_like(coords_file)
    converted: dict[str, np.ndarray] = {}
    for row, (col, sign) in enumerate(pairs):
        coords[:, row] = sign * coords_file[:, col]
        for group, factor in ((TRANSLATIONS, usys.translation_to_si), (ROTATIONS, usys.rotation_to_si)):
            source = group[col]
            if source in shapes:
                converted[group[row]] = sign * factor * shapes[source]
    converted = {c: converted[c] for c in COMPONENTS if c in converted}
    if "uz" not in converted:
        raise ModeFileError("the file gives no vertical displacement (uz after the axis mapping "
                            f"{axes!r}); components present: {sorted(shapes)}", file=raw.file,
                            field="shapes")

    node_ids = np.asarray(raw.node_ids, dtype=np.int64)
    resolved: dict[str, NodeSet] = {}
    try:
        for name, fset in raw.file_sets.items():
            if sets and name in sets:
                continue
            if fset.kind == "rail":
                fset = _rail_by_x(name, fset, node_ids, coords)
            resolved[name] = resolve_set(name, fset, node_ids, coords)
        for name, spec in (sets or {}).items():
            resolved[name] = resolve_set(name, spec, node_ids, coords)
    except ValueError as exc:
        raise InputError(str(exc), file=raw.file) from exc

    damping = None if raw.damping is None else np.asarray(raw.damping, dtype=float)[keep]
    desc = [f"units {usys.name}"]
    if raw.note:
        desc.append(raw.note)
    if [p for p in pairs] != [(0, 1.0), (1, 1.0), (2, 1.0)]:
        desc.append(f"axes {axes!r}")
    md = ModeData(node_ids=node_ids, coords=coords, frequencies_hz=freq * usys.frequency_to_hz,
                  shapes=converted, sets=resolved, damping=damping,
                  source=f"{raw.solver}: {raw.file} ({'; '.join(desc)})")
    try:
        md.validate()
    except ValueError as exc:
        raise ModeFileError(str(exc), file=raw.file) from exc
    log.info("imported %d modes at %d nodes from %s (%s)", md.n_modes, md.n_nodes, raw.file,
             "; ".join(desc))
    return md


def _rail_by_x(name: str, fset: NodeSet, node_ids: np.ndarray, coords: np.ndarray) -> NodeSet:
    """A file-defined rail set reordered by increasing x (files list sets in any order)."""
    index = {int(n): i for i, n in enumerate(node_ids)}
    ids = np.asarray(fset.node_ids, dtype=np.int64)
    missing = [int(i) for i in ids if int(i) not in index]
    if missing:
        raise ValueError(f"sets[{name!r}]: node ids {missing[:5]} have no shapes in the file")
    x = coords[[index[int(i)] for i in ids], 0]
    order = np.lexsort((ids, x))
    return NodeSet(kind="rail", node_ids=ids[order])


def _ranges(numbers: np.ndarray) -> str:
    """Compact text of a list of integers: ``1-4, 7``."""
    nums = sorted(int(n) for n in numbers)
    if not nums:
        return "none"
    parts, start, prev = [], nums[0], nums[0]
    for n in nums[1:] + [None]:
        if n is not None and n == prev + 1:
            prev = n
            continue
        parts.append(f"{start}" if start == prev else f"{start}-{prev}")
        if n is not None:
            start = prev = n
    return ", ".join(parts)


def match_nodes(shape_ids: Sequence[int] | np.ndarray, shape_lines: Sequence[int | None], coord_ids: np.ndarray,
                *, file: str, field: str = "node") -> np.ndarray:
    """Row of each shape node in the coordinate table.

    Raises
    ------
    ModeFileError
        At the line of the first node listed in the shapes but absent from the coordinates.
    """
    index = {int(n): i for i, n in enumerate(coord_ids)}
    rows = np.empty(len(shape_ids), dtype=np.int64)
    for k, (nid, line) in enumerate(zip(shape_ids, shape_lines)):
        try:
            rows[k] = index[int(nid)]
        except KeyError:
            raise ModeFileError(f"node {int(nid)} has a mode shape but no coordinates",
                                file=file, line=line, field=field) from None
    return rows
