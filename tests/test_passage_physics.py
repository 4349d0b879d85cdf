"""The moving-load engine against closed forms: static deflection, one moving force, the shared
benchmark (HSLM-A1 on a 25 m span), resonance speeds and time-step convergence."""

from types import SimpleNamespace

import numpy as np
import pytest

import tbi
from analytic import moving_force_modal_response, ss_beam_modes

L, M, EI = 25.0, 15000.0, 59367881040.4323  # f1 = 5 Hz (the benchmark beam)


def single_force(P=100e3):
    return SimpleNamespace(name="one force", axle_positions_m=np.array([0.0]), axle_loads_n=np.array([P]))


def test_quasi_static_midspan_deflection_equals_PL3_over_48EI():
    """A force crawling at 1 km/h deflects midspan by PL³/48EI: nine modes truncate the
    series Σ 2/(n⁴π⁴) after n = 9 at 1e-4 relative, the dynamic part at speed parameter
    v/(2 f₁ L) = 0.001 adds about 0.1 %: tolerance 0.5 %."""
    P = 100e3
    bridge = tbi.Bridge(ss_beam_modes(L, M, EI, 9))
    r = tbi.simulate(bridge, single_force(P), speed_kmh=1.0, outputs="midspan", dt=2e-3, tail_s=0.0)
    static = P * L ** 3 / (48 * EI)
    assert r.max_abs_displacement()[0] == pytest.approx(static, rel=5e-3)
    assert r.displacement.min() < 0  # down under the weight (+z up)


@pytest.mark.parametrize("method", ["newmark", "exact"])
@pytest.mark.parametrize("speed_kmh", [120.0, 300.0])
def test_one_moving_force_matches_series_solution(method, speed_kmh):
    """Max midspan displacement and acceleration of one force crossing a simply supported beam
    (modes 1-5, ζ = 2 %) against the exact modal series, both sampled on the same grid:
    within 1 % (the issue's requirement); dt = 0.1 ms resolves the 125 Hz mode 5 with 80 steps."""
    P, zeta, n_modes, dt = 100e3, 0.02, 5, 1e-4
    modes = ss_beam_modes(L, M, EI, n_modes, damping=zeta)
    bridge = tbi.Bridge(modes)
    r = tbi.simulate(bridge, single_force(P), speed_kmh=speed_kmh, outputs="midspan", dt=dt, method=method,
                     tail_s=0.5)
    v = speed_kmh / 3.6
    w = np.zeros_like(r.t)
    a = np.zeros_like(r.t)
    for n in range(1, n_modes + 1):
        omega = 2 * np.pi * modes.frequencies_hz[n - 1]
        q, qdd = moving_force_modal_response(r.t, L=L, m=M, omega=omega, zeta=zeta, n=n, P=P, v=v)
        phi_mid = np.sqrt(2 / (M * L)) * np.sin(n * np.pi / 2)
        w += phi_mid * q
        a += phi_mid * qdd
    assert r.max_abs_displacement()[0] == pytest.approx(np.abs(w).max(), rel=0.01)
    assert r.max_abs_acceleration()[0] == pytest.approx(np.abs(a).max(), rel=0.01)
    # Not only the peaks: the whole history, relative to its peak.
    assert np.abs(r.displacement[:, 0] - w).max() < 0.01 * np.abs(w).max()


def bench_bridge(bench, n_nodes=101):
    beam = bench["beam"]
    return tbi.Bridge(ss_beam_modes(beam["L"], beam["m"], beam["EI"], len(bench["modes"]["n"]), n_nodes=n_nodes,
                                    damping=bench["damping"]["zeta"]))


@pytest.mark.parametrize("method,tol_disp,tol_acc", [
    # Measured against the closed-form reference: Newmark 9.8e-5 / 3.3e-3, exact 1.7e-5 / 1.1e-3
    # (the benchmark's own cross-checks give the same numbers); tolerances 2-3x those.
    ("newmark", 3e-4, 7e-3),
    ("exact", 5e-5, 3e-3),
])
def test_benchmark_single_speed(bench, bench_train, method, tol_disp, tol_acc):
    ref = bench["reference"]["single_speed"]
    r = tbi.simulate(bench_bridge(bench), bench_train, speed_kmh=ref["speed_kmh"], outputs=12.5,
                     dt=bench["time"]["dt"], method=method, tail_s=bench["time"]["tail_s"])
    assert len(r.t) == ref["nt"]
    assert r.max_abs_displacement()[0] == pytest.approx(ref["max_abs_disp_m"], rel=tol_disp)
    assert r.max_abs_acceleration()[0] == pytest.approx(ref["max_abs_acc_m_s2"], rel=tol_acc)
    assert r.displacement.min() == pytest.approx(ref["min_disp_m"], rel=tol_disp)


