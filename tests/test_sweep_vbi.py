"""The VBI run kind of the sweep kernel: each record equals the peaks of tbi-core's own VBI
passage (deck, car bodies, wheel unloading ΔP/P̄), per irregularity realisation."""

from pathlib import Path

import numpy as np
import pytest

import tbi
from tbi import _core

SS25 = Path(__file__).resolve().parents[1] / "examples" / "ss25" / "ss25.modes"


@pytest.fixture(scope="module")
def setup():
    bridge = tbi.Bridge.from_file(SS25, damping=0.01)
    points = bridge.output_points(["midspan", "quarter_span"])
    track = bridge.default_track()
    train = _core.VbiTrain.from_catalogue("HSLM-A1")
    length = float(train.axle_distances_m[-1])
    # Two realisations of the German low-disturbance spectrum covering every wheel position
    # (the first axle runs on until the last has left and the 1 s tail is over: < 700 m here).
    profiles = [_core.IrregularityProfile.spectral("german-low", -length - 5.0, 700.0, seed) for seed in (1, 2)]
    return bridge, points, track, train, profiles


def test_vbi_records_equal_single_passages(setup):
    """The sweep steps the runs of a train four at a time in SIMD lanes (tbi-core
    coupling::lanes), which orders the same sums differently from a single passage: the deck
    peaks agree to 1e-9 relative, the vehicle peaks to 2e-6 (round-off of x_v, which carries
    the static deflection, times a0 = 4/dt² in Newmark's acceleration; two single runs whose
    speeds differ by 4e-16 relative differ by 3e-7 in the car-body peaks, tbi-core
    sweep::vbi tests)."""
    bridge, points, track, train, profiles = setup
    runs = [(0, 250.0 / 3.6, 0), (0, 250.0 / 3.6, 1), (0, 324.0 / 3.6, 1)]
    got = {}
    out = _core.sweep_vbi(bridge._core, points, trains=[train], profiles=profiles, left_rail=track.left,
                          right_rail=track.right, runs=runs, dt=1e-3, gamma=0.5, beta=0.25, tail_s=1.0, x_start=None,
                          half_gauge=0.7175, lowpass_sos=None, n_threads=2,
                          on_record=lambda i, rec: got.__setitem__(i, rec))
    assert out.completed == len(runs) == len(got)
    for i, (_, speed, real) in enumerate(runs):
        r = _core.simulate_vbi(bridge._core, points, train, left_rail=track.left, right_rail=track.right, speed=speed,
                               dt=1e-3, gamma=0.5, beta=0.25, tail_s=1.0, x_start=None, half_gauge=0.7175,
                               record_modal=False, record_vehicle=False, irregularity=profiles[real])
        rec = got[i]
        acc, disp, n_steps, body = rec.max_acceleration, rec.max_displacement, rec.n_steps, rec.max_car_body_acceleration
        unloading, min_force, series = rec.max_wheel_unloading, rec.min_wheel_force, rec.car_body_acceleration
        assert series is None  # the car-body history only when asked for (car_body_series=True)
        assert n_steps == r.bridge.n_steps
        np.testing.assert_allclose(acc, np.abs(r.bridge.acceleration).max(axis=0), rtol=1e-9, atol=0)
        np.testing.assert_allclose(disp, np.abs(r.bridge.displacement).max(axis=0), rtol=1e-9, atol=0)
        np.testing.assert_allclose(body, np.abs(r.car_body_acceleration).max(axis=0), rtol=2e-6, atol=0)
        p0 = np.asarray(r.static_wheel_loads).ravel()
        forces = np.asarray(r.wheel_forces).reshape(r.bridge.n_steps, -1)
        np.testing.assert_allclose(unloading, ((p0 - forces) / p0).max(axis=0), rtol=2e-6, atol=0)
        np.testing.assert_allclose(min_force, forces.min(axis=0), rtol=2e-6, atol=0)
    # The realisations differ: irregularities change the vehicle response.
    assert not np.array_equal(got[0].max_car_body_acceleration, got[1].max_car_body_acceleration)


def test_vbi_realisation_out_of_range_is_a_clear_error(setup):
    bridge, points, track, train, profiles = setup
    with pytest.raises(ValueError, match="realisation"):
        _core.sweep_vbi(bridge._core, points, trains=[train], profiles=profiles[:1], left_rail=track.left,
                        right_rail=track.right, runs=[(0, 70.0, 3)], dt=1e-3, gamma=0.5, beta=0.25, tail_s=1.0,
                        x_start=None, half_gauge=0.7175, lowpass_sos=None, n_threads=1, on_record=lambda *a: None)


