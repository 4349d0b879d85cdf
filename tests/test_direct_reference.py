"""Proofs of the direct all-DOF train–bridge reference (tests/reference/direct_vbi.py) against closed
forms: static deflection under a parked train, a moving constant force (Frýba's series), contact
forces on a rigid deck, and convergence in time step and mesh."""

import dataclasses
import math

import numpy as np
import pytest

import tbi
from reference.direct_vbi import TrainMatrices, simulate_direct, static_direct
from reference.ss25 import SPAN, ss25_model
from tbi.signal import lowpass

EI, MASS = SPAN.EI, SPAN.m


@pytest.fixture(scope="module")
def a4():
    train = tbi.trains.hslm_a(4, model="vbi")
    return train, TrainMatrices.from_vbi_train(train)


def point_load_deflection(x, a, load, length=SPAN.length, ei=EI):
    """Closed-form deflection [m, +up] of a simply supported beam under a downward load at a."""
    b = length - a
    x = np.asarray(x, float)
    left = load * b * x * (length**2 - b**2 - x**2) / (6 * ei * length)
    xr = length - x
    right = load * a * xr * (length**2 - a**2 - xr**2) / (6 * ei * length)
    return -np.where(x <= a, left, right)


def test_parked_train_deflects_the_fe_beam_as_the_closed_form(a4):
    # HSLM-A4 parked with its first axle at 23.7 m (6 axles on the span, between nodes): the
    # train is statically determinate, so its axle loads do not depend on the deck; Hermite
    # elements with consistent loads give exact nodal deflections. Tolerances: round-off.
    train, tm = a4
    model = ss25_model()
    w, contact = static_direct(model, tm, 23.7)
    np.testing.assert_allclose(contact[:, 0], train.axle_loads_n, rtol=1e-9)
    x_k = 23.7 - train.axle_positions_m
    nodes = model.assemble().mesh.x
    closed = sum(point_load_deflection(nodes, a, p) for a, p in zip(x_k, train.axle_loads_n) if 0 <= a <= SPAN.length)
    assert np.abs(w).max() > 2e-3
    np.testing.assert_allclose(w, closed, atol=1e-9 * np.abs(closed).max())


def one_force_train(load: float, mass: float = 1.0) -> TrainMatrices:
    """A single wheelset of 1 kg (and 1 kg·m²) carrying a constant downward force: a moving force
    with an added mass of 1 kg (2.7e-6 of the span's)."""
    z = np.zeros((2, 2))
    return TrainMatrices(M=np.eye(2) * mass, C=z, K=z, P=np.array([-load, 0.0]), n_v=0,
                         axle_distances=np.zeros(1))


def harmonic_from_rest(s, f0, big, om, zeta):
    """q, q̇ of q̈ + 2ζω q̇ + ω² q = f0 sin(Ω s) from rest at s = 0 (closed form)."""
    od = om * math.sqrt(1 - zeta**2)
    den = (om**2 - big**2) ** 2 + (2 * zeta * om * big) ** 2
    ca, cb = f0 * (om**2 - big**2) / den, -f0 * 2 * zeta * om * big / den     # q_p = ca sin + cb cos
    A = -cb
    B = (zeta * om * A - big * ca) / od
    e = np.exp(-zeta * om * s)
    q = ca * np.sin(big * s) + cb * np.cos(big * s) + e * (A * np.cos(od * s) + B * np.sin(od * s))
    qd = (big * (ca * np.cos(big * s) - cb * np.sin(big * s))
          + e * ((-zeta * om * A + od * B) * np.cos(od * s) + (-zeta * om * B - od * A) * np.sin(od * s)))
    return q, qd


def free_decay(s, q0, qd0, om, zeta):
    """q, q̇ of the free damped oscillator from (q0, q̇0) at s = 0."""
    od = om * math.sqrt(1 - zeta**2)
    A, B = q0, (qd0 + zeta * om * q0) / od
    e = np.exp(-zeta * om * s)
    q = e * (A * np.cos(od * s) + B * np.sin(od * s))
    qd = e * ((-zeta * om * A + od * B) * np.cos(od * s) + (-zeta * om * B - od * A) * np.sin(od * s))
    return q, qd


def fryba_series(t, x, speed, load, zeta, n_terms=60, length=SPAN.length, ei=EI, m=MASS):
    """Frýba's series (Vibration of Solids and Structures under Moving Loads, 1972, §1.3) with
    modal damping: w = Σ_j φ_j(x) q_j, φ_j = √(2/mL) sin(jπx/L), q̈ + 2ζω q̇ + ω² q = −P φ_j(vt)
    while the force is on the span, free vibration after; each q_j in closed form.
    Returns (w [m], ẅ [m/s²]) at x."""
    t = np.asarray(t, float)
    t_exit = length / speed
    on = t <= t_exit
    w = np.zeros_like(t)
    acc = np.zeros_like(t)
    norm = math.sqrt(2 / (m * length))
    for j in range(1, n_terms + 1):
        om = (j * math.pi / length) ** 2 * math.sqrt(ei / m)
        big = j * math.pi * speed / length
        f0 = -load * norm
        q, qd = harmonic_from_rest(np.minimum(t, t_exit), f0, big, om, zeta)
        q1, qd1 = harmonic_from_rest(np.array(t_exit), f0, big, om, zeta)
        qf, qdf = free_decay(np.maximum(t - t_exit, 0.0), q1, qd1, om, zeta)
        q, qd = np.where(on, q, qf), np.where(on, qd, qdf)
        force = np.where(on, f0 * np.sin(big * np.minimum(t, t_exit)), 0.0)
        qdd = force - 2 * zeta * om * qd - om**2 * q
        phi = norm * math.sin(j * math.pi * x / length)
        w += phi * q
        acc += phi * qdd
    return w, acc


