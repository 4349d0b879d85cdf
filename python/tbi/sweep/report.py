"""The results of a finished sweep on disk: tables, verdicts per bridge, plots and a report.

Files in the results folder (besides ``manifest.json`` and ``records.sqlite``, see store.py):

- ``max_response.csv`` — one row per bridge, train and speed: max deck acceleration and its
  point, max displacement, DAF.
- ``peaks_<bridge>.npz`` — the arrays [train, speed, point] (and [.., realisation, ..]).
- ``points_<bridge>.csv`` — one row per output point: its max acceleration and displacement over
  every run, and the train and speed of each.
- ``verdicts.csv`` / ``verdicts.json`` — one row per bridge: EN 1990 A2 verdict, governing
  train, speed and point, utilisation, highest passing V_lim (the inventory table).
- ``summary.json`` — everything above per bridge plus resonance speeds, warnings, run counts.
- ``plots/<bridge>_speed.png``, ``plots/<bridge>_vlim.png`` — envelopes against speed and V_lim.
- ``report.md`` — a short Markdown report of all of it.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import warnings
from pathlib import Path

import numpy as np

from .. import codes
from ..errors import TbiWarning
from .result import realisation_statistics
from .store import write_atomic

log = logging.getLogger(__name__)

#: Resonance orders j overlaid on the plots (v = f·d/j).
RESONANCE_ORDERS = (1, 2, 3, 4)


def resonances(sweep, plan_job) -> list[codes.Resonance]:
    """Predicted resonance speeds v = f_i·D/j [km/h] of the first two modes (i = 1, 2) and the
    orders :data:`RESONANCE_ORDERS` for the train that governs the check, D its coach length
    (HSLM-A trains; others have no single D)."""
    gov = sweep.governing()["train"]
    spec = next(t for t in plan_job.trains if t.name == gov)
    d = spec.coach_length_m()
    if d is None:
        return []
    return codes.resonances(sweep.meta["frequencies_hz"], d, modes=(1, 2), orders=RESONANCE_ORDERS, train=gov)


def resonance_table(found: list[codes.Resonance]) -> dict[str, list[float]]:
    """The resonance speeds [km/h] by family, ``"f2·D/j (HSLM-A8)"``, in the order j."""
    table: dict[str, list[float]] = {}
    for r in found:
        table.setdefault(f"f{r.mode}·D/j ({r.train})", []).append(r.speed_kmh)
    return table


def _csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return buf.getvalue()


def verdict_row(name: str, sweep, check: dict) -> dict:
    g = check["governing"]
    daf = sweep.daf()
    row = {"bridge": name, "verdict": check["verdict"], "limit_m_s2": check["limit_m_s2"],
           "max_acceleration_m_s2": g["max_acceleration_m_s2"], "utilisation": check["utilisation"],
           "governing_train": g["train"], "governing_speed_kmh": g["speed_kmh"], "governing_point": g["point"],
           "max_passing_vlim_kmh": check["max_passing_vlim_kmh"],
           "max_displacement_m": float(sweep.max_displacement.max()),
           "max_daf": float(daf.max()) if daf is not None else None,
           "f1_hz": float(sweep.meta["frequencies_hz"][0]), "n_modes": sweep.meta["n_modes"]}
    comfort, unloading = check.get("comfort"), check.get("wheel_unloading")
    if comfort is not None:
        cg = comfort["governing"]
        row.update(comfort_verdict=comfort["verdict"], comfort_required=comfort["required_level"],
                   comfort_level=comfort["level"], max_car_body_acceleration_m_s2=cg["max_car_body_acceleration_m_s2"],
                   comfort_train=cg["train"], comfort_speed_kmh=cg["speed_kmh"],
                   comfort_max_passing_vlim_kmh=comfort["max_passing_vlim_kmh"])
    if unloading is not None:
        row.update(max_wheel_unloading=unloading["max_wheel_unloading"], unloading_train=unloading["train"],
                   unloading_speed_kmh=unloading["speed_kmh"], unloading_grade=unloading["grade"])
    return row


STATISTIC_NAMES = ("mean", "std", "q95", "max")


def statistics_rows(sweep) -> list[dict]:
    """One row per train, speed and output point: mean, std (ddof = 0), 95 % quantile and max
    over the irregularity realisations of max |a| [m/s²] and max |w| [m] (empty without
    realisations)."""
    stats = sweep.statistics()
    if stats is None:
        return []
    a, d = stats["max_acceleration"], stats["max_displacement"]
    rows = []
    for i, t in enumerate(sweep.train_names):
        for j, v in enumerate(sweep.speeds_kmh):
            for k, label in enumerate(sweep.labels):
                row = {"train": t, "speed_kmh": float(v), "point": label}
                row.update({f"acc_{s}_m_s2": float(a[s][i, j, k]) for s in STATISTIC_NAMES})
                row.update({f"disp_{s}_m": float(d[s][i, j, k]) for s in STATISTIC_NAMES})
                rows.append(row)
    return rows


def point_rows(sweep) -> list[dict]:
    """Per output point: the largest acceleration and displacement over all runs, and where."""
    rows = []
    n_v = len(sweep.speeds_kmh)
    for k, label in enumerate(sweep.labels):
        ia, ja = divmod(int(np.argmax(sweep.max_acceleration[:, :, k])), n_v)
        idd, jd = divmod(int(np.argmax(sweep.max_displacement[:, :, k])), n_v)
        where = {} if sweep.point_xy_m is None else {"x_m": float(sweep.point_xy_m[k, 0]),
                                                     "y_m": float(sweep.point_xy_m[k, 1])}
        rows.append({"point": label, **where, "max_acceleration_m_s2": float(sweep.max_acceleration[ia, ja, k]),
                     "acc_train": sweep.train_names[ia], "acc_speed_kmh": float(sweep.speeds_kmh[ja]),
                     "max_displacement_m": float(sweep.max_displacement[idd, jd, k]),
                     "disp_train": sweep.train_names[idd], "disp_speed_kmh": float(sweep.speeds_kmh[jd])})
    return rows


def write_reports(outcome, plan) -> dict[str, Path]:
    """Write every results file of a finished sweep; returns them by name. The tables,
    verdicts, summary and report are written first; then the plots, skipped with one
    :class:`~tbi.errors.TbiWarning` when matplotlib is not installed."""
    from .._plotting import INSTALL_HINT, matplotlib_available

    cfg, out = outcome.config, outcome.out
    limit = cfg.limit()
    files: dict[str, Path] = {}
    plotting = matplotlib_available()
    rows, verdicts, per_bridge = [], [], {}
    plot_jobs = []
    for name, sweep in outcome.results.items():
        check = outcome.checks[name]
        for r in sweep.table():
            rows.append({"bridge": name, **r})
        verdicts.append(verdict_row(name, sweep, check))
        res = resonances(sweep, plan.jobs[name])
        arrays = {"speeds_kmh": sweep.speeds_kmh, "train_names": np.array(sweep.train_names),
                  "labels": np.array(sweep.labels), "max_acceleration_m_s2": sweep.max_acceleration,
                  "max_displacement_m": sweep.max_displacement, "static_displacement_m": sweep.static_displacement}
        if sweep.realisations is not None:
            arrays.update({f"realisations_{k}": v for k, v in sweep.realisations.items()})
        files[f"points {name}"] = out / f"points_{name}.csv"
        write_atomic(files[f"points {name}"], _csv(point_rows(sweep)))
        stat_rows = statistics_rows(sweep)
        if stat_rows:
            files[f"statistics {name}"] = out / f"statistics_{name}.csv"
            write_atomic(files[f"statistics {name}"], _csv(stat_rows))
            for q, samples in sweep.realisations.items():
                for s, v in realisation_statistics(samples).items():
                    arrays[f"{s}_{q}"] = v
        if sweep.vehicle is not None:
            arrays.update({f"{k}_{sweep.meta['statistic']}": v for k, v in sweep.vehicle.items()})
        files[f"peaks {name}"] = out / f"peaks_{name}.npz"
        np.savez_compressed(files[f"peaks {name}"], **arrays)
        title = f"{cfg.title} — {name}"
        if sweep.realisations is not None:
            # The envelopes are of the check's statistic over the realisations: say which.
            title += f" ({cfg.statistic} of {sweep.meta['realisations']} irregularity realisations)"
        plot_jobs.append((name, sweep, title, res))
        daf = sweep.daf()
        per_bridge[name] = {
            "check": {"track": cfg.track_type, "statistic": cfg.statistic, **check},
            "resonance_speeds_kmh": resonance_table(res),
            "envelope": {"speed_kmh": sweep.speeds_kmh.tolist(),
                         "max_acceleration_m_s2": sweep.envelope_acceleration().tolist(),
                         "max_acceleration_vs_vlim_m_s2": sweep.envelope_vs_vlim().tolist(),
                         "max_displacement_m": sweep.envelope_displacement().tolist()},
            "per_train": {t: {"max_acceleration_m_s2": float(sweep.max_acceleration[i].max()),
                              "at_speed_kmh": float(sweep.speeds_kmh[np.argmax(sweep.max_acceleration[i].max(axis=1))]),
                              "max_displacement_m": float(sweep.max_displacement[i].max()),
                              "max_daf": float(daf[i].max()) if daf is not None else None}
                          for i, t in enumerate(sweep.train_names)},
            "outputs": sweep.labels,
            "solver": {k: sweep.meta[k] for k in ("model", "dt", "method", "tail_s", "lowpass_hz", "n_modes")},
            **({"vehicle": _vehicle_summary(sweep, check)} if sweep.vehicle is not None else {}),
            "frequencies_hz": sweep.meta["frequencies_hz"],
            "warnings": [{"code": c, "message": m} for c, m in sweep.warnings],
        }
    files["table"] = out / "max_response.csv"
    write_atomic(files["table"], _csv(rows))
    files["verdicts csv"] = out / "verdicts.csv"
    write_atomic(files["verdicts csv"], _csv(verdicts))
    files["verdicts json"] = out / "verdicts.json"
    write_atomic(files["verdicts json"], json.dumps(verdicts, indent=1))
    summary = {"title": cfg.title, "config": str(cfg.path), "model": cfg.model,
               "runs": {"total": outcome.runs_total, "stored_before": outcome.runs_stored_before,
                        "computed": outcome.runs_computed},
               "elapsed_s": outcome.elapsed_s, "bridges": per_bridge}
    files["summary"] = out / "summary.json"
    write_atomic(files["summary"], json.dumps(summary, indent=1))
    files["report"] = out / "report.md"
    write_atomic(files["report"], markdown(outcome, verdicts, per_bridge, plots=plotting))
    if not plotting:
        warnings.warn(f"plots skipped: matplotlib is not installed ({INSTALL_HINT}); the tables and the "
                      "report are complete", TbiWarning, stacklevel=2)
        return files
    from ..plot import envelope
    from .plots import vlim_envelope

    plots = out / "plots"
    plots.mkdir(exist_ok=True)
    for name, sweep, title, res in plot_jobs:
        files[f"speed plot {name}"] = plots / f"{name}_speed.png"
        envelope(sweep, files[f"speed plot {name}"], limit_m_s2=limit, title=title, resonances=res, overwrite=True)
        files[f"vlim plot {name}"] = plots / f"{name}_vlim.png"
        vlim_envelope(sweep, files[f"vlim plot {name}"], limit_m_s2=limit, title=title, resonances=res,
                      overwrite=True)
    return files


def _vehicle_summary(sweep, check: dict) -> dict:
    """Per train: max car-body acceleration, its speed and comfort level, max ΔP/P̄; with
    realisations, the statistics over them at the train's governing speed."""
    stats = sweep.statistics()
    body = sweep.vehicle["max_car_body_acceleration"]
    unl = sweep.vehicle["max_wheel_unloading"]
    out = {"statistic": sweep.meta["statistic"], "irregularity": sweep.meta.get("irregularity"),
           "realisations": sweep.meta.get("realisations"), "per_train": {}}
    for i, t in enumerate(sweep.train_names):
        j, ju = int(np.argmax(body[i])), int(np.argmax(unl[i]))
        row = {"max_car_body_acceleration_m_s2": float(body[i, j]), "at_speed_kmh": float(sweep.speeds_kmh[j]),
               "comfort_level": check["comfort"]["per_train"][t]["level"], "max_wheel_unloading": float(unl[i, ju]),
               "unloading_at_speed_kmh": float(sweep.speeds_kmh[ju])}
        if stats is not None:
            k = int(np.argmax(sweep.max_acceleration[i, j]))
            row["statistics_at_governing_speed"] = {
                q: {s: float(stats[q][s][i, j] if stats[q][s].ndim == 2 else stats[q][s][i, j, k])
                    for s in STATISTIC_NAMES} for q in stats if q != "max_displacement"}
        out["per_train"][t] = row
    return out


