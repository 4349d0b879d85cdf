"""Import modes from an ABAQUS or CalculiX ``.dat`` file (``*FREQUENCY`` + ``*NODE PRINT, U``).

Two dialects of the same idea are recognised from the eigenvalue table header
(FORMATS.md §2.2–2.4):

ABAQUS
    ``E I G E N V A L U E    O U T P U T`` with columns MODE NO, EIGENVALUE, FREQUENCY
    (RAD/TIME), FREQUENCY (CYCLES/TIME), GENERALIZED MASS [, COMPOSITE MODAL DAMPING];
    per mode ``E I G E N V A L U E    N U M B E R  k`` and ``*NODE PRINT`` tables
    ``NODE FOOT-NOTE U1 U2 U3 [UR1 UR2 UR3]``. ABAQUS's default is
    ``NORMALIZATION=DISPLACEMENT`` (largest entry 1), so the vectors are always divided by
    √(generalised mass) read from the table.
CalculiX
    ``E I G E N V A L U E   O U T P U T`` with columns MODE NO, EIGENVALUE, FREQUENCY REAL
    PART (RAD/TIME), (CYCLES/TIME), IMAGINARY PART (RAD/TIME) — no generalised mass;
    per mode ``displacements (vx,vy,vz) for set NAME and time ...`` rows ``node ux uy uz``.
    CalculiX always normalises eigenvectors to unit generalised mass (it ignores
    ``NORMALIZATION=``, with a warning), so the vectors are taken as mass-normalised; the
    tests check this against the analytic modes of a beam.

Coordinates and node sets come from the input deck (``deck=``), or are given directly.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from tbi.errors import ModeFileError
from tbi.io._assembly import AxesSpec, RawModes, build_mode_data, match_nodes
from tbi.io._parsing import (
    INT64_MAX,
    INT64_MIN,
    is_int_token,
    looks_numeric,
    parse_float,
    parse_int,
    read_text_lines,
    squeeze,
)
from tbi.io.abaqus_deck import AbaqusDeck, read_abaqus_deck
from tbi.io.modedata import ModeData, NodeSet, SetKind
from tbi.io.node_selection import NodeSelector
from tbi.io.units import UnitSystem

__all__ = ["read_abaqus_dat"]

log = logging.getLogger(__name__)

_ABAQUS_COLUMNS = {"U1": "ux", "U2": "uy", "U3": "uz", "UR1": "rx", "UR2": "ry", "UR3": "rz"}
_MODE_BANNER = re.compile(r"^EIGENVALUENUMBER(\d+)$")
_STEP_BANNER = re.compile(r"^STEP\d+")
_CCX_BLOCK = re.compile(r"^\s*(\w+)\s*\(([^)]*)\)\s*for set\s+(\S+)", re.IGNORECASE)


@dataclass
class _ModeShapes:
    """Nodal values of one mode: node -> (line, {component: value})."""

    banner_line: int
    values: dict[int, tuple[int, dict[str, float]]] = field(default_factory=dict)


@dataclass
class _DatContents:
    dialect: str
    mode_numbers: list[int]
    frequencies: list[float]
    freq_lines: list[int]
    gen_mass: list[float] | None
    damping: list[float] | None
    shapes: dict[int, _ModeShapes]


def read_abaqus_dat(path: str | Path, *, units: str | UnitSystem,
                    deck: str | Path | AbaqusDeck | None = None,
                    coordinates: tuple[Sequence[int], np.ndarray] | None = None,
                    deck_sets: Mapping[str, SetKind] | None = None,
                    sets: Mapping[str, NodeSet | NodeSelector] | None = None,
                    modes: Sequence[int] | None = None, axes: AxesSpec = "x,y,z",
                    omitted_nodes: Literal["error", "zero"] = "error") -> ModeData:
    """Read mass-normalised SI modes from an ABAQUS or CalculiX ``.dat`` file.

    Parameters
    ----------
    path : the ``.dat`` file of a ``*FREQUENCY`` step with ``*NODE PRINT`` of ``U``.
    units : the model's consistent unit system, e.g. ``"SI"`` or ``"mm-t-s"``
        (see :mod:`tbi.io.units`). Required: nothing in a ``.dat`` states it.
    deck : the input deck (path or :class:`~tbi.io.abaqus_deck.AbaqusDeck`) giving node
        coordinates and ``*NSET`` definitions.
    coordinates : alternatively ``(node_ids (n,), xyz (n, 3))`` in file units.
    deck_sets : deck ``*NSET`` names to import, with their kind, e.g.
        ``{"RAIL_L": "rail", "SENSORS": "points"}``; rails are reordered by increasing x.
    sets : further node sets: :class:`~tbi.io.modedata.NodeSet` lists or
        :class:`~tbi.io.node_selection.NodeSelector` rules (SI, tbi axes).
    modes : mode numbers to keep (as numbered in the file), e.g. to drop rigid-body modes.
    axes : mapping of file axes to tbi axes, e.g. ``"x,-z,y"`` for a y-up model.
    omitted_nodes : ABAQUS leaves fully constrained nodes out of ``*NODE PRINT`` tables.
        ``"zero"`` adds the nodes named by ``deck_sets``/explicit ``sets`` that have
        coordinates but no printed values, with zero shapes; ``"error"`` (default) raises.

    Returns
    -------
    ModeData
        Frequencies [Hz], shapes per unit modal mass in SI (translations 1/√kg, rotations
        rad/(√kg·m)), nodes in increasing id.

    Raises
    ------
    ModeFileError
        Naming file, line and field for: no eigenvalue table, wrong column counts,
        non-numeric or non-finite values, mode count mismatch between the eigenvalue table
        and the shape tables, nodes without coordinates, non-positive frequencies or
        generalised masses.
    """
    file = str(path)
    lines = read_text_lines(path)
    contents = _parse_dat(lines, file)

    if (deck is None) == (coordinates is None):
        raise ModeFileError("give the node coordinates either as deck= or as coordinates=",
                            file=file, field="coordinates")
    if isinstance(deck, AbaqusDeck):
        deck_obj: AbaqusDeck | None = deck
    elif deck is not None:
        deck_obj = read_abaqus_deck(deck)
    else:
        deck_obj = None
    if deck_obj is not None:
        coord_ids, coord_xyz = deck_obj.node_ids, deck_obj.coords
        if deck_obj.transform_lines:
            f0, l0 = deck_obj.transform_lines[0]
            log.warning("%s: the deck has *TRANSFORM (%s, line %d); the .dat must print displacements "
                        "in the global system (*NODE PRINT, GLOBAL=YES)", file, f0, l0)
    elif coordinates is not None:  # exactly one of deck and coordinates, checked above
        coord_ids = np.asarray(coordinates[0], dtype=np.int64)
        coord_xyz = np.asarray(coordinates[1], dtype=float)
        if coord_xyz.shape != (coord_ids.size, 3) or not np.all(np.isfinite(coord_xyz)):
            raise ModeFileError(f"coordinates: expected finite (n, 3) array for {coord_ids.size} ids, "
                                f"got shape {coord_xyz.shape}", file=file, field="coordinates")

    file_sets: dict[str, NodeSet] = {}
    if deck_sets:
        if deck_obj is None:
            raise ModeFileError("deck_sets needs deck=", file=file, field="deck_sets")
        for name, kind in deck_sets.items():
            file_sets[name] = NodeSet(kind=kind, node_ids=deck_obj.nset(name))

    # Every mode of the table needs a shape table, and every shape table a table entry.
    table = set(contents.mode_numbers)
    for k, ms in sorted(contents.shapes.items()):
        if k not in table:
            raise ModeFileError(f"shape table for mode {k} but the eigenvalue table lists modes "
                                f"{min(table)}-{max(table)}", file=file, line=ms.banner_line,
                                field="EIGENVALUE NUMBER")
    wanted = list(modes) if modes is not None else contents.mode_numbers
    for k, line in zip(contents.mode_numbers, contents.freq_lines):
        if k in wanted and k not in contents.shapes:
            raise ModeFileError(f"mode {k} is in the eigenvalue table but has no nodal output "
                                f"(found shape tables for {len(contents.shapes)} of "
                                f"{len(contents.mode_numbers)} modes; *NODE PRINT, U in the step?)",
                                file=file, line=line, field="EIGENVALUE NUMBER")
    present = [k for k in contents.mode_numbers if k in contents.shapes]

    first = contents.shapes[present[0]]
    node_order = sorted(first.values)
    components = sorted({c for _, vals in first.values.values() for c in vals})
    for k in present[1:]:
        ms = contents.shapes[k]
        if set(ms.values) != set(node_order):
            extra = sorted(set(ms.values) ^ set(node_order))[:5]
            raise ModeFileError(f"mode {k} lists other nodes than mode {present[0]} (e.g. {extra})",
                                file=file, line=ms.banner_line, field="NODE")

    # nodes referenced by sets but absent from the tables (ABAQUS omits fully fixed nodes)
    zero_nodes: list[int] = []
    if omitted_nodes == "zero":
        requested = [int(n) for s in file_sets.values() for n in s.node_ids]
        requested += [int(n) for s in (sets or {}).values() if isinstance(s, NodeSet) for n in s.node_ids]
        listed = set(node_order)
        coord_set = set(int(n) for n in coord_ids)
        zero_nodes = [n for n in dict.fromkeys(requested) if n not in listed and n in coord_set]
        if zero_nodes:
            log.warning("%s: %d set nodes have no printed displacements; taken as fully "
                        "constrained (zero), e.g. %s", file, len(zero_nodes), zero_nodes[:5])
    elif omitted_nodes != "error":
        raise ModeFileError(f"omitted_nodes must be 'error' or 'zero', got {omitted_nodes!r}",
                            file=file, field="omitted_nodes")

    all_nodes = node_order + zero_nodes
    rows = match_nodes(node_order, [first.values[n][0] for n in node_order], coord_ids, file=file)
    zero_rows = match_nodes(zero_nodes, [None] * len(zero_nodes), coord_ids, file=file)
    coords = coord_xyz[np.concatenate([rows, zero_rows]).astype(np.int64)]

    m, n = len(present), len(all_nodes)
    shapes = {c: np.zeros((m, n)) for c in components}
    for j, k in enumerate(present):
        ms = contents.shapes[k]
        for i, nid in enumerate(node_order):
            line, vals = ms.values[nid]
            for c in components:
                if c not in vals:
                    raise ModeFileError(f"mode {k}: node {nid} lacks component {c}", file=file,
                                        line=line, field=c)
                shapes[c][j, i] = vals[c]

    index = [contents.mode_numbers.index(k) for k in present]
    if contents.dialect == "abaqus" and contents.gen_mass is not None:
        gen_mass = np.array([contents.gen_mass[i] for i in index])
        note = "re-normalised by the generalised masses of the eigenvalue table"
    else:
        gen_mass = None
        note = "CalculiX vectors are mass-normalised (no generalised mass in the .dat)"
    damping = None
    if contents.damping is not None and any(contents.damping[i] != 0.0 for i in index):
        damping = np.array([contents.damping[i] for i in index])

    # sets whose nodes have no shapes and no zero-filling get reported by the assembly
    raw = RawModes(
        file=file, solver="ABAQUS .dat" if contents.dialect == "abaqus" else "CalculiX .dat",
        node_ids=np.array(all_nodes, dtype=np.int64), coords=coords,
        mode_numbers=np.array(present), frequencies=np.array([contents.frequencies[i] for i in index]),
        shapes=shapes, generalized_mass=gen_mass, damping=damping,
        frequency_lines=[contents.freq_lines[i] for i in index],
        mass_lines=[contents.freq_lines[i] for i in index],
        frequency_field="FREQUENCY (CYCLES/TIME)", mass_field="GENERALIZED MASS",
        file_sets=file_sets, note=note)
    return build_mode_data(raw, units=units, axes=axes, sets=sets, modes=modes)


def _parse_dat(lines: list[str], file: str) -> _DatContents:
    """Eigenvalue table and per-mode displacement tables of a ``.dat`` file."""
    table: _DatContents | None = None
    shapes: dict[int, _ModeShapes] = {}
    mode: _ModeShapes | None = None
    mode_no: int | None = None
    columns: list[str] | None = None  # components of the table being read, or None
    skipping = False                  # inside a table that is not a displacement table
    i = 0
    while i < len(lines):
        text = lines[i]
        lineno = i + 1
        sq = squeeze(text)
        i += 1
        if sq == "EIGENVALUEOUTPUT":
            if table is not None:
                raise ModeFileError("a second eigenvalue table: several *FREQUENCY steps in one "
                                    ".dat are not supported", file=file, line=lineno,
                                    field="EIGENVALUE OUTPUT")
            table, i = _parse_eigen_table(lines, i, file, lineno)
            mode, mode_no, columns, skipping = None, None, None, False
            continue
        banner = _MODE_BANNER.match(sq)
        if banner:
            mode_no = int(banner.group(1))
            if mode_no in shapes:
                mode = shapes[mode_no]
            else:
                mode = shapes[mode_no] = _ModeShapes(banner_line=lineno)
            columns, skipping = None, False
            continue
        if _STEP_BANNER.match(sq) or ("INCREMENT" in sq and "SUMMARY" in sq):
            mode, mode_no, columns, skipping = None, None, None, False
            continue
        if mode is None:
            continue
        tokens = text.split()
        if not tokens:
            continue
        head = tokens[0].upper()
        if head == "NODE" and len(tokens) > 1 and tokens[1].upper().startswith("FOOT"):
            names = [t.upper() for t in tokens[2:]]
            comps = [_ABAQUS_COLUMNS.get(nm) for nm in names]
            if any(c is not None for c in comps):
                columns, skipping = [c or "" for c in comps], False
            else:
                columns, skipping = None, True
            continue
        ccx = _CCX_BLOCK.match(text)
        if ccx:
            if ccx.group(1).lower() == "displacements":
                columns, skipping = ["ux", "uy", "uz"], False
            else:
                columns, skipping = None, True
            continue
        if head in ("MAXIMUM", "MINIMUM", "AT", "NOTE", "TOTAL"):
            continue
        label = _node_label(tokens[0])
        if label is None:
            # any other text ends the current table
            columns, skipping = None, False
            continue
        if skipping or columns is None:
            continue
        values = tokens[1:]
        if values and not looks_numeric(values[0]):
            values = values[1:]  # ABAQUS footnote letters
        if len(values) != len(columns):
            raise ModeFileError(f"mode {mode_no}: expected node label and {len(columns)} values, "
                                f"got {len(values)} values", file=file, line=lineno,
                                field="NODE " + " ".join(c or "?" for c in columns))
        vals = {}
        for c, tok in zip(columns, values):
            v = parse_float(tok, file=file, line=lineno, field=c or "value")
            if c:
                vals[c] = v
        if not INT64_MIN <= label <= INT64_MAX:
            raise ModeFileError(f"node label {label} is outside the 64-bit integer range", file=file,
                                line=lineno, field="NODE")
        nid = label
        if nid in mode.values:
            prev_line, prev = mode.values[nid]
            merged = {**prev}
            for c, v in vals.items():
                if c in prev and prev[c] != v:
                    raise ModeFileError(f"mode {mode_no}: node {nid} printed twice with different "
                                        f"{c} (first at line {prev_line})", file=file,
                                        line=lineno, field=c)
                merged[c] = v
            mode.values[nid] = (prev_line, merged)
        else:
            mode.values[nid] = (lineno, vals)

    if table is None:
        raise ModeFileError("no eigenvalue table (E I G E N V A L U E   O U T P U T): not the "
                            ".dat of a *FREQUENCY step", file=file, field="EIGENVALUE OUTPUT")
    if not shapes:
        raise ModeFileError("no mode shapes (E I G E N V A L U E   N U M B E R blocks with "
                            "displacement tables); request *NODE PRINT, U in the step",
                            file=file, field="EIGENVALUE NUMBER")
    for k, ms in shapes.items():
        if not ms.values:
            raise ModeFileError(f"mode {k} has no displacement table", file=file,
                                line=ms.banner_line, field="U")
    table.shapes = shapes
    return table


def _node_label(token: str) -> int | None:
    """Node label of a table row: ``102`` or an instance-qualified ``PART-1-1.102``."""
    if is_int_token(token):
        return int(token)
    inst, dot, num = token.rpartition(".")
    if dot and inst and is_int_token(num) and not looks_numeric(token):
        return int(num)
    return None


def _parse_eigen_table(lines: list[str], start: int, file: str, banner_line: int):
    """Parse the rows after an eigenvalue banner; return (contents, index after the table)."""
    header: list[str] = []
    rows: list[tuple[int, list[str]]] = []
    i = start
    while i < len(lines):
        tokens = lines[i].split()
        if not tokens:
            if rows:
                break
            i += 1
            continue
        if is_int_token(tokens[0]):
            rows.append((i + 1, tokens))
        elif rows:
            break
        else:
            header.append(lines[i])
        i += 1
    head = squeeze(" ".join(header))
    if "GENERALIZEDMASS" in head:
        dialect = "abaqus"
    elif "IMAGINARY" in head:
        dialect = "calculix"
    else:
        raise ModeFileError("unrecognised eigenvalue table header (neither ABAQUS's GENERALIZED "
                            "MASS nor CalculiX's IMAGINARY PART column)", file=file,
                            line=banner_line, field="EIGENVALUE OUTPUT")
    if not rows:
        raise ModeFileError("eigenvalue table without rows", file=file, line=banner_line,
                            field="EIGENVALUE OUTPUT")
    modes, freqs, flines, masses, damps = [], [], [], [], []
    for line, tokens in rows:
        if dialect == "abaqus":
            if len(tokens) not in (5, 6):
                raise ModeFileError(f"expected 5 or 6 columns (MODE NO, EIGENVALUE, FREQUENCY "
                                    f"RAD/TIME, CYCLES/TIME, GENERALIZED MASS[, DAMPING]), got {len(tokens)}",
                                    file=file, line=line, field="eigenvalue table")
        elif len(tokens) != 5:
            raise ModeFileError(f"expected 5 columns (MODE NO, EIGENVALUE, FREQUENCY REAL PART "
                                f"RAD/TIME, CYCLES/TIME, IMAGINARY PART), got {len(tokens)}",
                                file=file, line=line, field="eigenvalue table")
        k = parse_int(tokens[0], file=file, line=line, field="MODE NO")
        if k in modes:
            raise ModeFileError(f"mode {k} listed twice", file=file, line=line, field="MODE NO")
        parse_float(tokens[1], file=file, line=line, field="EIGENVALUE")
        parse_float(tokens[2], file=file, line=line, field="FREQUENCY (RAD/TIME)")
        freqs.append(parse_float(tokens[3], file=file, line=line, field="FREQUENCY (CYCLES/TIME)"))
        if dialect == "abaqus":
            masses.append(parse_float(tokens[4], file=file, line=line, field="GENERALIZED MASS"))
            damps.append(parse_float(tokens[5], file=file, line=line, field="COMPOSITE MODAL DAMPING")
                         if len(tokens) == 6 else 0.0)
        else:
            parse_float(tokens[4], file=file, line=line, field="IMAGINARY PART")
        modes.append(k)
        flines.append(line)
    contents = _DatContents(dialect=dialect, mode_numbers=modes, frequencies=freqs,
                            freq_lines=flines, gen_mass=masses if dialect == "abaqus" else None,
                            damping=damps if dialect == "abaqus" else None, shapes={})
    return contents, i
