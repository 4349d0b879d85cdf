"""Static response of a beam model to vertical point loads, solved directly from K.

A load anywhere on the deck is turned into consistent nodal forces with the element shape
functions (Hermite for bending, linear for torsion): ``f_e = P · N(s)`` on
``(w1, θy1, w2, θy2)`` and ``P·y · (1 − s, s)`` on ``(θx1, θx2)``. For an Euler–Bernoulli
beam this gives the exact nodal deflections (e.g. PL³/(48 EI) at midspan of a simply
supported span).
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np
from .._repr import ShortRepr
import scipy.sparse.linalg as spla

from ..errors import InputError
from ..io.modedata import NodeSet
from . import elements
from .assembly import DOFS_PER_NODE, THETA_X, THETA_Y, W
from .output import build_layout

if TYPE_CHECKING:
    from .model import BeamModel


@dataclass(frozen=True)
class PointLoad:
    """A vertical point force on the deck.

    Attributes
    ----------
    x : position along the deck [m].
    fz : force [N], +z up (gravity loads are negative).
    y : transverse position [m]; an eccentric load also twists the deck (moment fz·y).
    """

    x: float
    fz: float
    y: float = 0.0


@dataclass(frozen=True, repr=False)
class StaticDeflection(ShortRepr):
    """Static displacements at the output nodes (same nodes and sets as the ModeData).

    Attributes
    ----------
    node_ids : (n,) int64.
    coords : (n, 3) float [m].
    uz : (n,) vertical displacement [m].
    rx, ry : (n,) rotations about x and y [rad].
    sets : name -> NodeSet.
    dofs : (n_dofs,) the full DOF vector (w, θx, θy per beam node), for checks against K.
    """

    node_ids: np.ndarray
    coords: np.ndarray
    uz: np.ndarray
    rx: np.ndarray
    ry: np.ndarray
    sets: dict[str, NodeSet]
    dofs: np.ndarray

    def in_set(self, name: str, component: str = "uz") -> np.ndarray:
        """Values of ``component`` at the nodes of set ``name``, in set order."""
        index = {int(i): k for k, i in enumerate(self.node_ids)}
        values = getattr(self, component)
        return np.array([values[index[int(i)]] for i in self.sets[name].node_ids])


def _check_load(load: object, i: int, total: float, tol: float) -> PointLoad:
    where = f"loads[{i}]"
    if not isinstance(load, PointLoad):
        raise InputError(f"must be a PointLoad, got {load!r}", field=where)
    for name in ("x", "fz", "y"):
        v = getattr(load, name)
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not np.isfinite(float(v)):
            raise InputError(f"must be a finite number, got {v!r}", field=f"{where}.{name}")
    if not -tol <= float(load.x) <= total + tol:
        raise InputError(f"x = {load.x} m lies outside the bridge [0, {total}] m", field=f"{where}.x")
    return load


def static_deflection(model: BeamModel, loads: Sequence[PointLoad]) -> StaticDeflection:
    """Solve ``K u = f`` for vertical point loads.

    Parameters
    ----------
    model : BeamModel
    loads : point loads (a load exactly at a deck joint is rejected as ambiguous).

    Returns
    -------
    StaticDeflection
    """
    if isinstance(loads, PointLoad):
        loads = [loads]
    loads = [_check_load(p, i, model.total_length, model.position_tolerance) for i, p in enumerate(loads)]
    asm = model.assemble()
    mesh = asm.mesh
    f = np.zeros(asm.n_dofs)
    for i, load in enumerate(loads):
        try:
            e, s = mesh.locate(float(load.x))
        except ValueError as exc:
            raise InputError(str(exc), field=f"loads[{i}].x") from None
        a, b = (DOFS_PER_NODE * int(n) for n in mesh.elements[e])
        h = float(mesh.element_length[e])
        fz, y = float(load.fz), float(load.y)
        f[[a + W, a + THETA_Y, b + W, b + THETA_Y]] += fz * elements.hermite_shape(s, h)
        f[[a + THETA_X, b + THETA_X]] += fz * y * elements.linear_shape(s)
    K, _ = asm.free_matrices()
    u = asm.expand(spla.splu(K).solve(f[asm.free]))
    layout = build_layout(model, mesh)
    disp = layout.displacements(u)
    return StaticDeflection(node_ids=layout.node_ids, coords=layout.coords, uz=disp["uz"],
                            rx=disp["rx"], ry=disp["ry"], sets=layout.sets, dofs=u)
