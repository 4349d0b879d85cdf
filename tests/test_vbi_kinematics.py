"""Exact moving-contact kinematics of the VBI engine (``kinematics="exact"``, the default)
against an independent solution: a sprung mass over one wheelset crossing a simply supported
beam (3 analytic modes), its equations derived here from Lagrange's equations with the wheel
held on the deflected beam, integrated by scipy's solve_ivp (DOP853, rtol 1e-11).

Generalised coordinates (z_s, q); the wheel is held on the beam at x = vt (a rheonomic
constraint), z_w = ψ(vt)·q, so ż_w = ψ·q̇ + vψ′·q and
z̈_w = ψ·q̈ + 2vψ′·q̇ + v²ψ″·q. With T = ½m_s ż_s² + ½m_w ż_w² + ½|q̇|²,
V = ½qᵀΩ²q + ½k(z_s − z_w)² + g(m_s z_s + m_w z_w), the Rayleigh function
½c(ż_s − ż_w)² + ½q̇ᵀ(2ζΩ)q̇, Lagrange's equations in q give
(∂T/∂q̇ = q̇ + m_w ż_w ψ, ∂T/∂q = m_w ż_w vψ′, so d/dt ∂T/∂q̇ − ∂T/∂q = q̈ + m_w z̈_w ψ):

    m_s z̈_s + c (ż_s − ż_w) + k (z_s − z_w) = −m_s g
    (I + m_w ψψᵀ) q̈ = −ψ [m_w (2vψ′·q̇ + v²ψ″·q) + m_w g − c (ż_s − ż_w) − k (z_s − z_w)]
                        − 2ζΩ q̇ − Ω² q

and the contact force is m_w z̈_w + m_w g − c (ż_s − ż_w) − k (z_s − z_w). Seed 002's
kinematics drop vψ′·q from ż_w and 2vψ′·q̇ + v²ψ″·q from z̈_w; this test shows by how much.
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
ZETA = 0.01
BODY, WHEEL, K, C = 20e3, 2e3, 1.6e6, 2e4


def sprung_mass() -> tbi.trains.VbiTrain:
    """x_v = [z_s]; x_w = [z_w, θ_w]; spring and dashpot between z_s and z_w."""
    return sprung_mass_train(BODY, WHEEL, K, C, g=G)


def lagrange_reference(t_eval: np.ndarray, speed: float):
    """Midspan deflection, body acceleration and contact force of the equations above."""
    n = np.arange(1, N_MODES + 1)
    k_n = n * np.pi / L
    omega = k_n ** 2 * np.sqrt(EI / M)
    amp = np.sqrt(2 / (M * L))

    def shapes(x):
        if 0.0 <= x <= L:
            return amp * np.sin(k_n * x), amp * k_n * np.cos(k_n * x), -amp * k_n ** 2 * np.sin(k_n * x)
        zero = np.zeros(N_MODES)
        return zero, zero, zero

    def terms(t, y):
        psi, d_psi, dd_psi = shapes(speed * t)
        q, qd = y[2:2 + N_MODES], y[2 + N_MODES:]
        zw, zwd = psi @ q, psi @ qd + speed * (d_psi @ q)
        convective = 2 * speed * (d_psi @ qd) + speed ** 2 * (dd_psi @ q)
        suspension = K * (y[0] - zw) + C * (y[1] - zwd)
        return psi, convective, suspension

    def rhs(t, y):
        psi, convective, suspension = terms(t, y)
        qd = y[2 + N_MODES:]
        f = -psi * (WHEEL * (convective + G) - suspension) - 2 * ZETA * omega * qd - omega ** 2 * y[2:2 + N_MODES]
        qdd = f - psi * (WHEEL * (psi @ f) / (1 + WHEEL * (psi @ psi)))  # Sherman–Morrison
        return np.concatenate([[y[1], (-BODY * G - suspension) / BODY], qd, qdd])

    y0 = np.zeros(2 + 2 * N_MODES)
    y0[0] = -BODY * G / K  # static on rigid track, the beam at rest
    # The wheel leaves the beam at L/v, where ż_w jumps (ψ′(L)·q ≠ 0): integrate piecewise.
    t_leave, pieces = L / speed, []
    for a, b in ((0.0, t_leave), (t_leave, t_eval[-1])):
        mask = (t_eval >= a) & (t_eval <= b) if a == 0.0 else (t_eval > a) & (t_eval <= b)
        s = solve_ivp(rhs, (a, b), y0, method="DOP853", rtol=1e-11, atol=1e-14, t_eval=t_eval[mask],
                      dense_output=True)
        assert s.success
        pieces.append(s.y)
        y0 = s.sol(b)
    y = np.concatenate(pieces, axis=1)
    body_acc, force = np.empty(len(t_eval)), np.empty(len(t_eval))
    for i, t in enumerate(t_eval):
        d = rhs(t, y[:, i])
        psi, convective, suspension = terms(t, y[:, i])
        body_acc[i] = d[1]
        force[i] = WHEEL * (psi @ d[2 + N_MODES:] + convective + G) - suspension
    return amp * np.sin(n * np.pi / 2) @ y[2:2 + N_MODES], body_acc, force


@pytest.fixture(scope="module")
def beam():
    # 101 nodes: the Hermite ψ″ of the exact sines is within (hk₃)²/12 = 7e-4 of theirs.
    return tbi.Bridge.from_modes(ss_beam_modes(L, M, EI, N_MODES, n_nodes=101, damping=ZETA))


def relative(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def errors(beam, speed, dt, kinematics):
    r = tbi.simulate(beam, sprung_mass(), speed_m_s=speed, outputs=[L / 2], dt=dt, tail_s=0.5,
                     kinematics=kinematics)
    w_ref, a_ref, f_ref = lagrange_reference(r.t, speed)
    force = r.vehicle.wheel_forces.sum(axis=2)[:, 0]
    weight = (BODY + WHEEL) * G
    assert r.meta["kinematics"] == kinematics
    return np.array([relative(r.displacement[:, 0], w_ref), relative(r.vehicle.car_body_acceleration[:, 0], a_ref),
                     relative(force - weight, f_ref - weight)])


def test_exact_kinematics_match_the_lagrange_solution_at_second_order(beam):
    """At 360 km/h, errors against the reference (midspan deflection, body acceleration,
    dynamic contact force, relative to their peaks) fall 4× per halving of dt (Newmark average
    acceleration, second order) and at dt = 0.25 ms are below twice the measured 5.4e-5,
    7.9e-5, 1.8e-3; ratios in [3.5, 4.5]."""
    coarse, fine = (errors(beam, 100.0, dt, "exact") for dt in (5e-4, 2.5e-4))
    assert np.all(fine < [1.1e-4, 1.6e-4, 3.5e-3]), fine
    assert np.all((coarse / fine > 3.5) & (coarse / fine < 4.5)), coarse / fine


@pytest.mark.parametrize("speed, floor", [(40.0, [8e-4, 0.05, 0.13]), (100.0, [3e-3, 0.07, 0.5])])
def test_seed002_kinematics_miss_the_lagrange_solution(beam, speed, floor):
    """The seed 002 option converges to another solution: its error stays at the floor as dt
    falls (measured at 0.5 and 0.25 ms: 144 km/h 1.0e-3, 6.3e-2, 0.165; 360 km/h 4.1e-3,
    9.2e-2, 0.64; bounds 0.8× those), while the exact option's stays below 1/5 of it (largest
    measured ratio 0.14: the deflection at 144 km/h and 0.5 ms)."""
    for dt in (5e-4, 2.5e-4):
        old, new = errors(beam, speed, dt, "seed002"), errors(beam, speed, dt, "exact")
        assert np.all(old > floor), old
        assert np.all(new < 0.2 * old), (new, old)


def test_kinematics_names_are_checked(beam):
    with pytest.raises(ValueError, match="kinematics"):
        tbi.simulate(beam, sprung_mass(), speed_m_s=40.0, outputs=[L / 2], kinematics="approximate")
    with pytest.raises(ValueError, match="kinematics"):
        tbi.simulate(beam, tbi.trains.hslm_a(1), speed_m_s=40.0, outputs=[L / 2], kinematics="exact")
    assert tbi._core.CONTACT_KINEMATICS == ["exact", "seed002"]


def _scenario(tmp_path, solver: str, model: str = "vbi"):
    from conftest import REPO

    path = tmp_path / "scenario.toml"
    path.write_text(f'[bridge]\nmodes = "{REPO / "examples" / "ss25" / "ss25.modes"}"\n'
                    f'[trains]\nnames = ["HSLM-A1"]\nmodel = "{model}"\n'
                    f'[speeds]\nvalues_kmh = [300.0]\n[solver]\n{solver}\n')
    return path


def test_scenario_key_reaches_the_sweep(tmp_path):
    """``[solver] kinematics`` is read, checked against the core's names with file, line and
    field in the error, refused for moving loads, and reaches the VBI job (and its digest)."""
    from tbi.errors import ScenarioError
    from tbi.sweep.config import load_sweep_config
    from tbi.sweep.runner import make_plan

    assert load_sweep_config(_scenario(tmp_path, "dt = 0.001")).kinematics == "exact"
    cfg = load_sweep_config(_scenario(tmp_path, 'kinematics = "seed002"'))
    assert cfg.kinematics == "seed002"
    job = next(iter(make_plan(cfg).jobs.values()))
    assert job.kinematics == "seed002"
    exact = next(iter(make_plan(load_sweep_config(_scenario(tmp_path, "dt = 0.001"))).jobs.values()))
    assert exact.kinematics == "exact" and exact.digest() != job.digest()
    with pytest.raises(ScenarioError, match=r"scenario\.toml.*line 9.*kinematics.*exact.*seed002"):
        load_sweep_config(_scenario(tmp_path, 'kinematics = "approximate"'))
    with pytest.raises(ScenarioError, match="kinematics is for model"):
        load_sweep_config(_scenario(tmp_path, 'kinematics = "exact"', model="tlm"))
