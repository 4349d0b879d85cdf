"""Sperling ride index Wz of a car-body acceleration record (seed 003 §6, after GB 5599-85).

For one harmonic component of amplitude a [cm/s²] at frequency f [Hz] the seed gives

    Wz = 0.896 · (a³ · F(f) / f)^(1/10),

with the frequency weighting F(f) of vertical vibration
0.325 f² (0.5 ≤ f < 5.9 Hz), 400/f² (5.9 ≤ f < 20 Hz), 1 (f ≥ 20 Hz), and of lateral
vibration 0.8 f² (0.5 ≤ f < 5.4 Hz), 650/f² (5.4 ≤ f < 26 Hz), 1 (f ≥ 26 Hz). A record with
many components is split by frequency and combined as Wz = (Σ Wz_i^10)^(1/10).

Here the split is the discrete Fourier transform of the whole record: component i is bin
f_i = i/(N·dt) with one-sided amplitude a_i = 2|X_i|/N (|X_i|/N at the Nyquist bin). The seed
defines F from 0.5 Hz; components below 0.5 Hz (the mean included) get F = 0. The seed's
branches are taken half-open as written above. The vertical ones meet exactly at 20 Hz and
differ by 1.6 % at 5.9 Hz (11.31 vs 11.49); the lateral ones differ by 4.4 % at 5.4 Hz
(23.33 vs 22.29) and by 3.8 % at 26 Hz (0.962 vs 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from . import _checks

#: The seed's formula takes the acceleration in cm/s².
CM_PER_M = 100.0

#: Lowest frequency of the seed's weighting [Hz]; F = 0 below it.
LOWEST_FREQUENCY_HZ = 0.5

# Per direction: (first break [Hz], second break [Hz], c₁ of c₁f², c₂ of c₂/f²) — seed 003 §6.
_WEIGHTING = {"vertical": (5.9, 20.0, 0.325, 400.0), "lateral": (5.4, 26.0, 0.8, 650.0)}

#: Seed 003 Table 5, riding comfort: Wz → sensation (points on the scale, not classes).
COMFORT_SCALE = (
    (1.0, "just feel"),
    (2.0, "obvious feeling"),
    (2.5, "more obvious, without uncomfortable feeling"),
    (3.0, "strong and abnormal, but tolerable"),
    (3.25, "extremely abnormal"),
    (3.5, "extremely abnormal, cannot be endured for long"),
    (4.0, "very uncomfortable, harmful to stand for long"),
)

#: Seed 003 Table 5, riding quality: Wz → quality (points on the scale, not classes).
QUALITY_SCALE = (
    (1.0, "excellent"),
    (2.0, "good"),
    (3.0, "meets the requirement"),
    (4.0, "operation allowed"),
    (4.5, "operation not allowed"),
    (5.0, "dangerous"),
)

#: Seed 003 Table 6 (GB 5599-85), running stability grade: upper bounds of Wz for
#: class 1 "excellent" (< bound), class 2 "good" (≤) and class 3 "qualified" (≤).
STABILITY_GRADES = {"passenger": (2.5, 2.75, 3.0), "freight": (3.5, 4.0, 4.25)}

#: Grade of a Wz above the class-3 bound.
NOT_QUALIFIED = "not qualified"


@dataclass(frozen=True)
class SperlingIndex:
    """Sperling index of each column of a record, with its spectral breakdown.

    Attributes
    ----------
    wz : (n_columns,) overall index (Σ Wz_i^10)^(1/10) [-].
    frequencies_hz : (n_bins,) bin frequencies f_i [Hz] of the one-sided spectrum.
    amplitude : (n_bins, n_columns) one-sided amplitudes a_i [m/s²].
    component_wz : (n_bins, n_columns) Wz_i of each bin (0 where F = 0 or above the cut).
    direction : "vertical" or "lateral".
    frequency_resolution_hz : 1/(N·dt), the bin spacing [Hz].
    """

    wz: np.ndarray
    frequencies_hz: np.ndarray
    amplitude: np.ndarray
    component_wz: np.ndarray
    direction: str
    frequency_resolution_hz: float


def sperling_weighting(frequency_hz, direction: str = "vertical") -> np.ndarray:
    """Frequency weighting F(f) of the Sperling index (seed 003 §6).

    Parameters
    ----------
    frequency_hz : array-like of f ≥ 0 [Hz].
    direction : "vertical" (0.325f², 400/f², 1 with breaks at 5.9 and 20 Hz) or "lateral"
        (0.8f², 650/f², 1 with breaks at 5.4 and 26 Hz).

    Returns
    -------
    ndarray of F(f) [-], the shape of ``frequency_hz``; 0 below 0.5 Hz.
    """
    first, second, c_rise, c_fall = _weighting_constants(direction)
    f = np.asarray(frequency_hz, dtype=float)
    if not np.all(np.isfinite(f)) or np.any(f < 0):
        raise InputError("expected finite frequencies >= 0 [Hz]", field="frequency_hz")
    weight = np.zeros_like(f)
    rising = (f >= LOWEST_FREQUENCY_HZ) & (f < first)
    falling = (f >= first) & (f < second)
    weight[rising] = c_rise * f[rising] ** 2
    weight[falling] = c_fall / f[falling] ** 2
    weight[f >= second] = 1.0
    return weight


def sperling_harmonic(amplitude, frequency_hz, direction: str = "vertical") -> np.ndarray:
    """Wz of one harmonic component: 0.896 · (a³ F(f)/f)^(1/10), a in cm/s² (seed 003 §6).

    Parameters
    ----------
    amplitude : array-like, acceleration amplitude a ≥ 0 [m/s²] (converted to cm/s² here).
    frequency_hz : array-like, f > 0 [Hz], broadcast against ``amplitude``.
    direction : "vertical" or "lateral" (see :func:`sperling_weighting`).

    Returns
    -------
    ndarray of Wz [-]; 0 where F(f) = 0 (f < 0.5 Hz).
    """
    a = np.asarray(amplitude, dtype=float)
    f = np.asarray(frequency_hz, dtype=float)
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise InputError("expected finite amplitudes >= 0 [m/s²]", field="amplitude")
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise InputError("expected finite frequencies > 0 [Hz]", field="frequency_hz")
    return 0.896 * ((CM_PER_M * a) ** 3 * sperling_weighting(f, direction) / f) ** 0.1


def sperling_index(acceleration, *, dt: float, direction: str = "vertical",
                   max_frequency_hz: float | None = None) -> SperlingIndex:
    """Sperling ride index Wz of a car-body acceleration record (seed 003 §6).

    The record is split into the bins of its discrete Fourier transform (rectangular window,
    whole record); each bin i gives Wz_i = 0.896 (a_i³ F(f_i)/f_i)^(1/10) with a_i in cm/s²,
    and Wz = (Σ_i Wz_i^10)^(1/10).

    Parameters
    ----------
    acceleration : (n_steps,) or (n_steps, n_bodies) car-body acceleration [m/s²] in the
        ``direction`` given, sampled every ``dt``.
    dt : sampling interval [s], > 0. The record must last at least 1/0.5 Hz = 2 s so that
        the lowest weighted frequency is resolved.
    direction : "vertical" or "lateral" (the weighting F).
    max_frequency_hz : optional upper end [Hz]: bins above it are left out (the seed gives
        none; default None keeps everything up to Nyquist).

    Returns
    -------
    SperlingIndex

    Notes
    -----
    A sinusoid whose frequency falls on a bin is recovered exactly. One between bins leaks
    into its neighbours and, because the components enter as a³, reads low: by at most
    1 − (14 ζ(3)/π³)^(1/10) ≈ 5.9 % of Wz, half-way between bins. For broadband signals
    Σ a_i³ scales with the bin spacing to the power ½, so Wz ∝ (record length)^(-1/20):
    doubling the record lowers Wz by 3.4 %. Compare indices over records of equal length.
    """
    a = _checks.time_series(acceleration, "acceleration")
    step = _checks.time_step(dt)
    _weighting_constants(direction)
    n_steps = a.shape[0]
    duration = n_steps * step
    if duration * LOWEST_FREQUENCY_HZ < 1.0:
        raise InputError(f"record of {n_steps} steps x {step:g} s = {duration:g} s is shorter than "
                         f"1/{LOWEST_FREQUENCY_HZ:g} Hz = {1 / LOWEST_FREQUENCY_HZ:g} s, the period "
                         "of the lowest weighted frequency", field="acceleration")
    if max_frequency_hz is not None:
        max_frequency_hz = _checks.positive_number(max_frequency_hz, "max_frequency_hz",
                                                   what="frequency [Hz]")
    from scipy import fft as _fft  # imported on use: `import tbi` stays free of scipy

    spectrum = _fft.rfft(a, axis=0)
    freqs = _fft.rfftfreq(n_steps, d=step)
    amplitude = 2.0 * np.abs(spectrum) / n_steps
    amplitude[0] *= 0.5
    if n_steps % 2 == 0:
        amplitude[-1] *= 0.5  # the Nyquist bin has no negative-frequency twin
    weight = sperling_weighting(freqs, direction)
    if max_frequency_hz is not None:
        weight[freqs > max_frequency_hz] = 0.0
    used = weight > 0
    # Wz_i^10 = 0.896^10 · a_i³ F_i / f_i, summed before the 10th root.
    tenth_powers = np.zeros_like(amplitude)
    tenth_powers[used] = (0.896 ** 10 * (CM_PER_M * amplitude[used]) ** 3
                          * (weight[used] / freqs[used])[:, np.newaxis])
    return SperlingIndex(wz=tenth_powers.sum(axis=0) ** 0.1, frequencies_hz=freqs, amplitude=amplitude,
                         component_wz=tenth_powers ** 0.1, direction=direction,
                         frequency_resolution_hz=1.0 / duration)


def running_stability_grade(wz, vehicle: str = "passenger") -> str:
    """Running stability grade of seed 003 Table 6 (GB 5599-85) for a Sperling index.

    Passenger trains: Wz < 2.5 "excellent" (class 1), 2.5–2.75 "good" (class 2), 2.75–3.0
    "qualified" (class 3); freight trains: < 3.5, 3.5–4.0, 4.0–4.25. The table prints the
    first bound as strict and the ranges as closed, so a value on a shared bound (2.75) takes
    the better class and the last bound (3.0 / 4.25) is still "qualified"; above it
    "not qualified".
    """
    if vehicle not in STABILITY_GRADES:
        raise InputError(f"{vehicle!r}: expected one of {sorted(STABILITY_GRADES)}", field="vehicle")
    value = np.asarray(wz, dtype=float)
    if value.ndim != 0 or not np.isfinite(value) or value < 0:
        raise InputError(f"{wz!r}: expected one finite value >= 0", field="wz")
    excellent, good, qualified = STABILITY_GRADES[vehicle]
    if value < excellent:
        return "excellent"
    if value <= good:
        return "good"
    if value <= qualified:
        return "qualified"
    return NOT_QUALIFIED


def _weighting_constants(direction: str) -> tuple[float, float, float, float]:
    if direction not in _WEIGHTING:
        raise InputError(f"{direction!r}: expected one of {sorted(_WEIGHTING)}", field="direction")
    return _WEIGHTING[direction]
