"""Vehicle–bridge interaction (VBI) runs of a fleet over one bridge in the Rust core, reduced to
deck peaks and vehicle peaks (max |a| of each car body, max ΔP/P̄ and min force of each wheel,
on request the Sperling Wz of each car body).

A :class:`VbiJob` is the VBI counterpart of :class:`tbi.sweep.engine.TlmJob`: plain, picklable
data (mode data, damping, mode selection, outputs, track, multibody trains as catalogue names or
data-file text, solver options, the irregularity and its number of realisations) that compiles
to the same core objects here or on a Dask worker, so records are the same bit for bit.

Irregularity realisations: realisation r is the spectral profile of seed ``seed + r``. Each
train gets its own copy of every profile, generated over exactly the x-range that
:func:`tbi.simulate` would generate for that train (from its last axle at t = 0; the far end at
the sweep's highest speed). The profile's harmonics are cosines of the absolute position and
its quintic Hermite interpolation is local, so the end of the range changes nothing: every
record equals a single ``tbi.simulate(..., model="vbi", irregularity=Irregularity(seed=seed + r))``
passage bit for bit (tests/test_sweep_vbi_config.py).
"""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from .. import _core
from ..bridge import Bridge, Track
from ..indices.sperling import LOWEST_FREQUENCY_HZ, sperling_index
from ..io.modedata import ModeData
from ..quasi_static import moving_load_args
from ..track import Irregularity
from ..trains.vbi_train import VbiTrain
from ..vbi import profile_range, track_half_gauge
from .engine import SolverOptions, TrainSpec, compile_bridge, compiled, feed

#: Callback of a finished VBI run: (index in the batch, max |acc| (np,), max |disp| (np,),
#: steps, t_exit, max |car-body acc| (n_bodies,), max ΔP/P̄ (2 n_wheelsets,), min wheel force
#: [N] (2 n_wheelsets,), Sperling Wz (n_bodies,) or None).
VbiRecordCallback = Callable[[int, np.ndarray, np.ndarray, int, float, np.ndarray, np.ndarray, np.ndarray,
                              "list[float] | None"], None]


@dataclass(frozen=True)
class VbiTrainSpec:
    """A multibody train as plain data: a VBI catalogue name, the text of a VBI data file
    (``pick`` one train of several), or the arguments of :meth:`tbi.trains.VbiTrain.from_matrices`
    (:meth:`from_matrices`); ``origin`` says where it came from (not hashed)."""

    name: str
    catalogue: str | None = None
    toml: str | None = None
    pick: str | None = None
    origin: str = ""
    matrices: dict | None = None

    @classmethod
    def from_matrices(cls, name: str, **matrices) -> "VbiTrainSpec":
        """A user-built vehicle: the keyword arguments of :meth:`tbi.trains.VbiTrain.from_matrices`."""
        spec = cls(name=str(name), matrices=dict(matrices), origin="matrices")
        spec.build()  # fail here, not on a worker
        return spec

    @classmethod
    def of(cls, train) -> "VbiTrainSpec":
        """From a :class:`tbi.trains.VbiTrain` of the catalogue or of a data file."""
        source = str(getattr(train, "source", ""))
        if source.startswith("tbi VBI catalogue"):
            return cls(name=str(train.name), catalogue=str(train.name), origin=source)
        path = Path(source)
        if source and path.is_file():
            return cls(name=str(train.name), toml=path.read_text(encoding="utf-8"), pick=str(train.name),
                       origin=source)
        raise ValueError(f"VBI train {train.name!r}: a sweep needs a catalogue train, one read from a data file "
                         f"(tbi.trains.load_vbi_train) or a VbiTrainSpec.from_matrices(...), got one from "
                         f"{source or 'nowhere'!r}")

    def build(self) -> VbiTrain:
        if self.catalogue is not None:
            return VbiTrain.from_catalogue(self.catalogue)
        if self.matrices is not None:
            return VbiTrain.from_matrices(self.name, **self.matrices)
        if self.toml is None:
            raise ValueError(f"VBI train {self.name!r}: give a catalogue name, a data file's text or matrices")
        return VbiTrain.from_toml(self.toml, file=self.origin or "<string>", name=self.pick)

    def coach_length_m(self) -> float | None:
        """The regular coach length D of an HSLM-A train (for resonance speeds), else None."""
        return TrainSpec(self.name, (), ()).coach_length_m()


