"""Table assembly: a step's masks (viewer.subdiv.masks) on a level's topology as the rows of its
vertex table, child vertices <- parent vertices (OpenSubdiv's Far layer: what
Far::StencilTableFactory makes of Vtr's refinement and Sdc's masks).

The layout of a table (offsets, indices, which weights go where) depends on the topology alone and
is kept with the level (``Level._c``): a sharpness edit makes only the weights.  Three assemblers:

    quad_table        a level of quads (Catmull-Clark after the first step), in closed form: face
                      points expanded to the quad's vertices, no sorting (``QuadLayout``)
    general_table     any polygon level (a Catmull-Clark control level), from (row, column, weight)
                      triplets merged by sorting
    triangle_table    a level of triangles (Loop), in closed form as quad_table (``TriangleLayout``)

Rows are numbered as the child topology numbers the child's vertices (viewer.subdiv.quad_children,
viewer.subdiv.triangle_children).
"""

from __future__ import annotations

import numpy as np

from ..indexing import item_windows, run_index, run_ranges, small_values
from . import rules
from .masks import Masks
from .quad_children import cut_boundary_rows
from .tables import Table, from_triplets
from .topology import Level


# ------------------------------------------------------------------------------ Catmull-Clark

def quad_table(lvl: Level, m: Masks) -> Table:
    """The vertex table of an all-quad level, each entry once, assembled without sorting (its layout
    kept with the level's topology: a sharpness edit makes only the weights).

    Quads make the masks' face points explicit: around a vertex of valence n with ring edges e_i and
    opposite vertices o_i, the smooth mask is
        v: (n-2)/n + 1/(4n),   e_i: (1 + 2/4)/n^2 (each in two faces),   o_i: 1/(4 n^2),
    and an edge point reads its ends and the two other vertices of each adjacent quad.
    """
    return lvl._c("quad_table_layout", lambda: QuadLayout(lvl)).table(m)


