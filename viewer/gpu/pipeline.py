"""The per-frame evaluation of a Plan on the GPU: the same arrays as viewer.shading.evaluate.

``GpuPipeline(ctx, plan)`` uploads every table of the plan once.  Per frame,
``set_control_positions(P0)`` uploads the control positions (the only per-frame upload) and
``evaluate()`` computes, as ``plan.evaluate`` does:

    positions    P_0 --vertex_tables[0]--> P_1 ... --> P_L                      stencil.comp
    N_S          P_S --start vectors--> start --slot_init, normalize--> slots_S  start_vectors.comp, stencil.comp
                 --normal_tables (linear or spherical)--> slots_L
                 --normal_limit, normalize (or spherical)--> N_S                 stencil.comp
    limit        P_L --limit_position--> limit positions                         stencil.comp
    N_L          P_L --tangent1, tangent2--> t1, t2;  P_L --corner_cross--> cx   stencil.comp, corner_cross.comp
                 cx --corner_normal--> cc;  (t1, t2, cc) --> n                    stencil.comp, limit_normals.comp
                 n --regular_from_sectors, normalize--> N_L                       stencil.comp
    b            control_blend_weights --blend_weight_tables--> --blend_weight_limit (clamp)--> b   (numpy)

in fewer passes (each one measured on llvmpipe, where a frame's time is gathers and per-row
overhead): a level's normal rows that are its position rows are summed in the position table's
pass (stencil.comp SECOND; ``_pair``), and so are the normal-limit rows that are limit-position
rows in the pass of plan.limit_fused (the limit positions and tangents over one set of entries),
which also forms N_L of the slots it covers (limit_stencil.comp NORMAL_LIMIT, LIMIT_NORMALS;
limit_normals.comp then does the listed other slots).  Only the rows that differ are tables of
their own, row lists run after.  The pipeline's own arrays (levels 1..L-1, a copy of level L, area
vectors, slot normals) are vec4[n] storage buffers read through imageBuffers
(viewer.gpu.tables.GpuArray); tangents, corner sums and sector normals are vec4[n]; the arrays
drawn (level 0 for the cage, level L, limit positions, N_L, N_S, b) are float[3n].

Incremental evaluation: after ``set_plan`` of a local rebuild (``plan.edit_of``) of the plan whose
evaluation the buffers hold, for the same control positions and averaging, ``evaluate()`` runs
every pass above over only the rows the edit can change (viewer.shading.incremental; every kernel
has an ACTIVE_ROWS mode: the elements to do, listed), in the same order, which gives the full
evaluation's bits.  New control positions, another averaging, a plan that is no rebuild of the one
evaluated, or a buffer that set_plan had to re-allocate or clear, evaluate in full.  The tables'
transposes that the analysis reads are made when a full plan is set.

The blend weights do not depend on positions, so they are computed once per plan, on the CPU in
float64 (measured faster than uploading their tables and running them once on llvmpipe, and a
patched plan updates them from the entries that changed), and uploaded.
The buffers stay on the GPU for drawing (``viewer.gpu.render``); ``read_frame()`` reads them back
as a ``viewer.shading.plan.Frame`` for tests and ``refine --backend gpu``.

Precision: the GPU computes in float32 (tables' weights included) where the numpy reference uses
float64, so the two agree to float32 round-off accumulated over the levels: positions to about
1e-6 of the model size and unit normals to about 1e-5 (the tests allow 1e-5 and 1e-4).  To keep
that true for a model far from the origin, the GPU works on positions relative to ``origin``, the
bounding-box centre of the control positions: a tangent is a difference of positions (its row sums
to 0), and in float32 the absolute coordinates' round-off would swamp a small model's tangents.
Position tables are affine (rows sum to 1; rows of bare vertices may be empty, so ``read_frame``
adds the origin times each row's propagated sum), tangents (rows sum to 0) and area vectors are
translation-free, so only ``read_frame`` and the renderer's matrices see the shift.  A plan for which
that does not hold (checked once, with the tables applied to ones) is evaluated without the shift.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..errors import SemisharpError
from ..indexing import find_sorted, in_sorted, offsets_from_sizes, union_values, unique_values
from ..shading import incremental
from ..shading.plan import Faces, Frame, Plan
from ..shading.upload import UploadPreparer, upload_of
from ..subdiv.patched import stack_rows, take_rows
from ..subdiv.rows import (corner_triples, empty_rows, equal_rows, grown_patch, non_identity, patch_parts,
                            reads_written, rows_differing, rows_of)
from ..subdiv.tables import Table
from . import programs
from .programs import BINDINGS
from .context import check_capabilities
from .tables import (ActiveRows, GpuArray, GpuLimitTable, GpuTable, bind_array, fill_buffer, int_buffer, make_buffer,
                     read_floats)

#: Options.normal_weights -> start_vectors.comp's START_WEIGHTS
START_WEIGHTS = {"uniform": "START_UNIFORM", "angle": "START_ANGLE", "area": "START_AREA",
                 "corner-area": "START_CORNER_AREA"}


class GpuFaces:
    """A face CSR (offsets, indices) in two int32 buffers, refilled in place by ``set``."""

    def __init__(self, ctx: moderngl.Context, faces: Faces):
        self.offsets = int_buffer(ctx, faces.offsets)
        try:
            self.indices = int_buffer(ctx, faces.indices)
        except Exception:
            self.offsets.release()
            raise
        self._counts(faces)

    def _counts(self, faces: Faces) -> None:
        self.num_faces = int(len(faces.offsets) - 1)
        self.num_corners = int(len(faces.indices))

    def set(self, faces: Faces) -> None:
        fill_buffer(self.offsets, np.asarray(faces.offsets).astype(np.int32))
        fill_buffer(self.indices, np.asarray(faces.indices).astype(np.int32))
        self._counts(faces)

    def bind(self) -> None:
        self.offsets.bind_to_storage_buffer(BINDINGS["FACE_OFFSETS_BINDING"])
        self.indices.bind_to_storage_buffer(BINDINGS["FACE_INDICES_BINDING"])

    def release(self) -> None:
        self.offsets.release()
        self.indices.release()




def _chain(tables, first_inputs: int, count: int, what: str, problems: list) -> int:
    """Check that `count` tables chain from `first_inputs` inputs; returns the last row count."""
    if len(tables) != count:
        problems.append(f"{len(tables)} {what}")
    n = first_inputs
    for t in tables:
        if t.num_inputs != n:
            problems.append(f"{what}: the tables do not chain")
        n = t.num_rows
    return n


# ------------------------------------------------------------------------------------ patched tables

def _unwritten(made: dict, redo: np.ndarray, num_rows: int) -> np.ndarray:
    """Rows that earlier patches of a derived table wrote (made["patched"]), that this patch
    (``redo``) does not and its base does not either (made["own"]: the rows the base writes)."""
    old = made["patched"]
    if not old.size:
        return old
    own = made["own"]
    gone = old[(old >= own.shape[0]) | ~own[np.minimum(old, own.shape[0] - 1)]] if own.size else old
    gone = gone[gone < num_rows]
    return gone[~in_sorted(gone, redo)] if redo.size else gone


def largest_buffer_bytes(plan: Plan) -> int:
    """The size of the largest storage buffer the pipeline binds whole for a plan: its arrays (vec3
    as float[3n] or vec4[n], face corners as int32).  Tables are not counted: one that does not fit
    in a buffer is split over several (viewer.gpu.tables: parts of consecutive rows)."""
    vec4_bytes = 16 * max(plan.limit_position.num_rows, plan.num_slots, len(plan.shading_faces.indices),
                          plan.slot_init.num_rows, *(t.num_rows for t in plan.normal_tables))
    corner_bytes = 4 * max(len(plan.level_faces.indices), len(plan.faces.indices))
    return max(vec4_bytes, corner_bytes)


def check_storage_size(ctx: moderngl.Context, plan: Plan) -> None:
    """Refuse, before anything is uploaded, a plan whose arrays exceed the driver's storage-block size."""
    limit = int(ctx.info.get("GL_MAX_SHADER_STORAGE_BLOCK_SIZE", 0) or 0)
    need = largest_buffer_bytes(plan)
    if limit and need > limit:
        raise SemisharpError(f"level {plan.level} needs a {need / 2**20:.0f} MiB storage buffer; this OpenGL driver "
                             f"allows {limit / 2**20:.0f} MiB per buffer: choose a lower level")


