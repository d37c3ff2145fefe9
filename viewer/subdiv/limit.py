"""Limit stencils at the final level: limit positions, two limit tangents per sector, and the
face-corner sums used where a tangent plane does not exist.

Per vertex the limit rule is taken from the level's (decayed) sharpness, any remaining sharpness
counting as infinitely sharp (as OpenSubdiv does):

    smooth / dart (valence n != 2)   position (n^2 v + 4 sum e_i + sum f_i) / (n (n+5)),
                                      tangents: the subdominant eigenvectors (cos-weighted rings)
    crease                            position 2/3 v + 1/6 (a + b); per sector: along the crease
                                      (a - b)/2, across the sector's faces (Biermann et al. 2000)
    corner                            position v; per sector the sum over its faces of the
                                      face-corner normals (e_i - v) x (e_{i+1} - v)
    smooth valence 2                  position v; the sum over all corners of the two faces (their
                                      corner normals at v cancel): twice the sum of their area vectors
    crease sector of a single face    tangents (e0 - e1)/2 and 3 (e0 + e1 - 2 v): the osculating plane
                                      of the crease curve (a cubic B-spline), the one-sided tangent
                                      plane at every level; plus the face-corner sum of that face
                                      (twice its area vector), which orients the normal and replaces
                                      it where the crease runs straight through v

Every face must be a quad (any level >= 1).  f_i is the vertex of face i opposite the centre.  The
tables' rows are sectors (viewer.subdiv.sectors); how a sector's tangents and corner sum become
its limit normal, and which normal slot shows it, is shading (viewer.shading.limit_normals).
"""

from __future__ import annotations

import numpy as np

from ..indexing import run_index, small_values
from . import rules
from .refine import limit_rules
from .sectors import Sectors, compute_sectors, fan_block, fan_positions
from .patched import PatchedTable, take_rows
from .tables import ChannelTable, PieceBlocks, Table, few_triplets, relabel_rows
from .topology import Level


