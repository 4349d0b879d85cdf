"""Signal processing for evaluating responses: the acceleration low-pass of the codes."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

#: Order of the Butterworth low-pass applied (as a zero-phase forward-backward filter, so the
#: effective order is twice this and the peaks are not shifted in time).
LOWPASS_ORDER = 4


def lowpass(x: np.ndarray, cutoff_hz: float, dt: float, *, axis: int = 0) -> np.ndarray:
    """Zero-phase Butterworth low-pass of ``x`` sampled every ``dt`` [s] at ``cutoff_hz`` [Hz].

    EN 1990 A2.4.4.2.1(5) limits the deck-acceleration check to frequencies up to
    max(30 Hz, 1.5 f₁, f₃); filtering the computed acceleration at that frequency removes the
    content of the higher modes kept for the displacement response.
    """
    # scipy.signal is imported here, not with tbi: it alone costs most of `import tbi`.
    from scipy.signal import sosfiltfilt

    return sosfiltfilt(_butterworth(float(cutoff_hz), float(dt)), x, axis=axis)


@lru_cache(maxsize=64)
def _butterworth(cutoff_hz: float, dt: float) -> np.ndarray:
    nyquist = 0.5 / dt
    if not 0 < cutoff_hz < nyquist:
        raise ValueError(f"lowpass cutoff {cutoff_hz} Hz must be in (0, {nyquist:g}) Hz (Nyquist for dt = {dt} s)")
    from scipy.signal import butter

    return butter(LOWPASS_ORDER, cutoff_hz, btype="low", fs=1.0 / dt, output="sos")
