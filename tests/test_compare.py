"""Model vs measurement: sensor kinematics, mirroring, static correction, alignment, noise floor,
metrics, localisation, Rayleigh–Ritz spring variants, model files, ``tbi compare``.

Synthetic data come from :mod:`tbi.synth` and are read back through the loaders.
"""

import dataclasses
import json

import numpy as np
import pytest
from scipy import signal as sg

import tbi
from tbi.cli import main
from tbi.compare import JointSpring, Model, Processing, Structure, compare
from tbi.model.file import read_model, write_model
from tbi.model.sensors import sensor_shapes
from tbi.model.structure import SpringFamily
from tbi.errors import InputError
from tbi.fe import BeamModel, OutputPoint, Span, Support, Track
from tbi.measure import Passage, Sensor, TrainInfo, load_passages
from tbi.synth import SensorChain, viaduct_beam, viaduct_campaign, write_campaign
from tbi.synth.generator import generate

IDEAL = SensorChain(natural_hz=None, antialias_fraction=0.45, antialias_order=8, noise_rms=1e-6, offset_rms=0.0)


def _read_back(campaign, tmp_path):
    """Write a campaign in the documented layout and read it back through the loaders."""
    paths = write_campaign(campaign, tmp_path)
    return load_passages(paths["measured"]), paths


@pytest.fixture(scope="module")
def effect_free(tmp_path_factory):
    camp = viaduct_campaign([], n_passages=6)
    passages, paths = _read_back(camp, tmp_path_factory.mktemp("free"))
    return camp, passages, paths


def test_sensor_row_is_the_beam_kinematics_between_nodes():
    # Simply supported 20 m beam: mass-normalised bending mode n is sqrt(2/(mL)) sin(nπx/L).
    L, m, im = 20.0, 10_000.0, 5e4
    beam = BeamModel(spans=(Span(L, 2e10, 1e13, m, im),), element_size=0.5)  # torsion far above
    modes = beam.solve(n_modes=2)
    x = 7.3  # between nodes
    row = sensor_shapes(modes, [Sensor("s", "acceleration", "+Z", x, 2.0)])[0]
    exact = np.sqrt(2 / (m * L)) * np.sin(np.arange(1, 3) * np.pi * x / L)
    # Cubic Hermite interpolation of the FE shapes, h = 0.5 m: error ~ (kh)^4/384 of the amplitude.
    np.testing.assert_allclose(np.abs(row), exact, rtol=2e-5)
    # Torsion mode 1 (GJ low): uz = y·θx with θx = sqrt(2/(Im L)) sin(πx/L), linear between nodes
    # (the FE's own torsion interpolation: error ≤ (kh)²/8 = 8e-4 here).
    soft = BeamModel(spans=(Span(L, 2e13, 1e9, m, im),), element_size=0.5)
    t_row = sensor_shapes(soft.solve(n_modes=1), [Sensor("s", "acceleration", "+Z", x, 2.0)])[0]
    assert abs(t_row[0]) == pytest.approx(2.0 * np.sqrt(2 / (im * L)) * np.sin(np.pi * x / L), rel=1e-3)
    # At an output point the row is the FE output node itself (exactly).
    beam2 = dataclasses.replace(beam, output_points=(OutputPoint("p", 7.5, 1.2),))
    modes2 = beam2.solve(n_modes=4)
    k = list(modes2.node_ids).index(int(modes2.sets["p"].node_ids[0]))
    np.testing.assert_allclose(sensor_shapes(modes2, [Sensor("p", "acceleration", "+Z", 7.5, 1.2)])[0],
                               modes2.shapes["uz"][:, k], rtol=1e-12, atol=1e-15)


