"""Output nodes of a beam model: deck axis, rail lines, user points, and their kinematics.

Every output node is rigidly attached to a beam node (same x, transverse offset y, z = 0):
``uz = w + y·θx``, ``rx = θx``, ``ry = θy`` (rigid-link kinematics u = u₀ + θ × r with
r = (0, y, 0)). The maps from the DOF vector to these components are sparse matrices, so
mode shapes and static deflections are produced by the same code.

Node ids (documented in docs/fe-model.md): with ``B`` = the smallest power of ten ≥ 1000
that exceeds the number of beam nodes,

* beam nodes (set ``deck_axis``): ``1 … N``;
* rail lines: set number ``k = 1, 2, …`` in the order track1 left, track1 right, track2
  left, …, ids ``k·B + i`` with ``i`` the id of the beam node at the same x (at a deck joint
  the left deck end's id; the rail line has one node there, see :func:`build_layout`);
* output points: ids ``(2·n_tracks + 1)·B + 1 …`` in the order given.

Set names: one track → ``rail_left``, ``rail_right``; several → ``track1_rail_left``,
``track1_rail_right``, ``track2_rail_left``, … (tracks numbered from 1 in model order).
The left rail is the one at larger y (``e + b₁``; +y is to the left looking towards +x).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from ..io.modedata import NodeSet
from .assembly import DOFS_PER_NODE, THETA_X, THETA_Y, W

if TYPE_CHECKING:
    from .mesh import Mesh
    from .model import BeamModel

#: Components produced for every output node, in ModeData order.
OUTPUT_COMPONENTS = ("uz", "rx", "ry")


@dataclass(frozen=True)
class OutputLayout:
    """Output nodes and the linear maps from the DOF vector to their displacements.

    Attributes
    ----------
    node_ids : (n,) int64, unique ids.
    coords : (n, 3) float, x, y, z [m].
    sets : name -> NodeSet.
    maps : component -> (n, n_dofs) sparse matrix, e.g. ``uz = maps["uz"] @ u``.
    """

    node_ids: np.ndarray
    coords: np.ndarray
    sets: dict[str, NodeSet]
    maps: dict[str, sp.csr_array]

    def displacements(self, u: np.ndarray) -> dict[str, np.ndarray]:
        """Components at the output nodes: (n_dofs, …) -> component -> (n, …)."""
        return {c: np.asarray(self.maps[c] @ u) for c in OUTPUT_COMPONENTS}


def rail_set_names(n_tracks: int) -> list[tuple[str, str]]:
    """``[(left, right), …]`` set names per track (see module docstring)."""
    if n_tracks == 1:
        return [("rail_left", "rail_right")]
    return [(f"track{t}_rail_left", f"track{t}_rail_right") for t in range(1, n_tracks + 1)]


def _same_x_groups(x: np.ndarray, tol: float) -> list[np.ndarray]:
    """Beam node indices grouped by position: pairs at deck joints, singletons elsewhere."""
    breaks = np.flatnonzero(np.diff(x) > tol) + 1
    return np.split(np.arange(x.shape[0]), breaks)


def build_layout(model: BeamModel, mesh: Mesh) -> OutputLayout:
    """Output nodes of ``model`` on ``mesh``.

    Rail lines need strictly increasing x (tbi-core interpolates them with cubic Hermite
    polynomials), so at a deck joint a rail line has one node whose values are the mean of
    the two deck ends; ``deck_axis`` keeps both ends.

    Returns
    -------
    OutputLayout
    """
    n_beam = mesh.n_nodes
    block = 10 ** max(3, len(str(n_beam)))
    # One row per output node; each row follows one beam node (or averages a joint pair).
    rows: list[int] = []
    host: list[int] = []
    weight: list[float] = []
    offset_y: list[float] = []
    row_x: list[float] = []
    row_y: list[float] = []
    ids: list[int] = []

    def add_node(node_id: int, hosts: np.ndarray, y: float) -> None:
        row = len(ids)
        ids.append(node_id)
        row_x.append(float(mesh.x[hosts[0]]))
        row_y.append(y)
        for h in hosts:
            rows.append(row)
            host.append(int(h))
            weight.append(1.0 / len(hosts))
            offset_y.append(y)

    sets: dict[str, NodeSet] = {}
    for i in range(n_beam):
        add_node(i + 1, np.array([i]), 0.0)
    sets["deck_axis"] = NodeSet("points", np.arange(1, n_beam + 1))

    groups = _same_x_groups(mesh.x, mesh.tolerance)
    for k_track, (track, names) in enumerate(zip(model.tracks, rail_set_names(len(model.tracks)))):
        for side, (name, y) in enumerate(zip(names, (track.y_left, track.y_right))):
            base_id = (2 * k_track + side + 1) * block
            rail_ids = []
            for g in groups:
                rail_ids.append(base_id + int(g[0]) + 1)
                add_node(rail_ids[-1], g, y)
            sets[name] = NodeSet("rail", np.asarray(rail_ids, np.int64))

    point_base = (2 * len(model.tracks) + 1) * block
    point_members: dict[str, list[int]] = {}
    for j, p in enumerate(model.output_points):
        add_node(point_base + j + 1, np.array([mesh.node_at(float(p.x))]), float(p.y))
        point_members.setdefault(p.name, []).append(point_base + j + 1)
    for name, members in point_members.items():
        sets[name] = NodeSet("points", np.asarray(members, np.int64))

    r = np.asarray(rows)
    base = DOFS_PER_NODE * np.asarray(host)
    wgt = np.asarray(weight)
    shape = (len(ids), DOFS_PER_NODE * n_beam)

    def one_map(cols: list[np.ndarray], vals: list[np.ndarray]) -> sp.csr_array:
        return sp.coo_array((np.concatenate(vals), (np.concatenate([r] * len(cols)), np.concatenate(cols))),
                            shape=shape).tocsr()

    maps = {
        "uz": one_map([base + W, base + THETA_X], [wgt, wgt * np.asarray(offset_y)]),
        "rx": one_map([base + THETA_X], [wgt]),
        "ry": one_map([base + THETA_Y], [wgt]),
    }
    coords = np.column_stack([row_x, row_y, np.zeros(len(ids))])
    return OutputLayout(node_ids=np.asarray(ids, np.int64), coords=coords, sets=sets, maps=maps)
