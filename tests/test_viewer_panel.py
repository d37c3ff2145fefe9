"""viewer/app/panel.py and browser.py: what the panel and the overlays show, in the real window on
Xvfb (the fixtures of tests/helpers/viewer.py), driven by real X events (XTEST, tests/xevents.py: pointer
motion, clicks, keys and typed text that glfw reads in its own event poll): the picture's label and
colour bar, wrapped messages that name a file once, the Open field and the recent files, opaque
pop-ups, the file browser; and the browser's and the recent list's logic without a window.

A click on an ImGui widget goes where the panel drew it in the last frame (``Panel.item_rects``,
``FileBrowser.rects``, window units: on Xvfb one unit is one pixel of the screen).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import glfw
import numpy as np
import pytest
from imgui_bundle import imgui

from helpers.viewer import SHAPES, display, open_viewer, view_pixels, xin  # noqa: F401 (fixtures)
from viewer.app.browser import FileBrowser, Folder, crumbs
from viewer.app.panel import colour_bar, picture_label, recent_files
from viewer.app.recent import RecentFiles, distinct_names
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.resources import asset_path

SHAPE_A, SHAPE_B = SHAPES / "catmark_cube_creases0.obj", SHAPES / "catmark_torus_creases0.obj"




def steps(viewer, n=3):
    for _ in range(n):
        viewer.step()


def drain(viewer, limit=600):
    """Draw frames until glfw has passed on the X events sent and ImGui has taken all of them (it
    takes a press and a release that came between two frames over two)."""
    queue = imgui.get_current_context().input_events_queue
    empty = 0
    for _ in range(limit):
        viewer.step()
        empty = empty + 1 if queue.size() == 0 else 0
        if empty >= 2:
            break
    viewer.step()


def centre(rect):
    return ((rect[0] + rect[2]) / 2, (rect[1] + rect[3]) / 2)


def focus(viewer, xin):
    """The window has the keyboard; the pointer is in it."""
    glfw.focus_window(viewer.window)
    wx, wy = glfw.get_window_pos(viewer.window)
    xin.move(wx + 2, wy + 2)
    drain(viewer)


def click(viewer, xin, rect, double=False):
    """A left click (two: a double click) at the middle of ``rect`` (window units), then frames until
    ImGui has taken it, and two more (a window that a click opens is laid out hidden in its first
    frame, in its place from the next one on)."""
    wx, wy = glfw.get_window_pos(viewer.window)
    cx, cy = centre(rect)
    xin.move(wx + cx, wy + cy)
    drain(viewer)                       # ImGui sees what is hovered
    for _ in range(2 if double else 1):
        xin.click(wx + cx, wy + cy)
    drain(viewer)
    steps(viewer, 2)


def key(viewer, xin, name, modifier=None):
    if modifier is None:
        xin.key(name)
    else:
        xin.chord(modifier, name)
    drain(viewer)


def retype(viewer, xin, new):
    """Replace the text of the active field by ``new`` (Ctrl+A, the characters)."""
    xin.chord("Control_L", "a")
    xin.type(new)
    drain(viewer)


def settled(viewer):
    """Draw until the panel's layout is final (rows appear after the first plan is drawn)."""
    viewer.wait_until_shown()
    steps(viewer, 4)


def bands(mask: np.ndarray) -> int:
    """Separate runs of rows holding a pixel of ``mask``: lines of text."""
    rows = mask.any(axis=1).astype(int)
    return int((np.diff(np.concatenate([[0], rows])) == 1).sum())


# ----------------------------------------------------------------------------- label and colour bar

def heat_row(region: np.ndarray):
    """(row, first blue column, last red column) of a row of a colour bar (blue to red) in ``region``, or None."""
    img = region.astype(int)
    blue = (img[..., 2] > img[..., 0] + 120) & (img[..., 2] > 150)
    red = (img[..., 0] > img[..., 2] + 120) & (img[..., 0] > 150)
    for row in range(img.shape[0]):
        b, r = np.nonzero(blue[row])[0], np.nonzero(red[row])[0]
        if len(b) >= 3 and len(r) >= 3 and b.min() < r.max() - 60:
            return row, int(b.min()), int(r.max())
    return None


