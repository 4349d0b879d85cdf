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
