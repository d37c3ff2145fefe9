"""The tables a GPU pipeline derives from a plan's tables, so that a frame runs fewer passes and an
edit uploads only its patches: each derived table is held by the pipeline's GpuObjects
(viewer.gpu.objects) with a typed record of what it was made from (its base, by serial).

* ``pair``: a level's normal table (or the normal limit) computed mostly in the pass of the
  vertex table (or of the fused limit table) whose rows it shares; only its other rows are a
  table of their own (the "rest").
* ``limit_tables``: the limit positions and tangents from the fused limit table where the plan has
  one, the tangent rows it does not hold as row-list tables (``rest``).
* ``corner_normal``: only the face corners the corner-normal table reads are crossed (a corner
  list), only its rows with entries written.
* ``regular_from_sectors``: the identity except at the regular slots of sharp vertices: its other
  rows written in place where that reads nothing it writes.

What a record is made from, the analysis of a table's base (which rows pair, which are the
identity, which corners are read), is worked out with the plan on its builder's thread
(viewer.shading.upload.derived_preps) and used here where it is of the same tables; a plan that
comes without it is analysed here, with the same functions.

A patched table over the base a record was made for adds a patch: the rows it changed, and empty
rows where an earlier patch wrote and nothing writes now (the values buffer is cleared only when
the base changes).  The row algebra is viewer.subdiv.rows.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..indexing import find_sorted, in_sorted, union_values, unique_values
from ..shading.plan import Plan
from ..shading.upload import corner_prep, limit_coverage, pair_deps, pair_prep, regular_prep, rest_prep
from ..subdiv.patched import stack_rows
from ..subdiv.rows import (corner_triples, empty_rows, grown_patch, non_identity, patch_parts,
                           reads_written, rows_differing, rows_of)
from ..subdiv.tables import Table
from .objects import GpuObjects, same
from .tables import GpuLimitTable, GpuTable, fill_buffer, make_buffer


@dataclass
class PairRecord:
    """A table paired with the table ``first`` (the bases of both): ``paired`` whether it is (else
    uploaded whole); ``standing``: a table patched over ``first``'s base itself, whose patch is the
    rest table."""
    first: object
    base: object
    paired: bool
    standing: object = None


@dataclass
class PatchedRows:
    """What a derived table's patches wrote: ``own`` (rows,) bool the rows its base writes,
    ``patched`` the rows patches wrote since the base was taken."""
    own: np.ndarray
    patched: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    def unwritten(self, redo: np.ndarray, num_rows: int) -> np.ndarray:
        """Rows that earlier patches wrote, that this patch (``redo``) does not and the base does not
        either."""
        old = self.patched
        if not old.size:
            return old
        own = self.own
        gone = old[(old >= own.shape[0]) | ~own[np.minimum(old, own.shape[0] - 1)]] if own.size else old
        gone = gone[gone < num_rows]
        return gone[~in_sorted(gone, redo)] if redo.size else gone

    def note(self, redo: np.ndarray) -> None:
        self.patched = union_values(self.patched, redo)


@dataclass
class RestRecord(PatchedRows):
    """A tangent table's rows that the fused limit table does not write: made from ``base`` (the
    ``standing`` table: the first seen over it, with its patch) and the coverage ``covered`` of that
    time."""
    base: object = None
    standing: object = None
    covered: np.ndarray | None = None


@dataclass
class CornerRecord(PatchedRows):
    """The corner-normal table over its corner list: ``listed`` the corners its base reads (sorted),
    ``triples`` their vertex triples, ``extra`` the corners a patch reads besides."""
    base: object = None
    faces: object = None
    listed: np.ndarray | None = None
    triples: np.ndarray | None = None
    extra: np.ndarray | None = None


@dataclass
class RegularRecord:
    """regular_from_sectors of ``base``: ``rows`` its rows that are not the identity, ``compact``
    those rows; ``fits`` whether they can be written in place; ``in_place`` how the GPU holds it
    (None: not yet), ``row_list`` its row list there, ``patch`` a patch's (row list, rows, their
    output rows) in place."""
    base: object
    rows: np.ndarray
    compact: Table
    fits: bool
    in_place: bool | None = None
    row_list: np.ndarray | None = None
    patch: tuple | None = None


def pair(objs: GpuObjects, key, rest_key, table, first, prep=None) -> GpuTable | None:
    """``table`` computed mostly by the GPU table of ``first`` (a level's vertex table, or the
    fused limit table) in the same pass: where their bases' rows are equal (the same entries,
    the same weights; a normal table's rows are its level's position rows at slots of vertices
    that are not sharp), ``first``'s rows applied to a second input give them
    (stencil.comp's SECOND, limit_stencil.comp's NORMAL_LIMIT), and only the other rows are
    a table here (under ``rest_key``, a row-list table run after, with ``table``'s patch).  None
    (``table`` to be uploaded whole, under ``key``) where fewer than half of the rows are shared.

    A normal table patched over ``first``'s base itself (viewer.shading.normals.slot_table: the
    rows at sharp vertices replaced) has its patch's rows as the rest table; a later table
    patched over the same base (a local rebuild merges its rows into that patch) then needs
    as its patch only the rows that differ from those (``rows_differing``).  ``prep``: the pairing
    worked out with the plan (viewer.shading.upload.PairPrep), used where it is of these tables."""
    base, rows, patch, num_rows = patch_parts(table)
    first_base = patch_parts(first)[0]
    made = objs.records.get(rest_key)
    if made is None or not same(made.first, first_base) or not same(made.base, base):
        usable = prep is not None and prep.deps == pair_deps(table, first) and \
            (prep.standing is None or prep.standing.serial == table.serial)
        p = prep if usable else pair_prep(table, first)
        if p.paired:
            objs.release(key)
            objs.row_table(rest_key, p.own_table, p.own)
        else:
            objs.release(rest_key)
        made = objs.records[rest_key] = PairRecord(p.first, p.base, p.paired, p.standing)
    if not made.paired:
        return None
    held = objs.held(rest_key)
    rest = held.obj
    standing = made.standing
    if rows is None or same(standing, table):
        rest.set_patch(None)
    elif not same(held.patch_of, table) or (rest.patch is None and standing is None):
        if standing is None:
            rest.set_patch(*grown_patch(base, rows, patch, num_rows), num_rows)
        else:
            differ = rows_differing(standing, table)
            rest.set_patch(*rows_of(table, differ), num_rows) if differ.size else rest.set_patch(None)
    held.patch_of = table
    return rest


@dataclass
class LimitTables:
    """The GPU tables of the limit positions and tangents (``limit_tables``): ``fused`` (a
    GpuLimitTable, or None: then ``position``), the two tangent tables (the rest tables beside
    ``fused``), and the slots whose N_L the fused pass cannot give (an int32 buffer and its length)."""
    fused: GpuLimitTable | None
    position: GpuTable | None
    tangent1: GpuTable
    tangent2: GpuTable
    normal_slots: object = None
    num_normal_slots: int = 0


def limit_tables(objs: GpuObjects, plan: Plan, preps: dict) -> LimitTables:
    """Limit positions and tangents: from plan.limit_fused where the plan has it (each level-L
    position read once for the three; the tangent rows it does not hold, those of sector slots
    and sharp vertices, as row-list tables: ``rest``), else from the three tables.  ``preps``: the
    analyses prepared with the plan (viewer.shading.upload.derived_preps)."""
    covered = limit_coverage(plan)
    if covered is None:
        for key in ("limit fused", "tangent1 rest", "tangent2 rest", "limit normal slots"):
            objs.release(key)
        return LimitTables(None, objs.table("limit position", plan.limit_position),
                           objs.table("tangent1", plan.tangent1), objs.table("tangent2", plan.tangent2))
    for key in ("limit position", "tangent1", "tangent2"):
        objs.release(key)
    gpu_fused = objs.table("limit fused", plan.limit_fused, GpuLimitTable)
    tangent1 = rest(objs, "tangent1 rest", plan.tangent1, covered, preps.get("tangent1 rest"))
    tangent2 = rest(objs, "tangent2 rest", plan.tangent2, covered, preps.get("tangent2 rest"))
    # the slots whose N_L the fused pass cannot give: those it does not cover, and those whose
    # tangents the rest tables' patches write (after it)
    again = union_values(np.flatnonzero(~covered), *(gpu.patch_rows for gpu in (tangent1, tangent2)))
    buf = objs.int_list("limit normal slots", again)
    return LimitTables(gpu_fused, None, tangent1, tangent2, buf, int(again.size))


def rest(objs: GpuObjects, key, table, covered: np.ndarray, prep=None) -> GpuTable:
    """The rows of a tangent table that the fused limit table does not write (``covered``: the
    slots it writes), as a row-list table.

    It is made from the table first seen over a base (with its patch, where it has one: the
    "standing" table) and the coverage of that time; for a later table over that base only a
    patch is made: the rows it holds otherwise than the standing table (for a standing plain
    table: the rows its patch replaces) and those whose coverage changed, each the table's own
    row (a covered slot's row is what the fused table writes).  The values buffer is cleared
    only when the base changes, so rows that earlier patches wrote and that nothing writes now
    are patched with empty rows (zero)."""
    base, rows, patch, num_rows = patch_parts(table)
    made = objs.records.get(key)
    if made is None or not same(made.base, base):
        # a table patched from its first build (viewer.subdiv.limit.LimitTables.tangents_over_slots:
        # the rows of sharp vertices over the fused table's tangent channels) stands with its
        # patch: later tables over the same base then need only the rows that differ from it
        usable = prep is not None and prep.deps == (base.serial,) and prep.of == table.serial and \
            np.array_equal(prep.covered, covered[:num_rows])
        p = prep if usable else rest_prep(table, covered)
        objs.row_table(key, p.own_table, p.own_rows)
        # the rows written without a patch: the fused table's and these
        made = objs.records[key] = RestRecord(own=p.writes, base=base, standing=p.standing, covered=p.covered)
    gpu = objs.obj(key)
    cov = made.covered
    changed = np.flatnonzero(cov != covered[:cov.shape[0]])
    standing = made.standing
    if standing is None:
        redo = union_values(changed, rows)
    elif same(standing, table):
        redo = changed
    elif rows is None:          # the base itself: the standing rows read from it again
        redo = union_values(changed, standing.rows)
    else:
        redo = union_values(changed, rows_differing(standing, table))
    stale = made.unwritten(redo, num_rows)
    made.note(redo)
    if redo.size or stale.size:
        p_table, p_rows = rows_of(table, redo)
        gpu.set_patch(stack_rows([p_table, empty_rows(p_table, stale.size, p_table.num_inputs)], p_table.num_inputs),
                      np.concatenate([p_rows, stale]), num_rows)
    else:
        gpu.set_patch(None)
    return gpu


@dataclass
class CornerNormal:
    """The corner-normal step on the GPU: its table (rows with entries, over the corner list), the
    corner list's vertex triples and its length."""
    table: GpuTable
    listed_corners: object
    num_listed_corners: int


def corner_normal(objs: GpuObjects, plan: Plan, prep=None) -> CornerNormal:
    """corner_normal reads few face corners (those of corner-rule sectors, smooth valence-2
    vertices and one-face crease sectors): only those corners' crosses are computed, listed as
    vertex triples (corner_cross.comp with CORNER_LIST), and only the rows with entries are
    written (the others stay zero).  A patch over the base adds a patch, and lists the corners it
    reads besides after the base's."""
    base, rows, patch, num_rows = patch_parts(plan.corner_normal)
    faces = plan.level_faces
    made = objs.records.get("corner normal")
    if made is None or not same(made.base, base) or not same(made.faces, faces, arrays=True):
        p = prep if prep is not None and prep.deps == (base.serial, faces.serial) else corner_prep(base, faces)
        buf = objs.obj("listed corners")
        if buf is None:
            objs.put("listed corners", make_buffer(objs.ctx, p.triples))
        else:
            fill_buffer(buf, p.triples)
        objs.row_table("corner normal", p.compact, p.rows)
        made = objs.records["corner normal"] = CornerRecord(own=p.writes, base=base, faces=faces, listed=p.listed,
                                                            triples=p.triples)
    listed_corners = objs.obj("listed corners")
    gpu = objs.obj("corner normal")
    listed = made.listed
    # the patch's rows, and empty ones for rows that earlier patches wrote and nothing writes now
    # (the values buffer is cleared only when the base changes)
    redo = rows if rows is not None else np.zeros(0, np.int64)
    stale = made.unwritten(redo, num_rows)
    made.note(redo)
    if not redo.size and not stale.size:
        gpu.set_patch(None)
        return CornerNormal(gpu, listed_corners, int(listed.size))
    p_table, p_rows = rows_of(plan.corner_normal, redo)
    p_table = stack_rows([p_table, empty_rows(p_table, stale.size, p_table.num_inputs)], p_table.num_inputs)
    p_rows = np.concatenate([p_rows, stale])
    # they read corners of the base's list and maybe others: those are listed after them
    idx = p_table.indices
    pos, known = find_sorted(listed, idx)
    extra = unique_values(idx[~known])
    column = np.where(known, pos, listed.size + np.searchsorted(extra, idx))
    total = int(listed.size + extra.size)
    if extra.size and not (made.extra is not None and np.array_equal(made.extra, extra)):
        more = corner_triples(faces, extra)
        if 12 * total <= listed_corners.size and listed.size:
            fill_buffer(listed_corners, more, offset=12 * int(listed.size))
        else:
            fill_buffer(listed_corners, np.concatenate([made.triples[:3 * listed.size], more]))
        made.extra = extra
    gpu.set_patch(Table(p_table.offsets, column, p_table.weights, max(total, 1)), p_rows, num_rows)
    return CornerNormal(gpu, listed_corners, total)


def regular_from_sectors(objs: GpuObjects, plan: Plan, prep=None) -> tuple[GpuTable, bool]:
    """(table, in place) of regular_from_sectors: in place (its rows that are not the identity,
    over the output of limit_normals.comp) where no such row reads a row that one writes, else the
    whole table out of place.  A patch over the base: its rows that are not the identity are
    written in place and the base's rows it replaces are dropped from the row list (-1), or, out
    of place, it is an ordinary patch."""
    rfs = plan.regular_from_sectors
    base, rows, patch, num_rows = patch_parts(rfs)
    key = "regular from sectors"
    made = objs.records.get(key)
    if made is None or not same(made.base, base):
        p = prep if prep is not None and prep.deps == (base.serial,) else regular_prep(base)
        made = objs.records[key] = RegularRecord(base, p.rows, p.compact, p.fits)
    in_place = made.fits and (rows is None or _in_place_patch(made, rfs))
    if in_place != made.in_place:
        if in_place:
            objs.row_table(key, made.compact, made.rows)
            made.row_list = made.rows
        else:   # rows that read rows that are replaced too: the whole table, out of place
            objs.row_table(key, base, None)
        made.in_place = in_place
    gpu = objs.obj(key)
    if not in_place:
        gpu.set_patch(*grown_patch(base, rows, patch, num_rows), num_rows) if rows is not None else gpu.set_patch(None)
        return gpu, False
    row_list, p_compact, p_rows = made.patch if rows is not None else (made.rows, None, None)
    if not np.array_equal(row_list, made.row_list):
        gpu.set_row_list(row_list)
        made.row_list = row_list
    if p_rows is not None and p_rows.size:
        gpu.set_patch(p_compact, p_rows, num_rows)
    else:
        gpu.set_patch(None)
    return gpu, True


def _in_place_patch(made: RegularRecord, rfs) -> bool:
    """Whether a patch of the in-place table keeps it in place (no row reads a row that is
    written); then made.patch = (the base's row list with the replaced rows -1, the patch's
    rows that are not the identity, their output rows)."""
    base, rows, patch, num_rows = patch_parts(rfs)
    p_table, p_rows = grown_patch(base, rows, patch, num_rows)
    keep, p_compact = non_identity(p_table, p_rows)
    p_rows = p_rows[keep]
    rows0, compact = made.rows, made.compact
    replaced = np.zeros(max(base.num_rows, 1), bool)
    replaced[rows[rows < base.num_rows]] = True
    active = ~replaced[rows0]
    read = np.concatenate([compact.indices[np.repeat(active, np.diff(compact.offsets))], p_compact.indices])
    if reads_written(read, np.concatenate([rows0[active], p_rows])):
        return False
    made.patch = (np.where(active, rows0, -1), p_compact, p_rows)
    return True