class LimitTables:
    """The limit tables of one level:

    position     Table, V rows <- V
    tangent1     Table, sectors <- V (empty rows where no tangent plane is used)
    tangent2     Table, sectors <- V
    corner_sum   Table, sectors <- face corners (sum of corner crosses; empty rows elsewhere)
    rules        (V,) int8
    sectors      Sectors
    fused        ChannelTable or None: V rows <- V, three weights per entry: the limit position and
                 the tangent1 and tangent2 rows of the vertex's sector where it has one sector
                 (tangents 0 at the others), so that an evaluator reads each position once for all
                 three (None: not made)

    The tangent tables may be given as RowBlocks or PieceBlocks: they are built on first use, or
    with other rows by ``tangents_over`` (how shading gets them over its normal slots without
    building them twice).  Blocks built by ``tangents_over`` are let go (their staged columns and
    index arrays are among the largest arrays the limit tables hold, and the plan build goes on
    long after): the tables by sector are then read back from the tables ``tangents_over`` made.

    sharp_tangents (with ``fused``): the tangent blocks of the sectors of sharp vertices (vertices
    of several sectors) alone, for ``tangents_over_slots``: over the normal slots, the rows of
    every other sector are the fused table's tangent channels (the vertex's own row), so only
    these rows are built there.
    """

    def __init__(self, position: Table, tangent1, tangent2, corner_sum: Table, rules: np.ndarray,
                 sectors: Sectors, fused: ChannelTable | None = None, sharp_tangents: tuple | None = None):
        self.position, self.corner_sum, self.rules, self.sectors, self.fused = position, corner_sum, rules, sectors, fused
        # each tangent: PieceBlocks (RowBlocks), a Table by sector, or (row_of, the table over those rows)
        self._tangents = [tangent1, tangent2]
        self._sharp_tangents = sharp_tangents

    def _tangent(self, i: int) -> Table:
        t = self._tangents[i]
        if isinstance(t, PieceBlocks):
            t = self._tangents[i] = t.build()
        elif isinstance(t, tuple):
            t = self._tangents[i] = take_rows(t[1], t[0])
        return t

    @property
    def tangent1(self) -> Table:
        return self._tangent(0)

    @property
    def tangent2(self) -> Table:
        return self._tangent(1)

    def tangents_over(self, row_of: np.ndarray, num_rows: int) -> tuple[Table, Table]:
        """tangent1 and tangent2 with sector s's row as row ``row_of[s]`` of ``num_rows``
        (``relabel_rows`` of them)."""
        row_of = np.asarray(row_of, np.int64)
        tables = []
        for i, t in enumerate(self._tangents):
            if isinstance(t, PieceBlocks):
                table = t.build(row_of, num_rows)
                self._tangents[i] = (row_of, table)
            else:
                table = relabel_rows(self._tangent(i), row_of, num_rows)
            tables.append(table)
        return tuple(tables)

    def tangents_over_slots(self, row_of: np.ndarray, num_rows: int) -> tuple:
        """tangent1 and tangent2 over the normal slots (``row_of``: the slot of each sector, a
        vertex's own where it has one sector, as viewer.shading.slots numbers them; ``num_rows``
        slots), as ``tangents_over`` gives them, made as patched tables: row v of a vertex of one
        sector is row v of the fused table's tangent channel (its tangent row, with zero weights
        on the fused row's other columns), and only the rows of sharp vertices are built (their
        sectors' rows, and their own slots' rows, empty).  Without a fused table, or where
        ``row_of`` is not so, ``tangents_over``."""
        row_of = np.asarray(row_of, np.int64)
        sec, fused = self.sectors, self.fused
        V = sec.vertex_sectors.shape[0]
        if self._sharp_tangents is None or num_rows < V:
            return self.tangents_over(row_of, num_rows)
        sharp = sec.sharp
        sharp_s = np.take(sharp, sec.sector_vertex)
        own = ~sharp_s
        if not np.array_equal(row_of[own], sec.sector_vertex[own]):
            return self.tangents_over(row_of, num_rows)
        sector_rows = row_of[sharp_s]
        ordered = np.sort(sector_rows)
        if ordered.size and (ordered[0] < V or (ordered[1:] == ordered[:-1]).any()):
            return self.tangents_over(row_of, num_rows)
        rows = np.concatenate([np.flatnonzero(sharp), ordered])
        at = np.zeros(row_of.shape[0], np.int64)          # each sharp sector's row in the patch
        at[sharp_s] = np.searchsorted(rows, sector_rows)
        out = []
        for j, blocks in enumerate(self._sharp_tangents):
            out.append(PatchedTable(fused.channel(j + 1), rows, blocks.build(at, rows.shape[0]), num_rows))
        return tuple(out)


# the fewest fans written as one run (a run costs a few slice copies per table whatever its length;
# at levels >= 2 most regular vertices are in runs of thousands)
MIN_RUN = 256


def fan_runs(which: np.ndarray, v: np.ndarray, start: np.ndarray, n: int, wraps: np.ndarray):
    """The runs of at least MIN_RUN of the n-face fans of sectors ``which`` (increasing) at vertices
    ``v``, first ring positions ``start``, that do not wrap (``wraps`` False) and whose sectors,
    vertices and positions each follow the fan before (one after, one after, n after): a list of
    (lo, hi) ranges of the arrays, and the indices of the other fans that do not wrap (None: all
    fans, none wrapping).  A run's first and last fans are left to the others: a vertex of two
    sectors (sector s ends a run, s + 1 starts the next) then has both in one block, as the
    others' table rows always were."""
    m = which.shape[0]
    any_wraps = bool(wraps.any())
    runs = []
    if m >= MIN_RUN + 2:
        follows = np.diff(which) == 1
        follows &= np.diff(v) == 1
        follows &= np.diff(start) == n
        if any_wraps:
            follows &= ~(wraps[1:] | wraps[:-1])
        breaks = np.flatnonzero(~follows) + 1
        lo = np.concatenate([[0], breaks]) + 1
        hi = np.concatenate([breaks, [m]]) - 1
        runs = [(int(lo[i]), int(hi[i])) for i in np.flatnonzero(hi - lo >= MIN_RUN)]
    if not runs and not any_wraps:
        return [], None
    others = ~wraps
    for a, b in runs:
        others[a:b] = False
    return runs, np.flatnonzero(others)


