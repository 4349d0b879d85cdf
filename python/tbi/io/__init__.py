"""Reading and writing bridge modes: the native format and importers of solver exports.

All readers return a :class:`ModeData` in SI units, mass-normalised.
"""

from __future__ import annotations

import errno
import inspect
import os
from pathlib import Path
from typing import Callable

from tbi.errors import ModeFileError

from .abaqus import read_abaqus_dat
from .abaqus_deck import AbaqusDeck, read_abaqus_deck
from .ansys import read_ansys_listing
from .modedata import COMPONENTS, ModeData, NodeSet
from .native import read_modes, write_modes
from .node_selection import NodeSelector, rail_lines, select_nodes
from .units import UNIT_SYSTEMS, UnitSystem, unit_system

__all__ = ["COMPONENTS", "UNIT_SYSTEMS", "AbaqusDeck", "ModeData", "NodeSelector", "NodeSet", "UnitSystem",
           "rail_lines", "read", "read_abaqus_dat", "read_abaqus_deck", "read_ansys_listing", "read_ansys_rst",
           "read_modes", "read_uff", "select_nodes", "unit_system", "write_modes", "write_uff"]


def read_uff(path, **options) -> ModeData:
    """UFF datasets 2411 + 55 (needs pyuff); see :func:`tbi.io.uff.read_uff`."""
    from .uff import read_uff as _read

    return _read(path, **options)


def write_uff(path, data: ModeData, **options):
    """Write UFF datasets 2411 + 55 (needs pyuff); see :func:`tbi.io.uff.write_uff`."""
    from .uff import write_uff as _write

    return _write(path, data, **options)


def read_ansys_rst(path, **options) -> ModeData:
    """ANSYS .rst result file (needs the optional ansys-mapdl-reader); see :mod:`tbi.io.rst`."""
    from .rst import read_ansys_rst as _read

    return _read(path, **options)

_NATIVE_SUFFIXES = {".modes", ".tbi"}


def read(path: str | os.PathLike, *, format: str = "auto", **options) -> ModeData:
    """Read modes from ``path`` in ``format``: "tbi" (native), "ansys", "abaqus",
    "calculix", "uff" or "rst"; "auto" = native for .modes/.tbi files."""
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, "a folder, not a mode file", str(path))
    fmt = format
    if fmt == "auto":
        if path.suffix.lower() in _NATIVE_SUFFIXES:
            fmt = "tbi"
        else:
            raise ModeFileError(f"cannot tell the format from the suffix {path.suffix!r}; "
                                "pass format='tbi'|'ansys'|'abaqus'|'calculix'|'uff'|'rst'", file=str(path),
                                field="format")
    # OSError subclasses keep `except FileNotFoundError` working; their text names the file in
    # tbi's words rather than the core's "os error 2".
    if not path.exists():
        raise FileNotFoundError(errno.ENOENT, "no such file", str(path))
    if fmt == "tbi":
        if options:
            raise ModeFileError(f"native mode files take no import options, got {sorted(options)}", file=str(path),
                                field="format")
        return read_modes(path)
    readers = _importers()
    if fmt not in readers:
        raise ModeFileError(f"{format!r}, expected 'auto', 'tbi' or one of {sorted(readers)}", file=str(path),
                            field="format")
    reader = readers[fmt]
    missing = _missing_options(reader, options)
    if missing:
        raise ModeFileError(f"format {fmt!r} needs the import option(s) {', '.join(missing)} (nothing in the "
                            "file states them; in a scenario give them as import_<option> in [bridge])",
                            file=str(path), field="format")
    return reader(path, **options)


def _missing_options(reader, options: dict) -> list[str]:
    """Required keyword-only parameters of an importer that ``options`` does not give."""
    params = inspect.signature(reader).parameters.values()
    return [p.name for p in params
            if p.kind is inspect.Parameter.KEYWORD_ONLY and p.default is inspect.Parameter.empty
            and p.name not in options]


def _importers() -> dict[str, Callable[..., ModeData]]:
    """Importers by format name (imported lazily: some need optional packages)."""
    found: dict[str, Callable[..., ModeData]] = {}
    try:
        from . import ansys

        found["ansys"] = ansys.read_ansys_listing
    except ImportError:
        pass
    try:
        from . import abaqus

        found["abaqus"] = abaqus.read_abaqus_dat
        found["calculix"] = abaqus.read_abaqus_dat
    except ImportError:
        pass
    try:
        from . import uff

        found["uff"] = uff.read_uff
    except ImportError:
        pass
    try:
        from . import rst

        found["rst"] = rst.read_ansys_rst
    except ImportError:
        pass
    return found
