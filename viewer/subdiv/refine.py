"""One Catmull-Clark step with (semi-)sharp creases: child topology in closed form plus the vertex table.

Child vertices are numbered  [vertex points (V)] [face points (F)] [edge points (E)].
Child edges:  2e, 2e+1 are the halves of parent edge e (the half at edges[e, 0], then the one at
edges[e, 1]);  2E + c joins the edge point of corner_edge[c] to the face point of corner c's face.
Child faces:  one quad per parent corner c (in corner order), (v', m_out, f', m_in).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SemisharpError
from ..indexing import find_edges, item_windows, run_index, small_values, union_values
from ..mesh.mesh import Mesh
from . import rules
from .rules import F32, INFINITE
from .tables import Table, from_triplets
from .topology import Level, TopologyError, build_level0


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


def _edge_ends(lvl: Level):
    """Every (edge, end) pair: vertex, edge id, end index (0/1); 2E entries, edge-major."""
    ne = lvl.num_edges
    e = np.repeat(np.arange(ne), 2)
    end = np.tile(np.array([0, 1]), ne)
    return lvl.edges.ravel(), e, end


def child_sharpness(lvl: Level, method: str):
    """(2E,) float32 sharpness of the child half-edges (half 2e+k at vertex edges[e, k]) and (V,) child vertex sharpness."""
    s = lvl.edge_sharpness
    # sharpness is never negative: only the sharp edges and vertices (few) decay, the others stay 0
    sharp = np.flatnonzero(s > 0)
    half = np.zeros(2 * s.shape[0], F32)
    half_pairs = half.reshape(-1, 2)
    half_pairs[sharp] = rules.decay(s[sharp])[:, None]     # both halves of an edge decay alike, but with Chaikin
    if method == "chaikin":
        # a semi-sharp edge end's decay reads the other semi-sharp edges at its vertex (the others'
        # is the uniform one: 0 stays 0, infinite stays infinite)
        semi = np.flatnonzero(np.repeat(rules.is_semisharp(s), 2))         # edge ends, edge-major
        v = lvl.edges.reshape(-1)[semi]
        s_end = s[semi // 2]
        ssum = np.zeros(lvl.num_vertices, F32)
        np.add.at(ssum, v, s_end)
        scnt = np.bincount(v, minlength=lvl.num_vertices).astype(np.int64)
        other_sum = (ssum[v] - s_end).astype(F32)
        half[semi] = rules.chaikin_decay(s_end, other_sum, scnt[v] - 1)
    vs = lvl.vertex_sharpness
    sharp_v = np.flatnonzero(vs > 0)
    child_vs = np.zeros(vs.shape[0], F32)
    child_vs[sharp_v] = rules.decay(vs[sharp_v])
    return half, child_vs


def edge_mask_weights(lvl: Level, half_s: np.ndarray, vw_smooth: np.ndarray, fw_smooth: np.ndarray):
    """(E,) vertex weight vw (each end) and (E,) weight fw per adjacent face (point) of every edge
    point, from the scheme's smooth edge mask (vw_smooth, fw_smooth): a crease (the parent edge
    sharp and both child halves sharp) is the midpoint, a smooth edge the smooth mask, a sharp edge
    whose halves are not both sharp the blend of the two with the parent sharpness s; a boundary
    edge reads no face."""
    s = lvl.edge_sharpness
    vw = np.array(vw_smooth, np.float64)
    fw = np.where(lvl.edge_is_boundary, 0.0, fw_smooth)
    # the sharp edges (few) in their own arrays
    sharp = np.flatnonzero(s > 0)
    halves = half_s.reshape(-1, 2)[sharp]
    child_crease = (halves[:, 0] > 0) & (halves[:, 1] > 0)
    blend = np.where(child_crease, 0.0, s[sharp].astype(np.float64))
    vw[sharp] = np.where(child_crease, 0.5, blend * 0.5 + (1 - blend) * vw[sharp])
    fw[sharp] = np.where(child_crease, 0.0, (1 - blend) * fw[sharp])
    return vw, fw


def vertex_mask_weights(lvl: Level, half_s: np.ndarray, child_vs: np.ndarray):
    """The weights (ws, wc, wk), each (V,), of the smooth, crease and corner masks in every vertex
    point, and (2E,) crease_end: whether edge end (e, k) is one of the crease mask's two edges at
    edges[e, k].  The rules of parent and child (from their sharpness) blend with the mean
    sharpness of the features that become smooth in this step; the same for every scheme."""
    V = lvl.num_vertices
    s = lvl.edge_sharpness
    # only the (few) edge ends sharp in the parent or the child take part (a child half is sharp only
    # where its parent edge is: child_sharpness); edge-end order == half order
    ends = np.flatnonzero(np.repeat(s > 0, 2))
    v_of_end = lvl.edges.reshape(-1)[ends]
    s_end = s[ends // 2]
    sharp_end = s_end > 0
    child_sharp_end = half_s[ends] > 0
    # every other vertex is smooth in parent and child (a vertex in no face stays where it is: the
    # corner mask); the rules are looked at only at the vertices of those ends and the sharp ones
    # (a child vertex is sharp only where its parent is)
    isolated = lvl.vertex_edge_count == 0
    ws = np.where(isolated, 0.0, 1.0)
    wc = np.zeros(V)
    wk = isolated.astype(np.float64)
    crease_end = np.zeros(half_s.shape[0], bool)
    vs = lvl.vertex_sharpness
    at = union_values(v_of_end, np.flatnonzero(vs > 0))
    if not at.size:
        return ws, wc, wk, crease_end
    n = at.shape[0]
    end_at = np.searchsorted(at, v_of_end)          # each end's vertex among them
    vs, cvs = vs[at], child_vs[at]
    n_sharp = np.bincount(end_at[sharp_end], minlength=n).astype(np.int64)
    n_child_sharp = np.bincount(end_at[child_sharp_end], minlength=n).astype(np.int64)
    isolated = isolated[at]
    p_rule = np.where(isolated, np.int8(rules.CORNER), rules.vertex_rule(vs, n_sharp))
    c_rule = np.where(isolated, np.int8(rules.CORNER), rules.vertex_rule(cvs, n_child_sharp))
    # transitions: features sharp before this step and smooth after it
    trans_end = sharp_end & ~child_sharp_end
    tsum = np.zeros(n, F32)
    np.add.at(tsum, end_at[trans_end], s_end[trans_end])
    tcnt = np.bincount(end_at[trans_end], minlength=n).astype(np.int64)
    vtrans = (vs > 0) & (cvs <= 0)
    tsum = np.where(vtrans, (tsum + vs).astype(F32), tsum)
    tcnt = tcnt + vtrans
    w_frac = rules.fractional_weight(tsum, tcnt)

    smoothish = lambda r: (r == rules.SMOOTH) | (r == rules.DART)
    p_smooth = smoothish(p_rule)
    same = (p_rule == c_rule) | p_smooth
    w_parent = np.where(same, 1.0, w_frac)
    w_child = 1.0 - w_parent
    ws[at] = np.where(p_smooth, 1.0, 0.0) + np.where(~same & smoothish(c_rule), w_child, 0.0)
    wc[at] = np.where(~p_smooth & (p_rule == rules.CREASE), w_parent, 0.0) + \
        np.where(~same & (c_rule == rules.CREASE), w_child, 0.0)
    wk[at] = np.where(~p_smooth & (p_rule == rules.CORNER), w_parent, 0.0)
    # the crease edges: the parent's sharp edges if the parent is a crease, else the child's
    crease_end[ends] = np.where((p_rule == rules.CREASE)[end_at], sharp_end, child_sharp_end)
    return ws, wc, wk, crease_end


def subdivide(lvl: Level, opts: RefineOptions, topology: Level | None = None) -> tuple[Level, Table]:
    """One refinement step: the child level and the table (child vertices <- parent vertices).

    ``topology``: the child's topology from ``child_topology(lvl)`` made earlier (for the same
    parent topology), so that a sharpness edit does not rebuild it.
    """
    F, E, C = lvl.num_faces, lvl.num_edges, lvl.num_corners
    cface = lvl.corner_face
    half_s, child_vs = child_sharpness(lvl, opts.crease_method)

    # --- edge points: vertex weight vw (each end) and weight fw per adjacent face point ----------
    quads = lvl.face_size == 4 or F == 0        # (a level without faces: the quad table's identity rows)
    if opts.smooth_triangles == "smooth" and not quads:
        # the smooth mask reads the triangles at each edge
        ec = lvl.edge_corners
        boundary = lvl.edge_is_boundary
        sizes = lvl.face_sizes
        f0 = cface[ec[:, 0]]
        f1 = np.where(boundary, -1, cface[np.maximum(ec[:, 1], 0)])
        tri0 = sizes[f0] == 3
        tri1 = np.where(boundary, False, sizes[np.maximum(f1, 0)] == 3)
        vw_s, fw_s = rules.smooth_edge_weights(tri0, tri1, True)
    else:
        # the plain smooth mask (the "smooth triangles" one where there are no triangles)
        no_tri = np.zeros(E, bool)
        vw_s, fw_s = rules.smooth_edge_weights(no_tri, no_tri, False)
    vw, fw = edge_mask_weights(lvl, half_s, vw_s, fw_s)
    # --- vertex points: weights of the smooth (ws), crease (wc) and corner (wk) masks ----------
    ws, wc, wk, crease_end = vertex_mask_weights(lvl, half_s, child_vs)

    masks = _Masks(vw, fw, ws, wc, wk, crease_end)
    if quads:
        table = _quad_table(lvl, masks)
    else:
        table = _general_table(lvl, masks)

    child_es = np.concatenate([half_s, np.zeros(C, F32)])
    child_vs = np.concatenate([child_vs, np.zeros(F + E, F32)])
    topology = child_topology(lvl) if topology is None else topology
    child = topology.with_sharpness(child_es, child_vs, np.take(lvl.face_holes, cface))
    return child, table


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
    """The child level's topology in closed form (no sharpness: all zero), with its rings.

    It depends on the parent's topology alone, so it can be kept across sharpness edits
    (``Level.with_sharpness`` gives it the sharpness of one refinement).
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
    halves = child_edges[:2 * E].reshape(E, 4)
    halves[:, 0] = lvl.edges[:, 0]
    halves[:, 1] = np.arange(VF, VF + E, dtype=np.int64)
    halves[:, 2] = halves[:, 1]
    halves[:, 3] = lvl.edges[:, 1]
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
                  np.zeros(2 * E + C, F32), np.zeros(V + F + E, F32), np.zeros(C, bool))
    child._cache["ring"] = _child_ring(lvl)
    child_ring = child._cache["ring"][1]

    def corner_end():
        # Level.corner_end in closed form from the child's corner edges x: corner 4c's half of e is
        # at its end k = x & 1 (half 2e + k keeps edges[e, k] at end k), m_out is the inner edge's
        # end 0 and f' its end 1, m_in the half's other end than its parent vertex's
        out = np.left_shift(child_ce, 1)
        out[:, 0] |= child_ce[:, 0] & 1
        out[:, 2] |= 1
        out[:, 3] |= (child_ce[:, 3] & 1) ^ 1
        return out.reshape(-1)

    child._cache["corner_end_closed"] = corner_end

    def inner_edge_rows(cols):
        # _QuadLayout's entries of the inner edges' points (edge 2E + c, (C, 6)) in closed form: the
        # edge's ends m_out, f', then the other vertices of its two quads: quad c's m_in and v',
        # quad next(c)'s v' and m_out; the runs of consecutive entries copied as one item each
        if not C:
            return
        flat_fv, flat_cols = child_fv.reshape(-1), cols.reshape(-1)
        item_windows(flat_cols, 3)[0::6] = item_windows(flat_fv, 3)[1::4]
        cols[:, 3] = child_fv[:, 0]
        _from_next(lvl, item_windows(flat_fv, 2)[0::4], item_windows(flat_cols, 2)[4::6])

    child._cache["inner_edge_rows"] = inner_edge_rows

    def ring_fan():
        # Level.ring_fan in closed form: the child's vertex-point positions are corners 4c (c in the
        # parent's rings: then m_out, f', corners 4c + 1 and 4c + 2), its face-point positions 4c + 2
        # (c in corner order: then m_in, v'), its edge points' positions corners 4q + 1 and 4q + 3
        # (m_out and m_in of quad q: then corners r ^ 3 and r ^ 2, consecutive).  Consecutive
        # vertices are gathered as one 16-byte item each.
        nbr, opp = np.empty(4 * C, np.int64), np.empty(4 * C, np.int64)
        if not C:
            return nbr, opp
        pairs = item_windows(child_fv.reshape(-1), 2)
        for head, at in ((slice(0, C), child_ring[:C] + 1), (slice(2 * C, 4 * C), child_ring[2 * C:] ^ 3)):
            both = pairs[at].view(np.int64).reshape(-1, 2)
            nbr[head] = both[:, 0]
            opp[head] = both[:, 1]
        nbr[C:2 * C] = child_fv[:, 3]
        opp[C:2 * C] = fv
        return nbr, opp

    child._cache["ring_fan_closed"] = ring_fan
    # every child face is a quad (corners 4q .. 4q+3): face sizes, corner faces and neighbours in
    # closed form, made when used
    child._cache["face_size"] = 4
    # faces and edges at each child vertex, as at the parent vertex, the face's size at a face
    # point, 2 faces and 4 edges at an edge point (3 at a boundary one): a concatenation instead of
    # counting 4C corners or 4E + 2C edge ends, made when used
    child._cache["vfc_closed"] = lambda: np.concatenate([lvl.vertex_face_count, lvl.face_sizes,
                                                         np.where(lvl.edge_is_boundary, 2, 4)])
    # the boundary edges: the halves of the parent's (none of the inner edges)
    child._cache["edge_is_boundary_closed"] = lambda: np.concatenate([np.repeat(lvl.edge_is_boundary, 2),
                                                                      np.zeros(C, bool)])
    child._cache["vec_closed"] = lambda: np.concatenate([lvl.vertex_edge_count, lvl.face_sizes,
                                                         np.where(lvl.edge_is_boundary, 3, 4)])
    return child



