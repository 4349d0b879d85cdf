"""Model files and measured-modes files of tbi.update: round trips, CSV tables, UFF 55, errors."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from tbi.errors import InputError, ModeFileError
from tbi.io import ModeData
from tbi.update import (MeasuredModes, Sensor, UpdateSettings, Variable, load_model_file, mac_matrix,
                        read_measured_modes, read_measured_uff, write_measured_modes, write_model_file)

DATA = Path(__file__).parent / "data" / "update"
_spec = importlib.util.spec_from_file_location("viaduct_case", DATA / "viaduct_case.py")
case = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(case)


def test_shipped_model_file_is_the_case_model():
    spec = load_model_file(DATA / "viaduct.toml")
    assert spec.model == case.nominal_model()
    assert [v.name for v in spec.variables] == [v.name for v in case.variables()]
    assert spec.variables[4].parameters == ("support[0].kz", "support[3].kz")
    assert (spec.variables[4].lower, spec.variables[4].upper) == (0.5, 1.5)
    assert spec.settings == UpdateSettings(e_f=0.035, e_mac=0.90)
    assert spec.modes == {"n_modes": 12, "damping": 0.01}


def test_shipped_measurement_is_reproducible():
    # viaduct_measured.toml is what viaduct_case.py writes (all digits kept). The modes come from
    # a LAPACK eigensolve, whose last bits depend on the BLAS kernels the CPU gets (OpenBLAS picks
    # them per CPU): 3e-14 relative has been seen between machines. 1e-12 is far above that and
    # far below any change of the model or of the noise (1e-3 and more).
    shipped = read_measured_modes(DATA / "viaduct_measured.toml")
    made = case.measured()
    np.testing.assert_allclose(shipped.frequencies_hz, made.frequencies_hz, rtol=1e-12, atol=0)
    # Shapes relative to each mode's largest entry: entries near a node have no relative precision.
    scale = np.abs(made.shapes).max(axis=1, keepdims=True)
    np.testing.assert_allclose(shipped.shapes / scale, made.shapes / scale, rtol=0, atol=1e-12)
    assert shipped.sensors == made.sensors and shipped.labels == made.labels


def test_model_file_round_trip(tmp_path):
    spec = load_model_file(DATA / "viaduct.toml")
    path = write_model_file(tmp_path / "m.toml", spec.model, variables=spec.variables, settings=spec.settings,
                            method="seed", modes=spec.modes, provenance={"note": "round trip", "g": 0.5})
    again = load_model_file(path)
    assert again.model == spec.model
    assert again.variables == spec.variables
    assert again.settings == spec.settings and again.method == "seed" and again.modes == spec.modes
    assert again.provenance == {"note": "round trip", "g": 0.5}
    with pytest.raises(FileExistsError):
        write_model_file(path, spec.model)


def test_model_file_without_tracks_and_with_a_joint(tmp_path):
    text = """format = "tbi.beam-model/1"
