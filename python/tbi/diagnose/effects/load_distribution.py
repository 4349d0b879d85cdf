"""Candidate: each axle load reaches the deck spread by rail, sleepers and ballast (EN 1991-2 6.3.6)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...io.modedata import ModeData
from ...model.effect import Effect, Parameter, Screening

#: Effects that make the model run multibody (VBI) trains.
VBI_EFFECTS = ("vbi", "irregularity")


def runs_vbi(model: Any) -> bool:
    """Whether ``model`` runs multibody (VBI) trains (one of :data:`VBI_EFFECTS` applied)."""
    return any(a.name in VBI_EFFECTS for a in getattr(model, "effects", ()))


def _hermite_rail(x: np.ndarray, uz: np.ndarray, ry: np.ndarray, at: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """uz and ry (slope −duz/dx) of every mode at positions ``at`` along a rail line with nodes at
    ``x`` (sorted; a deck joint is two nodes at one x), by the cubic Hermite shape functions the
    rail line uses; zero off the rail (the load is then on the approach, not on the bridge)."""
    n_modes = uz.shape[0]
    out_u = np.zeros((n_modes, at.size))
    out_r = np.zeros((n_modes, at.size))
    inside = (at >= x[0]) & (at <= x[-1])
    b = np.clip(np.searchsorted(x, at, side="right"), 1, x.size - 1)
    a = b - 1
    h = x[b] - x[a]
    ok = inside & (h > 0)
    a, b, h = a[ok], b[ok], h[ok]
    s = (at[ok] - x[a]) / h
    h1, h2, h3, h4 = 1 - 3 * s**2 + 2 * s**3, h * (s - 2 * s**2 + s**3), 3 * s**2 - 2 * s**3, h * (-s**2 + s**3)
    d1, d2, d3, d4 = (-6 * s + 6 * s**2) / h, 1 - 4 * s + 3 * s**2, (6 * s - 6 * s**2) / h, -2 * s + 3 * s**2
    out_u[:, ok] = h1 * uz[:, a] - h2 * ry[:, a] + h3 * uz[:, b] - h4 * ry[:, b]
    out_r[:, ok] = -(d1 * uz[:, a] - d2 * ry[:, a] + d3 * uz[:, b] - d4 * ry[:, b])
    return out_u, out_r


def smoothed_rails(modes: ModeData, offsets: np.ndarray, weights: np.ndarray) -> ModeData:
    """``modes`` with the shapes of every rail line replaced by their kernel average,
    uz̃(x) = Σ wᵢ uz(x − oᵢ) and likewise the slope ry (deck nodes and sensors unchanged).

    A wheel loads the deck through the kernel before it reaches the deck's end, so every rail
    line is extended by max |oᵢ| at both ends with nodes on the approaches (listed in the node set
    :data:`tbi.model.model.RAIL_APPROACH_SET`, which the model excludes from the bridge's extent so
    that its time origin stays at the deck's end).
    """
    from ...io.modedata import NodeSet
    from ...model.model import RAIL_APPROACH_SET

    reach = float(np.max(np.abs(offsets)))
    pos = {int(n): i for i, n in enumerate(modes.node_ids)}
    base_ry = modes.shapes.get("ry", np.zeros_like(modes.shapes["uz"]))
    n_modes = modes.shapes["uz"].shape[0]
    new_ids: list[int] = []
    new_coords: list[np.ndarray] = []
    shapes = {k: v.copy() for k, v in modes.shapes.items()}
    shapes.setdefault("ry", base_ry.copy())
    sets = dict(modes.sets)
    next_id = int(np.max(modes.node_ids)) + 1
    added_u: list[np.ndarray] = []
    added_r: list[np.ndarray] = []
    for name, node_set in modes.sets.items():
        if node_set.kind != "rail":
            continue
        cols = np.array([pos[int(n)] for n in node_set.node_ids])
        x = modes.coords[cols, 0]
        uz, ry = modes.shapes["uz"][:, cols], base_ry[:, cols]
        step = float(np.median(np.diff(x))) if x.size > 1 else reach
        n_ext = max(1, int(np.ceil(reach / step)))
        before = x[0] - step * np.arange(n_ext, 0, -1)
        after = x[-1] + step * np.arange(1, n_ext + 1)
        at = np.concatenate([before, x, after])
        new_u = np.zeros((n_modes, at.size))
        new_r = np.zeros((n_modes, at.size))
        for o, w in zip(offsets, weights):
            u_o, r_o = _hermite_rail(x, uz, ry, at - o)
            new_u += w * u_o
            new_r += w * r_o
        shapes["uz"][:, cols] = new_u[:, n_ext:n_ext + x.size]
        shapes["ry"][:, cols] = new_r[:, n_ext:n_ext + x.size]
        y, z = modes.coords[cols[0], 1:], modes.coords[cols[-1], 1:]
        ext_ids = list(range(next_id, next_id + 2 * n_ext))
        next_id += 2 * n_ext
        ext_x = np.concatenate([before, after])
        new_ids += ext_ids
        new_coords += [np.concatenate([[xe], y if xe < x[0] else z]) for xe in ext_x]
        added_u.append(np.concatenate([new_u[:, :n_ext], new_u[:, n_ext + x.size:]], axis=1))
        added_r.append(np.concatenate([new_r[:, :n_ext], new_r[:, n_ext + x.size:]], axis=1))
        ids = np.concatenate([ext_ids[:n_ext], node_set.node_ids, ext_ids[n_ext:]]).astype(node_set.node_ids.dtype)
        sets[name] = NodeSet("rail", ids)
    if not new_ids:
        return dataclasses.replace(modes, shapes=shapes, source=f"{modes.source} (rail shapes load-distributed)")
    u_add = np.concatenate(added_u, axis=1)
    r_add = np.concatenate(added_r, axis=1)
    for k in shapes:
        extra = u_add if k == "uz" else r_add if k == "ry" else np.zeros((n_modes, len(new_ids)))
        shapes[k] = np.concatenate([shapes[k], extra], axis=1)
    approach = np.asarray(new_ids, dtype=modes.node_ids.dtype)
    old = sets.get(RAIL_APPROACH_SET)
    sets[RAIL_APPROACH_SET] = NodeSet("nodes", approach if old is None else np.concatenate([old.node_ids, approach]))
    return dataclasses.replace(modes, node_ids=np.concatenate([modes.node_ids, approach]),
                               coords=np.vstack([modes.coords, np.array(new_coords)]), shapes=shapes, sets=sets,
                               source=f"{modes.source} (rail shapes load-distributed)")


@dataclass(frozen=True)
class DistributedTrain:
    """A train whose axles are each replaced by several load points (quacks like an AxleTrain).

    ``lead_m``: how far the first load point is ahead of the first axle, so that the model keeps
    its time origin (first *axle* at the start of the bridge).
    """

    name: str
    axle_positions_m: np.ndarray
    axle_loads_n: np.ndarray
    rail_share: float
    lead_m: float
    source: str = ""


def distribution_kernel(spacing_m: float, points_per_sleeper: int) -> tuple[np.ndarray, np.ndarray]:
    """Offsets [m] (ahead positive) and weights (sum 1) of the load points of one axle.

    EN 1991-2 6.3.6.1: the rail spreads a wheel load over three sleepers, 1/4, 1/2, 1/4, at the
    sleeper spacing a; 6.3.6.2: the ballast spreads each sleeper's share 4:1 downwards. Here each
    sleeper share is spread uniformly over a length a (for a ≈ 0.6 m and ~0.3 m of ballast under
    a 0.25 m sleeper, the 4:1 spread reaches about that), sampled by ``points_per_sleeper``
    midpoints. The kernel's transform, cos²(πa/λ)·sinc(a/λ), attenuates short wavelengths λ = v/f.
    """
    n = int(points_per_sleeper)
    if n < 1:
        raise ValueError("points_per_sleeper must be >= 1")
    local = ((np.arange(n) + 0.5) / n - 0.5) * spacing_m
    offsets = np.concatenate([c + local for c in (spacing_m, 0.0, -spacing_m)])
    weights = np.concatenate([np.full(n, w / n) for w in (0.25, 0.5, 0.25)])
    return offsets, weights


class LoadDistribution(Effect):
    """Axle loads spread over ~3 sleeper spacings instead of acting at points.

    Moving loads: every axle becomes 3 × ``points_per_sleeper`` load points (default 2: six per
    axle; an AxleTrain with more axles, no core change). Multibody (VBI) trains: a wheel force
    reaches the deck through the same kernel, which by reciprocity is a wheel riding on rails
    whose mode shapes are the kernel's average of the deck's, φ̃(x) = Σ wᵢ φ(x − oᵢ)
    (:func:`smoothed_rails`, mode level; the static correction's rail table likewise). The parameter is the effective sleeper spacing a [m] of the kernel of
    :func:`distribution_kernel` (0 = point loads).

    Smallest finding: a ≥ 5 cm. The kernel's transfer cos²(πa/λ)·sinc(a/λ) at the shortest in-band
    wavelength of a 30 Hz band at 160 km/h (λ = 1.5 m) is 0.987 for a = 5 cm: a 1.3 % change,
    below an accelerometer's calibration uncertainty.
    """

    name = "load_distribution"
    title = "load distribution (rail, sleepers, ballast)"
    description = "each axle load spread over three sleeper spacings (EN 1991-2 6.3.6.1-2)"
    signature = ("the measured response of the higher modes is weaker than the model's, more so at low speed "
                 "(short wavelengths λ = v/f); the first mode is almost unchanged")

    def __init__(self, points_per_sleeper: int = 2) -> None:
        self.points_per_sleeper = int(points_per_sleeper)

    def context_key(self, model):
        return ("vbi",) if runs_vbi(model) else ()

    def parameters(self, model=None, sensor_ids=()):
        return (Parameter("spacing_m", "m", 0.0, 1.5, null=0.0, initial=0.4, square=True, min_change=0.05,
                          description="effective sleeper spacing of the 1/4-1/2-1/4 distribution"),)

    def modify_modes(self, modes, params, ctx):
        a = params["spacing_m"]
        if a <= 0 or not runs_vbi(ctx.model):
            return modes
        offsets, weights = distribution_kernel(a, self.points_per_sleeper)
        return smoothed_rails(modes, offsets, weights)

    def modify_static(self, residual_modes, params, ctx):
        return self.modify_modes(residual_modes, params, ctx)

    def modify_train(self, train, params, ctx):
        a = params["spacing_m"]
        if a <= 0 or runs_vbi(ctx.model):
            return train
        offsets, weights = distribution_kernel(a, self.points_per_sleeper)
        lead = float(offsets.max())
        x = np.asarray(train.axle_positions_m, float)
        p = np.asarray(train.axle_loads_n, float)
        pos = (x[:, None] - offsets[None, :] + lead).ravel()
        loads = (p[:, None] * weights[None, :]).ravel()
        order = np.argsort(pos, kind="stable")
        return DistributedTrain(name=f"{train.name} (distributed, a = {a:.3g} m)", axle_positions_m=pos[order],
                                axle_loads_n=loads[order], rail_share=float(getattr(train, "rail_share", 0.5)),
                                lead_m=lead + float(getattr(train, "lead_m", 0.0)), source=getattr(train, "source", ""))

    def describe(self, params):
        return f"axle loads distributed over 3 sleepers, a = {params['spacing_m']:.3g} m"

    def screen(self, ev):
        if ev.high_band_ratio is None:
            return Screening(0.0, "no high-frequency band to judge")
        r, slope = ev.high_band_ratio
        score = float(np.clip((1 - r) / 0.3, 0, 1)) if r < 1 else 0.0
        if slope is not None and slope <= 0:
            score *= 0.5
        return Screening(score, f"measured/model energy in the top band {r:.2f}"
                                + (f", rising with speed (slope {slope:.2g} per 100 km/h)" if slope is not None else ""))
