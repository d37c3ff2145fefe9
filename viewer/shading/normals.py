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

from ..indexing import offsets_from_sizes, run_ranges, unique_values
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
        pos = run_ranges(sec.ring_offsets[v], c)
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
    n = source.face_size or (int(sizes.max()) if sizes.size else 0)
    if source.face_size:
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
    as_is = Table(mask.offsets, mask.indices, mask.weights, source_slots.num_slots)   # the mask over slots
    if nt == V and not source_sharp.any():
        return as_is
    # slot V + k is the k-th sharp sector's, in sector order (slots.number_slots)
    sharp_sectors = np.flatnonzero(target.sector_slot >= V)
    sector_vertex = target_sec.sector_vertex[sharp_sectors]
    layout = _quad_layout(target, target_corner_to_source_face, source)
    found = None if layout is None else _retarget_quads(mask, sharp_sectors, layout, target, source, source_slots)
    if found is not None:
        cand, patch = found
    else:
        # the rows that may change: regular rows with an entry that reads a sharp source vertex, and
        # every sector slot
        near = _triangle_near_rows(target, target_corner_to_source_face, source, source_sharp)
        if near is None:
            sharp_entries = np.flatnonzero(np.take(source_sharp, mask.indices))
            hit = np.searchsorted(mask.offsets, sharp_entries, side="right") - 1
        else:                    # only the rows near a sharp source vertex looked at
            starts = mask.offsets[near]
            sizes = mask.offsets[near + 1] - starts
            reads = np.take(source_sharp, np.take(mask.indices, run_ranges(starts, sizes)))
            hit = np.repeat(near, sizes)[reads]
        regular = hit[np.concatenate([[True], hit[1:] != hit[:-1]])] if hit.size else hit
        if regular.size == 0 and nt == V:
            return as_is
        cand = np.concatenate([regular, np.arange(V, nt, dtype=np.int64)])           # slots, sorted
        sub = take_rows(mask, np.concatenate([regular, sector_vertex]))              # their vertices' rows
        patch, changed = _retarget(sub, cand, target, target_corner_to_source_face, source, source_slots)
        keep = np.flatnonzero(changed | (cand >= V))
        if keep.size < cand.size:
            patch, cand = take_rows(patch, keep), cand[keep]
    if cand.size == 0:
        return as_is
    return PatchedTable(mask, cand, patch, nt)


