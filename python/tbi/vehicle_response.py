"""The vehicle side of a VBI passage: car-body accelerations, wheel–rail forces, DOF histories."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from ._repr import ShortRepr

from . import indices
from .codes import COMFORT_LEVELS
from .indices.sperling import LOWEST_FREQUENCY_HZ

#: Index of the right (r₁, y = −b₁) and left (r₂, y = +b₁) wheel in the last axis of
#: :attr:`VehicleResponse.wheel_forces`.
RIGHT, LEFT = 0, 1


@dataclass(repr=False)
class VehicleResponse(ShortRepr):
    """Response of a multibody train during one passage, sampled at the result's ``t``.

    Attributes
    ----------
    car_body_labels : (n_b,) labels, e.g. ``"P1.body"``, ``"A3.body"``.
    car_body_acceleration : (nt, n_b) vertical acceleration of each car body's reference point
        (midpoint between its bogies) [m/s², +z up]; hinged bodies by seed 002 Eq. 14. Zero
        at static equilibrium: the dynamic part, as the comfort indices expect.
    wheelset_labels : (n_w,) labels, front to rear.
    wheel_forces : (nt, n_w, 2) wheel–rail contact force [N] of the right (``[..., 0]``) and
        left (``[..., 1]``) wheel of each wheelset, positive when the rail pushes the wheel up,
        from the wheelset equations (second row of seed 002 Eq. 5).
    static_wheel_loads : (n_w, 2) static wheel loads P̄ on rigid, level rails [N].
    dof_labels : (n_v,) labels of the vehicle DOFs x_v (``"A3.body:pitch"``).
    dt : sampling interval of the series [s] (the run's time step).
    displacement, velocity, acceleration : (nt, n_v) x_v, ẋ_v, ẍ_v [m, rad, /s, /s²], or
        None unless the run kept them (``record_vehicle=True``).
    """

    car_body_labels: list[str]
    car_body_acceleration: np.ndarray
    wheelset_labels: list[str]
    wheel_forces: np.ndarray
    static_wheel_loads: np.ndarray
    dof_labels: list[str]
    dt: float
    displacement: np.ndarray | None = None
    velocity: np.ndarray | None = None
    acceleration: np.ndarray | None = None

    @property
    def wheel_labels(self) -> list[str]:
        """(2 n_w,) ``"<wheelset>:right"``, ``"<wheelset>:left"``, in the column order of
        :meth:`contact_forces`."""
        return [f"{w}:{side}" for w in self.wheelset_labels for side in ("right", "left")]

    def contact_forces(self) -> np.ndarray:
        """(nt, 2 n_w) wheel forces [N], one column per wheel (see :attr:`wheel_labels`) —
        the ``contact_force`` argument of :func:`tbi.indices.wheel_unloading`."""
        return self.wheel_forces.reshape(self.wheel_forces.shape[0], -1)

    def static_loads(self) -> np.ndarray:
        """(2 n_w,) static wheel loads P̄ [N] in the column order of :meth:`contact_forces`."""
        return self.static_wheel_loads.reshape(-1)

    def reference_loads(self) -> np.ndarray:
        """(2 n_w,) P̄ of the unloading ratio [N]: the mean static wheel load of each wheel's
        wheelset, (P̄_right + P̄_left)/2 (seed 001 §4.2.2), in the column order of
        :meth:`contact_forces`. Equal to :meth:`static_loads` for a laterally symmetric vehicle
        (every shipped train)."""
        return np.repeat(self.static_wheel_loads.mean(axis=1), 2)

    def unloading_ratio(self) -> np.ndarray:
        """(nt, 2 n_w) wheel unloading ΔP/P̄ = (P̄ − P(t))/P̄ [-], P̄ of :meth:`reference_loads`
        (seed 001 §4.2.2, Eq. 17)."""
        p_bar = self.reference_loads()
        return (p_bar - self.contact_forces()) / p_bar

    # ------------------------------------------------------------------ indices
    def comfort(self, *, lowpass_hz: float | None = None,
                levels: Mapping[str, float] = COMFORT_LEVELS) -> indices.CarBodyComfort:
        """Peak vertical car-body acceleration b_v [m/s²] per car body and its EN 1990 A2
        comfort level (Table A2.9: ≤ 1.0 very good, ≤ 1.3 good, ≤ 2.0 m/s² acceptable):
        :func:`tbi.indices.car_body_comfort` of :attr:`car_body_acceleration` (unfiltered
        unless ``lowpass_hz`` [Hz] is given)."""
        return indices.car_body_comfort(self.car_body_acceleration, dt=self.dt, lowpass_hz=lowpass_hz, levels=levels)

    def wheel_unloading(self, *, lowpass_hz: float | None = None,
                        limits: Mapping[str, float] = indices.UNLOADING_LIMITS) -> indices.WheelUnloading:
        """Max ΔP/P̄ [-] per wheel (columns of :attr:`wheel_labels`) and its verdict against
        seed 001 Eq. 17 (≤ 0.60 increased safety margin, ≤ 0.65 eligible):
        :func:`tbi.indices.wheel_unloading` of :meth:`contact_forces` with P̄ of
        :meth:`reference_loads`."""
        return indices.wheel_unloading(self.contact_forces(), self.reference_loads(), dt=self.dt,
                                       lowpass_hz=lowpass_hz, limits=limits)

    def sperling(self, *, max_frequency_hz: float | None = None) -> indices.SperlingIndex:
        """Vertical Sperling ride index Wz [-] per car body (seed 003 §6):
        :func:`tbi.indices.sperling_index` of :attr:`car_body_acceleration` over the whole record
        (approach, bridge and tail; the record must last ≥ 2 s). Compare Wz only between records
        of equal length (it scales as length^(-1/20), docs/indices.md)."""
        return indices.sperling_index(self.car_body_acceleration, dt=self.dt, direction="vertical",
                                      max_frequency_hz=max_frequency_hz)

    def summary(self) -> dict:
        """The vehicle indices, JSON-friendly: per car body the peak |acceleration| [m/s²], its
        EN 1990 A2 comfort level and the Sperling Wz (None if the record is shorter than 2 s);
        the largest ΔP/P̄ [-], its wheel and verdict (seed 001 Eq. 17), the smallest wheel force
        [N] and whether a wheel lost contact; and the limits used."""
        comfort = self.comfort()
        unloading = self.wheel_unloading()
        k = unloading.worst
        n_steps = self.car_body_acceleration.shape[0]
        wz = (self.sperling().wz.tolist()
              if n_steps * self.dt * LOWEST_FREQUENCY_HZ >= 1.0 else None)
        return {
            "car_body_labels": list(self.car_body_labels),
            "max_abs_car_body_acceleration_m_s2": comfort.max_abs_acceleration.tolist(),
            "comfort_level": list(comfort.level),
            "worst_comfort_level": comfort.worst_level,
            "comfort_limits_m_s2": dict(COMFORT_LEVELS),
            "sperling_wz": wz,
            "max_sperling_wz": None if wz is None else max(wz),
            "max_unloading_ratio": float(unloading.max_ratio[k]),
            "max_unloading_wheel": self.wheel_labels[k],
            "unloading_verdict": unloading.verdict[k],
            "unloading_limits": dict(indices.UNLOADING_LIMITS),
            "min_wheel_force_n": float(self.wheel_forces.min()),
            "contact_lost": bool(unloading.contact_lost.any()),
        }

    def arrays(self) -> dict[str, np.ndarray]:
        """Every array, keyed for an NPZ file (``vehicle_*``)."""
        out = {"vehicle_car_body_acceleration": self.car_body_acceleration,
               "vehicle_wheel_forces": self.wheel_forces,
               "vehicle_static_wheel_loads": self.static_wheel_loads,
               "vehicle_car_body_labels": np.array(self.car_body_labels),
               "vehicle_wheelset_labels": np.array(self.wheelset_labels),
               "vehicle_dof_labels": np.array(self.dof_labels)}
        for name in ("displacement", "velocity", "acceleration"):
            value = getattr(self, name)
            if value is not None:
                out[f"vehicle_{name}"] = value
        return out
