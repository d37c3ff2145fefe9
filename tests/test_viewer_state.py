"""viewer/app without a window: the worker thread, the application state and the input handlers.

The state holds no GL and no ImGui, so all of this runs anywhere; the window itself is tested in
tests/test_viewer.py.
"""

from __future__ import annotations

import threading
from pathlib import Path

import glfw
import numpy as np
import pytest

from helpers.viewer import ManualClock, wait
from viewer.app.input import Input
from viewer.app.recent import RecentFiles
from viewer.app.state import JOURNAL_LATEST, JOURNAL_QUIET, MOTION_SETTLE, WAVE_PERIOD, MeshStats, ViewerState, plan_key
from viewer.app.worker import Worker
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.resources import asset_path, default_model_path

SHAPES = Path(__file__).resolve().parent / "data" / "opensubdiv-shapes"


@pytest.fixture
def worker():
    w = Worker()
    yield w
    w.close()


@pytest.fixture
def state(worker, tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    s = ViewerState(read_obj(default_model_path()), str(default_model_path()), Options(level=2),
                    worker=worker, recent=RecentFiles(tmp_path / "recent.txt"), clock=ManualClock())
    wait(s)
    return s


# ----------------------------------------------------------------------------- worker

def test_worker_runs_the_newest_job_of_a_slot_and_drops_superseded_results(worker):
    gate, started = threading.Event(), threading.Event()
    worker.submit("a", lambda: started.set() or (gate.wait(10) and "first"))
    assert started.wait(10)                          # "first" is running
    worker.submit("a", lambda: "second")             # pending ...
    worker.submit("a", lambda: "third")              # ... and replaced before it starts
    worker.submit("b", lambda: 1 / 0)
    gate.set()
    assert worker.wait_idle(10)
    done = worker.poll()
    assert [(d.slot, d.value) for d in done if d.slot == "a"] == [("a", "third")]
    (b,) = [d for d in done if d.slot == "b"]
    assert isinstance(b.error, ZeroDivisionError) and b.value is None
    worker.submit("a", lambda: "late")
    worker.cancel("a")
    assert worker.wait_idle(10) and worker.poll() == []


# ----------------------------------------------------------------------------- state

def test_options_rebuild_only_what_they_invalidate(state):
    plan = state.shown["left"].plan
    assert state.set_options("left", mode="isophotes", p=2.0, normals="limit") == "picture"
    assert state.set_options("left", averaging="spherical") == "evaluation"
    assert not state.building() and state.shown["left"].plan is plan
    assert state.set_options("left", variant="A") == "plan"
    assert state.building() == ["left"]
    wait(state)
    assert state.shown["left"].plan is not plan and state.shown["left"].key.variant == "A"
    assert state.set_options("left", crease_method="chaikin") == "refinement"
    wait(state)
    # back to an earlier table set: the plan comes from the cache, at once
    state.set_options("left", crease_method=None, variant="B")
    assert not state.building() and state.shown["left"].plan is plan and state.shown["left"].cached
    # the widgets cannot enter S > L or W > L: they are clamped
    state.set_options("left", level=4, shading_level=4, weights_level=3)
    state.set_options("left", level=1)
    assert (state.options["left"].shading_level, state.options["left"].weights_level) == (1, 1)


def test_the_state_reads_the_time_from_its_clock_only(state):
    """Motion settle, the journal's debounce, the animation and the edit latency, on a clock that
    stands still until the test advances it."""
    clock = state.clock
    state.note_motion()
    assert not state.multisample_now()
    clock.advance(MOTION_SETTLE / 2)
    assert not state.multisample_now()
    clock.advance(MOTION_SETTLE / 2)
    assert state.multisample_now()
    # the journal: JOURNAL_QUIET after the last change, never later than JOURNAL_LATEST after the first
    state.select_all()
    state.set_sharpness(1.0)
    first = clock()
    assert state.journal_wait() == pytest.approx(JOURNAL_QUIET)
    for _ in range(4):                              # changes keep coming: the latest time wins
        clock.advance(JOURNAL_LATEST / 4)
        state.nudge_sharpness(1)
        assert state.journal_wait() == pytest.approx(min(JOURNAL_QUIET, JOURNAL_LATEST - (clock() - first)))
    assert state.journal_wait() == pytest.approx(0.0)
    state.tick()
    assert state.journal_wait() is None and state.journal.wait() and state.journal.path.is_file()
    # the edit's plan reaches the screen 0.25 s (of the clock) after the last change
    wait(state)
    clock.advance(0.25)
    state.plan_drawn("left")
    assert state.last_latency == pytest.approx(0.25) and state.last_edit == (pytest.approx(0.25), False)
    # the animation: one wave period later the control points are where they were
    state.set_animate(True)
    start = state.animated_positions()
    assert not np.allclose(state.animated_positions(clock() + WAVE_PERIOD / 4), start)
    np.testing.assert_allclose(state.animated_positions(clock() + WAVE_PERIOD), start, atol=1e-9)


def test_plan_key_ignores_picture_and_evaluation_options_and_resolves_mesh_tags():
    mesh = read_obj(default_model_path())
    a = plan_key(Options(mode="weights", p=3.0, averaging="spherical", positions="level"), mesh)
    assert a == plan_key(Options(), mesh)
    assert a.crease_method == "uniform" and plan_key(Options(crease_method="uniform"), mesh) == a
    assert plan_key(Options(variant="A"), mesh) != a


def test_mesh_stats_count_extraordinary_vertices_as_the_weights_do():
    cube = MeshStats.of(read_obj(SHAPES / "catmark_cube.obj"))
    assert (cube.vertices, cube.faces, cube.extraordinary) == (8, 6, 8)
    torus = MeshStats.of(read_obj(SHAPES / "catmark_torus_creases0.obj"))
    assert torus.extraordinary == 0 and torus.crease_edges > 0
    grid = read_obj(SHAPES / "catmark_fvar_bound0.obj")      # a 4 x 4 quad grid: corners, edges, inside
    assert MeshStats.of(grid).extraordinary == 0


def test_a_failed_load_keeps_the_document(state, tmp_path):
    mesh, plan, path = state.mesh, state.shown["left"].plan, state.path
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    state.open(str(bad))
    assert state.loading
    wait(state)
    assert state.loading is None and "bad.obj" in state.error and "\n" not in state.error
    assert state.mesh is mesh and state.shown["left"].plan is plan and state.path == path
    state.open(str(SHAPES / "catmark_cube.obj"))
    wait(state)
    assert state.error is None and state.mesh.num_vertices == 8 and state.frame_pending == "home"
    assert state.shown["left"].generation == state.generation
    assert state.recent.paths[0] == str((SHAPES / "catmark_cube.obj").resolve())


def test_the_difference_is_defined_only_for_matching_vertices_and_slots(state):
    assert "split view" in state.difference_unavailable()
    state.apply_preset("variants")
    assert (state.options["left"].variant, state.options["right"].variant) == ("A", "B")
    wait(state)
    assert state.difference_unavailable() is None
    state.set_options("right", level=3)
    wait(state)
    assert "level" in state.difference_unavailable()
    state.set_options("right", level=2, crease_method="chaikin")
    wait(state)
    assert "crease method" in state.difference_unavailable()
    state.set_options("right", crease_method=None, shading_level=0, darts="sharp")   # same vertices and slots
    wait(state)
    assert state.difference_unavailable() is None
    state.toggle_difference()
    assert state.difference_shown() and len(state.half_rects()) == 1
    state.set_split(False)
    assert not state.difference_shown() and not state.view.difference


def test_screenshot_names_count_up_next_to_the_model(state, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # the bundled model lives in the package: its screenshots go to the current directory
    assert state.screenshot_path() == tmp_path / "cube_creases-001.png"
    model = tmp_path / "m" / "shape.obj"
    model.parent.mkdir()
    state.path = str(model)
    assert state.screenshot_path() == model.parent / "shape-001.png"
    (model.parent / "shape-001.png").write_bytes(b"")
    assert state.screenshot_path() == model.parent / "shape-002.png"


def test_recent_files_are_kept_newest_first_and_survive_a_restart(tmp_path):
    store = tmp_path / "cfg" / "recent.txt"
    recent = RecentFiles(store, limit=3)
    for name in ("a.obj", "b.obj", "c.obj", "a.obj", "d.obj"):
        recent.add(str(tmp_path / name))
    expected = [str((tmp_path / n).resolve()) for n in ("d.obj", "a.obj", "c.obj")]
    assert recent.paths == expected and RecentFiles(store, limit=3).paths == expected
    RecentFiles(tmp_path / "no" / "such" / "dir" / "x.txt").add("y.obj")     # never an error
    assert RecentFiles(tmp_path / "missing.txt").paths == []


# ----------------------------------------------------------------------------- input without a window

def test_input_handlers_drive_the_camera_and_the_view(state):
    state.view_rect = (300.0, 0.0, 400.0, 300.0)
    inp = Input(state)
    cam = state.camera
    rotation = cam.rotation.copy()
    inp.on_cursor(500, 150)
    inp.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS)
    inp.on_cursor(560, 150)
    inp.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE)
    assert not np.allclose(cam.rotation, rotation)
    # a drag starting outside the view (on the panel) or captured by the panel does nothing
    rotation = cam.rotation.copy()
    inp.on_cursor(100, 150)
    inp.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS)
    inp.on_cursor(200, 150)
    inp.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE)
    inp.captured_mouse = True
    inp.on_cursor(500, 150)
    inp.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS)
    inp.on_cursor(560, 150)
    np.testing.assert_array_equal(cam.rotation, rotation)
    inp.captured_mouse = False
    # the wheel zooms towards the cursor: the point at the target's depth under it stays there
    inp.on_cursor(600, 60)
    aspect = 400 / 300
    ndc = (2 * 300 / 400 - 1, 1 - 2 * 60 / 300)
    right, up, _ = cam.axes()
    h = cam.half_height()
    under = cam.target + right * ndc[0] * h * aspect + up * ndc[1] * h
    distance = cam.distance
    inp.on_scroll(0.0, 1.5)
    assert cam.distance < distance
    np.testing.assert_allclose(cam.project(under, aspect)[:2], ndc, atol=1e-9)
    # keys: presets, projection, cage, help, split
    inp.on_key(glfw.KEY_7, glfw.PRESS)
    np.testing.assert_allclose(cam.axes()[2], [0, 1, 0], atol=1e-12)
    inp.on_key(glfw.KEY_7, glfw.PRESS, glfw.MOD_CONTROL)
    np.testing.assert_allclose(cam.axes()[2], [0, -1, 0], atol=1e-12)
    inp.on_key(glfw.KEY_O, glfw.PRESS)
    assert cam.orthographic
    inp.on_key(glfw.KEY_C, glfw.PRESS)
    assert state.view.cage
    inp.on_char(ord("?"))
    assert state.view.show_help
    inp.on_key(glfw.KEY_ESCAPE, glfw.PRESS)
    assert not state.view.show_help
    inp.on_key(glfw.KEY_M, glfw.PRESS)
    assert state.options["left"].mode == "isophotes"
    inp.captured_keyboard = True          # typing in the panel's path field
    inp.on_key(glfw.KEY_C, glfw.PRESS)
    assert state.view.cage
    inp.captured_keyboard = False
    inp.on_key(glfw.KEY_V, glfw.PRESS)
    assert state.view.split and (state.options["left"].variant, state.options["right"].variant) == ("A", "B")
    inp.on_drop([str(asset_path("icosahedron_creases.obj"))])
    assert state.loading
    wait(state)
    assert state.path.endswith("icosahedron_creases.obj")
    inp.on_key(glfw.KEY_Q, glfw.PRESS, glfw.MOD_CONTROL)
    assert inp.quit_requested


