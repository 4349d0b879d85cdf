"""Conditionally stable Newmark (Fox–Goodwin, γ = 1/2, β = 1/12): fourth-order phase, the
stability check against the highest frequency, and dt-independent VBI results."""

import re
import warnings

import numpy as np
import pytest

import tbi
from analytic import ss_beam_modes
from conftest import REPO

FOX_GOODWIN = 1.0 / 12.0


def one_mode_bridge(f_hz: float) -> tbi.Bridge:
    """A 25 m simply supported span (15 t/m) keeping its first mode only, tuned to ``f_hz``, undamped."""
    L, m = 25.0, 15e3
    ei = (2 * np.pi * f_hz) ** 2 * m * (L / np.pi) ** 4
    return tbi.Bridge.from_modes(ss_beam_modes(L, m, ei, 1), damping=0.0)


def algorithmic_omega_h(q: np.ndarray) -> float:
    """Ω̃h of free, undamped samples q_n of a linear two-step recurrence: q_{n+1} + q_{n−1} =
    2 cos(Ω̃h) q_n holds exactly (eigenvalues e^{±iΩ̃h}); least squares over all samples."""
    c = np.dot(q[1:-1], q[2:] + q[:-2]) / (2.0 * np.dot(q[1:-1], q[1:-1]))
    return float(np.arccos(c))


@pytest.mark.parametrize("beta, order", [(0.25, 2), (FOX_GOODWIN, 4)])
def test_period_error_is_fourth_order_for_fox_goodwin_and_second_for_average_acceleration(beta, order):
    """Free vibration of a 40 Hz mode after HSLM-A1 has left, dt = 2 and 1 ms (ωh = 0.50,
    0.25). The algorithmic frequency read off the samples equals the closed form of undamped
    Newmark with γ = 1/2, cos(Ω̃h) = 1 − (ωh)²/(2(1 + β(ωh)²)), to 1e-9; the period error
    T̃/T − 1 against the exact period shrinks by 2^order when dt halves (measured 3.95 and 16.1;
    accepted ±5 %), and at 1 ms is +5.2e-3 ≈ (ωh)²/12 for β = 1/4 and −8.3e-6 ≈ −(ωh)⁴/480
    for β = 1/12."""
    f = 40.0
    omega = 2 * np.pi * f
    bridge = one_mode_bridge(f)
    errors = []
    for dt in (2e-3, 1e-3):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", tbi.TbiWarning)
            r = tbi.simulate(bridge, tbi.trains.hslm_a(1), speed_kmh=200, outputs="midspan", dt=dt, beta=beta,
                             record_modal=True, tail_s=0.5)
        free = r.q[r.t > r.t_exit + 2 * dt, 0]
        wh = algorithmic_omega_h(free)
        closed = np.arccos(1 - (omega * dt) ** 2 / (2 * (1 + beta * (omega * dt) ** 2)))
        assert wh == pytest.approx(closed, rel=1e-9)
        errors.append(omega * dt / wh - 1.0)  # T̃/T − 1
    assert errors[0] / errors[1] == pytest.approx(2.0 ** order, rel=0.05)
    assert abs(errors[1]) < (6e-3 if order == 2 else 1e-5)


