"""The ``tbi`` command.

One contract for every subcommand: the global options ``-v``/``--verbose``, ``-q``/``--quiet``
and ``--json`` are accepted before or after the subcommand; errors are one line naming the
file, line and field (no traceback); warnings are one line each; the exit codes are
:data:`EXIT_OK`, :data:`EXIT_ERROR`, :data:`EXIT_USAGE`, :data:`EXIT_FAIL` and
:data:`EXIT_INTERRUPTED`.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import logging
import os
import sys
import time
import warnings
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .errors import TbiError

#: Exit codes of ``tbi``: success (and every check passed).
EXIT_OK = 0
#: An input error (a file, line or field that cannot be used) or a missing optional dependency.
EXIT_ERROR = 1
#: A usage error (argparse: unknown option, missing argument).
EXIT_USAGE = 2
#: The run finished and its results are written, but a check FAILed (``tbi run``, ``tbi sweep``).
EXIT_FAIL = 3
#: Interrupted by Ctrl-C (SIGINT).
EXIT_INTERRUPTED = 130

DESCRIPTION = """\
tbi — train–bridge interaction for railway bridges.

Typical use:
  tbi example ss25                         copy the bundled example (a 25 m span) into ./ss25
  tbi run ss25/scenario.toml               run a scenario: trains x speeds over a bridge,
                                           write a JSON summary with the EN 1990
                                           deck-acceleration check, CSV tables and the
                                           envelope plot
  tbi info BRIDGE.modes                    what a mode file holds (modes, rails, point sets)
  tbi trains                               the bundled train catalogue

A scenario is a TOML file naming the bridge (mode file), the trains, the speeds, the solver
settings and the outputs; see docs/formats.md or the bundled example (tbi example).

