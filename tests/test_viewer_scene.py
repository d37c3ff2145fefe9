"""A USD scene in the viewer: every drawn mesh shown with its own plan, the outliner, edits of one
mesh rebuilding only its plan, one undo history across the meshes, instances refused, the edits
saved as NAME.edits.usda (the stage's own bytes untouched) and reopened, the recovery of unsaved
scene edits, and the picture of a scene in a real window (viewer/app/outline.py, state.py,
files.py, journal.py, scene.py, panel.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from helpers.viewer import ManualClock, click, display, model_mask, open_viewer, settle, view_pixels  # noqa: F401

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
    """A plan builder that counts the builds per mesh (by face count and first source)."""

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
    assert state.camera.up == "z" or state.options["left"].resolve_for(state.mesh).up == "z"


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
    assert state.undo() and cube.doc.edited.arrays["crease"][2] == 0
    assert ball.doc.edited.arrays["crease"][0] == np.float32(4.0)
    assert state.undo() and ball.doc.edited.arrays["crease"][0] == 0 and not state.dirty
    wait(state)
    assert ball.plans.shown["left"].generation == ball.doc.generation
    assert state.redo() and ball.doc.edited.arrays["crease"][0] == np.float32(4.0)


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
