"""Loop limit stencils at the final level (every face a triangle): limit positions, two limit
tangents per sector and the face-corner sums used where a tangent plane does not exist.  The same
tables as viewer.subdiv.limit gives for Catmull-Clark (``LimitTables``), from Loop's limit masks
(OpenSubdiv's Sdc Loop masks); any sharpness left at the level counts as infinitely sharp.

    smooth / dart, n faces       position (1 - n w) v + w sum e_i,  w = 1 / (n + 3 / (8 gamma)),
                                 gamma = (5/8 - (3/8 + 1/4 cos(2 pi / n))^2) / n  (1/12 for n = 6);
                                 tangents sum cos(2 pi i / n) e_i and sum sin(2 pi i / n) e_i
    crease                       position 2/3 v + 1/6 (a + b); per sector of k faces (edges e_0 .. e_k,
                                 e_0 and e_k on the crease): along (e_0 - e_k)/2, across, into the
                                 sector:  k = 1: 3 (e_0 + e_1 - 2 v)     k = 2: 3 (e_1 - v)
                                 k = 3: sqrt(3) (e_1 + e_2 - v - (e_0 + e_3)/2)
                                 k > 3: -3 sin(t) (e_0 + e_k) + 6 (1 - cos t) sum sin(i t) e_i, t = pi/k
    corner                       position v; per sector the sum of its face-corner normals
    smooth, 2 faces              position from the smooth mask (as OpenSubdiv; no special case for
                                 Loop); its tangents are parallel, so the normal is the sum over all
                                 corners of its two faces (their corner normals at v cancel)
    crease sector of one face    the tangents above for k = 1 (the osculating plane of the crease
                                 curve, a cubic B-spline as for Catmull-Clark) plus the face's corner sum

The tangent along the crease is taken as (e_0 - e_k)/2 rather than OpenSubdiv's 3 (e_0 - e_k)/2, so
that a crease sector of one face has exactly the tangents of Catmull-Clark's (the rule that picks
the corner sum where the crease runs straight, viewer.shading.limit_normals, compares their sizes);
normals do not depend on the scale.
"""

from __future__ import annotations

import numpy as np

from ..indexing import small_values
from . import rules
from .limit import LimitTables, corner_sum_table, fan_pieces, fan_runs
from .masks import limit_rules
from .sectors import Sectors, compute_sectors, fan_block
from .tables import PieceBlocks
from .topology import Level


def smooth_limit_weights(num_faces) -> tuple[np.ndarray, np.ndarray]:
    """(self, per edge neighbour) of Loop's smooth limit position mask for n faces."""
    n = np.maximum(np.asarray(num_faces, dtype=np.float64), 1.0)
    beta = 0.25 * np.cos(2.0 * np.pi / n) + 0.375
    gamma = (0.625 - beta * beta) / n
    ew = np.where(n == 6, 1.0 / 12.0, 1.0 / (n + 3.0 / (8.0 * gamma)))
    return np.where(n == 6, 0.5, 1.0 - ew * n), ew


