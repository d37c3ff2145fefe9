"""viewer/app as a daily tool, in the real window on Xvfb: V and V again gives the view back,
typing into the panel at a slow frame rate (real X key events through XTEST, the real event loop),
box select, select linked, select sharp edges, axis locks and typed values while moving, crease
mode (Shift+E), the level keys (Page Up / Page Down).
"""

from __future__ import annotations

import shutil
import threading

import glfw
import numpy as np
import pytest

from helpers.viewer import (click, display, drag, edit_viewer, lonely_edges, occluded, open_viewer,  # noqa: F401
                            projected, settle, view_centre, view_pixels)
from viewer.app.clock import Deadline
from viewer.options import Options
from viewer.resources import asset_path

KEYS_PER_FRAME = 3              # keys typed while each frame is drawn (20 keys a second at about 6 frames a second)


class Turns:
    """Frames and a typist taking turns: each frame drawn lets the typist send its next few keys
    and is done only once they are sent, so that they arrive while it is drawn, as a user's keys
    arrive while a slow viewer draws (deterministically, with no sleep); once the typist is done
    (``finish``), frames no longer wait."""

    def __init__(self):
        self._turn = threading.Semaphore(0)      # a frame is being drawn: the typist's turn
        self._sent = threading.Semaphore(0)      # the typist sent its keys
        self._done = threading.Event()

    def frame(self) -> None:
        """Called while a frame is drawn."""
        if not self._done.is_set():
            self._turn.release()
            assert self._sent.acquire(timeout=60), "the typist never sent its keys"

    def keys(self) -> None:
        """The typist waits for a frame to type into."""
        assert self._turn.acquire(timeout=60), "no frame was drawn to type into"

    def sent(self) -> None:
        self._sent.release()

    def finish(self) -> None:
        self._done.set()
        self._sent.release()                     # a frame waiting on the last keys goes on


def camera_state(cam):
    return (cam.target.tobytes(), cam.distance, cam.rotation.tobytes(), cam.orthographic, cam.radius)


# ----------------------------------------------------------------------------- typing at a slow frame rate

