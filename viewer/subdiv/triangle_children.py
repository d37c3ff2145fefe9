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

from ..indexing import item_windows, offsets_from_sizes, row_items
from .rules import F32
from .topology import Level, Refinement, split_edges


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
    Its derived arrays that follow from the parent's (rings, ring neighbours, counts) come with it as a
    ``TriangleRefinement`` record, made when used."""
    if (lvl.face_sizes != 3).any():
        raise ValueError("Loop refinement needs a level of triangles")
    V, F, E, C = lvl.num_vertices, lvl.num_faces, lvl.num_edges, lvl.num_corners
    fv = lvl.face_indices
    # Each corner triangle's three entries (of the faces, of the corner edges) are made per parent
    # corner in a (C, 3) array and copied as one item per parent face (``_fill_faces``): a write
    # of every column of the interleaved child arrays one by one is several passes over them.
    m_out = lvl.corner_edge.reshape(F, 3) + V         # the edge point of each corner's outgoing edge
    # child faces: the corner triangles (v', m_out, m_in), then the middle one (m_0, m_1, m_2)
    tri = np.empty((F, 3, 3), np.int64)
    tri[:, :, 0] = fv.reshape(F, 3)
    tri[:, :, 1] = m_out
    _shifted(m_out, tri[:, :, 2], -1)                 # m_in: the previous corner's m_out
    child_fv = _fill_faces(tri, m_out)
    child_fo = np.arange(0, 12 * F + 1, 3, dtype=np.int64)
    # child edges: the halves (edges[e, 0], m_e), (m_e, edges[e, 1]), then the inner edges (m_out, m_in)
    child_edges = np.empty((2 * E + C, 2), np.int64)
    split_edges(lvl.edges, V, child_edges[:2 * E])
    item_windows(child_edges[2 * E:].reshape(-1), 2)[0::2] = item_windows(tri.reshape(-1), 2)[1::3]
    # corner -> edge: the half of c's outgoing edge at c, c's inner edge, the half of its incoming
    # edge (the other end of the previous corner's); middle corner k runs m_k -> m_{k+1}: the inner
    # edge of corner k+1
    ends = lvl.corner_end.reshape(F, 3)
    inner = np.arange(2 * E, 2 * E + C, dtype=np.int64).reshape(F, 3)
    tri[:, :, 0] = ends
    tri[:, :, 1] = inner
    for k in range(3):
        np.bitwise_xor(ends[:, k - 1], 1, out=tri[:, k, 2])
    middle = np.empty((F, 3), np.int64)
    _shifted(inner, middle, 1)
    child_ce = _fill_faces(tri, middle)
    # corners starting each child edge: for a parent corner c starting edge e (slot k of
    # edge_corners), corner 0 of c's corner triangle starts the half at fv[c], and corner 2 of
    # next(c)'s starts the other half (both in the same face, so in slot k too); inner edge c is
    # started by corner 1 of c's corner triangle and by the middle corner of prev(c).
    ec = lvl.edge_corners
    child_ec = np.empty((2 * E + C, 2), np.int64)
    by_half = child_ec[:2 * E].reshape(E, 2, 2)        # [e, half, k]
    all_ends = lvl.corner_end
    for k in (0, 1):
        c = ec[:, k] if k == 0 else np.maximum(ec[:, k], 0)
        first, n, _ = _in_face(c)
        here, there = 3 * c + first, 3 * n + first + 2     # corner_triangle_corner(c, 0), (n, 2)
        by_half[:, 0, k] = here
        by_half[:, 1, k] = there
        at_second = np.flatnonzero(np.take(all_ends, c) & 1)   # c starts e at edges[e, 1]: its half is 2e + 1
        by_half[at_second, 0, k] = np.take(there, at_second)
        by_half[at_second, 1, k] = np.take(here, at_second)
    by_half[lvl.edge_is_boundary, :, 1] = -1
    inner_ec = child_ec[2 * E:].reshape(F, 3, 2)
    base = np.arange(0, 12 * F, 12, dtype=np.int64)    # corner 12f + 3k + 1 of corner 3f + k's triangle,
    for k in range(3):                                 # middle corner 12f + 9 + k
        np.add(base, 3 * k + 1, out=inner_ec[:, k, 0])
        np.add(base, 9 + (k - 1) % 3, out=inner_ec[:, k, 1])
    ne2 = 2 * E + C
    return Level(V + E, child_fo, child_fv.reshape(-1), child_edges, child_ce.reshape(-1), child_ec,
                 np.zeros(ne2, F32), np.zeros(V + E, F32), np.zeros(4 * F, bool), TriangleRefinement(lvl))


def _in_face(c: np.ndarray):
    """(the first corner of their triangle, the next corner, the previous corner) of corners c of a
    triangle level, by one division (no look-up in the neighbour arrays)."""
    c = np.asarray(c, np.int64)
    first = c // 3
    first *= 3
    r = c - first
    n = c + 1
    n -= 3 * (r == 2)
    prv = c - 1
    prv += 3 * (r == 0)
    return first, n, prv


def _fill_faces(tri: np.ndarray, middle: np.ndarray) -> np.ndarray:
    """(F, 4, 3) per child face of a Loop step: parent face f's corner triangles' entries
    ``tri[f]`` ((F, 3, 3), per parent corner), then its middle triangle's ``middle[f]`` ((F, 3));
    each parent face's nine and three entries copied as one item."""
    F = tri.shape[0]
    out = np.empty((F, 4, 3), np.int64)
    flat = out.reshape(-1)
    item_windows(flat, 9)[0::12] = row_items(tri.reshape(F, 9), F, (9,))
    item_windows(flat, 3)[9::12] = row_items(middle, F, (3,))
    return out