def test_vbi_car_body_series_on_request(setup):
    """With car_body_series=True each record also carries the car-body accelerations of every
    step, equal to those of the single passage to the lanes' round-off (2e-6 of each body's
    peak), and the peaks are unchanged."""
    bridge, points, track, train, profiles = setup
    common = dict(trains=[train], profiles=profiles, left_rail=track.left, right_rail=track.right,
                  runs=[(0, 250.0 / 3.6, 1)], dt=1e-3, gamma=0.5, beta=0.25, tail_s=1.0, x_start=None,
                  half_gauge=0.7175, lowpass_sos=None, n_threads=1)
    lean, full = {}, {}
    _core.sweep_vbi(bridge._core, points, on_record=lambda i, rec: lean.__setitem__(i, rec), **common)
    _core.sweep_vbi(bridge._core, points, on_record=lambda i, rec: full.__setitem__(i, rec),
                    car_body_series=True, **common)
    r = _core.simulate_vbi(bridge._core, points, train, left_rail=track.left, right_rail=track.right,
                           speed=250.0 / 3.6, dt=1e-3, gamma=0.5, beta=0.25, tail_s=1.0, x_start=None,
                           half_gauge=0.7175, record_modal=False, record_vehicle=False, irregularity=profiles[1])
    series = full[0].car_body_acceleration
    ref = np.asarray(r.car_body_acceleration)
    assert series.shape == ref.shape == (r.bridge.n_steps, len(r.car_body_labels))
    assert np.abs(series - ref).max(axis=0).max() <= 2e-6 * np.abs(ref).max(axis=0).min()
    assert lean[0].car_body_acceleration is None
    for name in ("max_acceleration", "max_displacement", "n_steps", "t_exit", "max_car_body_acceleration",
                 "max_wheel_unloading", "min_wheel_force"):
        np.testing.assert_array_equal(getattr(lean[0], name), getattr(full[0], name))


def test_sweep_speeds_runs_multibody_trains_in_the_lane_kernel():
    """tbi.sweep.sweep_speeds follows the trains: VBI trains run in the lane kernel, and its
    peaks and per-run vehicle indices equal those of tbi.simulate of each run to the lanes'
    round-off (deck 1e-9, vehicle 2e-6); the levels and verdicts are the same labels."""
    bridge = tbi.Bridge.from_file(SS25, damping=0.01)
    train = tbi.trains.hslm_a(1, model="vbi")
    irregularity = tbi.track.Irregularity("german-low", seed=4)
    speeds = [230.0, 290.0]
    sw = tbi.sweep.sweep_speeds(bridge, [train], speeds, outputs=["midspan"], irregularity=irregularity,
                                tail_s=0.5, n_threads=2)
    assert sw.meta["model"] == "vbi"
    veh = sw.meta["vehicle"]
    for j, v in enumerate(speeds):
        r = tbi.simulate(bridge, train, speed_kmh=v, outputs=["midspan"], irregularity=irregularity, tail_s=0.5,
                         record_vehicle=False)
        np.testing.assert_allclose(sw.max_acceleration[0, j], r.max_abs_acceleration(), rtol=1e-9, atol=0)
        np.testing.assert_allclose(sw.max_displacement[0, j], r.max_abs_displacement(), rtol=1e-9, atol=0)
        s = r.vehicle.summary()
        assert veh["max_abs_car_body_acceleration_m_s2"][0][j] == pytest.approx(
            max(s["max_abs_car_body_acceleration_m_s2"]), rel=2e-6)
        assert veh["comfort_level"][0][j] == s["worst_comfort_level"]
        assert veh["max_sperling_wz"][0][j] == pytest.approx(s["max_sperling_wz"], rel=2e-6)
        assert veh["max_unloading_ratio"][0][j] == pytest.approx(s["max_unloading_ratio"], rel=2e-6)
        assert veh["unloading_verdict"][0][j] == s["unloading_verdict"]
        assert veh["min_wheel_force_n"][0][j] == pytest.approx(s["min_wheel_force_n"], rel=2e-6)
    with pytest.raises(ValueError, match="cannot share a sweep"):
        tbi.sweep.sweep_speeds(bridge, [train, tbi.trains.hslm_a(1)], speeds)