class QuadLayout:
    """The topology part of an all-quad level's vertex table in closed form, kept with the level's
    topology: the table's offsets and indices (every entry is there whatever the sharpness, some
    with weight 0) and where the weights of each kind of entry go.

    Rows are [vertex points (V)] [face points (F)] [edge points (E)], each made from one formula:
        vertex point of v:   v, the far end of each ring edge (an open ring's closing edge last),
                             the vertex opposite v in each ring quad;  a vertex in no face: v;
        face point of f:     the quad's 4 vertices (the face CSR itself);
        edge point of e:     its ends, then (interior edges) the other two vertices of each quad at e.
    Every row's entries are written in that order at the row's offset, so nothing is sorted or
    grouped, and the weights are runs of per-vertex and per-edge values (np.repeat).
    """

    def __init__(self, lvl: Level):
        V, F, E, C = lvl.num_vertices, lvl.num_faces, lvl.num_edges, lvl.num_corners
        fv = lvl.face_indices
        off, ring = lvl.ring
        k = np.diff(off)                                 # (V,) ring quads at each vertex
        is_open = lvl.vertex_boundary                    # (V,) open ring: one ring edge more than quads
        k_edges = k + is_open                            # (V,) ring edges
        boundary = lvl.edge_is_boundary
        bnd = np.flatnonzero(boundary)
        self.offsets = np.empty(V + F + E + 1, np.int64)     # row sizes, summed in place
        self.offsets[0] = 0
        np.add(k_edges + 1, k, out=self.offsets[1:V + 1])
        self.offsets[V + 1:V + F + 1] = 4
        self.offsets[V + F + 1:] = 6
        self.offsets[V + F + 1 + bnd] = 2
        np.cumsum(self.offsets[1:], out=self.offsets[1:])
        self.indices = idx = np.empty(int(self.offsets[-1]), np.int64)
        self.num_inputs = V
        self.face_entries = (int(self.offsets[V]), int(self.offsets[V + F]))    # where the face points' entries are
        row0 = self.offsets[:V]
        # vertex points: ring position p of v has its edge entry at row0[v] + 1 + (p - off[v]) and
        # its opposite vertex k_edges[v] entries further
        idx[row0] = np.arange(V, dtype=np.int64)
        at_edge = np.repeat(row0 + 1 - off[:-1], k)
        at_edge += np.arange(C, dtype=np.int64)
        nbr, opp = lvl.ring_fan                          # opp: the ring corner's c ^ 2
        idx[at_edge] = nbr
        idx[at_edge + np.repeat(k_edges, k)] = opp
        b = np.flatnonzero(is_open)
        closing = lvl.prev_corner(np.take(ring, off[b + 1] - 1))   # its edge runs from the closing neighbour to v
        at_closing = row0[b] + 1 + k[b]
        idx[at_closing] = np.take(fv, closing)
        # the table entry of every edge end (2e + end) in the row of the vertex at that end: where a
        # crease mask adds to the weight of the edge's far end
        self.end_entry = np.empty(2 * E, np.int64)
        ends = lvl.corner_end
        self.end_entry[np.take(ends, ring)] = at_edge
        self.end_entry[np.take(ends, closing) ^ 1] = at_closing
        # face points
        idx[self.offsets[V]:self.offsets[V + F]] = fv
        # edge points.  Corner c of an all-quad level is corner c & 3 of quad c >> 2: the corner
        # opposite it is c ^ 2 (the previous one: Level.prev_corner).
        ec = lvl.edge_corners
        # a refined level's inner edges (its last F edges, all interior) have theirs in closed form
        # from the parent level (viewer.subdiv.quad_children.QuadRefinement.inner_edge_rows); its
        # other edges, the halves, are started by corners 4q and 4q + 3 only, whose opposite and
        # previous corners follow each other from c ^ 2 on: one gather of the pair
        step = lvl.refinement
        closed_inner = step is not None and step.has("inner_edge_rows")
        fv_pairs = item_windows(fv, 2) if closed_inner else None

        def edge_rows(e0, e1, cols):
            # the (e1 - e0, 6) entries of edge points e0 .. e1 - 1 as if all were interior
            if e1 == e0:
                return
            item_windows(cols.reshape(-1), 2)[0::6] = item_windows(lvl.edges.reshape(-1), 2)[2 * e0:2 * e1:2]
            for j, c in enumerate((ec[e0:e1, 0], np.maximum(ec[e0:e1, 1], 0))):
                if fv_pairs is not None:
                    item_windows(cols.reshape(-1), 2)[2 + 2 * j::6] = fv_pairs[c ^ 2]
                else:
                    cols[:, 2 + 2 * j] = np.take(fv, c ^ 2)
                    cols[:, 3 + 2 * j] = np.take(fv, lvl.prev_corner(c))

        # the edges after the last boundary edge (at a refined level: the inner edges, half of
        # them) are written in place; the ones before it are made 6 wide and the boundary edge
        # points' extra entries dropped
        head = int(bnd[-1]) + 1 if bnd.size else 0
        edge_start, tail_start = self.offsets[V + F], self.offsets[V + F + head]
        rest = E - F if closed_inner else E
        tail = idx[tail_start:].reshape(E - head, 6)
        edge_rows(head, rest, tail[:rest - head])
        if closed_inner:
            step.take("inner_edge_rows", lvl, tail[rest - head:])
        if head:
            cols = np.empty((head, 6), np.int64)
            edge_rows(0, head, cols)
            idx[edge_start:tail_start] = cut_boundary_rows(cols, bnd)   # a boundary edge point reads its ends alone
        # the runs of equal weights: per vertex (itself, the first ring edge of an open ring, the
        # edges in two quads, the last ring edge of an open ring, the opposite vertices), per edge
        # up to the last boundary edge (its ends, the vertices of its quads); the edge points after
        # it (6 entries each, from entry tail_start on) are written in place
        self.vertex_runs = np.stack([np.ones(V, np.int64), is_open, k_edges - 2 * is_open, is_open, k], axis=1)
        self.edge_runs = np.stack([np.full(head, 2, np.int64), np.where(boundary[:head], 0, 4)], axis=1)
        self.edge_head = (head, int(tail_start))
        # the smooth mask's weights in the vertex point's runs (per unit smooth weight ws): around a
        # vertex of n ring edges and k ring quads  v: (n-2)/n + k/(4n^2),  a ring edge in one quad
        # (an open ring's first and last): 1.25/n^2,  in two quads: 1.5/n^2,  an opposite vertex: 1/(4n^2)
        n = np.where(k > 0, lvl.vertex_edge_count, 1).astype(np.float64)   # (1 in no face: unused)
        inv_n2 = 1.0 / (n * n)
        self.smooth_runs = f = np.empty((V, 5), np.float64)
        np.multiply(k, 0.25 * inv_n2, out=f[:, 0])
        f[:, 0] += (n - 2) / n
        np.multiply(inv_n2, 1.25, out=f[:, 1])
        np.multiply(inv_n2, 1.5, out=f[:, 2])
        f[:, 3] = f[:, 1]
        np.multiply(inv_n2, 0.25, out=f[:, 4])
        self.edge_ends = lvl.edges.reshape(-1)

    def table(self, m: Masks) -> Table:
        """The table with the weights of the masks ``m``."""
        per_vertex = self.smooth_runs * m.ws[:, None]
        others = 0.75 * m.wc                     # the vertex's own weight in the crease and corner masks
        others += m.wk
        per_vertex[:, 0] += others              # (a vertex in no face: the corner mask, 1)
        q = 0.25 * m.fw
        w_ends = m.vw + 2 * q                    # a boundary edge has fw 0: its ends get vw
        out = np.empty(self.indices.shape[0], np.float64)
        vertex_end, edge_start = self.face_entries
        out[:vertex_end] = np.repeat(per_vertex.reshape(-1), self.vertex_runs.reshape(-1))
        out[vertex_end:edge_start] = 0.25
        head, tail_start = self.edge_head
        if head:
            per_edge = np.stack([w_ends[:head], q[:head]], axis=1)
            out[edge_start:tail_start] = np.repeat(per_edge.reshape(-1), self.edge_runs.reshape(-1))
        tail = out[tail_start:].reshape(-1, 6)  # interior edge points, 6 entries each
        tail[:, :2] = w_ends[head:, None]
        tail[:, 2:] = q[head:, None]
        # the crease mask's edges: 1/8 of the crease weight on their far ends
        ends = np.flatnonzero(m.crease_end)
        if ends.size:
            out[self.end_entry[ends]] += 0.125 * np.take(m.wc, np.take(self.edge_ends, ends))
        return Table(self.offsets, self.indices, out, self.num_inputs)


