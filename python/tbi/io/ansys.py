"""Import modes from ANSYS MAPDL text listings: ``SET,LIST``, ``PRNSOL,U``/``ROT``, ``NLIST``.

Layouts (FORMATS.md §1.2–1.3)::

    SET,LIST     SET  TIME/FREQ  LOAD STEP  SUBSTEP  CUMULATIVE       -> frequency of each mode
    PRNSOL,U     LOAD STEP= 1 SUBSTEP= k / FREQ= f / NODE UX UY UZ USUM  -> one block per mode
    PRNSOL,ROT   ... NODE ROTX ROTY ROTZ RSUM                          -> rotations, optional
    NLIST        NODE X Y Z [THXY THYZ THZX]                            -> coordinates

Each listing may come from its own file or all from one session output. Page headers that
MAPDL repeats every page (title, version line, the listing header with the same LOAD
STEP/SUBSTEP) are skipped; a block continues until another SUBSTEP appears. ``USUM`` and
``RSUM`` are dropped; ``MAXIMUM ABSOLUTE VALUES`` footers end a table.

Normalisation: a text listing carries no generalised mass. MAPDL normalises modes to the
mass matrix by default (``MODOPT,...,Nrmkey=OFF``), so the vectors are taken as
mass-normalised unless the user passes ``modal_masses`` (φᵀ M φ of the listed vectors, file
units), in which case φ ← φ/√m. ``normalisation="unity"`` (``Nrmkey=ON``) without
``modal_masses`` is refused, because the scale is then unknown.

Values are printed with 5 significant digits, so listed modes carry a relative rounding
error of up to 5e-5 of the largest entry.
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
from tbi.io._parsing import is_int_token, parse_float, parse_int, read_text_lines
from tbi.io.modedata import ModeData, NodeSet
from tbi.io.node_selection import NodeSelector
from tbi.io.units import UnitSystem

__all__ = ["read_ansys_listing"]

log = logging.getLogger(__name__)

_DOF_COLUMNS = {"UX": "ux", "UY": "uy", "UZ": "uz", "ROTX": "rx", "ROTY": "ry", "ROTZ": "rz"}
_SUM_COLUMNS = {"USUM", "RSUM"}
_LOAD_STEP = re.compile(r"LOAD STEP\s*=\s*(\d+)\s+SUBSTEP\s*=\s*(\d+)", re.IGNORECASE)
_FREQ = re.compile(r"^\s*FREQ\s*=\s*(\S+)", re.IGNORECASE)
_TIME = re.compile(r"^\s*TIME\s*=", re.IGNORECASE)
_DSYS = re.compile(r"DSYS\s*=\s*(-?\d+)", re.IGNORECASE)
_RESULT_SYSTEM = "THE FOLLOWING DEGREE OF FREEDOM RESULTS ARE IN"


def _is_page_header(text: str) -> bool:
    """Lines of MAPDL's page header (banner, version line) that end any table."""
    up = text.upper()
    return "VERSION=" in up or up.lstrip().startswith("***") or "ANSYS" in up


@dataclass
class _Listing:
    """PRNSOL blocks: (load step, substep) -> node -> (line, {component: value})."""

    values: dict[tuple[int, int], dict[int, tuple[int, dict[str, float]]]] = field(default_factory=dict)
    freq: dict[tuple[int, int], tuple[float, int]] = field(default_factory=dict)
    header_line: dict[tuple[int, int], int] = field(default_factory=dict)


