"""Running-safety and comfort indices of a passage, as pure functions of numpy arrays.

Time series are (n_steps,) or (n_steps, n_columns) arrays sampled every ``dt`` [s], time
along axis 0 as in :class:`tbi.PassageResult`; each function returns a frozen dataclass of
(n_columns,) arrays. See docs/indices.md.

- :func:`car_body_comfort` — peak vertical car-body acceleration, EN 1990 A2 Table A2.9 levels.
- :func:`wheel_unloading` — ΔP/P̄ per wheel, limits 0.60/0.65 of seed 001 Eq. 17.
- :func:`sperling_index` — Sperling ride index Wz (seed 003 §6) via the DFT of the record.
- :func:`dynamic_amplification` — DAF and impact factor μ = Y_d/Y_p − 1 (seed 004 §3.4).
"""

from .comfort import NOT_ACCEPTABLE, CarBodyComfort, car_body_comfort, comfort_level
from .impact import DynamicAmplification, dynamic_amplification
from .sperling import (COMFORT_SCALE, NOT_QUALIFIED, QUALITY_SCALE, STABILITY_GRADES, SperlingIndex,
                       running_stability_grade, sperling_harmonic, sperling_index, sperling_weighting)
from .wheel_unloading import EXCEEDED, UNLOADING_LIMITS, WheelUnloading, unloading_verdict, wheel_unloading

__all__ = [
    "COMFORT_SCALE", "EXCEEDED", "NOT_ACCEPTABLE", "NOT_QUALIFIED", "QUALITY_SCALE",
    "STABILITY_GRADES", "UNLOADING_LIMITS", "CarBodyComfort", "DynamicAmplification",
    "SperlingIndex", "WheelUnloading", "car_body_comfort", "comfort_level", "dynamic_amplification",
    "running_stability_grade", "sperling_harmonic", "sperling_index", "sperling_weighting",
    "unloading_verdict", "wheel_unloading",
]