def test_train_towards_minus_x_equals_the_physically_reversed_bridge():
    # Unequal spans and an eccentric track: mirroring must reverse x and flip y.
    spans = (Span(20.0, 2.5e10, 2e10, 12e3, 7e4), Span(26.0, 4e10, 2.5e10, 13e3, 8e4))
    beam = BeamModel(spans=spans, supports=(Support(), Support(continuous=False), Support()),
                     tracks=(Track(0.8),), element_size=0.5)
    rev = BeamModel(spans=spans[::-1], supports=(Support(), Support(continuous=False), Support()),
                    tracks=(Track(-0.8),), element_size=0.5)
    sensors = (Sensor("a", "acceleration", "+Z", 9.0, 3.0), Sensor("d", "displacement", "+Z", 33.0, -2.0))
    mirrored_sensors = tuple(dataclasses.replace(s, x_m=46.0 - s.x_m, y_m=-s.y_m) for s in sensors)
    p_minus = Passage("m", 500.0, np.zeros((2000, 2)), sensors, TrainInfo("RENFE-S100", 200.0, "-X", 1.0))
    p_plus = Passage("p", 500.0, np.zeros((2000, 2)), mirrored_sensors, TrainInfo("RENFE-S100", 200.0, "+X", 1.0))
    r1 = Model(structure=beam, max_frequency_hz=40).simulate(p_minus)
    r2 = Model(structure=rev, max_frequency_hz=40).simulate(p_plus)
    scale = np.abs(r2.signals).max(axis=0)
    np.testing.assert_allclose(r1.signals / scale, r2.signals / scale, atol=1e-7)


def test_static_correction_recovers_the_static_deflection():
    # A single slow axle on an eccentric track: the displacement at a deck-edge sensor must follow
    # the FE static deflection under the load; with 3 modes only (5.5, 12.9 torsion, 22 Hz), the torsion part converges slowly
    # (static contributions ∝ 1/n²) unless the residual flexibility is added.
    beam = BeamModel(spans=(Span(20.0, 2.35e10, 2.0e10, 12e3, 7.5e4),), tracks=(Track(1.5),), element_size=0.25)
    train = tbi.trains.from_axles("one axle", [0.0], [100e3])
    sensor = Sensor("d", "displacement", "+Z", 7.0, 3.5)
    v = 1.0  # m/s: quasi-static (f1 ≈ 5.5 Hz, load crossing 20 s)
    p = Passage("slow", 100.0, np.zeros((100, 1)), (sensor,), TrainInfo("one axle", 3.6 * v, "+X", 0.0))
    xs = np.array([3.0, 7.0, 9.5, 14.0])
    static = []
    for x in xs:
        sd2 = dataclasses.replace(beam, output_points=(OutputPoint("d", 7.0, 3.5),)).static_deflection(
            [tbi.fe.PointLoad(x, -50e3, 1.5 + 0.7175), tbi.fe.PointLoad(x, -50e3, 1.5 - 0.7175)])
        static.append(float(sd2.in_set("d")[0]))
    static = np.array(static)
    errors = {}
    for corrected in (True, False):
        model = Model(structure=beam, max_frequency_hz=25.0, dt=2e-3, trains={"one axle": train},
                      static_correction=corrected)
        assert model._solve(model.structure).n_modes == 3
        r = model.simulate(p, t_end_s=21.0)
        got = np.interp(xs / v, r.t, r.signals[:, 0])
        errors[corrected] = np.max(np.abs(got - static)) / np.max(np.abs(static))
    # Quasi-static dynamic amplification at 1 m/s is < 1e-3; the correction makes the static part exact.
    assert errors[True] < 2e-3
    assert errors[False] > 10 * errors[True]


def test_entry_time_and_offsets(effect_free):
    camp, passages, paths = effect_free
    truth = json.loads(paths["truth"].read_text())["passages"]
    cmp = compare(camp.model, passages)
    # The measuring chain delays the signal by its low-frequency group delay: MEMS 2ζ/ωn and a
    # 4th-order Butterworth Σ sin((2k−1)π/8)/ωc — the fitted entry time must see exactly that.
    delay = 2 * 0.65 / (2 * np.pi * 250.0) + 2 * (np.sin(np.pi / 8) + np.sin(3 * np.pi / 8)) / (2 * np.pi * 200.0)
    offsets = np.array([f.tau - t["true_entry_time_s"] for f, t in zip(cmp.fits, truth)])
    np.testing.assert_allclose(offsets, delay, atol=3e-5)