def read_ansys_listing(displacements: str | Path, *, units: str | UnitSystem,
                       coordinates: str | Path, set_list: str | Path | None = None,
                       rotations: str | Path | None = None,
                       modal_masses: Sequence[float] | None = None,
                       normalisation: Literal["mass", "unity"] = "mass",
                       sets: Mapping[str, NodeSet | NodeSelector] | None = None,
                       modes: Sequence[int] | None = None, axes: AxesSpec = "x,y,z") -> ModeData:
    """Read mass-normalised SI modes from MAPDL text listings.

    Parameters
    ----------
    displacements : ``PRNSOL,U`` output of every mode (``SET,1,k`` then ``PRNSOL,U``), or
        ``PRNSOL,DOF`` with UX … ROTZ.
    units : the model's consistent unit system, e.g. ``"SI"`` or ``"mm-t-s"``
        (``/UNITS`` only labels a model; nothing in a listing states it).
    coordinates : ``NLIST`` output (global Cartesian, ``DSYS,0``).
    set_list : ``SET,LIST`` output; if given, its frequencies are cross-checked with the
        listings' ``FREQ=`` lines and every mode it lists must have a shape (unless
        ``modes`` selects fewer). Without it frequencies come from the ``FREQ=`` lines.
    rotations : ``PRNSOL,ROT`` output (beam and shell models), optional.
    modal_masses : generalised masses φᵀ M φ of the listed vectors in file units, one per
        imported mode (in the order of ``modes`` or of the file); None = trust MAPDL's
        default mass normalisation.
    normalisation : ``"mass"`` (MAPDL default, Nrmkey=OFF) or ``"unity"`` (Nrmkey=ON,
        needs ``modal_masses``).
    sets, modes, axes : see :func:`tbi.io.abaqus.read_abaqus_dat`. Mode numbers are the
        SUBSTEP numbers of load step 1.

    Returns
    -------
    ModeData
        Frequencies [Hz]; shapes in SI per unit modal mass.

    Raises
    ------
    ModeFileError
        Naming file, line and field for a wrong column count, a non-numeric or non-finite
        value, a listing without modes, a mode count or frequency mismatch between
        ``SET,LIST`` and the listings, a node without coordinates, results not in the
        global system, a non-positive frequency or modal mass.
    """
    disp_file = str(displacements)
    if normalisation not in ("mass", "unity"):
        raise ModeFileError(f"normalisation must be 'mass' or 'unity', got {normalisation!r}",
                            file=disp_file, field="normalisation")
    if normalisation == "unity" and modal_masses is None:
        raise ModeFileError("normalisation='unity' (MODOPT Nrmkey=ON) needs modal_masses: a text "
                            "listing carries no generalised mass", file=disp_file,
                            field="modal_masses")

    listing = _Listing()
    _parse_prnsol(read_text_lines(displacements), disp_file, listing)
    if rotations is not None and Path(rotations) != Path(displacements):
        rot = _Listing()
        _parse_prnsol(read_text_lines(rotations), str(rotations), rot)
        if not rot.values:
            raise ModeFileError("no nodal DOF listing (PRNSOL,ROT: 'NODE ROTX ROTY ROTZ' table)",
                                file=str(rotations), field="PRNSOL")
        _merge(listing, rot, str(rotations))
    if not listing.values:
        raise ModeFileError("no nodal DOF listing (PRNSOL,U: 'NODE UX UY UZ' table after "
                            "'LOAD STEP= ... SUBSTEP= ...')", file=disp_file, field="PRNSOL")

    keys = sorted(listing.values)
    load_steps = {ls for ls, _ in keys}
    if len(load_steps) > 1:
        raise ModeFileError(f"modes from several load steps {sorted(load_steps)}; a modal "
                            "analysis puts every mode in one load step", file=disp_file,
                            line=listing.header_line[keys[-1]], field="LOAD STEP")
    mode_numbers = [sbs for _, sbs in keys]

    freqs = {k: listing.freq[k][0] for k in keys}
    freq_lines = {k[1]: listing.freq[k][1] for k in keys}
    if set_list is not None:
        sl_file = str(set_list)
        table = _parse_set_list(read_text_lines(set_list), sl_file)
        wanted = set(modes) if modes is not None else {sbs for (_, sbs) in table}
        for (ls, sbs), (f_sl, line) in table.items():
            if sbs in wanted and (ls, sbs) not in listing.values:
                raise ModeFileError(f"mode count mismatch: SET,LIST has load step {ls} substep {sbs} "
                                    f"but the listings give {len(keys)} modes ({mode_numbers})",
                                    file=sl_file, line=line, field="SUBSTEP")
        for k in keys:
            if k not in table:
                raise ModeFileError(f"mode count mismatch: listing of load step {k[0]} substep {k[1]} "
                                    f"has no row in SET,LIST ({sl_file})", file=disp_file,
                                    line=listing.header_line[k], field="SUBSTEP")
            f_sl, line = table[k]
            f_pr, pr_line = listing.freq[k]
            if abs(f_sl - f_pr) > 1e-4 * abs(f_sl):
                raise ModeFileError(f"substep {k[1]}: FREQ= {f_pr:g} but SET,LIST gives {f_sl:g} "
                                    f"({sl_file}, line {line})", file=disp_file, line=pr_line,
                                    field="FREQ")
            freqs[k] = f_sl
            freq_lines[k[1]] = line

    coord_file = str(coordinates)
    coord_ids, coord_xyz = _parse_nlist(read_text_lines(coordinates), coord_file)

    first = listing.values[keys[0]]
    node_order = sorted(first)
    components = [c for c in _DOF_COLUMNS.values() if any(c in v for _, v in first.values())]
    for k in keys[1:]:
        if set(listing.values[k]) != set(node_order):
            diff = sorted(set(listing.values[k]) ^ set(node_order))[:5]
            raise ModeFileError(f"substep {k[1]} lists other nodes than substep {keys[0][1]} (e.g. {diff})",
                                file=disp_file, line=listing.header_line[k], field="NODE")
    rows = match_nodes(node_order, [first[n][0] for n in node_order], coord_ids, file=disp_file)

    shapes = {c: np.zeros((len(keys), len(node_order))) for c in components}
    for j, k in enumerate(keys):
        block = listing.values[k]
        for i, nid in enumerate(node_order):
            line, vals = block[nid]
            for c in components:
                if c not in vals:
                    raise ModeFileError(f"substep {k[1]}: node {nid} has no {c.upper()} value "
                                        "(listings of different DOF sets?)", file=disp_file,
                                        line=line, field=c.upper())
                shapes[c][j, i] = vals[c]

    gen_mass = None
    note = "taken as mass-normalised (MAPDL default MODOPT Nrmkey=OFF; no generalised mass in listings)"
    if modal_masses is not None:
        masses = np.asarray(modal_masses, dtype=float).ravel()
        n_imported = len(modes) if modes is not None else len(keys)
        if masses.size != n_imported:
            raise ModeFileError(f"modal_masses has {masses.size} values for {n_imported} imported modes",
                                file=disp_file, field="modal_masses")
        # align with the file's mode order; assembly selects ``modes`` afterwards
        order = list(modes) if modes is not None else mode_numbers
        by_mode = dict(zip(order, masses))
        gen_mass = np.array([by_mode.get(k, 1.0) for k in mode_numbers])
        note = "re-normalised by the given modal_masses"

    files = " + ".join(str(f) for f in (displacements, rotations, coordinates, set_list) if f is not None)
    raw = RawModes(
        file=disp_file, solver=f"ANSYS listing ({files})", node_ids=np.array(node_order, dtype=np.int64),
        coords=coord_xyz[rows], mode_numbers=np.array(mode_numbers),
        frequencies=np.array([freqs[k] for k in keys]), shapes=shapes, generalized_mass=gen_mass,
        frequency_lines=[freq_lines[k] for k in mode_numbers],
        frequency_field="TIME/FREQ" if set_list is not None else "FREQ",
        frequency_file=str(set_list) if set_list is not None else disp_file,
        mass_field="modal_masses", note=note)
    return build_mode_data(raw, units=units, axes=axes, sets=sets, modes=modes)