@pytest.mark.parametrize("speed", [pytest.param(40.0, marks=pytest.mark.slow), 105.0])
def test_a_moving_force_matches_frybas_series(speed):
    # 190 kN on a 1 kg wheelset, dt = 0.25 ms, 60 terms. Midspan deflection over the passage and
    # 1 s after: 2e-4 of the peak (measured 4.8e-5 at 40 m/s, 8.1e-5 at 105 m/s). 30 Hz deck
    # acceleration: peak 1e-4 (measured 3e-5, 7e-6); history 5e-3 of the peak away from the
    # filter's ends (measured 2.4e-3, 1.5e-3: the series' acceleration converges slowly at the
    # force's entry, where the low-pass spreads what the truncated series misses).
    model = ss25_model()
    dt = 2.5e-4
    t_end = SPAN.length / speed + 1.0
    d = simulate_direct(model, one_force_train(190e3), speed, dt=dt, t_end=t_end, x_start=0.0, record_deck=True)
    i = d.node(12.5)
    w_ref, a_ref = fryba_series(d.t, 12.5, speed, 190e3, 0.01)
    peak = np.abs(w_ref).max()
    assert np.abs(d.displacement[:, i] - w_ref).max() < 2e-4 * peak
    a_fe, a_cf = lowpass(d.acceleration[:, i], 30.0, dt), lowpass(a_ref, 30.0, dt)
    a_peak = np.abs(a_cf).max()
    assert abs(np.abs(a_fe).max() / a_peak - 1) < 1e-4
    assert np.abs(a_fe - a_cf)[400:-400].max() < 5e-3 * a_peak
    # A point between nodes through the element's shape functions (a sensor anywhere): same bound.
    w_between, _ = d.deck_response(10.1)
    w_ref_between, _ = fryba_series(d.t, 10.1, speed, 190e3, 0.01)
    assert not np.any(np.abs(d.node_x - 10.1) < 1e-3)
    assert np.abs(w_between - w_ref_between).max() < 2e-4 * np.abs(w_ref_between).max()
    # The contact force is the load plus 1 kg × ẅ while on the span (the slope kink at the exit
    # bearing gives the 1 kg a velocity jump, a decaying ±30 N after it).
    np.testing.assert_allclose(d.contact[d.wheel_x[:, 0] < SPAN.length, 0, 0], 190e3, rtol=1e-4)


def test_contact_forces_equal_the_static_axle_loads_on_a_rigid_deck(a4):
    # The deck 10⁶ times stiffer (f₁ = 5 kHz, static deflection ~1e-8 m): every wheel force of
    # HSLM-A4 at 378 km/h equals tbi's closed-form static wheel load (rigid rails) to 2e-5
    # (measured 1.1e-5, as wheelsets roll onto the deck: what is left of its flexibility).
    train, tm = a4
    model = ss25_model(EI=SPAN.EI * 1e6)
    d = simulate_direct(model, tm, 378 / 3.6, dt=5e-4, t_end=0.4, x_start=0.0)
    np.testing.assert_allclose(d.static_wheel_loads, train.static_wheel_loads(), rtol=1e-9)
    on = (d.wheel_x >= 0) & (d.wheel_x <= SPAN.length)
    assert on.sum() > 1000
    np.testing.assert_allclose(d.wheel_forces, np.broadcast_to(d.static_wheel_loads, d.wheel_forces.shape),
                               rtol=2e-5)


def first_wheelset_window(d):
    """Samples while the first wheelset is on the span (entry to just before the exit kink)."""
    x1 = d.wheel_x[:, 0]
    return (x1 >= 0) & (x1 < SPAN.length)


def dynamic_contact_30hz(d, dt):
    win = first_wheelset_window(d)
    seg = d.contact[win, 0, 0] - d.static_wheel_loads[0].sum()
    return np.abs(lowpass(seg, 30.0, dt)).max()