@dataclass(frozen=True)
class _Masks:
    """Per-element mask coefficients of one step (see subdivide)."""
    vw: np.ndarray          # (E,) edge point: weight of each end vertex
    fw: np.ndarray          # (E,) edge point: weight of each adjacent face point
    ws: np.ndarray          # (V,) vertex point: weight of the smooth mask
    wc: np.ndarray          # (V,) ... of the crease mask
    wk: np.ndarray          # (V,) ... of the corner mask
    crease_end: np.ndarray  # (2E,) edge end (e, k) is one of the crease mask's two edges at edges[e, k]


def _general_table(lvl: Level, m: _Masks) -> Table:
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


class _QuadLayout:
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
        # from the parent level (viewer.subdiv.refine.child_topology); its other edges, the halves,
        # are started by corners 4q and 4q + 3 only, whose opposite and previous corners follow each
        # other from c ^ 2 on: one gather of the pair
        inner_rows = lvl._cache.pop("inner_edge_rows", None)
        fv_pairs = item_windows(fv, 2) if inner_rows is not None else None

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
        rest = E - F if inner_rows is not None else E
        tail = idx[tail_start:].reshape(E - head, 6)
        edge_rows(head, rest, tail[:rest - head])
        if inner_rows is not None:
            inner_rows(tail[rest - head:])
        if head:
            cols = np.empty((head, 6), np.int64)
            edge_rows(0, head, cols)
            idx[edge_start:tail_start] = _cut_boundary_rows(cols, bnd)   # a boundary edge point reads its ends alone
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

    def table(self, m: _Masks) -> Table:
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


