"""The ``tbi`` command."""

from __future__ import annotations

import argparse
import csv
import json
import logging
import sys
import time
from pathlib import Path

import numpy as np

from .errors import TbiError

DESCRIPTION = """\
tbi — train–bridge interaction for railway bridges.

Typical use:
  tbi run examples/ss25/scenario.toml      run a scenario: trains x speeds over a bridge,
                                           write the envelope plot, a JSON summary with the
                                           EN 1990 deck-acceleration check, and CSV tables
  tbi info BRIDGE.modes                    what a mode file holds (modes, rails, point sets)
  tbi trains                               the bundled train catalogue

A scenario is a TOML file naming the bridge (mode file), the trains, the speeds, the solver
settings and the outputs; see docs/formats.md or the bundled examples/ss25/scenario.toml.
"""


def _refuse_overwrite(paths: list[Path], overwrite: bool) -> None:
    existing = [str(p) for p in paths if p.exists()]
    if existing and not overwrite:
        raise TbiError("refusing to overwrite existing results: " + ", ".join(existing)
                       + " (use --overwrite, or choose another --out)")


def cmd_run(args) -> int:
    """A scenario is a sweep plan without a store: the plan of the one reader
    (:func:`tbi.sweep.config.load_sweep_config`) run in memory by the sweep runner (the same
    engines as ``tbi sweep``: moving loads or the VBI lane kernel), then the files of ``tbi run``."""
    from . import codes, plot
    from .errors import ScenarioError
    from .indices import UNLOADING_LIMITS
    from .scenario import load_scenario
    from .simulate import simulate
    from .sweep.runner import make_plan, run_sweep

    sc = load_scenario(args.scenario)
    if sc.inventory:
        raise ScenarioError("tbi run takes one [bridge]; a folder of bridges is for tbi sweep", file=str(sc.path),
                            field="inventory")
    if sc.realisations > 1:
        raise ScenarioError("tbi run takes one irregularity realisation; several are for tbi sweep",
                            file=str(sc.path), field="irregularity.realisations")
    out = Path(args.out).resolve() if args.out else (sc.results_dir or sc.path.parent / "out")
    source = sc.bridges[0]
    bridge = source.load()
    plan = make_plan(sc, bridges={source.name: bridge})
    job = plan.jobs[source.name]
    solver = job.solver
    files = {"summary": out / "summary.json", "table": out / "max_response.csv", "plot": out / "envelope.png"}
    n_runs = len(job.trains) * sc.speeds_kmh.size
    single = n_runs == 1
    if single or sc.histories:
        files["history"] = out / "history.npz"
    # A sweep's folder, finished or not: its manifest and records are not tbi run's to mix with.
    _refuse_overwrite([*files.values(), out / "manifest.json"], args.overwrite)
    out.mkdir(parents=True, exist_ok=True)

    log = logging.getLogger("tbi")
    log.info("%s: %s", sc.title, bridge)
    if not args.quiet:
        print(f"tbi run: {sc.title}\n  bridge {bridge}\n  {len(job.trains)} train(s) x {sc.speeds_kmh.size} speed(s)"
              f" = {n_runs} passages, dt = {solver.dt * 1e3:g} ms, method {solver.method}", file=sys.stderr)
    t0 = time.perf_counter()
    outcome = run_sweep(sc, store=False, plan=plan, progress=not args.quiet, sperling=sc.model == "vbi")
    sweep = outcome.results[source.name]
    elapsed = time.perf_counter() - t0
    limit = sc.limit()
    check = outcome.checks[source.name]
    f = bridge.frequencies_hz
    resonances = {}
    for t in job.trains:
        D = _coach_length(t)
        if D:
            resonances.setdefault(f"v=f1·{D:g}/j", codes.resonance_speeds_kmh(float(f[0]), D))

    summary = {
        "tbi_version": _version(),
        "scenario": str(sc.path),
        "title": sc.title,
        "bridge": {"source": bridge.source, "frequencies_hz": f.tolist(), "damping": bridge.damping.tolist(),
                   "mode_cutoff_en1990_hz": codes.mode_cutoff_hz(f)},
        "solver": {"dt_s": solver.dt, "method": solver.method, "tail_s": solver.tail_s,
                   "lowpass_hz": sweep.meta.get("lowpass_hz")},
        "outputs": sweep.labels,
        "check": {"track": sc.track_type, **{k: v for k, v in check.items() if k not in ("comfort", "wheel_unloading")}},
        "envelope": {"speed_kmh": sweep.speeds_kmh.tolist(),
                     "max_acceleration_m_s2": sweep.envelope_acceleration().tolist(),
                     "max_displacement_m": sweep.envelope_displacement().tolist()},
        "per_train": {name: {"max_acceleration_m_s2": sweep.max_acceleration[i].max(axis=1).tolist(),
                             "max_displacement_m": sweep.max_displacement[i].max(axis=1).tolist()}
                      for i, name in enumerate(sweep.train_names)},
        "warnings": [{"code": c, "message": m} for c, m in sweep.warnings],
        "elapsed_s": elapsed,
    }
    if sc.model == "vbi":
        summary["model"] = "vbi"
        summary["track"] = {"irregularity": None if sc.irregularity is None else sc.irregularity.describe(),
                            "approach_m": sc.approach_m}
        summary["vehicle"] = {name: {k: v[i] for k, v in sweep.meta["vehicle"].items()}
                              for i, name in enumerate(sweep.train_names)}
        summary["vehicle_limits"] = {"comfort_en1990_a2_table_a2_9_m_s2": dict(codes.COMFORT_LEVELS),
                                     "unloading_seed001_eq17": dict(UNLOADING_LIMITS)}
    daf = sweep.daf()
    if daf is not None:
        for i, name in enumerate(sweep.train_names):
            summary["per_train"][name]["daf"] = daf[i].tolist()
    files["summary"].write_text(json.dumps(summary, indent=1))
    with files["table"].open("w", newline="") as fh:
        rows = sweep.table()
        if sc.model == "vbi":
            _add_vehicle_columns(rows, sweep)
        w = csv.DictWriter(fh, fieldnames=list(rows[0]) if rows else ["train", "speed_kmh"])
        w.writeheader()
        w.writerows(rows)
    plot.envelope(sweep, files["plot"], limit_m_s2=limit, title=sc.title, resonances_kmh=resonances,
                  overwrite=args.overwrite)
    if "history" in files:
        opts = dict(dt=solver.dt, method=solver.method, tail_s=solver.tail_s, gamma=solver.gamma, beta=solver.beta,
                    lowpass_hz=solver.lowpass_hz, x_start=solver.x_start, track=job.track)
        if sc.model == "vbi":
            opts.update(model="vbi", irregularity=job.realisation(0), half_gauge_m=sc.half_gauge_m)
        r = simulate(bridge, sc.trains()[0], speed_kmh=float(sc.speeds_kmh[0]), outputs=sc.points or None, **opts)
        r.to_npz(files["history"], overwrite=args.overwrite)
        if single:
            plot.history(r, out / "history.png", overwrite=True)

    for code, msg in sweep.warnings:
        print(f"warning [{code}]: {msg}", file=sys.stderr)
    g = check["governing"]
    if not args.quiet:
        print(f"  {n_runs} passages in {elapsed:.1f} s", file=sys.stderr)
    print(f"{check['verdict']}: max deck acceleration {g['max_acceleration_m_s2']:.3f} m/s² "
          f"(limit {limit:g} m/s², {sc.track_type} track) — {g['train']} at {g['speed_kmh']:g} km/h, {g['point']}")
    if sc.model == "vbi":
        for line in _vehicle_lines(sweep):
            print(line)
    print(f"results in {out}: " + ", ".join(p.name for p in files.values()))
    return 0


