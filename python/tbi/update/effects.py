"""Resolve a modal-level effect (found by comparing simulations with measurements) into FE parameters.

A measurement diagnosis describes the bridge in modal terms: "mode 1 is 3 % lower than the
model" (a frequency scale) or "the modal mass is 8 % higher" (an added mass). Updating turns
that into physical parameters of the beam model: the effect defines target modes — the
model's own modes with scaled frequencies (and, for a mass effect, scaled modal masses) —
and :func:`tbi.update.update_model` finds the design variables that reproduce them.

Frequencies alone cannot tell a stiffness loss from an added mass (both lower f); the modal
mass can: for a mass-normalised model mode ψ and the nominal shape φ at the sensors,
φ ≈ a ψ gives the modal mass a² of φ, which grows with mass and not with stiffness.
"""

from __future__ import annotations

from typing import Any, Literal, Sequence

import numpy as np

from ..errors import InputError
from ..fe import BeamModel
from .measured import MeasuredModes, Sensor
from .problem import SENSOR_SET, evaluation_model, node_rows
from .result import UpdateResult
from .scipy_method import ScipyOptions
from .seed_method import SeedOptions
from .settings import UpdateSettings
from .update import update_model
from .variables import Variable

#: Default sensor grid of an effect: this many points per span, on both sides of the axis.
_POINTS_PER_SPAN = 8
#: Transverse offset of the default sensor lines [m] (± this; makes torsion modes visible).
_SENSOR_OFFSET_M = 1.0


def default_sensors(model: BeamModel, points_per_span: int = _POINTS_PER_SPAN) -> tuple[Sensor, ...]:
    """Sensors at the centres of ``points_per_span`` equal parts of each span, at y = ±1 m."""
    sensors = []
    for i, (x0, span) in enumerate(zip(model.support_positions, model.spans)):
        for k in range(points_per_span):
            x = x0 + (k + 0.5) * float(span.length) / points_per_span
            for side, y in (("L", _SENSOR_OFFSET_M), ("R", -_SENSOR_OFFSET_M)):
                sensors.append(Sensor(f"s{i + 1}.{k + 1}{side}", x, y))
    return tuple(sensors)


def _per_mode(value, n: int, name: str) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, float))
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,):
        raise InputError(f"need a scalar or {n} values (one per mode), got {arr.size}", field=name)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise InputError("values must be finite and > 0", field=name)
    return arr


def effect_targets(model: BeamModel, *, modes: Sequence[int], frequency_scale=None, target_frequencies_hz=None,
                   modal_mass_scale=None, sensors: Sequence[Sensor] | None = None) -> MeasuredModes:
    """The target "measurement" of an effect: the model's modes ``modes`` with changed f (and μ).

    Parameters
    ----------
    model : the nominal model.
    modes : 0-based indices of the model modes the effect acts on.
    frequency_scale : f_target / f_model per mode (scalar = all), or
    target_frequencies_hz : the target frequencies [Hz] per mode; at most one of the two.
    modal_mass_scale : μ per mode (scalar = all): modal mass of the nominal shape in the real
        structure, relative to the model (1 = unchanged, 1.08 = 8 % more mass in that mode).
        Without a frequency target, f_target = f_model / √μ (the mass changes, the stiffness
        does not).
    sensors : where shapes are compared; default :func:`default_sensors`.

    Returns
    -------
    MeasuredModes with the nominal shapes (mass-normalised; ``modal_mass`` = μ when given).
    """
    modes = [int(m) for m in modes]
    if not modes or min(modes) < 0 or len(set(modes)) != len(modes):
        raise InputError(f"need distinct mode indices >= 0, got {modes}", field="modes")
    if frequency_scale is not None and target_frequencies_hz is not None:
        raise InputError("give frequency_scale or target_frequencies_hz, not both", field="frequency_scale")
    if frequency_scale is None and target_frequencies_hz is None and modal_mass_scale is None:
        raise InputError("no effect given: pass frequency_scale, target_frequencies_hz and/or modal_mass_scale",
                         field="frequency_scale")
    sensors = tuple(sensors) if sensors is not None else default_sensors(model)
    nominal = evaluation_model(model, sensors).solve(n_modes=max(modes) + 1)
    shapes = nominal.shapes["uz"][:, node_rows(nominal.node_ids, nominal.sets[SENSOR_SET].node_ids)]
    f_model = nominal.frequencies_hz[modes]
    n = len(modes)
    mu = None if modal_mass_scale is None else _per_mode(modal_mass_scale, n, "modal_mass_scale")
    if target_frequencies_hz is not None:
        f_target = _per_mode(target_frequencies_hz, n, "target_frequencies_hz")
    elif frequency_scale is not None:
        f_target = f_model * _per_mode(frequency_scale, n, "frequency_scale")
    else:
        assert mu is not None  # one of the three effects is given (checked above)
        f_target = f_model / np.sqrt(mu)
    return MeasuredModes(sensors=sensors, frequencies_hz=f_target, shapes=shapes[modes],
                         labels=tuple(str(m + 1) for m in modes), modal_mass=mu,
                         source="effect targets: model modes " + ", ".join(str(m + 1) for m in modes))


