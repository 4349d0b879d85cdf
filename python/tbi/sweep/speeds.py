"""Every train at every speed over one bridge, in memory: :func:`sweep_speeds`, the Python face
of the sweep runner for moving-load and multibody trains alike."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ..bridge import Bridge, Track
from ..track import Irregularity
from .engine import SolverOptions, TlmJob
from .plan import SweepPlan
from .result import SpeedSweep
from .runner import run_in_memory
from .vbi_job import VbiJob


def train_model(trains: Sequence) -> str:
    """"vbi" when every train is multibody (:class:`tbi.trains.VbiTrain`), "tlm" when none is."""
    kinds = {"vbi" if getattr(t, "model", "tlm") == "vbi" else "tlm" for t in trains}
    if len(kinds) > 1:
        raise ValueError("trains: moving-load and multibody (model='vbi') trains cannot share a sweep")
    return kinds.pop() if kinds else "tlm"


def sweep_speeds(bridge: Bridge, trains: Sequence, speeds_kmh: Sequence[float], *, outputs=None,
                 progress: Callable[[int, int], None] | None = None, n_threads: int | None = None,
                 track: Track | None = None, model: str | None = None, irregularity: Irregularity | None = None,
                 half_gauge_m: float | None = None, sperling: bool = True, kinematics: str | None = None,
                 **simulate_options) -> SpeedSweep:
    """Simulate every train at every speed [km/h]; the peaks at the outputs.

    The runs go to the Rust core in parallel on ``n_threads`` threads (default: all cores) and
    each reduces to max |a| and max |w| per output point without keeping the histories.
    ``simulate_options`` are those of :func:`tbi.simulate` (dt, method, gamma, beta, tail_s,
    x_start, lowpass_hz). ``progress(done, total)`` is called after each run.

    The model follows the trains (or ``model``): moving loads (:class:`tbi.trains.AxleTrain`),
    whose peaks equal those of :func:`tbi.simulate` to rounding (1e-12); or multibody trains
    (:class:`tbi.trains.VbiTrain`, Newmark only) coupled to the bridge over ``irregularity``
    (None: smooth rails) with half gauge ``half_gauge_m`` [m] (default from the track) and the
    contact ``kinematics`` of :func:`tbi.simulate` (default ``"exact"``), run
    four at a time in the lane kernel (:class:`tbi.sweep.VbiJob`): peaks equal to those of
    :func:`tbi.simulate` to 1e-9 (deck) and 2e-6 (vehicle) relative. A VBI sweep adds the
    vehicle peaks (:attr:`SpeedSweep.vehicle`) and the indices of each run in
    ``meta["vehicle"]``, each (n_trains, n_speeds) nested lists over the train's car bodies or
    wheels: ``max_abs_car_body_acceleration_m_s2`` and its EN 1990 A2 ``comfort_level``,
    ``max_sperling_wz`` (None for records under 2 s, or with ``sperling=False``, which skips the
    car-body histories it needs), ``max_unloading_ratio`` ΔP/P̄ and its ``unloading_verdict``
    (seed 001 Eq. 17), ``min_wheel_force_n`` [N] (as
    :meth:`tbi.vehicle_response.VehicleResponse.summary`).
    """
    unknown = set(simulate_options) - set(SolverOptions.__dataclass_fields__)
    if unknown:
        raise TypeError(f"sweep_speeds: unexpected option(s) {sorted(unknown)}")
    speeds = np.asarray(speeds_kmh, dtype=float).ravel()
    if speeds.size == 0:
        raise ValueError("speeds_kmh: empty")
    model = train_model(trains) if model is None else model
    if model not in ("tlm", "vbi"):
        raise ValueError(f"model: {model!r}, expected 'tlm' or 'vbi'")
    solver = SolverOptions(**simulate_options)
    job: TlmJob | VbiJob
    if model == "vbi":
        job = VbiJob.from_bridge(bridge, trains, max_speed_kmh=float(speeds.max()), outputs=outputs, track=track,
                                 solver=solver, irregularity=irregularity, half_gauge_m=half_gauge_m,
                                 kinematics="exact" if kinematics is None else kinematics)
    else:
        if irregularity is not None or half_gauge_m is not None or kinematics is not None:
            raise ValueError("irregularity, half_gauge_m, kinematics: track irregularities and wheelsets need model='vbi' "
                             "and multibody trains")
        job = TlmJob.from_bridge(bridge, trains, outputs=outputs, track=track, solver=solver)
    plan = SweepPlan(jobs={job.name: job}, speeds_kmh=[float(v) for v in speeds], realisations=1, model=model)
    return run_in_memory(plan, threads=n_threads, progress=progress, sperling=sperling and model == "vbi",
                         bridge_source=bridge.source)
