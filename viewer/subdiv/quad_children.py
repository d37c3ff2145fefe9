"""Catmull-Clark's child topology: every face split into quads, one per corner, in closed form from
the parent level (OpenSubdiv's Vtr::QuadRefinement).  Topology alone: no sharpness, no weights.

Numbering of the child level:
    vertices   [vertex points (V)] [face points (F)] [edge points (E)]
    edges      2e, 2e+1: the halves of parent edge e (the half at edges[e, 0], then the one at
               edges[e, 1]);  2E + c: the inner edge from the edge point of corner_edge[c] to the
               face point of corner c's face
    faces      one quad per parent corner c (in corner order), (v', m_out, f', m_in)
    corners    4 per child face in face order: child corner 4c + j is corner j of parent corner c's quad

The child's sharpness (``child_tags``): the halves of e inherit e's decayed sharpness, the inner
edges and the new vertices are smooth, a child quad is a hole where its parent face is one.
"""

from __future__ import annotations

import numpy as np

from ..indexing import item_windows
from .rules import F32
from .topology import Level, Refinement, split_edges


def _from_prev(lvl: Level, a: np.ndarray, out: np.ndarray, add: int = 0) -> None:
    """out[c] = a[prev(c)] + add for every corner c (a, out: (C,) views).  At a level of quads
    (corners 4q .. 4q+3) two shifted copies: no corner_prev array, no gather."""
    if lvl.face_size == 4:
        np.add(a[:-1], add, out=out[1:])
        np.add(a[3::4], add, out=out[0::4])
    else:
        np.add(np.take(a, lvl.corner_prev), add, out=out)


def _from_next(lvl: Level, a: np.ndarray, out: np.ndarray) -> None:
    """out[c] = a[next(c)] for every corner c (a, out: (C,) views), as _from_prev."""
    if lvl.face_size == 4:
        out[:-1] = a[1:]
        out[3::4] = a[0::4]
    else:
        out[...] = np.take(a, lvl.corner_next)


