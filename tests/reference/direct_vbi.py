"""Direct train–bridge integration on every finite-element DOF: the test reference of the VBI engine.

The bridge is the full FE model of :mod:`tbi.fe` (``model.assemble()``: K and M of the Hermite
bending and linear torsion elements, fixed DOFs removed); the train is the multibody model of
seed 002 Eq. 5 with its wheelsets kept as unknowns. The two are tied by one position-level
constraint per wheelset DOF at the end of every step,

    x_w,k(t) = T [z_deck(x_k(t), y_right); z_deck(x_k(t), y_left)] + T [r_right(x_k); r_left(x_k)],

with ``z_deck(x, y) = w(x) + y θx(x)``, w interpolated by the element's own cubic Hermite shape
functions and θx by its linear ones, and T = [[1/2, 1/2], [−1/(2b), 1/(2b)]] (seed 002 Eq. 6). The
constraint is imposed with Lagrange multipliers λ inside Newmark average acceleration on the
whole system, so the wheelset velocities and accelerations (the convective terms v w′, v² w″
included) come out of the Newmark relations of the constrained positions: no contact-point
velocity or acceleration formula is written anywhere. The contact force on wheelset k (its
(F_z, M_x), compression positive) is −λ_k.

Nothing of tbi's modal VBI engine is used: no modes in the response (the eigenvectors only build
the damping matrix, below), none of its rail-line interpolation, coupling or stepping code. From
tbi come the FE matrices (``tbi.fe``) and the train's matrices (``VbiTrain.matrices()``, the
closed form of seed 002 Appendix 2 as corrected in docs/vbi-matrices.md, which
``vehicle_closed_form_vs_generic.rs`` checks against an independent energy-method assembly to
1e-10).

Damping of the bridge: ``C = M Ψ diag(2 ζ ω) Ψᵀ M`` over all FE modes (Ψ M-orthonormal, from a
dense eigensolve of the free K, M), i.e. exactly the modal damping ratio ζ of tbi on every mode
tbi uses, and the same ζ on the modes it leaves out.

Validated is the vertical path (bending, wheelset bounce, F_z): tracks on the beam axis, where
bending and torsion do not couple. The roll path (wheelset roll tied to the deck's torsion θx
through the linear torsion shape functions, M_x, the split between the two wheels) is not: under
the rigid contact the roll moment grew without bound on finer meshes (HSLM-A4 at 378 km/h on a cross-level profile: |M_x| of the
first wheelset 2.7 kN·m with 0.48 m elements, 2e5 with 0.24 m, 4e20 with 0.12 m at dt = 0.25 ms;
F_z unaffected, to 5e-4; a C¹ interpolation of θx diverged too, the cause is not found). So an
eccentric track (which couples the two) is refused, and the
wheel forces per rail and ``contact[..., 1]`` are not to be trusted when the rails differ.

Linear algebra: the constant parts S_b = a₀M + (1+α)(K + a₁C) (bridge) and S_t (train) are factorised
once (dense inverses: ~150 and ~220 DOFs, smaller than any sparse overhead); per step only the
p × p Schur complement of the constraint rows is formed and solved, the rows of the wheelsets on
the deck (6 non-zeros each) being the low-rank, moving part.

The integrator is Newmark's family in the HHT-α form (Hilber, Hughes, Taylor 1977) with the
constraint at t_{n+1} and the constraint forces weighted like the other internal forces (the
"HHT-I3" scheme, Negrut, Rampalli, Ottarsson, Sajdak, J. Comput. Nonlinear Dynam. 2 (2007)
73–85): M a_{n+1} + (1+α)(C v + K y + Bᵀλ − F)_{n+1} − α(…)_n = 0, γ = 1/2 − α,
β = (1 − α)²/4. α = 0 is average acceleration; but the trapezoidal rule on an index-3
constraint is weakly unstable (a velocity error of a constrained DOF alternates in sign and
drives its acceleration linearly, Cardona & Géradin 1989), and every wheelset that rolls onto
the deflected deck (a slope kink at the bearing) triggers it: it diverged within 0.5 s here.
The default α = −0.05 damps that mode by 0.905 per step and adds an algorithmic damping ratio
of 1.5e-7 at ωΔt = 0.03 (20 Hz at 0.25 ms) and a period error 1.14 × the trapezoidal one
(second order): nothing of the physics is changed at the accuracy the tests ask for.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg as la

from tbi.fe import BeamModel

#: DOF offsets of a beam node in tbi.fe (w, θx, θy; dw/dx = −θy).
_W, _TX, _TY = 0, 1, 2

RailProfile = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""Rail irregularity: x [m] -> (z_right, z_left) [m], vectorised."""


