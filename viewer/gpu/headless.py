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


class Offscreen:
    """A (w, h) multisampled framebuffer (SAMPLES, where the context has them) to draw into and read
    back resolved: ``with Offscreen(ctx, size) as target: draw into target.fbo; target.pixels()``.
    Leaving the block rebinds what was bound before and releases everything."""

    def __init__(self, ctx: moderngl.Context, size):
        w, h = int(size[0]), int(size[1])
        if w <= 0 or h <= 0:
            raise ValueError("image size must be positive")
        self.ctx, self.size = ctx, (w, h)
        samples = min(SAMPLES, ctx.max_samples) if ctx.max_samples > 1 else 0
        self._previous = ctx.fbo
        self._objects = []
        color = self._own(ctx.renderbuffer((w, h), 4, samples=samples))
        depth = self._own(ctx.depth_renderbuffer((w, h), samples=samples))
        self.fbo = self._own(ctx.framebuffer([color], depth))
        self._resolved = self._own(ctx.framebuffer([self._own(ctx.texture((w, h), 4))]))

    def _own(self, obj):
        self._objects.append(obj)
        return obj

    def __enter__(self) -> "Offscreen":
        self.fbo.use()
        self.fbo.clear(*(c / 255.0 for c in BACKGROUND), 1.0, depth=1.0)
        return self

    def pixels(self) -> np.ndarray:
        """What was drawn: (h, w, 3) uint8, resolved, first row at the top."""
        w, h = self.size
        self.ctx.copy_framebuffer(self._resolved, self.fbo)
        check_gl(self.ctx, "resolving the multisampled image")
        pixels = np.frombuffer(self._resolved.read(components=3, alignment=1), np.uint8).reshape(h, w, 3)
        return np.ascontiguousarray(pixels[::-1])

    def __exit__(self, *exc) -> None:
        # rebind what was bound before: moderngl re-binds its notion of the current framebuffer
        # when it makes the next one, and a released one there is GL_INVALID_OPERATION
        (self._previous if self._previous is not None else self.ctx.detect_framebuffer(0)).use()
        for obj in reversed(self._objects):
            obj.release()
        self._objects = []


def render_with(renderer: Renderer, size=(320, 240), view=(30.0, 20.0)) -> np.ndarray:
    """Render an evaluated Renderer headlessly: (h, w, 3) uint8, 4x MSAA resolved; the camera frames
    the renderer's framing points from ``view`` with the up axis of its options (None: y)."""
    with Offscreen(renderer.ctx, size) as target:
        w, h = target.size
        camera = framing_camera(renderer.framing_points(), view[0], view[1], w / h, up=renderer.options.up)
        renderer.draw(target.fbo, camera)
        return target.pixels()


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


def render_scene_image(groups, up=None, size=(320, 240), view=(30.0, 20.0),
                       ctx: moderngl.Context | None = None) -> np.ndarray:
    """Render several meshes into one picture framed together: (h, w, 3) uint8 RGB.

    ``groups``: (plan, options, [control positions, ...], cage) per prototype: one Renderer (one set
    of GPU tables) per plan, evaluated and drawn once per position set (each instance); ``cage``: None
    or (edges (E, 2), sharpness (E,)) as for render_image.  ``up``: the up axis (None: y).  One mesh
    gives the picture ``render_image`` gives.
    """
    import contextlib
    ctx = ctx or shared_headless_context()
    with contextlib.ExitStack() as stack:
        drawn = []
        for plan, options, positions, cage in groups:
            renderer = stack.enter_context(Renderer(ctx, plan, options))
            if cage is not None:
                renderer.set_cage(*cage)
            drawn.append((renderer, list(positions)))
        points = []
        for renderer, sets in drawn:
            for x in sets:
                renderer.update(x)
                points.append(renderer.framing_points())
        once = sum(len(sets) for _, sets in drawn) == 1
        with Offscreen(ctx, size) as target:
            w, h = target.size
            camera = framing_camera(np.concatenate(points), view[0], view[1], w / h, up=up)
            for renderer, sets in drawn:
                for x in sets:
                    if not once:
                        renderer.update(x)
                    renderer.draw(target.fbo, camera)
            return target.pixels()

