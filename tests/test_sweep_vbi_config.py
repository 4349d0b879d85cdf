"""VBI sweeps from a configuration (model = "vbi"): parsing and errors of the VBI keys, records
equal to single tbi.simulate VBI passages, realisation statistics equal numpy's on the stored
records, the comfort verdict, kill/resume, and ``tbi sweep`` on a VBI config."""

import csv
import json
import signal
import warnings
from pathlib import Path

import numpy as np
import pytest

import tbi
from tbi.cli import EXIT_FAIL, main
from tbi.errors import ScenarioError
from tbi.sweep import SpeedSweep
from tbi.sweep.config import load_sweep_config
from tbi.sweep.runner import run_sweep
from tbi.track import Irregularity
from tbi.trains import VbiTrain
from test_sweep_resume import assert_same_results, cli, records, snapshot, wait_for_records, write_config

REPO = Path(__file__).resolve().parents[1]
SS25 = REPO / "examples" / "ss25" / "ss25.modes"
POINTS = ["midspan", "quarter_span"]

#: 2 trains x 2 speeds x 3 realisations of the German low-disturbance spectrum (seeds 11-13).
VBI_CONFIG = f"""
title = "VBI sweep"
[bridge]
modes = "{SS25}"
damping = 0.01
[trains]
names = ["HSLM-A1", "HSLM-A4"]
[speeds]
values_kmh = [230.4, 324.0]
[solver]
model = "vbi"
dt = 0.001
[outputs]
points = ["midspan", "quarter_span"]
lowpass_hz = "en1990"
[irregularity]
spectrum = "german-low"
realisations = 3
seed = 11
[execution]
threads = 2
"""


def test_vbi_keys_parse(tmp_path):
    cfg = load_sweep_config(write_config(tmp_path, VBI_CONFIG.replace(
        'seed = 11', 'seed = 11\nband_m = [2.0, 30.0]\nharmonics = 500\ngrid_spacing_m = 0.2')
        .replace('dt = 0.001', 'dt = 0.001\nhalf_gauge_m = 0.75')))
    assert cfg.model == "vbi" and cfg.realisations == 3 and cfg.half_gauge_m == 0.75
    assert cfg.irregularity == Irregularity("german-low", seed=11, band_m=(2.0, 30.0), harmonics=500,
                                            grid_spacing_m=0.2)
    assert cfg.statistic == "q95"  # the VBI default over realisations
    fleet = cfg.trains()
    assert [t.name for t in fleet] == ["HSLM-A1", "HSLM-A4"] and all(isinstance(t, VbiTrain) for t in fleet)
    # No [irregularity] spectrum: smooth rails.
    smooth = load_sweep_config(write_config(tmp_path, VBI_CONFIG.replace('spectrum = "german-low"\nrealisations = 3\n',
                                                                         ''), "smooth.toml"))
    assert smooth.irregularity is None and smooth.realisations == 1


@pytest.mark.parametrize("edit,field,line", [
    (lambda t: t.replace('"german-low"', '"bumpy"'), "irregularity.spectrum", 17),
    (lambda t: t.replace('seed = 11', 'seed = 11\nband_m = [25.0, 3.0]'), "irregularity.band_m", 20),
    (lambda t: t.replace('seed = 11', 'seed = -1'), "irregularity.seed", 19),
    (lambda t: t.replace('realisations = 3', 'realisations = 0'), "irregularity.realisations", 18),
    (lambda t: t.replace('spectrum = "german-low"\n', ''), "irregularity.realisations", 17),
    (lambda t: t.replace('seed = 11', 'seed = 11\ngrid_spacing_m = 1.0'), "irregularity.grid_spacing_m", 20),
    (lambda t: t.replace('spectrum = "german-low"', 'file = "nowhere.csv"').replace('seed = 11\n', ''),
     "irregularity.file", 17),
    (lambda t: t.replace('seed = 11', 'seed = 11\nfile = "p.csv"'), "irregularity.spectrum", 17),
    (lambda t: t.replace('seed = 11', 'seed = 11\nwavy = 1'), "irregularity.wavy", 20),
    (lambda t: t.replace('dt = 0.001', 'dt = 0.001\nmethod = "exact"'), "solver.method", 13),
    (lambda t: t.replace('dt = 0.001', 'dt = 0.001\nhalf_gauge_m = -0.7'), "solver.half_gauge_m", 13),
    # Moving loads see no irregularity and have no wheelsets.
    (lambda t: t.replace('model = "vbi"', 'model = "tlm"'), "irregularity.spectrum", 17),
    (lambda t: t.replace('model = "vbi"', 'model = "tlm"\nhalf_gauge_m = 0.7'), "solver.half_gauge_m", 12),
])
def test_vbi_config_errors_name_file_line_and_field(tmp_path, edit, field, line):
    cfg = write_config(tmp_path, edit(VBI_CONFIG), "bad.toml")
    with pytest.raises(ScenarioError) as e:
        load_sweep_config(cfg)
    assert (e.value.field, e.value.file, e.value.line) == (field, str(cfg), line)