def test_status_counts_extraordinary_vertices_for_the_scheme():
    """The icosahedron's 12 valence-5 vertices are extraordinary for both schemes; in a fan of six
    triangles the centre (valence 6) is extraordinary for Catmull-Clark only and the rim vertices
    (boundary, 3 edges, 2 faces) for Loop only."""
    from viewer.app.state import MeshStats
    from viewer.mesh.mesh import Mesh
    from viewer.mesh.obj import read_obj
    from viewer.resources import asset_path

    ico = read_obj(asset_path("icosahedron_creases.obj"))
    assert MeshStats.of(ico, "catmark").extraordinary == 12 == MeshStats.of(ico, "loop").extraordinary
    ring = [(np.cos(a), np.sin(a), 0.0) for a in np.linspace(0, 2 * np.pi, 7)[:-1]]
    fan = Mesh.from_faces([(0.0, 0.0, 0.0)] + ring, [(0, 1 + k, 1 + (k + 1) % 6) for k in range(6)])
    assert MeshStats.of(fan, "catmark").extraordinary == 1
    assert MeshStats.of(fan, "loop").extraordinary == 6


def test_status_says_how_the_tables_were_made():
    import dataclasses as dc
    from pathlib import Path
    from viewer.app.panel import tables_note
    from viewer.mesh.obj import read_obj
    from viewer.options import Options
    from viewer.shading.build import PlanBuilder

    mesh = read_obj(Path(__file__).parent / "data" / "opensubdiv-shapes" / "catmark_car.obj")
    builder = PlanBuilder(mesh)
    options = Options.create(level=2)
    full = builder.build(mesh, options)
    assert tables_note(full, False, 0.25) == "250 ms" and tables_note(full, True, 0.25) == "cached"
    sharp = np.asarray(mesh.crease_sharpness, np.float32).copy()
    sharp[0] = 3.0
    plan = builder.build(dc.replace(mesh, crease_sharpness=sharp), options)
    note = tables_note(plan, False, 0.012)
    rows = len(plan.edited_rows["vertex_tables.1"])
    assert note == f"12 ms (rebuilt near the edit: {rows:,} of {plan.vertex_tables[-1].num_rows:,} level-L rows)"
    assert 0 < rows < plan.vertex_tables[-1].num_rows // 10
