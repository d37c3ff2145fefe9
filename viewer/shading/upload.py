"""What uploading a plan needs that is made without the GPU: a ``PlanUpload`` per plan, and the
``PlanDelta`` records of a local rebuild.

A plan's builder (viewer.shading.build.PlanBuilder, on the viewer's worker thread) prepares the
upload of each plan it builds (``UploadPreparer.prepare``) and leaves it in ``plan.prepared``; the
GPU pipeline (viewer.gpu.pipeline) only applies it: it creates or patches its buffers and runs the
evaluation.  A plan that comes with no prepared upload (one made by build_plan, or changed with
dataclasses.replace) is prepared by the pipeline itself, with the same preparer.

The upload holds the blend weights b (they do not depend on positions: computed once per plan, in
float64, and uploaded as float32) and the response of the plan's tables to a translation of the
control points (``Translation``).  Both keep what they computed per table base (a local rebuild
keeps the bases: viewer.shading.local), so that a patched plan costs the columns and rows its
patches changed.  Bases are known by their serials (viewer.subdiv.tables.SERIALS).

An edit is explicit: a local rebuild lists, per table it changed, a ``PlanDelta``: the table's
name ("vertex_tables.2"), the serial of the table it patched (in the plan it was rebuilt from,
``Plan.edit_of``), the serial of the new table, the rows it replaced and their new rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SemisharpError
from ..subdiv.rows import patch_parts, with_patch
from ..subdiv.tables import Table, to_sparse
from .plan import Faces, Plan
from .table_fields import fields, table_items, table_name


@dataclass(frozen=True)
class PlanDelta:
    """One table of a local rebuild: ``table`` (a Plan table name, "vertex_tables.2") is the table
    with serial ``of`` (in the plan rebuilt from) with ``rows`` (sorted) replaced by the rows of
    ``patch``; the table it makes has serial ``serial``."""

    table: str
    of: int
    serial: int
    rows: np.ndarray
    patch: Table


@dataclass(frozen=True)
class Translation:
    """How a translation o of the control points moves the plan's points: level l's points by
    ``shift[l] o`` (a table's rows' propagated sums), the limit positions by ``limit o``;
    ``exact``: tangents and face area vectors ignore it (then positions may be evaluated relative
    to a centre, viewer.gpu.pipeline)."""

    shift: list
    limit: np.ndarray
    exact: bool

    def __iter__(self):          # (shift, limit, exact), as it was a tuple
        return iter((self.shift, self.limit, self.exact))

    def __getitem__(self, i):
        return (self.shift, self.limit, self.exact)[i]


@dataclass(frozen=True)
class PlanUpload:
    """What uploading plan ``serial`` needs besides its tables: ``blend_weights`` (num level-L
    vertices,) float64 b, clamped where the plan says so; ``translation`` (a Translation, or None:
    to be made when first needed); ``deltas``: the plan's PlanDeltas (None for a full build)."""

    serial: int
    blend_weights: np.ndarray
    translation: Translation | None
    deltas: tuple | None = None


