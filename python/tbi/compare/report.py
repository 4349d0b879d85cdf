"""Reports of a comparison: text for the terminal, a JSON-able dict, Markdown with plots."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from . import plots as pl


def _clean(x):
    """JSON-safe copy: numpy scalars to Python, NaN/inf to None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    return x


def comparison_dict(cmp) -> dict:
    """Everything of a comparison as JSON-serialisable data."""
    loc = cmp.localise()
    d = {
        "model": cmp.model.describe(),
        "band_hz": list(cmp.data.band),
        "noise_floor": cmp.data.sigma,
        "noise_floor_method": cmp.data.sigma_method,
        "noise_floor_source": cmp.data.sigma_source,
        "warnings": cmp.warnings,
        "error_to_noise": cmp.error,
        "nrmse": cmp.nrmse,
        "error_by_sensor": cmp.error_by("sensor"),
        "error_by_window": cmp.error_by("window"),
        "error_vs_speed": [{"passage": p, "speed_kmh": v, "error_to_noise": e} for p, v, e in cmp.error_vs_speed()],
        "alignment": cmp.alignment,
        "excluded": cmp.data.excluded,
        "gaps": [{"passage": p.id, "sensor": g.sensor, "start_s": g.start_s, "stop_s": g.stop_s,
                  "n_samples": g.n_samples} for p in cmp.data.passages for g in p.gaps],
        "metrics": [m.to_dict() for m in cmp.metrics],
        "localisation": loc.to_dict(),
        "elapsed_s": cmp.elapsed_s,
    }
    return _clean(d)


def text_report(cmp) -> str:
    """Readable report: overall error, per sensor and passage, alignment, where it fails."""
    lo, hi = cmp.data.band
    lines = [cmp.model.describe(),
             f"{len(cmp.fits)} passages, band {lo:g}-{hi:g} Hz; noise floor "
             + ", ".join(f"{s} {v:.3g} ({cmp.data.sigma_source.get(s, 'estimated')})"
                         for s, v in cmp.data.sigma.items()),
             f"error: {cmp.error:.3g} × noise floor, NRMSE {100 * cmp.nrmse:.3g} %"]
    lines += [f"warning: {w}" for w in cmp.warnings]
    lines.append("")
    lines.append("passage  train          speed km/h  entry offset ms  speed factor  error/noise  worst sensor")
    per: dict[str, list] = {}
    for m in cmp.metrics:
        per.setdefault(m.passage, []).append(m)
    errs = cmp.error_by("passage")
    trains = {p.id: p.train.name for p in cmp.data.passages}
    for a in cmp.alignment:
        ms = per[a["passage"]]
        worst = max(ms, key=lambda m: m.error_to_noise)
        lines.append(f"{a['passage']:8s} {trains[a['passage']]:14s} {a['speed_kmh_fitted']:10.1f}  {1e3 * a['offset_s']:+15.2f}  {a['speed_factor']:12.4f}"
                     f"  {errs[a['passage']]:11.3g}  {worst.sensor} ({worst.error_to_noise:.3g})")
    lines.append("")
    lines.append("sensor  error/noise  NRMSE     peak err   max-acc err (EN 1990 check)")
    for sid, e in cmp.error_by("sensor").items():
        ms = [m for m in cmp.metrics if m.sensor == sid]
        nr = np.sqrt(np.mean([m.nrmse**2 for m in ms]))
        pe = np.mean([m.peak_error for m in ms])
        me = [m.max_acc_error for m in ms if m.max_acc_error is not None]
        lines.append(f"{sid:7s} {e:11.3g}  {100 * nr:6.3g} %  {100 * pe:+7.2g} %  "
                     + (f"{100 * np.mean(me):+7.2g} % (mean), {100 * np.max(np.abs(me)):.2g} % (worst)" if me else "-"))
    lines.append("")
    lines.append("window        error/noise")
    for w, e in cmp.error_by("window").items():
        lines.append(f"{w:13s} {e:11.3g}")
    if cmp.data.excluded:
        lines.append("")
        for pid, ex in cmp.data.excluded.items():
            for sid, why in ex.items():
                lines.append(f"not compared: {pid} {sid}: {why}")
    gaps = [(p.id, g) for p in cmp.data.passages for g in p.gaps]
    if gaps:
        lines.append("")
        lines += [f"gap: {pid} {g}" for pid, g in gaps]
    lines += ["", "where the model fails:"] + [f"  {w}" for w in cmp.localise().words]
    return "\n".join(lines)


def write_compare_outputs(cmp, out: str | Path, *, overwrite: bool = False, plots: bool = True,
                          max_overlays: int = 2) -> dict:
    """compare.json, report.md and the plots in ``out``; returns {name: path}."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = {"json": out / "compare.json", "report": out / "report.md"}
    for p in files.values():
        if p.exists() and not overwrite:
            raise FileExistsError(f"{p}: exists (use --overwrite)")
    files["json"].write_text(json.dumps(comparison_dict(cmp), indent=1))
    figures = {}
    if plots:
        worst = sorted(cmp.error_by("passage").items(), key=lambda kv: -kv[1])[:max_overlays]
        for pid, _ in worst:
            figures[f"overlay {pid}"] = pl.overlay(cmp, pid, out / f"overlay_{pid}.png", overwrite=overwrite)
        figures["spectra"] = pl.spectra(cmp, out / "spectra.png", overwrite=overwrite)
        figures["error vs speed"] = pl.error_vs_speed(cmp, out / "error_vs_speed.png", overwrite=overwrite)
        figures["error per sensor"] = pl.error_per_sensor(cmp, out / "error_per_sensor.png", overwrite=overwrite)
    md = ["# Model vs measurement", "", "```", text_report(cmp), "```", ""]
    for name, p in figures.items():
        md += [f"## {name}", "", f"![{name}]({Path(p).name})", ""]
    files["report"].write_text("\n".join(md))
    files.update(figures)
    return files