def test_effect_free_data_sit_at_the_noise_floor(effect_free):
    camp, passages, _ = effect_free
    cmp = compare(camp.model, passages)
    # The truth has a mesh twice as fine, modes to 90 Hz instead of 60, dt/4, a MEMS + anti-alias
    # chain; what is left must be noise: E = rms residual / noise floor ≤ 1.10 (12 % of the noise
    # variance), every sensor ≤ 1.15.
    assert cmp.error < 1.10
    assert max(cmp.error_by("sensor").values()) < 1.15
    # The noise floor is measured, not given: white 0.005 m/s² rms at 500 Hz seen through the
    # zero-phase comparison filter, σ² = σ_w² · 2·∫|H|⁴ df / fs (pooled estimate within 8 %).
    sos = sg.butter(8, cmp.data.band[1], fs=500.0, output="sos")
    f, h = sg.sosfreqz(sos, worN=20000, fs=500.0)
    enbw = np.trapezoid(np.abs(h) ** 4, f)
    expected = 0.005 * np.sqrt(2 * enbw / 500.0)
    for sid, s in cmp.data.sigma.items():
        assert s == pytest.approx(expected, rel=0.08), sid


def test_gaps_are_masked_not_interpolated(tmp_path):
    camp = viaduct_campaign([], n_passages=2, gaps=[(0, "A2", 4.0, 0.2), (1, "A1", 5.0, 0.05)])
    passages, _ = _read_back(camp, tmp_path)
    assert {(p.id, g.sensor) for p in passages for g in p.gaps} == {("P01", "A2"), ("P02", "A1")}
    cmp = compare(camp.model, passages)
    fit = cmp.fits[0]
    k = fit.prepared.sensor_ids.index("A2")
    t = fit.prepared.t
    gap = (t >= 4.0) & (t < 4.2)
    assert not fit.mask[gap, k].any()
    assert np.all(fit.residual[gap, k] == 0)
    assert cmp.error < 1.15
    assert "A2: 100 missing sample(s)" in cmp.report()


def test_speed_correction_recovers_a_wrong_nominal_speed(tmp_path):
    camp = viaduct_campaign([], n_passages=2, accelerometer=IDEAL, mesh_factor=1.0, mode_factor=1.0, dt_factor=1.0)
    passages, _ = generate(camp)
    wrong = [dataclasses.replace(p, train=dataclasses.replace(p.train, speed_kmh=p.train.speed_kmh * 1.015))
             for p in passages]
    for p in wrong:
        p.__post_init__()
    cmp = compare(camp.model, wrong, Processing(fit_speed=True))
    for a in cmp.alignment:
        assert a["speed_factor"] == pytest.approx(1 / 1.015, abs=5e-4)


def test_metrics_of_a_known_gain_error(tmp_path):
    # Measured = 1.1 × model (a sensor gain), ideal sensors, same model: the metrics follow exactly.
    camp = viaduct_campaign([("sensor_gain", {"gain_A1": 1.1, "gain_A2": 1.1, "gain_A3": 1.1, "gain_A4": 1.1})],
                            n_passages=2, accelerometer=IDEAL, mesh_factor=1.0, mode_factor=1.0, dt_factor=1.0)
    passages, _ = generate(camp)
    cmp = compare(camp.model, passages)
    for m in cmp.metrics:
        assert m.nrmse == pytest.approx(0.1 / 1.1, rel=2e-3)
        assert m.peak_error == pytest.approx(1 / 1.1 - 1, rel=2e-3)
        assert m.max_acc_error == pytest.approx(1 / 1.1 - 1, rel=2e-3)
        # The windows partition the analysed samples; so do the bands (Parseval).
        assert sum(w["n"] for w in m.windows.values()) == m.n
        assert sum(b["residual_energy_share"] for b in m.bands.values()) == pytest.approx(1.0, abs=0.02)


