"""The catalogue of candidate effects, and how to add your own.

>>> from tbi.diagnose import catalogue
>>> [e.name for e in catalogue.default_catalogue()]          # doctest: +NORMALIZE_WHITESPACE
['vbi', 'irregularity', 'damping', 'stiffness', 'added_mass', 'eccentric_track', 'span_coupling',
 'load_distribution', 'elastic_bearings', 'sensor_delay', 'sensor_gain']

``register_effect(MyEffect())`` adds a user effect (docs/diagnosis.md, "Writing an effect"):
``diagnose`` then screens and fits it like the built-in ones.
"""

from __future__ import annotations

from ..model.effect import Effect
from ..model.registry import get_effect, register_builtin, register_effect, unregister_effect, user_effects
from .effects.added_mass import AddedMass
from .effects.bearings import ElasticBearings
from .effects.damping import ModalDamping
from .effects.eccentric_track import EccentricTrack
from .effects.load_distribution import LoadDistribution
from .effects.sensors import SensorDelay, SensorGain
from .effects.span_coupling import SpanCoupling
from .effects.stiffness import FrequencyScale
from .effects.vbi import TrackIrregularity, VehicleBridgeInteraction


def default_catalogue() -> list[Effect]:
    """A fresh list of the built-in effects, in report order."""
    return [VehicleBridgeInteraction(), TrackIrregularity(), ModalDamping(), FrequencyScale(), AddedMass(),
            EccentricTrack(), SpanCoupling(), LoadDistribution(), ElasticBearings(), SensorDelay(), SensorGain()]


def catalogue() -> list[Effect]:
    """The built-in effects followed by the registered user effects."""
    return default_catalogue() + user_effects()


register_builtin(default_catalogue())

__all__ = ["catalogue", "default_catalogue", "get_effect", "register_effect", "unregister_effect"]
