"""Error measures of one aligned passage × sensor (docs/diagnosis.md, "Metrics").

All on the analysed samples (gaps masked), in the comparison band unless said otherwise:

* ``nrmse`` = rms(model − measured) / rms(measured);
* ``error_to_noise`` = rms(model − measured) / σ, σ the sensor's noise floor: 1 means the model
  is as good as the measurement can tell;
* ``peak_error`` = (max|model| − max|measured|) / max|measured| (band-filtered peaks);
* ``max_acc_*``: the deck-acceleration check quantity of EN 1990 A2.4.4.2.1 — max |a| after a
  low-pass only at the band top (no high-pass; the pre-entry mean removed) —, measured, model and
  relative error;
* windows: the same rms ratios in the time windows before entry, entry, train on the bridge,
  exit and free decay;
* bands: per frequency band, sqrt(residual energy / measured energy) and the model/measured
  energy ratio (Parseval on the zero-padded analysed record).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal as sg

from .align import PassageFit, _columns
from .processing import LOWPASS_ORDER, Processing, apply_filter

WINDOW_NAMES = ("before entry", "entry", "on bridge", "exit", "free decay")


def octave_bands(lo: float, hi: float) -> list[tuple[float, float]]:
    """Bands from ``lo`` to ``hi`` split at 1, 2, 4, 8, 16, 32, … Hz (none narrower than 1/4 octave)."""
    edges = [lo] + [2.0**k for k in range(-3, 12) if lo * 2**0.25 < 2.0**k < hi / 2**0.25] + [hi]
    return list(zip(edges[:-1], edges[1:]))


@dataclass
class ChannelMetrics:
    """Errors of one passage × sensor (see module docstring)."""

    passage: str
    sensor: str
    quantity: str
    speed_kmh: float
    n: int
    rms_measured: float
    rms_model: float
    rms_residual: float
    noise: float
    peak_measured: float
    peak_model: float
    max_acc_measured: float | None
    max_acc_model: float | None
    windows: dict = field(default_factory=dict)
    bands: dict = field(default_factory=dict)

    @property
    def nrmse(self) -> float:
        return self.rms_residual / self.rms_measured if self.rms_measured > 0 else float("nan")

    @property
    def error_to_noise(self) -> float:
        return self.rms_residual / self.noise

    @property
    def peak_error(self) -> float:
        return (self.peak_model - self.peak_measured) / self.peak_measured if self.peak_measured > 0 else float("nan")

    @property
    def max_acc_error(self) -> float | None:
        if self.max_acc_measured is None or self.max_acc_model is None or not self.max_acc_measured > 0:
            return None
        return (self.max_acc_model - self.max_acc_measured) / self.max_acc_measured

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("passage", "sensor", "quantity", "speed_kmh", "n", "rms_measured",
                                           "rms_model", "rms_residual", "noise", "nrmse", "error_to_noise",
                                           "peak_measured", "peak_model", "peak_error", "max_acc_measured",
                                           "max_acc_model", "max_acc_error")}
        d["windows"] = self.windows
        d["bands"] = self.bands
        return d


def window_masks(fit: PassageFit, processing: Processing) -> dict[str, np.ndarray]:
    """Boolean sample masks (n,) of the time windows, in measured time (τ + model time)."""
    t = fit.prepared.t
    w = fit.response.windows
    tau = fit.tau
    out = {"before entry": (t >= tau - processing.pre_entry_s) & (t < tau)}
    for name, (a, b) in w.items():
        last = name == "free decay"
        out[name] = (t >= tau + a) & ((t <= tau + b) if last else (t < tau + b))
    return out


def _band_energy(x: np.ndarray, fs: float, bands, nfft: int) -> np.ndarray:
    spec = np.abs(np.fft.rfft(x, n=nfft, axis=0)) ** 2
    f = np.fft.rfftfreq(nfft, 1.0 / fs)
    return np.array([spec[(f >= a) & (f < b)].sum(axis=0) for a, b in bands])


def code_check_peaks(fit: PassageFit) -> tuple[np.ndarray, np.ndarray]:
    """(measured, model) max |a| per channel after a low-pass at the band top only (EN 1990 check).

    NaN for non-acceleration channels. Gaps are bridged for the filter and masked as elsewhere.
    """
    pp = fit.prepared
    p = pp.passage
    hi = pp.band[1]
    sos = sg.butter(LOWPASS_ORDER, hi, btype="low", fs=p.fs_hz, output="sos")
    cols = _columns(fit.response, pp)
    spline = fit.response.spline()
    gains = fit.response.gains[cols]
    delays = fit.response.delays_s[cols]
    model_raw = np.column_stack([g * spline(pp.t - fit.tau - d)[:, c] for c, g, d in zip(cols, gains, delays)])
    # The same conditioning (gap bridging, offset of the same samples) for both, then the low-pass.
    measured = pp.condition(np.nan_to_num(p.data[:, pp.columns]))
    model = pp.condition(model_raw)
    meas = np.full(len(pp.columns), np.nan)
    mod = np.full(len(pp.columns), np.nan)
    for k in range(len(pp.columns)):
        if pp.quantities[k] != "acceleration":
            continue
        y = apply_filter(sos, measured[:, k])
        m = apply_filter(sos, model[:, k])
        mask = fit.mask[:, k]
        meas[k] = float(np.max(np.abs(y[mask]))) if mask.any() else np.nan
        mod[k] = float(np.max(np.abs(m[mask]))) if mask.any() else np.nan
    return meas, mod


def channel_metrics(fit: PassageFit, sigma: np.ndarray, processing: Processing) -> list[ChannelMetrics]:
    """The metrics of every channel of one aligned passage."""
    pp = fit.prepared
    p = pp.passage
    wins = window_masks(fit, processing)
    bands = octave_bands(*pp.band)
    nfft = int(2 ** np.ceil(np.log2(2 * pp.y.shape[0])))
    y = np.where(fit.mask, pp.y, 0.0)
    m = np.where(fit.mask, fit.model, 0.0)
    r = fit.residual
    e_y = _band_energy(y, p.fs_hz, bands, nfft)
    e_m = _band_energy(m, p.fs_hz, bands, nfft)
    e_r = _band_energy(r, p.fs_hz, bands, nfft)
    acc_meas, acc_mod = code_check_peaks(fit)
    out = []
    for k, sid in enumerate(pp.sensor_ids):
        mk = fit.mask[:, k]
        n = int(mk.sum())
        rms = lambda a, sel=mk: float(np.sqrt(np.mean(a[sel] ** 2))) if sel.any() else float("nan")  # noqa: E731
        rm = rms(pp.y[:, k])
        windows = {}
        for name in WINDOW_NAMES:
            sel = mk & wins[name]
            if sel.sum() < 2:
                continue
            rr = rms(r[:, k], sel)
            ry = rms(pp.y[:, k], sel)
            windows[name] = {"error_to_noise": rr / sigma[k], "nrmse": rr / ry if ry > 0 else float("nan"),
                             "n": int(sel.sum()), "residual_energy_share": float(np.sum(r[sel, k] ** 2))}
        total = float(np.sum(r[mk, k] ** 2))
        for v in windows.values():
            v["residual_energy_share"] = v["residual_energy_share"] / total if total > 0 else 0.0
        band_d = {}
        for b, (a, c) in enumerate(bands):
            ey = e_y[b, k]
            band_d[f"{a:.3g}-{c:.3g} Hz"] = {
                "nrmse": float(np.sqrt(e_r[b, k] / ey)) if ey > 0 else float("nan"),
                "energy_ratio_model_measured": float(e_m[b, k] / ey) if ey > 0 else float("nan"),
                "residual_energy_share": float(e_r[b, k] / e_r[:, k].sum()) if e_r[:, k].sum() > 0 else 0.0}
        out.append(ChannelMetrics(
            passage=p.id, sensor=sid, quantity=pp.quantities[k], speed_kmh=3.6 * fit.response.speed_m_s,
            n=n, rms_measured=rm, rms_model=rms(fit.model[:, k]), rms_residual=rms(r[:, k]), noise=float(sigma[k]),
            peak_measured=float(np.max(np.abs(pp.y[mk, k]))) if n else float("nan"),
            peak_model=float(np.max(np.abs(fit.model[mk, k]))) if n else float("nan"),
            max_acc_measured=None if np.isnan(acc_meas[k]) else float(acc_meas[k]),
            max_acc_model=None if np.isnan(acc_mod[k]) else float(acc_mod[k]),
            windows=windows, bands=band_d))
    return out
