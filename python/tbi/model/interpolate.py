"""Cubic interpolation on a uniform grid (Catmull–Rom / Keys, a = −½): a 4-tap local rule, no solve.

Used to sample the model's signals at the measured instants t − τ: much cheaper than a global
spline, and for the content the comparison keeps (≤ 1/16 of the model's sampling rate) the
interpolation error is below 1e-4 of the amplitude (Keys 1981, IEEE TASSP 29: third order).
Outside the grid the interpolant is zero (the bridge is at rest before the record).
"""

from __future__ import annotations

import numpy as np


class UniformCubic:
    """Interpolant of ``y`` (n, k) sampled at t0 + i·dt, evaluated by :meth:`__call__` (zero outside)."""

    def __init__(self, t0: float, dt: float, y: np.ndarray, *, order: int = 0) -> None:
        self.t0 = float(t0)
        self.dt = float(dt)
        y = np.asarray(y, float)
        # Two zero samples each side: the signal is at rest outside, and the 4-tap rule needs them.
        self._y = np.vstack([np.zeros((2,) + y.shape[1:]), y, np.zeros((2,) + y.shape[1:])])
        self.n = y.shape[0]
        self.order = order

    def derivative(self) -> "UniformCubic":
        new = UniformCubic.__new__(UniformCubic)
        new.t0, new.dt, new._y, new.n, new.order = self.t0, self.dt, self._y, self.n, self.order + 1
        return new

    def __call__(self, t: np.ndarray) -> np.ndarray:
        s = (np.asarray(t, float) - self.t0) / self.dt
        inside = (s >= -1.0) & (s <= self.n)
        s = np.where(inside, s, 0.0)
        i = np.floor(s).astype(np.int64)
        u: np.ndarray = (s - i)[:, None] if self._y.ndim == 2 else s - i
        base = i + 2  # index of sample i in the padded array
        p0, p1, p2, p3 = (self._y[np.clip(base + d, 0, self._y.shape[0] - 1)] for d in (-1, 0, 1, 2))
        if self.order == 0:
            w0 = ((-0.5 * u + 1.0) * u - 0.5) * u
            w1 = (1.5 * u - 2.5) * u * u + 1.0
            w2 = ((-1.5 * u + 2.0) * u + 0.5) * u
            w3 = (0.5 * u - 0.5) * u * u
        else:
            w0 = (-1.5 * u + 2.0) * u - 0.5
            w1 = (4.5 * u - 5.0) * u
            w2 = (-4.5 * u + 4.0) * u + 0.5
            w3 = (1.5 * u - 1.0) * u
            w0, w1, w2, w3 = (w / self.dt for w in (w0, w1, w2, w3))
        out = w0 * p0 + w1 * p1 + w2 * p2 + w3 * p3
        mask = inside[:, None] if out.ndim == 2 else inside
        return np.where(mask, out, 0.0)
