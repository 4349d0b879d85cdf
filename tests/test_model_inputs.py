"""What a model file and the Model API accept: the [trains] table with VBI (a measured name mapped
to a catalogue train, a multibody train file), ...

Checks are against physics the code under test does not share: at low speed a deck deflection is
quasi-static, so it scales with the train's weight.
"""

import re

import numpy as np
import pytest

from tbi.measure import Passage, Sensor, TrainInfo
from tbi.model.file import model_text, read_model
from tbi.synth import viaduct_model
from tbi.trains.vbi_train import shipped_vbi_file

MIDSPAN = Sensor("D1", "displacement", "+Z", 10.0, 0.0, "m")


def _passage(train: str, speed_kmh: float = 72.0) -> Passage:
    """A passage to simulate (its data are not used)."""
    return Passage(f"p-{train}", 200.0, np.zeros((400, 1)), (MIDSPAN,), TrainInfo(train, speed_kmh, "+X", 0.5))


@pytest.fixture(scope="module")
def model_with_train_table(tmp_path_factory):
    """A model file whose [trains] maps "S102" to the catalogue's RENFE-S102 and "Mine" to a
    multibody train file: the shipped S-100 with every mass × 1.1."""
    d = tmp_path_factory.mktemp("trains")
    text = shipped_vbi_file("renfe_s100.toml").replace('name = "RENFE-S100"', 'name = "My S-100"')
    text = re.sub(r"^(\w*mass_kg = )([0-9.eE+-]+)", lambda m: f"{m.group(1)}{1.1 * float(m.group(2))!r}", text,
                  flags=re.M)
    (d / "my_s100.toml").write_text(text)
    path = d / "model.toml"
    path.write_text(model_text(viaduct_model()) + '\n[trains]\n"S102" = "RENFE-S102"\n"Mine" = "my_s100.toml"\n')
    return read_model(path)


def test_vbi_honours_a_mapped_name_and_a_multibody_train_file(model_with_train_table):
    model = model_with_train_table
    vbi = model.with_effect("vbi", suspension_scale=1.0)
    # The mapped name runs the catalogue's multibody RENFE-S102 (before: "no VBI model of train 'S102'").
    mapped = vbi.simulate(_passage("S102")).signals[:, 0]
    direct = vbi.simulate(_passage("RENFE-S102")).signals[:, 0]
    np.testing.assert_allclose(mapped, direct, rtol=0, atol=1e-15)
    # The file's vehicle is used, not the catalogue vehicle of a similar name: at 72 km/h the
    # deflection is quasi-static (f1 = 5.5 Hz, axle passing frequencies ≤ 1.4 Hz), so the 10 %
    # heavier train deflects the deck 10 % more (2 %: the vehicles' own dynamics and a dynamic
    # amplification of a few per cent, which do not scale exactly).
    mine = vbi.simulate(_passage("Mine")).signals[:, 0]
    s100 = vbi.simulate(_passage("RENFE-S100")).signals[:, 0]
    assert np.abs(mine).max() / np.abs(s100).max() == pytest.approx(1.1, rel=0.02)
    # Without the VBI effect the file's train runs as its static axle loads (moving loads).
    tlm = model.simulate(_passage("Mine")).signals[:, 0]
    assert np.abs(tlm).max() / np.abs(mine).max() == pytest.approx(1.0, rel=0.02)
    assert model.trains["Mine"].name == "My S-100"


def test_vbi_refuses_to_replace_an_axle_list_by_a_catalogue_vehicle():
    from tbi.trains import from_axles

    model = viaduct_model()
    model = model.with_settings(trains={"RENFE-S100": from_axles("edited", [0.0, 3.0], [170e3, 170e3])})
    with pytest.raises(ValueError, match="VBI needs a multibody train file"):
        model.with_effect("vbi", suspension_scale=1.0).simulate(_passage("RENFE-S100"))


# ------------------------------------------------------------------ load distribution with VBI
def _two_axle_passage(speed_kmh: float) -> Passage:
    sensors = (Sensor("A1", "acceleration", "+Z", 10.0, 0.0, "m/s^2"), Sensor("D4", "displacement", "+Z", 30.0, 0.0, "m"))
    return Passage(f"ld-{speed_kmh}", 500.0, np.zeros((10, 2)), sensors, TrainInfo("two", speed_kmh, "+X", 0.5))


