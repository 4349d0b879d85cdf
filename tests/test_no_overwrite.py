"""No writer of tbi replaces an existing file unless told to (``overwrite=True``): one test per
writer, each also checking that the refused file is left as it was."""

from pathlib import Path

import numpy as np
import pytest

import tbi
from tbi.io import write_modes
from tbi.io.modedata import ModeData
from tbi.measure.csv_data import write_csv_channels
from tbi.trains import save_train

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ss25"
DATA = Path(__file__).resolve().parent / "data"


def refuses_then_overwrites(path: Path, write) -> None:
    path.write_text("precious")
    with pytest.raises(FileExistsError, match="overwrite=True"):
        write(overwrite=False)
    assert path.read_text() == "precious"
    write(overwrite=True)
    assert path.read_bytes() != b"precious"


def test_save_train(tmp_path):
    train = tbi.trains.hslm_a(1)
    p = tmp_path / "t.toml"
    refuses_then_overwrites(p, lambda overwrite: save_train(train, p, overwrite=overwrite))
    assert tbi.trains.load_train(p).n_axles == train.n_axles


def test_write_uff(tmp_path):
    pytest.importorskip("pyuff")
    from tbi.io.uff import write_uff

    md = ModeData(node_ids=np.array([1, 2, 3]), coords=np.array([[0.0, 0, 0], [5, 0, 0], [10, 0, 0]]),
                  frequencies_hz=np.array([2.0]), shapes={"uz": np.array([[0.0, 0.01, 0.0]])})
    p = tmp_path / "m.uff"
    refuses_then_overwrites(p, lambda overwrite: write_uff(p, md, missing="zero", overwrite=overwrite))


def test_write_csv_channels(tmp_path):
    p = tmp_path / "c.csv"
    refuses_then_overwrites(p, lambda overwrite: write_csv_channels(p, ["A1"], np.zeros((4, 1)), 100.0,
                                                                    overwrite=overwrite))


def test_write_modes(tmp_path):
    md = tbi.io.read(EXAMPLE / "ss25.modes")
    p = tmp_path / "b.modes"
    refuses_then_overwrites(p, lambda overwrite: write_modes(p, md, overwrite=overwrite))


def test_passage_result_to_npz(tmp_path):
    b = tbi.Bridge.from_file(EXAMPLE / "ss25.modes", damping=0.01)
    r = tbi.simulate(b, tbi.trains.hslm_a(1), speed_kmh=200.0, outputs="midspan")
    p = tmp_path / "r.npz"
    refuses_then_overwrites(p, lambda overwrite: r.to_npz(p, overwrite=overwrite))


def test_write_model_file_and_measured_modes(tmp_path):
    from tbi.fe import BeamModel, Span
    from tbi.update import read_measured_modes, write_measured_modes, write_model_file

    model = BeamModel(spans=(Span(length=20.0, EI=3e10, GJ=1e10, m=10000.0, Im=4e4),))
    p = tmp_path / "m.toml"
    refuses_then_overwrites(p, lambda overwrite: write_model_file(p, model, overwrite=overwrite))
    measured = read_measured_modes(DATA / "update" / "viaduct_measured.toml")
    q = tmp_path / "mm.toml"
    refuses_then_overwrites(q, lambda overwrite: write_measured_modes(q, measured, overwrite=overwrite))
