"""Drawing a Plan: the surface (vertex pulling from the pipeline's buffers) and the control cage.

``Renderer(ctx, plan, options)`` owns a GpuPipeline (or shares one) and draws into any framebuffer
with ``draw(fbo, camera, options)``: the surface with the picture mode of ``options`` (SPEC §6,
evaluated per pixel in shaders/surface.frag), the level-L wireframe where ``options.wireframe``
says so and, when set, the control cage and the highlighted cage elements.  A new plan (an edit,
other options) is taken with ``set_plan`` into the same GPU objects.

The cage is depth-tested against the surface as picking (viewer/app/picking.py) judges what can
be clicked: a part of an edge counts as visible where it lies behind the surface by at most
``CAGE_VISIBLE_BEHIND`` times the edge's length (shaders/behind.glsl moves the fragment's depth by
that much); visible parts are drawn at full strength, hidden ones dimmed (``HIDDEN_STRENGTH``), and
with x-ray (``draw(..., xray=True)``) every part at full strength.  The highlights follow the same
rule with the slack their layer gives per element.  Nothing but the surface writes depth, so the
depth buffer holds the surface alone (what picking reads back).  The wireframe (the level-L faces'
edges at the drawn positions, 1 pixel, dim) is depth-tested against the surface drawn with a
polygon offset; the surface's own depth is drawn back after it (depth only).

Cameras are viewer.gpu.camera's; headless images (a multisampled offscreen framebuffer read back)
are viewer.gpu.headless's.

On a software rasteriser (llvmpipe) under glibc, the first Renderer of a process sets glibc's heap
to keep a frame's memory for the next (``keep_frame_memory``), a setting of the whole process.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..errors import SemisharpError
from ..indexing import run_index
from ..memory import keep_heap
from ..mesh.mesh import corner_neighbours
from ..options import NORMAL_FIELDS, Options
from ..picture_modes import DIFFERENCE_RANGE_DEGREES, picture_mode, shader_defines
from ..shading import incremental
from ..shading.plan import Faces, Plan
from . import programs
from .camera import Camera
from .context import check_capabilities, check_gl
from .objects import same
from .pipeline import GpuPipeline
from .storage import bind_storage
from .tables import ActiveRows, fill_buffer, float_buffer, int_buffer, read_floats

DEFAULT_LIGHT = (-0.45, 0.6, 1.0)   # view space: from the upper left, in front (also the isophote direction)
CAGE_VISIBLE_BEHIND = 0.5   # a cage edge may lie this fraction of its length behind the surface (= picking.VISIBLE_BEHIND)
HIDDEN_STRENGTH = 0.25      # the opacity of cage edges and highlights hidden behind the surface
WIRE_COLOR = (0.08, 0.09, 0.11, 0.35)   # the level-L wireframe: thin (1 pixel) and dim
WIRE_POLYGON_OFFSET = (1.0, 1.0)        # the surface is pushed back this much (factor, units) under it

# Shared with surface.frag as MODE_* / FIELD_* defines (viewer.picture_modes, viewer.options).
SURFACE_DEFINES = {**shader_defines(),
                   **{f"FIELD_{f.upper()}": i for i, f in enumerate(NORMAL_FIELDS)}}


# --------------------------------------------------------------------------- geometry helpers

def face_edges(faces: Faces) -> np.ndarray:
    """(E, 2) int32: the unique undirected edges of the faces (sides of every face), each (i, j), i < j."""
    off = np.asarray(faces.offsets, dtype=np.int64)
    idx = np.asarray(faces.indices, dtype=np.int64)
    if len(idx) == 0:
        return np.zeros((0, 2), np.int32)
    nxt = corner_neighbours(off)[0]
    a, b = np.minimum(idx, idx[nxt]), np.maximum(idx, idx[nxt])
    n = int(idx.max()) + 1
    keys = np.unique(a * n + b)
    return np.stack([keys // n, keys % n], axis=1).astype(np.int32)


def fan_triangles(faces: Faces) -> np.ndarray:
    """(3 T,) int32 face-corner ids: face (c0, .., c_{k-1}) -> (c0, c_j, c_{j+1}), j = 1..k-2."""
    off = np.asarray(faces.offsets, dtype=np.int64)
    sizes = np.diff(off)
    tris = np.maximum(sizes - 2, 0)
    face = np.repeat(np.arange(len(sizes)), tris)
    j = run_index(tris) + 1
    first = off[:-1][face]
    return np.stack([first, first + j, first + j + 1], axis=1).ravel().astype(np.int32)


def coarser_quads(faces: Faces, steps: int) -> np.ndarray | None:
    """(Q, 4) face-corner ids of the faces ``steps`` levels coarser than ``faces``, each corner one
    of a face of ``faces`` (drawn with that corner's vertex and normal slot), or None where
    ``faces`` are not laid out as Catmull-Clark refines quads.

    A refined quad level holds four children per parent quad, in the parent's corner order; child
    k is (vertex child of the parent's corner k, edge child, face point, edge child of the edge
    before), so its corner 2 is the face point all four share, its corner 1 the edge point child
    k + 1 has as corner 3, and the parent quad is the corners 0 of its four children.  Each step
    checks that and takes those corners; a level with holes, triangles (Loop) or the polygons of
    level 0 is not so laid out.  The coarse surface passes through level-L limit points with their
    limit normals, as the full one does: a cheaper picture of the same surface (the viewer draws it
    while the camera moves).
    """
    levels = coarser_quad_levels(faces, steps)
    return levels[steps] if len(levels) > steps else None


def coarser_quad_levels(faces: Faces, steps: int) -> list:
    """[coarser_quads(faces, k) for k = 0, 1, ...] up to ``steps``, as far as they exist (one pass:
    each level is made from the one before)."""
    off = np.asarray(faces.offsets, np.int64)
    idx = np.asarray(faces.indices, np.int64)
    if len(off) < 2 or not np.all(np.diff(off) == 4):
        return []
    quads = off[:-1, None] + np.arange(4)           # the faces' own corners
    levels = [quads]
    for _ in range(steps):
        if len(quads) == 0 or len(quads) % 4:
            break
        groups = quads.reshape(-1, 4, 4)            # parent, child k, corner j
        v = idx[groups]
        if not (np.all(v[:, :, 2] == v[:, :1, 2]) and np.all(v[:, :, 1] == np.roll(v[:, :, 3], -1, axis=1))):
            break
        quads = groups[:, :, 0]
        levels.append(quads)
    return levels


def face_corners(faces: Faces) -> int:
    """The corners of every drawn face where they all have as many (4 after a Catmull-Clark step,
    3 after a Loop step), else 1: the face areas are held per ``face_corners`` corners, so per face
    or, for faces of several sizes (the n-gons of level 0), per corner, and the vertex shaders read
    corner c's at c / face_corners."""
    sizes = np.diff(np.asarray(faces.offsets, np.int64))
    return int(sizes[0]) if sizes.size and np.all(sizes == sizes[0]) else 1


def face_area_slots(faces: Faces) -> int:
    """The face-area vectors a Renderer holds for ``faces`` (one per face_corners corners)."""
    return len(faces.indices) // face_corners(faces)


def sequential_triangles(faces: Faces) -> bool:
    """Whether fan_triangles(faces) is 0, 1, 2, ...: every face a triangle (Loop's levels).  Such
    triangles are drawn without their index buffer: the same vertex ids in the same order, without
    llvmpipe's index fetch and vertex cache."""
    off = np.asarray(faces.offsets, np.int64)
    return len(off) > 1 and bool(np.all(np.diff(off) == 3))


def quad_triangles(quads: np.ndarray) -> np.ndarray:
    """(3 T,) int32: quads (Q, 4) of face-corner ids fanned as fan_triangles fans a face."""
    return np.asarray(quads, np.int64)[:, [0, 1, 2, 0, 2, 3]].ravel().astype(np.int32)


# --------------------------------------------------------------------------- frame memory (llvmpipe)

# llvmpipe (Mesa's software rasteriser) bins each frame's triangles into memory it allocates with
# malloc and frees when the frame is drawn: a few hundred bytes a triangle that covers a pixel,
# 13 MB a frame for Suzanne at level 3.  Where glibc returns that memory to the system, every
# frame faults it in again (3,300 page faults a frame, a third of that draw).  So, on a software
# rasteriser, a renderer keeps the process's heap (viewer.memory.keep_heap, which the command
# line sets at start anyway): a frame's memory then stays mapped for the next.
SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast")


def keep_frame_memory(ctx: moderngl.Context) -> bool:
    """Keep a frame's memory between frames where ``ctx`` is a software rasteriser and the C library
    is glibc (viewer.memory.keep_heap; once per process).  Whether the heap is set so now."""
    renderer = str(ctx.info.get("GL_RENDERER", "")).lower()
    if not any(name in renderer for name in SOFTWARE_RENDERERS):
        return False
    return keep_heap()


# --------------------------------------------------------------------------- renderer

VERTEX_STORAGE_BLOCKS = 7   # the buffers surface.vert pulls from (OpenGL 4.3 itself guarantees none)


class Renderer:
    """Draws one Plan: the surface by vertex pulling from a GpuPipeline's buffers, and the cage.

    Buffers it owns (int32, refilled in place by ``set_plan``): per face corner of the drawn faces
    ``draw_vertex`` (its level-L vertex) and ``draw_slot`` (its normal slot), the faces'
    ``draw_face_offsets``, and ``triangle_index`` (``num_triangle_corners`` face-corner ids, faces
    fanned into triangles); and ``face_area`` (float32, per drawn face its area vector at the drawn
    positions, remade by start_vectors.comp whenever the pipeline evaluated again or the drawn
    positions changed; corner c's is c / ``face_corners``: every face after a subdivision step has
    as many corners, and faces of several sizes have theirs per corner, face_corners 1).  Where every drawn face is a triangle (Loop) the index is 0, 1, 2, ...
    and the surface is drawn without it (``sequential``).  A corner is drawn on its own (not shared with the other faces of
    its vertex) because its normals are turned to its face's side (shaders/draw_corner.glsl).  The surface program is one per picture mode and normal field (the two
    compiled in as SURFACE_MODE / SURFACE_FIELD), made on first use; a frame binds only the one it
    draws.  Every draw binds its arrays first and then takes the program that reads them as they
    are bound (an array past one storage block as texels: viewer.gpu.storage).  The pipeline is its own unless one is passed in (then the caller releases it).
    ``release()`` (or leaving a ``with`` block) frees what it owns; a failed constructor frees
    what it made.
    """

    def __init__(self, ctx: moderngl.Context, plan: Plan, options: Options | None = None,
                 pipeline: GpuPipeline | None = None):
        self.ctx = ctx
        self.options = options if options is not None else Options()
        check_capabilities(ctx)
        keep_frame_memory(ctx)
        blocks = int(ctx.info.get("GL_MAX_VERTEX_SHADER_STORAGE_BLOCKS", 0) or 0)
        if blocks < VERTEX_STORAGE_BLOCKS:
            raise SemisharpError(f"this OpenGL driver offers {blocks} storage buffers to vertex shaders; drawing "
                                 f"needs {VERTEX_STORAGE_BLOCKS} (Mesa and current GPU drivers have 16 or more)")
        self._owned: list = []
        self._cage = None  # (edges buffer, sharpness buffer, edge count)
        self._highlights: list = []  # (primitive, ids buffer, count, rgba, size, slack buffer) over the cage
        self._wire = None            # (edges buffer, edge count) of the drawn faces, made on first use
        self._owns_pipeline = pipeline is None
        self._surfaces: dict = {}    # (mode, normal field, texel arrays) -> (program, vertex array), see _surface
        self._plain: dict = {}       # program -> its vertex array without the index (sequential triangles)
        self._indexed: dict = {}     # program -> its vertex array with the triangle index
        self._coarser: dict = {}     # steps -> (index buffer, corners, {program: vertex array}) or None
        self._coarse_levels = None   # coarser_quad_levels of the drawn faces, made on first use
        self.pipeline = pipeline
        try:
            if pipeline is None:
                self.pipeline = GpuPipeline(ctx, plan)
            triangles = fan_triangles(plan.faces)       # face-corner ids
            self.draw_vertex = self._own(int_buffer(ctx, plan.faces.indices))
            self.draw_slot = self._own(int_buffer(ctx, plan.corner_slot))
            self.draw_face_offsets = self._own(int_buffer(ctx, plan.faces.offsets))
            self.face_corners = face_corners(plan.faces)
            self.face_area = self._own(ctx.buffer(reserve=max(12 * face_area_slots(plan.faces), 4)))
            self._areas_of = None      # (pipeline evaluation, positions buffer, plan) the face areas are of
            self._area_faces = None    # the ActiveRows of an incremental face-area pass, made on first use
            self._evaluated_as = None  # (pipeline evaluation, plan, averaging) of the renderer's last evaluation
            self.num_triangle_corners = len(triangles)
            self.triangle_index = self._own(int_buffer(ctx, triangles))
            self.sequential = sequential_triangles(plan.faces)   # the triangle index is 0, 1, 2, ...
            self._surface(self.options.mode, self.options.normals)   # the first picture's, made now
            for vertex, fragment in (("cage.vert", "cage.frag"), ("highlight.vert", "highlight.frag"),
                                     ("wire.vert", "wire.frag"), ("surface_depth.vert", "surface_depth.frag")):
                programs.render_program(ctx, vertex, fragment)     # (compiled now; their variants on first use)
        except Exception:
            self.release()
            raise
        self.plan = plan

    def _own(self, obj):
        self._owned.append(obj)
        return obj

    def _surface(self, mode: str, normals: str, texels: dict | None = None) -> tuple[moderngl.Program,
                                                                                        moderngl.VertexArray]:
        """The surface program of picture mode ``mode`` with normal field ``normals``, and its vertex
        array (no attributes: the triangle index only); ``texels``: the arrays bound as texels
        (the TEXELS_* defines that bind_surface set, viewer.gpu.storage)."""
        key = (mode, normals, tuple(sorted(texels or ())))
        made = self._surfaces.get(key)
        if made is None:
            picture = picture_mode(mode)
            prog = programs.render_program(self.ctx, "surface.vert", "surface.frag", {
                **SURFACE_DEFINES, "SURFACE_MODE": picture.define, "SURFACE_FIELD": f"FIELD_{normals.upper()}",
                "WORLD_SPACE_NORMALS": picture.world_normals, **(texels or {})})
            made = self._surfaces[key] = (prog, self._indexed_vao(prog))
        return made

    def _indexed_vao(self, prog: moderngl.Program) -> moderngl.VertexArray:
        """``prog``'s vertex array with the triangle index (no attributes)."""
        vao = self._indexed.get(prog.glo)
        if vao is None:
            vao = self._indexed[prog.glo] = self._own(self.ctx.vertex_array(prog, [], index_buffer=self.triangle_index,
                                                                            index_element_size=4))
        return vao

    def _program(self, vertex: str, fragment: str, arrays) -> moderngl.Program:
        """Bind ``arrays`` ((buffer, binding, GLSL element type) triples, viewer.gpu.storage) and
        return the program of ``vertex`` + ``fragment`` that reads them as they are bound."""
        texels: dict = {}
        for buffer, binding, kind in arrays:
            bind_storage(buffer, binding, texels, kind)
        return programs.render_program(self.ctx, vertex, fragment, texels)

    def _plain_vao(self, prog: moderngl.Program) -> moderngl.VertexArray:
        """``prog``'s vertex array without an index buffer (gl_VertexID = the triangle corner's own
        index: the face corner of sequential triangles)."""
        vao = self._plain.get(prog.glo)
        if vao is None:
            vao = self._plain[prog.glo] = self._own(self.ctx.vertex_array(prog, []))
        return vao

    def coarser_steps(self, steps: int) -> int:
        """The most levels, up to ``steps``, that the surface can be drawn coarser (coarser_quads;
        never below level 1)."""
        steps = min(int(steps), max(self.plan.level - 1, 0))
        while steps > 0 and self._coarse(steps) is None:
            steps -= 1
        return steps

    def _coarse(self, steps: int):
        """(index buffer, corner count, vertex arrays) of the surface ``steps`` levels coarser, or None."""
        if steps not in self._coarser:
            if self._coarse_levels is None:     # every level at once: the picture's rung moves between them
                self._coarse_levels = [None] + coarser_quad_levels(self.plan.faces, max(self.plan.level - 1, 0))[1:]
            quads = self._coarse_levels[steps] if steps < len(self._coarse_levels) else None
            if quads is None:
                self._coarser[steps] = None
            else:
                triangles = quad_triangles(quads)
                self._coarser[steps] = (int_buffer(self.ctx, triangles), len(triangles), {})
        return self._coarser[steps]

    def _coarse_vao(self, steps: int, prog: moderngl.Program) -> tuple[moderngl.VertexArray, int]:
        buffer, count, vaos = self._coarse(steps)
        vao = vaos.get(prog.glo)
        if vao is None:
            vao = vaos[prog.glo] = self.ctx.vertex_array(prog, [], index_buffer=buffer, index_element_size=4)
        return vao, count

    def _release_coarser(self) -> None:
        for made in self._coarser.values():
            if made is not None:
                for vao in made[2].values():
                    vao.release()
                made[0].release()
        self._coarser = {}
        self._coarse_levels = None

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def set_plan(self, plan: Plan, control_positions: np.ndarray | None = None) -> None:
        """Draw ``plan`` from now on, in the same GPU objects (see GpuPipeline.set_plan).

        The pipeline is evaluated again with ``control_positions``, or with the ones it holds when
        the control mesh kept its vertex count; the cage stays (it is the caller's to change).
        The plan drawn already (an edit that changed no table returns it: viewer.shading.local),
        without new positions, its evaluation the renderer's last with that averaging, changes
        nothing.
        """
        if plan is self.plan and control_positions is None and self._evaluated_as == self._evaluation(plan):
            return                          # an edit that changed no table: its evaluation is on the GPU
        self.pipeline.set_plan(plan)
        old = self.plan
        same_faces = same(old.faces, plan.faces, arrays=True)
        if not same_faces:                  # a sharpness edit keeps them
            self._areas_of = None
            triangles = fan_triangles(plan.faces)
            fill_buffer(self.draw_vertex, np.asarray(plan.faces.indices, np.int32))
            fill_buffer(self.draw_face_offsets, np.asarray(plan.faces.offsets, np.int32))
            self.face_corners = face_corners(plan.faces)
            if self.face_area.size < 12 * face_area_slots(plan.faces):
                self.face_area.orphan(12 * face_area_slots(plan.faces))
            fill_buffer(self.triangle_index, triangles)
            self.num_triangle_corners = len(triangles)
            self.sequential = sequential_triangles(plan.faces)
            self._release_wire()
            self._release_coarser()
        if not (same_faces and np.array_equal(old.corner_slot, plan.corner_slot)):
            fill_buffer(self.draw_slot, np.asarray(plan.corner_slot, np.int32))
        self.plan = plan
        if control_positions is not None:
            self.pipeline.set_control_positions(control_positions)
        if self.pipeline.has_positions:
            self._evaluate(self.options.averaging)

    def _evaluation(self, plan: Plan, averaging: str | None = None) -> tuple:
        p = self.pipeline
        return (p.evaluations, plan.serial, p.plan is plan, averaging or self.options.averaging)

    def _evaluate(self, averaging: str) -> None:
        self.pipeline.evaluate(averaging)
        self._evaluated_as = self._evaluation(self.plan, averaging)

    def set_cage(self, edges: np.ndarray | None, sharpness: np.ndarray | None = None) -> None:
        """Control-cage edges (E, 2) into the control vertices and their (E,) sharpness; None hides it."""
        if self._cage is not None:
            self._cage[0].release(), self._cage[1].release()
            self._cage = None
        if edges is None:
            return
        edges = np.asarray(edges).reshape(-1, 2)
        sharpness = np.zeros(len(edges)) if sharpness is None else np.asarray(sharpness).reshape(-1)
        if len(sharpness) != len(edges):
            raise ValueError("one sharpness per cage edge")
        if len(edges) and (edges.min() < 0 or edges.max() >= self.pipeline.num_control_vertices):
            raise ValueError("cage edge refers to no control vertex")
        edge_buffer = int_buffer(self.ctx, edges.ravel())
        try:
            self._cage = (edge_buffer, float_buffer(self.ctx, sharpness), len(edges))
        except Exception:
            edge_buffer.release()
            raise

    def set_highlights(self, layers) -> None:
        """Cage elements drawn over the cage, in order: ``layers`` of (primitive, control-vertex ids,
        (r, g, b, a), size in pixels[, slack]) with primitive "points" (one id each, a square),
        "segments" (two ids each, a band) or "triangles" (three ids each, filled); [] draws none.
        ``slack`` (one number, or one per element): how far (world units) an element may lie
        behind the surface and still be drawn as visible (default 0); hidden parts are dimmed."""
        self._release_highlights()
        for layer in layers:
            primitive, ids, rgba, size = layer[:4]
            ids = np.asarray(ids, np.int64).ravel()
            per = {"points": 1, "segments": 2, "triangles": 3}[primitive]
            if len(ids) == 0:
                continue
            if len(ids) % per or ids.min() < 0 or ids.max() >= self.pipeline.num_control_vertices:
                raise ValueError(f"highlight {primitive}: ids must come in {per}s and name control vertices")
            elements = len(ids) // per
            slack = np.broadcast_to(np.asarray(layer[4] if len(layer) > 4 else 0.0, np.float64), (elements,))
            vertices = len(ids) if primitive == "triangles" else 6 * elements
            id_buffer = int_buffer(self.ctx, ids)
            try:
                slack_buffer = float_buffer(self.ctx, np.ascontiguousarray(slack))
            except Exception:
                id_buffer.release()
                raise
            self._highlights.append((primitive, id_buffer, vertices, tuple(float(c) for c in rgba),
                                     float(size), slack_buffer))

    def _release_highlights(self) -> None:
        for layer in self._highlights:
            layer[1].release(), layer[5].release()
        self._highlights = []

    def _release_wire(self) -> None:
        if self._wire is not None:
            self._wire[0].release()
            self._wire = None

    def wire_edges(self) -> tuple[moderngl.Buffer, int]:
        """(buffer of (E, 2) level-L vertex ids, E): the edges of the drawn faces (face_edges),
        made when first drawn after a change of the faces."""
        if self._wire is None:
            edges = face_edges(self.plan.faces)
            self._wire = (int_buffer(self.ctx, edges.ravel()) if len(edges) else self.ctx.buffer(reserve=8),
                          len(edges))
        return self._wire

    def update(self, control_positions: np.ndarray, averaging: str | None = None) -> None:
        """Upload new control positions and evaluate the pipeline (``averaging``: default the options')."""
        self.pipeline.set_control_positions(control_positions)
        self._evaluate(averaging or self.options.averaging)

    def drawn_buffer(self, options: Options | None = None) -> moderngl.Buffer:
        """The positions drawn: the limit ones or the level-L ones, as ``options.positions`` says."""
        p = self.pipeline
        opts = options if options is not None else self.options
        return p.limit_positions if opts.positions == "limit" else p.positions

    def framing_points(self, options: Options | None = None) -> np.ndarray:
        """What the camera must frame (world space): the drawn positions, and the control points with the cage."""
        p = self.pipeline
        pts = read_floats(self.drawn_buffer(options), p.level_counts[-1], 3)
        if self._cage is not None:
            pts = np.concatenate([pts, read_floats(p.level_positions[0], p.level_counts[0], 3)])
        return pts + p.origin

    def _face_areas(self, positions: moderngl.Buffer) -> None:
        """Per drawn face, its area vector at ``positions`` (start_vectors.comp with START_AREA and
        PER_FACE), unless they are of the pipeline's current evaluation and those positions;
        after an incremental evaluation of a local rebuild, only of the faces it can move
        (``_moved_faces``)."""
        key = (self.pipeline.evaluations, positions.glo, self.plan.serial)
        if key == self._areas_of:
            return
        faces = len(self.plan.faces.offsets) - 1
        if faces:
            defines = {"START_WEIGHTS": "START_AREA", "PER_FACE": self.face_corners > 1}
            count, where = faces, None
            moved = self._moved_faces(positions)
            if moved is not None:
                if self._area_faces is None:
                    self._area_faces = self._own(ActiveRows(self.ctx))
                self._area_faces.reset()
                count, where = self._area_faces.over(moved, defines)
            if count:
                bind_storage(self.draw_face_offsets, "FACE_OFFSETS_BINDING", defines, "int")
                bind_storage(self.draw_vertex, "FACE_INDICES_BINDING", defines, "int")
                bind_storage(positions, "INPUT_BINDING", defines, "float")
                bind_storage(self.face_area, "OUTPUT_BINDING", defines, "float")
                prog = programs.compute_program(self.ctx, "start_vectors.comp", defines)
                programs.run(self.ctx, prog, count, "face areas", where)
                self.ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
        self._areas_of = key

    def _moved_faces(self, positions: moderngl.Buffer) -> np.ndarray | None:
        """The drawn faces whose area vectors the pipeline's last evaluation can have changed, or
        None for all of them.  Some only where the face areas are of the evaluation just before
        it, at ``positions``, for the plan that the drawn plan is a local rebuild of, and that
        evaluation was incremental (the rows an edit reaches, recomputed with the full
        evaluation's bits): the faces with a corner at a level-L vertex whose position or limit
        position the edit can change (incremental.moved_vertices of the evaluation's Affected)."""
        p, plan = self.pipeline, self.plan
        if (plan.edit_of is None or plan.edited_rows is None or p.plan is not plan
                or p.last_evaluation != "incremental"
                or self._areas_of != (p.evaluations - 1, positions.glo, plan.edit_of)):
            return None
        return incremental.faces_of_vertices(plan.faces, incremental.moved_vertices(p.last_affected),
                                             plan.limit_position.num_rows)

    def bind_surface(self, options: Options | None = None) -> dict:
        """Bind what surface.vert pulls from: the drawn positions, N_L, N_S, b and the face corners
        (with their faces' area vectors, made first where the positions changed).  Returns the
        TEXELS_* defines of the arrays bound as texels (viewer.gpu.storage), for the program."""
        p = self.pipeline
        self._face_areas(self.drawn_buffer(options))
        texels: dict = {}
        for buffer, binding, kind in ((self.drawn_buffer(options), "POSITIONS_BINDING", "float"),
                                      (p.limit_normals, "LIMIT_NORMALS_BINDING", "float"),
                                      (p.subdivided_normals, "SUBDIVIDED_NORMALS_BINDING", "float"),
                                      (p.blend_weights, "BLEND_WEIGHTS_BINDING", "float"),
                                      (self.draw_vertex, "CORNER_VERTEX_BINDING", "int"),
                                      (self.draw_slot, "CORNER_SLOT_BINDING", "int"),
                                      (self.face_area, "FACE_AREA_BINDING", "float")):
            bind_storage(buffer, binding, texels, kind)
        return texels

    def _matrices(self, prog: moderngl.Program, camera: Camera) -> None:
        # the pipeline's positions are relative to its origin: fold the shift into the view matrix
        # (in float64, so the float32 shader never sees the large absolute coordinates)
        model = np.eye(4)
        model[:3, 3] = self.pipeline.origin
        prog["view"].write(np.asarray(camera.view @ model, np.float32).T.tobytes())
        prog["projection"].write(np.asarray(camera.projection, np.float32).T.tobytes())

    def draw(self, fbo: moderngl.Framebuffer, camera: Camera, options: Options | None = None,
             light=DEFAULT_LIGHT, viewport=None, xray: bool = False, coarser: int = 0) -> None:
        """Draw the surface (the wireframe, the cage and the highlights over it) into ``fbo`` with
        ``camera``; does not clear.

        ``options`` (default: the renderer's own) supplies what the picture shows: mode, normal
        field, p, isophote frequency, wireframe and limit / level positions; none of them needs new
        tables, so they may change every frame.  ``light``: the light (and isophote) direction in
        view space.  ``viewport``: (x, y, w, h) in the framebuffer, default all of it.  ``xray``:
        the cage and the highlights at full strength behind the surface too (else dimmed there).
        ``coarser``: the surface that many levels coarser (``coarser_steps``; no wireframe), the
        cheap picture of an interactive frame.
        """
        ctx = self.ctx
        opts = options if options is not None else self.options
        fbo.use()
        if viewport is not None:
            ctx.viewport = tuple(int(v) for v in viewport)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)
        prog, vao = self._surface(opts.mode, opts.normals, self.bind_surface(opts))
        self._matrices(prog, camera)
        prog["face_corners"] = self.face_corners
        for name in ("p",) + picture_mode(opts.mode).uniforms:   # p: every mode's N_B
            if name not in prog:   # a uniform the picture does not use is optimised away
                continue
            if name == "light_direction":
                d = np.asarray(light, dtype=np.float64)
                prog[name] = tuple(float(v) for v in d / (np.linalg.norm(d) or 1.0))
            elif name == "difference_range":
                prog[name] = float(DIFFERENCE_RANGE_DEGREES)
            else:                  # an Options field of that name (picture_modes)
                prog[name] = float(getattr(opts, name))
        coarser = self.coarser_steps(coarser) if coarser > 0 else 0
        corners = self.num_triangle_corners
        if coarser:
            vao, corners = self._coarse_vao(coarser, prog)
        elif self.sequential:
            vao = self._plain_vao(prog)
        wire = bool(opts.wireframe) and self.num_triangle_corners > 0 and not coarser
        if wire:   # the surface a little behind its own edges, so that they pass the depth test
            ctx.polygon_offset = WIRE_POLYGON_OFFSET
        try:
            if corners:
                vao.render(moderngl.TRIANGLES, vertices=corners)
        finally:
            if wire:
                ctx.polygon_offset = (0.0, 0.0)
        check_gl(ctx, "drawing the surface")
        overlays = wire or (self._cage is not None and self._cage[2]) or self._highlights
        if not overlays:
            return
        # overlays: blended, depth-tested against the surface, writing no depth
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        fbo.depth_mask = False
        try:
            if wire:
                self._draw_wireframe(camera, opts)
                self._restore_surface_depth(fbo, camera, opts)
            if self._cage is not None and self._cage[2]:
                self._draw_cage(camera, xray)
            if self._highlights:
                self._draw_highlights(fbo, camera, viewport, xray)
        finally:
            fbo.depth_mask = True
            ctx.depth_func = "<"
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.disable(moderngl.BLEND)

    def _passes(self, xray: bool):
        """(depth test, depth function, strength) of each pass of a depth-tested overlay: the parts
        behind the surface dimmed and those in front at full strength, or with x-ray one pass, all
        at full strength."""
        if xray:
            return ((False, "<=", 1.0),)
        return ((True, ">", HIDDEN_STRENGTH), (True, "<=", 1.0))

    def _depth_pass(self, test: bool, func: str) -> None:
        if test:
            self.ctx.enable(moderngl.DEPTH_TEST)
            self.ctx.depth_func = func
        else:
            self.ctx.disable(moderngl.DEPTH_TEST)

    def _draw_wireframe(self, camera: Camera, opts: Options) -> None:
        ctx = self.ctx
        edges, count = self.wire_edges()
        if not count:
            return
        prog = self._program("wire.vert", "wire.frag", ((self.drawn_buffer(opts), "POSITIONS_BINDING", "float"),
                                                        (edges, "CAGE_EDGES_BINDING", "int")))
        self._matrices(prog, camera)
        prog["color"] = WIRE_COLOR
        self._depth_pass(True, "<=")
        self._plain_vao(prog).render(moderngl.LINES, vertices=2 * count)
        check_gl(ctx, "drawing the wireframe")

    def _restore_surface_depth(self, fbo, camera: Camera, opts: Options) -> None:
        """The surface's own depth back into the buffer after the wireframe (for which it was pushed
        back by WIRE_POLYGON_OFFSET): its triangles again, depth only (shaders/surface_depth.*)."""
        ctx = self.ctx
        prog = self._program("surface_depth.vert", "surface_depth.frag",
                             ((self.drawn_buffer(opts), "POSITIONS_BINDING", "float"),
                              (self.draw_vertex, "CORNER_VERTEX_BINDING", "int")))
        self._matrices(prog, camera)
        # moderngl applies a framebuffer's colour mask when it is bound, which also sets its viewport
        viewport, mask = ctx.viewport, fbo.color_mask
        fbo.color_mask = (False, False, False, False)
        fbo.depth_mask = True
        ctx.disable(moderngl.BLEND)
        try:
            fbo.use()
            ctx.viewport = viewport
            self._depth_pass(True, "<=")
            vao = self._plain_vao(prog) if self.sequential else self._indexed_vao(prog)
            vao.render(moderngl.TRIANGLES, vertices=self.num_triangle_corners)
        finally:
            fbo.color_mask = mask
            fbo.depth_mask = False
            fbo.use()
            ctx.viewport = viewport
            ctx.enable(moderngl.BLEND)
        check_gl(ctx, "restoring the surface's depth")

    def _draw_cage(self, camera: Camera, xray: bool) -> None:
        ctx, p = self.ctx, self.pipeline
        prog = self._program("cage.vert", "cage.frag", ((p.level_positions[0], "POSITIONS_BINDING", "float"),
                                                        (self._cage[0], "CAGE_EDGES_BINDING", "int"),
                                                        (self._cage[1], "CAGE_SHARPNESS_BINDING", "float")))
        self._matrices(prog, camera)
        if "visible_behind" in prog:
            prog["visible_behind"] = CAGE_VISIBLE_BEHIND
        for test, func, strength in self._passes(xray):
            self._depth_pass(test, func)
            prog["strength"] = strength
            self._plain_vao(prog).render(moderngl.LINES, vertices=2 * self._cage[2])
        check_gl(ctx, "drawing the cage")

    def _draw_highlights(self, fbo, camera: Camera, viewport, xray: bool) -> None:
        ctx, p = self.ctx, self.pipeline
        size = tuple(viewport[2:]) if viewport is not None else fbo.size
        for primitive, ids, vertices, rgba, px, slack in self._highlights:
            prog = self._program("highlight.vert", "highlight.frag",
                                 ((p.level_positions[0], "POSITIONS_BINDING", "float"), (ids, "CAGE_EDGES_BINDING", "int"),
                                  (slack, "CAGE_SHARPNESS_BINDING", "float")))
            self._matrices(prog, camera)
            if "viewport_size" in prog:
                prog["viewport_size"] = (float(size[0]), float(size[1]))
            prog["primitive"] = {"points": 0, "segments": 1, "triangles": 2}[primitive]
            if "size" in prog:
                prog["size"] = px
            prog["color"] = rgba
            for test, func, strength in self._passes(xray):
                self._depth_pass(test, func)
                prog["strength"] = strength
                self._plain_vao(prog).render(moderngl.TRIANGLES, vertices=vertices)
        check_gl(ctx, "drawing the highlighted cage elements")

    def release(self) -> None:
        """Release the GL objects it owns; the pipeline too when the renderer made it itself."""
        self.set_cage(None)
        self._release_highlights()
        self._release_wire()
        self._release_coarser()
        for obj in self._owned:
            obj.release()
        self._owned.clear()
        self._surfaces.clear()
        self._plain.clear()
        self._indexed.clear()
        if self._owns_pipeline and self.pipeline is not None:
            self.pipeline.release()
