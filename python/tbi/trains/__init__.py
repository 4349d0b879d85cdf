"""Trains as moving axle loads (TLM) or multibody vehicles (VBI): the shipped catalogue and
user train files.

>>> from tbi import trains
>>> trains.get("HSLM-A1").n_axles
50
>>> trains.hslm_a(1, model="vbi").n_wheelsets
50
"""

from .axle_train import AxleTrain, from_axles
from .catalogue import catalogue, get, metro_type_a, renfe_s100, renfe_s102
from .hslm import hslm_a
from .train_file import load_train, parse_train, save_train, train_to_toml
from .vbi_train import VbiTrain, load_vbi_train

__all__ = [
    "AxleTrain",
    "VbiTrain",
    "catalogue",
    "from_axles",
    "get",
    "hslm_a",
    "load_train",
    "load_vbi_train",
    "metro_type_a",
    "parse_train",
    "renfe_s100",
    "renfe_s102",
    "save_train",
    "train_to_toml",
]
