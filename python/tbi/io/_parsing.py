"""Token-level helpers shared by the text importers: numbers with a location on failure."""

from __future__ import annotations

import math
import re
from pathlib import Path

from tbi.errors import ModeFileError

# Fortran writes 1.0D+00 (UFF 164, old solvers); Python's float() rejects the D exponent.
_FORTRAN_EXPONENT = re.compile(r"(?<=[0-9.])[dD](?=[+-]?[0-9])")
_INT = re.compile(r"^[+-]?[0-9]+$")


def read_text_lines(path: str | Path) -> list[str]:
    """Lines of a text file without line ends; latin-1 so that no byte can fail to decode.

    Raises ``ModeFileError`` (naming the file) if it cannot be opened.
    """
    try:
        with open(path, encoding="latin-1", newline=None) as fh:
            return fh.read().splitlines()
    except OSError as exc:
        raise ModeFileError(f"cannot read file: {exc.strerror or exc}", file=str(path)) from exc


def is_int_token(token: str) -> bool:
    """True for a plain integer such as ``102`` or ``-3``."""
    return bool(_INT.match(token))


def parse_float(token: str, *, file: str, line: int | None, field: str) -> float:
    """A finite float from one token (Fortran ``D`` exponents accepted).

    Raises
    ------
    ModeFileError
        Naming ``file``, ``line`` and ``field`` if the token is not a number or not finite.
    """
    text = _FORTRAN_EXPONENT.sub("E", token.strip())
    try:
        value = float(text)
    except ValueError:
        raise ModeFileError(f"not a number: {token!r}", file=file, line=line, field=field) from None
    if not math.isfinite(value):
        raise ModeFileError(f"non-finite value {token!r}", file=file, line=line, field=field)
    return value


# Node and element labels are stored as int64 (as in the native mode file).
INT64_MIN, INT64_MAX = -(2**63), 2**63 - 1


def parse_int(token: str, *, file: str, line: int | None, field: str) -> int:
    """A 64-bit integer from one token; raises ``ModeFileError`` naming the location otherwise."""
    if not is_int_token(token.strip()):
        raise ModeFileError(f"not an integer: {token!r}", file=file, line=line, field=field)
    value = int(token)
    if not INT64_MIN <= value <= INT64_MAX:
        raise ModeFileError(f"{token.strip()} is outside the 64-bit integer range", file=file, line=line,
                            field=field)
    return value


def looks_numeric(token: str) -> bool:
    """True if the token parses as a (possibly non-finite) float, Fortran exponents included."""
    try:
        float(_FORTRAN_EXPONENT.sub("E", token))
    except ValueError:
        return False
    return True


def squeeze(text: str) -> str:
    """Upper-case text with all whitespace removed, for matching letter-spaced banners.

    ABAQUS and CalculiX write banners as ``E I G E N V A L U E    O U T P U T`` with a
    solver-specific number of spaces; ``squeeze`` maps both to ``EIGENVALUEOUTPUT``.
    """
    return "".join(text.split()).upper()
