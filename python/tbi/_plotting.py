"""Matplotlib figures that leave the user's backend alone.

Every tbi plot draws on a :class:`matplotlib.figure.Figure` made here without pyplot (or on the
axes the caller passes), so a notebook's inline backend or a GUI session keeps its settings, and
writes PNG files through ``Figure.savefig``. matplotlib is optional (``pip install 'tbi[plot]'``):
without it the plot functions raise :class:`PlotDependencyError`, and the commands write their
results and skip the plots with one warning.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from .errors import TbiError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

INSTALL_HINT = "pip install 'tbi[plot]'"


class PlotDependencyError(TbiError, ImportError):
    """matplotlib, which the plots need, is not installed."""


def matplotlib_available() -> bool:
    """Whether matplotlib can be imported."""
    try:
        import matplotlib.figure  # noqa: F401
    except ImportError:
        return False
    return True


def new_figure(*, figsize: tuple[float, float], dpi: int = 120) -> Figure:
    """A figure attached to no pyplot window and no global backend."""
    try:
        from matplotlib.figure import Figure
    except ImportError as e:
        raise PlotDependencyError(f"plots need matplotlib: {INSTALL_HINT}") from e
    return Figure(figsize=figsize, dpi=dpi)


def figure_and_axes(ax: Axes | None, *, figsize: tuple[float, float], dpi: int = 120) -> tuple[Figure, Axes]:
    """The figure of ``ax`` and ``ax`` itself, or a new figure with one axes."""
    if ax is not None:
        return cast("Figure", ax.figure), ax
    fig = new_figure(figsize=figsize, dpi=dpi)
    return fig, fig.add_subplot()


def checked_target(path: str | os.PathLike[str], overwrite: bool) -> Path:
    """``path`` as a Path, refused if it exists and ``overwrite`` is false (checked before drawing)."""
    target = Path(path)
    if target.exists() and not overwrite:
        raise FileExistsError(f"{target}: exists; pass overwrite=True to replace it")
    return target


def save(fig: Figure, path: str | os.PathLike[str] | None, *, overwrite: bool, **savefig: Any) -> None:
    """Write ``fig`` to ``path`` (PNG by suffix) unless ``path`` is None; the folder is made."""
    if path is None:
        return
    target = checked_target(path, overwrite)
    target.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(target, **savefig)


def colormap(name: str, n: int) -> Any:
    """The colormap ``name`` resampled to ``n`` colours (matplotlib's registry, no pyplot)."""
    import matplotlib

    return matplotlib.colormaps[name].resampled(max(n, 2))


class FigureFactory:
    """pyplot's ``subplots`` and ``close`` made on backend-free figures, for plot code written
    against pyplot: nothing is registered with pyplot and the backend is left alone."""

    @staticmethod
    def subplots(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float], dpi: int = 120,
                 **kwargs: Any) -> tuple[Figure, Any]:
        fig = new_figure(figsize=figsize, dpi=dpi)
        return fig, fig.subplots(nrows, ncols, **kwargs)

    @staticmethod
    def close(fig: Figure) -> None:
        """Nothing to release: the figure belongs to no pyplot window."""


def pyplot_free() -> FigureFactory:
    """The :class:`FigureFactory`, raising :class:`PlotDependencyError` without matplotlib."""
    if not matplotlib_available():
        raise PlotDependencyError(f"plots need matplotlib: {INSTALL_HINT}")
    return FigureFactory()
