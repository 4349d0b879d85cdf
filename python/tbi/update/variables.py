"""Design variables of model updating: bounded factors (or values) on named FE parameters.

The beam model (:class:`tbi.fe.BeamModel`) holds section *products* — bending stiffness EI,
torsional stiffness GJ, mass per length m, polar inertia Im — not E, I or density. A design
variable is therefore best written as a multiplicative factor on one or more named
parameters, e.g. ``Variable("span[0].EI", lower=0.75, upper=1.25)`` (the ±25 % of seed 000,
Table 3). The material and section names of seed 000 map onto the products like this:

==================  =========================================  ==========================
name in a variable  FE parameters scaled                        why
==================  =========================================  ==========================
``span[i].E``       ``span[i].EI`` and ``span[i].GJ``           G = E / (2(1 + ν)), ν fixed
``span[i].I``       ``span[i].EI``                              second moment (vertical bending)
``span[i].J``       ``span[i].GJ``                              torsion constant
``span[i].density`` ``span[i].m`` and ``span[i].Im``            m = ρA, Im = ρ·Ip
==================  =========================================  ==========================

``span[*].<field>`` stands for every span (one factor shared by the whole deck). Plain
parameter names (``span[1].added_mass``, ``support[0].kz``, ``point_mass[0].mass`` …) are
used as they are. Only physical properties may vary; geometry (lengths, positions, track
offsets) would change the mesh and is refused.

``kind="factor"`` (default): the FE value is ``nominal × x`` and the bounds are factors.
``kind="value"``: the FE value is ``x`` itself, in the parameter's units (useful for a
parameter whose nominal value is 0, e.g. an added mass).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal, Sequence

import numpy as np
import numpy.typing as npt

from ..errors import InputError

if TYPE_CHECKING:
    from ..fe import BeamModel

#: Parameters a design variable may change (they leave the mesh unchanged).
UPDATABLE_FIELDS: dict[str, tuple[str, ...]] = {
    "span": ("EI", "GJ", "m", "Im", "added_mass", "added_radius"),
    "support": ("kz", "kt"),
    "point_mass": ("mass", "Ix"),
}

#: Material/section aliases -> the FE fields they scale (see the module table).
ALIASES: dict[str, tuple[str, ...]] = {
    "E": ("EI", "GJ"),
    "I": ("EI",),
    "J": ("GJ",),
    "density": ("m", "Im"),
}

_COLLECTION_ATTRIBUTE = {"span": "spans", "support": "supports", "point_mass": "point_masses"}
_NAME = re.compile(r"^(?P<collection>[a-z_]+)\[(?P<index>\d+|\*)\]\.(?P<field>\w+)$")


@dataclass(frozen=True)
class Variable:
    """One design variable x with bounds, seed 000 Eq. 7: ``lower <= x <= upper``.

    Parameters
    ----------
    parameters : one name or several, each a FE parameter (``"span[0].EI"``), an alias
        (``"span[0].E"``, ``"span[2].density"``) or a wildcard over spans (``"span[*].EI"``).
        All of them are scaled by the same factor (or set to the same value).
    lower, upper : bounds of x (factors for ``kind="factor"``, default ±25 %).
    initial : starting value of x; default 1 (factor) or the nominal value (value).
    kind : ``"factor"`` (FE value = nominal · x) or ``"value"`` (FE value = x).
    name : label for tables and plots; default the parameter names joined by ", ".
    """

    parameters: tuple[str, ...] | str
    lower: float = 0.75
    upper: float = 1.25
    initial: float | None = None
    kind: Literal["factor", "value"] = "factor"
    name: str = ""

    def __post_init__(self) -> None:
        params = (self.parameters,) if isinstance(self.parameters, str) else tuple(self.parameters)
        label = self.name or ", ".join(str(p) for p in params)
        object.__setattr__(self, "parameters", params)
        object.__setattr__(self, "name", label)
        where = f"variable '{label}'"
        if not params or not all(isinstance(p, str) and p for p in params):
            raise InputError(f"needs one or more parameter names, got {self.parameters!r}", field=where)
        if self.kind not in ("factor", "value"):
            raise InputError(f"kind must be 'factor' or 'value', got {self.kind!r}", field=f"{where}.kind")
        for bound in ("lower", "upper"):
            value = getattr(self, bound)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"must be a finite number, got {value!r}", field=f"{where}.{bound}")
        if not self.lower < self.upper:
            raise InputError(f"bounds inverted or empty: lower = {self.lower} must be < upper = {self.upper}",
                             field=f"{where}.lower")
        if self.kind == "factor" and self.lower <= 0:
            raise InputError(f"a factor must stay positive, got lower = {self.lower}", field=f"{where}.lower")
        if self.initial is not None:
            if not isinstance(self.initial, (int, float)) or not math.isfinite(self.initial):
                raise InputError(f"must be a finite number, got {self.initial!r}", field=f"{where}.initial")
            if not self.lower <= self.initial <= self.upper:
                raise InputError(f"initial = {self.initial} lies outside [{self.lower}, {self.upper}]",
                                 field=f"{where}.initial")


def expand_parameter(model: BeamModel, name: str, where: str) -> list[str]:
    """FE parameter names that the variable entry ``name`` stands for (aliases, wildcards)."""
    match = _NAME.match(name)
    if match is None or match["collection"] not in UPDATABLE_FIELDS:
        raise InputError(f"{name!r} is not an updatable parameter; expected '<collection>[i].<field>' "
                         f"with collection one of {sorted(UPDATABLE_FIELDS)}", field=where)
    collection, index, fld = match["collection"], match["index"], match["field"]
    allowed = UPDATABLE_FIELDS[collection]
    fields = ALIASES.get(fld, (fld,)) if collection == "span" else (fld,)
    for f in fields:
        if f not in allowed:
            raise InputError(f"{name!r}: field '{fld}' cannot be updated; {collection} variables are "
                             f"{list(allowed)}" + (f" or aliases {sorted(ALIASES)}" if collection == "span" else "")
                             + " (geometry would change the mesh)", field=where)
    count = len(getattr(model, _COLLECTION_ATTRIBUTE[collection]))
    if index == "*":
        if collection != "span":
            raise InputError(f"{name!r}: the wildcard [*] is only available for spans", field=where)
        indices: Sequence[int] = range(count)
    else:
        if int(index) >= count:
            raise InputError(f"{name!r}: index {index} out of range, the model has {count} "
                             f"{_COLLECTION_ATTRIBUTE[collection]}", field=where)
        indices = [int(index)]
    return [f"{collection}[{i}].{f}" for i in indices for f in fields]


@dataclass(frozen=True)
class DesignSpace:
    """Design variables bound to a nominal model: x ↦ updated model.

    Attributes
    ----------
    model : the nominal BeamModel (factors are relative to its values).
    variables : the design variables, in the order of the vector x.
    targets : per variable, the FE parameter names it changes.
    nominal : per variable, (k,) nominal values of its targets [parameter units].
    """

    model: BeamModel
    variables: tuple[Variable, ...]
    targets: tuple[tuple[str, ...], ...] = field(init=False)
    nominal: tuple[np.ndarray, ...] = field(init=False)

    def __post_init__(self) -> None:
        variables = tuple(self.variables)
        if not variables:
            raise InputError("no design variables given", field="variables")
        object.__setattr__(self, "variables", variables)
        targets, nominal = [], []
        seen: dict[str, str] = {}
        for v in variables:
            names: list[str] = []
            for p in v.parameters:
                names.extend(expand_parameter(self.model, p, f"variable '{v.name}'"))
            for n in names:
                if n in seen:
                    raise InputError(f"parameter {n!r} is changed by two variables ('{seen[n]}' and "
                                     f"'{v.name}'); give each parameter to one variable only",
                                     field=f"variable '{v.name}'")
                seen[n] = v.name
            values = np.array([self.model.get(n) for n in names])
            if v.kind == "factor":
                bad = [n for n, val in zip(names, values) if not (math.isfinite(val) and val > 0)]
                if bad:
                    raise InputError(f"a factor needs a finite, positive nominal value, but {bad[0]} = "
                                     f"{self.model.get(bad[0])} (a rigid support is inf, an absent added "
                                     "mass 0: give a finite nominal value or use kind = 'value')",
                                     field=f"variable '{v.name}'")
            targets.append(tuple(names))
            nominal.append(values)
        names = [v.name for v in variables]
        if len(set(names)) != len(names):
            raise InputError(f"variable names must be unique, got {names}", field="variables")
        object.__setattr__(self, "targets", tuple(targets))
        object.__setattr__(self, "nominal", tuple(nominal))

    @property
    def names(self) -> list[str]:
        return [v.name for v in self.variables]

    @property
    def size(self) -> int:
        return len(self.variables)

    @property
    def lower(self) -> np.ndarray:
        """(n,) lower bounds of x."""
        return np.array([float(v.lower) for v in self.variables])

    @property
    def upper(self) -> np.ndarray:
        """(n,) upper bounds of x."""
        return np.array([float(v.upper) for v in self.variables])

    @property
    def initial(self) -> np.ndarray:
        """(n,) starting point x⁰: ``Variable.initial``, else 1 (factor) / the nominal (value)."""
        out = []
        for v, nom in zip(self.variables, self.nominal):
            if v.initial is not None:
                out.append(float(v.initial))
            elif v.kind == "factor":
                out.append(1.0)
            else:
                out.append(float(np.mean(nom)))
        x0 = np.array(out)
        outside = (x0 < self.lower) | (x0 > self.upper)
        if np.any(outside):
            i = int(np.flatnonzero(outside)[0])
            raise InputError(f"the starting value {x0[i]} lies outside the bounds [{self.lower[i]}, "
                             f"{self.upper[i]}]; give 'initial'", field=f"variable '{self.names[i]}'")
        return x0

    def parameter_values(self, x: npt.ArrayLike) -> dict[str, float]:
        """FE parameter name -> value for the design vector ``x`` [parameter units]."""
        values: dict[str, float] = {}
        for v, names, nom, xi in zip(self.variables, self.targets, self.nominal, self._checked(x)):
            for n, p0 in zip(names, nom):
                values[n] = float(p0 * xi) if v.kind == "factor" else float(xi)
        return values

    def apply(self, x: npt.ArrayLike) -> BeamModel:
        """The nominal model with the parameters of ``x`` (a validated copy)."""
        return self.model.with_parameters(self.parameter_values(x))

    def factors(self, x: npt.ArrayLike) -> np.ndarray:
        """(n,) x as factors of the nominal values (``kind="value"``: x / mean nominal, NaN if 0)."""
        xs = self._checked(x)
        out = np.empty(self.size)
        for i, (v, nom) in enumerate(zip(self.variables, self.nominal)):
            mean = float(np.mean(nom))
            out[i] = xs[i] if v.kind == "factor" else (xs[i] / mean if mean != 0 else math.nan)
        return out

    def to_unit(self, x: npt.ArrayLike) -> np.ndarray:
        """Normalised coordinates u = (x − lower)/(upper − lower) ∈ [0, 1]."""
        return (self._checked(x) - self.lower) / (self.upper - self.lower)

    def from_unit(self, u: npt.ArrayLike) -> np.ndarray:
        """x from normalised coordinates (inverse of :meth:`to_unit`)."""
        return self.lower + np.asarray(u, float) * (self.upper - self.lower)

    def _checked(self, x: npt.ArrayLike) -> np.ndarray:
        values = np.asarray(x, float)
        if values.shape != (self.size,):
            raise InputError(f"need {self.size} values (one per variable), got shape {values.shape}", field="x")
        return values
