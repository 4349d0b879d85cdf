"""The inputs the property tests of the readers found (tests/test_reader_properties.py), kept as
regression cases: each gave a raw Python exception and now gives a named tbi error."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from tbi.errors import InputError, ModeFileError, ScenarioError, TrainFileError

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "ss25"


@pytest.fixture
def ss25(tmp_path):
    shutil.copy(EXAMPLE / "ss25.modes", tmp_path)
    shutil.copy(EXAMPLE / "scenario.toml", tmp_path)
    return tmp_path


def test_a_mode_file_without_a_suffix_is_a_mode_file_error(ss25):
    # Was ValueError from tbi.io.read.
    from tbi.scenario import load_scenario

    (ss25 / "scenario.toml").write_text((ss25 / "scenario.toml").read_text().replace('"ss25.modes"', '"ss0modes"'))
    (ss25 / "ss0modes").write_bytes((ss25 / "ss25.modes").read_bytes())
    with pytest.raises(ModeFileError) as err:
        load_scenario(ss25 / "scenario.toml").bridges[0].load()
    assert err.value.field == "format" and "suffix" in str(err.value)


def test_a_missing_mode_file_is_a_scenario_error(ss25):
    # Was FileNotFoundError from the Rust reader when the plan loaded the bridge.
    from tbi.scenario import load_scenario

    path = ss25 / "scenario.toml"
    path.write_text(path.read_text().replace('"ss25.modes"', '"s25.modes"'))
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert err.value.field == "bridge.modes" and "s25.modes" in str(err.value)


@pytest.mark.parametrize("key, field", [("start_kmh", "speeds.stop_kmh"), ("stop_kmh", "speeds.step_kmh"),
                                        ("step_kmh", None)])
def test_an_integer_beyond_int64_is_read_as_a_number(ss25, key, field):
    # Was TypeError from np.isfinite on an int of 2**64; it is a finite float: start above stop,
    # too many speeds, or one speed.
    from tbi.scenario import load_scenario

    path = ss25 / "scenario.toml"
    text = path.read_text()
    old = next(line for line in text.splitlines() if line.startswith(key))
    path.write_text(text.replace(old, f"{key} = 18446744073709551616"))
    if field is None:
        assert load_scenario(path).speeds_kmh.tolist() == [144.0]
    else:
        with pytest.raises(ScenarioError) as err:
            load_scenario(path)
        assert err.value.field == field, str(err.value)


def test_an_integer_beyond_float64_is_a_scenario_error(ss25):
    from tbi.scenario import load_scenario

    path = ss25 / "scenario.toml"
    path.write_text(path.read_text().replace("step_kmh = 3.6", "step_kmh = 1" + "0" * 400))
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert err.value.field == "speeds.step_kmh" and "finite number" in str(err.value)


def test_a_speed_range_of_absurd_length_is_refused(ss25):
    # Was ValueError("array is too big") from numpy: 2.3e18 speeds.
    from tbi.scenario import load_scenario

    path = ss25 / "scenario.toml"
    path.write_text(path.read_text().replace("stop_kmh = 450.0", "stop_kmh = 9223372036854775808"))
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert err.value.field == "speeds.step_kmh" and "limit" in str(err.value)


@pytest.mark.parametrize("reader", ["native", "vbi_train", "profile"])
def test_non_utf8_files_name_the_line_and_byte(tmp_path, reader):
    # Were OSError (native mode file, through the Rust reader) and UnicodeDecodeError.
    if reader == "native":
        from tbi.io import read_modes as read

        raw, error = (EXAMPLE / "ss25.modes").read_bytes(), ModeFileError
        path = tmp_path / "m.modes"
    elif reader == "vbi_train":
        from tbi.trains.vbi_train import load_vbi_train as read

        raw, error = (ROOT / "python" / "tbi" / "trains" / "data" / "vbi" / "renfe_s102.toml").read_bytes(), TrainFileError
        path = tmp_path / "t.toml"
    else:
        from tbi.track import read_profile_csv as read

        raw, error = b"x_m,z_left_m,z_right_m\n0,0,0\n1,0,0\n", InputError
        path = tmp_path / "p.csv"
    second_line = raw.index(b"\n") + 1
    path.write_bytes(raw[:second_line] + b"\x80" + raw[second_line:])
    with pytest.raises(error) as err:
        read(path)
    assert err.value.line == 2 and f"byte {second_line}" in str(err.value), str(err.value)


def test_a_uff_node_with_a_nan_coordinate_system_is_a_mode_file_error():
    # Was ValueError from int(nan) while wording the error (pyuff cannot write such a file, so
    # the dataset is given as pyuff returns it).
    from tbi.io.uff import _nodes_2411

    dset = {"node_nums": [1.0, 2.0], "x": [0.0, 1.0], "y": [0.0, 0.0], "z": [0.0, 0.0], "def_cs": [0.0, 0.0],
            "disp_cs": [0.0, np.nan]}
    with pytest.raises(ModeFileError) as err:
        _nodes_2411(dset, "m.uff", 10)
    assert err.value.field == "disp_cs" and "node 2" in str(err.value) and "nan" in str(err.value)


def test_a_uff58_record_pyuff_cannot_parse_is_an_input_error():
    # Was KeyError('data'): pyuff returns the record without its data (a mutated binary 58b).
    pytest.importorskip("pyuff")
    from tbi.measure.uff58 import read_uff_channels

    path = ROOT / "tests" / "data" / "fuzz_found" / "uff58-record-without-data.uff"
    with pytest.raises(InputError) as err:
        read_uff_channels(path, ["A1", "A2"], 100.0)
    assert "incomplete" in str(err.value) and err.value.field == "dataset 1.data", str(err.value)
