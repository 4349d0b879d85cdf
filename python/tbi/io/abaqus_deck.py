"""Node coordinates and node sets from an ABAQUS-syntax input deck (ABAQUS, CalculiX).

Reads ``*NODE`` (coordinates, ``NSET=``), ``*NSET`` (lists, ``GENERATE``, references to
other sets) and follows ``*INCLUDE, INPUT=``. Everything else is skipped. Part/instance
decks are read when every part that defines nodes is instanced once without a
translation or rotation (then part node labels are the labels the ``.dat`` prints); other
assemblies raise :class:`~tbi.errors.ModeFileError` — pass coordinates explicitly then.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tbi.errors import ModeFileError
from tbi.io._parsing import is_int_token, parse_float, parse_int, read_text_lines

__all__ = ["AbaqusDeck", "read_abaqus_deck"]


@dataclass
class AbaqusDeck:
    """Nodes and node sets of an input deck, in the deck's length unit and axes.

    Attributes
    ----------
    file : path of the top-level deck.
    node_ids : (n,) int64 node labels in order of definition.
    coords : (n, 3) float coordinates (2-D decks get z = 0).
    nsets : upper-case set name -> (k,) int64 node labels, in deck order, without repeats.
    unresolved : upper-case set name -> why its members are not known (e.g. ``ELSET=``).
    transform_lines : ``(file, line)`` of ``*TRANSFORM`` cards: nodal systems in which a
        ``*NODE PRINT, GLOBAL=NO`` would print displacements.
    """

    file: str
    node_ids: np.ndarray
    coords: np.ndarray
    nsets: dict[str, np.ndarray] = field(default_factory=dict)
    unresolved: dict[str, str] = field(default_factory=dict)
    transform_lines: list[tuple[str, int]] = field(default_factory=list)

    def nset(self, name: str) -> np.ndarray:
        """Members of a node set (name case-insensitive); ``ModeFileError`` if not defined."""
        key = name.strip().upper()
        if key in self.nsets:
            return self.nsets[key]
        if key in self.unresolved:
            raise ModeFileError(f"node set {name!r} cannot be read: {self.unresolved[key]}",
                                file=self.file, field=f"*NSET {name}")
        known = ", ".join(sorted(self.nsets)) or "none"
        raise ModeFileError(f"node set {name!r} is not defined (defined: {known})",
                            file=self.file, field=f"*NSET {name}")


@dataclass
class _Keyword:
    name: str
    params: dict[str, str]
    file: str
    line: int


def _split_keyword(text: str, file: str, line: int) -> _Keyword:
    parts = [p.strip() for p in text[1:].split(",")]
    params: dict[str, str] = {}
    for p in parts[1:]:
        if not p:
            continue
        key, _, value = p.partition("=")
        params[key.strip().upper()] = value.strip()
    return _Keyword(parts[0].upper(), params, file, line)


def _iter_cards(path: Path, depth: int = 0):
    """Yield ``(kind, text, file, line)`` with kind ``"keyword"`` or ``"data"``, following
    ``*INCLUDE``; comment lines (``**``) and blank lines are dropped."""
    if depth > 20:
        raise ModeFileError("*INCLUDE nested more than 20 levels deep", file=str(path))
    lines = read_text_lines(path)
    i = 0
    while i < len(lines):
        text = lines[i].strip()
        lineno = i + 1
        i += 1
        if not text or text.startswith("**"):
            continue
        if text.startswith("*"):
            # a keyword line ending in a comma continues on the next line
            while text.endswith(",") and i < len(lines) and not lines[i].lstrip().startswith("*"):
                text += lines[i].strip()
                i += 1
            kw = _split_keyword(text, str(path), lineno)
            if kw.name == "INCLUDE":
                target = kw.params.get("INPUT", "").strip('"')
                if not target:
                    raise ModeFileError("*INCLUDE without INPUT=", file=str(path), line=lineno,
                                        field="INPUT")
                inc = (path.parent / target) if not Path(target).is_absolute() else Path(target)
                yield from _iter_cards(inc, depth + 1)
                continue
            yield "keyword", text, str(path), lineno
        else:
            yield "data", text, str(path), lineno


# A *NSET, GENERATE range longer than this is a typo, not a bridge model.
MAX_GENERATED_NODES = 10_000_000


def read_abaqus_deck(path: str | Path) -> AbaqusDeck:
    """Read nodes and node sets of an ABAQUS/CalculiX input deck.

    Parameters
    ----------
    path : the ``.inp`` file.

    Raises
    ------
    ModeFileError
        Naming file, line and field for a malformed ``*NODE``/``*NSET`` line, a node defined
        twice, a coordinate system other than rectangular, or an unsupported assembly.
    """
    path = Path(path)
    ids: list[int] = []
    xyz: list[tuple[float, float, float]] = []
    defined_at: dict[int, tuple[str, int]] = {}
    nsets: dict[str, list[int]] = {}
    unresolved: dict[str, str] = {}
    part_nodes: dict[str, int] = {}          # part name -> number of nodes it defines
    instances: dict[str, list[_Keyword]] = {}  # part name -> its instances
    current: _Keyword | None = None
    current_part: str | None = None
    current_instance: _Keyword | None = None
    target_sets: list[str] = []
    transforms: list[tuple[str, int]] = []

    def add_to_sets(names: list[str], members: list[int]) -> None:
        for name in names:
            nsets.setdefault(name, []).extend(members)

    for kind, text, file, line in _iter_cards(path):
        if kind == "keyword":
            current = _split_keyword(text, file, line)
            name = current.name
            if name == "PART":
                current_part = current.params.get("NAME", "").upper()
                part_nodes.setdefault(current_part, 0)
            elif name == "END PART":
                current_part = None
            elif name == "INSTANCE":
                part = current.params.get("PART", "").upper()
                instances.setdefault(part, []).append(current)
                current_instance = current
            elif name == "END INSTANCE":
                current_instance = None
            elif name == "NODE":
                system = current.params.get("SYSTEM", "R").upper()
                if system != "R":
                    raise ModeFileError(f"*NODE, SYSTEM={system} is not supported (only rectangular)",
                                        file=file, line=line, field="SYSTEM")
                if "INPUT" in current.params:
                    raise ModeFileError("*NODE, INPUT= is not supported; use *INCLUDE",
                                        file=file, line=line, field="INPUT")
                target_sets = [current.params["NSET"].upper()] if "NSET" in current.params else []
                for s in target_sets:
                    nsets.setdefault(s, [])
            elif name == "TRANSFORM":
                transforms.append((file, line))
            elif name == "NSET":
                set_name = current.params.get("NSET", "").upper()
                if not set_name:
                    raise ModeFileError("*NSET without NSET=", file=file, line=line, field="NSET")
                if "ELSET" in current.params:
                    unresolved[set_name] = (f"defined from element set {current.params['ELSET']} "
                                            f"({file}, line {line}); list its nodes instead")
                nsets.setdefault(set_name, [])
            continue

        # data line
        if current is None:
            continue
        if current.name == "INSTANCE" and current_instance is not None:
            raise ModeFileError("instance translations/rotations are not supported; pass "
                                "coordinates explicitly", file=file, line=line,
                                field=f"*INSTANCE {current.params.get('NAME', '')}")
        tokens = [t.strip() for t in text.split(",")]
        while tokens and tokens[-1] == "":
            tokens.pop()
        if current.name == "NODE":
            if not 2 <= len(tokens) <= 7:
                raise ModeFileError(f"expected 'label, x[, y[, z]]', got {len(tokens)} fields",
                                    file=file, line=line, field="*NODE")
            nid = parse_int(tokens[0], file=file, line=line, field="node label")
            c = [parse_float(t, file=file, line=line, field=f"*NODE {axis}")
                 for t, axis in zip(tokens[1:4], "xyz")]
            c += [0.0] * (3 - len(c))
            if nid in defined_at:
                f0, l0 = defined_at[nid]
                raise ModeFileError(f"node {nid} is defined twice (first at {f0}, line {l0})",
                                    file=file, line=line, field="node label")
            defined_at[nid] = (file, line)
            ids.append(nid)
            xyz.append((c[0], c[1], c[2]))
            if current_part is not None:
                part_nodes[current_part] += 1
            add_to_sets(target_sets, [nid])
        elif current.name == "NSET":
            set_name = current.params["NSET"].upper()
            if set_name in unresolved:
                continue
            if "GENERATE" in current.params:
                if len(tokens) not in (2, 3):
                    raise ModeFileError(f"GENERATE expects 'first, last[, step]', got {len(tokens)} fields",
                                        file=file, line=line, field=f"*NSET {set_name}")
                a, b = (parse_int(t, file=file, line=line, field=f"*NSET {set_name}") for t in tokens[:2])
                step = parse_int(tokens[2], file=file, line=line, field=f"*NSET {set_name}") if len(tokens) == 3 else 1
                if step <= 0 or b < a:
                    raise ModeFileError(f"GENERATE {a}, {b}, {step} is empty", file=file, line=line,
                                        field=f"*NSET {set_name}")
                if (b - a) // step + 1 > MAX_GENERATED_NODES:
                    raise ModeFileError(f"GENERATE {a}, {b}, {step} makes {(b - a) // step + 1} labels, more than "
                                        f"{MAX_GENERATED_NODES}", file=file, line=line, field=f"*NSET {set_name}")
                add_to_sets([set_name], list(range(a, b + 1, step)))
                continue
            members: list[int] = []
            for t in tokens:
                if is_int_token(t):
                    members.append(parse_int(t, file=file, line=line, field=f"*NSET {set_name}"))
                elif t.upper() in nsets and t.upper() not in unresolved:
                    members.extend(nsets[t.upper()])
                else:
                    raise ModeFileError(f"{t!r} is neither a node label nor a node set defined above",
                                        file=file, line=line, field=f"*NSET {set_name}")
            add_to_sets([set_name], members)

    for part, count in part_nodes.items():
        n_inst = len(instances.get(part, []))
        if count and n_inst > 1:
            kw = instances[part][1]
            raise ModeFileError(f"part {part} with nodes is instanced {n_inst} times; node labels "
                                "are then ambiguous - pass coordinates explicitly",
                                file=kw.file, line=kw.line, field="*INSTANCE")

    if not ids:
        raise ModeFileError("no *NODE data in the deck", file=str(path), field="*NODE")
    dedup = {name: np.array(list(dict.fromkeys(m)), dtype=np.int64) for name, m in nsets.items()
             if name not in unresolved}
    return AbaqusDeck(file=str(path), node_ids=np.array(ids, dtype=np.int64),
                      coords=np.array(xyz, dtype=float), nsets=dedup, unresolved=unresolved,
                      transform_lines=transforms)