def _parse_prnsol(lines: list[str], file: str, listing: _Listing) -> None:
    """Add the PRNSOL blocks of one file to ``listing``."""
    key: tuple[int, int] | None = None
    columns: list[str] | None = None
    for idx, text in enumerate(lines):
        lineno = idx + 1
        tokens = text.split()
        if not tokens:
            continue
        m = _LOAD_STEP.search(text)
        if m:
            key = (int(m.group(1)), int(m.group(2)))
            listing.header_line.setdefault(key, lineno)
            columns = None
            continue
        m = _FREQ.match(text)
        if m:
            if key is None:
                raise ModeFileError("FREQ= before any LOAD STEP=/SUBSTEP= line", file=file,
                                    line=lineno, field="FREQ")
            f = parse_float(m.group(1), file=file, line=lineno, field="FREQ")
            prev = listing.freq.get(key)
            if prev is not None and abs(prev[0] - f) > 1e-4 * abs(prev[0]):
                raise ModeFileError(f"substep {key[1]}: FREQ= {f:g} differs from {prev[0]:g} at line "
                                    f"{prev[1]}", file=file, line=lineno, field="FREQ")
            if prev is None:
                listing.freq[key] = (f, lineno)
            continue
        if _TIME.match(text):
            raise ModeFileError("TIME= instead of FREQ=: a static or transient listing, not modes",
                                file=file, line=lineno, field="FREQ")
        if text.strip().upper().startswith(_RESULT_SYSTEM):
            if "GLOBAL COORDINATE SYSTEM" not in text.upper():
                raise ModeFileError("results are not in the global Cartesian system; list them "
                                    "after RSYS,0", file=file, line=lineno, field="RSYS")
            continue
        head = tokens[0].upper()
        if head == "NODE" and len(tokens) > 1 and any(t.upper() in _DOF_COLUMNS for t in tokens[1:]):
            names = [t.upper() for t in tokens[1:]]
            unknown = [t for t in names if t not in _DOF_COLUMNS and t not in _SUM_COLUMNS]
            if unknown:
                raise ModeFileError(f"unexpected column(s) {unknown}", file=file, line=lineno,
                                    field="NODE")
            if key is None:
                raise ModeFileError("DOF table before any LOAD STEP=/SUBSTEP= line", file=file,
                                    line=lineno, field="LOAD STEP")
            if key not in listing.freq:
                raise ModeFileError(f"substep {key[1]}: no FREQ= line before the table", file=file,
                                    line=lineno, field="FREQ")
            columns = names
            listing.values.setdefault(key, {})
            continue
        if columns is None or key is None:  # no table open (columns are set only under a key)
            continue
        if not is_int_token(tokens[0]) or _is_page_header(text):
            columns = None  # footer, page header or any other text ends the table
            continue
        if len(tokens) != 1 + len(columns):
            raise ModeFileError(f"expected NODE and {len(columns)} values ({' '.join(columns)}), got "
                                f"{len(tokens) - 1} values", file=file, line=lineno,
                                field="NODE " + " ".join(columns))
        nid = parse_int(tokens[0], file=file, line=lineno, field="NODE")
        vals: dict[str, float] = {}
        for name, tok in zip(columns, tokens[1:]):
            v = parse_float(tok, file=file, line=lineno, field=name)
            if name in _DOF_COLUMNS:
                vals[_DOF_COLUMNS[name]] = v
        block = listing.values[key]
        if nid in block:
            first_line, earlier = block[nid]
            if set(earlier) & set(vals):
                # PRNSOL,U and PRNSOL,ROT of one session may share a file; the same DOF twice
                # is a broken or duplicated listing
                raise ModeFileError(f"substep {key[1]}: node {nid} listed twice (first at line "
                                    f"{first_line})", file=file, line=lineno, field="NODE")
            block[nid] = (first_line, {**earlier, **vals})
        else:
            block[nid] = (lineno, vals)


