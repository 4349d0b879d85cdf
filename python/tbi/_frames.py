"""Results as labelled arrays (xarray) and tidy tables (pandas), both optional dependencies.

The layouts are those of :meth:`tbi.PassageResult.to_xarray` / ``to_dataframe`` (here) and
:meth:`tbi.sweep.SpeedSweep.to_xarray` / ``to_dataframe`` (:mod:`tbi.sweep.frames`): SI units
(speeds in km/h, as everywhere in tbi's tables) named in ``attrs["units"]`` of each variable,
output points with their plan coordinates x, y [m].
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import TbiError

if TYPE_CHECKING:
    from .result import PassageResult


class MissingExtraError(TbiError, ImportError):
    """An optional package that this conversion needs is not installed."""


def xarray_module() -> Any:
    try:
        import xarray
    except ImportError as e:
        raise MissingExtraError("to_xarray() needs xarray: pip install 'tbi[xarray]'", name="xarray") from e
    return xarray


def pandas_module() -> Any:
    try:
        import pandas
    except ImportError as e:
        raise MissingExtraError("to_dataframe() needs pandas: pip install pandas", name="pandas") from e
    return pandas


def point_xy(xy: np.ndarray | None, n: int) -> np.ndarray:
    return np.full((n, 2), np.nan) if xy is None else np.asarray(xy, dtype=float)


def meta_attrs(meta: dict[str, Any]) -> dict[str, Any]:
    """The JSON-able scalars of a result's meta, as dataset attributes."""
    return {k: v for k, v in meta.items() if isinstance(v, (str, int, float, bool)) and not isinstance(v, np.generic)}


def passage_dataset(r: PassageResult) -> Any:
    xr = xarray_module()
    xy = point_xy(r.point_xy_m, len(r.labels))
    dims = ("time", "point")
    variables = {"displacement": (dims, r.displacement, {"units": "m", "long_name": "deck displacement (+z up)"}),
                 "velocity": (dims, r.velocity, {"units": "m/s", "long_name": "deck velocity"}),
                 "acceleration": (dims, r.acceleration, {"units": "m/s^2", "long_name": "deck acceleration"
                                                         + (" (low-pass)" if r.acceleration_raw is not None else "")})}
    if r.acceleration_raw is not None:
        variables["acceleration_raw"] = (dims, r.acceleration_raw, {"units": "m/s^2",
                                                                    "long_name": "deck acceleration, unfiltered"})
    coords = {"time": ("time", r.t, {"units": "s"}), "point": ("point", list(r.labels)),
              "x": ("point", xy[:, 0], {"units": "m"}), "y": ("point", xy[:, 1], {"units": "m"})}
    attrs = {**meta_attrs(r.meta), "speed_kmh": r.speed_kmh, "t_exit_s": r.t_exit}
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def passage_frame(r: PassageResult) -> Any:
    pd = pandas_module()
    nt, npt = r.displacement.shape
    xy = point_xy(r.point_xy_m, npt)
    index = pd.MultiIndex.from_product([r.t, list(r.labels)], names=["time_s", "point"])
    columns = {"x_m": np.tile(xy[:, 0], nt), "y_m": np.tile(xy[:, 1], nt),
               "displacement_m": r.displacement.ravel(), "velocity_m_s": r.velocity.ravel(),
               "acceleration_m_s2": r.acceleration.ravel()}
    if r.acceleration_raw is not None:
        columns["acceleration_raw_m_s2"] = r.acceleration_raw.ravel()
    frame = pd.DataFrame(columns, index=index)
    frame.attrs.update(meta_attrs(r.meta), speed_kmh=r.speed_kmh,
                       units={"time_s": "s", "x_m": "m", "y_m": "m", "displacement_m": "m", "velocity_m_s": "m/s",
                              "acceleration_m_s2": "m/s^2", "acceleration_raw_m_s2": "m/s^2"})
    return frame