#: CSV column of each vehicle index of a VBI sweep (``meta["vehicle"]`` keys).
_VEHICLE_COLUMNS = {"max_abs_car_body_acceleration_m_s2": "max_car_body_acceleration_m_s2",
                    "comfort_level": "comfort_level_en1990", "max_sperling_wz": "max_sperling_wz",
                    "max_unloading_ratio": "max_unloading_ratio", "unloading_verdict": "unloading_verdict",
                    "min_wheel_force_n": "min_wheel_force_n"}


def _add_vehicle_columns(rows: list[dict], sweep) -> None:
    """The vehicle indices of a VBI sweep as columns of its table (rows are train-major)."""
    n_speeds = sweep.speeds_kmh.size
    for n, row in enumerate(rows):
        i, j = divmod(n, n_speeds)
        for key, column in _VEHICLE_COLUMNS.items():
            row[column] = sweep.meta["vehicle"][key][i][j]


def _vehicle_lines(sweep) -> list[str]:
    """One line per VBI train: the worst car-body acceleration (EN 1990 A2 comfort level),
    ΔP/P̄ (seed 001 Eq. 17), Sperling Wz and DAF over all speeds."""
    veh = sweep.meta["vehicle"]
    daf = sweep.daf()
    lines = []
    for i, name in enumerate(sweep.train_names):
        acc = np.asarray(veh["max_abs_car_body_acceleration_m_s2"][i], dtype=float)
        ratio = np.asarray(veh["max_unloading_ratio"][i], dtype=float)
        j, k = int(np.argmax(acc)), int(np.argmax(ratio))
        wz = [w for w in veh["max_sperling_wz"][i] if w is not None]
        line = (f"  {name}: car body {acc[j]:.3f} m/s² ({veh['comfort_level'][i][j]}, EN 1990 A2) at "
                f"{sweep.speeds_kmh[j]:g} km/h; ΔP/P̄ {ratio[k]:.3f} ({veh['unloading_verdict'][i][k]}, "
                f"seed 001 Eq. 17) at {sweep.speeds_kmh[k]:g} km/h")
        if wz:
            line += f"; Sperling Wz {max(wz):.2f}"
        if daf is not None:
            line += f"; DAF {daf[i].max():.3f}"
        lines.append(line)
    return lines