class GpuPipeline:
    """Plan tables on the GPU and the buffers of one frame.

    Buffers (float32; vec3 as [3 n]), for drawing:
      ``level_positions[l]`` (n_l x 3), ``positions`` = level L, ``limit_positions`` (n_L x 3),
      ``limit_normals`` / ``subdivided_normals`` (slots x 3, unit), ``blend_weights`` (n_L).

    ``set_plan(plan)`` takes a new plan into the same GPU objects: programs stay compiled (they are
    cached per context), a buffer is refilled in place when the new contents fit and re-allocated
    only when they grow, and a table that is the same as before (the same object, or equal arrays)
    is not uploaded again.  The control positions are kept when the control mesh has as many
    vertices as before (a sharpness or option edit); ``evaluate()`` is then due.

    Patched plans (a local rebuild, viewer.shading.local): a table that is a
    viewer.subdiv.patched.PatchedTable is held as its base and its patch (viewer.gpu.tables): when
    the base is the table already uploaded under that name, only the patch is uploaded, and what is
    derived from the table (the tangent rows the fused limit table leaves, the compact corner-normal
    and regular-from-sectors tables, the response to a translation) is updated from the patch's
    rows; otherwise the base is uploaded and then the patch.  So an edit costs its patch, a few
    passes over the slots and vertices, and one run of the blend-weight tables, not the tables.

    A pipeline owns its buffers: ``release()`` (or leaving a ``with`` block) frees all of them, and
    a constructor that fails frees what it made.
    """

    def __init__(self, ctx: moderngl.Context, plan: Plan):
        self.ctx = ctx
        check_capabilities(ctx)
        self.plan = None
        self._objects: dict = {}   # name -> GpuTable | GpuFaces | moderngl.Buffer, the one owner of each
        self._sources: dict = {}   # name -> the Table / Faces / array taken under that name
        self._bases: dict = {}     # name -> the plain table in that GpuTable's own buffers (a patch's base)
        self._derived: dict = {}   # name -> what a derived table was made from (see _set_rest and below)
        self._preparer = UploadPreparer()   # for plans that come without a prepared upload
        self._response = None      # the plan's Translation (viewer.shading.upload), made when first needed
        self._zeroed: dict = {}    # name -> what wrote the buffer since it was filled with zeros
        self._has_positions = False
        self.evaluations = 0       # evaluations run so far (what a drawer derives from the outputs is keyed by it)
        self.origin = np.zeros(3)  # GPU positions are relative to this (see the module docstring)
        # incremental evaluation: (serial, spherical, structure) of the plan whose evaluation the
        # buffers hold for the current control positions (None: none), and whether a buffer lost
        # or changed its contents since (re-allocated, cleared, released)
        self._evaluated = None
        self._lost = True
        self._active = None
        self.last_evaluation = None      # "full" / "incremental": what the last evaluate() ran
        self.last_rows = 0               # invocations it dispatched
        try:
            self.set_plan(plan)
        except Exception:
            self.release()
            raise

    def __enter__(self) -> "GpuPipeline":
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    # ------------------------------------------------------------------ owned objects

    def _table(self, name: str, table, kind=GpuTable):
        """The GPU copy of ``table`` (plain or patched) under ``name``: its base made, refilled in
        place or kept as it is (the same object, or equal arrays), then its patch, if any."""
        base, rows, patch, num_rows = patch_parts(table)
        old = self._objects.get(name)
        if old is None:
            old = self._objects[name] = kind(self.ctx, base)
        elif not (self._bases.get(name) is base or (rows is None and _same_table(self._bases.get(name), base))):
            old.set(base)
        self._bases[name] = base
        if rows is None:
            old.set_patch(None)
        elif self._sources.get(name) is not table or old.patch is None:
            old.set_patch(*grown_patch(base, rows, patch, num_rows), num_rows)
        self._sources[name] = table
        return old

    def _faces(self, name: str, faces: Faces) -> GpuFaces:
        old = self._objects.get(name)
        if old is None:
            old = self._objects[name] = GpuFaces(self.ctx, faces)
        elif not _same_faces(self._sources.get(name), faces):
            old.set(faces)
        self._sources[name] = faces
        return old

    def _buffer(self, name: str, nbytes: int) -> moderngl.Buffer:
        """A work buffer of at least ``nbytes`` under ``name``, re-allocated only when it must grow
        (then by a quarter more at least: slot arrays grow by a few slots per edit)."""
        old = self._objects.get(name)
        if isinstance(old, GpuArray):      # (an array under that name before)
            self._release(name)
            old = None
        if old is None:
            old = self._objects[name] = make_buffer(self.ctx, nbytes=nbytes)
            self._zeroed.pop(name, None)
            self._lost = True
        elif old.size < nbytes:
            old.orphan(max(int(nbytes), old.size + old.size // 4, 4))
            self._zeroed.pop(name, None)
            self._lost = True
        return old

    def _array(self, name: str, count: int):
        """A vec3 array of the pipeline's own that kernels gather from, under ``name``: a GpuArray
        (vec4[n], read through an imageBuffer)."""
        old = self._objects.get(name)
        if old is not None and not isinstance(old, GpuArray):
            self._release(name)
            old = None
        if old is None:
            old = self._objects[name] = GpuArray(self.ctx, count)
            self._lost = True
        elif old.ensure(count):
            self._lost = True
        return old

    def _zero_filled(self, name: str, nbytes: int, writers) -> moderngl.Buffer:
        """``_buffer`` for an array whose elements that no kernel writes read as zero: filled with
        zeros (all of it) when it is new or re-allocated or ``writers`` (what writes it: the derived
        tables' records) are not those of the last fill; elements a patch wrote since stay written
        by the patches that follow (``_set_rest``, ``_set_corner_normal``)."""
        buf = self._buffer(name, nbytes)
        if self._zeroed.get(name) is not writers:
            fill_buffer(buf, np.zeros(buf.size // 4, np.float32))
            self._zeroed[name] = writers
            self._lost = True
        return buf

    def _release(self, name: str) -> None:
        """Free the object under ``name`` and forget what it was made from."""
        obj = self._objects.pop(name, None)
        if obj is not None:
            obj.release()
            self._lost = True
        for d in (self._sources, self._bases, self._derived, self._zeroed):
            d.pop(name, None)

    def _drop(self, prefix: str, keep: int, suffix: str = "") -> None:
        """Release the numbered objects ``prefix{k}{suffix}`` for k >= keep (a plan with fewer levels)."""
        for name in list(self._objects):
            number = name[len(prefix):len(name) - len(suffix)] if name.endswith(suffix) else ""
            if name.startswith(prefix) and number.isdigit() and int(number) >= keep:
                self._release(name)

    def _tables(self, prefix: str, tables) -> list:
        self._drop(prefix, len(tables))
        return [self._table(f"{prefix}{k}", t) for k, t in enumerate(tables)]

    def _buffers(self, prefix: str, sizes) -> list:
        self._drop(prefix, len(sizes))
        return [self._buffer(f"{prefix}{k}", n) for k, n in enumerate(sizes)]

    # ------------------------------------------------------------------ taking a plan

    def set_plan(self, plan: Plan) -> None:
        """Take ``plan``'s tables into this pipeline's GPU objects (see the class docstring)."""
        self._check(plan)
        check_storage_size(self.ctx, plan)
        # what needs no GPU, prepared by the plan's builder (viewer.shading.upload), else here
        upload = upload_of(plan) or self._preparer.prepare(plan, translation=False)
        previous_controls = self.level_counts[0] if self.plan is not None else None
        self.vertex_tables = self._tables("vertex table ", plan.vertex_tables)
        self.slot_init = self._table("slot init", plan.slot_init)
        S = plan.shading_level
        self._drop("normal table ", len(plan.normal_tables))
        self._drop("normal table ", len(plan.normal_tables), " rest")
        self._normal_pairs = [self._pair(f"normal table {k}", t, plan.vertex_tables[S + k])
                              for k, t in enumerate(plan.normal_tables)]
        self.normal_tables = [pair if pair is not None else self._table(f"normal table {k}", t)
                              for k, (pair, t) in enumerate(zip(self._normal_pairs, plan.normal_tables))]
        self._set_limit_tables(plan)
        if self.limit_fused is not None:
            self._limit_pair = self._pair("normal limit", plan.normal_limit, plan.limit_fused)
        else:
            self._limit_pair = None
            self._release("normal limit rest")
        self.normal_limit = self._limit_pair or self._table("normal limit", plan.normal_limit)
        self._set_limit_normal_tables(plan)
        self.shading_faces = self._faces("shading faces", plan.shading_faces)
        self.level_faces = self._faces("level faces", plan.level_faces)

        counts = self._level_counts(plan)
        n_l = counts[-1]
        keep_positions = self._has_positions and previous_controls == counts[0]
        self.level_counts = counts
        # levels 1..L-1 are the pipeline's own (GpuArrays); the control points (the cage) and level
        # L are drawn: float[3n]
        self._drop("positions ", len(counts))
        self.level_positions = [self._buffer(f"positions {l}", 12 * n) if l in (0, len(counts) - 1)
                                else self._array(f"positions {l}", n) for l, n in enumerate(counts)]
        self.positions = self.level_positions[-1]
        self.limit_positions = self._buffer("limit positions", 12 * n_l)
        # level L once more (an image or vec4[n]) for the kernels that gather from it
        self._positions4 = self._array("positions L", n_l) if plan.vertex_tables else None
        e = 16    # the pipeline's own SSBO arrays (tangents, corner sums, sector normals): vec4[n]
        self._start = self._array("start vectors", len(plan.shading_faces.indices))
        slot_counts = [plan.slot_init.num_rows] + [t.num_rows for t in plan.normal_tables]
        self._drop("slots ", len(slot_counts))
        self._slots = [self._array(f"slots {k}", n) for k, n in enumerate(slot_counts)]
        self.subdivided_normals = self._buffer("subdivided normals", 12 * plan.num_slots)
        self._tangent1 = self._buffer("tangent1 values", e * plan.num_slots)
        self._tangent2 = self._buffer("tangent2 values", e * plan.num_slots)
        if self.limit_fused is not None:
            # slots that neither the fused table nor the tangent rows write are read as zero
            self._tangent1 = self._zero_filled("tangent1 values", e * plan.num_slots,
                                               self._derived["tangent1 rest"])
            self._tangent2 = self._zero_filled("tangent2 values", e * plan.num_slots,
                                               self._derived["tangent2 rest"])
        self._corner_cross = self._buffer("corner crosses", e * max(self._num_listed_corners, 1))
        # rows of the corner-normal table without entries are read as zero
        self._corner_normal = self._zero_filled("corner normal values", e * plan.num_slots,
                                                self._derived["corner normal"])
        if not self._in_place:
            self._sector_normals = self._buffer("sector normals", e * plan.num_slots)
        self.limit_normals = self._buffer("limit normals", 12 * plan.num_slots)
        self.blend_weights = self._buffer("blend weights", 4 * n_l)
        fill_buffer(self.blend_weights, upload.blend_weights.astype(np.float32))
        self.plan = plan
        self._has_positions = keep_positions
        self._response = upload.translation

    def _row_table(self, name: str, table, rows, kind=GpuTable):
        """The GPU copy of a derived table with a row list (the kernels' ROW_LIST) or without one
        under ``name``: made, refilled in place, or kept (equal arrays).  Drops its patch."""
        old = self._objects.get(name)
        if old is not None and (old.rows is None) != (rows is None):
            self._release(name)
            old = None
        if old is None:
            old = self._objects[name] = kind(self.ctx, table, rows)
        else:
            source = self._sources.get(name)
            same_rows = (rows is None) or (source is not None and source[1] is not None
                                           and np.array_equal(source[1], rows))
            if not (same_rows and _same_table(source[0] if source else None, table)):
                old.set(table, rows)
            elif rows is not None:
                old.set_row_list(rows)     # (undoes rows a patch had taken over)
            old.set_patch(None)
        self._sources[name] = (table, rows)
        return old

    def _pair(self, name: str, table, first) -> GpuTable | None:
        """``table`` computed mostly by the GPU table of ``first`` (a level's vertex table, or the
        fused limit table) in the same pass: where their bases' rows are equal (the same entries,
        the same weights; a normal table's rows are its level's position rows at slots of vertices
        that are not sharp), ``first``'s rows applied to a second input give them
        (stencil.comp's SECOND, limit_stencil.comp's NORMAL_LIMIT), and only the other rows are
        a table here ("NAME rest", a row-list table run after, with ``table``'s patch).  None
        (``table`` to be uploaded whole) where fewer than half of the rows are shared.

        A normal table patched over ``first``'s base itself (viewer.shading.normals.slot_table: the
        rows at sharp vertices replaced) has its patch's rows as the rest table; a later table
        patched over the same base (a local rebuild merges its rows into that patch) then needs
        as its patch only the rows that differ from those (``rows_differing``)."""
        base, rows, patch, num_rows = patch_parts(table)
        first_base = patch_parts(first)[0]
        made = self._derived.get(f"{name} rest")
        if made is None or made["first"] is not first_base or made["base"] is not base:
            standing = table if base is first_base and rows is not None else None
            if standing is not None:
                paired = True
                own_table, own = grown_patch(base, rows, patch, num_rows)
                self._release(name)
                self._row_table(f"{name} rest", own_table, own)
            else:
                shared = equal_rows(first_base, base)
                paired = bool(shared.size) and shared.mean() >= 0.5
                if paired:
                    own = np.flatnonzero(~shared)
                    self._release(name)
                    self._row_table(f"{name} rest", take_rows(base, own), own)
                else:
                    self._release(f"{name} rest")
            made = self._derived[f"{name} rest"] = {"first": first_base, "base": base, "paired": paired,
                                                    "standing": standing}
        if not made["paired"]:
            return None
        rest = self._objects[f"{name} rest"]
        standing = made["standing"]
        if rows is None or table is standing:
            rest.set_patch(None)
        elif self._sources.get(f"{name} rest patch") is not table or (rest.patch is None and standing is None):
            if standing is None:
                rest.set_patch(*grown_patch(base, rows, patch, num_rows), num_rows)
            else:
                differ = rows_differing(standing, table)
                rest.set_patch(*rows_of(table, differ), num_rows) if differ.size else rest.set_patch(None)
        self._sources[f"{name} rest patch"] = table
        return rest

    def _set_limit_tables(self, plan: Plan) -> None:
        """Limit positions and tangents: from plan.limit_fused where the plan has it (each level-L
        position read once for the three; the tangent rows it does not hold, those of sector slots
        and sharp vertices, as row-list tables: ``_set_rest``), else from the three tables."""
        fused = plan.limit_fused
        n_l = plan.limit_position.num_rows
        usable = (fused is not None and fused.num_rows == n_l and fused.num_inputs == n_l
                  and plan.vertex_sectors is not None and len(plan.vertex_sectors) == n_l)
        if not usable:
            for name in ("limit fused", "tangent1 rest", "tangent2 rest", "limit normal slots"):
                self._release(name)
            self.limit_fused = None
            self.limit_position = self._table("limit position", plan.limit_position)
            self.tangent1 = self._table("tangent1", plan.tangent1)
            self.tangent2 = self._table("tangent2", plan.tangent2)
            return
        for name in ("limit position", "tangent1", "tangent2"):
            self._release(name)
        self.limit_fused = self._table("limit fused", fused, GpuLimitTable)
        covered = np.zeros(plan.num_slots, bool)
        covered[:n_l] = np.asarray(plan.vertex_sectors) == 0
        self.tangent1 = self._set_rest("tangent1 rest", plan.tangent1, covered)
        self.tangent2 = self._set_rest("tangent2 rest", plan.tangent2, covered)
        # the slots whose N_L the fused pass cannot give: those it does not cover, and those whose
        # tangents the rest tables' patches write (after it)
        again = union_values(np.flatnonzero(~covered), *(gpu.patch_rows for gpu in (self.tangent1, self.tangent2)))
        buf = self._objects.get("limit normal slots")
        if buf is None:
            buf = self._objects["limit normal slots"] = int_buffer(self.ctx, again)
        elif self._sources.get("limit normal slots") is None or \
                not np.array_equal(self._sources["limit normal slots"], again):
            fill_buffer(buf, again.astype(np.int32))
        self._sources["limit normal slots"] = again
        self._limit_normal_slots, self._num_limit_normal_slots = buf, int(again.size)

    def _set_rest(self, name: str, table, covered: np.ndarray) -> GpuTable:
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
        made = self._derived.get(name)
        if made is None or made["base"] is not base:
            # a table patched from its first build (viewer.subdiv.limit.LimitTables.tangents_over_slots:
            # the rows of sharp vertices over the fused table's tangent channels) stands with its
            # patch: later tables over the same base then need only the rows that differ from it
            standing = table if rows is not None else None
            sizes = np.zeros(num_rows, np.int64)
            sizes[:base.num_rows] = np.diff(base.offsets)
            if rows is not None:
                sizes[rows] = np.diff(patch.offsets)
            cov = covered[:num_rows].copy()
            own = np.flatnonzero(~cov & (sizes > 0))
            self._row_table(name, *rows_of(table, own))
            # the rows written without a patch: the fused table's and these
            made = self._derived[name] = {"base": base, "standing": standing, "covered": cov,
                                          "own": cov | (sizes > 0), "patched": np.zeros(0, np.int64)}
        gpu = self._objects[name]
        cov = made["covered"]
        changed = np.flatnonzero(cov != covered[:cov.shape[0]])
        standing = made["standing"]
        if standing is None:
            redo = union_values(changed, rows)
        elif table is standing:
            redo = changed
        elif rows is None:          # the base itself: the standing rows read from it again
            redo = union_values(changed, standing.rows)
        else:
            redo = union_values(changed, rows_differing(standing, table))
        stale = _unwritten(made, redo, num_rows)
        made["patched"] = union_values(made["patched"], redo)
        if redo.size or stale.size:
            p_table, p_rows = rows_of(table, redo)
            gpu.set_patch(stack_rows([p_table, empty_rows(p_table, stale.size, p_table.num_inputs)], p_table.num_inputs),
                          np.concatenate([p_rows, stale]), num_rows)
        else:
            gpu.set_patch(None)
        return gpu

    def _set_limit_normal_tables(self, plan: Plan) -> None:
        """The corner-normal and regular-from-sectors steps, done only where they change something.

        corner_normal reads few face corners (those of corner-rule sectors, smooth valence-2
        vertices and one-face crease sectors): only those corners' crosses are computed, listed as
        vertex triples (corner_cross.comp with CORNER_LIST), and only the rows with entries are
        written (the others stay zero).  regular_from_sectors is the identity except at the regular
        slots of sharp vertices: limit_normals.comp then writes N_L straight into ``limit_normals``
        and only those rows are replaced, in place (they read sector slots, which it does not write).
        Both are made from a table's base; a patch over it adds a patch (``_set_corner_patch``,
        ``_set_regular_patch``).
        """
        self._set_corner_normal(plan)
        self._set_regular_from_sectors(plan)

    def _set_corner_normal(self, plan: Plan) -> None:
        base, rows, patch, num_rows = patch_parts(plan.corner_normal)
        faces = plan.level_faces
        made = self._derived.get("corner normal")
        if made is None or made["base"] is not base or not _same_faces(made["faces"], faces):
            listed = unique_values(base.indices)
            triples = corner_triples(faces, listed)
            buf = self._objects.get("listed corners")
            if buf is None:
                self._objects["listed corners"] = make_buffer(self.ctx, triples)
            else:
                fill_buffer(buf, triples)
            sizes = np.diff(base.offsets)
            cn_rows = np.flatnonzero(sizes > 0)
            compact = Table(offsets_from_sizes(sizes[cn_rows]), np.searchsorted(listed, base.indices),
                            base.weights, max(int(listed.size), 1))
            self._row_table("corner normal", compact, cn_rows)
            made = self._derived["corner normal"] = {"base": base, "faces": faces, "listed": listed,
                                                     "triples": triples, "extra": None, "own": sizes > 0,
                                                     "patched": np.zeros(0, np.int64)}
        self._listed_corners = self._objects["listed corners"]
        self.corner_normal = self._objects["corner normal"]
        listed = made["listed"]
        self._num_listed_corners = int(listed.size)
        # the patch's rows, and empty ones for rows that earlier patches wrote and nothing writes now
        # (the values buffer is cleared only when the base changes)
        redo = rows if rows is not None else np.zeros(0, np.int64)
        stale = _unwritten(made, redo, num_rows)
        made["patched"] = union_values(made["patched"], redo)
        if not redo.size and not stale.size:
            self.corner_normal.set_patch(None)
            return
        p_table, p_rows = rows_of(plan.corner_normal, redo)
        p_table = stack_rows([p_table, empty_rows(p_table, stale.size, p_table.num_inputs)], p_table.num_inputs)
        p_rows = np.concatenate([p_rows, stale])
        # they read corners of the base's list and maybe others: those are listed after them
        idx = p_table.indices
        pos, known = find_sorted(listed, idx)
        extra = unique_values(idx[~known])
        column = np.where(known, pos, listed.size + np.searchsorted(extra, idx))
        total = int(listed.size + extra.size)
        if extra.size and not (made["extra"] is not None and np.array_equal(made["extra"], extra)):
            more = corner_triples(faces, extra)
            buf = self._listed_corners
            if 12 * total <= buf.size and listed.size:
                fill_buffer(buf, more, offset=12 * int(listed.size))
            else:
                fill_buffer(buf, np.concatenate([made["triples"][:3 * listed.size], more]))
            made["extra"] = extra
        self._num_listed_corners = total
        self.corner_normal.set_patch(Table(p_table.offsets, column, p_table.weights, max(total, 1)), p_rows,
                                     num_rows)

    def _set_regular_from_sectors(self, plan: Plan) -> None:
        """regular_from_sectors in place (its rows that are not the identity, over the output of
        limit_normals.comp) where no such row reads a row that one writes, else the whole table
        out of place.  A patch over the base: its rows that are not the identity are written in
        place and the base's rows it replaces are dropped from the row list (-1), or, out of place,
        it is an ordinary patch."""
        rfs = plan.regular_from_sectors
        base, rows, patch, num_rows = patch_parts(rfs)
        name = "regular from sectors"
        made = self._derived.get(name)
        if made is None or made["base"] is not base:
            mask, compact = non_identity(base, np.arange(base.num_rows))
            rows0 = np.flatnonzero(mask)
            made = self._derived[name] = {"base": base, "rows": rows0, "compact": compact, "gpu_in_place": None,
                                          "fits": not reads_written(compact.indices, rows0)}
        in_place = made["fits"] and (rows is None or self._in_place_patch(made, rfs))
        if in_place != made["gpu_in_place"]:
            if in_place:
                self._row_table(name, made["compact"], made["rows"])
                made["list"] = made["rows"]
            else:   # rows that read rows that are replaced too: the whole table, out of place
                self._row_table(name, base, None)
            made["gpu_in_place"] = in_place
        gpu = self.regular_from_sectors = self._objects[name]
        self._in_place = in_place
        if not in_place:
            gpu.set_patch(*grown_patch(base, rows, patch, num_rows), num_rows) if rows is not None else gpu.set_patch(None)
            return
        row_list, p_compact, p_rows = made["patch"] if rows is not None else (made["rows"], None, None)
        if not np.array_equal(row_list, made["list"]):
            gpu.set_row_list(row_list)
            made["list"] = row_list
        if p_rows is not None and p_rows.size:
            gpu.set_patch(p_compact, p_rows, num_rows)
        else:
            gpu.set_patch(None)

    @staticmethod
    def _in_place_patch(made: dict, rfs) -> bool:
        """Whether a patch of the in-place table keeps it in place (no row reads a row that is
        written); then made["patch"] = (the base's row list with the replaced rows -1, the patch's
        rows that are not the identity, their output rows)."""
        base, rows, patch, num_rows = patch_parts(rfs)
        p_table, p_rows = grown_patch(base, rows, patch, num_rows)
        keep, p_compact = non_identity(p_table, p_rows)
        p_rows = p_rows[keep]
        rows0, compact = made["rows"], made["compact"]
        replaced = np.zeros(max(base.num_rows, 1), bool)
        replaced[rows[rows < base.num_rows]] = True
        active = ~replaced[rows0]
        read = np.concatenate([compact.indices[np.repeat(active, np.diff(compact.offsets))], p_compact.indices])
        if reads_written(read, np.concatenate([rows0[active], p_rows])):
            return False
        made["patch"] = (np.where(active, rows0, -1), p_compact, p_rows)
        return True

    # ------------------------------------------------------------------ structure

    @staticmethod
    def _level_counts(plan: Plan) -> list[int]:
        if plan.vertex_tables:
            return [plan.vertex_tables[0].num_inputs] + [t.num_rows for t in plan.vertex_tables]
        return [plan.limit_position.num_inputs]

    @classmethod
    def _check(cls, plan: Plan) -> None:
        """The table sizes must chain; a plan that does not is a bug upstream, refused here (not on the GPU)."""
        counts = cls._level_counts(plan)
        L, S, W = plan.level, plan.shading_level, plan.weights_level
        problems = []
        if len(plan.vertex_tables) != L:
            problems.append(f"{len(plan.vertex_tables)} vertex tables for level {L}")
        for l, t in enumerate(plan.vertex_tables):
            if t.num_inputs != counts[l]:
                problems.append(f"vertex table {l} inputs")
        if not 0 <= S <= L or not 0 <= W <= L:
            problems.append("S, W must be in 0..L")
        n_l = counts[-1]
        slots = _chain(plan.normal_tables, plan.slot_init.num_rows, L - S, f"normal tables for S={S}, L={L}", problems)
        if len(plan.shading_faces.indices) != plan.slot_init.num_inputs:
            problems.append("slot_init inputs != level-S face corners")
        if plan.normal_weights not in START_WEIGHTS or plan.renormalize not in ("level", "end"):
            problems.append(f"normal weights {plan.normal_weights!r} / renormalize {plan.renormalize!r}")
        for name in ("normal_limit", "tangent1", "tangent2", "corner_normal", "regular_from_sectors"):
            if getattr(plan, name).num_rows != plan.num_slots:
                problems.append(f"{name} rows != num_slots")
        if plan.normal_limit.num_inputs != slots or slots != plan.num_slots:
            problems.append("normal_limit inputs != level-L slots")
        for name in ("limit_position", "tangent1", "tangent2", "blend_weight_limit"):
            if getattr(plan, name).num_inputs != n_l:
                problems.append(f"{name} inputs != level-L vertices")
        if plan.limit_position.num_rows != n_l or plan.blend_weight_limit.num_rows != n_l:
            problems.append("limit rows != level-L vertices")
        if plan.corner_normal.num_inputs != len(plan.level_faces.indices):
            problems.append("corner_normal inputs != level-L face corners")
        if plan.regular_from_sectors.num_inputs != plan.num_slots:
            problems.append("regular_from_sectors inputs != num_slots")
        w = _chain(plan.blend_weight_tables, len(plan.control_blend_weights), L - W, f"weight tables for W={W}, L={L}", problems)
        if w != n_l:
            problems.append("weights do not reach level L")
        if len(plan.corner_slot) != len(plan.faces.indices):
            problems.append("corner_slot length != drawn face corners")
        if problems:
            raise SemisharpError("inconsistent plan: " + "; ".join(problems))

    @property
    def _translation(self):
        """(shift, limit shift, centering) of the plan (viewer.shading.upload.Translation): the
        prepared upload's, or made when first needed (reading a frame back, new control positions),
        not per set_plan."""
        if self._response is None:
            self._response = self._preparer.translation(self.plan)
        return self._response

    @property
    def has_positions(self) -> bool:
        """Whether control positions have been uploaded (for the current control mesh)."""
        return self._has_positions

    @property
    def num_control_vertices(self) -> int:
        return self.level_counts[0]

    # ------------------------------------------------------------------ per frame

    def set_control_positions(self, control_positions: np.ndarray) -> None:
        """Upload (n0, 3) control positions (the only per-frame upload), relative to their box centre."""
        p = np.asarray(control_positions, dtype=np.float64)
        if p.shape != (self.num_control_vertices, 3):
            raise ValueError(f"expected ({self.num_control_vertices}, 3) control positions, got {p.shape}")
        if p.size:
            self.origin = (p.min(0) + p.max(0)) / 2 if self._translation[2] else np.zeros(3)
            self.level_positions[0].write(np.ascontiguousarray(p - self.origin, dtype=np.float32).tobytes())
        self._has_positions = True
        self._evaluated = None

    def _slot_init(self, faces=None, slots=None) -> None:
        """The level-S slot normals: the face corners' start vectors (plan.normal_weights) summed into
        their slots, normalized (only the faces / slots listed, in an incremental evaluation)."""
        S = self.plan.shading_level
        self._face_kernel("start_vectors.comp", self.shading_faces, self.level_positions[S], self._start, S, faces,
                          {"START_WEIGHTS": START_WEIGHTS[self.plan.normal_weights]})
        self.slot_init.apply(self._start, self._slots[0], normalize_output=True, step="slot init",
                             active=self._act(slots))

    def _face_kernel(self, name: str, faces: GpuFaces, positions, out, level: int, listed=None,
                     extra: dict | None = None) -> None:
        defines: dict = dict(extra or {})
        bind_array(positions, False, "INPUT_BINDING", "SRC_IMAGE_UNIT", False, defines, "SRC")
        bind_array(out, True, "OUTPUT_BINDING", "DST_IMAGE_UNIT", True, defines, "DST")
        count, where = self._listed(faces.num_faces, listed, defines)
        if not count:
            return
        prog = programs.compute_program(self.ctx, name, defines)
        faces.bind()
        programs.run(self.ctx, prog, count, name, where)

    def _act(self, elements):
        """A table pass's ``active`` argument: None (all rows) or (ActiveRows, elements)."""
        return None if elements is None else (self._active, elements)

    def _listed(self, count: int, listed, defines: dict):
        """(invocations, (buffer, base) or None) of a kernel over ``count`` elements, or over the
        elements ``listed`` of them (ACTIVE_ROWS)."""
        if listed is None:
            return count, None
        return self._active.over(listed[:np.searchsorted(listed, count)], defines)

    def evaluate_positions(self) -> None:
        """Only the position tables, P_0 -> P_L (what OpenSubdiv's stencil evaluation computes)."""
        if not self._has_positions:
            raise RuntimeError("set_control_positions() before evaluate_positions()")
        self._positions()
        self._evaluated = None
        self.evaluations += 1
        self.ctx.memory_barrier(moderngl.ALL_BARRIER_BITS)

    def _positions(self) -> None:
        for l, t in enumerate(self.vertex_tables):
            self._vertex_table(l, t)

    def _vertex_table(self, l: int, t: GpuTable, **kw) -> None:
        P = self.level_positions
        last = l + 1 == len(self.vertex_tables)
        t.apply(P[l], P[l + 1],
                copy=self._positions4 if last else None, step=kw.pop("step", f"vertex table {l}"), **kw)

    def evaluate(self, averaging: str | None = None) -> None:
        """Run every kernel for the current control positions (see the module docstring).

        ``averaging`` ("linear" / "spherical", default: the plan's) only selects kernels, so it can
        change between frames without a new plan.

        Incremental: when the buffers hold the evaluation of the plan that this plan is a local
        rebuild of (``plan.edit_of``), for the same control positions and averaging, and no buffer
        lost its contents since, every pass runs only over the rows an edit can change
        (viewer.shading.incremental.affected, widened per pass to what the fused passes write:
        ``_increment``), in the same order: the same kernels on the same inputs, the same bits as
        a full evaluation.  ``last_evaluation`` says which ran, ``last_rows`` how many invocations.
        """
        if not self._has_positions:
            raise RuntimeError("set_control_positions() before evaluate()")
        plan = self.plan
        spherical = (averaging or plan.averaging) == "spherical"
        structure = self._structure()
        inc = None
        ev = self._evaluated
        if (ev is not None and not self._lost and plan.edit_of is not None
                and ev == (plan.edit_of, spherical, structure)):
            a = incremental.affected(plan, weights=False)
            if a is not None:
                if self._active is None:
                    self._active = self._objects["active rows"] = ActiveRows(self.ctx)
                self._active.reset()
                inc = self._increment(a, spherical)
        self._evaluated = None
        before = programs.dispatched()
        self._evaluate(spherical, inc)
        self.last_evaluation = "full" if inc is None else "incremental"
        self.last_rows = programs.dispatched() - before
        self._evaluated = (plan.serial, spherical, structure)
        self._lost = False
        self.evaluations += 1

    def _structure(self) -> tuple:
        """What decides which buffers the passes write (an incremental evaluation needs the same)."""
        return (self._in_place, tuple(p is None for p in self._normal_pairs), self._limit_pair is None,
                self.limit_fused is None, tuple(self.level_counts))

    def _increment(self, a, spherical: bool) -> dict:
        """The elements each pass of an incremental evaluation runs over, from ``a`` (an
        incremental.Affected): a pass's rows are those that write one of the elements of the
        outputs it writes, so every chain of passes that writes one buffer (a table and its patch,
        a pair's two tables, the fused limit pass and what follows it) gets the same elements, and
        each element then gets every write of a full evaluation, in its order."""
        plan = self.plan
        S, L = plan.shading_level, plan.level
        pos, slots = list(a.positions), list(a.slots)
        for l in range(L):
            k = l - S
            if k >= 0 and self._normal_pairs[k] is not None and not spherical:
                pos[l + 1] = slots[k + 1] = union_values(pos[l + 1], slots[k + 1])
        # level L: the limit positions, tangents, corner sums, N_S, N_L (all by slot / vertex id:
        # the fused pass writes them all for one row), and the rows that the derived tables'
        # patches write (coverage changes, rows cleared: not rows of the plan's tables)
        corner_sums = union_values(a.corner_sums, self.corner_normal.patch_rows)
        extra = [gpu.patch_rows for gpu in (self.tangent1, self.tangent2, self.regular_from_sectors)]
        level_l = union_values(a.subdivided, a.tangents, corner_sums, a.sector_normals, a.limit_normals,
                         a.limit_positions, a.fused, *extra)
        made = self._derived["corner normal"]
        listed = made["listed"]
        at, found = find_sorted(listed, a.corners)      # (both sorted: the positions found ascend)
        corners = union_values(at[found], np.arange(listed.size, self._num_listed_corners))   # (a patch's corners)
        return {"positions": pos, "slots": slots, "start": a.start_faces, "level_l": level_l,
                "corner_sums": corner_sums, "corners": corners}

    def _evaluate(self, spherical: bool, inc) -> None:
        plan = self.plan
        v4 = True   # the pipeline's own arrays are vec4[n] (GpuArrays read through imageBuffers, and the
        # tangents, corner sums and sector normals); the drawn ones float[3n]
        S = plan.shading_level
        slots = self._slots
        every_level = plan.renormalize == "level"     # linear averaging: normalize after every level
        part = (lambda key, i=None: None) if inc is None else \
            (lambda key, i=None: inc[key] if i is None else inc[key][i])
        act = self._act
        for l, t in enumerate(self.vertex_tables):
            if l == S:
                self._slot_init(part("start"), part("slots", 0))
            k = l - S
            pair = self._normal_pairs[k] if k >= 0 else None
            pos, sl = act(part("positions", l + 1)), act(part("slots", k + 1)) if k >= 0 else None
            if pair is not None and not spherical:   # the normal rows that are position rows, in the same pass
                self._vertex_table(l, t, second=(slots[k], slots[k + 1], v4, v4, every_level),
                                   step=f"vertex and normal table {l}", active=pos)
                pair.apply(slots[k], slots[k + 1], src_vec4=v4, dst_vec4=v4, plain_sums=True,
                           normalize_output=every_level, step=f"normal table {l} (rest)", active=sl)
                continue
            self._vertex_table(l, t, active=pos)
            if k >= 0:
                if pair is not None:     # spherical: those rows from the vertex table's entries
                    t.apply(slots[k], slots[k + 1], spherical=True, src_vec4=v4, dst_vec4=v4, patch=False,
                            step=f"normal table {l} (vertex rows)", active=sl)
                self.normal_tables[k].apply(slots[k], slots[k + 1], spherical=spherical, src_vec4=v4, dst_vec4=v4,
                                            plain_sums=True, normalize_output=every_level and not spherical,
                                            step=f"normal table {l}", active=sl)
        if S == len(self.vertex_tables):
            self._slot_init(part("start"), part("slots", 0))
        lv = act(part("level_l"))
        # N_S: the normal limit (with the limit positions and tangents where it is paired, below)
        nl_pair = self._limit_pair
        if nl_pair is None:
            self.normal_limit.apply(slots[-1], self.subdivided_normals, spherical=spherical,
                                    normalize_output=not spherical, src_vec4=v4, plain_sums=True,
                                    step="normal limit", active=lv)
        elif spherical:
            self.limit_fused.apply_first_channel(slots[-1], self.subdivided_normals, spherical=True, src_vec4=v4,
                                                 step="normal limit (limit rows)", active=lv)
        # limit positions and N_L: the corner sums first (the fused pass reads them)
        p_l, p4 = (self._positions4, True) if self._positions4 is not None else (self.positions, False)
        if self._num_listed_corners:
            defines = {"CORNER_LIST": True, "DST_VEC4": v4}
            bind_array(p_l, p4, "INPUT_BINDING", "SRC_IMAGE_UNIT", False, defines, "SRC")
            count, where = self._listed(self._num_listed_corners, part("corners"), defines)
            if count:
                prog = programs.compute_program(self.ctx, "corner_cross.comp", defines)
                self._listed_corners.bind_to_storage_buffer(BINDINGS["FACE_INDICES_BINDING"])
                self._corner_cross.bind_to_storage_buffer(BINDINGS["OUTPUT_BINDING"])
                programs.run(self.ctx, prog, count, "corner_cross.comp (listed corners)", where)
            self.corner_normal.apply(self._corner_cross, self._corner_normal, src_vec4=v4, dst_vec4=v4,
                                     step="corner normal", active=act(part("corner_sums")))
        sector_normals = self.limit_normals if self._in_place else self._sector_normals
        out_vec4 = v4 and not self._in_place
        inline = self.limit_fused is not None
        if self.limit_fused is not None:
            self.limit_fused.apply(p_l, (self.limit_positions, self._tangent1, self._tangent2),
                                   step="limit position and tangents", src_vec4=p4, tangents_vec4=v4,
                                   normals=(slots[-1], self.subdivided_normals, v4)
                                   if nl_pair is not None and not spherical else None,
                                   limit_normals=(self._corner_normal, sector_normals, out_vec4) if inline else None,
                                   active=lv)
            if nl_pair is not None:
                nl_pair.apply(slots[-1], self.subdivided_normals, spherical=spherical, normalize_output=not spherical,
                              src_vec4=v4, plain_sums=True, step="normal limit (rest)", active=lv)
        else:
            self.limit_position.apply(p_l, self.limit_positions, src_vec4=p4, step="limit position", active=lv)
        self.tangent1.apply(p_l, self._tangent1, src_vec4=p4, dst_vec4=v4, step="tangent1", active=lv)
        self.tangent2.apply(p_l, self._tangent2, src_vec4=p4, dst_vec4=v4, step="tangent2", active=lv)
        # N_L of the slots the fused pass did not do (all of them without it)
        defines = {"SRC_VEC4": v4, "DST_VEC4": out_vec4, "ROW_LIST": inline}
        listed = part("level_l")
        if inline and listed is not None:    # (the places in the slot list of the slots listed)
            again = self._sources["limit normal slots"]
            at, found = find_sorted(again, listed)
            listed = at[found]
        count, where = self._listed(self._num_limit_normal_slots if inline else self.plan.num_slots, listed, defines)
        if count:
            prog = programs.compute_program(self.ctx, "limit_normals.comp", defines)
            if inline:
                self._limit_normal_slots.bind_to_storage_buffer(BINDINGS["TABLE_ROWS_BINDING"])
            self._tangent1.bind_to_storage_buffer(BINDINGS["INPUT_BINDING"])
            self._tangent2.bind_to_storage_buffer(BINDINGS["INPUT2_BINDING"])
            self._corner_normal.bind_to_storage_buffer(BINDINGS["INPUT3_BINDING"])
            sector_normals.bind_to_storage_buffer(BINDINGS["OUTPUT_BINDING"])
            programs.run(self.ctx, prog, count, "limit_normals.comp", where)
        self.regular_from_sectors.apply(sector_normals, self.limit_normals, normalize_output=True,
                                        src_vec4=v4 and not self._in_place, step="regular from sectors", active=lv)
        # make the results visible to vertex pulling and to buffer reads
        self.ctx.memory_barrier(moderngl.ALL_BARRIER_BITS)

    def read_frame(self) -> Frame:
        """Read the buffers back as float64 arrays (a viewer.shading.plan.Frame)."""
        self.ctx.finish()
        o = self.origin
        levels = [(b.read(n) if isinstance(b, GpuArray) else
                   read_floats(b, n, 3)) + r[:, None] * o
                  for l, (b, n, r) in enumerate(zip(self.level_positions, self.level_counts, self._translation[0]))]
        n_l = self.level_counts[-1]
        return Frame(
            positions=levels[-1],
            limit_positions=read_floats(self.limit_positions, n_l, 3) + self._translation[1][:, None] * o,
            limit_normals=read_floats(self.limit_normals, self.plan.num_slots, 3),
            subdivided_normals=read_floats(self.subdivided_normals, self.plan.num_slots, 3),
            blend_weights=read_floats(self.blend_weights, n_l),
            level_positions=levels,
        )

    def gpu_bytes(self) -> int:
        """Bytes of every GPU buffer the pipeline holds (tables, arrays, face lists)."""
        total = 0
        for obj in self._objects.values():
            if hasattr(obj, "nbytes"):
                total += obj.nbytes()
            elif isinstance(obj, GpuFaces):
                total += obj.offsets.size + obj.indices.size
            elif isinstance(obj, (GpuArray, ActiveRows)):
                total += obj.buffer.size if obj.buffer is not None else 0
            else:
                total += obj.size
        return total

    def release(self) -> None:
        """Free every GPU object of the pipeline (safe to call twice)."""
        for obj in self._objects.values():
            obj.release()
        for d in (self._objects, self._sources, self._bases, self._derived, self._zeroed):
            d.clear()
        self._preparer.clear()
        self._active, self._evaluated = None, None


def _same_table(old, new) -> bool:
    """Whether two Tables hold the same CSR arrays (the same object, or equal arrays)."""
    if old is new:
        return True
    if old is None or old.num_inputs != new.num_inputs:
        return False
    return all(a.shape == b.shape and np.array_equal(a, b) for a, b in
               ((old.offsets, new.offsets), (old.indices, new.indices), (old.weights, new.weights)))


def _same_faces(old, new) -> bool:
    if old is new:
        return True
    return old is not None and all(a.shape == b.shape and np.array_equal(a, b) for a, b in
                                   ((old.offsets, new.offsets), (old.indices, new.indices)))
