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
drawn (level 0 for the cage, level L, limit positions, N_L, N_S, b) are float[3n].  An array larger
than one storage block is read and written as the texels of an imageBuffer over it instead
(viewer.gpu.storage.bind_storage: every array is bound before its kernel is chosen), and a table
larger than one buffer is split into parts (viewer.gpu.tables).

Incremental evaluation: after ``set_plan`` of a local rebuild (``plan.edit_of``) of the plan whose
evaluation the buffers hold, for the same control positions and averaging, ``evaluate()`` runs
every pass above over only the rows the edit can change (viewer.shading.incremental; every kernel
has an ACTIVE_ROWS mode: the elements to do, listed), in the same order, which gives the full
evaluation's bits.  New control positions, another averaging, a plan that is no rebuild of the one
evaluated, or a buffer that set_plan had to re-allocate or clear, evaluate in full.  The tables'
transposes that the analysis reads are made when a full plan is set.

The blend weights do not depend on positions, so they are computed once per plan, on the CPU in
float64 (measured faster than uploading their tables and running them once on llvmpipe, and a
patched plan updates them from the entries that changed), with the plan's translation response,
by the plan's builder on its thread (viewer.shading.upload.PlanUpload; ``set_plan`` prepares a plan
that comes without one itself), and uploaded.

Rooms: this module is the schedule and the apply; the GL objects and what each holds are
viewer.gpu.objects (one owner, typed records, tables known by serial), the tables derived for
fewer passes and patch-only uploads viewer.gpu.derived, their row algebra viewer.subdiv.rows.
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
from ..indexing import find_sorted, in_sorted, union_values
from ..shading import incremental
from ..shading.plan import Frame, Plan
from ..shading.upload import UploadPreparer, check_plan, level_counts, upload_of
from ..subdiv.rows import patch_parts
from . import derived, programs
from .context import check_capabilities
from .objects import GpuFaces, GpuObjects, Key
from .storage import bind_storage, takes_texels, texel_limit, texel_units_missing
from .tables import ActiveRows, GpuArray, GpuTable, bind_array, fill_buffer, read_floats

#: Options.normal_weights -> start_vectors.comp's START_WEIGHTS
START_WEIGHTS = {"uniform": "START_UNIFORM", "angle": "START_ANGLE", "area": "START_AREA",
                 "corner-area": "START_CORNER_AREA"}


def largest_arrays(plan: Plan) -> list[tuple[int, int]]:
    """(bytes, texels) of the largest arrays the pipeline and the renderer bind for a plan: vec3 as
    vec4[n] (a texel each) or float[3n] (three), face corners as int32 (one).  Tables are not
    counted: one that does not fit in a buffer is split over several (viewer.gpu.tables)."""
    n4 = max(plan.limit_position.num_rows, plan.num_slots, len(plan.shading_faces.indices),
             plan.slot_init.num_rows, *(t.num_rows for t in plan.normal_tables))
    n3 = max(plan.limit_position.num_rows, plan.num_slots)
    corners = max(len(plan.level_faces.indices), len(plan.faces.indices))
    return [(16 * n4, n4), (12 * n3, 3 * n3), (4 * corners, corners)]


#: the share of the level-L vertices with a corner sum up to which the fused limit pass leaves the
#: sums to a second pass over those rows (see _evaluate)
FEW_CORNER_ROWS = 0.02


def rows_with_entries(table, held=None) -> tuple:
    """(the sorted rows of a plan table that have entries, what to pass as ``held`` next time):
    a PatchedTable's are its base's (kept in ``held`` while the base is the same) but those its
    patch replaces, and the patch's own rows with entries."""
    base, rows, patch, _ = patch_parts(table)
    if held is None or held[0] != base.serial:
        held = (base.serial, np.flatnonzero(np.diff(base.offsets) > 0))
    own = held[1]
    if rows is None:
        return own, held
    return union_values(own[~in_sorted(own, rows)], rows[np.diff(patch.offsets) > 0]), held