track = []
[[span]]
length = 10.0
EI = 1e9
GJ = 1e9
m = 1000.0
Im = 100.0
[[span]]
length = 12.0
EI = 1e9
GJ = 1e9
m = 1000.0
Im = 100.0
[[support]]
[[support]]
continuous = false
kz = 5e8
[[support]]
kt = inf
"""
    (tmp_path / "j.toml").write_text(text)
    model = load_model_file(tmp_path / "j.toml").model
    assert model.tracks == () and model.supports[1].continuous is False and model.supports[1].kz == 5e8
    write_model_file(tmp_path / "j2.toml", model)
    assert load_model_file(tmp_path / "j2.toml").model == model


def line_of(text: str, snippet: str) -> int:
    return text[:text.rindex(snippet)].count("\n") + 1   # the last occurrence: the changed one


@pytest.mark.parametrize("old, new, count, field", [
    ("EI = 5.0e10", "EI = -5.0e10", 1, "span[0].EI"),
    ("Im = 6.0e4", "Im = \"heavy\"", 2, "span[1].Im"),
    ("length = 21.0", "lenght = 21.0", 1, "span[2].lenght"),
    ("lower = 0.5", "lower = 1.6", 1, "variable[4].lower"),
    ("parameter = \"span[2].EI\"", "parameter = \"span[2].length\"", 1, "variable[2].parameter"),
    ("parameter = \"span[1].EI\"", "parameter = \"span[0].EI\"", 1, "variable[1].parameter"),
    ("parameters = [\"support[0].kz\", \"support[3].kz\"]", "parameters = [\"support[1].kz\"]", 1,
     "variable[4].parameters"),
    ("e_mac = 0.90", "e_mac = 1.5", 1, "update.e_mac"),
    ("n_modes = 12", "n_modes = 0", 1, "modes.n_modes"),
])
def test_model_file_errors_name_line_and_field(tmp_path, old, new, count, field):
    text = (DATA / "viaduct.toml").read_text()
    parts = text.split(old)
    assert len(parts) > count
    text = old.join(parts[:count]) + new + old.join(parts[count:])   # the count-th occurrence
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        load_model_file(path)
    assert (info.value.file, info.value.field) == (str(path), field), str(info.value)
    assert info.value.line == line_of(text, new), str(info.value)


def test_model_file_wrong_support_count(tmp_path):
    text = (DATA / "viaduct.toml").read_text().replace("[[support]]\nkz = 1.0e9\n\n[[track]]", "[[track]]")
    (tmp_path / "s.toml").write_text(text)
    with pytest.raises(InputError, match="need len\\(spans\\) \\+ 1 = 4 supports, got 3"):
        load_model_file(tmp_path / "s.toml")


def test_measured_round_trip_keeps_everything(tmp_path):
    m = MeasuredModes(sensors=(Sensor("A", 1.0, -1.0), Sensor("B", 2.0), Sensor("C", 3.0, 1.0)),
                      frequencies_hz=[2.0, 5.0], shapes=[[1.0, np.nan, 0.5], [0.2, -0.3, 0.1]],
                      damping=[0.01, np.nan], labels=("V1", "T1"), e_mac=[0.95, np.nan], alpha=[2.0, 1.0],
                      source="hand-made")
    path = write_measured_modes(tmp_path / "m.toml", m)
    again = read_measured_modes(path)
    np.testing.assert_array_equal(again.shapes, m.shapes)
    np.testing.assert_array_equal(again.damping, m.damping)
    np.testing.assert_array_equal(again.e_mac, m.e_mac)
    assert again.labels == m.labels and again.sensors == m.sensors and again.e_f is None
    assert again.per_mode("e_mac", 0.9).tolist() == [0.95, 0.9]


def test_measured_shapes_by_name_and_csv_table(tmp_path):
    head = """format = "tbi.measured-modes/1"
{table}[[sensor]]
name = "A"
x = 1.0
[[sensor]]
name = "B"
x = 2.0
y = 0.5
[[sensor]]
name = "C"
x = 3.0
"""
    (tmp_path / "named.toml").write_text(head.format(table="") + """[[mode]]
