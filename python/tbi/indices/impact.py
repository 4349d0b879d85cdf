"""Dynamic amplification of a bridge response: DAF and impact factor μ from two runs.

Seed 004 §3.4 defines the impact coefficient μ = Y_d/Y_p − 1, with Y_d the maximum dynamic
deflection of the beam when the train crosses at a given speed and Y_p the maximum static
deflection under the same train (applied statically or at low speed). Seed 003 §5.2 defines
the impact factor as the increase of deflection due to the moving train over the static
deflection, (Y_d − Y_p)/Y_p, the same number. The dynamic amplification factor is
DAF = Y_d/Y_p = 1 + μ.

The maxima are taken of |y|, so the functions apply to any load effect and any sign
convention (tbi's deflections are negative, +z up).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from . import _checks


@dataclass(frozen=True)
class DynamicAmplification:
    """Dynamic amplification per output point.

    Attributes
    ----------
    max_dynamic : (n_points,) Y_d = max_t |y_dyn(t)| [unit of the input].
    max_static : (n_points,) Y_p = max_t |y_stat(t)| [unit of the input].
    daf : (n_points,) Y_d / Y_p [-].
    """

    max_dynamic: np.ndarray
    max_static: np.ndarray
    daf: np.ndarray

    @property
    def impact_factor(self) -> np.ndarray:
        """μ = Y_d/Y_p − 1 (seed 004 §3.4), (n_points,) [-]."""
        return self.daf - 1.0


def dynamic_amplification(dynamic, quasi_static) -> DynamicAmplification:
    """DAF = max|y_dyn| / max|y_stat| and μ = DAF − 1 per output point (seed 004 §3.4).

    Parameters
    ----------
    dynamic : (n_steps,) or (n_steps, n_points) response history of the run at speed, e.g.
        ``PassageResult.displacement`` [m].
    quasi_static : (n_steps_s,) or (n_steps_s, n_points) the same response of a quasi-static
        run (the same train at a crawl speed, or the static influence line walked by the
        train), same points and units; its length may differ from ``dynamic``.

    Returns
    -------
    DynamicAmplification

    Raises
    ------
    InputError (a ValueError) if the shapes disagree, values are not finite, or a point's
    static maximum is zero (the ratio is undefined).
    """
    dyn = _checks.time_series(dynamic, "dynamic")
    sta = _checks.time_series(quasi_static, "quasi_static")
    if dyn.shape[1] != sta.shape[1]:
        raise InputError(f"{sta.shape[1]} columns but dynamic has {dyn.shape[1]}: the two runs must "
                         "have the same output points", field="quasi_static")
    y_d = np.max(np.abs(dyn), axis=0)
    y_p = np.max(np.abs(sta), axis=0)
    zero = np.flatnonzero(y_p == 0.0)
    if zero.size:
        raise InputError(f"column {zero[0]} is zero throughout: no static response to divide by",
                         field="quasi_static")
    return DynamicAmplification(max_dynamic=y_d, max_static=y_p, daf=y_d / y_p)