def fan_pieces(columns, nbr, opp, n: int) -> list:
    """PieceBlocks pieces of the columns ``columns`` (increasing) of [edge neighbours 0..n-1,
    opposite vertices 0..n-1] of some n-face fans, one piece per run of consecutive columns in each
    half; ``nbr`` and ``opp`` each (values, positions) of fans that do not wrap (positions: each
    fan's first, an array or a range), or (m, n) arrays."""
    pieces = []
    columns = [int(c) for c in columns]
    lo = 0
    while lo < len(columns):
        hi = lo + 1
        while hi < len(columns) and columns[hi] == columns[hi - 1] + 1 and columns[hi] != n:
            hi += 1
        half, j = (nbr, columns[lo]) if columns[lo] < n else (opp, columns[lo] - n)
        w = hi - lo
        if not isinstance(half, tuple):
            pieces.append(half[:, j:j + w])
        elif isinstance(half[1], range):
            pieces.append((half[0], range(half[1].start + j, half[1].stop + j, half[1].step), w))
        else:
            pieces.append((half[0], half[1] + j if j else half[1], w))
        lo = hi
    return pieces


def build_limit(lvl: Level, sec: Sectors | None = None) -> LimitTables:
    if (lvl.face_sizes != 4).any():
        raise ValueError("limit stencils need an all-quad level (level >= 1)")
    sec = compute_sectors(lvl) if sec is None else sec
    V = lvl.num_vertices
    rule = limit_rules(lvl)
    fv = lvl.face_indices
    ring = sec.ring_corners
    edges = lvl.edges
    nfaces = np.diff(sec.ring_offsets)
    svert = sec.sector_vertex
    k = sec.sector_faces
    num_sectors = len(svert)
    ring_nbr, ring_opp = lvl.ring_fan

    def fan(which, n, closing):
        """(m, n+1) edge neighbours and (m, n) opposite face vertices of the n-face fans `which`.

        The edge neighbour of ring corner c is the next vertex of its face (corner_edge[c] runs
        from v to it), the opposite vertex the one after that (Level.ring_fan)."""
        pos = fan_block(sec, which, n)
        nbr = np.empty((which.shape[0], n + 1), np.int64)
        nbr[:, :n] = np.take(ring_nbr, pos)
        nbr[:, n] = fv[lvl.prev_corner(ring[pos[:, -1]])] if closing else nbr[:, 0]
        return nbr, np.take(ring_opp, pos)

    # the tangent rows of the sectors of vertices of one sector, and (sharp*) those of the sectors of
    # sharp vertices (vertices of several sectors)
    tangent1, tangent2 = PieceBlocks(num_sectors, V), PieceBlocks(num_sectors, V)
    sharp1, sharp2 = PieceBlocks(num_sectors, V), PieceBlocks(num_sectors, V)
    fused = PieceBlocks(V, V, channels=3)
    one_sector = sec.vertex_sectors == 1
    smoothish = (rule == rules.SMOOTH) | (rule == rules.DART)
    smooth_v = smoothish & (nfaces > 2)
    corner_like_v = (rule == rules.CORNER) | (smoothish & (nfaces <= 2))
    # every row of the fused table is one block, its own vertex first: smooth rows [v, ring,
    # opposite], crease rows [v, a, b] (then, at a crease vertex of one sector, its tangents'
    # columns), the others [v] (weight 1, or 0 where no rule applies)
    plain = np.ones(V, bool)

    # smooth / dart sectors (one per vertex, cyclic)
    smooth_s = np.flatnonzero(smooth_v[svert])
    smooth_k = k[smooth_s]
    for n in small_values(smooth_k):
        n = int(n)
        which = smooth_s[smooth_k == n]
        v = svert[which]
        plain[v] = False
        sw, ew, fw = rules.smooth_limit_weights(n)
        wp = np.concatenate([[sw], np.full(n, ew), np.full(n, fw)])
        tew, tfw = rules.smooth_tangent_weights(n)
        w1 = np.concatenate([tew, tfw])
        w2 = np.concatenate([np.roll(tew, 1), np.roll(tfw, 1)])
        wf = np.stack([wp, np.concatenate([[0.0], w1]), np.concatenate([[0.0], w2])], axis=1)
        tangents = [(table, w, np.flatnonzero(w != 0.0))        # valence 4: two edge weights are 0
                    for table, w in ((tangent1, w1), (tangent2, w2))]
        # the fans that do not wrap around their ring (all but some darts') are read in place (from
        # each fan's first ring position on); runs of them at consecutive vertices (most regular
        # vertices) as ranges
        start = sec.sector_start[which]
        wraps = start + n > np.take(sec.ring_offsets[1:], v)
        parts = []
        if wraps.any():
            wrapped = np.flatnonzero(wraps)
            pos = fan_block(sec, which[wrapped], n)
            parts.append((which[wrapped], v[wrapped], np.take(ring_nbr, pos), np.take(ring_opp, pos)))
        runs, others = fan_runs(which, v, start, n, wraps)
        for lo, hi in runs:
            at = range(int(start[lo]), int(start[hi - 1]) + n, n)
            parts.append((range(int(which[lo]), int(which[hi - 1]) + 1), range(int(v[lo]), int(v[hi - 1]) + 1),
                          (ring_nbr, at), (ring_opp, at)))
        if others is not None:
            which, v, start = which[others], v[others], start[others]
        if which.size:
            parts.append((which, v, (ring_nbr, start), (ring_opp, start)))
        for sectors_of, u, nbr, opp in parts:
            for table, w, used in tangents:
                table.add(sectors_of, fan_pieces(used, nbr, opp, n), w[used])
            fused.add(u, [u] + fan_pieces(range(2 * n), nbr, opp, n), wf)

    # crease vertices: position from the two sharp neighbours, tangents per sector
    crease_v = rule == rules.CREASE
    # the two sharp neighbours of each crease vertex: the ends of the sharp edges, edge by edge, at
    # crease vertices, grouped by vertex (in that order)
    se = np.flatnonzero(lvl.edge_sharpness > 0)
    ends = np.take(edges, se, axis=0)
    ends_v, ends_nb = ends.ravel(), ends[:, ::-1].ravel()
    at_crease = crease_v[ends_v]
    cv = ends_v[at_crease]
    order = np.argsort(cv, kind="stable")
    cv = cv[order]
    nb = ends_nb[at_crease][order]
    plain[cv[0::2]] = False
    crease_cols = np.stack([cv[0::2], nb[0::2], nb[1::2]], axis=1)
    crease_w = np.array([4.0, 1.0, 1.0]) / 6.0
    crease_multi = ~one_sector[cv[0::2]]      # their tangents are their sectors' (other slots)
    fused.add(cv[0::2][crease_multi], [crease_cols[crease_multi]], np.stack([crease_w, [0] * 3, [0] * 3], axis=1))
    crease_s = crease_v[svert]
    for n in small_values(k[crease_s & (k > 0)]):
        n = int(n)
        which = np.flatnonzero(crease_s & (k == n))
        v = svert[which]
        nbr, opp = fan(which, n, closing=True)
        t1_cols = nbr[:, [0, n]]
        vw, ew, fw = rules.crease_cross_tangent_weights(n)
        if n == 1:
            # one face: the crease curve's second difference 3 (e0 + e1 - 2 v); the face's far
            # vertex has weight 0.  t1 x t2 = 3 (e0 - v) x (e1 - v), the face-corner normal at v.
            t2_cols, t2_w = [v, nbr], np.concatenate([[vw], ew])
        else:
            t2_cols, t2_w = [v, nbr, opp], np.concatenate([[vw], ew, fw])
        # the sectors of vertices of one sector (their rows are in the fused table too) apart from
        # those of sharp vertices (LimitTables.tangents_over_slots)
        own = one_sector[v]
        for part, t1, t2 in ((own, tangent1, tangent2), (~own, sharp1, sharp2)):
            if part.any():
                t1.add(which[part], [t1_cols[part]], np.array([0.5, -0.5]))
                t2.add(which[part], [c[part] for c in t2_cols], t2_w)
        # a crease vertex of one sector: [v, a, b | the tangents' columns] in one fused row
        if own.any():
            u = v[own]
            pos_row = position_rows_of_crease(u, cv, nb)
            w = np.zeros((3 + 2 + t2_w.shape[0], 3))
            w[:3, 0] = crease_w
            w[3:5, 1] = [0.5, -0.5]
            w[5:, 2] = t2_w
            fused.add(u, [pos_row, t1_cols[own]] + [c[own] for c in t2_cols], w)

    rest = np.flatnonzero(plain)
    rest_w = np.where(corner_like_v | (nfaces == 0), 1.0, 0.0)[rest][:, None]
    fused.add(rest, [rest], np.stack([rest_w, np.zeros_like(rest_w), np.zeros_like(rest_w)], axis=2))
    # the tangent tables are built when used (LimitTables.tangents_over); the limit position table
    # is the fused table's first channel, a view of its weights (a crease vertex of one sector has
    # zero-weight entries there for the columns of its tangents)
    fused = fused.build()
    position = fused.channel(0)

    # corner-normal sums: every face corner of a corner-rule sector.  At a smooth vertex with two
    # faces the two corner normals cancel exactly ((e0 - v) x (e1 - v) + (e1 - v) x (e0 - v) = 0):
    # there the sum runs over all corners of the faces, for a quad twice its area vector.  A crease
    # sector of one face gets that sum of its face too, beside its tangents (see the docstring).
    corner_s = np.flatnonzero((rule == rules.CORNER)[svert])
    two_s = np.flatnonzero((corner_like_v & (rule != rules.CORNER))[svert] | (crease_s & (k == 1)))
    corner_sum = corner_sum_table(lvl, sec, corner_s, two_s)
    return LimitTables(position, tangent1.joined(sharp1), tangent2.joined(sharp2), corner_sum, rule, sec, fused,
                       sharp_tangents=(sharp1, sharp2))


