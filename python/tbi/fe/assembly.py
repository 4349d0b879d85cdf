"""Assembly of the sparse stiffness and mass matrices of a :class:`~tbi.fe.model.BeamModel`.

DOF numbering: beam node ``i`` carries ``w`` (vertical displacement, m) at ``3i``, ``θx``
(torsion, rad) at ``3i + 1`` and ``θy`` (bending rotation, rad, dw/dx = −θy) at ``3i + 2``.

Supports: a rigid bearing fixes ``w``, a fork fixes ``θx``; elastic bearings add
``kz`` to ``K[w, w]`` and ``kt`` to ``K[θx, θx]`` instead. Fixed DOFs stay in the assembled
matrices (so that full-length mode vectors can be checked against them) and are removed by
:meth:`Assembly.free_matrices` before solving.

Point masses: a mass ``m₀`` at offset ``y`` with own inertia ``Ix`` moves with
``uz = w + y θx``, so it adds ``m₀ [[1, y], [y, y²]] + diag(0, Ix)`` on ``(w, θx)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from . import elements
from .mesh import Mesh, build_mesh

if TYPE_CHECKING:
    from .model import BeamModel

#: DOFs per beam node and their offsets.
DOFS_PER_NODE = 3
W, THETA_X, THETA_Y = 0, 1, 2


@dataclass(frozen=True)
class Assembly:
    """Assembled system of a beam model.

    Attributes
    ----------
    mesh : the mesh the matrices belong to.
    K : (n, n) sparse CSR stiffness [N/m, N, N·m/rad …], springs included, n = 3·n_nodes.
    M : (n, n) sparse CSR mass [kg, kg·m, kg·m² …], point masses included.
    fixed : (n,) bool, DOFs fixed by rigid bearings / fork supports.
    """

    mesh: Mesh
    K: sp.csr_array
    M: sp.csr_array
    fixed: np.ndarray

    @property
    def n_dofs(self) -> int:
        return int(self.fixed.shape[0])

    @property
    def free(self) -> np.ndarray:
        """(n_free,) int, indices of the unconstrained DOFs."""
        return np.flatnonzero(~self.fixed)

    def free_matrices(self) -> tuple[sp.csc_array, sp.csc_array]:
        """``(K_ff, M_ff)``: the matrices with fixed DOFs removed, CSC for factorisation."""
        f = self.free
        return self.K[f][:, f].tocsc(), self.M[f][:, f].tocsc()

    def expand(self, free_values: np.ndarray) -> np.ndarray:
        """Full-length vectors from free-DOF vectors: (n_free, …) -> (n, …), zeros at fixed DOFs."""
        full = np.zeros((self.n_dofs,) + free_values.shape[1:], dtype=free_values.dtype)
        full[self.free] = free_values
        return full


def _element_dofs(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """(E, 4) bending DOFs (w1, θy1, w2, θy2) and (E, 2) torsion DOFs (θx1, θx2)."""
    i, j = mesh.elements[:, 0], mesh.elements[:, 1]
    bend = np.stack([DOFS_PER_NODE * i + W, DOFS_PER_NODE * i + THETA_Y,
                     DOFS_PER_NODE * j + W, DOFS_PER_NODE * j + THETA_Y], axis=1)
    tors = np.stack([DOFS_PER_NODE * i + THETA_X, DOFS_PER_NODE * j + THETA_X], axis=1)
    return bend, tors


def _scatter(dofs: np.ndarray, blocks: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """COO triplets of element blocks (E, d, d) placed at (E, d) global DOFs."""
    d = dofs.shape[1]
    rows = np.repeat(dofs, d, axis=1).ravel()
    cols = np.tile(dofs, (1, d)).ravel()
    return rows, cols, blocks.ravel()


def assemble(model: BeamModel) -> Assembly:
    """Mesh ``model`` and assemble K and M.

    Element matrices: :mod:`tbi.fe.elements` (Hermite bending with consistent mass, linear
    torsion with consistent polar inertia); per span ``m + added_mass`` and
    ``Im + added_mass · added_radius²``.

    Parameters
    ----------
    model : BeamModel

    Returns
    -------
    Assembly
    """
    mesh = build_mesh(model)
    n = DOFS_PER_NODE * mesh.n_nodes
    h = mesh.element_length
    span = mesh.element_span
    EI = np.array([float(s.EI) for s in model.spans])[span]
    GJ = np.array([float(s.GJ) for s in model.spans])[span]
    m = np.array([s.total_mass for s in model.spans])[span]
    Im = np.array([s.total_Im for s in model.spans])[span]
    bend, tors = _element_dofs(mesh)

    k_parts = [_scatter(bend, elements.bending_stiffness(h, EI)),
               _scatter(tors, elements.torsion_stiffness(h, GJ))]
    m_parts = [_scatter(bend, elements.bending_mass(h, m)),
               _scatter(tors, elements.torsion_mass(h, Im))]

    fixed = np.zeros(n, bool)
    assert model.supports is not None  # a BeamModel holds a tuple after __post_init__
    for support, nodes in zip(model.supports, mesh.support_nodes):
        for node in nodes:
            for offset, stiffness in ((W, float(support.kz)), (THETA_X, float(support.kt))):
                dof = DOFS_PER_NODE * node + offset
                if np.isinf(stiffness):
                    fixed[dof] = True
                else:
                    k_parts.append((np.array([dof]), np.array([dof]), np.array([stiffness])))

    for pm in model.point_masses:
        node = mesh.node_at(float(pm.x))
        w, tx = DOFS_PER_NODE * node + W, DOFS_PER_NODE * node + THETA_X
        mass, y = float(pm.mass), float(pm.y)
        m_parts.append((np.array([w, w, tx, tx]), np.array([w, tx, w, tx]),
                        np.array([mass, mass * y, mass * y, mass * y * y + float(pm.Ix)])))

    def build(parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> sp.csr_array:
        rows, cols, vals = (np.concatenate(p) for p in zip(*parts))
        # COO -> CSR sums the duplicate entries, which is exactly the assembly sum.
        return sp.coo_array((vals, (rows, cols)), shape=(n, n)).tocsr()

    return Assembly(mesh=mesh, K=build(k_parts), M=build(m_parts), fixed=fixed)
