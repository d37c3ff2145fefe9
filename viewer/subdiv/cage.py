"""The control cage as drawn and picked: the level-0 edges in the subdivider's own edge order.

Row e of ``Cage.edges`` is edge e of level 0 (viewer.subdiv.topology.build_level0: the unique
vertex pairs (i, j), i < j, sorted), so an edge picked on screen maps straight back to the edge
whose sharpness the subdivider reads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..indexing import find_edges
from ..mesh.mesh import Mesh
from .topology import build_level0


@dataclass(frozen=True)
class Cage:
    edges: np.ndarray       # (E, 2) int64 vertex pairs, i < j, level-0 edge order
    sharpness: np.ndarray   # (E,) float32 crease sharpness as the mesh tags it (0: smooth)

    def __iter__(self):     # edges, sharpness = control_cage(mesh)
        return iter((self.edges, self.sharpness))


def control_cage(mesh: Mesh) -> Cage:
    """The cage of a control mesh with the tagged crease sharpness of every edge.

    Boundary edges keep the sharpness their tags give (0 draws them grey): the boundary rule makes
    them sharp anyway, and colouring every boundary red would hide the creases the user set.
    """
    lvl = build_level0(mesh.num_vertices, mesh.face_offsets, mesh.face_indices)
    sharpness = np.zeros(lvl.num_edges, np.float32)
    pos, found = find_edges(lvl.edges, mesh.crease_edges, mesh.num_vertices)
    np.maximum.at(sharpness, pos[found], np.asarray(mesh.crease_sharpness, np.float32)[found])
    return Cage(lvl.edges.astype(np.int64), sharpness)
