"""Running safety from the vertical wheel–rail forces: the wheel unloading ratio ΔP/P̄.

Seed 001 §4.2.2: the rate of wheel load reduction is the reduction ΔP of the vertical wheel
load on the unloaded side divided by the mean static wheel load P̄ of the wheelset, with the
limits of Eq. 17 (Chinese standard, the seed's ref. [41]):
ΔP/P̄ ≤ 0.65 (first limit, eligibility criterion) and ΔP/P̄ ≤ 0.60 (second limit, increased
safety margin criterion).

The derailment coefficient Q/P of the same section (Eqs. 15–16, limits 0.8 allowable and
1.0 danger) needs the lateral wheel–rail force Q; tbi's vehicle model is vertical (wheelset z
and roll only), so Q/P is not computed here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from . import _checks

#: Limits of seed 001 Eq. 17 on ΔP/P̄, strictest first (label → limit).
UNLOADING_LIMITS = {"increased safety margin": 0.60, "eligible": 0.65}

#: Label of a ratio above every limit.
EXCEEDED = "exceeded"


@dataclass(frozen=True)
class WheelUnloading:
    """Largest unloading ratio ΔP/P̄ of each wheel over the record and its verdict.

    Attributes
    ----------
    max_ratio : (n_wheels,) max_t (P̄ − P(t))/P̄ [-]. Negative if the wheel never dropped below
        its static load; ≥ 1 if it lost contact (P ≤ 0).
    time_of_max : (n_wheels,) time of that maximum from the first sample [s].
    min_force : (n_wheels,) smallest contact force P(t) [N].
    contact_lost : (n_wheels,) bool, P(t) ≤ 0 at some step (ratio ≥ 1).
    verdict : per wheel, the label of the strictest limit met ("increased safety margin",
        "eligible" with the default limits) or "exceeded".
    static_load : (n_wheels,) P̄ used [N].
    """

    max_ratio: np.ndarray
    time_of_max: np.ndarray
    min_force: np.ndarray
    contact_lost: np.ndarray
    verdict: tuple[str, ...]
    static_load: np.ndarray

    @property
    def worst(self) -> int:
        """Index of the wheel with the largest ratio."""
        return int(np.argmax(self.max_ratio))


def unloading_verdict(ratio, limits: Mapping[str, float] = UNLOADING_LIMITS) -> str:
    """Label of the strictest limit of seed 001 Eq. 17 that ``ratio`` = ΔP/P̄ meets (≤), or
    "exceeded". With the defaults: ≤ 0.60 "increased safety margin", ≤ 0.65 "eligible"."""
    value = np.asarray(ratio, dtype=float)
    if value.ndim != 0 or not np.isfinite(value):
        raise InputError(f"{ratio!r}: expected one finite value", field="ratio")
    return _checks.grade(value, _checks.ordered_limits(limits, "limits"), EXCEEDED)[0]


def wheel_unloading(contact_force, static_load, *, dt: float, lowpass_hz: float | None = None,
                    limits: Mapping[str, float] = UNLOADING_LIMITS) -> WheelUnloading:
    """Wheel unloading ratio ΔP/P̄ per wheel, its maximum over time and the verdict.

    ΔP(t)/P̄ = (P̄ − P(t)) / P̄ (seed 001 §4.2.2), checked against Eq. 17 (0.60 / 0.65).

    Parameters
    ----------
    contact_force : (n_steps,) or (n_steps, n_wheels) vertical wheel–rail contact force P(t) [N],
        positive when the rail pushes the wheel up (compression), sampled every ``dt``.
    static_load : P̄ [N], > 0: a scalar or (n_wheels,). The seed divides by the mean static
        wheel load of the wheelset, (P_left + P_right)/2: for an asymmetric vehicle pass that
        mean for both wheels of the wheelset.
    dt : sampling interval [s], > 0.
    lowpass_hz : optional zero-phase low-pass of the forces before the check
        (:func:`tbi.signal.lowpass`); default None (the seed states no filter).
    limits : label → limit on ΔP/P̄; default :data:`UNLOADING_LIMITS`.

    Returns
    -------
    WheelUnloading
    """
    force = _checks.time_series(contact_force, "contact_force")
    p_bar = _checks.positive_per_column(static_load, "static_load", force.shape[1])
    step = _checks.time_step(dt)
    ordered = _checks.ordered_limits(limits, "limits")
    if lowpass_hz is not None:
        force = _checks.lowpassed(force, lowpass_hz, step, "contact_force")
    ratio = (p_bar - force) / p_bar
    peak_step = np.argmax(ratio, axis=0)
    max_ratio = ratio[peak_step, np.arange(force.shape[1])]
    min_force = force.min(axis=0)
    return WheelUnloading(max_ratio=max_ratio, time_of_max=peak_step * step, min_force=min_force,
                          contact_lost=min_force <= 0.0, verdict=_checks.grade(max_ratio, ordered, EXCEEDED),
                          static_load=p_bar)
