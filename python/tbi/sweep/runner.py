"""Running a sweep plan end to end: plan, store, compute (here or on Dask), assemble, report.

The one runner of tbi's sweeps: ``tbi sweep`` (records stored, resumable, Dask), ``tbi run``
(the same plan in memory: :func:`run_sweep` with ``store=False``) and
:func:`tbi.sweep.sweep_speeds` (:func:`run_in_memory` of a one-bridge plan)."""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from .. import _core
from .._progress import Progress
from ..bridge import Track
from ..indices import comfort_level, unloading_verdict
from .config import SweepConfig, load_sweep_config
from .engine import TlmJob, TrainSpec, run_runs, static_peaks
from .plan import RunKey, SweepPlan
from .result import SpeedSweep, realisation_statistics
from .store import MemoryStore, RecordStore, StoreError, holds_sweep, run_ids_digest
from .vbi_job import VbiJob, VbiTrainSpec

log = logging.getLogger(__name__)

# The files of `tbi run` (cli.cmd_run) and of a sweep's report (report.write_reports) that both
# commands write at the top of a results folder. A folder holding any of them without a sweep's
# manifest holds another command's results.
RESULT_FILES = ("summary.json", "max_response.csv", "envelope.png", "history.npz", "verdicts.csv",
                "verdicts.json", "report.md")


def refuse_other_results(out: Path, *, overwrite: bool) -> None:
    """Refuses to start a sweep in ``out`` when it holds results that are not a sweep's."""
    if overwrite or holds_sweep(out):
        return
    found = [name for name in RESULT_FILES if (out / name).exists()]
    if found:
        raise StoreError(f"{out} holds results that are not a sweep's ({', '.join(found)}; e.g. of tbi run): "
                         "choose another results folder, or --overwrite to write over them")


@dataclass
class SweepOutcome:
    """What a sweep produced: per-bridge results, checks, files and run counts."""

    config: SweepConfig
    out: Path | None
    plan: SweepPlan | None = None
    results: dict[str, SpeedSweep] = field(default_factory=dict)
    checks: dict[str, dict] = field(default_factory=dict)
    files: dict[str, Path] = field(default_factory=dict)
    runs_total: int = 0
    runs_stored_before: int = 0
    runs_computed: int = 0
    elapsed_s: float = 0.0


def make_plan(cfg: SweepConfig, bridges: dict | None = None) -> SweepPlan:
    """Bridges and fleet of a configuration as jobs, one per bridge (``bridges``: those already
    loaded, by name)."""
    trains = cfg.trains()
    jobs: dict[str, TlmJob | VbiJob] = {}
    for src in cfg.bridges:
        bridge = bridges[src.name] if bridges and src.name in bridges else src.load()
        track = Track(*cfg.track_rails) if cfg.track_rails else bridge.default_track()
        solver = cfg.solver_for(bridge)
        if cfg.model == "vbi":
            jobs[src.name] = VbiJob.from_bridge(bridge, trains, max_speed_kmh=float(np.max(cfg.speeds_kmh)),
                                                outputs=cfg.points or None, track=track, solver=solver,
                                                irregularity=cfg.irregularity, realisations=cfg.realisations,
                                                half_gauge_m=cfg.half_gauge_m, name=src.name,
                                                kinematics=cfg.kinematics)
        else:
            jobs[src.name] = TlmJob.from_bridge(bridge, trains, outputs=cfg.points or None, track=track,
                                                solver=solver, name=src.name)
    return SweepPlan(jobs=jobs, speeds_kmh=[float(v) for v in cfg.speeds_kmh], realisations=cfg.realisations,
                     model=cfg.model)


def record_of(key: RunKey, acc, disp, n_steps: int, t_exit: float, model: str, car_body=None,
              unloading=None, min_force=None, sperling_wz=None) -> dict:
    """The stored record of one run (JSON-able; floats round-trip exactly). VBI records add
    max |a| of each car body [m/s²], max ΔP/P̄ and min force [N] of each wheel (wheelset by
    wheelset, right then left) and, when asked for, the Sperling Wz of each car body (None
    for a record under 2 s)."""
    rec = {"run_id": key.run_id, "bridge": key.bridge, "train": key.train, "speed_kmh": key.speed_kmh,
           "realisation": key.realisation, "model": model, "n_steps": int(n_steps), "t_exit_s": float(t_exit),
           "max_acceleration_m_s2": np.asarray(acc, float).tolist(),
           "max_displacement_m": np.asarray(disp, float).tolist()}
    if car_body is not None:
        rec["max_car_body_acceleration_m_s2"] = np.asarray(car_body, float).tolist()
        rec["max_wheel_unloading"] = np.asarray(unloading, float).tolist()
        if min_force is not None:
            rec["min_wheel_force_n"] = np.asarray(min_force, float).tolist()
        if sperling_wz is not None:
            rec["sperling_wz"] = [float(w) for w in sperling_wz]
    return rec


