"""Natural modes of a beam model: sparse shift-invert eigensolve → mass-normalised ModeData.

The generalised problem ``K ψ = ω² M ψ`` on the free DOFs is solved with ARPACK
(:func:`scipy.sparse.linalg.eigsh`) in shift-invert mode about σ = 0, re-using one sparse LU
factorisation of K (K is positive definite: every span rests on two supports with positive
or infinite stiffness). The Ritz vectors are then M-orthonormalised by a Rayleigh–Ritz step
on the small projected problem, so that ``ΨᵀMΨ = I`` holds to round-off; repeated
eigenvalues get a reproducible basis (:func:`canonical_cluster_basis`) and each mode's sign
is fixed deterministically (:func:`fix_signs`).
"""

from __future__ import annotations

import logging
import time
from typing import TYPE_CHECKING, Literal, Sequence

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import InputError
from ..io.modedata import ModeData
from .output import build_layout

if TYPE_CHECKING:
    from .assembly import Assembly
    from .model import BeamModel

logger = logging.getLogger(__name__)

#: Fixed seed of ARPACK's starting vector: the same model always gives the same vectors.
_START_VECTOR_SEED = 20240531
#: Modes requested in the first pass when only a frequency limit is given.
_FIRST_PASS_MODES = 12
#: Relative band within which |uz| values count as tied for the sign reference.
_SIGN_TIE_TOLERANCE = 1e-6
#: Below this fraction of max|rx|·1 m the uz part of a mode is round-off (pure torsion).
_UZ_ROUNDOFF_FRACTION = 1e-9
#: Eigenvalues closer than this (relative) are one repeated eigenvalue (e.g. equal decks).
_CLUSTER_TOLERANCE = 1e-9


def en1991_max_frequency_hz(frequencies_hz: Sequence[float]) -> float:
    """Highest frequency to keep per EN 1990 A2.4.4.2.1(5) / EN 1991-2 §6.4.6: max(30, 1.5 f₁, f₃).

    Parameters
    ----------
    frequencies_hz : ascending natural frequencies [Hz]; at least three (f₁ … f₃).

    Returns
    -------
    float, frequency limit [Hz].
    """
    f = np.asarray(frequencies_hz, float)
    if f.ndim != 1 or f.size < 3:
        raise InputError(f"need at least 3 frequencies, got {f.size}", field="frequencies_hz")
    if np.any(np.diff(f) < 0) or not np.all(np.isfinite(f)) or f[0] <= 0:
        raise InputError("must be finite, positive and ascending", field="frequencies_hz")
    return float(max(30.0, 1.5 * f[0], f[2]))


def _eigsh_smallest(K: sp.csc_array, M: sp.csc_array, lu: spla.SuperLU, k: int) -> tuple[np.ndarray, np.ndarray]:
    """k smallest eigenpairs of K ψ = λ M ψ by shift-invert about 0, Rayleigh–Ritz cleaned."""
    n = K.shape[0]
    op_inv = spla.LinearOperator((n, n), matvec=lu.solve, dtype=float)
    v0 = np.random.default_rng(_START_VECTOR_SEED).standard_normal(n)
    _, vecs = spla.eigsh(K, k=k, M=M, sigma=0.0, which="LM", OPinv=op_inv, v0=v0)
    # Rayleigh–Ritz on span(vecs): exact M-orthonormality, also inside clusters of equal λ.
    k_r = vecs.T @ (K @ vecs)
    m_r = vecs.T @ (M @ vecs)
    lam, q = sla.eigh((k_r + k_r.T) / 2, (m_r + m_r.T) / 2)
    return lam, vecs @ q


def _first_largest(values: np.ndarray) -> int:
    """Index of the first entry within a relative 1e-6 of the maximum (deterministic ties)."""
    return int(np.flatnonzero(values >= (1 - _SIGN_TIE_TOLERANCE) * values.max())[0])


