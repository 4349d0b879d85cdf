"""A measured train passage: sensor time series plus the metadata needed to simulate it.

Conventions (docs/measurements.md): SI units; x along the track from the start of the bridge
(the first support, x = 0 of the model), y transverse (+y to the left looking towards +x),
z up. Channel data are stored signed along the *positive* bridge axis of the sensor's
direction (a sensor mounted as "-Z" is negated on load), so a measured and a simulated
acceleration can be compared sample by sample. Missing samples are NaN — never interpolated;
:attr:`Passage.gaps` lists them.
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .gaps import Gap, find_gaps
from .units import DIRECTIONS, QUANTITIES, direction_sign


def unsafe_name_reason(name: str) -> str | None:
    """Why ``name`` (a passage or sensor id) cannot be part of a file name, or None if it can.

    Ids name the files written for them (``<id>.toml``, ``overlay_<id>.png``): a path
    separator, a ``..`` or a control character would put them outside the output folder.
    """
    if not isinstance(name, str) or not name.strip():
        return f"must be a non-empty string, got {name!r}"
    if "/" in name or "\\" in name:
        return f"{name!r} contains a path separator; ids become file names"
    if name in (".", "..") or name.startswith("."):
        return f"{name!r} starts with '.'; ids become file names"
    if any(ord(c) < 32 or ord(c) == 127 for c in name):
        return f"{name!r} contains a control character; ids become file names"
    return None


@dataclass(frozen=True)
class Sensor:
    """One measured channel.

    Attributes
    ----------
    id : unique name of the channel within the passage, e.g. "A3".
    quantity : "acceleration", "velocity", "displacement" or "strain".
    direction : measuring direction in bridge axes, one of ``+X -X +Y -Y +Z -Z`` as mounted.
    x_m : position along the track from the start of the bridge [m].
    y_m : transverse offset from the bridge (beam) axis [m], +y to the left looking towards +x.
    unit : unit of the numbers in the data file ("m/s^2", "g", "mm", "ue", ...); the passage
        holds the data converted to SI.
    node : node id of the sensor in the user's mode file, if known (optional).
    description : free text (sensor type, sensitivity, DAQ filter).
    vehicle : for a sensor on the train (a *vehicle channel*): the car it rides on, by its label
        in the train's multibody model (``"P1"`` the leading power car, ``"A3"`` the third
        passenger car; ``tbi.trains.VbiTrain.body_labels``); None for a sensor on the bridge.
    body : for a vehicle channel, the body of that car: ``"body"`` (the car body, default) or a
        bogie label of the model (``"bogie1"``, ``"bogie_front"``, ...). For a vehicle channel,
        ``x_m`` and ``y_m`` are the position on that body from its reference point (the car
        body's midpoint between its bogies, a bogie's centre): x forward in the running
        direction, y to the left of it.
    """

    id: str
    quantity: str
    direction: str
    x_m: float
    y_m: float = 0.0
    unit: str = ""
    node: int | None = None
    description: str = ""
    vehicle: str | None = None
    body: str = "body"

    def __post_init__(self) -> None:
        if self.vehicle is not None and (not isinstance(self.vehicle, str) or not self.vehicle.strip()):
            raise ValueError(f"sensor {self.id}: vehicle must be a car label such as 'P1' or 'A3', got {self.vehicle!r}")
        if not isinstance(self.body, str) or not self.body.strip() or "." in self.body or ":" in self.body:
            raise ValueError(f"sensor {self.id}: body must be 'body' or a bogie label such as 'bogie1', got {self.body!r}")
        reason = unsafe_name_reason(self.id)
        if reason is not None:
            raise ValueError(f"sensor id {reason}")
        if self.quantity not in QUANTITIES:
            raise ValueError(f"sensor {self.id}: quantity {self.quantity!r}, expected one of {', '.join(QUANTITIES)}")
        if self.direction.upper() not in DIRECTIONS:
            raise ValueError(f"sensor {self.id}: direction {self.direction!r}, expected one of {', '.join(DIRECTIONS)}")
        for name in ("x_m", "y_m"):
            v = getattr(self, name)
            if not np.isfinite(v):
                raise ValueError(f"sensor {self.id}: {name} = {v!r} is not finite")
            object.__setattr__(self, name, float(v))
        object.__setattr__(self, "direction", self.direction.upper())

    @property
    def axis(self) -> str:
        """"X", "Y" or "Z": the bridge axis the data are signed along."""
        return direction_sign(self.direction)[0]

    @property
    def is_vertical(self) -> bool:
        return self.axis == "Z"

    @property
    def on_vehicle(self) -> bool:
        """Whether the sensor rides on the train (a vehicle channel) rather than on the bridge."""
        return self.vehicle is not None

    @property
    def body_label(self) -> str | None:
        """The multibody label of the body it rides on (``"A3.body"``, ``"P1.bogie1"``), or None."""
        return None if self.vehicle is None else f"{self.vehicle}.{self.body}"


@dataclass(frozen=True)
class TrainInfo:
    """What is known about the train of a passage.

    Attributes
    ----------
    name : train name as in the user's model train table or the tbi catalogue ("RENFE-S100").
    speed_kmh : nominal speed [km/h] (e.g. from axle detectors), > 0.
    direction : "+X" (towards +x, the default) or "-X".
    entry_time_s : approximate time after the first sample at which the first axle crosses the
        start of the bridge in its travel direction (x = 0 for "+X", the far end for "-X") [s].
    track : which track the train ran on, when the bridge has several ("1", "2", ...); optional.
    speed_source : free text saying where the speed comes from.
    """

    name: str
    speed_kmh: float
    direction: str = "+X"
    entry_time_s: float = 0.0
    track: str | None = None
    speed_source: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"train name must be a non-empty string, got {self.name!r}")
        if not (np.isfinite(self.speed_kmh) and self.speed_kmh > 0):
            raise ValueError(f"train speed_kmh must be finite and positive, got {self.speed_kmh!r}")
        if self.direction not in ("+X", "-X"):
            raise ValueError(f"train direction {self.direction!r}, expected '+X' or '-X'")
        if not np.isfinite(self.entry_time_s):
            raise ValueError(f"train entry_time_s must be finite, got {self.entry_time_s!r}")

    @property
    def speed_m_s(self) -> float:
        return self.speed_kmh / 3.6


@dataclass(eq=False)
class Passage:
    """One train passage as measured.

    Attributes
    ----------
    id : passage name, unique within a campaign (default: the file stem).
    fs_hz : sampling rate [Hz]; sample k is at t = k / fs_hz after the first sample.
    data : (n_samples, n_sensors) float, SI, signed along the positive sensor axis; NaN = missing.
    sensors : one :class:`Sensor` per column of ``data``.
    train : :class:`TrainInfo`.
    t0_utc : time of the first sample (timezone-aware datetime) or None.
    bridge : free text naming the bridge.
    source : the file(s) the passage was read from.
    extra : any further metadata (e.g. ``{"temperature_c": 12.5}``) for user effects.
    gaps : NaN stretches per sensor (computed on construction).
    """

    id: str
    fs_hz: float
    data: np.ndarray
    sensors: tuple[Sensor, ...]
    train: TrainInfo
    t0_utc: _dt.datetime | None = None
    bridge: str = ""
    source: str = ""
    extra: dict = field(default_factory=dict)
    gaps: tuple[Gap, ...] = field(init=False)

    def __post_init__(self) -> None:
        reason = unsafe_name_reason(self.id)
        if reason is not None:
            raise ValueError(f"passage id {reason}")
        self.sensors = tuple(self.sensors)
        data = np.asarray(self.data, dtype=float)
        if data.ndim == 1:
            data = data[:, None]
        if data.ndim != 2 or data.shape[1] != len(self.sensors):
            raise ValueError(f"passage {self.id}: data must be (n_samples, {len(self.sensors)} sensors), "
                             f"got shape {data.shape}")
        if data.shape[0] < 2:
            raise ValueError(f"passage {self.id}: needs at least 2 samples, got {data.shape[0]}")
        if not (np.isfinite(self.fs_hz) and self.fs_hz > 0):
            raise ValueError(f"passage {self.id}: fs_hz must be finite and positive, got {self.fs_hz!r}")
        ids = [s.id for s in self.sensors]
        dup = sorted({i for i in ids if ids.count(i) > 1})
        if dup:
            raise ValueError(f"passage {self.id}: duplicate sensor ids {dup}")
        if np.isinf(data).any():
            raise ValueError(f"passage {self.id}: data contain ±inf (use NaN for missing samples)")
        self.data = data
        self.fs_hz = float(self.fs_hz)
        self.gaps = tuple(find_gaps(data, self.fs_hz, ids))

    # ------------------------------------------------------------------ access
    @property
    def n_samples(self) -> int:
        return int(self.data.shape[0])

    @property
    def dt(self) -> float:
        return 1.0 / self.fs_hz

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample [s]."""
        return (self.n_samples - 1) / self.fs_hz

    @property
    def t(self) -> np.ndarray:
        """(n_samples,) time after the first sample [s]."""
        return np.arange(self.n_samples) / self.fs_hz

    @property
    def sensor_ids(self) -> list[str]:
        return [s.id for s in self.sensors]

    def index(self, sensor_id: str) -> int:
        try:
            return self.sensor_ids.index(sensor_id)
        except ValueError:
            raise KeyError(f"passage {self.id}: no sensor {sensor_id!r} (has {', '.join(self.sensor_ids)})") from None

    def sensor(self, sensor_id: str) -> Sensor:
        return self.sensors[self.index(sensor_id)]

    def channel(self, sensor_id: str) -> np.ndarray:
        """(n_samples,) data of one sensor, SI, NaN where missing."""
        return self.data[:, self.index(sensor_id)]

    @property
    def valid(self) -> np.ndarray:
        """(n_samples, n_sensors) bool, True where a sample exists (not NaN)."""
        return np.isfinite(self.data)

    def select(self, sensor_ids: Sequence[str]) -> "Passage":
        """The same passage restricted to ``sensor_ids`` (in that order)."""
        idx = [self.index(s) for s in sensor_ids]
        return Passage(id=self.id, fs_hz=self.fs_hz, data=self.data[:, idx], sensors=tuple(self.sensors[i] for i in idx),
                       train=self.train, t0_utc=self.t0_utc, bridge=self.bridge, source=self.source,
                       extra=dict(self.extra))

    def describe(self) -> str:
        """A few lines: train, speed, duration, sensors, gaps."""
        tr = self.train
        lines = [f"passage {self.id}: {tr.name} at {tr.speed_kmh:g} km/h ({tr.direction}), "
                 f"{self.duration_s:.2f} s at {self.fs_hz:g} Hz, first axle enters at ≈ {tr.entry_time_s:.3f} s",
                 "  sensors: " + ", ".join(f"{s.id} ({s.quantity} {s.direction} at x={s.x_m:g}, y={s.y_m:g} m)"
                                           for s in self.sensors)]
        for g in self.gaps:
            lines.append(f"  gap: {g}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (f"Passage({self.id!r}, {self.train.name} {self.train.speed_kmh:g} km/h, "
                f"{self.n_samples} samples @ {self.fs_hz:g} Hz, sensors {self.sensor_ids}, {len(self.gaps)} gaps)")