Options -v, -q and --json may stand before or after the command.
Exit codes: 0 done (every check passed), 1 input error, 2 usage error, 3 a check FAILed
(results written), 130 interrupted (Ctrl-C).
"""


def _emit_warning(message: str) -> None:
    """Print a warning once per command, as one line on stderr."""
    if message not in _WARNED:
        _WARNED.add(message)
        print(f"warning{'' if message.startswith('[') else ':'} {message}", file=sys.stderr)


_WARNED: set[str] = set()


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: Any = None, line: str | None = None) -> None:
    text = str(message)
    code = getattr(message, "code", None)
    _emit_warning(f"[{code}] {text}" if code else text)


def _print_json(obj: object) -> None:
    print(json.dumps(obj, indent=1, default=_json_default))


def _json_default(obj: object) -> object:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON-able")


def _write_atomic(path: Path, write: Callable[[io.StringIO], None]) -> None:
    from .sweep.store import write_atomic

    buf = io.StringIO()
    write(buf)
    write_atomic(path, buf.getvalue())


def _refuse_overwrite(paths: list[Path], overwrite: bool) -> None:
    existing = [str(p) for p in paths if p.exists()]
    if existing and not overwrite:
        raise TbiError("refusing to overwrite existing results: " + ", ".join(existing)
                       + " (use --overwrite, or choose another --out)")


def cmd_run(args: argparse.Namespace) -> int:
    """A scenario is a sweep plan without a store: the plan of the one reader
    (:func:`tbi.sweep.config.load_sweep_config`) run in memory by the sweep runner (the same
    engines as ``tbi sweep``: moving loads or the VBI lane kernel), then the files of ``tbi run``.

    Nothing is written until every run is computed; the summary and the tables are then written
    (each atomically) before any plot, and the plots are skipped with one warning when matplotlib
    is not installed, so a run either leaves complete results or none."""
    from . import codes
    from ._plotting import INSTALL_HINT, matplotlib_available
    from .errors import ScenarioError
    from .indices import UNLOADING_LIMITS
    from .scenario import load_scenario
    from .simulate import simulate
    from .sweep.runner import make_plan, run_sweep
    from .sweep.store import SWEEP_FILES
    from .sweep.vbi_job import VbiJob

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
    files = {"summary": out / "summary.json", "table": out / "max_response.csv"}
    n_runs = len(job.trains) * sc.speeds_kmh.size
    single = n_runs == 1
    if single or sc.histories:
        files["history"] = out / "history.npz"
    plotting = matplotlib_available()
    if plotting:
        files["plot"] = out / "envelope.png"
        if single:
            files["history plot"] = out / "history.png"
    # A sweep's folder, finished or not: its manifest and records are not tbi run's to mix with.
    _refuse_overwrite([*files.values(), *(out / name for name in SWEEP_FILES)], args.overwrite)

    log = logging.getLogger("tbi")
    log.info("%s: %s", sc.title, bridge)
    if not args.quiet:
        print(f"tbi run: {sc.title}\n  bridge {bridge}\n  {len(job.trains)} train(s) x {sc.speeds_kmh.size} speed(s)"
              f" = {n_runs} passages, dt = {solver.dt * 1e3:g} ms, method {solver.method}", file=sys.stderr)
    t0 = time.perf_counter()
    try:
        outcome = run_sweep(sc, store=False, plan=plan, progress=not args.quiet, sperling=sc.model == "vbi")
    except KeyboardInterrupt:
        print(f"tbi run: interrupted before any result was written ({out} unchanged)", file=sys.stderr)
        return EXIT_INTERRUPTED
    sweep = outcome.results[source.name]
    elapsed = time.perf_counter() - t0
    limit = sc.limit()
    check = outcome.checks[source.name]
    f = bridge.frequencies_hz
    resonances: list[codes.Resonance] = []
    for t in job.trains:
        D = t.coach_length_m()
        if D and all(r.coach_length_m != D for r in resonances):
            resonances += codes.resonances(f, D, modes=(1,), orders=(1, 2, 3))

    summary: dict[str, Any] = {
        "tbi_version": _version(),
        "scenario": str(sc.path),
        "title": sc.title,
        "bridge": {"source": bridge.source, "frequencies_hz": f.tolist(), "damping": bridge.damping.tolist(),
                   "mode_cutoff_en1990_hz": codes.mode_cutoff_hz(f)},
        "solver": {"dt_s": solver.dt, "method": solver.method, "tail_s": solver.tail_s,
                   "lowpass_hz": sweep.meta.get("lowpass_hz")},
        "outputs": sweep.labels,
        "output_xy_m": None if sweep.point_xy_m is None else sweep.point_xy_m.tolist(),
        "check": {"track": sc.track_type, **{k: v for k, v in check.items() if k not in ("comfort", "wheel_unloading")}},
        "envelope": {"speed_kmh": sweep.speeds_kmh.tolist(),
                     "max_acceleration_m_s2": sweep.envelope_acceleration().tolist(),
                     "max_displacement_m": sweep.envelope_displacement().tolist()},
        "per_train": {name: {"max_acceleration_m_s2": sweep.max_acceleration[i].max(axis=1).tolist(),
                             "max_displacement_m": sweep.max_displacement[i].max(axis=1).tolist()}
                      for i, name in enumerate(sweep.train_names)},
        "resonance_speeds_kmh": [{"formula": r.label, "train_coach_length_m": r.coach_length_m,
                                  "speed_kmh": r.speed_kmh} for r in resonances],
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
    summary["files"] = {k: p.name for k, p in files.items()}

    rows = sweep.table()
    if sc.model == "vbi":
        _add_vehicle_columns(rows, sweep)
    history = None
    if "history" in files:
        opts: dict[str, Any] = dict(dt=solver.dt, method=solver.method, tail_s=solver.tail_s, gamma=solver.gamma,
                                    beta=solver.beta, lowpass_hz=solver.lowpass_hz, x_start=solver.x_start,
                                    track=job.track)
        if isinstance(job, VbiJob):
            opts.update(model="vbi", irregularity=job.realisation(0), half_gauge_m=sc.half_gauge_m)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the sweep's warnings are the same rules, printed below
            history = simulate(bridge, sc.trains()[0], speed_kmh=float(sc.speeds_kmh[0]),
                               outputs=sc.points or None, **opts)

    written: list[Path] = []
    try:
        out.mkdir(parents=True, exist_ok=True)
        _write_atomic(files["summary"], lambda fh: json.dump(summary, fh, indent=1, default=_json_default))
        written.append(files["summary"])

        def table(fh: io.StringIO) -> None:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]) if rows else ["train", "speed_kmh"])
            w.writeheader()
            w.writerows(rows)

        _write_atomic(files["table"], table)
        written.append(files["table"])
        if history is not None:
            history.to_npz(files["history"], overwrite=args.overwrite)
            written.append(files["history"])
        if plotting:
            from . import plot

            plot.envelope(sweep, files["plot"], limit_m_s2=limit, title=sc.title, resonances=resonances,
                          overwrite=args.overwrite)
            written.append(files["plot"])
            if history is not None and single:
                plot.history(history, files["history plot"], limit_m_s2=limit, overwrite=args.overwrite)
                written.append(files["history plot"])
        else:
            _emit_warning(f"plots skipped: matplotlib is not installed ({INSTALL_HINT}); the summary and the "
                          "tables are complete")
    except KeyboardInterrupt:
        done = ", ".join(p.name for p in written) or "none"
        print(f"tbi run: interrupted while writing results in {out}: complete: {done}; not written: "
              + ", ".join(p.name for p in files.values() if p not in written), file=sys.stderr)
        return EXIT_INTERRUPTED

    for code, msg in sweep.warnings:
        _emit_warning(f"[{code}] {msg}")
    g = check["governing"]
    if args.json:
        _print_json(summary)
    else:
        if not args.quiet:
            print(f"  {n_runs} passages in {elapsed:.1f} s", file=sys.stderr)
        print(f"{check['verdict']}: max deck acceleration {g['max_acceleration_m_s2']:.3f} m/s² "
              f"(limit {limit:g} m/s², {sc.track_type} track) — {g['train']} at {g['speed_kmh']:g} km/h, {g['point']}")
        if sc.model == "vbi":
            for line in _vehicle_lines(sweep):
                print(line)
        print(f"results in {out}: " + ", ".join(p.name for p in written))
    return EXIT_FAIL if check_failed(check) else EXIT_OK


def check_failed(check: dict[str, Any]) -> bool:
    """Whether a check of :meth:`tbi.sweep.result.SpeedSweep.check` (with the comfort check of a
    VBI sweep, if any) FAILed."""
    comfort = check.get("comfort")
    return check["verdict"] == "FAIL" or (comfort is not None and comfort["verdict"] == "FAIL")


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


def _version() -> str:
    from . import __version__

    return __version__


def cmd_info(args: argparse.Namespace) -> int:
    from .bridge import Bridge
    from .codes import mode_cutoff_hz

    b = Bridge.from_file(args.modes, format=args.format)
    md = b.modes
    sets = []
    for name, s in md.sets.items():
        entry: dict[str, Any] = {"name": name, "kind": s.kind, "n_nodes": len(s.node_ids)}
        if s.kind == "rail":
            entry["x_from_m"], entry["x_to_m"] = b.rail_extent(name)
        sets.append(entry)
    info = {"file": str(args.modes), "n_nodes": md.n_nodes, "n_modes": md.n_modes, "components": list(md.shapes),
            "frequencies_hz": md.frequencies_hz.tolist(),
            "damping": None if md.damping is None else np.asarray(md.damping).tolist(),
            "mode_cutoff_en1990_hz": mode_cutoff_hz(md.frequencies_hz), "sets": sets}
    if args.json:
        _print_json(info)
        return EXIT_OK
    print(f"{args.modes}: {md.n_nodes} nodes, {md.n_modes} modes, components {', '.join(md.shapes)}")
    print(f"  frequencies [Hz]: {', '.join(f'{f:.3f}' for f in md.frequencies_hz)}")
    print(f"  damping: {'from file' if md.damping is not None else 'not given (default 1 %)'}")
    print(f"  EN 1990 A2 cut-off max(30, 1.5 f1, f3) = {info['mode_cutoff_en1990_hz']:.2f} Hz")
    for entry in sets:
        extra = f", x from {entry['x_from_m']:g} to {entry['x_to_m']:g} m" if entry["kind"] == "rail" else ""
        print(f"  set {entry['name']}: {entry['kind']}, {entry['n_nodes']} nodes{extra}")
    return EXIT_OK


def cmd_trains(args: argparse.Namespace) -> int:
    from . import trains

    rows: list[dict[str, Any]] = []
    for name in trains.catalogue():
        t = trains.get(name)
        rows.append({"name": name, "n_axles": t.n_axles, "length_m": t.length_m, "total_load_n": t.total_load_n})
    if args.json:
        _print_json(rows)
        return EXIT_OK
    for r in rows:
        print(f"{r['name']:14s} {r['n_axles']:3d} axles  {r['length_m']:7.2f} m  {r['total_load_n'] / 1e3:8.1f} kN")
    return EXIT_OK


#: The examples shipped inside the package (``tbi/examples/<name>``), by name.
EXAMPLES = {"ss25": "a 25 m simply supported span, the ten HSLM-A trains from 144 to 450 km/h"}


def cmd_example(args: argparse.Namespace) -> int:
    """Copy a bundled example out of the package; never replaces a file."""
    from importlib.resources import files as package_files

    if args.name not in EXAMPLES:
        raise TbiError(f"no bundled example {args.name!r} (known: {', '.join(EXAMPLES)})")
    source = package_files(__package__).joinpath("examples", args.name)
    target = Path(args.dir if args.dir is not None else args.name)
    names = sorted(p.name for p in source.iterdir() if p.is_file())
    existing = [str(target / n) for n in names if (target / n).exists()]
    if existing:
        raise TbiError("refusing to overwrite existing files: " + ", ".join(existing) + " (choose another folder)")
    target.mkdir(parents=True, exist_ok=True)
    for n in names:
        (target / n).write_bytes(source.joinpath(n).read_bytes())
    scenario = target / "scenario.toml"
    if args.json:
        _print_json({"example": args.name, "dir": str(target), "files": names, "scenario": str(scenario)})
    else:
        print(f"{args.name}: {EXAMPLES[args.name]}; copied {', '.join(names)} to {target}")
        print(f"next: tbi run {scenario}")
    return EXIT_OK


def _global_options(with_defaults: bool) -> argparse.ArgumentParser:
    """The options every command takes, before or after its name. The subcommands' copies have
    no default, so a value given before the subcommand is not reset by the subparser."""
    g = argparse.ArgumentParser(add_help=False)
    default: dict[str, Any] = {} if with_defaults else {"default": argparse.SUPPRESS}
    g.add_argument("-v", "--verbose", action="store_true", help="log progress details", **default)
    g.add_argument("-q", "--quiet", action="store_true", help="no header and no progress; only the results",
                   **default)
    g.add_argument("--json", action="store_true", help="print the result as JSON on stdout", **default)
    return g


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tbi", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter,
                                parents=[_global_options(True)])
    p.add_argument("--version", action="version", version=f"tbi {_version()}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    common = [_global_options(False)]

    run = sub.add_parser("run", help="run a scenario (trains x speeds over a bridge)", parents=common,
                         description="Run a scenario file: every train at every speed; writes summary.json "
                                     "(envelope, EN 1990 check), max_response.csv and envelope.png (the plot "
                                     "needs matplotlib). Exit code 3 when the check FAILs.")
    run.add_argument("scenario", help="scenario TOML file")
    run.add_argument("--out", help="results folder (default: [results] dir of the scenario, else ./out beside it)")
    run.add_argument("--overwrite", action="store_true", help="replace existing result files")
    run.set_defaults(func=cmd_run)

    info = sub.add_parser("info", help="describe a mode file", parents=common,
                          description="What a mode file holds: nodes, modes, frequencies, damping, the EN 1990 "
                                      "cut-off, node sets and rail extents.")
    info.add_argument("modes", help="mode file")
    info.add_argument("--format", default="auto", help="tbi, ansys, abaqus, calculix, uff, rst (default: by suffix)")
    info.set_defaults(func=cmd_info)

    tr = sub.add_parser("trains", help="list the bundled train catalogue", parents=common,
                        description="The bundled trains: name, number of axles, length [m] and total load [kN].")
    tr.set_defaults(func=cmd_trains)

    ex = sub.add_parser("example", help="copy a bundled example into a folder", parents=common,
                        description="Copy a bundled example (scenario and mode file) into DIR (default: a "
                                    "folder named after the example); refuses to replace existing files. "
                                    "Examples: " + "; ".join(f"{k}: {v}" for k, v in EXAMPLES.items()) + ".")
    ex.add_argument("name", nargs="?", default="ss25", choices=sorted(EXAMPLES), help="example (default ss25)")
    ex.add_argument("dir", nargs="?", help="target folder (default: ./NAME)")
    ex.set_defaults(func=cmd_example)

    import importlib

    from .commands import MODULES

    for name in MODULES:
        try:
            module = importlib.import_module(f".commands.{name}", __package__)
        except ModuleNotFoundError as e:
            if e.name != f"{__package__}.commands.{name}":
                raise
            continue
        module.register(sub, common)
    return p


def _error_line(e: BaseException) -> str:
    if isinstance(e, OSError) and e.filename is not None and e.strerror:
        return f"{e.filename}: {e.strerror}"
    return str(e)


def main(argv: list[str] | None = None) -> int:
    """Run ``tbi`` with ``argv`` (default: the process arguments); returns the exit code."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print("tbi: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_USAGE
    _WARNED.clear()
    previous = warnings.showwarning
    warnings.showwarning = _show_warning
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print(f"tbi {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # stdout closed early (`tbi trains | head`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_OK
    except ImportError as e:  # an optional dependency (matplotlib, pyuff, h5py, dask, ...)
        hint = f" ({e.name} is not installed; see the extras of 'pip install tbi[...]')" if e.name else ""
        print(f"tbi {args.command}: error: {e}{hint}", file=sys.stderr)
        return EXIT_ERROR
    except (TbiError, ValueError, OSError) as e:
        print(f"tbi {args.command}: error: {_error_line(e)}", file=sys.stderr)
        return EXIT_ERROR
    finally:
        warnings.showwarning = previous


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