def _quad_table(lvl: Level, m: _Masks) -> Table:
    """The vertex table of an all-quad level, each entry once, assembled without sorting (its layout
    kept with the level's topology: a sharpness edit makes only the weights).

    Quads make the masks' face points explicit: around a vertex of valence n with ring edges e_i and
    opposite vertices o_i, the smooth mask is
        v: (n-2)/n + 1/(4n),   e_i: (1 + 2/4)/n^2 (each in two faces),   o_i: 1/(4 n^2),
    and an edge point reads its ends and the two other vertices of each adjacent quad.
    """
    return lvl._c("quad_table_layout", lambda: _QuadLayout(lvl)).table(m)


def ring_groups(lvl: Level):
    """The vertices grouped by ring size k and by closed (interior) or open (boundary) ring: first
    ``(vertices in no face, 0)``, then per group ``(v (m,), k, closed, corners (m, k), edges (m, k or
    k+1), nbr (m, k or k+1), crease_at (m, k or k+1))``: the ring's corners, its edges in ring order
    (an open ring's closing edge last), the edge neighbours and the edge end (2e + end) of each edge
    at v.  Topology alone."""
    off, ring = lvl.ring
    k_of = np.diff(off)
    bnd = lvl.vertex_boundary
    ring_nbr = lvl.ring_fan[0]          # the far end of each ring position's edge 0
    corner_end = lvl.corner_end
    yield np.flatnonzero(k_of == 0), 0
    for k in small_values(k_of[k_of > 0]):
        k = int(k)
        for closed in (True, False):
            v = np.flatnonzero((k_of == k) & (bnd != closed))
            if v.size == 0:
                continue
            pos = off[v][:, None] + np.arange(k)[None, :]
            corners = np.take(ring, pos)
            edges = np.take(lvl.corner_edge, corners)
            nbr = np.take(ring_nbr, pos)
            ends = np.take(corner_end, corners)
            if not closed:
                last = lvl.prev_corner(corners[:, -1])   # its edge runs from the closing neighbour to v
                edges = np.concatenate([edges, np.take(lvl.corner_edge, last)[:, None]], axis=1)
                nbr = np.concatenate([nbr, np.take(lvl.face_indices, last)[:, None]], axis=1)
                ends = np.concatenate([ends, (np.take(corner_end, last) ^ 1)[:, None]], axis=1)
            yield v, k, closed, corners, edges, nbr, ends


def _child_ring(lvl: Level):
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
        ring[2 * C:tail_start] = _cut_boundary_rows(quad, bnd)
    return offsets, ring


def _cut_boundary_rows(rows: np.ndarray, bnd: np.ndarray) -> np.ndarray:
    """The entries of ``rows`` ((m, w): the rows of edges 0 .. m-1, written as if every edge were
    interior) row after row, the rows of the boundary edges ``bnd`` cut to their first two."""
    keep = np.ones(rows.shape, bool)
    keep[bnd, 2:] = False
    return rows.reshape(-1)[keep.reshape(-1)]     # boolean indexing: much faster than np.compress


def limit_rules(lvl: Level) -> np.ndarray:
    """(V,) limit rule per vertex at this level: any remaining sharpness counts as infinitely sharp."""
    n_sharp = np.bincount(np.take(lvl.edges, np.flatnonzero(lvl.edge_sharpness > 0), axis=0).reshape(-1),
                          minlength=lvl.num_vertices)
    rule = rules.vertex_rule(lvl.vertex_sharpness, n_sharp.astype(np.int64))
    rule = np.where(lvl.vertex_face_count == 0, np.int8(rules.CORNER), rule)
    return rule.astype(np.int8)
