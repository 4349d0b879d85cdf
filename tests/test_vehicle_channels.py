"""Vehicle channels: sensors on the train (car body, bogie) in the passage formats and in compare.

The measured passages come from tbi.synth's richer truth — VBI trains (suspension 0.6 × the
catalogue's) on an FE mesh twice as fine with modes to 1.5 × the cut-off and a quarter of the
time step, a MEMS + anti-alias chain, white noise, entry-time errors — written as sidecars + CSV
and read back; the model under test runs its own VBI simulation.
"""

import dataclasses
import logging

import pytest

from tbi.compare import compare
from tbi.measure import Sensor, load_passages
from tbi.synth import REFERENCE_EFFECTS, viaduct_campaign, write_campaign
from tbi.synth.reference import viaduct_sensors

CAR_BODY = Sensor("CB3", "acceleration", "+Z", 2.0, 0.8, "m/s^2", vehicle="A3", body="body",
                  description="MEMS on the floor of car A3, 2 m ahead of its centre, 0.8 m left")


@pytest.fixture(scope="module")
def vbi_campaign(tmp_path_factory):
    camp = viaduct_campaign([("vbi", REFERENCE_EFFECTS["vbi"])], n_passages=2, seed=4)
    camp = dataclasses.replace(camp, sensors=viaduct_sensors() + (CAR_BODY,))
    paths = write_campaign(camp, tmp_path_factory.mktemp("vehicle"))
    return camp, load_passages(paths["measured"]), paths


def test_a_car_body_channel_round_trips_through_the_sidecar(vbi_campaign):
    _, passages, paths = vbi_campaign
    sensor = passages[0].sensors[-1]
    assert sensor == CAR_BODY and sensor.on_vehicle and sensor.body_label == "A3.body"
    assert 'vehicle = "A3"' in next(paths["measured"].glob("*.toml")).read_text()
    pytest.importorskip("h5py")
    from tbi.measure import read_hdf5, write_hdf5

    archive = write_hdf5(paths["measured"].parent / "vehicle.h5", passages[:1])
    assert read_hdf5(archive)[0].sensors[-1] == CAR_BODY


def test_a_car_body_channel_is_compared_with_the_vbi_run(vbi_campaign, caplog):
    camp, passages, _ = vbi_campaign
    right = camp.model.with_effect("vbi", **REFERENCE_EFFECTS["vbi"])
    cmp = compare(right, passages)
    per_sensor = cmp.error_by("sensor")
    assert "CB3" in per_sensor
    # The car body moves far more than the noise (peaks 0.057 m/s² against σ = 0.0016 m/s²) and
    # the model with the truth's suspension reproduces it to the floor (measured 1.13 ×), the
    # deck channels too.
    peak = max(m.peak_measured for m in cmp.metrics if m.sensor == "CB3")
    assert peak > 20 * cmp.data.sigma["CB3"]
    assert per_sensor["CB3"] < 1.5
    assert cmp.error < 1.5
    # With the catalogue's stiffer suspension the car-body channel is off too (measured 3.9 ×).
    wrong = compare(camp.model.with_effect("vbi", suspension_scale=1.0), passages).error_by("sensor")
    assert wrong["CB3"] > 3 * per_sensor["CB3"]
    # A moving-load model cannot simulate it: left out with the reason, one warning line.
    with caplog.at_level(logging.WARNING, logger="tbi.compare"):
        tlm = compare(camp.model, passages)
    assert "CB3" not in tlm.error_by("sensor")
    assert all("multibody" in ex["CB3"] for ex in tlm.data.excluded.values())
    assert len([r for r in caplog.records if "CB3" in r.getMessage()]) == 1


def test_diagnose_uses_a_car_body_channel(tmp_path):
    # Hidden: the car-body accelerometer reads 25 % high (a calibration error) in a truth with VBI
    # trains; the model runs VBI with the truth's suspension. The diagnosis must find the gain on
    # that channel, which only a vehicle channel can show.
    camp = viaduct_campaign([("vbi", REFERENCE_EFFECTS["vbi"]), ("sensor_gain", {"gain_CB3": 1.25})],
                            n_passages=4, seed=6)
    camp = dataclasses.replace(camp, sensors=viaduct_sensors() + (CAR_BODY,))
    paths = write_campaign(camp, tmp_path)
    passages = load_passages(paths["measured"])
    from tbi.diagnose import diagnose

    model = camp.model.with_effect("vbi", **REFERENCE_EFFECTS["vbi"])
    diag = diagnose(model, passages, effects=["sensor_gain", "damping"], apply=True, max_rounds=2, workers=1)
    assert diag.found == ["sensor_gain"]
    gains = diag.model.effect_params("sensor_gain")
    assert gains["gain_CB3"] == pytest.approx(1.25, abs=0.01)
    assert all(abs(v - 1) < 0.01 for k, v in gains.items() if k != "gain_CB3")
    assert diag.ledger.errors[-1] < 1.5
