"""The peaks of a sweep over one bridge: envelopes, the V_lim envelopes, DAF, statistics and checks."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from .._repr import ShortRepr

#: Statistics over irregularity realisations a check can use.
STATISTICS = ("max", "mean", "q95")


@dataclass(repr=False)
class SpeedSweep(ShortRepr):
    """Peak responses of a sweep over one bridge, indexed ``[train, speed, point]``.

    max_acceleration in m/s² (after the low-pass, if one was asked), max_displacement in m.
    With several irregularity realisations these hold the statistic named in
    ``meta["statistic"]`` over them, and :attr:`realisations` the samples.

    Attributes
    ----------
    train_names : (n_trains,) names.
    speeds_kmh : (n_speeds,) [km/h].
    labels : (n_points,) output-point labels.
    max_acceleration, max_displacement : (n_trains, n_speeds, n_points).
    static_displacement : (n_trains, n_points) peak quasi-static deflection of each train [m],
        for the dynamic amplification factor; None if not computed.
    realisations : {"max_acceleration": (n_trains, n_speeds, n_real, n_points), ...} or None;
        VBI sweeps add "max_car_body_acceleration" and "max_wheel_unloading", (n_trains,
        n_speeds, n_real).
    point_xy_m : (n_points, 2) plan coordinates x, y [m] of the output points, or None.
    vehicle : VBI only: {"max_car_body_acceleration": (n_trains, n_speeds) max |a| over the
        train's car bodies [m/s²], "max_wheel_unloading": (n_trains, n_speeds) max ΔP/P̄ over its
        wheels [-]}, the same statistic over realisations as the deck peaks; None for moving loads.
    warnings : (code, message) of the code rules, once each.
    meta : solver settings and provenance.
    """

    train_names: list[str]
    speeds_kmh: np.ndarray
    labels: list[str]
    max_acceleration: np.ndarray
    max_displacement: np.ndarray
    warnings: list[tuple[str, str]] = field(default_factory=list)
    meta: dict = field(default_factory=dict)
    static_displacement: np.ndarray | None = None
    realisations: dict[str, np.ndarray] | None = None
    vehicle: dict[str, np.ndarray] | None = None
    point_xy_m: np.ndarray | None = None

    def _summary_items(self) -> list[tuple[str, str]]:
        names = self.train_names
        trains = ", ".join(names) if len(names) <= 3 else f"{names[0]} … {names[-1]}"
        v = np.asarray(self.speeds_kmh, dtype=float)
        items = [("", f"{len(names)} train(s) [{trains}] × {v.size} speed(s) {v.min():g}–{v.max():g} km/h × "
                      f"{len(self.labels)} point(s)")]
        if self.max_acceleration.size:
            g = self.governing()
            items.append(("max |a|", f"{g['max_acceleration_m_s2']:.4g} m/s² ({g['train']}, {g['speed_kmh']:g} km/h, "
                                     f"{g['point']})"))
        if self.realisations is not None:
            items.append(("realisations", f"{self.meta.get('realisations')} ({self.meta.get('statistic')})"))
        if self.warnings:
            items.append(("warnings", ", ".join(c for c, _ in self.warnings)))
        return items

    def to_xarray(self):
        """The peaks as an :class:`xarray.Dataset` (``pip install 'tbi[xarray]'``): variables
        max_acceleration [m/s²] and max_displacement [m] over the dimensions ``train``,
        ``speed`` [km/h] and ``point`` (coordinates ``x``, ``y`` [m]), static_displacement
        [m] over (train, point), the samples over ``realisation`` when there are several, and
        the vehicle peaks of a VBI sweep over (train, speed); units in each variable's attrs."""
        from .frames import sweep_dataset

        return sweep_dataset(self)

    def to_dataframe(self):
        """The peaks as a tidy :class:`pandas.DataFrame` (``pip install pandas``): one row per
        train, speed and point (MultiIndex ``train``, ``speed_kmh``, ``point``), columns
        ``x_m``, ``y_m``, ``max_acceleration_m_s2``, ``max_displacement_m``; units in ``attrs``."""
        from .frames import sweep_frame

        return sweep_frame(self)

    # ------------------------------------------------------------------ envelopes
    def envelope_acceleration(self) -> np.ndarray:
        """(n_speeds,) max over trains and points [m/s²]."""
        return self.max_acceleration.max(axis=(0, 2))

    def envelope_displacement(self) -> np.ndarray:
        """(n_speeds,) max over trains and points [m]."""
        return self.max_displacement.max(axis=(0, 2))

    def points_vs_vlim(self) -> np.ndarray:
        """(n_points, n_speeds) max deck acceleration at each point over every train and every
        speed up to the upper speed limit V_lim = speeds_kmh[j] [m/s²] (seed 002 Figs. 9a–c)."""
        return np.maximum.accumulate(self.max_acceleration.max(axis=0), axis=0).T

    def envelope_vs_vlim(self) -> np.ndarray:
        """(n_speeds,) max deck acceleration over trains, points and speeds ≤ V_lim [m/s²]
        (seed 002 Fig. 9d)."""
        return np.maximum.accumulate(self.envelope_acceleration())

    def daf(self) -> np.ndarray | None:
        """(n_trains, n_speeds) dynamic amplification of the deflection, Y_d/Y_p at the point of
        the train's largest quasi-static deflection (EN 1991-2 φ'; seed 004 §3.4), or None."""
        if self.static_displacement is None:
            return None
        p = np.argmax(self.static_displacement, axis=1)
        rows = np.arange(len(self.train_names))
        y_p = self.static_displacement[rows, p]
        return self.max_displacement[rows, :, p] / y_p[:, None]

    def statistics(self) -> dict[str, dict[str, np.ndarray]] | None:
        """Mean, standard deviation (ddof = 0) and 95 % quantile (numpy's linear interpolation)
        over irregularity realisations, each (n_trains, n_speeds, n_points); None without them."""
        if self.realisations is None:
            return None
        return {name: realisation_statistics(samples) for name, samples in self.realisations.items()}

    # ------------------------------------------------------------------ checks
    def governing(self) -> dict:
        """Where the largest deck acceleration occurs: train, speed, point and value."""
        i, j, k = np.unravel_index(np.argmax(self.max_acceleration), self.max_acceleration.shape)
        return {"train": self.train_names[i], "speed_kmh": float(self.speeds_kmh[j]), "point": self.labels[k],
                "max_acceleration_m_s2": float(self.max_acceleration[i, j, k])}

    def check(self, limit_m_s2: float) -> dict:
        """EN 1990 A2.4.4.2.1 deck-acceleration check against ``limit_m_s2``, with the verdict
        naming the governing train, speed and point, every exceedance, and the highest upper
        speed limit V_lim up to which the deck passes (None when the lowest speed fails)."""
        gov = self.governing()
        over = np.argwhere(self.max_acceleration.max(axis=2) > limit_m_s2)
        passing = np.flatnonzero(self.envelope_vs_vlim() <= limit_m_s2)
        return {
            "limit_m_s2": limit_m_s2,
            "verdict": "PASS" if gov["max_acceleration_m_s2"] <= limit_m_s2 else "FAIL",
            "governing": gov,
            "utilisation": gov["max_acceleration_m_s2"] / limit_m_s2,
            "max_passing_vlim_kmh": float(self.speeds_kmh[passing[-1]]) if passing.size else None,
            "exceedances": [{"train": self.train_names[i], "speed_kmh": float(self.speeds_kmh[j])} for i, j in over],
        }

    def comfort_check(self, required: str = "very good") -> dict | None:
        """EN 1990 A2.4.4.3.2 (Table A2.9) passenger comfort of a VBI sweep: the comfort level of
        the largest car-body acceleration b_v over every train and speed, the verdict against
        the ``required`` level (PASS when that level or a better one is met), the governing
        train and speed, the level of each train, and the highest upper speed limit V_lim up
        to which the required level holds. None for moving loads (no car bodies)."""
        if self.vehicle is None:
            return None
        from ..codes import COMFORT_LEVELS
        from ..indices import NOT_ACCEPTABLE, comfort_level

        if required not in COMFORT_LEVELS:
            raise ValueError(f"required comfort level {required!r}: expected one of {', '.join(COMFORT_LEVELS)}")
        order = [*COMFORT_LEVELS, NOT_ACCEPTABLE]
        body = self.vehicle["max_car_body_acceleration"]
        i, j = np.unravel_index(np.argmax(body), body.shape)
        level = comfort_level(float(body[i, j]))
        limit = COMFORT_LEVELS[required]
        passing = np.flatnonzero(np.maximum.accumulate(body.max(axis=0)) <= limit)
        per_train = {}
        for t, name in enumerate(self.train_names):
            jt = int(np.argmax(body[t]))
            per_train[name] = {"max_car_body_acceleration_m_s2": float(body[t, jt]),
                               "at_speed_kmh": float(self.speeds_kmh[jt]), "level": comfort_level(float(body[t, jt]))}
        return {
            "required_level": required, "limit_m_s2": limit, "level": level,
            "verdict": "PASS" if order.index(level) <= order.index(required) else "FAIL",
            "governing": {"train": self.train_names[i], "speed_kmh": float(self.speeds_kmh[j]),
                          "max_car_body_acceleration_m_s2": float(body[i, j])},
            "max_passing_vlim_kmh": float(self.speeds_kmh[passing[-1]]) if passing.size else None,
            "per_train": per_train,
            "exceedances": [{"train": self.train_names[a], "speed_kmh": float(self.speeds_kmh[b])}
                            for a, b in np.argwhere(body > limit)],
        }

    def wheel_unloading(self) -> dict | None:
        """The largest wheel unloading ΔP/P̄ of a VBI sweep, its train and speed, and the grade
        of seed 001 Eq. 17 (≤ 0.60 increased safety margin, ≤ 0.65 eligible); None for moving loads."""
        if self.vehicle is None:
            return None
        from ..indices import unloading_verdict

        u = self.vehicle["max_wheel_unloading"]
        i, j = np.unravel_index(np.argmax(u), u.shape)
        return {"max_wheel_unloading": float(u[i, j]), "train": self.train_names[i],
                "speed_kmh": float(self.speeds_kmh[j]), "grade": unloading_verdict(float(u[i, j]))}

    def table(self) -> list[dict]:
        """One row per train and speed: the peaks over all points (JSON-friendly). VBI sweeps
        add the train's max car-body acceleration with its EN 1990 A2 comfort level and its max
        ΔP/P̄; with several realisations, the mean, std, q95 and max over them of the deck
        acceleration at the row's point and of the two vehicle peaks."""
        daf = self.daf()
        stats = self.statistics()
        if self.vehicle is not None:
            from ..indices import comfort_level
        rows = []
        for i, name in enumerate(self.train_names):
            for j, v in enumerate(self.speeds_kmh):
                k = int(np.argmax(self.max_acceleration[i, j]))
                row = {"train": name, "speed_kmh": float(v),
                       "max_acceleration_m_s2": float(self.max_acceleration[i, j, k]),
                       "at_point": self.labels[k],
                       "max_displacement_m": float(self.max_displacement[i, j].max())}
                if daf is not None:
                    row["daf"] = float(daf[i, j])
                if self.vehicle is not None:
                    body = float(self.vehicle["max_car_body_acceleration"][i, j])
                    row["max_car_body_acceleration_m_s2"] = body
                    row["comfort_level"] = comfort_level(body)
                    row["max_wheel_unloading"] = float(self.vehicle["max_wheel_unloading"][i, j])
                if stats is not None:
                    for s in ("mean", "std", "q95", "max"):
                        row[f"max_acceleration_{s}_m_s2"] = float(stats["max_acceleration"][s][i, j, k])
                    for q, unit in (("max_car_body_acceleration", "_m_s2"), ("max_wheel_unloading", "")):
                        if q in stats:
                            for s in ("mean", "std", "q95", "max"):
                                row[f"{q}_{s}{unit}"] = float(stats[q][s][i, j])
                rows.append(row)
        return rows


def realisation_statistics(samples: np.ndarray, axis: int = 2) -> dict[str, np.ndarray]:
    """Mean, standard deviation (ddof = 0), 95 % quantile and max of ``samples`` along the
    realisation ``axis``."""
    return {"mean": samples.mean(axis=axis), "std": samples.std(axis=axis),
            "q95": np.quantile(samples, 0.95, axis=axis), "max": samples.max(axis=axis)}
