"""The difference heat map of the viewer's split comparison (shaders/compare.vert, compare.frag).

Per pixel, the angle between the normal field of the left half and that of the right half, each
formed as its own options say (N_L, N_S or the blend N_B with its own p), drawn on the left half's
surface.  It reads both halves' pipeline buffers directly; it is defined only when the two plans
have the same level-L vertices, faces and normal slots (the viewer checks that before it draws:
viewer.app.state.ViewerState.difference_unavailable), so one face-corner id addresses both.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..options import NORMAL_FIELDS, Options
from . import programs
from .camera import Camera
from .context import check_gl
from .render import SURFACE_DEFINES, Renderer
from .storage import bind_storage

# bindings of the right half's buffers and of the triangle corners, above the drawing ones (0-8)
COMPARE_BINDINGS = {
    "RIGHT_LIMIT_NORMALS_BINDING": 10,
    "RIGHT_SUBDIVIDED_NORMALS_BINDING": 11,
    "RIGHT_BLEND_WEIGHTS_BINDING": 12,
    "TRIANGLE_CORNERS_BINDING": 13,
}
STORAGE_BLOCKS = 11            # buffers compare.vert reads


def comparable(left: Renderer, right: Renderer) -> bool:
    """Whether the two renderers' plans share vertices, faces and normal slots."""
    a, b = left.plan, right.plan
    return (a.num_slots == b.num_slots and left.pipeline.level_counts[-1] == right.pipeline.level_counts[-1]
            and np.array_equal(a.faces.indices, b.faces.indices) and np.array_equal(a.corner_slot, b.corner_slot))


class DifferenceView:
    """Draws the angle between two renderers' normal fields as a heat map."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        blocks = int(ctx.info.get("GL_MAX_VERTEX_SHADER_STORAGE_BLOCKS", 0) or 0)
        self.available = blocks >= max(STORAGE_BLOCKS, max(COMPARE_BINDINGS.values()) + 1)
        self._vaos: dict = {}      # program -> its vertex array (no attributes)
        if self.available:
            self._program_of({})   # (compiled now; a variant with arrays bound as texels on first use)

    def _program_of(self, texels: dict) -> tuple[moderngl.Program, moderngl.VertexArray]:
        prog = programs.render_program(self.ctx, "compare.vert", "compare.frag",
                                       {**SURFACE_DEFINES, **COMPARE_BINDINGS, **texels})
        vao = self._vaos.get(prog.glo)
        if vao is None:
            vao = self._vaos[prog.glo] = self.ctx.vertex_array(prog, [])
        return prog, vao

    def draw(self, fbo: moderngl.Framebuffer, left: Renderer, right: Renderer, camera: Camera,
             left_options: Options, right_options: Options, light, range_degrees: float,
             viewport=None) -> None:
        """Draw the heat map on the left renderer's surface (positions as ``left_options`` says)."""
        ctx = self.ctx
        fbo.use()
        if viewport is not None:
            ctx.viewport = tuple(int(v) for v in viewport)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)
        lp, rp = left.pipeline, right.pipeline
        texels = left.bind_surface(left_options)
        # (the renderer's index buffer read as a storage buffer: no vertex array per plan)
        for buffer, binding, kind in ((rp.limit_normals, "RIGHT_LIMIT_NORMALS_BINDING", "float"),
                                      (rp.subdivided_normals, "RIGHT_SUBDIVIDED_NORMALS_BINDING", "float"),
                                      (rp.blend_weights, "RIGHT_BLEND_WEIGHTS_BINDING", "float"),
                                      (left.triangle_index, "TRIANGLE_CORNERS_BINDING", "int")):
            bind_storage(buffer, binding, texels, kind, COMPARE_BINDINGS)
        prog, vao = self._program_of(texels)
        model = np.eye(4)
        model[:3, 3] = lp.origin    # positions are relative to the pipeline's origin (see Renderer)
        prog["face_corners"] = left.face_corners
        prog["view"].write(np.asarray(camera.view @ model, np.float32).T.tobytes())
        prog["projection"].write(np.asarray(camera.projection, np.float32).T.tobytes())
        prog["normal_field"].value = [NORMAL_FIELDS.index(left_options.normals),
                                      NORMAL_FIELDS.index(right_options.normals)]
        if "p" in prog:
            prog["p"].value = [float(left_options.p), float(right_options.p)]
        prog["difference_range"] = float(range_degrees)
        d = np.asarray(light, np.float64)
        prog["light_direction"] = tuple(float(v) for v in d / (np.linalg.norm(d) or 1.0))
        if left.num_triangle_corners:
            vao.render(moderngl.TRIANGLES, vertices=left.num_triangle_corners)
        check_gl(ctx, "drawing the difference heat map")

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
