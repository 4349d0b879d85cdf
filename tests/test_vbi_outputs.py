"""The engineer's outputs of a VBI passage: car-body comfort (EN 1990 A2), ΔP/P̄ (seed 001
Eq. 17), Sperling Wz (seed 003 §6) and the DAF of the deck displacement (seed 004 §3.4), on
the result and in `tbi run` — each checked against the pure functions of tbi.indices called
on the raw arrays, and the DAF's static reference against the closed-form modal sum."""

import csv
import dataclasses
import json
import textwrap
import warnings

import numpy as np
import pytest

import tbi
from analytic import ss_beam_modes
from conftest import REPO
from tbi import indices
from tbi.cli import main

L, M = 25.0, 15e3
EI = (2 * np.pi * 5.0) ** 2 * M * (L / np.pi) ** 4
N_MODES = 3


@pytest.fixture(scope="module")
def beam():
    return tbi.Bridge.from_modes(ss_beam_modes(L, M, EI, N_MODES, n_nodes=51))


@pytest.fixture(scope="module")
def run(beam):
    """HSLM-A4 at 250 km/h with an irregularity and 15 m of approach (6.6 s record)."""
    train = tbi.trains.hslm_a(4, model="vbi")
    irr = tbi.track.Irregularity("claus-schiehlen", seed=5)
    return train, tbi.simulate(beam, train, speed_kmh=250, outputs=["midspan", L / 4], irregularity=irr,
                               x_start=-15.0, tail_s=0.5, record_vehicle=False)


def test_comfort_unloading_and_sperling_equal_the_pure_functions(run):
    train, r = run
    v = r.vehicle
    dt = r.t[1] - r.t[0]
    assert v.dt == pytest.approx(dt, rel=1e-12)
    a = v.car_body_acceleration
    # Comfort: the methods pass the car-body series unchanged; the peak is max |a| per body.
    c, ref = v.comfort(), indices.car_body_comfort(a, dt=dt)
    np.testing.assert_array_equal(c.max_abs_acceleration, np.abs(a).max(axis=0))
    assert c.level == ref.level and len(c.level) == len(train.car_body_labels)
    lp = v.comfort(lowpass_hz=20.0)
    np.testing.assert_array_equal(lp.max_abs_acceleration,
                                  indices.car_body_comfort(a, dt=dt, lowpass_hz=20.0).max_abs_acceleration)
    # ΔP/P̄ per wheel, P̄ = mean static wheel load of the wheelset (seed 001 §4.2.2).
    forces = v.wheel_forces.reshape(r.t.size, -1)
    p_bar = np.repeat(v.static_wheel_loads.mean(axis=1), 2)
    u, ref = v.wheel_unloading(), indices.wheel_unloading(forces, p_bar, dt=dt)
    np.testing.assert_allclose(u.max_ratio, ((p_bar - forces) / p_bar).max(axis=0), rtol=0, atol=1e-15)
    assert u.verdict == ref.verdict and len(u.verdict) == 2 * train.n_wheelsets
    np.testing.assert_array_equal(v.unloading_ratio().max(axis=0), u.max_ratio)
    # Sperling Wz of the vertical car-body acceleration.
    np.testing.assert_array_equal(v.sperling().wz, indices.sperling_index(a, dt=dt, direction="vertical").wz)
    # The irregularity makes every index non-trivial.
    assert 0.05 < c.max_abs_acceleration.max() < 1.0 and 0.05 < u.max_ratio.max() < 0.6
    assert np.all(v.sperling().wz > 0.5)


