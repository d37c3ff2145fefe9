"""The faster drawing paths draw what the plain ones drew: no timing here, only pictures and ids.

* the drawing buffers (viewer/gpu/render.py): every triangle corner pulls its face corner's
  vertex, slot and face;
* one program per picture mode and normal field: a renderer drawing every mode in turn, across a
  set_plan that changes the faces, gives the pictures of fresh renderers.
"""

from __future__ import annotations

import numpy as np
import pytest

from helpers.gpu import ngon_plan, real_plan, stretched_cube, smooth_plan, with_fake_sectors
from viewer.options import MODES, NORMAL_FIELDS, Options

SIZE = (160, 120)


def plans():
    p, f = stretched_cube()
    cube = smooth_plan(p, f, 2)
    mesh, creased = real_plan("catmark_cube_creases1", level=2)      # sharp vertices: several slots per vertex
    q, ngons = ngon_plan()                                           # n-gons fanned, an open mesh
    return {"cube": (p, cube), "creases": (mesh.positions, creased), "ngons": (q, ngons),
            "fake_sectors": (p, with_fake_sectors(cube))}           # a corner -> slot map no slot numbering gives


@pytest.mark.parametrize("name", ["cube", "creases", "ngons", "fake_sectors"])
def test_drawing_buffers_give_every_triangle_corner_its_vertex_slot_and_face_area(ctx, name):
    from viewer.gpu.render import Renderer, fan_triangles
    from viewer.shading.evaluate import drawn_face_areas, evaluate

    def read_ints(buffer, count):
        return np.frombuffer(buffer.read(size=4 * count), dtype=np.int32).astype(np.int64)

    p, plan = plans()[name]
    fan = fan_triangles(plan.faces)
    frame = evaluate(plan, p)
    with Renderer(ctx, plan, Options()) as r:
        r.update(p)
        corners = read_ints(r.triangle_index, r.num_triangle_corners)
        assert np.array_equal(corners, fan)
        n = len(plan.faces.indices)
        assert np.array_equal(read_ints(r.draw_vertex, n), plan.faces.indices)
        assert np.array_equal(read_ints(r.draw_slot, n), plan.corner_slot)
        assert np.array_equal(read_ints(r.draw_face_offsets, len(plan.faces.offsets)), plan.faces.offsets)
        for positions in ("limit", "level"):
            r.bind_surface(Options(positions=positions))
            # one area vector per face_corners corners: per face where the faces have one size
            k = r.face_corners
            assert k == (4 if name != "ngons" else 1)
            area = np.frombuffer(r.face_area.read(size=12 * (n // k)), np.float32).reshape(n // k, 3)
            expect = drawn_face_areas(frame, plan, positions)[::k]
            assert np.abs(area - expect).max() < 1e-4 * max(1.0, np.abs(expect).max())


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


def test_the_difference_view_reads_both_halves_per_face_corner(ctx):
    """compare.vert pulls the left renderer's face corners for both halves: the same field on both
    sides gives the heat map's 0 (blue) everywhere, N_L against N_S gives warmer colours too."""
    from viewer.gpu.camera import framing_camera
    from viewer.gpu.compare import DifferenceView
    from viewer.gpu.render import DEFAULT_LIGHT, Renderer

    p, plan = plans()["creases"]
    view = DifferenceView(ctx)
    if not view.available:
        pytest.skip("the driver offers too few vertex storage buffers for the difference view")
    previous = ctx.fbo
    color, depth = ctx.renderbuffer(SIZE, 4), ctx.depth_renderbuffer(SIZE)
    fbo = ctx.framebuffer([color], depth)

    def heat_map(left_options, right_options):
        with Renderer(ctx, plan, left_options) as left, Renderer(ctx, plan, right_options) as right:
            left.update(p), right.update(p)
            camera = framing_camera(left.framing_points(), 30.0, 20.0, SIZE[0] / SIZE[1])
            fbo.use()
            fbo.clear(1.0, 1.0, 1.0, 1.0, depth=1.0)
            view.draw(fbo, left, right, camera, left_options, right_options, DEFAULT_LIGHT, 10.0)
            return np.frombuffer(fbo.read(components=3), np.uint8).reshape(SIZE[1], SIZE[0], 3).astype(int)

    try:
        same = heat_map(Options(normals="blended"), Options(normals="blended"))
        other = heat_map(Options(normals="limit"), Options(normals="subdivided"))
    finally:
        view.release()
        (previous if previous is not None else ctx.detect_framebuffer(0)).use()   # as headless.render_with
        for obj in (fbo, color, depth):
            obj.release()
    covered = (same != 255).any(axis=2)
    assert covered.mean() > 0.15
    blue = same[covered]
    assert (blue[:, 2] > blue[:, 0] + 40).all()                  # 0 degrees: blue on every pixel
    warm = other[covered]
    assert (warm[:, 0] > warm[:, 2] + 40).any()                  # some pixel far from 0