def _shifted(a: np.ndarray, out: np.ndarray, step: int = 0) -> None:
    """out[:, k] = a[:, k + step] (mod 3) for (F, 3) per-corner arrays of a triangle level: step -1
    the previous corner's, 1 the next one's.  Column by column: a strided (F, 3) copy is several
    times slower."""
    for k in range(3):
        out[:, k] = a[:, (k + step) % 3]


class TriangleRefinement(Refinement):
    """The closed forms of a Loop child's derived arrays from its parent (``parent``) and its own
    corner edges: every child face is a triangle (face sizes, corner faces and neighbours in closed
    form); its rings and ring neighbours (``Level.ring_neighbours``: a triangle level's tables read
    no opposite vertices), corner edge ends, boundary edges, and the faces and edges at each child
    vertex (as at the parent vertex; 6 and 6 at an edge point, 3 and 4 at a boundary one)."""

    face_size = 3
    closed_forms = ("ring", "ring_neighbours", "corner_end", "vertex_face_count", "vertex_edge_count",
                    "edge_is_boundary")

    def ring(self, child: Level):
        # the ring neighbours come out of the same pass over the parent's edges: kept for ring_neighbours
        offsets, ring, self._ring_neighbours = _child_rings(self.parent, neighbours=True)
        return offsets, ring

    def ring_neighbours(self, child: Level):
        made, self._ring_neighbours = getattr(self, "_ring_neighbours", None), None
        return made if made is not None else _child_rings(self.parent, neighbours=True)[2]

    def corner_end(self, child: Level) -> np.ndarray:
        # Level.corner_end in closed form from the child's corner edges x: a corner triangle's
        # corner 0 (at v') is at end x & 1 of its half (half 2e + k keeps edges[e, k] at end k), its
        # corner 1 (m_out) at end 0 of its inner edge, its corner 2 (m_in) at the other end of its
        # half than v'; a middle corner at end 1 of its inner edge (the next corner's, m_out -> m_in)
        child_ce = child.corner_edge.reshape(-1, 4, 3)
        out = np.left_shift(child_ce, 1)
        out[:, :3, 0] |= child_ce[:, :3, 0] & 1
        out[:, :3, 2] |= (child_ce[:, :3, 2] & 1) ^ 1
        out[:, 3, :] |= 1
        return out.reshape(-1)

    def vertex_face_count(self, child: Level) -> np.ndarray:
        p = self.parent
        return np.concatenate([p.vertex_face_count, np.where(p.edge_is_boundary, 3, 6)])

    def vertex_edge_count(self, child: Level) -> np.ndarray:
        p = self.parent
        return np.concatenate([p.vertex_edge_count, np.where(p.edge_is_boundary, 4, 6)])

    def edge_is_boundary(self, child: Level) -> np.ndarray:
        # the halves of the parent's boundary edges (none of the inner edges)
        p = self.parent
        return np.concatenate([np.repeat(p.edge_is_boundary, 2), np.zeros(p.num_corners, bool)])


