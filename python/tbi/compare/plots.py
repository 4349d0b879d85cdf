"""Plots of a comparison and of a diagnosis (matplotlib figures made without pyplot; written as PNG files).

* :func:`overlay` — measured and model signals of one passage, per sensor, with the residual
  under each and the noise floor band; the time windows shaded.
* :func:`spectra` — pooled amplitude spectra of measured, model and residual, model modes marked.
* :func:`error_vs_speed` — error / noise floor per passage against speed, by train; resonance
  speeds of each train for f₁ marked.
* :func:`error_per_sensor` — error / noise floor per sensor (deck edges vs centre line).
* :func:`ledger_plot` — error / noise floor against model revision.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._plotting import pyplot_free as _pyplot
from .metrics import window_masks

WINDOW_COLOURS = {"entry": "#fde0c5", "on bridge": "#facba6", "exit": "#f8b58b", "free decay": "#e0f0e3"}


def _save(plt, fig, path: Path, rect=None) -> Path:
    """Lay out, write and close ``fig``; ``rect`` leaves room below the axes (tight_layout)."""
    fig.tight_layout(**({} if rect is None else {"rect": rect}))
    fig.savefig(path)
    plt.close(fig)
    return path


def _target(path, overwrite: bool) -> Path:
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path}: exists; pass overwrite=True to replace it")
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def overlay(cmp, passage_id: str, path: str | os.PathLike, *, overwrite: bool = False, title: str = "") -> Path:
    """Measured vs model (top of each pair) and residual with ±σ (bottom), per sensor."""
    path = _target(path, overwrite)
    plt = _pyplot()
    fit = next(f for f in cmp.fits if f.passage.id == passage_id)
    pp = fit.prepared
    t = pp.t
    k_n = len(pp.sensor_ids)
    fig, axes = plt.subplots(2 * k_n, 1, figsize=(10, 2.3 * k_n + 1), dpi=110, sharex=True,
                             gridspec_kw={"height_ratios": [2.2, 1] * k_n})
    wins = fit.response.windows
    sig = cmp.data.weights_sigma(pp)
    lo = fit.tau - cmp.data.processing.pre_entry_s
    for k, sid in enumerate(pp.sensor_ids):
        a, b = axes[2 * k], axes[2 * k + 1]
        for name, (w0, w1) in wins.items():
            for ax in (a, b):
                ax.axvspan(fit.tau + w0, fit.tau + w1, color=WINDOW_COLOURS[name], alpha=0.5, lw=0,
                           label=name if (k == 0 and ax is a) else None)
        m = fit.mask[:, k]
        a.plot(t, np.where(m, pp.y[:, k], np.nan), color="k", lw=0.8, label="measured" if k == 0 else None)
        a.plot(t, np.where(m, fit.model[:, k], np.nan), color="tab:orange", lw=0.8, alpha=0.85,
               label="model" if k == 0 else None)
        unit = "m/s²" if pp.quantities[k] == "acceleration" else ("m/s" if pp.quantities[k] == "velocity" else "m")
        a.set_ylabel(f"{sid} [{unit}]")
        b.plot(t, np.where(m, fit.residual[:, k], np.nan), color="tab:red", lw=0.7)
        b.axhspan(-sig[k], sig[k], color="0.6", alpha=0.5, lw=0)
        b.set_ylabel("residual")
        b.text(0.995, 0.92, f"error {np.sqrt(np.mean((fit.residual[m, k] / sig[k]) ** 2)):.3g}× noise",
               transform=b.transAxes, ha="right", va="top", fontsize=8)
    axes[-1].set_xlabel("time after the first sample [s]")
    axes[-1].set_xlim(lo - 0.2, t[-1])
    axes[0].legend(loc="upper right", fontsize=7, ncol=6)
    p = fit.passage
    fig.suptitle(title or f"{p.id}: {p.train.name} at {3.6 * fit.response.speed_m_s:.1f} km/h — band "
                          f"{pp.band[0]:g}–{pp.band[1]:g} Hz, grey: ±noise floor", fontsize=10)
    return _save(plt, fig, path)


def pooled_spectra(cmp, window: str | None = None):
    """(f, measured, model, residual) pooled amplitude spectra (rms over passages and sensors)."""
    fits = cmp.fits
    fs = fits[0].prepared.fs
    n = max(f.prepared.y.shape[0] for f in fits)
    nfft = int(2 ** np.ceil(np.log2(2 * n)))
    acc = {"measured": 0, "model": 0, "residual": 0}
    count = 0
    for fit in fits:
        sel = fit.mask.copy()
        if window:
            sel &= window_masks(fit, cmp.data.processing)[window][:, None]
        sig = cmp.data.weights_sigma(fit.prepared)[None, :]
        for key, x in (("measured", fit.prepared.y), ("model", fit.model), ("residual", fit.model - fit.prepared.y)):
            acc[key] = acc[key] + np.sum(np.abs(np.fft.rfft(np.where(sel, x / sig, 0.0), n=nfft, axis=0)) ** 2, axis=1)
        count += fit.model.shape[1]
    f = np.fft.rfftfreq(nfft, 1.0 / fs)
    return f, *(np.sqrt(acc[k] / count) for k in ("measured", "model", "residual"))


def spectra(cmp, path: str | os.PathLike, *, overwrite: bool = False, title: str = "") -> Path:
    """Pooled spectra (in noise-floor units) of measured, model and residual, model modes marked."""
    path = _target(path, overwrite)
    plt = _pyplot()
    f, ym, mm, rr = pooled_spectra(cmp)
    lo, hi = cmp.data.band
    sel = f <= 1.2 * hi
    fig, ax = plt.subplots(figsize=(10, 4.6), dpi=110)
    ax.semilogy(f[sel], ym[sel], "k", lw=0.9, label="measured")
    ax.semilogy(f[sel], mm[sel], color="tab:orange", lw=0.9, label="model")
    ax.semilogy(f[sel], rr[sel], color="tab:red", lw=1.1, label="residual")
    resp = cmp.fits[0].response
    top = ax.get_ylim()[1]
    for fr, lab in zip(resp.frequencies_hz, resp.mode_labels):
        if fr <= 1.2 * hi:
            ax.axvline(fr, color="tab:blue", lw=0.6, ls=":")
            ax.text(fr, top, lab, rotation=90, va="top", ha="right", fontsize=6, color="tab:blue")
    ax.axvline(hi, color="0.4", ls="--", lw=0.8)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("amplitude spectrum [noise-floor units]")
    ax.set_xlim(0, 1.2 * hi)
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title(title or f"pooled spectra of {len(cmp.fits)} passages (band top {hi:g} Hz dashed, model modes dotted)",
                 fontsize=10)
    return _save(plt, fig, path)


def error_vs_speed(cmp, path: str | os.PathLike, *, overwrite: bool = False, title: str = "") -> Path:
    """Error / noise floor per passage against speed, one marker per train; resonances marked."""
    path = _target(path, overwrite)
    plt = _pyplot()
    loc = cmp.localise()
    fig, ax = plt.subplots(figsize=(8.5, 4.6), dpi=110)
    trains = sorted({s["train"] for s in loc.speeds})
    markers = "osD^v<>p"
    for i, name in enumerate(trains):
        pts = [s for s in loc.speeds if s["train"] == name]
        ax.plot([s["speed_kmh"] for s in pts], [s["error_to_noise"] for s in pts], markers[i % len(markers)],
                label=name, ms=6)
        for v in loc.resonances.get(name, []):
            ax.axvline(v, color=f"C{i}", ls=":", lw=0.9)
    ax.axhline(1.0, color="0.4", ls="--", lw=0.8, label="noise floor")
    ax.set_yscale("log")
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("error / noise floor")
    ax.legend(fontsize=8)
    ax.set_title(title or "error per passage (dotted: resonance speeds v = f₁·λ of each train)", fontsize=10)
    return _save(plt, fig, path)


def error_per_sensor(cmp, path: str | os.PathLike, *, overwrite: bool = False, title: str = "") -> Path:
    """Bar chart of error / noise floor per sensor, coloured by deck edge / centre line."""
    path = _target(path, overwrite)
    plt = _pyplot()
    loc = cmp.localise()
    fig, ax = plt.subplots(figsize=(6.5, 4), dpi=110)
    names = [s["sensor"] for s in loc.sensors]
    vals = [s["error_to_noise"] for s in loc.sensors]
    colours = ["tab:purple" if s["group"] == "deck edge" else "tab:green" for s in loc.sensors]
    ax.bar(names, vals, color=colours)
    for i, s in enumerate(loc.sensors):
        ax.text(i, vals[i], f"x={s['x_m']:g}\ny={s['y_m']:g}", ha="center", va="bottom", fontsize=7)
    ax.axhline(1.0, color="0.4", ls="--", lw=0.8)
    ax.set_yscale("log")
    ax.set_ylabel("error / noise floor")
    ax.set_title(title or "error per sensor (purple: deck edge, green: centre line)", fontsize=10)
    return _save(plt, fig, path)


def ledger_plot(ledger, path: str | os.PathLike, *, overwrite: bool = False, title: str = "") -> Path:
    """Error / noise floor against revision, with what each revision added."""
    path = _target(path, overwrite)
    plt = _pyplot()
    revs = ledger.revisions
    fig, ax = plt.subplots(figsize=(8, 4.4), dpi=110)
    x = [r.number for r in revs]
    e = [r.error for r in revs]
    ax.plot(x, e, "o-", color="tab:blue", lw=1.5)
    for r in revs:  # the error next to each point; what changed in the key below the axes
        ax.annotate(f"{r.error:.3g}", (r.number, r.error), textcoords="offset points", xytext=(6, 5), fontsize=7)
    ax.axhline(1.0, color="0.4", ls="--", lw=0.8, label="noise floor")
    ax.axhline(1.5, color="0.6", ls=":", lw=0.8, label="1.5 × noise floor")
    ax.set_yscale("log")
    ax.set_xticks(x)
    ax.set_xlim(-0.3, max(x) + 0.5)
    key = "\n".join(f"{r.number}: {r.change if len(r.change) < 90 else r.change[:87] + '...'}" for r in revs)
    fig.text(0.02, 0.01, key, fontsize=7, va="bottom", ha="left", family="monospace")
    ax.set_xlabel("model revision")
    ax.set_ylabel("error / noise floor (all passages)")
    ax.legend(fontsize=8)
    ax.set_title(title or "error against model revision", fontsize=10)
    return _save(plt, fig, path, rect=(0, 0.035 * (len(revs) + 1), 1, 1))
