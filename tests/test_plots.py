"""Plots that fit notebooks and reports: the user's backend and pyplot are left alone, every
plot draws on given axes and returns its figure, resonance lines name their mode and order,
deck points are placed in metres."""

from pathlib import Path

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")

import tbi  # noqa: E402
from tbi import codes  # noqa: E402
from tbi.sweep import sweep_speeds  # noqa: E402
from tbi.sweep.plots import vlim_envelope  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ss25"


@pytest.fixture(scope="module")
def bridge():
    return tbi.Bridge.from_file(EXAMPLE / "ss25.modes", damping=0.01)


@pytest.fixture(scope="module")
def sweep(bridge):
    return sweep_speeds(bridge, [tbi.trains.hslm_a(8)], speeds_kmh=np.arange(150.0, 451.0, 15.0),
                        outputs="deck_axis", method="exact")


@pytest.fixture(scope="module")
def passage(bridge):
    return tbi.simulate(bridge, tbi.trains.hslm_a(1), speed_kmh=200.0, outputs=["midspan", 6.25], method="exact")


def test_plots_leave_the_backend_and_pyplot_alone(sweep, passage, tmp_path):
    import matplotlib.pyplot as plt

    matplotlib.use("svg")
    before = plt.get_fignums()
    figs = [tbi.plot.envelope(sweep, tmp_path / "e.png", limit_m_s2=3.5),
            tbi.plot.history(passage, tmp_path / "h.png"),
            vlim_envelope(sweep, tmp_path / "v.png", limit_m_s2=3.5)]
    assert matplotlib.get_backend().lower() == "svg"
    assert plt.get_fignums() == before  # nothing registered with pyplot
    from matplotlib.figure import Figure

    assert all(isinstance(f, Figure) for f in figs)
    assert all((tmp_path / n).stat().st_size > 10_000 for n in ("e.png", "h.png", "v.png"))


def test_plots_draw_on_given_axes(sweep, passage):
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.add_subplot()
    assert tbi.plot.envelope(sweep, ax=ax) is fig
    assert len(ax.lines) >= 2  # the train and the envelope
    fig2 = Figure()
    pair = fig2.subplots(2, 1)
    assert tbi.plot.history(passage, ax=pair, points=["x=6.25"]) is fig2
    assert [ln.get_label() for ln in pair[0].lines if not ln.get_label().startswith("_")][:1] == ["x=6.25"]
    fig3 = Figure()
    assert vlim_envelope(sweep, limit_m_s2=3.5, ax=fig3.subplots(2, 1)) is fig3


def test_plot_writers_refuse_to_overwrite(sweep, tmp_path):
    tbi.plot.envelope(sweep, tmp_path / "e.png")
    with pytest.raises(FileExistsError, match="overwrite=True"):
        tbi.plot.envelope(sweep, tmp_path / "e.png")
    tbi.plot.envelope(sweep, tmp_path / "e.png", overwrite=True)


def test_history_draws_every_point_and_the_limit(passage):
    fig = tbi.plot.history(passage, limit_m_s2=3.5)
    disp, acc = fig.axes
    assert len([ln for ln in disp.lines if ln.get_label() in passage.labels]) == 2
    assert any(np.allclose(ln.get_ydata(), 3.5) for ln in acc.lines)


def test_resonance_lines_name_mode_and_order(sweep, bridge):
    f1, f2 = bridge.frequencies_hz[:2]
    found = codes.resonances(bridge.frequencies_hz, 25.0, modes=(1, 2), orders=(1, 2, 3, 4), train="HSLM-A8")
    fig = tbi.plot.envelope(sweep, resonances=found)
    ax = fig.axes[0]
    texts = {t.get_text().strip(): t.get_position()[0] for t in ax.texts}
    # v = f_i·D/j with the right i: the f₂ lines are at f₂'s speeds, not f₁'s.
    assert texts["f₂·D/3"] == pytest.approx(3.6 * f2 * 25.0 / 3)
    assert texts["f₁·D/2"] == pytest.approx(3.6 * f1 * 25.0 / 2)
    assert texts["f₁·D/1"] == pytest.approx(450.0, rel=1e-6)  # f₁ = 5.00000005 Hz: at the last speed
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "v = f₁·D/j, D = 25 m (HSLM-A8)" in legend and "v = f₂·D/j, D = 25 m (HSLM-A8)" in legend


def test_vlim_panel_places_points_in_metres(sweep):
    fig = vlim_envelope(sweep, limit_m_s2=3.5)
    top = fig.axes[0]
    assert top.get_ylabel() == "position x along the deck [m]"
    lo, hi = top.get_ylim()
    assert lo < 0.5 and hi == pytest.approx(25.0, abs=0.5)  # the 25 m span, not 0…51
    assert sweep.point_xy_m.shape == (len(sweep.labels), 2)
    assert sweep.point_xy_m[:, 0].min() == 0.0 and sweep.point_xy_m[:, 0].max() == pytest.approx(25.0)


def test_history_point_is_deprecated_for_points(passage):
    with pytest.warns(DeprecationWarning, match=r"points=\[k\]"):
        fig = tbi.plot.history(passage, point=1)
    assert [ln.get_label() for ln in fig.axes[1].lines if ln.get_label() in passage.labels] == ["x=6.25"]
