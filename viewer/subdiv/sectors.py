"""Sectors: the maximal fans of faces around a vertex not separated by an interior edge of s > 0.

A boundary edge only ends a fan.  A vertex with two or more sectors is a *sharp vertex*.  Sectors
are numbered vertex by vertex, in ring order; the limit tangents of a crease are taken per sector
(viewer.subdiv.limit), and shading gives each sector of a sharp vertex its own normal slot
(viewer.shading.slots).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..indexing import offsets_from_sizes
from .topology import Level


@dataclass(frozen=True)
class Sectors:
    ring_offsets: np.ndarray     # (V+1,)
    ring_corners: np.ndarray     # (C,) corners in counter-clockwise ring order per vertex
    ring_sector: np.ndarray      # (C,) sector id (global) of each ring position
    corner_sector: np.ndarray    # (C,) sector id of each corner (indexed by corner id)
    sector_vertex: np.ndarray    # (S,) vertex of each sector
    sector_start: np.ndarray     # (S,) ring position (absolute index into ring_corners) of its first face
    sector_faces: np.ndarray     # (S,) number of faces in the sector
    sector_cyclic: np.ndarray    # (S,) True for the single sector of an interior vertex with no sharp edge
    vertex_sectors: np.ndarray   # (V,) number of sectors (0 for a vertex without faces)

    @property
    def sharp(self) -> np.ndarray:
        """(V,) True where the vertex has two or more sectors."""
        return self.vertex_sectors >= 2





def compute_sectors(lvl: Level, sharpness: np.ndarray | None = None) -> Sectors:
    """Sectors of every vertex of a level from its (decayed) edge sharpness."""
    s = lvl.edge_sharpness if sharpness is None else sharpness
    offsets, ring = lvl.ring
    V = lvl.num_vertices
    C = ring.shape[0]
    vert_of_pos = np.repeat(np.arange(V), np.diff(offsets))
    lead = lvl.corner_edge[ring]                       # edge 0 of the face at this ring position
    interior_sharp = (s > 0) & ~lvl.edge_is_boundary
    split = interior_sharp[lead]
    boundary_v = lvl.vertex_boundary
    is_first = np.zeros(C, bool)
    is_first[offsets[:-1][np.diff(offsets) > 0]] = True
    split |= is_first & boundary_v[vert_of_pos]
    cs = np.cumsum(split)
    base = np.concatenate([[0], cs])[offsets[:-1]]          # splits before each vertex's ring
    local = cs - base[vert_of_pos]                            # 1-based sector index, 0 before the first split
    m = np.bincount(vert_of_pos, weights=split, minlength=V).astype(np.int64)
    nsec = np.where(np.diff(offsets) > 0, np.maximum(m, 1), 0)
    local = np.where(local == 0, np.where(m[vert_of_pos] > 0, m[vert_of_pos], 1), local) - 1
    sec_base = offsets_from_sizes(nsec)
    ring_sector = sec_base[vert_of_pos] + local
    S = int(sec_base[-1])
    sector_vertex = np.repeat(np.arange(V), nsec)
    sector_faces = np.bincount(ring_sector, minlength=S)
    # first ring position of each sector: the split position (or the ring start when there is none)
    sector_start = np.zeros(S, np.int64)
    pos = np.arange(C)
    has_split = m[vert_of_pos] > 0
    sector_start[ring_sector[split]] = pos[split]
    nosplit_first = is_first & ~has_split
    sector_start[ring_sector[nosplit_first]] = pos[nosplit_first]
    sector_cyclic = (~boundary_v[sector_vertex]) & (m[sector_vertex] <= 1)
    corner_sector = np.empty(C, np.int64)
    corner_sector[ring] = ring_sector
    return Sectors(offsets, ring, ring_sector, corner_sector, sector_vertex, sector_start, sector_faces,
                   sector_cyclic, nsec)


def fan_positions(sec: Sectors, which: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Absolute ring positions of face j (0-based, wrapping for cyclic fans) of sectors `which`."""
    v = sec.sector_vertex[which]
    start = sec.ring_offsets[v]
    n = sec.ring_offsets[v + 1] - start
    return start + (sec.sector_start[which] - start + j) % n