@dataclass(frozen=True)
class TrainMatrices:
    """A multibody train in the form of seed 002 Eq. 5, wheelsets as DOFs 2k (z), 2k+1 (θx) of x_w.

    Attributes: M, C, K (n × n, x = [x_v; x_w]), P (n,) gravity [N], n_v, axle_distances (n_w,)
    behind the front reference [m].
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    P: np.ndarray
    n_v: int
    axle_distances: np.ndarray

    @classmethod
    def from_vbi_train(cls, train) -> "TrainMatrices":
        m = train.matrices()
        n_v = m["mass_v"].shape[0]
        n_w = m["mass_w"].shape[0]

        def block(vv, vw, ww):
            return np.block([[vv, vw], [vw.T, ww]])

        zero = np.zeros((n_v, n_w))
        return cls(M=block(m["mass_v"], zero, m["mass_w"]),
                   C=block(m["damping_v"], m["damping_vw"], m["damping_w"]),
                   K=block(m["stiffness_v"], m["stiffness_vw"], m["stiffness_w"]),
                   P=np.concatenate([m["gravity_v"], m["gravity_w"]]), n_v=n_v,
                   axle_distances=np.asarray(train.axle_distances_m, float))

    @property
    def n_wheelsets(self) -> int:
        return self.axle_distances.size


@dataclass
class DirectVbiResult:
    """Histories of a direct passage, sampled every ``dt`` from t = 0.

    Attributes
    ----------
    t : (nt,) [s]; node_x : (N,) beam-node positions [m];
    displacement, velocity, acceleration : (nt, N) vertical w of every beam node [m, m/s, m/s²]
        (the Newmark values of the step);
    contact : (nt, n_w, 2) −λ: (F_z [N], M_x [N·m]) of every wheelset, compression positive;
    wheel_forces : (nt, n_w, 2) per wheel (right, left) [N];
    static_wheel_loads : (n_w, 2) the wheel forces of the static state on rigid level rails [N];
    wheel_x : (nt, n_w) wheelset positions [m]; vehicle : (nt, n_t) train DOFs, if recorded;
    deck_state : (displacement, acceleration) of every free deck DOF, (nt, n) each, if recorded
        (for :meth:`deck_response` between nodes and off the axis).
    """

    t: np.ndarray
    node_x: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    contact: np.ndarray
    wheel_forces: np.ndarray
    static_wheel_loads: np.ndarray
    wheel_x: np.ndarray
    vehicle: np.ndarray | None
    deck_state: tuple[np.ndarray, np.ndarray] | None = None
    deck: "_Deck | None" = None

    def deck_response(self, x: float, y: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(uz, üz) histories of the deck point (x, y): w + y θx through the element's shape
        functions (a sensor anywhere). Needs ``record_deck=True``."""
        if self.deck_state is None or self.deck is None:
            raise ValueError("deck_response needs simulate_direct(..., record_deck=True)")
        idx, coef = self.deck.rows(np.array([float(x)]), float(y))
        u, a = self.deck_state
        return u[:, idx[0]] @ coef[0], a[:, idx[0]] @ coef[0]

    def node(self, x: float) -> int:
        hits = np.flatnonzero(np.abs(self.node_x - x) < 1e-9 * max(1.0, abs(x)))
        if hits.size != 1:
            raise ValueError(f"no single beam node at x = {x} m")
        return int(hits[0])


