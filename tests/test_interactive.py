"""The viewer's interactive picture (viewer/app/scene.py INTERACTIVE, viewer/gpu/render.py
coarser_quads): while the camera moves, a slider drags or an edit reaches the screen, the surface
is drawn some levels coarser from the same tables and/or into a smaller framebuffer scaled up, with
a note in the status area; once still (MOTION_SETTLE later, on the injected clock) the full picture
comes back.  The window tests run on Xvfb; time passes by advancing the viewer's clock."""

from __future__ import annotations

import numpy as np
import pytest

from viewer.app.scene import FRAME_BUDGET, INTERACTIVE, RUNG_MEMORY
from viewer.gpu.render import coarser_quads, quad_triangles
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.resources import asset_path
from viewer.shading.build import build_plan

from helpers.viewer import (MOTION_SETTLE, bbox, display, drag, model_mask, open_viewer,  # noqa: F401 (fixtures)
                            view_centre, view_pixels)


# ----------------------------------------------------------------------------- the coarser surface

def test_coarser_quads_are_the_parent_quads_of_the_level_above():
    mesh = read_obj(str(asset_path("suzanne_creases.obj")))
    fine = build_plan(mesh, Options.create(level=3))
    coarse = build_plan(mesh, Options.create(level=2))
    off, idx = np.asarray(fine.faces.offsets), np.asarray(fine.faces.indices)
    quads = coarser_quads(fine.faces, 1)
    assert quads.shape == (len(coarse.faces.offsets) - 1, 4)
    # each coarse corner is a corner 0 of a level-3 face: the vertex child of a level-2 vertex, so
    # the coarse quads connect the level-3 vertices that stand for level-2 ones as level 2 does
    assert np.isin(quads, off[:-1]).all()
    verts = idx[quads]
    assert len(np.unique(verts)) == coarse.faces.indices.max() + 1
    # two steps: the quads of level 1; no steps past level 0's polygons
    assert coarser_quads(fine.faces, 2).shape == (len(build_plan(mesh, Options.create(level=1)).faces.offsets) - 1, 4)
    tri = quad_triangles(quads)
    assert tri.dtype == np.int32 and len(tri) == 6 * len(quads)


def test_faces_not_laid_out_as_refined_quads_have_no_coarser_surface():
    mesh = read_obj(str(asset_path("suzanne_creases.obj")))
    plan = build_plan(mesh, Options.create(level=2))
    faces = plan.faces
    shuffled = type(faces)(faces.offsets, np.asarray(faces.indices).reshape(-1, 4)[::-1].ravel().copy())
    assert coarser_quads(faces, 1) is not None
    assert coarser_quads(shuffled, 1) is None          # children not four per parent, in order
    level0 = build_plan(mesh, Options.create(level=1))
    assert coarser_quads(level0.faces, 1) is None or len(np.unique(np.diff(np.asarray(mesh.face_offsets)))) == 1


# ----------------------------------------------------------------------------- the window

def _viewer(open_viewer, level=3):
    return open_viewer(asset_path("suzanne_creases.obj"), Options(level=level), size=(800, 520))


def _still(viewer):
    viewer.clock.advance(MOTION_SETTLE)
    for _ in range(5):
        viewer.step()
    assert viewer.scene.reduced == 1.0 and viewer.scene.coarser == 0


def test_moving_draws_the_interactive_picture_with_a_note_and_the_full_one_comes_back(open_viewer):
    viewer = _viewer(open_viewer)
    state, scene = viewer.state, viewer.scene
    _still(viewer)
    full = view_pixels(viewer)
    assert scene.multisampled and state.interactive_note() is None
    scene.rung = 4                                  # (2 levels coarser, half resolution)
    drag(viewer, view_centre(viewer), (40, 10))
    assert state.interactive_now()
    assert scene.coarser == INTERACTIVE[4][0] and scene.reduced == INTERACTIVE[4][1]
    assert not scene.multisampled
    assert state.interactive_note() == "moving: 2 levels coarser, 50% resolution; the full picture when still"
    moving = view_pixels(viewer)
    assert moving.shape == full.shape               # scaled up to the whole view
    # the picture is not final: the loop draws again once still, not waiting for an event
    assert not viewer.idle()
    viewer.clock.advance(MOTION_SETTLE)
    assert not state.interactive_now() and not viewer.idle()
    viewer.step()
    assert scene.reduced == 1.0 and scene.coarser == 0 and state.interactive_note() is None
    for _ in range(4):
        viewer.step()
    assert scene.multisampled and viewer.idle()


