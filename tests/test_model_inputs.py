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
