"""Rendering the panels of the figures through the viewer's own pipeline.

A figure keeps one :class:`~viewer.gpu.render.Renderer` and takes each of its plans into it with
``set_plan`` (the same GPU objects, as the viewer does after an edit); every panel is one
``Renderer.draw`` into a 4x multisampled offscreen framebuffer (:class:`Canvas`, as
viewer.gpu.headless) with a camera of viewer.gpu.camera: ``framing_camera`` around the whole model
(its projected extent filling the panel) or ``sphere_camera`` around a region of it (an inset).

The control mesh panels draw the control mesh itself: the same mesh with every edge infinitely
sharp, refined once and drawn at its level-1 positions with its limit normals, so that each face
is flat and its normal is the face's; the cage goes on top.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import moderngl
import numpy as np

from ..gpu.camera import Camera, framing_camera, sphere_camera
from ..gpu.context import check_gl
from ..gpu.headless import BACKGROUND, SAMPLES
from ..gpu.render import DEFAULT_LIGHT, Renderer
from ..mesh.mesh import INFINITE_SHARPNESS, Mesh
from ..options import Options
from ..shading.build import build_plan
from ..shading.plan import Plan
from ..subdiv.cage import control_cage


@dataclass(frozen=True)
class View:
    """Where a panel looks from: azimuth / elevation in degrees (as ``render --view``), an optional
    region to frame (centre, radius in world units; None: the whole model) and the light (and
    isophote) direction in view space."""

    azimuth: float = 30.0
    elevation: float = 20.0
    region: tuple | None = None
    light: tuple = DEFAULT_LIGHT

    def camera(self, points: np.ndarray, aspect: float) -> Camera:
        if self.region is not None:     # the sphere of that radius fits the view
            return sphere_camera(self.region[0], float(self.region[1]), self.azimuth, self.elevation, aspect)
        return framing_camera(points, self.azimuth, self.elevation, aspect)


class Canvas:
    """A multisampled offscreen framebuffer of one size, drawn into again and again."""

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int]):
        self.ctx = ctx
        self.size = (int(size[0]), int(size[1]))
        w, h = self.size
        samples = min(SAMPLES, ctx.max_samples) if ctx.max_samples > 1 else 0
        self._objects = []
        self._color = self._own(ctx.renderbuffer((w, h), 4, samples=samples))
        self._depth = self._own(ctx.depth_renderbuffer((w, h), samples=samples))
        self._msaa = self._own(ctx.framebuffer([self._color], self._depth))
        self._texture = self._own(ctx.texture((w, h), 4))
        self._resolved = self._own(ctx.framebuffer([self._texture]))

    def _own(self, obj):
        self._objects.append(obj)
        return obj

    def render(self, renderer: Renderer, view: View, options: Options,
               points: np.ndarray | None = None) -> np.ndarray:
        """(h, w, 3) uint8: the renderer drawn with ``options`` seen from ``view``.  ``points``: what
        the camera frames when the view has no region (default: the renderer's framing points)."""
        ctx = self.ctx
        w, h = self.size
        previous = ctx.fbo
        try:
            self._msaa.use()
            self._msaa.clear(*(c / 255.0 for c in BACKGROUND), 1.0, depth=1.0)
            pts = renderer.framing_points(options) if points is None else points
            renderer.draw(self._msaa, view.camera(pts, w / h), options, light=view.light)
            ctx.copy_framebuffer(self._resolved, self._msaa)
            check_gl(ctx, "resolving a figure panel")
            pixels = np.frombuffer(self._resolved.read(components=3, alignment=1), np.uint8).reshape(h, w, 3)
            return np.ascontiguousarray(pixels[::-1])
        finally:
            (previous if previous is not None else ctx.detect_framebuffer(0)).use()

    def release(self) -> None:
        for obj in self._objects:
            obj.release()
        self._objects.clear()

    def __enter__(self) -> "Canvas":
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def all_sharp(mesh: Mesh) -> Mesh:
    """The same mesh with every edge infinitely sharp (its faces stay flat when refined)."""
    cage = control_cage(mesh)
    return dataclasses.replace(mesh, crease_edges=cage.edges,
                               crease_sharpness=np.full(len(cage.edges), INFINITE_SHARPNESS, np.float32))


CONTROL_OPTIONS = Options.create(level=1, weights="none", positions="level", normals="limit")


def control_plan(mesh: Mesh) -> Plan:
    """The plan that draws the control mesh's faces flat (see the module docstring)."""
    return build_plan(all_sharp(mesh), CONTROL_OPTIONS)


def crease_cage(mesh: Mesh, only_creases: bool = False):
    """(edges, sharpness) of the control cage; only the crease edges when ``only_creases``."""
    cage = control_cage(mesh)
    if not only_creases:
        return cage.edges, cage.sharpness
    keep = cage.sharpness > 0
    return cage.edges[keep], cage.sharpness[keep]


def highlight_light(camera: Camera, point, normal) -> tuple:
    """The view-space light direction that puts the Blinn-Phong highlight at ``point`` (world) with
    surface normal ``normal`` (world): the mirror image of the view direction about the normal, so
    that the half vector there is the normal."""
    n = np.asarray(normal, np.float64)
    n = n / np.linalg.norm(n)
    to_eye = camera.eye - np.asarray(point, np.float64)
    to_eye /= np.linalg.norm(to_eye)
    light = 2.0 * float(n @ to_eye) * n - to_eye
    view_light = camera.view[:3, :3] @ light
    return tuple(float(x) for x in view_light / np.linalg.norm(view_light))
