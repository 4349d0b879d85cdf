"""Identical processing of measured and simulated signals: filters, gap masks, windows, noise floor.

Both signals go through the same zero-phase filter on the measured sample grid (the model is
first sampled at the measured instants), so filter and sampling effects cancel in the residual:

* the sensor offset is removed: the mean of the quiet stretch before the train (acceleration and
  velocity without one: the record mean; displacement without one: nothing, with a warning) —
  the mean of the *same samples* is subtracted from the model signal, so a constant never enters
  the residual;
* an 8th-order Butterworth low-pass at ``band_hz[1]`` (default the EN 1990 A2.4.4.2.1(5) cut-off
  max(30 Hz, 1.5 f₁, f₃), where the code check looks); steep, because the model's modes stop at
  2 × that frequency;
* only if ``band_hz[0] > 0``: a 2nd-order Butterworth high-pass there (for drifting sensors; its
  edge transients at the ends of a record reach ~1/band_hz[0], so the default is none).

Missing samples are bridged by straight lines *only as filter input* (the model signal is bridged
across the same samples); the filtered samples within a guard of every gap (the width holding 99.9 % of the filter's impulse-response energy) are then
masked, so no interpolated value ever enters a metric. The noise floor of a sensor is the rms of
its filtered signal before the train arrives, pooled over the passages.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from functools import lru_cache
from types import MappingProxyType
from typing import Mapping, Sequence

import numpy as np
from scipy import signal as sg

from ..measure.gaps import nan_runs
from ..measure.passage import Passage
from ..model.sensors import unsimulated_reason

log = logging.getLogger(__name__)

#: Butterworth orders: gentle high-pass (offset/drift only), steep low-pass (mode truncation).
HIGHPASS_ORDER = 2
LOWPASS_ORDER = 8
#: Energy share of the filter's impulse response that the gap guard must contain.
GUARD_ENERGY = 0.999
#: Cause (for the summarised warning) of a displacement whose offset is kept.
DISPLACEMENT_OFFSET_KEPT = "no quiet stretch before the train: the displacement offset is not removed"


@dataclass(frozen=True)
class Processing:
    """Settings of a comparison.

    Attributes
    ----------
    band_hz : (low, high) [Hz] of the comparison band; None = (0, EN 1990 cut-off); low = 0 means
        no high-pass (offset removal only).
    pre_entry_s : the analysed window starts this long before the first axle enters [s].
    edge_s : the last ``edge_s`` of each record are not analysed (filter edge) [s].
    noise_margin_s : the noise window ends this long before the earliest possible entry [s].
    noise_min_s : shortest pre-entry stretch used for the noise floor [s].
    max_offset_s : the entry time is searched within ± this of the sidecar's value [s].
    fit_speed : also fit a speed correction per passage (re-simulates; off by default).
    speed_range : relative bound of the speed correction (0.03 = ±3 %).
    noise : given noise floors, sensor id or quantity ("acceleration", ...) -> σ [SI], the rms of
        the sensor's noise within the comparison band (after the comparison filter); a sensor id
        wins over its quantity, and a given value over every estimate.
    """

    band_hz: tuple[float, float] | None = None
    pre_entry_s: float = 0.5
    edge_s: float = 0.25
    noise_margin_s: float = 0.3
    noise_min_s: float = 0.5
    max_offset_s: float = 0.5
    fit_speed: bool = False
    speed_range: float = 0.03
    noise: Mapping[str, float] | None = None

    def __post_init__(self) -> None:
        if self.noise is not None:
            levels = dict(self.noise)
            for key, value in levels.items():
                if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                    raise ValueError(f"noise[{key!r}]: a noise floor must be a finite positive number, got {value!r}")
            object.__setattr__(self, "noise", MappingProxyType({str(k): float(v) for k, v in levels.items()}))

    def resolve_band(self, model) -> tuple[float, float]:
        """The band [Hz] for ``model`` (fixed by the base model, so every revision is judged alike)."""
        if self.band_hz is not None:
            lo, hi = (float(b) for b in self.band_hz)
        else:
            lo, hi = 0.0, model.en1990_cutoff_hz()
        if not (0 <= lo < hi):
            raise ValueError(f"band_hz: need 0 <= low < high, got ({lo}, {hi})")
        return lo, hi


@lru_cache(maxsize=64)
def _sos(kind: str, lo: float, hi: float, fs: float) -> np.ndarray:
    nyq = 0.5 * fs
    if hi >= nyq:
        raise ValueError(f"comparison band top {hi:g} Hz is at or above the Nyquist frequency {nyq:g} Hz "
                         f"of the {fs:g} Hz record")
    low = sg.butter(LOWPASS_ORDER, hi, btype="low", fs=fs, output="sos")
    if kind == "displacement" or lo <= 0:
        return low
    high = sg.butter(HIGHPASS_ORDER, lo, btype="high", fs=fs, output="sos")
    return np.vstack([high, low])


def channel_filter(quantity: str, band: tuple[float, float], fs: float) -> np.ndarray:
    """Second-order sections of the comparison filter of a channel (applied forward-backward)."""
    return _sos("displacement" if quantity == "displacement" else "band", float(band[0]), float(band[1]), float(fs))


@lru_cache(maxsize=64)
def guard_samples(quantity: str, lo: float, hi: float, fs: float) -> int:
    """Half-width [samples] of the zero-phase filter's impulse response holding GUARD_ENERGY of it."""
    sos = channel_filter(quantity, (lo, hi), fs)
    n = int(8 * fs / lo if lo > 0 else 64 * fs / hi) | 1
    x = np.zeros(n)
    x[n // 2] = 1.0
    h = sg.sosfiltfilt(sos, x, padtype=None)
    e = h**2
    c = n // 2
    total = e.sum()
    acc = e[c]
    k = 0
    while acc < GUARD_ENERGY * total and k < c:
        k += 1
        acc += e[c - k] + e[c + k]
    return k


def apply_filter(sos: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Zero-phase filtering along axis 0 (odd padding of scipy's default length)."""
    return sg.sosfiltfilt(sos, x, axis=0)


@dataclass
class PreparedPassage:
    """A measured passage made ready for comparison (filtered, masked), channels = used sensors.

    Attributes
    ----------
    passage : the passage.
    columns : indices of the used sensors in ``passage.sensors``.
    sensor_ids : their ids.
    quantities : their quantities.
    y : (n, k) filtered measured signals (0 where masked).
    valid : (n, k) bool, samples usable in metrics (not within the guard of a gap).
    band : (low, high) [Hz].
    noise_rms : (k,) rms of the filtered signal in the pre-entry window, NaN if none.
    noise_window : (i0, i1) sample range of that window, or None.
    excluded : sensor id -> reason it is not compared.
    finite : (n, k) bool, the samples present in the record (the rest are bridged for the filter).
    offset_mask : (n, k) bool, the samples whose mean is the removed offset of each channel.
    offset_removed : (k,) bool, whether an offset is removed from the channel.
    notes : (cause, sensor id) of processing compromises, summarised by the caller.
    """

    passage: Passage
    columns: list[int]
    sensor_ids: list[str]
    quantities: list[str]
    y: np.ndarray
    valid: np.ndarray
    band: tuple[float, float]
    noise_rms: np.ndarray
    noise_window: tuple[int, int] | None
    excluded: dict[str, str] = field(default_factory=dict)
    finite: np.ndarray | None = None
    offset_mask: np.ndarray | None = None
    offset_removed: np.ndarray | None = None
    notes: list[tuple[str, str]] = field(default_factory=list)

    @property
    def t(self) -> np.ndarray:
        return self.passage.t

    @property
    def fs(self) -> float:
        return self.passage.fs_hz

    def filters(self) -> list[np.ndarray]:
        return [channel_filter(q, self.band, self.fs) for q in self.quantities]

    def condition(self, x: np.ndarray) -> np.ndarray:
        """Signals (n, k) on the measured grid before the filter: the measured gaps bridged by straight
        lines and the offset (mean over :attr:`offset_mask`) removed — the same operations for the
        measured and the simulated signal."""
        out = np.array(x, dtype=float, copy=True)
        if self.finite is not None:
            for k in np.flatnonzero(~self.finite.all(axis=0)):
                good = np.flatnonzero(self.finite[:, k])
                bad = np.flatnonzero(~self.finite[:, k])
                out[bad, k] = np.interp(bad, good, out[good, k])
        if self.offset_mask is not None and self.offset_removed is not None and self.offset_removed.any():
            w = self.offset_mask.astype(float)
            count = np.maximum(w.sum(axis=0), 1.0)
            mean = np.einsum("nk,nk->k", w, out) / count
            out -= np.where(self.offset_removed, mean, 0.0)[None, :]
        return out

    def filter_model(self, x: np.ndarray) -> np.ndarray:
        """Process model signals (n, k) sampled on the measured grid exactly like the measurement
        (:meth:`condition`, then the comparison filter)."""
        return _filtered(self.condition(x), self.quantities, self.band, self.fs)


def _filtered(x: np.ndarray, quantities: list[str], band: tuple[float, float], fs: float) -> np.ndarray:
    out = np.empty_like(x)
    for group in _groups(quantities):
        out[:, group] = apply_filter(channel_filter(quantities[group[0]], band, fs), x[:, group])
    return out


def _groups(quantities: list[str]) -> list[list[int]]:
    """Column indices grouped by filter kind (displacement vs the rest), for vectorised filtering."""
    disp = [i for i, q in enumerate(quantities) if q == "displacement"]
    rest = [i for i, q in enumerate(quantities) if q != "displacement"]
    return [g for g in (rest, disp) if g]


def prepare(passage: Passage, band: tuple[float, float], processing: Processing,
            sensors: list[str] | None = None) -> PreparedPassage:
    """Filter and mask ``passage`` for comparison (see module docstring).

    Parameters
    ----------
    passage : the measured passage.
    band : comparison band [Hz].
    processing : the settings (windows).
    sensors : ids to use (default: every simulated sensor with data).
    """
    excluded: dict[str, str] = {}
    columns = []
    for j, s in enumerate(passage.sensors):
        if sensors is not None and s.id not in sensors:
            continue
        why = unsimulated_reason(s)
        if why is None and not np.isfinite(passage.data[:, j]).any():
            why = "no valid sample (channel missing in this passage)"
        if why:
            excluded[s.id] = why
            continue
        columns.append(j)
    fs = passage.fs_hz
    n = passage.n_samples
    quantities = [passage.sensors[j].quantity for j in columns]
    raw = passage.data[:, columns].copy()
    finite = np.isfinite(raw)
    valid = finite.copy()
    for k in range(raw.shape[1]):
        g = guard_samples(quantities[k], band[0], band[1], fs)
        for a, b in nan_runs(raw[:, k]):
            valid[max(0, a - g):min(n, b + g), k] = False
    raw[~finite] = 0.0  # placeholders only: condition() bridges them

    # The quiet stretch before the train: up to the earliest possible entry minus filter spread.
    te = passage.train.entry_time_s - processing.max_offset_s - processing.noise_margin_s
    edge = int(round(processing.edge_s * fs))
    i1 = int(np.floor(te * fs))
    window = (edge, i1) if (i1 - edge) / fs >= processing.noise_min_s else None
    # Sensor offsets: the quiet stretch's mean; without one the record mean (acceleration and
    # velocity average to ~0 over a passage, a displacement does not).
    offset_mask = np.zeros_like(finite)
    removed = np.zeros(len(columns), dtype=bool)
    notes: list[tuple[str, str]] = []
    for k, q in enumerate(quantities):
        if window is not None and finite[window[0]:window[1], k].any():
            offset_mask[window[0]:window[1], k] = finite[window[0]:window[1], k]
            removed[k] = True
        elif q != "displacement":
            offset_mask[:, k] = finite[:, k]
            removed[k] = True
        else:
            notes.append((DISPLACEMENT_OFFSET_KEPT, passage.sensors[columns[k]].id))
    pp = PreparedPassage(passage=passage, columns=columns, sensor_ids=[passage.sensors[j].id for j in columns],
                         quantities=quantities, y=np.empty_like(raw), valid=valid, band=band,
                         noise_rms=np.full(len(columns), np.nan), noise_window=window, excluded=excluded,
                         finite=finite, offset_mask=offset_mask, offset_removed=removed, notes=notes)
    y = pp.filter_model(raw)
    if window is not None:
        for k in range(len(columns)):
            v = valid[window[0]:window[1], k]
            if v.sum() >= processing.noise_min_s * fs * 0.5:
                pp.noise_rms[k] = float(np.sqrt(np.mean(y[window[0]:window[1], k][v] ** 2)))
    y[~valid] = 0.0
    pp.y = y
    return pp


#: How a noise floor was obtained (``Dataset.sigma_source``), best first.
NOISE_GIVEN = "given"
NOISE_QUIET = "quiet stretch"
NOISE_PRE_ENTRY = "pre-entry fit"
NOISE_ABOVE_BAND = "above band"
#: Shortest pre-entry stretch [s] the fallback estimate accepts (after the filter guards).
PRE_ENTRY_MIN_S = 0.2
#: Safety margin [s] between the end of the fallback stretch and the fitted entry time, on top of
#: the filter's guard (the train's approach can shake the deck slightly before its first axle).
PRE_ENTRY_MARGIN_S = 0.05
#: Degree of the smooth fit removed from the pre-entry stretch (offset and a slow drift).
PRE_ENTRY_DEGREE = 2


@dataclass
class NoiseFloor:
    """The noise floor of every compared sensor and how each was obtained.

    Attributes
    ----------
    sigma : sensor id -> σ [SI], rms of the noise within the comparison band.
    source : sensor id -> one of "given", "quiet stretch", "pre-entry fit", "above band".
    method : sensor id -> the estimate in words (samples, passages).
    """

    sigma: dict[str, float]
    source: dict[str, str]
    method: dict[str, str]


def given_noise(sensor_id: str, quantity: str, *levels: Mapping[str, float] | None) -> float | None:
    """The user-given σ of a sensor: by its id, else by its quantity; later mappings win."""
    by_id = [float(lv[sensor_id]) for lv in levels if lv and sensor_id in lv]
    if by_id:
        return by_id[-1]
    by_quantity = [float(lv[quantity]) for lv in levels if lv and quantity in lv]
    return by_quantity[-1] if by_quantity else None


def noise_floor(prepared: list[PreparedPassage], *, given: Sequence[Mapping[str, float] | None] = (),
                entry_times_s: Sequence[float] | None = None) -> NoiseFloor:
    """Noise floor per sensor [SI], by the best available estimate (docs/diagnosis.md, "Noise floor"):

    1. ``given`` (sensor id or quantity -> σ);
    2. the rms of the filtered signal in the quiet stretch before the earliest possible entry,
       pooled over the passages;
    3. with ``entry_times_s`` (fitted entry times), the pre-entry stretch up to each fitted entry
       (less the filter guard): the residual of a quadratic fit, filtered like the comparison,
       pooled (:func:`pre_entry_noise`);
    4. last resort: the content between 1.5× the band top and 0.8× Nyquist scaled to the band as
       white noise — an upper bound (bridge modes above the band count as noise).
    """
    sums: dict[str, list[float]] = {}  # sensor id -> [sum of squares, samples]
    for pp in prepared:
        for k, sid in enumerate(pp.sensor_ids):
            if np.isfinite(pp.noise_rms[k]) and pp.noise_window is not None:
                i0, i1 = pp.noise_window
                m = int(pp.valid[i0:i1, k].sum())
                acc = sums.setdefault(sid, [0.0, 0.0, 0.0])
                acc[0] += pp.noise_rms[k] ** 2 * m
                acc[1] += m
                acc[2] += 1
    sigma: dict[str, float] = {}
    source: dict[str, str] = {}
    how: dict[str, str] = {}
    quantities = {sid: q for pp in prepared for sid, q in zip(pp.sensor_ids, pp.quantities)}
    for sid, q in quantities.items():
        value = given_noise(sid, q, *given)
        if value is not None:
            sigma[sid], source[sid], how[sid] = value, NOISE_GIVEN, "given"
    for sid, (total, count, n_p) in sums.items():
        if sid in sigma:
            continue
        sigma[sid] = float(np.sqrt(total / count))
        source[sid] = NOISE_QUIET
        how[sid] = f"rms before the train arrives, {int(count)} samples from {int(n_p)} passages"
    if entry_times_s is not None:
        fallback: dict[str, list[float]] = {}
        for pp, tau in zip(prepared, entry_times_s):
            for k, sid in enumerate(pp.sensor_ids):
                if sid in sigma:
                    continue
                est = pre_entry_noise(pp, k, tau)
                if est is not None:
                    acc = fallback.setdefault(sid, [0.0, 0.0, 0.0])
                    acc[0] += est[0] ** 2 * est[1]
                    acc[1] += est[1]
                    acc[2] += 1
        for sid, (total, count, n_p) in fallback.items():
            sigma[sid] = float(np.sqrt(total / count))
            source[sid] = NOISE_PRE_ENTRY
            how[sid] = (f"no quiet stretch: residual of a smooth fit of the record before the fitted entry, "
                        f"{int(count)} samples from {int(n_p)} passages")
    for pp in prepared:
        for k, sid in enumerate(pp.sensor_ids):
            if sid in sigma:
                continue
            sigma[sid] = _white_noise_estimate(pp, k)
            source[sid] = NOISE_ABOVE_BAND
            how[sid] = ("no quiet stretch: content above the band, scaled as white noise (an upper bound: "
                        "bridge response above the band counts as noise)")
    return NoiseFloor(sigma, source, how)


def check_noise_floor(floor: NoiseFloor) -> None:
    """Refuse a zero or undefined noise floor (it would divide every error)."""
    for sid, v in floor.sigma.items():
        if not v > 0:
            raise ValueError(f"sensor {sid}: the noise floor is zero or undefined (a synthetic record without noise, "
                             "or no stretch to estimate it from); add noise or give it (Processing(noise=...), "
                             "--noise, [noise] in the model file)")


def pre_entry_noise(pp: PreparedPassage, k: int, entry_time_s: float) -> tuple[float, int] | None:
    """(σ, samples) of channel ``k`` from its record before ``entry_time_s``, or None if too short.

    The raw stretch from the first sample to the entry less the filter guard and
    :data:`PRE_ENTRY_MARGIN_S` has a quadratic fit removed (offset and drift), goes through the
    comparison filter, and loses a guard at each end (the filter's edge transients); its rms is
    the noise within the band. The fit removes 3 of the stretch's ~2·B·T band-limited degrees of
    freedom (B band width, T length): for T ≥ 0.5 s and B = 30 Hz, σ is low by ≤ 5 %.
    """
    fs = pp.fs
    g = guard_samples(pp.quantities[k], pp.band[0], pp.band[1], fs)
    end = int(np.floor((entry_time_s - PRE_ENTRY_MARGIN_S) * fs)) - g
    if end <= 0:
        return None
    x = pp.passage.data[:end, pp.columns[k]]
    finite = np.isfinite(x)
    if not finite.all():  # use the stretch up to the first gap
        end = int(np.argmin(finite))
        x = x[:end]
    if end - 2 * g < PRE_ENTRY_MIN_S * fs:
        return None
    t = np.arange(end) / fs
    x = x - np.polynomial.polynomial.polyval(t, np.polynomial.polynomial.polyfit(t, x, PRE_ENTRY_DEGREE))
    y = apply_filter(channel_filter(pp.quantities[k], pp.band, fs), x)[g:end - g]
    return float(np.sqrt(np.mean(y**2))), int(y.size)
def _white_noise_estimate(pp: PreparedPassage, k: int) -> float:
    p = pp.passage
    x = p.data[:, pp.columns[k]]
    x = x[np.isfinite(x)]
    fs = p.fs_hz
    lo, hi = 1.5 * pp.band[1], 0.8 * 0.5 * fs
    if lo >= hi:
        return float("nan")
    sos = sg.butter(4, [lo, hi], btype="band", fs=fs, output="sos")
    r = float(np.sqrt(np.mean(sg.sosfiltfilt(sos, x) ** 2)))
    return r * np.sqrt((pp.band[1] - pp.band[0]) / (hi - lo))
