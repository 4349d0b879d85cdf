"""The model a user compares with measurements: bridge + trains + solver settings + effects.

``Model`` wraps either a beam FE model (:class:`tbi.fe.BeamModel`, optionally with joint springs)
or a set of modes (:class:`tbi.io.ModeData`, e.g. from a mode file), the trains by name, the
modal damping, the mode cut-off and the time step. :meth:`Model.simulate` runs one measured
passage with the passage's train, speed and direction and returns the signals at the passage's
sensors. :meth:`Model.with_effect` returns a new model with a candidate effect applied; derived
models share one cache, so FE variants (keyed by their value) and bridges are solved once.
"""

from __future__ import annotations

import logging
import warnings
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np
from scipy import signal as sg

from .. import trains as train_catalogue
from ..bridge import DEFAULT_DAMPING, Bridge, Track
from ..codes import mode_cutoff_hz
from ..errors import InputError
from ..fe import BeamModel
from ..io.modedata import ModeData
from ..measure.passage import Passage
from ..simulate import METHODS, simulate
from .damping import DampingRule
from .effect import AppliedEffect, EffectContext
from .interpolate import UniformCubic
from .registry import get_effect
from .sensors import mirrored, mode_descriptions, sensor_shapes, unsimulated_reason, vehicle_channel
from .static import RailTable, differentiate, residual_displacement, residual_displacement_forces, residual_flexibility
from .structure import SpringFamily, Structure

if TYPE_CHECKING:
    from ..track import Irregularity

log = logging.getLogger(__name__)

#: Model time before the first axle reaches the bridge that is simulated [s] (the bridge is at
#: rest before it: loads off the bridge do nothing).
LEAD_S = 0.05
#: Node set of rail nodes beyond the deck's ends (added by effects such as the load distribution
#: with VBI trains): not part of the bridge's extent, which sets the time origin.
RAIL_APPROACH_SET = "rail_approach"
#: Modes are kept up to this multiple of the EN 1990 acceleration cut-off by default: modes above
#: the comparison band still respond quasi-statically to in-band forcing (docs/diagnosis.md, "Model").
DEFAULT_MODE_FACTOR = 2.0
#: Default time step [s]: 1 ms, or half the measured sample interval if that is smaller.
DEFAULT_DT = 1e-3


@dataclass
class ModelResponse:
    """The model's signals for one passage, on the model's time grid.

    Attributes
    ----------
    t : (nt,) model time [s]; 0 = the first axle reaches the start of the bridge.
    signals : (nt, n_sensors) SI, signed along +axis; NaN columns for unsimulated sensors.
    sensor_ids : the passage's sensors, in order.
    unsimulated : sensor id -> reason, for the columns that are NaN.
    gains, delays_s : (n_sensors,) per-sensor gain [-] and time delay [s] applied when the
        signals are sampled (sensor-level effects set them; no re-simulation).
    speed_m_s : simulated speed [m/s].
    bridge_length_m, train_length_m : for the time windows (first to last axle).
    frequencies_hz, damping : of the simulated modes; mode_labels: "5.5 Hz bending", ...
    warnings : (code, message) from tbi.simulate.
    """

    t: np.ndarray
    signals: np.ndarray
    sensor_ids: list[str]
    unsimulated: dict[str, str]
    speed_m_s: float
    bridge_length_m: float
    train_length_m: float
    frequencies_hz: np.ndarray
    damping: np.ndarray
    mode_labels: list[str]
    # Empty (the default): unit gains and no delays, filled in by __post_init__.
    gains: np.ndarray = field(default_factory=lambda: np.ones(0))
    delays_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    warnings: list = field(default_factory=list)
    _spline: Any = field(default=None, repr=False)

    def __post_init__(self) -> None:
        n = len(self.sensor_ids)
        if len(self.gains) == 0:
            self.gains = np.ones(n)
        if len(self.delays_s) == 0:
            self.delays_s = np.zeros(n)

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    @property
    def windows(self) -> dict[str, tuple[float, float]]:
        """Model-time windows [s]: entry, on the bridge, exit, free decay (docs/diagnosis.md)."""
        v = self.speed_m_s
        lb, lt = self.bridge_length_m, self.train_length_m
        a, b, c = min(lb, lt) / v, max(lb, lt) / v, (lb + lt) / v
        return {"entry": (0.0, a), "on bridge": (a, b), "exit": (b, c), "free decay": (c, float(self.t[-1]))}

    @property
    def t_exit(self) -> float:
        """Model time at which the last axle leaves the bridge [s]."""
        return (self.bridge_length_m + self.train_length_m) / self.speed_m_s

    def spline(self):
        """Interpolant of the signals (built once; Catmull–Rom on the uniform model grid, zero
        outside it — the bridge is at rest before, and the response is simulated past the record)."""
        if self._spline is None:
            self._spline = UniformCubic(float(self.t[0]), self.dt, np.nan_to_num(self.signals))
        return self._spline

    def with_sensor_changes(self, gains=None, delays_s=None) -> "ModelResponse":
        """A copy with other per-sensor gains / delays (the signals and spline are shared)."""
        new = replace(self, gains=self.gains.copy() if gains is None else np.asarray(gains, float),
                      delays_s=self.delays_s.copy() if delays_s is None else np.asarray(delays_s, float))
        new._spline = self._spline
        return new


