"""Result objects in a notebook: short reprs and HTML, one spelling of the EN 1990 cut-off, and
no false "modes may be missing" warning after a deliberate cut at it."""

import warnings
from pathlib import Path

import numpy as np
import pytest

import tbi
from tbi.fe import BeamModel, PointLoad, Span
from tbi.sweep import sweep_speeds

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ss25"
DECK = Span(length=25.0, EI=59367881040.4323, GJ=3.0e10, m=15000.0, Im=60000.0)


@pytest.fixture(scope="module")
def bridge():
    return tbi.Bridge.from_file(EXAMPLE / "ss25.modes", damping=0.01)


def test_reprs_are_short_and_have_html(bridge):
    r = tbi.simulate(bridge, tbi.trains.hslm_a(1), speed_kmh=324.0, outputs="deck_axis", method="exact")
    sweep = sweep_speeds(bridge, [tbi.trains.hslm_a(n) for n in (1, 2, 3)], speeds_kmh=[300.0, 324.0],
                         outputs="deck_axis", method="exact")
    v = tbi.simulate(bridge.with_modes(cutoff="en1990"), tbi.trains.hslm_a(1, model="vbi"), speed_kmh=300.0,
                     outputs="midspan")
    static = BeamModel(spans=(DECK,)).static_deflection([PointLoad(x=12.5, fz=-1e5)])
    objects = [r, sweep, bridge.modes, v, v.vehicle, v.vehicle.comfort(), static]
    for obj in objects:
        text = repr(obj)
        assert len(text) <= 300, (type(obj).__name__, len(text))
        assert text.startswith(type(obj).__name__ + "(")
        assert "<table>" in obj._repr_html_()
    assert "HSLM-A1 at 324 km/h" in repr(r) and "max |a|=6.214 m/s²" in repr(r)  # unfiltered
    assert "max |a|=6.214 m/s² (HSLM-A1, 324 km/h, deck_axis:27)" in repr(sweep)
    assert repr(bridge.modes).startswith("ModeData(6 modes [5, 14.1, 20, 28.3, 42.5, 45] Hz")


def test_one_spelling_of_the_en1990_cutoff(bridge):
    model = BeamModel(spans=(DECK,))
    md = model.solve(max_frequency_hz="en1990", damping=0.01)
    with pytest.warns(DeprecationWarning, match="write 'en1990'"):
        old = model.solve(max_frequency_hz="en1991", damping=0.01)
    np.testing.assert_array_equal(old.frequencies_hz, md.frequencies_hz)
    assert md.frequencies_hz.max() <= tbi.codes.mode_cutoff_hz(md.frequencies_hz)
    with pytest.warns(DeprecationWarning, match="write 'en1990'"):
        cut = bridge.with_modes(cutoff="en1991")
    np.testing.assert_array_equal(cut.frequencies_hz, bridge.with_modes(cutoff="en1990").frequencies_hz)
    with pytest.raises(ValueError, match="expected 'en1990'"):
        bridge.with_modes(cutoff="en1992")


def test_no_false_missing_modes_warning_after_a_deliberate_cut(bridge, tmp_path):
    cut = bridge.with_modes(cutoff="en1990")  # keeps 5 … 28.3 Hz; the next mode is 42.5 Hz
    with warnings.catch_warnings():
        warnings.simplefilter("error", tbi.TbiWarning)
        r = tbi.simulate(cut, tbi.trains.hslm_a(1), speed_kmh=324.0, outputs="midspan", method="exact")
    assert r.warnings == []
    # Modes really missing below the cut-off still warn: 5 and 14.1 Hz kept, 20 and 28.3 Hz left out.
    with pytest.warns(tbi.TbiWarning, match="modes-below-cutoff"):
        tbi.simulate(bridge.with_modes([0, 1]), tbi.trains.hslm_a(1), speed_kmh=324.0, outputs="midspan")
    # A mode file that ends below the cut-off warns too: nothing says what lies above it.
    small = bridge.with_modes([0, 1, 2, 3])
    assert small.modes_complete_to_hz() == pytest.approx(42.5, abs=0.1)
    assert tbi.Bridge.from_file(EXAMPLE / "ss25.modes").modes_complete_to_hz() is None
    sweep = sweep_speeds(cut, [tbi.trains.hslm_a(1)], speeds_kmh=[324.0], outputs="midspan", method="exact")
    assert sweep.warnings == []


def test_sweep_report_has_no_false_warning(tmp_path):
    from tbi.sweep.runner import run_sweep

    (tmp_path / "ss25.modes").write_bytes((EXAMPLE / "ss25.modes").read_bytes())
    cfg = tmp_path / "s.toml"
    cfg.write_text('title = "cut"\n[bridge]\nmodes = "ss25.modes"\ndamping = 0.01\ncutoff = "en1990"\n'
                   '[trains]\nnames = ["HSLM-A1"]\n[speeds]\nvalues_kmh = [300.0]\n[outputs]\npoints = ["midspan"]\n')
    outcome = run_sweep(cfg, tmp_path / "out", progress=False)
    assert outcome.results["ss25"].meta["n_modes"] == 4
    assert "modes-below-cutoff" not in (tmp_path / "out" / "report.md").read_text()