def modal_damping_matrix(K: np.ndarray, M: np.ndarray, zeta: float) -> np.ndarray:
    """``C = M Ψ diag(2ζω) Ψᵀ M`` over every eigenpair of (K, M): modal damping ζ on all modes."""
    w2, psi = la.eigh(K, M)
    omega = np.sqrt(np.maximum(w2, 0.0))
    mp = M @ psi
    return (mp * (2.0 * zeta * omega)) @ mp.T


class _Deck:
    """Element geometry of the FE deck and the contact rows of wheelsets on it (free DOFs)."""

    def __init__(self, model: BeamModel):
        asm = model.assemble()
        mesh = asm.mesh
        if np.any(np.diff(mesh.x) <= 0):
            raise ValueError("direct reference: deck joints (two nodes at one x) are not supported")
        free = asm.free
        self.free_index = -np.ones(asm.n_dofs, int)
        self.free_index[free] = np.arange(free.size)
        K = asm.K.toarray()[np.ix_(free, free)]
        M = asm.M.toarray()[np.ix_(free, free)]
        self.K, self.M, self.n = K, M, free.size
        self.node_x = mesh.x.copy()
        order = np.argsort(mesh.x[mesh.elements[:, 0]])
        el = mesh.elements[order]
        self.x0 = mesh.x[el[:, 0]]
        self.x1 = mesh.x[el[:, 1]]
        i, j = el[:, 0], el[:, 1]
        full_b = np.stack([3 * i + _W, 3 * i + _TY, 3 * j + _W, 3 * j + _TY], axis=1)
        full_t = np.stack([3 * i + _TX, 3 * j + _TX], axis=1)
        self.dofs_b = self.free_index[full_b]          # −1 where fixed
        self.dofs_t = self.free_index[full_t]
        self.w_of_node = self.free_index[3 * np.arange(mesh.n_nodes) + _W]   # −1 at rigid bearings
        self.start, self.end = float(mesh.x[0]), float(mesh.x[-1])

    def rows(self, x: np.ndarray, eccentricity: float) -> tuple[np.ndarray, np.ndarray]:
        """(2·len(x), 6) free DOF indices and coefficients: the z row (w + e θx) and the θx row of
        the deck at each x (inside the deck). Fixed DOFs get index 0 and coefficient 0."""
        e = np.clip(np.searchsorted(self.x0, x, side="right") - 1, 0, self.x0.size - 1)
        h = self.x1[e] - self.x0[e]
        s = (x - self.x0[e]) / h
        # Cubic Hermite in (w1, w1', w2, w2'); θy = −w' flips the slope terms.
        nb = np.stack([1 - 3 * s**2 + 2 * s**3, -h * (s - 2 * s**2 + s**3),
                       3 * s**2 - 2 * s**3, -h * (-s**2 + s**3)], axis=1)
        nt = np.stack([1 - s, s], axis=1)
        n = x.size
        idx = np.zeros((2 * n, 6), int)
        coef = np.zeros((2 * n, 6))
        idx[0::2, :4], coef[0::2, :4] = self.dofs_b[e], nb
        idx[0::2, 4:], coef[0::2, 4:] = self.dofs_t[e], eccentricity * nt
        idx[1::2, 4:], coef[1::2, 4:] = self.dofs_t[e], nt
        fixed = idx < 0
        idx[fixed], coef[fixed] = 0, 0.0
        return idx, coef