def run_sweep(config: SweepConfig | str | os.PathLike, out: str | os.PathLike | None = None, *, resume: bool = False,
              overwrite: bool = False, dask=None, threads: int | None = None, progress: bool = True,
              on_record: Callable[[dict], None] | None = None, report: bool = True, store: bool = True,
              sperling: bool = False, plan: SweepPlan | None = None) -> SweepOutcome:
    """Run (or resume) a sweep and write its results.

    Parameters
    ----------
    config : a :class:`SweepConfig` or the path of its TOML file (a sweep or a scenario).
    out : results folder (default: [results] dir of the config, else ./out beside it).
    resume : continue the sweep stored in ``out``: finished runs are not recomputed.
    overwrite : delete the records in ``out`` first.
    dask : a Dask scheduler address (``tcp://host:8786``), cluster or ``distributed.Client``;
        None computes here on ``threads`` threads (default: the config's, else all cores).
    on_record : called with each record after it is stored.
    report : write tables, plots and the report when the sweep is complete.
    store : False keeps the records in memory (no folder, no manifest, nothing to resume;
        ``out``, ``resume``, ``overwrite`` and ``report`` are not used): what ``tbi run`` does.
    sperling : VBI records add the Sperling Wz of each car body (the core hands back the
        car-body history of each run for it).
    plan : the plan of ``config`` when the caller has made it (:func:`make_plan`).

    Every finished run is stored at once (atomically); on Ctrl-C the runs finished so far are
    kept and KeyboardInterrupt is re-raised: ``resume=True`` then completes the sweep.
    """
    cfg = config if isinstance(config, SweepConfig) else load_sweep_config(config)
    t0 = time.perf_counter()
    plan = plan or make_plan(cfg)
    keys = plan.runs()
    if store:
        out = Path(out).resolve() if out else (cfg.results_dir or cfg.path.parent / "out")
        from .. import __version__

        run_ids = [k.run_id for k in keys]
        manifest = {"config_hash": plan.config_hash(), "parts": plan.parts(), "title": cfg.title,
                    "config_file": str(cfg.path), "tbi_version": __version__, "model": cfg.model,
                    "n_runs": len(keys), "run_ids_sha256": run_ids_digest(run_ids)}
        refuse_other_results(out, overwrite=overwrite)
        records: RecordStore | MemoryStore = RecordStore.open(out, manifest, run_ids, resume=resume,
                                                              overwrite=overwrite)
    else:
        out, records, report = None, MemoryStore(), False
    try:
        return _run_stored(cfg, plan, keys, out, records, t0=t0, dask=dask, threads=threads, progress=progress,
                           on_record=on_record, report=report, store=store, sperling=sperling)
    finally:
        records.close()


def _run_stored(cfg: SweepConfig, plan: SweepPlan, keys: list[RunKey], out: Path | None,
                records: RecordStore | MemoryStore, *, t0: float, dask, threads: int | None, progress: bool,
                on_record: Callable[[dict], None] | None, report: bool, store: bool, sperling: bool) -> SweepOutcome:
    """:func:`run_sweep` once its store is open."""
    done = records.done()
    pending = [k for k in keys if k.run_id not in done]
    outcome = SweepOutcome(config=cfg, out=out, plan=plan, runs_total=len(keys), runs_stored_before=len(done))
    if done:
        log.info("%s: %d of %d runs already stored; computing %d", out, len(done), len(keys), len(pending))
    del done  # a copy of the store's set: free it for the sweep
    bar = Progress(len(keys), done=outcome.runs_stored_before, desc="sweep", enabled=progress)

    def store_record(key: RunKey, *result) -> None:
        acc, disp, n_steps, t_exit, *vehicle = result
        rec = record_of(key, acc, disp, n_steps, t_exit, cfg.model, *vehicle)
        records.add(key, rec)
        outcome.runs_computed += 1
        bar.update()
        if on_record is not None:
            on_record(rec)

    try:
        compute(plan, pending, store_record, dask=dask, threads=threads or cfg.threads, chunk_runs=cfg.chunk_runs,
                sperling=sperling)
    except KeyboardInterrupt:
        bar.close()
        if store:
            log.warning("interrupted: %d of %d runs stored in %s; run again with --resume to finish",
                        outcome.runs_stored_before + outcome.runs_computed, len(keys), out)
        raise
    bar.close()
    outcome.elapsed_s = time.perf_counter() - t0
    sources = {s.name: str(s.path) for s in cfg.bridges}
    outcome.results = {name: assemble(plan, name, records.record, statistic=cfg.statistic,
                                      bridge_source=sources[name]) for name in plan.jobs}
    outcome.checks = {name: r.check(cfg.limit()) for name, r in outcome.results.items()}
    if cfg.model == "vbi":
        for name, r in outcome.results.items():
            outcome.checks[name]["comfort"] = r.comfort_check(cfg.comfort)
            outcome.checks[name]["wheel_unloading"] = r.wheel_unloading()
    if report:
        from .report import write_reports

        outcome.files = write_reports(outcome, plan)
    return outcome


