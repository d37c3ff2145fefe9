"""viewer/app editing without a window: the edit history, picking on the cage, the recovery
journal and saving, the edit path of the plans, the input handlers' edit keys.

The window itself (clicks on the drawn cage, pixels, prompts, a killed viewer) is tested in
tests/test_viewer_editing.py.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import glfw
import numpy as np
import pytest

from helpers.meshes import flat_grid
from helpers.viewer import Gate, ManualClock, make_read_only, make_writable, wait
from viewer.app.edits import EditedMesh, History, clamp_sharpness
from viewer.app.input import Input
from viewer.app.journal import (Journal, find_recovery, recovery_paths, save_document, uses_face_sharpness)
from viewer.app.picking import CageTopology, View, pick
from viewer.app.recent import RecentFiles
from viewer.app.state import ViewerState
from viewer.app.worker import Worker
from viewer.gpu.camera import OrbitCamera
from viewer.mesh.mesh import Mesh
from viewer.mesh.obj import format_obj, read_obj
from viewer.options import Options
from viewer.resources import asset_path
from viewer.subdiv.cage import control_cage

SHAPES = Path(__file__).resolve().parent / "data" / "opensubdiv-shapes"


def edited(mesh: Mesh) -> EditedMesh:
    cage = control_cage(mesh)
    return EditedMesh(mesh, cage.edges, cage.sharpness)


# ----------------------------------------------------------------------------- edits and history

def test_the_edited_mesh_gives_back_the_mesh_it_was_made_from():
    mesh = read_obj(SHAPES / "catmark_cube_creases1.obj")
    e = edited(mesh)
    again = e.mesh()
    assert again.crease_edges.tolist() == mesh.crease_edges.tolist()
    assert again.crease_sharpness.tobytes() == mesh.crease_sharpness.tobytes()
    assert format_obj(again) == format_obj(mesh)
    # values are float32 as in the file, clamped to [0, 10]
    assert clamp_sharpness(0.1) == np.float32(0.1) and clamp_sharpness(12.0) == 10.0
    assert clamp_sharpness(float("inf")) == 10.0 and clamp_sharpness(-1.0) == 0.0


def test_history_steps_gestures_undo_redo_and_dirty():
    mesh = flat_grid(3)
    h = History(edited(mesh))
    assert not h.dirty and h.change("s 2", "crease", [1, 2], 2.0)
    assert h.edited.arrays["crease"][[1, 2]].tolist() == [2.0, 2.0] and h.dirty
    # a slider drag: many changes, one step, the last value wins
    for v in (0.5, 1.25, 3.0, 7.5):
        assert h.change(f"s {v}", "crease", [4], v, gesture="drag")
    h.end_gesture()
    assert len(h.steps) == 2 and h.steps[1].label == "s 7.5" and h.edited.arrays["crease"][4] == 7.5
    assert h.steps[1].changes[0].before.tolist() == [0.0]
    # the same gesture key after the gesture ended starts a new step
    assert h.change("s 1", "crease", [4], 1.0, gesture="drag")
    assert len(h.steps) == 3
    h.end_gesture()
    # a no-op change makes no step; a gesture that ends where it began leaves none
    assert not h.change("same", "crease", [4], 1.0)
    h.change("m", "move", [0], [[5.0, 5.0, 5.0]], gesture="g")
    h.change("m", "move", [0], [[0.0, 0.0, 0.0]], gesture="g")
    h.end_gesture()
    assert len(h.steps) == 3 and h.index == 3
    h.mark_saved()
    assert not h.dirty
    assert h.undo().label == "s 1" and h.edited.arrays["crease"][4] == 7.5 and h.dirty
    assert h.undo() and h.undo() and h.undo() is None
    assert not h.edited.arrays["crease"].any()
    assert h.goto(3) == {"crease"} and not h.dirty and h.edited.arrays["crease"][4] == 1.0
    h.goto(1)
    h.change("hole", "hole", [0], True)          # drops the steps after: the saved state is gone
    assert len(h.steps) == 2 and h.saved == -1 and h.dirty
    m = h.edited.mesh()
    assert m.holes.tolist() == [0] and m.crease_sharpness.dtype == np.float32


# ----------------------------------------------------------------------------- picking

def grid_view(mesh: Mesh, orthographic: bool = False):
    """A camera looking at the grid from +z, framing it in a 400 x 400 view at x = 100."""
    cam = OrbitCamera()
    cam.set_view(0.0, 0.0)
    cam.orthographic = orthographic
    cam.frame(mesh.positions, 1.0)
    c = cam.camera(1.0)
    return View(c.view, c.projection, (100.0, 0.0, 400.0, 400.0))


def test_picking_takes_the_nearest_element_within_a_few_pixels():
    mesh = flat_grid(4)
    topo = CageTopology.of(mesh, control_cage(mesh).edges)
    for orthographic in (False, True):
        view = grid_view(mesh, orthographic)
        xy, _, _ = view.project(mesh.positions)
        e = int(np.flatnonzero((topo.edges == [6, 7]).all(axis=1))[0])   # the edge (1,1)-(2,1)
        mid = xy[topo.edges[e]].mean(0)
        assert pick("edge", mid, mesh.positions, topo, view).index == e
        assert pick("edge", mid + [0, 3], mesh.positions, topo, view).index == e
        assert pick("edge", mid + [0, 20], mesh.positions, topo, view) is None     # 20 units off: nothing
        step = xy[7] - xy[6]                                     # one grid unit on screen
        assert pick("edge", xy[6] + [0.4 * step[0], 0.0], mesh.positions, topo, view).index == e
        assert pick("edge", xy[6] + [0.0, 0.02 * step[0]], mesh.positions, topo, view).index != e   # (1,1)-(1,2)
        assert pick("vertex", xy[12] + [2, -2], mesh.positions, topo, view).index == 12
        assert pick("vertex", (xy[12] + xy[13]) / 2, mesh.positions, topo, view) is None   # no vertex near
        face = pick("face", xy[[6, 7, 12, 11]].mean(0), mesh.positions, topo, view)
        assert face.index == 5 and face.distance == 0.0
        assert pick("edge", (50.0, 50.0), mesh.positions, topo, view) is None       # outside the view
    # hidden behind the surface (its depth is far in front of the element): not picked, x-ray picks it
    view = grid_view(mesh)
    xy, depth, _ = view.project(mesh.positions)
    in_front = lambda pts: np.full(len(pts), depth.min() - 1.0)
    assert pick("vertex", xy[12], mesh.positions, topo, view, in_front) is None
    assert pick("vertex", xy[12], mesh.positions, topo, view, None).index == 12
    # the surface just in front of the cage (less than half an edge): still visible
    near = lambda pts: np.full(len(pts), depth[12] - 0.3)
    assert pick("vertex", xy[12], mesh.positions, topo, view, near).index == 12
    nothing = lambda pts: np.full(len(pts), np.inf)
    assert pick("edge", xy[[6, 7]].mean(0), mesh.positions, topo, view, nothing).index == e


def test_edge_loops_run_through_valence_4_vertices_and_selections_convert():
    mesh = flat_grid(4)
    topo = CageTopology.of(mesh, control_cage(mesh).edges)
    e = int(np.flatnonzero((topo.edges == [6, 7]).all(axis=1))[0])
    loop = topo.edge_loop(e)
    # the row y = 1 from x = 0 to x = 4: four edges, stopping at the boundary
    ends = mesh.positions[topo.edges[loop]]
    assert len(loop) == 4 and np.all(ends[:, :, 1] == 1.0)
    torus = read_obj(SHAPES / "catmark_torus.obj")         # all valence 4: loops close
    t = CageTopology.of(torus, control_cage(torus).edges)
    ring = t.edge_loop(0)
    verts, counts = np.unique(t.edges[ring].ravel(), return_counts=True)
    assert len(ring) > 2 and np.all(counts == 2)
    cube = read_obj(SHAPES / "catmark_cube.obj")           # valence 3 everywhere: just the edge
    c = CageTopology.of(cube, control_cage(cube).edges)
    assert c.edge_loop(3).tolist() == [3]
    # conversions: edge -> its vertices -> the edges between them; face -> its sides
    assert topo.convert([e], "edge", "vertex").tolist() == [6, 7]
    assert topo.convert([6, 7], "vertex", "edge").tolist() == [e]
    assert len(topo.convert([5], "face", "edge")) == 4
    assert topo.convert(topo.convert([5], "face", "vertex"), "vertex", "face").tolist() == [5]


# ----------------------------------------------------------------------------- journal and saving

def test_the_journal_writes_beside_the_model_or_in_the_cache_and_is_found_when_newer(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    folder = tmp_path / "models"
    folder.mkdir()
    model = folder / "cube.obj"
    model.write_text((SHAPES / "catmark_cube.obj").read_text())
    mesh = read_obj(model)
    edited_mesh = dataclasses.replace(mesh, crease_edges=np.array([[0, 1]]), crease_sharpness=np.float32([2.7]))
    j = Journal(model)
    assert find_recovery(model) is None
    j.write(edited_mesh)
    assert j.wait() and j.path == folder / ".cube.obj.recovery"
    assert find_recovery(model) == j.path
    back = read_obj(j.path)
    assert back.crease_sharpness.tobytes() == np.float32([2.7]).tobytes()
    # an older recovery file than the model is not offered
    os.utime(j.path, ns=(model.stat().st_mtime_ns - 10**9,) * 2)
    assert find_recovery(model) is None
    j.remove()
    assert not j.path and not (folder / ".cube.obj.recovery").exists()
    # a read-only folder: the user's cache
    make_read_only(folder)
    try:
        j = Journal(model)
        j.write(edited_mesh)
        assert j.wait() and j.error is None
        assert j.path == recovery_paths(model)[1] and j.path.parent == tmp_path / "cache" / "semisharp" / "recovery"
        assert find_recovery(model) == j.path
        j.remove()
        assert find_recovery(model) is None
    finally:
        make_writable(folder)


def test_saving_rewrites_the_sharp_sidecar_and_moves_a_foreign_one_aside(tmp_path):
    model = tmp_path / "shape.obj"
    original = (SHAPES / "catmark_cube.obj").read_bytes()
    model.write_bytes(original)
    sidecar = tmp_path / "shape.sharp"
    sidecar.write_text("# the top face\nfs 5 5 5 5\n")
    assert uses_face_sharpness(model)
    mesh = read_obj(model)
    assert len(mesh.crease_edges) == 4
    lowered = dataclasses.replace(mesh, crease_sharpness=np.float32([1.5, 1.5, 1.5, 0.25]))
    notes = save_document(lowered, model)
    assert notes == ["sharpness written to shape.sharp"]
    assert model.read_bytes() == original               # nothing the OBJ holds changed: untouched
    assert sidecar.read_text().startswith("# the top face\nfs ") and sidecar.read_text().count("\n") == 2
    back = read_obj(model)
    assert back.crease_sharpness.tobytes() == lowered.crease_sharpness.tobytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shape.obj", "shape.sharp"]   # no temporary left
    # a mesh that was not read from the file: the extended OBJ, and a sidecar beside it (which would
    # add its values on reading) is moved aside
    notes = save_document(dataclasses.replace(lowered, layout=None), model)
    assert "shape.sharp renamed shape.sharp.bak" in notes[0]
    assert read_obj(model).crease_sharpness.tobytes() == lowered.crease_sharpness.tobytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shape.obj", "shape.sharp.bak"]
    inline = tmp_path / "inline.obj"
    inline.write_text((SHAPES / "catmark_cube.obj").read_text() + "fs 1 1 1 1\n")
    assert uses_face_sharpness(inline) and not uses_face_sharpness(SHAPES / "catmark_cube.obj")


# ----------------------------------------------------------------------------- the state's edit path

def plans_equal(a, b) -> list:
    """Names of the plan fields that differ (tables compared entry by entry)."""
    differ = []
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.compare and not _same(x, y):
            differ.append(f.name)
    return differ


def _same(x, y) -> bool:
    if isinstance(x, list):
        return len(x) == len(y) and all(_same(p, q) for p, q in zip(x, y))
    if dataclasses.is_dataclass(x):        # (not what they leave out of comparisons: a table's serial)
        return all(_same(getattr(x, f.name), getattr(y, f.name)) for f in dataclasses.fields(x) if f.compare)
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        return np.asarray(x).shape == np.asarray(y).shape and np.array_equal(x, y)
    return x == y


@pytest.mark.parametrize("name", ["catmark_cube_creases1.obj", "catmark_dart_edgeonly.obj", "catmark_cube_corner2.obj",
                                  "catmark_hole_test1.obj", "catmark_tent.obj"])
def test_plans_after_random_single_edits_equal_a_full_rebuild(name, tmp_path):
    """The viewer's edit path (one PlanBuilder keeping the topology, each edit one EditedMesh change)
    gives the plan a fresh build_plan gives for the edited mesh, table by table."""
    from viewer.shading.build import PlanBuilder, build_plan
    from viewer.shading.local import canonical_plan
    mesh = read_obj(SHAPES / name)
    e = edited(mesh)
    h = History(e)
    builder = PlanBuilder()
    options = Options(level=2)
    rng = np.random.default_rng(abs(hash(name)) % 2**32)
    builder.build(e.mesh(), options)
    for _ in range(6):
        kind = rng.choice(["crease", "crease", "vertex", "hole"])
        if kind == "crease":
            h.change("c", "crease", [rng.integers(len(e.edges))], rng.choice([0.0, 0.5, 1.7, 3.0, 10.0]))
        elif kind == "vertex":
            h.change("v", "vertex", [rng.integers(mesh.num_vertices)], rng.choice([0.0, 1.0, 2.5, 10.0]))
        elif mesh.num_faces > 2:
            face = int(rng.integers(mesh.num_faces))
            h.change("h", "hole", [face], not e.arrays["hole"][face])
        m = e.mesh()
        # a local rebuild numbers new sector slots after the others: compare as a full build numbers them
        plan = builder.build(m, options)
        slots = builder.state.slot_states if builder.state is not None else None
        assert plans_equal(canonical_plan(plan, slots), canonical_plan(build_plan(m, options))) == []


@pytest.fixture
def state(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    model = tmp_path / "torus.obj"
    model.write_text((SHAPES / "catmark_torus.obj").read_text())
    worker = Worker()
    s = ViewerState(read_obj(model), str(model), Options(level=1), worker=worker,
                    recent=RecentFiles(tmp_path / "recent.txt"), clock=ManualClock())
    wait(s)
    yield s
    s._edits_discarded = True
    s.close()
    worker.close()


def test_edit_keys_and_undo_through_the_input_handlers(state):
    inp = Input(state)
    plan = state.shown["left"].plan
    inp.on_key(glfw.KEY_3, glfw.PRESS)                 # nothing selected: 3 is the right view
    assert not state.dirty and state.history.index == 0
    np.testing.assert_allclose(state.camera.axes()[2], [1, 0, 0], atol=1e-12)
    state.selection = np.array([0, 5])
    inp.on_key(glfw.KEY_3, glfw.PRESS)
    assert state.selection_values().tolist() == [3.0, 3.0] and state.dirty
    assert state.building() == ["left"]
    wait(state)
    three = state.shown["left"].plan
    assert three is not plan and state.shown["left"].edit
    inp.on_key(glfw.KEY_EQUAL, glfw.PRESS)
    inp.on_key(glfw.KEY_KP_ADD, glfw.REPEAT)
    assert state.selection_values().tolist() == [4.0, 4.0]
    inp.on_key(glfw.KEY_MINUS, glfw.PRESS)
    inp.on_key(glfw.KEY_I, glfw.PRESS)
    assert state.selection_values().tolist() == [10.0, 10.0]
    assert [s.label for s in state.history.steps] == [
        "sharpness 3 on 2 edges", "sharpness +0.5 on 2 edges", "sharpness +0.5 on 2 edges",
        "sharpness -0.5 on 2 edges", "sharpness inf on 2 edges"]
    wait(state)
    assert state.shown["left"].plan is not three
    for _ in range(4):
        inp.on_key(glfw.KEY_Z, glfw.PRESS, glfw.MOD_CONTROL)
    assert state.selection_values().tolist() == [3.0, 3.0] and state.history.index == 1
    # back at the content of step 1: the same generation, the plan from the cache at once
    assert not state.building() and state.shown["left"].plan is three and state.shown["left"].cached
    inp.on_key(glfw.KEY_Y, glfw.PRESS, glfw.MOD_CONTROL)
    inp.on_key(glfw.KEY_Z, glfw.PRESS, glfw.MOD_CONTROL | glfw.MOD_SHIFT)
    assert state.history.index == 3
    # Tab: the cage first, then the modes; the selection carries over
    inp.on_key(glfw.KEY_TAB, glfw.PRESS)
    assert state.view.cage and state.selection_mode == "edge"
    inp.on_key(glfw.KEY_TAB, glfw.PRESS)
    ends = np.unique(state.topology.edges[[0, 5]])
    assert state.selection_mode == "vertex" and state.selection.tolist() == ends.tolist()
    inp.on_key(glfw.KEY_2, glfw.PRESS)
    assert state.selection_values().tolist() == [2.0] * len(ends) and state.mesh.sharp_corner_count == len(ends)
    inp.on_key(glfw.KEY_TAB, glfw.PRESS)
    assert state.selection_mode == "face"
    inp.on_key(glfw.KEY_A, glfw.PRESS, glfw.MOD_CONTROL)
    assert len(state.selection) == state.mesh.num_faces
    state.selection = np.array([0, 1])
    inp.on_key(glfw.KEY_H, glfw.PRESS)
    assert state.mesh.holes.tolist() == [0, 1]
    inp.on_key(glfw.KEY_H, glfw.PRESS)
    assert state.mesh.holes.tolist() == []
    inp.on_key(glfw.KEY_ESCAPE, glfw.PRESS)
    assert len(state.selection) == 0
    # the journal is due within a second of the last change
    wait_s = state.journal_wait()
    assert wait_s is not None and wait_s <= 1.0
    state.clock.advance(1.0)
    state.tick()
    assert state.journal.wait() and state.journal.path is not None and state.journal.path.is_file()
    # opening another file with unsaved edits asks first; cancel keeps everything
    state.open(str(SHAPES / "catmark_cube.obj"))
    assert state.prompt.kind == "unsaved" and not state.loading
    inp.on_key(glfw.KEY_ESCAPE, glfw.PRESS)
    assert state.prompt is None and state.dirty and not state.loading
    # Ctrl+S saves into the model's file; the journal goes
    journal = state.journal.path
    inp.on_key(glfw.KEY_S, glfw.PRESS, glfw.MOD_CONTROL)
    assert not state.dirty and state.message.startswith("saved torus.obj") and not journal.exists()
    back = read_obj(state.path)
    assert back.crease_sharpness.tobytes() == state.mesh.crease_sharpness.tobytes()
    assert back.vertex_sharpness.tobytes() == state.mesh.vertex_sharpness.tobytes()


def test_a_slider_drag_is_one_step_and_the_newest_value_wins(state):
    gate = Gate(state._builder())                 # notes what it builds; holds a build while told to
    state._plan_builder = gate
    state.selection = np.array([3])
    values = np.linspace(0.1, 6.0, 25).astype(np.float32)
    gate.hold()
    state.set_sharpness(values[0], gesture="slider")
    state.poll()
    assert gate.started.wait(60)                  # the first value is being built (and held there) ...
    for v in values[1:]:                          # ... while the slider moves on
        state.set_sharpness(v, gesture="slider")
        state.poll()
    gate.release()
    state.end_gesture()
    wait(state)
    built = gate.built
    assert len(state.history.steps) == 1 and state.selection_values().tolist() == [values[-1]]
    assert state.history.steps[0].changes[0].before.tolist() == [0.0]
    assert built == [values[0], values[-1]]      # stale values were never built: the newest superseded them
    assert state.shown["left"].generation == state.generation


def test_save_as_fs_as_input_and_opening_another_file_with_unsaved_edits(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    model = tmp_path / "faces.obj"
    model.write_text((SHAPES / "catmark_cube.obj").read_text() + "fs 2 2 2 2\n")
    worker = Worker()
    try:
        s = ViewerState(read_obj(model), str(model), Options(level=1), worker=worker,
                        recent=RecentFiles(tmp_path / "recent.txt"))
        wait(s)
        assert not s.needs_save_as() and s.save_notice() is None
        s.selection = np.array([0])
        s.set_sharpness(0.75)
        assert s.save() and s.message == "saved faces.obj"
        text = model.read_text()                                      # fs lines stay fs lines
        assert text.count("fs ") == 1 and "t crease" not in text and "0.75" in text
        s.set_sharpness(1.25)
        assert s.save() and s.message == "saved faces.obj"
        # save as: the document belongs to the new file from then on
        s.set_sharpness(4.0)
        s.open_save_as()
        assert s.save_as_path == str(model)
        target = tmp_path / "sub" / "copy"
        assert not s.save_as(str(target)) and s.error.startswith("not saved: ") and s.dirty   # no such folder
        target.parent.mkdir()
        assert s.save_as(str(target)) and s.path == str(target) + ".obj" and not s.dirty
        assert s.save_as_path is None and control_cage(read_obj(s.path)).sharpness[0] == np.float32(4.0)
        assert control_cage(read_obj(model)).sharpness[0] == np.float32(1.25)
        # opening another file with unsaved edits: discard, and the new file opens; its journal goes
        s.set_sharpness(6.0)
        s.flush_journal()
        assert s.journal.wait() and s.journal.path.is_file()
        old_journal = s.journal.path
        s.open(str(SHAPES / "catmark_torus.obj"))
        assert s.prompt.kind == "unsaved" and s.prompt.action[0] == "open"
        s.answer("discard")
        wait(s)
        assert s.path.endswith("catmark_torus.obj") and not s.dirty and not old_journal.exists()
        # a bundled model is never overwritten: Ctrl+S asks for a name in the current folder
        monkeypatch.chdir(tmp_path)
        s.open(str(asset_path("cube_creases.obj")))
        wait(s)
        s.selection = np.array([1])
        s.set_sharpness(9.0)
        assert not s.save() and s.save_as_path == str(tmp_path / "cube_creases-edited.obj")
        s._edits_discarded = True
        s.close()
    finally:
        worker.close()


def test_saving_keeps_the_files_lines_says_what_becomes_t_tags_and_undo_gives_the_original(tmp_path, monkeypatch):
    """Ctrl+S on a Blender export with fs / as lines (BOM, CRLF, vt / vn, materials, groups): only
    the edited lines change, the sharpness stays in fs / as lines, the vertex sharpness that they
    cannot hold is announced before the save and goes to a t corner tag; undoing every edit and
    saving gives the original bytes."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    model = tmp_path / "box_blender.obj"
    original = (Path(__file__).resolve().parent / "data" / "blender-export" / "box_blender.obj").read_bytes()
    model.write_bytes(original)
    worker = Worker()
    try:
        s = ViewerState(read_obj(model), str(model), Options(level=1), worker=worker,
                        recent=RecentFiles(tmp_path / "recent.txt"))
        wait(s)
        assert s.save_notice() is None
        s.set_selection_mode("vertex")
        s.selection = np.array([3])
        s.set_sharpness(2.0)
        notice = s.save_notice()
        assert notice is not None and notice.startswith("box_blender.obj keeps its sharpness in fs / as lines")
        assert "saving writes a t corner tag for 1 sharp vertex" in notice
        s.set_selection_mode("edge")
        s.selection = np.array([0])
        s.set_sharpness(1.5)
        s.move_vertices([0], [[-1.0, -1.25, -1.0]])
        wait(s)
        assert s.save() and s.message == "saved box_blender.obj" and not s.dirty
        data = model.read_bytes()
        assert data.startswith(b"\xef\xbb\xbf# Blender") and data.endswith(b"\r\nt corner 1/1/0 3 2\r\n")
        assert b"t crease" not in data and b"v -1.000000 -1.250000 -1.000000\r\n" in data
        kept = [line for line in original.splitlines(True) if not line.startswith((b"v ", b"fs ", b"as "))]
        assert [line for line in data.splitlines(True)
                if not line.startswith((b"v ", b"fs ", b"as ", b"t corner"))] == kept
        back = read_obj(model)
        assert back.crease_sharpness.tobytes() == s.mesh.crease_sharpness.tobytes()
        assert back.positions.tobytes() == s.mesh.positions.tobytes()
        # undo every edit and save: the file as it was
        while s.undo():
            pass
        assert s.dirty and s.save() and model.read_bytes() == original
        s.close()
    finally:
        worker.close()


