"""Incremental evaluation after a local rebuild: only the values an edit can change.

A locally rebuilt plan (viewer.shading.local) differs from the plan it was rebuilt from
(``Plan.edit_of``) in the rows ``Plan.edited_rows``.  For the same control positions, every array
of the new plan's evaluation differs from the old one's only in those rows and in the rows that
read, directly or through other stages, a value that changed.  ``affected(plan)`` follows that
through every stage of the evaluation (viewer.shading.evaluate), table by table; an evaluator that
holds the old plan's arrays for the same positions recomputes only those rows
(viewer.gpu.pipeline).

Who reads a value is found from the tables themselves: a table's base (viewer.subdiv.patched) is
transposed once (column -> rows; kept while the base lives), the few patch rows are searched
directly.

The blend weights do not depend on positions; an evaluator keeps them per plan (their tables'
affected rows are given too).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
from scipy import sparse

from ..indexing import csr_items, in_sorted, union_values, unique_values
from ..subdiv.patched import PatchedTable, base_of
from ..subdiv.tables import SERIALS
from .plan import Plan
from .table_fields import fields, table_items

_TRANSPOSES: dict = {}        # serial of a base table -> (column offsets, rows), while the table lives


def _transpose(table):
    key = table.serial
    hit = _TRANSPOSES.get(key)
    if hit is not None:
        return hit
    n = table.nnz
    m = sparse.csr_matrix((np.ones(n, np.int8), table.indices, table.offsets), shape=(table.num_rows, table.num_inputs))
    t = m.tocsc()
    hit = (t.indptr, t.indices)     # (scipy's int32 where they fit: no copies)
    _TRANSPOSES[key] = hit
    weakref.finalize(table, _TRANSPOSES.pop, key, None)
    return hit


def prepare(plan: Plan, weights: bool = True) -> None:
    """Transpose every table of ``plan`` now (what the first incremental evaluation would do), e.g.
    on a worker after a full build; ``weights=False``: not the blend weights' tables."""
    for t in _tables(plan, weights):
        _transpose(base_of(t))
    _face_table(plan.shading_faces, _shading_vertices(plan))     # and the faces' (vertex -> faces)
    _face_table(plan.level_faces, plan.limit_position.num_rows)


def _tables(plan: Plan, weights: bool = True):
    return [t for _, _, t in table_items(plan, fields(weights=weights))]


def readers(table, changed: np.ndarray) -> np.ndarray:
    """Sorted rows of ``table`` (plain or patched) with an entry that reads one of the inputs
    ``changed`` (sorted distinct ids)."""
    changed = np.asarray(changed, np.int64)
    if not changed.size:
        return changed
    if isinstance(table, PatchedTable):
        base, rows, patch = table.base, table.rows, table.patch
    else:
        base, rows, patch = table, None, None
    ptr, rws = _transpose(base)
    c = changed[changed < base.num_inputs]
    out = unique_values(rws[csr_items(ptr, c)].astype(np.int64)) if c.size else np.zeros(0, np.int64)
    if rows is not None and rows.size:
        out = out[~in_sorted(out, rows)]                   # those rows are the patch's now
        # the patch's entries looked up in a mask of the inputs (a patch holds every row replaced
        # since the last full build: tens of thousands of entries at level 4, each searched among
        # a few thousand changed ids otherwise)
        mask = np.zeros(max(int(patch.num_inputs), int(changed[-1]) + 1), bool)
        mask[changed] = True
        hit = np.flatnonzero(mask[np.asarray(patch.indices)])
        if hit.size:
            k = np.searchsorted(np.asarray(patch.offsets), hit, side="right") - 1     # the entries' rows
            return unique_values(np.concatenate([out, rows[k]]))
    return out


@dataclass(frozen=True)
class Affected:
    """What an edit can change in the frame, stage by stage (sorted ids; see evaluate()):

    positions[l]        level-l vertices, l = 0..L (level 0: none)
    start_faces         level-S faces (the start vectors of their corners)
    slots[k]            level-(S+k) slots, k = 0..L-S (slot_init, then the normal tables)
    subdivided          level-L slots (normal_limit: N_S)
    tangents            level-L slots (tangent1, tangent2)
    corners             level-L face corners (their crosses)
    corner_sums         level-L slots (corner_normal)
    sector_normals      level-L slots (N_L before regular_from_sectors)
    limit_normals       level-L slots (N_L)
    limit_positions     level-L vertices
    fused               level-L vertices (plan.limit_fused's rows: limit positions and tangents)
    weights[k]          level-(W+k) vertices, k = 0..L-W (control weights, then the weight tables)
    blend_weights       level-L vertices (b)
    """
    positions: list
    start_faces: np.ndarray
    slots: list
    subdivided: np.ndarray
    tangents: np.ndarray
    corners: np.ndarray
    corner_sums: np.ndarray
    sector_normals: np.ndarray
    limit_normals: np.ndarray
    limit_positions: np.ndarray
    weights: list
    blend_weights: np.ndarray
    fused: np.ndarray


