"""The viewer's application state: the document (mesh + options + camera) and what derives from it.

No GL and no ImGui here: the window (viewer/app/window.py) draws this state with viewer/app/scene.py
and edits it through the actions below, from its input handlers and from the panel; tests drive the
same actions.

Derived data and when it is rebuilt (viewer.options.INVALIDATIONS):

* a change of the mesh (another file; next, edits of its sharpness) or of an option that
  invalidates the refinement or the plan asks the worker thread for a new Plan for each shown half;
  the window keeps drawing the plan it has ("building..." in the panel) and the scene swaps the
  new one in when it arrives; a newer request supersedes an older one;
* a change of averaging ("evaluation") keeps the plan: the scene evaluates it again with the
  other kernel;
* picture options (mode, normal field, p, isophote frequency, positions) and the view settings
  (light, background, cage, split, difference) are read by the scene every frame.

Plans are cached per mesh and table options (a few), so switching back and forth (variant A / B)
is immediate after the first build.  The two halves of the split view have their own options;
"left" is the one a single view shows.
"""

from __future__ import annotations

import math
import os
import sys
import time
import traceback
from collections import OrderedDict, deque
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import SemisharpError
from ..gpu.camera import HOME_VIEW, OrbitCamera
from ..mesh.mesh import Mesh
from ..options import FIELDS, Options
from .recent import RecentFiles
from .worker import Worker

HALVES = ("left", "right")
PLAN_CACHE_SIZE = 4
FRAME_HISTORY = 240          # frame times kept for the plot
ZOOM_PER_SCROLL_STEP = 0.85  # one wheel notch (trackpads send fractions of it)
ANTIALIAS = ("when still", "always", "off")   # 4x multisampling of the 3D view
MOTION_SETTLE = 0.2          # seconds after the last camera motion before "when still" multisamples

# what a change of each kind of option needs (viewer.options.INVALIDATIONS)
TABLE_KINDS = ("refinement", "plan")
NOT_IN_PLAN = tuple(f.name for f in FIELDS if f.invalidates in ("evaluation", "picture"))
REFINEMENT = tuple(f.name for f in FIELDS if f.invalidates == "refinement")

# One click presets of the split view: (name, what the panel calls it, left changes, right changes).
COMPARE_PRESETS = (
    ("variants", "Variant A | B", {"variant": "A"}, {"variant": "B"}),
    ("limit-blended", "Limit | blended normals", {"normals": "limit"}, {"normals": "blended"}),
    ("subdivided-blended", "Subdivided | blended", {"normals": "subdivided"}, {"normals": "blended"}),
)


def one_line(err: BaseException | str) -> str:
    """An error as the one line the panel shows (as the command line prints it); anything but a
    SemisharpError or an OSError is a bug, said so (SEMISHARP_DEBUG=1 prints its traceback)."""
    if isinstance(err, str):
        return " ".join(err.split())
    if isinstance(err, OSError) and not isinstance(err, SemisharpError):
        where = f"{err.filename}: " if err.filename else ""
        return " ".join(f"{where}{err.strerror or err}".split())
    text = " ".join(str(err).split()) or type(err).__name__
    if not isinstance(err, SemisharpError):
        if os.environ.get("SEMISHARP_DEBUG"):
            traceback.print_exception(err, file=sys.stderr)
        return f"internal error: {type(err).__name__}: {text} (SEMISHARP_DEBUG=1 shows the traceback)"
    return text


def plan_key(options: Options, mesh: Mesh) -> Options:
    """The options a plan depends on: resolved for the mesh, evaluation and picture fields at defaults."""
    resolved = options.resolve_for(mesh)
    return resolved.with_(**{name: getattr(Options(), name) for name in NOT_IN_PLAN})


@dataclass(frozen=True)
class MeshStats:
    """What the status area says about a control mesh."""

    vertices: int
    faces: int
    extraordinary: int      # as the blend weights count them (viewer.shading.blend_weights.extraordinary)
    crease_edges: int

    @classmethod
    def of(cls, mesh: Mesh) -> "MeshStats":
        """Extraordinary: an interior vertex in other than 4 faces, a boundary vertex in other than
        2 faces that is not a corner (in one face)."""
        idx = np.asarray(mesh.face_indices, np.int64)
        off = np.asarray(mesh.face_offsets, np.int64)
        nxt = np.arange(len(idx)) + 1
        nxt[off[1:] - 1] = off[:-1]            # each face's last corner wraps to its first
        pairs = np.sort(np.stack([idx, idx[nxt]], 1), axis=1)
        pairs = pairs[pairs[:, 0] != pairs[:, 1]]
        edges, uses = np.unique(pairs, axis=0, return_counts=True)
        n = mesh.num_vertices
        faces = np.bincount(idx, minlength=n)
        boundary = np.zeros(n, bool)
        boundary[edges[uses == 1].ravel()] = True
        extraordinary = np.where(boundary, (faces != 2) & (faces != 1), (faces != 4) & (faces > 0))
        return cls(n, mesh.num_faces, int(extraordinary.sum()), int(len(mesh.crease_edges)))


