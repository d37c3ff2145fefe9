"""Rendering on llvmpipe: every picture mode draws something, modes differ, images match references.

Reference images live in tests/data/render-reference/NAME.png.  A comparison passes when the mean
absolute difference is below 2/255 and fewer than 1% of the pixels differ by more than 32 in some
channel (small rasteriser differences between Mesa versions stay within that).  On failure the
actual image and an amplified difference image go to tests/artifacts/.  With
SEMISHARP_REGEN_REFERENCES=1 the references are rewritten from the current renders.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from helpers.gpu import load_real, ngon_plan, real_plan, smooth_plan, stretched_cube
from helpers.render import REFERENCES, check_reference, compare_images, non_background
from viewer.gpu.png import read_png
from viewer.mesh import Mesh
from viewer.options import MODES, Options

SIZE = (160, 120)


def cube_scene():
    """The stretched cube at level 3 (smooth synthetic plan) with a cage of three creased edges."""
    p, f = stretched_cube()
    plan = smooth_plan(p, f, 3)
    mesh = Mesh(p, f.offsets, f.indices, crease_edges=np.array([[0, 1], [0, 2], [4, 6]]),
                crease_sharpness=np.array([0.0, 2.5, 10.0], np.float32))
    return p, plan, mesh


def render(ctx, p, plan, options, view=(30.0, 20.0), cage=None, size=SIZE):
    from viewer.gpu.headless import render_image

    return render_image(p, plan, options, size=size, view=view, cage=cage, ctx=ctx)


# --------------------------------------------------------------------------- properties

def scene(source):
    """(control positions, plan, cage) of the synthetic cube or of OpenSubdiv's catmark_cube_creases1."""
    from viewer.subdiv.cage import control_cage as control_cage

    if source == "synthetic":
        p, plan, mesh = cube_scene()
        return p, plan, tuple(control_cage(mesh))
    # variant A: under B every extraordinary vertex of this cube is sharp, so b = 0 everywhere and the
    # weights and difference pictures would both be the heat map's 0
    mesh, plan = real_plan("catmark_cube_creases1", level=3, variant="A")
    return mesh.positions, plan, tuple(control_cage(mesh))


@pytest.mark.parametrize("source", ["synthetic", "osd"])
@pytest.mark.parametrize("mode", MODES)
def test_each_mode_renders(ctx, mode, source):
    p, plan, cage = scene(source)
    image = render(ctx, p, plan, Options(mode=mode))
    assert image.shape == (SIZE[1], SIZE[0], 3) and image.dtype == np.uint8
    covered = non_background(image)
    assert 0.15 < covered.mean() < 0.9, covered.mean()
    # framed: nothing touches the border
    assert not covered[0].any() and not covered[-1].any() and not covered[:, 0].any() and not covered[:, -1].any()
    assert image[covered].std() > 3  # not a flat silhouette


@pytest.mark.parametrize("source", ["synthetic", "osd"])
def test_modes_differ(ctx, source):
    p, plan, _ = scene(source)
    images = {m: render(ctx, p, plan, Options(mode=m)).astype(float) for m in MODES}
    for i, a in enumerate(MODES):
        for b in MODES[i + 1:]:
            assert np.abs(images[a] - images[b]).mean() > 3, (a, b)


