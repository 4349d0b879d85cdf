"""Description of a beam model of a railway bridge deck: spans, supports, tracks, points.

All classes are frozen dataclasses: a variant of a model is made with
:func:`dataclasses.replace` or with :meth:`BeamModel.with_parameters` (dotted parameter
names, see :mod:`tbi.fe.parameters`). Construction validates every field and raises
:class:`tbi.errors.InputError` (a ``ValueError``) naming it, e.g. ``field 'span[1].EI'``.

Geometry: x runs along the beam axis from the first support (x = 0) to the last
(x = Σ span lengths); y is transverse (+y to the left when looking towards +x); z up.
"""

from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, Mapping, Sequence

from ..errors import InputError
from .. import _core
from . import assembly, modes, parameters, static

if TYPE_CHECKING:
    from ..io.modedata import ModeData

#: Half the lateral distance between the two rails of a standard-gauge track [m].
STANDARD_HALF_GAUGE = _core.STANDARD_HALF_GAUGE_M

#: Default target element length [m]; see docs/fe-model.md ("Mesh") for the reasoning.
DEFAULT_ELEMENT_SIZE = 0.5

#: Default minimum number of elements in every span, so that short spans stay accurate.
DEFAULT_MIN_ELEMENTS_PER_SPAN = 20

#: Names of node sets the model creates itself; output points may not use them.
_RESERVED_SET_NAME = re.compile(r"^(deck_axis|rail_left|rail_right|track\d+_rail_(left|right))$")


def _positive(value: Any, where: str, *, allow_inf: bool = False) -> None:
    _finite_number(value, where, allow_inf=allow_inf)
    if not value > 0:
        raise InputError(f"must be > 0, got {value!r}", field=where)


def _non_negative(value: Any, where: str) -> None:
    _finite_number(value, where)
    if value < 0:
        raise InputError(f"must be >= 0, got {value!r}", field=where)


def _finite_number(value: Any, where: str, *, allow_inf: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"must be a number, got {value!r}", field=where)
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not (allow_inf and v > 0)):
        raise InputError(f"must be finite{' or +inf' if allow_inf else ''}, got {value!r}", field=where)


@dataclass(frozen=True)
class Span:
    """One span of the deck with uniform section properties.

    Attributes
    ----------
    length : span length between support axes [m], > 0.
    EI : vertical bending stiffness [N·m²], > 0.
    GJ : St-Venant torsional stiffness [N·m²], > 0.
    m : structural mass per length [kg/m], > 0.
    Im : polar mass moment of inertia per length about the beam axis [kg·m²/m], > 0.
    added_mass : distributed non-structural mass (ballast, track, equipment) [kg/m], >= 0.
    added_radius : radius of gyration of the added mass about the beam axis [m], >= 0; the
        added polar inertia is ``added_mass · added_radius²`` [kg·m²/m].
    """

    length: float
    EI: float
    GJ: float
    m: float
    Im: float
    added_mass: float = 0.0
    added_radius: float = 0.0

    def __post_init__(self) -> None:
        self.check("span")

    def check(self, prefix: str) -> None:
        """Raise :class:`InputError` naming ``prefix.<field>`` for a bad value."""
        for name in ("length", "EI", "GJ", "m", "Im"):
            _positive(getattr(self, name), f"{prefix}.{name}")
        _non_negative(self.added_mass, f"{prefix}.added_mass")
        _non_negative(self.added_radius, f"{prefix}.added_radius")

    @property
    def total_mass(self) -> float:
        """Mass per length including the added mass [kg/m]."""
        return float(self.m) + float(self.added_mass)

    @property
    def total_Im(self) -> float:
        """Polar inertia per length including the added mass [kg·m²/m]."""
        return float(self.Im) + float(self.added_mass) * float(self.added_radius) ** 2


@dataclass(frozen=True)
class Support:
    """A support line at a span end (support i sits at the start of span i).

    Attributes
    ----------
    kz : vertical stiffness of the bearing [N/m], > 0; ``math.inf`` (default) = rigid.
        At a deck joint (``continuous=False``) each of the two deck ends gets this stiffness.
    kt : torsional restraint about x [N·m/rad], > 0; ``math.inf`` (default) = fork support
        (θx fixed).
    continuous : whether the deck is continuous over this support; ``False`` makes a deck
        joint (two simply supported deck ends). Only meaningful at intermediate supports;
        ignored at the two end supports.
    """

    kz: float = math.inf
    kt: float = math.inf
    continuous: bool = True

    def __post_init__(self) -> None:
        self.check("support")

    def check(self, prefix: str) -> None:
        """Raise :class:`InputError` naming ``prefix.<field>`` for a bad value."""
        _positive(self.kz, f"{prefix}.kz", allow_inf=True)
        _positive(self.kt, f"{prefix}.kt", allow_inf=True)
        if not isinstance(self.continuous, bool):
            raise InputError(f"must be True or False, got {self.continuous!r}", field=f"{prefix}.continuous")


