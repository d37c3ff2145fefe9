"""The entry points of one Catmull-Clark step with (semi-)sharp creases: the control level (level 0
from a mesh: topology, crease and corner sharpness, boundary handling, holes) and ``subdivide``
(a level -> its child and the vertex table), made of three rooms, one per OpenSubdiv layer:

    masks (Sdc)           viewer.subdiv.masks: the decay of the sharpness and the weights of the
                          rules (viewer.subdiv.rules) at every edge and vertex point
    child topology (Vtr)  viewer.subdiv.quad_children: the child quads in closed form, their
                          numbering and a QuadRefinement record of the closed forms it hands to Level
    table assembly (Far)  viewer.subdiv.assembly: the masks as the rows of the vertex table

Loop (viewer.subdiv.loop) is made of the same three rooms (triangle_children for the topology).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SemisharpError
from ..indexing import find_edges
from ..mesh.mesh import Mesh
from . import quad_children
from .assembly import QuadLayout, general_table, quad_table
from .masks import catmark_masks, child_sharpness, edge_mask_weights, is_quad_level, limit_rules, \
    vertex_mask_weights
from .quad_children import child_topology
from .rules import F32, INFINITE
from .tables import Table
from .topology import Level, TopologyError, build_level0

# the names other modules have read from here: the rooms' own (limit_rules: viewer.subdiv.limit)
__all__ = ["RefineOptions", "control_topology", "control_level", "subdivide", "child_topology",
           "child_sharpness", "edge_mask_weights", "vertex_mask_weights", "limit_rules"]
_QuadLayout = QuadLayout


@dataclass(frozen=True)
class RefineOptions:
    crease_method: str = "uniform"       # uniform | chaikin
    boundary: str = "edge-and-corner"    # edge-only | edge-and-corner | none
    smooth_triangles: str = "catmark"    # catmark | smooth
    scheme: str = "catmark"              # catmark | loop (viewer.subdiv.hierarchy.scheme_steps)


def control_topology(mesh: Mesh) -> Level:
    """Level 0's topology (no sharpness) from a control mesh; refuses what the subdivider does not
    take with an error naming the file and the face's line."""
    try:
        lvl = build_level0(mesh.num_vertices, mesh.face_offsets, mesh.face_indices)
        _ = lvl.ring  # refuses vertices whose faces form several fans
    except TopologyError as err:
        raise SemisharpError(err.message, mesh.source, mesh.face_line(err.face)) from None
    return lvl


def control_level(mesh: Mesh, opts: RefineOptions, topology: Level | None = None) -> Level:
    """Level 0 from a control mesh: topology (``topology`` when made before by control_topology for
    the same faces), crease and corner sharpness, boundary handling, holes."""
    lvl = control_topology(mesh) if topology is None else topology
    es = np.zeros(lvl.num_edges, F32)
    if len(mesh.crease_edges):
        pos, ok = find_edges(lvl.edges, mesh.crease_edges, mesh.num_vertices)
        if not ok.all():
            ce = np.sort(mesh.crease_edges, axis=1)
            i = int(np.nonzero(~ok)[0][0])
            raise SemisharpError(f"crease ({int(ce[i, 0])}, {int(ce[i, 1])}) is not an edge of the mesh", mesh.source)
        np.maximum.at(es, pos, np.asarray(mesh.crease_sharpness, F32))
    es = np.minimum(es, INFINITE)
    tagged = es.copy()
    es[lvl.edge_is_boundary] = INFINITE
    vs = np.maximum(np.asarray(mesh.vertex_sharpness, F32), F32(0))
    vs = np.minimum(vs, INFINITE)
    holes = np.zeros(lvl.num_faces, bool)
    if len(mesh.holes):
        holes[np.asarray(mesh.holes)] = True
    if opts.boundary == "none":
        # faces at a boundary vertex with a boundary edge that was not tagged infinitely sharp become holes
        soft = lvl.edge_is_boundary & (tagged < INFINITE)
        vmark = np.zeros(lvl.num_vertices, bool)
        vmark[lvl.edges[soft].ravel()] = True
        holes |= np.bincount(lvl.corner_face, weights=vmark[lvl.face_indices], minlength=lvl.num_faces) > 0
    if opts.boundary == "edge-and-corner":
        corner = (lvl.vertex_face_count == 1) & (lvl.vertex_edge_count == 2)
        vs[corner] = INFINITE
    return lvl.with_sharpness(es, vs, holes)



def subdivide(lvl: Level, opts: RefineOptions, topology: Level | None = None) -> tuple[Level, Table]:
    """One refinement step: the child level and the table (child vertices <- parent vertices).

    ``topology``: the child's topology from ``child_topology(lvl)`` made earlier (for the same
    parent topology), so that a sharpness edit does not rebuild it.
    """
    half_s, child_vs = child_sharpness(lvl, opts.crease_method)
    masks = catmark_masks(lvl, half_s, child_vs, opts.smooth_triangles == "smooth")
    table = quad_table(lvl, masks) if is_quad_level(lvl) else general_table(lvl, masks)
    topology = child_topology(lvl) if topology is None else topology
    return topology.with_sharpness(*quad_children.child_tags(lvl, half_s, child_vs)), table
