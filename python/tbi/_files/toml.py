"""The one TOML layer of tbi: validating reads whose errors name file, line and field, and writes.

``tomllib`` gives line numbers for syntax errors only. To point a semantic error (a negative
load, an unknown key) at its line, :class:`KeyLines` scans the raw text for table headers and
``key =`` starts; it never reads values. :class:`TomlFile` reads a file (or a text), parses it
and offers typed checks of single values (``number``, ``string`` …) and of keys of a table
(``get_number``, ``get_string`` …), each raising the caller's :class:`~tbi.errors.InputError`
subclass. :func:`dumps` writes through ``tomli-w``: every float is written with the shortest
digits that read back to the same float.
"""

from __future__ import annotations

import math
import numbers as _numbers
import re
import tomllib
from pathlib import Path
from typing import Any, TypedDict

from .text import decode_utf8

import tomli_w

from ..errors import InputError

_HEADER_RE = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\-]+)\s*\]\]?\s*(#.*)?$")
_KEY_RE = re.compile(r"^\s*([A-Za-z0-9_\-]+)\s*=")
_DECODE_LINE_RE = re.compile(r"at line (\d+)")

#: Marks a getter argument as not given: the key is then required.
REQUIRED: Any = ...


class Place(TypedDict):
    """The ``table`` and ``[[table]]`` ``index`` of a value, passed to the checks as ``**place``."""

    table: str
    index: int | None


class KeyPlace(Place):
    """A :class:`Place` with the ``key`` of the value."""

    key: str | None


class _At(KeyPlace):
    field: str | None


class KeyLines:
    """Line number of each key of a TOML text, per table and array-of-tables index."""

    def __init__(self, text: str) -> None:
        self._lines: dict[tuple[str, int | None, str | None], int] = {}
        table, index = "", None
        counts: dict[str, int] = {}
        for lineno, raw in enumerate(text.splitlines(), start=1):
            header = _HEADER_RE.match(raw)
            if header:
                table = header.group(2)
                if header.group(1) == "[[":
                    index = counts.get(table, 0)
                    counts[table] = index + 1
                else:
                    index = None
                self._lines.setdefault((table, index, None), lineno)
                continue
            key = _KEY_RE.match(raw)
            if key:
                self._lines.setdefault((table, index, key.group(1)), lineno)

    def line(self, key: str | None, table: str = "", index: int | None = None) -> int | None:
        """Line of ``key`` in ``[table]`` (or the ``index``-th ``[[table]]``), else its header's."""
        found = self._lines.get((table, index, key))
        if found is None and table:
            found = self._lines.get((table, index, None))
        return found


def field_name(key: str | None, table: str = "", index: int | None = None) -> str | None:
    """The dotted name of a field in messages: ``span[2].EI``, ``update.e_mac``, ``name``."""
    where = table if index is None else f"{table}[{index}]"
    return ".".join(p for p in (where, key) if p) or None


def _bound(x: float) -> str:
    return f"{x:g}"


class TomlFile:
    """A TOML document, parsed, with checks that raise ``error_type`` naming file, line and field.

    Parameters
    ----------
    path : the file, read as UTF-8.
    error_type : the :class:`InputError` subclass raised by every check.

    Attributes
    ----------
    file : the file name used in messages.
    path : the file as a :class:`~pathlib.Path`.
    text : the raw text.
    data : the parsed document (``dict``).
    lines : the :class:`KeyLines` of the text.

    Every check takes the place of the value: ``key``, the ``table`` it is in and the
    ``index`` of the ``[[table]]`` entry (or ``None``); ``field`` overrides the dotted name
    (:func:`field_name`) shown in the message.
    """

    def __init__(self, path: str | Path, error_type: type[InputError] = InputError) -> None:
        file = str(path)
        try:
            raw = Path(path).read_bytes()
        except OSError as exc:
            raise error_type(f"cannot read the file ({exc.strerror or exc})", file=file) from None
        self._parse(decode_utf8(raw, file=file, error_type=error_type), file, error_type)

    @classmethod
    def from_text(cls, text: str, *, file: str = "<string>",
                  error_type: type[InputError] = InputError) -> TomlFile:
        """A document from TOML text; ``file`` names it in messages."""
        self = cls.__new__(cls)
        self._parse(text, file, error_type)
        return self

    def _parse(self, text: str, file: str, error_type: type[InputError]) -> None:
        self.file = file
        self.path = Path(file)
        self.error_type = error_type
        self.text = text
        try:
            self.data: dict[str, Any] = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            found = _DECODE_LINE_RE.search(str(exc))
            raise error_type(f"not valid TOML ({exc})", file=file,
                             line=int(found.group(1)) if found else None) from None
        self.lines = KeyLines(text)

    # -- errors ------------------------------------------------------------------------------
    def error(self, reason: str, key: str | None = None, table: str = "", index: int | None = None, *,
              field: str | None = None) -> InputError:
        """An error at ``key`` of ``[table]`` (or the ``index``-th ``[[table]]``)."""
        return self.error_type(reason, file=self.file, line=self.lines.line(key, table, index),
                               field=field if field is not None else field_name(key, table, index))

    def check_keys(self, mapping: dict, known, *, table: str = "", index: int | None = None,
                   prefix: str | None = None) -> None:
        """Refuse keys not in ``known``: a misspelt key must not be silently ignored."""
        for key in mapping:
            if key not in known:
                listed = ", ".join(sorted(known)) if isinstance(known, (set, frozenset)) else ", ".join(known)
                raise self.error(f"unknown key (known: {listed})", key, table, index,
                                 field=None if prefix is None else prefix + key)

    def check_format(self, expected: str, key: str = "format") -> None:
        """Require ``format = expected`` (the layout version) if the key is present."""
        found = self.data.get(key, expected)
        if found != expected:
            raise self.error(f"this reader understands {key} {expected!r}, got {found!r}", key)

    # -- checks of one value -------------------------------------------------------------------
    def number(self, value: Any, *, key: str | None, table: str = "", index: int | None = None,
               field: str | None = None, positive: bool = False, non_negative: bool = False,
               above: float | None = None, minimum: float | None = None, maximum: float | None = None,
               allow_inf: bool = False) -> float:
        """A real number (int or float, never bool), finite unless ``allow_inf`` (then +inf too).

        ``positive`` (> 0), ``non_negative`` (>= 0), ``above`` (> bound), ``minimum`` and
        ``maximum`` (inclusive) are range checks.
        """
        where: _At = {"key": key, "table": table, "index": index, "field": field}
        if isinstance(value, bool) or not isinstance(value, _numbers.Real):
            raise self.error(f"must be a number, got {value!r}", **where)
        v = float(value)
        if math.isnan(v) or (math.isinf(v) and not (allow_inf and v > 0)):
            raise self.error(f"must be a finite number{' or inf' if allow_inf else ''}, got {value!r}", **where)
        if positive and not v > 0:
            raise self.error(f"must be positive, got {value!r}", **where)
        if non_negative and v < 0:
            raise self.error(f"must be >= 0, got {value!r}", **where)
        if above is not None and not v > above:
            raise self.error(f"must be > {_bound(above)}, got {value!r}", **where)
        if minimum is not None and v < minimum:
            raise self.error(f"must be >= {_bound(minimum)}, got {value!r}", **where)
        if maximum is not None and v > maximum:
            raise self.error(f"must be <= {_bound(maximum)}, got {value!r}", **where)
        return v

    def integer(self, value: Any, *, key: str | None, table: str = "", index: int | None = None,
                field: str | None = None, minimum: int | None = None) -> int:
        """A whole number (never bool), at least ``minimum`` if given."""
        if isinstance(value, bool) or not isinstance(value, int) or (minimum is not None and value < minimum):
            kind = "an integer" if minimum is None else f"an integer >= {minimum}"
            raise self.error(f"must be {kind}, got {value!r}", key, table, index, field=field)
        return value

    def string(self, value: Any, *, key: str | None, table: str = "", index: int | None = None,
               field: str | None = None, non_empty: bool = False,
               choices: tuple[str, ...] | None = None) -> str:
        """A string; not blank if ``non_empty``; one of ``choices`` if given."""
        if not isinstance(value, str) or (non_empty and not value.strip()):
            kind = "a non-empty string" if non_empty else "a string"
            raise self.error(f"must be {kind}, got {value!r}", key, table, index, field=field)
        if choices is not None and value not in choices:
            raise self.error(f"{value!r} is not one of {', '.join(choices)}", key, table, index, field=field)
        return value

    def boolean(self, value: Any, *, key: str | None, table: str = "", index: int | None = None,
                field: str | None = None) -> bool:
        if not isinstance(value, bool):
            raise self.error(f"must be true or false, got {value!r}", key, table, index, field=field)
        return value

    def numbers(self, value: Any, *, key: str | None, table: str = "", index: int | None = None,
                field: str | None = None, length: tuple[int, ...] | None = None, non_empty: bool = False,
                **checks: Any) -> list[float]:
        """An array of numbers, each checked as :meth:`number` (``checks``) under ``field[i]``."""
        name = field if field is not None else field_name(key, table, index)
        if not isinstance(value, list) or (non_empty and not value):
            kind = "a non-empty array" if non_empty else "an array"
            raise self.error(f"must be {kind} of numbers, got {value!r}", key, table, index, field=name)
        if length is not None and len(value) not in length:
            raise self.error(f"must have {' or '.join(map(str, length))} entries, got {len(value)}", key, table,
                             index, field=name)
        return [self.number(x, key=key, table=table, index=index, field=f"{name}[{i}]", **checks)
                for i, x in enumerate(value)]

    # -- checks of a key of a table --------------------------------------------------------------
    def _lookup(self, mapping: dict, key: str, table: str, index: int | None, default: Any) -> tuple[bool, Any]:
        if key in mapping:
            return True, mapping[key]
        if default is REQUIRED:
            raise self.error("missing (required)", key, table, index)
        return False, default

    def get_number(self, mapping: dict, key: str, *, table: str = "", index: int | None = None,
                   default: Any = REQUIRED, **checks: Any) -> Any:
        """``mapping[key]`` checked as :meth:`number`; ``default`` if absent (required if not given)."""
        found, v = self._lookup(mapping, key, table, index, default)
        return self.number(v, key=key, table=table, index=index, **checks) if found else v

    def get_integer(self, mapping: dict, key: str, *, table: str = "", index: int | None = None,
                    default: Any = REQUIRED, **checks: Any) -> Any:
        found, v = self._lookup(mapping, key, table, index, default)
        return self.integer(v, key=key, table=table, index=index, **checks) if found else v

    def get_string(self, mapping: dict, key: str, *, table: str = "", index: int | None = None,
                   default: Any = REQUIRED, **checks: Any) -> Any:
        found, v = self._lookup(mapping, key, table, index, default)
        return self.string(v, key=key, table=table, index=index, **checks) if found else v

    def get_boolean(self, mapping: dict, key: str, *, table: str = "", index: int | None = None,
                    default: Any = REQUIRED) -> Any:
        found, v = self._lookup(mapping, key, table, index, default)
        return self.boolean(v, key=key, table=table, index=index) if found else v

    def get_numbers(self, mapping: dict, key: str, *, table: str = "", index: int | None = None,
                    default: Any = REQUIRED, **checks: Any) -> Any:
        found, v = self._lookup(mapping, key, table, index, default)
        return self.numbers(v, key=key, table=table, index=index, **checks) if found else v

    def table(self, mapping: dict, key: str, *, table: str = "", required: bool = False) -> dict:
        """The sub-table ``mapping[key]`` (empty if absent and not ``required``)."""
        if key not in mapping:
            if required:
                raise self.error(f"missing table [{key}]", None, key)
            return {}
        v = mapping[key]
        if not isinstance(v, dict):
            raise self.error(f"must be a table [{key}], got {type(v).__name__}", key, table)
        return v

    def tables(self, mapping: dict, key: str, *, non_empty: bool = False) -> list[dict]:
        """The array of tables ``[[key]]`` (empty if absent and not ``non_empty``)."""
        v = mapping.get(key, [])
        if not isinstance(v, list) or not all(isinstance(t, dict) for t in v) or (non_empty and not v):
            raise self.error(f"must be {'one or more' if non_empty else 'an array of'} tables [[{key}]]", key)
        return v


# -- writing ------------------------------------------------------------------------------------
def _plain(value: Any) -> Any:
    """Numpy scalars and arrays and tuples as the Python values tomli-w writes."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return _plain(value.tolist())
    return value


def _is_table_array(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def _key(name: str) -> str:
    return tomli_w.dumps({name: 0}).split(" = ", 1)[0]


def _chunks(mapping: dict, prefix: str) -> list[str]:
    literals = {k: v for k, v in mapping.items() if not isinstance(v, dict) and not _is_table_array(v)}
    out = [tomli_w.dumps(literals)] if literals else []
    for k, v in mapping.items():
        name = f"{prefix}{_key(k)}"
        if isinstance(v, dict):
            out.append(f"\n[{name}]\n")
            out += _chunks(v, name + ".")
        elif _is_table_array(v):
            for item in v:
                out.append(f"\n[[{name}]]\n")
                out += _chunks(item, name + ".")
    return out


def dumps(data: dict, *, comment: str | None = None) -> str:
    """``data`` as TOML text: tables as ``[name]``, arrays of tables as ``[[name]]`` blocks.

    Floats keep every digit (they read back equal), ``nan`` and ``inf`` are TOML floats;
    numpy values are accepted. ``comment`` (one or more lines) is written first as ``#`` lines.
    """
    head = "".join(f"# {line}\n" for line in comment.splitlines()) if comment else ""
    return head + "".join(_chunks(_plain(data), "")).lstrip("\n")