def compute(plan: SweepPlan, pending: list[RunKey], store_record: Callable[..., None], *, dask=None,
            threads: int | None = None, chunk_runs: int = 16, sperling: bool = False) -> None:
    """Compute ``pending`` runs of ``plan`` here (the core, on ``threads`` threads) or on the
    Dask cluster ``dask``; ``store_record(key, acc, disp, n_steps, t_exit, *vehicle)`` is called
    in this thread for each finished run."""
    if dask is not None:
        from .dask_backend import run_on_dask

        run_on_dask(dask, plan.jobs, pending, lambda k, r: store_record(k, *r[1:]), chunk_runs=chunk_runs)
        return
    for name, job in plan.jobs.items():
        mine = [k for k in pending if k.bridge == name]
        if not mine:
            continue
        extra = {"sperling": sperling} if isinstance(job, VbiJob) else {}
        job.run_planned([(k.train_index, k.speed_kmh, k.realisation) for k in mine],
                        lambda i, *res, mine=mine: store_record(mine[i], *res), n_threads=threads, **extra)


def run_in_memory(plan: SweepPlan, *, threads: int | None = None, progress: Callable[[int, int], None] | None = None,
                  sperling: bool = False, statistic: str = "max", bridge_source: str | None = None) -> SpeedSweep:
    """The :class:`SpeedSweep` of a one-bridge plan, its records kept in memory (the engine of
    :func:`tbi.sweep.sweep_speeds`); ``progress(done, total)`` after each run."""
    (name,) = plan.jobs
    keys = plan.runs()
    records = MemoryStore()
    count = [0]

    def store_record(key: RunKey, *result) -> None:
        acc, disp, n_steps, t_exit, *vehicle = result
        records.add(key, record_of(key, acc, disp, n_steps, t_exit, plan.model, *vehicle))
        count[0] += 1
        if progress:
            progress(count[0], len(keys))

    compute(plan, list(dict.fromkeys(keys)), store_record, threads=threads, sperling=sperling)
    return assemble(plan, name, records.record, statistic=statistic, bridge_source=bridge_source)


