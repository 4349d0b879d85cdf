"""Rules of the design codes that tbi applies (EN 1990 Annex A2, EN 1991-2)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from . import _core

#: Deck-acceleration limits of EN 1990 A2.4.4.2.1 [m/s²].
ACCELERATION_LIMIT_BALLASTED = 3.5
ACCELERATION_LIMIT_SLAB_TRACK = 5.0

#: Vertical car-body acceleration and comfort levels of EN 1990 A2.4.4.3.2, Table A2.9 [m/s²].
COMFORT_LEVELS = {"very good": 1.0, "good": 1.3, "acceptable": 2.0}


def acceleration_limit(track: str) -> float:
    """Deck-acceleration limit [m/s²] for ``track`` = "ballasted" or "slab"."""
    limits = {"ballasted": ACCELERATION_LIMIT_BALLASTED, "slab": ACCELERATION_LIMIT_SLAB_TRACK}
    if track not in limits:
        raise ValueError(f"track: {track!r}, expected one of {sorted(limits)}")
    return limits[track]


#: The name of the EN 1990 A2.4.4.2.1(5) mode and filter cut-off max(30 Hz, 1.5 f₁, f₃) wherever a
#: parameter or a file takes a code rule instead of a number.
EN1990_CUTOFF = "en1990"
#: The former spelling of :data:`EN1990_CUTOFF`, still accepted with a DeprecationWarning.
_DEPRECATED_CUTOFF = "en1991"


def cutoff_name(value: object, field: str) -> object:
    """``value`` with the deprecated spelling ``"en1991"`` of the EN 1990 cut-off replaced by
    ``"en1990"`` (and a DeprecationWarning naming ``field``); anything else unchanged."""
    if value == _DEPRECATED_CUTOFF:
        warnings.warn(f"{field}: 'en1991' is deprecated, write 'en1990' (the cut-off max(30 Hz, 1.5 f1, f3) is "
                      "the rule of EN 1990 A2.4.4.2.1(5))", DeprecationWarning, stacklevel=3)
        return EN1990_CUTOFF
    return value


def mode_cutoff_hz(frequencies_hz) -> float:
    """Highest frequency to consider for deck acceleration [Hz]: max(30 Hz, 1.5 f₁, f₃)
    (EN 1990 A2.4.4.2.1(5), EN 1991-2 6.4.6)."""
    f = np.asarray(frequencies_hz, dtype=float).ravel()
    if f.size == 0:
        raise ValueError("frequencies_hz: empty")
    return _core.en1990_cutoff_hz(f.tolist())


def en1991_damping(span_m: float, deck: str = "prestressed_concrete") -> float:
    """Lower-bound damping ratio ζ [-] of EN 1991-2 Table 6.6 for a span ``span_m`` [m].

    ``deck``: "steel_composite" (ζ% = 0.5 + 0.125(20 − L)), "prestressed_concrete"
    (1.0 + 0.07(20 − L)) or "reinforced_concrete" (filler beam and reinforced concrete,
    1.5 + 0.07(20 − L)), each for L < 20 m and constant beyond.
    """
    table = {"steel_composite": (0.5, 0.125), "prestressed_concrete": (1.0, 0.07),
             "reinforced_concrete": (1.5, 0.07)}
    if deck not in table:
        raise ValueError(f"deck: {deck!r}, expected one of {sorted(table)}")
    if not span_m > 0:
        raise ValueError(f"span_m: {span_m}, must be positive")
    base, slope = table[deck]
    return 0.01 * (base + slope * max(0.0, 20.0 - span_m))


def resonance_speeds_kmh(frequency_hz: float, spacing_m: float, orders=(1, 2, 3)) -> list[float]:
    """Resonance speeds v = f·d/j [km/h] for a regular axle-group spacing ``d`` (e.g. the coach
    length D of an HSLM-A train) and orders j."""
    return [3.6 * frequency_hz * spacing_m / j for j in orders]


@dataclass(frozen=True)
class Resonance:
    """One predicted resonance speed v = f_i·D/j of a train with regular coach length D.

    ``mode`` is the 1-based mode number i of f_i [Hz], ``order`` the j of the formula."""

    mode: int
    order: int
    frequency_hz: float
    coach_length_m: float
    train: str = ""

    @property
    def speed_kmh(self) -> float:
        return 3.6 * self.frequency_hz * self.coach_length_m / self.order

    @property
    def label(self) -> str:
        """The formula with its numbers, e.g. ``f₂·D/3``."""
        return f"f{_SUBSCRIPT_DIGITS[self.mode]}·D/{self.order}"

    @property
    def family(self) -> str:
        """The legend entry shared by every order: ``v = f₂·D/j, D = 25 m (HSLM-A8)``."""
        who = f" ({self.train})" if self.train else ""
        return f"v = f{_SUBSCRIPT_DIGITS[self.mode]}·D/j, D = {self.coach_length_m:g} m{who}"


_SUBSCRIPT_DIGITS = {i: "".join("₀₁₂₃₄₅₆₇₈₉"[int(c)] for c in str(i)) for i in range(1, 100)}


def resonances(frequencies_hz, coach_length_m: float, *, modes: Sequence[int] = (1,),
               orders: Sequence[int] = (1, 2, 3), train: str = "") -> list[Resonance]:
    """The resonances v = f_i·D/j of modes ``modes`` (1-based) for orders ``orders``."""
    f = np.asarray(frequencies_hz, dtype=float).ravel()
    return [Resonance(mode=i, order=j, frequency_hz=float(f[i - 1]), coach_length_m=float(coach_length_m), train=train)
            for i in modes if i <= f.size for j in orders]