def test_a_step_beyond_the_stability_limit_is_refused_with_the_numbers():
    """β = 1/12 is stable for ω dt < √6; tbi keeps 10 %: a 40 Hz mode admits dt ≤ 0.9 √6/ω =
    8.7716 ms. At 10 ms the error names the mode, the step and that limit; β = 1/4 runs."""
    bridge = one_mode_bridge(40.0)
    dt_max = 0.9 * np.sqrt(6.0) / (2 * np.pi * 40.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", tbi.TbiWarning)
        with pytest.raises(ValueError) as e:
            tbi.simulate(bridge, tbi.trains.hslm_a(1), speed_kmh=200, outputs="midspan", dt=0.01, beta=FOX_GOODWIN)
        msg = str(e.value)
        assert "dt" in msg and "10.0000 ms" in msg and "the highest bridge mode (40.00 Hz)" in msg
        assert re.search(rf"use dt <= {dt_max * 1e3:.4f} ms or beta = 1/4", msg), msg
        tbi.simulate(bridge, tbi.trains.hslm_a(1), speed_kmh=200, outputs="midspan", dt=0.9 * dt_max,
                     beta=FOX_GOODWIN)
        tbi.simulate(bridge, tbi.trains.hslm_a(1), speed_kmh=200, outputs="midspan", dt=0.01)
        with pytest.raises(ValueError, match="gamma >= 1/2"):
            tbi.simulate(bridge, tbi.trains.hslm_a(1), speed_kmh=200, outputs="midspan", gamma=0.4)


def test_vbi_refuses_a_step_beyond_the_coupled_bound():
    """VBI checks the step against the coupled train–bridge bound (docs/numerics.md), which is
    above the bridge mode: HSLM-A1 on the 40 Hz span at 8.77 ms passes the bridge-mode limit
    (8.7716 ms) but not the coupled one (measured 8.7653 ms), and the error names that bound;
    8.7 ms runs."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", tbi.TbiWarning)
        with pytest.raises(ValueError, match="coupled train-bridge frequency bound.*or beta = 1/4"):
            tbi.simulate(one_mode_bridge(40.0), tbi.trains.hslm_a(1, model="vbi"), speed_kmh=200,
                         outputs="midspan", dt=8.77e-3, beta=FOX_GOODWIN)
        tbi.simulate(one_mode_bridge(40.0), tbi.trains.hslm_a(1, model="vbi"), speed_kmh=200,
                     outputs="midspan", dt=8.7e-3, beta=FOX_GOODWIN)


@pytest.mark.parametrize("n, speed_kmh", [(1, 324.0), (4, 250.0)])
def test_vbi_with_fox_goodwin_is_dt_independent_with_all_modes(n, speed_kmh):
    """The bundled span with all 6 modes (to 45 Hz): with β = 1/12 the max deck acceleration
    at dt = 1 ms is within 0.1 % of dt = 0.5 ms (measured +0.005 % for HSLM-A1 at 324 km/h,
    +0.045 % for HSLM-A4 at 250 km/h; 0.1 % ≈ 2× the larger), where β = 1/4 moves by −0.15 %
    and −1.96 % (the A4 case fails the issue's 1 %, asserted as the contrast)."""
    bridge = tbi.Bridge.from_file(REPO / "examples" / "ss25" / "ss25.modes", damping=0.01)
    train = tbi.trains.hslm_a(n, model="vbi")

    def peak(dt, beta):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", tbi.TbiWarning)
            r = tbi.simulate(bridge, train, speed_kmh=speed_kmh, outputs="deck_axis", x_start=-15.0, dt=dt,
                             beta=beta, record_vehicle=False)
        return r.max_abs_acceleration().max()

    assert peak(1e-3, FOX_GOODWIN) == pytest.approx(peak(5e-4, FOX_GOODWIN), rel=1e-3)
    if n == 4:
        assert abs(peak(1e-3, 0.25) / peak(5e-4, 0.25) - 1) > 1e-2


def test_sweeps_run_fox_goodwin_and_refuse_a_step_beyond_the_limit():
    """The parallel sweeps take β = 1/12 to the core: the TLM sweep's and the VBI sweep's peaks
    equal single tbi.simulate / _core.simulate_vbi runs, and a 20 ms step is refused with the
    limit (7.797 ms for the 45 Hz top mode of the bundled span). Tolerances: TLM 1e-12 of the
    peak (same arithmetic, blocked differently); VBI 1e-9 relative: the sweep's lane stepper
    differs from the single run by 1.5e-11 here, and by 5e-11 with β = 1/4 on the same run
    (measured), a rounding difference of the lane kernel, not of β."""
    from tbi import _core
    from tbi.sweep import sweep_speeds

    bridge = tbi.Bridge.from_file(REPO / "examples" / "ss25" / "ss25.modes", damping=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", tbi.TbiWarning)
        sw = sweep_speeds(bridge, [tbi.trains.hslm_a(4)], [250.0], outputs="deck_axis", beta=FOX_GOODWIN)
        r = tbi.simulate(bridge, tbi.trains.hslm_a(4), speed_kmh=250.0, outputs="deck_axis", beta=FOX_GOODWIN)
        with pytest.raises(ValueError, match=r"use dt <= 7\.7970 ms or beta = 1/4"):
            sweep_speeds(bridge, [tbi.trains.hslm_a(4)], [250.0], outputs="deck_axis", beta=FOX_GOODWIN, dt=0.02)
    a = r.max_abs_acceleration()
    np.testing.assert_allclose(sw.max_acceleration[0, 0], a, rtol=0, atol=1e-12 * a.max())

    points = bridge.output_points(["midspan", "quarter_span"])
    track = bridge.default_track()
    train = _core.VbiTrain.from_catalogue("HSLM-A1")
    common = dict(left_rail=track.left, right_rail=track.right, gamma=0.5, beta=FOX_GOODWIN, tail_s=1.0,
                  x_start=None, half_gauge=0.7175)
    got = {}
    _core.sweep_vbi(bridge._core, points, trains=[train], profiles=[_core.IrregularityProfile.zero()],
                    runs=[(0, 90.0, 0)], dt=1e-3, lowpass_sos=None, n_threads=1,
                    on_record=lambda i, rec: got.__setitem__(i, rec), **common)
    single = _core.simulate_vbi(bridge._core, points, train, speed=90.0, dt=1e-3, record_modal=False,
                                record_vehicle=False, **common)
    peak = np.abs(single.bridge.acceleration).max(axis=0)
    np.testing.assert_allclose(got[0].max_acceleration, peak, rtol=1e-9, atol=0)
    with pytest.raises(ValueError, match="conditionally stable.*or beta = 1/4"):
        _core.sweep_vbi(bridge._core, points, trains=[train], profiles=[_core.IrregularityProfile.zero()],
                        runs=[(0, 90.0, 0)], dt=0.02, lowpass_sos=None, n_threads=1,
                        on_record=lambda *rec: None, **common)
