"""Where the model fails: time windows, frequency bands, sensors and speeds, in words and numbers.

* **Windows**: pooled error/noise and the share of the residual energy per window (before
  entry, entry, train on the bridge, exit, free decay) against the share of analysed time.
* **Bands**: pooled band NRMSE per octave band, and the peaks of the pooled residual spectrum,
  each with the nearest model mode — or flagged *unexplained* when no mode lies within
  max(5 %, 0.3 Hz).
* **Sensors**: error/noise per sensor, and deck edges (|y| ≥ 1 m) against the centre line.
* **Speeds**: error/noise per passage against speed; a passage is *near resonance* when the
  train's excitation spectrum G(λ) = |Σ P_k exp(−2πi x_k/λ)| / Σ P_k at the wavelength
  λ = v/f₁ is at least 0.5 of its maximum over λ ∈ [5, 40] m (regular axle groups resonate the
  first mode at v = f₁ d / j; seed 002 and EN 1991-2 6.4.4 describe the mechanism).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import numpy.typing as npt

from .evidence import Evidence, gather
from .metrics import WINDOW_NAMES, window_masks

#: Sensors at |y| ≥ this [m] count as deck-edge sensors.
EDGE_OFFSET_M = 1.0
#: G(v/f₁)/max G above this: the passage is near a resonance.
RESONANCE_LEVEL = 0.5
#: Wavelength range [m] of the train excitation spectrum.
WAVELENGTHS_M = (5.0, 40.0)


def excitation_spectrum(train, wavelengths_m: npt.ArrayLike) -> np.ndarray:
    """G(λ) = |Σ P_k exp(−2πi x_k/λ)| / Σ P_k of a train (axle positions x_k, loads P_k)."""
    x = np.asarray(train.axle_positions_m, float)
    p = np.asarray(train.axle_loads_n, float)
    phase = np.exp(-2j * np.pi * x[None, :] / np.asarray(wavelengths_m, float)[:, None])
    return np.abs(phase @ p) / p.sum()


def resonance_speeds_kmh(train, f1_hz: float, *, level: float = 0.8) -> list[float]:
    """Speeds [km/h] at which the train's excitation peaks (G ≥ level·max) hit f₁: v = f₁·λ_peak."""
    lam = np.linspace(*WAVELENGTHS_M, 2000)
    g = excitation_spectrum(train, lam)
    peaks = [i for i in range(1, lam.size - 1) if g[i] >= g[i - 1] and g[i] >= g[i + 1] and g[i] >= level * g.max()]
    return sorted(round(3.6 * f1_hz * lam[i], 1) for i in peaks)


