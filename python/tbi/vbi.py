"""One vehicle–bridge interaction (VBI) passage.

The multibody train (:class:`tbi.trains.VbiTrain`) is coupled to the modal bridge through
wheel–rail contact on the two rails of the track (seed 002 Eqs. 6–13): the wheelsets follow
the rails plus the irregularity, x_w = Φ ξ + T η, and the coupled equations of car bodies,
bogies and bridge modes (Eq. 8) are integrated by Newmark-β in the Rust core
(tbi_core::coupling; equations, validation and cost in docs/vbi-coupling.md). Users call
:func:`tbi.simulate` with a VBI train; this module does the work behind it. Sweeps of VBI
trains run in the parallel kernel (:func:`tbi.sweep.sweep_speeds`, :class:`tbi.sweep.VbiJob`).
"""

from __future__ import annotations

import logging
import warnings as _warnings

import numpy as np

from . import _core
from .bridge import Bridge, Track
from .codes import mode_cutoff_hz
from .errors import TbiWarning
from .result import PassageResult
from .signal import lowpass as _lowpass
from .track import Irregularity
from .vehicle_response import VehicleResponse

log = logging.getLogger(__name__)

#: Half the distance between the contact points of standard gauge, b₁ [m] (DESIGN.md).
STANDARD_HALF_GAUGE_M = _core.STANDARD_HALF_GAUGE_M


def track_half_gauge(bridge: Bridge, track: Track) -> float:
    """l_v/2 [m] of a track: half the transverse distance between its two rail lines (mean y
    of their nodes), or :data:`STANDARD_HALF_GAUGE_M` when both rails are one line or the
    lines carry no transverse offset.

    Raises
    ------
    ValueError
        The "left" rail lies to the right (−y) of the "right" rail.
    """
    if track.left == track.right:
        return STANDARD_HALF_GAUGE_M
    md = bridge.modes
    index = {int(n): i for i, n in enumerate(md.node_ids)}

    def mean_y(name: str) -> float:
        ids = md.sets[name].node_ids
        return float(np.mean(md.coords[[index[int(n)] for n in ids], 1]))

    half = 0.5 * (mean_y(track.left) - mean_y(track.right))
    if half < 0:
        raise ValueError(f"track: the left rail {track.left!r} lies at smaller y than the right rail "
                         f"{track.right!r} (y is positive to the left of the running direction)")
    if half == 0:
        return STANDARD_HALF_GAUGE_M
    return half


def profile_range(bridge: Bridge, train, track: Track, speed_m_s: float, tail_s: float,
                  x_start: float | None) -> tuple[float, float]:
    """[x_first, x_last] [m] an irregularity profile must cover for a run: the last axle at
    t = 0 to the first axle at the end (1 m margin each side)."""
    a = min(bridge.rail_extent(track.left)[0], bridge.rail_extent(track.right)[0])
    b = max(bridge.rail_extent(track.left)[1], bridge.rail_extent(track.right)[1])
    x0 = a if x_start is None else float(x_start)
    length = float(train.length_m)
    return x0 - length - 1.0, b + length + speed_m_s * tail_s + 1.0