@dataclass
class Shown:
    """A plan ready for (or on) the screen for one half."""

    plan: object
    key: Options
    generation: int             # the mesh it was built for
    build_seconds: float
    requested_at: float         # time.perf_counter() of the request (for the latency to the screen)
    cached: bool = False


@dataclass
class ViewSettings:
    """Picture settings that are not Options (they never change what is computed)."""

    light_azimuth: float = -24.0        # degrees, in view space: from the upper left, in front
    light_elevation: float = 29.0
    background: tuple = (235 / 255, 238 / 255, 242 / 255)
    cage: bool = False
    antialias: str = "when still"       # one of ANTIALIAS: software rasterisers draw 4x MSAA ~4x slower
    split: bool = False
    difference: bool = False
    difference_range: float = 10.0      # degrees shown as full red
    editing: str = "left"               # the half the panel edits
    show_panel: bool = True
    show_help: bool = False

    def light(self) -> tuple:
        """The unit light (and isophote) direction in view space."""
        az, el = math.radians(self.light_azimuth), math.radians(self.light_elevation)
        return (math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az))


class ViewerState:
    """The document and its derived state; see the module docstring."""

    def __init__(self, mesh: Mesh, path: str, options: Options, cage: bool = False,
                 worker: Worker | None = None, recent: RecentFiles | None = None,
                 plan_builder=None):
        self.worker = worker if worker is not None else Worker()
        self._owns_worker = worker is None
        self.recent = recent if recent is not None else RecentFiles.default()
        self._plan_builder = plan_builder
        self.options = {half: options.validated(clamp_levels=True) for half in HALVES}
        self.camera = OrbitCamera()
        self.camera.set_view(*HOME_VIEW)
        self.view = ViewSettings(cage=bool(cage))
        self.mesh: Mesh | None = None
        self.path = ""
        self.generation = 0
        self.stats: MeshStats | None = None
        self.cage_edges = None               # (edges (E, 2), sharpness (E,)) of the control mesh
        self.positions_version = 0           # bumped when control positions change (vertex edits)
        self.shown: dict[str, Shown | None] = {h: None for h in HALVES}
        self._wanted: dict[str, tuple | None] = {h: None for h in HALVES}
        self._requested_at: dict[str, float] = {}
        self._plans: OrderedDict = OrderedDict()
        self.error: str | None = None        # the last failure (load, build, save), one line
        self.message: str | None = None      # the last success worth saying (screenshot saved)
        self.loading: str | None = None      # the path being read
        self.frame_pending: str | None = None  # "home" (a new model) or "frame" (F): when a plan is on screen
        self.screenshot_requests: list = []  # paths (None: next to the model) to save after drawing
        self.frame_times = deque(maxlen=FRAME_HISTORY)  # seconds
        self.last_latency: float | None = None  # request -> on screen of the last new plan, seconds
        self.view_rect = (0.0, 0.0, 1.0, 1.0)   # the 3D view in window coordinates (x, y, w, h; y down)
        self.last_motion = float("-inf")        # time.perf_counter() of the last camera motion
        self.gpu_name = ""
        self.set_mesh(mesh, path)
        self.recent.add(path)

    # ------------------------------------------------------------------ the document

    def set_mesh(self, mesh: Mesh, path: str | None = None, reframe: bool = True) -> None:
        """Show another control mesh (a file just read, or the current one after an edit of its
        sharpness): new plans are requested for the shown halves; the old surface stays on screen
        until they arrive."""
        self.mesh = mesh
        if path is not None:
            self.path = str(path)
        self.generation += 1
        self.stats = MeshStats.of(mesh)
        self.cage_edges = _control_cage(mesh)
        if reframe:
            self.frame_pending = "home"
        for half in self.visible_halves():
            self._request(half)

    def set_positions(self, positions: np.ndarray) -> None:
        """New control positions, same topology and sharpness (vertex dragging): no new tables."""
        positions = np.asarray(positions, np.float64)
        if positions.shape != self.mesh.positions.shape:
            raise ValueError("control positions of another shape")
        self.mesh = replace(self.mesh, positions=positions)
        self.positions_version += 1

    def open(self, path: str) -> None:
        """Read a mesh file on the worker thread; on success it replaces the model, on failure the
        model stays exactly as it is and ``error`` says why."""
        path = str(path)
        self.loading = path
        self.error = None
        from ..mesh.io import read_mesh
        self.worker.submit("load", lambda: read_mesh(path), tag=path)

    # ------------------------------------------------------------------ options

    def set_options(self, half: str, **changes) -> str | None:
        """Change options of one half (S and W are clamped to L); returns the deepest kind of
        change (viewer.options.INVALIDATIONS) or None.  Invalid values raise SemisharpError."""
        old = self.options[half]
        new = old.with_(clamp_levels=True, **changes)
        self.options[half] = new
        kind = new.deepest_change(old)
        if kind in TABLE_KINDS and half in self.visible_halves():
            self._request(half)
        return kind

    def set_both(self, **changes) -> None:
        """Change options of both halves alike."""
        for half in HALVES:
            self.set_options(half, **changes)

    def apply_preset(self, name: str) -> None:
        """Turn the split view on with one of COMPARE_PRESETS, from the left half's options."""
        _, _, left, right = next(p for p in COMPARE_PRESETS if p[0] == name)
        base = self.options["left"]
        self.options["right"] = base
        self.set_options("left", **left)
        self.options["right"] = self.options["left"].with_(**right)
        self.set_split(True)
        self._request("right")
        self.view.editing = "both"

    def set_split(self, on: bool) -> None:
        """Split the view in two halves (or join them); the camera frames the model for the new aspect."""
        if bool(on) != self.view.split:
            self.request_frame()
        self.view.split = bool(on)
        if on:
            self.view.editing = "both"
            self._request("right")
        else:
            self.view.editing = "left"
            self.view.difference = False

    def toggle_difference(self) -> None:
        if self.view.difference:
            self.view.difference = False
        elif self.difference_unavailable() is None:
            self.view.difference = True

    # ------------------------------------------------------------------ view actions

    def visible_halves(self) -> tuple:
        return HALVES if self.view.split else HALVES[:1]

    def half_rects(self) -> list:
        """[(half, (x, y, w, h))] in window coordinates (y down): the view, or its two halves."""
        x, y, w, h = self.view_rect
        if not self.view.split or self.difference_shown():
            return [("left", (x, y, w, h))]
        left = math.floor(w / 2)
        return [("left", (x, y, left, h)), ("right", (x + left, y, w - left, h))]

    def note_motion(self) -> None:
        """The camera moved (a drag, the wheel, a key): "when still" antialiasing waits for rest."""
        self.last_motion = time.perf_counter()

    def multisample_now(self) -> bool:
        """Whether this frame's 3D view is to be multisampled (ViewSettings.antialias): "when still"
        leaves it out while the camera moves and while tables are built (cheaper frames leave the
        worker more of the processor)."""
        mode = self.view.antialias
        if mode == "when still":
            return time.perf_counter() - self.last_motion >= MOTION_SETTLE and not self.building()
        return mode == "always"

    def request_frame(self) -> None:
        """Frame all (F): the scene reads the drawn points back and calls ``frame_points``."""
        if self.frame_pending is None:
            self.frame_pending = "frame"

    def frame_points(self, points: np.ndarray) -> None:
        """Frame ``points`` (what is drawn): from the current direction (F), or for a new model from
        the home view (that of ``semisharp render``), which ``reset`` then returns to."""
        _, rect = self.half_rects()[0]
        if self.frame_pending == "home":
            self.camera.set_view(*HOME_VIEW)
        self.camera.frame(points, rect[2] / max(rect[3], 1.0))
        if self.frame_pending == "home":
            self.camera.remember_home()
        self.frame_pending = None

    def reset_view(self) -> None:
        """Home: the view the model was first shown with."""
        self.camera.reset()

    def request_screenshot(self, path: str | None = None) -> None:
        """Save the window's next picture (panel included): to ``path``, or next to the model."""
        self.screenshot_requests.append(path)

    def screenshot_path(self) -> Path:
        """A new name next to the model: NAME-001.png, NAME-002.png, ... (the first one not taken).

        A bundled model (inside the installed package) gets its screenshots in the current
        directory instead."""
        from ..resources import resource_dir
        model = Path(self.path)
        folder = model.parent
        try:
            if folder.resolve() == resource_dir("assets").resolve():
                folder = Path.cwd()
        except SemisharpError:
            pass
        for i in range(1, 100000):
            candidate = folder / f"{model.stem}-{i:03d}.png"
            if not candidate.exists():
                return candidate
        raise SemisharpError("no free screenshot name", str(folder))

    # ------------------------------------------------------------------ per frame

    def poll(self) -> None:
        """Take what the worker finished (called once per frame, never waits)."""
        for done in self.worker.poll():
            if done.slot == "load":
                self.loading = None
                if done.error is not None:
                    self.error = f"cannot open {done.tag}: {one_line(done.error)}"
                else:
                    self.set_mesh(done.value, done.tag)
                    self.recent.add(done.tag)
                    self.error = None
                continue
            generation, key = done.tag
            if done.error is not None:
                self.error = one_line(done.error)
                self._wanted[done.slot] = None
                continue
            self._remember_plan((generation, key), done.value, done.seconds)
            if (generation, key) == self._wanted[done.slot]:
                self._show(done.slot, done.value, key, generation, done.seconds, cached=False)

    def building(self) -> list:
        """The halves whose requested plan is not on screen yet (and 'file' while reading one)."""
        out = ["file"] if self.loading else []
        return out + [h for h in self.visible_halves() if self._wanted[h] is not None]

    def plan_drawn(self, half: str) -> None:
        """The scene drew this half's newest plan for the first time: note the latency."""
        shown = self.shown[half]
        if shown is not None and shown.requested_at:
            self.last_latency = time.perf_counter() - shown.requested_at
            shown.requested_at = 0.0

    def difference_unavailable(self) -> str | None:
        """Why the difference heat map cannot be shown now, or None when it can."""
        if not self.view.split:
            return "needs the split view: it compares the normal fields of its two halves"
        left, right = self.shown["left"], self.shown["right"]
        if left is None or right is None or left.generation != right.generation:
            return "waiting for the tables of both halves"
        differ = [f.label for f in FIELDS if f.name in REFINEMENT
                  and getattr(left.key, f.name) != getattr(right.key, f.name)]
        if differ:
            return (f"the halves differ in {', '.join(differ).lower()}: they have different vertices, "
                    "so their normals cannot be compared point by point")
        a, b = left.plan, right.plan
        if a.num_slots != b.num_slots or not np.array_equal(a.corner_slot, b.corner_slot):
            return ("the halves have different normal slots (other sharp vertices at level L), so their "
                    "normals cannot be compared point by point")
        return None

    def difference_shown(self) -> bool:
        return self.view.split and self.view.difference and self.difference_unavailable() is None

    def close(self) -> None:
        if self._owns_worker:
            self.worker.close()

    # ------------------------------------------------------------------ plans

    def _request(self, half: str) -> None:
        key = plan_key(self.options[half], self.mesh)
        wanted = (self.generation, key)
        shown = self.shown[half]
        if shown is not None and (shown.generation, shown.key) == wanted:
            self._wanted[half] = None
            self.worker.cancel(half)
            return
        now = time.perf_counter()
        cached = self._plans.get(wanted)
        if cached is not None:
            self._plans.move_to_end(wanted)
            self.worker.cancel(half)
            self._show(half, cached[0], key, self.generation, cached[1], cached=True, requested_at=now)
            return
        if self._wanted[half] == wanted:
            return                       # already being built
        self._wanted[half] = wanted
        self._requested_at[half] = now
        mesh, builder = self.mesh, self._builder()
        self.worker.submit(half, lambda: builder(mesh, key), tag=wanted)

    def _builder(self):
        if self._plan_builder is None:
            try:
                from ..shading.build import PlanBuilder
                self._plan_builder = PlanBuilder().build   # keeps topology across sharpness/option edits
            except ImportError:
                from ..shading.build import build_plan
                self._plan_builder = build_plan
        return self._plan_builder

    def _remember_plan(self, key, plan, seconds) -> None:
        self._plans[key] = (plan, seconds)
        self._plans.move_to_end(key)
        while len(self._plans) > PLAN_CACHE_SIZE:
            self._plans.popitem(last=False)

    def _show(self, half, plan, key, generation, seconds, cached, requested_at=None) -> None:
        at = requested_at if requested_at is not None else self._requested_at.get(half, time.perf_counter())
        self.shown[half] = Shown(plan, key, generation, seconds, at, cached)
        self._wanted[half] = None


def _control_cage(mesh: Mesh):
    """(edges (E, 2), sharpness (E,)) of the control cage."""
    try:
        from ..subdiv.cage import control_cage
        cage = control_cage(mesh)
        return cage.edges, cage.sharpness
    except ImportError:
        from ..gpu.render import cage_arrays
        return cage_arrays(mesh)
