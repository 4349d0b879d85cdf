"""Time alignment of a simulated passage with the measured one.

The sidecar gives only an approximate time at which the first axle enters. The entry time τ is
fitted: the model signal m(t′) (t′ = 0 at entry) is sampled at t − τ on the measured grid, filtered
like the measurement and compared. τ is found by

1. a coarse search: the noise-weighted cross-correlation over |τ − τ₀| ≤ max_offset_s (FFT);
2. Gauss–Newton steps on the weighted squared residual, with the exact derivative
   ∂/∂τ F[m(t − τ)] = −F[ṁ(t − τ)] (F = the comparison filter, linear; ṁ from the cubic spline).

Optionally a speed correction (a factor on the nominal speed) is fitted per passage by a bounded
scalar search, re-simulating at each trial speed and re-fitting τ (:func:`fit_speed`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import signal as sg
from scipy.interpolate import make_interp_spline
from scipy.optimize import minimize_scalar

from .processing import PreparedPassage, Processing

if TYPE_CHECKING:
    from ..model.model import ModelResponse

#: Gauss–Newton iterations of the entry-time refinement, and the step [s] that ends them.
REFINE_ITERATIONS = 6
REFINE_TOLERANCE_S = 1e-6


@dataclass
class PassageFit:
    """A passage, the model's response to it, and their alignment.

    Attributes
    ----------
    prepared : the processed measurement.
    response : the model response (tbi.model.ModelResponse).
    tau : fitted entry time [s] after the first sample.
    speed_factor : simulated speed / nominal speed.
    model : (n, k) filtered model signal on the measured grid.
    residual : (n, k) model − measured, 0 outside ``mask``.
    mask : (n, k) bool, the analysed samples.
    """

    prepared: PreparedPassage
    response: ModelResponse
    tau: float
    speed_factor: float
    model: np.ndarray
    residual: np.ndarray
    mask: np.ndarray

    @property
    def passage(self):
        return self.prepared.passage


def _columns(response, pp: PreparedPassage) -> list[int]:
    ids = response.sensor_ids
    return [ids.index(s) for s in pp.sensor_ids]


def sample_model(response, pp: PreparedPassage, tau: float) -> np.ndarray:
    """The response sampled at the measured instants t − τ − delay, × gain, and filtered: (n, k).

    This is exactly the processing of the measured signal (same filter on the same grid).
    """
    spline = response.spline()
    cols = _columns(response, pp)
    delays = response.delays_s[cols]
    gains = response.gains[cols]
    t = pp.t
    if np.all(delays == delays[0]):
        raw = spline(t - tau - delays[0])[:, cols]
    else:
        raw = np.column_stack([spline(t - tau - d)[:, c] for c, d in zip(cols, delays)])
    return pp.filter_model(raw * gains[None, :])


class ShiftedModel:
    """The filtered model at entry times near a reference τ_ref, by shifting its spline.

    Filtering is linear and time-invariant and the filtered signal is band-limited far below the
    sampling rate, so F[m(t − τ)] = G(t − (τ − τ_ref)) with G = F[m(t − τ_ref)], up to the cubic
    interpolation error of G (< 1e-4 relative for the band top at 1/16 of the sampling rate) and
    filter-edge terms that vanish as τ → τ_ref. :func:`refine_tau` rebuilds G whenever τ moves more
    than one sample from τ_ref, so the final residual is the exact processing within that error.
    """

    def __init__(self, response, pp: PreparedPassage, tau_ref: float) -> None:
        self.tau_ref = float(tau_ref)
        self.exact = sample_model(response, pp, tau_ref)
        self._t = pp.t
        self._spline = make_interp_spline(pp.t, self.exact, k=3, axis=0)
        self._dspline = self._spline.derivative()

    def at(self, tau: float) -> np.ndarray:
        """G(t − (τ − τ_ref)); zero where that leaves the record (used only for coarse shifts)."""
        if tau == self.tau_ref:
            return self.exact
        return np.nan_to_num(self._spline(self._t - (tau - self.tau_ref), extrapolate=False))

    def d_dtau(self, tau: float) -> np.ndarray:
        """∂/∂τ of :meth:`at` = −G′(t − (τ − τ_ref))."""
        return -np.nan_to_num(self._dspline(self._t - (tau - self.tau_ref), extrapolate=False))


def analysis_mask(pp: PreparedPassage, tau: float, processing: Processing) -> np.ndarray:
    """Samples analysed: valid, from ``pre_entry_s`` before entry to ``edge_s`` before the end."""
    t = pp.t
    window = (t >= tau - processing.pre_entry_s) & (t <= pp.passage.duration_s - processing.edge_s)
    return pp.valid & window[:, None]


def _cost(m: np.ndarray, pp: PreparedPassage, mask: np.ndarray, w: np.ndarray) -> float:
    r = np.where(mask, m - pp.y, 0.0)
    return float(np.sum(w[None, :] * r**2))


def coarse_tau(shifted: ShiftedModel, pp: PreparedPassage, tau0: float, max_offset_s: float,
               w: np.ndarray) -> float:
    """Entry time maximising the weighted cross-correlation within ±max_offset_s of ``tau0``."""
    m0 = shifted.at(tau0)
    n = m0.shape[0]
    maxlag = max(1, int(round(max_offset_s * pp.fs)))
    score = np.zeros(2 * maxlag + 1)
    lo, hi = n - 1 - maxlag, n + maxlag
    for k in range(m0.shape[1]):
        c = sg.correlate(pp.y[:, k], m0[:, k], mode="full", method="fft")
        seg = c[max(lo, 0):hi]
        score[max(0, -lo):max(0, -lo) + seg.size] += w[k] * seg
    best = int(np.argmax(score))
    # Parabolic interpolation of the peak to a fraction of a sample.
    frac = 0.0
    if 0 < best < score.size - 1:
        a, b, c = score[best - 1], score[best], score[best + 1]
        den = a - 2 * b + c
        if den < 0:
            frac = 0.5 * (a - c) / den
    return tau0 + (best - maxlag + frac) / pp.fs


def refine_tau(response, pp: PreparedPassage, tau: float, processing: Processing, w: np.ndarray,
               bounds: tuple[float, float], shifted: ShiftedModel | None = None
               ) -> tuple[float, np.ndarray, np.ndarray]:
    """Gauss–Newton refinement of τ; returns (τ, filtered model at τ, analysis mask)."""
    dt = 1.0 / pp.fs
    if shifted is None or abs(shifted.tau_ref - tau) > dt:
        shifted = ShiftedModel(response, pp, tau)
    for _ in range(REFINE_ITERATIONS):
        mask = analysis_mask(pp, tau, processing)
        r = np.where(mask, shifted.at(tau) - pp.y, 0.0)
        dm = np.where(mask, shifted.d_dtau(tau), 0.0)
        den = float(np.sum(w[None, :] * dm**2))
        if den <= 0:
            break
        step = float(np.clip(-float(np.sum(w[None, :] * r * dm)) / den, -4 * dt, 4 * dt))
        new = float(np.clip(tau + step, *bounds))
        if abs(new - shifted.tau_ref) > dt:
            shifted = ShiftedModel(response, pp, new)
        done = abs(new - tau) < REFINE_TOLERANCE_S
        tau = new
        if done:
            break
    return tau, shifted.at(tau), analysis_mask(pp, tau, processing)


def align(response, pp: PreparedPassage, processing: Processing, sigma: np.ndarray, *,
          tau_start: float | None = None, coarse: bool = True, speed_factor: float = 1.0) -> PassageFit:
    """Fit the entry time of ``response`` to ``pp`` and return the :class:`PassageFit`.

    Parameters
    ----------
    sigma : (k,) noise floor per channel (the weights are 1/σ²).
    tau_start : start of the search (default: the sidecar's entry time).
    coarse : run the cross-correlation search first (else only refine from ``tau_start``).
    """
    w = 1.0 / np.asarray(sigma, float) ** 2
    nominal = pp.passage.train.entry_time_s
    tau0 = nominal if tau_start is None else float(tau_start)
    bounds = (nominal - processing.max_offset_s, nominal + processing.max_offset_s)
    shifted = ShiftedModel(response, pp, tau0)
    tau = tau0
    if coarse:
        tau = float(np.clip(coarse_tau(shifted, pp, nominal, processing.max_offset_s, w), *bounds))
    tau, m, mask = refine_tau(response, pp, tau, processing, w, bounds, shifted)
    r = np.where(mask, m - pp.y, 0.0)
    return PassageFit(prepared=pp, response=response, tau=tau, speed_factor=speed_factor, model=m, residual=r,
                      mask=mask)


def fit_speed(model, pp: PreparedPassage, processing: Processing, sigma: np.ndarray) -> PassageFit:
    """Fit a speed factor within ±processing.speed_range, re-aligning τ at each trial speed."""
    w = 1.0 / np.asarray(sigma, float) ** 2
    fits: dict[float, PassageFit] = {}

    def cost(f: float) -> float:
        fit = align(model.simulate(pp.passage, speed_factor=f), pp, processing, sigma, speed_factor=f)
        fits[f] = fit
        return float(np.sum(w[None, :] * fit.residual**2))

    r = processing.speed_range
    minimize_scalar(cost, bounds=(1 - r, 1 + r), method="bounded", options={"xatol": 2e-5})
    return fits[min(fits, key=lambda f: float(np.sum(w[None, :] * fits[f].residual**2)))]
