"""A sprung mass crossing a simply supported beam (tbi.simulate, model="vbi") against an
independent solution: the same modal equations integrated by scipy's solve_ivp (DOP853,
rtol 1e-10) inside the test.

Model (seed 002 Eqs. 5–8 for one body on one spring–dashpot over one wheelset, wheelset
following the rail, Φ̇ neglected as in seed 002, so the engine runs with
``kinematics="seed002"``; the exact kinematics are checked in tests/test_vbi_kinematics.py):

    m_s z̈_s + c (ż_s − ż_w) + k (z_s − z_w) = −m_s g
    (I + m_w ψψᵀ) q̈ = −ψ [m_w g − c (ż_s − ż_w) − k (z_s − z_w)] − C q̇ − K q,
    z_w = ψ(vt)·q,  ż_w = ψ·q̇   (z_w = 0 off the beam)
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tbi
from analytic import sprung_mass_train, ss_beam_modes

G = 9.81
L, M, F1 = 25.0, 15e3, 5.0
EI = (2 * np.pi * F1) ** 2 * M * (L / np.pi) ** 4
N_MODES = 3
BODY, WHEEL, K, C = 20e3, 2e3, 1.6e6, 2e4


def sprung_mass() -> tbi.trains.VbiTrain:
    """x_v = [z_s]; x_w = [z_w, θ_w]; the spring acts between z_s and z_w."""
    return sprung_mass_train(BODY, WHEEL, K, C, g=G)


def reference(t_eval: np.ndarray, speed: float):
    """solve_ivp of the modal equations; returns midspan w, body z̈, contact force."""
    n = np.arange(1, N_MODES + 1)
    omega = (n * np.pi / L) ** 2 * np.sqrt(EI / M)
    amp = np.sqrt(2 / (M * L))
    zeta = 0.01

    def psi(x):
        return amp * np.sin(n * np.pi * x / L) if 0.0 <= x <= L else np.zeros(N_MODES)

    def rhs(t, y):
        p = psi(speed * t)
        q, qd = y[2:2 + N_MODES], y[2 + N_MODES:]
        zw, zwd = p @ q, p @ qd
        spring = K * (y[0] - zw) + C * (y[1] - zwd)
        f = -p * (WHEEL * G - spring) - 2 * zeta * omega * qd - omega ** 2 * q
        qdd = f - p * (WHEEL * (p @ f) / (1 + WHEEL * (p @ p)))
        return np.concatenate([[y[1], (-BODY * G - spring) / BODY], qd, qdd])

    y0 = np.zeros(2 + 2 * N_MODES)
    y0[0] = -BODY * G / K  # static on rigid track
    # The wheel enters and leaves the beam at t = 0 and L/v (kinks of ψ'): integrate piecewise.
    t_leave = L / speed
    sol = []
    for a, b in ((0.0, t_leave), (t_leave, t_eval[-1])):
        mask = (t_eval >= a) & (t_eval <= b) if a == 0.0 else (t_eval > a) & (t_eval <= b)
        s = solve_ivp(rhs, (a, b), y0, method="DOP853", rtol=1e-10, atol=1e-13, t_eval=t_eval[mask])
        assert s.success
        sol.append(s.y)
        y0 = solve_ivp(rhs, (a, b), y0, method="DOP853", rtol=1e-10, atol=1e-13).y[:, -1]
    y = np.concatenate(sol, axis=1)
    mid = amp * np.sin(n * np.pi / 2)
    d = np.array([rhs(t, y[:, i]) for i, t in enumerate(t_eval)]).T
    zw_dd = np.array([psi(speed * t) @ d[2 + N_MODES:, i] for i, t in enumerate(t_eval)])
    zw = np.array([psi(speed * t) @ y[2:2 + N_MODES, i] for i, t in enumerate(t_eval)])
    zwd = np.array([psi(speed * t) @ y[2 + N_MODES:, i] for i, t in enumerate(t_eval)])
    spring = K * (y[0] - zw) + C * (y[1] - zwd)
    force = WHEEL * zw_dd - spring + WHEEL * G
    return mid @ y[2:2 + N_MODES], d[1], force


@pytest.fixture(scope="module")
def beam():
    return tbi.Bridge.from_modes(ss_beam_modes(L, M, EI, N_MODES, n_nodes=101))


def relative(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def test_sprung_mass_matches_solve_ivp_at_second_order(beam):
    """Errors against the converged reference fall 4× per halving of dt (Newmark average
    acceleration is second order). Bounds at dt = 0.5 ms (twice the values measured by the
    Rust test of the same case, crates/tbi-core/tests/vbi_sprung_mass.rs): midspan deflection
    3e-4, body acceleration 4e-4, dynamic contact force 7e-3; ratios in [3.5, 4.5]."""
    speed = 40.0
    errors = []
    for dt in (1e-3, 5e-4):
        r = tbi.simulate(beam, sprung_mass(), speed_m_s=speed, outputs=[L / 2], dt=dt, tail_s=0.5,
                         kinematics="seed002")
        w_ref, a_ref, f_ref = reference(r.t, speed)
        force = r.vehicle.wheel_forces.sum(axis=2)[:, 0]
        weight = (BODY + WHEEL) * G
        errors.append([relative(r.displacement[:, 0], w_ref), relative(r.vehicle.car_body_acceleration[:, 0], a_ref),
                       relative(force - weight, f_ref - weight)])
    coarse, fine = np.array(errors)
    assert np.all(fine < [3e-4, 4e-4, 7e-3]), fine
    assert np.all((coarse / fine > 3.5) & (coarse / fine < 4.5)), coarse / fine


def test_sprung_mass_static_state_and_labels(beam):
    """The train starts in static equilibrium: the wheel carries the whole weight, split
    equally between the rails; P̄ is the same split."""
    r = tbi.simulate(beam, sprung_mass(), speed_m_s=30.0, outputs=[L / 2], tail_s=0.0)
    weight = (BODY + WHEEL) * G
    np.testing.assert_allclose(r.vehicle.wheel_forces[0, 0], [weight / 2, weight / 2], rtol=1e-12)
    np.testing.assert_allclose(r.vehicle.static_wheel_loads, [[weight / 2, weight / 2]], rtol=1e-12)
    assert r.vehicle.car_body_labels == ["body:z"] and r.vehicle.wheelset_labels == ["wheelset1"]
    assert r.meta["model"] == "vbi" and r.meta["half_gauge_m"] == 0.7175
