"""Synthetic measured passages from a richer truth model with hidden effects (tests, examples).

>>> from tbi.synth import viaduct_campaign, generate
>>> passages, truth = generate(viaduct_campaign([("damping", {"zeta": 0.022})]))   # doctest: +SKIP
"""

from .generator import Campaign, HiddenEffect, PassageSpec, generate, write_campaign
from .reference import (REFERENCE_EFFECTS, viaduct_beam, viaduct_campaign, viaduct_model, viaduct_passages,
                        viaduct_sensors)
from .sensor_response import ACCELEROMETER, DISPLACEMENT_TRANSDUCER, SensorChain

__all__ = ["ACCELEROMETER", "Campaign", "DISPLACEMENT_TRANSDUCER", "HiddenEffect", "PassageSpec",
           "REFERENCE_EFFECTS", "SensorChain", "generate", "viaduct_beam", "viaduct_campaign", "viaduct_model",
           "viaduct_passages", "viaduct_sensors", "write_campaign"]
