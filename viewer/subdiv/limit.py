"""Limit stencils at the final level: limit positions, two limit tangents per normal slot, and the
face-corner sums used where a tangent plane does not exist.

Per vertex the limit rule is taken from the level's (decayed) sharpness, any remaining sharpness
counting as infinitely sharp (as OpenSubdiv does):

    smooth / dart (valence n != 2)   position (n^2 v + 4 sum e_i + sum f_i) / (n (n+5)),
                                      tangents: the subdominant eigenvectors (cos-weighted rings)
    crease                            position 2/3 v + 1/6 (a + b); per sector: along the crease
                                      (a - b)/2, across the sector's faces (Biermann et al. 2000)
    corner                            position v; normal = normalized sum over the sector's faces of
                                      the face-corner normals (e_i - v) x (e_{i+1} - v)
    smooth valence 2                  position v; normal = normalized sum of the two faces' normals
                                      (their corner normals at v cancel)
    crease sector of a single face    tangents (e0 - e1)/2 and 3 (e0 + e1 - 2 v): the osculating plane
                                      of the crease curve (a cubic B-spline), the one-sided tangent
                                      plane at every level; plus the face-corner sum of that face
                                      (twice its area vector), which orients the normal and replaces
                                      it where the crease runs straight through v (see limit_normals)
    regular slot of a sharp vertex    normalized sum of its sector normals; at an interior crease
                                      vertex of valence 2 (two one-face sectors on one crease, whose
                                      normals are opposite) the normalized sum of its two faces' normals

Every face must be a quad (any level >= 1).  f_i is the vertex of face i opposite the centre.

Per frame, ``limit_normals`` combines a slot's tangents t1, t2 and corner sum cc into N_L; the
shader shaders/limit_normals.comp applies the same rule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import rules
from .refine import limit_rules
from .sectors import Sectors, compute_sectors, fan_positions
from .tables import RowBlocks, Table, from_triplets
from .topology import Level


# A tangent cross |t1 x t2| at most this times |t1|^2 + |t2|^2 counts as zero where the slot also has
# a corner sum (only crease sectors of one face have both).  Keep equal to FLAT_CREASE in
# shaders/limit_normals.comp.
FLAT_CREASE = 1e-3


def limit_normals(t1: np.ndarray, t2: np.ndarray, cc: np.ndarray) -> np.ndarray:
    """(slots, 3) unit N_L from the slots' limit tangents t1, t2 and corner-normal sums cc.

    Smooth, dart and crease sectors of two or more faces have tangents and no corner sum: N_L is
    t1 x t2.  Corner-rule slots and smooth valence-2 vertices have a corner sum and no tangents: N_L
    is cc.  A crease sector of a single face has both: t1 x t2 = 3 (e0 - v) x (e1 - v) spans the
    crease curve's osculating plane, turned to the side of cc (the face's own normal, so that a face
    whose angle at v exceeds 180 degrees keeps its orientation), and cc is used instead where the
    crease runs straight through v: there e0 + e1 - 2 v vanishes, and the tangent cross with it.

    "Vanishes" is |t1 x t2| <= FLAT_CREASE (|t1|^2 + |t2|^2).  For t1 = (e0 - e1)/2, t2 = 3 (e0 + e1 - 2 v)
    and a crease that turns by the angle a at v, the left side is about 3 sin(a) times the right
    side's |t1|^2, so cc takes over below a turn of about FLAT_CREASE / 3 (0.02 degrees).  The
    threshold is set by the GPU: there the level-L positions carry float32 round-off of about 5e-8
    of the model size, so the second difference of an exactly straight crease is noise of that size
    in a random direction, and the ratio above reads about 5e-8 times the model size over the
    crease's edge length at level L (measured on llvmpipe: up to 7e-5 at level 8 for a model three
    edges wide).  It reaches 1e-3 only for edges shorter than about 5e-5 of the model size, far
    finer than any level the GPU can hold, while a crease that really turns keeps its exact tangent
    plane.  Where cc is zero (a degenerate face) the tangents are used whatever their size; slots
    with neither give 0.  The numpy reference uses the same threshold, though its float64 would
    need none, so that both backends pick the same branch.
    """
    t1 = np.asarray(t1, np.float64)
    t2 = np.asarray(t2, np.float64)
    cc = np.asarray(cc, np.float64)
    tc = np.cross(t1, t2)
    tc_len = np.linalg.norm(tc, axis=-1)
    cc_len = np.linalg.norm(cc, axis=-1)
    scale = np.sum(t1 * t1, axis=-1) + np.sum(t2 * t2, axis=-1)
    use_cc = (cc_len > 0) & (tc_len <= FLAT_CREASE * scale)
    flip = np.sum(tc * cc, axis=-1) < 0
    tc = np.where(flip[..., None], -tc, tc)
    n = np.where(use_cc[..., None], cc, tc)
    n_len = np.where(use_cc, cc_len, tc_len)
    return n / np.where(n_len > 0, n_len, 1.0)[..., None]


@dataclass(frozen=True)
class LimitTables:
    position: Table            # V rows <- V
    tangent1: Table            # slots <- V
    tangent2: Table            # slots <- V
    corner_normal: Table       # slots <- corners (sum of corner crosses)
    regular_from_sectors: Table  # slots <- slots
    rules: np.ndarray          # (V,) int8
    sectors: Sectors


def build_limit(lvl: Level, sec: Sectors | None = None) -> LimitTables:
    if (lvl.face_sizes != 4).any():
        raise ValueError("limit stencils need an all-quad level (level >= 1)")
    sec = compute_sectors(lvl) if sec is None else sec
    V = lvl.num_vertices
    rule = limit_rules(lvl)
    fv = lvl.face_indices
    ring = sec.ring_corners
    nxt, prv = lvl.corner_next, lvl.corner_prev
    edges = lvl.edges
    nfaces = np.diff(sec.ring_offsets)
    svert = sec.sector_vertex
    sslot = sec.sector_slot
    k = sec.sector_faces

    def fan(which, n, closing):
        """(m, n+1) edge neighbours and (m, n) opposite face vertices of the n-face fans `which`."""
        pos = fan_positions(sec, which[:, None], np.arange(n)[None, :])
        corners = ring[pos]
        e = lvl.corner_edge[corners]
        last = lvl.corner_edge[prv[corners[:, -1]]] if closing else e[:, 0]
        e = np.concatenate([e, last[:, None]], axis=1)
        nbr = edges[e].sum(axis=2) - svert[which][:, None]
        return nbr, fv[nxt[nxt[corners]]]

    num_slots = sec.num_slots
    position = RowBlocks(V, V)
    tangent1 = RowBlocks(num_slots, V)
    tangent2 = RowBlocks(num_slots, V)
    smooth_v = ((rule == rules.SMOOTH) | (rule == rules.DART)) & (nfaces > 2)
    corner_like_v = (rule == rules.CORNER) | (((rule == rules.SMOOTH) | (rule == rules.DART)) & (nfaces <= 2))
    diag = np.where(corner_like_v | (nfaces == 0), 1.0, 0.0)

    # smooth / dart sectors (one per vertex, cyclic)
    smooth_s = smooth_v[svert]
    for n in np.unique(k[smooth_s]):
        n = int(n)
        which = np.nonzero(smooth_s & (k == n))[0]
        v = svert[which]
        slot = sslot[which]
        nbr, opp = fan(which, n, closing=False)
        sw, ew, fw = rules.smooth_limit_weights(n)
        diag[v] = sw
        cols = np.concatenate([nbr[:, :n], opp], axis=1)
        position.add(v, cols, np.concatenate([np.full(n, ew), np.full(n, fw)]))
        tew, tfw = rules.smooth_tangent_weights(n)
        tangent1.add(slot, cols, np.concatenate([tew, tfw]))
        tangent2.add(slot, cols, np.concatenate([np.roll(tew, 1), np.roll(tfw, 1)]))

    # crease vertices: position from the two sharp neighbours, tangents per sector
    crease_v = rule == rules.CREASE
    ends_v = edges.ravel()
    ends_e = np.repeat(np.arange(lvl.num_edges), 2)
    sharp_end = (lvl.edge_sharpness[ends_e] > 0) & crease_v[ends_v]
    diag = np.where(crease_v, 2.0 / 3.0, diag)
    # the two sharp neighbours of each crease vertex (edge ends grouped by vertex)
    cv = ends_v[sharp_end]
    order = np.argsort(cv, kind="stable")
    cv = cv[order]
    nb = (edges[ends_e[sharp_end]].sum(axis=1) - ends_v[sharp_end])[order]
    position.add(cv[0::2], np.stack([nb[0::2], nb[1::2]], axis=1), np.array([1.0, 1.0]) / 6.0)
    crease_s = crease_v[svert]
    for n in np.unique(k[crease_s & (k > 0)]):
        n = int(n)
        which = np.nonzero(crease_s & (k == n))[0]
        v = svert[which]
        slot = sslot[which]
        nbr, opp = fan(which, n, closing=True)
        tangent1.add(slot, nbr[:, [0, n]], np.array([0.5, -0.5]))
        vw, ew, fw = rules.crease_cross_tangent_weights(n)
        if n == 1:
            # one face: the crease curve's second difference 3 (e0 + e1 - 2 v); the face's far
            # vertex has weight 0.  t1 x t2 = 3 (e0 - v) x (e1 - v), the face-corner normal at v.
            tangent2.add(slot, np.concatenate([v[:, None], nbr], axis=1), np.concatenate([[vw], ew]))
            continue
        cols = np.concatenate([v[:, None], nbr, opp], axis=1)
        tangent2.add(slot, cols, np.concatenate([[vw], ew, fw]))

    position.add(np.arange(V), np.arange(V)[:, None], diag[:, None])
    position, tangent1, tangent2 = position.build(), tangent1.build(), tangent2.build()

    # corner-normal sums: every face corner of a corner-rule sector.  At a smooth vertex with two
    # faces the two corner normals cancel exactly ((e0 - v) x (e1 - v) + (e1 - v) x (e0 - v) = 0):
    # there the sum runs over all corners of the faces, for a quad twice its area vector.  A crease
    # sector of one face gets that sum of its face too, beside its tangents: the per-frame rule
    # (limit_normals above) orients the tangent cross by it, and uses it where the
    # crease runs straight through v and the tangent cross vanishes.
    pos_vertex = svert[sec.ring_sector]
    corner_pos = (rule == rules.CORNER)[pos_vertex]
    rows = [sslot[sec.ring_sector[corner_pos]]]
    cols = [ring[corner_pos]]
    two = (corner_like_v & (rule != rules.CORNER))[pos_vertex] | (crease_s & (k == 1))[sec.ring_sector]
    c2 = ring[two]
    face_corners = lvl.face_offsets[lvl.corner_face[c2]][:, None] + np.arange(4)[None, :]
    rows.append(np.repeat(sslot[sec.ring_sector[two]], 4))
    cols.append(face_corners.ravel())
    # an interior crease vertex of valence 2 has two one-face sectors on the same crease: their
    # normals are opposite (both sheets touch the crease's osculating plane), so its regular slot
    # gets its own normal, the sum over all corners of its two faces (as a smooth valence-2 vertex)
    pocket_v = crease_v & (sec.vertex_sectors == 2) & (nfaces == 2)
    pocket = pocket_v[svert[sec.ring_sector]]
    face_corners = lvl.face_offsets[lvl.corner_face[ring[pocket]]][:, None] + np.arange(4)[None, :]
    rows.append(np.repeat(svert[sec.ring_sector[pocket]], 4))
    cols.append(face_corners.ravel())
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    cn = from_triplets(rows, cols, np.ones(rows.shape[0]), num_slots, lvl.num_corners)

    # regular slot of a sharp vertex: sum of its sector normals; every other slot (and the regular
    # slot of an interior crease vertex of valence 2): itself
    sharp_sec = sec.sharp[svert]
    summed = sharp_sec & ~pocket_v[svert]
    own = np.nonzero(~sec.sharp | pocket_v)[0]
    rows = np.concatenate([own, sslot[sharp_sec], svert[summed]])
    cols = np.concatenate([own, sslot[sharp_sec], sslot[summed]])
    reg = from_triplets(rows, cols, np.ones(rows.shape[0]), num_slots, num_slots)
    return LimitTables(position, tangent1, tangent2, cn, reg, rule, sec)