def _merge(into: _Listing, other: _Listing, other_file: str) -> None:
    """Add the components of a second listing (e.g. PRNSOL,ROT) to the first."""
    for key, block in other.values.items():
        target = into.values.setdefault(key, {})
        for nid, (line, vals) in block.items():
            if nid not in target:
                target[nid] = (line, vals)
                continue
            first_line, prev = target[nid]
            for c, v in vals.items():
                if c in prev and prev[c] != v:
                    raise ModeFileError(f"substep {key[1]}: node {nid} has {c.upper()} = {v:g} here "
                                        f"but {prev[c]:g} in the first listing", file=other_file,
                                        line=line, field=c.upper())
            target[nid] = (first_line, {**prev, **vals})
    for key, (f, line) in other.freq.items():
        if key in into.freq and abs(into.freq[key][0] - f) > 1e-4 * abs(f):
            raise ModeFileError(f"substep {key[1]}: FREQ= {f:g} differs from {into.freq[key][0]:g} in "
                                "the first listing", file=other_file, line=line, field="FREQ")
        into.freq.setdefault(key, (f, line))
        into.header_line.setdefault(key, other.header_line[key])


def _parse_set_list(lines: list[str], file: str) -> dict[tuple[int, int], tuple[float, int]]:
    """SET,LIST rows: (load step, substep) -> (frequency, line)."""
    table: dict[tuple[int, int], tuple[float, int]] = {}
    in_table = False
    seen_header = False
    for idx, text in enumerate(lines):
        lineno = idx + 1
        tokens = text.split()
        if not tokens:
            continue
        up = text.upper()
        if "SET" in up and "TIME/FREQ" in up:
            in_table = seen_header = True
            continue
        if not in_table:
            continue
        if not is_int_token(tokens[0]) or _is_page_header(text):
            in_table = False
            continue
        if len(tokens) != 5:
            raise ModeFileError(f"expected 5 columns (SET, TIME/FREQ, LOAD STEP, SUBSTEP, "
                                f"CUMULATIVE), got {len(tokens)}", file=file, line=lineno,
                                field="SET,LIST")
        parse_int(tokens[0], file=file, line=lineno, field="SET")
        f = parse_float(tokens[1], file=file, line=lineno, field="TIME/FREQ")
        ls = parse_int(tokens[2], file=file, line=lineno, field="LOAD STEP")
        sbs = parse_int(tokens[3], file=file, line=lineno, field="SUBSTEP")
        parse_int(tokens[4], file=file, line=lineno, field="CUMULATIVE")
        if (ls, sbs) in table:
            raise ModeFileError(f"load step {ls} substep {sbs} listed twice (first at line "
                                f"{table[(ls, sbs)][1]})", file=file, line=lineno, field="SUBSTEP")
        table[(ls, sbs)] = (f, lineno)
    if not seen_header:
        raise ModeFileError("no SET,LIST table ('SET  TIME/FREQ  LOAD STEP  SUBSTEP  CUMULATIVE')",
                            file=file, field="SET,LIST")
    if not table:
        raise ModeFileError("SET,LIST table without rows", file=file, field="SET,LIST")
    return table


