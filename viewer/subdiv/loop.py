"""One Loop step with (semi-)sharp creases (OpenSubdiv's Sdc Loop rules): child topology in closed
form plus the vertex table.  Every face must be a triangle.

Rules (weights of the masks; "opposite" vertices are the third vertices of an edge's triangles):

    smooth vertex     v' = (1 - n beta) v + beta sum(edge neighbours),  n = number of faces,
                      beta = 1/16 for n = 6, else (5/8 - (3/8 + 1/4 cos(2 pi / n))^2) / n  (Loop 1987)
    crease vertex     v' = 3/4 v + 1/8 (a + b)            a, b: the two sharp-edge neighbours
    corner vertex     v' = v
    smooth edge       e' = 3/8 (v0 + v1) + 1/8 (o0 + o1)  o0, o1: the opposite vertices
    sharp edge        e' = (v0 + v1) / 2
    semi-sharp        the transitions of viewer.subdiv.refine (edge_mask_weights,
                      vertex_mask_weights): the same for both schemes, as in OpenSubdiv

Sharpness decays as for Catmull-Clark (uniform or Chaikin, float32; ``refine.child_sharpness``);
boundary handling and holes are the control level's (``refine.control_level``).

Numbering of the child level:
    vertices   [vertex points (V)] [edge points (E)]
    edges      2e, 2e+1: the halves of parent edge e (at edges[e, 0], then at edges[e, 1]);
               2E + c: the inner edge of parent corner c, from the edge point of its outgoing edge
               to that of its incoming edge
    faces      4f + k, k = 0, 1, 2: the corner triangle of corner 3f + k, (v', m_out, m_in);
               4f + 3: the middle triangle (m_0, m_1, m_2), m_k the edge point of corner 3f+k's
               outgoing edge; all keep the parent's orientation
    corners    3 per child face in face order, so child corner j lies in parent face j // 12
"""

from __future__ import annotations

import numpy as np

from ..errors import SemisharpError
from ..indexing import offsets_from_sizes
from ..mesh.mesh import Mesh
from .refine import RefineOptions, child_sharpness, control_level, control_topology, edge_mask_weights, \
    ring_groups, vertex_mask_weights
from .rules import F32
from .tables import RowBlocks, Table, from_triplets
from .topology import Level

SMOOTH_EDGE_VERTEX = 0.375     # each end of a smooth edge
SMOOTH_EDGE_OPPOSITE = 0.125   # each opposite vertex


def smooth_vertex_weights(num_faces) -> tuple[np.ndarray, np.ndarray]:
    """(self, per edge neighbour) of Loop's smooth vertex mask for n faces (float64, as OpenSubdiv)."""
    n = np.maximum(np.asarray(num_faces, dtype=np.float64), 1.0)
    beta = 0.25 * np.cos(2.0 * np.pi / n) + 0.375
    ew = np.where(n == 6, 0.0625, (0.625 - beta * beta) / n)
    return np.where(n == 6, 0.625, 1.0 - ew * n), ew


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


