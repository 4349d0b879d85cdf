"""The ten HSLM-A trains of EN 1991-2 (High-Speed Load Model A) as axle-load lists.

Each HSLM-A train is defined by four numbers (EN 1991-2 Table 6.3, kept with their
source in ``data/hslm_a.toml``): the number of intermediate coaches N, the coach length
D, the bogie axle spacing d and the axle load P. The axles are laid out by the rule of
EN 1991-2 Fig. 6.12 as encoded in the benchmark ``ss25_hslm_a1.json``
(``train.layout_rule``); see :func:`hslm_axle_positions` and docs/trains.md.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .._files.toml import TomlFile
from ..errors import TrainFileError
from .axle_train import AxleTrain
from .data_files import read_data_file
from .models import check_model

_DATA_FILE = "hslm_a.toml"


@dataclass(frozen=True)
class HslmLayout:
    """Geometry shared by all HSLM-A trains (EN 1991-2 Fig. 6.12).

    Attributes
    ----------
    power_car_axles_m : tuple of float
        Axles of the leading power car behind the first axle [m]: (0, 3, 14, 17).
    power_car_to_end_coach_m : float
        Last power-car axle to first end-coach axle [m]: 3.525.
    """

    power_car_axles_m: tuple[float, ...]
    power_car_to_end_coach_m: float


@dataclass(frozen=True)
class HslmParameters:
    """The EN 1991-2 Table 6.3 parameters of one HSLM-A train.

    Attributes
    ----------
    name : str
        ``"HSLM-A1"`` … ``"HSLM-A10"``.
    n_intermediate_coaches : int
        N, number of intermediate coaches.
    coach_length_m : float
        D, coach length = spacing of the Jacobs bogie centres [m].
    bogie_axle_spacing_m : float
        d, axle spacing within a bogie [m] (seed 002 writes it 2·d₁).
    axle_load_n : float
        P, load of every axle [N].
    """

    name: str
    n_intermediate_coaches: int
    coach_length_m: float
    bogie_axle_spacing_m: float
    axle_load_n: float

    @property
    def n_axles(self) -> int:
        """2N + 14: 2×4 power-car axles, 2×2 end-coach axles, (N+1) Jacobs bogies of 2."""
        return 2 * self.n_intermediate_coaches + 14


def hslm_axle_positions(params: HslmParameters, layout: HslmLayout) -> np.ndarray:
    """Axle positions of an HSLM-A train behind its first axle (EN 1991-2 Fig. 6.12).

    With power-car axles p = (0, 3, 14, 17) m, gap g = 3.525 m from the last power-car
    axle to the end coach, N, D, d of the train:

    * leading power car: p;
    * leading end coach, outer bogie: p₋₁ + g and p₋₁ + g + d;
    * coupling point c₀ = p₋₁ + g/2; N + 1 Jacobs bogies centred at c₀ + i·D
      (i = 1 … N+1), axles at the centre ± d/2;
    * total length (first to last axle) L_t = c₀ + (N + 2)·D + g/2 + p₋₁;
    * trailing end coach and power car: the leading six axles mirrored, L_t − x.

    That gives 2N + 14 axles. For HSLM-A1 it reproduces the 50 ``axle_offsets_m`` of
    the benchmark ``ss25_hslm_a1.json`` exactly.

    Parameters
    ----------
    params : HslmParameters
    layout : HslmLayout

    Returns
    -------
    (2N + 14,) float ndarray
        Non-decreasing positions [m], first 0, last L_t.
    """
    n, coach, spacing = (params.n_intermediate_coaches, params.coach_length_m,
                         params.bogie_axle_spacing_m)
    last_power_axle = layout.power_car_axles_m[-1]
    gap = layout.power_car_to_end_coach_m
    leading = np.array([*layout.power_car_axles_m, last_power_axle + gap,
                        last_power_axle + gap + spacing])
    coupling = last_power_axle + gap / 2.0
    centres = coupling + coach * np.arange(1, n + 2)
    jacobs = np.column_stack([centres - spacing / 2.0, centres + spacing / 2.0]).ravel()
    total = coupling + (n + 2) * coach + gap / 2.0 + last_power_axle
    trailing = total - leading[::-1]
    return np.concatenate([leading, jacobs, trailing])


def _number(value: object, *, file: str, line: int | None, field: str, integer: bool = False,
            allow_zero: bool = False) -> float:
    """A positive (or non-negative) finite number, or whole number, from the HSLM data file."""
    number = value if isinstance(value, (int, float)) and not isinstance(value, bool) else None
    if (number is None or (integer and not isinstance(number, int)) or not math.isfinite(number)
            or number < 0 or (number == 0 and not allow_zero)):
        kind = "whole number" if integer else "finite number"
        sign = "non-negative" if allow_zero else "positive"
        raise TrainFileError(f"must be a {sign} {kind}, got {value!r}", file=file, line=line,
                             field=field)
    return number


@functools.lru_cache(maxsize=1)
def _load_table() -> tuple[str, HslmLayout, tuple[HslmParameters, ...]]:
    """Read and validate ``data/hslm_a.toml`` once: (source, layout, ten parameter sets)."""
    text, file = read_data_file(_DATA_FILE)
    parsed = TomlFile.from_text(text, file=file, error_type=TrainFileError)
    doc, lines = parsed.data, parsed.lines
    try:
        source, layout_doc, trains_doc = doc["source"], doc["layout"], doc["train"]
        axle_line = lines.line("power_car_axles_m", "layout")
        axles = tuple(float(_number(x, file=file, line=axle_line, allow_zero=True,
                                    field=f"layout.power_car_axles_m[{i}]"))
                      for i, x in enumerate(layout_doc["power_car_axles_m"]))
        gap = float(_number(layout_doc["power_car_to_end_coach_m"], file=file,
                            line=lines.line("power_car_to_end_coach_m", "layout"),
                            field="layout.power_car_to_end_coach_m"))
    except KeyError as exc:
        raise TrainFileError("missing", file=file, field=str(exc.args[0])) from exc
    if not axles or axles[0] != 0.0 or any(b < a for a, b in zip(axles, axles[1:])):
        raise TrainFileError(f"must start at 0 and not decrease, got {axles}", file=file,
                             line=axle_line, field="layout.power_car_axles_m")
    table = []
    for i, entry in enumerate(trains_doc):
        def get(key: str, integer: bool = False, i: int = i, entry: dict = entry) -> float:
            line = lines.line(key, "train", i)
            if key not in entry:
                raise TrainFileError("missing", file=file, line=line, field=f"train[{i}].{key}")
            return _number(entry[key], file=file, line=line, field=f"train[{i}].{key}",
                           integer=integer)
        name = entry.get("name")
        if name != f"HSLM-A{i + 1}":
            raise TrainFileError(f"expected 'HSLM-A{i + 1}' (trains in order), got {name!r}",
                                 file=file, line=lines.line("name", "train", i),
                                 field=f"train[{i}].name")
        table.append(HslmParameters(
            name=name, n_intermediate_coaches=int(get("n_intermediate_coaches", True)),
            coach_length_m=float(get("coach_length_m")),
            bogie_axle_spacing_m=float(get("bogie_axle_spacing_m")),
            axle_load_n=1e3 * float(get("axle_load_kn"))))
    if len(table) != 10:
        raise TrainFileError(f"EN 1991-2 defines 10 HSLM-A trains, the file has {len(table)}",
                             file=file, field="train")
    return source, HslmLayout(axles, gap), tuple(table)


def _check_index(n: object) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= 10:
        raise ValueError(f"HSLM-A train number must be a whole number 1 to 10, got {n!r}")
    return int(n)


def hslm_a_parameters(n: int) -> HslmParameters:
    """EN 1991-2 Table 6.3 parameters (N, D, d, P) of HSLM-A``n``, ``n`` = 1 … 10."""
    return _load_table()[2][_check_index(n) - 1]


def hslm_a_layout() -> HslmLayout:
    """The fixed geometry shared by the ten HSLM-A trains."""
    return _load_table()[1]


def hslm_a(n: int, *, model: str = "tlm"):
    """HSLM-A train number ``n`` (1 … 10) of EN 1991-2.

    Parameters
    ----------
    n : int
        Train number, 1 to 10.
    model : str
        ``"tlm"``: moving axle loads; ``"vbi"``: the multibody train of seed 002 Table 4
        (:class:`~tbi.trains.VbiTrain`, same axle layout, static axle loads within 0.013 % of P).

    Returns
    -------
    AxleTrain or VbiTrain
        2N + 14 axles, all of load P, laid out by :func:`hslm_axle_positions`.

    Raises
    ------
    ValueError
        ``n`` outside 1 … 10, or an unknown ``model``.
    """
    index = _check_index(n)
    if check_model(model) == "vbi":
        from .vbi_train import vbi_catalogue_train

        return vbi_catalogue_train(f"HSLM-A{index}")
    source, layout, table = _load_table()
    params = table[index - 1]
    positions = hslm_axle_positions(params, layout)
    return AxleTrain(name=params.name, axle_positions_m=positions,
                     axle_loads_n=np.full(positions.size, params.axle_load_n),
                     source=source)
