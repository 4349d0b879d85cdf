"""``tbi sweep CONFIG.toml [--resume] [--dask ADDRESS]``: trains × speeds (× bridges) with the
records stored as they finish, envelopes, EN 1990 A2 verdicts and a report (docs/sweeps.md)."""

from __future__ import annotations

import json
import sys

HELP = """\
Run a sweep configuration: every train of the fleet at every speed on every bridge (one mode
file, or a folder of them as an inventory). Each finished run is committed at once to
OUT/records.sqlite, so a sweep stopped by Ctrl-C or killed resumes with --resume
without recomputing or duplicating anything. At the end: max_response.csv, verdicts.csv/json
(one row per bridge), summary.json, peaks_<bridge>.npz, report.md and plots/ (plots need
matplotlib; without it they are skipped with a warning). Exit code 3 when a bridge FAILs.
"""


def register(subparsers, common: list) -> None:
    p = subparsers.add_parser("sweep", help="trains x speeds (x bridges): stored records, envelopes, verdicts",
                              description=HELP, parents=common)
    p.add_argument("config", help="sweep configuration (TOML), see docs/sweeps.md")
    p.add_argument("--out", help="results folder (default: [results] dir of the config, else ./out beside it)")
    p.add_argument("--resume", action="store_true", help="continue the sweep stored in the results folder")
    p.add_argument("--overwrite", action="store_true", help="delete the records in the results folder first")
    p.add_argument("--dask", metavar="ADDRESS", help="run on a Dask cluster, e.g. tcp://scheduler:8786")
    p.add_argument("--threads", type=int, help="threads on this machine (default: [execution] threads, else all cores)")
    p.set_defaults(func=cmd_sweep)


def cmd_sweep(args) -> int:
    from ..sweep.runner import run_sweep

    if args.threads is not None and args.threads < 1:
        raise ValueError(f"--threads must be at least 1, got {args.threads}")
    try:
        outcome = run_sweep(args.config, args.out, resume=args.resume, overwrite=args.overwrite, dask=args.dask,
                            threads=args.threads, progress=not args.quiet)
    except KeyboardInterrupt:
        print("tbi sweep: interrupted; the finished runs are stored: run again with --resume to finish",
              file=sys.stderr)
        return 130
    from ..cli import check_failed

    failed = any(check_failed(c) for c in outcome.checks.values())
    if args.json:
        from ..cli import _json_default

        print(json.dumps({"out": str(outcome.out), "checks": outcome.checks,
                          "files": {k: str(v) for k, v in outcome.files.items()},
                          "runs": {"total": outcome.runs_total, "stored_before": outcome.runs_stored_before,
                                   "computed": outcome.runs_computed}, "elapsed_s": outcome.elapsed_s},
                         indent=1, default=_json_default))
        return 3 if failed else 0
    if not args.quiet:
        print(f"  {outcome.runs_computed} runs computed, {outcome.runs_stored_before} resumed, "
              f"{outcome.elapsed_s:.1f} s", file=sys.stderr)
    for name, check in outcome.checks.items():
        g = check["governing"]
        vl = check["max_passing_vlim_kmh"]
        print(f"{name}: {check['verdict']}: max deck acceleration {g['max_acceleration_m_s2']:.3f} m/s² "
              f"(limit {check['limit_m_s2']:g} m/s²) — {g['train']} at {g['speed_kmh']:g} km/h, {g['point']}; "
              f"passes up to V_lim = {'none' if vl is None else f'{vl:g} km/h'}")
        comfort = check.get("comfort")
        if comfort is not None:
            c, u = comfort["governing"], check["wheel_unloading"]
            print(f"{name}: comfort {comfort['verdict']}: {comfort['level']} (required {comfort['required_level']}), "
                  f"max car-body acceleration {c['max_car_body_acceleration_m_s2']:.3f} m/s² — {c['train']} at "
                  f"{c['speed_kmh']:g} km/h; max ΔP/P̄ {u['max_wheel_unloading']:.3f} ({u['train']} at "
                  f"{u['speed_kmh']:g} km/h)")
    names = sorted({p.name if p.parent == outcome.out else f"{p.parent.name}/" for p in outcome.files.values()})
    print(f"results in {outcome.out}: " + ", ".join(names))
    return 3 if failed else 0
