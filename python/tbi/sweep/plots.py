"""Sweep plots: deck acceleration against the upper speed limit V_lim (seed 002 Figs. 9–18)."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .._plotting import checked_target, figure_and_axes, new_figure, save
from ..plot import draw_resonances

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..codes import Resonance
    from .result import SpeedSweep


def vlim_envelope(sweep: SpeedSweep, path: str | os.PathLike[str] | None = None, *, limit_m_s2: float,
                  title: str = "", resonances: Sequence[Resonance] = (), ax: Sequence[Axes] | None = None,
                  overwrite: bool = False) -> Figure:
    """Two panels against V_lim: the max acceleration at each output point over every train
    and every speed up to V_lim, coloured where it exceeds the limit (seed 002 Fig. 9a–c), the
    points placed at their x [m] along the deck when the sweep knows their positions, and the
    envelope over all points with the limit, the highest passing V_lim and the predicted
    resonance speeds labelled f_i·D/j (Fig. 9d). Drawn on ``ax`` (a pair of axes) or a new
    figure, written to ``path`` if given; returns the figure."""
    from matplotlib.colors import Normalize

    if path is not None:
        checked_target(path, overwrite)
    if ax is None:
        fig = new_figure(figsize=(9, 7.5))
        a1, a2 = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [1.3, 1]})
    else:
        a1, a2 = ax
        fig, _ = figure_and_axes(a1, figsize=(9, 7.5))
    v = np.asarray(sweep.speeds_kmh, dtype=float)
    grid = sweep.points_vs_vlim()
    env = sweep.envelope_vs_vlim()
    top = max(float(grid.max()), limit_m_s2) * 1.02
    order, edges_p, axis_label = _point_axis(sweep)
    grid = grid[order]
    below = np.ma.masked_where(grid > limit_m_s2, grid)
    above = np.ma.masked_where(grid <= limit_m_s2, grid)
    edges_v = _edges(v)
    # Below the limit in light greys (darker towards it), above it in colour (seed 002 Fig. 9).
    grey = a1.pcolormesh(edges_v, edges_p, below, cmap="Greys", norm=Normalize(0, limit_m_s2 * 2.5), shading="flat")
    mesh = a1.pcolormesh(edges_v, edges_p, above, cmap="inferno_r", norm=Normalize(limit_m_s2, top), shading="flat")
    # The colour bars span both panels so that their speed axes stay aligned.
    fig.colorbar(mesh, ax=(a1, a2), label=f"max acceleration > {limit_m_s2:g} m/s²", pad=0.01, shrink=0.55,
                 anchor=(0.0, 1.0))
    # The key of the greys covers only the values they show, 0 to the limit.
    fig.colorbar(grey, ax=(a1, a2), label=f"max acceleration ≤ {limit_m_s2:g} m/s² (passes)", pad=0.01,
                 shrink=0.35, anchor=(0.0, 0.0), boundaries=np.linspace(0.0, limit_m_s2, 65),
                 ticks=np.linspace(0.0, limit_m_s2, 6), format="%.3g")
    a1.set_ylabel(axis_label)
    a1.set_title(title or "Deck acceleration against the upper speed limit")
    a2.plot(v, env, "k-", lw=2, label="envelope over points and trains")
    a2.axhline(limit_m_s2, color="crimson", ls="--", lw=1.4, label=f"limit {limit_m_s2:g} m/s²")
    ok = np.flatnonzero(env <= limit_m_s2)
    if ok.size and ok[-1] < v.size - 1:
        a2.axvline(v[ok[-1]], color="crimson", lw=0.8, label=f"passes up to {v[ok[-1]]:g} km/h")
    draw_resonances(a2, resonances, float(v.min()), float(v.max()))
    a2.set_xlabel("upper speed limit V_lim [km/h]")
    a2.set_ylabel("max deck acceleration [m/s²]")
    a2.set_ylim(0, max(float(env.max()), limit_m_s2) * 1.1)
    a2.grid(alpha=0.3)
    a2.legend(fontsize=7, loc="upper left")
    save(fig, path, overwrite=overwrite, bbox_inches="tight")
    return fig


def _point_axis(sweep: SpeedSweep) -> tuple[np.ndarray, np.ndarray, str]:
    """Row order, row edges and axis label of the point panel: the points sorted by x [m] with
    edges midway between them when their x are distinct, else their index."""
    n = len(sweep.labels)
    xy = sweep.point_xy_m
    if xy is not None and n > 1:
        order = np.argsort(xy[:, 0], kind="stable")
        x = xy[order, 0]
        if np.all(np.diff(x) > 0):
            return order, _edges(x), "position x along the deck [m]"
    return np.arange(n), np.arange(n + 1) - 0.5, "output point #"


def _edges(x: np.ndarray) -> np.ndarray:
    if x.size == 1:
        return np.array([x[0] - 0.5, x[0] + 0.5])
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])
