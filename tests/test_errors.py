"""The mapping of tbi-core's one `Error` onto the exceptions of `tbi.errors`: every kind of core
failure reaches Python as a typed exception, bad input as an `InputError` (a `ValueError`)."""

from types import SimpleNamespace

import numpy as np
import pytest

import tbi
from tbi import _core
from tbi.errors import InputError, ModeFileError, SimulationError, TrainFileError
from conftest import REPO

MODES = REPO / "examples" / "ss25" / "ss25.modes"


@pytest.fixture(scope="module")
def bridge():
    return tbi.Bridge.from_file(MODES, damping=0.01)


def test_an_invalid_core_parameter_is_an_input_error(bridge):
    with pytest.raises(InputError, match="tail_s"):
        tbi.simulate(bridge, tbi.trains.hslm_a(1), speed_kmh=300.0, outputs="midspan", tail_s=-1.0)


def test_a_mode_file_that_cannot_be_parsed_names_file_line_and_field(tmp_path):
    path = tmp_path / "bad.modes"
    path.write_text("garbage\n")
    with pytest.raises(ModeFileError) as info:
        tbi.Bridge.from_file(path)
    assert info.value.file == str(path) and info.value.line == 1 and info.value.field == "tbi-modes"


def test_a_missing_mode_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        tbi.Bridge.from_file(tmp_path / "none.modes")


def test_a_vehicle_data_file_error_is_a_train_file_error(tmp_path):
    path = tmp_path / "train.toml"
    path.write_text("[x]\ny = 1\n")
    with pytest.raises(TrainFileError, match="kind") as info:
        tbi.trains.load_vbi_train(path)
    assert info.value.file is not None


def test_a_vehicle_model_error_is_an_input_error():
    """A vehicle-model error (here: a mass matrix that is not positive definite) keeps the vehicle
    module's own message through the core's one Error."""
    good = _core.VbiTrain.from_catalogue("HSLM-A1")
    m = good.matrices()
    m["mass_v"] = -m["mass_v"]
    body_index = {label: i for i, label in enumerate(good.body_labels)}
    with pytest.raises(InputError, match="positive definite"):
        _core.VbiTrain.from_matrices("bad", **m, axle_distances_m=good.axle_distances_m,
                                     labels=good.dof_labels,
                                     car_bodies=[body_index[b] for b in good.car_body_labels])


def test_an_irregularity_error_is_an_input_error():
    with pytest.raises(InputError, match="x_end"):
        _core.IrregularityProfile.spectral("claus-schiehlen", 10.0, 0.0, 1)


def test_a_nan_load_never_gives_a_silent_nan(bridge):
    """A NaN axle load is refused as bad input or ends as SimulationError (a non-finite state),
    never as a crash or a NaN result."""
    train = SimpleNamespace(name="nan", axle_positions_m=np.array([0.0]), axle_loads_n=np.array([np.nan]))
    with pytest.raises((SimulationError, InputError)):
        tbi.simulate(bridge, train, speed_kmh=100.0, outputs="midspan")