def bench_sweep(bench, train, method):
    bridge = bench_bridge(bench)
    speeds = np.array(bench["reference"]["sweep"]["speed_kmh"])
    acc = np.array([tbi.simulate(bridge, train, speed_kmh=v, outputs=12.5, method=method).max_abs_acceleration()[0]
                    for v in speeds])
    return speeds, acc


def test_benchmark_sweep_exact_method(bench, bench_train):
    """The exact recurrence stays within 0.5 % of the reference over all 86 speeds
    (measured worst 0.27 % at 248.4 km/h)."""
    speeds, acc = bench_sweep(bench, bench_train, "exact")
    ref = np.array(bench["reference"]["sweep"]["max_abs_acc_m_s2"])
    assert np.max(np.abs(acc / ref - 1)) < 5e-3
    assert list(np.array(bench["reference"]["sweep"]["nt"])) == [
        int(np.floor(((bench["train"]["axle_offsets_m"][-1] + 25.0) / (v / 3.6) + 1.0) / 1e-3 + 1e-9)) + 1
        for v in speeds]


@pytest.mark.parametrize("method", ["newmark", "exact"])
def test_resonance_speeds_of_hslm_a1(bench, bench_train, method):
    """HSLM-A1 (D = 18 m) on the 25 m, 5 Hz span resonates at v = f·D/j: 324 km/h (j = 1) and
    162 km/h (j = 2). The computed envelope peaks there within one 3.6 km/h step."""
    speeds, acc = bench_sweep(bench, bench_train, method)
    f1, D = 5.0, 18.0
    for j, window in [(1, (300, 450)), (2, (144, 200))]:
        sel = (speeds >= window[0]) & (speeds <= window[1])
        v_peak = speeds[sel][np.argmax(acc[sel])]
        assert abs(v_peak - 3.6 * f1 * D / j) <= 3.6 + 1e-9, (j, v_peak)


def test_newmark_converges_second_order(bench, bench_train):
    """Halving dt divides the Newmark error in max acceleration by about 4 (second order);
    the error is measured against the exact recurrence at dt/16."""
    bridge = bench_bridge(bench)
    v = 300.0
    ref = tbi.simulate(bridge, bench_train, speed_kmh=v, outputs=12.5, dt=1e-3 / 16, method="exact")
    t_ref = ref.t
    errors = []
    for dt in [2e-3, 1e-3, 5e-4]:
        r = tbi.simulate(bridge, bench_train, speed_kmh=v, outputs=12.5, dt=dt)
        a_ref = np.interp(r.t, t_ref, ref.acceleration[:, 0])
        errors.append(np.abs(r.acceleration[:, 0] - a_ref).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 3.0) & (ratios < 5.0)), (errors, ratios)


def test_free_vibration_decays_at_the_modal_damping(bench, bench_train):
    """After the train leaves, the midspan response is free vibration: its envelope decays as
    exp(−ζωt) of the dominant first mode (checked over 2 s within 5 %)."""
    bridge = bench_bridge(bench)
    r = tbi.simulate(bridge, bench_train, speed_kmh=300.0, outputs=12.5, tail_s=2.5, method="exact",
                     record_modal=True)
    after = r.t > r.t_exit
    q1 = r.q[after, 0]
    t = r.t[after]
    peaks = [i for i in range(1, len(q1) - 1) if abs(q1[i]) >= abs(q1[i - 1]) and abs(q1[i]) > abs(q1[i + 1])]
    rate = -np.polyfit(t[peaks], np.log(np.abs(q1[peaks])), 1)[0]
    assert rate == pytest.approx(0.01 * 2 * np.pi * 5.0, rel=0.05)
    # The modal coordinates reproduce the point response: w = Σ ψ_j(x) q_j.
    psi = bridge.rail_shapes("rail", [12.5])[0][0]
    assert np.allclose(r.q @ psi, r.displacement[:, 0], rtol=0, atol=1e-12)


def test_interpolation_without_rotations_converges(bench, bench_train):
    """Without rotations the rail shapes come from finite-difference slopes; with 51 nodes the
    result differs from the exact-slope run by < 0.1 % in max acceleration."""
    beam = bench["beam"]
    with_rot = tbi.Bridge(ss_beam_modes(beam["L"], beam["m"], beam["EI"], 3, n_nodes=51))
    without = tbi.Bridge(ss_beam_modes(beam["L"], beam["m"], beam["EI"], 3, n_nodes=51, rotations=False))
    a1 = tbi.simulate(with_rot, bench_train, speed_kmh=300, outputs=12.5).max_abs_acceleration()[0]
    a2 = tbi.simulate(without, bench_train, speed_kmh=300, outputs=12.5).max_abs_acceleration()[0]
    assert a2 == pytest.approx(a1, rel=1e-3)
