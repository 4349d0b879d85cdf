"""One entry point for measured data: a sidecar, an HDF5 archive, or a folder of them."""

from __future__ import annotations

import logging
import os
import re
from pathlib import Path
from typing import Iterable

from ..errors import InputError
from .hdf5 import read_hdf5
from .passage import Passage
from .sidecar import FORMAT, read_passage

log = logging.getLogger(__name__)

HDF5_SUFFIXES = (".h5", ".hdf5")


def _natural_key(s: str):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", s)]


def _is_sidecar(path: Path) -> bool:
    try:
        head = path.read_text(encoding="utf-8")[:4000]
    except (OSError, UnicodeDecodeError):
        return False
    return re.search(r'^\s*format\s*=\s*"' + re.escape(FORMAT) + '"', head, re.M) is not None


def load_passages(source: str | os.PathLike | Iterable[str | os.PathLike]) -> list[Passage]:
    """Read measured passages.

    Parameters
    ----------
    source : a passage sidecar (``.toml``), an HDF5 archive (``.h5``/``.hdf5``), a folder
        (every sidecar with ``format = "tbi.passage/1"`` and every archive in it, not
        recursive), or a list of those.

    Returns
    -------
    list of Passage, in natural order of their ids (P2 before P10); ids must be unique.
    """
    if isinstance(source, (str, os.PathLike)):
        sources = [Path(source)]
    else:
        sources = [Path(s) for s in source]
    passages: list[Passage] = []
    for path in sources:
        if path.is_dir():
            files = sorted(p for p in path.iterdir() if p.is_file())
            sidecars = [p for p in files if p.suffix.lower() == ".toml" and _is_sidecar(p)]
            archives = [p for p in files if p.suffix.lower() in HDF5_SUFFIXES]
            if not sidecars and not archives:
                raise InputError(f"no passage sidecar (format = \"{FORMAT}\") or HDF5 archive in the folder",
                                 file=str(path))
            for p in sidecars:
                passages.append(read_passage(p))
            for p in archives:
                passages += read_hdf5(p)
        elif path.suffix.lower() in HDF5_SUFFIXES:
            passages += read_hdf5(path)
        elif path.suffix.lower() == ".toml":
            passages.append(read_passage(path))
        elif not path.exists():
            raise InputError("file not found", file=str(path))
        else:
            raise InputError(f"unknown kind of file {path.suffix!r}: give a passage sidecar (.toml), an HDF5 "
                             "archive (.h5) or a folder", file=str(path))
    seen: dict[str, str] = {}
    for passage in passages:
        if passage.id in seen:
            raise InputError(f"passage id {passage.id!r} appears twice ({seen[passage.id]} and {passage.source})",
                             file=passage.source)
        seen[passage.id] = passage.source
    passages.sort(key=lambda p: _natural_key(p.id))
    log.info("read %d passage(s)", len(passages))
    return passages