def child_topology(lvl: Level) -> Level:
    """The child level's topology in closed form (no sharpness: all zero); see the module docstring.
    Its derived arrays that follow from the parent's (rings, fans, counts) come with it as a
    ``QuadRefinement`` record, made when used.

    It depends on the parent's topology alone, so it can be kept across sharpness edits
    (``Level.with_sharpness`` gives it the sharpness of one refinement: ``child_tags``).
    """
    V, F, E, C = lvl.num_vertices, lvl.num_faces, lvl.num_edges, lvl.num_corners
    VF = V + F
    fv = lvl.face_indices
    cface = lvl.corner_face
    ec = lvl.edge_corners
    e_out = lvl.corner_edge
    # child faces: one quad (v', m_out, f', m_in) per parent corner
    child_fv = np.empty((C, 4), np.int64)
    child_fv[:, 0] = fv
    np.add(e_out, VF, out=child_fv[:, 1])
    np.add(cface, V, out=child_fv[:, 2])
    _from_prev(lvl, e_out, child_fv[:, 3], VF)          # m_in: the previous corner's edge point
    child_fo = np.arange(0, 4 * C + 1, 4, dtype=np.int64)
    # child edges: the halves (edges[e, 0], m_e), (m_e, edges[e, 1]), then the inner edges (m_out, f')
    child_edges = np.empty((2 * E + C, 2), np.int64)
    split_edges(lvl.edges, VF, child_edges[:2 * E])
    if C:                                               # (m_out, f') of each face: one 16-byte item each
        item_windows(child_edges[2 * E:].reshape(-1), 2)[0::2] = item_windows(child_fv.reshape(-1), 2)[1::4]
    # the half of e at vertex fv[c] is 2e + the end of e at fv[c]: the corner's edge end
    ends = lvl.corner_end
    child_ce = np.empty((C, 4), np.int64)
    child_ce[:, 0] = ends                                             # m_out's half at v
    child_ce[:, 1] = np.arange(2 * E, 2 * E + C, dtype=np.int64)      # m_out -> f'
    _from_prev(lvl, child_ce[:, 1], child_ce[:, 2])                   # f' -> m_in: the previous corner's inner edge
    _from_prev(lvl, ends, child_ce[:, 3])                             # m_in's half at v: the other end of
    np.bitwise_xor(child_ce[:, 3], 1, out=child_ce[:, 3])             # the previous corner's edge
    # corners starting each child edge, in closed form: for a parent corner c starting edge e, child
    # corner 4c starts the half of e at fv[c] and 4 next(c) + 3 starts the half at the other end (in the
    # same face, so in slot k of edge_corners); inner edge c is started by 4c+1 and 4 next(c) + 2.
    # So where the corner c in slot 0 starts e at edges[e, 0] (its edge end is 0; the one in slot 1,
    # d, an interior edge's, then starts it at edges[e, 1]) half 0 has (4c, 4 next(d) + 3) and half 1
    # (4 next(c) + 3, 4d); where c starts e at edges[e, 1] the halves swap.
    child_ec = np.empty((2 * E + C, 2), np.int64)
    by_half = child_ec[:2 * E].reshape(E, 2, 2)      # [e, half, k]
    boundary = lvl.edge_is_boundary
    c, d = ec[:, 0], np.maximum(ec[:, 1], 0)
    np.multiply(c, 4, out=by_half[:, 0, 0])
    np.multiply(d, 4, out=by_half[:, 1, 1])
    for at, corner in ((by_half[:, 1, 0], c), (by_half[:, 0, 1], d)):
        other = lvl.next_corner(corner)
        other *= 4
        np.add(other, 3, out=at)
    by_half[boundary, :, 1] = -1
    swap = np.flatnonzero(np.bitwise_and(np.take(ends, c), 1))
    halves_k = child_ec[:2 * E].reshape(-1).view(np.dtype((np.void, 16))).reshape(E, 2)   # (k = 0, 1) of each half
    halves_k[swap] = halves_k[swap, ::-1]
    child_ec[2 * E:, 0] = np.arange(1, 4 * C, 4, dtype=np.int64)
    _from_next(lvl, child_ec[2 * E:, 0], child_ec[2 * E:, 1])          # 4 next(c) + 2: the next corner's 4c + 1, plus 1
    child_ec[2 * E:, 1] += 1
    child = Level(V + F + E, child_fo, child_fv.reshape(-1), child_edges, child_ce.reshape(-1), child_ec,
                  np.zeros(2 * E + C, F32), np.zeros(V + F + E, F32), np.zeros(C, bool), QuadRefinement(lvl))
    return child


