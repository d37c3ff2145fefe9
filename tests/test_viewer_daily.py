"""viewer/app as a daily tool, in the real window on Xvfb: V and V again gives the view back,
typing into the panel at a slow frame rate (real X key events through XTEST, the real event loop),
box select, select linked, select sharp edges, axis locks and typed values while moving, crease
mode (Shift+E), the level keys (Page Up / Page Down).
"""

from __future__ import annotations

import shutil
import threading
import time
from pathlib import Path

import glfw
import numpy as np
import pytest

from test_viewer import (click, display, drag, edit_viewer, lonely_edges, occluded, open_viewer,  # noqa: F401
                         projected, settle, view_centre, view_pixels)
from viewer.options import Options
from viewer.resources import asset_path

SLOW_FRAME = 0.15               # seconds each frame is made to take: about 6 frames a second


def camera_state(cam):
    return (cam.target.tobytes(), cam.distance, cam.rotation.tobytes(), cam.orthographic, cam.radius)


# ----------------------------------------------------------------------------- typing at a slow frame rate

def test_a_path_typed_fast_at_6_fps_opens_with_enter_and_no_key_is_a_shortcut(open_viewer, display, tmp_path,
                                                                               monkeypatch):
    """Real key events (XTEST) typed into the panel's Open field while every frame takes 0.15 s,
    the loop run as `semisharp view` runs it: the whole path arrives, Enter opens it, and none of its
    letters acted as a shortcut of the view (s: screenshot, p: panel, c: cage, m: mode ...)."""
    import xevents
    why = xevents.available(display)
    if why is not None:
        pytest.skip(f"no real X events: {why}")
    from imgui_bundle import imgui
    monkeypatch.chdir(tmp_path)         # where an S typed as a shortcut would save the bundled model's screenshot
    folder = tmp_path / "typed_in-1"
    folder.mkdir()
    target = folder / "Some_model.obj"
    shutil.copy(asset_path("icosahedron_creases.obj"), target)
    viewer = open_viewer(options=Options(level=2))
    state = viewer.state
    x = xevents.XInput(display)
    try:
        wx, wy = glfw.get_window_pos(viewer.window)
        glfw.focus_window(viewer.window)
        field = None                    # the Open field: where ImGui shows the text cursor
        for y in range(8, int(state.view_rect[3]) // 2, 5):
            x.move(wx + 60, wy + y)
            for _ in range(3):
                viewer.step()
            if imgui.get_mouse_cursor() == imgui.MouseCursor_.text_input:
                field = y + 2
                break
        assert field is not None, "no text field found in the panel"
        real_draw = viewer.scene.draw
        monkeypatch.setattr(viewer.scene, "draw", lambda *a, **k: (time.sleep(SLOW_FRAME), real_draw(*a, **k))[1])
        before = (state.view.show_panel, state.view.cage, state.options["left"].mode, state.options["left"].normals)
        x.click(wx + 60, wy + field)
        x.chord("Control_L", "a")       # at once: the field is not active yet in any frame drawn
        text = str(target)

        failed = []

        def typing():
            try:
                keyboard = xevents.XInput(display)      # a connection of its own: the keys come while frames are drawn
                keyboard.type(text, interval=0.05)      # 20 keys a second, 3 a frame
                keyboard.close()
            except BaseException as err:                # noqa: BLE001 (said by the test)
                failed.append(err)

        typist = threading.Thread(target=typing)
        typist.start()
        while typist.is_alive():
            viewer.run_once()
        assert not failed, failed
        x.key("Return")
        end = time.monotonic() + 30
        while not (state.path == text and not state.loading and not state.building()):
            assert time.monotonic() < end, f"typed {viewer.panel.open_path!r}, the model is {state.path}"
            viewer.run_once()
        typist.join()
    finally:
        x.close()
    assert viewer.panel.open_path == text
    assert (state.view.show_panel, state.view.cage, state.options["left"].mode,
            state.options["left"].normals) == before
    assert state.error is None and not state.screenshot_requests and not list(tmp_path.glob("*.png"))
    assert state.mesh.num_vertices == 12


# ----------------------------------------------------------------------------- V, and V again

def test_v_then_v_gives_back_the_single_view_as_it_was(open_viewer):
    options = Options(level=3, weights_level=3, mode="weights")          # variant B: the default
    viewer = open_viewer(asset_path("icosahedron_creases.obj"), options)
    state, cam = viewer.state, viewer.state.camera
    drag(viewer, view_centre(viewer), (50, 30))                          # a view of the user's own
    viewer.key(glfw.KEY_O, glfw.PRESS)
    settle(viewer)
    before, before_options, before_camera = view_pixels(viewer), dict(state.options), camera_state(cam)
    viewer.key(glfw.KEY_V, glfw.PRESS)
    settle(viewer)
    assert state.view.split and (state.options["left"].variant, state.options["right"].variant) == ("A", "B")
    assert camera_state(cam) != before_camera                           # framed for the halves' aspect
    viewer.key(glfw.KEY_V, glfw.PRESS)
    settle(viewer)
    assert not state.view.split and state.options == before_options and camera_state(cam) == before_camera
    np.testing.assert_array_equal(view_pixels(viewer), before)
    # options changed in the split view stay changed, the preset's own change goes; a camera moved
    # in the split view stays where the user put it (framed for the single view)
    viewer.key(glfw.KEY_V, glfw.PRESS)
    settle(viewer)
    state.set_both(p=3.0)
    drag(viewer, view_centre(viewer), (-40, 0))
    settle(viewer)
    turned = cam.rotation.copy()
    viewer.key(glfw.KEY_V, glfw.PRESS)
    settle(viewer)
    assert not state.view.split and state.options["left"] == before_options["left"].with_(p=3.0)
    np.testing.assert_array_equal(cam.rotation, turned)
    # the split view turned off in the panel (set_split) gives the single view back too
    state.apply_preset("limit-blended")
    settle(viewer)
    state.set_split(False)
    assert state.options["left"] == before_options["left"].with_(p=3.0)


# ----------------------------------------------------------------------------- the level keys

def test_page_up_and_page_down_step_the_level_with_s_and_w_following_it_down(open_viewer):
    viewer = open_viewer(options=Options(level=2, shading_level=2, weights_level=2))
    state = viewer.state
    viewer.key(glfw.KEY_PAGE_UP, glfw.PRESS)
    settle(viewer)
    left = state.options["left"]
    assert (left.level, left.shading_level, left.weights_level) == (3, 2, 2)
    assert state.shown["left"].plan.level == 3
    for _ in range(3):                                  # 2, 1, and no lower (MIN_LEVEL 1)
        viewer.key(glfw.KEY_PAGE_DOWN, glfw.PRESS)
    settle(viewer)
    left = state.options["left"]
    assert (left.level, left.shading_level, left.weights_level) == (1, 1, 1)
    assert state.shown["left"].plan.level == 1
    # split view: the halves the panel edits
    viewer.key(glfw.KEY_V, glfw.PRESS)
    state.view.editing = "right"
    viewer.key(glfw.KEY_PAGE_UP, glfw.PRESS)
    settle(viewer)
    assert (state.options["left"].level, state.options["right"].level) == (1, 2)
    assert state.shown["right"].plan.level == 2
    from viewer.app.input import KEYS
    assert any(keys.startswith("Page Up") for keys, _ in KEYS)
