"""Argument checks shared by the index functions: every failure names the argument."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..errors import InputError
from ..signal import lowpass


def time_series(value, name: str) -> np.ndarray:
    """``value`` as a float array of shape (n_steps, n_columns); a 1-D series is one column.

    Raises
    ------
    InputError (a ValueError) naming ``name`` if the array is not 1-D/2-D, has fewer than two
    time steps or no column, is complex, or holds NaN/inf.
    """
    arr = _float_array(value, name)
    if arr.ndim == 1:
        arr = arr[:, np.newaxis]
    elif arr.ndim != 2:
        raise InputError(f"shape {arr.shape}: expected (n_steps,) or (n_steps, n_columns)", field=name)
    if arr.shape[0] < 2:
        raise InputError(f"shape {arr.shape}: needs at least 2 time steps", field=name)
    if arr.shape[1] < 1:
        raise InputError(f"shape {arr.shape}: no columns", field=name)
    _require_finite(arr, name)
    return arr


def time_step(dt, name: str = "dt") -> float:
    """``dt`` [s] as a float; it must be finite and positive."""
    return positive_number(dt, name, what="time step [s]")


def positive_number(value, name: str, what: str = "number") -> float:
    """``value`` as a float; it must be finite and positive."""
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{value!r} is not a number", field=name) from exc
    if not (np.isfinite(number) and number > 0):
        raise InputError(f"{value!r}: must be a finite, positive {what}", field=name)
    return number


def positive_per_column(value, name: str, n_columns: int) -> np.ndarray:
    """A scalar or an (n_columns,) array of finite, positive values, returned as (n_columns,)."""
    arr = _float_array(value, name)
    if arr.ndim == 0:
        arr = np.full(n_columns, float(arr))
    elif arr.shape != (n_columns,):
        raise InputError(f"shape {arr.shape}: expected a scalar or ({n_columns},), one per column",
                         field=name)
    _require_finite(arr, name)
    bad = np.flatnonzero(arr <= 0)
    if bad.size:
        raise InputError(f"entry {bad[0]} is {arr[bad[0]]!r}: must be positive", field=name)
    return arr


def ordered_limits(limits: Mapping[str, float], name: str) -> list[tuple[str, float]]:
    """``limits`` (label → threshold) as (label, threshold) pairs, strictest (smallest) first."""
    if not isinstance(limits, Mapping) or not limits:
        raise InputError("expected a non-empty mapping of label -> threshold", field=name)
    pairs = []
    for label, threshold in limits.items():
        value = positive_number(threshold, f"{name}[{label!r}]", what="threshold")
        pairs.append((str(label), value))
    return sorted(pairs, key=lambda pair: pair[1])


def grade(values: np.ndarray, limits: list[tuple[str, float]], beyond: str) -> tuple[str, ...]:
    """For each value the label of the strictest limit it satisfies (value ≤ threshold),
    or ``beyond`` if it satisfies none."""
    labels = []
    for v in np.atleast_1d(values):
        labels.append(next((label for label, threshold in limits if v <= threshold), beyond))
    return tuple(labels)


def lowpassed(series: np.ndarray, cutoff_hz, dt: float, series_name: str) -> np.ndarray:
    """``series`` (n_steps, n) through :func:`tbi.signal.lowpass` at ``cutoff_hz``, with the
    cut-off checked against Nyquist (error on ``lowpass_hz``) and the record against the
    filter's edge padding (error on ``series_name``)."""
    cutoff = positive_number(cutoff_hz, "lowpass_hz", what="frequency [Hz]")
    nyquist = 0.5 / dt
    if cutoff >= nyquist:
        raise InputError(f"{cutoff:g} Hz: must be below the Nyquist frequency {nyquist:g} Hz of "
                         f"dt = {dt:g} s", field="lowpass_hz")
    try:
        return lowpass(series, cutoff, dt, axis=0)
    except ValueError as exc:  # scipy refuses records shorter than its edge padding
        raise InputError(f"{series.shape[0]} steps are too few to low-pass filter: {exc}",
                         field=series_name) from exc


def _float_array(value, name: str) -> np.ndarray:
    if np.iscomplexobj(value):
        raise InputError("complex values: expected real numbers", field=name)
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"cannot be read as an array of numbers ({exc})", field=name) from exc


def _require_finite(arr: np.ndarray, name: str) -> None:
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        where = ", ".join(str(i) for i in bad[0])
        kind = "NaN" if np.isnan(arr[tuple(bad[0])]) else "inf"
        raise InputError(f"{kind} at index ({where}) ({len(bad)} non-finite entries)", field=name)