class QuadRefinement(Refinement):
    """The closed forms of a Catmull-Clark child's derived arrays from its parent (``parent``) and
    its own face and corner-edge arrays: every child face is a quad (corners 4q .. 4q+3: face sizes,
    corner faces and neighbours in closed form); its rings, ring fans and corner edge ends; the
    faces and edges at each child vertex (as at the parent vertex, the face's size at a face point,
    2 faces and 4 edges at an edge point, 3 at a boundary one: a concatenation instead of counting
    4C corners or 4E + 2C edge ends); its boundary edges; and the vertex table's entries of its inner
    edge points (``inner_edge_rows``, for viewer.subdiv.assembly)."""

    face_size = 4
    closed_forms = ("ring", "ring_fan", "corner_end", "vertex_face_count", "vertex_edge_count",
                    "edge_is_boundary", "inner_edge_rows")

    def ring(self, child: Level):
        return child_ring(self.parent)

    def corner_end(self, child: Level) -> np.ndarray:
        # Level.corner_end in closed form from the child's corner edges x: corner 4c's half of e is
        # at its end k = x & 1 (half 2e + k keeps edges[e, k] at end k), m_out is the inner edge's
        # end 0 and f' its end 1, m_in the half's other end than its parent vertex's
        child_ce = child.corner_edge.reshape(-1, 4)
        out = np.left_shift(child_ce, 1)
        out[:, 0] |= child_ce[:, 0] & 1
        out[:, 2] |= 1
        out[:, 3] |= (child_ce[:, 3] & 1) ^ 1
        return out.reshape(-1)

    def inner_edge_rows(self, child: Level, cols: np.ndarray) -> None:
        # the vertex table's entries of the inner edges' points (edge 2E + c, cols (C, 6)) in closed
        # form: the edge's ends m_out, f', then the other vertices of its two quads: quad c's m_in
        # and v', quad next(c)'s v' and m_out; the runs of consecutive entries copied as one item each
        if not child.num_corners:
            return
        flat_fv, flat_cols = child.face_indices, cols.reshape(-1)
        item_windows(flat_cols, 3)[0::6] = item_windows(flat_fv, 3)[1::4]
        cols[:, 3] = flat_fv[0::4]
        _from_next(self.parent, item_windows(flat_fv, 2)[0::4], item_windows(flat_cols, 2)[4::6])

    def ring_fan(self, child: Level):
        # Level.ring_fan in closed form: the child's vertex-point positions are corners 4c (c in the
        # parent's rings: then m_out, f', corners 4c + 1 and 4c + 2), its face-point positions 4c + 2
        # (c in corner order: then m_in, v'), its edge points' positions corners 4q + 1 and 4q + 3
        # (m_out and m_in of quad q: then corners r ^ 3 and r ^ 2, consecutive).  Consecutive
        # vertices are gathered as one 16-byte item each.
        C = self.parent.num_corners
        child_fv = child.face_indices.reshape(-1, 4)
        nbr, opp = np.empty(4 * C, np.int64), np.empty(4 * C, np.int64)
        if not C:
            return nbr, opp
        child_ring = child.ring[1]
        pairs = item_windows(child.face_indices, 2)
        for head, at in ((slice(0, C), child_ring[:C] + 1), (slice(2 * C, 4 * C), child_ring[2 * C:] ^ 3)):
            both = pairs[at].view(np.int64).reshape(-1, 2)
            nbr[head] = both[:, 0]
            opp[head] = both[:, 1]
        nbr[C:2 * C] = child_fv[:, 3]
        opp[C:2 * C] = self.parent.face_indices
        return nbr, opp

    def vertex_face_count(self, child: Level) -> np.ndarray:
        p = self.parent
        return np.concatenate([p.vertex_face_count, p.face_sizes, np.where(p.edge_is_boundary, 2, 4)])

    def vertex_edge_count(self, child: Level) -> np.ndarray:
        p = self.parent
        return np.concatenate([p.vertex_edge_count, p.face_sizes, np.where(p.edge_is_boundary, 3, 4)])

    def edge_is_boundary(self, child: Level) -> np.ndarray:
        # the halves of the parent's boundary edges (none of the inner edges)
        p = self.parent
        return np.concatenate([np.repeat(p.edge_is_boundary, 2), np.zeros(p.num_corners, bool)])


def child_tags(lvl: Level, half_s: np.ndarray, child_vs: np.ndarray):
    """The child's (edge sharpness, vertex sharpness, face holes) in its numbering, from the decayed
    sharpness of the parent's edge halves (2E,) and vertices (V,) (viewer.subdiv.masks.child_sharpness)."""
    F, E, C = lvl.num_faces, lvl.num_edges, lvl.num_corners
    return (np.concatenate([half_s, np.zeros(C, F32)]), np.concatenate([child_vs, np.zeros(F + E, F32)]),
            np.take(lvl.face_holes, lvl.corner_face))


def level_counts(mesh_counts: tuple[int, int, int, int], level: int) -> tuple[int, int, int]:
    """(V, F, E) after `level` steps from (V0, F0, E0, C0) control counts, in closed form:
    V' = V + F + E,  F' = C,  E' = 2E + C,  C' = 4C."""
    v, f, e, c = mesh_counts
    for _ in range(level):
        v, f, e, c = v + f + e, c, 2 * e + c, 4 * c
    return v, f, e