def _vbi_header(cfg) -> list[str]:
    if cfg.model != "vbi":
        return []
    irr = cfg.irregularity
    if irr is None:
        rails = "smooth rails"
    elif irr.file is not None:
        rails = f"measured profile `{irr.file}`"
    else:
        rails = (f"irregularity {irr.spectrum} ({irr.band_m[0]:g}–{irr.band_m[1]:g} m), {cfg.realisations} "
                 f"realisation(s), seeds {irr.seed}–{irr.seed + cfg.realisations - 1}")
    return [f"Vehicle–bridge interaction: {rails}; peaks over realisations reduced by their **{cfg.statistic}** "
            "(envelopes, checks, tables)."]


def _comfort_table(cfg, verdicts: list[dict]) -> list[str]:
    lines = ["", f"## Passenger comfort (EN 1990 A2.4.4.3.2, Table A2.9; required: {cfg.comfort}) and wheel unloading",
             "", "| bridge | verdict | level | max car-body acc. [m/s²] | train | speed [km/h] | "
             "level holds up to V_lim [km/h] | max ΔP/P̄ | train | speed [km/h] | seed 001 Eq. 17 |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in verdicts:
        vl = "—" if r["comfort_max_passing_vlim_kmh"] is None else f"{r['comfort_max_passing_vlim_kmh']:g}"
        lines.append(f"| {r['bridge']} | **{r['comfort_verdict']}** | {r['comfort_level']} | "
                     f"{r['max_car_body_acceleration_m_s2']:.3f} | {r['comfort_train']} | {r['comfort_speed_kmh']:g} | "
                     f"{vl} | {r['max_wheel_unloading']:.3f} | {r['unloading_train']} | {r['unloading_speed_kmh']:g} | "
                     f"{r['unloading_grade']} |")
    return lines


def _statistics_table(sweep) -> list[str]:
    """Per train, at the speed and point of its largest deck acceleration: the statistics over
    realisations of the deck acceleration and of the car-body acceleration at that speed."""
    stats = sweep.statistics()
    if stats is None:
        return []
    n_r = sweep.meta.get("realisations")
    head = "| train | speed [km/h] | point | deck acc. mean ± std [m/s²] | q95 | max |"
    sep = "|---|---|---|---|---|---|"
    if "max_car_body_acceleration" in stats:
        head += " car-body acc. mean ± std [m/s²] | q95 | max |"
        sep += "---|---|---|"
    lines = ["", f"Statistics over the {n_r} irregularity realisations (std with ddof = 0, q95 by linear "
             f"interpolation; every train, speed and point in `statistics_<bridge>.csv`):", "", head, sep]
    for i, t in enumerate(sweep.train_names):
        j, k = np.unravel_index(np.argmax(sweep.max_acceleration[i]), sweep.max_acceleration[i].shape)
        a = {s: stats["max_acceleration"][s][i, j, k] for s in STATISTIC_NAMES}
        line = (f"| {t} | {sweep.speeds_kmh[j]:g} | {sweep.labels[k]} | {a['mean']:.3f} ± {a['std']:.3f} | "
                f"{a['q95']:.3f} | {a['max']:.3f} |")
        if "max_car_body_acceleration" in stats:
            c = {s: stats["max_car_body_acceleration"][s][i, j] for s in STATISTIC_NAMES}
            line += f" {c['mean']:.3f} ± {c['std']:.3f} | {c['q95']:.3f} | {c['max']:.3f} |"
        lines.append(line)
    return lines


def markdown(outcome, verdicts: list[dict], per_bridge: dict, *, plots: bool = True) -> str:
    cfg = outcome.config
    v = cfg.speeds_kmh
    lines = [f"# {cfg.title}", "",
             f"Sweep `{cfg.path.name}`: {len(outcome.results)} bridge(s) × "
             f"{len(next(iter(outcome.results.values())).train_names)} train(s) × {v.size} speeds "
             f"({v.min():g}–{v.max():g} km/h) = {outcome.runs_total} runs, model {cfg.model}, "
             f"dt = {cfg.solver.dt * 1e3:g} ms, method {cfg.solver.method}, low-pass {cfg.solver.lowpass_hz or 'none'}.",
             f"{outcome.runs_computed} runs computed in this session, {outcome.runs_stored_before} resumed from the "
             f"records ({outcome.elapsed_s:.1f} s).", *_vbi_header(cfg), "",
             f"## Verdicts (EN 1990 A2.4.4.2.1, {cfg.track_type} track, limit {cfg.limit():g} m/s²)", "",
             "| bridge | verdict | max acc. [m/s²] | utilisation | governing train | speed [km/h] | point | "
             "passes up to V_lim [km/h] | max DAF |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in verdicts:
        vl = "—" if r["max_passing_vlim_kmh"] is None else f"{r['max_passing_vlim_kmh']:g}"
        daf = "—" if r["max_daf"] is None else f"{r['max_daf']:.3f}"
        lines.append(f"| {r['bridge']} | **{r['verdict']}** | {r['max_acceleration_m_s2']:.3f} | "
                     f"{r['utilisation']:.2f} | {r['governing_train']} | {r['governing_speed_kmh']:g} | "
                     f"{r['governing_point']} | {vl} | {daf} |")
    if cfg.model == "vbi":
        lines += _comfort_table(cfg, verdicts)
    for name, b in per_bridge.items():
        lines += ["", f"## {name}", "",
                  f"Modes: {b['solver']['n_modes']}, f = {', '.join(f'{f:.2f}' for f in b['frequencies_hz'][:6])}"
                  f"{' …' if len(b['frequencies_hz']) > 6 else ''} Hz.", "",
                  "| train | max acc. [m/s²] | at [km/h] | max disp. [mm] | max DAF |"
                  + (" max car-body acc. [m/s²] | at [km/h] | comfort | max ΔP/P̄ |" if "vehicle" in b else ""),
                  "|---|---|---|---|---|" + ("---|---|---|---|" if "vehicle" in b else "")]
        for t, row in b["per_train"].items():
            daf = "—" if row["max_daf"] is None else f"{row['max_daf']:.3f}"
            line = (f"| {t} | {row['max_acceleration_m_s2']:.3f} | {row['at_speed_kmh']:g} | "
                    f"{1e3 * row['max_displacement_m']:.2f} | {daf} |")
            if "vehicle" in b:
                v = b["vehicle"]["per_train"][t]
                line += (f" {v['max_car_body_acceleration_m_s2']:.3f} | {v['at_speed_kmh']:g} | {v['comfort_level']} | "
                         f"{v['max_wheel_unloading']:.3f} |")
            lines.append(line)
        lines += _statistics_table(outcome.results[name])
        if b["resonance_speeds_kmh"]:
            lines += ["", "Predicted resonance speeds v = f·D/j (j = 1…4): " + "; ".join(
                f"{k}: {', '.join(f'{s:.0f}' for s in vals)} km/h" for k, vals in b["resonance_speeds_kmh"].items())]
        for w in b["warnings"]:
            lines += ["", f"> warning [{w['code']}]: {w['message']}"]
        if plots:
            lines += ["", f"![speed envelope](plots/{name}_speed.png)", "",
                      f"![V_lim envelope](plots/{name}_vlim.png)"]
        else:
            lines += ["", "Plots not drawn: matplotlib is not installed."]
    return "\n".join(lines) + "\n"
