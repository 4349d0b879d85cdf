"""Reports of a diagnosis: ranking per round, verdict, ledger; text, JSON-able dict, Markdown."""

from __future__ import annotations

import json
from pathlib import Path

from ..compare import plots as pl
from ..compare.report import _clean
from ..compare.report import text_report as compare_text


def _fmt_params(c) -> str:
    if not c.params:
        return ""
    parts = []
    for k, v in c.params.items():
        s = c.sigma.get(k)
        parts.append(f"{k} = {v:.4g}" + (f" ± {s:.2g}" if s is not None and s == s and s != float("inf") else ""))
    return ", ".join(parts)


def round_text(rnd, number: int) -> str:
    lines = [f"round {number}: model error {rnd.comparison.error:.3g} × noise floor "
             f"({len(rnd.candidates)} candidates, {rnd.elapsed_s:.1f} s)",
             "  rank  effect                                       held-out error   gain      status",
             "  ----  -------------------------------------------  ---------------  --------  --------"]
    for i, c in enumerate(rnd.ranked, start=1):
        if c.gain is not None:
            lines.append(f"  {i:4d}  {c.effect.title[:43]:43s}  {c.held_before:6.3g} -> {c.held_after:<6.3g}  "
                         f"{c.gain:8.3g}  {c.status}")
            lines.append(f"        fitted: {_fmt_params(c)}")
            lines.append(f"        {c.reason}")
        else:
            lines.append(f"     -  {c.effect.title[:43]:43s}  {'':15s}  {'':8s}  {c.status}: {c.reason}")
        if c.screening is not None and c.screening.words:
            lines.append(f"        evidence ({c.screening.score:.2f}): {c.screening.words}")
    lines.append(f"  verdict: {rnd.verdict()}")
    return "\n".join(lines)


def text_report(diag, *, with_comparison: bool = True) -> str:
    """Readable report: first comparison, every round's ranking, ledger, verdict."""
    parts = []
    if with_comparison:
        parts += ["== comparison with the model as given ==", compare_text(diag.rounds[0].comparison), ""]
    parts.append(f"fitting passages {', '.join(diag.fit_passages)}; held-out {', '.join(diag.held_passages)}")
    for i, rnd in enumerate(diag.rounds, start=1):
        parts += ["", round_text(rnd, i)]
    parts += ["", "== ledger of model revisions ==", diag.ledger.table(), "",
              f"verdict: {diag.verdict()}", f"({diag.elapsed_s:.1f} s)"]
    return "\n".join(parts)


def diagnosis_dict(diag) -> dict:
    return _clean({
        "verdict": diag.verdict(),
        "found": diag.found,
        "fit_passages": diag.fit_passages,
        "held_out_passages": diag.held_passages,
        "rounds": [{"model": r.model.describe(), "error_to_noise": r.comparison.error, "verdict": r.verdict(),
                    "elapsed_s": r.elapsed_s, "evidence": r.evidence.to_dict(),
                    "candidates": [c.to_dict() for c in r.ranked]} for r in diag.rounds],
        "ledger": diag.ledger.to_dict(),
        "final_model": diag.model.describe(),
        "elapsed_s": diag.elapsed_s,
    })


def write_diagnosis_outputs(diag, out: str | Path, *, overwrite: bool = False, plots: bool = True) -> dict:
    """diagnose.json, ledger.json, report.md and plots (first and final comparison, ledger) in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = {"json": out / "diagnose.json", "ledger": out / "ledger.json", "report": out / "report.md"}
    for p in files.values():
        if p.exists() and not overwrite:
            raise FileExistsError(f"{p}: exists (use --overwrite)")
    files["json"].write_text(json.dumps(diagnosis_dict(diag), indent=1))
    diag.ledger.write(files["ledger"], overwrite=True)
    figs = {}
    if plots:
        first = diag.rounds[0].comparison
        final = diag.final_comparison
        worst = max(first.error_by("passage").items(), key=lambda kv: kv[1])[0]
        figs["first comparison: overlay of the worst passage"] = pl.overlay(first, worst, out / f"overlay_{worst}_rev0.png",
                                                                             overwrite=overwrite)
        figs["first comparison: spectra"] = pl.spectra(first, out / "spectra_rev0.png", overwrite=overwrite)
        figs["first comparison: error vs speed"] = pl.error_vs_speed(first, out / "error_vs_speed_rev0.png",
                                                                     overwrite=overwrite)
        figs["first comparison: error per sensor"] = pl.error_per_sensor(first, out / "error_per_sensor_rev0.png",
                                                                         overwrite=overwrite)
        if len(diag.ledger.revisions) > 1:
            n = len(diag.ledger.revisions) - 1
            figs[f"final model (revision {n}): overlay of the same passage"] = pl.overlay(
                final, worst, out / f"overlay_{worst}_rev{n}.png", overwrite=overwrite)
            figs[f"final model (revision {n}): spectra"] = pl.spectra(final, out / f"spectra_rev{n}.png",
                                                                      overwrite=overwrite)
        figs["error against revision"] = diag.ledger.plot(out / "ledger.png", overwrite=overwrite)
    md = ["# Diagnosis", "", f"**{diag.verdict()}**", "", "```", text_report(diag), "```", ""]
    for name, p in figs.items():
        md += [f"## {name}", "", f"![{name}]({Path(p).name})", ""]
    files["report"].write_text("\n".join(md))
    files.update(figs)
    return files
