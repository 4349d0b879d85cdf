"""Plots of passages and sweeps (matplotlib, optional: ``pip install 'tbi[plot]'``).

Each function draws on the axes given with ``ax=`` (in a notebook or a report layout) or on a
new :class:`matplotlib.figure.Figure`, writes it to ``path`` when one is given (PNG; refused if
it exists unless ``overwrite=True``) and returns the figure. None of them touches pyplot's state
or the matplotlib backend.
"""

from __future__ import annotations

import os
import warnings
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ._plotting import checked_target, colormap, figure_and_axes, new_figure, save

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .codes import Resonance
    from .result import PassageResult
    from .sweep.result import SpeedSweep

#: Line styles of the resonance families, by mode number (f₁ dotted, f₂ dash-dotted, ...).
_RESONANCE_STYLES = {1: ":", 2: "-.", 3: (0, (1, 3)), 4: (0, (4, 2, 1, 2))}


def envelope(sweep: SpeedSweep, path: str | os.PathLike[str] | None = None, *, ax: Axes | None = None,
             limit_m_s2: float | None = None, title: str = "", resonances: Sequence[Resonance] = (),
             overwrite: bool = False) -> Figure:
    """Max deck acceleration [m/s²] against speed [km/h], one line per train and the envelope,
    with the code limit and the predicted resonance speeds (each line labelled f_i·D/j)."""
    if path is not None:
        checked_target(path, overwrite)
    fig, ax = figure_and_axes(ax, figsize=(9, 5.2))
    speeds = np.asarray(sweep.speeds_kmh, dtype=float)
    per_train = sweep.max_acceleration.max(axis=2)
    cmap = colormap("viridis", len(sweep.train_names))
    for i, name in enumerate(sweep.train_names):
        ax.plot(speeds, per_train[i], lw=0.9, color=cmap(i), label=name)
    ax.plot(speeds, sweep.envelope_acceleration(), "k-", lw=2.2, label="envelope")
    if limit_m_s2 is not None:
        ax.axhline(limit_m_s2, color="crimson", ls="--", lw=1.5, label=f"limit {limit_m_s2:g} m/s²")
    draw_resonances(ax, resonances, speeds.min(), speeds.max())
    gov = sweep.governing()
    ax.plot([gov["speed_kmh"]], [gov["max_acceleration_m_s2"]], "o", mfc="none", mec="crimson", ms=10)
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("max deck acceleration [m/s²]")
    ax.set_title(title or "Deck acceleration envelope")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    fig.tight_layout()
    save(fig, path, overwrite=overwrite)
    return fig


def draw_resonances(ax: Axes, resonances: Sequence[Resonance], v_min: float, v_max: float) -> None:
    """Vertical lines at the resonance speeds within [v_min, v_max] km/h, each labelled with its
    formula (f₂·D/3), one legend entry per mode (with D and the train when they are one)."""
    transform = ax.get_xaxis_transform()
    slack = 1e-6 * max(abs(v_min), abs(v_max))  # a resonance at the last speed stays in despite round-off
    shown = [r for r in resonances if v_min - slack <= r.speed_kmh <= v_max + slack]
    sources: dict[int, set[tuple[float, str]]] = {}
    for r in shown:
        sources.setdefault(r.mode, set()).add((r.coach_length_m, r.train))
    seen: set[int] = set()
    for r in shown:
        style = _RESONANCE_STYLES.get(r.mode, ":")
        colour = "grey" if r.mode == 1 else "tab:blue"
        label = None
        if r.mode not in seen:
            label = r.family if len(sources[r.mode]) == 1 else f"v = {r.label.split('·')[0]}·D/j (D of each train)"
            seen.add(r.mode)
        ax.axvline(r.speed_kmh, color=colour, ls=style, lw=0.8, label=label)
        ax.text(r.speed_kmh, 0.98, f" {r.label}", transform=transform, rotation=90, va="top", ha="right",
                fontsize=6, color=colour)


def history(result: PassageResult, path: str | os.PathLike[str] | None = None, *,
            ax: Sequence[Axes] | None = None, points: Sequence[int | str] | None = None,
            limit_m_s2: float | None = None, overwrite: bool = False, point: int | None = None) -> Figure:
    """Displacement [mm] and acceleration [m/s²] against time [s] of the output points
    ``points`` (labels or indices; default all), on two axes (``ax``: a pair, or new ones).
    The dotted line is the instant the last axle leaves the bridge; ``limit_m_s2`` draws the
    code limit on the acceleration. ``point=k``, the former one-point selection, still works
    with a DeprecationWarning (use ``points=[k]``)."""
    if point is not None:
        warnings.warn("history(point=k) is deprecated: use points=[k] (labels or indices)", DeprecationWarning,
                      stacklevel=2)
        points = [point]
    if path is not None:
        checked_target(path, overwrite)
    if ax is None:
        fig = new_figure(figsize=(9, 5.5))
        a1, a2 = fig.subplots(2, 1, sharex=True)
    else:
        a1, a2 = ax
        fig, _ = figure_and_axes(a1, figsize=(9, 5.5))
    labels = list(result.labels)
    chosen = range(len(labels)) if points is None else [labels.index(p) if isinstance(p, str) else int(p)
                                                       for p in points]
    for k in chosen:
        a1.plot(result.t, 1e3 * result.displacement[:, k], lw=0.8, label=labels[k])
        a2.plot(result.t, result.acceleration[:, k], lw=0.6, label=labels[k])
    a1.set_ylabel("displacement [mm]")
    lowpass = result.meta.get("lowpass_hz")
    a2.set_ylabel("acceleration [m/s²]" + (f"\n(low-pass {lowpass:.3g} Hz)" if lowpass else ""))
    a2.set_xlabel("time [s]")
    if limit_m_s2 is not None:
        for sign in (1, -1):
            a2.axhline(sign * limit_m_s2, color="crimson", ls="--", lw=1.0,
                       label=f"limit ±{limit_m_s2:g} m/s²" if sign > 0 else None)
    for a in (a1, a2):
        a.axvline(result.t_exit, color="grey", ls=":", lw=0.8, label="last axle leaves" if a is a1 else None)
        a.grid(alpha=0.3)
    a1.legend(fontsize=7, loc="upper right")
    a1.set_title(f"{result.meta.get('train', '')} at {result.speed_kmh:.1f} km/h")
    fig.tight_layout()
    save(fig, path, overwrite=overwrite)
    return fig


__all__ = ["draw_resonances", "envelope", "history"]