def child_corner_parent_face(parent: Level, child: Level) -> np.ndarray:
    """(child corners,) the parent face that holds each child corner: child quad q is parent corner
    q's, 4 child corners each (topology alone: kept with the child's topology)."""
    return child._c("parent_corner_face", lambda: np.repeat(parent.corner_face, 4))


def child_ring(lvl: Level):
    """Counter-clockwise rings of the child level in closed form from the parent's rings.

    vertex point of v:  child corners 4c for c in ring(v), same order;
    face point of f:    4c + 2 for the corners c of f in face order;
    edge point of e:    interior [4c+1, 4 next(d)+3, 4d+1, 4 next(c)+3], boundary [4 next(c)+3, 4c+1],
                        c, d being the corners that start e.
    """
    p_off, p_ring = lvl.ring
    V, F, E, C = lvl.num_vertices, lvl.num_faces, lvl.num_edges, lvl.num_corners
    c = lvl.edge_corners[:, 0]
    d = lvl.edge_corners[:, 1]
    b = lvl.edge_is_boundary
    bnd = np.flatnonzero(b)
    ring = np.empty(4 * C, np.int64)
    np.multiply(p_ring, 4, out=ring[:C])
    ring[C:2 * C] = np.arange(2, 4 * C, 4, dtype=np.int64)
    # ring offsets: the parent's ring offsets, C + the face offsets, then 2C + the sums of the edge
    # points' ring sizes (4, 2 at a boundary edge), summed in place
    offsets = np.empty(V + F + E + 1, np.int64)
    offsets[:V] = p_off[:-1]
    np.add(lvl.face_offsets[:-1], C, out=offsets[V:V + F])
    edge_offsets = offsets[V + F:]
    edge_offsets[0] = 2 * C
    edge_offsets[1:] = 4
    edge_offsets[1 + bnd] = 2
    np.cumsum(edge_offsets, out=edge_offsets)

    def edge_rings(ce, de, quad):
        # the interior rings of the edges started by corners ce and de
        np.add(4 * ce, 1, out=quad[:, 0])
        np.add(4 * lvl.next_corner(de), 3, out=quad[:, 1])
        np.add(4 * de, 1, out=quad[:, 2])
        np.add(4 * lvl.next_corner(ce), 3, out=quad[:, 3])

    # the edges after the last boundary edge (at a refined level: the inner edges, half of them)
    # are written in place; the rings of the ones before it are made 4 wide, the boundary edges'
    # fixed and cut to 2
    head = int(bnd[-1]) + 1 if bnd.size else 0
    tail_start = int(edge_offsets[head])
    edge_rings(c[head:], d[head:], ring[tail_start:].reshape(E - head, 4))
    if head:
        quad = np.empty((head, 4), np.int64)
        edge_rings(c[:head], np.where(b[:head], c[:head], d[:head]), quad)     # d taken as c at a boundary edge
        quad[bnd, 1] = quad[bnd, 0]                    # a boundary ring [4 next(c)+3, 4c+1]: the interior
        quad[bnd, 0] = quad[bnd, 3]                    # ring's last and first entries
        ring[2 * C:tail_start] = cut_boundary_rows(quad, bnd)
    return offsets, ring


def cut_boundary_rows(rows: np.ndarray, bnd: np.ndarray) -> np.ndarray:
    """The entries of ``rows`` ((m, w): the rows of edges 0 .. m-1, written as if every edge were
    interior) row after row, the rows of the boundary edges ``bnd`` cut to their first two."""
    keep = np.ones(rows.shape, bool)
    keep[bnd, 2:] = False
    return rows.reshape(-1)[keep.reshape(-1)]     # boolean indexing: much faster than np.compress

