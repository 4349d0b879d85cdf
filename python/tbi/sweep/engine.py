"""Moving-load (TLM) runs of a fleet over one bridge in the Rust core, reduced to deck peaks.

A :class:`TlmJob` holds everything the runs need in plain, picklable data (the mode data,
damping, mode selection, output points, track, trains, solver options), so that the same job
compiles to the same core objects in this process or on a Dask worker — and so gives the same
records bit for bit. :func:`run_runs` hands a batch of (train, speed) runs to the core, which
runs them in parallel (rayon) and calls back for each finished run.
"""

from __future__ import annotations

import hashlib
import logging
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import numpy as np

from .. import _core
from ..bridge import Bridge, Track
from ..codes import mode_cutoff_hz
from ..io.modedata import ModeData
from ..quasi_static import STEP_M as QUASI_STATIC_STEP_M, moving_load_args
from ..simulate import METHODS

log = logging.getLogger(__name__)

#: Callback of a finished run: (index in the batch, max |acc| (np,), max |disp| (np,), steps, t_exit).
RecordCallback = Callable[[int, np.ndarray, np.ndarray, int, float], None]


@dataclass(frozen=True)
class SolverOptions:
    """Time integration and evaluation settings shared by every run (as :func:`tbi.simulate`).

    ``gamma``, ``beta``: Newmark parameters; a conditionally stable ``beta`` (e.g. 1/12,
    Fox–Goodwin) is checked against dt by the core (ValueError naming the frequency bound and the
    largest admissible dt), see :func:`tbi.simulate`."""

    dt: float = 1e-3
    method: str = "newmark"
    gamma: float = 0.5
    beta: float = 0.25
    tail_s: float = 1.0
    x_start: float | None = None
    lowpass_hz: float | str | None = None

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method: {self.method!r}, expected one of {METHODS}")
        if self.lowpass_hz is not None and self.lowpass_hz != "en1990":
            if not float(self.lowpass_hz) > 0:
                raise ValueError(f"lowpass_hz: {self.lowpass_hz!r}, expected a positive frequency or 'en1990'")

    def as_dict(self) -> dict:
        return {"dt": self.dt, "method": self.method, "gamma": self.gamma, "beta": self.beta,
                "tail_s": self.tail_s, "x_start": self.x_start, "lowpass_hz": self.lowpass_hz}


@dataclass(frozen=True)
class TrainSpec:
    """A moving-load train as plain data: name, axle positions behind the first [m], loads [N],
    share of each load on the left rail."""

    name: str
    positions_m: tuple[float, ...]
    loads_n: tuple[float, ...]
    rail_share: float = 0.5

    @classmethod
    def of(cls, train, default_share: float = 0.5) -> "TrainSpec":
        """From a :class:`tbi.trains.AxleTrain` (or anything with its attributes)."""
        return cls(str(train.name), tuple(np.asarray(train.axle_positions_m, float).tolist()),
                   tuple(np.asarray(train.axle_loads_n, float).tolist()),
                   float(getattr(train, "rail_share", default_share)))

    def coach_length_m(self) -> float | None:
        """The regular coach length D of an HSLM-A train (for resonance speeds), else None."""
        name = self.name.upper()
        if name.startswith("HSLM-A") and name[6:].isdigit():
            from ..trains.hslm import hslm_a_parameters

            return float(hslm_a_parameters(int(name[6:])).coach_length_m)
        return None