def _parse_nlist(lines: list[str], file: str) -> tuple[np.ndarray, np.ndarray]:
    """NLIST rows: node ids (n,) and coordinates (n, 3) in file units."""
    ids: list[int] = []
    xyz: list[list[float]] = []
    seen: dict[int, int] = {}
    ncols: int | None = None
    for idx, text in enumerate(lines):
        lineno = idx + 1
        tokens = text.split()
        if not tokens:
            continue
        m = _DSYS.search(text)
        if m and int(m.group(1)) != 0:
            raise ModeFileError(f"coordinates listed in display system DSYS={m.group(1)}; list "
                                "them with DSYS,0 (global Cartesian)", file=file, line=lineno,
                                field="DSYS")
        up = [t.upper() for t in tokens]
        if up[0] == "NODE" and up[1:4] == ["X", "Y", "Z"]:
            ncols = len(tokens)
            continue
        if ncols is None:
            continue
        if not is_int_token(tokens[0]) or _is_page_header(text):
            ncols = None
            continue
        if len(tokens) != ncols:
            raise ModeFileError(f"expected {ncols} columns (NODE X Y Z{' THXY THYZ THZX' if ncols == 7 else ''}), "
                                f"got {len(tokens)}", file=file, line=lineno, field="NLIST")
        nid = parse_int(tokens[0], file=file, line=lineno, field="NODE")
        if nid in seen:
            raise ModeFileError(f"node {nid} listed twice (first at line {seen[nid]})", file=file,
                                line=lineno, field="NODE")
        seen[nid] = lineno
        ids.append(nid)
        xyz.append([parse_float(t, file=file, line=lineno, field=a) for t, a in zip(tokens[1:4], "XYZ")])
    if not ids:
        raise ModeFileError("no NLIST table ('NODE  X  Y  Z')", file=file, field="NLIST")
    return np.array(ids, dtype=np.int64), np.array(xyz, dtype=float)
