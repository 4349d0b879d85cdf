"""Node sets built from coordinates: rail lines and output points chosen by a rule.

A :class:`NodeSelector` is a rule such as "nodes with y = +0.7175 m (and z = 0), sorted by x";
importers evaluate it on the imported nodes in SI and tbi axes (after unit and axis
conversion), so a rule is written once in bridge coordinates whatever the FE model's units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _core
from .modedata import NodeSet, SetKind

__all__ = ["NodeSelector", "select_nodes", "rail_lines", "STANDARD_GAUGE_HALF_M"]

#: Half the transverse distance between the two rails of a standard-gauge track, b₁ [m].
STANDARD_GAUGE_HALF_M = _core.STANDARD_HALF_GAUGE_M

_AXES = {"x": 0, "y": 1, "z": 2}
Bound = float | tuple[float, float] | None


@dataclass(frozen=True)
class NodeSelector:
    """Select the nodes whose coordinates match, and order them.

    Parameters
    ----------
    kind : ``"rail"`` (ordered by increasing x, x must be strictly increasing),
        ``"points"`` or ``"nodes"``.
    x, y, z : a coordinate value [m] matched within ``tol``, a ``(min, max)`` range [m]
        (inclusive, widened by ``tol``), or None (any).
    tol : matching tolerance [m]. The default 1 mm suits node coordinates written with
        millimetre precision.
    sort_by : coordinate that orders the selected nodes (``"x"``, ``"y"`` or ``"z"``),
        ties broken by node id; ``None`` keeps increasing node id. Rails always use x.
    """

    kind: SetKind = "rail"
    x: Bound = None
    y: Bound = None
    z: Bound = None
    tol: float = 1e-3
    sort_by: str | None = "x"

    def select(self, node_ids: np.ndarray, coords: np.ndarray, *, name: str = "") -> NodeSet:
        """Evaluate the rule.

        Parameters
        ----------
        node_ids : (n,) int node ids.
        coords : (n, 3) float coordinates [m].
        name : set name used in error messages.

        Raises
        ------
        ValueError
            If no node matches, if ``sort_by`` is unknown, or if a rail has two nodes at the
            same x (within ``tol``) — usually a tolerance that also catches another line.
        """
        node_ids = np.asarray(node_ids, dtype=np.int64)
        coords = np.asarray(coords, dtype=float)
        label = f"sets[{name!r}]" if name else "NodeSelector"
        if not (np.isfinite(self.tol) and self.tol >= 0):
            raise ValueError(f"{label}: tol must be finite and >= 0, got {self.tol!r}")
        keep = np.ones(node_ids.shape[0], dtype=bool)
        for axis, bound in (("x", self.x), ("y", self.y), ("z", self.z)):
            if bound is None:
                continue
            c = coords[:, _AXES[axis]]
            if isinstance(bound, tuple):
                lo, hi = bound
                keep &= (c >= lo - self.tol) & (c <= hi + self.tol)
            else:
                keep &= np.abs(c - float(bound)) <= self.tol
        if not keep.any():
            raise ValueError(f"{label}: no node matches {self._describe()}")
        ids, xyz = node_ids[keep], coords[keep]
        sort_by = "x" if self.kind == "rail" else self.sort_by
        if sort_by is None:
            order = np.argsort(ids, kind="stable")
        elif sort_by in _AXES:
            order = np.lexsort((ids, xyz[:, _AXES[sort_by]]))
        else:
            raise ValueError(f"{label}: sort_by must be 'x', 'y', 'z' or None, got {sort_by!r}")
        ids, xyz = ids[order], xyz[order]
        if self.kind == "rail" and ids.size > 1:
            gaps = np.diff(xyz[:, 0])
            if np.any(gaps <= self.tol):
                k = int(np.argmax(gaps <= self.tol))
                raise ValueError(
                    f"{label}: rail nodes {int(ids[k])} and {int(ids[k + 1])} have the same x "
                    f"({xyz[k, 0]:.6g} m); tighten the rule ({self._describe()})")
        return NodeSet(kind=self.kind, node_ids=ids.astype(np.int64))

    def _describe(self) -> str:
        parts = [f"{a}={b!r}" for a, b in (("x", self.x), ("y", self.y), ("z", self.z)) if b is not None]
        return ", ".join(parts + [f"tol={self.tol:g} m"])


def select_nodes(node_ids: np.ndarray, coords: np.ndarray, *, kind: SetKind = "rail",
                 x: Bound = None, y: Bound = None, z: Bound = None, tol: float = 1e-3,
                 sort_by: str | None = "x") -> NodeSet:
    """Build a :class:`~tbi.io.modedata.NodeSet` from coordinates in one call.

    Same parameters as :class:`NodeSelector`; e.g. the left rail of a track on the bridge
    axis: ``select_nodes(ids, xyz, kind="rail", y=+0.7175)``.
    """
    rule = NodeSelector(kind=kind, x=x, y=y, z=z, tol=tol, sort_by=sort_by)
    return rule.select(node_ids, coords)


def rail_lines(track: str = "track", *, axis_y: float = 0.0,
               half_gauge: float = STANDARD_GAUGE_HALF_M, z: Bound = None,
               tol: float = 1e-3) -> dict[str, NodeSelector]:
    """Selectors of the two rails of one track: nodes at y = axis_y ± b₁, sorted by x.

    Returns ``{f"{track}_left": y = axis_y + b₁, f"{track}_right": y = axis_y − b₁}``;
    "left" is +y, i.e. on the left of a train running towards +x with z up.
    """
    return {
        f"{track}_left": NodeSelector(kind="rail", y=axis_y + half_gauge, z=z, tol=tol),
        f"{track}_right": NodeSelector(kind="rail", y=axis_y - half_gauge, z=z, tol=tol),
    }


def resolve_set(name: str, spec: NodeSet | NodeSelector, node_ids: np.ndarray,
                coords: np.ndarray) -> NodeSet:
    """Evaluate a selector, or check an explicit node set, against the imported nodes.

    Explicit rails must be in strictly increasing x. Raises ``ValueError`` naming the set.
    """
    label = f"sets[{name!r}]"
    if isinstance(spec, NodeSelector):
        return spec.select(node_ids, coords, name=name)
    if not isinstance(spec, NodeSet):
        raise ValueError(f"{label}: expected a NodeSet or a NodeSelector, got {type(spec).__name__}")
    ids = np.asarray(spec.node_ids, dtype=np.int64).ravel()
    if ids.size == 0:
        raise ValueError(f"{label}: empty node list")
    index = {int(n): i for i, n in enumerate(node_ids)}
    missing = [int(i) for i in ids if int(i) not in index]
    if missing:
        raise ValueError(f"{label}: node ids {missing[:5]} are not among the imported nodes "
                         "(the nodes that have shapes in the file)")
    if len(np.unique(ids)) != ids.size:
        raise ValueError(f"{label}: duplicate node ids")
    if spec.kind == "rail" and ids.size > 1:
        x = coords[[index[int(i)] for i in ids], 0]
        bad = np.nonzero(np.diff(x) <= 0.0)[0]
        if bad.size:
            k = int(bad[0])
            raise ValueError(f"{label}: rail nodes must be in increasing x; node {int(ids[k + 1])} "
                             f"(x={x[k + 1]:.6g} m) follows node {int(ids[k])} (x={x[k]:.6g} m)")
    return NodeSet(kind=spec.kind, node_ids=ids)
