"""Normal-slot tables: the position masks re-targeted at normal slots by region matching (SPEC §4).

A child slot's stencil is its vertex's geometric mask.  For each parent vertex p the mask uses, the
entry reads the slot of p whose sector contains every parent face that (a) contains a child face of
the child slot's region and (b) is incident to p.  If those faces fall into several sectors of p the
entry is split evenly over those sectors' slots; it reads p's regular slot when the faces are all of
p's faces or when none qualifies.  Only sharp parent vertices (two or more sectors) need the search:
every other vertex has one slot, its regular one.
"""

from __future__ import annotations

import numpy as np

from ..indexing import run_index, unique_values
from .slots import Slots
from ..subdiv.tables import Table, from_triplets
from ..subdiv.topology import Level


def slot_regions(slots: Slots, corner_to_face: np.ndarray, needed: np.ndarray | None = None):
    """(slot, face) pairs: for every slot of a level (or only the slots marked in ``needed``), the
    faces ``corner_to_face[c]`` of the corners c in its region (all corners of the vertex for a
    regular slot, the sector's corners for a sector slot)."""
    sec = slots.sectors
    V = sec.vertex_sectors.shape[0]
    counts = np.diff(sec.ring_offsets)
    if needed is None:
        pos = np.arange(sec.ring_corners.shape[0])
    else:
        # ring positions of the vertices that own a needed slot (a regular one or a sector one)
        wanted = needed[:V].copy()
        wanted[sec.sector_vertex[needed[slots.sector_slot]]] = True
        v = np.nonzero(wanted)[0]
        c = counts[v]
        pos = np.repeat(sec.ring_offsets[v], c) + run_index(c)
    vert = np.searchsorted(sec.ring_offsets, pos, side="right") - 1
    faces = corner_to_face[sec.ring_corners[pos]]
    sharp_pos = sec.sharp[vert]
    slot = np.concatenate([vert, slots.sector_slot[sec.ring_sector[pos[sharp_pos]]]])
    faces = np.concatenate([faces, faces[sharp_pos]])
    if needed is not None:
        keep = needed[slot]
        slot, faces = slot[keep], faces[keep]
    return slot, faces


def slot_table(mask: Table, target: Slots, target_corner_to_source_face: np.ndarray,
               source: Level, source_slots: Slots) -> Table:
    """Re-target a vertex mask (target vertices <- source vertices) at normal slots.

    Rows: target slots (a target vertex's regular slot and sector slots all use its mask row);
    inputs: source slots.  ``target_corner_to_source_face[c]`` is the source face that holds the
    target level's corner c (its parent face for a refinement step; its own face for a limit).
    """
    target_sec, source_sec = target.sectors, source_slots.sectors
    nt = target.num_slots
    # every slot takes its vertex's mask row: the regular slots are the mask's rows as they are, the
    # sector slots (few) copies of their vertex's row
    sector_vertex = target_sec.sector_vertex[target_sec.sharp[target_sec.sector_vertex]]
    counts = np.diff(mask.offsets)[sector_vertex]
    within = run_index(counts)
    ent = np.repeat(mask.offsets[sector_vertex], counts) + within
    entry_offsets = np.concatenate([mask.offsets, mask.nnz + np.cumsum(counts)]).astype(np.int64)  # (nt + 1,)
    p = np.concatenate([mask.indices, mask.indices[ent]])
    w = np.concatenate([mask.weights, mask.weights[ent]])
    # entries are in row order; each becomes one output entry, or several where it is split over sectors
    cols, weights = p, w          # fresh arrays (concatenate copies): safe to modify
    fanout = False
    split_e = split_c = split_w = None
    sharp_idx = np.nonzero(source_sec.sharp[p])[0]
    if sharp_idx.size:
        r_s = np.searchsorted(entry_offsets, sharp_idx, side="right") - 1
        p_s, w_s = p[sharp_idx], w[sharp_idx]
        entry = np.arange(r_s.shape[0])
        # faces of the regions of the slots involved, as source faces, unique per slot
        needed = np.zeros(nt, bool)
        needed[r_s] = True
        reg_slot, reg_face = slot_regions(target, target_corner_to_source_face, needed)
        key = unique_values(reg_slot * np.int64(source.num_faces) + reg_face)
        reg_slot, reg_face = key // source.num_faces, key % source.num_faces
        r_off = np.searchsorted(reg_slot, np.arange(nt + 1))
        # join entries (slot, p) with the region faces of the slot
        cnt = r_off[r_s + 1] - r_off[r_s]
        e_rep = np.repeat(entry, cnt)
        f_rep = reg_face[np.repeat(r_off[r_s], cnt) + run_index(cnt)]
        # is p a vertex of that face?  look for it among the face's corners
        p_rep = p_s[e_rep]
        size = source.face_sizes[f_rep]
        corner = np.full(e_rep.shape[0], -1, np.int64)
        for k in range(int(source.face_sizes.max())):
            c = source.face_offsets[f_rep] + k
            found = (k < size) & (source.face_indices[np.minimum(c, source.num_corners - 1)] == p_rep)
            corner[found] = c[found]
        hit = corner >= 0
        e_hit = e_rep[hit]
        sector = source_sec.corner_sector[corner[hit]]
        nq = np.bincount(e_hit, minlength=entry.shape[0])
        use_regular = (nq == 0) | (nq == source.vertex_face_count[p_s])
        # the distinct sectors touched per entry, the weight split evenly
        keep = ~use_regular[e_hit]
        ns = np.int64(source_sec.sector_vertex.shape[0])
        es = unique_values(e_hit[keep] * ns + sector[keep])
        e_u, s_u = es // ns, es % ns
        n_sec = np.bincount(e_u, minlength=entry.shape[0])
        split = ~use_regular
        split_e, split_c, split_w = sharp_idx[e_u], source_slots.sector_slot[s_u], w_s[e_u] / n_sec[e_u]
        fanout = (n_sec[split] > 1).any()
    if not fanout:
        # nothing is split in two or more: the output is the entries themselves, some re-targeted
        if split_e is not None:
            cols[split_e] = split_c
            weights[split_e] = split_w
        return Table(entry_offsets, cols, weights, source_slots.num_slots)
    # an entry split over n sectors: its first sector's slot in place, the other n - 1 inserted right
    # after it (in the same row), in sector order
    rank = np.arange(split_e.shape[0]) - np.searchsorted(split_e, split_e)   # split_e is sorted
    first = rank == 0
    cols[split_e[first]] = split_c[first]
    weights[split_e[first]] = split_w[first]
    at = split_e[~first] + 1
    out_cols = np.insert(cols, at, split_c[~first])
    out_w = np.insert(weights, at, split_w[~first])
    offsets = entry_offsets + np.searchsorted(at, entry_offsets, side="right")
    return Table(offsets, out_cols, out_w, source_slots.num_slots)


def slot_init_table(lvl: Level, slots: Slots) -> Table:
    """Rows: the level's slots; inputs: its faces; weight 1: each slot sums the area vectors of the
    faces of its region (all incident faces for a regular slot, hole faces included)."""
    slot, faces = slot_regions(slots, lvl.corner_face)
    return from_triplets(slot, faces, np.ones(slot.shape[0]), slots.num_slots, lvl.num_faces)
