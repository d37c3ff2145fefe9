"""Headless pictures: a Renderer drawn into a 4x multisampled offscreen framebuffer and read back.

This is the path of ``semisharp render``, the figures and the image tests; it works on any
context (the process's shared EGL context by default, or a window's).
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..options import Options
from ..shading.plan import Plan
from .camera import framing_camera
from .context import check_gl, shared_headless_context
from .render import Renderer

BACKGROUND = (235, 238, 242)
SAMPLES = 4


def render_with(renderer: Renderer, size=(320, 240), view=(30.0, 20.0)) -> np.ndarray:
    """Render an evaluated Renderer headlessly: (h, w, 3) uint8, 4x MSAA resolved; the camera frames
    the renderer's framing points from ``view`` with the up axis of its options (None: y)."""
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
        camera = framing_camera(renderer.framing_points(), view[0], view[1], w / h, up=renderer.options.up)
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
    (edges (E, 2), sharpness (E,)); the up axis is ``options.up`` (None: y; resolve it for the mesh
    first, ``Options.resolve_for``, where the mesh may say z).  Uses the process's shared headless
    context unless ``ctx``.
    """
    ctx = ctx or shared_headless_context()
    with Renderer(ctx, plan, options) as renderer:
        renderer.update(mesh_positions)
        if cage is not None:
            renderer.set_cage(*cage)
        return render_with(renderer, size, view)