frequency_hz = 2.5
shape = { C = 0.3, A = 1.0 }
""")
    named = read_measured_modes(tmp_path / "named.toml")
    np.testing.assert_array_equal(named.shapes, [[1.0, np.nan, 0.3]])
    (tmp_path / "oma.csv").write_text("# SSI-cov result\nlabel,frequency_hz,damping,C,A,B\n"
                                       "V1,2.5,0.012,0.3,1.0,\nV2,7.0,,0.1,-0.2,0.4\n")
    # a top-level key must come before the first [[table]] (TOML would put it in the table)
    (tmp_path / "table.toml").write_text(head.format(table='table = "oma.csv"\n'))
    table = read_measured_modes(tmp_path / "table.toml")
    np.testing.assert_array_equal(table.frequencies_hz, [2.5, 7.0])
    np.testing.assert_array_equal(table.shapes, [[1.0, np.nan, 0.3], [-0.2, 0.4, 0.1]])
    np.testing.assert_array_equal(table.damping, [0.012, np.nan])
    assert table.labels == ("V1", "V2")


MEASURED_HEAD = """format = "tbi.measured-modes/1"
[[sensor]]
name = "A"
x = 1.0
[[sensor]]
name = "B"
x = 2.0
"""


@pytest.mark.parametrize("body, key, field", [
    ('[[mode]]\nfrequency_hz = 2.0\nshape = [1.0, 2.0, 3.0]\n', "shape", "mode[0].shape"),
    ('[[mode]]\nfrequency_hz = -2.0\nshape = [1.0, 2.0]\n', "frequency_hz", "mode[0].frequency_hz"),
    ('[[mode]]\nshape = [1.0, 2.0]\n', "[[mode]]", "mode[0].frequency_hz"),
    ('[[mode]]\nfrequency_hz = 2.0\nshape = { A = 1.0, Z = 2.0 }\n', "shape", "mode[0].shape.Z"),
    ('[[mode]]\nfrequency_hz = 2.0\nshape = [1.0, nan]\n', "shape", "mode[0].shape"),
    ('[[mode]]\nfrequency_hz = 2.0\ndamping = 1.5\nshape = [1.0, 2.0]\n', "damping", "mode[0].damping"),
    ('[[mode]]\nfrequency_hz = 2.0\nshap = [1.0, 2.0]\n', "shap", "mode[0].shap"),
    ('[[sensor]]\nname = "A"\nx = 3.0\n[[mode]]\nfrequency_hz = 2.0\nshape = [1.0, 2.0, 3.0]\n', 'name = "A"\nx = 3',
     "sensor[2].name"),
])
def test_measured_file_errors(tmp_path, body, key, field):
    path = tmp_path / "bad.toml"
    text = MEASURED_HEAD + body
    path.write_text(text)
    with pytest.raises(ModeFileError) as info:
        read_measured_modes(path)
    expected_line = line_of(text, key) if key != 'name = "A"\nx = 3' else line_of(text, "x = 3.0") - 1
    assert (info.value.file, info.value.field, info.value.line) == (str(path), field, expected_line), \
        str(info.value)


def test_measured_csv_errors(tmp_path):
    (tmp_path / "t.toml").write_text('table = "t.csv"\n' + MEASURED_HEAD)
    (tmp_path / "t.csv").write_text("frequency_hz,A,B\n2.0,1.0,0.5\n3.0,abc,0.2\n")
    with pytest.raises(ModeFileError) as info:
        read_measured_modes(tmp_path / "t.toml")
    assert (info.value.line, info.value.field) == (3, "A") and info.value.file.endswith("t.csv")
    (tmp_path / "t.csv").write_text("frequency_hz,A,Q\n2.0,1.0,0.5\n")
    with pytest.raises(ModeFileError, match="column 'Q'"):
        read_measured_modes(tmp_path / "t.toml")


def test_uff55_measurement_matches_the_modes(tmp_path):
    pytest.importorskip("pyuff")
    from tbi.io.uff import write_uff

    modes = case.true_modes(6)
    rows = np.searchsorted(modes.node_ids, modes.sets["acc"].node_ids)
    sensor_modes = ModeData(node_ids=modes.node_ids[rows], coords=modes.coords[rows],
                            frequencies_hz=modes.frequencies_hz, shapes={"uz": modes.shapes["uz"][:, rows]},
                            damping=np.full(6, 0.01), source="viaduct truth")
    write_uff(tmp_path / "oma.uff", sensor_modes, missing="zero")
    measured = read_measured_uff(tmp_path / "oma.uff")
    # UFF 55 keeps 6 significant digits (E13.5): frequencies to 1e-5 relative, MAC to 1e-9
    np.testing.assert_allclose(measured.frequencies_hz, modes.frequencies_hz, rtol=1e-5)
    np.testing.assert_allclose(np.diag(mac_matrix(measured.shapes, sensor_modes.shapes["uz"])), 1.0, atol=1e-9)
    assert [s.name for s in measured.sensors[:2]] == [f"N{modes.sets['acc'].node_ids[i]}" for i in range(2)]
    np.testing.assert_allclose([s.x for s in measured.sensors], sensor_modes.coords[:, 0], rtol=1e-5)


def test_variable_errors():
    with pytest.raises(InputError, match="bounds inverted"):
        Variable("span[0].EI", lower=1.2, upper=0.8)
    with pytest.raises(InputError, match="factor must stay positive"):
        Variable("span[0].EI", lower=0.0, upper=1.2)
    with pytest.raises(InputError, match="outside"):
        Variable("span[0].EI", initial=1.5)
    assert math.isclose(Variable("span[0].EI").upper, 1.25)
