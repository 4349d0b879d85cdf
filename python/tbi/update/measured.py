"""Measured modal data: natural frequencies and vertical mode shapes at named deck sensors.

The container is :class:`MeasuredModes`; files are read by :mod:`tbi.update.measured_file`
(a documented TOML layout, optionally with the shape table in CSV, e.g. the output table of
an operational modal analysis) and :func:`tbi.update.measured_file.read_measured_uff`
(UFF 2411 + 55 via pyuff). docs/updating.md describes the layout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..errors import InputError

if TYPE_CHECKING:
    from ..io.modedata import ModeData


@dataclass(frozen=True)
class Sensor:
    """A measurement point on the deck: vertical response at ``(x, y)``.

    Attributes
    ----------
    name : unique label, e.g. ``"A3"``.
    x : position along the deck from the first support [m].
    y : transverse offset from the beam axis [m] (+y left, looking towards +x).
    """

    name: str
    x: float
    y: float = 0.0


@dataclass(frozen=True)
class MeasuredModes:
    """Identified modes of the real bridge.

    Attributes
    ----------
    sensors : the sensors, in the column order of ``shapes``.
    frequencies_hz : (n,) natural frequencies f′ [Hz], positive.
    shapes : (n, s) vertical mode-shape values (uz) at the sensors, any scale and sign
        (MAC does not depend on them); NaN = not measured in that mode.
    damping : (n,) damping ratios ζ [-] or None; NaN = not identified. Reported, not updated.
    labels : (n,) mode labels, e.g. ``"V1"``; default ``"1"``, ``"2"``, ….
    modal_mass : (n,) modal mass of each shape vector *as given* [kg] (φᵀMφ), for scaled
        shapes from a forced-vibration test or from :func:`tbi.update.resolve_effect`; None
        or NaN = unscaled shapes (the usual operational modal analysis).
    e_f, e_mac, alpha, beta : (n,) per-mode overrides of the update settings (NaN = use the
        setting): frequency-error limit (seed 000 Eq. 8), MAC limit (Eq. 10), weights of
        Eq. 11; None = no overrides.
    source : free text (file, identification method, date).
    """

    sensors: tuple[Sensor, ...]
    frequencies_hz: np.ndarray
    shapes: np.ndarray
    damping: np.ndarray | None = None
    labels: tuple[str, ...] = ()
    modal_mass: np.ndarray | None = None
    e_f: np.ndarray | None = None
    e_mac: np.ndarray | None = None
    alpha: np.ndarray | None = None
    beta: np.ndarray | None = None
    source: str = ""
    file: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        sensors = tuple(self.sensors)
        f = np.atleast_1d(np.asarray(self.frequencies_hz, float))
        shapes = np.atleast_2d(np.asarray(self.shapes, float))
        object.__setattr__(self, "sensors", sensors)
        object.__setattr__(self, "frequencies_hz", f)
        object.__setattr__(self, "shapes", shapes)
        labels = tuple(self.labels) if self.labels else tuple(str(i + 1) for i in range(f.size))
        object.__setattr__(self, "labels", labels)
        for name in ("damping", "modal_mass", "e_f", "e_mac", "alpha", "beta"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, np.atleast_1d(np.asarray(value, float)))
        self.validate()

    def _error(self, reason: str, fld: str) -> InputError:
        return InputError(reason, file=self.file, field=fld)

    def validate(self) -> None:
        """Raise :class:`InputError` naming the field for inconsistent or unusable data."""
        n, s = self.n_modes, len(self.sensors)
        if n == 0:
            raise self._error("no modes given", "mode")
        if s < 2:
            raise self._error(f"need at least 2 sensors for a MAC, got {s}", "sensor")
        names = [p.name for p in self.sensors]
        for i, p in enumerate(self.sensors):
            if not isinstance(p.name, str) or not p.name.strip():
                raise self._error(f"sensor name must be a non-empty string, got {p.name!r}", f"sensor[{i}].name")
            for c in ("x", "y"):
                v = getattr(p, c)
                if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not math.isfinite(v):
                    raise self._error(f"must be a finite number, got {v!r}", f"sensor[{i}].{c}")
            if names.index(p.name) != i:
                raise self._error(f"duplicate sensor name {p.name!r}", f"sensor[{i}].name")
        if self.frequencies_hz.ndim != 1:
            raise self._error("must be one value per mode", "frequency_hz")
        if self.shapes.shape != (n, s):
            raise self._error(f"shapes have shape {self.shapes.shape}, expected ({n} modes, {s} sensors)", "shape")
        if len(self.labels) != n:
            raise self._error(f"{len(self.labels)} labels for {n} modes", "label")
        for j in range(n):
            f = self.frequencies_hz[j]
            if not (math.isfinite(f) and f > 0):
                raise self._error(f"must be finite and > 0, got {f}", f"mode[{j}].frequency_hz")
            row = self.shapes[j]
            if np.any(np.isinf(row)):
                raise self._error("shape values must be finite (NaN = not measured)", f"mode[{j}].shape")
            given = row[np.isfinite(row)]
            if given.size < 2 or not np.any(given != 0):
                raise self._error("needs at least 2 measured shape values, not all zero", f"mode[{j}].shape")
        for name in ("damping", "modal_mass", "e_f", "e_mac", "alpha", "beta"):
            value = getattr(self, name)
            if value is None:
                continue
            if value.shape != (n,):
                raise self._error(f"{value.size} values for {n} modes", name)
            low, high, what = _RANGES[name]
            for j, v in enumerate(value):
                if np.isnan(v):
                    continue  # not given for this mode
                if not np.isfinite(v) or v < low or v > high or (name in _POSITIVE and v <= 0):
                    raise self._error(f"must be {what}, got {v}", f"mode[{j}].{name}")

    @property
    def n_modes(self) -> int:
        return int(self.frequencies_hz.shape[0])

    @property
    def sensor_names(self) -> list[str]:
        return [p.name for p in self.sensors]

    def per_mode(self, name: str, default: float | Sequence[float]) -> np.ndarray:
        """(n,) the per-mode override ``name`` where given, else ``default`` (scalar or (n,))."""
        base = np.broadcast_to(np.asarray(default, float), (self.n_modes,)).copy()
        override = getattr(self, name)
        if override is not None:
            given = ~np.isnan(override)
            base[given] = override[given]
        return base

    def select(self, modes: Sequence[int] | np.ndarray) -> MeasuredModes:
        """A copy with only the given mode indices (0-based), in that order."""
        idx = np.asarray(list(modes), int)

        def pick(a):
            return None if a is None else a[idx]

        return MeasuredModes(sensors=self.sensors, frequencies_hz=self.frequencies_hz[idx],
                             shapes=self.shapes[idx], damping=pick(self.damping),
                             labels=tuple(self.labels[i] for i in idx), modal_mass=pick(self.modal_mass),
                             e_f=pick(self.e_f), e_mac=pick(self.e_mac), alpha=pick(self.alpha),
                             beta=pick(self.beta), source=self.source, file=self.file)

    @classmethod
    def from_modedata(cls, modes: ModeData, *, node_set: str | None = None,
                      node_ids: Sequence[int] | None = None, names: Sequence[str] | None = None,
                      mode_indices: Sequence[int] | None = None, scaled: bool = False,
                      source: str = "") -> MeasuredModes:
        """Measured-mode data from a ModeData (a UFF 55 import, or simulated "measurements").

        Parameters
        ----------
        modes : mass-normalised modes; ``uz`` at the chosen nodes is taken as the shape.
        node_set, node_ids : the sensor nodes (a set name or ids); default every node.
        names : sensor names; default ``"N<id>"``.
        mode_indices : modes to keep (0-based); default all.
        scaled : if True, record ``modal_mass = 1`` (the shapes are mass-normalised).
        """
        if node_set is not None and node_ids is not None:
            raise InputError("give node_set or node_ids, not both", field="node_set")
        if node_set is not None:
            if node_set not in modes.sets:
                raise InputError(f"no node set {node_set!r}; sets are {sorted(modes.sets)}", field="node_set")
            ids = np.asarray(modes.sets[node_set].node_ids)
        elif node_ids is not None:
            ids = np.asarray(list(node_ids), np.int64)
        else:
            ids = modes.node_ids
        where = {int(n): i for i, n in enumerate(modes.node_ids)}
        missing = [int(n) for n in ids if int(n) not in where]
        if missing:
            raise InputError(f"unknown node ids {missing[:5]}", field="node_ids")
        rows = np.array([where[int(n)] for n in ids])
        labels = list(names) if names is not None else [f"N{int(n)}" for n in ids]
        if len(labels) != ids.size:
            raise InputError(f"{len(labels)} names for {ids.size} sensors", field="names")
        sensors = tuple(Sensor(str(nm), float(modes.coords[r, 0]), float(modes.coords[r, 1]))
                        for nm, r in zip(labels, rows))
        keep = np.arange(modes.n_modes) if mode_indices is None else np.asarray(list(mode_indices), int)
        damping = None if modes.damping is None else modes.damping[keep]
        return cls(sensors=sensors, frequencies_hz=modes.frequencies_hz[keep],
                   shapes=modes.shapes["uz"][np.ix_(keep, rows)], damping=damping,
                   labels=tuple(str(int(k) + 1) for k in keep),
                   modal_mass=np.ones(keep.size) if scaled else None,
                   source=source or modes.source)


#: (lowest, highest, wording) of the optional per-mode arrays.
_RANGES = {
    "damping": (0.0, 1.0 - 1e-12, "in [0, 1)"),
    "modal_mass": (0.0, math.inf, "> 0 [kg]"),
    "e_f": (0.0, math.inf, "> 0 (a relative frequency error, e.g. 0.035)"),
    "e_mac": (0.0, 1.0, "in (0, 1]"),
    "alpha": (0.0, math.inf, ">= 0"),
    "beta": (0.0, math.inf, ">= 0"),
}
_POSITIVE = {"modal_mass", "e_f", "e_mac"}