def resolve_effect(model: BeamModel, variables: Sequence[Variable], *, frequency_scale=None,
                   target_frequencies_hz=None, modal_mass_scale=None, modes: Sequence[int] | None = None,
                   sensors: Sequence[Sensor] | None = None, method: Literal["scipy", "seed"] = "scipy",
                   settings: UpdateSettings | None = None,
                   options: SeedOptions | ScipyOptions | None = None) -> UpdateResult:
    """FE parameters (``variables``) that reproduce a modal-level effect.

    Parameters
    ----------
    model : the nominal model.
    variables : the design variables the effect is attributed to, e.g.
        ``[Variable("span[*].E")]`` for a stiffness effect or ``[Variable("span[*].density")]``
        for a mass effect.
    frequency_scale, target_frequencies_hz, modal_mass_scale : the effect, see
        :func:`effect_targets` (scalars apply to every mode).
    modes : 0-based model modes the effect acts on; default the first n, n = the length of
        the per-mode values given, or the first 6 modes for scalars.
    sensors : comparison points; default :func:`default_sensors`.
    method, settings, options : as :func:`tbi.update.update_model`.

    Returns
    -------
    UpdateResult: ``result.model`` is the resolved FE model; ``result.after.freq_error`` the
    remaining relative error against the effect's target frequencies.

    Examples
    --------
    Every frequency 5 % low, attributed to the deck's elastic modulus: E factor 0.95² = 0.9025.

    >>> result = resolve_effect(model, [Variable("span[*].E")], frequency_scale=0.95)  # doctest: +SKIP
    """
    if modes is None:
        lengths = [np.size(v) for v in (frequency_scale, target_frequencies_hz, modal_mass_scale)
                   if v is not None and np.size(v) > 1]
        modes = range(max(lengths) if lengths else 6)
    targets = effect_targets(model, modes=modes, frequency_scale=frequency_scale,
                             target_frequencies_hz=target_frequencies_hz, modal_mass_scale=modal_mass_scale,
                             sensors=sensors)
    return update_model(model, targets, list(variables), method=method, settings=settings, options=options)


#: How a fitted effect of the measurement diagnosis (tbi.diagnose, by catalogue name and its
#: parameters) reads as a modal-level effect for :func:`resolve_effect`:
#: "stiffness" {"scale": s}: every f × s, modal masses unchanged;
#: "added_mass" {"mass_ratio": μ}: M × (1 + μ), i.e. modal mass × (1 + μ) and f / √(1 + μ).
DIAGNOSED_EFFECTS = {
    "stiffness": lambda p: {"frequency_scale": float(p["scale"]), "modal_mass_scale": 1.0},
    "added_mass": lambda p: {"modal_mass_scale": 1.0 + float(p["mass_ratio"])},
}


def resolve_diagnosed_effect(model: BeamModel, effect: str, params: dict, variables: Sequence[Variable],
                             **options) -> UpdateResult:
    """:func:`resolve_effect` for an effect fitted by the measurement diagnosis.

    Parameters
    ----------
    model : the nominal FE model the diagnosis worked on.
    effect : the effect's catalogue name, a key of :data:`DIAGNOSED_EFFECTS`.
    params : its fitted parameters, e.g. ``{"scale": 0.97}`` or ``{"mass_ratio": 0.08}``.
    variables : FE design variables to attribute it to.
    options : passed on to :func:`resolve_effect` (``modes``, ``sensors``, ``method`` …).
    """
    if effect not in DIAGNOSED_EFFECTS:
        raise InputError(f"no FE resolution known for effect {effect!r}; known: {sorted(DIAGNOSED_EFFECTS)}",
                         field="effect")
    try:
        targets: dict[str, Any] = DIAGNOSED_EFFECTS[effect](params)
    except KeyError as exc:
        raise InputError(f"missing parameter {exc.args[0]!r} of effect {effect!r}", field="params") from None
    return resolve_effect(model, variables, **targets, **options)