def smooth_tangent_weights(num_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """Edge weights (each (n,)) of the two limit tangents of a smooth vertex with n faces."""
    a = 2.0 * np.pi * np.arange(int(num_faces)) / int(num_faces)
    return np.cos(a), np.sin(a)


def crease_cross_tangent_weights(num_faces: int) -> tuple[float, np.ndarray]:
    """Tangent across a crease into a span of k faces (edges 0..k, 0 and k on the crease):
    (self weight, edge weights (k+1,))."""
    k = int(num_faces)
    ew = np.zeros(k + 1)
    if k == 1:
        ew[:] = 3.0
        return -6.0, ew
    if k == 2:
        ew[1] = 3.0
        return -3.0, ew
    if k == 3:
        r3 = np.sqrt(3.0)
        ew[:] = [-r3 / 2, r3, r3, -r3 / 2]
        return -r3, ew
    t = np.pi / k
    ew[0] = ew[k] = -3.0 * np.sin(t)
    ew[1:k] = -6.0 * (np.cos(t) - 1.0) * np.sin(np.arange(1, k) * t)
    return 0.0, ew


def build_loop_limit(lvl: Level, sec: Sectors | None = None) -> LimitTables:
    if (lvl.face_sizes != 3).any():
        raise ValueError("Loop limit stencils need a level of triangles")
    sec = compute_sectors(lvl) if sec is None else sec
    V = lvl.num_vertices
    rule = limit_rules(lvl)
    ring = sec.ring_corners
    fv = lvl.face_indices
    ring_nbr = lvl.ring_neighbours
    edges = lvl.edges
    nfaces = np.diff(sec.ring_offsets)
    svert = sec.sector_vertex
    k = sec.sector_faces
    num_sectors = len(svert)

    def fan(which, n, closing):
        """(m, n+1) edge neighbours of the n-face fans `which` (the last one repeats the first
        unless ``closing``)."""
        pos = fan_block(sec, which, n)
        nbr = np.empty((which.shape[0], n + 1), np.int64)
        nbr[:, :n] = np.take(ring_nbr, pos)          # the far ends of the positions' edges 0
        nbr[:, n] = fv[lvl.prev_corner(ring[pos[:, -1]])] if closing else nbr[:, 0]
        return nbr

    # The fused table (LimitTables.fused): every row one block, the limit position's columns with
    # its own vertex last, smooth rows [ring, v], crease rows [a, b, v] (then, at a crease vertex of
    # one sector, its tangents' columns), the others [v] (weight 1, or 0 where no rule applies); its
    # tangent channels are the tangents of a vertex of one sector.  The tangent tables' rows are
    # sectors, each in one block: those of vertices of one sector (the fused rows' tangents), and
    # (sharp*) those of the sectors of sharp vertices (vertices of several sectors)
    fused = PieceBlocks(V, V, channels=3)
    tangent1, tangent2 = PieceBlocks(num_sectors, V), PieceBlocks(num_sectors, V)
    sharp1, sharp2 = PieceBlocks(num_sectors, V), PieceBlocks(num_sectors, V)
    one_sector = sec.vertex_sectors == 1
    smoothish = (rule == rules.SMOOTH) | (rule == rules.DART)
    plain = np.ones(V, bool)

    # smooth / dart sectors (one per vertex, cyclic); tangents only where they span a plane.  The
    # fans that do not wrap around their ring (all but some darts') are read in place, runs of them
    # at consecutive vertices (most regular vertices) as ranges (as viewer.subdiv.limit.build_limit)
    smooth_s = np.flatnonzero(smoothish[svert] & (k > 0))
    smooth_k = k[smooth_s]
    for n in small_values(smooth_k):
        n = int(n)
        which = smooth_s[smooth_k == n]
        v = svert[which]
        plain[v] = False
        sw, ew = smooth_limit_weights(n)
        wp = np.concatenate([np.full(n, float(ew)), [sw]])
        t1, t2 = smooth_tangent_weights(n)
        # (a smooth vertex of two faces has no tangent plane: tangents 0, its corner sums are used)
        wf = np.stack([wp, np.append(t1, 0.0), np.append(t2, 0.0)], axis=1) if n > 2 else \
            np.stack([wp, np.zeros(n + 1), np.zeros(n + 1)], axis=1)
        start = sec.sector_start[which]
        wraps = start + n > np.take(sec.ring_offsets[1:], v)
        parts = []
        if wraps.any():
            wrapped = np.flatnonzero(wraps)
            parts.append((which[wrapped], v[wrapped], fan(which[wrapped], n, closing=False)[:, :n]))
        runs, others = fan_runs(which, v, start, n, wraps)
        for lo, hi in runs:
            parts.append((range(int(which[lo]), int(which[hi - 1]) + 1), range(int(v[lo]), int(v[hi - 1]) + 1),
                          (ring_nbr, range(int(start[lo]), int(start[hi - 1]) + n, n))))
        if others is not None:
            which, v, start = which[others], v[others], start[others]
        if which.size:
            parts.append((which, v, (ring_nbr, start)))
        for sectors_of, u, nbr in parts:
            nbr = fan_pieces(range(n), nbr, None, n)
            fused.add(u, nbr + [u], wf)
            if n > 2:
                tangent1.add(sectors_of, nbr, t1)
                tangent2.add(sectors_of, nbr, t2)

    # crease vertices: position from the two sharp neighbours, tangents per sector
    crease_v = rule == rules.CREASE
    # the two sharp neighbours of each crease vertex: the ends of the sharp edges, edge by edge, at
    # crease vertices, grouped by vertex (in that order)
    ends = np.take(edges, np.flatnonzero(lvl.edge_sharpness > 0), axis=0)
    ends_v, ends_nb = ends.ravel(), ends[:, ::-1].ravel()
    at_crease = crease_v[ends_v]
    cv = ends_v[at_crease]
    order = np.argsort(cv, kind="stable")
    cv = cv[order]
    nb = ends_nb[at_crease][order]
    plain[cv[0::2]] = False
    crease_cols = np.stack([nb[0::2], nb[1::2], cv[0::2]], axis=1)
    crease_w = np.concatenate([np.array([1.0, 1.0]) / 6.0, [2.0 / 3.0]])
    crease_multi = ~one_sector[cv[0::2]]      # their tangents are their sectors' (other slots)
    fused.add(cv[0::2][crease_multi], [crease_cols[crease_multi]], np.stack([crease_w, [0] * 3, [0] * 3], axis=1))
    crease_s = crease_v[svert]
    for n in np.unique(k[crease_s & (k > 0)]):
        n = int(n)
        which = np.nonzero(crease_s & (k == n))[0]
        v = svert[which]
        nbr = fan(which, n, closing=True)
        t1_cols = nbr[:, [0, n]]
        vw, ew = crease_cross_tangent_weights(n)
        t2_w = np.concatenate([[vw], ew])
        own = one_sector[v]
        for part, t1, t2 in ((own, tangent1, tangent2), (~own, sharp1, sharp2)):
            if part.any():
                t1.add(which[part], [t1_cols[part]], np.array([0.5, -0.5]))
                t2.add(which[part], [v[part], nbr[part]], t2_w)
        # a crease vertex of one sector (on a boundary): [a, b, v | the tangents' columns] in one row
        if own.any():
            u = v[own]
            at = np.searchsorted(cv, u)           # (each crease vertex twice in cv, in order)
            w = np.zeros((3 + 2 + t2_w.shape[0], 3))
            w[:3, 0] = crease_w
            w[3:5, 1] = [0.5, -0.5]
            w[5:, 2] = t2_w
            fused.add(u, [np.stack([nb[at], nb[at + 1], u], axis=1), t1_cols[own], u, nbr[own]], w)

    rest = np.flatnonzero(plain)
    rest_w = np.where((rule == rules.CORNER) | (nfaces == 0), 1.0, 0.0)[rest][:, None]
    fused.add(rest, [rest], np.stack([rest_w, np.zeros_like(rest_w), np.zeros_like(rest_w)], axis=2))
    # the tangent tables are built when used (LimitTables.tangents_over); the limit position table
    # is the fused table's first channel, a view of its weights (a crease vertex of one sector has
    # zero-weight entries there for the columns of its tangents)
    fused = fused.build()
    position = fused.channel(0)

    # corner-normal sums: every face corner of a corner-rule sector; all corners of the faces of a
    # smooth vertex with two faces and of a crease sector of one face (see the module docstring)
    corner_s = np.flatnonzero((rule == rules.CORNER)[svert])
    two_s = np.flatnonzero((smoothish & (nfaces <= 2))[svert] | (crease_s & (k == 1)))
    corner_sum = corner_sum_table(lvl, sec, corner_s, two_s)
    return LimitTables(position, tangent1.joined(sharp1), tangent2.joined(sharp2), corner_sum, rule, sec, fused,
                       sharp_tangents=(sharp1, sharp2))