def general_table(lvl: Level, m: Masks) -> Table:
    """The vertex table of any polygon level, face points expanded to their vertices, merged by sorting."""
    V, F, E = lvl.num_vertices, lvl.num_faces, lvl.num_edges
    fv, fo, sizes, cface = lvl.face_indices, lvl.face_offsets, lvl.face_sizes, lvl.corner_face
    v_of_end, e_of_end, end_of_end = _edge_ends(lvl)
    other_of_end = lvl.edges[e_of_end, 1 - end_of_end]
    rows, cols, wts = [V + cface], [fv], [1.0 / sizes[cface]]          # face points
    erow = V + F + np.arange(E)                                          # edge points
    rows += [erow, erow]
    cols += [lvl.edges[:, 0], lvl.edges[:, 1]]
    wts += [m.vw, m.vw]
    # for every corner c starting edge e: face(c)'s vertices, fw / size each
    ce_edge = lvl.corner_edge
    reps = sizes[cface]
    f_of = np.repeat(cface, reps)
    within = run_index(reps)
    face_verts = fv[fo[f_of] + within]
    rows.append(V + F + np.repeat(ce_edge, reps))
    cols.append(face_verts)
    wts.append(np.repeat(m.fw[ce_edge] / sizes[cface], reps))
    # vertex points: self, edge neighbours, face points around v expanded to their vertices
    a_self, a_edge, a_face = rules.smooth_vertex_weights(lvl.vertex_edge_count)
    rows.append(np.arange(V))
    cols.append(np.arange(V))
    wts.append(m.ws * a_self + m.wc * 0.75 + m.wk)
    rows.append(v_of_end)
    cols.append(other_of_end)
    wts.append(m.ws[v_of_end] * a_edge[v_of_end] + np.where(m.crease_end, m.wc[v_of_end] * 0.125, 0.0))
    rows.append(np.repeat(fv, reps))
    cols.append(face_verts)
    wts.append(np.repeat(m.ws[fv] * a_face[fv] / sizes[cface], reps))
    return from_triplets(np.concatenate(rows), np.concatenate(cols), np.concatenate(wts), V + F + E, V)