@dataclass(frozen=True)
class Track:
    """A track on the deck: two rail lines at ``y = eccentricity ± half_gauge``.

    Attributes
    ----------
    eccentricity : transverse position of the track axis from the beam axis [m] (+y left).
    half_gauge : half the distance between the rail lines b₁ [m], > 0 (standard gauge 0.7175).
    """

    eccentricity: float = 0.0
    half_gauge: float = STANDARD_HALF_GAUGE

    def __post_init__(self) -> None:
        self.check("track")

    def check(self, prefix: str) -> None:
        """Raise :class:`InputError` naming ``prefix.<field>`` for a bad value."""
        _finite_number(self.eccentricity, f"{prefix}.eccentricity")
        _positive(self.half_gauge, f"{prefix}.half_gauge")

    @property
    def y_left(self) -> float:
        """Transverse position of the left rail (+y side, looking towards +x) [m]."""
        return float(self.eccentricity) + float(self.half_gauge)

    @property
    def y_right(self) -> float:
        """Transverse position of the right rail [m]."""
        return float(self.eccentricity) - float(self.half_gauge)


@dataclass(frozen=True)
class OutputPoint:
    """A point on the deck where the mode shapes are wanted (e.g. an accelerometer).

    Points with the same ``name`` form one node set of kind ``"points"``, in the given order.

    Attributes
    ----------
    name : node-set name, e.g. ``"midspan"``.
    x : position along the deck [m], 0 <= x <= total length. A mesh node is placed here.
    y : transverse offset from the beam axis [m]; the point moves rigidly with the section.
    """

    name: str
    x: float
    y: float = 0.0

    def __post_init__(self) -> None:
        self.check("output_point")

    def check(self, prefix: str) -> None:
        """Raise :class:`InputError` naming ``prefix.<field>`` for a bad value."""
        if not isinstance(self.name, str) or not self.name.strip():
            raise InputError(f"must be a non-empty string, got {self.name!r}", field=f"{prefix}.name")
        if _RESERVED_SET_NAME.match(self.name):
            raise InputError(f"name {self.name!r} is a generated set (deck_axis, rail_left/right, "
                             "trackN_rail_left/right)", field=f"{prefix}.name")
        _finite_number(self.x, f"{prefix}.x")
        _finite_number(self.y, f"{prefix}.y")


@dataclass(frozen=True)
class PointMass:
    """A lumped mass on the deck (e.g. a cross-girder, a catenary mast foundation).

    Attributes
    ----------
    x : position along the deck [m]; a mesh node is placed here.
    mass : mass [kg], > 0.
    y : transverse offset of the mass from the beam axis [m]; couples bending and torsion.
    Ix : rotary inertia about its own axis parallel to x [kg·m²], >= 0 (the parallel-axis
        term ``mass · y²`` is added by the model).
    """

    x: float
    mass: float
    y: float = 0.0
    Ix: float = 0.0

    def __post_init__(self) -> None:
        self.check("point_mass")

    def check(self, prefix: str) -> None:
        """Raise :class:`InputError` naming ``prefix.<field>`` for a bad value."""
        _finite_number(self.x, f"{prefix}.x")
        _positive(self.mass, f"{prefix}.mass")
        _finite_number(self.y, f"{prefix}.y")
        _non_negative(self.Ix, f"{prefix}.Ix")


def _as_tuple(value: Any, where: str, kind: type) -> tuple:
    if isinstance(value, kind):
        value = (value,)
    try:
        items = tuple(value)
    except TypeError:
        raise InputError(f"must be a sequence of {kind.__name__}, got {value!r}", field=where) from None
    for i, item in enumerate(items):
        if not isinstance(item, kind):
            raise InputError(f"must be a {kind.__name__}, got {item!r}", field=f"{where}[{i}]")
    return items


