"""The plugin interface of a candidate physical effect (docs/diagnosis.md, "Writing an effect").

An effect is a model extension with a few bounded parameters. It says

* which parameters it has (:class:`Parameter`: name, unit, bounds, the value that means "no
  effect", a starting value),
* how it changes the model, by overriding one or more *hooks* — each receives the current
  object, the parameter values and an :class:`EffectContext`, and returns a modified copy:

  ========================  =================================================  ===============
  hook                      object                                             cost per change
  ========================  =================================================  ===============
  ``modify_structure``      :class:`tbi.model.Structure` (BeamModel+springs)    FE re-solve (cached)
  ``modify_modes``          :class:`tbi.io.ModeData`                           rebuild the Bridge
  ``modify_bridge``         :class:`tbi.Bridge` (with_damping, ...)             none (shared core)
  ``modify_train``          the train (``axle_positions_m``, ``axle_loads_n``)  none
  ``modify_simulation``     the keyword options of ``tbi.simulate``            none
  ``modify_response``       :class:`tbi.model.ModelResponse` (gain, delay)     no re-simulation
  ``modify_static``         the residual flexibility (pseudo-mode ModeData)    rebuild a Bridge
  ========================  =================================================  ===============

  ``modify_static`` matters only for effects that change the modes *without* changing the FE
  structure (mode- or bridge-level): it must change the static correction of the omitted modes
  (:mod:`tbi.model.static`) consistently — e.g. a frequency scale s divides it by s²,
  a moved track moves its rails. Structure-level effects get a recomputed correction for free.

* what residual it predicts (:attr:`Effect.signature`, and :meth:`Effect.screen`, which reads the
  evidence of a comparison and says in words how well it matches),
* whether it can run at all (:meth:`Effect.available`, e.g. "needs the VBI engine").

Effects are stateless: the parameter values travel with the model (``model.with_effect``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping

if TYPE_CHECKING:  # pragma: no cover
    from ..measure.passage import Passage
    from .model import Model

#: The hooks in pipeline order.
HOOKS = ("modify_structure", "modify_modes", "modify_bridge", "modify_train", "modify_simulation",
         "modify_response", "modify_static")


@dataclass(frozen=True)
class Parameter:
    """One bounded parameter of an effect.

    Attributes
    ----------
    name : key in the parameter mapping, e.g. "zeta".
    unit : SI unit, "-" for dimensionless.
    lower, upper : bounds of the fit.
    null : the value that means "this effect is absent" (the model without the effect); NaN when
        no value does (a model switch such as VBI): then only the held-out gain decides.
    initial : where the local fit starts (a typical magnitude; never on a bound where the
        effect's gradient vanishes).
    description : one line for reports.
    log : fit log(value) — for stiffnesses spanning decades (lower must be > 0).
    square : fit value² — for a parameter whose effect grows with its square from 0 (lower >= 0),
        so that the misfit is not flat at the null value.
    grid : number of points of a coarse search over [lower, upper] before the local fit; use it
        for parameters that move natural frequencies, whose misfit has many local minima.
    min_change : the smallest |value − null| that is a physical change worth reporting (0: no
        such threshold); a fitted effect smaller than this is not accepted however significant
        statistically (:meth:`Effect.physical_size`). Each effect justifies its value.
    """

    name: str
    unit: str
    lower: float
    upper: float
    null: float
    initial: float
    description: str = ""
    log: bool = False
    square: bool = False
    grid: int = 0
    min_change: float = 0.0

    def __post_init__(self) -> None:
        if not (self.lower < self.upper):
            raise ValueError(f"parameter {self.name}: lower {self.lower} must be < upper {self.upper}")
        if not (self.lower <= self.initial <= self.upper):
            raise ValueError(f"parameter {self.name}: initial {self.initial} outside [{self.lower}, {self.upper}]")
        if self.log and self.lower <= 0:
            raise ValueError(f"parameter {self.name}: a log-scaled parameter needs lower > 0")
        if self.square and (self.lower < 0 or self.log):
            raise ValueError(f"parameter {self.name}: a square-scaled parameter needs lower >= 0 and no log")

    def to_internal(self, value: float) -> float:
        if self.log:
            return math.log(value)
        return float(value) ** 2 if self.square else float(value)

    def from_internal(self, z: float) -> float:
        if self.log:
            return math.exp(z)
        return math.sqrt(max(z, 0.0)) if self.square else float(z)

    def derivative(self, z: float) -> float:
        """d value / d internal at internal coordinate z."""
        if self.log:
            return math.exp(z)
        if self.square:
            return 0.5 / math.sqrt(z) if z > 0 else math.inf
        return 1.0


@dataclass
class EffectContext:
    """What a hook may look at besides the parameters: the passage being simulated and the model.

    ``passage.extra`` carries free metadata from the sidecar (e.g. ``temperature_c``), which is
    how a user effect such as temperature-dependent bearing stiffness gets its input.
    """

    passage: "Passage"
    model: "Model"
    notes: list[str] = field(default_factory=list)


#: Smallest relative change of a natural frequency that is a physical finding: 0.5 %. Measured
#: frequencies of one bridge move by more than that with temperature and amplitude (day-night
#: 1–2 % on concrete decks), and frequency-moving effects (stiffness, added mass, bearings, joint
#: springs) are judged by it alike.
MIN_FREQUENCY_CHANGE = 0.005
#: Modes watched by :func:`frequency_change`.
FREQUENCY_CHANGE_MODES = 4


@dataclass(frozen=True)
class PhysicalSize:
    """How large a fitted effect is physically: ``ratio`` = size / smallest change worth reporting
    (≥ 1: a physical change), and the comparison in words."""

    ratio: float
    words: str


def frequency_change(effect: "Effect", params: Mapping[str, float], model: "Model", passage: "Passage") -> float:
    """Largest relative change of the first :data:`FREQUENCY_CHANGE_MODES` natural frequencies that
    ``effect`` with ``params`` makes to ``model`` (mode solves only, no simulation)."""
    import numpy as np

    before = np.sort(np.asarray(model.bridge_for(passage)[0].frequencies_hz, float))[:FREQUENCY_CHANGE_MODES]
    after = np.sort(np.asarray(model.with_effect(effect, params).bridge_for(passage)[0].frequencies_hz,
                               float))[:FREQUENCY_CHANGE_MODES]
    k = min(before.size, after.size)
    return float(np.max(np.abs(after[:k] / before[:k] - 1.0))) if k else 0.0


@dataclass(frozen=True)
class Screening:
    """How well a comparison's evidence matches an effect's predicted signature.

    ``score`` in [0, 1] (0: no sign of it, 1: a textbook match) orders the report; ``words`` is
    the evidence, e.g. "free decay 1.9 % measured vs 1.0 % in the model".
    """

    score: float
    words: str


class Effect:
    """Base class of the candidate effects. Subclass it and override what you need.

    Class attributes
    ----------------
    name : catalogue key ("damping").
    title : a few words ("modal damping").
    description : what the effect is physically and how it enters the model.
    signature : the residual it predicts, in words (used in reports).
    """

    name: str = ""
    title: str = ""
    description: str = ""
    signature: str = ""

    # -------------------------------------------------------------- parameters
    def parameters(self, model: "Model | None" = None, sensor_ids: tuple[str, ...] = ()) -> tuple[Parameter, ...]:
        """The effect's parameters for ``model`` and the sensors of the data (override)."""
        return ()

    def null_params(self, model: "Model | None" = None, sensor_ids: tuple[str, ...] = ()) -> dict[str, float]:
        return {p.name: p.null for p in self.parameters(model, sensor_ids)}

    def check_params(self, params: Mapping[str, float], model: "Model | None" = None,
                     sensor_ids: tuple[str, ...] = ()) -> dict[str, float]:
        """Validated copy of ``params``: known names, finite numbers (bounds are the fit's, not a rule)."""
        known = {p.name for p in self.parameters(model, sensor_ids)}
        out = {}
        for k, v in params.items():
            if known and k not in known:
                raise ValueError(f"effect {self.name}: unknown parameter {k!r} (has {', '.join(sorted(known))})")
            if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(float(v)):
                raise ValueError(f"effect {self.name}: parameter {k} must be a number, got {v!r}")
            out[k] = float(v)
        return out

    def available(self, model: "Model") -> str | None:
        """None if the effect can be applied to ``model``, else the reason it cannot."""
        return None

    def physical_size(self, params: Mapping[str, float], model: "Model",
                      passage: "Passage") -> PhysicalSize | None:
        """The fitted effect's physical size against the smallest change worth reporting, or None
        when the effect has no such threshold (then only the statistical tests decide).

        Default: the largest |value − null| / ``Parameter.min_change`` over the parameters that
        declare a threshold (override for effects judged otherwise, e.g. by frequency change).
        """
        best: PhysicalSize | None = None
        for p in self.parameters(model, tuple(_sensor_ids(params, self))):
            if p.min_change <= 0 or p.name not in params or not math.isfinite(p.null):
                continue
            change = abs(float(params[p.name]) - p.null)
            ratio = change / p.min_change
            if best is None or ratio > best.ratio:
                best = PhysicalSize(ratio, f"{p.name} = {float(params[p.name]):.5g} differs from its 'no effect' "
                                           f"value {p.null:.5g} by {change:.3g} {p.unit} (threshold "
                                           f"{p.min_change:.3g} {p.unit})")
        return best

    # -------------------------------------------------------------- hooks (identity)
    def modify_structure(self, structure, params: Mapping[str, float], ctx: EffectContext):
        return structure

    def modify_modes(self, modes, params: Mapping[str, float], ctx: EffectContext):
        return modes

    def modify_bridge(self, bridge, params: Mapping[str, float], ctx: EffectContext):
        return bridge

    def modify_train(self, train, params: Mapping[str, float], ctx: EffectContext):
        return train

    def modify_simulation(self, options: dict[str, Any], params: Mapping[str, float], ctx: EffectContext) -> dict:
        return options

    def modify_response(self, response, params: Mapping[str, float], ctx: EffectContext):
        return response

    def modify_static(self, residual_modes, params: Mapping[str, float], ctx: EffectContext):
        return residual_modes

    def context_key(self, model: "Model") -> tuple:
        """What, besides the parameters, the mode- and static-level hooks depend on in ``model``
        (part of the cache keys; default nothing). E.g. the load distribution smooths the rail
        shapes only when the model runs multibody trains."""
        return ()

    def hooks(self) -> tuple[str, ...]:
        """The hooks this effect overrides, in pipeline order."""
        return tuple(h for h in HOOKS if getattr(type(self), h) is not getattr(Effect, h))

    # -------------------------------------------------------------- evidence
    def screen(self, evidence) -> Screening | None:
        """Match the comparison's evidence (:class:`tbi.compare.evidence.Evidence`) to the signature."""
        return None

    def describe(self, params: Mapping[str, float]) -> str:
        """The effect with its values in words, e.g. "modal damping ζ = 1.8 %"."""
        items = ", ".join(f"{k} = {v:.4g}" for k, v in params.items())
        return f"{self.title or self.name} ({items})"

    def __repr__(self) -> str:
        return f"<effect {self.name}: {self.title}>"


def _sensor_ids(params: Mapping[str, float], effect: "Effect") -> list[str]:
    """Sensor ids named by per-sensor parameters (``<prefix><id>``), for :meth:`Effect.parameters`."""
    prefix = getattr(effect, "prefix", "")
    if not prefix:
        return []
    return [k[len(prefix):] for k in params if k.startswith(prefix)]


@dataclass(frozen=True)
class AppliedEffect:
    """An effect with its parameter values, as applied to a model."""

    effect: Effect
    params: Mapping[str, float]

    @property
    def name(self) -> str:
        return self.effect.name

    def key(self) -> tuple:
        return (self.effect.name, tuple(sorted((k, float(v)) for k, v in self.params.items())))

    def describe(self) -> str:
        return self.effect.describe(self.params)
