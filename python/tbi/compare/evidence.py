"""Signatures of a residual, read from a comparison, for screening the candidate effects.

Every number here is computed from the aligned, filtered measured and model signals of a
:class:`tbi.compare.Comparison`; the effects' :meth:`~tbi.model.Effect.screen` methods turn
them into words and a match score. Spectra are pooled (summed power) over passages and sensors.

* ``peak_ratios``: for each excited model mode in the band, the measured free-decay spectral peak
  within ±15 % of it (parabolic interpolation on the log spectrum) and the ratio measured/model;
* ``decay``: damping of the dominant free-decay mode from the slope of the log Hilbert envelope
  (ζ = −slope / 2πf), measured vs model (median over channels well above the noise);
* ``amplitude_ratio``: least-squares factor measured ≈ a·model over all data;
* ``sensor_gains`` and ``sensor_lags``: the same factor per sensor, and the extra delay per
  sensor (one Gauss–Newton step, relative to the first sensor);
* ``edge_antisymmetry``: for sensor pairs at the same x on opposite deck edges, the share of the
  residual energy in their difference (0.5 = unrelated, 1 = pure torsion);
* ``residual_peaks``: peaks of the residual spectrum, each with the nearest model mode;
* ``split_peaks``: two measured peaks around one repeated model frequency (identical spans);
* ``high_band_ratio``: measured/model energy in the top octave of the band, and its trend with speed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal as sg

from .metrics import window_masks

#: A measured peak counts as "near" a model mode within this relative distance.
PEAK_SEARCH = 0.15
#: Model frequencies closer than this (relative) are one repeated frequency.
REPEATED = 0.005


@dataclass
class Evidence:
    """Residual signatures of one comparison (see module docstring)."""

    fs_hz: float
    band: tuple
    model_modes: list = field(default_factory=list)  # (frequency_hz, label)
    peak_ratios: list = field(default_factory=list)
    decay: dict | None = None
    amplitude_ratio: float | None = None
    sensor_gains: dict = field(default_factory=dict)
    sensor_lags: dict = field(default_factory=dict)
    edge_antisymmetry: float | None = None
    residual_peaks: list = field(default_factory=list)
    split_peaks: list = field(default_factory=list)
    high_band_ratio: tuple | None = None
    error_by_window: dict = field(default_factory=dict)
    error_by_sensor: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def _pooled_spectrum(fits, which: str, window: str | None, processing, nfft: int):
    """Summed power spectrum; each channel's analysed stretch tapered (Hann) against leakage."""
    fs = fits[0].prepared.fs
    total = np.zeros(nfft // 2 + 1)
    for fit in fits:
        sel = fit.mask.copy()
        if window is not None:
            sel &= window_masks(fit, processing)[window][:, None]
        x = {"measured": fit.prepared.y, "model": fit.model, "residual": fit.model - fit.prepared.y}[which]
        x = np.where(sel, x, 0.0)
        rows = np.flatnonzero(sel.any(axis=1))
        if rows.size < 4:
            continue
        taper = np.zeros(x.shape[0])
        taper[rows[0]:rows[-1] + 1] = np.hanning(rows[-1] + 1 - rows[0])
        total += np.sum(np.abs(np.fft.rfft(x * taper[:, None], n=nfft, axis=0)) ** 2, axis=1)
    return np.fft.rfftfreq(nfft, 1.0 / fs), total


def _peak_near(f, p, f0, rel):
    sel = np.flatnonzero((f >= f0 * (1 - rel)) & (f <= f0 * (1 + rel)))
    if sel.size < 3:
        return None
    i = sel[np.argmax(p[sel])]
    if i in (sel[0], sel[-1]):
        return None  # no local maximum inside the search range
    a, b, c = np.log(p[i - 1:i + 2] + 1e-300)
    den = a - 2 * b + c
    d = 0.5 * (a - c) / den if den < 0 else 0.0
    return float(f[i] + d * (f[1] - f[0])), float(p[i])


def _decay_rate(x: np.ndarray, fs: float, f0: float, noise: float) -> float | None:
    """ζ of the component at ``f0`` from its Hilbert envelope; None if too weak or too short."""
    if x.size < int(1.0 * fs):
        return None
    sos = sg.butter(2, [0.8 * f0, 1.2 * f0], btype="band", fs=fs, output="sos")
    env = np.abs(sg.hilbert(sg.sosfiltfilt(sos, x)))
    skip = int(0.15 * fs)
    env = env[skip:-skip] if env.size > 3 * skip else env
    ok = env > 10 * noise
    if ok.sum() < int(0.5 * fs):
        return None
    t = np.arange(env.size)[ok] / fs
    slope = np.polyfit(t, np.log(env[ok]), 1)[0]
    return float(-slope / (2 * np.pi * f0))


def gather(cmp) -> Evidence:
    """The :class:`Evidence` of a comparison."""
    fits = cmp.fits
    data = cmp.data
    proc = data.processing
    fs = fits[0].prepared.fs
    lo, hi = data.band
    n = max(f.prepared.y.shape[0] for f in fits)
    nfft = int(2 ** np.ceil(np.log2(4 * n)))
    ev = Evidence(fs_hz=fs, band=(lo, hi))
    ev.error_by_window = cmp.error_by("window")
    ev.error_by_sensor = cmp.error_by("sensor")
    resp = fits[0].response
    modes = [(float(f), lab) for f, lab in zip(resp.frequencies_hz, resp.mode_labels) if f <= hi]
    ev.model_modes = modes

    # Peaks: free decay when there is enough of it, else the whole analysed window.
    window = "free decay" if np.mean([f.response.windows["free decay"][1] - f.response.windows["free decay"][0]
                                      for f in fits]) > 1.0 else None
    f, pm = _pooled_spectrum(fits, "measured", window, proc, nfft)
    _, ps = _pooled_spectrum(fits, "model", window, proc, nfft)
    distinct: list[tuple[float, str]] = []
    for fm, lab in modes:
        if distinct and abs(fm / distinct[-1][0] - 1) < REPEATED:
            continue
        distinct.append((fm, lab))
    floor = np.median(ps[(f > lo) & (f < hi)]) if np.any((f > lo) & (f < hi)) else 0.0
    for fm, lab in distinct:
        model_peak = _peak_near(f, ps, fm, 0.03)
        if model_peak is None or model_peak[1] < 30 * floor:
            continue  # not excited in the model
        meas = _peak_near(f, pm, fm, PEAK_SEARCH)
        if meas is None:
            continue
        ev.peak_ratios.append({"mode": lab, "model_hz": model_peak[0], "measured_hz": meas[0],
                               "ratio": meas[0] / model_peak[0]})
        # Split peak: two local maxima around a repeated model frequency.
        if sum(abs(m[0] / fm - 1) < REPEATED for m in modes) > 1:
            sel = (f >= fm * (1 - PEAK_SEARCH)) & (f <= fm * (1 + 2 * PEAK_SEARCH))
            idx, props = sg.find_peaks(pm[sel], prominence=0.1 * pm[sel].max())
            if idx.size >= 2:
                top = np.sort(f[sel][idx[np.argsort(props["prominences"])[-2:]]])
                if top[1] / top[0] - 1 > 0.02:
                    ev.split_peaks.append((float(top[0]), float(top[1]), fm))

    # Damping of the dominant free-decay component.
    if window == "free decay" and ev.peak_ratios:
        dom = max(ev.peak_ratios, key=lambda p: pm[np.argmin(np.abs(f - p["measured_hz"]))])
        zm, zs = [], []
        for fit in fits:
            w = window_masks(fit, proc)["free decay"]
            for k in range(fit.model.shape[1]):
                sel = w & fit.mask[:, k]
                noise = fit.prepared.noise_rms[k] if np.isfinite(fit.prepared.noise_rms[k]) else 0.0
                a = _decay_rate(fit.prepared.y[sel, k], fs, dom["measured_hz"], noise)
                b = _decay_rate(fit.model[sel, k], fs, dom["model_hz"], noise)
                if a is not None and b is not None:
                    zm.append(a)
                    zs.append(b)
        if zm:
            ev.decay = {"frequency_hz": dom["measured_hz"], "measured": float(np.median(zm)),
                        "model": float(np.median(zs)), "n_channels": len(zm)}

    # Amplitude and per-sensor gain / lag.
    num = den = 0.0
    per: dict = {}
    for fit in fits:
        y = np.where(fit.mask, fit.prepared.y, 0.0)
        m = np.where(fit.mask, fit.model, 0.0)
        dm = np.where(fit.mask, np.gradient(fit.model, 1.0 / fs, axis=0), 0.0)
        r = m - y
        for k, sid in enumerate(fit.prepared.sensor_ids):
            g = per.setdefault(sid, [0.0, 0.0, 0.0, 0.0])
            g[0] += float(y[:, k] @ m[:, k])
            g[1] += float(m[:, k] @ m[:, k])
            g[2] += float(r[:, k] @ dm[:, k])
            g[3] += float(dm[:, k] @ dm[:, k])
        num += float(np.sum(y * m))
        den += float(np.sum(m * m))
    if den > 0:
        ev.amplitude_ratio = num / den
    ev.sensor_gains = {s: g[0] / g[1] for s, g in per.items() if g[1] > 0}
    lags = {s: g[2] / g[3] for s, g in per.items() if g[3] > 0}
    if lags:
        ref = next(iter(lags.values()))
        ev.sensor_lags = {s: v - ref for s, v in lags.items()}

    # Opposite deck edges at the same section.
    sensors = {s.id: s for fit in fits for s in fit.passage.sensors}
    ids = list(dict.fromkeys(s for fit in fits for s in fit.prepared.sensor_ids))
    pairs = [(a, b) for i, a in enumerate(ids) for b in ids[i + 1:]
             if not (sensors[a].on_vehicle or sensors[b].on_vehicle)
             and abs(sensors[a].x_m - sensors[b].x_m) < 0.5 and sensors[a].y_m * sensors[b].y_m < 0
             and min(abs(sensors[a].y_m), abs(sensors[b].y_m)) > 1.0]
    if pairs:
        diff = summ = 0.0
        for fit in fits:
            r = fit.model - fit.prepared.y
            for a, b in pairs:
                if a in fit.prepared.sensor_ids and b in fit.prepared.sensor_ids:
                    ka, kb = fit.prepared.sensor_ids.index(a), fit.prepared.sensor_ids.index(b)
                    sel = fit.mask[:, ka] & fit.mask[:, kb]
                    diff += float(np.sum((r[sel, ka] - r[sel, kb]) ** 2))
                    summ += float(np.sum((r[sel, ka] + r[sel, kb]) ** 2))
        if diff + summ > 0:
            ev.edge_antisymmetry = diff / (diff + summ)

    # Peaks of the residual spectrum over the whole analysed window.
    f2, pr = _pooled_spectrum(fits, "residual", None, proc, nfft)
    inband = (f2 > max(lo, 0.5)) & (f2 < hi)
    if inband.any():
        level = np.median(pr[inband])
        # Peaks at least 1 Hz apart, 4× the median level and 5 % of the largest one (no side lobes).
        idx, props = sg.find_peaks(pr * inband, prominence=4 * level, distance=max(1, int(1.0 / (f2[1] - f2[0]))))
        idx = idx[pr[idx] >= 0.05 * pr[idx].max()] if idx.size else idx
        order = np.argsort(pr[idx])[::-1][:6]
        for i in idx[order]:
            fr = float(f2[i])
            near = min(modes, key=lambda m: abs(m[0] - fr)) if modes else None
            explained = near is not None and abs(near[0] - fr) <= max(0.05 * fr, 0.3)
            ev.residual_peaks.append({"frequency_hz": fr, "level": float(pr[i] / level),
                                      "nearest_mode": near[1] if near else "", "nearest_hz": near[0] if near else None,
                                      "explained": bool(explained)})

    # Top octave of the band vs speed.
    bands = sorted({b for m in cmp.metrics for b in m.bands}, key=lambda s: float(s.split("-")[0]))
    if bands:
        top = bands[-1]
        ratios, speeds = [], []
        for m in cmp.metrics:
            v = m.bands.get(top, {}).get("energy_ratio_model_measured")
            if v and np.isfinite(v) and v > 0:
                ratios.append(1.0 / v)
                speeds.append(m.speed_kmh)
        if ratios:
            mean_ratio = float(np.exp(np.mean(np.log(ratios))))
            slope = float(np.polyfit(np.asarray(speeds) / 100.0, np.log(ratios), 1)[0]) if len(set(speeds)) > 2 else None
            ev.high_band_ratio = (mean_ratio, slope)
    return ev
