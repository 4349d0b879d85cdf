"""Results as labelled arrays (xarray) and tidy tables (pandas), both optional dependencies.

The layouts are those of :meth:`tbi.PassageResult.to_xarray` / ``to_dataframe`` and
:meth:`tbi.sweep.SpeedSweep.to_xarray` / ``to_dataframe``: SI units (speeds in km/h, as
everywhere in tbi's tables) named in ``attrs["units"]`` of each variable, output points with
their plan coordinates x, y [m].
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import TbiError

if TYPE_CHECKING:
    from .result import PassageResult
    from .sweep.result import SpeedSweep


class MissingExtraError(TbiError, ImportError):
    """An optional package that this conversion needs is not installed."""


def _xarray() -> Any:
    try:
        import xarray
    except ImportError as e:
        raise MissingExtraError("to_xarray() needs xarray: pip install 'tbi[xarray]'", name="xarray") from e
    return xarray


def _pandas() -> Any:
    try:
        import pandas
    except ImportError as e:
        raise MissingExtraError("to_dataframe() needs pandas: pip install pandas", name="pandas") from e
    return pandas


def _point_xy(xy: np.ndarray | None, n: int) -> np.ndarray:
    return np.full((n, 2), np.nan) if xy is None else np.asarray(xy, dtype=float)


def _scalars(meta: dict[str, Any]) -> dict[str, Any]:
    """The JSON-able scalars of a result's meta, as dataset attributes."""
    return {k: v for k, v in meta.items() if isinstance(v, (str, int, float, bool)) and not isinstance(v, np.generic)}


def passage_dataset(r: PassageResult) -> Any:
    xr = _xarray()
    xy = _point_xy(r.point_xy_m, len(r.labels))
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
    attrs = {**_scalars(r.meta), "speed_kmh": r.speed_kmh, "t_exit_s": r.t_exit}
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def passage_frame(r: PassageResult) -> Any:
    pd = _pandas()
    nt, npt = r.displacement.shape
    xy = _point_xy(r.point_xy_m, npt)
    index = pd.MultiIndex.from_product([r.t, list(r.labels)], names=["time_s", "point"])
    columns = {"x_m": np.tile(xy[:, 0], nt), "y_m": np.tile(xy[:, 1], nt),
               "displacement_m": r.displacement.ravel(), "velocity_m_s": r.velocity.ravel(),
               "acceleration_m_s2": r.acceleration.ravel()}
    if r.acceleration_raw is not None:
        columns["acceleration_raw_m_s2"] = r.acceleration_raw.ravel()
    frame = pd.DataFrame(columns, index=index)
    frame.attrs.update(_scalars(r.meta), speed_kmh=r.speed_kmh,
                       units={"time_s": "s", "x_m": "m", "y_m": "m", "displacement_m": "m", "velocity_m_s": "m/s",
                              "acceleration_m_s2": "m/s^2", "acceleration_raw_m_s2": "m/s^2"})
    return frame


def sweep_dataset(s: SpeedSweep) -> Any:
    xr = _xarray()
    xy = _point_xy(s.point_xy_m, len(s.labels))
    dims = ("train", "speed", "point")
    variables: dict[str, Any] = {
        "max_acceleration": (dims, s.max_acceleration, {"units": "m/s^2", "long_name": "max |deck acceleration|"}),
        "max_displacement": (dims, s.max_displacement, {"units": "m", "long_name": "max |deck displacement|"})}
    if s.static_displacement is not None:
        variables["static_displacement"] = (("train", "point"), s.static_displacement,
                                            {"units": "m", "long_name": "peak quasi-static deflection"})
    coords: dict[str, Any] = {"train": ("train", list(s.train_names)),
                              "speed": ("speed", np.asarray(s.speeds_kmh, dtype=float), {"units": "km/h"}),
                              "point": ("point", list(s.labels)),
                              "x": ("point", xy[:, 0], {"units": "m"}), "y": ("point", xy[:, 1], {"units": "m"})}
    units = {"max_acceleration": "m/s^2", "max_displacement": "m", "max_car_body_acceleration": "m/s^2",
             "max_wheel_unloading": "1"}
    if s.realisations is not None:
        for name, samples in s.realisations.items():
            sample_dims = ("train", "speed", "realisation", "point") if samples.ndim == 4 else (
                "train", "speed", "realisation")
            variables[f"{name}_samples"] = (sample_dims, samples, {"units": units.get(name, "")})
        coords["realisation"] = ("realisation", np.arange(next(iter(s.realisations.values())).shape[2]))
    if s.vehicle is not None:
        for name, values in s.vehicle.items():
            variables[name] = (("train", "speed"), values, {"units": units.get(name, "")})
    attrs = {**_scalars(s.meta), "warnings": "; ".join(c for c, _ in s.warnings)}
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def sweep_frame(s: SpeedSweep) -> Any:
    pd = _pandas()
    n_t, n_v, n_p = s.max_acceleration.shape
    xy = _point_xy(s.point_xy_m, n_p)
    index = pd.MultiIndex.from_product([list(s.train_names), np.asarray(s.speeds_kmh, dtype=float), list(s.labels)],
                                       names=["train", "speed_kmh", "point"])
    frame = pd.DataFrame({"x_m": np.tile(xy[:, 0], n_t * n_v), "y_m": np.tile(xy[:, 1], n_t * n_v),
                          "max_acceleration_m_s2": s.max_acceleration.ravel(),
                          "max_displacement_m": s.max_displacement.ravel()}, index=index)
    frame.attrs.update(_scalars(s.meta), units={"speed_kmh": "km/h", "x_m": "m", "y_m": "m",
                                                "max_acceleration_m_s2": "m/s^2", "max_displacement_m": "m"})
    return frame
