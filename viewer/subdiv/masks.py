"""The masks of one refinement step at a level: per edge point and per vertex point, the weights of
the rules (viewer.subdiv.rules) that apply there, for Catmull-Clark and Loop (OpenSubdiv's Sdc
layer, applied to a whole level at once).

A step's masks are one record (``Masks``) of per-element coefficients, the same for both schemes:

    face point of f      (Catmull-Clark) the mean of its vertices, whatever the sharpness: no
                         coefficient (the assembly writes 1/size)
    edge point of e      vw[e] on each end, fw[e] on each adjacent face point (Catmull-Clark) or
                         opposite vertex (Loop); a crease is the midpoint (vw 1/2, fw 0), a smooth
                         edge the scheme's smooth mask, a semi-sharp edge whose child halves are not
                         both sharp the blend of the two with its sharpness
    vertex point of v    ws[v] x the smooth mask + wc[v] x the crease mask (3/4 v + 1/8 of the two
                         crease edges' far ends, the edge ends marked in crease_end) + wk[v] x the
                         corner mask (v); parent and child rules blend with the mean sharpness of
                         the features that become smooth in this step (DeRose et al. 1998)

What the smooth masks read (face points, ring vertices) and how a mask becomes table rows is the
table assembly's (viewer.subdiv.assembly); the numbering of the child is the child topology's
(viewer.subdiv.quad_children, viewer.subdiv.triangle_children).  Nothing here knows either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..indexing import union_values
from . import rules
from .rules import F32
from .topology import Level



@dataclass(frozen=True)
class Masks:
    """Per-element mask coefficients of one step (float64 weights)."""
    vw: np.ndarray          # (E,) edge point: weight of each end vertex
    fw: np.ndarray          # (E,) edge point: weight of each adjacent face point (Loop: opposite vertex)
    ws: np.ndarray          # (V,) vertex point: weight of the smooth mask
    wc: np.ndarray          # (V,) ... of the crease mask
    wk: np.ndarray          # (V,) ... of the corner mask
    crease_end: np.ndarray  # (2E,) edge end (e, k) is one of the crease mask's two edges at edges[e, k]


def child_sharpness(lvl: Level, method: str):
    """(2E,) float32 sharpness of the child half-edges (half 2e+k at vertex edges[e, k]) and (V,) child
    vertex sharpness, decayed by ``method`` (uniform | chaikin; viewer.subdiv.rules)."""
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


def catmark_masks(lvl: Level, half_s: np.ndarray, child_vs: np.ndarray, smooth_triangles: bool) -> Masks:
    """The Catmull-Clark masks of one step from the child sharpness (``child_sharpness``).

    ``smooth_triangles``: the "smooth triangles" edge mask (0.47 per adjacent triangle) where the
    level has triangles; a level of quads (every level after the first) has none."""
    E = lvl.num_edges
    if smooth_triangles and not is_quad_level(lvl):
        # the smooth mask reads the triangles at each edge
        cface = lvl.corner_face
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
    return Masks(vw, fw, *vertex_mask_weights(lvl, half_s, child_vs))


def loop_masks(lvl: Level, half_s: np.ndarray, child_vs: np.ndarray) -> Masks:
    """The Loop masks of one step from the child sharpness (``child_sharpness``): the smooth edge
    mask 3/8 (v0 + v1) + 1/8 (o0 + o1), the transitions as for Catmull-Clark (as OpenSubdiv)."""
    E = lvl.num_edges
    vw, fw = edge_mask_weights(lvl, half_s, np.full(E, rules.LOOP_SMOOTH_EDGE_VERTEX),
                                np.full(E, rules.LOOP_SMOOTH_EDGE_OPPOSITE))
    return Masks(vw, fw, *vertex_mask_weights(lvl, half_s, child_vs))


def is_quad_level(lvl: Level) -> bool:
    """Whether every face of the level is a quad (or it has none: the quad table's identity rows)."""
    return lvl.face_size == 4 or lvl.num_faces == 0


def limit_rules(lvl: Level) -> np.ndarray:
    """(V,) limit rule per vertex at this level: any remaining sharpness counts as infinitely sharp."""
    n_sharp = np.bincount(np.take(lvl.edges, np.flatnonzero(lvl.edge_sharpness > 0), axis=0).reshape(-1),
                          minlength=lvl.num_vertices)
    rule = rules.vertex_rule(lvl.vertex_sharpness, n_sharp.astype(np.int64))
    rule = np.where(lvl.vertex_face_count == 0, np.int8(rules.CORNER), rule)
    return rule.astype(np.int8)
