"""A real engine draws the bake: the ``.glb`` of ``semisharp refine`` loaded with three.js's GLTFLoader
in headless Chromium, with the camera and light of semisharp's own render of the same mesh and
normals, gives the same picture: the outline (covered pixels, intersection over union) and the
shading (mean absolute difference on the pixels both cover).

semisharp's side is its renderer (viewer.gpu.render.Renderer, the shaded mode: Blinn-Phong) with the
camera of ``render`` (framing_camera); three.js's is a MeshPhongMaterial set to the same terms
(tests/js/render_gltf.mjs), a PerspectiveCamera with the same eye, target, up, field of view and
planes, a DirectionalLight from the same direction.  Both pictures are written to
tests/artifacts/bake-threejs/ for looking at.

With ``--normals limit`` the two draw the same field: each corner's N_L, interpolated over the
triangle, normalized per pixel.  With ``--normals blended`` the bake holds N_B per corner, which
three.js interpolates, while semisharp blends per pixel the interpolated N_L and N_S with the
interpolated b: the tolerance is wider there, and it is that difference, not an error of the file.

Skipped, saying what to install, where node, the npm packages or chromium are missing (./dev test
installs them).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from helpers.threejs import render_in_three
from viewer import cli
from viewer.gpu.headless import BACKGROUND

REPO = Path(__file__).resolve().parents[1]
ARTIFACTS = REPO / "tests" / "artifacts" / "bake-threejs"
SIZE = (240, 180)
VIEW = (30.0, 20.0)
MATERIAL = (0.70, 0.76, 0.86)      # shaders/surface.frag


def semisharp_picture(ctx, mesh, options, size=SIZE, view=VIEW):
    """(image (h, w, 3) uint8, camera): semisharp's render of ``mesh`` (4x multisampled, as
    viewer.gpu.headless), with the framing camera of ``render``."""
    from viewer.gpu.camera import framing_camera
    from viewer.gpu.headless import Offscreen
    from viewer.gpu.render import Renderer
    from viewer.shading.build import build_plan

    w, h = size
    plan = build_plan(mesh, options)
    with Renderer(ctx, plan, options) as renderer:
        renderer.update(mesh.positions)
        camera = framing_camera(renderer.framing_points(), view[0], view[1], w / h)
        with Offscreen(ctx, size) as target:
            renderer.draw(target.fbo, camera)
            pixels = target.pixels()
    return pixels, camera


def three_params(camera, size=SIZE) -> dict:
    """What tests/js/render_gltf.mjs needs to draw with ``camera`` (a viewer.gpu.camera.Camera) and
    semisharp's light (viewer.gpu.render.DEFAULT_LIGHT, view space)."""
    from viewer.gpu.render import DEFAULT_LIGHT
    view, proj = np.asarray(camera.view), np.asarray(camera.projection)
    eye = np.linalg.inv(view)[:3, 3]
    forward, up = -view[2, :3], view[1, :3]
    fov = 2 * np.degrees(np.arctan(1.0 / proj[1, 1]))
    near, far = proj[2, 3] / (proj[2, 2] - 1.0), proj[2, 3] / (proj[2, 2] + 1.0)
    light = np.asarray(DEFAULT_LIGHT, float)
    light /= np.linalg.norm(light)
    half = light + np.array([0.0, 0.0, 1.0])
    half /= np.linalg.norm(half)
    return {"size": list(size), "eye": eye.tolist(), "target": (eye + forward).tolist(), "up": up.tolist(),
            "fov_y": float(fov), "near": float(near), "far": float(far),
            "light_direction": (view[:3, :3].T @ light).tolist(), "peak_nl": float(half @ light),
            "background": [c / 255.0 for c in BACKGROUND], "material": list(MATERIAL)}


def compare(a: np.ndarray, b: np.ndarray) -> dict:
    """Outline: IoU of the covered pixels (off the background by more than 8 levels); shading: the
    mean absolute difference (0-255, over the channels) on the pixels both cover, away from the
    outline (the covered pixels whose 4 neighbours are covered too, in both)."""
    bg = np.array(BACKGROUND, np.int16)
    cover = [np.abs(x.astype(np.int16) - bg).max(axis=2) > 8 for x in (a, b)]
    union = cover[0] | cover[1]
    both = cover[0] & cover[1]
    inner = both.copy()
    inner[1:] &= both[:-1]
    inner[:-1] &= both[1:]
    inner[:, 1:] &= both[:, :-1]
    inner[:, :-1] &= both[:, 1:]
    diff = np.abs(a.astype(np.float64) - b.astype(np.float64)).mean(axis=2)[inner]
    return {"iou": float(both.sum() / max(union.sum(), 1)), "covered": int(union.sum()),
            "mean_abs_diff": float(diff.mean()), "p99_abs_diff": float(np.percentile(diff, 99)),
            "over_16": float((diff > 16).mean())}


def _look(name, ours, theirs):
    from viewer.gpu.png import write_png
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    write_png(ARTIFACTS / f"{name}-semisharp.png", ours)
    write_png(ARTIFACTS / f"{name}-threejs.png", theirs)


@pytest.mark.parametrize("model,normals,max_diff", [
    ("cube_creases.obj", "limit", 2.0),
    ("cube_creases.obj", "blended", 3.0),
    ("suzanne_creases.obj", "blended", 3.0),
])
def test_three_draws_the_bake_as_semisharp_does(ctx, tmp_path, model, normals, max_diff):
    from viewer.mesh.io import read_mesh
    from viewer.options import Options

    source = REPO / "assets" / model
    out = tmp_path / "bake.glb"
    assert cli.main(["refine", str(source), "--level", "2", "--positions", "limit", "--normals", normals,
                     "--meters-per-unit", "1", "-o", str(out)]) == 0      # glTF in the OBJ's own numbers
    mesh = read_mesh(source)
    options = Options.create(level=2, normals=normals, positions="limit")
    ours, camera = semisharp_picture(ctx, mesh, options)
    theirs = render_in_three(out.read_bytes(), three_params(camera))
    stem = f"{Path(model).stem}-{normals}"
    _look(stem, ours, theirs)
    m = compare(ours, theirs)
    print(stem, m)
    assert theirs.shape == ours.shape
    assert m["covered"] > 0.2 * SIZE[0] * SIZE[1]
    assert m["iou"] > 0.985, m
    assert m["mean_abs_diff"] < max_diff, m


def test_three_draws_a_z_up_centimetre_stage_upright_in_metres(ctx, tmp_path):
    """The bundled cube as a Z-up stage in centimetres, baked to .glb: three.js (Y up, metres)
    draws what semisharp draws of the Y-up cube in metres, with the same camera."""
    from helpers.stages import write_z_up_stage
    from viewer.mesh.io import read_mesh
    from viewer.options import Options

    source = REPO / "assets" / "cube_creases.obj"
    write_z_up_stage(source, tmp_path / "zup.usda")
    out = tmp_path / "zup.glb"
    assert cli.main(["refine", str(tmp_path / "zup.usda"), "--level", "2", "--positions", "limit",
                     "--normals", "limit", "-o", str(out)]) == 0
    ours, camera = semisharp_picture(ctx, read_mesh(source), Options.create(level=2, normals="limit"))
    theirs = render_in_three(out.read_bytes(), three_params(camera))
    _look("cube_creases-zup-cm", ours, theirs)
    m = compare(ours, theirs)
    print("z-up", m)
    assert m["iou"] > 0.985 and m["mean_abs_diff"] < 2.0, m
