"""A beam FE model plus the few springs tbi.fe does not describe: coupling across deck joints.

Adjacent simply supported decks are rarely independent: continuous rails and ballast carry
moment across the joint. :class:`JointSpring` adds a rotational spring between the bending
rotations θy of the two deck ends at a joint (and optionally a vertical one between their
deflections). :class:`Structure` is hashable, so solved variants can be cached by value.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import InputError
from ..fe import BeamModel
from ..fe.assembly import DOFS_PER_NODE, THETA_Y, Assembly, W, assemble
from ..fe.modes import fix_signs, solve_eigenproblem
from ..fe.output import build_layout
from ..io.modedata import ModeData


@dataclass(frozen=True)
class JointSpring:
    """Springs between the two deck ends at a deck joint (``Support(continuous=False)``).

    Attributes
    ----------
    support : index of the joint support (1 … n_spans − 1).
    k_rot : rotational stiffness between the ends' θy [N·m/rad], >= 0; inf = continuous deck.
    k_vert : vertical stiffness between the ends' w [N/m], >= 0.
    """

    support: int
    k_rot: float = 0.0
    k_vert: float = 0.0

    def __post_init__(self) -> None:
        for name in ("k_rot", "k_vert"):
            v = float(getattr(self, name))
            if math.isnan(v) or v < 0:
                raise InputError(f"must be >= 0, got {v!r}", field=f"joint_spring.{name}")


@dataclass(frozen=True)
class Structure:
    """What a :class:`tbi.model.Model` solves: a BeamModel and joint springs."""

    beam: BeamModel
    joint_springs: tuple[JointSpring, ...] = ()

    def joints(self) -> list[int]:
        """Indices of the supports that are deck joints."""
        n, supports = len(self.beam.spans), self.beam.supports
        assert supports is not None  # a BeamModel holds a tuple after __post_init__
        return [i for i in range(1, n) if not supports[i].continuous]

    def assemble(self) -> Assembly:
        """Sparse K and M of the beam with the joint springs added (tbi.fe numbering)."""
        asm = self.beam.assemble()
        extra_rows, extra_cols, extra_vals = [], [], []
        for spring in self.joint_springs:
            if spring.support not in self.joints():
                raise InputError(f"support {spring.support} is not a deck joint (joints: {self.joints()})",
                                 field="joint_spring.support")
            a, b = asm.mesh.support_nodes[spring.support]
            for offset, k in ((THETA_Y, spring.k_rot), (W, spring.k_vert)):
                if k <= 0:
                    continue
                if math.isinf(k):
                    raise InputError("an infinite joint spring is a continuous deck: use Support(continuous=True)",
                                     field="joint_spring")
                da, db = DOFS_PER_NODE * a + offset, DOFS_PER_NODE * b + offset
                # ½ k (u_a − u_b)²  ->  k [[1, −1], [−1, 1]] on (u_a, u_b)
                extra_rows += [da, da, db, db]
                extra_cols += [da, db, da, db]
                extra_vals += [k, -k, -k, k]
        if not extra_vals:
            return asm
        n = asm.n_dofs
        dK = sp.coo_array((extra_vals, (extra_rows, extra_cols)), shape=(n, n)).tocsr()
        return Assembly(mesh=asm.mesh, K=(asm.K + dK).tocsr(), M=asm.M, fixed=asm.fixed)

    def solve(self, *, max_frequency_hz: float) -> ModeData:
        """Mass-normalised modes up to ``max_frequency_hz`` [Hz] (tbi.fe + the joint springs).

        No damping is stored: the :class:`~tbi.model.Model` gives it to the Bridge.
        """
        if not any(s.k_rot > 0 or s.k_vert > 0 for s in self.joint_springs):
            return self.beam.solve(max_frequency_hz=max_frequency_hz)
        asm = self.assemble()
        omega2, vectors = solve_eigenproblem(asm, max_omega2=(2 * np.pi * float(max_frequency_hz)) ** 2)
        if omega2.size == 0:
            raise InputError(f"no mode below {max_frequency_hz} Hz", field="max_frequency_hz")
        # The same post-processing as tbi.fe.modes.solve_modes: output nodes, reproducible signs.
        layout = build_layout(self.beam, asm.mesh)
        shapes = {c: v.T for c, v in layout.displacements(vectors).items()}
        signs = fix_signs(shapes["uz"], shapes["rx"])
        shapes = {c: v * signs[:, None] for c, v in shapes.items()}
        springs = ", ".join(f"joint {s.support}: k_rot={s.k_rot:.3g} N·m/rad, k_vert={s.k_vert:.3g} N/m"
                            for s in self.joint_springs)
        modes = ModeData(node_ids=layout.node_ids, coords=layout.coords, frequencies_hz=np.sqrt(omega2) / (2 * np.pi),
                         shapes=shapes, sets=layout.sets,
                         source=f"tbi.fe beam model '{self.beam.name}' + joint springs ({springs}); SI")
        modes.validate()
        return modes


#: Stiffness [N/m] of the elastic supports used to shape the Ritz attachment vectors.
_K_REF_SUPPORT = 1e10
#: Support stiffness [N/m] of the extra "soft bearing" modes in the Ritz basis.
_K_SOFT_SUPPORT = 3e8


def spring_signature(structure: Structure) -> tuple:
    """What a :class:`SpringFamily` must share: the beam without its support stiffnesses."""
    beam = structure.beam
    assert beam.supports is not None  # a BeamModel holds a tuple after __post_init__
    supports = tuple(dataclasses.replace(s, kz=math.inf) for s in beam.supports)
    return (dataclasses.replace(beam, supports=supports),)


class SpringFamily:
    """Modes of every variant of a structure that differs only in spring stiffnesses, by Rayleigh–Ritz.

    Variants: the vertical stiffness kz of each support and the joint springs. The Ritz basis is
    the base structure's ``n_basis`` lowest modes (rigid supports, no joint springs; about twice
    the number kept), plus one static *attachment* vector per spring location — the deflection under a
    unit load on that spring's DOFs (support w; θy_a − θy_b and w_a − w_b at each joint) with
    reference springs, plus the lowest ``n_basis/2`` modes with soft bearings (3e8 N/m), which span
    the bearing-dominated shapes. The spring changes are low-rank, K(k) = K₀ + Σ kᵢ bᵢbᵢᵀ, so every variant is a
    small generalised eigenproblem (≈ 30 DOFs, < 1 ms) instead of a sparse eigensolve. Measured
    error of the frequencies against the full solve on the reference viaduct: < 2e-5 (tests).
    Rigid supports (kz = inf) are exact constraints on the Ritz coordinates.
    """

    def __init__(self, base: Structure, max_frequency_hz: float, n_basis: int) -> None:
        beam = spring_signature(base)[0]
        self.signature = spring_signature(base)
        self.max_frequency_hz = float(max_frequency_hz)
        rigid = assemble(beam)
        elastic_beam = dataclasses.replace(
            beam, supports=tuple(dataclasses.replace(s, kz=_K_REF_SUPPORT) for s in beam.supports))
        asm = assemble(elastic_beam)
        self.mesh = asm.mesh
        self.layout = build_layout(beam, asm.mesh)
        self.free = asm.free
        n = asm.n_dofs
        # Spring directions in full DOF numbering.
        self.support_dofs = [[DOFS_PER_NODE * node + W for node in nodes] for nodes in asm.mesh.support_nodes]
        directions = [_unit(n, [d]) for dofs in self.support_dofs for d in dofs]
        joints = [i for i in range(1, len(beam.spans)) if not beam.supports[i].continuous]
        self.joints = joints
        for j in joints:
            a, b = asm.mesh.support_nodes[j]
            directions.append(_unit(n, [DOFS_PER_NODE * a + THETA_Y, DOFS_PER_NODE * b + THETA_Y], [1.0, -1.0]))
            directions.append(_unit(n, [DOFS_PER_NODE * a + W, DOFS_PER_NODE * b + W], [1.0, -1.0]))
        diag = np.zeros(n)
        diag[[d for dofs in self.support_dofs for d in dofs]] = _K_REF_SUPPORT
        k0 = (asm.K - sp.diags_array(diag)).tocsr()
        # Base modes: rigid supports, no joint springs (zeros at the fixed DOFs).
        _, vectors = solve_eigenproblem(rigid, n_modes=min(int(n_basis), rigid.free.size - 1))
        f = self.free
        k_ff = asm.K[f][:, f].tocsc()
        lu = spla.splu(k_ff)
        attach = np.column_stack([lu.solve(d[f]) for d in directions])
        # Modes with soft elastic supports span the bearing-dominated shapes the static vectors miss.
        soft = dataclasses.replace(beam, supports=tuple(dataclasses.replace(s, kz=_K_SOFT_SUPPORT)
                                                        for s in beam.supports))
        _, soft_vectors = solve_eigenproblem(assemble(soft), n_modes=min(int(n_basis) // 2, rigid.free.size - 1))
        attach = np.column_stack([attach, soft_vectors[f]])
        m_ff = asm.M[f][:, f]
        v = vectors[f]  # M-orthonormal already
        # Attachment vectors M-orthogonalised against the modes, scaled, then orthonormalised
        # among themselves (the raw ones are ~1e-10 of the modes: no Gram matrix of the mixture).
        attach = attach - v @ (v.T @ (m_ff @ attach))
        attach = attach / np.sqrt(np.einsum("ij,ij->j", attach, m_ff @ attach))
        gram = attach.T @ (m_ff @ attach)
        w, q = sla.eigh((gram + gram.T) / 2)
        keep = w > 1e-10 * w.max()
        phi = np.column_stack([v, attach @ (q[:, keep] / np.sqrt(w[keep]))])
        self.phi = phi
        k0_ff = k0[f][:, f]
        self.k0_r = phi.T @ (k0_ff @ phi)
        self.m_r = phi.T @ (m_ff @ phi)
        self.b = np.column_stack([d[f] for d in directions]).T @ phi  # (n_springs, n_basis)

    def accepts(self, structure: Structure) -> bool:
        return spring_signature(structure) == self.signature

    def solve(self, structure: Structure) -> ModeData:
        if not self.accepts(structure):
            raise ValueError("SpringFamily.solve: the structure differs in more than spring stiffnesses")
        k: list[float] = []
        rigid: list[bool] = []
        assert structure.beam.supports is not None  # a BeamModel holds a tuple after __post_init__
        for s, dofs in zip(structure.beam.supports, self.support_dofs):
            kz = float(s.kz)
            for _ in dofs:
                rigid.append(math.isinf(kz))
                k.append(0.0 if math.isinf(kz) else kz)
        by_joint = {js.support: js for js in structure.joint_springs}
        for j in self.joints:
            js = by_joint.get(j, JointSpring(j))
            k += [js.k_rot, js.k_vert]
            rigid += [False, False]
        k_all, rigid_all = np.asarray(k), np.asarray(rigid)
        kr = self.k0_r + (self.b.T * k_all) @ self.b
        mr = self.m_r
        # Rigid supports: exact constraints b·x = 0 on the Ritz coordinates (a penalty would ruin the
        # conditioning), i.e. the problem on the null space of those rows.
        basis = sla.null_space(self.b[rigid_all]) if rigid_all.any() else np.eye(kr.shape[0])
        kr = basis.T @ kr @ basis
        mr = basis.T @ mr @ basis
        lam, q = sla.eigh((kr + kr.T) / 2, (mr + mr.T) / 2)
        q = basis @ q
        keep = lam <= (2 * np.pi * self.max_frequency_hz) ** 2
        lam, q = lam[keep], q[:, keep]
        full = np.zeros((self.layout.maps["uz"].shape[1], lam.size))
        full[self.free] = self.phi @ q
        shapes = {c: v.T for c, v in self.layout.displacements(full).items()}
        signs = fix_signs(shapes["uz"], shapes["rx"])
        shapes = {c: v * signs[:, None] for c, v in shapes.items()}
        modes = ModeData(node_ids=self.layout.node_ids, coords=self.layout.coords,
                         frequencies_hz=np.sqrt(lam) / (2 * np.pi), shapes=shapes, sets=self.layout.sets,
                         source=f"tbi.fe beam model '{structure.beam.name}', spring variant by Rayleigh-Ritz "
                                f"({self.phi.shape[1]} basis vectors); SI")
        modes.validate()
        return modes


def _unit(n: int, dofs: list[int], values: list[float] | None = None) -> np.ndarray:
    v = np.zeros(n)
    v[dofs] = values if values is not None else 1.0
    return v
