"""Element matrices of the deck beam: Euler–Bernoulli bending and St-Venant torsion.

Bending DOFs per node are ``(w, θy)`` with the project convention dw/dx = −θy
(a rotation about +y lifts the −x side). The textbook cubic Hermite element is written for
``(w, w')``; the matrices below are the same element transformed with
``T = diag(1, −1, 1, −1)`` (``θy = −w'``), i.e. ``K = T K_std T``.

Torsion uses the two-node linear element on ``θx``.

Sources: any FE text, e.g. Przemieniecki, *Theory of Matrix Structural Analysis* (1968),
§5 (beam stiffness) and §11 (consistent mass), or Cook et al., *Concepts and Applications of
Finite Element Analysis*, 4th ed., §2.4 and §11.3.
"""

from __future__ import annotations

import numpy as np

#: Sign pattern turning textbook ``(w, w')`` Hermite matrices into ``(w, θy)`` ones.
_SLOPE_TO_THETA_Y = np.array([1.0, -1.0, 1.0, -1.0])


def _by_powers_of_h(h: np.ndarray, coeffs: tuple[np.ndarray, ...]) -> np.ndarray:
    """Σ_k coeffs[k] · h^k for every element: (E,) lengths -> (E, 4, 4)."""
    out = coeffs[0] * (h**0)[..., None, None]
    for k in range(1, len(coeffs)):
        out = out + coeffs[k] * (h**k)[..., None, None]
    return out


# Textbook Hermite matrices in (w1, w1', w2, w2') split by powers of h: K_std·h³/EI = A + B h + C h².
_K_STD = (
    np.array([[12, 0, -12, 0], [0, 0, 0, 0], [-12, 0, 12, 0], [0, 0, 0, 0]], float),
    np.array([[0, 6, 0, 6], [6, 0, -6, 0], [0, -6, 0, -6], [6, 0, -6, 0]], float),
    np.array([[0, 0, 0, 0], [0, 4, 0, 2], [0, 0, 0, 0], [0, 2, 0, 4]], float),
)
# M_std·420/(m h) = A + B h + C h².
_M_STD = (
    np.array([[156, 0, 54, 0], [0, 0, 0, 0], [54, 0, 156, 0], [0, 0, 0, 0]], float),
    np.array([[0, 22, 0, -13], [22, 0, 13, 0], [0, 13, 0, -22], [-13, 0, -22, 0]], float),
    np.array([[0, 0, 0, 0], [0, 4, 0, -3], [0, 0, 0, 0], [0, -3, 0, 4]], float),
)
_TO_THETA_Y = np.outer(_SLOPE_TO_THETA_Y, _SLOPE_TO_THETA_Y)


def bending_stiffness(h: np.ndarray | float, EI: np.ndarray | float) -> np.ndarray:
    """Stiffness of cubic Hermite Euler–Bernoulli elements.

    ``K = EI/h³ · [[12, 6h, −12, 6h], [6h, 4h², −6h, 2h²], [−12, −6h, 12, −6h],
    [6h, 2h², −6h, 4h²]]`` in ``(w1, w1', w2, w2')``, then transformed to
    ``(w1, θy1, w2, θy2)``.

    Parameters
    ----------
    h : float or (E,) array, element length [m].
    EI : float or (E,) array, bending stiffness [N·m²].

    Returns
    -------
    (E, 4, 4) array [N/m, N, N·m], or (4, 4) for scalar input.
    """
    h, EI = np.broadcast_arrays(np.asarray(h, float), np.asarray(EI, float))
    k_std = _by_powers_of_h(h, _K_STD) * (EI / h**3)[..., None, None]
    return k_std * _TO_THETA_Y


def bending_mass(h: np.ndarray | float, m: np.ndarray | float) -> np.ndarray:
    """Consistent mass of cubic Hermite elements (translational inertia only).

    ``M = m h/420 · [[156, 22h, 54, −13h], [22h, 4h², 13h, −3h²], [54, 13h, 156, −22h],
    [−13h, −3h², −22h, 4h²]]`` in ``(w1, w1', w2, w2')``, then transformed to
    ``(w1, θy1, w2, θy2)``. Rotary inertia of the cross-section about y is neglected
    (Euler–Bernoulli).

    Parameters
    ----------
    h : float or (E,) array, element length [m].
    m : float or (E,) array, mass per unit length [kg/m].

    Returns
    -------
    (E, 4, 4) array [kg, kg·m, kg·m²], or (4, 4) for scalar input.
    """
    h, m = np.broadcast_arrays(np.asarray(h, float), np.asarray(m, float))
    m_std = _by_powers_of_h(h, _M_STD) * (m * h / 420.0)[..., None, None]
    return m_std * _TO_THETA_Y


def torsion_stiffness(h: np.ndarray | float, GJ: np.ndarray | float) -> np.ndarray:
    """Stiffness of linear St-Venant torsion elements, ``K = GJ/h · [[1, −1], [−1, 1]]``.

    Parameters
    ----------
    h : float or (E,) array, element length [m].
    GJ : float or (E,) array, torsional stiffness [N·m²].

    Returns
    -------
    (E, 2, 2) array [N·m/rad], or (2, 2) for scalar input.
    """
    h, GJ = np.broadcast_arrays(np.asarray(h, float), np.asarray(GJ, float))
    pattern = np.array([[1.0, -1.0], [-1.0, 1.0]])
    return (GJ / h)[..., None, None] * pattern


def torsion_mass(h: np.ndarray | float, Im: np.ndarray | float) -> np.ndarray:
    """Consistent polar-inertia matrix of linear elements, ``M = Im h/6 · [[2, 1], [1, 2]]``.

    Parameters
    ----------
    h : float or (E,) array, element length [m].
    Im : float or (E,) array, polar mass moment of inertia per length [kg·m²/m].

    Returns
    -------
    (E, 2, 2) array [kg·m²], or (2, 2) for scalar input.
    """
    h, Im = np.broadcast_arrays(np.asarray(h, float), np.asarray(Im, float))
    pattern = np.array([[2.0, 1.0], [1.0, 2.0]])
    return (Im * h / 6.0)[..., None, None] * pattern


def hermite_shape(s: float, h: float) -> np.ndarray:
    """Cubic Hermite shape functions in ``(w1, θy1, w2, θy2)`` at ``s = ξ/h ∈ [0, 1]``.

    ``w(ξ) = N · (w1, θy1, w2, θy2)`` with ``N = (1 − 3s² + 2s³, −h(s − 2s² + s³),
    3s² − 2s³, −h(−s² + s³))`` (signs from θy = −w'). Used for consistent point loads.

    Returns
    -------
    (4,) array [-, m, -, m].
    """
    n_std = np.array([1 - 3 * s**2 + 2 * s**3, h * (s - 2 * s**2 + s**3),
                      3 * s**2 - 2 * s**3, h * (-s**2 + s**3)])
    return n_std * _SLOPE_TO_THETA_Y


def linear_shape(s: float) -> np.ndarray:
    """Linear shape functions ``(1 − s, s)`` at ``s = ξ/h ∈ [0, 1]``. Returns (2,) array."""
    return np.array([1.0 - s, s])
