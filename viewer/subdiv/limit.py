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
    crease sector of a single face    normal = that face's normal (no cross tangent where the crease
                                      runs straight through v)

Every face must be a quad (any level >= 1).  f_i is the vertex of face i opposite the centre.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import rules
from .refine import limit_rules
from .sectors import Sectors, compute_sectors, fan_positions
from .tables import RowBlocks, Table, from_triplets
from .topology import Level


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
    for n in np.unique(k[crease_s & (k > 1)]):
        n = int(n)
        which = np.nonzero(crease_s & (k == n))[0]
        v = svert[which]
        slot = sslot[which]
        nbr, opp = fan(which, n, closing=True)
        tangent1.add(slot, nbr[:, [0, n]], np.array([0.5, -0.5]))
        vw, ew, fw = rules.crease_cross_tangent_weights(n)
        cols = np.concatenate([v[:, None], nbr, opp], axis=1)
        tangent2.add(slot, cols, np.concatenate([[vw], ew, fw]))

    position.add(np.arange(V), np.arange(V)[:, None], diag[:, None])
    position, tangent1, tangent2 = position.build(), tangent1.build(), tangent2.build()

    # corner-normal sums: every face corner of a corner-rule sector.  At a smooth vertex with two
    # faces the two corner normals cancel exactly ((e0 - v) x (e1 - v) + (e1 - v) x (e0 - v) = 0), and
    # a crease sector of one face has no cross tangent when the crease runs straight through v; there
    # the sum runs over all corners of the faces: for a quad that is twice its area vector.
    pos_vertex = svert[sec.ring_sector]
    corner_pos = (rule == rules.CORNER)[pos_vertex]
    rows = [sslot[sec.ring_sector[corner_pos]]]
    cols = [ring[corner_pos]]
    two = (corner_like_v & (rule != rules.CORNER))[pos_vertex] | (crease_s & (k == 1))[sec.ring_sector]
    c2 = ring[two]
    face_corners = lvl.face_offsets[lvl.corner_face[c2]][:, None] + np.arange(4)[None, :]
    rows.append(np.repeat(sslot[sec.ring_sector[two]], 4))
    cols.append(face_corners.ravel())
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    cn = from_triplets(rows, cols, np.ones(rows.shape[0]), num_slots, lvl.num_corners)

    # regular slot of a sharp vertex: sum of its sector normals; every other slot: itself
    sharp_sec = sec.sharp[svert]
    rows = np.concatenate([np.nonzero(~sec.sharp)[0], sslot[sharp_sec], svert[sharp_sec]])
    cols = np.concatenate([np.nonzero(~sec.sharp)[0], sslot[sharp_sec], sslot[sharp_sec]])
    reg = from_triplets(rows, cols, np.ones(rows.shape[0]), num_slots, num_slots)
    return LimitTables(position, tangent1, tangent2, cn, reg, rule, sec)