def corner_sum_table(lvl: Level, sec: Sectors, corner_sectors: np.ndarray, face_sectors: np.ndarray) -> Table:
    """Rows: sectors; inputs: face corners; weight 1: the sum of the face-corner crosses of every
    corner of the sectors ``corner_sectors``, and of every corner of the faces of the sectors
    ``face_sectors`` (few sectors: their ring positions are listed sector by sector)."""
    rows, cols = [], []
    for s_ids, whole_face in ((corner_sectors, False), (face_sectors, True)):
        n = sec.sector_faces[s_ids]
        s_of = np.repeat(s_ids, n)
        corners = sec.ring_corners[fan_positions(sec, s_of, run_index(n))]
        if whole_face:
            ids = face_corner_ids(lvl, corners)
            rows.append(np.repeat(s_of, ids.shape[1]))
            cols.append(ids.ravel())
        else:
            rows.append(s_of)
            cols.append(corners)
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    return few_triplets(rows, cols, np.ones(rows.shape[0]), sec.sector_vertex.shape[0], lvl.num_corners)


def position_rows_of_crease(u: np.ndarray, cv: np.ndarray, nb: np.ndarray) -> np.ndarray:
    """(m, 3) [v, a, b] of crease vertices ``u``: cv (sorted, each crease vertex twice) and nb
    their sharp neighbours, as build_limit groups them."""
    at = np.searchsorted(cv, u)
    return np.stack([u, nb[at], nb[at + 1]], axis=1)


def face_corner_ids(lvl: Level, corners: np.ndarray) -> np.ndarray:
    """(m, n) the corners of the faces of the given corners, at a level whose faces all have n
    corners (quads after a Catmull-Clark step, triangles after a Loop step)."""
    n = int(lvl.face_sizes[0]) if lvl.num_faces else 4
    return lvl.face_offsets[lvl.corner_face[corners]][:, None] + np.arange(n)[None, :]
