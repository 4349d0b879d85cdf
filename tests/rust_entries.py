"""The Python entry points of the binding's Rust source (`#[pyfunction]`, `#[pymethods]` and
the `#[pyo3(get)]` fields of `#[pyclass]` structs), and whether each body runs entirely inside the
panic guard `guarded(py, ...)`.

A `#[pyo3(get)]` field has no body of the binding's: PyO3 generates its getter, which converts
the field's value to a Python object and runs no code of tbi's, so it counts as guarded.

A small scanner, not a Rust parser: comments, strings and char literals are blanked out first
(same length, so offsets stay valid), then braces and parentheses are matched on what is left.
That is enough for the binding's style of code; anything it cannot place (an entry whose Python
name it cannot tell) shows up as a mismatch against the compiled module in the test.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Entry:
    """One Python-visible entry: `owner` is the Python class name, or "" for a module function."""

    owner: str
    name: str
    file: str
    line: int
    guarded: bool

    @property
    def qualname(self) -> str:
        return f"{self.owner}.{self.name}" if self.owner else self.name


def blank_literals(src: str) -> str:
    """`src` with the contents of comments, strings and char literals replaced by spaces."""
    out = list(src)
    i, n = 0, len(src)

    def blank(a: int, b: int) -> None:
        for k in range(a, b):
            if out[k] != "\n":
                out[k] = " "

    while i < n:
        c = src[i]
        if src.startswith("//", i):
            j = src.find("\n", i)
            j = n if j < 0 else j
            blank(i, j)
            i = j
        elif src.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if src.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif src.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            blank(i, j)
            i = j
        elif (m := re.match(r'b?r(#*)"', src[i:])) and (i == 0 or not (src[i - 1].isalnum() or src[i - 1] == "_")):
            end = src.find('"' + m.group(1), i + m.end())
            j = n if end < 0 else end + 1 + len(m.group(1))
            blank(i + 1, j - 1)
            i = j
        elif c == '"':
            j = i + 1
            while j < n and src[j] != '"':
                j += 2 if src[j] == "\\" else 1
            blank(i + 1, j)
            i = j + 1
        elif c == "'":
            # A char literal ('x', '\n', '\u{..}'), else a lifetime ('py).
            m = re.match(r"'(\\u\{[0-9a-fA-F]+\}|\\.|[^\\'])'", src[i:])
            if m:
                blank(i + 1, i + m.end() - 1)
                i += m.end()
            else:
                i += 1
        else:
            i += 1
    return "".join(out)


def _matching(text: str, start: int, open_: str, close: str) -> int:
    """Index of the bracket closing the one at `start`."""
    depth = 0
    for k in range(start, len(text)):
        if text[k] == open_:
            depth += 1
        elif text[k] == close:
            depth -= 1
            if depth == 0:
                return k
    raise ValueError(f"unbalanced {open_!r} at offset {start}")


_FN = re.compile(r"\bfn\s+([A-Za-z_][A-Za-z0-9_]*)")
_PYO3_NAME = re.compile(r'#\[pyo3\([^\]]*\bname\s*=\s*"([^"]+)"')
_PYFUNCTION_NAME = re.compile(r'#\[pyfunction\([^\]]*\bname\s*=\s*"([^"]+)"')
_FIELD_GETTER = re.compile(r"#\[pyo3\(([^\]]*)\)\]\s*(?:pub(?:\([^)]*\))?\s+)?([A-Za-z_][A-Za-z0-9_]*)\s*:")
_GETTER_NAME = re.compile(r"#\[getter\(\s*([A-Za-z_][A-Za-z0-9_]*)\s*\)\]")


def _body_is_guarded(masked: str, body_open: int, body_close: int) -> bool:
    """The body `{ ... }` is one expression `guarded(py, ...)` and nothing else."""
    inner_start = body_open + 1
    m = re.compile(r"\s*guarded\s*\(\s*py\s*,").match(masked, inner_start)
    if not m:
        return False
    call_close = _matching(masked, masked.index("(", m.start()), "(", ")")
    return masked[call_close + 1 : body_close].strip() == ""


def _entry(src: str, masked: str, attrs: str, fn_at: int, owner: str, file: str) -> Entry:
    m = _FN.match(masked, fn_at)
    assert m is not None
    name = m.group(1)
    # Attribute arguments are strings, blanked in `masked`: read them from the source.
    if (pm := _PYO3_NAME.search(attrs)) is not None:
        name = pm.group(1)
    elif (fm := _PYFUNCTION_NAME.search(attrs)) is not None:
        name = fm.group(1)
    elif (gm := _GETTER_NAME.search(attrs)) is not None:
        name = gm.group(1)
    elif re.search(r"#\[new\]", attrs):
        name = "__new__"
    body_open = masked.index("{", m.end())
    body_close = _matching(masked, body_open, "{", "}")
    return Entry(
        owner=owner,
        name=name,
        file=file,
        line=src.count("\n", 0, fn_at) + 1,
        guarded=_body_is_guarded(masked, body_open, body_close),
    )


def _attributes_before(src: str, masked: str, at: int) -> str:
    """The attribute text (source, not masked) between the previous item and `at`."""
    k = at
    while k > 0 and masked[k - 1] not in "{};":
        k -= 1
    return src[k:at]


def scan_source(src: str, file: str = "<string>") -> tuple[list[Entry], dict[str, str]]:
    """The entries of one Rust file, and its map from Rust type to Python class name."""
    masked = blank_literals(src)
    classes: dict[str, str] = {}
    field_entries: list[Entry] = []
    for m in re.finditer(r"#\[pyclass\b", masked):
        close = _matching(masked, m.start() + 1, "[", "]")
        attr = src[m.start() : close + 1]
        sm = re.compile(r"\s*(?:#\[[^\]]*\]\s*)*(?:pub(?:\([^)]*\))?\s+)?(?:struct|enum)\s+(\w+)").match(
            masked, close + 1
        )
        entries_of_fields: list[Entry] = []
        if sm:
            nm = re.search(r'\bname\s*=\s*"([^"]+)"', attr)
            classes[sm.group(1)] = nm.group(1) if nm else sm.group(1)
            after = masked.find("{", sm.end())
            if after >= 0 and masked[sm.end() : after].strip() == "":
                body_close = _matching(masked, after, "{", "}")
                for fm in _FIELD_GETTER.finditer(src, after, body_close):
                    args = fm.group(1)
                    if not re.search(r"\bget\b", args):
                        continue
                    rename = re.search(r'\bname\s*=\s*"([^"]+)"', args)
                    entries_of_fields.append(Entry(owner=sm.group(1), name=rename.group(1) if rename else fm.group(2),
                                                   file=file, line=src.count("\n", 0, fm.start()) + 1, guarded=True))
        field_entries.extend(entries_of_fields)
    entries: list[Entry] = list(field_entries)
    for m in re.finditer(r"#\[pyfunction\b[^\]]*\]", masked):
        fn = _FN.search(masked, m.end())
        assert fn is not None, f"{file}: #[pyfunction] without a fn"
        entries.append(_entry(src, masked, src[m.start() : fn.start()], fn.start(), "", file))
    for m in re.finditer(r"#\[pymethods\]\s*impl\s+(\w+)\s*\{", masked):
        rust_type = m.group(1)
        block_open = m.end() - 1
        block_close = _matching(masked, block_open, "{", "}")
        k = block_open + 1
        while (fn := _FN.search(masked, k, block_close)) is not None:
            body_open = masked.index("{", fn.end())
            attrs = _attributes_before(src, masked, fn.start())
            entries.append(_entry(src, masked, attrs, fn.start(), rust_type, file))
            k = _matching(masked, body_open, "{", "}") + 1
    return entries, classes


def scan_crate(src_dir: Path) -> list[Entry]:
    """Every entry of the crate's source files, methods named by their Python class."""
    entries: list[Entry] = []
    classes: dict[str, str] = {}
    for path in sorted(src_dir.rglob("*.rs")):
        found, cls = scan_source(path.read_text(encoding="utf-8"), str(path))
        entries += found
        classes.update(cls)
    return [
        Entry(classes.get(e.owner, e.owner), e.name, e.file, e.line, e.guarded) if e.owner else e for e in entries
    ]
