"""Where the measured sensors sit in the model: mode-shape rows, mirroring, mode descriptions.

A sensor's shape row ψ_s (one value per mode) turns modal coordinates into its signal,
a_s(t) = ψ_s · q̈(t). It is found, in this order:

1. ``sensor.node`` given: the node's ``uz`` in the mode data;
2. the mode data has a ``deck_axis`` set with ``uz``, ``rx``, ``ry`` (every tbi.fe model): the
   beam's own kinematics at (x, y), uz = w(x) + y·θx(x), with w cubic-Hermite (slope −ry) and θx
   linear between deck nodes — the FE shape functions, so the row is exact for an FE model;
3. otherwise the nearest node within :data:`NEAREST_NODE_TOLERANCE_M` (logged).

Only vertical (±Z) acceleration, velocity and displacement channels can be simulated; the
rest get a reason and are left out of the comparison (never silently).

A *vehicle channel* (``Sensor.vehicle`` set: a sensor on the train) is not a row of the bridge
modes but a point of a rigid body of the multibody train: :func:`vehicle_channel` turns the VBI
run's body motion into its vertical acceleration, a = z̈_ref + y·θ̈x − x·θ̈y (roll lifts +y,
pitch lowers the nose: docs/vbi-matrices.md, "Conventions"). Only vertical accelerations, and only
with a VBI run.
"""

from __future__ import annotations

import logging
from dataclasses import replace
from typing import Sequence

import numpy as np

from ..errors import InputError
from ..io.modedata import ModeData, NodeSet
from ..measure.passage import Sensor

log = logging.getLogger(__name__)

#: Largest distance [m] from a sensor to the node used for it when neither a node id nor a
#: deck_axis set is available.
NEAREST_NODE_TOLERANCE_M = 0.5
#: Quantities the model can produce (from q, q̇, q̈).
SIMULATED_QUANTITIES = ("displacement", "velocity", "acceleration")


def unsimulated_reason(sensor: Sensor) -> str | None:
    """Why ``sensor`` cannot be simulated, or None if it can (a vehicle channel: by a VBI run)."""
    if sensor.on_vehicle:
        if sensor.quantity != "acceleration" or not sensor.is_vertical:
            return (f"vehicle channel {sensor.quantity} {sensor.direction}: only vertical accelerations of the "
                    "train's bodies are simulated")
        return None
    if sensor.quantity not in SIMULATED_QUANTITIES:
        return (f"{sensor.quantity} is not simulated: the modal model carries displacements and rotations, "
                "not curvatures")
    if not sensor.is_vertical:
        return f"direction {sensor.direction} is not simulated: the bridge model is vertical bending + torsion"
    return None


def sensor_shapes(modes: ModeData, sensors: Sequence[Sensor], mode_index: np.ndarray | None = None,
                  *, positions: Sequence[tuple[float, float]] | None = None) -> np.ndarray:
    """Shape rows of ``sensors``: (n_sensors, n_modes) vertical displacement per unit modal coordinate.

    Parameters
    ----------
    modes : ModeData (SI, mass-normalised).
    sensors : the sensors; rows of unsimulated sensors are NaN.
    mode_index : retained modes (default all).
    positions : (x, y) per sensor overriding the sensors' own (used for mirrored bridges).
    """
    idx = np.arange(modes.n_modes) if mode_index is None else np.asarray(mode_index)
    out = np.full((len(sensors), idx.size), np.nan)
    node_pos = {int(n): i for i, n in enumerate(modes.node_ids)} if any(s.node is not None for s in sensors) else {}
    axis = _deck_axis(modes)
    for k, s in enumerate(sensors):
        if unsimulated_reason(s) or s.on_vehicle:
            continue
        x, y = positions[k] if positions is not None else (s.x_m, s.y_m)
        if s.node is not None:
            if int(s.node) not in node_pos:
                raise InputError(f"sensor {s.id}: node {s.node} is not in the mode data", field=f"sensor {s.id}.node",
                                 file=modes.source or None)
            out[k] = modes.shapes["uz"][idx, node_pos[int(s.node)]]
        elif axis is not None:
            out[k] = _beam_row(modes, axis, x, y, s.id)[idx]
        else:
            d = np.hypot(modes.coords[:, 0] - x, modes.coords[:, 1] - y)
            j = int(np.argmin(d))
            if d[j] > NEAREST_NODE_TOLERANCE_M:
                raise InputError(f"sensor {s.id} at ({x:g}, {y:g}) m: nearest node {int(modes.node_ids[j])} is "
                                 f"{d[j]:.2f} m away; give the sensor's node id", field=f"sensor {s.id}.position_m",
                                 file=modes.source or None)
            log.info("sensor %s: using node %d, %.3f m away", s.id, int(modes.node_ids[j]), d[j])
            out[k] = modes.shapes["uz"][idx, j]
    return out