def assemble(plan: SweepPlan, name: str, read: Callable[[RunKey], dict], *, statistic: str,
             bridge_source: str | None) -> SpeedSweep:
    """The :class:`SpeedSweep` of one bridge from its records (``read(key)`` gives a run's).

    ``statistic`` over irregularity realisations is what the peaks hold; a VBI sweep of one
    realisation also gets ``meta["vehicle"]``, the vehicle indices of each run as
    (n_trains, n_speeds) nested lists (:func:`vehicle_indices`)."""
    job = plan.jobs[name]
    compiled = job.compile()
    n_t, n_v, n_r, n_p = len(job.trains), len(plan.speeds_kmh), plan.realisations, len(compiled.labels)
    acc = np.empty((n_t, n_v, n_r, n_p))
    disp = np.empty_like(acc)
    vbi = isinstance(job, VbiJob)
    # Per run, the train's peaks (VBI only): max over its car bodies, max over its wheels.
    body = np.empty((n_t, n_v, n_r))
    unloading = np.empty((n_t, n_v, n_r))
    runs: list[list[list[dict]]] = [[[] for _ in range(n_v)] for _ in range(n_t)]
    trains: Sequence[TrainSpec | VbiTrainSpec] = job.trains
    for i, t in enumerate(trains):
        for j, v in enumerate(plan.speeds_kmh):
            for r in range(n_r):
                rec = read(RunKey(name, i, t.name, float(v), r))
                runs[i][j].append(rec)
                acc[i, j, r] = rec["max_acceleration_m_s2"]
                disp[i, j, r] = rec["max_displacement_m"]
                if vbi:
                    body[i, j, r] = max(rec["max_car_body_acceleration_m_s2"])
                    unloading[i, j, r] = max(rec["max_wheel_unloading"])
    stat_a = realisation_statistics(acc)[statistic]
    stat_d = realisation_statistics(disp)[statistic]
    samples: dict[str, np.ndarray] = {"max_acceleration": acc, "max_displacement": disp}
    vehicle = None
    if vbi:
        samples.update(max_car_body_acceleration=body, max_wheel_unloading=unloading)
        vehicle = {"max_car_body_acceleration": realisation_statistics(body)[statistic],
                   "max_wheel_unloading": realisation_statistics(unloading)[statistic]}
    # The code-rule warnings depend on the modes and the step only: ask the core with no runs.
    warnings = compiled.bridge.code_warnings(run_runs(compiled, [], lambda *a: None)["warnings"])
    static = np.array([static_peaks(compiled, i) for i in range(n_t)])
    b = compiled.bridge
    meta = {"model": plan.model, **job.solver.as_dict(), "lowpass_hz": compiled.lowpass_hz,
            "statistic": statistic, "realisations": n_r, "track": [job.track.left, job.track.right],
            "n_modes": b.n_modes, "frequencies_hz": b.frequencies_hz.tolist(), "damping": b.damping.tolist(),
            "bridge_source": bridge_source, "tbi_core": _core.__version__}
    if job.solver.method == "newmark":
        meta["newmark_gamma_beta"] = [job.solver.gamma, job.solver.beta]
    if isinstance(job, VbiJob):
        meta.update(irregularity=None if job.irregularity is None else job.irregularity.describe(),
                    irregularity_seeds=job.seeds(), half_gauge_m=job.compile().half_gauge_m,
                    kinematics=job.kinematics)
        if n_r == 1:
            meta["vehicle"] = vehicle_indices([[runs[i][j][0] for j in range(n_v)] for i in range(n_t)])
    return SpeedSweep(train_names=[t.name for t in job.trains], speeds_kmh=np.asarray(plan.speeds_kmh),
                      labels=compiled.labels, max_acceleration=stat_a, max_displacement=stat_d,
                      warnings=[(w[0], w[1]) for w in warnings], meta=meta, static_displacement=static,
                      realisations=samples if n_r > 1 else None, vehicle=vehicle,
                      point_xy_m=b.output_coordinates(job.outputs, job.track))


#: The vehicle indices of a VBI run in :func:`vehicle_indices`, in order.
VEHICLE_INDICES = ("max_abs_car_body_acceleration_m_s2", "comfort_level", "max_sperling_wz", "max_unloading_ratio",
                   "unloading_verdict", "min_wheel_force_n")


def vehicle_indices(records: list[list[dict]]) -> dict[str, list[list]]:
    """The vehicle indices of VBI records ``[train][speed]``, each a (n_trains, n_speeds) nested
    list over the train's car bodies or wheels, as
    :meth:`tbi.vehicle_response.VehicleResponse.summary` gives them for one passage:
    ``max_abs_car_body_acceleration_m_s2`` and its EN 1990 A2 ``comfort_level``,
    ``max_sperling_wz`` (None if the records hold no Wz or the record is under 2 s),
    ``max_unloading_ratio`` ΔP/P̄ and its ``unloading_verdict`` (seed 001 Eq. 17),
    ``min_wheel_force_n`` [N] (None if the records predate it)."""
    out: dict[str, list[list]] = {k: [] for k in VEHICLE_INDICES}
    for row in records:
        for k in VEHICLE_INDICES:
            out[k].append([])
        for rec in row:
            body = max(rec["max_car_body_acceleration_m_s2"])
            ratio = max(rec["max_wheel_unloading"])
            wz = rec.get("sperling_wz")
            force = rec.get("min_wheel_force_n")
            values = (body, comfort_level(body), None if not wz else max(wz), ratio, unloading_verdict(ratio),
                      None if force is None else min(force))
            for k, v in zip(VEHICLE_INDICES, values):
                out[k][-1].append(v)
    return out