@dataclass
class Localisation:
    """The numbers behind the words (see module docstring)."""

    windows: list = field(default_factory=list)
    bands: list = field(default_factory=list)
    peaks: list = field(default_factory=list)
    sensors: list = field(default_factory=list)
    sensor_groups: dict = field(default_factory=dict)
    speeds: list = field(default_factory=list)
    resonances: dict = field(default_factory=dict)
    words: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def localise(cmp, evidence: Callable[[Any], Evidence] = gather) -> Localisation:
    """The :class:`Localisation` of a :class:`tbi.compare.Comparison`.

    ``evidence`` computes the residual signatures (spectral peaks, torsion) that the words
    cite; the default is :func:`tbi.compare.evidence.gather`.
    """
    loc = Localisation()
    proc = cmp.data.processing
    fits = cmp.fits
    # ---- windows: error and energy share vs time share
    energy = {w: 0.0 for w in WINDOW_NAMES}
    count = {w: 0 for w in WINDOW_NAMES}
    total_e = total_n = 0.0
    for fit in fits:
        sig = cmp.data.weights_sigma(fit.prepared)
        r2 = (fit.residual / sig[None, :]) ** 2
        for w, m in window_masks(fit, proc).items():
            sel = fit.mask & m[:, None]
            energy[w] += float(r2[sel].sum())
            count[w] += int(sel.sum())
        total_e += float(r2[fit.mask].sum())
        total_n += int(fit.mask.sum())
    for w in WINDOW_NAMES:
        if count[w]:
            loc.windows.append({"window": w, "error_to_noise": float(np.sqrt(energy[w] / count[w])),
                                "energy_share": energy[w] / total_e if total_e else 0.0,
                                "time_share": count[w] / total_n})
    worst = max(loc.windows, key=lambda d: d["error_to_noise"])
    loc.words.append(f"time: the error is largest {_window_phrase(worst['window'])} — {worst['error_to_noise']:.3g}× the "
                     f"noise floor, {100 * worst['energy_share']:.0f} % of the residual energy in "
                     f"{100 * worst['time_share']:.0f} % of the analysed time")

    # ---- bands (pooled band NRMSE from the channel metrics)
    num: dict = {}
    for m in cmp.metrics:
        for b, v in m.bands.items():
            if np.isfinite(v["nrmse"]):
                d = num.setdefault(b, [0.0, 0.0, 0.0])
                ey = (m.rms_measured / m.noise) ** 2  # weight every channel in noise units
                d[0] += v["nrmse"] ** 2 * ey
                d[1] += ey
                d[2] += v["residual_energy_share"] * (m.rms_residual / m.noise) ** 2
    e_tot = sum(d[2] for d in num.values()) or 1.0
    for b, (a, w, e) in sorted(num.items(), key=lambda kv: float(kv[0].split("-")[0])):
        loc.bands.append({"band": b, "nrmse": float(np.sqrt(a / w)) if w else float("nan"), "residual_share": e / e_tot})
    if loc.bands:
        wb = max(loc.bands, key=lambda d: d["residual_share"])
        loc.words.append(f"frequency: {100 * wb['residual_share']:.0f} % of the residual lies in {wb['band']} "
                         f"(band NRMSE {100 * wb['nrmse']:.3g} %)")
    ev = evidence(cmp)
    loc.peaks = ev.residual_peaks
    for p in ev.residual_peaks[:4]:
        if p["explained"]:
            loc.words.append(f"  residual peak at {p['frequency_hz']:.3g} Hz, at the model mode {p['nearest_mode']}")
        else:
            nearest = f" (nearest model mode {p['nearest_mode']})" if p["nearest_mode"] else ""
            loc.words.append(f"  unexplained residual peak at {p['frequency_hz']:.3g} Hz: no model mode within "
                             f"5 %{nearest}")
    for pr in ev.peak_ratios[:4]:
        if abs(pr["ratio"] - 1) > 0.005:
            loc.words.append(f"  measured peak at {pr['measured_hz']:.4g} Hz vs model mode {pr['model_hz']:.4g} Hz "
                             f"({100 * (pr['ratio'] - 1):+.2g} %)")

    # ---- sensors
    per_sensor = cmp.error_by("sensor")
    sensors = {s.id: s for f in fits for s in f.passage.sensors}
    for sid, e in per_sensor.items():
        s = sensors[sid]
        loc.sensors.append({"sensor": sid, "x_m": s.x_m, "y_m": s.y_m, "error_to_noise": e,
                            "group": _group(s)})
    groups: dict = {}
    for m in cmp.metrics:
        g = _group(sensors[m.sensor])
        d = groups.setdefault(g, [0.0, 0])
        d[0] += m.error_to_noise**2 * m.n
        d[1] += m.n
    loc.sensor_groups = {g: float(np.sqrt(a / n)) for g, (a, n) in groups.items() if n}
    ws = max(loc.sensors, key=lambda d: d["error_to_noise"])
    at = "on the train" if ws["group"] == "vehicle" else f"x = {ws['x_m']:g} m"
    phrase = f"sensors: worst {ws['sensor']} ({ws['group']}, {at}) at {ws['error_to_noise']:.3g}× noise"
    if {"deck edge", "centre line"} <= set(loc.sensor_groups):
        phrase += (f"; deck edges {loc.sensor_groups['deck edge']:.3g}× vs centre line "
                   f"{loc.sensor_groups['centre line']:.3g}×")
    if ev.edge_antisymmetry is not None and ev.edge_antisymmetry > 0.7:
        phrase += f"; the edge residuals are {100 * ev.edge_antisymmetry:.0f} % antisymmetric (torsion)"
    loc.words.append(phrase)

    # ---- speeds and resonance
    f1 = float(np.min(fits[0].response.frequencies_hz))
    lam = np.linspace(*WAVELENGTHS_M, 1000)
    per_passage = cmp.error_by("passage")
    trains_seen: dict[str, Any] = {}
    for fit in fits:
        p = fit.passage
        train = cmp.model.train_for(p)
        spectrum = excitation_spectrum(train, lam)
        v = fit.response.speed_m_s
        level = float(excitation_spectrum(train, [v / f1])[0] / spectrum.max())
        loc.speeds.append({"passage": p.id, "train": p.train.name, "speed_kmh": 3.6 * v,
                           "error_to_noise": per_passage.get(p.id), "excitation_level": level,
                           "near_resonance": level >= RESONANCE_LEVEL})
        trains_seen[p.train.name] = train
    loc.resonances = {name: resonance_speeds_kmh(t, f1) for name, t in trains_seen.items()}
    near = [s["error_to_noise"] for s in loc.speeds if s["near_resonance"] and s["error_to_noise"] is not None]
    away = [s["error_to_noise"] for s in loc.speeds if not s["near_resonance"] and s["error_to_noise"] is not None]
    if near and away:
        loc.words.append(f"speeds: near resonance (f₁ = {f1:.3g} Hz) the error is {np.sqrt(np.mean(np.square(near))):.3g}× "
                         f"noise, away from it {np.sqrt(np.mean(np.square(away))):.3g}×")
    sp = sorted(loc.speeds, key=lambda s: s["speed_kmh"])
    e = np.array([s["error_to_noise"] for s in sp], float)
    if e.size >= 3:
        slope = np.polyfit([s["speed_kmh"] / 100 for s in sp], e, 1)[0]
        worst = max(sp, key=lambda s: s["error_to_noise"])
        loc.words.append(f"  worst passage {worst['passage']} ({worst['train']}, {worst['speed_kmh']:.0f} km/h) "
                         f"{worst['error_to_noise']:.3g}× noise; trend {slope:+.2g}× per 100 km/h")
    return loc


