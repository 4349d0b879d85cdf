"""One train passage over a bridge."""

from __future__ import annotations

import logging
import warnings as _warnings
from typing import Sequence

import numpy as np

from . import _core
from .bridge import Bridge, OutputSpec, Track
from .codes import mode_cutoff_hz
from .errors import TbiWarning
from .result import PassageResult
from .signal import lowpass as _lowpass
from .vbi import simulate_vbi

log = logging.getLogger(__name__)

#: The integration methods of the moving-load engine, as the core names them.
METHODS: tuple[str, ...] = tuple(_core.INTEGRATION_METHODS)


def speed_to_m_s(speed_kmh: float | None, speed_m_s: float | None) -> float:
    """The speed in m/s from exactly one of ``speed_kmh`` [km/h] or ``speed_m_s`` [m/s]."""
    if speed_m_s is not None and speed_kmh is None:
        v = float(speed_m_s)
    elif speed_kmh is not None and speed_m_s is None:
        v = float(speed_kmh) / 3.6
    else:
        raise ValueError("give exactly one of speed_kmh [km/h] or speed_m_s [m/s]")
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"speed must be finite and positive, got {speed_kmh if speed_m_s is None else speed_m_s}")
    return v


def simulate(bridge: Bridge, train, *, speed_kmh: float | None = None, speed_m_s: float | None = None,
             outputs: OutputSpec | Sequence[OutputSpec] | None = None, dt: float = 1e-3,
             method: str = "newmark", gamma: float = 0.5, beta: float = 0.25, tail_s: float = 1.0,
             track: Track | None = None, x_start: float | None = None, lowpass_hz: float | str | None = None,
             record_modal: bool = False, model: str | None = None, irregularity=None,
             half_gauge_m: float | None = None, record_vehicle: bool = True,
             kinematics: str | None = None) -> PassageResult:
    """Simulate one passage of ``train`` over ``bridge``: moving axle loads (TLM) or a
    multibody train coupled to the bridge (VBI).

    TLM: the modal equations q̈_j + 2ζ_jω_j q̇_j + ω_j² q_j = −Σ_k P_k ψ_j(x_k(t)) are
    integrated from rest with the first axle at the start of the track at t = 0, until the
    last axle has left and ``tail_s`` seconds of free vibration have passed.
    VBI: the car bodies, bogies and bridge modes of seed 002 Eq. 8, with the wheelsets on the
    rails plus the irregularity (Eq. 6), by Newmark-β (tbi.vbi, docs/vbi-coupling.md); the
    train starts in static equilibrium on rigid track, the bridge at rest.

    Parameters
    ----------
    bridge : Bridge
    train : tbi.trains.AxleTrain (or any object with ``axle_positions_m``, ``axle_loads_n``,
        ``name``), or a multibody tbi.trains.VbiTrain (``tbi.trains.hslm_a(n, model="vbi")``).
    speed_kmh, speed_m_s : train speed, exactly one of the two.
    outputs : output points (see :meth:`Bridge.output_points`); default: the 'points' sets.
    dt : time step [s].
    method : "newmark" (Newmark-β with ``gamma``, ``beta``; default average acceleration) or
        "exact" (exact for loads linear between steps). Accuracy of each: docs/numerics.md.
    gamma, beta : Newmark parameters [-], default 1/2, 1/4 (average acceleration, stable for
        any dt, period error ≈ (ωh)²/12). Need gamma ≥ 1/2, beta > 0. A beta below
        (gamma + 1/2)²/4 is only conditionally stable and runs only if dt ≤ 0.9/(Ω_max
        √(gamma/2 − beta)), Ω_max [rad/s] a rigorous bound on the highest frequency (the highest
        bridge mode for TLM, a coupled train–bridge bound for VBI, docs/numerics.md); else a
        ValueError gives the largest admissible dt. ``beta=1/12`` (Fox–Goodwin) has period error
        ≈ (ωh)⁴/480 and makes the peaks of the high modes dt-independent (limit ω dt < 2.2).
    tail_s : free vibration after the train has left [s].
    track : the rails the train runs on; default :meth:`Bridge.default_track`.
    x_start : position of the first axle at t = 0 [m]; default the start of the track.
    lowpass_hz : low-pass the acceleration at this frequency [Hz], or "en1990" for
        max(30 Hz, 1.5 f₁, f₃) of the retained modes; the raw signal is kept in
        ``acceleration_raw``.
    record_modal : keep the modal coordinates q, q̇, q̈.
    model : "tlm" or "vbi"; default "vbi" for a VbiTrain, else "tlm". A VbiTrain runs as
        moving loads with ``model="tlm"`` (its static axle loads).
    irregularity : VBI only: None (smooth rails) or a :class:`tbi.track.Irregularity`; the
        profile is generated over the x-range the run needs and its seed is in ``meta``.
    half_gauge_m : VBI only: l_v/2 [m]; default from the y of the track's rail lines, else
        0.7175 m.
    record_vehicle : VBI only: keep the vehicle DOF histories x_v, ẋ_v, ẍ_v in
        ``result.vehicle`` (car-body accelerations and wheel forces are always kept).
    kinematics : VBI only: how the wheels follow the deflected rail. ``"exact"`` (default):
        ẇ = Φξ̇ + vΦ′ξ + vr′, ẅ = Φξ̈ + 2vΦ′ξ̇ + v²Φ″ξ + v²r″; ``"seed002"``: the convective
        bridge terms vΦ′ξ, 2vΦ′ξ̇ + v²Φ″ξ dropped (seed 002 Eq. 6). docs/vbi-coupling.md §2.

    Returns
    -------
    PassageResult
        For VBI with ``result.vehicle`` (:class:`tbi.vehicle_response.VehicleResponse`).
    """
    v = speed_to_m_s(speed_kmh, speed_m_s)
    if method not in METHODS:
        raise ValueError(f"method: {method!r}, expected one of {METHODS}")
    if model is None:
        model = "vbi" if getattr(train, "model", "tlm") == "vbi" else "tlm"
    if model not in ("tlm", "vbi"):
        raise ValueError(f"model: {model!r}, expected 'tlm' or 'vbi'")
    if model == "vbi":
        if method != "newmark":
            raise ValueError(f"method: {method!r}; the coupled VBI model is integrated by Newmark only")
        return simulate_vbi(bridge, train, speed_m_s=v, outputs=outputs, dt=dt, gamma=gamma, beta=beta,
                            tail_s=tail_s, track=track, x_start=x_start, lowpass_hz=lowpass_hz,
                            record_modal=record_modal, irregularity=irregularity, half_gauge_m=half_gauge_m,
                            record_vehicle=record_vehicle, kinematics="exact" if kinematics is None else kinematics)
    if kinematics is not None:
        raise ValueError("kinematics: the wheel–rail contact kinematics need model='vbi' and a multibody train")
    if irregularity is not None:
        raise ValueError("irregularity: track irregularities act through the wheelsets; they need model='vbi' "
                         "and a multibody train")
    track = track or bridge.default_track()
    points = bridge.output_points(outputs, track)
    positions = np.ascontiguousarray(train.axle_positions_m, dtype=float)
    loads = np.ascontiguousarray(train.axle_loads_n, dtype=float)
    share = float(getattr(train, "rail_share", track.left_share))
    raw = _core.simulate_moving_loads(
        bridge._core, points, axle_positions=positions, axle_loads=loads, train_name=str(train.name),
        left_rail=track.left, right_rail=track.right, left_share=share, speed=v, dt=float(dt),
        method=method, gamma=float(gamma), beta=float(beta), tail_s=float(tail_s),
        record_modal=record_modal or lowpass_hz is not None, x_start=x_start)
    run_warnings = bridge.code_warnings(raw.warnings)
    for code, message in run_warnings:
        _warnings.warn(f"[{code}] {message}", TbiWarning, stacklevel=2)
    n = raw.n_steps
    acc = raw.acceleration
    acc_raw = None
    cutoff = None
    if lowpass_hz is not None:
        if raw.qdd is None:
            raise RuntimeError("the core returned no modal accelerations to low-pass")
        cutoff = mode_cutoff_hz(bridge.frequencies_hz) if lowpass_hz == "en1990" else float(lowpass_hz)
        # The filter is linear and time-invariant: filtering the m modal accelerations and
        # projecting is exact and cheaper than filtering every output point.
        acc_raw, acc = acc, _lowpass(raw.qdd, cutoff, dt) @ points.shapes.T
    meta = {
        "model": "tlm",
        "train": str(train.name),
        "n_axles": int(positions.size),
        "speed_m_s": v,
        "dt": float(dt),
        "method": method,
        "newmark_gamma_beta": [gamma, beta] if method == "newmark" else None,
        "tail_s": float(tail_s),
        "track": [track.left, track.right, share],
        "n_modes": bridge.n_modes,
        "frequencies_hz": bridge.frequencies_hz.tolist(),
        "damping": bridge.damping.tolist(),
        "lowpass_hz": cutoff,
        "bridge_source": bridge.source,
    }
    modal = record_modal or lowpass_hz is None  # the modal histories only when asked for
    return PassageResult(
        t=np.arange(n) * dt, labels=list(raw.labels), displacement=raw.displacement,
        velocity=raw.velocity, acceleration=acc, acceleration_raw=acc_raw, speed_m_s=v,
        t_exit=float(raw.t_exit), q=raw.q if modal else None, qd=raw.qd if modal else None,
        qdd=raw.qdd if modal else None, warnings=run_warnings, meta=meta,
        point_xy_m=bridge.output_coordinates(outputs, track))