def test_vbi_train_file_errors_name_the_field(tmp_path):
    cfg = write_config(tmp_path, VBI_CONFIG.replace('names = ["HSLM-A1", "HSLM-A4"]', 'files = ["missing.toml"]'))
    with pytest.raises(ScenarioError) as e:
        load_sweep_config(cfg).trains()
    assert e.value.field == "trains.files" and "missing.toml" in str(e.value)


@pytest.fixture(scope="module")
def vbi_sweep(tmp_path_factory):
    folder = tmp_path_factory.mktemp("vbi")
    cfg = write_config(folder, VBI_CONFIG)
    outcome = run_sweep(cfg, folder / "out", progress=False)
    assert outcome.runs_computed == 2 * 2 * 3
    return outcome


def test_vbi_records_equal_single_simulate_passages(vbi_sweep):
    """Each stored record equals the peaks of tbi.simulate(model="vbi", irregularity=
    Irregularity("german-low", seed=11 + r)) for that train and speed, to round-off: the sweep
    steps four runs at a time in SIMD lanes, which orders the same sums differently (deck peaks
    to 1e-9 relative, vehicle peaks to 2e-6: tests/test_sweep_vbi.py says why), and low-passes
    the modal accelerations in the core instead of in numpy."""
    bridge = tbi.Bridge.from_file(SS25, damping=0.01)
    out = vbi_sweep.out
    checked = 0
    for rec in records(out):
        assert rec["model"] == "vbi"
        train = tbi.trains.hslm_a(int(rec["train"][6:]), model="vbi")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = tbi.simulate(bridge, train, speed_kmh=rec["speed_kmh"], outputs=POINTS, model="vbi",
                             lowpass_hz="en1990", record_vehicle=False,
                             irregularity=Irregularity("german-low", seed=11 + rec["realisation"]))
        acc = r.max_abs_acceleration()
        np.testing.assert_allclose(rec["max_acceleration_m_s2"], acc, rtol=1e-9, atol=0)
        np.testing.assert_allclose(rec["max_displacement_m"], r.max_abs_displacement(), rtol=1e-9, atol=0)
        assert rec["n_steps"] == r.t.size
        np.testing.assert_allclose(rec["max_car_body_acceleration_m_s2"],
                                   np.abs(r.vehicle.car_body_acceleration).max(axis=0), rtol=2e-6, atol=0)
        np.testing.assert_allclose(rec["max_wheel_unloading"], r.vehicle.unloading_ratio().max(axis=0).ravel(),
                                   rtol=2e-6, atol=0)
        checked += 1
    assert checked == 12
    # The realisations differ (so the statistics below are not trivially equal).
    body = {rec["realisation"]: rec["max_car_body_acceleration_m_s2"]
            for rec in records(out) if ".HSLM-A1.0324.0000kmh." in rec["run_id"]}
    assert len({tuple(v) for v in body.values()}) == 3


def stored_arrays(out: Path, trains, speeds, n_r):
    acc = np.empty((len(trains), len(speeds), n_r, len(POINTS)))
    disp = np.empty_like(acc)
    body = np.empty((len(trains), len(speeds), n_r))
    unl = np.empty_like(body)
    for rec in records(out):
        i, j, r = trains.index(rec["train"]), speeds.index(rec["speed_kmh"]), rec["realisation"]
        acc[i, j, r], disp[i, j, r] = rec["max_acceleration_m_s2"], rec["max_displacement_m"]
        body[i, j, r] = max(rec["max_car_body_acceleration_m_s2"])
        unl[i, j, r] = max(rec["max_wheel_unloading"])
    return acc, disp, body, unl