def vehicle_channel(vehicle, sensor: Sensor) -> np.ndarray:
    """(nt,) vertical acceleration [m/s²] of the point of ``sensor`` on its body, from a VBI run's
    :class:`tbi.vehicle_response.VehicleResponse` (with the DOF histories: ``record_vehicle=True``).

    The car body's reference acceleration is the run's ``car_body_acceleration`` (hinged bodies
    follow their neighbours, seed 002 Eq. 14); a bogie's is its bounce DOF. Roll and pitch add
    y·θ̈x − x·θ̈y; a body without a roll or pitch DOF (e.g. a single-axle frame has no pitch) does
    not rotate about that axis.
    """
    label = sensor.body_label
    labels = list(vehicle.dof_labels)
    acc = vehicle.acceleration
    if acc is None:
        raise ValueError("vehicle channel: the VBI run kept no vehicle DOF histories (record_vehicle=False)")

    def dof(name: str) -> np.ndarray | None:
        key = f"{label}:{name}"
        return acc[:, labels.index(key)] if key in labels else None

    if sensor.body == "body" and label in vehicle.car_body_labels:
        a = np.array(vehicle.car_body_acceleration[:, list(vehicle.car_body_labels).index(label)], dtype=float)
    else:
        bounce = dof("z")
        if bounce is None:
            bodies = sorted({lab.split(":")[0] for lab in labels} | set(vehicle.car_body_labels))
            raise InputError(f"sensor {sensor.id}: the train has no body {label!r} (bodies: {', '.join(bodies)})",
                             field=f"sensor {sensor.id}.vehicle")
        a = np.array(bounce, dtype=float)
    roll, pitch = dof("roll"), dof("pitch")
    if roll is not None:
        a += sensor.y_m * roll
    if pitch is not None:
        a -= sensor.x_m * pitch
    return a


def _deck_axis(modes: ModeData):
    s = modes.sets.get("deck_axis")
    if s is None or not all(c in modes.shapes for c in ("uz", "rx", "ry")):
        return None
    pos = {int(n): i for i, n in enumerate(modes.node_ids)}
    cols = np.array([pos[int(n)] for n in s.node_ids])
    return cols, modes.coords[cols, 0]


