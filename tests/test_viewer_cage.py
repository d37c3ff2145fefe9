"""The viewer window (Xvfb, real events): the cage as picking sees it, F framing it, the wireframe,
the up axis and the selection colour.

* hidden cage edges are dimmed, X (x-ray) shows them at full strength, visible ones look the same
  either way, and a click picks what is drawn at full strength;
* the first view and F frame the control points too while the cage is shown, filling 90% of the
  view's width or height;
* the wireframe option changes the picture, not the tables;
* a Z-up USD stage is shown upright and numpad 1 looks along +y with z up; the up option turns it
  back to y;
* the selected edge is drawn in the selection colour (cyan), off the sharpness ramp.
"""

from __future__ import annotations

import dataclasses

import glfw
import numpy as np
import pytest

from helpers.viewer import (bbox, click, display, drag, edit_viewer, lonely_edges, model_mask,  # noqa: F401
                            open_viewer, projected, settle, view_centre, view_pixels)
from viewer.options import Options

SHAPES = __import__("pathlib").Path(__file__).resolve().parent / "data" / "opensubdiv-shapes"


def to_segments(point, a, b):
    """Distance of one 2-D point to each segment a[k]-b[k]."""
    d = b - a
    t = np.clip(((point - a) * d).sum(1) / np.maximum((d * d).sum(1), 1e-12), 0.0, 1.0)
    return np.linalg.norm(a + t[:, None] * d - point, axis=1)


def block_at(viewer, at, r=1):
    """The window's pixels (int) in a (2r + 1)^2 block around window point ``at``."""
    x, y = int(round(at[0])), int(round(at[1]))
    return viewer.pixels()[y - r:y + r + 1, x - r:x + r + 1].astype(int)


def test_hidden_cage_edges_are_dimmed_x_ray_shows_them_and_clicks_agree(open_viewer, tmp_path):
    viewer = edit_viewer(open_viewer, tmp_path)          # suzanne, level 2, the cage on
    state = viewer.state
    front, mid = lonely_edges(viewer, visible=True)
    back, bmid = lonely_edges(viewer, visible=False)
    # the visible ones with no edge at all near them (x-ray draws hidden edges over visible ones)
    xy = projected(viewer, state.mesh.positions)[0]
    edges = state.topology.edges
    front = [e for e in front if np.delete(to_segments(mid[e], xy[edges[:, 0]], xy[edges[:, 1]]), e).min() > 8]
    assert len(front) > 3 and len(back) > 3
    viewer.key(glfw.KEY_C, glfw.PRESS)                   # the cage off: the plain surface
    settle(viewer)
    plain = {e: block_at(viewer, mid[e]) for e in front} | {e: block_at(viewer, bmid[e]) for e in back}
    viewer.key(glfw.KEY_C, glfw.PRESS)
    settle(viewer)
    normal = {e: block_at(viewer, mid[e]) for e in front} | {e: block_at(viewer, bmid[e]) for e in back}
    viewer.key(glfw.KEY_X, glfw.PRESS)
    settle(viewer)
    assert state.view.xray
    xray = {e: block_at(viewer, mid[e]) for e in front} | {e: block_at(viewer, bmid[e]) for e in back}
    viewer.key(glfw.KEY_X, glfw.PRESS)
    settle(viewer)

    def strength(e):
        """The change the cage made at the edge, as a fraction of x-ray's (full strength), at the
        pixel where x-ray changed most; None where that is little (a grey edge on a dark part)."""
        full = np.abs(xray[e] - plain[e]).max(axis=2)
        k = np.unravel_index(np.argmax(full), full.shape)
        return None if full[k] < 40 else np.abs(normal[e][k] - plain[e][k]).max() / full[k]
    shown = [strength(e) for e in front]
    shown = [v for v in shown if v is not None]
    dimmed = [strength(e) for e in back]
    dimmed = [v for v in dimmed if v is not None]
    assert len(shown) >= 3 and len(dimmed) >= 3
    assert all(v > 0.95 for v in shown), shown          # visible: as x-ray draws it
    assert all(0.05 < v < 0.6 for v in dimmed), dimmed  # hidden: dimmed, not gone
    # what looks clickable is what a click picks
    click(viewer, bmid[back[0]])
    assert state.selection.tolist() == []
    click(viewer, mid[front[0]])
    assert state.selection.tolist() == [front[0]]