def test_summary_holds_the_indices_and_their_limits(run):
    _, r = run
    v = r.vehicle
    s = json.loads(json.dumps(r.summary()))["vehicle"]  # JSON round trip: plain types only
    c, u, wz = v.comfort(), v.wheel_unloading(), v.sperling().wz
    assert s["max_abs_car_body_acceleration_m_s2"] == c.max_abs_acceleration.tolist()
    assert s["comfort_level"] == list(c.level) and s["worst_comfort_level"] == c.worst_level
    assert s["comfort_limits_m_s2"] == {"very good": 1.0, "good": 1.3, "acceptable": 2.0}
    assert s["sperling_wz"] == wz.tolist() and s["max_sperling_wz"] == wz.max()
    assert s["max_unloading_ratio"] == u.max_ratio.max() and s["unloading_verdict"] == u.verdict[u.worst]
    assert s["max_unloading_wheel"] == v.wheel_labels[u.worst]
    assert s["unloading_limits"] == {"increased safety margin": 0.60, "eligible": 0.65}
    assert s["min_wheel_force_n"] == v.wheel_forces.min() and s["contact_lost"] is False


def test_sperling_is_none_for_records_shorter_than_two_seconds(run):
    """Wz needs 1/0.5 Hz = 2 s of record: the summary says None, the method names the array."""
    v = run[1].vehicle
    short = dataclasses.replace(v, car_body_acceleration=v.car_body_acceleration[:1500],
                                wheel_forces=v.wheel_forces[:1500])
    assert short.summary()["sperling_wz"] is None and short.summary()["max_sperling_wz"] is None
    with pytest.raises(ValueError, match="acceleration"):
        short.sperling()


def test_quasi_static_peaks_match_the_modal_sum_and_give_the_daf(beam, run):
    """Y_p against w(x) = Σ_j ψ_j(x) Σ_k P_k ψ_j(x_k)/ω_j² with the exact sine shapes, the
    axles stepped by 1 cm (tolerance 1e-4: the Hermite interpolation of the sampled shapes
    between nodes 0.5 m apart and the 5 cm step of the core, both O(h²) on the peak)."""
    train, r = run
    peaks = tbi.quasi_static_peaks(beam, train, outputs=["midspan", L / 4])
    n = np.arange(1, N_MODES + 1)
    omega2 = ((n * np.pi / L) ** 2 * np.sqrt(EI / M)) ** 2
    amp = np.sqrt(2 / (M * L))
    front = np.arange(0.0, L + train.length_m, 0.01)
    x = front[:, None] - train.axle_positions_m[None, :]
    on = (x >= 0) & (x <= L)
    modal = np.einsum("sk,skj->sj", np.where(on, train.axle_loads_n, 0.0),
                      amp * np.sin(np.pi * x[..., None] * n / L)) / omega2
    for col, xo in enumerate([L / 2, L / 4]):
        w = modal @ (amp * np.sin(np.pi * xo * n / L))
        assert peaks[col] == pytest.approx(np.abs(w).max(), rel=1e-4)
    d = r.dynamic_amplification(peaks)
    np.testing.assert_array_equal(d.max_static, peaks)
    np.testing.assert_allclose(d.daf, np.abs(r.displacement).max(axis=0) / peaks, rtol=1e-15)
    assert np.all((d.daf > 1.0) & (d.daf < 1.5)) and np.allclose(d.impact_factor, d.daf - 1)
    with pytest.raises(ValueError, match="quasi_static"):
        r.dynamic_amplification(peaks[:1])
    with pytest.raises(ValueError, match="no static deflection at output point 'x=6.25'"):
        r.dynamic_amplification(np.array([peaks[0], 0.0]))


def test_daf_from_a_crawl_run_equals_the_pure_function(beam, run):
    """A crawl-speed moving-load run of the static axle loads as the reference: the method
    passes both histories to tbi.indices.dynamic_amplification, and the crawl peak is the
    quasi-static peak to 2e-3 (measured 6e-4: the residual dynamics at 1 m/s, axle rate
    v/d ≈ 0.4 Hz against f₁ = 5 Hz, and the 2 cm sampling of the peak)."""
    train, r = run
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", tbi.TbiWarning)  # dt vs the 45 Hz mode: "exact" needs no small dt
        crawl = tbi.simulate(beam, train, speed_m_s=1.0, outputs=["midspan", L / 4], model="tlm", dt=0.02,
                             method="exact", tail_s=0.0)
    d = r.dynamic_amplification(crawl)
    ref = indices.dynamic_amplification(r.displacement, crawl.displacement)
    np.testing.assert_array_equal(d.daf, ref.daf)
    peaks = tbi.quasi_static_peaks(beam, train, outputs=["midspan", L / 4])
    np.testing.assert_allclose(d.max_static, peaks, rtol=2e-3)


