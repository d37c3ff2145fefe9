"""Shared helpers of the viewer tests: clocks the tests advance, the virtual display, the window
fixture, pixels and masks, input gestures, waiting for the worker, read-only folders.

The viewer reads the time only through the clock it is given (viewer/app/clock.py), so a test
never sleeps to let time pass: it advances a clock.  ``ManualClock`` stands still until advanced
(the state without a window: what it says is exact); ``SkippingClock`` runs with real time and
jumps ahead when advanced (the window: latencies and frame times stay real, a wait for the motion
to settle or for the journal to be due is skipped).

Test modules import what they use from here (fixtures too: ``display``, ``open_viewer``); no test
module imports another.
"""

from __future__ import annotations

import os
import select
import shutil
import subprocess
import threading
import time
from pathlib import Path

import glfw
import numpy as np
import pytest

from viewer.app.clock import Deadline
from viewer.app.state import MOTION_SETTLE, ViewerState
from viewer.options import Options
from viewer.resources import asset_path, default_model_path

REPO = Path(__file__).resolve().parents[2]
SHAPES = REPO / "tests" / "data" / "opensubdiv-shapes"
SIZE = (640, 360)                       # window units; the panel takes the left 310


# ----------------------------------------------------------------------------- clocks

class ManualClock:
    """A clock that stands still until the test advances it (seconds, as time.perf_counter)."""

    def __init__(self, start: float = 1000.0):
        self._lock = threading.Lock()
        self.now = float(start)

    def __call__(self) -> float:
        with self._lock:
            return self.now

    def advance(self, seconds: float) -> float:
        with self._lock:
            self.now += float(seconds)
            return self.now


class SkippingClock:
    """Real time (time.perf_counter) plus all the time the test skipped with ``advance``."""

    def __init__(self):
        self._lock = threading.Lock()
        self.skipped = 0.0

    def __call__(self) -> float:
        with self._lock:
            return time.perf_counter() + self.skipped

    def advance(self, seconds: float) -> float:
        with self._lock:
            self.skipped += float(seconds)
        return self()


class Gate:
    """A plan builder that runs ``builder`` for each request and notes the sharpness it was asked
    for; while ``hold`` is set, a build waits until the test ``release``s it (``started`` says one
    is waiting), so what the worker runs meanwhile is decided by its rules, not by timing."""

    def __init__(self, builder):
        self.builder = builder
        self.built: list[float] = []
        self.started = threading.Event()
        self._open = threading.Event()
        self._open.set()

    def hold(self) -> None:
        self._open.clear()
        self.started.clear()

    def release(self) -> None:
        self._open.set()

    def __call__(self, mesh, key):
        self.built.append(float(mesh.crease_sharpness.max(initial=0)))
        self.started.set()
        assert self._open.wait(60), "the test never released the build"
        return self.builder(mesh, key)


# ----------------------------------------------------------------------------- the state without a window

def wait(state: ViewerState, timeout=60.0):
    """Poll until nothing is pending (what the window does once per frame)."""
    deadline = Deadline(timeout)
    while True:
        assert state.worker.wait_idle(timeout)
        state.poll()
        if not state.building():
            return
        assert not deadline.passed()


# ----------------------------------------------------------------------------- the window

