"""Eigenvalue sensitivities dλ/dx to the design variables, to choose what to update (seed 000 §2.2.1).

For a mass-normalised mode ψ_j (ψᵀMψ = 1) of K ψ = λ M ψ, the derivative of the eigenvalue
λ_j = ω_j² with respect to a parameter x is (Fox & Kapoor, AIAA J. 6(12), 1968)

    dλ_j/dx = ψ_jᵀ (∂K/∂x − λ_j ∂M/∂x) ψ_j .

∂K/∂x and ∂M/∂x come from the assembled matrices of the model at x ± δ (central
differences). K and M depend linearly on EI, GJ, m, Im, added mass, bearing stiffness and
point masses, and quadratically on ``added_radius``, so the central difference of the
matrices is exact up to round-off. The *normalised* sensitivity is the elasticity

    S_jv = (x_v / λ_j) dλ_j/dx_v = d ln λ_j / d ln x_v

(for a factor variable at x = 1: the relative change of λ_j per relative change of the
parameter; frequencies change by half of it). For a ``kind="value"`` variable at x = 0
(e.g. an added mass starting from nothing) the range (upper − lower) replaces x.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..fe import assemble
from .problem import lowest_modes
from .variables import DesignSpace

#: Relative step of the central difference of the assembled matrices (exact for K, M linear
#: or quadratic in x; the step only has to be far above round-off).
_MATRIX_STEP = 1e-3


@dataclass(frozen=True)
class Sensitivity:
    """Eigenvalue sensitivities of the lowest modes.

    Attributes
    ----------
    variable_names : (n_var,) labels.
    x : (n_var,) design vector at which they were taken.
    frequencies_hz : (k,) model frequencies [Hz].
    dlambda_dx : (k, n_var) dλ_j/dx_v [rad²/s² per unit of x].
    normalised : (k, n_var) S_jv = (x_v/λ_j) dλ_j/dx_v [-] (see module docstring).
    """

    variable_names: list[str]
    x: np.ndarray
    frequencies_hz: np.ndarray
    dlambda_dx: np.ndarray
    normalised: np.ndarray

    def ranking(self, modes: np.ndarray | None = None) -> list[tuple[str, float]]:
        """Variables by decreasing RMS of the normalised sensitivity over ``modes`` (default all)."""
        rows = self.normalised if modes is None else self.normalised[np.asarray(modes, int)]
        rms = np.sqrt(np.mean(rows ** 2, axis=0))
        order = np.argsort(-rms, kind="stable")
        return [(self.variable_names[i], float(rms[i])) for i in order]

    def table(self) -> list[dict]:
        """One row per mode: ``mode`` (from 1), ``frequency_hz``, then one column per variable."""
        return [{"mode": j + 1, "frequency_hz": float(self.frequencies_hz[j]),
                 **{n: float(self.normalised[j, v]) for v, n in enumerate(self.variable_names)}}
                for j in range(self.frequencies_hz.size)]

    def conditioning(self, modes: np.ndarray | None = None) -> float:
        """Ratio of the smallest to the largest singular value of S over ``modes`` (0 = a
        combination of variables the frequencies cannot see; aim well above ~1e-2)."""
        rows = self.normalised if modes is None else self.normalised[np.asarray(modes, int)]
        sv = np.linalg.svd(rows, compute_uv=False)
        return float(sv[-1] / sv[0]) if sv[0] > 0 else 0.0


def eigenvalue_sensitivities(space: DesignSpace, x: np.ndarray | None = None, *, n_modes: int = 10) -> Sensitivity:
    """dλ/dx of the lowest ``n_modes`` modes of ``space.model`` at design vector ``x``.

    Parameters
    ----------
    space : design variables bound to the nominal model.
    x : (n_var,) design vector; default the starting point.
    n_modes : number of lowest modes.

    Returns
    -------
    Sensitivity
    """
    x = space.initial if x is None else np.asarray(x, float)
    # Rail lines do not enter K and M (output points do, through the mesh nodes they add).
    base = dataclasses.replace(space.model, tracks=())

    def matrices(xv: np.ndarray):
        asm = assemble(base.with_parameters(space.parameter_values(xv)))
        K, M = asm.free_matrices()
        return asm, K, M

    asm, _, _ = matrices(x)
    omega2, vectors = lowest_modes(asm, n_modes)
    psi = vectors[asm.free]                                   # (n_free, k)
    span = space.upper - space.lower
    d = np.empty((omega2.size, space.size))
    scale = np.empty(space.size)
    for v in range(space.size):
        step = _MATRIX_STEP * (abs(x[v]) if x[v] != 0 else span[v])
        hi, lo = x.copy(), x.copy()
        hi[v] += step
        lo[v] -= step
        if space.variables[v].kind == "value" and lo[v] < 0 <= x[v]:
            lo[v] = x[v]  # a non-negative value (e.g. an added mass) cannot go below 0
        _, k_hi, m_hi = matrices(hi)
        _, k_lo, m_lo = matrices(lo)
        dk = (k_hi - k_lo) / (hi[v] - lo[v])
        dm = (m_hi - m_lo) / (hi[v] - lo[v])
        d[:, v] = np.einsum("ij,ij->j", psi, dk @ psi) - omega2 * np.einsum("ij,ij->j", psi, dm @ psi)
        scale[v] = x[v] if x[v] != 0 else span[v]
    return Sensitivity(variable_names=space.names, x=x, frequencies_hz=np.sqrt(omega2) / (2 * np.pi),
                       dlambda_dx=d, normalised=d * scale[None, :] / omega2[:, None])