def check_storage_size(ctx: moderngl.Context, plan: Plan) -> None:
    """Refuse, before anything is uploaded, a plan with an array that neither fits in one storage
    block nor in one buffer texture (viewer.gpu.storage: the texel path)."""
    limit = texel_limit(ctx)
    for nbytes, texels in largest_arrays(plan):
        if not takes_texels(ctx, nbytes):
            continue
        units = texel_units_missing(ctx)
        if units:
            raise SemisharpError(f"level {plan.level} needs an array of {nbytes / 2**20:.0f} MiB, more than one storage "
                                 f"block of this OpenGL driver, and its {units} image units are too few to read it "
                                 f"as texels: choose a lower level")
        if limit and texels > limit:
            raise SemisharpError(f"level {plan.level} needs an array of {texels} texels; this OpenGL driver allows "
                                 f"{limit} per buffer texture: choose a lower level")


class GpuPipeline:
    """Plan tables on the GPU and the buffers of one frame.

    Buffers (float32; vec3 as [3 n]), for drawing:
      ``level_positions[l]`` (n_l x 3), ``positions`` = level L, ``limit_positions`` (n_L x 3),
      ``limit_normals`` / ``subdivided_normals`` (slots x 3, unit), ``blend_weights`` (n_L).

    ``set_plan(plan)`` takes a new plan into the same GPU objects: programs stay compiled (they are
    cached per context), a buffer is refilled in place when the new contents fit and re-allocated
    only when they grow, and a table that is the same as before (the same serial, or equal arrays:
    viewer.gpu.objects.same) is not uploaded again.  The control positions are kept when the control mesh has as many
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
        self._objects = GpuObjects(ctx)    # every GL object of the pipeline, with what it holds
        self._preparer = UploadPreparer()   # for plans that come without a prepared upload
        self._response = None      # the plan's Translation (viewer.shading.upload), made when first needed
        self._has_positions = False
        self.evaluations = 0       # evaluations run so far (what a drawer derives from the outputs is keyed by it)
        self.origin = np.zeros(3)  # GPU positions are relative to this (see the module docstring)
        # incremental evaluation: (serial, spherical, structure) of the plan whose evaluation the
        # buffers hold for the current control positions (None: none), and whether a buffer lost
        # or changed its contents since (re-allocated, cleared, released)
        self._evaluated = None
        self._active = None
        self._corner_base = None         # (serial, rows with entries) of the corner-normal table's base
        self.last_evaluation = None      # "full" / "incremental": what the last evaluate() ran
        self.last_rows = 0               # invocations it dispatched
        self.last_affected = None        # an incremental one's incremental.Affected (None after a full one)
        try:
            self.set_plan(plan)
        except Exception:
            self.release()
            raise

    def __enter__(self) -> "GpuPipeline":
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    # ------------------------------------------------------------------ taking a plan

    def set_plan(self, plan: Plan) -> None:
        """Take ``plan``'s tables into this pipeline's GPU objects (see the class docstring)."""
        check_plan(plan, START_WEIGHTS)
        check_storage_size(self.ctx, plan)
        # what needs no GPU, prepared by the plan's builder (viewer.shading.upload), else here
        upload = upload_of(plan) or self._preparer.prepare(plan, translation=False, derived=False)
        objs, preps = self._objects, upload.derived or {}
        previous_controls = self.level_counts[0] if self.plan is not None else None
        self.vertex_tables = objs.tables("vertex table", plan.vertex_tables)
        self.slot_init = objs.table("slot init", plan.slot_init)
        S = plan.shading_level
        objs.drop("normal table", len(plan.normal_tables))
        objs.drop("normal table rest", len(plan.normal_tables))
        self._normal_pairs = [derived.pair(objs, Key("normal table", k), Key("normal table", k, " rest"), t,
                                           plan.vertex_tables[S + k], preps.get(f"normal table {k} rest"))
                              for k, t in enumerate(plan.normal_tables)]
        self.normal_tables = [pair if pair is not None else objs.table(Key("normal table", k), t)
                              for k, (pair, t) in enumerate(zip(self._normal_pairs, plan.normal_tables))]
        limit = derived.limit_tables(objs, plan, preps)
        self.limit_fused, self.limit_position, self.tangent1, self.tangent2 = \
            limit.fused, limit.position, limit.tangent1, limit.tangent2
        self._limit_normal_slots, self._num_limit_normal_slots = limit.normal_slots, limit.num_normal_slots
        if self.limit_fused is not None:
            self._limit_pair = derived.pair(objs, "normal limit", "normal limit rest", plan.normal_limit,
                                            plan.limit_fused, preps.get("normal limit rest"))
        else:
            self._limit_pair = None
            objs.release("normal limit rest")
        self.normal_limit = self._limit_pair or objs.table("normal limit", plan.normal_limit)
        corners = derived.corner_normal(objs, plan, preps.get("corner normal"))
        self.corner_normal, self._listed_corners, self._num_listed_corners = \
            corners.table, corners.listed_corners, corners.num_listed_corners
        # the level-L vertices whose regular slot may have a corner sum (its corner-normal row has
        # entries): where they are few, the fused limit pass gives N_L without reading sums, and
        # those rows are run again with theirs (None: one pass reads them all)
        n_l = plan.limit_position.num_rows
        rows, self._corner_base = rows_with_entries(plan.corner_normal, self._corner_base)
        rows = rows[:np.searchsorted(rows, n_l)]
        self._corner_rows = rows if rows.size <= FEW_CORNER_ROWS * n_l else None
        self.regular_from_sectors, self._in_place = derived.regular_from_sectors(objs, plan,
                                                                                 preps.get("regular from sectors"))
        self.shading_faces = objs.faces("shading faces", plan.shading_faces)
        self.level_faces = objs.faces("level faces", plan.level_faces)

        counts = level_counts(plan)
        n_l = counts[-1]
        keep_positions = self._has_positions and previous_controls == counts[0]
        self.level_counts = counts
        # levels 1..L-1 are the pipeline's own (GpuArrays); the control points (the cage) and level
        # L are drawn: float[3n]
        objs.drop("positions", len(counts))
        self.level_positions = [objs.buffer(Key("positions", l), 12 * n) if l in (0, len(counts) - 1)
                                else objs.array(Key("positions", l), n) for l, n in enumerate(counts)]
        self.positions = self.level_positions[-1]
        self.limit_positions = objs.buffer("limit positions", 12 * n_l)
        # level L once more (an image or vec4[n]) for the kernels that gather from it
        self._positions4 = objs.array("positions L", n_l) if plan.vertex_tables else None
        e = 16    # the pipeline's own SSBO arrays (tangents, corner sums, sector normals): vec4[n]
        self._start = objs.array("start vectors", len(plan.shading_faces.indices))
        slot_counts = [plan.slot_init.num_rows] + [t.num_rows for t in plan.normal_tables]
        objs.drop("slots", len(slot_counts))
        self._slots = [objs.array(Key("slots", k), n) for k, n in enumerate(slot_counts)]
        self.subdivided_normals = objs.buffer("subdivided normals", 12 * plan.num_slots)
        self._tangent1 = objs.buffer("tangent1 values", e * plan.num_slots)
        self._tangent2 = objs.buffer("tangent2 values", e * plan.num_slots)
        if self.limit_fused is not None:
            # slots that neither the fused table nor the tangent rows write are read as zero
            self._tangent1 = objs.zero_filled("tangent1 values", e * plan.num_slots, objs.records["tangent1 rest"])
            self._tangent2 = objs.zero_filled("tangent2 values", e * plan.num_slots, objs.records["tangent2 rest"])
        self._corner_cross = objs.buffer("corner crosses", e * max(self._num_listed_corners, 1))
        # rows of the corner-normal table without entries are read as zero
        self._corner_normal = objs.zero_filled("corner normal values", e * plan.num_slots,
                                               objs.records["corner normal"])
        if not self._in_place:
            self._sector_normals = objs.buffer("sector normals", e * plan.num_slots)
        self.limit_normals = objs.buffer("limit normals", 12 * plan.num_slots)
        self.blend_weights = objs.buffer("blend weights", 4 * n_l)
        fill_buffer(self.blend_weights, upload.blend_weights.astype(np.float32))
        self.plan = plan
        self._has_positions = keep_positions
        self._response = upload.translation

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
        faces.bind(defines)
        prog = programs.compute_program(self.ctx, name, defines)
        programs.run(self.ctx, prog, count, name, where)

    def _active_rows(self) -> ActiveRows:
        if self._active is None:
            self._active = self._objects.put("active rows", ActiveRows(self.ctx))
        return self._active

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
        self.last_evaluation = self.last_affected = None     # (the buffers hold no whole evaluation now)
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
        if (ev is not None and not self._objects.lost and plan.edit_of is not None
                and ev == (plan.edit_of, spherical, structure)):
            a = incremental.affected(plan, weights=False)
            if a is not None:
                self._active_rows()
                inc = self._increment(a, spherical)
        if self._active is not None:
            self._active.reset()
        self._evaluated = None
        before = programs.dispatched()
        self._evaluate(spherical, inc)
        self.last_evaluation = "full" if inc is None else "incremental"
        self.last_affected = a if inc is not None else None
        self.last_rows = programs.dispatched() - before
        self._evaluated = (plan.serial, spherical, structure)
        self._objects.lost = False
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
        listed = self._objects.records["corner normal"].listed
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
                bind_storage(self._listed_corners, "FACE_INDICES_BINDING", defines, "int")
                bind_storage(self._corner_cross, "OUTPUT_BINDING", defines, "vec4")
                prog = programs.compute_program(self.ctx, "corner_cross.comp", defines)
                programs.run(self.ctx, prog, count, "corner_cross.comp (listed corners)", where)
            self.corner_normal.apply(self._corner_cross, self._corner_normal, src_vec4=v4, dst_vec4=v4,
                                     step="corner normal", active=act(part("corner_sums")))
        sector_normals = self.limit_normals if self._in_place else self._sector_normals
        out_vec4 = v4 and not self._in_place
        inline = self.limit_fused is not None
        if self.limit_fused is not None:
            outputs = (self.limit_positions, self._tangent1, self._tangent2)
            rows = self._corner_rows
            self.limit_fused.apply(p_l, outputs, step="limit position and tangents", src_vec4=p4, tangents_vec4=v4,
                                   normals=(slots[-1], self.subdivided_normals, v4)
                                   if nl_pair is not None and not spherical else None,
                                   limit_normals=(None if rows is not None else self._corner_normal, sector_normals,
                                                  out_vec4), active=lv)
            # the rows whose slot has a corner sum once more, with it: the same bits as one pass
            # that reads every row's sum (the others are zero), without a load per row
            redo = rows if rows is None or inc is None else \
                np.intersect1d(rows, inc["level_l"], assume_unique=True)
            if redo is not None and redo.size:
                self.limit_fused.apply(p_l, outputs, step="limit normals with corner sums", src_vec4=p4,
                                       tangents_vec4=v4, limit_normals=(self._corner_normal, sector_normals, out_vec4),
                                       active=(self._active_rows(), redo))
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
            again = self._objects.held("limit normal slots").values
            at, found = find_sorted(again, listed)
            listed = at[found]
        count, where = self._listed(self._num_limit_normal_slots if inline else self.plan.num_slots, listed, defines)
        if count:
            if inline:
                bind_storage(self._limit_normal_slots, "TABLE_ROWS_BINDING", defines, "int")
            kind = "vec4" if v4 else "float"
            bind_storage(self._tangent1, "INPUT_BINDING", defines, kind)
            bind_storage(self._tangent2, "INPUT2_BINDING", defines, kind)
            bind_storage(self._corner_normal, "INPUT3_BINDING", defines, kind)
            bind_storage(sector_normals, "OUTPUT_BINDING", defines, "vec4" if out_vec4 else "float")
            prog = programs.compute_program(self.ctx, "limit_normals.comp", defines)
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
        return self._objects.nbytes()

    def release(self) -> None:
        """Free every GPU object of the pipeline (safe to call twice)."""
        self._objects.release_all()
        self._preparer.clear()
        self._active, self._evaluated = None, None