def test_statistics_equal_numpy_on_the_stored_records(vbi_sweep):
    out = vbi_sweep.out
    trains, speeds = ["HSLM-A1", "HSLM-A4"], [230.4, 324.0]
    acc, disp, body, unl = stored_arrays(out, trains, speeds, 3)
    ref = {"mean": lambda x: x.mean(axis=2), "std": lambda x: x.std(axis=2),
           "q95": lambda x: np.quantile(x, 0.95, axis=2), "max": lambda x: x.max(axis=2)}
    npz = np.load(out / "peaks_ss25.npz")
    for s, f in ref.items():
        for q, x in (("max_acceleration", acc), ("max_displacement", disp), ("max_car_body_acceleration", body),
                     ("max_wheel_unloading", unl)):
            np.testing.assert_array_equal(npz[f"{s}_{q}"], f(x), err_msg=f"{s} {q}")
    # The envelopes and the check use the 95 % quantile (the VBI default).
    sw = vbi_sweep.results["ss25"]
    np.testing.assert_array_equal(sw.max_acceleration, ref["q95"](acc))
    np.testing.assert_array_equal(sw.vehicle["max_car_body_acceleration"], ref["q95"](body))
    assert vbi_sweep.checks["ss25"]["governing"]["max_acceleration_m_s2"] == ref["q95"](acc).max()
    # The results table: per train and speed, the statistics at the row's point, and the vehicle's.
    rows = list(csv.DictReader((out / "max_response.csv").open()))
    assert len(rows) == 4
    for row in rows:
        i, j = trains.index(row["train"]), speeds.index(float(row["speed_kmh"]))
        k = POINTS.index(row["at_point"].split(":")[0])
        for s, f in ref.items():
            assert float(row[f"max_acceleration_{s}_m_s2"]) == f(acc)[i, j, k]
            assert float(row[f"max_car_body_acceleration_{s}_m_s2"]) == f(body)[i, j]
            assert float(row[f"max_wheel_unloading_{s}"]) == f(unl)[i, j]
        assert row["comfort_level"] == tbi.indices.comfort_level(ref["q95"](body)[i, j])
    # Every (train, speed, point) in statistics_<bridge>.csv.
    stat_rows = list(csv.DictReader((out / "statistics_ss25.csv").open()))
    assert len(stat_rows) == 2 * 2 * 2
    for row in stat_rows:
        i, j = trains.index(row["train"]), speeds.index(float(row["speed_kmh"]))
        k = POINTS.index(row["point"].split(":")[0])
        for s, f in ref.items():
            assert float(row[f"acc_{s}_m_s2"]) == f(acc)[i, j, k]
            assert float(row[f"disp_{s}_m"]) == f(disp)[i, j, k]
    report = (out / "report.md").read_text()
    assert "Passenger comfort" in report and "Statistics over the 3 irregularity realisations" in report


def test_comfort_verdict_names_train_and_speed():
    """Table A2.9: b_v <= 1.0 very good, <= 1.3 good, <= 2.0 acceptable."""
    body = np.array([[0.4, 0.9, 1.2], [0.5, 1.0, 0.8]])
    sw = SpeedSweep(train_names=["A", "B"], speeds_kmh=np.array([200.0, 250.0, 300.0]), labels=["p"],
                    max_acceleration=np.zeros((2, 3, 1)), max_displacement=np.zeros((2, 3, 1)),
                    vehicle={"max_car_body_acceleration": body, "max_wheel_unloading": np.full((2, 3), 0.1)})
    strict = sw.comfort_check("very good")
    assert (strict["verdict"], strict["level"]) == ("FAIL", "good")
    assert strict["governing"] == {"train": "A", "speed_kmh": 300.0, "max_car_body_acceleration_m_s2": 1.2}
    assert strict["max_passing_vlim_kmh"] == 250.0  # 1.0 at 250 km/h is still "very good"
    assert strict["exceedances"] == [{"train": "A", "speed_kmh": 300.0}]
    assert strict["per_train"]["B"] == {"max_car_body_acceleration_m_s2": 1.0, "at_speed_kmh": 250.0,
                                        "level": "very good"}
    assert sw.comfort_check("good")["verdict"] == "PASS"
    tlm = SpeedSweep(train_names=["A"], speeds_kmh=np.array([200.0]), labels=["p"],
                     max_acceleration=np.zeros((1, 1, 1)), max_displacement=np.zeros((1, 1, 1)))
    assert tlm.comfort_check() is None and tlm.wheel_unloading() is None


