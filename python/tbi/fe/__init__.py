"""Beam finite-element model of a railway bridge deck → mass-normalised modes.

Euler–Bernoulli vertical bending (cubic Hermite elements, consistent mass) and St-Venant
torsion (linear elements, consistent polar inertia) along x, one or more spans, rigid or
elastic bearings, tracks with two rail lines each, output points and point masses; solved
with :func:`scipy.sparse.linalg.eigsh` (shift-invert) into a :class:`tbi.io.modedata.ModeData`.
See docs/fe-model.md.

Example
-------
>>> from tbi.fe import BeamModel, Span
>>> deck = Span(length=25.0, EI=5.94e10, GJ=3.0e10, m=15000.0, Im=1.2e5)
>>> modes = BeamModel(spans=(deck,)).solve(max_frequency_hz="en1990", damping=0.01)
"""

from .assembly import Assembly, assemble
from .mesh import Mesh, build_mesh
from .model import (DEFAULT_ELEMENT_SIZE, DEFAULT_MIN_ELEMENTS_PER_SPAN, STANDARD_HALF_GAUGE, BeamModel, OutputPoint,
                    PointMass, Span, Support, Track)
from .modes import en1991_max_frequency_hz, solve_eigenproblem, solve_modes
from .parameters import PARAMETER_FIELDS, get_parameter, parameter_names, with_parameters
from .static import PointLoad, StaticDeflection, static_deflection

__all__ = [
    "Assembly", "BeamModel", "DEFAULT_ELEMENT_SIZE", "DEFAULT_MIN_ELEMENTS_PER_SPAN", "Mesh",
    "OutputPoint", "PARAMETER_FIELDS", "PointLoad", "PointMass", "STANDARD_HALF_GAUGE", "Span",
    "StaticDeflection", "Support", "Track", "assemble", "build_mesh", "en1991_max_frequency_hz",
    "get_parameter", "parameter_names", "solve_eigenproblem", "solve_modes", "static_deflection",
    "with_parameters",
]