def test_the_single_view_labels_its_picture_and_its_weights_and_difference_modes_have_a_colour_bar(open_viewer,
                                                                                                    xin):
    options = Options(level=2, weights_level=2, mode="weights")
    viewer = open_viewer(asset_path("icosahedron_creases.obj"), options, size=(900, 520))
    state = viewer.state
    focus(viewer, xin)
    settled(viewer)
    assert picture_label(state) == "weights, blended normals N_B, variant B, level 2, W 2"
    assert colour_bar(state, "left") == ("blend weight b", "0", "1")
    view = view_pixels(viewer)
    h, w = view.shape[:2]
    # the label: a dark box with white text in the top left corner of the view
    corner = view[4:34, 4:300].astype(int)
    assert (corner.max(axis=2) < 130).mean() > 0.3 and (corner.min(axis=2) > 200).sum() > 100
    # the colour bar at the bottom right: blue at its left end, red at its right end
    found = heat_row(view[h - 60:, w - 330:])
    assert found is not None and found[2] - found[1] > 120
    # M (the next mode): normals have no bar, the label says so; once more: difference has one
    key(viewer, xin, "m")
    assert state.options["left"].mode == "normals"
    assert picture_label(state).startswith("normals, ") and colour_bar(state, "left") is None
    assert heat_row(view_pixels(viewer)[h - 60:, w - 330:]) is None
    key(viewer, xin, "m")
    assert state.options["left"].mode == "difference"
    assert colour_bar(state, "left") == ("angle N_B to N_L", "0", "10 deg")
    assert heat_row(view_pixels(viewer)[h - 60:, w - 330:]) is not None
    # S and W are named where they are not the defaults; N: the next normal field
    state.set_options("left", shading_level=2)
    key(viewer, xin, "n")
    assert picture_label(state) == f"difference, {'limit normals N_L'}, variant B, level 2, S 2, W 2"
    # split view: each half its label of what differs and, in the weights mode, its own bar
    state.set_both(mode="weights")
    key(viewer, xin, "v")
    viewer.wait_until_shown()
    steps(viewer)
    image = viewer.pixels()
    for half, (rx, ry, rw, rh) in state.half_rects():
        region = image[int(ry + rh) - 60:int(ry + rh), int(rx):int(rx + rw)]
        assert heat_row(region) is not None, half


# ----------------------------------------------------------------------------- messages

ERROR_RED = lambda img: (img[..., 0] > 170) & (img[..., 1] < 140) & (img[..., 0] - img[..., 1] > 70)


def test_errors_name_the_file_once_and_wrap_in_the_panel_and_over_the_view(open_viewer, xin, tmp_path):
    model = tmp_path / "model.obj"
    shutil.copy(SHAPE_A, model)
    viewer = open_viewer(model, size=(800, 600))
    state = viewer.state
    mesh = state.mesh
    folder = tmp_path / "a folder with a rather long name to make the message longer than the panel"
    folder.mkdir()
    bad = folder / "broken.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")
    focus(viewer, xin)
    settled(viewer)
    click(viewer, xin, viewer.panel.item_rects["path"])        # the Open field: the path typed, Open clicked
    retype(viewer, xin, str(bad))
    click(viewer, xin, viewer.panel.item_rects["open"])
    while state.loading:
        viewer.step()
    steps(viewer)
    assert state.error.count(str(bad)) == 1 and state.error.startswith(f"cannot open {bad}:4: ")
    assert "\n" not in state.error and state.mesh is mesh and state.path == str(model)
    assert viewer.panel.open_path == str(bad)              # the typed path stays, to be corrected
    # the error wraps in the panel: several lines of red text, within the panel
    panel = viewer.pixels()[:, :int(state.view_rect[0])].astype(int)
    red = ERROR_RED(panel)
    assert bands(red) >= 2 and np.nonzero(red.any(axis=0))[0].max() < panel.shape[1] - 8
    # a missing file and a USD file that is no USD: the path once too
    missing = folder / "missing.usda"
    state.open(str(missing))
    while state.loading:
        viewer.step()
    assert state.error == f"cannot open {missing}: no such file"
    pytest.importorskip("pxr", reason="usd-core is not installed")
    usd = folder / "bad.usda"
    usd.write_text("#usda 1.0\n(((\n")
    state.open(str(usd))
    while state.loading:
        viewer.step()
    steps(viewer)
    assert state.error.count("bad.usda") == 1 and "line 2" in state.error and state.mesh is mesh
    # P hides the panel: the error is shown over the view, wrapped to its width
    key(viewer, xin, "p")
    assert not state.view.show_panel
    view = view_pixels(viewer).astype(int)
    red = ERROR_RED(view)
    assert bands(red) >= 2 and np.nonzero(red.any(axis=0))[0].max() < view.shape[1] - 6