def test_isophotes_are_stripes(ctx):
    p, plan, _ = cube_scene()
    image = render(ctx, p, plan, Options(mode="isophotes", isophote_frequency=8.0))
    lum = image.mean(axis=2)[non_background(image)]
    assert (lum < 40).mean() > 0.2 and (lum > 150).mean() > 0.2  # black and white bands
    more = render(ctx, p, plan, Options(mode="isophotes", isophote_frequency=20.0)).mean(axis=2)
    row = image.mean(axis=2)[SIZE[1] // 2]
    row_more = more[SIZE[1] // 2]
    assert np.abs(np.diff(row_more > 100)).sum() > np.abs(np.diff(row > 100)).sum()


def test_weights_heat_map(ctx):
    """b = 1 everywhere (method 'all') is red, b = 0 (no EVs) is blue."""
    p, plan, _ = cube_scene()
    ones = dataclasses.replace(plan, control_blend_weights=np.ones_like(plan.control_blend_weights))
    zeros = dataclasses.replace(plan, control_blend_weights=np.zeros_like(plan.control_blend_weights))
    red = render(ctx, p, ones, Options(mode="weights")).astype(int)
    blue = render(ctx, p, zeros, Options(mode="weights")).astype(int)
    m = non_background(red)
    assert (red[m][:, 0] > red[m][:, 2] + 40).mean() > 0.95
    m = non_background(blue)
    assert (blue[m][:, 2] > blue[m][:, 0] + 40).mean() > 0.95


def test_normal_fields_differ_where_weights_are_not_zero(ctx):
    p, plan, _ = cube_scene()
    a, b, c = (render(ctx, p, plan, Options(mode="normals", normals=n)).astype(int)
               for n in ("limit", "subdivided", "blended"))
    assert np.abs(a - b).max() > 0 and np.abs(a - c).max() > 0
    zero = dataclasses.replace(plan, control_blend_weights=np.zeros_like(plan.control_blend_weights))
    assert np.array_equal(render(ctx, p, zero, Options(mode="normals", normals="blended")), a)


def test_difference_zero_without_weights(ctx):
    p, plan, _ = cube_scene()
    zero = dataclasses.replace(plan, control_blend_weights=np.zeros_like(plan.control_blend_weights))
    image = render(ctx, p, zero, Options(mode="difference")).astype(int)
    m = non_background(image)
    assert (image[m][:, 2] > image[m][:, 0] + 40).mean() > 0.95  # all blue: angle 0


def test_cage_on_top(ctx):
    from viewer.subdiv.cage import control_cage as control_cage

    p, plan, mesh = cube_scene()
    plain = render(ctx, p, plan, Options())
    caged = render(ctx, p, plan, Options(), cage=tuple(control_cage(mesh)))
    changed = np.abs(plain.astype(int) - caged.astype(int)).max(axis=2) > 30
    assert changed.mean() > 0.005
    c = caged.astype(int)
    assert ((c[:, :, 0] > 150) & (c[:, :, 1] < 80) & (c[:, :, 2] < 80)).sum() > 10  # the infinitely sharp edge
    assert ((c[:, :, 1] > 120) & (c[:, :, 0] < 150) & (c[:, :, 2] < 100)).sum() > 5  # the semi-sharp one


def test_level_positions_and_ngons(ctx):
    """Level-0 n-gons are fan-triangulated; positions 'level' draws the level-L mesh."""
    p, plan = ngon_plan()
    image = render(ctx, p, plan, Options(), view=(20, 50))
    assert non_background(image).mean() > 0.15
    q, f = stretched_cube()
    cube = smooth_plan(q, f, 1)
    # one camera for both (each picture alone is framed to fill the view): the level-1 hull is larger
    from viewer.figures.draw import Canvas, View
    from viewer.gpu.render import Renderer
    with Renderer(ctx, cube) as renderer, Canvas(ctx, SIZE) as canvas:
        renderer.update(q)
        hull = renderer.framing_points(Options(positions="level"))
        limit, level = (canvas.render(renderer, View(), Options(positions=where), points=hull)
                        for where in ("limit", "level"))
    assert non_background(level).sum() > 1.05 * non_background(limit).sum()


def test_camera_frames_everything():
    from viewer.gpu.camera import framing_camera

    rng = np.random.default_rng(0)
    pts = rng.normal(size=(200, 3)) * [5, 1, 2] + [10, -3, 4]
    for az, el, aspect in ((0, 0, 1.0), (45, 30, 4 / 3), (200, -60, 0.5), (10, 90, 2.0)):
        cam = framing_camera(pts, az, el, aspect)
        clip = np.c_[pts, np.ones(len(pts))] @ (cam.projection @ cam.view).T
        ndc = clip[:, :3] / clip[:, 3:]
        assert (np.abs(ndc) < 1).all(), (az, el, aspect)
        assert np.abs(ndc[:, :2]).max() > 0.4  # and not tiny


def test_fan_triangles():
    from viewer.gpu.render import fan_triangles
    from viewer.shading.plan import Faces

    f = Faces(np.array([0, 3, 7, 12]), np.arange(12))
    tris = fan_triangles(f).reshape(-1, 3)
    assert tris.tolist() == [[0, 1, 2], [3, 4, 5], [3, 5, 6], [7, 8, 9], [7, 9, 10], [7, 10, 11]]


# --------------------------------------------------------------------------- reference images

def _synthetic_scene(name):
    from viewer.subdiv.cage import control_cage as control_cage

    p, plan, mesh = cube_scene()
    if name == "cube-shaded-cage":
        return render(ctx_cached(), p, plan, Options(), cage=tuple(control_cage(mesh)))
    if name.startswith("cube-"):
        return render(ctx_cached(), p, plan, Options(mode=name[len("cube-"):]), view=(-40, 25))
    if name == "ngon-level0":
        q, ngon = ngon_plan()
        return render(ctx_cached(), q, ngon, Options(), view=(20, 50))
    raise KeyError(name)


def ctx_cached():
    from viewer.gpu.context import shared_headless_context

    return shared_headless_context()


SYNTHETIC = ["cube-shaded-cage"] + [f"cube-{m}" for m in MODES] + ["ngon-level0"]


@pytest.mark.parametrize("name", SYNTHETIC)
def test_reference_synthetic(ctx, name):
    check_reference(name, _synthetic_scene(name))


def test_reference_check_writes_artifacts(ctx, tmp_path, monkeypatch):
    """A wrong image fails and leaves the actual and the difference image."""
    monkeypatch.delenv("SEMISHARP_REGEN_REFERENCES", raising=False)
    ref = read_png(REFERENCES / "cube-shaded.png")
    assert compare_images(ref, ref) == (0.0, 0.0)
    check_reference("cube-shaded", ref, artifacts=tmp_path)  # passes, writes nothing
    assert not list(tmp_path.iterdir())
    broken = ref.copy()
    broken[:40] = 0
    with pytest.raises(pytest.fail.Exception, match="mean difference"):
        check_reference("cube-shaded", broken, artifacts=tmp_path)
    assert (tmp_path / "cube-shaded-actual.png").exists() and (tmp_path / "cube-shaded-diff.png").exists()


# --------------------------------------------------------------------------- real meshes

REAL_SCENES = {
    # name: (shape, options, view, cage)
    "osd-cube-creases0-shaded-cage": ("catmark_cube_creases0", dict(level=3), (30, 25), True),
    "osd-cube-creases1-isophotes": ("catmark_cube_creases1", dict(level=3, mode="isophotes"), (30, 25), False),
    "osd-pyramid-difference": ("catmark_pyramid", dict(level=3, mode="difference"), (30, 25), False),
    "osd-xord-interior-weights": ("catmark_xord_interior", dict(level=3, mode="weights"), (30, 50), False),
    "osd-cubes-semisharp-normals-cage": ("catmark_cubes_semisharp", dict(level=3, mode="normals"), (30, 25), True),
    "osd-toroidal-tet-isophotes-spherical": ("catmark_toroidal_tet", dict(level=3, mode="isophotes", averaging="spherical",
                                                                          normals="subdivided"), (30, 25), False),
    "osd-helmet-level-positions-cage": ("catmark_helmet", dict(level=2, positions="level"), (30, 25), True),
}


@pytest.mark.parametrize("name", sorted(REAL_SCENES))
def test_reference_real(ctx, name):
    from viewer.subdiv.cage import control_cage as control_cage

    shape, opts, view, cage = REAL_SCENES[name]
    mesh, plan = real_plan(shape, **opts)
    options = Options.create(**opts)
    image = render(ctx, mesh.positions, plan, options, view=view, cage=tuple(control_cage(mesh)) if cage else None)
    assert non_background(image).mean() > 0.1
    check_reference(name, image)


def test_render_to_png(ctx, tmp_path):
    from viewer.api import render_to_png

    mesh = load_real("catmark_cube_creases0")
    out = tmp_path / "cube.png"
    image = render_to_png(mesh, Options.create(level=2), out, size=(120, 90), view=(30, 20), cage=True)
    assert np.array_equal(read_png(out), image)
    assert [p.name for p in tmp_path.iterdir()] == ["cube.png"]


def test_drivers_without_vertex_storage_buffers_are_refused(ctx, monkeypatch):
    from viewer.errors import SemisharpError
    from viewer.gpu.render import Renderer

    p, f = stretched_cube()
    plan = smooth_plan(p, f, 1)
    monkeypatch.setattr(type(ctx), "info", property(lambda self: {"GL_MAX_VERTEX_SHADER_STORAGE_BLOCKS": 0}))
    with pytest.raises(SemisharpError, match="storage buffers to vertex shaders"):
        Renderer(ctx, plan, Options())
