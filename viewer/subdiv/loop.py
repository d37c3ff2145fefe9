"""The entry points of one Loop step with (semi-)sharp creases (OpenSubdiv's Sdc Loop rules): the
control level and ``loop_subdivide``, made of the same three rooms as Catmull-Clark
(viewer.subdiv.refine).  Every face must be a triangle.

    masks (Sdc)           viewer.subdiv.masks.loop_masks: Loop's smooth edge mask, the crease,
                          corner and transition rules as for Catmull-Clark (viewer.subdiv.rules has
                          Loop's smooth vertex mask)
    child topology (Vtr)  viewer.subdiv.triangle_children: four child triangles per triangle, their
                          numbering and a TriangleRefinement record of the closed forms it hands to Level
    table assembly (Far)  viewer.subdiv.assembly.triangle_table

Sharpness decays as for Catmull-Clark (uniform or Chaikin, float32; ``masks.child_sharpness``);
boundary handling and holes are the control level's (``refine.control_level``).
"""

from __future__ import annotations

import numpy as np

from ..errors import SemisharpError
from ..mesh.mesh import Mesh
from . import triangle_children
from .assembly import triangle_bilinear_table, triangle_table
from .masks import child_sharpness, loop_masks
from .refine import RefineOptions, control_level, control_topology
from .rules import LOOP_SMOOTH_EDGE_OPPOSITE, LOOP_SMOOTH_EDGE_VERTEX, loop_smooth_vertex_weights
from .tables import Table
from .topology import Level
from .triangle_children import child_corner_parent_face, corner_triangle_corner, middle_corner

# the names other modules have read from here, from the rooms that own them
__all__ = ["SMOOTH_EDGE_VERTEX", "SMOOTH_EDGE_OPPOSITE", "smooth_vertex_weights", "check_triangles",
           "loop_control_topology", "loop_control_level", "loop_child_topology", "loop_child_ring",
           "loop_subdivide", "loop_bilinear_table", "loop_level_counts", "corner_triangle_corner",
           "middle_corner", "child_corner_parent_face"]
SMOOTH_EDGE_VERTEX = LOOP_SMOOTH_EDGE_VERTEX
SMOOTH_EDGE_OPPOSITE = LOOP_SMOOTH_EDGE_OPPOSITE
smooth_vertex_weights = loop_smooth_vertex_weights
loop_child_topology = triangle_children.child_topology
loop_child_ring = triangle_children.child_ring
loop_bilinear_table = triangle_bilinear_table
loop_level_counts = triangle_children.level_counts


def check_triangles(mesh: Mesh) -> None:
    """Refuse a mesh with a face that is not a triangle (Loop's rules are for triangles), naming the
    file and the line of the first such face."""
    sizes = np.diff(np.asarray(mesh.face_offsets))
    bad = np.nonzero(sizes != 3)[0]
    if bad.size:
        f = int(bad[0])
        raise SemisharpError(f"face {f + 1} has {int(sizes[f])} vertices; the Loop scheme (--scheme loop) "
                             "needs triangles only", mesh.source, mesh.face_line(f))


def loop_control_topology(mesh: Mesh) -> Level:
    """Level 0's topology for Loop: triangles only, then as for Catmull-Clark (manifold, oriented)."""
    check_triangles(mesh)
    return control_topology(mesh)


def loop_control_level(mesh: Mesh, opts: RefineOptions, topology: Level | None = None) -> Level:
    """Level 0 for Loop: creases, corners, boundary mode and holes as for Catmull-Clark."""
    return control_level(mesh, opts, loop_control_topology(mesh) if topology is None else topology)


def loop_subdivide(lvl: Level, opts: RefineOptions, topology: Level | None = None) -> tuple[Level, Table]:
    """One Loop step: the child level and the table (child vertices <- parent vertices).

    ``topology``: the child's topology from ``loop_child_topology(lvl)`` made earlier."""
    half_s, child_vs = child_sharpness(lvl, opts.crease_method)
    table = triangle_table(lvl, loop_masks(lvl, half_s, child_vs))
    topology = loop_child_topology(lvl) if topology is None else topology
    return topology.with_sharpness(*triangle_children.child_tags(lvl, half_s, child_vs)), table