def simulate_direct(model: BeamModel, train: TrainMatrices, speed: float, *, dt: float, t_end: float,
                    x_start: float = 0.0, zeta: float = 0.01, half_gauge: float = 0.7175,
                    eccentricity: float = 0.0, irregularity: RailProfile | None = None,
                    damping_matrix: np.ndarray | None = None, record_vehicle: bool = False, record_deck: bool = False,
                    alpha: float = -0.05, basis: np.ndarray | None = None,
                    deceleration: float = 0.0) -> DirectVbiResult:
    """One passage, first axle at ``x_start`` (≤ the deck start) at t = 0, ``speed`` [m/s] at t = 0,
    constant unless ``deceleration`` [m/s²] > 0 (braking: x = x_start + v t − d t²/2 until the train
    stops, then at rest; the exact kinematics then include the v̇ terms by construction too).

    The train starts in static equilibrium on rigid track (with the irregularity), its bodies at
    rest and its wheelsets moving with the rails (ẋ_w = v r′, ẍ_w = v² r″ at t = 0 only); the deck
    starts at rest and undeformed. ``damping_matrix`` (free DOFs) replaces the modal damping.

    ``basis`` (free DOFs × m, M-orthonormal eigenvectors) is for one check only: the same
    integration with the deck reduced to those modes (u = Ψ q), i.e. what a modal engine with
    exact kinematics computes; None (the reference) keeps every FE DOF.
    """
    if eccentricity != 0.0:
        raise ValueError("direct reference: eccentric tracks are not supported (the roll/torsion path is "
                         "not validated, see the module docstring)")
    deck = _Deck(model)
    if x_start > deck.start:
        raise ValueError("direct reference: x_start must not put an axle on the deck at t = 0")
    Kb, Mb = deck.K, deck.M
    Cb = modal_damping_matrix(Kb, Mb, zeta) if damping_matrix is None else np.asarray(damping_matrix)
    if basis is not None:
        Kb, Mb, Cb = (basis.T @ A @ basis for A in (Kb, Mb, Cb))
    n_b = Kb.shape[0]
    Kt, Mt, Ct, Pt = train.K, train.M, train.C, train.P
    n_t, n_v, n_ws = Kt.shape[0], train.n_v, train.n_wheelsets
    p = 2 * n_ws
    wsl = slice(n_v, n_t)
    b = half_gauge
    rel = train.axle_distances - train.axle_distances[0]

    def rails(x: np.ndarray) -> np.ndarray:
        """(n, 2) generalized rail position T [r_right; r_left] at x."""
        if irregularity is None:
            return np.zeros((x.size, 2))
        zr, zl = irregularity(x)
        return np.stack([0.5 * (zr + zl), (zl - zr) / (2 * b)], axis=1)

    gamma, beta = 0.5 - alpha, 0.25 * (1.0 - alpha) ** 2
    a0 = 1 / (beta * dt**2)
    a1 = gamma / (beta * dt)
    a2 = 1 / (beta * dt)
    a3 = 1 / (2 * beta) - 1
    a4 = gamma / beta - 1
    a5 = dt * (gamma / (2 * beta) - 1)
    w1 = 1.0 + alpha
    Sb_inv = la.inv(a0 * Mb + w1 * (Kb + a1 * Cb))
    Sb_inv = 0.5 * (Sb_inv + Sb_inv.T)
    St_inv = la.inv(a0 * Mt + w1 * (Kt + a1 * Ct))
    G_ww = St_inv[wsl, wsl]
    St_w = St_inv[:, wsl]
    # History operators: S⁻¹ times the right-hand side's terms in (y_n, v_n, a_n), stacked.
    hist_b = Sb_inv @ np.hstack([a0 * Mb + w1 * a1 * Cb + alpha * Kb, a2 * Mb + (w1 * a4 + alpha) * Cb,
                                 a3 * Mb + w1 * a5 * Cb])
    hist_t = St_inv @ np.hstack([a0 * Mt + w1 * a1 * Ct + alpha * Kt, a2 * Mt + (w1 * a4 + alpha) * Ct,
                                 a3 * Mt + w1 * a5 * Ct])
    gravity_t = St_inv @ Pt

    # Initial state: static on rigid track, x_w = c(x_start); accelerations and λ from the
    # equations of motion with the constraint differentiated twice (bridge at rest, undeformed).
    x_k = x_start - rel
    c0 = rails(x_k).ravel()
    E = np.zeros((p, n_t))
    E[:, n_v:] = np.eye(p)
    kkt = np.block([[Kt, E.T], [E, np.zeros((p, p))]])
    yt = la.solve(kkt, np.concatenate([Pt, c0]))[:n_t]
    static_contact = -la.solve(kkt, np.concatenate([Pt, np.zeros(p)]))[n_t:].reshape(n_ws, 2)
    vt = np.zeros(n_t)
    eps = 1e-4
    if irregularity is not None:
        cp = (rails(x_k + eps) - rails(x_k - eps)).ravel() / (2 * eps)
        cpp = (rails(x_k + eps) - 2 * rails(x_k) + rails(x_k - eps)).ravel() / eps**2
    else:
        cp = cpp = np.zeros(p)
    vt[n_v:] = speed * cp
    if deceleration < 0:
        raise ValueError("deceleration must be >= 0 (braking)")
    t_stop = np.inf if deceleration == 0 else speed / deceleration

    def travelled(t: float) -> float:
        s = min(t, t_stop)
        return speed * s - 0.5 * deceleration * s * s
    mkkt = np.block([[Mt, E.T], [E, np.zeros((p, p))]])
    sol = la.solve(mkkt, np.concatenate([Pt - Kt @ yt - Ct @ vt, speed**2 * cpp - deceleration * cp]))
    at, lam0 = sol[:n_t], sol[n_t:]
    yb, vb, ab = np.zeros(n_b), np.zeros(n_b), np.zeros(n_b)
    lam_prev, X_prev, rows_prev = lam0, None, None

    nt = int(round(t_end / dt)) + 1
    n_nodes = deck.node_x.size
    wn = deck.w_of_node
    has_w = wn >= 0
    w_dofs = wn[has_w]
    w_rows = None if basis is None else basis[w_dofs]

    def nodal(v: np.ndarray) -> np.ndarray:
        return v[w_dofs] if w_rows is None else w_rows @ v

    disp = np.zeros((nt, n_nodes))
    vel = np.zeros((nt, n_nodes))
    acc = np.zeros((nt, n_nodes))
    lam = np.zeros((nt, p))
    lam[0] = lam0
    xs = np.zeros((nt, n_ws))
    xs[0] = x_k
    veh = np.zeros((nt, n_t)) if record_vehicle else None
    if veh is not None:
        veh[0] = yt
    if record_deck and basis is not None:
        raise ValueError("record_deck needs the full deck (basis=None)")
    deck_u = np.zeros((nt, n_b)) if record_deck else None
    deck_a = np.zeros((nt, n_b)) if record_deck else None

    for n in range(1, nt):
        t = n * dt
        x_k = x_start + travelled(t) - rel
        xs[n] = x_k
        # HHT-α: M a_{n+1} + (1+α) f_{n+1} − α f_n = 0, f = C v + K y + Bᵀλ − F; the previous
        # constraint force B_nᵀλ_n enters as −α S⁻¹ B_nᵀ λ_n (X_prev = S_b⁻¹ N_nᵀ on the deck).
        ub = hist_b @ np.concatenate([yb, vb, ab])
        ut = gravity_t + hist_t @ np.concatenate([yt, vt, at]) + alpha * (St_w @ lam_prev)
        if rows_prev is not None:
            ub -= alpha * (X_prev @ lam_prev[rows_prev])
        res = ut[wsl] - rails(x_k).ravel()
        Z = G_ww.copy()
        on = np.flatnonzero((x_k >= deck.start) & (x_k <= deck.end))
        if on.size:
            idx, coef = deck.rows(x_k[on], eccentricity)
            rows = np.stack([2 * on, 2 * on + 1], axis=1).ravel()
            # X = S_b⁻¹ Nᵀ for the rows on the deck (6 non-zeros per row).
            if basis is None:
                X = np.einsum("nrj,rj->nr", Sb_inv[:, idx], coef)
                NX = np.einsum("rj,rjc->rc", coef, X[idx])
                res[rows] -= np.einsum("rj,rj->r", coef, ub[idx])
            else:
                Nq = np.einsum("rj,rjm->rm", coef, basis[idx])
                X = Sb_inv @ Nq.T
                NX = Nq @ X
                res[rows] -= Nq @ ub
            Z[np.ix_(rows, rows)] += NX
            mu = np.linalg.solve(Z, res)      # μ = (1+α) λ
            ub = ub + X @ mu[rows]
            X_prev, rows_prev = X, rows
        else:
            mu = np.linalg.solve(Z, res)
            X_prev = rows_prev = None
        ut = ut - St_w @ mu
        lam_n = mu / w1
        lam_prev = lam_n
        ab_new = a0 * (ub - yb) - a2 * vb - a3 * ab
        vb = vb + dt * ((1 - gamma) * ab + gamma * ab_new)
        at_new = a0 * (ut - yt) - a2 * vt - a3 * at
        vt = vt + dt * ((1 - gamma) * at + gamma * at_new)
        yb, ab, yt, at = ub, ab_new, ut, at_new
        disp[n, has_w] = nodal(yb)
        vel[n, has_w] = nodal(vb)
        acc[n, has_w] = nodal(ab)
        lam[n] = lam_n
        if veh is not None:
            veh[n] = yt
        if deck_u is not None and deck_a is not None:
            deck_u[n], deck_a[n] = yb, ab

    contact = -lam.reshape(nt, n_ws, 2)
    return DirectVbiResult(t=np.arange(nt) * dt, node_x=deck.node_x, displacement=disp, velocity=vel,
                           acceleration=acc, contact=contact, wheel_forces=_wheel_forces(contact, b),
                           static_wheel_loads=_wheel_forces(static_contact[None], b)[0], wheel_x=xs,
                           vehicle=veh, deck_state=None if deck_u is None or deck_a is None else (deck_u, deck_a),
                           deck=deck)