def _beam_row(modes: ModeData, axis, x: float, y: float, sid: str) -> np.ndarray:
    """uz at (x, y) of every mode by the beam's shape functions (Hermite w, linear θx)."""
    cols, xs = axis
    tol = 1e-9 * max(1.0, abs(xs[-1] - xs[0]))
    if not (xs[0] - tol <= x <= xs[-1] + tol):
        raise InputError(f"sensor {sid}: x = {x:g} m is outside the deck [{xs[0]:g}, {xs[-1]:g}] m",
                         field=f"sensor {sid}.position_m")
    same = np.flatnonzero(np.abs(xs - x) <= tol)
    if same.size > 1:
        raise InputError(f"sensor {sid}: x = {x:g} m is at a deck joint (two deck ends); move it onto one deck",
                         field=f"sensor {sid}.position_m")
    uz, rx, ry = (modes.shapes[c][:, cols] for c in ("uz", "rx", "ry"))
    if same.size == 1:
        j = int(same[0])
        return uz[:, j] + y * rx[:, j]
    # Element [a, b] with xs[a] < x < xs[b] (consecutive deck nodes, not a joint pair).
    b = int(np.searchsorted(xs, x))
    a = b - 1
    h = xs[b] - xs[a]
    s = (x - xs[a]) / h
    h1, h2, h3, h4 = 1 - 3 * s**2 + 2 * s**3, h * (s - 2 * s**2 + s**3), 3 * s**2 - 2 * s**3, h * (-s**2 + s**3)
    w = h1 * uz[:, a] + h2 * (-ry[:, a]) + h3 * uz[:, b] + h4 * (-ry[:, b])
    theta = (1 - s) * rx[:, a] + s * rx[:, b]
    # Deck nodes carry uz = w + 0·θx (y = 0), so the interpolated uz is the beam deflection.
    return w + y * theta


def mirrored(modes: ModeData) -> tuple[ModeData, float]:
    """The same bridge seen by a train running towards −x: x' = x₀ + x₁ − x, y' = −y.

    Rotations about x and y change sign (rx' = −rx, ry' = −ry); rail sets are reversed so that
    they run in increasing x', and left/right rails swap (left is +y' looking towards +x').

    Returns
    -------
    (mirrored ModeData, x₀ + x₁) — the sum maps a sensor's x to x' = sum − x.
    """
    rails = [s for s in modes.sets.values() if s.kind == "rail"]
    pos = {int(n): i for i, n in enumerate(modes.node_ids)}
    xr = np.concatenate([modes.coords[[pos[int(n)] for n in s.node_ids], 0] for s in rails]) if rails \
        else modes.coords[:, 0]
    total = float(xr.min() + xr.max())
    coords = modes.coords.copy()
    coords[:, 0] = total - coords[:, 0]
    coords[:, 1] = -coords[:, 1]
    shapes = {c: (-v if c in ("rx", "ry", "ux", "uy") else v).copy() for c, v in modes.shapes.items()}
    sets = {}
    for name, s in modes.sets.items():
        ids = s.node_ids[::-1].copy() if s.kind in ("rail",) or name == "deck_axis" else s.node_ids
        sets[_swap_side(name)] = NodeSet(s.kind, ids)
    return replace(modes, coords=coords, shapes=shapes, sets=sets,
                   source=f"{modes.source} (mirrored: train towards -x)"), total


def _swap_side(name: str) -> str:
    if name.endswith("rail_left"):
        return name[: -len("left")] + "right"
    if name.endswith("rail_right"):
        return name[: -len("right")] + "left"
    return name


def mode_descriptions(modes: ModeData, mode_index: np.ndarray | None = None, *, radius_m: float = 3.0) -> list[str]:
    """Short labels of the modes, e.g. "5.50 Hz bending" / "13.0 Hz torsion", from the deck axis.

    A mode counts as torsion when more than half of its deck energy proxy Σ(uz² + (r·rx)²)
    (r = ``radius_m``, a typical half-width) is in the rotation term.
    """
    idx = np.arange(modes.n_modes) if mode_index is None else np.asarray(mode_index)
    axis = _deck_axis(modes)
    out = []
    for j in idx:
        f = modes.frequencies_hz[j]
        kind = ""
        if axis is not None:
            cols, _ = axis
            bz = float(np.sum(modes.shapes["uz"][j, cols] ** 2))
            bt = float(np.sum((radius_m * modes.shapes["rx"][j, cols]) ** 2))
            kind = " torsion" if bt > bz else " bending"
        out.append(f"{f:.3g} Hz{kind}")
    return out
