"""Fitting the parameters of candidate effects to measured passages (bounded least squares).

Unknowns: the effect parameters θ, mapped to internal coordinates u ∈ [0, 1] (linear, or in
log θ for ``Parameter.log``); nuisance unknowns: the entry time of every passage, profiled out
(re-fitted by Gauss–Newton inside every evaluation, warm-started from the last one).

Residual: (model − measured)/σ on the analysed samples of every passage and sensor (σ = the
sensor's noise floor), so the cost is the χ²-like sum in noise units. Procedure:

1. a coarse grid over [lower, upper] for parameters that declare one (``Parameter.grid``) — their
   misfit has local minima one oscillation period apart — spaced so that the first four natural
   frequencies move by at most 2 % between neighbours (:func:`grid_points`), with a global
   entry-time search at each point, on the 2 passages with the largest residual (the grid only
   locates the basin);
2. :func:`scipy.optimize.least_squares` ("trf", bounds, 2-point Jacobian with a step of 0.2 %
   of the range) from the best grid point.

Uncertainty: cov(u) = s² (JᵀJ)⁻¹ × fs/(2B), with s² the residual variance and the factor
fs/(2B) counting one independent sample per 1/(2B) s of band-limited residual (B = width of the
comparison band, fs the sampling rate); mapped to θ by the derivative of u → θ.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from scipy.optimize import least_squares

from ..compare.align import analysis_mask
from ..compare.compare import Dataset, error_of, evaluate
from ..model.effect import AppliedEffect, Effect, Parameter
from ..model.model import Model

log = logging.getLogger(__name__)

#: Finite-difference step of the Jacobian, as a fraction of each parameter's range.
DIFF_STEP = 2e-3
#: Evaluation budget of the local fit per free parameter (plus a fixed allowance).
NFEV_PER_PARAMETER = 12
NFEV_BASE = 10
#: Passages the coarse grid is evaluated on (those with the largest residual).
GRID_PASSAGES = 2
#: Largest relative frequency change between neighbouring grid points, and the modes watched.
GRID_FREQUENCY_STEP = 0.02
GRID_MODES = 4
GRID_MAX_POINTS = 32


@dataclass(frozen=True)
class FreeParameter:
    """A fitted parameter: which effect, its definition, and its bounds in internal coordinates."""

    effect: Effect
    parameter: Parameter

    @property
    def z_bounds(self) -> tuple[float, float]:
        p = self.parameter
        return p.to_internal(p.lower), p.to_internal(p.upper)

    def to_u(self, value: float) -> float:
        lo, hi = self.z_bounds
        v = min(max(value, self.parameter.lower), self.parameter.upper)
        return (self.parameter.to_internal(v) - lo) / (hi - lo)

    def from_u(self, u: float) -> float:
        lo, hi = self.z_bounds
        return self.parameter.from_internal(lo + float(np.clip(u, 0.0, 1.0)) * (hi - lo))

    def dvalue_du(self, u: float) -> float:
        lo, hi = self.z_bounds
        return (hi - lo) * self.parameter.derivative(lo + float(np.clip(u, 0.0, 1.0)) * (hi - lo))


@dataclass
class FitResult:
    """Parameters of the fitted effects and how well they fit.

    Attributes
    ----------
    params : effect name -> parameter name -> value.
    sigma : the same layout, 1-σ uncertainty.
    significance : largest |value − null|/σ over the parameters (in internal coordinates).
    error_before, error_after : pooled error/noise on the fitting passages.
    taus : fitted entry times of the fitting passages at the optimum.
    nfev : model evaluations; elapsed_s : wall time.
    """

    params: dict
    sigma: dict
    significance: float
    error_before: float
    error_after: float
    taus: list
    nfev: int
    elapsed_s: float
    message: str = ""
    at_bound: list = field(default_factory=list)

    def applied(self, effects: Sequence[Effect]) -> list[AppliedEffect]:
        return [AppliedEffect(e, dict(self.params[e.name])) for e in effects]


class Objective:
    """Residual (noise units) of ``base`` with the free parameters set, over ``data``.

    ``base`` carries the other (fixed) effects; the free effects replace any application of the
    same name. Entry times are warm-started between calls; the analysed samples are fixed at
    construction (from ``taus``) so the residual has a constant length.
    """

    def __init__(self, base: Model, free: list[FreeParameter], values: dict, data: Dataset, taus: Sequence[float],
                 speed_factors: Sequence[float] | None = None) -> None:
        self.base = base
        self.free = free
        self.values = {k: dict(v) for k, v in values.items()}  # current values of every free effect
        self.effects = list(dict.fromkeys(fp.effect for fp in free))
        self.data = data
        self.taus = list(taus)
        self.speed_factors = speed_factors
        self.masks = [analysis_mask(pp, t, data.processing) for pp, t in zip(data.prepared, self.taus)]
        self.sig = [data.weights_sigma(pp) for pp in data.prepared]
        self.n = int(sum(m.sum() for m in self.masks))
        self.nfev = 0

    def model_at(self, u: np.ndarray) -> Model:
        vals = {k: dict(v) for k, v in self.values.items()}
        for fp, x in zip(self.free, u):
            vals[fp.effect.name][fp.parameter.name] = fp.from_u(x)
        m = self.base
        for e in self.effects:
            m = m.with_effect(e, vals[e.name])
        return m

    def params_at(self, u: np.ndarray) -> dict:
        vals = {k: dict(v) for k, v in self.values.items()}
        for fp, x in zip(self.free, u):
            vals[fp.effect.name][fp.parameter.name] = fp.from_u(x)
        return vals

    def residual(self, u: np.ndarray, *, coarse: bool = False) -> np.ndarray:
        self.nfev += 1
        fits = evaluate(self.model_at(u), self.data, taus=self.taus, coarse=coarse, speed_factors=self.speed_factors)
        self.taus = [f.tau for f in fits]
        parts = [((f.model - f.prepared.y) / s[None, :])[m] for f, s, m in zip(fits, self.sig, self.masks)]
        return np.concatenate(parts)

    def error(self, u: np.ndarray, *, coarse: bool = False) -> float:
        r = self.residual(u, coarse=coarse)
        return float(np.sqrt(np.mean(r**2)))


def fit_effects(base: Model, effects: Sequence[Effect], data: Dataset, taus: Sequence[float], *,
                start: dict | None = None, grid: bool = True, speed_factors: Sequence[float] | None = None,
                error_before: float | None = None) -> FitResult:
    """Fit the parameters of ``effects`` (jointly) on ``data``.

    Parameters
    ----------
    base : the model; other effects stay as they are, applications of ``effects`` are replaced.
    effects : the effects whose parameters are fitted.
    data : the passages to fit on.
    taus : starting entry times, one per passage (from a comparison of ``base``).
    start : effect name -> parameter -> starting value (default: each parameter's ``initial``,
        or the value already in ``base``).
    grid : run the coarse grid for parameters that declare one.
    """
    t0 = time.perf_counter()
    sensor_ids = tuple(dict.fromkeys(s for pp in data.prepared for s in pp.sensor_ids))
    free: list[FreeParameter] = []
    values: dict[str, dict[str, float]] = {}
    for e in effects:
        current = base.effect_params(e.name) or {}
        given = (start or {}).get(e.name, {})
        values[e.name] = {}
        for p in e.parameters(base, sensor_ids):
            free.append(FreeParameter(e, p))
            values[e.name][p.name] = float(given.get(p.name, current.get(p.name, p.initial)))
    if not free:
        raise ValueError(f"effects {[e.name for e in effects]} have no parameter to fit")
    obj = Objective(base, free, values, data, taus, speed_factors)
    u = np.array([fp.to_u(values[fp.effect.name][fp.parameter.name]) for fp in free])
    if error_before is None:
        error_before = _pooled(base, data, taus, speed_factors)

    if grid and any(fp.parameter.grid for fp in free):
        # The grid only has to find the basin: it runs on the GRID_PASSAGES passages with the most
        # residual energy, with a global entry-time search at every point.
        worst = _worst_passages(base, data, taus, speed_factors, GRID_PASSAGES)
        sub = Objective(base, free, values, data.subset(worst), [taus[i] for i in worst],
                        None if speed_factors is None else [speed_factors[i] for i in worst])
        for j, fp in enumerate(free):
            if not fp.parameter.grid:
                continue
            best = (math.inf, u[j])
            for g in grid_points(obj, u, j, data.prepared[worst[0]].passage):
                trial = u.copy()
                trial[j] = g
                sub.taus = [taus[i] for i in worst]
                e_trial = sub.error(trial, coarse=True)
                if e_trial < best[0]:
                    best = (e_trial, g)
            u[j] = best[1]
            log.debug("grid %s.%s -> %.4g (E %.3f)", fp.effect.name, fp.parameter.name, fp.from_u(u[j]), best[0])
        obj.nfev += sub.nfev
        # Entry times for the local fit: re-searched once at the grid optimum.
        obj.residual(u, coarse=True)

    u = np.clip(u, 1e-9, 1 - 1e-9)
    res = least_squares(obj.residual, u, bounds=(0.0, 1.0), method="trf", diff_step=np.full(u.size, DIFF_STEP), x_scale=1.0,
                        max_nfev=NFEV_BASE + NFEV_PER_PARAMETER * len(free), xtol=1e-4, ftol=1e-6)
    u_opt = res.x
    # Final residual at the optimum with converged entry times (and the taus to report).
    r = obj.residual(u_opt)
    err = float(np.sqrt(np.mean(r**2)))
    n_free = len(free)
    s2 = float(np.sum(r**2)) / max(obj.n - n_free, 1)
    fs = data.prepared[0].fs
    band = data.band
    kappa = fs / (2.0 * (band[1] - band[0]))
    jac = np.atleast_2d(np.asarray(res.jac))  # dense: no jac_sparsity, no lsmr
    try:
        cov_u = np.linalg.inv(jac.T @ jac) * s2 * kappa
    except np.linalg.LinAlgError:
        cov_u = np.full((n_free, n_free), np.inf)
    sig_u = np.sqrt(np.clip(np.diag(cov_u), 0, np.inf))
    params = obj.params_at(u_opt)
    sigma: dict[str, dict[str, float]] = {e.name: {} for e in obj.effects}
    signif = 0.0
    at_bound = []
    for j, fp in enumerate(free):
        d = fp.dvalue_du(u_opt[j])
        sigma[fp.effect.name][fp.parameter.name] = float(abs(d) * sig_u[j]) if np.isfinite(d) else float("inf")
        null = fp.parameter.null
        if math.isnan(null):  # the effect itself is the change (e.g. VBI): no "absent" value
            signif = math.inf
        else:
            null_u = fp.to_u(null) if math.isfinite(null) else (1.0 if null > 0 else 0.0)
            if sig_u[j] > 0:
                signif = max(signif, abs(u_opt[j] - null_u) / sig_u[j])
        if u_opt[j] < 1e-4 or u_opt[j] > 1 - 1e-4:
            at_bound.append(f"{fp.effect.name}.{fp.parameter.name}")
    return FitResult(params=params, sigma=sigma, significance=float(signif), error_before=float(error_before),
                     error_after=err, taus=list(obj.taus), nfev=obj.nfev, elapsed_s=time.perf_counter() - t0,
                     message=str(res.message), at_bound=at_bound)


def grid_points(obj: Objective, u: np.ndarray, j: int, passage, *, max_step: float = GRID_FREQUENCY_STEP,
                probes: int = 41) -> np.ndarray:
    """Grid of internal coordinate ``u[j]`` with at most ``max_step`` relative change of any of the
    first modes' frequencies between neighbours (at least ``Parameter.grid`` points).

    The misfit of a parameter that moves frequencies has local minima about one oscillation
    period of phase apart, so the grid must be dense where the frequencies move fast and can be
    sparse where they do not (e.g. a joint spring far below or above the deck's own stiffness).
    Probing costs only mode solves (Rayleigh–Ritz or modal), no simulation.
    """
    n_min = obj.free[j].parameter.grid
    us = np.linspace(0.0, 1.0, probes)
    freqs = []
    try:
        for g in us:
            trial = u.copy()
            trial[j] = g
            bridge = obj.model_at(trial).bridge_for(passage)[0]
            freqs.append(np.log(np.asarray(bridge.frequencies_hz[:GRID_MODES])))
        k = min(len(f) for f in freqs)
        f = np.array([x[:k] for x in freqs])
        dist = np.concatenate([[0.0], np.cumsum(np.max(np.abs(np.diff(f, axis=0)), axis=1))])
    except Exception as e:  # the probe is an optimisation only
        log.debug("grid probe failed (%s): uniform grid", e)
        dist = np.zeros(probes)
    if dist[-1] <= 0:
        return np.linspace(0.0, 1.0, n_min)
    n = min(GRID_MAX_POINTS, max(n_min, int(np.ceil(dist[-1] / max_step)) + 1))
    # Equal steps in "frequency distance", plus a coarse uniform share so flat stretches are not empty.
    pts = np.interp(np.linspace(0.0, dist[-1], n), dist, us)
    return np.unique(np.concatenate([pts, np.linspace(0.0, 1.0, max(2, n_min // 2))]))


def _worst_passages(model: Model, data: Dataset, taus, speed_factors, n: int) -> list[int]:
    """Indices of the ``n`` passages with the largest residual energy (noise units) under ``model``."""
    fits = evaluate(model, data, taus=taus, coarse=False, speed_factors=speed_factors)
    energy = [float(np.sum((f.residual / data.weights_sigma(f.prepared)[None, :]) ** 2)) for f in fits]
    return sorted(np.argsort(energy)[::-1][:n].tolist())


def _pooled(model: Model, data: Dataset, taus, speed_factors=None) -> float:
    return error_of(evaluate(model, data, taus=taus, coarse=False, speed_factors=speed_factors), data)