def test_localisation_points_at_deck_edges_and_torsion(tmp_path):
    camp = viaduct_campaign([("eccentric_track", {"offset_m": 1.2})], n_passages=3)
    passages, _ = generate(camp)
    cmp = compare(camp.model, passages)
    loc = cmp.localise()
    assert loc.sensor_groups["deck edge"] > 20 * loc.sensor_groups["centre line"]
    text = " ".join(loc.words)
    assert "antisymmetric (torsion)" in text and "13 Hz torsion" in text
    assert max(loc.windows, key=lambda w: w["error_to_noise"])["window"] in ("on bridge", "exit")


@pytest.mark.parametrize("case", ["coupling", "bearings"])
def test_rayleigh_ritz_spring_variants_match_full_solves(case):
    base = Structure(viaduct_beam(0.25))
    fam = SpringFamily(base, 60.0, n_basis=32)
    ei_l = base.beam.spans[0].EI / base.beam.spans[0].length
    for value in ((0.05, 0.5, 5.0) if case == "coupling" else (3e8, 3e9, 3e10, 3e11)):
        if case == "coupling":
            s = Structure(base.beam, (JointSpring(1, value * ei_l),))
        else:
            s = Structure(dataclasses.replace(base.beam, supports=tuple(dataclasses.replace(x, kz=value)
                                                                        for x in base.beam.supports)))
        exact = s.solve(max_frequency_hz=60.0).frequencies_hz
        ritz = fam.solve(s).frequencies_hz
        assert ritz.size == exact.size
        # Measured 1e-5 worst over these ranges (docstring of SpringFamily); 2e-5 leaves margin.
        np.testing.assert_allclose(ritz, exact, rtol=2e-5)


def test_model_file_round_trip_and_errors(tmp_path):
    m = Model(structure=Structure(viaduct_beam(), (JointSpring(1, 1e8),)), damping=0.015, dt=1e-3,
              name="rt").with_effect("damping", zeta=0.02).with_effect("stiffness", scale=0.97)
    path = write_model(m, tmp_path / "m.toml")
    back = read_model(path)
    assert back.structure == m.structure and back.damping == 0.015 and back.dt == 1e-3
    assert [(a.name, a.params) for a in back.effects] == [(a.name, a.params) for a in m.effects]
    text = path.read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("EI = ", "EJ = ", 1))
    with pytest.raises(InputError) as e:
        read_model(bad)
    assert e.value.line == next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if l.startswith("EJ"))
    bad.write_text(text.replace('name = "stiffness"', 'name = "stifness"'))
    with pytest.raises(InputError, match="no effect 'stifness'"):
        read_model(bad)


def test_beam_model_file_of_tbi_update_is_accepted(tmp_path):
    from tbi.update.model_file import write_model_file

    path = tmp_path / "beam.toml"
    write_model_file(path, viaduct_beam(0.5))
    m = read_model(path)
    assert m.is_fe and m.structure.beam == viaduct_beam(0.5)


def test_with_effect_errors():
    m = Model(structure=BeamModel(spans=(Span(20.0, 2e10, 1e10, 1e4, 5e4),)))
    with pytest.raises(ValueError, match="no deck joint"):
        m.with_effect("span_coupling", k_rot=1e8)
    with pytest.raises(ValueError, match="unknown parameter 'zeta2'"):
        m.with_effect("damping", zeta2=0.02)
    with pytest.raises(KeyError, match="no effect"):
        m.with_effect("nonsense")


@pytest.mark.slow
def test_cli_compare_json_and_report(tmp_path, capsys):
    camp = viaduct_campaign([("damping", {"zeta": 0.02})], n_passages=2)
    paths = write_campaign(camp, tmp_path)
    assert main(["compare", str(paths["model"]), str(paths["measured"]), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["error_to_noise"] > 10 and len(out["metrics"]) == 8 and out["localisation"]["words"]
    assert main(["compare", str(paths["model"]), str(paths["measured"]), "--out", str(tmp_path / "o")]) == 0
    text = capsys.readouterr().out
    assert "where the model fails" in text and "free decay" in text
    for name in ("report.md", "compare.json", "spectra.png", "error_vs_speed.png", "error_per_sensor.png"):
        assert (tmp_path / "o" / name).exists()
    assert main(["compare", str(paths["model"]), str(tmp_path / "missing")]) == 1