def child_ring(lvl: Level):
    """The child level's counter-clockwise corner rings (``Level.ring``: the same rings, starting at
    the same corners, as its generic search makes) in closed form from the parent's.

    vertex point of v:  the corner-triangle corners at v of the corners c of ring(v), same order;
    edge point of e:    with c, d the corners that start e, each face's three corners at the edge
                        point: A (c's corner triangle), M (the middle triangle), B (next(c)'s corner
                        triangle), in the cycle A, B_d, M_d, A_d, B, M, started at its smallest
                        corner; a boundary edge (c alone): B, M, A (B's edge is a half of e).
    """
    return _child_rings(lvl, neighbours=False)[:2]


def child_ring_neighbours(lvl: Level) -> np.ndarray:
    """The child level's ``Level.ring_neighbours`` (the vertex after the ring corner's in its
    triangle) in closed form from the parent's, position by position as ``child_ring``:

    vertex point of v, corner c:   m_out(c)  (c's corner triangle v', m_out, m_in)
    edge point of c's edge:        A: m_in(c),  M: m_out(next(c)),  B: the vertex of next(c)
    with m_out(c) = V + corner_edge[c], m_in(c) = m_out(prev(c))."""
    return _child_rings(lvl, neighbours=True)[2]


def _child_rings(lvl: Level, neighbours: bool):
    """(ring offsets, ring corners, ring neighbours or None) of the child level (``child_ring``,
    ``child_ring_neighbours``): the neighbours from the same corners, in one pass over the parent's edges."""
    V, C = lvl.num_vertices, lvl.num_corners
    fv, e_out = lvl.face_indices, lvl.corner_edge
    offsets = np.concatenate([lvl.ring[0][:-1], C + offsets_from_sizes(np.where(lvl.edge_is_boundary, 3, 6))])
    p_ring = lvl.ring[1]
    outs = [np.empty(4 * C, np.int64) for _ in range(2 if neighbours else 1)]
    outs[0][:C] = corner_triangle_corner(p_ring, 0)
    if neighbours:
        np.add(np.take(e_out, p_ring), V, out=outs[1][:C])

    def at(c):
        """Per output, (A, M, B) at the edge point of c's outgoing edge, in c's face."""
        first, n, prv = _in_face(c)
        # (corner_triangle_corner(c, 1), middle_corner(c), corner_triangle_corner(n, 2))
        ring = (3 * c + first + 1, 3 * first + c + 9, 3 * n + first + 2)
        if not neighbours:
            return [ring]
        return [ring, (np.take(e_out, prv) + V, np.take(e_out, n) + V, np.take(fv, n))]

    _edge_point_rings(lvl, offsets, outs, at)
    return offsets, outs[0], outs[1] if neighbours else None


def _edge_point_rings(lvl: Level, offsets: np.ndarray, outs: list, at) -> None:
    """Write the edge points' ring entries into each of ``outs`` ((4C,) each): ``at(c)`` gives, per
    output, the entries (A, M, B) (each (m,)) of the corners c at the edge point of each c's
    outgoing edge, placed in the ring order of ``child_ring``.  In the cycle A_c, B_d, M_d, A_d,
    B_c, M_c of an interior edge started by c and d the smallest corner is the A of the corner
    p = min(c, d) in the face of lower id, but its B where p is its face's last corner: the cycle
    read from p's A, or from p's B (four on)."""
    V, C = lvl.num_vertices, lvl.num_corners
    ec = lvl.edge_corners
    bnd = lvl.edge_is_boundary
    inner = np.flatnonzero(~bnd) if bnd.any() else None
    c, d = (ec[:, 0], ec[:, 1]) if inner is None else (ec[inner, 0], ec[inner, 1])
    if c.size:
        p, q = np.minimum(c, d), np.maximum(c, d)
        last = np.flatnonzero(p % 3 == 2)
        for out, (a_p, m_p, b_p), (a_q, m_q, b_q) in zip(outs, at(p), at(q)):
            rows = np.empty((p.shape[0], 6), np.int64) if inner is not None else out[C:].reshape(-1, 6)
            cycle = (a_p, b_q, m_q, a_q, b_p, m_p)
            for j in range(6):                 # (column by column, and the rows read from B after)
                rows[:, j] = cycle[j]
                rows[last, j] = np.take(cycle[(j + 4) % 6], last)
            if inner is not None:
                out[offsets[V + inner][:, None] + np.arange(6)] = rows
    if inner is not None:
        outer = np.flatnonzero(bnd)
        for out, (a_c, m_c, b_c) in zip(outs, at(ec[outer, 0])):   # (a boundary edge's one corner is its first)
            out[offsets[V + outer][:, None] + np.arange(3)] = np.stack([b_c, m_c, a_c], axis=1)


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
