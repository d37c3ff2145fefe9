"""Framing and the up axis (viewer/gpu/camera.py, render, USD upAxis): the model fills the view.

The camera fits the points' projected extent, not a bounding sphere: FRAME_FILL (90%) of the
limiting dimension, centred, in perspective and orthographic projection; the rendered models fill
at least 80% of the width or height of the picture and touch no border.  With ``up="z"`` the
views, the presets and the orbit follow the z axis; catmark_car and catmark_bishop stand upright
with ``--up z``, a USD stage with upAxis Z without it.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from viewer.gpu.camera import (FRAME_FILL, PRESET_VIEWS, OrbitCamera, framing_camera, framing_distance,
                               look_at, perspective, sphere_camera, view_direction)
from viewer.gpu.headless import BACKGROUND
from viewer.mesh.io import read_mesh
from viewer.options import Options
from viewer.resources import asset_path

SHAPES = Path(__file__).resolve().parent / "data" / "opensubdiv-shapes"
POINTS = np.random.default_rng(11).normal(size=(300, 3)) * [3.0, 1.0, 0.4] + [5.0, -2.0, 1.0]
VIEWS = [(0, 0), (30, 20), (135, -60), (10, 90), (-80, 5)]


def ndc_of(camera, points):
    clip = np.c_[points, np.ones(len(points))] @ (camera.projection @ camera.view).T
    return clip[:, :3] / clip[:, 3:]


# ----------------------------------------------------------------------------- the camera alone

@pytest.mark.parametrize("orthographic", [False, True])
@pytest.mark.parametrize("aspect", [0.5, 1.0, 4 / 3, 2.5])
@pytest.mark.parametrize("view", VIEWS)
@pytest.mark.parametrize("up", ["y", "z"])
def test_framing_fills_the_limiting_dimension_centred(orthographic, aspect, view, up):
    camera = framing_camera(POINTS, *view, aspect, up=up, orthographic=orthographic)
    p = ndc_of(camera, POINTS)
    assert np.all(np.abs(p) < 1.0), "a framed point lies outside the view or its depth range"
    lo, hi = p[:, :2].min(axis=0), p[:, :2].max(axis=0)
    extent = hi - lo
    limiting = int(np.argmax(extent))
    assert extent[limiting] == pytest.approx(2 * FRAME_FILL, abs=1e-9)       # exactly 90% of it
    assert lo[limiting] + hi[limiting] == pytest.approx(0.0, abs=1e-9)       # centred
    other = 1 - limiting
    assert extent[other] <= 2 * FRAME_FILL + 1e-9
    assert lo[other] + hi[other] == pytest.approx(0.0, abs=1e-9)             # centred too
    # the orbit camera of the window gives the same matrices, F from this direction too
    orbit = OrbitCamera.framing(POINTS, *view, aspect, up=up, orthographic=orthographic)
    np.testing.assert_allclose(orbit.camera(aspect).view, camera.view, atol=1e-12)
    again = orbit.copy()
    again.frame(POINTS, aspect)
    np.testing.assert_allclose(again.camera(aspect).projection, camera.projection, atol=1e-9)
    np.testing.assert_allclose(again.camera(aspect).view, camera.view, atol=1e-9)


def test_framing_is_tighter_than_the_bounding_sphere():
    """A long thin model: the sphere left most of the view empty, the fit fills 90% of it."""
    line = np.c_[np.linspace(-5, 5, 50), np.zeros(50), np.zeros(50)]
    old = framing_distance(5.0, 4 / 3)
    cam = OrbitCamera.framing(line, 0, 0, 4 / 3)
    assert cam.distance < 0.8 * old               # the sphere filled 69% of the width, the fit 90%
    width = np.ptp(ndc_of(cam.camera(4 / 3), line)[:, 0])
    assert width == pytest.approx(2 * FRAME_FILL)


def test_degenerate_point_sets_are_framed():
    for pts in (np.zeros((1, 3)), np.zeros((0, 3)), np.c_[np.zeros(5), np.zeros(5), np.linspace(0, 1, 5)]):
        for orthographic in (False, True):
            cam = framing_camera(pts, 0, 0, 1.0, orthographic=orthographic)
            assert np.isfinite(cam.view).all() and np.isfinite(cam.projection).all()
            if len(pts):
                assert np.all(np.abs(ndc_of(cam, pts)) <= 1.0)


def test_sphere_camera_is_the_former_sphere_framing():
    """The figures' insets frame a region (centre, radius) as before: the camera at the distance
    where the sphere fits both fields of view with a 5% margin, looking at the centre."""
    centre, radius, aspect = np.array([1.0, 2.0, -3.0]), 0.7, 4 / 3
    for az, el in ((35, 28), (-30, 10), (36, 62)):
        cam = sphere_camera(centre, radius, az, el, aspect)
        distance = radius * 1.05 / math.sin(min(math.radians(15), math.atan(math.tan(math.radians(15)) * aspect)))
        eye = centre + distance * view_direction(az, el)
        np.testing.assert_allclose(cam.view, look_at(eye, centre), atol=1e-12)
        np.testing.assert_allclose(cam.projection, perspective(30.0, aspect, distance - 1.5 * radius,
                                                               distance + 1.5 * radius), atol=1e-12)


@pytest.mark.parametrize("name, eye_axis, up_axis", [
    ("front", [0, -1, 0], [0, 0, 1]), ("back", [0, 1, 0], [0, 0, 1]),
    ("right", [1, 0, 0], [0, 0, 1]), ("left", [-1, 0, 0], [0, 0, 1]),
    ("top", [0, 0, 1], [0, 1, 0]), ("bottom", [0, 0, -1], [0, -1, 0])])
def test_z_up_presets_look_along_the_axes_like_blenders_numpad(name, eye_axis, up_axis):
    cam = OrbitCamera(target=np.array([1.0, 2.0, 3.0]), distance=3.0, up="z")
    cam.orbit(0.3, 0.2)
    cam.preset(name)
    np.testing.assert_allclose(cam.eye, cam.target + 3.0 * np.array(eye_axis), atol=1e-12)
    np.testing.assert_allclose(cam.axes()[1], up_axis, atol=1e-12)
    np.testing.assert_allclose(cam.axes()[2], view_direction(*PRESET_VIEWS[name], up="z"), atol=1e-12)


def test_z_up_orbit_turns_about_z_and_stays_upright():
    cam = OrbitCamera(distance=4.0, up="z")
    cam.set_view(30.0, 20.0)
    height, up = cam.eye[2], cam.axes()[1]
    assert up[2] > 0.9                               # the screen's up is (nearly) +z
    for _ in range(10):
        cam.orbit(0.05, 0.0)                         # horizontal drags: about the world's z axis
        assert cam.eye[2] == pytest.approx(height, abs=1e-12)
        assert np.cross(cam.axes()[0], [0, 0, 1]) @ cam.axes()[0] == pytest.approx(0, abs=1e-12)
        assert cam.axes()[0][2] == pytest.approx(0, abs=1e-12)   # the right axis stays horizontal
    cam.orbit(0.0, 0.1)                              # drag down: more of the top (+z) is seen
    assert cam.eye[2] > height


def test_an_unknown_up_axis_is_refused():
    with pytest.raises(ValueError, match="up axis"):
        framing_camera(POINTS, 0, 0, 1.0, up="x")


# ----------------------------------------------------------------------------- rendered pictures

def covered(image) -> np.ndarray:
    return np.abs(image.astype(int) - np.asarray(BACKGROUND)).max(axis=2) > 3


def render(mesh, size=(480, 360), view=(30.0, 20.0), **options):
    from viewer.api import render_to_png
    import tempfile
    with tempfile.TemporaryDirectory() as folder:
        return render_to_png(mesh, Options.create(level=2, **options), str(Path(folder) / "out.png"), size, view)


def fill_of(image):
    """(width fraction, height fraction, smallest distance to a border in pixels) of the covered box."""
    ys, xs = np.nonzero(covered(image))
    h, w = image.shape[:2]
    border = min(xs.min(), ys.min(), w - 1 - xs.max(), h - 1 - ys.max())
    return (xs.max() - xs.min() + 1) / w, (ys.max() - ys.min() + 1) / h, border


def model(name: str, shared_dir=None):
    if name == "Fandisk4.obj":
        return read_mesh(shared_dir / "data" / "paper-models" / name)
    if name == "cube_creases.obj":
        return read_mesh(asset_path(name))
    return read_mesh(SHAPES / name)


@pytest.mark.parametrize("name, up", [("catmark_bishop.obj", None), ("catmark_bishop.obj", "z"),
                                      ("catmark_car.obj", "z"), ("cube_creases.obj", None),
                                      ("Fandisk4.obj", None)])
@pytest.mark.parametrize("size, view", [((480, 360), (30.0, 20.0)), ((300, 400), (-45.0, 10.0))])
def test_rendered_models_fill_the_frame_and_touch_no_border(name, up, size, view, request):
    shared = request.getfixturevalue("shared_dir") if name == "Fandisk4.obj" else None
    image = render(model(name, shared), size, view, up=up)
    fw, fh, border = fill_of(image)
    assert max(fw, fh) >= 0.80, (fw, fh)         # it was 0.46 for the bishop, 0.56 for Fandisk
    assert border >= 2


def test_the_car_and_the_bishop_stand_upright_with_up_z():
    car = model("catmark_car.obj")
    for view in ((0.0, 0.0), (30.0, 20.0), (90.0, 0.0)):
        fw, fh, _ = fill_of(render(car, (400, 400), view, up="z"))
        assert fw > 1.5 * fh, view                # a car is long and low: wider than tall from the side
    fw, fh, _ = fill_of(render(car, (400, 400), (30.0, 20.0)))   # y up: seen from below, on end
    assert fh > fw
    bishop = model("catmark_bishop.obj")
    for view in ((0.0, 0.0), (30.0, 20.0)):
        image = render(bishop, (400, 400), view, up="z")
        fw, fh, _ = fill_of(image)
        assert fh > 1.5 * fw                      # standing: taller than wide
        rows = covered(image).sum(axis=1)
        ys = np.flatnonzero(rows)
        third = (ys.max() - ys.min()) // 3
        assert rows[ys.max() - third:ys.max()].mean() > 1.3 * rows[ys.min():ys.min() + third].mean()   # its base below


def test_a_z_up_usd_stage_stands_upright_without_the_option(tmp_path, shared_dir):
    pytest.importorskip("pxr")
    from viewer.mesh.usd import write_usd
    # the OpenUSD test stage: a flat panel in the x-z plane of a Z-up stage; from the front it is
    # seen face on with z up, with y up it would be seen edge on
    panel = read_mesh(shared_dir / "data" / "usd-scenes" / "meshQuadrangulation.usda")
    assert panel.up_axis == "z"
    assert covered(render(panel, (400, 300), (0.0, 0.0))).mean() > 0.15
    assert covered(render(panel, (400, 300), (0.0, 0.0), up="y")).mean() < 0.05
    # the car written into a Z-up stage: upright as the OBJ is with --up z, the same picture
    car = model("catmark_car.obj")
    stage = tmp_path / "car.usda"
    write_usd(dataclasses.replace(car, up_axis="z"), stage)
    assert 'upAxis = "Z"' in stage.read_text()
    from_usd = read_mesh(stage)
    assert from_usd.up_axis == "z"
    np.testing.assert_array_equal(render(from_usd, (320, 240)), render(car, (320, 240), up="z"))
    assert read_mesh(SHAPES / "catmark_car.obj").up_axis is None                 # OBJ: y unless --up z


def test_render_up_on_the_command_line(tmp_path):
    import subprocess
    import sys
    from viewer.gpu.png import read_png
    car = SHAPES / "catmark_car.obj"
    outs = []
    for extra in ([], ["--up", "z"]):
        out = tmp_path / f"car{len(extra)}.png"
        proc = subprocess.run([sys.executable, "-m", "viewer", "render", str(car), "-o", str(out), "--level", "1",
                               "--size", "200x200", *extra], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        outs.append(fill_of(read_png(out)))
    (yw, yh, _), (zw, zh, _) = outs
    assert yh > yw and zw > 1.5 * zh
    proc = subprocess.run([sys.executable, "-m", "viewer", "render", str(car), "-o", str(tmp_path / "x.png"),
                           "--up", "x"], capture_output=True, text=True)
    assert proc.returncode == 2 and "option up (--up): invalid value 'x'; allowed: y, z" in proc.stderr