class _Cache:
    """Solved variants shared by a model and everything derived from it (LRU per kind)."""

    def __init__(self, sizes=(128, 128, 256, 32)) -> None:
        self.modes: OrderedDict = OrderedDict()
        self.bridges: OrderedDict = OrderedDict()
        self.responses: OrderedDict = OrderedDict()
        self.static: OrderedDict = OrderedDict()
        self._sizes = dict(zip(("modes", "bridges", "responses", "static"), sizes))
        self.solves = 0

    def get(self, kind: str, key, make):
        store: OrderedDict = getattr(self, kind)
        try:
            value = store[key]
            store.move_to_end(key)
            return value
        except KeyError:
            pass
        except TypeError:  # unhashable key: compute without caching
            return make()
        value = make()
        store[key] = value
        if len(store) > self._sizes[kind]:
            store.popitem(last=False)
        return value


class Model:
    """A bridge model, the trains and the solver settings, plus applied effects.

    Parameters
    ----------
    structure : a :class:`tbi.fe.BeamModel` or :class:`Structure` (FE model), or
    modes : a :class:`ModeData` (e.g. read from a mode file) — give exactly one.
    damping : modal damping ratio ζ [-], scalar, one per mode, or a :class:`DampingRule` of the
        frequency (e.g. ``DampingRule(0.01, reference_hz=30)``: ζ₀·max(1, f/30 Hz)); default 0.01.
    max_frequency_hz : keep modes up to this [Hz]; default 2 × the EN 1990 cut-off
        max(30 Hz, 1.5 f₁, f₃) of the base model.
    trains : measured train name -> train object (``tbi.trains.AxleTrain``); names not in it
        are looked up in the tbi catalogue.
    dt : time step [s]; default min(1 ms, half the sample interval of the passage).
    method : "exact" (default) or "newmark", as in :func:`tbi.simulate`.
    name : free text for reports.
    ritz_springs : solve variants that differ from the base FE model only in spring stiffnesses
        (bearings, joint springs) by Rayleigh–Ritz (:class:`SpringFamily`, error < 1e-5 in the
        frequencies) instead of a full eigensolve.
    static_correction : add the quasi-static response of the omitted modes at the sensors
        (FE models only; :mod:`tbi.model.static`).
    track_irregularity : the track's vertical profile (a :class:`tbi.track.Irregularity`: a
        measured file, or a spectrum with its seed) for the ``irregularity`` candidate (VBI).
    noise_levels : known noise floors, sensor id or quantity -> σ [SI] within the comparison band
        (used by :func:`tbi.compare.compare` instead of estimating them; ``Processing(noise=...)``
        wins over these).
    """

    def __init__(self, structure: BeamModel | Structure | None = None, modes: ModeData | None = None, *,
                 damping: float | Sequence[float] | DampingRule = DEFAULT_DAMPING,
                 max_frequency_hz: float | None = None,
                 trains: Mapping[str, Any] | None = None, dt: float | None = None, method: str = "exact",
                 name: str = "", effects: Sequence[AppliedEffect] = (), ritz_springs: bool = True,
                 static_correction: bool = True, track_irregularity: Irregularity | None = None,
                 noise_levels: Mapping[str, float] | None = None, _cache: _Cache | None = None) -> None:
        if (structure is None) == (modes is None):
            raise ValueError("Model: give exactly one of structure (a BeamModel) or modes (a ModeData)")
        if isinstance(structure, BeamModel):
            structure = Structure(structure)
        if structure is not None and not isinstance(structure, Structure):
            raise TypeError(f"structure must be a tbi.fe.BeamModel or Structure, got {type(structure).__name__}")
        if modes is not None:
            modes.validate()
        z = np.atleast_1d(np.asarray(damping.zeta0 if isinstance(damping, DampingRule) else damping, float))
        if not np.all(np.isfinite(z)) or np.any(z < 0) or np.any(z >= 1):
            raise ValueError(f"damping ratios must be in [0, 1), got {damping!r}")
        if dt is not None and not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be finite and positive, got {dt!r}")
        if method not in METHODS:
            raise ValueError(f"method: {method!r}, expected one of {', '.join(METHODS)}")
        if max_frequency_hz is not None and not (np.isfinite(max_frequency_hz) and max_frequency_hz > 0):
            raise ValueError(f"max_frequency_hz must be finite and positive, got {max_frequency_hz!r}")
        self.structure = structure
        self.base_modes = modes
        self.damping: float | np.ndarray | DampingRule = (
            damping if isinstance(damping, DampingRule) else float(z[0]) if z.size == 1 else z)
        self.trains = dict(trains or {})
        self.train_refs: dict[str, str] = {}  # name -> catalogue name or file, as in a model file
        self.dt = dt
        self.method = method
        self.name = name or (structure.beam.name if structure is not None
                             else (modes.source if modes is not None else None) or "modes")
        self.effects: tuple[AppliedEffect, ...] = tuple(effects)
        self.ritz_springs = bool(ritz_springs)
        self.static_correction = bool(static_correction)
        self.track_irregularity = track_irregularity
        self.noise_levels: dict[str, float] = {}
        for key, value in dict(noise_levels or {}).items():
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise ValueError(f"noise_levels[{key!r}]: must be a finite positive number, got {value!r}")
            self.noise_levels[str(key)] = float(value)
        self._cache = _cache or _Cache()
        self._max_frequency_hz = max_frequency_hz

    # ------------------------------------------------------------------ variants
    def _derive(self, **changes) -> "Model":
        kw: dict[str, Any] = dict(structure=self.structure, modes=self.base_modes, damping=self.damping,
                  max_frequency_hz=self.max_frequency_hz, trains=self.trains, dt=self.dt, method=self.method,
                  name=self.name, effects=self.effects, ritz_springs=self.ritz_springs,
                  static_correction=self.static_correction, track_irregularity=self.track_irregularity,
                  noise_levels=self.noise_levels, _cache=self._cache)
        kw.update(changes)
        if kw["structure"] is not None:
            kw["modes"] = None
        new = Model(**kw)
        new.train_refs = dict(self.train_refs)
        return new

    def with_effect(self, effect, params: Mapping[str, float] | None = None, **values: float) -> "Model":
        """A new model with ``effect`` applied (replacing an earlier application of the same effect).

        Parameters
        ----------
        effect : an :class:`tbi.model.Effect` or the name of a registered one (:mod:`tbi.model.registry`) ("damping").
        params, values : parameter values, e.g. ``with_effect("damping", zeta=0.02)``; missing
            ones take the effect's null value (no change).
        """
        if isinstance(effect, str):
            effect = get_effect(effect)
        reason = effect.available(self)
        if reason:
            raise ValueError(f"effect {effect.name} cannot be applied: {reason}")
        merged = dict(params or {})
        merged.update(values)
        checked = effect.check_params(merged, self)
        full = {**effect.null_params(self), **checked}
        kept = tuple(a for a in self.effects if a.name != effect.name)
        return self._derive(effects=kept + (AppliedEffect(effect, full),))

    def with_effects(self, applied: Sequence[AppliedEffect]) -> "Model":
        """A new model with exactly these effects (in order) on the same base."""
        return self._derive(effects=tuple(applied))

    def base(self) -> "Model":
        """The model without any effect."""
        return self._derive(effects=())

    def with_settings(self, **changes) -> "Model":
        """A copy with other settings (damping, max_frequency_hz, dt, method, trains, structure)
        and a fresh cache when the structure changes (used for refined 'truth' models)."""
        if "structure" in changes and isinstance(changes["structure"], BeamModel):
            changes["structure"] = Structure(changes["structure"])
        if {"structure", "modes", "max_frequency_hz", "ritz_springs", "static_correction"} & set(changes):
            changes.setdefault("_cache", _Cache())
        return self._derive(**changes)

    @property
    def mean_damping(self) -> float:
        """A representative ζ [-]: the scalar, the mean of a per-mode list, or a rule's ζ₀."""
        if isinstance(self.damping, DampingRule):
            return float(self.damping.zeta0)
        return float(np.mean(self.damping))

    def effect_params(self, name: str) -> dict[str, float] | None:
        for a in self.effects:
            if a.name == name:
                return dict(a.params)
        return None

    # ------------------------------------------------------------------ base properties
    @property
    def is_fe(self) -> bool:
        return self.structure is not None

    @property
    def max_frequency_hz(self) -> float:
        """Highest mode kept [Hz] (resolved from the base model on first use)."""
        if self._max_frequency_hz is None:
            self._max_frequency_hz = DEFAULT_MODE_FACTOR * self.en1990_cutoff_hz()
        return self._max_frequency_hz

    def en1990_cutoff_hz(self) -> float:
        """max(30 Hz, 1.5 f₁, f₃) of the base model (no effects): the comparison band's top."""
        structure = self.structure
        if structure is not None:
            f = self._cache.get("modes", ("cutoff", structure), lambda: structure.beam.solve(n_modes=3))
            return mode_cutoff_hz(f.frequencies_hz)
        return mode_cutoff_hz(self._file_modes().frequencies_hz)

    def _file_modes(self) -> ModeData:
        """The mode data of a mode-file model (a model has either a structure or mode data)."""
        if self.base_modes is None:
            raise ValueError(f"model {self.name!r} is built from a structure and has no mode data of its own")
        return self.base_modes

    def base_frequencies_hz(self) -> np.ndarray:
        """Natural frequencies [Hz] of the base model (no effects) up to :attr:`max_frequency_hz`."""
        if self.structure is not None:
            return self._solve(self.structure).frequencies_hz
        f = self._file_modes().frequencies_hz
        return f[f <= self.max_frequency_hz * (1 + 1e-12)]

    def describe(self) -> str:
        kind = (f"beam FE model, {len(self.structure.beam.spans)} span(s), "
                f"{self.structure.beam.total_length:g} m") if self.structure is not None \
            else f"mode data ({self._file_modes().source or 'in memory'})"
        if isinstance(self.damping, DampingRule):
            z: Any = self.damping.describe()
        else:
            z = self.damping if np.ndim(self.damping) == 0 else f"{np.min(self.damping):.4g}..{np.max(self.damping):.4g}"
        lines = [f"model {self.name!r}: {kind}; damping {z}; modes up to {self.max_frequency_hz:.3g} Hz; "
                 f"method {self.method}"]
        for a in self.effects:
            lines.append(f"  + {a.describe()}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        eff = ", ".join(a.name for a in self.effects)
        return f"Model({self.name!r}{', effects: ' + eff if eff else ''})"

    # ------------------------------------------------------------------ pipeline
    def _ctx(self, passage: Passage) -> EffectContext:
        return EffectContext(passage=passage, model=self)

    def _stage(self, hook: str) -> list[AppliedEffect]:
        return [a for a in self.effects if hook in a.effect.hooks()]

    def _solve(self, structure: Structure) -> ModeData:
        """Modes of ``structure``: exact for the base, Rayleigh–Ritz for spring variants of it."""
        def make():
            self._cache.solves += 1
            base = self.structure
            if self.ritz_springs and base is not None and structure != base:
                family = self._spring_family(base)
                if family.accepts(structure):
                    return family.solve(structure)
            return structure.solve(max_frequency_hz=self.max_frequency_hz)

        return self._cache.get("modes", ("solve", structure, self.max_frequency_hz), make)

    def _spring_family(self, base: Structure) -> SpringFamily:
        def make():
            n_kept = self._solve(base).n_modes
            return SpringFamily(base, self.max_frequency_hz, n_basis=2 * n_kept + 4)

        return self._cache.get("modes", ("family", base, self.max_frequency_hz), make)

    def structure_for(self, passage: Passage) -> Structure | None:
        """The FE structure for ``passage`` after the structure-level effects (None: mode-file model)."""
        if self.structure is None:
            return None
        return self._effects_on(self.structure, passage)

    def _effects_on(self, structure: Structure, passage: Passage) -> Structure:
        """``structure`` after the structure-level effects for ``passage``."""
        ctx = self._ctx(passage)
        for a in self._stage("modify_structure"):
            structure = a.effect.modify_structure(structure, a.params, ctx)
        return structure

    def modes_for(self, passage: Passage) -> tuple[ModeData, tuple]:
        """The mode data for ``passage`` after structure- and mode-level effects, and its cache key."""
        ctx = self._ctx(passage)
        if self.structure is not None:
            structure = self._effects_on(self.structure, passage)
            modes = self._solve(structure)
            key: tuple = ("fe", structure)
        else:
            modes = self._file_modes()
            key = ("file", id(self.base_modes))
        mode_effects = self._stage("modify_modes")
        if mode_effects:
            mkey = key + tuple((a.key(), a.effect.context_key(self)) for a in mode_effects)

            def make():
                m = modes
                for a in mode_effects:
                    m = a.effect.modify_modes(m, a.params, ctx)
                return m

            modes = self._cache.get("modes", mkey, make)
            key = mkey
        return modes, key

    def bridge_for(self, passage: Passage) -> tuple[Bridge, tuple, float | None]:
        """The Bridge for ``passage`` (mirrored for trains towards −x) and its cache key.

        Returns (bridge, key, mirror_sum) where mirror_sum maps x to x' = mirror_sum − x for a
        mirrored bridge (None when not mirrored).
        """
        modes, key = self.modes_for(passage)
        reverse = passage.train.direction == "-X"
        damping = self.damping

        def make():
            m, total = mirrored(modes) if reverse else (modes, None)
            b = Bridge(m, damping=_damping_for(damping, m.n_modes, m.frequencies_hz))
            if self.structure is None:
                b = b.with_modes(max_frequency_hz=self.max_frequency_hz)
            return b, total

        bkey = key + (("mirrored",) if reverse else ()) + (_hashable(damping),)
        bridge, total = self._cache.get("bridges", bkey, make)
        ctx = self._ctx(passage)
        for a in self._stage("modify_bridge"):
            bridge = a.effect.modify_bridge(bridge, a.params, ctx)
        return bridge, bkey, total

    def train_for(self, passage: Passage):
        """The train object for the passage's train name (model trains, else the catalogue)."""
        name = passage.train.name
        if name in self.trains:
            return self.trains[name]
        try:
            return train_catalogue.get(name)
        except (KeyError, ValueError):
            known = sorted(set(self.trains) | set(train_catalogue.catalogue()))
            raise InputError(f"train {name!r} is neither in the model's [trains] table nor in the catalogue "
                             f"(known: {', '.join(known)})", file=passage.source or None, field="train.name") from None

    def track_for(self, bridge: Bridge, passage: Passage) -> Track:
        tr = passage.train.track
        if tr is None:
            return bridge.default_track()
        left, right = f"track{tr}_rail_left", f"track{tr}_rail_right"
        if left in bridge.rail_names and right in bridge.rail_names:
            return Track(left, right)
        if tr in ("1", "A") and {"rail_left", "rail_right"} <= set(bridge.rail_names):
            return Track("rail_left", "rail_right")
        raise InputError(f"track {tr!r}: the model has rails {bridge.rail_names}", file=passage.source or None,
                         field="train.track")

    def simulate(self, passage: Passage, *, speed_factor: float = 1.0, t_end_s: float | None = None) -> ModelResponse:
        """Simulate ``passage`` (its train, speed × ``speed_factor``, direction, sensors).

        Parameters
        ----------
        passage : the measured passage.
        speed_factor : multiplies the passage's nominal speed (the speed correction of the alignment).
        t_end_s : model time [s] the response must reach (default: the record's length after the
            nominal entry, plus 0.6 s: the entry-time search spans ±0.5 s).

        Returns
        -------
        ModelResponse
        """
        if t_end_s is None:
            t_end_s = passage.duration_s - passage.train.entry_time_s + 0.6
        upstream = tuple(a.key() for a in self.effects if set(a.effect.hooks()) - {"modify_response"})
        key = (passage.id, id(passage), float(speed_factor), round(float(t_end_s), 3), upstream,
               _hashable(self.damping), self.max_frequency_hz, self.dt, self.method, self.structure,
               id(self.base_modes))
        response = self._cache.get("responses", key, lambda: self._simulate(passage, speed_factor, t_end_s))
        ctx = self._ctx(passage)
        for a in self._stage("modify_response"):
            response = a.effect.modify_response(response, a.params, ctx)
        return response

    def _simulate(self, passage: Passage, speed_factor: float, t_end_s: float) -> ModelResponse:
        bridge, bkey, mirror_sum = self.bridge_for(passage)
        ctx = self._ctx(passage)
        train = self.train_for(passage)
        for a in self._stage("modify_train"):
            train = a.effect.modify_train(train, a.params, ctx)
        track = self.track_for(bridge, passage)
        x_a, x_b = _deck_extent(bridge, track)
        v = passage.train.speed_m_s * float(speed_factor)
        dt = self.dt or min(DEFAULT_DT, 0.5 / passage.fs_hz)
        lead_m = float(getattr(train, "lead_m", 0.0))  # load points ahead of the first axle
        train_length = float(np.max(train.axle_positions_m)) - 2 * lead_m
        t_exit = (x_b - x_a + train_length) / v
        # Simulated time before the first axle reaches the deck: LEAD_S, or longer (a whole number
        # of steps) when load points run ahead of it (lead_m) or the rails start before the deck
        # and would otherwise already carry a load at the first step.
        rail_start = bridge.rail_extent(track.left)[0]
        needed = (lead_m + x_a - rail_start) / v
        lead_s = LEAD_S if needed < LEAD_S else float(np.ceil((needed + LEAD_S) / dt)) * dt
        x_start = x_a - v * lead_s + lead_m
        # Moving loads unless an effect switches to VBI: a multibody train given in the model's
        # train table runs as its static axle loads until the ``vbi`` effect is added.
        options: dict[str, Any] = dict(dt=dt, method=self.method, track=track, model="tlm")
        for a in self._stage("modify_simulation"):
            options = a.effect.modify_simulation(options, a.params, ctx)
        tail = max(0.0, t_end_s - t_exit) + 0.1
        positions = [(s.x_m, s.y_m) if mirror_sum is None else (mirror_sum - s.x_m, -s.y_m) for s in passage.sensors]
        modes = bridge.modes
        shapes = self._cache.get("bridges", ("shapes", bkey, tuple(bridge.mode_index.tolist()),
                                             tuple(passage.sensors), tuple(positions)),
                                 lambda: sensor_shapes(modes, passage.sensors, bridge.mode_index, positions=positions))
        on_vehicle = [k for k, s in enumerate(passage.sensors) if s.on_vehicle and unsimulated_reason(s) is None]
        if options.get("model") == "vbi":
            # The wheel forces are always kept; the DOF histories only for vehicle channels.
            options.setdefault("record_vehicle", bool(on_vehicle))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = simulate(bridge, train, speed_m_s=v, outputs=[0.5 * (x_a + x_b)], tail_s=tail,
                         x_start=x_start, record_modal=True, **options)
        series = {"displacement": r.q, "velocity": r.qd, "acceleration": r.qdd}
        signals = np.full((r.t.size, len(passage.sensors)), np.nan)
        unsimulated = {}
        vehicle = getattr(r, "vehicle", None)
        for k, s in enumerate(passage.sensors):
            why = unsimulated_reason(s)
            if why is None and s.on_vehicle and vehicle is None:
                why = "vehicle channel: the model runs moving loads, not multibody trains (add the vbi effect)"
            if why:
                unsimulated[s.id] = why
                continue
            signals[:, k] = vehicle_channel(vehicle, s) if s.on_vehicle else series[s.quantity] @ shapes[k]
        table = self._residual_table(passage, mirror_sum is not None, track)
        if table is not None:
            if vehicle is not None:  # VBI: the actual wheel–rail forces load the omitted modes
                u = residual_displacement_forces(table, train.axle_positions_m, vehicle.wheel_forces,
                                                 x_start, v, r.t)
            else:
                u = residual_displacement(table, train, track, x_start, v, r.t)
            order = {"displacement": 0, "velocity": 1, "acceleration": 2}
            simulated = [k for k, s in enumerate(passage.sensors) if s.id not in unsimulated and not s.on_vehicle]
            corr = np.column_stack([differentiate(u[:, j], dt, order[passage.sensors[k].quantity])
                                    for j, k in enumerate(simulated)])
            # The quasi-static response of a kinked influence line has pulses one step wide; like the
            # DAQ's anti-alias filter, a zero-phase low-pass at 0.4 × the sampling rate keeps them
            # from aliasing when the model is sampled at the measured instants (flat in the band).
            signals[:, simulated] += _antialias(corr, dt, passage.fs_hz)
        return ModelResponse(
            t=r.t - lead_s, signals=signals, sensor_ids=passage.sensor_ids, unsimulated=unsimulated, speed_m_s=v,
            bridge_length_m=x_b - x_a, train_length_m=train_length, frequencies_hz=bridge.frequencies_hz.copy(),
            damping=bridge.damping.copy(),
            mode_labels=self._cache.get("bridges", ("labels", bkey, tuple(bridge.mode_index.tolist())),
                                        lambda: mode_descriptions(modes, bridge.mode_index)),
            warnings=[(str(w.message)) for w in caught])


    def _residual_table(self, passage: Passage, mirror: bool, track: Track):
        """Table of the static-correction pseudo-modes along the rails for the passage's simulated
        sensors, or None (mode-file model, no simulated sensor, correction off)."""
        if not (self.static_correction and self.structure is not None):
            return None
        sensors = [s for s in passage.sensors if unsimulated_reason(s) is None and not s.on_vehicle]
        if not sensors:
            return None
        structure = self._effects_on(self.structure, passage)
        points = tuple((s.x_m, s.y_m) for s in sensors)
        static_effects = self._stage("modify_static")
        ctx = self._ctx(passage)

        def base():
            modes = self._solve(structure)
            rows = sensor_shapes(modes, sensors, positions=points)
            return residual_flexibility(structure, modes, rows, list(points))

        base_key = ("static", structure, self.max_frequency_hz, points)
        key = base_key + (tuple((a.key(), a.effect.context_key(self)) for a in static_effects), mirror,
                          passage.train.track, track)

        def make():
            res = self._cache.get("static", base_key, base)
            for a in static_effects:
                res = a.effect.modify_static(res, a.params, ctx)
            if mirror:
                res, _ = mirrored(res)
            return RailTable(Bridge(res, damping=0.0), track)

        return self._cache.get("bridges", key, make)


def _deck_extent(bridge: Bridge, track: Track) -> tuple[float, float]:
    """(start, end) [m] of the deck along the track's left rail: the rail without the approach
    nodes of :data:`RAIL_APPROACH_SET`."""
    modes = bridge.modes
    rail = modes.sets.get(track.left)
    approach = modes.sets.get(RAIL_APPROACH_SET)
    if rail is None or approach is None:
        return bridge.rail_extent(track.left)
    pos = {int(n): i for i, n in enumerate(modes.node_ids)}
    skip = {int(n) for n in approach.node_ids}
    x = modes.coords[[pos[int(n)] for n in rail.node_ids if int(n) not in skip], 0]
    return float(x.min()), float(x.max())


def _antialias(x: np.ndarray, dt: float, fs_hz: float) -> np.ndarray:
    fc = min(0.4 * fs_hz, 0.4 / dt)
    sos = sg.butter(8, fc, btype="low", fs=1.0 / dt, output="sos")
    return sg.sosfiltfilt(sos, x, axis=0)


def _hashable(v):
    if isinstance(v, DampingRule):
        return v
    return tuple(np.atleast_1d(v).tolist()) if np.ndim(v) else float(v)


def _damping_for(damping, n_modes: int, frequencies_hz: np.ndarray | None = None):
    """Scalar damping for every mode; a per-mode list padded with its last value; a rule
    evaluated at the modes' frequencies."""
    if isinstance(damping, DampingRule):
        assert frequencies_hz is not None
        return damping.ratios(np.asarray(frequencies_hz, float)[:n_modes])
    z = np.atleast_1d(np.asarray(damping, float))
    if z.size == 1:
        return float(z[0])
    if z.size >= n_modes:
        return z[:n_modes]
    return np.concatenate([z, np.full(n_modes - z.size, z[-1])])
