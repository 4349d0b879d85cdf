"""Named, numeric parameters of a :class:`~tbi.fe.model.BeamModel` for studies and updating.

A parameter is addressed as ``"<collection>[<index>].<field>"`` (index from 0):

=================  ==============================================================  =========
collection         fields                                                          units
=================  ==============================================================  =========
``span[i]``        ``length``, ``EI``, ``GJ``, ``m``, ``Im``, ``added_mass``,      m, N·m², N·m², kg/m,
                   ``added_radius``                                                kg·m²/m, kg/m, m
``support[i]``     ``kz``, ``kt`` (``inf`` = rigid / fork)                          N/m, N·m/rad
``point_mass[i]``  ``x``, ``mass``, ``y``, ``Ix``                                  m, kg, m, kg·m²
``track[i]``       ``eccentricity``, ``half_gauge``                                m, m
=================  ==============================================================  =========

:func:`with_parameters` returns a new model (``dataclasses.replace`` on the changed items only,
so copies are cheap) and validates it like any other model.
"""

from __future__ import annotations

import dataclasses
import re
from typing import TYPE_CHECKING, Any, Mapping

from ..errors import InputError

if TYPE_CHECKING:
    from .model import BeamModel

#: collection name in parameter names -> (BeamModel attribute, numeric fields).
PARAMETER_FIELDS: dict[str, tuple[str, tuple[str, ...]]] = {
    "span": ("spans", ("length", "EI", "GJ", "m", "Im", "added_mass", "added_radius")),
    "support": ("supports", ("kz", "kt")),
    "point_mass": ("point_masses", ("x", "mass", "y", "Ix")),
    "track": ("tracks", ("eccentricity", "half_gauge")),
}

_COLLECTION_OF = {attribute: collection for collection, (attribute, _) in PARAMETER_FIELDS.items()}

_NAME = re.compile(r"^(?P<collection>[a-z_]+)\[(?P<index>\d+)\]\.(?P<field>\w+)$")


def _parse(model: BeamModel, name: str) -> tuple[str, int, str]:
    """``(model attribute, index, field)`` of a parameter name, or InputError naming it."""
    match = _NAME.match(name) if isinstance(name, str) else None
    if match is None or match["collection"] not in PARAMETER_FIELDS:
        raise InputError(f"not a parameter name; expected '<collection>[i].<field>' with collection "
                         f"one of {sorted(PARAMETER_FIELDS)}", field=str(name))
    attribute, allowed = PARAMETER_FIELDS[match["collection"]]
    if match["field"] not in allowed:
        raise InputError(f"unknown field; {match['collection']} parameters are {list(allowed)}",
                         field=name)
    index = int(match["index"])
    count = len(getattr(model, attribute))
    if index >= count:
        raise InputError(f"index {index} out of range, the model has {count} {attribute}", field=name)
    return attribute, index, match["field"]


def parameter_names(model: BeamModel) -> list[str]:
    """Every parameter name of ``model``, collection by collection, in index order."""
    names: list[str] = []
    for collection, (attribute, allowed) in PARAMETER_FIELDS.items():
        for i in range(len(getattr(model, attribute))):
            names.extend(f"{collection}[{i}].{f}" for f in allowed)
    return names


def get_parameter(model: BeamModel, name: str) -> float:
    """Value of parameter ``name`` (see module table for names and units)."""
    attribute, index, field = _parse(model, name)
    return float(getattr(getattr(model, attribute)[index], field))


def with_parameters(model: BeamModel, values: Mapping[str, float]) -> BeamModel:
    """Copy of ``model`` with the named parameters set to ``values``.

    Parameters
    ----------
    model : BeamModel
    values : parameter name -> new value, e.g. ``{"span[0].EI": 2.1e10, "support[1].kz": 5e9}``.

    Returns
    -------
    BeamModel, validated; ``model`` itself is unchanged.
    """
    changes: dict[str, dict[int, dict[str, float]]] = {}
    for name, value in values.items():
        attribute, index, field = _parse(model, name)
        changes.setdefault(attribute, {}).setdefault(index, {})[field] = value
    updated: dict[str, Any] = {}
    for attribute, by_index in changes.items():
        items = list(getattr(model, attribute))
        for index, fields in by_index.items():
            try:
                items[index] = dataclasses.replace(items[index], **fields)
            except InputError as exc:
                # The item validated itself without knowing its index: name it fully.
                field = exc.field.split(".", 1)[-1] if exc.field else ""
                raise InputError(exc.reason, field=f"{_COLLECTION_OF[attribute]}[{index}].{field}") from None
        updated[attribute] = tuple(items)
    return dataclasses.replace(model, **updated)