def simulate_vbi(bridge: Bridge, train, *, speed_m_s: float, outputs=None, dt: float = 1e-3,
                 gamma: float = 0.5, beta: float = 0.25, tail_s: float = 1.0, track: Track | None = None,
                 x_start: float | None = None, lowpass_hz: float | str | None = None, record_modal: bool = False,
                 irregularity: Irregularity | None = None, half_gauge_m: float | None = None,
                 record_vehicle: bool = True, kinematics: str = "exact") -> PassageResult:
    """One VBI passage; see :func:`tbi.simulate` for the parameters (``speed_m_s`` in m/s).

    ``half_gauge_m``: l_v/2 [m]; default from the track's rail lines
    (:func:`track_half_gauge`). ``record_vehicle``: keep x_v, ẋ_v, ẍ_v. ``kinematics``:
    ``"exact"`` or ``"seed002"`` (``tbi._core.CONTACT_KINEMATICS``; docs/vbi-coupling.md §2).
    """
    core_train = getattr(train, "_core", None)
    if not isinstance(core_train, _core.VbiTrain):
        raise ValueError(f"model='vbi' needs a multibody train (tbi.trains.hslm_a(n, model='vbi'), "
                         f"tbi.trains.VbiTrain), got {type(train).__name__} {getattr(train, 'name', '')!r}")
    track = track or bridge.default_track()
    points = bridge.output_points(outputs, track)
    half = track_half_gauge(bridge, track) if half_gauge_m is None else float(half_gauge_m)
    profile = None
    if irregularity is not None:
        if not isinstance(irregularity, Irregularity):
            raise ValueError(f"irregularity: expected tbi.track.Irregularity or None, got {irregularity!r}")
        profile = irregularity.profile(*profile_range(bridge, train, track, speed_m_s, tail_s, x_start))
    raw = _core.simulate_vbi(
        bridge._core, points, core_train, left_rail=track.left, right_rail=track.right, speed=float(speed_m_s),
        dt=float(dt), gamma=float(gamma), beta=float(beta), tail_s=float(tail_s), x_start=x_start,
        half_gauge=half, record_modal=record_modal or lowpass_hz is not None, record_vehicle=record_vehicle,
        irregularity=profile, kinematics=str(kinematics))
    deck = raw.bridge
    run_warnings = bridge.code_warnings(deck.warnings)
    for code, message in run_warnings:
        _warnings.warn(f"[{code}] {message}", TbiWarning, stacklevel=3)
    acc, acc_raw, cutoff = deck.acceleration, None, None
    if lowpass_hz is not None:
        if deck.qdd is None:
            raise RuntimeError("the core returned no modal accelerations to low-pass")
        cutoff = mode_cutoff_hz(bridge.frequencies_hz) if lowpass_hz == "en1990" else float(lowpass_hz)
        # Linear and time-invariant: filter the modal accelerations, then project.
        acc_raw, acc = acc, _lowpass(deck.qdd, cutoff, dt) @ points.shapes.T
    vehicle = VehicleResponse(
        car_body_labels=list(raw.car_body_labels), car_body_acceleration=raw.car_body_acceleration,
        wheelset_labels=list(raw.wheelset_labels), wheel_forces=raw.wheel_forces,
        static_wheel_loads=raw.static_wheel_loads, dof_labels=list(core_train.dof_labels), dt=float(dt),
        displacement=raw.vehicle_displacement, velocity=raw.vehicle_velocity,
        acceleration=raw.vehicle_acceleration)
    n = deck.n_steps
    meta = {
        "model": "vbi",
        "train": str(train.name),
        "n_axles": int(train.n_axles),
        "n_vehicle_dofs": int(core_train.n_vehicle_dofs),
        "speed_m_s": float(speed_m_s),
        "dt": float(dt),
        "method": "newmark",
        "newmark_gamma_beta": [gamma, beta],
        "tail_s": float(tail_s),
        "x_start": x_start,
        "track": [track.left, track.right],
        "half_gauge_m": half,
        "n_modes": bridge.n_modes,
        "frequencies_hz": bridge.frequencies_hz.tolist(),
        "damping": bridge.damping.tolist(),
        "lowpass_hz": cutoff,
        "bridge_source": bridge.source,
        "irregularity": None if irregularity is None else irregularity.describe(),
        "irregularity_seed": raw.irregularity_seed,
        "kinematics": raw.kinematics,
    }
    modal = record_modal or lowpass_hz is None  # the modal histories only when asked for
    return PassageResult(
        t=np.arange(n) * dt, labels=list(deck.labels), displacement=deck.displacement,
        velocity=deck.velocity, acceleration=acc, acceleration_raw=acc_raw, speed_m_s=float(speed_m_s),
        t_exit=float(deck.t_exit), q=deck.q if modal else None, qd=deck.qd if modal else None,
        qdd=deck.qdd if modal else None, warnings=run_warnings, meta=meta, vehicle=vehicle,
        point_xy_m=bridge.output_coordinates(outputs, track))