@dataclass
class VbiJob:
    """VBI runs of a fleet over one bridge: all the inputs, as picklable data.

    ``irregularity`` None means smooth rails (one realisation); ``max_speed_kmh`` sets the far
    end of the irregularity profiles (the highest speed the job will run).
    """

    modes: ModeData
    damping: np.ndarray
    mode_index: np.ndarray
    outputs: list | None
    track: Track
    trains: list[VbiTrainSpec]
    solver: SolverOptions
    irregularity: Irregularity | None
    realisations: int
    max_speed_kmh: float
    half_gauge_m: float | None = None
    use_rotations: bool = True
    #: The wheel–rail contact kinematics, one of ``tbi._core.CONTACT_KINEMATICS``.
    kinematics: str = "exact"
    name: str = "bridge"
    _digest: str | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.solver.method != "newmark":
            raise ValueError(f"method: {self.solver.method!r}; the coupled VBI model is integrated by Newmark only")
        if self.realisations < 1:
            raise ValueError(f"realisations: {self.realisations}, expected >= 1")
        if self.realisations > 1 and (self.irregularity is None or self.irregularity.file is not None):
            raise ValueError("several realisations need a spectral irregularity (smooth rails and a measured "
                             "profile are one realisation)")

    @classmethod
    def from_bridge(cls, bridge: Bridge, trains: Sequence, *, max_speed_kmh: float, outputs=None,
                    track: Track | None = None, solver: SolverOptions = SolverOptions(),
                    irregularity: Irregularity | None = None, realisations: int = 1,
                    half_gauge_m: float | None = None, name: str | None = None,
                    kinematics: str = "exact") -> "VbiJob":
        """The job of ``trains`` (tbi.trains.VbiTrain or VbiTrainSpec) over ``bridge`` as it is."""
        track = track or bridge.default_track()
        specs = [t if isinstance(t, VbiTrainSpec) else VbiTrainSpec.of(t) for t in trains]
        if not specs:
            raise ValueError("a sweep needs at least one train")
        if outputs is not None and isinstance(outputs, (str, float, int, tuple)):
            outputs = [outputs]
        return cls(modes=bridge.modes, damping=np.asarray(bridge.damping, float), mode_index=bridge.mode_index,
                   outputs=None if outputs is None else list(outputs), track=track, trains=specs, solver=solver,
                   irregularity=irregularity, realisations=int(realisations), max_speed_kmh=float(max_speed_kmh),
                   half_gauge_m=half_gauge_m, use_rotations=bridge._use_rotations, kinematics=str(kinematics),
                   name=name or (bridge.source or "bridge"))

    def seeds(self) -> list[int | None]:
        """The seed of each realisation (None: smooth rails or a measured profile)."""
        if self.irregularity is None or self.irregularity.file is not None:
            return [None]
        return [int(self.irregularity.seed) + r for r in range(self.realisations)]

    def realisation(self, r: int) -> Irregularity | None:
        """The :class:`Irregularity` of realisation ``r`` (as :func:`tbi.simulate` takes it)."""
        if self.irregularity is None:
            return None
        return _realised(self.irregularity, r)

    def digest(self) -> str:
        """SHA-256 of everything that determines the records (not the name): the trains by
        their matrices, the irregularity by its parameters (a measured one by its file's bytes)."""
        if self._digest is None:
            h = hashlib.sha256()
            modes = {k: v for k, v in vars(self.modes).items() if k != "source"}
            trains = []
            for spec in self.trains:
                t = spec.build()
                trains.append({"name": t.name, "matrices": t.matrices(), "axles": t.axle_distances_m,
                               "car_bodies": t.car_body_labels})
            irr = None
            if self.irregularity is not None:
                irr = self.irregularity.describe()
                if self.irregularity.file is not None:
                    irr["bytes"] = hashlib.sha256(Path(self.irregularity.file).read_bytes()).hexdigest()
            feed(h, {"model": "vbi", "modes": modes, "damping": self.damping, "mode_index": self.mode_index,
                     "outputs": self.outputs, "track": self.track, "trains": trains,
                     "solver": self.solver.as_dict(), "irregularity": irr, "realisations": self.realisations,
                     "max_speed_kmh": self.max_speed_kmh, "half_gauge_m": self.half_gauge_m,
                     "use_rotations": self.use_rotations, "kinematics": self.kinematics})
            self._digest = h.hexdigest()
        return self._digest

    def compile(self) -> "CompiledVbiJob":
        """The core objects of the job, cached per process (a Dask worker builds them once)."""
        return compiled(self.digest(), lambda: CompiledVbiJob.build(self))

    def run_planned(self, runs: Sequence[tuple[int, float, int]], on_record: "VbiRecordCallback", *,
                    n_threads: int | None = None, sperling: bool = False) -> dict:
        """:func:`run_vbi_runs` of planned runs (train index, speed [km/h], realisation)."""
        return run_vbi_runs(self.compile(), runs, on_record, n_threads=n_threads, sperling=sperling)