def _group(sensor) -> str:
    """"vehicle" for a sensor on the train, else "deck edge" or "centre line" by its offset."""
    if getattr(sensor, "on_vehicle", False):
        return "vehicle"
    return "deck edge" if abs(sensor.y_m) >= EDGE_OFFSET_M else "centre line"


def where_it_fails(loc: Localisation) -> str:
    """One line: the sensors, band, time window and speeds holding most of the residual."""
    parts = []
    worst = sorted(loc.sensors, key=lambda d: -d["error_to_noise"])[:3]
    if worst:
        parts.append("sensors " + ", ".join(f"{d['sensor']} ({d['error_to_noise']:.3g}×)" for d in worst))
    if loc.bands:
        wb = max(loc.bands, key=lambda d: d["residual_share"])
        parts.append(f"band {wb['band']} ({100 * wb['residual_share']:.0f} % of the residual)")
    if loc.windows:
        ww = max(loc.windows, key=lambda d: d["error_to_noise"])
        parts.append(f"{_window_phrase(ww['window'])} ({ww['error_to_noise']:.3g}×)")
    speeds = [s for s in loc.speeds if s["error_to_noise"] is not None]
    if speeds:
        ws = max(speeds, key=lambda s: s["error_to_noise"])
        parts.append(f"worst at {ws['speed_kmh']:.0f} km/h ({ws['train']}, {ws['error_to_noise']:.3g}×"
                     + (", near resonance)" if ws["near_resonance"] else ")"))
    return "; ".join(parts)


def _window_phrase(w: str) -> str:
    return {"before entry": "before the train arrives", "entry": "while the train enters",
            "on bridge": "while the train is on the bridge", "exit": "while the train leaves",
            "free decay": "in the free decay after the train"}[w]
