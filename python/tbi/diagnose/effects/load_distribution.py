"""Candidate: each axle load reaches the deck spread by rail, sleepers and ballast (EN 1991-2 6.3.6)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model.effect import Effect, Parameter, Screening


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

    Train level: every axle becomes 3 × ``points_per_sleeper`` load points (default 2: six per axle;
    an AxleTrain with more axles, no core change). The parameter is the effective sleeper spacing a [m] of the kernel of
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

    def available(self, model):
        if any(a.name in ("vbi", "irregularity") for a in model.effects):
            return "the model runs multibody (VBI) trains; their wheel forces are not distributed"
        return None

    def parameters(self, model=None, sensor_ids=()):
        return (Parameter("spacing_m", "m", 0.0, 1.5, null=0.0, initial=0.4, square=True, min_change=0.05,
                          description="effective sleeper spacing of the 1/4-1/2-1/4 distribution"),)

    def modify_train(self, train, params, ctx):
        a = params["spacing_m"]
        if a <= 0:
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