def _realised(irregularity: Irregularity, r: int) -> Irregularity:
    """Realisation ``r`` of a spectral irregularity (seed + r); a measured one is its only realisation."""
    if irregularity.file is not None:
        return irregularity
    return dataclasses.replace(irregularity, seed=int(irregularity.seed) + r)


@dataclass
class CompiledVbiJob:
    """A VBI job's bridge, output points, core trains, irregularity profiles (per train and
    realisation, or one zero profile), half gauge and low-pass sections.

    ``train_args`` holds the static axle loads of each train in the form the moving-load
    kernel takes, for the quasi-static deflection (DAF) and the code-rule warnings."""

    job: VbiJob
    bridge: Bridge
    points: _core.OutputPoints
    trains: list
    core_trains: list
    profiles: list
    half_gauge_m: float
    train_args: list
    sos: np.ndarray | None
    lowpass_hz: float | None
    static_loads: list = field(default_factory=list)

    @classmethod
    def build(cls, job: VbiJob) -> "CompiledVbiJob":
        bridge, points, sos, cutoff = compile_bridge(job)
        trains = [spec.build() for spec in job.trains]
        track = job.track
        half = track_half_gauge(bridge, track) if job.half_gauge_m is None else float(job.half_gauge_m)
        if job.irregularity is None:
            profiles = [_core.IrregularityProfile.zero()]
        else:
            s = job.solver
            irregularity = job.irregularity
            profiles = [_realised(irregularity, r).profile(*profile_range(bridge, t, track, job.max_speed_kmh / 3.6,
                                                                   s.tail_s, s.x_start))
                        for t in trains for r in range(job.realisations)]
        train_args = [moving_load_args(t.name, t.axle_positions_m, t.axle_loads_n, track, t.rail_share)
                      for t in trains]
        # Per train: each wheel's static load and its wheelset's mean (wheelset by wheelset, right then left).
        static = [np.asarray(t.static_wheel_loads(half), float) for t in trains]
        static_loads = [(w.ravel(), np.repeat(w.mean(axis=1), 2)) for w in static]
        return cls(job=job, bridge=bridge, points=points, trains=trains, core_trains=[t._core for t in trains],
                   profiles=profiles, half_gauge_m=half, train_args=train_args, sos=sos, lowpass_hz=cutoff,
                   static_loads=static_loads)

    @property
    def labels(self) -> list[str]:
        return list(self.points.labels)

    def car_body_labels(self, train_index: int) -> list[str]:
        return list(self.trains[train_index].car_body_labels)

    def unloading_to_wheelset_mean(self, train_index: int, ratio: np.ndarray) -> np.ndarray:
        """The kernel's max ΔP/P̄ per wheel, with P̄ each wheel's own static load, re-expressed
        with P̄ the mean static wheel load of the wheelset (seed 001 §4.2.2, as
        :meth:`tbi.vehicle_response.VehicleResponse.unloading_ratio`): both are 1 − min P / P̄,
        so r̄ = 1 − (P̄₀/P̄)(1 − r₀). Wheels whose two loads coincide (laterally symmetric
        vehicles: every shipped train) keep the kernel's value bit for bit."""
        p0, p_bar = self.static_loads[train_index]
        out = np.array(ratio, dtype=float)
        odd = p0 != p_bar
        out[odd] = 1.0 - (p0[odd] / p_bar[odd]) * (1.0 - out[odd])
        return out

    def profile_index(self, train_index: int, realisation: int) -> int:
        if self.job.irregularity is None:
            return 0
        return train_index * self.job.realisations + realisation


