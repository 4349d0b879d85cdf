"""The named trains shipped with tbi and lookup by name.

Names are case-insensitive: ``HSLM-A1`` … ``HSLM-A10`` (EN 1991-2), ``RENFE-S100`` and
``RENFE-S102`` (seed 002, Table 3), ``METRO-TYPE-A`` (seed 000, Table 1). The real
trains live in ``data/*.toml`` files in the train-file layout (docs/trains.md).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TYPE_CHECKING, Literal, overload

from .axle_train import AxleTrain
from .data_files import read_data_file
from .hslm import hslm_a
from .models import check_model
from .train_file import parse_train

if TYPE_CHECKING:
    from .vbi_train import VbiTrain


@functools.lru_cache(maxsize=None)
def _packaged_train(filename: str) -> AxleTrain:
    # AxleTrain is immutable (read-only arrays), so one parsed copy can be shared.
    text, file = read_data_file(filename)
    return parse_train(text, file=file)


def _vbi(name: str):
    from .vbi_train import vbi_catalogue_train

    return vbi_catalogue_train(name)


def renfe_s100(*, model: str = "tlm"):
    """RENFE S100 (articulated, 26 axles): seed 002, Appendix 1, Table 3.

    ``model="tlm"``: positions as printed (distance from the train front), shifted to the
    first axle; loads as printed, including their asymmetry (docs/trains.md).
    ``model="vbi"``: the multibody train of seed 002 Table 5 (its static axle loads differ
    from Table 3, docs/vbi-matrices.md §6).
    """
    if check_model(model) == "vbi":
        return _vbi("RENFE-S100")
    return _packaged_train("renfe_s100.toml")


def renfe_s102(*, model: str = "tlm"):
    """RENFE S102 (Talgo 350, 21 axles): seed 002, Appendix 1, Table 3 (``model="tlm"``) or
    the multibody train of Table 5 (``model="vbi"``)."""
    if check_model(model) == "vbi":
        return _vbi("RENFE-S102")
    return _packaged_train("renfe_s102.toml")


def metro_type_a(*, model: str = "tlm"):
    """Type-A metro train of 8 four-axle vehicles (32 axles): seed 000, Tables 1-2.

    Axle positions follow from the bogie centre distance (15.7 m), the wheelbase
    (2.5 m) and an assumed car length of 22.8 m; each axle carries a quarter of the
    vehicle mass (54.51 t) times 9.81 m/s². See data/metro_type_a.toml and docs/trains.md.
    ``model="vbi"``: the multibody metro train of data/vbi/metro_type_a.toml (3D values
    beyond seed 000 assumed, listed in the file).
    """
    if check_model(model) == "vbi":
        return _vbi("METRO-TYPE-A")
    return _packaged_train("metro_type_a.toml")


def _builders() -> dict[str, Callable[..., AxleTrain | VbiTrain]]:
    builders: dict[str, Callable[..., AxleTrain | VbiTrain]] = {
        f"HSLM-A{n}": functools.partial(hslm_a, n) for n in range(1, 11)}
    builders["RENFE-S100"] = renfe_s100
    builders["RENFE-S102"] = renfe_s102
    builders["METRO-TYPE-A"] = metro_type_a
    return builders


def catalogue() -> tuple[str, ...]:
    """Names of the shipped trains, in catalogue order (HSLM-A1 … A10, real trains)."""
    return tuple(_builders())


@overload
def get(name: str, *, model: Literal["tlm"] = "tlm") -> AxleTrain: ...
@overload
def get(name: str, *, model: Literal["vbi"]) -> VbiTrain: ...
@overload
def get(name: str, *, model: str) -> AxleTrain | VbiTrain: ...
def get(name: str, *, model: str = "tlm") -> AxleTrain | VbiTrain:
    """The shipped train called ``name`` (case-insensitive, e.g. ``"hslm-a7"``).

    Raises
    ------
    ValueError
        Unknown name (the message lists the catalogue), or an unavailable ``model``.
    """
    if not isinstance(name, str):
        raise ValueError(f"train name must be a string, got {name!r}")
    builders = _builders()
    key = name.strip().upper()
    if key not in builders:
        raise ValueError(f"unknown train {name!r}; the catalogue has: {', '.join(builders)} "
                         "(user trains: tbi.trains.load_train(path))")
    return builders[key](model=model)
