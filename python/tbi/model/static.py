"""Static correction for the modes a modal model leaves out (residual flexibility).

A modal model keeps the modes up to a cut-off; the modes above it still respond — quasi-
statically — to the moving loads, and with an eccentric track the torsion modes converge slowly
(their static contributions fall only like 1/n²): an edge sensor then misses a sharp
quasi-static twist each time an axle passes. The *mode-acceleration* correction adds what the
kept modes miss of the exact static response (e.g. Craig & Kurdila, *Fundamentals of
Structural Dynamics*, 2nd ed., 2006, §14.5):

    u_s(t) = Σ_j ψ_j(s) q_j(t) + Σ_k (−P_k) R_s(x_k(t)),     R_s(x) = G(s, x) − Σ_j ψ_j(s) ψ_j(x) / ω_j²

with G the static flexibility of the FE model (by reciprocity, the deflection along the rails
under a unit load at the sensor, one sparse solve per sensor). ``R_s`` is stored as a
:class:`ModeData` of "pseudo-modes" (one per sensor) so that the rail lines interpolate it
exactly like the mode shapes; the correction of accelerations is its second time difference.
It needs the stiffness matrix, so it exists for FE models only.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla
from scipy.signal import fftconvolve

from ..fe import elements
from ..fe.assembly import DOFS_PER_NODE, THETA_X, THETA_Y, W
from ..fe.output import build_layout
from ..io.modedata import ModeData
from .structure import Structure


def unit_loads(structure: Structure, mesh, points: list[tuple[float, float]]) -> np.ndarray:
    """(n_dofs, n_points) consistent nodal forces of a unit upward force at each (x, y)."""
    n = DOFS_PER_NODE * mesh.n_nodes
    f = np.zeros((n, len(points)))
    for j, (x, y) in enumerate(points):
        e, s = mesh.locate(float(x))
        a, b = (DOFS_PER_NODE * int(i) for i in mesh.elements[e])
        h = float(mesh.element_length[e])
        f[[a + W, a + THETA_Y, b + W, b + THETA_Y], j] += elements.hermite_shape(s, h)
        f[[a + THETA_X, b + THETA_X], j] += y * elements.linear_shape(s)
    return f


def residual_flexibility(structure: Structure, modes: ModeData, sensor_rows: np.ndarray,
                         points: list[tuple[float, float]]) -> ModeData:
    """The pseudo-modes R_s (see module docstring), one per sensor point.

    Parameters
    ----------
    structure : the FE structure the ``modes`` were solved from.
    modes : its mass-normalised modes (all of them; output nodes of ``structure``).
    sensor_rows : (n_points, m) the sensors' shape rows ψ_j(s) for those modes.
    points : (x, y) of the sensors [m].

    Returns
    -------
    ModeData with one "mode" per sensor (frequencies are placeholders of 1 Hz): uz, rx, ry of R_s
    at every output node [m/N, rad/N].
    """
    asm = structure.assemble()
    layout = build_layout(structure.beam, asm.mesh)
    if not np.array_equal(layout.node_ids, modes.node_ids):
        raise ValueError("residual_flexibility: the modes do not belong to this structure's output nodes")
    k_ff, _ = asm.free_matrices()
    f = unit_loads(structure, asm.mesh, points)
    u = asm.expand(spla.splu(k_ff).solve(f[asm.free]))
    g = layout.displacements(u)  # component -> (n_nodes, n_points)
    w2 = (2 * np.pi * modes.frequencies_hz) ** 2
    weights = sensor_rows.T / w2[:, None]  # (m, n_points)
    shapes = {c: (g[c] - modes.shapes[c].T @ weights).T for c in ("uz", "rx", "ry")}
    return ModeData(node_ids=modes.node_ids, coords=modes.coords, frequencies_hz=np.ones(len(points)),
                    shapes=shapes, sets=modes.sets, source="residual flexibility (static correction) of " + modes.source)


#: Spacing [m] of the table of R_s along the rails (linear interpolation between entries: the
#: error h²/8·R'' is < 1e-6 of R for the 2 cm used here and decks of metres).
TABLE_SPACING_M = 0.02


class RailTable:
    """R_s(x) of every sensor tabulated along the two rails of a track (from the pseudo-mode Bridge,
    i.e. the same Hermite rail interpolation as the mode shapes)."""

    def __init__(self, pseudo_bridge, track) -> None:
        lo, hi = pseudo_bridge.rail_extent(track.left)
        n = max(2, int(np.ceil((hi - lo) / TABLE_SPACING_M)) + 1)
        self.x = np.linspace(lo, hi, n)
        self.track = track
        self.h = float(self.x[1] - self.x[0])
        self.values = {rail: pseudo_bridge.rail_shapes(rail, self.x)[0] for rail in {track.left, track.right}}
        self.n_sensors = pseudo_bridge.n_modes
        self._combined: dict[float, np.ndarray] = {}

    def combined(self, left_share: float) -> np.ndarray:
        """share·R_left + (1 − share)·R_right, (n_x, n_sensors): what one unit axle load sees."""
        c = self._combined.get(left_share)
        if c is None:
            c = left_share * self.values[self.track.left] + (1.0 - left_share) * self.values[self.track.right]
            self._combined[left_share] = c
        return c


def residual_displacement(table: RailTable, train, track, x_start: float, speed: float, t: np.ndarray) -> np.ndarray:
    """u_res(t) at the sensors, (nt, n_sensors) [m]: −Σ_k P_k · share · R_s(x_k(t)) over both rails.

    Axle k is at x = x_start + speed·t − a_k and loads the rails only on the bridge. On the uniform
    time grid the front moves h = speed·dt per step, so with G(j) = R(x_start + speed·t₀ + j·h)
    the sum is a convolution of G with the train's load comb, each axle split between the two
    neighbouring whole steps (linear interpolation in time, as the integrator assumes for the
    modal forces).
    """
    a = np.asarray(train.axle_positions_m, float)
    p = np.asarray(train.axle_loads_n, float)
    share = float(getattr(train, "rail_share", track.left_share))
    dt = float(t[1] - t[0])
    h = speed * dt
    x0 = x_start + speed * float(t[0])
    lo, hi = table.x[0], table.x[-1]
    j_lo, j_hi = int(np.ceil((lo - x0) / h)), int(np.floor((hi - x0) / h))
    out = np.zeros((t.size, table.n_sensors))
    if j_hi < j_lo:
        return out
    r = table.combined(share)
    xj = x0 + np.arange(j_lo, j_hi + 1) * h
    g = np.column_stack([np.interp(xj, table.x, r[:, s]) for s in range(r.shape[1])])
    g = np.vstack([np.zeros((1, g.shape[1])), g, np.zeros((1, g.shape[1]))])  # zero just off the bridge
    m = a / h
    i = np.floor(m).astype(np.int64)
    f = m - i
    comb = np.zeros(int(i.max()) + 2)
    np.add.at(comb, i, -p * (1.0 - f))
    np.add.at(comb, i + 1, -p * f)
    conv = fftconvolve(comb[:, None], g, axes=0)  # index q <-> step n = q + j_lo - 1
    n0 = j_lo - 1
    a_n, b_n = max(0, n0), min(t.size, n0 + conv.shape[0])
    if b_n > a_n:
        out[a_n:b_n] = conv[a_n - n0:b_n - n0]
    return out


def residual_displacement_forces(table: RailTable, positions: np.ndarray, wheel_forces: np.ndarray, x_start: float,
                                 speed: float, t: np.ndarray) -> np.ndarray:
    """u_res(t) for time-varying wheel forces (VBI), (nt, n_sensors) [m].

    ``wheel_forces`` (nt, n_wheelsets, 2): right, left wheel force [N], positive when the rail
    pushes the wheel up — the load on the rail. Wheelset k is at x = x_start + speed·t − positions[k].
    """
    xt = table.x
    lo, hi = xt[0], xt[-1]
    out = np.zeros((t.size, table.n_sensors))
    right, left = table.values[table.track.right], table.values[table.track.left]
    for k, a in enumerate(np.asarray(positions, float)):
        x = x_start + speed * t - a
        on = np.flatnonzero((x >= lo) & (x <= hi))
        if on.size == 0:
            continue
        xs = x[on]
        # Linear interpolation weights of this wheelset's positions, shared by both rails and
        # every sensor column.
        i = np.clip(np.searchsorted(xt, xs, side="right") - 1, 0, xt.size - 2)
        w = ((xs - xt[i]) / (xt[i + 1] - xt[i]))[:, None]
        for vals, side in ((right, 0), (left, 1)):
            r = vals[i] * (1.0 - w) + vals[i + 1] * w
            out[on] -= wheel_forces[on, k, side][:, None] * r
    return out


def differentiate(u: np.ndarray, dt: float, order: int) -> np.ndarray:
    """0th, 1st or 2nd time derivative by 3-point central differences (zero at the ends)."""
    if order == 0:
        return u
    out = np.zeros_like(u)
    if order == 1:
        out[1:-1] = (u[2:] - u[:-2]) / (2 * dt)
    else:
        out[1:-1] = (u[2:] - 2 * u[1:-1] + u[:-2]) / dt**2
    return out
