"""The GL side of the viewer: the GPU objects derived from a ViewerState, and the drawing of its view.

``Scene(ctx)`` keeps one Renderer per half of the view.  ``sync(state)`` brings them up to date
once per frame, on the window's thread: a plan that arrived from the worker is swapped into the
half's renderer (``Renderer.set_plan``, which keeps programs and buffers), a change of averaging
evaluates again, a change of the control positions uploads them, the cage follows the view
setting, and a pending "frame all" reads the drawn points back.  ``draw(state, size, scale)``
draws the 3D view into a 4x multisampled framebuffer (or, while the camera moves, straight into
the picture: see ViewSettings.antialias) and resolves it into ``target``, the
window-sized picture the panel is drawn on, which ``present()`` copies to the window and
``read_pixels()`` reads back for screenshots and tests.
"""

from __future__ import annotations


import moderngl
import numpy as np

from ..errors import SemisharpError
from ..gpu.compare import DifferenceView
from ..gpu.render import Renderer
from .state import HALVES, ViewerState, one_line

SAMPLES = 4


class _Half:
    """One half's renderer and what it was last brought up to date with."""

    def __init__(self):
        self.renderer: Renderer | None = None
        self.shown = None               # the state's Shown now in the renderer
        self.averaging = None
        self.positions_version = None
        self.cage = None                # (mesh generation, on) the cage was last set for
        self.fresh = False              # a new plan that has not been on screen yet


class Scene:
    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.halves = {h: _Half() for h in HALVES}
        self.difference = DifferenceView(ctx)
        self.samples = min(SAMPLES, ctx.max_samples) if ctx.max_samples > 1 else 0
        self.multisampled = False     # whether the last draw used the multisampled framebuffer
        self._size = None
        self._msaa = self._target = None
        self._owned: list = []

    # ------------------------------------------------------------------ state -> GPU objects

    def sync(self, state: ViewerState) -> None:
        for name in state.visible_halves():
            half = self.halves[name]
            try:
                self._sync_half(state, name, half)
            except SemisharpError as err:     # e.g. a level whose buffers the driver refuses
                state.error = one_line(err)
                state.shown[name] = half.shown
        if state.frame_pending:
            left = self.halves["left"]
            ready = left.renderer is not None and left.shown is not None
            if ready and (state.frame_pending == "frame" or left.shown.generation == state.generation):
                state.frame_points(left.renderer.framing_points(state.options["left"]))

    def _sync_half(self, state: ViewerState, name: str, half: _Half) -> None:
        shown, options, mesh = state.shown[name], state.options[name], state.mesh
        if shown is None:
            return
        if shown is not half.shown:
            if half.renderer is None:
                half.renderer = Renderer(self.ctx, shown.plan, options)
                half.renderer.update(mesh.positions, options.averaging)
            else:
                half.renderer.options = options          # set_plan evaluates with its averaging
                half.renderer.set_cage(None)             # the cage belongs to the old mesh until reset
                half.cage = None
                half.renderer.set_plan(shown.plan, mesh.positions)
            half.shown, half.fresh = shown, True
            half.averaging, half.positions_version = options.averaging, state.positions_version
        renderer = half.renderer
        if half.positions_version != state.positions_version or half.averaging != options.averaging:
            renderer.options = options
            renderer.update(mesh.positions, options.averaging)
            half.averaging, half.positions_version = options.averaging, state.positions_version
        cage = (shown.generation, state.view.cage)
        if half.cage != cage:
            if state.view.cage and shown.generation == state.generation:
                renderer.set_cage(*state.cage_edges)
            else:
                renderer.set_cage(None)
            half.cage = cage

    def renderer(self, name: str) -> Renderer | None:
        return self.halves[name].renderer

    # ------------------------------------------------------------------ drawing

    def _framebuffers(self, size) -> None:
        if size == self._size:
            return
        for obj in self._owned:
            obj.release()
        ctx, w, h = self.ctx, size[0], size[1]
        self._owned = []
        made = self._owned.append
        if self.samples:
            color = ctx.renderbuffer((w, h), 4, samples=self.samples)
            depth = ctx.depth_renderbuffer((w, h), samples=self.samples)
            made(color), made(depth)
            self._msaa = ctx.framebuffer([color], depth)
            made(self._msaa)
        picture = ctx.texture((w, h), 4)
        depth = ctx.depth_renderbuffer((w, h))
        made(picture), made(depth)
        self._target = ctx.framebuffer([picture], depth)
        made(self._target)
        self._size = size

    @property
    def target(self) -> moderngl.Framebuffer:
        """The resolved picture of the last ``draw`` (the panel is drawn into it)."""
        return self._target

    def draw(self, state: ViewerState, size, scale, multisample: bool = True) -> list:
        """Draw the view of ``state`` into a framebuffer of ``size`` pixels (``scale`` pixels per
        window unit), 4x multisampled unless ``multisample`` is False (or the driver has none);
        returns the halves that showed a new plan for the first time."""
        size = (max(int(size[0]), 1), max(int(size[1]), 1))
        self._framebuffers(size)
        self.multisampled = bool(multisample and self.samples)
        ctx = self.ctx
        msaa = self._msaa if self.multisampled else self._target
        msaa.use()
        ctx.viewport = (0, 0, *size)
        msaa.clear(*state.view.background, 1.0, depth=1.0)
        light = state.view.light()
        drawn = []
        for name, rect in state.half_rects():
            viewport = _pixels(rect, size, scale)
            if viewport[2] <= 0 or viewport[3] <= 0:
                continue
            camera = state.camera.camera(viewport[2] / viewport[3])
            half = self.halves[name]
            if half.renderer is None:
                continue
            if state.difference_shown():
                right = self.halves["right"]
                self.difference.draw(msaa, half.renderer, right.renderer, camera, state.options["left"],
                                     state.options["right"], light, state.view.difference_range, viewport)
                for h in (half, right):
                    drawn += self._first_draw(h, name if h is half else "right")
            else:
                half.renderer.draw(msaa, camera, state.options[name], light=light, viewport=viewport)
                drawn += self._first_draw(half, name)
        if self.multisampled:
            ctx.copy_framebuffer(self._target, msaa)
        self._target.use()
        ctx.viewport = (0, 0, *size)
        return drawn

    @staticmethod
    def _first_draw(half: _Half, name: str) -> list:
        if half.fresh:
            half.fresh = False
            return [name]
        return []

    def present(self) -> None:
        """Copy the picture (with whatever was drawn on it since) to the window's framebuffer."""
        screen = self.ctx.detect_framebuffer(0) if self.ctx.screen is None else self.ctx.screen
        self.ctx.copy_framebuffer(screen, self._target)

    def read_pixels(self) -> np.ndarray:
        """The picture as (h, w, 3) uint8, first row at the top."""
        w, h = self._size
        data = self._target.read(components=3, alignment=1)
        return np.ascontiguousarray(np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1])

    def release(self) -> None:
        for half in self.halves.values():
            if half.renderer is not None:
                half.renderer.release()
                half.renderer = None
        self.difference.release()
        for obj in self._owned:
            obj.release()
        self._owned = []
        self._size = None


def _pixels(rect, size, scale) -> tuple:
    """A window-coordinate rectangle (x, y, w, h; y down) as a GL viewport (pixels, y up)."""
    x, y, w, h = rect
    x0, x1 = round(x * scale[0]), round((x + w) * scale[0])
    y0, y1 = round(y * scale[1]), round((y + h) * scale[1])
    return (x0, size[1] - y1, x1 - x0, y1 - y0)
