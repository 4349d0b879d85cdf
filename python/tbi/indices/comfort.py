"""Passenger comfort from the vertical car-body acceleration: the levels of EN 1990 A2 Table A2.9.

EN 1990 A2.4.4.3.2 grades comfort by the maximum vertical acceleration b_v inside the coach
during the approach to, passage over and departure from the bridge:
b_v ≤ 1.0 m/s² very good, ≤ 1.3 m/s² good, ≤ 2.0 m/s² acceptable (Table A2.9, held in
:data:`tbi.codes.COMFORT_LEVELS`).

The code gives these as peak values and names no frequency weighting or filter for b_v, so the
default here is the unfiltered peak (the conservative reading). ``lowpass_hz`` applies the
zero-phase low-pass of :func:`tbi.signal.lowpass` first when a study wants to remove content
the car-body model does not represent (see docs/indices.md for when that is justified).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from .._repr import ShortRepr

from ..codes import COMFORT_LEVELS
from ..errors import InputError
from . import _checks

#: Label of a peak above the most lenient level of Table A2.9.
NOT_ACCEPTABLE = "not acceptable"


@dataclass(frozen=True, repr=False)
class CarBodyComfort(ShortRepr):
    """Peak vertical car-body acceleration and the EN 1990 A2 comfort level, per car body.

    Attributes
    ----------
    max_abs_acceleration : (n_bodies,) max |a| over the record [m/s²] (after ``lowpass_hz``).
    time_of_max : (n_bodies,) time of that peak from the first sample [s].
    level : one label per body: "very good", "good", "acceptable" or "not acceptable".
    lowpass_hz : the low-pass cut-off applied [Hz], or None for the unfiltered signal.
    """

    max_abs_acceleration: np.ndarray
    time_of_max: np.ndarray
    level: tuple[str, ...]
    lowpass_hz: float | None

    @property
    def worst_level(self) -> str:
        """Level of the largest peak over all car bodies (the train's verdict)."""
        return self.level[int(np.argmax(self.max_abs_acceleration))]


def comfort_level(max_abs_acceleration, levels: Mapping[str, float] = COMFORT_LEVELS) -> str:
    """Comfort level of a peak vertical car-body acceleration b_v [m/s²].

    EN 1990 A2.4.4.3.2, Table A2.9: the strictest level whose limit b_v does not exceed
    (b_v ≤ limit, so b_v = 1.0 m/s² is still "very good"); "not acceptable" above 2.0 m/s².

    Parameters
    ----------
    max_abs_acceleration : float, b_v ≥ 0 [m/s²].
    levels : label → limit [m/s²]; default :data:`tbi.codes.COMFORT_LEVELS`.
    """
    value = np.asarray(max_abs_acceleration, dtype=float)
    if value.ndim != 0 or not np.isfinite(value) or value < 0:
        raise InputError(f"{max_abs_acceleration!r}: expected one finite value >= 0 [m/s²]",
                         field="max_abs_acceleration")
    return _checks.grade(value, _checks.ordered_limits(levels, "levels"), NOT_ACCEPTABLE)[0]


def car_body_comfort(acceleration, *, dt: float, lowpass_hz: float | None = None,
                     levels: Mapping[str, float] = COMFORT_LEVELS) -> CarBodyComfort:
    """Peak vertical car-body acceleration per car body and its EN 1990 A2 comfort level.

    b_v = max_t |a(t)| for each body, graded by Table A2.9 of EN 1990 A2.4.4.3.2
    (see :func:`comfort_level`).

    Parameters
    ----------
    acceleration : (n_steps,) or (n_steps, n_bodies) vertical car-body acceleration [m/s²],
        sampled every ``dt``; the dynamic part (static equilibrium = 0), +z up.
    dt : sampling interval [s], > 0.
    lowpass_hz : optional cut-off [Hz] of the zero-phase Butterworth low-pass of
        :func:`tbi.signal.lowpass` (forward and backward, so the peak is not shifted) applied
        before the peak is taken. Default None: the unfiltered peak, as Table A2.9 states no
        filter.
    levels : label → limit [m/s²]; default :data:`tbi.codes.COMFORT_LEVELS`.

    Returns
    -------
    CarBodyComfort
    """
    a = _checks.time_series(acceleration, "acceleration")
    step = _checks.time_step(dt)
    limits = _checks.ordered_limits(levels, "levels")
    if lowpass_hz is not None:
        a = _checks.lowpassed(a, lowpass_hz, step, "acceleration")
    peak_step = np.argmax(np.abs(a), axis=0)
    peak = np.abs(a[peak_step, np.arange(a.shape[1])])
    return CarBodyComfort(max_abs_acceleration=peak, time_of_max=peak_step * step,
                          level=_checks.grade(peak, limits, NOT_ACCEPTABLE),
                          lowpass_hz=None if lowpass_hz is None else float(lowpass_hz))
