"""Loop's child topology: every triangle split into four, in closed form from the parent level
(OpenSubdiv's Vtr::TriRefinement).  Topology alone: no sharpness, no weights.  Every face must be a
triangle.

Numbering of the child level:
    vertices   [vertex points (V)] [edge points (E)]
    edges      2e, 2e+1: the halves of parent edge e (at edges[e, 0], then at edges[e, 1]);
               2E + c: the inner edge of parent corner c, from the edge point of its outgoing edge
               to that of its incoming edge
    faces      4f + k, k = 0, 1, 2: the corner triangle of corner 3f + k, (v', m_out, m_in);
               4f + 3: the middle triangle (m_0, m_1, m_2), m_k the edge point of corner 3f+k's
               outgoing edge; all keep the parent's orientation
    corners    3 per child face in face order, so child corner j lies in parent face j // 12

The child's sharpness (``child_tags``): the halves of e inherit e's decayed sharpness, the inner
edges and the edge points are smooth, the four child triangles of a hole are holes.
"""

from __future__ import annotations

import numpy as np

from ..indexing import offsets_from_sizes
from .rules import F32
from .topology import Level, Refinement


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


def child_topology(lvl: Level) -> Level:
    """The child level's topology in closed form (no sharpness: all zero); see the module docstring.
    Its rings come with it in closed form (``TriangleRefinement``), made when used."""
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
    return Level(V + E, child_fo, child_fv, child_edges, child_ce, child_ec, np.zeros(ne2, F32),
                 np.zeros(V + E, F32), np.zeros(4 * F, bool), TriangleRefinement(lvl))


class TriangleRefinement(Refinement):
    """The closed forms of a Loop child's derived arrays from its parent (``parent``): every child
    face is a triangle (face sizes, corner faces and neighbours in closed form) and its rings."""

    face_size = 3
    closed_forms = ("ring",)

    def ring(self, child: Level):
        return child_ring(self.parent)


def child_ring(lvl: Level):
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


def child_tags(lvl: Level, half_s: np.ndarray, child_vs: np.ndarray):
    """The child's (edge sharpness, vertex sharpness, face holes) in its numbering, from the decayed
    sharpness of the parent's edge halves (2E,) and vertices (V,) (viewer.subdiv.masks.child_sharpness)."""
    E, C = lvl.num_edges, lvl.num_corners
    return (np.concatenate([half_s, np.zeros(C, F32)]).astype(F32),
            np.concatenate([child_vs, np.zeros(E, F32)]).astype(F32), np.repeat(lvl.face_holes, 4))


def level_counts(mesh_counts: tuple[int, int, int, int], level: int) -> tuple[int, int, int]:
    """(V, F, E) after `level` Loop steps from (V0, F0, E0, C0), in closed form:
    V' = V + E,  F' = 4F,  E' = 2E + 3F."""
    v, f, e, _ = mesh_counts
    for _ in range(level):
        v, f, e = v + e, 4 * f, 2 * e + 3 * f
    return v, f, e
