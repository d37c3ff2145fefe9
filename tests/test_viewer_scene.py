"""A USD scene in the viewer: every drawn mesh shown with its own plan, the outliner, edits of one
mesh rebuilding only its plan, one undo history across the meshes, instances refused, the edits
saved as NAME.edits.usda (the stage's own bytes untouched) and reopened, the recovery of unsaved
scene edits, and the picture of a scene in a real window (viewer/app/outline.py, state.py,
files.py, journal.py, scene.py, panel.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from helpers.viewer import ManualClock, click, display, model_mask, open_viewer, settle, view_pixels, xin  # noqa: F401

pxr = pytest.importorskip("pxr")
SHAPES = Path(__file__).resolve().parent / "data" / "opensubdiv-shapes"

from viewer.app.outline import outline, rows  # noqa: E402
from viewer.app.recent import RecentFiles  # noqa: E402
from viewer.app.state import ViewerState  # noqa: E402
from viewer.app.worker import Worker  # noqa: E402
from viewer.mesh.obj import read_obj  # noqa: E402
from viewer.mesh.scene import read_scene  # noqa: E402
from viewer.options import Options  # noqa: E402


def _mesh_prim(stage, path, mesh, translate=(0.0, 0.0, 0.0)):
    from pxr import Gf, UsdGeom, Vt
    prim = UsdGeom.Mesh.Define(stage, path)
    prim.CreatePointsAttr(Vt.Vec3fArray([Gf.Vec3f(*map(float, p)) for p in mesh.positions]))
    prim.CreateFaceVertexCountsAttr(Vt.IntArray(np.diff(mesh.face_offsets).tolist()))
    prim.CreateFaceVertexIndicesAttr(Vt.IntArray(mesh.face_indices.tolist()))
    prim.CreateSubdivisionSchemeAttr("catmullClark")
    UsdGeom.XformCommonAPI(prim).SetTranslate(Gf.Vec3d(*translate))
    return prim


def make_scene(path, instances=2):
    """A Z-up stage: /World/Geo/Cube and /World/Geo/Ball (two meshes of their own) and a
    PointInstancer /World/Crowd placing ``instances`` copies of a cube prototype."""
    from pxr import Gf, Usd, UsdGeom, Vt
    cube = read_obj(SHAPES / "catmark_cube.obj")
    ball = read_obj(SHAPES / "catmark_cube_creases0.obj")
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdGeom.Xform.Define(stage, "/World")
    UsdGeom.Xform.Define(stage, "/World/Geo")
    _mesh_prim(stage, "/World/Geo/Cube", cube, (-3.0, 0.0, 0.0))
    _mesh_prim(stage, "/World/Geo/Ball", ball, (0.0, 0.0, 0.0))
    if instances:
        inst = UsdGeom.PointInstancer.Define(stage, "/World/Crowd")
        UsdGeom.Xform.Define(stage, "/World/Crowd/Protos")
        _mesh_prim(stage, "/World/Crowd/Protos/Box", cube)
        inst.CreatePrototypesRel().SetTargets(["/World/Crowd/Protos/Box"])
        inst.CreateProtoIndicesAttr(Vt.IntArray([0] * instances))
        inst.CreatePositionsAttr(Vt.Vec3fArray([Gf.Vec3f(3.0, 3.0 * k, 0.0) for k in range(instances)]))
    stage.SetDefaultPrim(stage.GetPrimAtPath("/World"))
    stage.GetRootLayer().Save()
    return path


class Counting:
    """A plan builder that notes the mesh (its source: file and prim) of every build, with one
    PlanBuilder per mesh as the viewer's own Plans rooms have."""

    def __init__(self):
        from viewer.shading.build import PlanBuilder
        self.builders: dict = {}
        self.builds: list = []
        self._make = PlanBuilder

    def __call__(self, mesh, key):
        self.builds.append(mesh.source)
        builder = self.builders.setdefault(mesh.source, self._make())
        return builder.build(mesh, key)


def wait(state):
    for _ in range(200):
        assert state.worker.wait_idle(60)
        state.poll()
        for owner in state.plan_owners():
            for half in state.visible_halves():
                shown = owner.plans.shown[half]
                if shown is not None:
                    owner.plans.drawn(half, owner.doc.generation)
        if not state.building() and not state.worker.busy():
            return
    raise AssertionError("the scene's plans were not all shown")