# ----------------------------------------------------------------------------- the Open field, recent files

def test_the_open_field_follows_the_document_and_recent_files_show_enough_of_their_path(open_viewer, xin,
                                                                                         tmp_path):
    first, second = tmp_path / "a" / "model.obj", tmp_path / "b" / "model.obj"
    for path, shape in ((first, SHAPE_A), (second, SHAPE_B)):
        path.parent.mkdir()
        shutil.copy(shape, path)
    viewer = open_viewer(first, size=(800, 600))
    state, panel = viewer.state, viewer.panel
    assert panel.open_path == str(first)
    focus(viewer, xin)
    viewer.drop([str(second)])                                 # dropped on the window (glfw's drop callback)
    viewer.wait_until_shown()
    steps(viewer)
    assert state.path == str(second) and panel.open_path == str(second)
    assert recent_files(state) == [(str(first.resolve()), "a/model.obj")]
    click(viewer, xin, panel.item_rects["recent"])             # open the list
    assert f"recent:{first.resolve()}" in panel.item_rects
    click(viewer, xin, panel.item_rects[f"recent:{first.resolve()}"])
    viewer.wait_until_shown()
    steps(viewer)
    assert state.path == str(first.resolve()) and panel.open_path == str(first.resolve())
    assert state.mesh.num_vertices == read_obj(SHAPE_A).num_vertices
    assert recent_files(state) == [(str(second.resolve()), "b/model.obj")]
    # save as (Ctrl+Shift+S; another name typed, Enter): the field shows the new file
    key(viewer, xin, "S", "Control_L")                          # Ctrl+Shift+S
    assert state.save_as_path == str(first.resolve())
    target = tmp_path / "b" / "copy.obj"
    retype(viewer, xin, str(target))
    assert state.save_as_path == str(target)
    key(viewer, xin, "Return")
    assert target.is_file() and state.path == str(target) and panel.open_path == str(target)
    assert glfw.get_window_title(viewer.window) == "semisharp - copy.obj"


def test_recent_names_are_the_shortest_tails_that_tell_the_paths_apart():
    assert distinct_names(["/x/a/model.obj", "/x/b/model.obj", "/y/c.obj"]) == ["a/model.obj", "b/model.obj", "c.obj"]
    assert distinct_names(["/p/a/m.obj", "/q/a/m.obj", "/q/b/m.obj"]) == ["p/a/m.obj", "q/a/m.obj", "b/m.obj"]
    assert distinct_names(["/m.obj", "/a/m.obj"]) == ["/m.obj", "a/m.obj"]
    assert distinct_names(["/a/m.obj", "/a/m.obj"]) == ["m.obj", "m.obj"]
    assert distinct_names([]) == []


def test_recent_files_leave_out_the_model_and_tell_it_apart_from_the_others(tmp_path):
    class State:
        path = str(tmp_path / "a" / "m.obj")
        recent = RecentFiles(None)
    state = State()
    for p in (tmp_path / "b" / "m.obj", tmp_path / "c.obj", tmp_path / "a" / "m.obj"):
        state.recent.add(str(p))
    assert recent_files(state) == [(str(tmp_path / "c.obj"), "c.obj"), (str(tmp_path / "b" / "m.obj"), "b/m.obj")]


# ----------------------------------------------------------------------------- pop-ups