def run_vbi_runs(compiled: CompiledVbiJob, runs: Sequence[tuple[int, float, int]], on_record: VbiRecordCallback, *,
                 n_threads: int | None = None, sperling: bool = False) -> dict:
    """Runs (train index, speed [km/h], realisation) in parallel in the core; ``on_record`` is
    called in this thread for each finished run, in completion order (Ctrl-C as
    :func:`tbi.sweep.engine.run_runs`). Returns {"completed": n}.

    ``sperling``: the core hands back each run's car-body accelerations and ``on_record`` gets
    the vertical Sperling Wz of each car body over the whole record
    (:meth:`tbi.vehicle_response.VehicleResponse.sperling`; None for records under 2 s); the
    history is dropped once Wz is computed. Otherwise Wz is None."""
    job, s = compiled.job, compiled.job.solver
    trains = [i for i, _, _ in runs]
    core_runs = []
    for i, v, r in runs:
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"speed must be finite and positive, got {v} km/h")
        if not 0 <= i < len(compiled.core_trains):
            raise ValueError(f"train index {i}: the job has {len(compiled.core_trains)} trains")
        if not 0 <= r < job.realisations:
            raise ValueError(f"realisation {r}: the job has {job.realisations}")
        if v > job.max_speed_kmh * (1 + 1e-12):
            raise ValueError(f"speed {v} km/h is above the job's max_speed_kmh = {job.max_speed_kmh} "
                             "(the irregularity profiles end there)")
        core_runs.append((int(i), float(v) / 3.6, compiled.profile_index(int(i), int(r))))

    def deliver(k: int, r: _core.RunRecord) -> None:
        series, unloading = r.car_body_acceleration, r.max_wheel_unloading
        if r.max_car_body_acceleration is None or unloading is None or r.min_wheel_force is None:
            raise RuntimeError("the VBI kernel returned a record without vehicle peaks")
        wz = None
        if series is not None and r.n_steps * s.dt * LOWEST_FREQUENCY_HZ >= 1.0:
            wz = sperling_index(series, dt=float(s.dt), direction="vertical").wz.tolist()
        on_record(k, r.max_acceleration, r.max_displacement, r.n_steps, r.t_exit, r.max_car_body_acceleration,
                  compiled.unloading_to_wheelset_mean(trains[k], unloading), r.min_wheel_force, wz)

    summary = _core.sweep_vbi(
        compiled.bridge._core, compiled.points, trains=compiled.core_trains, profiles=compiled.profiles,
        left_rail=job.track.left, right_rail=job.track.right, runs=core_runs, dt=float(s.dt), gamma=float(s.gamma),
        beta=float(s.beta), tail_s=float(s.tail_s), x_start=s.x_start, half_gauge=compiled.half_gauge_m,
        lowpass_sos=compiled.sos, n_threads=n_threads, on_record=deliver, car_body_series=bool(sperling),
        kinematics=job.kinematics)
    return {"completed": summary.completed}