#: 1 train x 5 speeds x 3 realisations on one thread: long enough (~1-2 s) to be killed mid-way.
KILL_CONFIG = VBI_CONFIG.replace('names = ["HSLM-A1", "HSLM-A4"]', 'names = ["HSLM-A1"]').replace(
    'values_kmh = [230.4, 324.0]', 'start_kmh = 200\nstop_kmh = 280\nstep_kmh = 20').replace(
    'threads = 2', 'threads = 1')
N_KILL = 5 * 3


@pytest.mark.slow
def test_vbi_sigkill_then_resume_is_identical(tmp_path):
    reference = tmp_path / "reference"
    run_sweep(write_config(reference, KILL_CONFIG), reference / "out", threads=2, progress=False)
    cfg = write_config(tmp_path / "killed", KILL_CONFIG)
    out = tmp_path / "killed" / "out"
    proc = cli(cfg, "--out", out, "-q")
    wait_for_records(proc, out, 3)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    before = snapshot(out)
    assert 3 <= len(before) < N_KILL, "the kill must land mid-sweep"
    resumed = run_sweep(cfg, out, resume=True, progress=False)
    assert (resumed.runs_stored_before, resumed.runs_computed) == (len(before), N_KILL - len(before))
    after = snapshot(out)
    assert len(after) == N_KILL
    for name, old in before.items():
        assert after[name] == old, f"{name} was rewritten on resume"
    assert_same_results(out, reference / "out")


def test_cli_sweep_on_a_vbi_config(tmp_path, capsys):
    text = VBI_CONFIG.replace('realisations = 3', 'realisations = 1').replace('names = ["HSLM-A1", "HSLM-A4"]',
                                                                             'names = ["HSLM-A1"]')
    cfg = write_config(tmp_path, text + '[check]\ncomfort = "good"\n')
    out = tmp_path / "out"
    assert main(["sweep", str(cfg), "--out", str(out), "-q"]) == EXIT_FAIL  # the deck check fails
    printed = capsys.readouterr().out
    verdict = json.loads((out / "verdicts.json").read_text())[0]
    assert verdict["comfort_required"] == "good" and verdict["comfort_verdict"] == "PASS"
    assert f"comfort PASS: {verdict['comfort_level']} (required good)" in printed
    assert f"{verdict['comfort_train']} at {verdict['comfort_speed_kmh']:g} km/h" in printed
    summary = json.loads((out / "summary.json").read_text())
    b = summary["bridges"]["ss25"]
    assert b["check"]["comfort"]["governing"]["train"] == "HSLM-A1"
    assert b["vehicle"]["per_train"]["HSLM-A1"]["comfort_level"] == verdict["comfort_level"]
    assert not (out / "statistics_ss25.csv").exists()  # one realisation: no statistics