@pytest.fixture
def scene_state(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    stage = make_scene(tmp_path / "town.usda")
    worker, builder = Worker(), Counting()
    state = ViewerState(read_scene(stage), str(stage), Options(level=1), worker=worker,
                        recent=RecentFiles(tmp_path / "recent.txt"), plan_builder=builder, clock=ManualClock())
    wait(state)
    yield state, stage, builder
    state._edits_discarded = True
    state.close()
    worker.close()


def test_the_outline_is_the_tree_of_the_prim_paths():
    roots = outline(["/World/Geo/Cube", "/World/Geo/Ball", "/World/Crowd/Protos/Box[0]"])
    shown = [(n.depth, n.name, n.mesh, n.meshes) for n in rows(roots)]
    assert shown == [(0, "World", None, [0, 1, 2]), (1, "Geo", None, [0, 1]), (2, "Cube", 0, [0]),
                     (2, "Ball", 1, [1]), (1, "Crowd", None, [2]), (2, "Protos", None, [2]),
                     (3, "Box[0]", 2, [2])]
    assert [n.name for n in rows(roots, open_paths={"/World"})] == ["World", "Geo", "Crowd"]


def test_a_scene_has_a_document_per_mesh_and_a_plan_per_prototype(scene_state):
    state, stage, builder = scene_state
    paths = [e.path for e in state.entries]
    assert paths == ["/World/Geo/Cube", "/World/Geo/Ball", "/World/Crowd/Protos/Box[0]",
                     "/World/Crowd/Protos/Box[1]"]
    assert state.is_scene and state.selected == 0 and state.mesh_label() == "/World/Geo/Cube"
    owners = state.plan_owners()
    assert [e.path for e in owners] == paths[:3]          # the two instances share one plan
    assert state.entries[3].plans is state.entries[2].plans
    assert len(builder.builds) == 3 and all(o.plans.shown["left"] is not None for o in owners)
    assert len({id(e.doc.history) for e in state.entries}) == 1     # one history for the scene
    assert state.options["left"].resolve_for(state.mesh).up == "z"          # the stage's up axis


def test_an_edit_of_the_second_mesh_rebuilds_only_its_plan_and_undo_crosses_meshes(scene_state):
    state, stage, builder = scene_state
    cube, ball = state.entries[0], state.entries[1]
    shown_cube = cube.plans.shown["left"]
    state.select_mesh(1)
    state.set_selection_mode("edge")
    state.select_ids([0, 1])
    before = len(builder.builds)
    assert state.set_sharpness(4.0)
    wait(state)
    assert builder.builds[before:] == [ball.doc.mesh.source]        # only the ball's plan was built
    assert cube.plans.shown["left"] is shown_cube
    assert ball.plans.shown["left"].generation == ball.doc.generation
    assert state.last_edit is not None                               # the edit latency of the ball's plan
    # an edit of the first mesh, then undo twice: each step knows its mesh
    state.select_mesh(0)
    state.select_ids([2])
    assert state.set_sharpness(2.0)
    history = state.history
    assert [s.owner for s in history.steps] == [ball.doc, cube.doc] and state.dirty
    state.select_mesh(2)
    assert state.undo() and cube.doc.edited.arrays["crease"][2] == 0
    assert ball.doc.edited.arrays["crease"][0] == np.float32(4.0)
    assert state.selected == 0                                       # undo shows the mesh it changed
    assert state.undo() and ball.doc.edited.arrays["crease"][0] == 0 and not state.dirty
    assert state.selected == 1
    wait(state)
    assert ball.plans.shown["left"].generation == ball.doc.generation
    assert state.redo() and ball.doc.edited.arrays["crease"][0] == np.float32(4.0)
    assert state.goto(2) and state.selected == 0 and cube.doc.edited.arrays["crease"][2] == np.float32(2.0)


def test_an_instance_is_not_edited_and_says_why(scene_state):
    state, _, builder = scene_state
    state.select_mesh(3)
    state.select_ids([0])
    assert not state.set_sharpness(5.0)
    assert state.error == ("/World/Crowd/Protos/Box[1] is an instance: instances share their prototype's "
                           "topology and cannot be edited one by one")
    assert not state.dirty and state.entries[3].doc.edited.arrays["crease"][0] == 0
    state.set_selection_mode("vertex")
    state.select_ids([0])
    assert not state.move_vertices([0], [[9.0, 9.0, 9.0]]) and not state.dirty


def test_the_edits_are_saved_as_a_layer_of_their_own_and_reopen(scene_state, tmp_path):
    state, stage, _ = scene_state
    original = stage.read_bytes()
    state.select_mesh(1)
    state.select_ids([0])
    state.set_sharpness(3.5)
    state.set_selection_mode("vertex")
    state.select_ids([0])
    moved = state.mesh.positions[0] + [0.0, 0.0, 0.25]
    state.move_vertices([0], [moved])
    assert not state.needs_save_as() and state.save() and not state.dirty
    layer = tmp_path / "town.edits.usda"
    assert layer.is_file() and stage.read_bytes() == original         # the stage is never written
    assert state.message.startswith("saved town.edits.usda")
    again = read_scene(layer)
    ball = next(m for m in again.meshes if m.path == "/World/Geo/Ball")
    from viewer.subdiv.cage import control_cage
    cage = control_cage(ball.mesh)
    assert cage.sharpness[0] == np.float32(3.5)
    np.testing.assert_allclose(ball.mesh.positions[0], moved, atol=1e-5)
    cube = next(m for m in again.meshes if m.path == "/World/Geo/Cube")
    assert not len(cube.mesh.crease_edges)                              # the other meshes as they were
    # save as: one flattened stage
    assert state.save_as(str(tmp_path / "flat.usda")) and stage.read_bytes() == original
    flat = read_scene(tmp_path / "flat.usda")
    assert control_cage(next(m for m in flat.meshes if m.path == "/World/Geo/Ball").mesh).sharpness[0] == 3.5
    assert not state.save_as(str(tmp_path / "flat.obj")) and "a scene is saved as" in state.error
    state.open_save_as()
    assert state.save_as_path == str(tmp_path / "flat-edited.usda")
    # a file the scene composes is never written, not even by save as
    assert not state.save_as(str(stage)) and "never written" in state.error and stage.read_bytes() == original


def test_an_unsaved_scene_edit_is_recovered_on_reopening(scene_state, tmp_path):
    state, stage, _ = scene_state
    state.select_mesh(1)
    state.select_ids([5])
    state.set_sharpness(6.0)
    state.flush_journal()
    assert state.journal.wait()
    state.files.edits_discarded = False
    state.close()                                     # as a crash would leave it: the recovery file stays
    worker = Worker()
    try:
        again = ViewerState(read_scene(stage), str(stage), Options(level=1), worker=worker,
                            recent=RecentFiles(tmp_path / "recent2.txt"), clock=ManualClock())
        assert again.prompt is not None and again.prompt.kind == "recover"
        again.answer("restore")
        ball = again.entries[1]
        assert ball.doc.edited.arrays["crease"][5] == np.float32(6.0) and again.dirty
        assert again.entries[0].doc.edited.arrays["crease"].max() == 0
        assert "restored the unsaved edits of 1 mesh" in again.message
        again._edits_discarded = True
        again.close()
    finally:
        worker.close()


# ----------------------------------------------------------------------------- the window

def _centre(rect):
    x0, y0, x1, y1 = rect
    return ((x0 + x1) / 2, (y0 + y1) / 2)




def panel_click(viewer, xin, rect):
    """A real left click at the middle of a panel item's ``rect``, then frames until ImGui took it."""
    import glfw
    from imgui_bundle import imgui
    wx, wy = glfw.get_window_pos(viewer.window)
    cx, cy = _centre(rect)
    queue = imgui.get_current_context().input_events_queue
    for action in ("move", "click"):
        getattr(xin, action)(wx + cx, wy + cy)
        empty = 0
        for _ in range(600):
            viewer.step()
            empty = empty + 1 if queue.size() == 0 else 0
            if empty >= 3:
                break
    viewer.step()
    viewer.step()


def test_the_window_draws_the_scene_and_its_outliner_shows_hides_and_selects(open_viewer, tmp_path, xin):
    import glfw
    from helpers.viewer import projected
    stage = make_scene(tmp_path / "town.usda")
    viewer = open_viewer(stage, Options(level=2), size=(960, 560))
    state, panel = viewer.state, viewer.panel
    settle(viewer)
    assert state.is_scene and len(state.entries) == 4 and state.camera.up == "z"
    assert all(viewer.scene.renderer("left", i) is not None for i in range(4))
    # one plan per prototype: the two instances' renderers draw one plan
    assert viewer.scene.parts[2]["left"].shown is viewer.scene.parts[3]["left"].shown
    picture = view_pixels(viewer)
    from viewer.gpu.png import write_png
    write_png(tmp_path / "scene.png", viewer.pixels())
    whole = model_mask(picture, state.view.background)
    # every mesh is on the picture, framed together: its centre projects inside the view, on the surface
    x, y, w, h = state.view_rect
    for entry in state.entries:
        (cx, cy), = projected(viewer, entry.doc.mesh.positions.mean(0, keepdims=True))[0]
        assert x < cx < x + w and 0 < cy < h and whole[int(cy - y), int(cx - x)]
    # the outliner: a row per prim, a box hides the crowd (both instances), a click selects the ball
    for path in ("/World", "/World/Geo", "/World/Geo/Cube", "/World/Geo/Ball", "/World/Crowd",
                 "/World/Crowd/Protos/Box[1]"):
        assert f"outliner-visible:{path}" in panel.item_rects
    crowd = np.concatenate([projected(viewer, e.doc.mesh.positions)[0] for e in state.entries[2:]])
    cx0, cy0 = np.floor(crowd.min(0) - (x, y)).astype(int)
    cx1, cy1 = np.ceil(crowd.max(0) - (x, y)).astype(int)
    assert whole[max(cy0, 0):cy1, max(cx0, 0):cx1].mean() > 0.05
    panel_click(viewer, xin, panel.item_rects["outliner-visible:/World/Crowd"])
    assert [e.visible for e in state.entries] == [True, True, False, False]
    settle(viewer)
    hidden = model_mask(view_pixels(viewer), state.view.background)
    assert hidden.sum() < whole.sum() * 0.8
    assert hidden[max(cy0, 0):cy1, max(cx0, 0):cx1].mean() < whole[max(cy0, 0):cy1, max(cx0, 0):cx1].mean() / 3
    panel_click(viewer, xin, panel.item_rects["outliner:/World/Geo/Ball"])
    assert state.selected == 1 and state.mesh_label() == "/World/Geo/Ball"
    state.set_visible(range(4), False)                  # nothing shown: nothing drawn, nothing framed
    state.request_frame()
    wx, wy = glfw.get_window_pos(viewer.window)
    xin.move(wx + x + w - 5, wy + h - 5)                # no tooltip of the outliner over the view
    settle(viewer)
    assert not model_mask(view_pixels(viewer), state.view.background)[40:].any() and state.frame_pending is None
    state.set_visible([0, 1], True)
    panel_click(viewer, xin, panel.item_rects["outliner-visible:/World/Crowd"])
    assert all(e.visible for e in state.entries)
    # picking an edge of the cube in the view selects the cube and the edge
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    settle(viewer)
    cube = state.entries[0]
    xy, _, _ = projected(viewer, cube.doc.mesh.positions)
    edges = cube.doc.topology.edges
    lengths = np.linalg.norm(xy[edges[:, 0]] - xy[edges[:, 1]], axis=1)
    hit_edge = None
    for e in np.argsort(-lengths):
        at = (xy[edges[e, 0]] + xy[edges[e, 1]]) / 2
        hit = viewer.pick(*at)
        if hit is not None and hit.mesh == 0 and hit.kind == "edge":
            hit_edge = (int(hit.index), at)
            break
    assert hit_edge is not None, "no edge of the cube can be picked"
    click(viewer, hit_edge[1])
    assert state.selected == 0 and state.selection.tolist() == [hit_edge[0]]
    # the element under the cursor on another mesh is highlighted there
    ball = state.entries[1]
    bxy, _, _ = projected(viewer, ball.doc.mesh.positions)
    bedges = ball.doc.topology.edges
    for e in np.argsort(-np.linalg.norm(bxy[bedges[:, 0]] - bxy[bedges[:, 1]], axis=1)):
        at = (bxy[bedges[e, 0]] + bxy[bedges[e, 1]]) / 2
        hit = viewer.pick(*at)
        if hit is not None and hit.mesh == 1:
            break
    assert hit is not None and hit.mesh == 1
    viewer.mouse_move(*at)
    viewer.step()
    viewer.step()
    assert state.hover is not None and state.hover.mesh == 1
    assert viewer.scene.renderer("left", 1)._highlights and state.selected == 0
    viewer.step()
    assert glfw.get_window_title(viewer.window) == "semisharp - town.usda - /World/Geo/Cube"


def test_an_edit_in_the_window_rebuilds_only_its_mesh_and_the_split_view_covers_the_scene(open_viewer, tmp_path):
    stage = make_scene(tmp_path / "town.usda", instances=1)
    viewer = open_viewer(stage, Options(level=2), size=(900, 500))
    state = viewer.state
    settle(viewer)
    shown = [e.plans.shown["left"] for e in state.entries]
    state.select_mesh(1)
    state.select_ids([0, 3])
    assert state.set_sharpness(10.0)
    settle(viewer)
    now = [e.plans.shown["left"] for e in state.entries]
    assert now[0] is shown[0] and now[2] is shown[2] and now[1] is not shown[1]
    assert viewer.scene.parts[1]["left"].shown is now[1]
    assert state.last_edit is not None and state.last_edit[0] >= 0
    # the split view and the difference heat map draw every mesh
    state.apply_preset("variants")
    settle(viewer)
    assert all(viewer.scene.renderer("right", i) is not None for i in range(len(state.entries)))
    state.toggle_difference()
    settle(viewer)
    assert state.difference_shown()
    mask = model_mask(view_pixels(viewer), state.view.background)
    assert mask.mean() > 0.03


def test_opening_a_scene_from_a_mesh_and_a_mesh_from_a_scene(open_viewer, tmp_path):
    stage = make_scene(tmp_path / "town.usda", instances=1)
    viewer = open_viewer(None, Options(level=1), size=(800, 480))
    state = viewer.state
    assert not state.is_scene and len(state.entries) == 1
    obj = state.path
    state.open(str(stage))
    settle(viewer)
    assert state.is_scene and [e.path for e in state.entries][:2] == ["/World/Geo/Cube", "/World/Geo/Ball"]
    assert len(viewer.scene.parts) == 3 and all(viewer.scene.renderer("left", i) for i in range(3))
    assert str(stage) in [str(p) for p in state.recent.paths]
    state.open(str(tmp_path / "missing.usda"))           # a failed open keeps the scene
    while state.loading:
        viewer.step()
    assert state.is_scene and "missing.usda" in state.error
    state.open(obj)
    settle(viewer)
    assert not state.is_scene and len(state.entries) == 1 and len(viewer.scene.parts) == 1
    assert viewer.scene.renderer("left") is not None


def test_closing_with_unsaved_scene_edits_saves_them_as_the_edits_layer(scene_state, tmp_path):
    state, stage, _ = scene_state
    original = stage.read_bytes()
    state.select_mesh(1)
    state.select_ids([1])
    state.set_sharpness(2.5)
    assert not state.request_close() and state.prompt.kind == "unsaved"
    state.answer("save")
    assert state.close_confirmed and not state.dirty and (tmp_path / "town.edits.usda").is_file()
    assert stage.read_bytes() == original
    # the edits layer opens as the edited scene, and its own Ctrl+S writes that layer again
    worker = Worker()
    try:
        again = ViewerState(read_scene(tmp_path / "town.edits.usda"), str(tmp_path / "town.edits.usda"),
                            Options(level=1), worker=worker, recent=RecentFiles(tmp_path / "recent2.txt"),
                            clock=ManualClock())
        ball = again.entries[1]
        assert ball.path == "/World/Geo/Ball" and ball.doc.edited.arrays["crease"][1] == np.float32(2.5)
        assert again.files.edits_target() == tmp_path / "town.edits.usda"
        again.select_mesh(0)
        again.select_ids([0])
        again.set_sharpness(1.5)
        assert again.save() and stage.read_bytes() == original
        edited = read_scene(tmp_path / "town.edits.usda")
        from viewer.subdiv.cage import control_cage
        sharp = {m.path: control_cage(m.mesh).sharpness for m in edited.meshes}
        assert sharp["/World/Geo/Cube"][0] == np.float32(1.5) and sharp["/World/Geo/Ball"][1] == np.float32(2.5)
        again.close()
    finally:
        worker.close()