def _edge_ends(lvl: Level):
    """Every (edge, end) pair: vertex, edge id, end index (0/1); 2E entries, edge-major."""
    ne = lvl.num_edges
    e = np.repeat(np.arange(ne), 2)
    end = np.tile(np.array([0, 1]), ne)
    return lvl.edges.ravel(), e, end


# ---------------------------------------------------------------------------------------- Loop

class TriangleLayout:
    """The topology part of a triangle level's vertex table in closed form, kept with the level's
    topology: the table's offsets and indices (every entry is there whatever the sharpness, some
    with weight 0) and where the weights of each kind of entry go.

    Rows are [vertex points (V)] [edge points (E)], each made from one formula:
        vertex point of v:   v, the far end of each ring edge (in ring order, an open ring's
                             closing edge last);  a vertex in no face: v;
        edge point of e:     its ends, then (interior edges) the vertex opposite e in each triangle.
    Every row's entries are written in that order at the row's offset, so nothing is sorted or
    grouped (as QuadLayout).
    """

    def __init__(self, lvl: Level):
        V, E = lvl.num_vertices, lvl.num_edges
        fv = lvl.face_indices
        off, ring = lvl.ring
        k = np.diff(off)                                 # (V,) ring triangles at each vertex
        is_open = lvl.vertex_boundary                    # (V,) open ring: one ring edge more than triangles
        k_edges = k + is_open                            # (V,) ring edges
        boundary = lvl.edge_is_boundary
        bnd = np.flatnonzero(boundary)
        self.offsets = np.empty(V + E + 1, np.int64)     # row sizes, summed in place
        self.offsets[0] = 0
        np.add(k_edges, 1, out=self.offsets[1:V + 1])
        self.offsets[V + 1:] = 4
        self.offsets[V + 1 + bnd] = 2
        np.cumsum(self.offsets[1:], out=self.offsets[1:])
        self.indices = idx = np.empty(int(self.offsets[-1]), np.int64)
        self.num_inputs = V
        self.vertex_end = vertex_end = int(self.offsets[V])
        row0 = self.offsets[:V]
        # vertex points: v, then its ring edges' far ends; the entries that are not a vertex's own
        # or an open ring's closing one are the ring neighbours, in ring order (one boolean scatter)
        idx[row0] = np.arange(V, dtype=np.int64)
        b = np.flatnonzero(is_open)
        closing = lvl.prev_corner(np.take(ring, off[b + 1] - 1))   # its edge runs from the closing neighbour to v
        at_closing = row0[b] + 1 + k[b]
        idx[at_closing] = np.take(fv, closing)
        is_ring = np.ones(vertex_end, bool)
        is_ring[row0] = False
        is_ring[at_closing] = False
        idx[:vertex_end][is_ring] = lvl.ring_neighbours
        # what finds the entry of an edge end in the row of the vertex at that end (end_entries)
        self.ring, self.row0, self.k = (off, ring), row0, k
        self.edge_ends, self.edge_corners, self.corner_end = lvl.edges.reshape(-1), lvl.edge_corners, lvl.corner_end
        # edge points: the edges after the last boundary edge are written in place (4 entries
        # each); the ones before it are made 4 wide and the boundary edge points' extra entries dropped
        ec = lvl.edge_corners

        def edge_rows(e0, e1, cols):
            # the (e1 - e0, 4) entries of edge points e0 .. e1 - 1 as if all were interior
            cols[:, 0] = lvl.edges[e0:e1, 0]
            cols[:, 1] = lvl.edges[e0:e1, 1]
            cols[:, 2] = np.take(fv, lvl.prev_corner(ec[e0:e1, 0]))
            cols[:, 3] = np.take(fv, lvl.prev_corner(np.maximum(ec[e0:e1, 1], 0)))

        head = int(bnd[-1]) + 1 if bnd.size else 0
        tail_start = int(self.offsets[V + head])
        edge_rows(head, E, idx[tail_start:].reshape(E - head, 4))
        if head:
            cols = np.empty((head, 4), np.int64)
            edge_rows(0, head, cols)
            idx[vertex_end:tail_start] = cut_boundary_rows(cols, bnd)   # a boundary edge point reads its ends alone
        self.edge_head = (head, tail_start)
        self.edge_runs = np.stack([np.full(head, 2, np.int64), np.where(boundary[:head], 0, 2)], axis=1)
        # the smooth mask's weights (self, per ring edge) by ring size, as rules gives them for
        # each size; a vertex in no face: its own entry 1
        self.lone = np.flatnonzero(k == 0)
        s_self, s_edge = np.zeros(int(k.max(initial=0)) + 1), np.zeros(int(k.max(initial=0)) + 1)
        for n in small_values(k):
            s_self[n], s_edge[n] = rules.loop_smooth_vertex_weights(int(n))
        self.smooth_self, self.smooth_edge = np.take(s_self, k), np.take(s_edge, k)
        self.vertex_runs = np.stack([np.ones_like(k_edges), k_edges], axis=1).reshape(-1)   # (self, ring edges)

    def end_entries(self, ends: np.ndarray) -> np.ndarray:
        """The table entries of a few edge ends (2e + end) in the rows of the vertices at those ends
        (where a crease mask adds to the weight of the edge's far end): the entry of the ring corner
        that starts e at the vertex, else (the closing edge of an open ring) the row's last."""
        off, ring = self.ring
        v = np.take(self.edge_ends, ends)
        pair = np.take(self.edge_corners, ends // 2, axis=0)
        at_v = (pair >= 0) & (np.take(self.corner_end, np.maximum(pair, 0)) == ends[:, None])
        c = np.where(at_v[:, 0], pair[:, 0], np.where(at_v[:, 1], pair[:, 1], -1))
        # the ring position of each such corner, looked for in its vertex's ring
        n = np.take(self.k, v)
        cand = run_ranges(np.take(off, v), n)
        found = cand[np.take(ring, cand) == np.repeat(c, n)]
        entry = np.take(self.row0, v) + 1 + np.take(self.k, v)     # the closing edge: the row's last entry
        has = c >= 0
        entry[has] = np.take(self.row0, v[has]) + 1 + found - np.take(off, v[has])
        return entry


def triangle_table(lvl: Level, m: Masks) -> Table:
    """The vertex table of a triangle level, each entry once, assembled without sorting (its layout
    kept with the level's topology: a sharpness edit makes only the weights)."""
    lay = lvl._c("tri_table_layout", lambda: TriangleLayout(lvl))
    out = np.empty(lay.indices.shape[0], np.float64)
    vertex_end = lay.vertex_end
    w_self = m.ws * lay.smooth_self + 0.75 * m.wc + m.wk
    w_self[lay.lone] = 1.0
    w_edge = m.ws * lay.smooth_edge
    per_vertex = np.stack([w_self, w_edge], axis=1)
    out[:vertex_end] = np.repeat(per_vertex.reshape(-1), lay.vertex_runs)
    # the crease mask's edges: 1/8 of the crease weight on their far ends
    ends = np.flatnonzero(m.crease_end)
    if ends.size:
        out[lay.end_entries(ends)] += 0.125 * np.take(m.wc, np.take(lay.edge_ends, ends))
    head, tail_start = lay.edge_head
    if head:
        per_edge = np.stack([m.vw[:head], m.fw[:head]], axis=1)
        out[vertex_end:tail_start] = np.repeat(per_edge.reshape(-1), lay.edge_runs.reshape(-1))
    tail = out[tail_start:].reshape(-1, 4)      # interior edge points, 4 entries each
    for j, w in enumerate((m.vw, m.vw, m.fw, m.fw)):
        tail[:, j] = w[head:]
    return Table(lay.offsets, lay.indices, out, lay.num_inputs)


def triangle_bilinear_table(parent: Level) -> Table:
    """Linear refinement of a triangle level in Loop's numbering: vertex points = v, edge points =
    midpoints (what ``ev-bilinear`` subdivides blend weights with)."""
    V, E = parent.num_vertices, parent.num_edges
    rows = np.concatenate([np.arange(V), V + np.repeat(np.arange(E), 2)])
    cols = np.concatenate([np.arange(V), parent.edges.ravel()])
    w = np.concatenate([np.ones(V), np.full(2 * E, 0.5)])
    return from_triplets(rows, cols, w, V + E, V)