def canonical_cluster_basis(lam: np.ndarray, vec: np.ndarray, M) -> np.ndarray:
    """Replace the arbitrary basis of each repeated eigenvalue by a reproducible one.

    For a repeated eigenvalue any M-orthonormal basis of its eigenspace is a valid answer, and
    which one the solver returns depends on round-off (identical simply supported decks give
    such pairs). Pivot DOFs are picked greedily by the largest row norm of the basis — row
    norms do not depend on which orthonormal basis was returned — the basis is made to equal
    the identity at the pivots and then M-orthonormalised in pivot order (Cholesky). For two
    identical decks this yields one mode per deck.

    Parameters
    ----------
    lam : (k,) ascending eigenvalues.
    vec : (n, k) M-orthonormal eigenvectors.
    M : (n, n) mass matrix.

    Returns
    -------
    (n, k) eigenvectors, changed only inside clusters of equal eigenvalues.
    """
    vec = vec.copy()
    start = 0
    for end in range(1, lam.size + 1):
        if end < lam.size and lam[end] - lam[end - 1] <= _CLUSTER_TOLERANCE * abs(lam[end]):
            continue
        if end - start > 1:
            block = vec[:, start:end]
            residual = block.copy()
            pivots = []
            for _ in range(end - start):
                p = _first_largest(np.einsum("ij,ij->i", residual, residual))
                pivots.append(p)
                q = residual[p] / np.linalg.norm(residual[p])
                residual = residual - np.outer(residual @ q, q)
            block = block @ np.linalg.inv(block[pivots])
            gram = block.T @ (M @ block)
            upper = sla.cholesky((gram + gram.T) / 2, lower=False)
            vec[:, start:end] = sla.solve_triangular(upper, block.T, trans="T", lower=False).T
        start = end
    return vec