def test_measured_profile_sweep_equals_simulate(tmp_path):
    """[irregularity] file = "...": one realisation on the measured rails, equal to tbi.simulate
    with Irregularity.from_file; a profile too short for the runs is refused naming the file."""
    x = np.arange(-450.0, 650.0, 0.5)
    z_left, z_right = 1e-3 * np.sin(2 * np.pi * x / 7.0), 8e-4 * np.cos(2 * np.pi * x / 11.0)
    profile = tmp_path / "rails.csv"
    rows = zip(x.tolist(), z_left.tolist(), z_right.tolist())
    profile.write_text("x_m,z_left_m,z_right_m\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, b, c in rows))
    text = (VBI_CONFIG.replace('names = ["HSLM-A1", "HSLM-A4"]', 'names = ["HSLM-A1"]')
            .replace('values_kmh = [230.4, 324.0]', 'values_kmh = [288.0]')
            .replace('spectrum = "german-low"\nrealisations = 3\nseed = 11', 'file = "rails.csv"'))
    out = run_sweep(write_config(tmp_path, text), tmp_path / "out", progress=False, report=False)
    assert out.runs_computed == 1
    rec = records(tmp_path / "out")[0]
    bridge = tbi.Bridge.from_file(SS25, damping=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = tbi.simulate(bridge, tbi.trains.hslm_a(1, model="vbi"), speed_kmh=288.0, outputs=POINTS, model="vbi",
                         lowpass_hz="en1990", irregularity=Irregularity.from_file(profile))
    # Round-off bounds of the lane-batched sweep (tests/test_sweep_vbi.py).
    np.testing.assert_allclose(rec["max_displacement_m"], r.max_abs_displacement(), rtol=1e-9, atol=0)
    np.testing.assert_allclose(rec["max_car_body_acceleration_m_s2"],
                               np.abs(r.vehicle.car_body_acceleration).max(axis=0), rtol=2e-6, atol=0)
    short = tmp_path / "short"
    short.mkdir()
    (short / "rails.csv").write_text("x_m,z_left_m,z_right_m\n0.0,0.0,0.0\n30.0,0.0,0.0\n")
    with pytest.raises(tbi.errors.InputError, match="covers") as e:
        run_sweep(write_config(short, text), short / "out", progress=False, report=False)
    assert e.value.file == str(short / "rails.csv")


def test_unloading_of_an_asymmetric_vehicle_uses_the_wheelset_mean():
    """ΔP/P̄ with P̄ the wheelset's mean static wheel load (seed 001 §4.2.2), as tbi.simulate:
    a sprung mass with a roll moment on its wheelset loads the right wheel more than the left
    (static 110.0 / 105.8 kN), where the kernel's per-wheel P̄ would read differently
    (0.069 / 0.097 instead of 0.051 / 0.115). Tolerance 2e-6 relative: the round-off bound of
    the lane-batched sweep on vehicle peaks (tests/test_sweep_vbi.py), far below the 1e-2 that
    tells the two definitions apart."""
    from analytic import ss_beam_modes

    from tbi.sweep import VbiJob, VbiTrainSpec
    from tbi.sweep.vbi_job import run_vbi_runs

    g, body, wheel, k, c = 9.81, 20e3, 2e3, 1.6e6, 2e4
    spec = VbiTrainSpec.from_matrices(
        "asymmetric sprung mass", mass_v=[[body]], damping_v=[[c]], stiffness_v=[[k]], damping_vw=[[-c, 0.0]],
        stiffness_vw=[[-k, 0.0]], mass_w=np.diag([wheel, 1e3]), damping_w=np.diag([c, 0.0]),
        stiffness_w=np.diag([k, 0.0]), gravity_v=[-body * g], gravity_w=[-wheel * g, 3000.0],
        axle_distances_m=[0.0], labels=["body:z"], car_bodies=[0])
    ei = (2 * np.pi * 5.0) ** 2 * 15e3 * (25.0 / np.pi) ** 4
    bridge = tbi.Bridge.from_modes(ss_beam_modes(25.0, 15e3, ei, 3, n_nodes=101))
    irr = Irregularity("german-high", seed=1)
    job = VbiJob.from_bridge(bridge, [spec], max_speed_kmh=200.0, irregularity=irr)
    got = {}
    run_vbi_runs(job.compile(), [(0, 200.0, 0)], lambda i, *rec: got.__setitem__(i, rec), n_threads=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = tbi.simulate(bridge, spec.build(), speed_kmh=200.0, model="vbi", irregularity=irr)
    static = r.vehicle.static_wheel_loads.ravel()
    assert static[0] - static[1] > 4e3  # really asymmetric
    expected = r.vehicle.unloading_ratio().max(axis=0)
    np.testing.assert_allclose(got[0][5], expected, rtol=2e-6, atol=0)
    assert np.abs(got[0][5] - ((static - r.vehicle.contact_forces()) / static).max(axis=0)).max() > 1e-2
    np.testing.assert_allclose(got[0][4], np.abs(r.vehicle.car_body_acceleration).max(axis=0), rtol=2e-6, atol=0)