def _wheel_forces(contact: np.ndarray, half_gauge: float) -> np.ndarray:
    """(…, 2) (F_z, M_x) -> (…, 2) (right, left) wheel forces, f = Tᵀ [F_z; M_x]."""
    fz, mx = contact[..., 0], contact[..., 1]
    return np.stack([0.5 * fz - mx / (2 * half_gauge), 0.5 * fz + mx / (2 * half_gauge)], axis=-1)


def static_direct(model: BeamModel, train: TrainMatrices, x_front: float, *, half_gauge: float = 0.7175,
                  eccentricity: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The parked train, first axle at ``x_front``, on the FE deck (smooth rails): the static
    constrained problem [[K, Bᵀ], [B, 0]] [y; λ] = [P; 0]. Returns (w at every beam node [m],
    (n_w, 2) contact (F_z, M_x) [N, N·m])."""
    deck = _Deck(model)
    n_b, n_t, n_v, n_ws = deck.n, train.K.shape[0], train.n_v, train.n_wheelsets
    p = 2 * n_ws
    x_k = x_front - (train.axle_distances - train.axle_distances[0])
    B = np.zeros((p, n_b + n_t))
    B[:, n_b + n_v:] = np.eye(p)
    on = np.flatnonzero((x_k >= deck.start) & (x_k <= deck.end))
    if on.size:
        idx, coef = deck.rows(x_k[on], eccentricity)
        rows = np.stack([2 * on, 2 * on + 1], axis=1).ravel()
        for r, i, c in zip(rows, idx, coef):
            np.add.at(B[r], i, -c)
    A = np.zeros((n_b + n_t, n_b + n_t))
    A[:n_b, :n_b] = deck.K
    A[n_b:, n_b:] = train.K
    kkt = np.block([[A, B.T], [B, np.zeros((p, p))]])
    sol = la.solve(kkt, np.concatenate([np.zeros(n_b), train.P, np.zeros(p)]))
    w = np.zeros(deck.node_x.size)
    has_w = deck.w_of_node >= 0
    w[has_w] = sol[deck.w_of_node[has_w]]
    return w, -sol[n_b + n_t:].reshape(n_ws, 2)
