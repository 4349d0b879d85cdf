"""Neutral in-memory form of a set of mass-normalised bridge modes.

Every importer (native file, ANSYS, ABAQUS/CalculiX, UFF, the Python FE model)
produces a :class:`ModeData`; :class:`tbi.Bridge` is built from one. Units are SI
(m, kg, s, rad) and shapes are mass-normalised (ψᵀ M ψ = 1).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from .._repr import ShortRepr, describe

#: Names of the nodal components a shape may carry, in file order.
COMPONENTS: tuple[str, ...] = ("ux", "uy", "uz", "rx", "ry", "rz")

SetKind = Literal["rail", "points", "nodes"]


@dataclass(frozen=True)
class NodeSet:
    """A named, ordered list of node ids.

    ``kind="rail"``: the nodes of one rail line, in increasing x (the train runs
    towards +x). ``kind="points"``: output points. ``kind="nodes"``: any other group.
    """

    kind: SetKind
    node_ids: np.ndarray  # (k,) int64


@dataclass(repr=False)
class ModeData(ShortRepr):
    """Mass-normalised modes of a bridge.

    Attributes
    ----------
    node_ids : (n,) int64, unique node ids.
    coords : (n, 3) float, node coordinates x, y, z [m].
    frequencies_hz : (m,) float, natural frequencies [Hz], positive.
    damping : (m,) float or None, modal damping ratios ζ [-]; None (or a NaN entry) = not given.
    shapes : dict component -> (m, n) float. Component names from
        :data:`COMPONENTS`; ``"uz"`` is required. Translations in m, rotations in
        rad, per unit modal amplitude of a mass-normalised mode (units m/√kg·… in SI).
    sets : dict name -> :class:`NodeSet`.
    source : free text describing where the modes came from (file, solver, units).
    """

    node_ids: np.ndarray
    coords: np.ndarray
    frequencies_hz: np.ndarray
    shapes: dict[str, np.ndarray]
    sets: dict[str, NodeSet] = field(default_factory=dict)
    damping: np.ndarray | None = None
    source: str = ""

    def _summary_items(self) -> list[tuple[str, str]]:
        f = ", ".join(f"{v:.3g}" for v in self.frequencies_hz[:6]) + (", …" if self.frequencies_hz.size > 6 else "")
        sets = ", ".join(f"{n} ({s.kind}, {len(s.node_ids)})" for n, s in list(self.sets.items())[:4])
        if len(self.sets) > 4:
            sets += f", … ({len(self.sets)} sets)"
        return [("", f"{self.frequencies_hz.size} modes [{f}] Hz"), ("nodes", str(self.node_ids.size)),
                ("components", " ".join(self.shapes)), ("sets", sets or "none"),
                ("damping", "from file" if self.damping is not None else "not given"),
                ("source", describe(self.source))]

    @property
    def n_modes(self) -> int:
        return int(self.frequencies_hz.shape[0])

    @property
    def n_nodes(self) -> int:
        return int(self.node_ids.shape[0])

    def validate(self) -> None:
        """Raise ``ValueError`` naming the field if the arrays are inconsistent."""
        n, m = self.n_nodes, self.n_modes
        if self.coords.shape != (n, 3):
            raise ValueError(f"coords: shape {self.coords.shape}, expected ({n}, 3)")
        if len(np.unique(self.node_ids)) != n:
            raise ValueError("node_ids: duplicate node ids")
        if "uz" not in self.shapes:
            raise ValueError("shapes: component 'uz' is required")
        for comp, arr in self.shapes.items():
            if comp not in COMPONENTS:
                raise ValueError(f"shapes: unknown component {comp!r}, expected one of {COMPONENTS}")
            if arr.shape != (m, n):
                raise ValueError(f"shapes[{comp!r}]: shape {arr.shape}, expected ({m}, {n})")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"shapes[{comp!r}]: non-finite value")
        if not np.all(np.isfinite(self.frequencies_hz)) or np.any(self.frequencies_hz <= 0):
            raise ValueError("frequencies_hz: must be finite and positive")
        if self.damping is not None:
            if self.damping.shape != (m,):
                raise ValueError(f"damping: shape {self.damping.shape}, expected ({m},)")
            given = self.damping[~np.isnan(self.damping)]
            if not np.all(np.isfinite(given)) or np.any(given < 0) or np.any(given >= 1):
                raise ValueError("damping: ratios must be in [0, 1) (NaN = not given)")
        known = set(self.node_ids.tolist())
        for name, s in self.sets.items():
            missing = [int(i) for i in s.node_ids if int(i) not in known]
            if missing:
                raise ValueError(f"sets[{name!r}]: unknown node ids {missing[:5]}")