def test_the_interactive_picture_shows_the_same_model_in_the_same_place(open_viewer):
    viewer = _viewer(open_viewer)
    state, scene = viewer.state, viewer.scene
    _still(viewer)
    full_mask = model_mask(view_pixels(viewer), state.view.background)
    for rung in (2, 4, len(INTERACTIVE) - 1):
        scene.rung = rung
        state.note_motion()                        # a motion that moved nothing
        viewer.step()
        assert scene.reduced == INTERACTIVE[rung][1] and scene.coarser == INTERACTIVE[rung][0]
        mask = model_mask(view_pixels(viewer), state.view.background)
        np.testing.assert_allclose(bbox(mask), bbox(full_mask), atol=6)
        assert (mask != full_mask).mean() < 0.03
        viewer.clock.advance(MOTION_SETTLE)
        viewer.step()


def test_picking_reads_the_interactive_frames_depth(open_viewer):
    viewer = _viewer(open_viewer)
    state, scene = viewer.state, viewer.scene
    _still(viewer)
    centre = view_centre(viewer)
    full_depth = scene.surface_depth(scene.views["left"])([centre])[0]
    scene.rung = 4
    state.note_motion()
    viewer.step()
    assert scene.reduced < 1.0
    depth = scene.surface_depth(scene.views["left"])([centre, (state.view_rect[0] + 2, 2)])
    assert np.isfinite(depth[0]) and depth[0] == pytest.approx(full_depth, rel=0.05)
    assert np.isinf(depth[1])                      # the background


def test_an_edit_reaches_the_screen_in_an_interactive_frame(open_viewer, monkeypatch):
    viewer = _viewer(open_viewer, level=2)
    state, scene = viewer.state, viewer.scene
    _still(viewer)
    scene.rung = 3
    monkeypatch.setattr(scene, "adapt", lambda seconds: None)     # the rung stays where it is put
    seen = len(state.plans.edit_latencies)
    state.doc.set_sharpness_values("crease", [5], [3.0])
    viewer.wait_until_shown()
    assert len(state.plans.edit_latencies) == seen + 1
    assert scene.reduced == INTERACTIVE[3][1]       # the new tables' first frame was a cheap one
    _still(viewer)
    assert scene.multisampled


def test_the_rung_follows_the_frame_times(open_viewer):
    viewer = _viewer(open_viewer, level=2)
    scene = viewer.scene
    scene.rung, scene._rung_seconds = 0, {}
    scene.adapt(FRAME_BUDGET * 1.5)                 # too slow: a cheaper rung
    assert scene.rung == 1
    scene.adapt(FRAME_BUDGET * 0.6)                 # fits, and the dearer rung is known too slow: stays
    assert scene.rung == 1
    scene.adapt(FRAME_BUDGET * 0.8)
    assert scene.rung == 1
    scene.rung = 3                                  # untried dearer rung: tried when this one is fast
    scene.adapt(FRAME_BUDGET * 0.6)
    assert scene.rung == 3
    scene.adapt(FRAME_BUDGET * 0.3)
    assert scene.rung == 2
    scene.adapt(FRAME_BUDGET * 0.5)                 # rung 1's frames (a mean of 0.7) fit: back up
    assert scene.rung == 1
    scene.adapt(FRAME_BUDGET * 0.5)                 # rung 0's did not: stays
    assert scene.rung == 1
    for _ in range(RUNG_MEMORY):                    # rung 0's time forgotten: it is tried again
        scene.adapt(FRAME_BUDGET * 0.6)
    assert scene.rung == 1
    scene.adapt(FRAME_BUDGET * 0.4)
    assert scene.rung == 0
    for _ in range(2 * len(INTERACTIVE)):
        scene.adapt(1.0)
    assert scene.rung == len(INTERACTIVE) - 1      # the cheapest, no further
    viewer.state.view.reduce_while_moving = False
    viewer.state.note_motion()
    viewer.step()
    assert scene.reduced == 1.0 and scene.coarser == 0 and viewer.state.interactive_note() is None
