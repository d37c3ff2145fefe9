"""The per-frame evaluation of a Plan on the GPU: the same arrays as viewer.shading.evaluate.

``GpuPipeline(ctx, plan)`` uploads every table of the plan once.  Per frame,
``set_control_positions(P0)`` uploads the control positions (the only per-frame upload) and
``evaluate()`` runs the kernels in the order of ``plan.evaluate``:

    positions    P_0 --vertex_tables[0]--> P_1 ... --> P_L                      stencil.comp
    N_S          P_S --face_normals--> area --slot_init, normalize--> slots_S    face_area_vectors.comp, stencil.comp
                 --normal_tables (linear or spherical)--> slots_L
                 --normal_limit, normalize (or spherical)--> N_S                 stencil.comp
    limit        P_L --limit_position--> limit positions                         stencil.comp
    N_L          P_L --tangent1, tangent2--> t1, t2;  P_L --corner_cross--> cx   stencil.comp, corner_cross.comp
                 cx --corner_normal--> cc;  (t1, t2, cc) --> n                    stencil.comp, limit_normals.comp
                 n --regular_from_sectors, normalize--> N_L                       stencil.comp
    b            control_blend_weights --blend_weight_tables--> --blend_weight_limit (clamp)--> b   stencil.comp

The blend weights do not depend on positions, so they are computed once, when the pipeline is made.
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
from ..indexing import offsets_from_sizes, unique_values
from ..shading.plan import Faces, Frame, Plan
from ..subdiv.tables import Table
from . import programs
from .programs import BINDINGS
from .context import check_capabilities
from .tables import GpuLimitTable, GpuTable, fill_buffer, int_buffer, make_buffer, read_floats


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


def _vec3_buffer(ctx, count: int) -> moderngl.Buffer:
    return make_buffer(ctx, nbytes=12 * count)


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


def largest_buffer_bytes(plan: Plan) -> int:
    """The size of the largest storage buffer the pipeline makes for a plan (tables and vec3 arrays)."""
    tables = (plan.vertex_tables + plan.normal_tables + plan.blend_weight_tables +
              [plan.slot_init, plan.normal_limit, plan.limit_position, plan.tangent1, plan.tangent2,
               plan.corner_normal, plan.regular_from_sectors, plan.blend_weight_limit])
    table_bytes = max(4 * max(t.nnz, t.num_rows + 1) for t in tables)
    if plan.limit_fused is not None:
        table_bytes = max(table_bytes, 12 * plan.limit_fused.nnz)
    vec3_bytes = 12 * max(plan.limit_position.num_rows, plan.num_slots, len(plan.level_faces.indices))
    return max(table_bytes, vec3_bytes)


def check_storage_size(ctx: moderngl.Context, plan: Plan) -> None:
    """Refuse, before anything is uploaded, a plan whose buffers exceed the driver's storage-block size."""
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

    A pipeline owns its buffers: ``release()`` (or leaving a ``with`` block) frees all of them, and
    a constructor that fails frees what it made.
    """

    def __init__(self, ctx: moderngl.Context, plan: Plan):
        self.ctx = ctx
        check_capabilities(ctx)
        self.plan = None
        self._objects: dict = {}   # name -> GpuTable | GpuFaces | moderngl.Buffer, the one owner of each
        self._sources: dict = {}   # name -> the Table / Faces / array uploaded under that name
        self._has_positions = False
        self.origin = np.zeros(3)  # GPU positions are relative to this (see the module docstring)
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

    def _table(self, name: str, table) -> GpuTable:
        """The GPU copy of ``table`` under ``name``: made, refilled in place, or kept as it is."""
        old = self._objects.get(name)
        if old is None:
            old = self._objects[name] = GpuTable(self.ctx, table)
        elif not _same_table(self._sources.get(name), table):
            old.set(table)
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
        """A work buffer of at least ``nbytes`` under ``name`` (re-allocated only when it must grow)."""
        old = self._objects.get(name)
        if old is None:
            old = self._objects[name] = make_buffer(self.ctx, nbytes=nbytes)
        elif old.size < nbytes:
            old.orphan(max(int(nbytes), 4))
        return old

    def _drop(self, prefix: str, keep: int) -> None:
        """Release the numbered objects ``prefix{k}`` for k >= keep (a plan with fewer levels)."""
        k = keep
        while f"{prefix}{k}" in self._objects:
            self._objects.pop(f"{prefix}{k}").release()
            self._sources.pop(f"{prefix}{k}", None)
            k += 1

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
        previous_controls = self.level_counts[0] if self.plan is not None else None
        self.vertex_tables = self._tables("vertex table ", plan.vertex_tables)
        self.slot_init = self._table("slot init", plan.slot_init)
        self.normal_tables = self._tables("normal table ", plan.normal_tables)
        self.normal_limit = self._table("normal limit", plan.normal_limit)
        self._set_limit_tables(plan)
        self._set_limit_normal_tables(plan)
        self.blend_weight_tables = self._tables("weight table ", plan.blend_weight_tables)
        self.blend_weight_limit = self._table("weight limit", plan.blend_weight_limit)
        self.shading_faces = self._faces("shading faces", plan.shading_faces)
        self.level_faces = self._faces("level faces", plan.level_faces)

        counts = self._level_counts(plan)
        n_l = counts[-1]
        keep_positions = self._has_positions and previous_controls == counts[0]
        self.level_counts = counts
        self.level_positions = self._buffers("positions ", [12 * n for n in counts])
        self.positions = self.level_positions[-1]
        self.limit_positions = self._buffer("limit positions", 12 * n_l)
        self._area = self._buffer("area vectors", 12 * self.shading_faces.num_faces)
        slot_counts = [plan.slot_init.num_rows] + [t.num_rows for t in plan.normal_tables]
        self._slots = self._buffers("slots ", [12 * n for n in slot_counts])
        self.subdivided_normals = self._buffer("subdivided normals", 12 * plan.num_slots)
        self._tangent1 = self._buffer("tangent1 values", 12 * plan.num_slots)
        self._tangent2 = self._buffer("tangent2 values", 12 * plan.num_slots)
        if self.limit_fused is not None:
            # slots that neither the fused table nor the tangent rows write are read as zero
            zeros = np.zeros(3 * plan.num_slots, np.float32)
            fill_buffer(self._tangent1, zeros)
            fill_buffer(self._tangent2, zeros)
        self._corner_cross = self._buffer("corner crosses", 12 * max(self._num_listed_corners, 1))
        self._corner_normal = self._buffer("corner normal values", 12 * plan.num_slots)
        # rows of the corner-normal table without entries are read as zero: cleared once per plan
        fill_buffer(self._corner_normal, np.zeros(3 * plan.num_slots, np.float32))
        if self.regular_from_sectors.rows is None:
            self._sector_normals = self._buffer("sector normals", 12 * plan.num_slots)
        self.limit_normals = self._buffer("limit normals", 12 * plan.num_slots)
        w_counts = [len(plan.control_blend_weights)] + [t.num_rows for t in plan.blend_weight_tables]
        self._weights = self._buffers("weights ", [4 * n for n in w_counts])
        fill_buffer(self._weights[0], np.asarray(plan.control_blend_weights, dtype=np.float32))
        self.blend_weights = self._buffer("blend weights", 4 * n_l)
        self.plan = plan
        self._evaluate_weights()
        self._has_positions = keep_positions
        self._shift, self._limit_shift, self._centering = self._translation_response(plan)

    def _row_table(self, name: str, table, rows) -> GpuTable:
        """As _table, for a GpuTable with a row list (stencil.comp's ROW_LIST) or without one."""
        old = self._objects.get(name)
        if old is not None and (old.rows is None) != (rows is None):
            self._objects.pop(name).release()
            self._sources.pop(name, None)
            old = None
        if old is None:
            old = self._objects[name] = GpuTable(self.ctx, table, rows)
        else:
            source = self._sources.get(name)
            same_rows = (rows is None) or (source is not None and source[1] is not None
                                           and np.array_equal(source[1], rows))
            if not (same_rows and _same_table(source[0] if source else None, table)):
                old.set(table, rows)
        self._sources[name] = (table, rows)
        return old

    def _set_limit_tables(self, plan: Plan) -> None:
        """Limit positions and tangents: from plan.limit_fused where the plan has it (each level-L
        position read once for the three; the tangent rows it does not hold, those of sector slots,
        as row-list tables), else from the three tables."""
        fused = plan.limit_fused
        n_l = plan.limit_position.num_rows
        usable = (fused is not None and fused.num_rows == n_l and fused.num_inputs == n_l
                  and plan.vertex_sectors is not None and len(plan.vertex_sectors) == n_l)
        if not usable:
            for name in ("limit fused", "tangent1 rest", "tangent2 rest"):
                if name in self._objects:
                    self._objects.pop(name).release()
                    self._sources.pop(name, None)
            self.limit_fused = None
            self.limit_position = self._table("limit position", plan.limit_position)
            self.tangent1 = self._table("tangent1", plan.tangent1)
            self.tangent2 = self._table("tangent2", plan.tangent2)
            return
        for name in ("limit position", "tangent1", "tangent2"):
            if name in self._objects:
                self._objects.pop(name).release()
                self._sources.pop(name, None)
        old = self._objects.get("limit fused")
        if old is None:
            old = self._objects["limit fused"] = GpuLimitTable(self.ctx, fused)
        elif self._sources.get("limit fused") is not fused:
            old.set(fused)
        self._sources["limit fused"] = fused
        self.limit_fused = old
        covered = np.zeros(plan.num_slots, bool)
        covered[:n_l] = np.asarray(plan.vertex_sectors) == 0
        for name, table in (("tangent1", plan.tangent1), ("tangent2", plan.tangent2)):
            sizes = np.diff(table.offsets)
            rows = np.flatnonzero(~covered & (sizes > 0))
            s = sizes[rows]
            ent = np.repeat(table.offsets[:-1][rows] - offsets_from_sizes(s)[:-1], s) + np.arange(int(s.sum()))
            rest = Table(offsets_from_sizes(s), table.indices[ent], table.weights[ent], table.num_inputs)
            setattr(self, name, self._row_table(f"{name} rest", rest, rows))

    def _set_limit_normal_tables(self, plan: Plan) -> None:
        """The corner-normal and regular-from-sectors steps, done only where they change something.

        corner_normal reads few face corners (those of corner-rule sectors, smooth valence-2
        vertices and one-face crease sectors): only those corners' crosses are computed, listed as
        vertex triples (corner_cross.comp with CORNER_LIST), and only the rows with entries are
        written (the others stay zero).  regular_from_sectors is the identity except at the regular
        slots of sharp vertices: limit_normals.comp then writes N_L straight into ``limit_normals``
        and only those rows are replaced, in place (they read sector slots, which it does not write).
        """
        cn = plan.corner_normal
        listed = unique_values(cn.indices)
        faces = plan.level_faces
        if listed.size:
            off = np.asarray(faces.offsets)
            idx = np.asarray(faces.indices)
            f = np.searchsorted(off, listed, side="right") - 1
            nxt = np.where(listed + 1 == off[f + 1], off[f], listed + 1)
            prv = np.where(listed == off[f], off[f + 1] - 1, listed - 1)
            triples = np.stack([idx[listed], idx[nxt], idx[prv]], axis=1).ravel().astype(np.int32)
        else:
            triples = np.zeros(3, np.int32)
        buf = self._objects.get("listed corners")
        if buf is None:
            buf = self._objects["listed corners"] = make_buffer(self.ctx, triples)
        else:
            fill_buffer(buf, triples)
        self._listed_corners = buf
        self._num_listed_corners = int(listed.size)
        sizes = np.diff(cn.offsets)
        cn_rows = np.flatnonzero(sizes > 0)
        compact = Table(offsets_from_sizes(sizes[cn_rows]), np.searchsorted(listed, cn.indices),
                        cn.weights, max(int(listed.size), 1))
        self.corner_normal = self._row_table("corner normal", compact, cn_rows)

        rfs = plan.regular_from_sectors
        sizes = np.diff(rfs.offsets)
        n = rfs.num_rows
        first = np.minimum(rfs.offsets[:-1], max(rfs.nnz - 1, 0))
        identity = (sizes == 1) & (rfs.indices[first] == np.arange(n)) & (rfs.weights[first] == 1.0) \
            if rfs.nnz else np.zeros(n, bool)
        rows = np.flatnonzero(~identity)
        keep = np.repeat(~identity, sizes)
        read = rfs.indices[keep]
        written = np.zeros(n, bool)
        written[rows] = True
        if not written[read].any():
            compact = Table(offsets_from_sizes(sizes[rows]), read, rfs.weights[keep], rfs.num_inputs)
            self.regular_from_sectors = self._row_table("regular from sectors", compact, rows)
        else:   # rows that read rows that are replaced too: the whole table, out of place
            self.regular_from_sectors = self._row_table("regular from sectors", rfs, None)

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
        if len(plan.shading_faces.offsets) - 1 != plan.slot_init.num_inputs:
            problems.append("slot_init inputs != level-S faces")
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

    @staticmethod
    def _translation_response(plan: Plan):
        """How a translation o of the control points moves each level's points (R_l o) and the limit
        positions, and whether tangents and face normals ignore it (then centering is exact)."""
        shift = [np.ones(plan.vertex_tables[0].num_inputs if plan.vertex_tables else plan.limit_position.num_inputs)]
        for t in plan.vertex_tables:
            shift.append(t.apply(shift[-1]))
        r_l = shift[-1]
        ok = all(np.abs(t.apply(r_l)).max(initial=0.0) < 1e-9 for t in (plan.tangent1, plan.tangent2))
        for faces, r in ((plan.shading_faces, shift[plan.shading_level]), (plan.level_faces, r_l)):
            ok = ok and bool(np.all(np.abs(r[np.asarray(faces.indices)] - 1.0) < 1e-9))
        return shift, plan.limit_position.apply(r_l), ok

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
            self.origin = (p.min(0) + p.max(0)) / 2 if self._centering else np.zeros(3)
            self.level_positions[0].write(np.ascontiguousarray(p - self.origin, dtype=np.float32).tobytes())
        self._has_positions = True

    def _evaluate_weights(self) -> None:
        for l, t in enumerate(self.blend_weight_tables):
            t.apply(self._weights[l], self._weights[l + 1], 1, step=f"weight table {self.plan.weights_level + l}")
        self.blend_weight_limit.apply(self._weights[-1], self.blend_weights, 1,
                                clamp_output=bool(self.plan.clamp_blend_weights), step="weight limit")

    def _face_kernel(self, name: str, faces: GpuFaces, positions: moderngl.Buffer, out: moderngl.Buffer) -> None:
        prog = programs.compute_program(self.ctx, name)
        faces.bind()
        positions.bind_to_storage_buffer(BINDINGS["INPUT_BINDING"])
        out.bind_to_storage_buffer(BINDINGS["OUTPUT_BINDING"])
        programs.run(self.ctx, prog, faces.num_faces, name)

    def evaluate_positions(self) -> None:
        """Only the position tables, P_0 -> P_L (what OpenSubdiv's stencil evaluation computes)."""
        if not self._has_positions:
            raise RuntimeError("set_control_positions() before evaluate_positions()")
        P = self.level_positions
        for l, t in enumerate(self.vertex_tables):
            t.apply(P[l], P[l + 1], step=f"vertex table {l}")
        self.ctx.memory_barrier(moderngl.ALL_BARRIER_BITS)

    def evaluate(self, averaging: str | None = None) -> None:
        """Run every kernel for the current control positions (see the module docstring).

        ``averaging`` ("linear" / "spherical", default: the plan's) only selects kernels, so it can
        change between frames without a new plan.
        """
        if not self._has_positions:
            raise RuntimeError("set_control_positions() before evaluate()")
        plan = self.plan
        spherical = (averaging or plan.averaging) == "spherical"
        P = self.level_positions
        for l, t in enumerate(self.vertex_tables):
            t.apply(P[l], P[l + 1], step=f"vertex table {l}")
        # N_S
        self._face_kernel("face_area_vectors.comp", self.shading_faces, P[plan.shading_level], self._area)
        self.slot_init.apply(self._area, self._slots[0], normalize_output=True, step="slot init")
        for l, t in enumerate(self.normal_tables):
            t.apply(self._slots[l], self._slots[l + 1], spherical=spherical,
                    step=f"normal table {plan.shading_level + l}")
        self.normal_limit.apply(self._slots[-1], self.subdivided_normals, spherical=spherical,
                                normalize_output=not spherical, step="normal limit")
        # limit positions and N_L
        p_l = self.positions
        if self.limit_fused is not None:
            self.limit_fused.apply(p_l, (self.limit_positions, self._tangent1, self._tangent2),
                                   step="limit position and tangents")
        else:
            self.limit_position.apply(p_l, self.limit_positions, step="limit position")
        self.tangent1.apply(p_l, self._tangent1, step="tangent1")
        self.tangent2.apply(p_l, self._tangent2, step="tangent2")
        if self._num_listed_corners:
            prog = programs.compute_program(self.ctx, "corner_cross.comp", {"CORNER_LIST": True})
            self._listed_corners.bind_to_storage_buffer(BINDINGS["FACE_INDICES_BINDING"])
            p_l.bind_to_storage_buffer(BINDINGS["INPUT_BINDING"])
            self._corner_cross.bind_to_storage_buffer(BINDINGS["OUTPUT_BINDING"])
            programs.run(self.ctx, prog, self._num_listed_corners, "corner_cross.comp (listed corners)")
            self.corner_normal.apply(self._corner_cross, self._corner_normal, step="corner normal")
        in_place = self.regular_from_sectors.rows is not None
        sector_normals = self.limit_normals if in_place else self._sector_normals
        prog = programs.compute_program(self.ctx, "limit_normals.comp")
        self._tangent1.bind_to_storage_buffer(BINDINGS["INPUT_BINDING"])
        self._tangent2.bind_to_storage_buffer(BINDINGS["INPUT2_BINDING"])
        self._corner_normal.bind_to_storage_buffer(BINDINGS["INPUT3_BINDING"])
        sector_normals.bind_to_storage_buffer(BINDINGS["OUTPUT_BINDING"])
        programs.run(self.ctx, prog, self.plan.num_slots, "limit_normals.comp")
        self.regular_from_sectors.apply(sector_normals, self.limit_normals, normalize_output=True,
                                        step="regular from sectors")
        # make the results visible to vertex pulling and to buffer reads
        self.ctx.memory_barrier(moderngl.ALL_BARRIER_BITS)

    def read_frame(self) -> Frame:
        """Read the buffers back as float64 arrays (a viewer.shading.plan.Frame)."""
        self.ctx.finish()
        o = self.origin
        levels = [read_floats(b, n, 3) + r[:, None] * o
                  for b, n, r in zip(self.level_positions, self.level_counts, self._shift)]
        n_l = self.level_counts[-1]
        return Frame(
            positions=levels[-1],
            limit_positions=read_floats(self.limit_positions, n_l, 3) + self._limit_shift[:, None] * o,
            limit_normals=read_floats(self.limit_normals, self.plan.num_slots, 3),
            subdivided_normals=read_floats(self.subdivided_normals, self.plan.num_slots, 3),
            blend_weights=read_floats(self.blend_weights, n_l),
            level_positions=levels,
        )

    def release(self) -> None:
        """Free every GPU object of the pipeline (safe to call twice)."""
        for obj in self._objects.values():
            obj.release()
        self._objects.clear()
        self._sources.clear()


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