@dataclass
class TlmJob:
    """Moving-load runs of a fleet over one bridge: all the inputs, as picklable data."""

    modes: ModeData
    damping: np.ndarray
    mode_index: np.ndarray
    outputs: list | None
    track: Track
    trains: list[TrainSpec]
    solver: SolverOptions
    use_rotations: bool = True
    name: str = "bridge"
    _digest: str | None = field(default=None, repr=False, compare=False)

    @classmethod
    def from_bridge(cls, bridge: Bridge, trains: Sequence, *, outputs=None, track: Track | None = None,
                    solver: SolverOptions = SolverOptions(), name: str | None = None) -> "TlmJob":
        """The job of ``trains`` (AxleTrain or TrainSpec) over ``bridge`` as it is (damping, modes kept)."""
        track = track or bridge.default_track()
        specs = [t if isinstance(t, TrainSpec) else TrainSpec.of(t, track.left_share) for t in trains]
        if not specs:
            raise ValueError("a sweep needs at least one train")
        if outputs is not None and isinstance(outputs, (str, float, int, tuple)):
            outputs = [outputs]
        return cls(modes=bridge.modes, damping=np.asarray(bridge.damping, float), mode_index=bridge.mode_index,
                   outputs=None if outputs is None else list(outputs), track=track, trains=specs, solver=solver,
                   use_rotations=bridge._use_rotations, name=name or (bridge.source or "bridge"))

    def digest(self) -> str:
        """SHA-256 of everything that determines the records (not the name)."""
        if self._digest is None:
            h = hashlib.sha256()
            # The mode data without its source path: the same modes read from elsewhere resume.
            modes = {k: v for k, v in vars(self.modes).items() if k != "source"}
            feed(h, {"modes": modes, "damping": self.damping, "mode_index": self.mode_index,
                     "outputs": self.outputs, "track": self.track, "trains": self.trains,
                     "solver": self.solver.as_dict(), "use_rotations": self.use_rotations})
            self._digest = h.hexdigest()
        return self._digest

    def compile(self) -> "CompiledJob":
        """The core objects of the job, cached per process (a Dask worker builds them once)."""
        return compiled(self.digest(), lambda: CompiledJob.build(self))

    def run_planned(self, runs: Sequence[tuple[int, float, int]], on_record: RecordCallback, *,
                    n_threads: int | None = None) -> dict:
        """:func:`run_runs` of planned runs (train index, speed [km/h], realisation); moving
        loads have one realisation, so it is not used."""
        return run_runs(self.compile(), [(i, v) for i, v, _ in runs], on_record, n_threads=n_threads)


_COMPILED: OrderedDict[str, object] = OrderedDict()
_COMPILED_MAX = 4


def compiled(digest: str, build: Callable[[], object]):
    """The compiled job of ``digest`` from the per-process cache (the last few jobs, TLM or
    VBI), built by ``build()`` on a miss."""
    hit = _COMPILED.get(digest)
    if hit is None:
        hit = build()
        _COMPILED[digest] = hit
        while len(_COMPILED) > _COMPILED_MAX:
            _COMPILED.popitem(last=False)
    else:
        _COMPILED.move_to_end(digest)
    return hit


@dataclass
class CompiledJob:
    """A job's bridge, output points, core train arguments and low-pass sections."""

    job: TlmJob
    bridge: Bridge
    points: _core.OutputPoints
    train_args: list
    sos: np.ndarray | None
    lowpass_hz: float | None

    @classmethod
    def build(cls, job: TlmJob) -> "CompiledJob":
        bridge, points, sos, cutoff = compile_bridge(job)
        train_args = [moving_load_args(t.name, t.positions_m, t.loads_n, job.track, t.rail_share)
                      for t in job.trains]
        return cls(job=job, bridge=bridge, points=points, train_args=train_args, sos=sos, lowpass_hz=cutoff)

    @property
    def labels(self) -> list[str]:
        return list(self.points.labels)


def compile_bridge(job) -> tuple[Bridge, _core.OutputPoints, np.ndarray | None, float | None]:
    """The bridge, output points and low-pass sections (and cut-off [Hz]) of a job (anything
    with modes, damping, mode_index, use_rotations, outputs, track and solver)."""
    m = job.modes.n_modes
    full = np.full(m, np.nan)
    full[job.mode_index] = job.damping
    # Modes left out get a placeholder damping that no run sees.
    bridge = Bridge(job.modes, damping=np.where(np.isnan(full), 0.0, full), use_rotations=job.use_rotations)
    if not np.array_equal(job.mode_index, np.arange(m)):
        bridge = bridge.with_modes(job.mode_index.tolist())
    points = bridge.output_points(job.outputs, job.track)
    sos, cutoff = None, None
    s = job.solver
    if s.lowpass_hz is not None:
        from ..signal import _butterworth

        cutoff = mode_cutoff_hz(bridge.frequencies_hz) if s.lowpass_hz == "en1990" else float(s.lowpass_hz)
        # The same design as tbi.signal.lowpass, so records equal filtered tbi.simulate results.
        sos = np.ascontiguousarray(_butterworth(float(cutoff), float(s.dt)))
    return bridge, points, sos, cutoff