@pytest.fixture(scope="session")
def display():
    """A private virtual X display for the session (Xvfb picks a free number: -displayfd)."""
    exe = shutil.which("Xvfb")
    if exe is None:
        pytest.skip("Xvfb is not installed (./dev test installs it: apt-get install xvfb)")
    read_end, write_end = os.pipe()
    # -noreset: the server must not reset (refusing connections meanwhile) when a window closes
    command = [exe, "-displayfd", str(write_end), "-screen", "0", "1280x1024x24", "-nolisten", "tcp", "-noreset"]
    proc = subprocess.Popen(command, pass_fds=(write_end,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_end)
    number = b""
    while not number.endswith(b"\n"):
        ready, _, _ = select.select([read_end], [], [], 20.0)
        chunk = os.read(read_end, 16) if ready else b""
        if not chunk:
            proc.kill()
            pytest.fail("Xvfb did not start")
        number += chunk
    os.close(read_end)
    saved = {k: os.environ.get(k) for k in ("DISPLAY", "WAYLAND_DISPLAY")}
    os.environ["DISPLAY"] = f":{number.decode().strip()}"
    os.environ.pop("WAYLAND_DISPLAY", None)
    yield os.environ["DISPLAY"]
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value
    proc.terminate()
    proc.wait(timeout=10)


@pytest.fixture
def xin(display):
    """Real X input for the display (ImGui reads the pointer from glfw: a click on the panel needs
    real events); skips where XTEST is not available."""
    import xevents
    why = xevents.available(display)
    if why is not None:
        pytest.skip(f"no real X events: {why}")
    x = xevents.XInput(display)
    yield x
    x.move(1279, 1023)                  # out of the way of the next test's window (the screen's corner)
    x.close()


@pytest.fixture
def open_viewer(display, tmp_path, monkeypatch):
    """open_viewer(path=None, options=None, **kw) -> a ViewerWindow with its model on screen, on a
    SkippingClock of its own (``viewer.clock``: tests skip time instead of sleeping)."""
    from viewer.app.recent import RecentFiles
    from viewer.app.window import ViewerWindow

    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))      # recovery files of bundled models
    opened = []

    def make(path=None, options=None, size=SIZE, clock=None, **kw):
        viewer = ViewerWindow(str(path or default_model_path()), options or Options(), size=size,
                              recent=RecentFiles(tmp_path / "recent.txt"), clock=clock or SkippingClock(), **kw)
        opened.append(viewer)
        viewer.wait_until_shown()
        return viewer

    yield make
    for viewer in opened:
        viewer.close()


def view_pixels(viewer) -> np.ndarray:
    """The 3D view's part of the window's last picture (the panel cut off)."""
    x, y, w, h = (int(round(v)) for v in viewer.state.view_rect)
    return viewer.pixels()[y:y + h, x:x + w]


def model_mask(image: np.ndarray, background) -> np.ndarray:
    bg = np.round(np.asarray(background) * 255)
    return np.abs(image.astype(int) - bg).max(axis=2) > 12


def bbox(mask: np.ndarray):
    ys, xs = np.nonzero(mask)
    return xs.min(), ys.min(), xs.max(), ys.max()


def drag(viewer, start, delta, button=glfw.MOUSE_BUTTON_LEFT, mods=0, steps=4):
    """Press at ``start`` (window units), move by ``delta`` in ``steps`` events, release."""
    viewer.mouse_move(*start)
    viewer.step()                       # ImGui sees where the mouse is (hover, capture)
    viewer.mouse_button(button, glfw.PRESS, mods)
    for i in range(1, steps + 1):
        viewer.mouse_move(start[0] + delta[0] * i / steps, start[1] + delta[1] * i / steps)
    viewer.mouse_button(button, glfw.RELEASE, mods)
    viewer.step()


def view_centre(viewer):
    x, y, w, h = viewer.state.view_rect
    return (x + w / 2, y + h / 2)


# ----------------------------------------------------------------------------- gestures and what is drawn

def edit_viewer(open_viewer, tmp_path, name="suzanne_creases.obj", level=2, size=(800, 520), **options):
    """A copy of a bundled model in tmp_path, on screen with its cage (Tab shows it), settled."""
    model = tmp_path / name
    shutil.copy(asset_path(name), model)
    viewer = open_viewer(model, Options(level=level, **options), size=size)
    viewer.key(glfw.KEY_TAB, glfw.PRESS)
    settle(viewer)
    assert viewer.state.view.cage and viewer.state.selection_mode == "edge"
    return viewer


def settle(viewer):
    """Step until the new tables are on screen and the picture is final (multisampled, idle)."""
    viewer.wait_until_shown()
    viewer.clock.advance(MOTION_SETTLE)             # the camera has been still long enough
    for _ in range(20):
        viewer.step()
        if viewer.idle():
            return
    raise AssertionError("the picture did not settle")