def test_tbi_run_writes_and_prints_the_vehicle_indices(tmp_path, capsys):
    """`tbi run` on a VBI scenario: summary.json, the CSV table and the printed lines hold
    the indices of a direct tbi.simulate of the same passage. `tbi run` steps its VBI runs in
    the sweep's lane kernel, whose lanes do the single passage's operations (tbi-core's
    sweep::vbi test records_equal_peaks_of_simulate_vbi: equal bit for bit); 1e-12 leaves room
    only for the Python-side reductions."""
    modes = REPO / "examples" / "ss25" / "ss25.modes"
    path = tmp_path / "scenario.toml"
    path.write_text(textwrap.dedent(f'''
        title = "VBI outputs"
        [bridge]
        modes = "{modes}"
        damping = 0.01
        [speeds]
        values_kmh = [230.0]
        [outputs]
        points = ["midspan"]
        [trains]
        names = ["HSLM-A2"]
        model = "vbi"
        [track]
        irregularity = "claus-schiehlen"
        seed = 7
        approach_m = 15.0
        [solver]
        dt = 0.001
        tail_s = 0.3
    '''))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "-q"]) == 0
    printed = capsys.readouterr().out
    bridge = tbi.Bridge.from_file(modes, damping=0.01)
    train = tbi.trains.hslm_a(2, model="vbi")
    r = tbi.simulate(bridge, train, speed_kmh=230.0, outputs=["midspan"], dt=1e-3, tail_s=0.3,
                     x_start=bridge.rail_extent()[0] - 15.0, record_vehicle=False,
                     irregularity=tbi.track.Irregularity("claus-schiehlen", seed=7))
    v = r.vehicle
    c, u, wz = v.comfort(), v.wheel_unloading(), v.sperling().wz
    daf = r.dynamic_amplification(tbi.quasi_static_peaks(bridge, train, outputs=["midspan"])).daf[0]
    summary = json.loads((out / "summary.json").read_text())
    veh = summary["vehicle"]["HSLM-A2"]
    deck = vehicle = 1e-12
    assert veh["max_abs_car_body_acceleration_m_s2"] == [pytest.approx(c.max_abs_acceleration.max(), rel=vehicle)]
    assert veh["comfort_level"] == [c.worst_level]
    assert veh["max_sperling_wz"] == [pytest.approx(wz.max(), rel=vehicle)]
    assert veh["max_unloading_ratio"] == [pytest.approx(u.max_ratio.max(), rel=vehicle)]
    assert veh["min_wheel_force_n"] == [pytest.approx(v.wheel_forces.min(), rel=vehicle)]
    assert veh["unloading_verdict"] == [u.verdict[u.worst]]
    assert summary["per_train"]["HSLM-A2"]["daf"] == [pytest.approx(daf, rel=deck)]
    assert summary["vehicle_limits"]["unloading_seed001_eq17"] == {"increased safety margin": 0.6, "eligible": 0.65}
    with (out / "max_response.csv").open() as fh:
        row = next(csv.DictReader(fh))
    assert float(row["max_sperling_wz"]) == pytest.approx(wz.max(), rel=vehicle)
    assert row["comfort_level_en1990"] == c.worst_level and float(row["daf"]) == pytest.approx(daf, rel=deck)
    assert f"car body {c.max_abs_acceleration.max():.3f} m/s² ({c.worst_level}, EN 1990 A2)" in printed
    assert f"ΔP/P̄ {u.max_ratio.max():.3f} ({u.verdict[u.worst]}, seed 001 Eq. 17)" in printed
    assert f"Sperling Wz {wz.max():.2f}; DAF {daf:.3f}" in printed