def solve_eigenproblem(asm: Assembly, *, n_modes: int | None = None,
                       max_omega2: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Lowest eigenpairs of the assembled system.

    Give exactly one of ``n_modes`` (that many modes) or ``max_omega2`` (every mode with
    ω² ≤ max_omega2; the request is doubled until a returned ω² exceeds the limit).

    Returns
    -------
    omega2 : (k,) ascending ω² [rad²/s²].
    vectors : (n_dofs, k) full-length mass-normalised vectors (zeros at fixed DOFs).
    """
    K, M = asm.free_matrices()
    n_free = K.shape[0]
    k_max = n_free - 1  # ARPACK needs k < n
    lu = spla.splu(K)
    if n_modes is not None:
        if n_modes > k_max:
            raise InputError(f"{n_modes} modes requested but the mesh has only {n_free} free DOFs "
                             f"(at most {k_max}); reduce n_modes or element_size", field="n_modes")
        lam, vec = _eigsh_smallest(K, M, lu, n_modes)
    else:
        k = min(_FIRST_PASS_MODES, k_max)
        while True:
            lam, vec = _eigsh_smallest(K, M, lu, k)
            if lam[-1] > max_omega2 or k == k_max:
                break
            k = min(2 * k, k_max)
        keep = lam <= max_omega2
        lam, vec = lam[keep], vec[:, keep]
    vec = canonical_cluster_basis(lam, vec, M)
    if lam.size and lam[0] <= 0:
        raise RuntimeError(f"non-positive eigenvalue {lam[0]:.3e}: K is not positive definite")
    # Column-wise normalisation removes the last round-off of the Rayleigh–Ritz step.
    vec = vec / np.sqrt(np.einsum("ij,ij->j", vec, M @ vec))
    return lam, asm.expand(vec)


def fix_signs(uz: np.ndarray, rx: np.ndarray) -> np.ndarray:
    """Sign per mode that makes the shapes reproducible.

    Reference entry of each mode: the output node with the largest ``|uz|`` (the first in
    node order among those within a relative 1e-6 of the maximum); its ``uz`` is made
    positive. For a mode whose ``uz`` is round-off only (pure torsion with no eccentric
    output nodes), the same rule is applied to ``rx``.

    Parameters
    ----------
    uz, rx : (m, n) shapes at the output nodes.

    Returns
    -------
    (m,) array of ±1.
    """
    signs = np.ones(uz.shape[0])
    for j in range(uz.shape[0]):
        ref = uz[j]
        if np.max(np.abs(uz[j])) <= _UZ_ROUNDOFF_FRACTION * np.max(np.abs(rx[j])):
            ref = rx[j]
        first = _first_largest(np.abs(ref))
        signs[j] = 1.0 if ref[first] > 0 else -1.0
    return signs


def _damping_array(damping: float | Sequence[float] | None, n: int) -> np.ndarray | None:
    if damping is None:
        return None
    z = np.atleast_1d(np.asarray(damping, float))
    if z.size == 1:
        z = np.full(n, float(z[0]))
    if z.shape != (n,):
        raise InputError(f"need a scalar or {n} values (one per mode), got {z.size}", field="damping")
    if not np.all(np.isfinite(z)) or np.any(z < 0):
        raise InputError("damping ratios must be finite and >= 0", field="damping")
    return z


def solve_modes(model: BeamModel, *, n_modes: int | None = None,
                max_frequency_hz: float | Literal["en1990", "en1991"] | None = None,
                damping: float | Sequence[float] | None = None) -> ModeData:
    """Mass-normalised natural modes of ``model``.

    Parameters
    ----------
    model : BeamModel
    n_modes : number of lowest modes to return; or
    max_frequency_hz : every mode with f ≤ this [Hz]; ``"en1990"`` applies the code rule
        f ≤ max(30 Hz, 1.5 f₁, f₃) of EN 1990 A2.4.4.2.1(5) (:func:`en1991_max_frequency_hz`;
        the former spelling ``"en1991"`` is accepted with a DeprecationWarning). Give exactly one.
    damping : modal damping ratio ζ [-], a scalar for every mode or one value per mode;
        stored in ``ModeData.damping`` (None: not given).

    Returns
    -------
    ModeData with ``frequencies_hz`` ascending, shapes ``uz`` [m], ``rx``, ``ry`` [rad] per unit
    modal coordinate (ψᵀMψ = 1), node sets ``deck_axis``, the rail lines and the user points.
    """
    if (n_modes is None) == (max_frequency_hz is None):
        raise InputError("give exactly one of n_modes or max_frequency_hz", field="n_modes")
    if n_modes is not None and (isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer))
                                or n_modes < 1):
        raise InputError(f"must be an integer >= 1, got {n_modes!r}", field="n_modes")
    from .._threads import small_problem_threads
    from ..codes import cutoff_name

    max_frequency_hz = cutoff_name(max_frequency_hz, "max_frequency_hz")  # type: ignore[assignment]
    with small_problem_threads():
        return _solve_modes(model, n_modes, max_frequency_hz, damping)


def _solve_modes(model: BeamModel, n_modes: int | None, max_frequency_hz: float | str | None,
                 damping: float | Sequence[float] | None) -> ModeData:
    t0 = time.perf_counter()
    asm = model.assemble()
    if max_frequency_hz == "en1990":
        lam3, _ = solve_eigenproblem(asm, n_modes=min(3, asm.free.size - 1))
        max_frequency_hz = en1991_max_frequency_hz(np.sqrt(lam3) / (2 * np.pi))
    if max_frequency_hz is not None:
        if isinstance(max_frequency_hz, str) or not np.isfinite(max_frequency_hz) or max_frequency_hz <= 0:
            raise InputError(f"must be a positive number or 'en1990', got {max_frequency_hz!r}",
                             field="max_frequency_hz")
        omega2, vectors = solve_eigenproblem(asm, max_omega2=(2 * np.pi * float(max_frequency_hz)) ** 2)
        if omega2.size == 0:
            raise InputError(f"no mode below {max_frequency_hz} Hz", field="max_frequency_hz")
    else:
        assert n_modes is not None  # exactly one of the two is given (checked above)
        omega2, vectors = solve_eigenproblem(asm, n_modes=int(n_modes))

    layout = build_layout(model, asm.mesh)
    shapes = {c: v.T for c, v in layout.displacements(vectors).items()}  # (m, n) each
    signs = fix_signs(shapes["uz"], shapes["rx"])
    shapes = {c: v * signs[:, None] for c, v in shapes.items()}

    modes = ModeData(
        node_ids=layout.node_ids,
        coords=layout.coords,
        frequencies_hz=np.sqrt(omega2) / (2 * np.pi),
        shapes=shapes,
        sets=layout.sets,
        damping=_damping_array(damping, omega2.size),
        source=(f"tbi.fe beam model '{model.name}': {len(model.spans)} span(s), "
                f"{asm.mesh.elements.shape[0]} Hermite/linear elements, scipy eigsh shift-invert; SI"),
    )
    modes.validate()
    logger.debug("solved %d modes of %d free DOFs in %.3f s", modes.n_modes, asm.free.size,
                 time.perf_counter() - t0)
    return modes
