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

from ..indexing import offsets_from_sizes, run_index, unique_values
from .slots import Slots
from ..subdiv.patched import PatchedTable, take_rows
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
        vert = np.repeat(np.arange(V), counts)
    else:
        # ring positions of the vertices that own a needed slot (a regular one or a sector one)
        wanted = needed[:V].copy()
        wanted[sec.sector_vertex[needed[slots.sector_slot]]] = True
        v = np.flatnonzero(wanted)
        c = counts[v]
        pos = np.repeat(sec.ring_offsets[v], c) + run_index(c)
        vert = np.repeat(v, c)
    faces = np.take(corner_to_face, np.take(sec.ring_corners, pos))
    sharp_pos = np.flatnonzero(np.take(sec.sharp, vert))
    slot = np.concatenate([vert, slots.sector_slot[sec.ring_sector[pos[sharp_pos]]]])
    faces = np.concatenate([faces, faces[sharp_pos]])
    if needed is not None:
        keep = np.flatnonzero(needed[slot])
        slot, faces = slot[keep], faces[keep]
    return slot, faces


def _face_corner_of(source: Level, faces: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """(m,) the corner of face ``faces[i]`` at vertex ``vertices[i]`` (the last one where it is there
    twice), -1 where the face does not have that vertex."""
    sizes = source.face_sizes
    n = int(sizes.max()) if sizes.size else 0
    if sizes.size and int(sizes.min()) == n:
        # faces of one size (every level after the first step): one look at an (m, n) block
        if n <= 8:
            # which of the face's n vertices are the vertex, as a bit pattern; its highest bit
            at = np.take(source.face_indices.reshape(-1, n), faces, axis=0) == vertices[:, None]
            bits = at.view(np.uint8) @ (np.uint8(1) << np.arange(n, dtype=np.uint8))
            last = np.array([max(b.bit_length() - 1, 0) for b in range(1 << n)], np.int64)
            return np.where(bits > 0, faces * n + last[bits], -1)
    corner = np.full(faces.shape[0], -1, np.int64)
    start = np.take(source.face_offsets, faces)
    size = np.take(sizes, faces)
    for k in range(n):
        c = start + k
        found = (k < size) & (np.take(source.face_indices, np.minimum(c, source.num_corners - 1)) == vertices)
        np.copyto(corner, c, where=found)
    return corner


def slot_table(mask: Table, target: Slots, target_corner_to_source_face: np.ndarray,
               source: Level, source_slots: Slots):
    """Re-target a vertex mask (target vertices <- source vertices) at normal slots.

    Rows: target slots (a target vertex's regular slot and sector slots all use its mask row);
    inputs: source slots.  ``target_corner_to_source_face[c]`` is the source face that holds the
    target level's corner c (its parent face for a refinement step; its own face for a limit).

    Most rows are the mask's rows as they are: a regular slot whose mask row reads no sharp source
    vertex reads the regular slots, which are numbered as the vertices.  So the table is the mask
    with the other rows replaced (a viewer.subdiv.patched.PatchedTable over ``mask``, the same
    object): the regular rows that a re-targeting changes and the sector slots' rows, which follow
    the mask's.  Building it is linear in those rows, not in the table; a mesh without sharp
    vertices gets the mask itself (its arrays shared, over the source slots).
    """
    target_sec, source_sec = target.sectors, source_slots.sectors
    nt, V = target.num_slots, mask.num_rows
    source_sharp = source_sec.sharp
    # the rows that may change: regular rows with an entry that reads a sharp source vertex, and every
    # sector slot (slot V + k is the k-th sharp sector's, in sector order: slots.number_slots)
    if source_sharp.any():
        sharp_entries = np.flatnonzero(np.take(source_sharp, mask.indices))
        hit = np.searchsorted(mask.offsets, sharp_entries, side="right") - 1
        regular = hit[np.concatenate([[True], hit[1:] != hit[:-1]])] if hit.size else hit
    else:
        regular = np.zeros(0, np.int64)
    sector_vertex = target_sec.sector_vertex[target_sec.sharp[target_sec.sector_vertex]]
    if regular.size == 0 and sector_vertex.size == 0:
        return Table(mask.offsets, mask.indices, mask.weights, source_slots.num_slots)
    cand = np.concatenate([regular, np.arange(V, nt, dtype=np.int64)])           # slots, sorted
    sub = take_rows(mask, np.concatenate([regular, sector_vertex]))              # their vertices' rows
    patch, changed = _retarget(sub, cand, target, target_corner_to_source_face, source, source_slots)
    keep = np.flatnonzero(changed | (cand >= V))
    if keep.size < cand.size:
        patch, cand = take_rows(patch, keep), cand[keep]
    if cand.size == 0:
        return Table(mask.offsets, mask.indices, mask.weights, source_slots.num_slots)
    return PatchedTable(mask, cand, patch, nt)


def _retarget(sub: Table, row_slot: np.ndarray, target: Slots, target_corner_to_source_face: np.ndarray,
              source: Level, source_slots: Slots) -> tuple[Table, np.ndarray]:
    """slot_table's region matching for the mask rows ``sub`` of the target slots ``row_slot``:
    (the rows re-targeted at the source slots, which of them changed)."""
    source_sec = source_slots.sectors
    nt = target.num_slots
    nr = sub.num_rows
    total = sub.nnz
    changed = np.zeros(nr, bool)
    # only entries that read a sharp source vertex can be re-targeted
    sharp_idx = np.flatnonzero(np.take(source_sec.sharp, sub.indices))
    if not sharp_idx.size:
        return Table(sub.offsets, sub.indices, sub.weights, source_slots.num_slots), changed
    p_s, w_s = sub.indices[sharp_idx], sub.weights[sharp_idx]
    row_s = np.searchsorted(sub.offsets, sharp_idx, side="right") - 1
    r_s = row_slot[row_s]
    entry = np.arange(r_s.shape[0])
    # faces of the regions of the slots involved, as source faces, unique per slot
    needed = np.zeros(nt, bool)
    needed[r_s] = True
    reg_slot, reg_face = slot_regions(target, target_corner_to_source_face, needed)
    nf = np.int64(max(source.num_faces, 1))
    key = unique_values(reg_slot * nf + reg_face)
    reg_slot, reg_face = key // nf, key % nf
    r_off = offsets_from_sizes(np.bincount(reg_slot, minlength=nt))
    # join entries (slot, p) with the region faces of the slot
    cnt = r_off[r_s + 1] - r_off[r_s]
    e_rep = np.repeat(entry, cnt)
    f_rep = reg_face[np.repeat(r_off[r_s], cnt) + run_index(cnt)]
    # is p a vertex of that face?  look for it among the face's corners
    corner = _face_corner_of(source, f_rep, p_s[e_rep])
    hit = np.flatnonzero(corner >= 0)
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
    split_e, split_c, split_w = sharp_idx[e_u], source_slots.sector_slot[s_u], w_s[e_u] / n_sec[e_u]
    changed[row_s[e_u]] = True
    if not (n_sec[~use_regular] > 1).any():
        # nothing is split in two or more: the entries themselves, some re-targeted
        cols, weights = sub.indices.copy(), sub.weights.copy()
        cols[split_e] = split_c
        weights[split_e] = split_w
        return Table(sub.offsets, cols, weights, source_slots.num_slots), changed
    # an entry split over n sectors: its first sector's slot in place, the other n - 1 right after it
    # (in the same row), in sector order.  The output is the entries in order with those inserted:
    # each output position reads entry (position - insertions before it), the inserted ones are then
    # written over.
    first = np.ones(split_e.shape[0], bool)
    first[1:] = split_e[1:] != split_e[:-1]                # split_e is sorted
    later = np.flatnonzero(~first)
    at = split_e[later] + 1                                # inserted before entry `at`
    K = at.shape[0]
    seg = np.empty(2 * K + 1, np.int64)                    # entries between insertions, then one inserted
    seg[0:-1:2] = np.diff(at, prepend=0)
    seg[1::2] = 1
    seg[-1] = total - (at[-1] if K else 0)
    src = np.arange(total + K, dtype=np.int64)
    src -= np.repeat(np.arange(2 * K + 1) // 2 + np.arange(2 * K + 1) % 2, seg)
    out_cols = np.take(sub.indices, src, mode="clip")
    out_w = np.take(sub.weights, src, mode="clip")
    # re-targeted entries (each one's first sector) and the inserted ones
    new_pos = split_e + np.searchsorted(at, split_e, side="right")
    out_cols[new_pos[first]] = split_c[first]
    out_w[new_pos[first]] = split_w[first]
    ins = at + np.arange(K)
    out_cols[ins] = split_c[later]
    out_w[ins] = split_w[later]
    offsets = sub.offsets + np.searchsorted(at, sub.offsets, side="right")
    return Table(offsets, out_cols, out_w, source_slots.num_slots), changed


def slot_init_table(lvl: Level, slots: Slots) -> Table:
    """Rows: the level's slots; inputs: its faces; weight 1: each slot sums the area vectors of the
    faces of its region (all incident faces for a regular slot, hole faces included)."""
    slot, faces = slot_regions(slots, lvl.corner_face)
    return from_triplets(slot, faces, np.ones(slot.shape[0]), slots.num_slots, lvl.num_faces)