class _FaceTable:
    """A Faces CSR seen as a table (rows: faces, inputs: vertices), for readers()."""

    def __init__(self, faces, num_vertices: int):
        self.offsets, self.indices = np.asarray(faces.offsets), np.asarray(faces.indices)
        self.num_rows, self.num_inputs = len(self.offsets) - 1, int(num_vertices)
        self.nnz = len(self.indices)
        self.serial = next(SERIALS)       # (its transpose is kept under it, as a table's)


_FACE_TABLES: dict = {}       # serial of a Faces -> its _FaceTable, while the faces live


def _shading_vertices(plan: Plan) -> int:
    """The number of level-S vertices."""
    S = plan.shading_level
    return plan.vertex_tables[S].num_inputs if S < plan.level else plan.limit_position.num_rows


def _face_table(faces, num_vertices: int) -> _FaceTable:
    key = faces.serial
    t = _FACE_TABLES.get(key)
    if t is None:
        t = _FACE_TABLES[key] = _FaceTable(faces, num_vertices)
        weakref.finalize(faces, _FACE_TABLES.pop, key, None)
        _transpose(t)
    return t


def faces_of_vertices(faces, vertices: np.ndarray, num_vertices: int) -> np.ndarray:
    """Sorted faces (a Faces CSR) with a corner at one of ``vertices``."""
    return readers(_face_table(faces, num_vertices), vertices)


def affected(plan: Plan, weights: bool = True) -> Affected | None:
    """What the edit that made ``plan`` (a local rebuild) can change in its frame; None for a plan
    that is no local rebuild.  ``weights=False``: not the blend weights' rows (left empty), for an
    evaluator that keeps the blend weights per plan."""
    if plan.edit_of is None or plan.edited_rows is None:
        return None
    e = plan.edited_rows
    none = np.zeros(0, np.int64)
    S = plan.shading_level
    positions = [none]
    for l, t in enumerate(plan.vertex_tables):
        positions.append(union_values(e.get(f"vertex_tables.{l}"), readers(t, positions[-1])))
    start_faces = faces_of_vertices(plan.shading_faces, positions[S], _shading_vertices(plan)) if positions[S].size else none
    start_corners = csr_items(plan.shading_faces.offsets, start_faces).astype(np.int64)
    slots = [union_values(e.get("slot_init"), readers(plan.slot_init, start_corners))]
    for k, t in enumerate(plan.normal_tables):
        slots.append(union_values(e.get(f"normal_tables.{k}"), readers(t, slots[-1])))
    subdivided = union_values(e.get("normal_limit"), readers(plan.normal_limit, slots[-1]))
    p_l = positions[-1]
    tangents = union_values(e.get("tangent1"), e.get("tangent2"), readers(plan.tangent1, p_l), readers(plan.tangent2, p_l))
    n_l = plan.limit_position.num_rows
    # the crosses of the corners of every face at a changed vertex (a superset of the corners whose
    # vertex or neighbours changed)
    corners = csr_items(np.asarray(plan.level_faces.offsets), faces_of_vertices(plan.level_faces, p_l, n_l)) if p_l.size else none
    corner_sums = union_values(e.get("corner_normal"), readers(plan.corner_normal, corners))
    sector_normals = union_values(tangents, corner_sums)
    limit_normals_ = union_values(e.get("regular_from_sectors"), readers(plan.regular_from_sectors, sector_normals))
    limit_positions = union_values(e.get("limit_position"), readers(plan.limit_position, p_l))
    if weights:
        weights = [_changed_weights(plan)]
        for k, t in enumerate(plan.blend_weight_tables):
            weights.append(union_values(e.get(f"blend_weight_tables.{k}"), readers(t, weights[-1])))
        blend_weights = union_values(e.get("blend_weight_limit"), readers(plan.blend_weight_limit, weights[-1]))
    else:
        weights, blend_weights = [none] * (len(plan.blend_weight_tables) + 1), none
    fused = none if plan.limit_fused is None else \
        union_values(e.get("limit_fused"), readers(plan.limit_fused, p_l))
    return Affected(positions, start_faces, slots, subdivided, tangents, corners, corner_sums, sector_normals,
                    limit_normals_, limit_positions, weights, blend_weights, fused)


def moved_vertices(a: Affected) -> np.ndarray:
    """The sorted level-L vertices whose position or limit position the edit of ``a`` can change
    (its level-L positions, limit positions and fused limit rows)."""
    return union_values(a.positions[-1], a.limit_positions, a.fused)


def _changed_weights(plan: Plan) -> np.ndarray:
    rows = plan.edited_rows.get("control_blend_weights")
    return np.zeros(0, np.int64) if rows is None else np.asarray(rows, np.int64)