def test_combo_popups_are_opaque(open_viewer, xin, tmp_path):
    model = tmp_path / "model.obj"
    shutil.copy(SHAPE_A, model)
    viewer = open_viewer(model, Options(scheme="catmark"), size=(800, 800))
    focus(viewer, xin)
    settled(viewer)
    before = viewer.pixels()
    click(viewer, xin, viewer.panel.item_rects["field:scheme"])   # the Scheme combo, over the Level slider
    popup = imgui.internal.find_window_by_name("##Combo_00")
    assert popup is not None and popup.active
    assert imgui.get_style().color_(imgui.Col_.popup_bg).w == 1.0
    assert popup.draw_list.vtx_buffer[0].col >> 24 == 0xFF         # its background, as drawn
    x0, y0 = int(popup.pos.x) + 2, int(popup.pos.y) + 2
    x1, y1 = int(popup.pos.x + popup.size.x) - 2, int(popup.pos.y + popup.size.y) - 2
    shown, under = (img[y0:y1, x0:x1].astype(int) for img in (viewer.pixels(), before))
    tint, under_tint = shown[..., 2] - shown[..., 0], under[..., 2] - under[..., 0]
    selected = (tint > 30).mean(axis=1) > 0.8                # the row of the chosen item (blue)
    assert 0 < selected.sum() < len(selected) / 2
    assert (under_tint[~selected] > 100).sum() > 50           # blue widgets lie under the rest ...
    assert np.abs(tint[~selected]).max() <= 1                 # ... and none of them shows through
    # a click on an item chooses it and closes the list
    item = (popup.pos.x + popup.size.x / 2, popup.pos.y + popup.size.y - 12)
    click(viewer, xin, (*item, *item))
    assert viewer.state.options["left"].scheme == "loop"
    assert imgui.get_current_context().open_popup_stack.size() == 0


# ----------------------------------------------------------------------------- the file browser

