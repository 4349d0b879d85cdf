"""Modal damping given as a rule of the natural frequency, ζ(f) = ζ₀·max(1, (f / f_ref)^p).

Measured bridge damping tends to grow with frequency (ballast, bearings, joints dissipate more
per cycle at higher modes), and EN 1991-2 Table 6.6 only gives the lower bound of the first
modes. A rule keeps the damping of the first modes at ζ₀ and lets the higher modes follow it:
``DampingRule(0.01, reference_hz=30.0)`` is ζ₀ = 1 % up to 30 Hz and ζ₀·f/30 Hz above.
A rule is evaluated at the frequencies of the modes the model solves (after structure- and
mode-level effects; a frequency-scale effect keeps the ratios of the modes it scales).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Largest damping ratio a rule may give (the modal solver needs ζ < 1).
MAX_RULE_DAMPING = 0.5


@dataclass(frozen=True)
class DampingRule:
    """ζ(f) = zeta0 · max(1, (f / reference_hz) ** exponent), capped at :data:`MAX_RULE_DAMPING`.

    Attributes
    ----------
    zeta0 : damping ratio of the modes up to ``reference_hz`` [-], in [0, 1).
    reference_hz : frequency above which the damping grows [Hz], > 0.
    exponent : growth exponent p [-] (1: proportional to f), ≥ 0.
    """

    zeta0: float
    reference_hz: float = 30.0
    exponent: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.zeta0) and 0 <= self.zeta0 < 1):
            raise ValueError(f"damping rule: zeta0 must be in [0, 1), got {self.zeta0!r}")
        if not (math.isfinite(self.reference_hz) and self.reference_hz > 0):
            raise ValueError(f"damping rule: reference_hz must be finite and positive, got {self.reference_hz!r}")
        if not (math.isfinite(self.exponent) and self.exponent >= 0):
            raise ValueError(f"damping rule: exponent must be finite and >= 0, got {self.exponent!r}")

    def ratios(self, frequencies_hz: np.ndarray) -> np.ndarray:
        """ζ of modes at ``frequencies_hz`` [Hz]."""
        f = np.asarray(frequencies_hz, float)
        growth = np.maximum(1.0, np.maximum(f, 0.0) / self.reference_hz) ** self.exponent
        return np.minimum(self.zeta0 * growth, MAX_RULE_DAMPING)

    def describe(self) -> str:
        power = "" if self.exponent == 1.0 else f"^{self.exponent:g}"
        return f"ζ(f) = {self.zeta0:.4g}·max(1, (f/{self.reference_hz:g} Hz){power})"