@dataclass(frozen=True)
class BeamModel:
    """Beam finite-element model of a bridge deck (vertical bending + torsion).

    Attributes
    ----------
    spans : the spans in order of increasing x (one or more).
    supports : ``len(spans) + 1`` supports; default: all rigid with fork torsional restraint,
        deck continuous over intermediate supports.
    tracks : the tracks; default one track on the beam axis. Empty: no rail node sets.
    output_points : extra output points (see :class:`OutputPoint`).
    point_masses : lumped masses (see :class:`PointMass`).
    element_size : target element length [m], > 0 (default 0.5 m).
    min_elements_per_span : at least this many elements per span (default 20).
    name : free text carried into ``ModeData.source``.

    Sequences are stored as tuples so that the model is hashable and cheap to copy.
    """

    spans: tuple[Span, ...]
    supports: tuple[Support, ...] | None = None  # None: the defaults; a tuple after __post_init__
    tracks: tuple[Track, ...] = (Track(),)
    output_points: tuple[OutputPoint, ...] = ()
    point_masses: tuple[PointMass, ...] = ()
    element_size: float = DEFAULT_ELEMENT_SIZE
    min_elements_per_span: int = DEFAULT_MIN_ELEMENTS_PER_SPAN
    name: str = "beam model"

    def __post_init__(self) -> None:
        spans = _as_tuple(self.spans, "spans", Span)
        if not spans:
            raise InputError("at least one span is required", field="spans")
        supports = (tuple(Support() for _ in range(len(spans) + 1)) if self.supports is None
                    else _as_tuple(self.supports, "supports", Support))
        if len(supports) != len(spans) + 1:
            raise InputError(f"need len(spans) + 1 = {len(spans) + 1} supports, got {len(supports)}",
                             field="supports")
        object.__setattr__(self, "spans", spans)
        object.__setattr__(self, "supports", supports)
        object.__setattr__(self, "tracks", _as_tuple(self.tracks, "tracks", Track))
        object.__setattr__(self, "output_points", _as_tuple(self.output_points, "output_points", OutputPoint))
        object.__setattr__(self, "point_masses", _as_tuple(self.point_masses, "point_masses", PointMass))
        self._check()

    def _check(self) -> None:
        for collection, prefix in (("spans", "span"), ("supports", "support"), ("tracks", "track"),
                                   ("output_points", "output_point"), ("point_masses", "point_mass")):
            for i, item in enumerate(getattr(self, collection)):
                item.check(f"{prefix}[{i}]")
        _positive(self.element_size, "element_size")
        if (isinstance(self.min_elements_per_span, bool) or not isinstance(self.min_elements_per_span, int)
                or self.min_elements_per_span < 1):
            raise InputError(f"must be an integer >= 1, got {self.min_elements_per_span!r}",
                             field="min_elements_per_span")
        total = self.total_length
        tol = self.position_tolerance
        supports = self.supports
        assert supports is not None  # set by __post_init__
        joints = [x for i, x in enumerate(self.support_positions)
                  if 0 < i < len(self.spans) and not supports[i].continuous]
        for collection, prefix in (("output_points", "output_point"), ("point_masses", "point_mass")):
            for i, item in enumerate(getattr(self, collection)):
                x = float(item.x)
                if x < -tol or x > total + tol:
                    raise InputError(f"x = {x} m lies outside the bridge [0, {total}] m",
                                     field=f"{prefix}[{i}].x")
                if any(abs(x - xj) <= tol for xj in joints):
                    raise InputError(f"x = {x} m is at a deck joint, where two deck ends meet; "
                                     "move it onto one deck", field=f"{prefix}[{i}].x")

    # -- geometry ---------------------------------------------------------------------------
    @property
    def total_length(self) -> float:
        """Length of the bridge from the first to the last support [m]."""
        return float(sum(float(s.length) for s in self.spans))

    @property
    def support_positions(self) -> tuple[float, ...]:
        """x of every support [m], ``len(spans) + 1`` values starting at 0."""
        xs = [0.0]
        for s in self.spans:
            xs.append(xs[-1] + float(s.length))
        return tuple(xs)

    @property
    def position_tolerance(self) -> float:
        """Positions closer than this [m] are treated as the same point (1e-9 × length)."""
        return 1e-9 * self.total_length

    # -- parameters -------------------------------------------------------------------------
    def parameter_names(self) -> list[str]:
        """All numeric parameters by dotted name, e.g. ``"span[0].EI"`` (see tbi.fe.parameters)."""
        return parameters.parameter_names(self)

    def get(self, name: str) -> float:
        """Value of the parameter ``name``, e.g. ``model.get("support[1].kz")``."""
        return parameters.get_parameter(self, name)

    def with_parameters(self, values: Mapping[str, float]) -> BeamModel:
        """A copy with the named parameters changed, e.g. ``{"span[0].EI": 2e10}``."""
        return parameters.with_parameters(self, values)

    # -- analysis ---------------------------------------------------------------------------
    def assemble(self) -> assembly.Assembly:
        """Mesh and assemble the sparse K and M (see :func:`tbi.fe.assembly.assemble`)."""
        return assembly.assemble(self)

    def solve(self, *, n_modes: int | None = None,
              max_frequency_hz: float | Literal["en1990", "en1991"] | None = None,
              damping: float | Sequence[float] | None = None) -> ModeData:
        """Mass-normalised modes as a ModeData (see :func:`tbi.fe.modes.solve_modes`)."""
        return modes.solve_modes(self, n_modes=n_modes, max_frequency_hz=max_frequency_hz, damping=damping)

    def static_deflection(self, loads: Sequence[static.PointLoad]) -> static.StaticDeflection:
        """Static response to point loads (see :func:`tbi.fe.static.static_deflection`)."""
        return static.static_deflection(self, loads)

