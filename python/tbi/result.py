"""Results of a simulation: arrays with named fields plus the metadata that produced them."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from ._repr import ShortRepr, describe

if TYPE_CHECKING:
    from .indices import DynamicAmplification
    from .vehicle_response import VehicleResponse


@dataclass(repr=False)
class PassageResult(ShortRepr):
    """Response of one train passage.

    Arrays are ``(n_steps, n_points)`` at times ``t`` (t[0] = 0: the first axle at the start of
    the track). Displacements in m (+z up, so the deflection under the train is negative),
    velocities in m/s, accelerations in m/s².

    Attributes
    ----------
    t : (nt,) time [s].
    labels : output-point labels, one per column.
    displacement, velocity, acceleration : (nt, np).
    acceleration_raw : (nt, np) or None — the unfiltered acceleration when a low-pass was asked.
    q, qd, qdd : (nt, m) modal coordinates, or None unless ``record_modal=True``.
    speed_m_s : train speed [m/s]; ``speed_kmh`` the same in km/h.
    t_exit : time the last axle leaves the bridge [s]; the rest is free vibration.
    warnings : (code, message) pairs raised by the code rules (mode cut-off, time step).
    meta : everything else that defines the run (train, method, dt, modes, damping, ...).
    point_xy_m : (np, 2) plan coordinates x, y [m] of the output points, or None.
    vehicle : the multibody train's response of a VBI run
        (:class:`tbi.vehicle_response.VehicleResponse`: car-body accelerations, wheel forces,
        static wheel loads, ΔP/P̄, DOF histories), None for moving loads.
    """

    t: np.ndarray
    labels: list[str]
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    speed_m_s: float
    t_exit: float
    acceleration_raw: np.ndarray | None = None
    q: np.ndarray | None = None
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    warnings: list[tuple[str, str]] = field(default_factory=list)
    meta: dict = field(default_factory=dict)
    vehicle: "VehicleResponse | None" = None
    point_xy_m: np.ndarray | None = None

    @property
    def speed_kmh(self) -> float:
        return 3.6 * self.speed_m_s

    def _summary_items(self) -> list[tuple[str, str]]:
        dt = self.meta.get("dt")
        items = [("", f"{self.meta.get('train', '?')} at {self.speed_kmh:.4g} km/h"),
                 ("model", str(self.meta.get("model", "?"))),
                 ("steps", f"{self.t.size}" + (f" × {1e3 * float(dt):g} ms" if dt else "")),
                 ("points", describe(list(self.labels)) if len(self.labels) > 4 else repr(list(self.labels))),
                 ("max |a|", f"{float(np.max(np.abs(self.acceleration))):.4g} m/s²" if self.acceleration.size else "—"),
                 ("max |w|", f"{1e3 * float(np.max(np.abs(self.displacement))):.4g} mm"
                  if self.displacement.size else "—")]
        if self.vehicle is not None:
            items.append(("vehicle", "VehicleResponse(…)"))
        if self.warnings:
            items.append(("warnings", ", ".join(c for c, _ in self.warnings)))
        return items

    @property
    def dt(self) -> float:
        return float(self.meta["dt"])

    def to_xarray(self):
        """The histories as an :class:`xarray.Dataset` (``pip install 'tbi[xarray]'``): variables
        displacement [m], velocity [m/s], acceleration [m/s²] (and acceleration_raw) over the
        dimensions ``time`` [s] and ``point`` (label), with the coordinates ``x``, ``y`` [m] of
        each point; units in each variable's ``attrs["units"]``, the run in the dataset's attrs."""
        from ._frames import passage_dataset

        return passage_dataset(self)

    def to_dataframe(self):
        """The histories as a tidy :class:`pandas.DataFrame` (``pip install pandas``): one row
        per time and point (MultiIndex ``time_s``, ``point``), columns ``x_m``, ``y_m``,
        ``displacement_m``, ``velocity_m_s``, ``acceleration_m_s2`` (and
        ``acceleration_raw_m_s2``); units and the run in ``attrs``."""
        from ._frames import passage_frame

        return passage_frame(self)

    def max_abs_displacement(self) -> np.ndarray:
        """max |w| per output point [m]."""
        return np.max(np.abs(self.displacement), axis=0)

    def max_abs_acceleration(self) -> np.ndarray:
        """max |a| per output point [m/s²] (filtered if a low-pass was asked)."""
        return np.max(np.abs(self.acceleration), axis=0)

    def dynamic_amplification(self, quasi_static: "PassageResult | np.ndarray") -> "DynamicAmplification":
        """DAF = Y_d/Y_p of the deck displacement per output point, and μ = DAF − 1
        (seed 004 §3.4; :func:`tbi.indices.dynamic_amplification`).

        Parameters
        ----------
        quasi_static : the static reference at the same output points: either a run of the
            same train at a crawl speed (a PassageResult), or the (n_points,) peak quasi-static
            deflections Y_p [m] of :func:`tbi.quasi_static_peaks` (cheaper: no time steps).
            For a VBI run, the static axle loads of the VbiTrain.
        """
        from .errors import InputError
        from .indices import dynamic_amplification

        if isinstance(quasi_static, PassageResult):
            reference = quasi_static.displacement
        else:
            peaks = np.asarray(quasi_static, dtype=float)
            if peaks.shape != (len(self.labels),):
                raise InputError(f"shape {peaks.shape}, expected ({len(self.labels)},): one peak deflection per "
                                 "output point (or a PassageResult)", field="quasi_static")
            # Two equal rows: a "history" whose max |y| is the peak itself.
            reference = np.vstack([peaks, peaks])
        if np.ndim(reference) == 2 and reference.shape[1] == len(self.labels):
            still = np.flatnonzero(np.max(np.abs(reference), axis=0) == 0.0)
            if still.size:
                raise InputError(f"no static deflection at output point {self.labels[still[0]]!r} (a support?): "
                                 "the DAF is undefined there; leave such points out of the outputs",
                                 field="quasi_static")
        return dynamic_amplification(self.displacement, reference)

    def summary(self) -> dict:
        """Peak values per point and the run metadata, JSON-serialisable."""
        return {
            "speed_kmh": self.speed_kmh,
            "labels": list(self.labels),
            "max_abs_displacement_m": self.max_abs_displacement().tolist(),
            "max_abs_acceleration_m_s2": self.max_abs_acceleration().tolist(),
            "t_exit_s": self.t_exit,
            "warnings": [{"code": c, "message": m} for c, m in self.warnings],
            **({"vehicle": self.vehicle.summary()} if self.vehicle is not None else {}),
            **{k: v for k, v in self.meta.items() if _jsonable(v)},
        }

    def to_npz(self, path: str | os.PathLike, *, overwrite: bool = False) -> Path:
        """Save arrays and metadata (as JSON text) to an NPZ file; never pickles."""
        path = Path(path)
        if path.exists() and not overwrite:
            raise FileExistsError(f"{path}: exists; pass overwrite=True to replace it")
        arrays = {k: getattr(self, k) for k in ("t", "displacement", "velocity", "acceleration",
                                                "acceleration_raw", "q", "qd", "qdd")
                  if getattr(self, k) is not None}
        arrays["labels"] = np.array(self.labels)
        if self.point_xy_m is not None:
            arrays["point_xy_m"] = self.point_xy_m
        if self.vehicle is not None:
            arrays.update(self.vehicle.arrays())
        arrays["summary_json"] = np.array(json.dumps(self.summary()))
        np.savez_compressed(path, **arrays)
        return path


def _jsonable(v) -> bool:
    try:
        json.dumps(v)
        return True
    except (TypeError, ValueError):
        return False
