"""Sectors: the maximal fans of faces around a vertex not separated by an interior edge of s > 0.

A boundary edge only ends a fan.  A vertex with two or more sectors is a *sharp vertex*.  Sectors
are numbered vertex by vertex, in ring order; the limit tangents of a crease are taken per sector
(viewer.subdiv.limit), and shading gives each sector of a sharp vertex its own normal slot
(viewer.shading.slots).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..indexing import csr_items, offsets_from_sizes, run_ranges, unique_values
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
    """Sectors of every vertex of a level from its (decayed) edge sharpness.

    A sector starts at every ring position whose edge 0 is an interior edge of s > 0 and at the
    first position of a boundary vertex's ring (a *split*).  Most vertices have no split: their one
    sector is their ring, so only the (few) vertices with splits are looked at position by position.
    """
    s = lvl.edge_sharpness if sharpness is None else sharpness
    offsets, ring = lvl.ring
    V = lvl.num_vertices
    C = ring.shape[0]
    counts = np.diff(offsets)
    # the positions whose edge 0 is an interior edge of s > 0: the ring positions of the two corners
    # that start each such edge (the sharp edges are few: the boundary test on them alone)
    sharp_e = np.flatnonzero(s > 0)
    interior_sharp = sharp_e[~np.take(lvl.edge_is_boundary, sharp_e)]
    split_pos = ring_positions(lvl, np.take(lvl.edge_corners, interior_sharp, axis=0).reshape(-1))
    boundary_v = lvl.vertex_boundary
    bv = np.flatnonzero(boundary_v & (counts > 0))
    split_pos = unique_values(np.concatenate([split_pos, offsets[bv]]))   # sorted, distinct
    split_v = np.take(lvl.face_indices, np.take(ring, split_pos))          # the vertex of each position
    m = np.bincount(split_v, minlength=V)                                   # splits per vertex
    # sectors per vertex: its splits, one where it has faces but no split (0 faces: no split)
    nsec = np.maximum(m, counts > 0)
    sec_base = offsets_from_sizes(nsec)
    S = int(sec_base[-1])
    ring_sector = np.repeat(sec_base[:-1], counts)        # the first sector of each position's vertex
    one_each = S == V and bool(counts.all())             # every vertex one sector
    if one_each:
        # one sector per vertex (the common case where no vertex is sharp): sector v is vertex v's
        sector_vertex = np.arange(V, dtype=np.int64)
        sector_start = offsets[:-1].copy()
        sector_faces = counts.copy()
    else:
        sector_vertex = np.repeat(np.arange(V), nsec)     # (then per sector by it: a gather is faster than a repeat)
        sector_start = np.take(offsets, sector_vertex)   # ring start (for vertices without splits)
        sector_faces = np.take(counts, sector_vertex)
    if split_pos.size:
        # vertices with splits: the j-th split (from 0) of v starts sector sec_base[v] + j; positions
        # before v's first split belong to its last sector (the fan wraps around the ring)
        special = np.flatnonzero(m > 0)
        c = counts[special]
        pos = csr_items(offsets, special)
        is_split = np.zeros(C, bool)
        is_split[split_pos] = True
        cs = np.cumsum(is_split[pos])
        first = offsets_from_sizes(c)[:-1]
        before = np.concatenate([[0], cs])[first]                 # splits of earlier special vertices
        vm = np.repeat(m[special], c)
        local = cs - np.repeat(before, c)
        local = np.where(local == 0, vm, local) - 1
        ring_sector[pos] = np.repeat(sec_base[special], c) + local
        rank = np.arange(split_pos.shape[0]) - np.searchsorted(split_v, split_v, side="left")
        split_sector = sec_base[split_v] + rank
        sector_start[split_sector] = split_pos
        # the faces of the sectors of those vertices (the others': their vertex's): the positions of
        # each (sorted) sector counted
        own = run_ranges(sec_base[special], m[special])
        sector_faces[own] = np.bincount(np.searchsorted(own, ring_sector[pos]), minlength=own.shape[0])
    # interior vertices of one split (a dart) or none: cyclic; per vertex, then per sector
    cyclic_v = ~boundary_v & (m <= 1)
    sector_cyclic = cyclic_v if one_each else np.take(cyclic_v, sector_vertex)
    # a corner's sector: its vertex's one sector (its vertex, where every vertex has one), but at
    # vertices with splits
    corner_sector = np.array(lvl.face_indices, np.int64) if one_each else np.take(sec_base[:-1], lvl.face_indices)
    if split_pos.size:
        corner_sector[np.take(ring, pos)] = ring_sector[pos]
    return Sectors(offsets, ring, ring_sector, corner_sector, sector_vertex, sector_start, sector_faces,
                   sector_cyclic, nsec)


def ring_positions(lvl: Level, corners: np.ndarray) -> np.ndarray:
    """The ring positions of a few corners (``Level.ring_position`` where the level has made it;
    else each is looked for in its vertex's ring: every position of those rings compared at once,
    each corner found at exactly one)."""
    corners = np.asarray(corners, np.int64)
    made = lvl.made("ring_position")
    if made is not None:
        return np.take(made, corners)
    offsets, ring = lvl.ring
    v = np.take(lvl.face_indices, corners)
    start = offsets[v]
    n = offsets[v + 1] - start
    candidates = run_ranges(start, n)
    return candidates[np.take(ring, candidates) == np.repeat(corners, n)]


def fan_positions(sec: Sectors, which: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Absolute ring positions of face j (0-based, wrapping for cyclic fans) of sectors `which`."""
    v = sec.sector_vertex[which]
    start = sec.ring_offsets[v]
    n = sec.ring_offsets[v + 1] - start
    return start + (sec.sector_start[which] - start + j) % n


def fan_block(sec: Sectors, which: np.ndarray, n: int) -> np.ndarray:
    """(m, n) absolute ring positions of faces 0..n-1 of the sectors `which` (as fan_positions with
    j = 0..n-1; only the fans that wrap around their ring are wrapped)."""
    start = sec.sector_start[which]
    pos = start[:, None] + np.arange(n)[None, :]
    v = sec.sector_vertex[which]
    over = np.flatnonzero(start + n > sec.ring_offsets[v + 1])
    if over.size:
        p, u = pos[over], v[over]
        end = sec.ring_offsets[u + 1][:, None]
        pos[over] = np.where(p >= end, p - (end - sec.ring_offsets[u][:, None]), p)
    return pos
