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
from ..indexing import offsets_from_sizes, unique_values
from ..subdiv.patched import take_rows
from ..subdiv.rows import corner_triples, equal_rows, grown_patch, non_identity, patch_parts, reads_written, rows_of, \
    with_patch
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
    to be made when first needed); ``deltas``: the plan's PlanDeltas (None for a full build);
    ``derived``: the analyses of the tables the GPU derives from the plan's (``derived_preps``; None:
    made by the pipeline where it needs them)."""

    serial: int
    blend_weights: np.ndarray
    translation: Translation | None
    deltas: tuple | None = None
    derived: dict | None = None


class UploadPreparer:
    """Prepares the PlanUploads of a sequence of plans, keeping per table base what a later plan
    over the same base reuses (the base's product and its transpose).  Not for two threads at once."""

    def __init__(self):
        self._products: dict = {}   # key -> a base table's product kept (_apply_kept, _apply_exact)
        self._derived: dict = {}    # the last plan's derived_preps, taken again for the same tables

    def prepare(self, plan: Plan, translation: bool = True, derived: bool = True) -> PlanUpload:
        """The PlanUpload of ``plan`` (``translation=False``: without its Translation, made later by
        ``translation``; ``derived=False``: without the derived tables' analyses, made by the
        pipeline where it needs them)."""
        preps = None
        if derived:
            preps = self._derived = derived_preps(plan, self._derived)
        return PlanUpload(plan.serial, self.blend_weights(plan), self.translation(plan) if translation else None,
                          plan.deltas, preps)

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
        self._derived = {}


def upload_of(plan: Plan) -> PlanUpload | None:
    """The upload prepared for ``plan`` by its builder, or None."""
    up = plan.prepared.upload
    return up if up is not None and up.serial == plan.serial else None


# ------------------------------------------------------------------ derived tables' analyses

@dataclass(frozen=True)
class PairPrep:
    """How a normal table (or the normal limit) pairs with ``first`` (a level's vertex table, or the
    fused limit table; viewer.gpu.derived.pair): ``paired`` (at least half its base's rows are
    ``first``'s base's), the rows of its own (``own``, as the table ``own_table``); ``standing``:
    the table itself where it is patched over ``first``'s base (its patch's rows are its own)."""
    deps: tuple
    first: object
    base: object
    paired: bool
    standing: object = None
    own_table: object = None
    own: np.ndarray | None = None


def pair_prep(table, first) -> PairPrep:
    base, rows, patch, num_rows = patch_parts(table)
    first_base = patch_parts(first)[0]
    if base.serial == first_base.serial and rows is not None:
        own_table, own = grown_patch(base, rows, patch, num_rows)
        return PairPrep((first_base.serial, base.serial, True), first_base, base, True, table, own_table, own)
    deps = (first_base.serial, base.serial, False)
    shared = equal_rows(first_base, base)
    if not (bool(shared.size) and shared.mean() >= 0.5):
        return PairPrep(deps, first_base, base, False)
    own = np.flatnonzero(~shared)
    return PairPrep(deps, first_base, base, True, None, take_rows(base, own), own)


def pair_deps(table, first) -> tuple:
    """What a PairPrep depends on: the serials of the two bases, and whether the table is patched
    over ``first``'s base (then the first such table stands for the later ones: derived.pair)."""
    base, rows = patch_parts(table)[:2]
    first_base = patch_parts(first)[0]
    return first_base.serial, base.serial, base.serial == first_base.serial and rows is not None


@dataclass(frozen=True)
class RestPrep:
    """A tangent table's rows that the fused limit table does not write (viewer.gpu.derived.rest),
    for the coverage ``covered``: their table and rows (``own_table``, ``own_rows``), the rows its
    base (with the fused table) writes (``writes``); ``standing``: the table, where it is patched."""
    deps: tuple                 # (the base's serial,): a later plan over the base takes it again
    of: int                     # the serial of the table it was made from
    covered: np.ndarray
    standing: object
    own_table: object
    own_rows: np.ndarray
    writes: np.ndarray


def rest_prep(table, covered: np.ndarray) -> RestPrep:
    base, rows, patch, num_rows = patch_parts(table)
    sizes = np.zeros(num_rows, np.int64)
    sizes[:base.num_rows] = np.diff(base.offsets)
    if rows is not None:
        sizes[rows] = np.diff(patch.offsets)
    cov = covered[:num_rows].copy()
    own_table, own_rows = rows_of(table, np.flatnonzero(~cov & (sizes > 0)))
    return RestPrep((base.serial,), table.serial, cov, table if rows is not None else None, own_table, own_rows,
                    cov | (sizes > 0))


def limit_coverage(plan: Plan) -> np.ndarray | None:
    """(num_slots,) bool: the slots the fused limit table writes (None: the plan's fused table is
    not used)."""
    fused = plan.limit_fused
    n_l = plan.limit_position.num_rows
    if not (fused is not None and fused.num_rows == n_l and fused.num_inputs == n_l
            and plan.vertex_sectors is not None and len(plan.vertex_sectors) == n_l):
        return None
    covered = np.zeros(plan.num_slots, bool)
    covered[:n_l] = np.asarray(plan.vertex_sectors) == 0
    return covered


@dataclass(frozen=True)
class CornerPrep:
    """The corner-normal table's base over its corner list (viewer.gpu.derived.corner_normal): the
    corners it reads (``listed``, sorted) and their vertex triples, its rows with entries
    (``rows``) as ``compact`` over the list, and which rows have entries (``writes``)."""
    deps: tuple
    listed: np.ndarray
    triples: np.ndarray
    compact: Table
    rows: np.ndarray
    writes: np.ndarray


def corner_prep(base, faces: Faces) -> CornerPrep:
    listed = unique_values(base.indices)
    sizes = np.diff(base.offsets)
    rows = np.flatnonzero(sizes > 0)
    compact = Table(offsets_from_sizes(sizes[rows]), np.searchsorted(listed, base.indices), base.weights,
                    max(int(listed.size), 1))
    return CornerPrep((base.serial, faces.serial), listed, corner_triples(faces, listed), compact, rows, sizes > 0)


@dataclass(frozen=True)
class RegularPrep:
    """regular_from_sectors's base (viewer.gpu.derived.regular_from_sectors): its rows that are not
    the identity (``rows``, as ``compact``), and whether they can be written in place (``fits``)."""
    deps: tuple
    rows: np.ndarray
    compact: Table
    fits: bool


def regular_prep(base) -> RegularPrep:
    mask, compact = non_identity(base, np.arange(base.num_rows))
    rows = np.flatnonzero(mask)
    return RegularPrep((base.serial,), rows, compact, not reads_written(compact.indices, rows))


def derived_preps(plan: Plan, kept: dict | None = None) -> dict:
    """key -> the analysis (PairPrep, RestPrep, CornerPrep, RegularPrep) of every table the GPU
    pipeline derives from ``plan`` (viewer.gpu.derived; keys as the pipeline's objects), those in
    ``kept`` (an earlier result) taken again where they were made from the same bases (serials):
    the pipeline remakes a derived table only for a new base, and takes an analysis only where it
    is of the tables it has (else it makes it itself)."""
    kept = kept or {}
    out = {}

    def take(key, deps, make):
        old = kept.get(key)
        out[key] = old if old is not None and old.deps == deps else make()

    S = plan.shading_level
    for k, t in enumerate(plan.normal_tables):
        first = plan.vertex_tables[S + k]
        take(f"normal table {k} rest", pair_deps(t, first), lambda t=t, first=first: pair_prep(t, first))
    covered = limit_coverage(plan)
    if covered is not None:
        take("normal limit rest", pair_deps(plan.normal_limit, plan.limit_fused),
             lambda: pair_prep(plan.normal_limit, plan.limit_fused))
        for name, t in (("tangent1 rest", plan.tangent1), ("tangent2 rest", plan.tangent2)):
            take(name, (patch_parts(t)[0].serial,), lambda t=t: rest_prep(t, covered))
    base = patch_parts(plan.corner_normal)[0]
    take("corner normal", (base.serial, plan.level_faces.serial), lambda: corner_prep(base, plan.level_faces))
    rfs = patch_parts(plan.regular_from_sectors)[0]
    take("regular from sectors", (rfs.serial,), lambda: regular_prep(rfs))
    return out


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