def corner_triangle_corner(c: np.ndarray, j) -> np.ndarray:
    """The child corner j (0: at the vertex point, 1: at m_out, 2: at m_in) of parent corner c's
    corner triangle."""
    c = np.asarray(c)
    return 3 * (c + c // 3) + j           # 12 (c // 3) + 3 (c % 3) + j


def middle_corner(c: np.ndarray) -> np.ndarray:
    """The child corner of the middle triangle at the edge point of parent corner c's outgoing edge."""
    c = np.asarray(c)
    return 9 * (c // 3) + c + 9           # 12 (c // 3) + 9 + c % 3


def child_corner_parent_face(parent: Level, child: Level) -> np.ndarray:
    """(child corners,) the parent face that holds each child corner."""
    return child._c("parent_corner_face", lambda: np.repeat(np.arange(child.num_corners // 12, dtype=np.int64), 12))


def loop_child_topology(lvl: Level) -> Level:
    """The child level's topology in closed form (no sharpness: all zero); see the module docstring.
    Its rings are made on demand (``Level.ring``)."""
    if (lvl.face_sizes != 3).any():
        raise ValueError("Loop refinement needs a level of triangles")
    V, F, E, C = lvl.num_vertices, lvl.num_faces, lvl.num_edges, lvl.num_corners
    fv = lvl.face_indices
    corners = np.arange(C)
    nxt, prv = lvl.corner_next, lvl.corner_prev
    e_out = lvl.corner_edge
    e_in = e_out[prv]
    m_out, m_in = V + e_out, V + e_in
    fc = corners.reshape(F, 3)
    child_fv = np.empty((F, 4, 3), np.int64)
    child_fv[:, :3, 0] = fv.reshape(F, 3)
    child_fv[:, :3, 1] = m_out.reshape(F, 3)
    child_fv[:, :3, 2] = m_in.reshape(F, 3)
    child_fv[:, 3, :] = m_out[fc]
    child_fv = child_fv.reshape(-1)
    child_fo = np.arange(4 * F + 1, dtype=np.int64) * 3
    # edges
    e_ids = np.arange(E)
    half_edges = np.empty((2 * E, 2), np.int64)
    half_edges[0::2, 0] = lvl.edges[:, 0]
    half_edges[0::2, 1] = V + e_ids
    half_edges[1::2, 0] = V + e_ids
    half_edges[1::2, 1] = lvl.edges[:, 1]
    inner_edges = np.stack([m_out, m_in], axis=1)
    child_edges = np.concatenate([half_edges, inner_edges])
    # corner -> edge
    half_out = lvl.corner_end                       # the half of c's outgoing edge at c,
    half_in = lvl.corner_end[prv] ^ 1               # and of its incoming edge
    child_ce = np.empty((F, 4, 3), np.int64)
    child_ce[:, :3, 0] = half_out.reshape(F, 3)
    child_ce[:, :3, 1] = (2 * E + corners).reshape(F, 3)
    child_ce[:, :3, 2] = half_in.reshape(F, 3)
    child_ce[:, 3, :] = 2 * E + nxt[fc]          # middle corner k runs m_k -> m_{k+1}: inner edge of k+1
    child_ce = child_ce.reshape(-1)
    # corners starting each child edge: for a parent corner c starting edge e (slot k of
    # edge_corners), corner 0 of c's corner triangle starts the half at fv[c], and corner 2 of
    # next(c)'s starts the other half (both in the same face, so in slot k too); inner edge c is
    # started by corner 1 of c's corner triangle and by the middle corner of prev(c).
    ec = lvl.edge_corners
    child_ec = np.full((2 * E + C, 2), -1, np.int64)
    for k in (0, 1):
        c = ec[:, k]
        ok = c >= 0
        e_ok, c = e_ids[ok], c[ok]
        at_first = fv[c] == lvl.edges[e_ok, 0]
        child_ec[2 * e_ok + ~at_first, k] = corner_triangle_corner(c, 0)
        child_ec[2 * e_ok + at_first, k] = corner_triangle_corner(nxt[c], 2)
    child_ec[2 * E:, 0] = corner_triangle_corner(corners, 1)
    child_ec[2 * E:, 1] = middle_corner(prv)
    ne2 = 2 * E + C
    child = Level(V + E, child_fo, child_fv, child_edges, child_ce, child_ec, np.zeros(ne2, F32),
                  np.zeros(V + E, F32), np.zeros(4 * F, bool))
    child._cache["face_size"] = 3      # face sizes, corner faces and neighbours in closed form, when used
    child._cache["ring_closed"] = lambda: loop_child_ring(lvl)
    return child


def loop_child_ring(lvl: Level):
    """The child level's counter-clockwise corner rings (``Level.ring``: the same rings, starting at
    the same corners, as its generic search makes) in closed form from the parent's.

    vertex point of v:  the corner-triangle corners at v of the corners c of ring(v), same order;
    edge point of e:    with c, d the corners that start e, each face's three corners at the edge
                        point: A (c's corner triangle), M (the middle triangle), B (next(c)'s corner
                        triangle), in the cycle A, B_d, M_d, A_d, B, M, started at its smallest
                        corner; a boundary edge (c alone): B, M, A (B's edge is a half of e).
    """
    p_off, p_ring = lvl.ring
    V, E, C = lvl.num_vertices, lvl.num_edges, lvl.num_corners
    nxt = lvl.corner_next
    ec = lvl.edge_corners
    bnd = lvl.edge_is_boundary
    offsets = np.concatenate([p_off[:-1], C + offsets_from_sizes(np.where(bnd, 3, 6))])
    ring = np.empty(4 * C, np.int64)
    ring[:C] = corner_triangle_corner(p_ring, 0)

    def corners_at(c):
        """(A, M, B) at the edge point of c's outgoing edge, in c's face."""
        return corner_triangle_corner(c, 1), middle_corner(c), corner_triangle_corner(np.take(nxt, c), 2)

    inner = np.flatnonzero(~bnd)
    if inner.size:
        c, d = ec[inner, 0], ec[inner, 1]
        a_c, m_c, b_c = corners_at(c)
        a_d, m_d, b_d = corners_at(d)
        cycle = np.stack([a_c, b_d, m_d, a_d, b_c, m_c], axis=1)
        # the smallest corner: in the face of lower id, its A but where c is the face's last corner (B)
        first = np.where(c // 3 < d // 3, np.where(c % 3 < 2, 0, 4), np.where(d % 3 < 2, 3, 1))
        at = (first[:, None] + np.arange(6)) % 6
        rows = np.take_along_axis(cycle, at, axis=1)
        if inner.size == E:           # (no boundary: the edge points' rings follow one another)
            ring[C:] = rows.reshape(-1)
        else:
            ring[offsets[V + inner][:, None] + np.arange(6)] = rows
    outer = np.flatnonzero(bnd)
    if outer.size:
        a_c, m_c, b_c = corners_at(ec[outer, 0])      # (a boundary edge's one corner is its first)
        pos = offsets[V + outer][:, None] + np.arange(3)
        ring[pos] = np.stack([b_c, m_c, a_c], axis=1)
    return offsets, ring


def loop_subdivide(lvl: Level, opts: RefineOptions, topology: Level | None = None) -> tuple[Level, Table]:
    """One Loop step: the child level and the table (child vertices <- parent vertices).

    ``topology``: the child's topology from ``loop_child_topology(lvl)`` made earlier."""
    E, C = lvl.num_edges, lvl.num_corners
    half_s, child_vs = child_sharpness(lvl, opts.crease_method)
    vw, fw = edge_mask_weights(lvl, half_s, np.full(E, SMOOTH_EDGE_VERTEX), np.full(E, SMOOTH_EDGE_OPPOSITE))
    ws, wc, wk, crease_end = vertex_mask_weights(lvl, half_s, child_vs)
    table = _table(lvl, vw, fw, ws, wc, wk, crease_end)
    child_es = np.concatenate([half_s, np.zeros(C, F32)]).astype(F32)
    child_vs = np.concatenate([child_vs, np.zeros(E, F32)]).astype(F32)
    topology = loop_child_topology(lvl) if topology is None else topology
    child = topology.with_sharpness(child_es, child_vs, np.repeat(lvl.face_holes, 4))
    return child, table


class _TriLayout:
    """The topology part of a triangle level's vertex table, kept with the level's topology: the
    table's layout (every entry is there whatever the sharpness) and what the weights of each block
    read.  Blocks: edge points of boundary edges, then of interior edges; vertices in no face;
    vertex points grouped by ring size and boundary."""

    def __init__(self, lvl: Level):
        V, E = lvl.num_vertices, lvl.num_edges
        fv = lvl.face_indices
        out = RowBlocks(V + E, V)
        self.kinds = []

        def add(kind, rows, cols):
            if len(rows):
                out.add(rows, cols)
                self.kinds.append(kind)

        # edge points: the two ends, and the opposite vertex of each triangle
        ec = lvl.edge_corners
        a, b = lvl.edges[:, 0], lvl.edges[:, 1]
        inner = ec[:, 1] >= 0
        e = self.boundary = np.flatnonzero(~inner)
        add("boundary", V + e, np.stack([a[e], b[e]], axis=1))
        e = self.inner = np.flatnonzero(inner)
        c01 = np.take(ec, e, axis=0)
        cols = np.stack([a[e], b[e], fv[lvl.prev_corner(c01[:, 0])], fv[lvl.prev_corner(c01[:, 1])]], axis=1)
        add("inner", V + e, cols)
        # vertex points, grouped by ring size and boundary
        self.groups = []            # (v, k, crease_at: the edge end of each ring edge at v)
        for group in ring_groups(lvl):
            if group[1] == 0:
                add("lone", group[0], group[0][:, None])
                continue
            v, k, closed, corners, edges, nbr, crease_at = group
            add(("ring", len(self.groups)), v, np.concatenate([v[:, None], nbr], axis=1))
            self.groups.append((v, k, crease_at))
        self.layout = out.layout()


def _table(lvl: Level, vw, fw, ws, wc, wk, crease_end) -> Table:
    """The vertex table of a triangle level, each entry once, assembled without sorting (its layout
    kept with the level's topology: a sharpness edit makes only the weights)."""
    lay = lvl._c("tri_table_layout", lambda: _TriLayout(lvl))
    weights = []
    for kind in lay.kinds:
        if kind == "boundary":
            e = lay.boundary
            weights.append(np.stack([vw[e], vw[e]], axis=1))
        elif kind == "inner":
            e = lay.inner
            weights.append(np.stack([vw[e], vw[e], fw[e], fw[e]], axis=1))
        elif kind == "lone":
            weights.append(np.ones(1))
        else:
            v, k, crease_at = lay.groups[kind[1]]
            crease = np.take(crease_end, crease_at)
            s_self, s_edge = smooth_vertex_weights(k)
            w_s, w_c, w_k = ws[v][:, None], wc[v][:, None], wk[v][:, None]
            w_self = w_s * s_self + 0.75 * w_c + w_k
            w_edge = w_s * s_edge + np.where(crease, 0.125 * w_c, 0.0)
            weights.append(np.concatenate([w_self, w_edge], axis=1))
    return lay.layout.table(weights)


def loop_bilinear_table(parent: Level) -> Table:
    """Linear refinement of a triangle level in Loop's numbering: vertex points = v, edge points =
    midpoints (what ``ev-bilinear`` subdivides blend weights with)."""
    V, E = parent.num_vertices, parent.num_edges
    rows = np.concatenate([np.arange(V), V + np.repeat(np.arange(E), 2)])
    cols = np.concatenate([np.arange(V), parent.edges.ravel()])
    w = np.concatenate([np.ones(V), np.full(2 * E, 0.5)])
    return from_triplets(rows, cols, w, V + E, V)


def loop_level_counts(mesh_counts: tuple[int, int, int, int], level: int) -> tuple[int, int, int]:
    """(V, F, E) after `level` Loop steps from (V0, F0, E0, C0), in closed form:
    V' = V + E,  F' = 4F,  E' = 2E + 3F."""
    v, f, e, _ = mesh_counts
    for _ in range(level):
        v, f, e = v + e, 4 * f, 2 * e + 3 * f
    return v, f, e