def test_the_selection_is_drawn_cyan(open_viewer, tmp_path):
    from viewer.app.scene import SELECTED
    viewer = edit_viewer(open_viewer, tmp_path)
    front, mid = lonely_edges(viewer, visible=True)
    e = front[0]
    cyan = np.round(np.asarray(SELECTED[:3]) * 255)

    def cyan_pixels():
        return (np.abs(view_pixels(viewer).astype(int) - cyan).max(axis=2) < 40).sum()
    before = cyan_pixels()
    click(viewer, mid[e])
    viewer.mouse_move(10, 10)                            # off the model: no hover highlight
    settle(viewer)
    assert viewer.state.selection.tolist() == [e]
    assert cyan_pixels() > before + 20


def framed_extent(viewer, points):
    x, y, w, h = viewer.state.view_rect
    cam = viewer.state.camera
    ndc = np.array([cam.project(p, w / h)[:2] for p in points])
    return ndc.min(axis=0), ndc.max(axis=0)


def test_the_first_view_and_f_frame_the_cage_too(open_viewer):
    viewer = open_viewer(SHAPES / "catmark_bishop.obj", Options(level=1, up="z"), cage=True)
    state = viewer.state
    control = state.mesh.positions
    lo, hi = framed_extent(viewer, control)
    assert (lo >= -1).all() and (hi <= 1).all()
    assert max(hi - lo) >= 2 * 0.9 - 1e-6               # the control points fill 90% of one side
    # orbit away, F: framed again from there, the cage included
    drag(viewer, view_centre(viewer), (80, -30))
    viewer.key(glfw.KEY_F, glfw.PRESS)
    viewer.step()
    points = viewer.scene.renderer("left").framing_points(state.options["left"])
    assert len(points) > len(control)                    # the drawn surface and the control points
    lo, hi = framed_extent(viewer, points)
    np.testing.assert_allclose(lo + hi, 0.0, atol=1e-9)
    assert max(hi - lo) == pytest.approx(2 * 0.9, abs=1e-9)
    lo_c, hi_c = framed_extent(viewer, control)
    assert (lo_c >= lo - 1e-6).all() and (hi_c <= hi + 1e-6).all()         # (float32 on the GPU)
    # the picture: the model fills the view and touches no border
    settle(viewer)
    mask = model_mask(view_pixels(viewer), state.view.background)
    x0, y0, x1, y1 = bbox(mask)
    h, w = mask.shape
    assert x0 > 2 and y0 > 2 and x1 < w - 3 and y1 < h - 3
    assert max((x1 - x0) / w, (y1 - y0) / h) > 0.8


def test_the_wireframe_option_changes_the_picture_not_the_tables(open_viewer):
    viewer = open_viewer(None, Options(level=2))
    state = viewer.state
    settle(viewer)
    before, shown = view_pixels(viewer), state.shown["left"]
    state.set_both(wireframe=True)
    viewer.step()
    assert not state.building() and state.shown["left"] is shown
    settle(viewer)
    changed = np.abs(view_pixels(viewer).astype(int) - before).max(axis=2) > 8
    assert 0.01 < changed.mean() < 0.3
    state.set_both(wireframe=False)
    settle(viewer)
    np.testing.assert_array_equal(view_pixels(viewer), before)


def test_a_z_up_stage_is_upright_and_the_presets_follow_the_up_axis(open_viewer, tmp_path):
    pytest.importorskip("pxr")
    from viewer.mesh.io import read_mesh
    from viewer.mesh.usd import write_usd
    stage = tmp_path / "car.usda"
    write_usd(dataclasses.replace(read_mesh(SHAPES / "catmark_car.obj"), up_axis="z"), stage)
    viewer = open_viewer(stage, Options(level=1), size=(900, 500))
    state, cam = viewer.state, viewer.state.camera
    settle(viewer)
    assert cam.up == "z"

    def model_box():
        mask = model_mask(view_pixels(viewer), state.view.background)
        mask[:40] = False                                # the view's label
        return bbox(mask)
    x0, y0, x1, y1 = model_box()
    assert (x1 - x0) > 1.5 * (y1 - y0)                   # a car: long and low
    viewer.key(glfw.KEY_KP_1, glfw.PRESS)                # front: along +y, z up (Blender's numpad 1)
    viewer.step()
    np.testing.assert_allclose(cam.axes()[2], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(cam.axes()[1], [0, 0, 1], atol=1e-12)
    viewer.key(glfw.KEY_KP_7, glfw.PRESS)                # top: down the z axis
    viewer.step()
    np.testing.assert_allclose(cam.axes()[2], [0, 0, 1], atol=1e-12)
    state.set_both(up="y")                               # the option wins over the stage
    settle(viewer)
    assert cam.up == "y"
    x0, y0, x1, y1 = model_box()
    assert (y1 - y0) > (x1 - x0)                         # seen from below, standing on its nose