def _coach_length(train) -> float | None:
    """The regular coach length D of an HSLM-A train (for resonance speeds), if known."""
    name = str(train.name).upper()
    if name.startswith("HSLM-A"):
        from .trains.hslm import hslm_a_parameters

        return float(hslm_a_parameters(int(name[6:])).coach_length_m)
    return None


def _version() -> str:
    from . import __version__

    return __version__


def cmd_info(args) -> int:
    from .bridge import Bridge
    from .codes import mode_cutoff_hz

    b = Bridge.from_file(args.modes, format=args.format)
    md = b.modes
    print(f"{args.modes}: {md.n_nodes} nodes, {md.n_modes} modes, components {', '.join(md.shapes)}")
    print(f"  frequencies [Hz]: {', '.join(f'{f:.3f}' for f in md.frequencies_hz)}")
    print(f"  damping: {'from file' if md.damping is not None else 'not given (default 1 %)'}")
    print(f"  EN 1990 A2 cut-off max(30, 1.5 f1, f3) = {mode_cutoff_hz(md.frequencies_hz):.2f} Hz")
    for name, s in md.sets.items():
        extra = ""
        if s.kind == "rail":
            a, e = b.rail_extent(name)
            extra = f", x from {a:g} to {e:g} m"
        print(f"  set {name}: {s.kind}, {len(s.node_ids)} nodes{extra}")
    return 0


def cmd_trains(args) -> int:
    from . import trains

    for name in trains.catalogue():
        t = trains.get(name)
        print(f"{name:14s} {t.n_axles:3d} axles  {t.length_m:7.2f} m  {t.total_load_n / 1e3:8.1f} kN")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tbi", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"tbi {_version()}")
    p.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    run = sub.add_parser("run", help="run a scenario (trains x speeds over a bridge)",
                         description="Run a scenario file: every train at every speed; writes summary.json "
                                     "(envelope, EN 1990 check), max_response.csv and envelope.png.")
    run.add_argument("scenario", help="scenario TOML file")
    run.add_argument("--out", help="results folder (default: [results] dir of the scenario, else ./out beside it)")
    run.add_argument("--overwrite", action="store_true", help="replace existing result files")
    run.add_argument("-q", "--quiet", action="store_true", help="print only the verdict")
    run.set_defaults(func=cmd_run)

    info = sub.add_parser("info", help="describe a mode file")
    info.add_argument("modes", help="mode file")
    info.add_argument("--format", default="auto", help="tbi, ansys, abaqus, calculix, uff, rst (default: by suffix)")
    info.set_defaults(func=cmd_info)

    tr = sub.add_parser("trains", help="list the bundled train catalogue")
    tr.set_defaults(func=cmd_trains)

    import importlib

    from .commands import MODULES

    for name in MODULES:
        try:
            module = importlib.import_module(f".commands.{name}", __package__)
        except ModuleNotFoundError as e:
            if e.name != f"{__package__}.commands.{name}":
                raise
            continue
        module.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return args.func(args)
    except (TbiError, ValueError, FileNotFoundError, FileExistsError) as e:
        print(f"tbi {args.command}: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
