"""viewer/app: the real viewer window on a virtual X display (Xvfb), driven through its event
handlers, frames stepped one by one; assertions on its state and on its pixels.

Each test opens its own small window (glfw, an OpenGL 4.3 core context, moderngl, ImGui).  The
tests skip only where Xvfb is not installed (``./dev test`` installs it).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import glfw
import numpy as np
import pytest

from viewer.gpu.png import read_png
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.resources import asset_path, default_model_path

from helpers.viewer import (MOTION_SETTLE, REPO, SHAPES, SIZE, bbox, click, display,  # noqa: F401 (fixtures)
                            drag, edit_viewer, lonely_edges, make_read_only, make_writable, model_mask,
                            occluded, open_viewer, projected, segment_distance, settle, view_centre,
                            view_pixels)


# ----------------------------------------------------------------------------- window and camera

def test_the_model_is_visible_framed_and_the_panel_is_drawn(open_viewer):
    viewer = open_viewer()
    state = viewer.state
    assert viewer.framebuffer_size() == SIZE and viewer.pixels().shape == (SIZE[1], SIZE[0], 3)
    import glfw as g
    assert g.get_window_title(viewer.window) == "semisharp - cube_creases.obj"
    assert state.gpu_name and state.shown["left"] is not None
    view = view_pixels(viewer)
    mask = model_mask(view, state.view.background)
    x0, y0, x1, y1 = bbox(mask)
    h, w = mask.shape
    # framed: inside the view with a margin on every side, and filling a good part of it
    assert x0 > 2 and y0 > 2 and x1 < w - 3 and y1 < h - 3
    assert (y1 - y0) > 0.5 * h or (x1 - x0) > 0.5 * w
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    assert abs(cx - w / 2) < 0.1 * w and abs(cy - h / 2) < 0.1 * h
    # shaded: light and dark parts (not one flat colour)
    lum = view[mask].astype(float).mean(axis=1)
    assert lum.max() - lum.min() > 60
    # the panel: ImGui's dark window with light text on the left
    panel = viewer.pixels()[:, : int(state.view_rect[0])]
    assert panel.mean() < 90 and (panel.max(axis=2) > 200).mean() > 0.01


def test_orbit_pan_zoom_and_keys_change_the_picture(open_viewer):
    viewer = open_viewer()
    state, cam = viewer.state, viewer.state.camera
    before, rotation = view_pixels(viewer), cam.rotation.copy()
    assert viewer.scene.multisampled
    drag(viewer, view_centre(viewer), (60, 25))
    assert not np.allclose(cam.rotation, rotation)
    assert not viewer.scene.multisampled     # "when still": frames while the camera moves are not multisampled
    orbited = view_pixels(viewer)
    assert (np.abs(orbited.astype(int) - before).max(axis=2) > 30).mean() > 0.02

    # a drag that starts on the panel belongs to the panel: the camera does not move
    rotation = cam.rotation.copy()
    drag(viewer, (150, 200), (80, 0))
    np.testing.assert_array_equal(cam.rotation, rotation)

    # shift + left drag pans: the model moves right with the cursor (below the view's label)
    x0 = bbox(model_mask(view_pixels(viewer)[40:], state.view.background))[0]
    drag(viewer, view_centre(viewer), (40, 0), mods=glfw.MOD_SHIFT)
    assert bbox(model_mask(view_pixels(viewer)[40:], state.view.background))[0] == pytest.approx(x0 + 40, abs=3)

    # the wheel zooms towards the cursor: closer, bigger
    area = model_mask(view_pixels(viewer), state.view.background).sum()
    viewer.mouse_move(*view_centre(viewer))
    viewer.scroll(0.0, 2.0)
    viewer.step()
    assert model_mask(view_pixels(viewer), state.view.background).sum() > 1.2 * area

    # F frames all again, 1 looks from the front, O switches to orthographic, Home resets
    viewer.key(glfw.KEY_F, glfw.PRESS)
    viewer.step()
    # framed: the drawn points' projected extent centred, filling 90% of the view's width or height
    points = viewer.scene.renderer("left").framing_points(state.options["left"])
    x, y, w, h = state.view_rect
    ndc_points = np.array([cam.project(p, w / h)[:2] for p in points])
    lo, hi = ndc_points.min(axis=0), ndc_points.max(axis=0)
    np.testing.assert_allclose(lo + hi, 0.0, atol=1e-9)
    assert max(hi - lo) == pytest.approx(2 * 0.9, abs=1e-9)
    viewer.key(glfw.KEY_1, glfw.PRESS)
    viewer.step()
    np.testing.assert_allclose(cam.axes()[2], [0, 0, 1], atol=1e-12)
    front = view_pixels(viewer)
    viewer.key(glfw.KEY_O, glfw.PRESS)
    viewer.step()
    assert cam.orthographic and not np.array_equal(view_pixels(viewer), front)
    viewer.key(glfw.KEY_O, glfw.PRESS)
    viewer.key(glfw.KEY_HOME, glfw.PRESS)
    viewer.clock.advance(MOTION_SETTLE)      # the camera has been still long enough
    viewer.step()
    assert viewer.scene.multisampled and viewer.idle() is False
    np.testing.assert_array_equal(view_pixels(viewer), before)
    for _ in range(3):
        viewer.step()
    assert viewer.idle()                     # settled: the event loop waits for events, draws nothing
    frames = viewer.frames
    assert viewer.run_once() and viewer.frames == frames
    viewer.mouse_move(*view_centre(viewer))  # an event: the next turn draws
    assert viewer.run_once() and viewer.frames == frames + 1


def test_keys_help_overlay_and_resizing(open_viewer):
    viewer = open_viewer()
    before = view_pixels(viewer)
    viewer.key(glfw.KEY_F1, glfw.PRESS)
    viewer.step()
    viewer.step()                       # ImGui sizes a new window in its first frame, shows it in the next
    assert viewer.state.view.show_help
    shown = view_pixels(viewer)
    assert (np.abs(shown.astype(int) - before).max(axis=2) > 40).mean() > 0.1   # a window of text
    viewer.char(ord("?"))
    viewer.step()
    assert not viewer.state.view.show_help
    np.testing.assert_array_equal(view_pixels(viewer), before)

    glfw.set_window_size(viewer.window, 520, 300)
    for _ in range(50):
        viewer.step()
        if viewer.framebuffer_size() == (520, 300):
            break
    viewer.step()
    assert viewer.pixels().shape == (300, 520, 3)
    mask = model_mask(view_pixels(viewer), viewer.state.view.background)
    assert mask.mean() > 0.1 and not mask[0].any() and not mask[-1].any()


# ----------------------------------------------------------------------------- options and rebuilds

def near_sharp_vertices(viewer, half="left"):
    """Window-pixel positions (in the half) of the level-L vertices within two face rings of a sharp
    vertex (the one-ring whose weights variant B changes, W = L, and the support of a blend
    weight's limit stencil), and the largest projected length of an edge of the faces around those
    (where the interpolated weights can differ): what "near" means."""
    from viewer.gpu.tables import read_floats
    renderer = viewer.scene.renderer(half)
    plan, pipeline = renderer.plan, renderer.pipeline
    pts = read_floats(pipeline.limit_positions, pipeline.level_counts[-1], 3) + pipeline.origin
    quads = np.asarray(plan.faces.indices).reshape(-1, 4)
    near = np.asarray(plan.vertex_sectors) > 0
    assert near.any()
    for _ in range(2):
        near[quads[near[quads].any(axis=1)].ravel()] = True
    rect = dict(viewer.state.half_rects())[half]
    aspect = rect[2] / rect[3]
    ndc = np.array([viewer.state.camera.project(p, aspect)[:2] for p in pts])
    px = np.stack([(ndc[:, 0] + 1) / 2 * rect[2], (1 - ndc[:, 1]) / 2 * rect[3]], axis=1)
    faces = quads[near[quads].any(axis=1)]
    edges = np.linalg.norm(px[faces] - px[np.roll(faces, 1, axis=1)], axis=2)
    return px[near], edges.max()


def test_variant_changes_the_weights_picture_near_sharp_vertices_only(open_viewer):
    # the icosahedron: every vertex extraordinary, the three edges of one face infinitely sharp
    options = Options(level=3, weights_level=3, mode="weights")
    viewer = open_viewer(asset_path("icosahedron_creases.obj"), options)
    state = viewer.state
    a_image, a_plan = view_pixels(viewer), state.shown["left"].plan
    kind = state.set_options("left", variant="A")
    assert kind == "plan" and state.building() == ["left"]
    viewer.step()                      # the old surface is still drawn while the worker builds
    viewer.wait_until_shown()
    assert state.shown["left"].plan is not a_plan
    b_image = view_pixels(viewer)
    differs = np.abs(b_image.astype(int) - a_image).max(axis=2) > 8
    assert differs.sum() > 100
    # every changed pixel lies near a sharp vertex; a good part of the model is not near one
    near, radius = near_sharp_vertices(viewer)
    ys, xs = np.nonzero(model_mask(a_image, state.view.background))
    model = np.stack([xs, ys], axis=1)
    distance = np.sqrt(((model[:, None, :] - near[None, :, :]) ** 2).sum(2)).min(1)
    far = distance > radius
    assert far.mean() > 0.3
    assert not differs[ys[far], xs[far]].any(), "the weights changed far from every sharp vertex"

    # picture options take effect in the next frame, without a rebuild; back to B is cached
    plan = state.shown["left"].plan
    state.set_options("left", mode="shaded")
    assert not state.building()
    viewer.step()
    assert state.shown["left"].plan is plan
    shaded = view_pixels(viewer)
    assert not np.array_equal(shaded, b_image)
    state.set_options("left", mode="weights", variant="B")
    assert not state.building() and state.shown["left"].cached
    viewer.step()
    viewer.step()
    np.testing.assert_array_equal(view_pixels(viewer), a_image)


def test_rebuilds_run_beside_the_frames_and_the_newest_wins(open_viewer):
    viewer = open_viewer(options=Options(level=2))
    state = viewer.state
    old_plan = state.shown["left"].plan
    state.set_options("left", level=5)          # a slow build...
    state.set_options("left", level=4)          # ...superseded at once
    frames = 0
    while state.building():
        assert viewer.step()
        frames += 1
        assert state.shown["left"].plan is old_plan or state.shown["left"].plan.level == 4
    viewer.step()
    assert state.shown["left"].plan.level == 4 and frames >= 1
    assert state.last_latency is not None and state.last_latency > 0
    # S and W follow L down (the widgets cannot go above L)
    state.set_options("left", shading_level=4, weights_level=3)
    state.set_options("left", level=2)
    assert (state.options["left"].shading_level, state.options["left"].weights_level) == (2, 2)


def test_split_view_shows_two_different_halves_and_their_difference(open_viewer):
    options = Options(level=3, weights_level=3, mode="weights")
    viewer = open_viewer(asset_path("icosahedron_creases.obj"), options)
    state = viewer.state
    viewer.key(glfw.KEY_V, glfw.PRESS)          # one key: variant A | B
    viewer.wait_until_shown()
    assert state.view.split and (state.options["left"].variant, state.options["right"].variant) == ("A", "B")
    (_, left_rect), (_, right_rect) = state.half_rects()
    image = viewer.pixels()
    crop = lambda r: image[int(r[1]):int(r[1] + r[3]), int(r[0]) + 3:int(r[0]) + int(r[2]) - 3]   # not the split line
    left, right = crop(left_rect), crop(right_rect)
    width = min(left.shape[1], right.shape[1])
    left, right = left[:, :width], right[:, :width]
    for half in (left, right):
        assert model_mask(half, state.view.background).mean() > 0.1
    # one linked camera: the same silhouette; the weights differ (near the sharp face)
    np.testing.assert_array_equal(model_mask(left, state.view.background)[40:],
                                  model_mask(right, state.view.background)[40:])
    assert (np.abs(left.astype(int) - right).max(axis=2) > 8)[40:].sum() > 30
    from viewer.app.panel import half_label
    assert half_label(state, "left") == "variant A" and half_label(state, "right") == "variant B"

    # the difference heat map: blue where both halves' normals agree, warmer where they do not
    assert state.difference_unavailable() is None
    state.set_both(normals="blended", mode="shaded")
    viewer.key(glfw.KEY_D, glfw.PRESS)
    viewer.step()
    assert state.difference_shown() and len(state.half_rects()) == 1
    heat = view_pixels(viewer).astype(int)[:-50]          # not the colour bar at the bottom
    mask = model_mask(heat, state.view.background)
    blue = (heat[..., 2] > heat[..., 0] + 30) & mask
    warm = (heat[..., 0] > heat[..., 2] + 30) & mask
    assert blue.sum() > 0.5 * mask.sum() and warm.sum() > 10
    # same options on both sides: no difference anywhere
    state.set_options("right", variant="A")
    viewer.wait_until_shown()
    heat = view_pixels(viewer).astype(int)[:-50]
    warm = (heat[..., 0] > heat[..., 2] + 30) & model_mask(heat, state.view.background)
    assert warm.sum() == 0
    # each half's own p: b^p differs where 0 < b < 1, so N_B does (shown at a 1 degree range)
    state.set_options("right", p=4.0)
    state.view.difference_range = 1.0
    viewer.step()
    heat = view_pixels(viewer).astype(int)[:-50]
    warm = (heat[..., 0] > heat[..., 2] + 30) & model_mask(heat, state.view.background)
    assert warm.sum() > 30 and not state.building()
    # other levels: other vertices, the toggle is disabled with the reason
    state.set_options("right", level=2)
    viewer.wait_until_shown()
    assert "level" in state.difference_unavailable() and not state.difference_shown()
    assert len(state.half_rects()) == 2


# ----------------------------------------------------------------------------- files and screenshots

def test_a_failed_load_keeps_the_model_and_a_dropped_file_opens(open_viewer, tmp_path):
    model = tmp_path / "cube.obj"
    shutil.copy(default_model_path(), model)
    viewer = open_viewer(model)
    state = viewer.state
    mesh, plan, before = state.mesh, state.shown["left"].plan, view_pixels(viewer)
    bad = tmp_path / "broken.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nf 1 2 7\n")
    viewer.panel.open_path = str(bad)
    state.open(str(bad))
    while state.loading:
        viewer.step()
    viewer.step()
    assert state.error and "broken.obj" in state.error and "\n" not in state.error
    assert state.mesh is mesh and state.shown["left"].plan is plan and state.path == str(model)
    np.testing.assert_array_equal(view_pixels(viewer), before)
    state.open(str(tmp_path / "missing.obj"))
    while state.loading:
        viewer.step()
    assert "missing.obj" in state.error and state.mesh is mesh

    viewer.input.on_drop([str(SHAPES / "catmark_torus_creases0.obj")])
    viewer.wait_until_shown()
    assert state.error is None and state.path.endswith("catmark_torus_creases0.obj")
    assert state.mesh.num_vertices == read_obj(SHAPES / "catmark_torus_creases0.obj").num_vertices
    assert glfw.get_window_title(viewer.window) == "semisharp - catmark_torus_creases0.obj"
    assert not np.array_equal(view_pixels(viewer), before)
    assert state.recent.paths[:2] == [str((SHAPES / "catmark_torus_creases0.obj").resolve()), str(model.resolve())]
    assert (tmp_path / "recent.txt").read_text().splitlines() == state.recent.paths


def test_s_saves_numbered_screenshots_next_to_the_model(open_viewer, tmp_path):
    model = tmp_path / "model.obj"
    shutil.copy(SHAPES / "catmark_cube_creases0.obj", model)
    viewer = open_viewer(model)
    viewer.key(glfw.KEY_S, glfw.PRESS)
    viewer.step()
    viewer.key(glfw.KEY_S, glfw.PRESS)
    viewer.step()
    first, second = tmp_path / "model-001.png", tmp_path / "model-002.png"
    assert first.is_file() and second.is_file()
    image = read_png(second)
    assert image.shape == (SIZE[1], SIZE[0], 3)
    np.testing.assert_array_equal(image, viewer.pixels())
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []   # no temporary left
    assert viewer.state.message == "saved model-002.png"


def run_semisharp(args, env=None, cwd=None):
    return subprocess.run([sys.executable, "-m", "viewer", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or REPO, env=env, timeout=120)


def test_frames_and_screenshot_write_a_png_of_the_requested_size_with_the_panel(display, tmp_path):
    out = tmp_path / "shot.png"
    env = {**os.environ, "XDG_CONFIG_HOME": str(tmp_path / "config")}
    result = run_semisharp(["view", "--frames", "3", "--screenshot", out, "--size", "480x320", "--mode", "isophotes"],
                           env=env)
    assert result.returncode == 0, result.stderr
    image = read_png(out)
    assert image.shape == (320, 480, 3)
    from viewer.app.panel import panel_width
    split = panel_width(480, 1.0)
    assert split == 240                                   # half of a narrow window
    panel, view = image[:, :split], image[:, split:]
    assert panel.mean() < 90 and (panel.max(axis=2) > 200).mean() > 0.01        # the panel's text
    mask = model_mask(view, (235 / 255, 238 / 255, 242 / 255))
    assert 0.1 < mask.mean() < 0.9
    stripes = view[mask].astype(float).mean(axis=1)
    assert (stripes < 60).mean() > 0.1 and (stripes > 180).mean() > 0.1          # isophotes: black and white


def test_no_display_is_one_line_and_exit_2(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    for extra in ({}, {"DISPLAY": ":65000"}):            # none named; one that does not exist
        result = run_semisharp(["view"], env={**env, **extra})
        assert result.returncode == 2, result.stderr
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("semisharp: ") and "Traceback" not in result.stderr
        assert "semisharp render" in lines[0] and "xvfb-run" in lines[0]
        assert result.stdout == ""


# ----------------------------------------------------------------------------- editing: picking, sharpness, moves

def test_a_click_selects_the_edge_under_the_cursor_and_only_it(open_viewer, tmp_path):
    viewer = edit_viewer(open_viewer, tmp_path)
    state = viewer.state
    front, mid = lonely_edges(viewer, visible=True)
    assert len(front) > 3
    e, f = front[0], front[len(front) // 2]
    before = view_pixels(viewer)
    viewer.mouse_move(*mid[e])
    viewer.step()
    assert state.hover is not None and (state.hover.kind, state.hover.index) == ("edge", e)
    hovered = view_pixels(viewer)
    assert (np.abs(hovered.astype(int) - before).max(axis=2) > 40).sum() > 10      # highlighted
    click(viewer, mid[e])
    assert state.selection.tolist() == [e]
    click(viewer, mid[f], glfw.MOD_SHIFT)                   # shift-click adds ...
    assert state.selection.tolist() == sorted([e, f])
    click(viewer, mid[e], glfw.MOD_SHIFT)                   # ... and removes
    assert state.selection.tolist() == [f]
    click(viewer, mid[e])                                   # a click replaces the selection
    assert state.selection.tolist() == [e]
    # an edge behind the surface is not picked (the click selects nothing) unless x-ray is on
    back, bmid = lonely_edges(viewer, visible=False)
    assert back
    click(viewer, bmid[back[0]])
    assert state.selection.tolist() == []
    viewer.key(glfw.KEY_X, glfw.PRESS)
    click(viewer, bmid[back[0]])
    assert state.selection.tolist() == [back[0]]
    viewer.key(glfw.KEY_X, glfw.PRESS)
    # Alt-click: the edge loop, through interior valence-4 vertices only
    click(viewer, mid[e], glfw.MOD_ALT)
    loop = state.selection
    assert e in loop and np.array_equal(loop, state.topology.edge_loop(e))
    vertices, uses = np.unique(state.topology.edges[loop].ravel(), return_counts=True)
    assert np.all(state.topology.valence[vertices[uses == 2]] == 4)
    viewer.key(glfw.KEY_A, glfw.PRESS, glfw.MOD_CONTROL)
    assert len(state.selection) == len(state.topology.edges)
    viewer.key(glfw.KEY_ESCAPE, glfw.PRESS)
    assert len(state.selection) == 0


def two_ring(state, edge):
    """Control vertices of the faces around the faces around the edge's ends."""
    topo = state.topology
    vertices = set(topo.edges[edge].tolist())
    for _ in range(2):
        faces = np.flatnonzero(np.isin(topo.face_indices, list(vertices)))
        faces = np.unique(topo.corner_face[faces])
        vertices = set(topo.face_indices[np.isin(topo.corner_face, faces)].tolist())
    return np.array(sorted(vertices))


def test_sharpness_3_changes_the_picture_near_the_edge_saves_exactly_and_undo_restores_it(open_viewer, tmp_path):
    viewer = edit_viewer(open_viewer, tmp_path, mode="isophotes")      # stripes show a change of the normals
    state = viewer.state
    front, mid = lonely_edges(viewer, visible=True)
    e = front[0]
    click(viewer, mid[e])
    viewer.mouse_move(*view_centre(viewer))           # nothing under the cursor to highlight
    settle(viewer)
    before, plan = view_pixels(viewer), state.shown["left"].plan
    viewer.key(glfw.KEY_3, glfw.PRESS)
    assert state.edited.arrays["crease"][e] == np.float32(3.0) and state.dirty
    settle(viewer)
    assert state.shown["left"].plan is not plan and state.last_edit is not None
    assert glfw.get_window_title(viewer.window) == "semisharp - suzanne_creases.obj *"
    after = view_pixels(viewer)
    changed = np.abs(after.astype(int) - before).max(axis=2) > 8
    assert changed.sum() > 30
    # every changed pixel is near the edge: within the projection of its two rings of faces
    xy, _, _ = projected(viewer, state.mesh.positions)
    ox, oy = state.view_rect[:2]
    a, b = xy[state.topology.edges[e]] - (ox, oy)
    reach = segment_distance(xy[two_ring(state, e)] - (ox, oy), a, b).max() + 3
    ys, xs = np.nonzero(changed)
    assert segment_distance(np.stack([xs, ys], 1).astype(float), a, b).max() <= reach
    ys, xs = np.nonzero(model_mask(before, state.view.background))
    far = segment_distance(np.stack([xs, ys], 1).astype(float), a, b) > reach
    assert far.mean() > 0.5 and not changed[ys[far], xs[far]].any()
    # Ctrl+S: the file it came from, read back exactly
    viewer.key(glfw.KEY_S, glfw.PRESS, glfw.MOD_CONTROL)
    viewer.step()
    assert not state.dirty and state.message.startswith("saved suzanne_creases.obj")
    assert glfw.get_window_title(viewer.window) == "semisharp - suzanne_creases.obj"
    back = read_obj(tmp_path / "suzanne_creases.obj")
    from viewer.indexing import find_edges
    pos, found = find_edges(back.crease_edges, state.topology.edges[[e]], back.num_vertices)
    assert found[0] and back.crease_sharpness[pos[0]].tobytes() == np.float32(3.0).tobytes()
    assert back.crease_sharpness.tobytes() == state.mesh.crease_sharpness.tobytes()
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []   # no journal, no temporary
    # undo: the state and the picture as before; redo: as after
    viewer.key(glfw.KEY_Z, glfw.PRESS, glfw.MOD_CONTROL)
    assert state.edited.arrays["crease"][e] == 0 and state.dirty
    settle(viewer)
    np.testing.assert_array_equal(view_pixels(viewer), before)
    viewer.key(glfw.KEY_Y, glfw.PRESS, glfw.MOD_CONTROL)
    settle(viewer)
    np.testing.assert_array_equal(view_pixels(viewer), after)
    assert not state.dirty                              # back at the saved step


def test_dragging_a_vertex_moves_it_and_the_surface(open_viewer, tmp_path):
    viewer = edit_viewer(open_viewer, tmp_path)
    state = viewer.state
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    assert state.selection_mode == "vertex"
    P = state.mesh.positions.copy()
    xy, depth, _ = projected(viewer, P)
    lengths = np.zeros(len(P))
    edges = state.topology.edges
    np.add.at(lengths, edges.ravel(), np.repeat(np.linalg.norm(P[edges[:, 0]] - P[edges[:, 1]], axis=1), 2))
    hidden = occluded(viewer, P, 0.5 * lengths / np.maximum(state.topology.valence, 1))
    x, y, w, h = state.view_rect
    ok = ~hidden & (xy[:, 0] > x + 60) & (xy[:, 0] < x + w - 60) & (xy[:, 1] > 60) & (xy[:, 1] < h - 60)
    spread = np.array([np.sort(np.linalg.norm(xy[~hidden] - xy[v], axis=1))[1] for v in range(len(P))])
    v = int(np.flatnonzero(ok & (spread > 10))[0])
    click(viewer, xy[v])
    assert state.selection.tolist() == [v]
    viewer.mouse_move(*view_centre(viewer))
    settle(viewer)
    before, plan = view_pixels(viewer), state.shown["left"].plan
    drag(viewer, xy[v], (24, -16))
    moved = state.mesh.positions
    assert not np.array_equal(moved[v], P[v]) and np.array_equal(np.delete(moved, v, 0), np.delete(P, v, 0))
    nxy, ndepth, _ = projected(viewer, moved[[v]])
    np.testing.assert_allclose(nxy[0], xy[v] + (24, -16), atol=0.05)      # under the cursor
    assert ndepth[0] == pytest.approx(depth[v], rel=1e-9)                # in the view plane
    assert [s.label for s in state.history.steps] == ["move 1 vertex"]
    viewer.mouse_move(*view_centre(viewer))
    settle(viewer)
    assert state.shown["left"].plan is plan                             # no new tables
    assert (np.abs(view_pixels(viewer).astype(int) - before).max(axis=2) > 8).sum() > 30
    # G moves with the cursor; Esc puts it back (no step)
    viewer.key(glfw.KEY_G, glfw.PRESS)
    viewer.mouse_move(view_centre(viewer)[0] + 30, view_centre(viewer)[1])
    assert not np.array_equal(state.mesh.positions[v], moved[v])
    viewer.key(glfw.KEY_ESCAPE, glfw.PRESS)
    np.testing.assert_array_equal(state.mesh.positions, moved)
    assert len(state.history.steps) == 1
    viewer.key(glfw.KEY_Z, glfw.PRESS, glfw.MOD_CONTROL)
    np.testing.assert_array_equal(state.mesh.positions, P)
    viewer.mouse_move(*view_centre(viewer))
    settle(viewer)
    np.testing.assert_array_equal(view_pixels(viewer), before)


def test_animate_deforms_the_control_points_with_the_tables_kept(open_viewer, tmp_path):
    viewer = edit_viewer(open_viewer, tmp_path)
    state = viewer.state
    before, plan = view_pixels(viewer), state.shown["left"].plan
    state.set_animate(True)
    frames = []
    for _ in range(3):
        viewer.step()
        frames.append(view_pixels(viewer))
        viewer.clock.advance(0.15)
    assert not viewer.idle() and not state.building() and state.shown["left"].plan is plan
    assert not np.array_equal(frames[0], frames[-1]) and not np.array_equal(frames[-1], before)
    assert len(state.animation_frames) == 3
    state.set_animate(False)
    settle(viewer)
    np.testing.assert_array_equal(view_pixels(viewer), before)
    assert not state.dirty


# ----------------------------------------------------------------------------- editing: saving, prompts, recovery

def test_a_save_into_a_read_only_folder_fails_with_a_message_and_leaves_the_file(open_viewer, tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    folder = tmp_path / "ro"
    folder.mkdir()
    viewer = edit_viewer(open_viewer, folder, name="cube_creases.obj")
    state = viewer.state
    model = folder / "cube_creases.obj"
    original = model.read_bytes()
    make_read_only(folder)
    try:
        state.select_all()
        viewer.key(glfw.KEY_5, glfw.PRESS)
        viewer.key(glfw.KEY_S, glfw.PRESS, glfw.MOD_CONTROL)
        viewer.step()
        assert state.dirty and state.error.startswith("not saved: ") and "\n" not in state.error
        assert "cube_creases.obj" in state.error and "the file on disk is unchanged" in state.error
        assert model.read_bytes() == original and sorted(p.name for p in folder.iterdir()) == ["cube_creases.obj"]
        panel = viewer.pixels()[:120, : int(state.view_rect[0])].astype(int)
        assert ((panel[..., 0] > 200) & (panel[..., 1] < 120)).sum() > 30      # the error, in red
        # the journal could not go beside the model: it is in the user's cache
        viewer.clock.advance(1.0)
        state.tick()
        assert state.journal.wait() and state.journal.path.parent == tmp_path / "cache" / "semisharp" / "recovery"
    finally:
        make_writable(folder)


def note_pixels(viewer) -> np.ndarray:
    """Where the panel shows text in its note colour (yellow: the save notice, "unsaved")."""
    panel = viewer.pixels()[:, : int(viewer.state.view_rect[0])].astype(int)
    return (np.abs(panel[..., 0] - 242) < 40) & (np.abs(panel[..., 1] - 204) < 40) & (panel[..., 2] < 140)


def test_ctrl_s_keeps_an_fs_file_and_says_in_full_before_it_what_becomes_a_t_tag(open_viewer, tmp_path):
    """A Blender export with fs / as lines (BOM, CRLF, vt / vn, materials): a vertex sharpness,
    which fs / as cannot hold, is announced in the panel before the save (wrapped, all of it);
    Ctrl+S adds one t corner line and changes no other byte; undo and Ctrl+S give the file back."""
    model = tmp_path / "box_blender.obj"
    original = (Path(__file__).resolve().parent / "data" / "blender-export" / "box_blender.obj").read_bytes()
    model.write_bytes(original)
    viewer = open_viewer(model, Options(level=1), size=(800, 520))
    state = viewer.state
    settle(viewer)
    assert not note_pixels(viewer).any() and state.save_notice() is None
    state.set_selection_mode("vertex")
    state.selection = np.array([3])
    viewer.key(glfw.KEY_2, glfw.PRESS)
    settle(viewer)
    assert state.dirty and "saving writes a t corner tag for 1 sharp vertex" in state.save_notice()
    ys, xs = np.nonzero(note_pixels(viewer))
    rows = np.unique(ys)
    drawn_lines = 1 + int((np.diff(rows) > 2).sum())          # text lines: runs of rows with yellow pixels
    assert drawn_lines >= 4                                   # the notice over several lines, and "unsaved"
    assert xs.max() < state.view_rect[0] - 8                  # wrapped inside the panel, not cut at its edge
    viewer.key(glfw.KEY_S, glfw.PRESS, glfw.MOD_CONTROL)
    viewer.step()
    assert not state.dirty and state.message == "saved box_blender.obj"
    assert model.read_bytes() == original + b"t corner 1/1/0 3 2\r\n"
    viewer.key(glfw.KEY_Z, glfw.PRESS, glfw.MOD_CONTROL)
    assert state.save_notice() is None
    viewer.key(glfw.KEY_S, glfw.PRESS, glfw.MOD_CONTROL)
    viewer.step()
    assert not state.dirty and model.read_bytes() == original
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []   # no journal, no temporary


def test_closing_with_unsaved_edits_opens_the_prompt_instead_of_quitting(open_viewer, tmp_path):
    viewer = edit_viewer(open_viewer, tmp_path, name="cube_creases.obj")
    state = viewer.state
    assert state.request_close()                         # nothing unsaved: it may close
    state.select_all()
    viewer.key(glfw.KEY_2, glfw.PRESS)
    settle(viewer)
    before = view_pixels(viewer)
    glfw.set_window_should_close(viewer.window, True)    # what the window manager's close button does
    assert viewer.step() and state.prompt.kind == "unsaved"
    viewer.step()
    viewer.step()
    assert (np.abs(view_pixels(viewer).astype(int) - before).max(axis=2) > 40).mean() > 0.02   # the dialog
    viewer.key(glfw.KEY_ESCAPE, glfw.PRESS)              # cancel
    assert state.prompt is None and viewer.step() and state.dirty
    viewer.key(glfw.KEY_Q, glfw.PRESS, glfw.MOD_CONTROL)
    assert viewer.step() and state.prompt.kind == "unsaved"
    state.answer("discard")
    assert not viewer.step()
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []   # no journal kept


CHILD = r"""
import sys, time, glfw, numpy as np
from viewer.app.window import ViewerWindow
from viewer.app.recent import RecentFiles
from viewer.options import Options
v = ViewerWindow(sys.argv[1], Options(level=1), size=(480, 320), recent=RecentFiles(None))
v.wait_until_shown()
s = v.state
v.key(glfw.KEY_TAB, glfw.PRESS)
s.selection = np.array([10])
v.key(glfw.KEY_3, glfw.PRESS)
v.key(glfw.KEY_EQUAL, glfw.PRESS)                 # 3.5
v.key(glfw.KEY_TAB, glfw.PRESS)
s.selection = np.array([4])
v.key(glfw.KEY_I, glfw.PRESS)                     # vertex 4 infinitely sharp
v.key(glfw.KEY_TAB, glfw.PRESS)
s.selection = np.array([2])
v.key(glfw.KEY_H, glfw.PRESS)                     # face 2 a hole
s.move_vertices([7], [s.mesh.positions[7] + [0.125, -0.25, 0.5]])
end = time.monotonic() + 30
while s.journal.writes == 0 or s.journal_wait() is not None:
    v.run_once()
    assert time.monotonic() < end
s.journal.wait()
print("journalled", s.journal.path, flush=True)
while True:
    v.run_once()
"""


def test_a_recovery_file_from_a_killed_viewer_is_offered_and_restores_the_edits(open_viewer, tmp_path, display):
    import signal
    model = tmp_path / "torus.obj"
    shutil.copy(SHAPES / "catmark_torus.obj", model)
    original = read_obj(model)
    env = {**os.environ, "XDG_CONFIG_HOME": str(tmp_path / "config"), "XDG_CACHE_HOME": str(tmp_path / "cache"),
           "PYTHONPATH": str(REPO)}
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(model)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env=env, cwd=tmp_path)
    try:
        line = child.stdout.readline()
        assert line.startswith("journalled "), child.stderr.read() if child.poll() is not None else line
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
    recovery = Path(line.split(" ", 1)[1].strip())
    assert recovery == tmp_path / ".torus.obj.recovery" and recovery.is_file()
    assert model.read_bytes() == (SHAPES / "catmark_torus.obj").read_bytes()     # the model untouched

    viewer = open_viewer(model, Options(level=1))
    state = viewer.state
    assert state.prompt.kind == "recover" and str(recovery) in state.prompt.text
    viewer.step()
    viewer.step()
    asking = view_pixels(viewer)
    assert (asking.max(axis=2) < 40).sum() > 2000                      # the question's dark window
    viewer.key(glfw.KEY_ENTER, glfw.PRESS)              # Restore
    viewer.wait_until_shown()
    assert state.prompt is None and state.dirty
    edges = state.topology.edges
    crease = state.edited.arrays["crease"]
    assert crease[10].tobytes() == np.float32(3.5).tobytes() and np.count_nonzero(crease) == 1
    assert state.mesh.vertex_sharpness[4] == 10 and np.count_nonzero(state.mesh.vertex_sharpness) == 1
    assert state.mesh.holes.tolist() == [2]
    expected = original.positions.copy()
    expected[7] += [0.125, -0.25, 0.5]
    np.testing.assert_array_equal(state.mesh.positions, expected)
    assert edges.shape[0] == len(crease)
    assert [s.label for s in state.history.steps] == ["restore the unsaved edits"]
    assert glfw.get_window_title(viewer.window) == "semisharp - torus.obj *"
    viewer.key(glfw.KEY_S, glfw.PRESS, glfw.MOD_CONTROL)
    assert not recovery.exists() and not state.dirty
    saved = read_obj(model)
    assert saved.holes.tolist() == [2] and saved.crease_sharpness.tolist() == [3.5]


def test_new_tables_go_on_screen_in_the_next_turn_of_the_loop_without_waiting(open_viewer, monkeypatch):
    """When the worker has finished tables, the loop draws them at once: it does not sleep waiting
    for an event (the worker's wake-up event may have been spent by an earlier wait)."""
    viewer = open_viewer(options=Options(level=1))
    settle(viewer)
    state = viewer.state
    old = state.shown["left"].plan
    state.set_options("left", level=2)
    assert state.worker.wait_idle(60) and state.worker.has_results()
    waits = []
    real_wait = viewer._glfw.wait_events_timeout
    monkeypatch.setattr(viewer._glfw, "wait_events_timeout", lambda t: (waits.append(t), real_wait(t)))
    viewer.run_once()
    assert waits == []
    assert state.shown["left"].plan is not old and state.shown["left"].plan.level == 2
