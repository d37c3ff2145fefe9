"""Limit normals N_L per normal slot (BBK18, SPEC §1 and §5), from the limit tables of the subdivider.

viewer.subdiv.limit gives, per sector of the display level, two limit tangents and a face-corner
sum (each a table over the level's vertices or face corners).  Here they become tables over the
level's normal slots (viewer.shading.slots): a sector's rows go to its slot; the regular slot of a
sharp vertex is the normalized sum of its sector normals (``regular_from_sectors``), except at an
interior crease vertex of valence 2, whose two one-face sectors face opposite ways (both sheets
touch the crease's osculating plane): there the regular slot gets its own normal, the sum over all
corners of its two faces, as a smooth valence-2 vertex does.

Per frame, ``limit_normals`` turns a slot's tangents and corner sum into N_L; the shader
shaders/limit_normals.comp applies the same rule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..indexing import csr_items, in_sorted, offsets_from_sizes, run_ranges
from ..subdiv import rules
from ..subdiv.limit import LimitTables, face_corner_ids
from ..subdiv.tables import Table, few_triplets, identity
from ..subdiv.topology import Level
from .slots import Slots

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
class SlotLimitTables:
    tangent1: Table              # slots <- level-L vertices
    tangent2: Table              # slots <- level-L vertices
    corner_normal: Table         # slots <- level-L face corners (sum of corner crosses)
    regular_from_sectors: Table  # slots <- slots


def slot_limit_tables(lvl: Level, limit: LimitTables, slots: Slots) -> SlotLimitTables:
    """The limit tables of ``limit`` (one level, per sector) as tables over ``slots`` (module docstring)."""
    sec = slots.sectors
    n = slots.num_slots
    tangent1, tangent2 = limit.tangents_over_slots(slots.sector_slot, n)
    # interior crease vertices of valence 2: the regular slot sums all corners of the two faces
    # (crease vertices are few: the tests on them alone)
    ring_offsets = sec.ring_offsets
    cv = np.flatnonzero(limit.rules == rules.CREASE)
    pv = cv[(np.take(sec.vertex_sectors, cv) == 2) & (ring_offsets[cv + 1] - ring_offsets[cv] == 2)]
    pocket = csr_items(ring_offsets, pv)                                     # their ring positions
    sums = limit.corner_sum
    pocket_corners = face_corner_ids(lvl, sec.ring_corners[pocket])
    # the rows of the corner sums' (few) entries, looked up in the offsets
    sum_rows = np.searchsorted(sums.offsets, np.arange(sums.nnz), side="right") - 1
    rows = np.concatenate([slots.sector_slot[sum_rows], np.repeat(np.repeat(pv, 2), pocket_corners.shape[1])])
    cols = np.concatenate([sums.indices, pocket_corners.ravel()])
    weights = np.concatenate([sums.weights, np.ones(pocket_corners.size)])
    corner_normal = few_triplets(rows, cols, weights, n, lvl.num_corners)
    # the regular slot of a sharp vertex: the sum of its sector normals; every other slot: itself
    # (rows of one entry but those of the summed vertices, whose sector slots are consecutive)
    sharp_v = np.flatnonzero(sec.sharp)
    summed = sharp_v[~in_sorted(sharp_v, pv)]
    if summed.size:
        k = sec.vertex_sectors[summed]
        sizes = np.ones(n, np.int64)
        sizes[summed] = k
        offsets = offsets_from_sizes(sizes)
        indices = np.repeat(np.arange(n, dtype=np.int64), sizes)
        first_slot = slots.sector_slot[np.searchsorted(sec.sector_vertex, summed)]   # of the first sector
        indices[run_ranges(offsets[summed], k)] = run_ranges(first_slot, k)
        regular = Table(offsets, indices, np.ones(indices.shape[0]), n)
    else:
        regular = identity(n)
    return SlotLimitTables(tangent1, tangent2, corner_normal, regular)
