"""The faster drawing paths draw what the plain ones drew: no timing here, only pictures and ids.

* draw vertices (viewer/gpu/render.py draw_vertices): the surface is drawn from distinct
  (vertex, slot) pairs of the face corners instead of from every face corner; the picture must be
  the very same as with one draw vertex per face corner (what the renderer drew before);
* one program per picture mode and normal field: a renderer drawing every mode in turn, across a
  set_plan that changes the faces, gives the pictures of fresh renderers.
"""

from __future__ import annotations

import numpy as np
import pytest

from test_gpu_pipeline import ngon_plan, real_plan, stretched_cube, smooth_plan, with_fake_sectors
from viewer.options import MODES, NORMAL_FIELDS, Options

SIZE = (160, 120)


def corner_draw_vertices(faces, corner_slot, num_slots, triangles=None):
    """One draw vertex per face corner: the face corners themselves, as the renderer drew them before."""
    from viewer.gpu.render import fan_triangles

    fan = fan_triangles(faces) if triangles is None else triangles
    return (np.asarray(fan, np.int32), np.asarray(faces.indices, np.int32), np.asarray(corner_slot, np.int32))


def plans():
    p, f = stretched_cube()
    cube = smooth_plan(p, f, 2)
    mesh, creased = real_plan("catmark_cube_creases1", level=2)      # sharp vertices: several slots per vertex
    q, ngons = ngon_plan()                                           # n-gons fanned, an open mesh
    return {"cube": (p, cube), "creases": (mesh.positions, creased), "ngons": (q, ngons),
            "fake_sectors": (p, with_fake_sectors(cube))}           # a corner -> slot map no slot numbering gives


@pytest.mark.parametrize("name", ["cube", "creases", "ngons", "fake_sectors"])
def test_draw_vertices_give_every_triangle_corner_its_vertex_and_slot(name):
    from viewer.gpu.render import draw_vertices, fan_triangles

    _, plan = plans()[name]
    fan = fan_triangles(plan.faces)
    triangles, vertex, slot = draw_vertices(plan.faces, plan.corner_slot, plan.num_slots)
    assert triangles.dtype == vertex.dtype == slot.dtype == np.int32
    assert np.array_equal(vertex[triangles], np.asarray(plan.faces.indices)[fan])
    assert np.array_equal(slot[triangles], np.asarray(plan.corner_slot)[fan])
    pairs = set(zip(np.asarray(plan.faces.indices).tolist(), np.asarray(plan.corner_slot).tolist()))
    assert len(vertex) == len(set(zip(vertex.tolist(), slot.tolist()))) == len(pairs)   # each pair once
    assert np.array_equal(draw_vertices(plan.faces, plan.corner_slot, plan.num_slots, fan)[0], triangles)


@pytest.mark.parametrize("name", ["creases", "ngons", "fake_sectors"])
def test_draw_vertices_draw_the_picture_of_the_face_corners(ctx, monkeypatch, name):
    from viewer.gpu import render as render_module
    from viewer.gpu.headless import render_image

    p, plan = plans()[name]
    for mode in MODES:
        options = Options(mode=mode)
        shared = render_image(p, plan, options, size=SIZE, ctx=ctx)
        with monkeypatch.context() as m:
            m.setattr(render_module, "draw_vertices", corner_draw_vertices)
            per_corner = render_image(p, plan, options, size=SIZE, ctx=ctx)
        assert np.array_equal(shared, per_corner), mode


def test_every_mode_and_field_across_a_new_plan(ctx):
    """One renderer, programs made on first use and kept, a set_plan with other faces in between."""
    from viewer.gpu.headless import render_image, render_with
    from viewer.gpu.render import Renderer

    p, cube = plans()["cube"]
    q, ngons = plans()["ngons"]
    with Renderer(ctx, cube, Options()) as renderer:
        renderer.update(p)
        for plan, positions in ((cube, p), (ngons, q), (cube, p)):
            if renderer.plan is not plan:
                renderer.set_plan(plan, positions)
            for mode in MODES:
                for field in NORMAL_FIELDS:
                    options = Options(mode=mode, normals=field)
                    renderer.options = options
                    fresh = render_image(positions, plan, options, size=SIZE, ctx=ctx)
                    assert np.array_equal(render_with(renderer, SIZE), fresh), (mode, field)


def test_unused_uniforms_and_programs_per_mode(ctx):
    """A mode's program keeps only what the mode uses: no p where b is not used."""
    from viewer.gpu.render import Renderer

    p, cube = plans()["cube"]
    with Renderer(ctx, cube, Options()) as renderer:
        shaded_limit, _ = renderer._surface("shaded", "limit")
        weights, _ = renderer._surface("weights", "limit")
        assert "p" not in shaded_limit and "p" in weights
        assert renderer._surface("shaded", "limit")[0] is shaded_limit      # made once
        assert "mode" not in shaded_limit and "normal_field" not in shaded_limit


def test_frame_memory_is_kept_on_a_software_rasteriser(ctx):
    """llvmpipe under glibc: the heap keeps a frame's memory (set once per process, by any Renderer)."""
    import platform

    from viewer.gpu.render import Renderer, keep_frame_memory

    p, cube = plans()["cube"]
    with Renderer(ctx, cube, Options()):
        pass
    software = "llvmpipe" in str(ctx.info.get("GL_RENDERER", "")).lower()
    expected = software and platform.libc_ver()[0] == "glibc"
    assert keep_frame_memory(ctx) is expected and keep_frame_memory(ctx) is expected


def test_the_difference_view_reads_the_draw_vertices(ctx, monkeypatch):
    """compare.vert pulls the left renderer's draw vertices: the same heat map as from face corners."""
    from viewer.gpu import render as render_module
    from viewer.gpu.camera import framing_camera
    from viewer.gpu.compare import DifferenceView
    from viewer.gpu.render import DEFAULT_LIGHT, Renderer

    p, plan = plans()["creases"]
    left_options, right_options = Options(normals="limit"), Options(normals="blended", p=2.0)
    view = DifferenceView(ctx)
    if not view.available:
        pytest.skip("the driver offers too few vertex storage buffers for the difference view")
    previous = ctx.fbo
    color, depth = ctx.renderbuffer(SIZE, 4), ctx.depth_renderbuffer(SIZE)
    fbo = ctx.framebuffer([color], depth)

    def heat_map():
        with Renderer(ctx, plan, left_options) as left, Renderer(ctx, plan, right_options) as right:
            left.update(p), right.update(p)
            camera = framing_camera(left.framing_points(), 30.0, 20.0, SIZE[0] / SIZE[1])
            fbo.use()
            fbo.clear(1.0, 1.0, 1.0, 1.0, depth=1.0)
            view.draw(fbo, left, right, camera, left_options, right_options, DEFAULT_LIGHT, 10.0)
            return np.frombuffer(fbo.read(components=3), np.uint8).copy()

    try:
        shared = heat_map()
        with monkeypatch.context() as m:
            m.setattr(render_module, "draw_vertices", corner_draw_vertices)
            per_corner = heat_map()
    finally:
        view.release()
        (previous if previous is not None else ctx.detect_framebuffer(0)).use()   # as headless.render_with
        for obj in (fbo, color, depth):
            obj.release()
    assert (shared != 255).any() and np.array_equal(shared, per_corner)
