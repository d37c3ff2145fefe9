"""Triangles drawn without their index (Renderer.sequential: every drawn face a triangle, Loop's
levels, so the index is 0, 1, 2, ...): the same picture as drawn through the index buffer, bit for
bit, with and without the wireframe (whose pass draws the surface's depth again)."""

from __future__ import annotations

import numpy as np
import pytest

from viewer.bench import cube_sphere_triangles
from viewer.gpu.camera import framing_camera
from viewer.gpu.render import Renderer, fan_triangles, sequential_triangles
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import build_plan

from conftest import TEST_DATA

SIZE = (320, 200)


def picture(ctx, renderer, options) -> bytes:
    previous = ctx.fbo
    color, depth = ctx.renderbuffer(SIZE, 4), ctx.depth_renderbuffer(SIZE)
    fbo = ctx.framebuffer([color], depth)
    try:
        camera = framing_camera(renderer.framing_points(), 30.0, 20.0, SIZE[0] / SIZE[1])
        fbo.use()
        fbo.clear(0.9, 0.9, 0.9, 1.0, depth=1.0)
        renderer.draw(fbo, camera, options)
        return fbo.read(components=4) + fbo.read(attachment=-1, dtype="f4", components=1)
    finally:
        (previous if previous is not None else ctx.detect_framebuffer(0)).use()   # as headless.render_with
        for obj in (fbo, color, depth):
            obj.release()


def test_only_triangle_faces_are_sequential():
    loop = build_plan(cube_sphere_triangles(3), Options.create(level=2, scheme="loop"))
    assert sequential_triangles(loop.faces)
    assert np.array_equal(fan_triangles(loop.faces), np.arange(3 * (len(loop.faces.offsets) - 1)))
    quads = build_plan(read_obj(TEST_DATA / "opensubdiv-shapes" / "catmark_cube.obj"), Options.create(level=1))
    assert not sequential_triangles(quads.faces)


@pytest.mark.parametrize("kw", [dict(), dict(wireframe=True), dict(mode="isophotes", positions="level")],
                         ids=["shaded", "wireframe", "isophotes-level"])
def test_sequential_triangles_draw_the_indexed_picture(ctx, kw):
    mesh = cube_sphere_triangles(6)
    options = Options.create(level=2, scheme="loop", **kw)
    with Renderer(ctx, build_plan(mesh, options), options) as renderer:
        renderer.update(mesh.positions)
        assert renderer.sequential
        plain = picture(ctx, renderer, options)
        renderer.sequential = False            # through the index buffer, as other faces are drawn
        indexed = picture(ctx, renderer, options)
    assert plain == indexed
