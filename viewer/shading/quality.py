"""Measures of a normal field at the display level L: what ``semisharp metrics`` reports and the
README's claims table is made of.

Roughness (how far a normal field is from varying linearly)
    Along the mesh lines of level L: for every interior vertex v with four faces, the two lines
    a - v - b through opposite edges, each on both of its sides, give the second difference

        d = N(a) - 2 N(v) + N(b)           (unit normals; |d| is 0 where N changes linearly)

           a
           |   f_i        The side of the line a - v - b holding faces f_i and f_{i+1}: every normal
      -----v-----  e_{i+1}  is read from the slot its vertex uses in those faces (the sector slot at a
           |   f_{i+1}    sharp vertex, SPEC §4), so a line running along a crease measures each side
           b              of the crease on its own.

    A side is left out where v's two faces on it lie in different sectors (the line crosses a sharp
    edge at v: a jump of the normal there is wanted, not roughness).  On a Loop level the lines run
    through the interior vertices with six faces, through opposite edges e_i and e_{i+3}, with three
    faces on each side (``valence=6``).  ``roughness`` is the root mean
    square of |d| over the lines whose middle vertex lies in a region (``line_roughness``;
    ``roughness`` is the same for one normal per vertex, without sectors).  It is measured at the level-L
    vertices, so it depends on L: for a smooth field it falls about fourfold per level (d ~ h^2),
    where the field has a kink (N_L at an extraordinary point) only about twofold (d ~ h); compare
    values at the same level only.  Smaller is smoother.

Angle
    ``angles`` gives the angle in degrees between two per-corner fields (N_B and N_L), summarised
    over a region's face corners by its mean and maximum.

Regions
    ``rings_around`` marks the vertices within a number of edge rings of seed vertices.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from ..subdiv.topology import Level
from .slots import Slots


def rings_around(lvl: Level, seeds: np.ndarray, rings: int) -> np.ndarray:
    """(V,) bool: vertices within `rings` edge steps of the seed vertices."""
    V = lvl.num_vertices
    e = lvl.edges
    adj = sparse.csr_matrix((np.ones(2 * len(e)), (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(V, V))
    mark = np.zeros(V, bool)
    mark[np.asarray(seeds, dtype=np.int64)] = True
    for _ in range(rings):
        mark |= (adj @ mark.astype(float)) > 0
    return mark


def slot_vertices(slots: Slots) -> np.ndarray:
    """(slots,) the vertex of every normal slot of a level: regular slot v is vertex v's, a sector
    slot its sector's vertex."""
    V = slots.num_vertices
    out = np.empty(slots.num_slots, np.int64)
    out[:V] = np.arange(V)
    own = slots.sector_slot >= V
    out[slots.sector_slot[own]] = slots.sectors.sector_vertex[own]
    return out


def normal_lines(lvl: Level, slots: Slots, valence: int = 4) -> np.ndarray:
    """(n, 4) int64 rows (slot of a, slot of v, slot of b, v): every side of every mesh line a - v - b
    through an interior vertex v of the regular valence (4 faces for Catmull-Clark; 6 for Loop,
    whose lines run through opposite edges i and i+3 with three faces on each side), not crossing a
    sharp edge at v and not touching a hole (see the module docstring)."""
    n, half = int(valence), int(valence) // 2
    off, ring = lvl.ring
    count = np.diff(off)
    v = np.nonzero((count == n) & ~lvl.vertex_boundary)[0]
    if v.size == 0:
        return np.zeros((0, 4), np.int64)
    c = ring[off[v][:, None] + np.arange(n)[None, :]]        # (m, n) corners c_0 .. c_{n-1} around v
    side = [np.roll(c, -j, axis=1) for j in range(half)]     # c_i .. c_{i+half-1}: the faces of one side
    a = lvl.corner_next[c]                                    # corner at a_i in face f_i
    b = lvl.corner_prev[side[-1]]                             # corner at a_{i+half} in face f_{i+half-1}
    sector = slots.sectors.corner_sector
    same_side = np.logical_and.reduce([sector[s_] == sector[c] for s_ in side])
    holes = np.logical_or.reduce([lvl.face_holes[lvl.corner_face[s_]] for s_ in side])
    keep = same_side & ~holes
    slot = slots.corner_slot
    rows = np.stack([slot[a], slot[c], slot[b], np.broadcast_to(v[:, None], c.shape)], axis=2)
    return rows[keep].astype(np.int64)


def line_roughness(lines: np.ndarray, slot_normals: np.ndarray, region: np.ndarray | None = None) -> float | None:
    """Root mean square of |N(a) - 2 N(v) + N(b)| over the lines (``normal_lines``) whose middle vertex
    is in ``region`` ((V,) bool; None: all); None where no line is left."""
    if region is not None:
        lines = lines[region[lines[:, 3]]]
    if lines.shape[0] == 0:
        return None
    n = slot_normals
    d = n[lines[:, 0]] - 2.0 * n[lines[:, 1]] + n[lines[:, 2]]
    return float(np.sqrt(np.mean(np.sum(d * d, axis=1))))


def blended_slot_normals(limit: np.ndarray, subdivided: np.ndarray, weights: np.ndarray,
                         slot_vertex: np.ndarray, p: float) -> np.ndarray:
    """(slots, 3) N_B per slot: normalize((1 - b^p) N_L + b^p N_S) with the slot's vertex's b."""
    bp = np.power(np.clip(weights[slot_vertex], 0.0, 1.0), p)[:, None]
    n = (1.0 - bp) * limit + bp * subdivided
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(length > 0, length, 1.0)


def angles(field: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """(n,) angle in degrees between two fields of unit vectors, row by row (atan2: exact near 0)."""
    cross = np.linalg.norm(np.cross(field, reference), axis=1)
    dot = np.sum(field * reference, axis=1)
    return np.degrees(np.arctan2(cross, dot))


def deviation(field: np.ndarray, limit: np.ndarray, mask: np.ndarray) -> float:
    """Mean angle in degrees between two per-corner fields over the masked corners."""
    a = angles(field[mask], limit[mask])
    return float(a.mean()) if a.size else 0.0


def roughness(lvl: Level, vertex_normals: np.ndarray, region: np.ndarray, valence: int = 4) -> float:
    """The same measure for one normal per vertex (no sectors; for fields without sharp edges): the
    RMS second difference along the mesh lines through the regular interior vertices in ``region``
    (valence 4, two lines; 6 for Loop, three lines), each line counted once."""
    n, half = int(valence), int(valence) // 2
    off, ring = lvl.ring
    count = np.diff(off)
    regular = (count == n) & ~lvl.vertex_boundary & region
    v = np.nonzero(regular)[0]
    if v.size == 0:
        return 0.0
    corners = ring[off[v][:, None] + np.arange(n)[None, :]]
    nbr = lvl.edges[lvl.corner_edge[corners]].sum(axis=2) - v[:, None]
    N = vertex_normals
    d = [N[nbr[:, i]] + N[nbr[:, i + half]] - 2 * N[v] for i in range(half)]
    sq = np.concatenate([np.sum(di * di, axis=1) for di in d])
    return float(np.sqrt(sq.mean()))
