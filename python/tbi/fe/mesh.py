"""Mesh of the deck beam: node positions, elements, support nodes.

Nodes are placed exactly at every support, every output point and every point mass; the
segments between those break points are divided into equal elements no longer than
``min(element_size, span.length / min_elements_per_span)``. Over a continuous support the
two spans share a node; at a deck joint (``Support.continuous = False``) each deck end has
its own node at the same x (left deck end first).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .model import BeamModel


@dataclass(frozen=True)
class Mesh:
    """Beam nodes and elements.

    Attributes
    ----------
    x : (N,) float, node positions along the deck [m], non-decreasing (equal at a joint).
    elements : (E, 2) int, node indices (start, end) of each element, in increasing x.
    element_span : (E,) int, span index of each element.
    support_nodes : per support, the tuple of node indices resting on it (2 at a joint).
    tolerance : positions closer than this [m] are the same point.
    """

    x: np.ndarray
    elements: np.ndarray
    element_span: np.ndarray
    support_nodes: tuple[tuple[int, ...], ...]
    tolerance: float

    @property
    def n_nodes(self) -> int:
        return int(self.x.shape[0])

    @property
    def element_length(self) -> np.ndarray:
        """(E,) element lengths [m]."""
        return self.x[self.elements[:, 1]] - self.x[self.elements[:, 0]]

    def node_at(self, x: float) -> int:
        """Index of the single node at ``x``; ``ValueError`` if none or two (a deck joint)."""
        hits = np.flatnonzero(np.abs(self.x - x) <= self.tolerance)
        if hits.size != 1:
            raise ValueError(f"x = {x} m: expected exactly one mesh node there, found {hits.size}")
        return int(hits[0])

    def locate(self, x: float) -> tuple[int, float]:
        """Element containing ``x`` and the local coordinate ``s = (x − x_start)/h ∈ [0, 1]``.

        At an interior node the element on the left is returned (s = 1). ``ValueError`` if x
        lies outside the deck or on a deck joint (two deck ends, ambiguous).
        """
        x0, x1 = self.x[self.elements[:, 0]], self.x[self.elements[:, 1]]
        inside = np.flatnonzero((x0 - self.tolerance <= x) & (x <= x1 + self.tolerance))
        if inside.size == 0:
            raise ValueError(f"x = {x} m lies outside the deck [{self.x[0]}, {self.x[-1]}] m")
        nodes = np.unique(self.elements[inside].ravel())
        at_joint = [n for n in nodes if abs(self.x[n] - x) <= self.tolerance]
        if len(at_joint) > 1:
            raise ValueError(f"x = {x} m is at a deck joint (two deck ends); ambiguous")
        e = int(inside[0])
        h = x1[e] - x0[e]
        s = min(max((x - x0[e]) / h, 0.0), 1.0)
        return e, float(s)


def _break_points(a: float, b: float, interior: list[float], tol: float) -> list[float]:
    """``[a, sorted unique interior points strictly inside (a, b), b]`` merging within tol."""
    points = [a]
    for x in sorted(interior):
        if a + tol < x < b - tol and x - points[-1] > tol:
            points.append(x)
    points.append(b)
    return points


def build_mesh(model: BeamModel) -> Mesh:
    """Mesh ``model`` (see module docstring for the rules).

    Parameters
    ----------
    model : BeamModel

    Returns
    -------
    Mesh
    """
    tol = model.position_tolerance
    bounds = model.support_positions
    key_x = [float(p.x) for p in model.output_points] + [float(p.x) for p in model.point_masses]
    xs: list[float] = []
    elements: list[tuple[int, int]] = []
    element_span: list[int] = []
    supports = model.supports
    assert supports is not None  # a BeamModel holds a tuple after __post_init__
    support_nodes: list[list[int]] = [[] for _ in supports]

    for s, span in enumerate(model.spans):
        a, b = bounds[s], bounds[s + 1]
        h_target = min(float(model.element_size), float(span.length) / model.min_elements_per_span)
        starts_new_deck = s == 0 or not supports[s].continuous
        if starts_new_deck:
            xs.append(a)
            support_nodes[s].append(len(xs) - 1)
        breaks = _break_points(a, b, key_x, tol)
        for x0, x1 in zip(breaks[:-1], breaks[1:]):
            # 1e-9 slack: a segment of exactly k·h gets k elements, not k + 1.
            n = max(1, math.ceil((x1 - x0) / h_target - 1e-9))
            for k in range(1, n + 1):
                xs.append(x1 if k == n else x0 + (x1 - x0) * k / n)
                elements.append((len(xs) - 2, len(xs) - 1))
                element_span.append(s)
        support_nodes[s + 1].append(len(xs) - 1)

    return Mesh(
        x=np.asarray(xs, float),
        elements=np.asarray(elements, np.int64).reshape(-1, 2),
        element_span=np.asarray(element_span, np.int64),
        support_nodes=tuple(tuple(n) for n in support_nodes),
        tolerance=tol,
    )