def test_a_path_typed_fast_at_6_fps_opens_with_enter_and_no_key_is_a_shortcut(open_viewer, display, tmp_path,
                                                                               monkeypatch):
    """Real key events (XTEST) typed into the panel's Open field, three while each frame is drawn (as
    20 keys a second arrive at 6 frames a second; frames and typist take turns, see Turns), the
    loop run as `semisharp view` runs it: the whole path arrives, Enter opens it, and none of its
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
        turns = Turns()
        monkeypatch.setattr(viewer.scene, "draw", lambda *a, **k: (turns.frame(), real_draw(*a, **k))[1])
        before = (state.view.show_panel, state.view.cage, state.options["left"].mode, state.options["left"].normals)
        x.click(wx + 60, wy + field)
        x.chord("Control_L", "a")       # at once: the field is not active yet in any frame drawn
        text = str(target)

        failed = []

        def typing():
            try:
                keyboard = xevents.XInput(display)      # a connection of its own: the keys come while frames are drawn
                for i in range(0, len(text), KEYS_PER_FRAME):
                    turns.keys()
                    keyboard.type(text[i:i + KEYS_PER_FRAME])
                    turns.sent()
                keyboard.close()
            except BaseException as err:                # noqa: BLE001 (said by the test)
                failed.append(err)
            finally:
                turns.finish()

        typist = threading.Thread(target=typing)
        typist.start()
        while typist.is_alive():
            viewer.run_once()
        assert not failed, failed
        x.key("Return")
        deadline = Deadline(30)
        while not (state.path == text and not state.loading and not state.building()):
            assert not deadline.passed(), f"typed {viewer.panel.open_path!r}, the model is {state.path}"
            viewer.run_once()
        typist.join()
    finally:
        x.move(1279, 1023)              # the real pointer off the place where the next test's window opens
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


# ----------------------------------------------------------------------------- box select, linked, sharp edges

def vertex_sizes(state, P):
    edges = state.topology.edges
    lengths = np.zeros(len(P))
    np.add.at(lengths, edges.ravel(), np.repeat(np.linalg.norm(P[edges[:, 0]] - P[edges[:, 1]], axis=1), 2))
    return lengths / np.maximum(state.topology.valence, 1)


def occluded_around(viewer, points, slack, pixels=1.5):
    """``occluded`` at each point and at four points ``pixels`` window units beside it on screen
    (n, 5): an element near a silhouette is seen by one pixel and hidden for the next."""
    import math
    cam = viewer.state.camera
    right, up, back = cam.axes()
    h = viewer.state.view_rect[3]
    depth = (np.asarray(points) - cam.eye) @ -back
    step = pixels * 2 * depth * math.tan(math.radians(cam.fov_y) / 2) / h
    out = [occluded(viewer, np.asarray(points) + sign * step[:, None] * axis, slack)
           for axis, sign in ((right, 0), (right, 1), (right, -1), (up, 1), (up, -1))]
    return np.stack(out, axis=1)


def in_box(xy, box):
    (x0, y0), (x1, y1) = box
    return (xy[:, 0] >= min(x0, x1)) & (xy[:, 0] <= max(x0, x1)) & (xy[:, 1] >= min(y0, y1)) & (xy[:, 1] <= max(y0, y1))


def box_drag(viewer, box, mods=0):
    """B, then a left drag from one corner of the box to the other (mods held at the press)."""
    viewer.key(glfw.KEY_B, glfw.PRESS)
    drag(viewer, box[0], (box[1][0] - box[0][0], box[1][1] - box[0][1]), mods=mods)


def test_b_and_a_drag_select_the_visible_elements_in_the_box_shift_adds_x_ray_takes_all(open_viewer, tmp_path):
    viewer = edit_viewer(open_viewer, tmp_path)
    state, cam = viewer.state, viewer.state.camera
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    assert state.selection_mode == "vertex"
    P = state.mesh.positions
    xy, _, _ = projected(viewer, P)
    cx, cy = view_centre(viewer)
    box = ((cx - 110, cy - 70), (cx + 60, cy + 90))
    inside = in_box(xy, box)
    size = vertex_sizes(state, P)
    surely_visible = inside & ~occluded_around(viewer, P, 0.3 * size).any(axis=1)
    surely_hidden = inside & occluded_around(viewer, P, 0.7 * size).all(axis=1)
    assert surely_visible.sum() > 20 and surely_hidden.sum() > 20
    rotation = cam.rotation.copy()
    box_drag(viewer, box)
    chosen = np.zeros(len(P), bool)
    chosen[state.selection] = True
    np.testing.assert_array_equal(cam.rotation, rotation)              # the drag boxed, it did not orbit
    assert (chosen <= inside).all() and chosen[surely_visible].all() and not chosen[surely_hidden].any()
    # shift adds a second box; Ctrl takes one away
    second = ((cx + 70, cy - 100), (cx + 140, cy + 40))
    first = state.selection.copy()
    box_drag(viewer, second, glfw.MOD_SHIFT)
    assert set(first) < set(state.selection.tolist()) and in_box(xy[state.selection], second).any()
    box_drag(viewer, second, glfw.MOD_CONTROL)
    np.testing.assert_array_equal(state.selection, first)
    # x-ray: every vertex in the box; edges: both ends in it; faces: their centre
    viewer.key(glfw.KEY_X, glfw.PRESS)
    box_drag(viewer, box)
    np.testing.assert_array_equal(state.selection, np.flatnonzero(inside))
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    assert state.selection_mode == "edge"
    box_drag(viewer, box)
    np.testing.assert_array_equal(state.selection, np.flatnonzero(inside[state.topology.edges].all(axis=1)))
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    assert state.selection_mode == "face"
    box_drag(viewer, box)
    centres, _, _ = projected(viewer, state.topology.face_centres(P))
    np.testing.assert_array_equal(state.selection, np.flatnonzero(in_box(centres, box)))
    # Esc leaves the box mode; a plain left drag on the empty background still orbits
    viewer.key(glfw.KEY_B, glfw.PRESS)
    viewer.key(glfw.KEY_ESCAPE, glfw.PRESS)
    assert viewer.input.box is None
    selected = state.selection.copy()
    x, y, w, h = state.view_rect
    drag(viewer, (x + 15, y + 15), (60, 20))
    assert not np.allclose(cam.rotation, rotation) and np.array_equal(state.selection, selected)


def test_l_selects_the_piece_under_the_cursor_ctrl_l_that_of_the_selection_ctrl_e_the_sharp_edges(open_viewer,
                                                                                                  tmp_path):
    from viewer.indexing import find_edges
    from viewer.mesh.obj import read_obj
    viewer = edit_viewer(open_viewer, tmp_path)
    state = viewer.state
    topo = state.topology
    # the pieces of the cage, walked here through the faces (Suzanne: the head and two eyes)
    piece = -np.ones(topo.num_vertices, np.int64)
    faces = [topo.face_vertices(f).tolist() for f in range(topo.num_faces)]
    for seed in range(topo.num_vertices):
        if piece[seed] >= 0:
            continue
        piece[seed], todo = seed, [seed]
        while todo:
            v = todo.pop()
            for f in faces:
                if v in f:
                    for u in f:
                        if piece[u] < 0:
                            piece[u] = seed
                            todo.append(u)
    sizes = {p: int((piece == p).sum()) for p in np.unique(piece)}
    assert sorted(sizes.values()) == [33, 33, 441]
    front, mid = lonely_edges(viewer, visible=True)
    e = front[0]
    viewer.mouse_move(*mid[e])
    viewer.step()
    viewer.key(glfw.KEY_L, glfw.PRESS)
    head = piece[topo.edges[e, 0]]
    expected = np.flatnonzero((piece[topo.edges] == head).all(axis=1))
    np.testing.assert_array_equal(state.selection, expected)
    # an eye: a vertex of it clicked, Ctrl+L takes the whole eye (vertex mode: its vertices)
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    P = state.mesh.positions
    xy, _, _ = projected(viewer, P)
    seen = ~occluded_around(viewer, P, 0.3 * vertex_sizes(state, P)).any(axis=1)
    apart = np.array([np.sort(np.linalg.norm(xy - xy[v], axis=1))[1] for v in range(len(P))]) > 8
    eyes = [p for p, n in sizes.items() if n == 33]
    v = int(np.flatnonzero(np.isin(piece, eyes) & seen & apart)[0])
    click(viewer, xy[v])
    assert state.selection.tolist() == [v]
    viewer.key(glfw.KEY_L, glfw.PRESS, glfw.MOD_CONTROL)
    np.testing.assert_array_equal(state.selection, np.flatnonzero(piece == piece[v]))
    viewer.key(glfw.KEY_ESCAPE, glfw.PRESS)
    viewer.mouse_move(*view_centre(viewer)[:1], 5)           # nothing under the cursor: L says so
    viewer.key(glfw.KEY_L, glfw.PRESS)
    assert not len(state.selection) and "under the cursor" in state.message
    # Ctrl+E: the edges with sharpness above 0, as the file has them (and a new one after an edit)
    mesh = read_obj(tmp_path / "suzanne_creases.obj")
    pos, found = find_edges(topo.edges, mesh.crease_edges[mesh.crease_sharpness > 0], mesh.num_vertices)
    file_sharp = np.unique(pos[found])
    assert len(file_sharp) == int((mesh.crease_sharpness > 0).sum()) > 0
    viewer.key(glfw.KEY_E, glfw.PRESS, glfw.MOD_CONTROL)
    assert state.selection_mode == "edge"
    np.testing.assert_array_equal(state.selection, file_sharp)
    state.select_ids([e])
    viewer.key(glfw.KEY_2, glfw.PRESS)
    state.select_ids([int(np.setdiff1d(np.arange(len(topo.edges)), np.append(file_sharp, e))[0])])
    other = state.selection.copy()
    viewer.key(glfw.KEY_E, glfw.PRESS, glfw.MOD_CONTROL | glfw.MOD_SHIFT)   # shift: added to the selection
    np.testing.assert_array_equal(state.selection, np.union1d(np.append(file_sharp, e), other))
    viewer.key(glfw.KEY_E, glfw.PRESS, glfw.MOD_CONTROL)
    np.testing.assert_array_equal(state.selection, np.union1d(file_sharp, [e]))
    settle(viewer)


# ----------------------------------------------------------------------------- typed values: moving, creasing

CHAR_KEYS = {".": glfw.KEY_PERIOD, "-": glfw.KEY_MINUS, **{str(d): getattr(glfw, f"KEY_{d}") for d in range(10)}}


def type_keys(viewer, text):
    """What glfw sends for each key typed (the key pressed, its character, the key released), a
    frame after each."""
    for ch in text:
        key(viewer, CHAR_KEYS[ch], char=ch)


def key(viewer, code, mods=0, char=None):
    """A key as glfw sends it (with its character, if it types one), then a frame."""
    viewer.key(code, glfw.PRESS, mods)
    if char is not None:
        viewer.char(ord(char))
    viewer.key(code, glfw.RELEASE, mods)
    viewer.step()


def visible_vertex(viewer):
    state = viewer.state
    P = state.mesh.positions
    xy, _, _ = projected(viewer, P)
    x, y, w, h = state.view_rect
    seen = ~occluded_around(viewer, P, 0.3 * vertex_sizes(state, P)).any(axis=1)
    apart = np.array([np.sort(np.linalg.norm(xy - xy[v], axis=1))[1] for v in range(len(P))]) > 10
    inside = (xy[:, 0] > x + 80) & (xy[:, 0] < x + w - 80) & (xy[:, 1] > 80) & (xy[:, 1] < h - 80)
    return int(np.flatnonzero(seen & apart & inside)[0]), xy


def test_g_then_an_axis_and_a_typed_distance_moves_by_exactly_that(open_viewer, tmp_path):
    viewer = edit_viewer(open_viewer, tmp_path)
    state = viewer.state
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    v, xy = visible_vertex(viewer)
    click(viewer, xy[v])
    assert state.selection.tolist() == [v]
    P = state.mesh.positions.copy()
    start = view_centre(viewer)
    viewer.mouse_move(*start)
    # G, X, 1.5, Enter: exactly 1.5 along x; X is the axis here, not x-ray
    key(viewer, glfw.KEY_G, char="g")
    viewer.mouse_move(start[0] + 25, start[1] + 10)                  # the cursor does not count once typed
    key(viewer, glfw.KEY_X, char="x")
    type_keys(viewer, "1.5")
    assert "along X by 1.5" in state.message and not state.view.xray
    key(viewer, glfw.KEY_ENTER)
    expected = P.copy()
    expected[v, 0] += 1.5
    np.testing.assert_array_equal(state.mesh.positions, expected)
    assert [s.label for s in state.history.steps] == ["move 1 vertex"] and state.message is None
    # Z and '-': minus 2 along z; Backspace takes the last character back
    key(viewer, glfw.KEY_G, char="g")
    key(viewer, glfw.KEY_Z, char="z")
    type_keys(viewer, "27")
    key(viewer, glfw.KEY_BACKSPACE)
    type_keys(viewer, "-")
    assert "along Z by -2" in state.message
    key(viewer, glfw.KEY_KP_ENTER)
    expected[v, 2] -= 2.0
    np.testing.assert_array_equal(state.mesh.positions, expected)
    # no axis: a typed distance is along x (as Blender's); Esc puts everything back, no step
    key(viewer, glfw.KEY_G, char="g")
    type_keys(viewer, "3")
    moved = expected.copy()
    moved[v, 0] += 3.0
    np.testing.assert_array_equal(state.mesh.positions, moved)
    key(viewer, glfw.KEY_ESCAPE)
    np.testing.assert_array_equal(state.mesh.positions, expected)
    assert len(state.history.steps) == 2
    # Y and the cursor: only y changes, the vertex follows the cursor along the axis' direction on
    # screen; Y again frees it (the view plane again)
    viewer.mouse_move(*start)
    key(viewer, glfw.KEY_G, char="g")
    key(viewer, glfw.KEY_Y, char="y")
    viewer.mouse_move(start[0] + 7, start[1] - 30)
    now = state.mesh.positions[v]
    assert now[1] != expected[v, 1] and now[0] == expected[v, 0] and now[2] == expected[v, 2]
    before_y, _, _ = projected(viewer, expected[[v]])
    after_y, _, _ = projected(viewer, now[None])
    axis_dir, _, _ = projected(viewer, np.array([expected[v], expected[v] + [0, 1e-3, 0]]))
    a = axis_dir[1] - axis_dir[0]
    a /= np.linalg.norm(a)
    np.testing.assert_allclose((after_y - before_y)[0] @ a, np.array([7, -30]) @ a, rtol=0.03)   # (linear at the start)
    key(viewer, glfw.KEY_Y, char="y")
    assert "view plane" in state.message
    viewer.mouse_move(start[0] + 20, start[1] + 5)
    assert (state.mesh.positions[v] != now).sum() >= 2
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS)           # a click: done
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE)
    assert len(state.history.steps) == 3 and viewer.input.grab is None
    settle(viewer)
    viewer.key(glfw.KEY_Z, glfw.PRESS, glfw.MOD_CONTROL)
    np.testing.assert_array_equal(state.mesh.positions, expected)


def test_shift_e_creases_the_selection_live_by_the_mouse_or_a_typed_value_one_step_each(open_viewer, tmp_path):
    viewer = edit_viewer(open_viewer, tmp_path, mode="isophotes")
    state = viewer.state
    front, mid = lonely_edges(viewer, visible=True)
    e, f = front[0], front[1]
    click(viewer, mid[e])
    click(viewer, mid[f], glfw.MOD_SHIFT)
    assert state.selection.tolist() == sorted([e, f])
    start = (state.view_rect[0] + 20, state.view_rect[1] + 20)         # the background: nothing to highlight
    viewer.mouse_move(*start)
    settle(viewer)
    before, plan = view_pixels(viewer), state.shown["left"].plan
    crease = state.edited.arrays["crease"]
    assert crease[e] == 0 and crease[f] == 0
    key(viewer, glfw.KEY_E, glfw.MOD_SHIFT, char="E")
    assert viewer.input.crease is not None and "sharpness 0 on 2 edges" in state.message
    viewer.mouse_move(start[0] + 50, start[1] + 17)                    # 50 units right: 2.0
    assert crease[e] == np.float32(2.0) and crease[f] == np.float32(2.0) and state.building()
    assert "sharpness 2 on 2 edges" in state.message
    settle(viewer)                                                      # live: the new tables are shown
    assert state.shown["left"].plan is not plan and not np.array_equal(view_pixels(viewer), before)
    viewer.mouse_move(start[0] + 100, start[1])
    assert crease[e] == np.float32(4.0)
    viewer.mouse_move(start[0] + 400, start[1])                         # clamped: infinitely sharp
    assert crease[e] == np.float32(10.0) and "sharpness inf" in state.message
    viewer.mouse_move(start[0] + 75, start[1])
    key(viewer, glfw.KEY_ENTER)
    assert crease[e] == np.float32(3.0) and crease[f] == np.float32(3.0)
    assert [s.label for s in state.history.steps] == ["sharpness 3 on 2 edges"] and state.message is None
    # a typed value, exactly (float32, as in the file)
    key(viewer, glfw.KEY_E, glfw.MOD_SHIFT, char="E")
    type_keys(viewer, "7.25")
    assert "sharpness 7.25 on 2 edges (typed" in state.message
    viewer.mouse_move(start[0] - 30, start[1])                          # the typed value rules
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS)
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE)
    assert crease[e].tobytes() == np.float32(7.25).tobytes() and len(state.history.steps) == 2
    # Esc (or the right button) puts the values back and leaves no step
    key(viewer, glfw.KEY_E, glfw.MOD_SHIFT, char="E")
    viewer.mouse_move(start[0] - 300, start[1])                         # 270 units left of where it began: 0
    assert crease[e] == 0
    key(viewer, glfw.KEY_ESCAPE)
    assert crease[e] == np.float32(7.25) and len(state.history.steps) == 2
    key(viewer, glfw.KEY_E, glfw.MOD_SHIFT, char="E")
    type_keys(viewer, "1")
    viewer.mouse_button(glfw.MOUSE_BUTTON_RIGHT, glfw.PRESS)
    assert crease[e] == np.float32(7.25) and len(state.history.steps) == 2 and viewer.input.crease is None
    # vertex mode: the vertex sharpness; undo goes back one gesture at a time
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    vertices = state.selection.copy()
    key(viewer, glfw.KEY_E, glfw.MOD_SHIFT, char="E")
    type_keys(viewer, "5")
    key(viewer, glfw.KEY_ENTER)
    assert (state.edited.arrays["vertex"][vertices] == 5).all() and len(state.history.steps) == 3
    for _ in range(3):
        viewer.key(glfw.KEY_Z, glfw.PRESS, glfw.MOD_CONTROL)
    assert crease[e] == 0 and crease[f] == 0 and not state.edited.arrays["vertex"].any()
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    state.select_ids([e, f])                    # as the picture before was taken
    viewer.mouse_move(*start)
    settle(viewer)
    np.testing.assert_array_equal(view_pixels(viewer), before)


def test_w_toggles_the_wireframe_of_both_halves_and_draws_it(open_viewer):

    viewer = open_viewer(options=Options(level=2))
    state = viewer.state
    settle(viewer)
    plain = view_pixels(viewer)
    viewer.key(glfw.KEY_W, glfw.PRESS)
    settle(viewer)
    assert state.options["left"].wireframe and state.options["right"].wireframe
    wired = view_pixels(viewer)
    assert (np.abs(wired.astype(int) - plain).max(axis=2) > 8).sum() > 100    # the level-L edges drawn
    viewer.key(glfw.KEY_W, glfw.PRESS)
    settle(viewer)
    assert not state.options["left"].wireframe
    np.testing.assert_array_equal(view_pixels(viewer), plain)
    from viewer.app.input import KEYS
    assert any(keys == "W" for keys, _ in KEYS)