@pytest.mark.slow
def test_time_step_and_mesh_convergence(a4):
    # HSLM-A4 at 378 km/h while its first wheelset crosses (0.26 s). Midspan deflection: second
    # order (error ratio per halving ≥ 3, against dt/8); 30 Hz dynamic contact force of the first
    # wheelset and its deflection at 0.5 ms within 3e-4 of dt/8 and of the mesh halved (0.24 m)
    # (measured 1.1e-4 and ≤ 1e-5: far inside the 2 % asked of the modal engine).
    _, tm = a4
    model = ss25_model()
    runs = {}
    for dt in (5e-4, 2.5e-4, 1.25e-4, 6.25e-5):
        d = simulate_direct(model, tm, 378 / 3.6, dt=dt, t_end=0.26, x_start=0.0)
        i = d.node(12.5)
        win = first_wheelset_window(d)
        runs[dt] = (np.abs(d.displacement[win, i]).max(), dynamic_contact_30hz(d, dt))
    w_fine, f_fine = runs[6.25e-5]
    errors = [abs(runs[dt][0] - w_fine) for dt in (5e-4, 2.5e-4, 1.25e-4)]
    assert errors[0] / errors[1] >= 3 and errors[1] / errors[2] >= 3
    assert abs(runs[5e-4][0] / w_fine - 1) < 1e-4
    assert abs(runs[5e-4][1] / f_fine - 1) < 3e-4
    fine_mesh = dataclasses.replace(model, element_size=0.24)
    d = simulate_direct(fine_mesh, tm, 378 / 3.6, dt=5e-4, t_end=0.26, x_start=0.0)
    win = first_wheelset_window(d)
    assert abs(np.abs(d.displacement[win, d.node(12.5)]).max() / runs[5e-4][0] - 1) < 3e-4
    assert abs(dynamic_contact_30hz(d, 5e-4) / runs[5e-4][1] - 1) < 3e-4


@pytest.mark.slow
def test_average_acceleration_diverges_on_the_constraint(a4):
    # Why the reference uses HHT-α (α = −0.05) and not α = 0: the trapezoidal rule on the
    # position constraint blows up once wheelsets roll onto the deflected deck.
    _, tm = a4
    d = simulate_direct(ss25_model(), tm, 378 / 3.6, dt=5e-4, t_end=0.6, x_start=0.0, alpha=0.0)
    assert np.abs(d.contact[:, 0, 0]).max() > 100 * d.static_wheel_loads[0].sum()


def braking_force_modal(t, x_eval, speed, deceleration, load, zeta, n_modes=10, length=SPAN.length, ei=EI, m=MASS):
    """The moving force under constant braking on the exact sine modes of the simply supported
    beam, integrated by scipy's Radau (rtol 1e-8): w at x_eval [m]."""
    from scipy.integrate import solve_ivp

    j = np.arange(1, n_modes + 1)
    om = (j * np.pi / length) ** 2 * math.sqrt(ei / m)
    norm = math.sqrt(2 / (m * length))
    t_stop = speed / deceleration

    def position(s):
        s = min(s, t_stop)
        return speed * s - 0.5 * deceleration * s * s

    def rhs(s, y):
        q, qd = y[:n_modes], y[n_modes:]
        x = position(s)
        force = -load * norm * np.sin(j * np.pi * x / length) if 0 <= x <= length else 0.0
        return np.concatenate([qd, force - 2 * zeta * om * qd - om**2 * q])

    jac = np.block([[np.zeros((n_modes, n_modes)), np.eye(n_modes)],
                    [-np.diag(om**2), -np.diag(2 * zeta * om)]])
    sol = solve_ivp(rhs, (0.0, t[-1]), np.zeros(2 * n_modes), method="Radau", jac=jac, t_eval=t, rtol=1e-8,
                    atol=1e-10, max_step=1e-2)
    return norm * np.sin(j * np.pi * x_eval / length) @ sol.y[:n_modes]


@pytest.mark.slow
def test_a_braking_force_matches_the_modal_ode_and_stops_at_the_static_deflection():
    # 190 kN entering at 30 m/s, braking at 20 m/s², at rest at x = 22.5 m after 1.5 s, then
    # 1 s more. The speed varies, so the v̇ terms of the contact kinematics matter; the position
    # constraint carries them without being told. Against the modal ODE (10 sine modes, Radau):
    # midspan w 5e-4 of the peak (measured 1.4e-4, mostly the 10-mode truncation); the final
    # deflection is the closed-form static one within 2e-2 (measured 6.3e-3, the ODE 6.2e-3:
    # the free vibration left after 1 s at ζ = 1 %).
    model = ss25_model()
    dt = 2.5e-4
    d = simulate_direct(model, one_force_train(190e3), 30.0, dt=dt, t_end=2.5, x_start=0.0, deceleration=20.0)
    assert abs(d.wheel_x[-1, 0] - 22.5) < 1e-12
    i = d.node(12.5)
    w_ref = braking_force_modal(d.t, 12.5, 30.0, 20.0, 190e3, 0.01)
    peak = np.abs(w_ref).max()
    assert np.abs(d.displacement[:, i] - w_ref).max() < 5e-4 * peak
    static = point_load_deflection(12.5, 22.5, 190e3)
    assert abs(d.displacement[-1, i] / static - 1) < 2e-2


def test_an_eccentric_track_is_refused(a4):
    # The roll/torsion path is not validated (it diverges on fine meshes, module docstring).
    with pytest.raises(ValueError, match="eccentric"):
        simulate_direct(ss25_model(), a4[1], 100.0, dt=5e-4, t_end=0.01, eccentricity=2.0)