@pytest.mark.parametrize("speed_kmh", [10.0, 72.0])
def test_distributing_the_rail_shapes_equals_distributing_the_loads(speed_kmh):
    # The kernel acts on a VBI wheel force through the rail shapes, φ̃(x) = Σ wᵢ φ(x − oᵢ); by
    # reciprocity a point load on φ̃ is the spread load on φ. Checked with moving loads, where the
    # spread load is an independent computation (3 × 9 load points per axle, the truth fidelity of
    # tbi.synth): the responses agree to 1e-2 of the change the distribution makes (measured
    # 4e-4 to 7e-3: the rails' Hermite interpolation of the averaged shapes), at 10 km/h too,
    # where load points ahead of the axle used to start on the deck.
    from scipy import signal as sg

    from tbi.diagnose.effects.load_distribution import LoadDistribution, distribution_kernel, smoothed_rails
    from tbi.trains import from_axles

    class RailShapesOnly(LoadDistribution):
        name = "rail_shapes_only"

        def modify_modes(self, modes, params, ctx):
            return smoothed_rails(modes, *distribution_kernel(params["spacing_m"], self.points_per_sleeper))

        def modify_static(self, residual_modes, params, ctx):
            return self.modify_modes(residual_modes, params, ctx)

        def modify_train(self, train, params, ctx):
            return train

        def context_key(self, model):
            return ("rail shapes",)

    model = viaduct_model().with_settings(trains={"two": from_axles("two", [0.0, 2.5], [170e3, 170e3])})
    p = _two_axle_passage(speed_kmh)
    spread = model.with_effect(LoadDistribution(9), spacing_m=0.6).simulate(p)
    shapes = model.with_effect(RailShapesOnly(9), spacing_m=0.6).simulate(p)
    point = model.simulate(p)
    t = np.arange(0.0, min(r.t[-1] for r in (spread, shapes, point)), 2e-3)
    sos = sg.butter(8, 30.0, fs=500.0, output="sos")
    a, b, c = (sg.sosfiltfilt(sos, r.spline()(t), axis=0) for r in (spread, shapes, point))
    for k in range(2):
        change = np.sqrt(np.mean((a[:, k] - c[:, k]) ** 2))
        if k == 0:  # the distribution matters for the acceleration (for a displacement ~1 %)
            assert change > 0.05 * np.sqrt(np.mean(c[:, k] ** 2))
        assert np.sqrt(np.mean((b[:, k] - a[:, k]) ** 2)) < 1e-2 * change


def test_load_distribution_applies_to_vbi_trains():
    # Before, the candidate was "unavailable" with VBI. The VBI run must use rails whose shapes are
    # the kernel's average of the deck's — checked against the engine's own interpolation of the
    # undistributed rails (Bridge.rail_shapes), zero off the deck — and its response must change.
    from tbi.diagnose.effects.load_distribution import distribution_kernel

    model = viaduct_model().with_effect("vbi", suspension_scale=1.0)
    p = _passage("RENFE-S100", 160.0)
    assert model.with_effect("load_distribution", spacing_m=0.6) is not None
    spread = model.with_effect("load_distribution", spacing_m=0.6)
    base_bridge = model.bridge_for(p)[0]
    bridge = spread.bridge_for(p)[0]
    x0, x1 = base_bridge.rail_extent("rail_left")
    xs = np.linspace(x0 - 0.5, x1 + 0.5, 901)
    expected = np.zeros((xs.size, base_bridge.n_modes))
    for o, w in zip(*distribution_kernel(0.6, 2)):
        inside = ((xs - o) >= x0) & ((xs - o) <= x1)
        shape, _ = base_bridge.rail_shapes("rail_left", np.clip(xs - o, x0, x1))
        expected += w * np.where(inside[:, None], shape, 0.0)
    got, _ = bridge.rail_shapes("rail_left", np.clip(xs, *bridge.rail_extent("rail_left")))
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-3 * np.abs(expected).max())
    r0, r1 = model.simulate(p), spread.simulate(p)
    t = np.arange(0.0, min(r0.t[-1], r1.t[-1]), 1e-3)
    before, after = r0.spline()(t)[:, 0], r1.spline()(t)[:, 0]
    assert np.abs(after - before).max() > 1e-3 * np.abs(before).max()


# ------------------------------------------------------------------ damping rule
def test_a_damping_rule_gives_each_mode_its_own_ratio(tmp_path):
    from tbi.model import DampingRule
    from tbi.model.file import write_model

    rule = DampingRule(0.01, reference_hz=30.0)
    model = viaduct_model().with_settings(damping=rule)
    p = _passage("RENFE-S100", 200.0)
    bridge = model.bridge_for(p)[0]
    f = bridge.frequencies_hz
    np.testing.assert_allclose(bridge.damping, 0.01 * np.maximum(1.0, f / 30.0), rtol=1e-12)
    assert bridge.damping.max() > 0.015  # modes to 60 Hz: the rule is not flat here
    # The same as the per-mode list typed from the rule (the list path existed before).
    listed = viaduct_model().with_settings(damping=list(0.01 * np.maximum(1.0, f / 30.0)))
    np.testing.assert_allclose(model.simulate(p).signals, listed.simulate(p).signals, rtol=0, atol=1e-12)
    # Model file: [dynamics] damping_rule round-trips; a bad one names its field.
    path = write_model(model, tmp_path / "rule.toml")
    assert "damping_rule" in path.read_text() and read_model(path).damping == rule
    bad = tmp_path / "bad.toml"
    bad.write_text(path.read_text().replace("reference_hz = 30.0", "reference_hz = -1.0"))
    with pytest.raises(Exception, match="reference_hz"):
        read_model(bad)
    assert "max(1, (f/30 Hz))" in model.describe()
