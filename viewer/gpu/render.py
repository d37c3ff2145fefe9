"""Drawing a Plan: the surface (vertex pulling from the pipeline's buffers), the cage, headless images.

``Renderer(ctx, plan, options)`` owns a GpuPipeline (or shares one) and draws into any framebuffer
with ``draw(fbo, camera)``: the surface with the picture mode of ``options`` (SPEC §6, evaluated per
pixel in shaders/surface.frag) and, when set, the control cage on top.

``render_image`` is the headless path (``semisharp render``, figures, image tests): a 4x MSAA
framebuffer resolved into a texture and read back; ``render_to_png`` is the glue from a mesh and
Options to a PNG file.

Camera: an orbit around the centre of the bounding box at azimuth / elevation in degrees (y up;
azimuth 0, elevation 0 looks along -z), at the distance where the smallest sphere around that centre
holding every drawn point (and the cage) fits the vertical and horizontal field of view.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..errors import SemisharpError
from ..mesh.mesh import corner_neighbours
from ..options import MODES, NORMAL_FIELDS, Options
from ..shading.plan import Faces, Plan
from . import programs
from .camera import Camera, framing_camera
from .context import check_gl, shared_headless_context
from .pipeline import GpuPipeline
from .programs import BINDINGS
from .tables import float_buffer, int_buffer, read_floats

BACKGROUND = (235, 238, 242)
DEFAULT_LIGHT = (-0.45, 0.6, 1.0)   # view space: from the upper left, in front (also the isophote direction)
DIFFERENCE_RANGE_DEGREES = 10.0  # the difference heat map's red
SAMPLES = 4

# Shared with surface.frag as MODE_* / FIELD_* defines (one table, in viewer.options).
SURFACE_DEFINES = {**{f"MODE_{m.upper()}": i for i, m in enumerate(MODES)},
                   **{f"FIELD_{f.upper()}": i for i, f in enumerate(NORMAL_FIELDS)}}


# --------------------------------------------------------------------------- geometry helpers

def fan_triangles(faces: Faces) -> np.ndarray:
    """(3 T,) int32 face-corner ids: face (c0, .., c_{k-1}) -> (c0, c_j, c_{j+1}), j = 1..k-2."""
    off = np.asarray(faces.offsets, dtype=np.int64)
    sizes = np.diff(off)
    tris = np.maximum(sizes - 2, 0)
    face = np.repeat(np.arange(len(sizes)), tris)
    j = np.arange(tris.sum()) - np.repeat(np.cumsum(tris) - tris, tris) + 1
    first = off[:-1][face]
    return np.stack([first, first + j, first + j + 1], axis=1).ravel().astype(np.int32)


def cage_arrays(mesh) -> tuple[np.ndarray, np.ndarray]:
    """The control cage of a Mesh: (E, 2) unique edges and (E,) float32 sharpness from its creases.

    Boundary edges keep the sharpness their tags give (0 draws them grey): the boundary rule makes
    them sharp anyway, and colouring every boundary red would hide the creases the user set.
    """
    off, idx = np.asarray(mesh.face_offsets), np.asarray(mesh.face_indices)
    a, b = idx, idx[corner_neighbours(off)[0]]
    keep = a != b
    pairs = np.unique(np.sort(np.stack([a[keep], b[keep]], 1), axis=1), axis=0)
    sharp = np.zeros(len(pairs), np.float32)
    ce = np.asarray(mesh.crease_edges).reshape(-1, 2)
    if len(ce) and len(pairs):
        n = int(max(pairs.max(), ce.max())) + 1
        keys = pairs[:, 0] * n + pairs[:, 1]
        ckeys = np.sort(ce, axis=1) @ np.array([n, 1])
        pos = np.searchsorted(keys, ckeys)
        ok = (pos < len(keys)) & (keys[np.minimum(pos, len(keys) - 1)] == ckeys)
        sharp[pos[ok]] = np.asarray(mesh.crease_values, np.float32)[ok]
    return pairs.astype(np.int64), sharp


# --------------------------------------------------------------------------- renderer

VERTEX_STORAGE_BLOCKS = 6   # the buffers surface.vert pulls from (OpenGL 4.3 itself guarantees none)

def made_with(made: list, obj):
    """Remember a GL object made during a constructor, for releasing it if a later step fails."""
    made.append(obj)
    return obj


class Renderer:
    """Draws one Plan with the picture options of ``options`` (mode, normals, p, positions, frequency)."""

    def __init__(self, ctx: moderngl.Context, plan: Plan, options: Options, pipeline: GpuPipeline | None = None):
        self.ctx = ctx
        self.plan = plan
        self.options = options
        blocks = int(ctx.info.get("GL_MAX_VERTEX_SHADER_STORAGE_BLOCKS", 0) or 0)
        if blocks < VERTEX_STORAGE_BLOCKS:
            raise SemisharpError(f"this OpenGL driver offers {blocks} storage buffers to vertex shaders; drawing "
                                 f"needs {VERTEX_STORAGE_BLOCKS} (Mesa and current GPU drivers have 16 or more)")
        self._owns_pipeline = pipeline is None
        self.pipeline = pipeline if pipeline is not None else GpuPipeline(ctx, plan)
        self._cage = None  # (edges buffer, sharpness buffer, edge count)
        made = []
        try:
            self._corner_vertex = made_with(made, int_buffer(ctx, plan.faces.indices))
            self._corner_slot = made_with(made, int_buffer(ctx, plan.corner_slot))
            triangles = fan_triangles(plan.faces)
            self.num_triangle_corners = len(triangles)
            self._index = made_with(made, int_buffer(ctx, triangles))
            self._surface = programs.render_program(ctx, "surface.vert", "surface.frag", SURFACE_DEFINES)
            self._surface_vao = made_with(made, ctx.vertex_array(self._surface, [], index_buffer=self._index,
                                                                 index_element_size=4))
            self._cage_program = programs.render_program(ctx, "cage.vert", "cage.frag")
            self._cage_vao = made_with(made, ctx.vertex_array(self._cage_program, []))
        except Exception:
            for obj in made:
                obj.release()
            if self._owns_pipeline:
                self.pipeline.release()
            raise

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
        self._cage = (int_buffer(self.ctx, edges.ravel()), float_buffer(self.ctx, sharpness), len(edges))

    def update(self, control_positions: np.ndarray) -> None:
        """Upload new control positions and evaluate the pipeline."""
        self.pipeline.set_control_positions(control_positions)
        self.pipeline.evaluate()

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

    def _matrices(self, prog: moderngl.Program, camera: Camera) -> None:
        # the pipeline's positions are relative to its origin: fold the shift into the view matrix
        # (in float64, so the float32 shader never sees the large absolute coordinates)
        model = np.eye(4)
        model[:3, 3] = self.pipeline.origin
        prog["view"].write(np.asarray(camera.view @ model, np.float32).T.tobytes())
        prog["projection"].write(np.asarray(camera.projection, np.float32).T.tobytes())

    def draw(self, fbo: moderngl.Framebuffer, camera: Camera, options: Options | None = None,
             light=DEFAULT_LIGHT, viewport=None) -> None:
        """Draw the surface (and the cage on top) into ``fbo`` with ``camera``; does not clear.

        ``options`` (default: the renderer's own) supplies what the picture shows: mode, normal
        field, p, isophote frequency and limit / level positions; none of them needs new tables, so
        they may change every frame.  ``light``: the light (and isophote) direction in view space.
        ``viewport``: (x, y, w, h) in the framebuffer, default all of it.
        """
        ctx, p = self.ctx, self.pipeline
        opts = options if options is not None else self.options
        fbo.use()
        if viewport is not None:
            ctx.viewport = tuple(int(v) for v in viewport)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)
        self.drawn_buffer(opts).bind_to_storage_buffer(BINDINGS["POSITIONS_BINDING"])
        p.limit_normals.bind_to_storage_buffer(BINDINGS["LIMIT_NORMALS_BINDING"])
        p.subdivided_normals.bind_to_storage_buffer(BINDINGS["SUBDIVIDED_NORMALS_BINDING"])
        p.blend_weights.bind_to_storage_buffer(BINDINGS["BLEND_WEIGHTS_BINDING"])
        self._corner_vertex.bind_to_storage_buffer(BINDINGS["CORNER_VERTEX_BINDING"])
        self._corner_slot.bind_to_storage_buffer(BINDINGS["CORNER_SLOT_BINDING"])
        prog = self._surface
        self._matrices(prog, camera)
        prog["mode"] = MODES.index(opts.mode)
        prog["normal_field"] = NORMAL_FIELDS.index(opts.normals)
        for name, value in (("blend_exponent", opts.p), ("isophote_frequency", opts.isophote_frequency),
                            ("difference_range", DIFFERENCE_RANGE_DEGREES)):
            if name in prog:  # a uniform the chosen mode does not use may be optimised away
                prog[name] = float(value)
        if "light_direction" in prog:
            d = np.asarray(light, dtype=np.float64)
            prog["light_direction"] = tuple(float(v) for v in d / (np.linalg.norm(d) or 1.0))
        if self.num_triangle_corners:
            self._surface_vao.render(moderngl.TRIANGLES, vertices=self.num_triangle_corners)
        check_gl(ctx, "drawing the surface")
        if self._cage is not None and self._cage[2]:
            ctx.disable(moderngl.DEPTH_TEST)  # the cage on top
            p.level_positions[0].bind_to_storage_buffer(BINDINGS["POSITIONS_BINDING"])
            self._cage[0].bind_to_storage_buffer(BINDINGS["CAGE_EDGES_BINDING"])
            self._cage[1].bind_to_storage_buffer(BINDINGS["CAGE_SHARPNESS_BINDING"])
            self._matrices(self._cage_program, camera)
            self._cage_vao.render(moderngl.LINES, vertices=2 * self._cage[2])
            check_gl(ctx, "drawing the cage")
            ctx.enable(moderngl.DEPTH_TEST)

    def release(self) -> None:
        """Release the GL objects; the pipeline too when the renderer made it itself."""
        self.set_cage(None)
        for obj in (self._surface_vao, self._cage_vao, self._index, self._corner_vertex, self._corner_slot):
            obj.release()
        if self._owns_pipeline:
            self.pipeline.release()


# --------------------------------------------------------------------------- headless images

def render_with(renderer: Renderer, size=(320, 240), view=(30.0, 20.0)) -> np.ndarray:
    """Render an evaluated Renderer headlessly: (h, w, 3) uint8, 4x MSAA resolved."""
    ctx = renderer.ctx
    w, h = int(size[0]), int(size[1])
    if w <= 0 or h <= 0:
        raise ValueError("image size must be positive")
    samples = min(SAMPLES, ctx.max_samples) if ctx.max_samples > 1 else 0
    color = ctx.renderbuffer((w, h), 4, samples=samples)
    depth = ctx.depth_renderbuffer((w, h), samples=samples)
    msaa = ctx.framebuffer([color], depth)
    resolved_tex = ctx.texture((w, h), 4)
    resolved = ctx.framebuffer([resolved_tex])
    previous = ctx.fbo
    try:
        msaa.use()
        msaa.clear(*(c / 255.0 for c in BACKGROUND), 1.0, depth=1.0)
        camera = framing_camera(renderer.framing_points(), view[0], view[1], w / h)
        renderer.draw(msaa, camera)
        ctx.copy_framebuffer(resolved, msaa)
        check_gl(ctx, "resolving the multisampled image")
        pixels = np.frombuffer(resolved.read(components=3, alignment=1), np.uint8).reshape(h, w, 3)
        return np.ascontiguousarray(pixels[::-1])
    finally:
        # rebind what was bound before: moderngl re-binds its notion of the current framebuffer
        # when it makes the next one, and a released one there is GL_INVALID_OPERATION
        (previous if previous is not None else ctx.detect_framebuffer(0)).use()
        for obj in (msaa, resolved, color, depth, resolved_tex):
            obj.release()


def render_image(mesh_positions: np.ndarray, plan: Plan, options: Options, size=(320, 240),
                 view=(30.0, 20.0), cage=None, ctx: moderngl.Context | None = None) -> np.ndarray:
    """Render a Plan for control positions ``mesh_positions``: (h, w, 3) uint8 RGB, first row at the top.

    ``size`` = (width, height), ``view`` = (azimuth, elevation) in degrees, ``cage`` = None or
    (edges (E, 2), sharpness (E,)).  Uses the process's shared headless context unless ``ctx``.
    """
    ctx = ctx or shared_headless_context()
    renderer = Renderer(ctx, plan, options)
    try:
        renderer.update(mesh_positions)
        if cage is not None:
            renderer.set_cage(*cage)
        return render_with(renderer, size, view)
    finally:
        renderer.release()


def render_to_png(mesh, options: Options, out, size=(640, 480), view=(30.0, 20.0), cage=False,
                  plan: Plan | None = None) -> np.ndarray:
    """Build the plan of ``mesh`` with ``options`` (unless given), render it and write ``out`` (PNG)
    atomically.  ``cage``: False, True (the mesh's own edges and crease sharpness) or (edges,
    sharpness).  Returns the image.
    """
    from ..shading.build import build_plan
    from .png import write_png

    plan = plan if plan is not None else build_plan(mesh, options)
    cage_data = cage_arrays(mesh) if cage is True else (cage or None)
    image = render_image(mesh.positions, plan, options, size=size, view=view, cage=cage_data)
    write_png(out, image)
    return image
