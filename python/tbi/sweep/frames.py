"""A :class:`~tbi.sweep.result.SpeedSweep` as an xarray Dataset and a tidy pandas DataFrame
(both optional; the helpers and conventions of :mod:`tbi._frames`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .._frames import meta_attrs, pandas_module, point_xy, xarray_module

if TYPE_CHECKING:
    from .result import SpeedSweep


def sweep_dataset(s: SpeedSweep) -> Any:
    xr = xarray_module()
    xy = point_xy(s.point_xy_m, len(s.labels))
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
    attrs = {**meta_attrs(s.meta), "warnings": "; ".join(c for c, _ in s.warnings)}
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def sweep_frame(s: SpeedSweep) -> Any:
    pd = pandas_module()
    n_t, n_v, n_p = s.max_acceleration.shape
    xy = point_xy(s.point_xy_m, n_p)
    index = pd.MultiIndex.from_product([list(s.train_names), np.asarray(s.speeds_kmh, dtype=float), list(s.labels)],
                                       names=["train", "speed_kmh", "point"])
    frame = pd.DataFrame({"x_m": np.tile(xy[:, 0], n_t * n_v), "y_m": np.tile(xy[:, 1], n_t * n_v),
                          "max_acceleration_m_s2": s.max_acceleration.ravel(),
                          "max_displacement_m": s.max_displacement.ravel()}, index=index)
    frame.attrs.update(meta_attrs(s.meta), units={"speed_kmh": "km/h", "x_m": "m", "y_m": "m",
                                                "max_acceleration_m_s2": "m/s^2", "max_displacement_m": "m"})
    return frame