class UploadPreparer:
    """Prepares the PlanUploads of a sequence of plans, keeping per table base what a later plan
    over the same base reuses (the base's product and its transpose).  Not for two threads at once."""

    def __init__(self):
        self._products: dict = {}   # key -> a base table's product kept (_apply_kept, _apply_exact)

    def prepare(self, plan: Plan, translation: bool = True) -> PlanUpload:
        """The PlanUpload of ``plan`` (``translation=False``: without its Translation, made later by
        ``translation``)."""
        return PlanUpload(plan.serial, self.blend_weights(plan), self.translation(plan) if translation else None,
                          plan.deltas)

    def prepare_into(self, plan: Plan) -> Plan:
        """Prepare ``plan``'s upload and leave it in ``plan.prepared``; returns the plan."""
        plan.prepared.upload = self.prepare(plan)
        return plan

    # ------------------------------------------------------------------ blend weights

    def blend_weights(self, plan: Plan) -> np.ndarray:
        """b (float64): the control blend weights through the weight tables and the weight limit,
        clamped where the plan says so.  Each table's base product is kept with its input and the
        base's transpose; a new input (a patched plan's control weights or an earlier table's new
        rows) then costs only the columns of the entries that changed (``_apply_exact``)."""
        x = np.asarray(plan.control_blend_weights, np.float64)
        used = set()
        for k, t in enumerate(list(plan.blend_weight_tables) + [plan.blend_weight_limit]):
            x = self._apply_exact(("weights", k), t, x, used)
        self._forget("weights", used)
        return np.clip(x, 0.0, 1.0) if plan.clamp_blend_weights else x

    def _apply_exact(self, key, table, x: np.ndarray, used: set) -> np.ndarray:
        """``table.apply(x)`` (plain or patched, not materialized), exactly: the base's product y of
        the input x it was made for is kept and moved by the columns where x changed."""
        used.add(key)
        base, rows, patch, num_rows = patch_parts(table)
        xb = x[:base.num_inputs]
        kept = self._products.get(key)
        if kept is None or kept["base"] != base.serial or kept["x"].shape != xb.shape:
            kept = self._products[key] = {"base": base.serial, "x": xb.copy(), "y": base.apply(xb),
                                          "columns": to_sparse(base).tocsc()}
        y = kept["y"]
        changed = np.flatnonzero(xb != kept["x"])
        if changed.size:    # (from the product the base was made with: the same input gives the same bits)
            y = y + kept["columns"][:, changed] @ (xb[changed] - kept["x"][changed])
        return with_patch(y, rows, patch, num_rows, x)

    # ------------------------------------------------------------------ translation

    def translation(self, plan: Plan) -> Translation:
        """How a translation o of the control points moves each level's points (R_l o) and the limit
        positions, and whether tangents and face normals ignore it (then centering is exact)."""
        used = set()
        shift = [np.ones(plan.vertex_tables[0].num_inputs if plan.vertex_tables else plan.limit_position.num_inputs)]
        for l, t in enumerate(plan.vertex_tables):
            shift.append(self._apply_kept(("shift", "vertex table", l), t, shift[-1], used))
        r_l = shift[-1]
        ok = all(np.abs(self._apply_kept(("shift", name), t, r_l, used)).max(initial=0.0) < 1e-9
                 for name, t in (("tangent1", plan.tangent1), ("tangent2", plan.tangent2)))
        for name, faces, r in (("shading faces", plan.shading_faces, shift[plan.shading_level]),
                               ("level faces", plan.level_faces, r_l)):
            ok = ok and bool(np.all(np.abs(r[self._face_vertices(name, faces, r.shape[0], used)] - 1.0) < 1e-9))
        limit = self._apply_kept(("shift", "limit position"), plan.limit_position, r_l, used)
        self._forget("shift", used)
        return Translation(shift, limit, ok)

    def _apply_kept(self, key, table, x: np.ndarray, used: set) -> np.ndarray:
        """``table.apply(x)`` for a plain or patched table without materializing it: the base's
        product is kept (under ``key``) while the base and its input stay the same (to 1e-12, far
        below what float32 results resolve), and only the patch's rows are computed again."""
        used.add(key)
        base, rows, patch, num_rows = patch_parts(table)
        xb = x[:base.num_inputs]
        kept = self._products.get(key)
        if (kept is None or kept[0] != base.serial or kept[1].shape != xb.shape
                or np.abs(kept[1] - xb).max(initial=0.0) > 1e-12):
            kept = self._products[key] = (base.serial, xb.copy(), base.apply(xb))
        return with_patch(kept[2], rows, patch, num_rows, x)

    def _face_vertices(self, name: str, faces: Faces, n: int, used: set) -> np.ndarray:
        """(n,) bool: the vertices of ``faces`` (kept while the faces stay the same)."""
        key = ("shift", "vertices of", name)
        used.add(key)
        kept = self._products.get(key)
        if kept is None or kept[0] != faces.serial or kept[1].shape[0] != n:
            mask = np.zeros(n, bool)
            mask[np.asarray(faces.indices)] = True
            kept = self._products[key] = (faces.serial, mask)
        return kept[1]

    def _forget(self, group: str, used: set) -> None:
        """Drop the kept products of ``group`` that the plan did not use (an earlier plan's)."""
        for key in [k for k in self._products if k[0] == group and k not in used]:
            del self._products[key]

    def clear(self) -> None:
        self._products.clear()


def upload_of(plan: Plan) -> PlanUpload | None:
    """The upload prepared for ``plan`` by its builder, or None."""
    up = plan.prepared.upload
    return up if up is not None and up.serial == plan.serial else None


# ------------------------------------------------------------------ checks

def level_counts(plan: Plan) -> list[int]:
    """The vertex counts of levels 0..L, from the vertex tables (the limit table's inputs at L = 0)."""
    if plan.vertex_tables:
        return [plan.vertex_tables[0].num_inputs] + [t.num_rows for t in plan.vertex_tables]
    return [plan.limit_position.num_inputs]


def check_plan(plan: Plan, normal_weights=None) -> None:
    """Refuse a plan whose table sizes do not chain (a bug upstream, refused before anything is
    uploaded): every table of viewer.shading.table_fields.TABLES (limit_fused, optional, is used
    only where it fits) must have the rows and inputs of its row and input spaces at its levels;
    ``normal_weights``: the start-vector weightings an evaluator knows."""
    L, S, W = plan.level, plan.shading_level, plan.weights_level
    if not 0 <= S <= L or not 0 <= W <= L:
        raise SemisharpError("inconsistent plan: S, W must be in 0..L")
    problems = []
    for f in fields(optional=False):
        if f.per_level and len(getattr(plan, f.name)) != L - f.levels(L, S, W):
            problems.append(f"{len(getattr(plan, f.name))} {f.name} for L={L}, S={S}, W={W}")
    if problems:
        raise SemisharpError("inconsistent plan: " + "; ".join(problems))
    sizes = {"vertices": dict(enumerate(level_counts(plan))),
             "slots": {S + k: n for k, n in enumerate([plan.slot_init.num_rows] +
                                                      [t.num_rows for t in plan.normal_tables])}}
    corners = {"S": len(plan.shading_faces.indices), "L": len(plan.level_faces.indices)}
    if sizes["slots"][L] != plan.num_slots:
        problems.append("level-L slots != num_slots")
    for f, k, t in table_items(plan, fields(optional=False)):
        for what, space, level in (("rows", f.rows, f.row_level(plan, k)), ("inputs", f.inputs, f.input_level(plan, k))):
            want = corners[f.level] if space == "corners" else sizes[space][level]
            if getattr(t, "num_rows" if what == "rows" else "num_inputs") != want:
                problems.append(f"{table_name(f, k)} {what} != level-{level} {space}")
    if len(plan.control_blend_weights) != sizes["vertices"][W]:
        problems.append("control_blend_weights != level-W vertices")
    if (normal_weights is not None and plan.normal_weights not in normal_weights) or \
            plan.renormalize not in ("level", "end"):
        problems.append(f"normal weights {plan.normal_weights!r} / renormalize {plan.renormalize!r}")
    if len(plan.corner_slot) != len(plan.faces.indices):
        problems.append("corner_slot length != drawn face corners")
    if problems:
        raise SemisharpError("inconsistent plan: " + "; ".join(problems))
