"""The shared TOML layer (tbi._files.toml): errors name file, line and field; writes read back exactly."""

import math

import numpy as np
import pytest
from tbi._files.toml import TomlFile, dumps
from tbi.errors import InputError, TrainFileError
from tbi.trains import AxleTrain, load_train, save_train
from tbi.update.measured import MeasuredModes, Sensor
from tbi.update.measured_file import read_measured_modes, write_measured_modes

# Floats whose shortest decimal form is long or unusual: each must come back as the same float.
AWKWARD = [61.300000000000004, 0.1 + 0.2, 1 / 3, 5e-324, 1.7976931348623157e308, -0.0, 1e-300, 2.0 ** 0.5 * 1e22]


def test_dumps_reads_back_the_same_floats():
    doc = {"x": AWKWARD, "t": {"inf": math.inf, "v": np.float64(61.300000000000004), "n": np.int64(3)},
           "row": [{"a": a} for a in AWKWARD]}
    back = TomlFile.from_text(dumps(doc)).data
    assert back["x"] == AWKWARD and [r["a"] for r in back["row"]] == AWKWARD
    assert all(math.copysign(1, a) == math.copysign(1, b) for a, b in zip(back["x"], AWKWARD))
    assert back["t"] == {"inf": math.inf, "v": 61.300000000000004, "n": 3}
    assert math.isnan(TomlFile.from_text(dumps({"z": math.nan})).data["z"])


def test_arrays_of_tables_are_written_as_blocks_so_errors_find_their_line():
    text = dumps({"name": "x", "span": [{"EI": 1.0}, {"EI": 2.0}]}, comment="two spans")
    assert text.startswith("# two spans\n") and text.count("[[span]]") == 2
    f = TomlFile.from_text(text, file="m.toml")
    with pytest.raises(InputError) as e:
        f.get_number(f.data["span"][1], "EI", table="span", index=1, maximum=1.5)
    assert (e.value.field, e.value.line) == ("span[1].EI", text.splitlines().index("EI = 2.0") + 1)


def test_train_file_written_reads_back_exactly(tmp_path):
    train = AxleTrain(name="awkward", axle_positions_m=np.array([0.0, 0.1 + 0.2, 61.300000000000004, 70.0]),
                      axle_loads_n=np.array([170e3, 170e3 + 1 / 3, 1e5, 61300.000000000004]), source="test")
    save_train(train, tmp_path / "t.toml")
    back = load_train(tmp_path / "t.toml")
    np.testing.assert_array_equal(back.axle_positions_m, train.axle_positions_m)
    # loads are written in kN: one rounding each way (N -> kN -> N)
    np.testing.assert_allclose(back.axle_loads_n, train.axle_loads_n, rtol=2.3e-16, atol=0)


def test_measured_modes_written_read_back_exactly(tmp_path):
    m = MeasuredModes(sensors=(Sensor("A", AWKWARD[0], AWKWARD[1]), Sensor("B", 2.0)),
                      frequencies_hz=[AWKWARD[2], 61.300000000000004], shapes=[[1.0, AWKWARD[6]], [-0.3, 0.1 + 0.2]])
    back = read_measured_modes(write_measured_modes(tmp_path / "m.toml", m))
    np.testing.assert_array_equal(back.frequencies_hz, m.frequencies_hz)
    np.testing.assert_array_equal(back.shapes, m.shapes)
    assert back.sensors == m.sensors


def test_read_errors_name_file_and_line(tmp_path):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b'a = 1\nb = "\xe9"\n')
    with pytest.raises(TrainFileError, match="not UTF-8") as e:
        TomlFile(bad, TrainFileError)
    assert (e.value.file, e.value.line) == (str(bad), 2)
    with pytest.raises(InputError, match="not valid TOML") as e:
        TomlFile.from_text("a = 1\nb = 2\nc = = 3\n", file="x.toml")
    assert e.value.line == 3
    with pytest.raises(InputError, match="cannot read the file"):
        TomlFile(tmp_path / "none.toml")
    f = TomlFile.from_text("[t]\na = 1\nbb = true\n", file="x.toml")
    with pytest.raises(InputError, match="unknown key") as e:
        f.check_keys(f.data["t"], {"a"}, table="t")
    assert (e.value.field, e.value.line) == ("t.bb", 3)
    with pytest.raises(InputError, match="must be a number"):
        f.get_number(f.data["t"], "bb", table="t")
    with pytest.raises(InputError, match="missing") as e:
        f.get_number(f.data["t"], "c", table="t")
    assert e.value.line == 1
    assert f.get_integer(f.data["t"], "a", table="t", minimum=1) == 1
    with pytest.raises(InputError, match="must be an integer >= 2"):
        f.get_integer(f.data["t"], "a", table="t", minimum=2)