class _HasSolver(Protocol):
    @property
    def solver(self) -> SolverOptions: ...


class CompiledFleet(Protocol):
    """What the moving-load kernel needs of a compiled job: a :class:`CompiledJob`, or a VBI job's
    compiled form with its trains' static axle loads (the quasi-static deflection and code rules)."""

    @property
    def job(self) -> _HasSolver: ...
    @property
    def bridge(self) -> Bridge: ...
    @property
    def points(self) -> _core.OutputPoints: ...
    @property
    def train_args(self) -> list: ...
    @property
    def sos(self) -> np.ndarray | None: ...


def run_runs(compiled: CompiledFleet, runs: Sequence[tuple[int, float]], on_record: RecordCallback, *,
             n_threads: int | None = None) -> dict:
    """Runs (train index, speed [km/h]) in parallel in the core; ``on_record`` is called in this
    thread for each finished run, in completion order.

    Ctrl-C stops the workers at their next block of steps; the runs finished meanwhile are still
    delivered, then KeyboardInterrupt is raised. Returns {"completed": n, "warnings": [...]}.
    """
    s = compiled.job.solver
    core_runs = [(int(i), float(v) / 3.6) for i, v in runs]
    for i, v in runs:
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"speed must be finite and positive, got {v} km/h")
        if not 0 <= i < len(compiled.train_args):
            raise ValueError(f"train index {i}: the job has {len(compiled.train_args)} trains")
    summary = _core.sweep_moving_loads(
        compiled.bridge._core, compiled.points, trains=compiled.train_args, runs=core_runs, dt=float(s.dt),
        method=s.method, gamma=float(s.gamma), beta=float(s.beta), tail_s=float(s.tail_s), x_start=s.x_start,
        lowpass_sos=compiled.sos, n_threads=n_threads,
        on_record=lambda i, r: on_record(i, r.max_acceleration, r.max_displacement, r.n_steps, r.t_exit))
    return {"completed": summary.completed, "warnings": summary.warnings}


def static_peaks(compiled: CompiledFleet, train_index: int) -> np.ndarray:
    """(n_points,) peak quasi-static deflection of a train [m], the train stepped over the bridge
    by :data:`STATIC_STEP_M`."""
    return _core.quasi_static_peaks(compiled.bridge._core, compiled.points, train=compiled.train_args[train_index],
                                    dx=STATIC_STEP_M, x_start=compiled.job.solver.x_start)


#: Position step of the quasi-static runs [m] (the same as :func:`tbi.quasi_static_peaks`).
STATIC_STEP_M = QUASI_STATIC_STEP_M


def feed(h, obj) -> None:
    """Update hash ``h`` with a canonical encoding of ``obj`` (dicts, sequences, arrays,
    dataclasses, ModeData, scalars): equal inputs, equal digests, across processes."""
    import dataclasses

    if obj is None or isinstance(obj, (bool, int, float, str)):
        h.update(repr((type(obj).__name__, obj)).encode())
    elif isinstance(obj, np.ndarray):
        a = np.ascontiguousarray(obj)
        h.update(f"nd{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    elif isinstance(obj, np.generic):
        feed(h, obj.item())
    elif isinstance(obj, dict):
        h.update(b"{")
        for k in sorted(obj, key=str):
            feed(h, str(k))
            feed(h, obj[k])
        h.update(b"}")
    elif isinstance(obj, (list, tuple)):
        h.update(f"[{len(obj)}".encode())
        for v in obj:
            feed(h, v)
        h.update(b"]")
    elif dataclasses.is_dataclass(obj):
        h.update(type(obj).__name__.encode())
        feed(h, {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj) if not f.name.startswith("_")})
    else:
        raise TypeError(f"cannot hash a {type(obj).__name__} for the sweep digest")
