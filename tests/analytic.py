"""Closed-form references used by the tests: simply supported Euler–Bernoulli beam modes and
the exact response of a damped mode to a moving constant force."""

from __future__ import annotations

import numpy as np

from tbi.io.modedata import ModeData, NodeSet


def ss_beam_modes(L: float, m: float, EI: float, n_modes: int, *, n_nodes: int = 101,
                  damping: float = 0.01, rotations: bool = True) -> ModeData:
    """Exact modes of a simply supported beam sampled at ``n_nodes`` nodes:
    ψ_n = √(2/(mL)) sin(nπx/L), ω_n = (nπ/L)²√(EI/m); one rail set 'rail', point 'midspan'."""
    x = np.linspace(0.0, L, n_nodes)
    n = np.arange(1, n_modes + 1)
    amp = np.sqrt(2.0 / (m * L))
    uz = amp * np.sin(np.outer(n, x) * np.pi / L)
    shapes = {"uz": uz}
    if rotations:
        shapes["ry"] = -amp * (n[:, None] * np.pi / L) * np.cos(np.outer(n, x) * np.pi / L)
    f = (n * np.pi / L) ** 2 * np.sqrt(EI / m) / (2 * np.pi)
    ids = np.arange(1, n_nodes + 1)
    mid = int(np.argmin(np.abs(x - L / 2))) + 1
    return ModeData(node_ids=ids, coords=np.column_stack([x, 0 * x, 0 * x]), frequencies_hz=f, shapes=shapes,
                    sets={"rail": NodeSet("rail", ids), "midspan": NodeSet("points", np.array([mid]))},
                    damping=np.full(n_modes, damping), source="analytic simply supported beam")


def moving_force_modal_response(t: np.ndarray, *, L: float, m: float, omega: float, zeta: float, n: int,
                                P: float, v: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact q_n(t), q̈_n(t) of mode n of a simply supported beam under a force P [N] (downward)
    moving at v [m/s] from x = 0 at t = 0: q̈ + 2ζωq̇ + ω²q = −P√(2/(mL)) sin(Ωt) while
    0 ≤ t ≤ L/v (Ω = nπv/L), free vibration afterwards. Starts from rest."""
    F0 = -P * np.sqrt(2.0 / (m * L))
    Om = n * np.pi * v / L
    wd = omega * np.sqrt(1 - zeta ** 2)
    det = (omega ** 2 - Om ** 2) ** 2 + (2 * zeta * omega * Om) ** 2
    A = F0 * (omega ** 2 - Om ** 2) / det
    B = -F0 * 2 * zeta * omega * Om / det
    C = -B
    D = (zeta * omega * C - A * Om) / wd

    def forced(tt):
        e = np.exp(-zeta * omega * tt)
        q = A * np.sin(Om * tt) + B * np.cos(Om * tt) + e * (C * np.cos(wd * tt) + D * np.sin(wd * tt))
        qd = (A * Om * np.cos(Om * tt) - B * Om * np.sin(Om * tt)
              + e * ((-zeta * omega * C + wd * D) * np.cos(wd * tt) + (-zeta * omega * D - wd * C) * np.sin(wd * tt)))
        return q, qd

    t_off = L / v
    q, qd = forced(np.minimum(t, t_off))
    q0, v0 = forced(np.array(t_off))
    after = t > t_off
    s = t[after] - t_off
    e = np.exp(-zeta * omega * s)
    q[after] = e * (q0 * np.cos(wd * s) + (v0 + zeta * omega * q0) / wd * np.sin(wd * s))
    qd[after] = e * (v0 * np.cos(wd * s) - (zeta * omega * v0 + omega ** 2 * q0) / wd * np.sin(wd * s))
    force = np.where(t <= t_off, F0 * np.sin(Om * np.minimum(t, t_off)), 0.0)
    qdd = force - 2 * zeta * omega * qd - omega ** 2 * q
    return q, qdd


def sprung_mass_train(body_kg: float, wheel_kg: float, k: float, c: float, *, g: float = 9.81):
    """A body on one wheelset through a spring ``k`` [N/m] and a dashpot ``c`` [N s/m], as a
    tbi VBI train from its matrices: x_v = [z_s]; x_w = [z_w, θ_w] (θ_w inert, 1e3 kg m²)."""
    import tbi

    return tbi.trains.VbiTrain.from_matrices(
        "sprung mass", mass_v=[[body_kg]], damping_v=[[c]], stiffness_v=[[k]], damping_vw=[[-c, 0.0]],
        stiffness_vw=[[-k, 0.0]], mass_w=np.diag([wheel_kg, 1e3]), damping_w=np.diag([c, 0.0]),
        stiffness_w=np.diag([k, 0.0]), gravity_v=[-body_kg * g], gravity_w=[-wheel_kg * g, 0.0],
        axle_distances_m=[0.0], labels=["body:z"], car_bodies=[0])
