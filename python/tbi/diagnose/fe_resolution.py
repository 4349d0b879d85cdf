"""Resolve modal-level effects found by the diagnosis into FE parameters (model updating).

The diagnosis fits a stiffness effect as a frequency scale and an added mass as a mass ratio:
numbers that say *what* changed but not *where* in the structure. :func:`resolve_in_fe` hands
each such effect of a diagnosed model to :func:`tbi.update.resolve_diagnosed_effect`, which finds
the FE design variables (by default the deck's elastic modulus, or its density) that reproduce
it, rebuilds the model from the updated FE model without the modal-level effect, compares it
with the same measured passages, and adds that revision ("FE update") to the ledger. If the FE
variables can reproduce the effect, the error stays where the effect had brought it.

>>> fe = resolve_in_fe(diagnosis)                      # doctest: +SKIP
>>> fe.updates["stiffness"].factors                      # doctest: +SKIP
array([0.884])
>>> print(diagnosis.ledger.table())                      # doctest: +SKIP
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

from ..compare.compare import compare
from ..errors import InputError
from ..model.model import Model
from ..model.structure import Structure
from ..update import DIAGNOSED_EFFECTS, Variable, resolve_diagnosed_effect

#: Design variables each resolvable effect is attributed to unless told otherwise: a uniform
#: stiffness change in the decks' elastic modulus, a uniform added mass in their density
#: (m and Im together). Bounds wide enough for what the diagnosis' own bounds allow.
DEFAULT_VARIABLES: dict[str, tuple[str, float, float]] = {
    "stiffness": ("span[*].E", 0.5, 1.6),
    "added_mass": ("span[*].density", 0.7, 1.8),
}


@dataclass
class FeResolution:
    """Result of :func:`resolve_in_fe`.

    Attributes
    ----------
    model : the diagnosed model rebuilt on the updated FE model, without the resolved effects.
    updates : effect name -> :class:`tbi.update.UpdateResult` (its ``factors``, ``parameters``,
        ``after.freq_error``).
    error_before, error_after : pooled error / noise floor of the diagnosed and the FE-updated model.
    resolved : names of the effects resolved, in order.
    """

    model: Model
    updates: dict = field(default_factory=dict)
    error_before: float = float("nan")
    error_after: float = float("nan")
    resolved: list[str] = field(default_factory=list)


def resolve_in_fe(diagnosis, variables: Mapping[str, Sequence] | None = None, **options) -> FeResolution:
    """Resolve the diagnosed model's stiffness / added-mass effects into FE parameters.

    Parameters
    ----------
    diagnosis : a :class:`tbi.diagnose.Diagnosis` of an FE model (``Model(structure=...)``).
    variables : effect name -> :class:`tbi.update.Variable` list; default
        :data:`DEFAULT_VARIABLES`. Effects not in it (or without an FE resolution) stay modal-level.
    options : passed to :func:`tbi.update.resolve_diagnosed_effect` (``modes``, ``method`` …).

    The diagnosis' ledger gains one revision "FE update: …" with the rebuilt model's error, and
    ``diagnosis.model`` / ``diagnosis.final_comparison`` become the FE-updated ones.
    """
    model: Model = diagnosis.model
    if not model.is_fe:
        raise InputError("FE update needs a beam FE model (Model(structure=...)); this model is a mode file",
                         field="model")
    if variables is None:
        variables = {name: [Variable(p, lower=lo, upper=hi)] for name, (p, lo, hi) in DEFAULT_VARIABLES.items()}
    structure = model.structure
    assert structure is not None  # is_fe
    beam = structure.beam
    result = FeResolution(model=model, error_before=float(diagnosis.ledger.errors[-1]))
    words = []
    for applied in model.effects:
        if applied.name not in DIAGNOSED_EFFECTS or applied.name not in variables:
            continue
        update = resolve_diagnosed_effect(beam, applied.name, dict(applied.params), list(variables[applied.name]),
                                          **options)
        beam = update.model
        result.updates[applied.name] = update
        result.resolved.append(applied.name)
        factors = ", ".join(f"{n} × {f:.4g}" for n, f in zip(update.variable_names, update.factors))
        words.append(f"{applied.name} -> {factors}")
    if not result.resolved:
        return result
    kept = [a for a in model.effects if a.name not in result.resolved]
    rebuilt = model.with_settings(structure=Structure(beam, structure.joint_springs)).with_effects(kept)
    cmp = compare(rebuilt, diagnosis.data)
    diagnosis.ledger.add("FE update: " + "; ".join(words), rebuilt, cmp)
    diagnosis.model, diagnosis.final_comparison = rebuilt, cmp
    result.model, result.error_after = rebuilt, float(cmp.error)
    return result


__all__ = ["DEFAULT_VARIABLES", "FeResolution", "resolve_in_fe"]