def _triangle_near_rows(target: Slots, target_corner_to_source_face: np.ndarray, source: Level,
                        source_sharp: np.ndarray) -> np.ndarray | None:
    """The target vertices whose mask rows can read a sharp source vertex (sorted), where the
    source is a level of triangles and the target the level itself (a limit row reads its vertex
    and edge neighbours: the vertices of the triangles at sharp vertices) or its Loop child (also the
    edge points of those triangles' edges: an edge point reads its ends and opposite vertices);
    else None (every entry looked at)."""
    if source.face_size != 3:
        return None
    V, E = source.num_vertices, source.num_edges
    c2f = target_corner_to_source_face
    num_targets = target.sectors.ring_offsets.shape[0] - 1
    limit = c2f is source.corner_face and num_targets == V
    child = num_targets == V + E and c2f.shape[0] == 4 * source.num_corners
    if not (limit or child):
        return None
    ring_offsets, ring = source.ring
    sharp_v = np.flatnonzero(source_sharp)
    at_sharp = np.take(ring, run_ranges(ring_offsets[sharp_v], ring_offsets[sharp_v + 1] - ring_offsets[sharp_v]))
    corners = (at_sharp // 3 * 3)[:, None] + np.arange(3)          # every corner of their triangles
    near = np.zeros(num_targets, bool)
    near[np.take(source.face_indices, corners)] = True
    if child:
        near[V + np.take(source.corner_edge, corners)] = True
    return np.flatnonzero(near)


def _quad_layout(target: Slots, target_corner_to_source_face: np.ndarray, source: Level) -> str | None:
    """Whether the regions of the target slots are known in closed form from the source level, a
    level of quads: "limit" (the target is the source level itself), "catmark" (the target is its
    Catmull-Clark child, numbered as viewer.subdiv.refine.child_topology numbers it), else None (the
    generic search)."""
    if source.face_size != 4:
        return None
    c2f = target_corner_to_source_face
    V, F, E, C = source.num_vertices, source.num_faces, source.num_edges, source.num_corners
    num_targets = target.sectors.ring_offsets.shape[0] - 1
    if c2f is source.corner_face and num_targets == V:
        return "limit"
    # a child of quads: one quad per parent corner (its 4 corners in the parent corner's face), a
    # vertex per parent vertex, face and edge (a Loop child has no face points)
    if num_targets == V + F + E and c2f.shape[0] == 4 * C:
        return "catmark"
    return None


def _retarget_quads(mask: Table, sharp_sectors: np.ndarray, layout: str, target: Slots, source: Level,
                    source_slots: Slots):
    """slot_table's rows where the regions are known in closed form (``_quad_layout``): (the patched
    rows, sorted; their table), or None where a face at a sharp source vertex repeats a vertex (the
    generic search counts such faces as it does) or a vertex has 64 sectors or more (an entry's
    sectors are bits of an int64).  ``sharp_sectors``: the target sector of each sector slot.

    Only a target vertex whose region holds a face at a sharp source vertex p can read another slot
    of p than its regular one: its mask row's entries at sharp vertices are the ones looked at.  An
    entry (target slot r, sharp source vertex p) needs the faces of r's region at p and p's sectors
    there (as bits: sector - p's first): at a vertex point or limit vertex from the faces at p
    (``_read_pairs``), at a face or edge point from its one or two faces (``_read_quads``)."""
    tsec, ssec = target.sectors, source_slots.sectors
    V = mask.num_rows
    Vs, Fs = source.num_vertices, source.num_faces
    fq = source.face_indices.reshape(-1, 4)
    ring_offsets, ring = source.ring
    # the faces at sharp source vertices (one per corner there): a vertex at one corner of each
    sharp_v = np.flatnonzero(ssec.sharp)
    if sharp_v.size and int(ssec.vertex_sectors[sharp_v].max()) >= 64:
        return None
    nf = ring_offsets[sharp_v + 1] - ring_offsets[sharp_v]
    at_sharp = np.take(ring, run_ranges(ring_offsets[sharp_v], nf))
    faces = at_sharp >> 2
    quads = np.take(fq, faces, axis=0)
    q0, q1, q2, q3 = quads.T
    if ((q0 == q1) | (q0 == q2) | (q0 == q3) | (q1 == q2) | (q1 == q3) | (q2 == q3)).any():
        return None
    # the target vertices whose regions hold them: their vertices (limit), or the child vertices in
    # them (catmark: vertex points of their vertices, their face points, edge points of their edges)
    near = np.zeros(V, bool)
    near[quads.reshape(-1)] = True
    if layout == "catmark":
        near[Vs + faces] = True
        near[Vs + Fs + np.take(source.corner_edge, 4 * faces[:, None] + np.arange(4))] = True
    near_rows = np.flatnonzero(near)
    starts = mask.offsets[near_rows]
    sizes = mask.offsets[near_rows + 1] - starts
    ent = run_ranges(starts, sizes)
    read = np.take(mask.indices, ent)
    sharp = np.flatnonzero(np.take(ssec.sharp, read))
    sharp_entries, hit, p = ent[sharp], np.repeat(near_rows, sizes)[sharp], read[sharp]
    # the entries to resolve: the sharp entries of those rows (read by their regular slots), then
    # those of the rows of the sector slots' vertices (by the sector slots, in slot order)
    sector_vertex = tsec.sector_vertex[sharp_sectors]
    lo = np.searchsorted(hit, sector_vertex, side="left")
    n_b = np.searchsorted(hit, sector_vertex, side="right") - lo
    b = run_ranges(lo, n_b)
    n_a = hit.shape[0]
    pos = np.concatenate([sharp_entries, sharp_entries[b]])        # (m,) mask entry
    u = np.concatenate([hit, hit[b]])                              # (m,) its row: the target vertex
    k_b = np.repeat(np.arange(sector_vertex.shape[0]), n_b)        # sector slot V + k_b of the later ones
    p = np.concatenate([p, p[b]])                                  # (m,) the sharp source vertex it reads
    m = p.shape[0]
    nq = np.zeros(m, np.int64)                     # faces of the region at p
    bits = np.zeros(m, np.int64)                   # p's sectors of those faces
    # p's first sector (sectors are numbered vertex by vertex)
    first = np.zeros(Vs, np.int64)
    first[sharp_v] = np.searchsorted(ssec.sector_vertex, sharp_v)
    # At a vertex point or limit vertex u (a source vertex) a slot reads the faces that hold both u
    # and p (in its sector, for a sector slot).  Seen from p (few) they are the faces at p whose
    # vertex at some corner is u: each face at p gives, for each of its 4 corners w, the pairs (w, p)
    # and (the target sector at w, p), with p's sector there as a bit; an entry finds its pair.
    p_at = np.repeat(sharp_v, nf)
    bit = np.take(ssec.corner_sector, at_sharp) - np.take(first, p_at)
    corner_w = (at_sharp & ~3)[:, None] | ((at_sharp[:, None] + np.arange(4)) & 3)     # (n, 4), w = p first
    w = np.take(quads, (corner_w & 3) + 4 * np.arange(quads.shape[0])[:, None])    # quads' rows turned
    sector_w = np.take(tsec.corner_sector, corner_w if layout == "limit" else 4 * corner_w)
    vertex = np.flatnonzero(u < Vs) if layout == "catmark" else np.arange(m)
    # regular slots (at its own vertex p, a regular slot reads every face of p: its regular slot)
    reg = vertex[vertex < n_a]
    reg = reg[u[reg] != p[reg]]
    _read_pairs(w[:, 1:] * Vs + p_at[:, None], bit, u[reg] * Vs + p[reg], reg, nq, bits)
    # sector slots
    sec = vertex[vertex >= n_a]
    _read_pairs(sector_w * Vs + p_at[:, None], bit, sharp_sectors[k_b[sec - n_a]] * Vs + p[sec], sec, nq, bits)
    if layout == "catmark":
        # face points (one face: the parent's; child corner 4c + 2 at the face point) and edge
        # points (the faces of the corners c that start the edge; 4c + 1 at the edge point)
        face = np.flatnonzero((u >= Vs) & (u < Vs + Fs))
        c = 4 * (u[face] - Vs)[:, None]
        _read_quads(fq, c, 4 * c + 2, face, p, n_a, sharp_sectors[k_b], first, tsec, ssec, nq, bits)
        edge = np.flatnonzero(u >= Vs + Fs)
        c = np.take(source.edge_corners, u[edge] - (Vs + Fs), axis=0)
        _read_quads(fq, c, 4 * c + 1, edge, p, n_a, sharp_sectors[k_b], first, tsec, ssec, nq, bits)
    # the entries that read another sector than p's regular slot's
    ch = np.flatnonzero((nq > 0) & (nq != np.take(source.vertex_face_count, p)))
    ch_bits = bits[ch]
    n_sec = np.bitwise_count(ch_bits)
    low = ch_bits & -ch_bits                               # the first sector's bit
    base = np.take(first, np.take(p, ch))
    new_col = np.take(source_slots.sector_slot, base + _bit_index(low))
    split = np.flatnonzero(n_sec > 1)
    # the patch: the regular rows with such an entry, then every sector slot's row (its vertex's); an
    # entry split over n sectors is there n times: its first sector's slot, then the others' in
    # sector order
    ch_a = np.searchsorted(ch, n_a)
    row_a = hit[ch[:ch_a]]
    new_row = np.concatenate([[True], row_a[1:] != row_a[:-1]]) if row_a.size else np.zeros(0, bool)
    changed = row_a[new_row]
    rows = np.concatenate([changed, np.arange(V, target.num_slots, dtype=np.int64)])
    src = np.concatenate([changed, sector_vertex])
    starts = mask.offsets[src]
    sizes = mask.offsets[src + 1] - starts
    offsets = offsets_from_sizes(sizes)
    shift = starts - offsets[:-1]                          # a patch row's mask entry - its entry
    ent = np.repeat(shift, sizes)
    ent += np.arange(ent.shape[0])
    prow = np.concatenate([np.cumsum(new_row) - 1, changed.shape[0] + k_b[ch[ch_a:] - n_a]])
    at = pos[ch] - np.take(shift, prow)                    # each changed entry in the patch
    if split.size:
        extra = n_sec[split].astype(np.int64) - 1
        repeat = np.ones(ent.shape[0], np.int64)
        repeat[at[split]] += extra
        ent = np.repeat(ent, repeat)
        # the changed entries move by the copies before them (ch is in patch order)
        moved = np.zeros(ch.shape[0], np.int64)
        moved[split] = extra
        at += np.cumsum(moved) - moved
        grown = np.bincount(prow[split], extra, rows.shape[0]).astype(np.int64)
        offsets = offsets + np.concatenate([[0], np.cumsum(grown)])
    cols, weights = np.take(mask.indices, ent), np.take(mask.weights, ent)
    cols[at] = new_col
    new_w = weights[at[split]] / n_sec[split]             # an entry split evenly over its sectors
    weights[at[split]] = new_w
    if split.size:
        # the copies after a split entry: its other sectors' slots, lowest bit first
        rest, j, after = ch_bits[split] ^ low[split], split, 1
        while j.size:
            bit = rest & -rest
            cols[at[j] + after] = np.take(source_slots.sector_slot, base[j] + _bit_index(bit))
            weights[at[j] + after] = new_w
            rest = rest ^ bit
            more = np.flatnonzero(rest != 0)
            rest, j, new_w, after = rest[more], j[more], new_w[more], after + 1
    return rows, Table(offsets, cols, weights, source_slots.num_slots)


def _bit_index(bit: np.ndarray) -> np.ndarray:
    """The index of the one bit set in each int64 of ``bit`` (a power of two: exact as a float)."""
    return np.frexp(bit)[1].astype(np.int64) - 1


def _read_pairs(pairs: np.ndarray, bit: np.ndarray, query: np.ndarray, entries: np.ndarray,
                nq: np.ndarray, bits: np.ndarray) -> None:
    """_retarget_quads' look-up by pairs: ``pairs`` (n, k) keys of the faces at sharp vertices (row
    i: face i's, p's sector there the bit ``bit[i]``; made here into the sorted look-up, in place);
    each entry ``entries[j]`` with key ``query[j]`` (ascending) gets its number of faces (``nq``)
    and their sectors' bits (``bits``)."""
    key = pairs.reshape(-1)                                       # the bit in the low 6 bits
    key <<= 6
    key |= np.repeat(bit, pairs.shape[1])
    key.sort()
    pair = key >> 6
    start = np.flatnonzero(np.concatenate([[True], pair[1:] != pair[:-1]]))
    if not start.size or not query.size:
        return
    end = np.append(start[1:], key.shape[0])
    i = np.minimum(np.searchsorted(pair[start], query), start.shape[0] - 1)
    found = np.flatnonzero(pair[start[i]] == query)
    i, e = i[found], entries[found]
    nq[e] = end[i] - start[i]
    # the found runs' bits: one reduction over each (run start, run end) pair, every other one kept
    bounds = np.empty(2 * i.shape[0], np.int64)
    bounds[0::2], bounds[1::2] = start[i], end[i]
    bits[e] = np.bitwise_or.reduceat(np.append(np.left_shift(1, key & 63), 0), bounds)[0::2]


def _read_quads(fq: np.ndarray, c: np.ndarray, t: np.ndarray, entries: np.ndarray, p: np.ndarray, n_a: int,
                sector: np.ndarray, first: np.ndarray, tsec, ssec, nq: np.ndarray, bits: np.ndarray) -> None:
    """_retarget_quads' look-up in faces: entry ``entries[j]`` has the faces of the source corners
    ``c[j]`` (-1: none) in its region, ``t[j]`` the target corners at its vertex in them (a sector
    slot's region: those in its sector); p among each face's 4 corners (at most one is p) gives p's
    sector there.  Sets ``nq`` and ``bits`` as _read_pairs does."""
    valid = c >= 0
    later = np.flatnonzero(entries >= n_a)
    if later.size:
        valid[later] &= np.take(tsec.corner_sector, t[later]) == sector[entries[later] - n_a][:, None]
    face = np.where(valid, c, 0) >> 2
    pe = np.take(p, entries)
    at = np.take(fq, face, axis=0) == pe[:, None, None]
    word = at.view(np.uint32)[..., 0]                      # byte k is 1 where corner k is p
    valid &= word != 0
    k = (np.frexp(word)[1] - 1) >> 3
    local = np.take(ssec.corner_sector, 4 * face + np.maximum(k, 0)) - np.take(first, pe)[:, None]
    bit = np.left_shift(valid, np.where(valid, local, 0))
    # the few columns one by one (a reduction along a short axis is slow)
    nq[entries], bits[entries] = valid[:, 0], bit[:, 0]
    for j in range(1, c.shape[1]):
        nq[entries] += valid[:, j]
        bits[entries] |= bit[:, j]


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
    # join entries (slot, p) with the region faces of the slot (reg_slot is sorted: each slot's
    # faces found by bisection, not counted over every slot)
    start = np.searchsorted(reg_slot, r_s, side="left")
    cnt = np.searchsorted(reg_slot, r_s, side="right") - start
    e_rep = np.repeat(entry, cnt)
    f_rep = reg_face[run_ranges(start, cnt)]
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
    """Rows: the level's slots; inputs: its face corners; weight 1: each slot sums the start vectors
    (viewer.shading.evaluate.start_vectors) of the corners at its vertex of the faces of its region
    (all incident faces for a regular slot, hole faces included)."""
    slot, corners = slot_regions(slots, np.arange(lvl.num_corners))
    return from_triplets(slot, corners, np.ones(slot.shape[0]), slots.num_slots, lvl.num_corners)
