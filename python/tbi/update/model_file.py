"""Beam-model files (TOML): a :class:`tbi.fe.BeamModel` plus its updating variables and settings.

The layout is documented in docs/updating.md ("Model file")::

    format = "tbi.beam-model/1"
    name = "three-span viaduct"
    element_size = 1.0                 # optional, m (default 0.5)
    min_elements_per_span = 20         # optional

    [[span]]                           # one per span, in order of increasing x
    length = 24.0                      # m
    EI = 5.0e10                        # N·m²
    GJ = 6.0e10                        # N·m²
    m = 12000.0                        # kg/m
    Im = 6.0e4                         # kg·m²/m
    added_mass = 0.0                   # optional, kg/m
    added_radius = 0.0                 # optional, m

    [[support]]                        # len(span) + 1 of them, or none (all rigid, fork)
    kz = 1.0e9                         # optional, N/m (default inf = rigid)
    kt = inf                           # optional, N·m/rad (default inf = fork)
    continuous = true                  # optional (false = deck joint)

    [[track]]                          # optional (default: one track on the axis)
    eccentricity = 0.0                 # m
    half_gauge = 0.7175                # optional, m

    [[output_point]]                   # optional
    name = "midspan"
    x = 30.0
    y = 0.0

    [[point_mass]]                     # optional
    x = 12.0
    mass = 5000.0
    y = 0.0
    Ix = 0.0

    [modes]                            # what the updated mode file holds (optional)
    max_frequency_hz = "en1990"        # or a number, or n_modes = 12
    damping = 0.01                     # optional, scalar or one per mode

    [[variable]]                       # design variables (docs/updating.md "Design variables")
    parameter = "span[0].EI"           # or parameters = ["support[0].kz", "support[3].kz"]
    lower = 0.75
    upper = 1.25
    name = "EI span 1"                 # optional
    initial = 1.0                      # optional
    kind = "factor"                    # optional: "factor" (default) or "value"

    [update]                           # optional settings (tbi.update.UpdateSettings)
    method = "scipy"                   # or "seed"
    e_f = 0.035
    e_mac = 0.90

    [provenance]                       # optional free table (written by tbi update)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._files.toml import Place, TomlFile, dumps
from ..codes import cutoff_name
from ..errors import InputError
from ..fe import BeamModel, OutputPoint, PointMass, Span, Support, Track
from .settings import UpdateSettings
from .variables import DesignSpace, Variable

#: Layout version written by :func:`write_model_file` and accepted by :func:`load_model_file`.
FORMAT = "tbi.beam-model/1"

_TOP_KEYS = ("format", "name", "element_size", "min_elements_per_span", "span", "support", "track",
             "output_point", "point_mass", "modes", "variable", "update", "provenance")
_ITEMS: dict[str, tuple[type, tuple[str, ...], tuple[str, ...]]] = {
    # table: (class, required keys, optional keys)
    "span": (Span, ("length", "EI", "GJ", "m", "Im"), ("added_mass", "added_radius")),
    "support": (Support, (), ("kz", "kt", "continuous")),
    "track": (Track, (), ("eccentricity", "half_gauge")),
    "output_point": (OutputPoint, ("name", "x"), ("y",)),
    "point_mass": (PointMass, ("x", "mass"), ("y", "Ix")),
}
_ATTRIBUTE = {"span": "spans", "support": "supports", "track": "tracks", "output_point": "output_points",
              "point_mass": "point_masses"}
_MODES_KEYS = ("n_modes", "max_frequency_hz", "damping")
_VARIABLE_KEYS = ("parameter", "parameters", "name", "lower", "upper", "initial", "kind")
_UPDATE_KEYS = ("method", "e_f", "e_mac", "alpha", "beta", "gamma", "min_pairing_mac", "n_model_modes",
                "penalty_q")


@dataclass(frozen=True)
class ModelFile:
    """A loaded model file.

    Attributes
    ----------
    path : the file.
    model : the BeamModel.
    variables : the design variables (may be empty).
    settings : update settings from ``[update]`` (defaults where absent).
    method : ``"scipy"`` or ``"seed"`` from ``[update].method`` (default "scipy").
    modes : keyword arguments of :meth:`BeamModel.solve` for the mode file, from ``[modes]``.
    provenance : the free ``[provenance]`` table.
    """

    path: Path
    model: BeamModel
    variables: tuple[Variable, ...] = ()
    settings: UpdateSettings = field(default_factory=UpdateSettings)
    method: str = "scipy"
    modes: dict = field(default_factory=lambda: {"max_frequency_hz": "en1990"})
    provenance: dict = field(default_factory=dict)


def _items(doc: TomlFile, table: str) -> tuple:
    cls, required, optional = _ITEMS[table]
    items = []
    for i, t in enumerate(doc.tables(doc.data, table)):
        where = Place(table=table, index=i)
        doc.check_keys(t, required + optional, prefix=f"{table}[{i}].", **where)
        for key in required:
            if key not in t:
                raise doc.error("missing", field=f"{table}[{i}].{key}", **where)
        kwargs: dict[str, Any] = {}
        for key, value in t.items():
            fld = f"{table}[{i}].{key}"
            if key == "name":
                kwargs[key] = doc.string(value, key=key, field=fld, **where, non_empty=True)
            elif key == "continuous":
                kwargs[key] = doc.boolean(value, key=key, field=fld, **where)
            else:
                kwargs[key] = doc.number(value, key=key, field=fld, allow_inf=key in ("kz", "kt"), **where)
        try:
            items.append(cls(**kwargs))
        except InputError as exc:
            key = (exc.field or "").rsplit(".", 1)[-1]
            raise doc.error(exc.reason, key=key, field=f"{table}[{i}].{key}", **where) from None
    return tuple(items)


def _model(doc: TomlFile) -> BeamModel:
    data = doc.data
    spans = _items(doc, "span")
    if not spans:
        raise doc.error("no [[span]] tables: a model needs at least one span", field="span")
    kwargs: dict[str, Any] = {"spans": spans, "name": doc.string(data.get("name", Path(doc.file).stem),
                                                                  key="name", field="name", non_empty=True)}
    for table in ("support", "track", "output_point", "point_mass"):
        if table in data:
            kwargs[_ATTRIBUTE[table]] = _items(doc, table)
    if "element_size" in data:
        kwargs["element_size"] = doc.number(data["element_size"], key="element_size", field="element_size",
                                            above=0.0)
    if "min_elements_per_span" in data:
        n = data["min_elements_per_span"]
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise doc.error(f"must be an integer >= 1, got {n!r}", key="min_elements_per_span",
                            field="min_elements_per_span")
        kwargs["min_elements_per_span"] = n
    try:
        return BeamModel(**kwargs)
    except InputError as exc:
        fld = exc.field or ""
        table, _, rest = fld.partition("[")
        index, _, key = rest.partition("].")
        line = None
        if index.isdigit():
            line = doc.lines.line(key or None, table, int(index))
        elif fld in data:
            line = doc.lines.line(fld)
        raise doc.error_type(exc.reason, file=doc.file, line=line, field=fld) from None


def _modes(doc: TomlFile) -> dict:
    t = doc.table(doc.data, "modes")
    doc.check_keys(t, _MODES_KEYS, table="modes", prefix="modes.")
    if "n_modes" in t and "max_frequency_hz" in t:
        raise doc.error("give n_modes or max_frequency_hz, not both", key="n_modes", table="modes",
                        field="modes.n_modes")
    out: dict[str, Any] = {}
    if "n_modes" in t:
        n = t["n_modes"]
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise doc.error(f"must be an integer >= 1, got {n!r}", key="n_modes", table="modes",
                            field="modes.n_modes")
        out["n_modes"] = n
    else:
        f = cutoff_name(t.get("max_frequency_hz", "en1990"), "modes.max_frequency_hz")
        out["max_frequency_hz"] = f if f == "en1990" else doc.number(
            f, key="max_frequency_hz", table="modes", field="modes.max_frequency_hz", above=0.0)
    if "damping" in t:
        d = t["damping"]
        values = d if isinstance(d, list) else [d]
        checked = [doc.number(v, key="damping", table="modes", field="modes.damping", non_negative=True)
                   for v in values]
        out["damping"] = checked if isinstance(d, list) else checked[0]
    return out


def _variables(doc: TomlFile) -> tuple[Variable, ...]:
    out = []
    for i, t in enumerate(doc.tables(doc.data, "variable")):
        where = Place(table="variable", index=i)
        prefix = f"variable[{i}]."
        doc.check_keys(t, _VARIABLE_KEYS, prefix=prefix, **where)
        if ("parameter" in t) == ("parameters" in t):
            raise doc.error("give parameter = \"…\" or parameters = [\"…\", …], exactly one",
                            field=prefix + "parameter", **where)
        if "parameter" in t:
            params: tuple[str, ...] = (doc.string(t["parameter"], key="parameter", field=prefix + "parameter",
                                                  **where, non_empty=True),)
        else:
            raw = t["parameters"]
            if not isinstance(raw, list) or not raw:
                raise doc.error("must be a non-empty array of names", key="parameters",
                                field=prefix + "parameters", **where)
            params = tuple(doc.string(p, key="parameters", field=prefix + "parameters", **where, non_empty=True) for p in raw)
        kwargs: dict[str, Any] = {"parameters": params}
        for key in ("lower", "upper", "initial"):
            if key in t:
                kwargs[key] = doc.number(t[key], key=key, field=prefix + key, **where)
        for key in ("name", "kind"):
            if key in t:
                kwargs[key] = doc.string(t[key], key=key, field=prefix + key, **where, non_empty=True)
        try:
            out.append(Variable(**kwargs))
        except InputError as exc:
            last = (exc.field or "").rsplit(".", 1)[-1]
            known = last if last in _VARIABLE_KEYS else None
            raise doc.error(exc.reason, key=known, field=prefix + (known or "parameter"), **where) from None
    return tuple(out)


def _check_variables(doc: TomlFile, model: BeamModel, variables: tuple[Variable, ...]) -> None:
    """Bind the variables to the model once, so that unknown or non-updatable parameters,
    duplicates and factors on infinite values are reported with their line."""
    if not variables:
        return
    try:
        DesignSpace(model, variables)
    except InputError as exc:
        names = [v.name for v in variables]
        label = (exc.field or "").removeprefix("variable '").removesuffix("'")
        index = names.index(label) if label in names else None
        key = None
        if index is not None:
            key = "parameter" if "parameter" in doc.tables(doc.data, "variable")[index] else "parameters"
        raise doc.error(exc.reason, key=key, table="variable", index=index,
                        field=f"variable[{index}].{key}" if index is not None else "variable") from None


def _update(doc: TomlFile) -> tuple[UpdateSettings, str]:
    t = doc.table(doc.data, "update")
    doc.check_keys(t, _UPDATE_KEYS, table="update", prefix="update.")
    method = t.get("method", "scipy")
    if method not in ("scipy", "seed"):
        raise doc.error(f"must be \"scipy\" or \"seed\", got {method!r}", key="method", table="update",
                        field="update.method")
    kwargs: dict[str, Any] = {}
    for key in _UPDATE_KEYS[1:]:
        if key not in t:
            continue
        if key == "n_model_modes":
            kwargs[key] = t[key]
        else:
            kwargs[key] = doc.number(t[key], key=key, table="update", field=f"update.{key}")
    try:
        return UpdateSettings(**kwargs), method
    except InputError as exc:
        key = (exc.field or "").rsplit(".", 1)[-1]
        raise doc.error(exc.reason, key=key, table="update", field=exc.field or "update") from None


def load_model_file(path: str | Path) -> ModelFile:
    """Read a beam-model TOML file (model, ``[modes]``, ``[[variable]]``, ``[update]``).

    Raises
    ------
    InputError
        Naming the file, the line and the field: invalid TOML, unknown or missing keys,
        non-numeric values, values the FE model refuses (e.g. ``span[1].EI`` <= 0, wrong
        number of supports), bad variables (inverted bounds …) or settings.
    """
    doc = TomlFile(path)
    doc.check_keys(doc.data, _TOP_KEYS)
    doc.check_format(FORMAT)
    model = _model(doc)
    modes = _modes(doc)
    variables = _variables(doc)
    _check_variables(doc, model, variables)
    settings, method = _update(doc)
    provenance = doc.table(doc.data, "provenance")
    return ModelFile(path=Path(path), model=model, variables=variables, settings=settings, method=method,
                     modes=modes, provenance=dict(provenance))


def _item_table(table: str, item: Any, optional_defaults: dict[str, Any]) -> dict:
    cls, required, optional = _ITEMS[table]
    return {key: getattr(item, key) for key in required + optional
            if not (key in optional_defaults and getattr(item, key) == optional_defaults[key])}


def write_model_file(path: str | Path, model: BeamModel, *, variables: tuple[Variable, ...] = (),
                     settings: UpdateSettings | None = None, method: str | None = None,
                     modes: dict | None = None, provenance: dict | None = None, overwrite: bool = False) -> Path:
    """Write ``model`` (and optional variables, settings, ``[modes]``, provenance) as a model file.

    Every number keeps its full precision (``repr``), so :func:`load_model_file` gives back an
    equal model. Raises ``FileExistsError`` if ``path`` exists and ``overwrite`` is False.
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists (pass overwrite=True)")
    doc: dict[str, Any] = {"format": FORMAT, "name": model.name, "element_size": float(model.element_size),
                           "min_elements_per_span": int(model.min_elements_per_span)}
    if not model.tracks:
        doc["track"] = []  # no rail lines (an absent [[track]] means the default track)
    doc["span"] = [_item_table("span", s, {"added_mass": 0.0, "added_radius": 0.0}) for s in model.spans]
    assert model.supports is not None  # a BeamModel holds a tuple after __post_init__
    doc["support"] = [_item_table("support", s, {"kz": math.inf, "kt": math.inf, "continuous": True})
                      for s in model.supports]
    for table, items, defaults in (("track", model.tracks, {}), ("output_point", model.output_points, {}),
                                   ("point_mass", model.point_masses, {"y": 0.0, "Ix": 0.0})):
        if items:
            doc[table] = [_item_table(table, item, defaults) for item in items]
    if modes:
        doc["modes"] = dict(modes)
    if variables:
        doc["variable"] = [{"parameters": list(v.parameters), "name": v.name, "lower": float(v.lower),
                            "upper": float(v.upper),
                            **({} if v.initial is None else {"initial": float(v.initial)}), "kind": v.kind}
                           for v in variables]
    if settings is not None or method is not None:
        update: dict[str, Any] = {} if method is None else {"method": method}
        if settings is not None:
            update.update({key: getattr(settings, key) for key in _UPDATE_KEYS[1:]
                           if getattr(settings, key) is not None})
        doc["update"] = update
    if provenance:
        doc["provenance"] = {str(k): v for k, v in provenance.items()}
    path.write_text(dumps(doc), encoding="utf-8")
    return path
