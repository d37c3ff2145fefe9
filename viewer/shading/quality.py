"""Measures of a normal field at the display level, for checking the paper's claims.

roughness: second differences of the normal field along the mesh lines through regular vertices,
    |N(a) - 2 N(v) + N(b)| for the opposite neighbours a, b of a valence-4 vertex v (both lines),
    as the root mean square over the vertices of a region.  A smoother field has smaller values.
deviation: the angle (degrees) between a field and N_L per face corner, averaged over a region.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from ..subdiv.topology import Level


def rings_around(lvl: Level, seeds: np.ndarray, rings: int) -> np.ndarray:
    """(V,) bool: vertices within `rings` edge steps of the seed vertices."""
    V = lvl.num_vertices
    e = lvl.edges
    adj = sparse.csr_matrix((np.ones(2 * len(e)), (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(V, V))
    mark = np.zeros(V, bool)
    mark[seeds] = True
    for _ in range(rings):
        mark |= (adj @ mark.astype(float)) > 0
    return mark


def roughness(lvl: Level, vertex_normals: np.ndarray, region: np.ndarray) -> float:
    """RMS second difference of unit vertex normals along mesh lines through regular vertices in region."""
    off, ring = lvl.ring
    n = np.diff(off)
    regular = (n == 4) & ~lvl.vertex_boundary & region
    v = np.nonzero(regular)[0]
    if v.size == 0:
        return 0.0
    corners = ring[off[v][:, None] + np.arange(4)[None, :]]
    nbr = lvl.edges[lvl.corner_edge[corners]].sum(axis=2) - v[:, None]
    N = vertex_normals
    d1 = N[nbr[:, 0]] + N[nbr[:, 2]] - 2 * N[v]
    d2 = N[nbr[:, 1]] + N[nbr[:, 3]] - 2 * N[v]
    sq = np.concatenate([np.sum(d1 * d1, axis=1), np.sum(d2 * d2, axis=1)])
    return float(np.sqrt(sq.mean()))


def deviation(field: np.ndarray, limit: np.ndarray, mask: np.ndarray) -> float:
    """Mean angle in degrees between two per-corner fields over the masked corners."""
    c = np.clip(np.sum(field[mask] * limit[mask], axis=1), -1.0, 1.0)
    return float(np.degrees(np.arccos(c)).mean()) if c.size else 0.0