def test_a_model_opened_from_usd_is_saved_as_usd(tmp_path, monkeypatch):
    """Saving keeps the format the model came in: a USD stage's edits go to NAME-edited.usda (a new
    file: the stage may compose more than the one mesh), written as one UsdGeomMesh."""
    pytest.importorskip("pxr")
    from viewer.mesh.io import read_mesh, write_mesh

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    stage = tmp_path / "cube.usda"
    write_mesh(read_obj(SHAPES / "catmark_cube_creases0.obj"), stage)
    before = stage.read_bytes()
    worker = Worker()
    try:
        s = ViewerState(read_mesh(stage), str(stage), Options(level=1), worker=worker,
                        recent=RecentFiles(tmp_path / "recent.txt"))
        wait(s)
        s.selection = np.array([0])
        s.set_sharpness(3.5)
        assert s.needs_save_as() and not s.save()
        assert s.save_as_path == str(tmp_path / "cube-edited.usda")
        assert s.save_as(s.save_as_path) and not s.dirty and s.path.endswith("cube-edited.usda")
        saved = read_mesh(tmp_path / "cube-edited.usda")
        assert control_cage(saved).sharpness[0] == np.float32(3.5)
        assert stage.read_bytes() == before                                  # the stage itself untouched
        s.set_sharpness(1.0)
        assert s.save_as(str(tmp_path / "other")) and s.path == str(tmp_path / "other.usda")
        assert "#usda" in (tmp_path / "other.usda").read_text()[:10]
        s._edits_discarded = True
        s.close()
    finally:
        worker.close()