def test_the_file_browser_opens_a_model_with_clicks(open_viewer, xin, tmp_path):
    home = tmp_path / "home"
    models = home / "models"
    (models / "sub").mkdir(parents=True)
    shutil.copy(SHAPE_A, models / "a.obj")
    shutil.copy(SHAPE_B, models / "b.obj")
    (models / "notes.txt").write_text("not a mesh\n")
    (models / ".a.obj.recovery").write_text("v 0 0 0\n")
    (models / "broken.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    model = home / "start.obj"
    shutil.copy(SHAPE_A, model)
    viewer = open_viewer(model, size=(1000, 640))
    state, panel, browser = viewer.state, viewer.panel, viewer.panel.browser
    io = imgui.get_io()                   # a software rasteriser draws frames slower than a hand clicks
    io.mouse_double_click_time, io.mouse_single_click_delay = 2.0, 2.5
    focus(viewer, xin)
    settled(viewer)
    click(viewer, xin, panel.item_rects["browse"])
    assert browser.mode == "open" and browser.folder.path == home and browser.name == "start.obj"
    assert imgui.is_popup_open("###browser", imgui.PopupFlags_.any_popup_id)
    assert {"entry:models", "entry:start.obj", "entry:..", "confirm", "cancel"} <= set(browser.rects)
    click(viewer, xin, browser.rects["entry:models"])               # one click enters a folder
    assert browser.folder.path == models
    assert browser.folder.entries[0].name == "sub" and browser.folder.files == ["a.obj", "b.obj", "broken.obj"]
    assert "entry:notes.txt" not in browser.rects and "entry:.a.obj.recovery" not in browser.rects
    click(viewer, xin, browser.rects["entry:sub"])
    click(viewer, xin, browser.rects["entry:.."])                   # and back
    assert browser.folder.path == models
    # a broken file, chosen with a click and Open: the model stays, the error names it once
    mesh = state.mesh
    click(viewer, xin, browser.rects["entry:broken.obj"])
    assert browser.name == "broken.obj"
    click(viewer, xin, browser.rects["confirm"])
    assert browser.mode is None
    while state.loading:
        viewer.step()
    steps(viewer)
    assert state.mesh is mesh and state.error.count("broken.obj") == 1 and state.path == str(model)
    # again: the browser starts where it was; a double click opens b.obj
    click(viewer, xin, panel.item_rects["browse"])
    assert browser.folder.path == models
    click(viewer, xin, browser.rects["entry:b.obj"], double=True)
    assert browser.mode is None
    viewer.wait_until_shown()
    steps(viewer)
    assert state.error is None and state.path == str(models / "b.obj")
    assert state.mesh.num_vertices == read_obj(SHAPE_B).num_vertices
    assert panel.open_path == str(models / "b.obj")
    assert not imgui.is_popup_open("###browser", imgui.PopupFlags_.any_popup_id)
    # breadcrumbs go up; Cancel closes without opening anything
    click(viewer, xin, panel.item_rects["browse"])
    click(viewer, xin, browser.rects[f"crumb:{tmp_path}"])
    assert browser.folder.path == tmp_path and "home" in browser.folder.folders
    click(viewer, xin, browser.rects["cancel"])
    assert browser.mode is None and state.path == str(models / "b.obj") and not state.loading


def test_the_file_browser_saves_as_a_name_typed_in_a_folder_chosen(open_viewer, xin, tmp_path):
    model = tmp_path / "model.obj"
    shutil.copy(SHAPE_A, model)
    (tmp_path / "out").mkdir()
    viewer = open_viewer(model, size=(1000, 640))
    state, panel, browser = viewer.state, viewer.panel, viewer.panel.browser
    focus(viewer, xin)
    settled(viewer)
    click(viewer, xin, panel.item_rects["save-as"])
    assert state.save_as_path == str(model)
    click(viewer, xin, panel.item_rects["browse-save"])             # Browse... in the save-as dialog
    assert browser.mode == "save" and browser.folder.path == tmp_path and browser.name == "model.obj"
    click(viewer, xin, browser.rects["entry:out"])
    click(viewer, xin, browser.rects["name"])                       # another name typed
    retype(viewer, xin, "saved.obj")
    assert browser.name == "saved.obj"
    click(viewer, xin, browser.rects["confirm"])
    target = tmp_path / "out" / "saved.obj"
    assert target.is_file() and read_obj(target).num_vertices == state.mesh.num_vertices
    assert browser.mode is None and state.save_as_path is None
    assert state.path == str(target) and panel.open_path == str(target)
    steps(viewer)
    assert not imgui.is_popup_open("###saveas", imgui.PopupFlags_.any_popup_id)


def test_the_browsers_folder_listing_and_choices(tmp_path):
    (tmp_path / "Zeta").mkdir()
    (tmp_path / "alpha").mkdir()
    (tmp_path / ".hidden").mkdir()
    for name in ("b.OBJ", "a.usda", "c.usdz", "x.txt", ".y.obj", "m.usdc"):
        (tmp_path / name).write_text("")
    listing = Folder(tmp_path)
    assert listing.folders == ["alpha", "Zeta"] and listing.files == ["a.usda", "b.OBJ", "c.usdz", "m.usdc"]
    assert Folder(tmp_path, (".obj",)).files == ["b.OBJ"]
    assert crumbs(tmp_path)[0][1] == Path(tmp_path.anchor) and crumbs(tmp_path)[-1] == (tmp_path.name, tmp_path)
    browser = FileBrowser()
    browser.start("open", tmp_path / "nowhere")               # a folder that is not: the current one, and why
    assert browser.folder.path == Path.cwd() and "nowhere" in browser.error
    browser.start("open", tmp_path)
    assert browser.confirm() is None and browser.error == "no file chosen"
    browser.name = "alpha"                                    # a folder named is entered
    assert browser.confirm() is None and browser.folder.path == tmp_path / "alpha"
    browser.go(tmp_path)
    browser.name = "b.OBJ"
    assert browser.confirm() == ("open", tmp_path / "b.OBJ")
    browser.name = "gone.obj"
    assert browser.confirm() is None and "no such file" in browser.error
    browser.start("save", tmp_path, "new.obj")
    assert browser.confirm() == ("save", tmp_path / "new.obj")
    assert "m.usdc" in browser.folder.files and "c.usdz" not in browser.folder.files   # .usdz cannot be written
