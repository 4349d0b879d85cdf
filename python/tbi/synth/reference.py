"""The reference synthetic case: a two-span viaduct, four accelerometers, real trains.

Two simply supported 20 m concrete decks with a deck joint over the pier, ballasted, one track
on the deck axis in the design model; f₁ = 5.5 Hz (both decks), first torsion 13 Hz. Sensors:
A1 at midspan of deck 1 on the centre line, A2 and A3 at the same section on the deck edges
(y = ±4 m), A4 at midspan of deck 2. Trains: RENFE S-100 and S-102 from the catalogue at
160–330 km/h (S-102 resonates with f₁ near 260 km/h, S-100 at the 2nd order near 185 km/h).
"""

from __future__ import annotations

import math

import numpy as np

from ..fe import BeamModel, Span, Support, Track
from ..measure.passage import Sensor
from ..model.model import Model
from ..track import Irregularity
from .generator import Campaign, HiddenEffect, PassageSpec

SPAN_M = 20.0
MASS_PER_M = 12_000.0            # kg/m, deck + ballast
F1_HZ = 5.5                      # first bending frequency of each deck
F_TORSION_HZ = 13.0              # first torsion frequency
RADIUS_OF_GYRATION_M = 2.5


def viaduct_beam(element_size: float = 0.125) -> BeamModel:
    """The design model's beam: EI and GJ from f₁ = (π/2L²)√(EI/m) and f_t = (1/2L)√(GJ/Im)."""
    ei = (2 * SPAN_M**2 * F1_HZ / math.pi) ** 2 * MASS_PER_M
    im = MASS_PER_M * RADIUS_OF_GYRATION_M**2
    gj = (2 * SPAN_M * F_TORSION_HZ) ** 2 * im
    deck = Span(length=SPAN_M, EI=ei, GJ=gj, m=MASS_PER_M, Im=im)
    return BeamModel(spans=(deck, deck), supports=(Support(), Support(continuous=False), Support()),
                     tracks=(Track(eccentricity=0.0),), element_size=element_size,
                     name="2 x 20 m viaduct, design model")


#: The track's vertical profile the model knows (as a track-recording car would give it): a
#: German low-disturbance realisation (seed 001 Eq. 3), 3–25 m, seed 7.
TRACK_PROFILE = Irregularity("german-low", seed=7)


def viaduct_model(damping: float = 0.01, *, track_profile: bool = False) -> Model:
    """The model under test (no hidden effect); ``track_profile``: it knows the track's profile
    (:data:`TRACK_PROFILE`), which the ``irregularity`` candidate needs."""
    return Model(structure=viaduct_beam(), damping=damping, name="2 x 20 m viaduct, design model",
                 track_irregularity=TRACK_PROFILE if track_profile else None)


def viaduct_sensors(displacement: bool = False) -> tuple[Sensor, ...]:
    """A1–A4 accelerometers; with ``displacement`` also D1, a displacement transducer at deck-1 midspan."""
    s: tuple[Sensor, ...] = (Sensor("A1", "acceleration", "+Z", 10.0, 0.0, "m/s^2", description="MEMS, deck 1 midspan, centre line"),
         Sensor("A2", "acceleration", "+Z", 10.0, 4.0, "m/s^2", description="MEMS, deck 1 midspan, left edge"),
         Sensor("A3", "acceleration", "+Z", 10.0, -4.0, "m/s^2", description="MEMS, deck 1 midspan, right edge"),
         Sensor("A4", "acceleration", "+Z", 30.0, 0.0, "m/s^2", description="MEMS, deck 2 midspan, centre line"))
    if displacement:
        s += (Sensor("D1", "displacement", "+Z", 10.0, 0.0, "m", description="laser, deck 1 midspan, centre line"),)
    return s


def viaduct_passages(n: int = 12, speeds_kmh: tuple[float, float] = (160.0, 330.0)) -> list[PassageSpec]:
    """``n`` passages alternating S-100 / S-102 with speeds spread over ``speeds_kmh``."""
    speeds = np.linspace(*speeds_kmh, n)
    trains = ["RENFE-S100", "RENFE-S102"]
    # Interleave so that both trains cover the whole range.
    return [PassageSpec(trains[i % 2], float(round(v, 1))) for i, v in enumerate(speeds)]


def viaduct_campaign(hidden=(), *, n_passages: int = 12, seed: int = 1, displacement: bool = False,
                     track_profile: bool | None = None, **options) -> Campaign:
    """The reference campaign with ``hidden`` = [(effect name, params), ...] (``displacement``: add D1;
    ``track_profile``: the model knows the track profile, default only if ``irregularity`` is hidden)."""
    if track_profile is None:
        track_profile = any(e == "irregularity" for e, _ in hidden)
    return Campaign(model=viaduct_model(track_profile=track_profile), hidden=[HiddenEffect(e, dict(p)) for e, p in hidden],
                    passages=viaduct_passages(n_passages), sensors=viaduct_sensors(displacement), seed=seed,
                    bridge="2 x 20 m viaduct (synthetic)", **options)


#: Hidden effects of the reference tests, with values a diagnosis should recover.
REFERENCE_EFFECTS = {
    "damping": {"zeta": 0.022},
    "stiffness": {"scale": 0.94},
    "added_mass": {"mass_ratio": 0.18},
    "eccentric_track": {"offset_m": 1.2},
    "span_coupling": {"k_rot": 0.5 * (2 * SPAN_M**2 * F1_HZ / math.pi) ** 2 * MASS_PER_M / SPAN_M},
    "load_distribution": {"spacing_m": 0.6},
    # The truth's vehicles: the catalogue's multibody trains with a suspension 0.6 × as stiff.
    "vbi": {"suspension_scale": 0.6},
    # The truth's rails: the known profile at 0.8 × its amplitude (plus the VBI trains it acts through).
    "irregularity": {"amplitude": 0.8},
}
