"""Results in xarray and pandas: the same numbers as the arrays, points with x/y in metres,
units in the attributes."""

from pathlib import Path

import numpy as np
import pytest

import tbi
from tbi.sweep import sweep_speeds

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ss25"


@pytest.fixture(scope="module")
def bridge():
    return tbi.Bridge.from_file(EXAMPLE / "ss25.modes", damping=0.01)


@pytest.fixture(scope="module")
def passage(bridge):
    return tbi.simulate(bridge, tbi.trains.hslm_a(1), speed_kmh=300.0, outputs=["midspan", ("rail_left", 6.25)],
                        method="exact", lowpass_hz="en1990")


@pytest.fixture(scope="module")
def sweep(bridge):
    return sweep_speeds(bridge, [tbi.trains.hslm_a(1), tbi.trains.hslm_a(8)], speeds_kmh=[300.0, 324.0],
                        outputs=["midspan", 6.25], method="exact")


def test_passage_to_xarray(passage, bridge):
    pytest.importorskip("xarray")
    ds = passage.to_xarray()
    assert ds["acceleration"].dims == ("time", "point")
    np.testing.assert_array_equal(ds["acceleration"].values, passage.acceleration)
    np.testing.assert_array_equal(ds["acceleration_raw"].values, passage.acceleration_raw)
    assert list(ds["point"].values) == passage.labels
    assert ds["x"].values[0] == pytest.approx(12.5) and ds["x"].values[1] == pytest.approx(6.25)
    half_gauge = tbi.bridge.Bridge.output_coordinates(bridge, [("rail_left", 6.25)])[0, 1]
    assert ds["y"].values[1] == pytest.approx(half_gauge) and abs(half_gauge) > 0.5  # the rail, not the axis
    assert ds["acceleration"].attrs["units"] == "m/s^2" and ds["time"].attrs["units"] == "s"
    assert ds.attrs["train"] == "HSLM-A1" and ds.attrs["speed_kmh"] == pytest.approx(300.0)
    assert float(abs(ds["acceleration"]).max("time").sel(point="midspan:3001")) == pytest.approx(
        passage.max_abs_acceleration()[0])


def test_passage_to_dataframe(passage):
    pytest.importorskip("pandas")
    df = passage.to_dataframe()
    assert df.index.names == ["time_s", "point"] and len(df) == passage.t.size * 2
    wide = df["acceleration_m_s2"].unstack("point")[passage.labels]
    np.testing.assert_array_equal(wide.to_numpy(), passage.acceleration)
    assert df.attrs["units"]["acceleration_m_s2"] == "m/s^2"
    assert df.xs("midspan:3001", level="point")["x_m"].unique().tolist() == [12.5]


def test_sweep_to_xarray_and_dataframe(sweep):
    pytest.importorskip("xarray")
    ds = sweep.to_xarray()
    assert ds["max_acceleration"].dims == ("train", "speed", "point")
    np.testing.assert_array_equal(ds["max_acceleration"].values, sweep.max_acceleration)
    assert list(ds["train"].values) == ["HSLM-A1", "HSLM-A8"] and ds["speed"].attrs["units"] == "km/h"
    assert list(ds["x"].values) == pytest.approx([12.5, 6.25])
    g = sweep.governing()
    assert float(ds["max_acceleration"].max()) == g["max_acceleration_m_s2"]
    peak = ds["max_acceleration"].sel(train=g["train"], speed=g["speed_kmh"], point=g["point"])
    assert float(peak) == g["max_acceleration_m_s2"]
    df = sweep.to_dataframe()
    assert df.index.names == ["train", "speed_kmh", "point"] and len(df) == 2 * 2 * 2
    assert df.loc[(g["train"], g["speed_kmh"], g["point"]), "max_acceleration_m_s2"] == g["max_acceleration_m_s2"]
    assert df.attrs["units"]["max_displacement_m"] == "m"


def test_missing_xarray_is_a_clear_error(passage, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "xarray", None)  # import xarray raises ImportError
    from tbi._frames import MissingExtraError

    with pytest.raises(MissingExtraError, match=r"pip install 'tbi\[xarray\]'"):
        passage.to_xarray()