def click(viewer, at, mods=0):
    viewer.mouse_move(*at)
    viewer.step()
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, mods)
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, mods)
    viewer.step()


def drawn_surface(viewer):
    """(triangles (T, 3, 3) world space) of the level-L limit surface the left half draws."""
    from viewer.gpu.tables import read_floats
    renderer = viewer.scene.renderer("left")
    p = renderer.pipeline
    points = read_floats(p.limit_positions, p.level_counts[-1], 3) + p.origin
    quads = np.asarray(renderer.plan.faces.indices).reshape(-1, 4)
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    return points[tris]


def occluded(viewer, points, slack):
    """For world points (n, 3): whether the drawn surface lies between the eye and the point,
    nearer than the point by more than ``slack`` (n,) -- a ray cast, independent of the depth buffer."""
    tris = drawn_surface(viewer)
    eye = viewer.state.camera.eye
    a, e1, e2 = tris[:, 0], tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    out = []
    for point, s in zip(np.asarray(points), np.asarray(slack)):
        d = point - eye
        length = np.linalg.norm(d)
        d = d / length
        pv = np.cross(d, e2)
        det = (e1 * pv).sum(1)
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = eye - a
        u = (tv * pv).sum(1) * inv
        qv = np.cross(tv, e1)
        v = (d * qv).sum(1) * inv
        t = (e2 * qv).sum(1) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t < length - s)
        out.append(bool(hit.any()))
    return np.array(out)


def projected(viewer, points):
    from viewer.app.picking import View
    rect = dict(viewer.state.half_rects())["left"]
    cam = viewer.state.camera.camera(rect[2] / rect[3])
    return View(cam.view, cam.projection, rect).project(points)


def segment_distance(points, a, b):
    d = b - a
    t = np.clip(((points - a) @ d) / max(d @ d, 1e-12), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * d), axis=1)


def lonely_edges(viewer, visible: bool):
    """Edges (ids) of the cage that are (or are not) visible, long on screen, inside the view, with
    no other edge (with x-ray: of any kind; else: visible) within 10 units of their midpoint."""
    state = viewer.state
    edges, P = state.topology.edges, state.mesh.positions
    xy, _, _ = projected(viewer, P)
    mid = (xy[edges[:, 0]] + xy[edges[:, 1]]) / 2
    length = np.linalg.norm(P[edges[:, 0]] - P[edges[:, 1]], axis=1)
    hidden = occluded(viewer, (P[edges[:, 0]] + P[edges[:, 1]]) / 2, 0.5 * length)
    x, y, w, h = state.view_rect
    inside = (mid[:, 0] > x + 20) & (mid[:, 0] < x + w - 20) & (mid[:, 1] > 20) & (mid[:, 1] < h - 20)
    screen = np.linalg.norm(xy[edges[:, 0]] - xy[edges[:, 1]], axis=1)
    want = np.flatnonzero(inside & (screen > 25) & (hidden != visible))
    out = []
    for e in want:
        others = np.flatnonzero(~hidden) if visible else np.arange(len(edges))
        others = others[others != e]
        d = [segment_distance(mid[e][None], xy[edges[o, 0]], xy[edges[o, 1]])[0] for o in others]
        if min(d) > 10:
            out.append(int(e))
    return out, mid


# ----------------------------------------------------------------------------- files

def make_read_only(folder: Path):
    """chmod a-w, and (running as root, which chmod does not stop) chattr +i; skip where neither works."""
    import subprocess
    os.chmod(folder, 0o555)
    if os.geteuid() == 0:
        subprocess.run(["chattr", "+i", str(folder)], capture_output=True)
    try:
        (folder / ".probe").write_text("x")
    except OSError:
        return
    (folder / ".probe").unlink()
    make_writable(folder)
    pytest.skip("cannot make a folder read-only here")


def make_writable(folder: Path):
    import subprocess
    if os.geteuid() == 0:
        subprocess.run(["chattr", "-i", str(folder)], capture_output=True)
    os.chmod(folder, 0o755)
