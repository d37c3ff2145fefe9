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

Editing (viewer/app/edits.py): the document is an EditedMesh (the sharpness of every cage edge
and vertex, the hole flags, the control positions) with a History of undoable steps.  A
selection (edges, vertices or faces of the cage; viewer/app/picking.py finds them under the
cursor) is what the sharpness, hole and move actions change.  A sharpness or hole edit asks for
new plans as an option change does; the plan builder keeps the topology, and a plan is keyed by
the document's content, so undo finds the plan it had in the cache.  A move only uploads
control positions.  Unsaved edits are journalled to a recovery file (viewer/app/journal.py);
saving, closing and opening another file with unsaved edits go through a prompt (``prompt``,
answered with ``answer``).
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
from ..mesh.mesh import INFINITE_SHARPNESS, Mesh
from ..options import FIELDS, Options
from .edits import SHARPNESS_STEP, EditedMesh, History, clamp_sharpness, sharpness_text
from .journal import SAVE_USD_SUFFIXES, Journal, find_recovery, save_document
from .picking import MODES as SELECTION_MODES
from .picking import CageTopology, Hit
from .recent import RecentFiles
from .worker import Worker

HALVES = ("left", "right")
PLAN_CACHE_SIZE = 4
FRAME_HISTORY = 240          # frame times kept for the plot
ZOOM_PER_SCROLL_STEP = 0.85  # one wheel notch (trackpads send fractions of it)
ANTIALIAS = ("when still", "always", "off")   # 4x multisampling of the 3D view
MOTION_SETTLE = 0.2          # seconds after the last camera motion before "when still" multisamples
JOURNAL_QUIET = 0.3          # seconds without a change before unsaved edits are journalled ...
JOURNAL_LATEST = 0.8         # ... but never later than this after the first change not journalled
EDIT_HISTORY = 30            # edit latencies kept for the status area
WAVE_PERIOD = 2.0            # seconds per period of the animation's wave
WAVE_AMPLITUDE = 0.04        # of the model's bounding-box diagonal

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
    def of(cls, mesh: Mesh, scheme: str | None = None) -> "MeshStats":
        """Extraordinary vertices of the control mesh as the blend weights count them for the scheme
        (``scheme``, else the mesh's, else Catmull-Clark)."""
        from ..shading.blend_weights import extraordinary
        from ..subdiv.topology import build_level0
        lvl = build_level0(mesh.num_vertices, mesh.face_offsets, mesh.face_indices)
        ev = extraordinary(lvl, scheme or mesh.scheme or "catmark")
        return cls(mesh.num_vertices, mesh.num_faces, int(ev.sum()), int(len(mesh.crease_edges)))


@dataclass
class Shown:
    """A plan ready for (or on) the screen for one half."""

    plan: object
    key: Options
    generation: int             # the mesh it was built for
    build_seconds: float
    requested_at: float         # time.perf_counter() of the request (for the latency to the screen)
    cached: bool = False
    edit: bool = False          # requested by an edit of the mesh (its latency is the edit latency)
    document: int = 0           # the document (file opened) it was built for


@dataclass
class Prompt:
    """A question the panel shows as a modal dialog; ``answer`` takes one of ``choices``' keys."""

    kind: str                   # "unsaved" (before closing or opening another file) or "recover"
    text: str
    choices: tuple              # ((key, button label), ...); the first is the default (Enter)
    action: tuple = ()          # what waits on an "unsaved" prompt: ("close",) or ("open", path)
    path: str = ""              # the recovery file of a "recover" prompt


@dataclass
class SingleView:
    """The single view as it was when the split view was turned on: turning it off gives it back."""

    options: dict               # half -> Options before the split
    split_left: Options         # the left half's options as the split began (what the user changes after differs)
    camera: OrbitCamera         # the camera before the split
    document: int
    framed: tuple | None = None  # camera_state once the split's framing is done (None: not yet)


def camera_state(camera: OrbitCamera) -> tuple:
    """What the picture depends on in an OrbitCamera (comparable)."""
    return (camera.target.tobytes(), float(camera.distance), camera.rotation.tobytes(), float(camera.fov_y),
            bool(camera.orthographic), float(camera.radius))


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
    selection_mode: str = "edge"        # one of viewer.app.picking.MODES
    xray: bool = False                  # pick (and highlight) cage elements hidden behind the surface too
    animate: bool = False               # deform the control points over time (a wave)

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
        self._edit_request: dict[str, bool] = {}      # whether a half's newest request came from an edit
        self._generation_document: dict[int, int] = {}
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
        # the document being edited (set by _new_document)
        self.document = 0
        self.edited: EditedMesh | None = None
        self.history: History | None = None
        self.topology: CageTopology | None = None
        self.journal: Journal | None = None
        self.cage_version = 0                # bumped when the cage's sharpness changes
        self.selection = np.zeros(0, np.int64)  # ids of the selected elements (of view.selection_mode)
        self.hover: Hit | None = None        # what a click would pick now
        self.prompt: Prompt | None = None
        self.save_as_path: str | None = None  # the save-as dialog is open with this path
        self.close_confirmed = False         # the window may close (nothing unsaved, or the user said so)
        self.edit_latencies = deque(maxlen=EDIT_HISTORY)   # seconds, edits whose tables were built
        self.last_edit: tuple | None = None  # (seconds to the screen, cached) of the last edit
        self.animation_start = time.perf_counter()
        self.animation_frames = deque(maxlen=60)           # frame seconds while animating
        self._generations: dict = {}         # (document, sharpness digest) -> generation
        self._generation_counter = 0
        self._journal_first = self._journal_last = None   # unjournalled change times
        self._after_save: tuple = ()         # the action an unsaved prompt's "save" continues with
        self._discarded: Journal | None = None  # the journal of edits discarded for a file being opened
        self._edits_discarded = False        # the user closed the window discarding the edits
        self._single_view: SingleView | None = None   # what turning the split view off gives back
        self.set_mesh(mesh, path)
        self.recent.add(path)

    # ------------------------------------------------------------------ the document

    def set_mesh(self, mesh: Mesh, path: str | None = None, reframe: bool = True) -> None:
        """Show another control mesh: a file just read (``path``) starts a new document; the
        current one with other sharpness, holes or positions (same faces, no path) is one
        undoable edit of it.  New plans are requested for the shown halves; the old surface stays
        on screen until they arrive."""
        if path is None and self.edited is not None and _same_faces(self.mesh, mesh):
            edges = self.topology.edges
            items = [("crease", np.arange(len(edges)), _cage_sharpness(mesh, edges)),
                     ("vertex", np.arange(mesh.num_vertices), mesh.vertex_sharpness),
                     ("hole", np.arange(mesh.num_faces), _hole_flags(mesh)),
                     ("move", np.arange(mesh.num_vertices), mesh.positions)]
            self._edit("set the mesh", items)
            if reframe:
                self.frame_pending = "home"
            return
        self._new_document(mesh, path, reframe)

    def _new_document(self, mesh: Mesh, path: str | None, reframe: bool) -> None:
        self.mesh = mesh
        if path is not None:
            self.path = str(path)
        self.document += 1
        edges, sharpness = _control_cage(mesh)
        self.edited = EditedMesh(mesh, edges, sharpness)
        self.history = History(self.edited)
        self.topology = CageTopology.of(mesh, edges)
        self.selection = np.zeros(0, np.int64)
        self.hover = None
        self.cage_edges = (edges, np.asarray(sharpness, np.float32).copy())
        self.cage_version += 1
        self.journal = Journal(self.path, beside=not self.is_bundled())
        self._journal_first = self._journal_last = None
        self.close_confirmed = False
        self.stats = MeshStats.of(mesh, self.options["left"].scheme)
        self._set_generation()
        if reframe:
            self.frame_pending = "home"
        for half in self.visible_halves():
            self._request(half)
        self._offer_recovery()

    def _set_generation(self) -> None:
        """The generation of the document's current content: the same sharpness and holes give
        the same generation (and so the cached plan) again."""
        key = (self.document, self.edited.sharpness_key())
        if key not in self._generations:
            self._generation_counter += 1
            self._generations[key] = self._generation_counter
            self._generation_document[self._generation_counter] = self.document
        self.generation = self._generations[key]

    def set_positions(self, positions: np.ndarray) -> None:
        """New control positions, same topology and sharpness (an undoable move of every vertex):
        no new tables, only the control positions are uploaded."""
        positions = np.asarray(positions, np.float64)
        if positions.shape != self.mesh.positions.shape:
            raise ValueError("control positions of another shape")
        self._edit("move the vertices", [("move", np.arange(len(positions)), positions)])

    def open(self, path: str, confirmed: bool = False) -> None:
        """Read a mesh file on the worker thread; on success it replaces the model, on failure the
        model stays exactly as it is and ``error`` says why.  With unsaved edits it asks first
        (save / discard / cancel)."""
        path = str(path)
        if self.dirty and not confirmed:
            self._ask_unsaved(("open", path), f"open {Path(path).name}")
            return
        self.loading = path
        self.error = None
        from ..mesh.io import read_mesh
        self.worker.submit("load", lambda: read_mesh(path), tag=path)

    # ------------------------------------------------------------------ selection

    @property
    def selection_mode(self) -> str:
        return self.view.selection_mode

    def set_selection_mode(self, mode: str) -> None:
        """Select edges, vertices or faces; the selection is carried over (the vertices of the
        edges, the edges between selected vertices, ...)."""
        if mode not in SELECTION_MODES:
            raise ValueError(f"unknown selection mode {mode!r} (one of {', '.join(SELECTION_MODES)})")
        if mode != self.view.selection_mode:
            self.end_gesture()
            self.selection = self.topology.convert(self.selection, self.view.selection_mode, mode)
            self.view.selection_mode = mode
            self.hover = None

    def cycle_selection_mode(self) -> None:
        i = SELECTION_MODES.index(self.view.selection_mode)
        self.set_selection_mode(SELECTION_MODES[(i + 1) % len(SELECTION_MODES)])

    def element_count(self, mode: str | None = None) -> int:
        mode = mode or self.view.selection_mode
        t = self.topology
        return {"edge": len(t.edges), "vertex": t.num_vertices, "face": t.num_faces}[mode]

    def select(self, hit: Hit | None, toggle: bool = False, loop: bool = False) -> None:
        """A click: ``hit`` alone (nothing: clear), or added / removed with ``toggle``; ``loop``:
        the edge loop through the hit edge (in vertex mode: its vertices)."""
        self.end_gesture()
        if hit is None:
            if not toggle:
                self.selection = np.zeros(0, np.int64)
            return
        mode = self.view.selection_mode
        if loop and hit.kind == "edge":
            ids = self.topology.convert(self.topology.edge_loop(hit.index), "edge", mode)
        elif hit.kind == mode:
            ids = np.array([hit.index], np.int64)
        else:
            ids = self.topology.convert(np.array([hit.index]), hit.kind, mode)
        if not toggle:
            self.selection = np.unique(ids)
        elif np.isin(ids, self.selection).all():
            self.selection = np.setdiff1d(self.selection, ids)
        else:
            self.selection = np.union1d(self.selection, ids)

    def select_all(self) -> None:
        self.end_gesture()
        self.selection = np.arange(self.element_count(), dtype=np.int64)

    def select_none(self) -> None:
        self.end_gesture()
        self.selection = np.zeros(0, np.int64)

    def select_ids(self, ids, how: str = "set") -> None:
        """Select elements of the current mode: ``how`` "set" (only them), "add" or "remove"."""
        self.end_gesture()
        ids = np.unique(np.asarray(ids, np.int64))
        if how == "add":
            self.selection = np.union1d(self.selection, ids)
        elif how == "remove":
            self.selection = np.setdiff1d(self.selection, ids)
        elif how == "set":
            self.selection = ids
        else:
            raise ValueError(f"unknown selection change {how!r} (set, add or remove)")

    def select_linked(self, hit: Hit | None = None) -> int:
        """L: add every element of the connected piece of the cage under the cursor (``hit``); with
        no ``hit`` (Ctrl+L) every element of the pieces the selection touches.  Returns how many
        elements were added."""
        mode, topo = self.view.selection_mode, self.topology
        if hit is not None:
            piece = topo.linked(topo.convert(np.array([hit.index]), hit.kind, "vertex"), "vertex")
            linked = topo.convert(piece, "vertex", mode)
        elif len(self.selection):
            linked = topo.linked(self.selection, mode)
        else:
            return 0
        before = len(self.selection)
        self.select_ids(linked, "add")
        return len(self.selection) - before

    def select_sharp_edges(self, add: bool = False) -> int:
        """Ctrl+E: select the edges whose crease sharpness is above 0 (the selection mode becomes
        edges); ``add``: add them to the selection.  Returns how many are sharp."""
        self.set_selection_mode("edge")
        sharp = np.flatnonzero(self.edited.arrays["crease"] > 0)
        self.select_ids(sharp, "add" if add else "set")
        self.message = f"{_count(len(sharp), 'edge')} with sharpness above 0" + (" added" if add else " selected")
        return len(sharp)

    def selection_values(self) -> np.ndarray:
        """The selection's sharpness (edges: crease, vertices: vertex sharpness) or hole flags (faces)."""
        kind = {"edge": "crease", "vertex": "vertex", "face": "hole"}[self.view.selection_mode]
        return self.edited.get(kind, self.selection)

    def selected_vertices(self) -> np.ndarray:
        return self.topology.vertex_ids(self.view.selection_mode, self.selection)

    # ------------------------------------------------------------------ edits

    @property
    def dirty(self) -> bool:
        """Whether the document has edits that are not saved."""
        return self.history is not None and self.history.dirty

    def set_sharpness(self, value, gesture=None) -> bool:
        """Set the selected edges' crease sharpness (vertex mode: the vertex sharpness) to ``value``
        (float32, clamped to [0, 10]; 10 is infinitely sharp); one undo step per ``gesture``."""
        mode = self.view.selection_mode
        if mode == "face" or not len(self.selection):
            return False
        value = clamp_sharpness(value)
        kind = "crease" if mode == "edge" else "vertex"
        label = (f"{'sharpness' if kind == 'crease' else 'vertex sharpness'} {sharpness_text(value)} "
                 f"on {_count(len(self.selection), mode)}")
        return self._edit(label, [(kind, self.selection, value)], gesture)

    def nudge_sharpness(self, steps: int) -> bool:
        """Add ``steps`` x 0.5 to each selected element's sharpness (clamped to [0, 10])."""
        mode = self.view.selection_mode
        if mode == "face" or not len(self.selection):
            return False
        kind = "crease" if mode == "edge" else "vertex"
        old = self.edited.get(kind, self.selection).astype(np.float64)
        new = np.clip(old + steps * float(SHARPNESS_STEP), 0.0, float(INFINITE_SHARPNESS)).astype(np.float32)
        sign = "+" if steps > 0 else "-"
        label = (f"{'sharpness' if kind == 'crease' else 'vertex sharpness'} {sign}{abs(steps) * 0.5:g} "
                 f"on {_count(len(self.selection), mode)}")
        return self._edit(label, [(kind, self.selection, new)])

    def set_holes(self, on: bool | None = None) -> bool:
        """Make the selected faces holes (``on`` None: toggle: holes unless all are holes already)."""
        if self.view.selection_mode != "face" or not len(self.selection):
            return False
        if on is None:
            on = not self.edited.get("hole", self.selection).all()
        label = f"{'hole' if on else 'no hole'} on {_count(len(self.selection), 'face')}"
        return self._edit(label, [("hole", self.selection, bool(on))])

    def set_sharpness_values(self, kind: str, ids, values, gesture=None) -> bool:
        """Set the ``kind`` ("crease" or "vertex") sharpness of elements ``ids`` to ``values`` (one
        each, clamped to [0, 10]): what cancelling a crease gesture puts back (the same gesture
        key, so that one that ends where it began leaves no step)."""
        values = np.clip(np.asarray(values, np.float32), 0.0, float(INFINITE_SHARPNESS))
        ids = np.asarray(ids, np.int64)
        mode = "edge" if kind == "crease" else "vertex"
        return self._edit(f"{'sharpness' if kind == 'crease' else 'vertex sharpness'} on {_count(len(ids), mode)}",
                          [(kind, ids, values)], gesture)

    def move_vertices(self, ids, positions, gesture=None) -> bool:
        """Move control vertices ``ids`` to ``positions`` (k, 3); one undo step per ``gesture``."""
        ids = np.asarray(ids, np.int64)
        return self._edit(f"move {_count(len(ids), 'vertex')}", [("move", ids, positions)], gesture)

    def end_gesture(self) -> None:
        """A drag (slider, move) ended: the next change is a new undo step."""
        if self.history is not None:
            self.history.end_gesture()

    def undo(self) -> bool:
        return self._go(self.history.index - 1)

    def redo(self) -> bool:
        return self._go(self.history.index + 1)

    def goto(self, index: int) -> bool:
        """Undo or redo to the state after ``index`` steps (the panel's history list)."""
        return self._go(index)

    def _go(self, index: int) -> bool:
        self.end_gesture()
        before = self.history.index
        kinds = self.history.goto(index)
        if self.history.index == before:
            return False
        self._edited(kinds)
        return True

    def _edit(self, label: str, items, gesture=None) -> bool:
        if not self.history.change_many(label, items, gesture):
            return False
        self._edited({kind for kind, _, _ in items})
        return True

    def _edited(self, kinds: set) -> None:
        """Derive what the changed kinds of edit invalidate: plans (sharpness, holes) or the
        uploaded control positions (moves); note the change for the journal."""
        now = time.perf_counter()
        if kinds & {"crease", "vertex", "hole"}:
            self.mesh = self.edited.mesh()
            self.cage_edges = (self.topology.edges, self.edited.arrays["crease"].copy())
            self.cage_version += 1
            self.stats = MeshStats.of(self.mesh, self.options["left"].scheme)
            self._set_generation()
            for half in self.visible_halves():
                self._request(half, edit=True)
            self.note_motion()                   # a slider drag: cheap frames until it rests
        elif "move" in kinds:
            self.mesh = replace(self.mesh, positions=self.edited.positions.copy())
        if "move" in kinds:
            self.positions_version += 1
            self.note_motion()                   # frames of a drag are drawn as fast as they can be
        self.message = None
        self._journal_first = self._journal_first or now
        self._journal_last = now

    # ------------------------------------------------------------------ saving, journal, prompts

    def is_bundled(self) -> bool:
        """Whether the model is one of the package's own (never overwritten: saved as another file)."""
        from ..resources import resource_dir
        try:
            return Path(self.path).resolve().parent == resource_dir("assets").resolve()
        except (SemisharpError, OSError):
            return False

    def needs_save_as(self) -> bool:
        """Saving needs a new name: a bundled model, or a USD file (a stage may compose more than the
        one mesh read from it, which saving would replace, so its edits go to a new file of the same
        format: ``NAME-edited.usda`` / ``.usdc``)."""
        return self.is_bundled() or Path(self.path).suffix.lower() != ".obj"

    def save_suffix(self) -> str:
        """The format saving keeps: the opened file's (.obj, .usda; .usdc for .usdc / .usd / .usdz)."""
        suffix = Path(self.path).suffix.lower()
        if self.is_bundled() or suffix == ".obj":
            return ".obj"
        return ".usda" if suffix == ".usda" else ".usdc"

    def suggested_save_path(self) -> str:
        p = Path(self.path)
        folder = Path.cwd() if self.is_bundled() else p.parent
        name = p.stem + "-edited" + self.save_suffix()
        return str(folder / name)

    def save_notice(self) -> str | None:
        """What the panel says before a save where the document holds values its file's dialect
        cannot: vertex sharpness and holes in a file whose sharpness is in fs / as lines (written
        as t corner / t hole tags); None otherwise."""
        from ..mesh.obj_save import tags_needed
        needed = tags_needed(self.mesh)          # (cheap: the panel asks every frame)
        if not needed or self.save_suffix() != ".obj":
            return None
        return (f"{Path(self.path).name} keeps its sharpness in fs / as lines, which cannot hold vertex "
                f"sharpness or holes: saving writes {' and '.join(needed)}; the edge sharpness stays in the "
                "fs / as lines.")

    def save(self) -> bool:
        """Ctrl-S: write the document to the file it came from (or ask for a name, see needs_save_as)."""
        if self.needs_save_as():
            self.open_save_as()
            return False
        return self._write(self.path)

    def open_save_as(self) -> None:
        self.save_as_path = self.suggested_save_path() if self.needs_save_as() else self.path

    def save_as(self, path: str) -> bool:
        """Write the document to ``path`` (OBJ, or USD for .usda / .usdc / .usd; another name gets
        the document's own format's suffix) and make it the document's file from now on."""
        path = str(Path(path).expanduser())
        if not path.strip():
            self.error = "not saved: no file name given"
            return False
        if Path(path).suffix.lower() not in (".obj",) + SAVE_USD_SUFFIXES:
            path += self.save_suffix()
        return self._write(path)

    def cancel_save_as(self) -> None:
        self.save_as_path = None
        self._after_save = ()

    def _write(self, path: str) -> bool:
        try:
            notes = save_document(self.mesh, path)
        except Exception as err:        # a bug too is one line (one_line), the edits stay in the journal
            self.error = f"not saved: {one_line(err)}; the file on disk is unchanged"
            self.message = None
            return False
        old_journal = self.journal
        if str(Path(path).resolve()) != str(Path(self.path).resolve()):
            self.path = path
            self.recent.add(path)
            self.journal = Journal(path, beside=not self.is_bundled())
        old_journal.remove()
        self.journal.remove()
        self.history.mark_saved()
        self._journal_first = self._journal_last = None
        self.error, self.save_as_path = None, None
        self.message = "; ".join([f"saved {Path(path).name}"] + notes)
        action, self._after_save = self._after_save, ()
        if action:
            self._continue(action)
        return True

    def tick(self, now: float | None = None) -> None:
        """Once per frame: journal unsaved edits when due (see journal_wait)."""
        now = time.perf_counter() if now is None else now
        wait = self.journal_wait(now)
        if wait is not None and wait <= 0:
            self.flush_journal()

    def journal_wait(self, now: float | None = None) -> float | None:
        """Seconds until the journal is to be written (<= 0: now), None when nothing waits."""
        if self._journal_first is None:
            return None
        now = time.perf_counter() if now is None else now
        due = min(self._journal_last + JOURNAL_QUIET, self._journal_first + JOURNAL_LATEST)
        return due - now

    def flush_journal(self) -> None:
        """Write the recovery file now (or remove it when nothing is unsaved any more)."""
        self._journal_first = self._journal_last = None
        if self.dirty:
            self.journal.write(self.mesh)
        else:
            self.journal.remove()

    def request_close(self) -> bool:
        """The window is asked to close: True when it may; with unsaved edits it asks first."""
        if self.close_confirmed or not self.dirty:
            return True
        self._ask_unsaved(("close",), "close the window")
        return False

    def _ask_unsaved(self, action: tuple, what: str) -> None:
        n = self.history.index
        self.prompt = Prompt("unsaved", f"{Path(self.path).name} has unsaved edits ({n} step{'s' if n != 1 else ''}). "
                             f"Save them before you {what}?",
                             (("save", "Save"), ("discard", "Discard the edits"), ("cancel", "Cancel")), action)

    def _offer_recovery(self) -> None:
        found = find_recovery(self.path)
        if found is None:
            return
        when = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(found.stat().st_mtime))
        self.prompt = Prompt("recover", f"Unsaved edits of {Path(self.path).name} from {when} were kept in "
                             f"{found}. Restore them?",
                             (("restore", "Restore them"), ("discard", "Discard them"), ("keep", "Not now")),
                             path=str(found))

    def answer(self, choice: str) -> None:
        """Answer the prompt: unsaved -> save / discard / cancel; recover -> restore / discard / keep."""
        prompt, self.prompt = self.prompt, None
        if prompt is None:
            return
        if prompt.kind == "unsaved":
            if choice == "save":
                self._after_save = prompt.action
                if self.needs_save_as():
                    self.open_save_as()
                elif not self._write(self.path):
                    self._after_save = ()
            elif choice == "discard":
                self._continue(prompt.action, discard=True)
        elif prompt.kind == "recover":
            if choice == "restore":
                self.restore(prompt.path)
            elif choice == "discard":
                Path(prompt.path).unlink(missing_ok=True)

    def _continue(self, action: tuple, discard: bool = False) -> None:
        if action[0] == "close":
            if discard:
                self.journal.remove()
                self._edits_discarded = True
            self.close_confirmed = True
        elif action[0] == "open":
            if discard:
                self._discarded = self.journal
            self.open(action[1], confirmed=True)

    def restore(self, recovery: str) -> bool:
        """Take the edits kept in a recovery file into the document (one undoable step; unsaved)."""
        from ..mesh.obj import read_obj
        try:
            mesh = read_obj(recovery, sharp_sidecar=False)
        except (SemisharpError, OSError) as err:
            self.error = f"cannot restore: {one_line(err)}"
            return False
        if _same_faces(self.mesh, mesh):
            edges = self.topology.edges
            self._edit("restore the unsaved edits", [
                ("crease", np.arange(len(edges)), _cage_sharpness(mesh, edges)),
                ("vertex", np.arange(mesh.num_vertices), mesh.vertex_sharpness),
                ("hole", np.arange(mesh.num_faces), _hole_flags(mesh)),
                ("move", np.arange(mesh.num_vertices), mesh.positions)])
        else:                            # the model's faces changed since: the recovered mesh as it is
            keep = self.path         # (saved as the extended OBJ: the file's lines are not the recovered faces')
            self._new_document(replace(mesh, source=keep, layout=None), keep, reframe=True)
            self.prompt = None
        if not self.history.dirty:
            self.history.mark_unsaved()
        self.message = f"restored the unsaved edits from {Path(recovery).name}"
        self._journal_first = self._journal_last = time.perf_counter()
        return True

    # ------------------------------------------------------------------ animation

    def animated_positions(self, now: float | None = None) -> np.ndarray:
        """The control positions as the animation deforms them at ``now``: a wave along the
        longest side of the bounding box, displacing the points along the next longest."""
        P = self.mesh.positions
        now = time.perf_counter() if now is None else now
        lo, hi = P.min(0), P.max(0)
        extent = hi - lo
        along, across = np.argsort(extent)[::-1][:2]
        amplitude = WAVE_AMPLITUDE * float(np.linalg.norm(extent))
        phase = 2 * math.pi * ((P[:, along] - lo[along]) / max(extent[along], 1e-12)
                               - (now - self.animation_start) / WAVE_PERIOD)
        out = P.copy()
        out[:, across] += amplitude * np.sin(phase)
        return out

    def set_animate(self, on: bool) -> None:
        if bool(on) != self.view.animate:
            self.view.animate = bool(on)
            self.animation_start = time.perf_counter()
            self.animation_frames.clear()
            self.positions_version += 1          # back to the edited positions when it stops

    # ------------------------------------------------------------------ options

    def set_options(self, half: str, **changes) -> str | None:
        """Change options of one half (S and W are clamped to L); returns the deepest kind of
        change (viewer.options.INVALIDATIONS) or None.  Invalid values raise SemisharpError."""
        old = self.options[half]
        new = old.with_(clamp_levels=True, **changes)
        self.options[half] = new
        kind = new.deepest_change(old)
        if half == "left" and new.scheme != old.scheme and self.mesh is not None:
            self.stats = MeshStats.of(self.mesh, new.scheme)     # extraordinary depends on the scheme
        if kind in TABLE_KINDS and half in self.visible_halves():
            self._request(half)
        return kind

    def edited_halves(self) -> tuple:
        """The halves the panel's option controls edit (split view: left, right or both)."""
        if not self.view.split:
            return HALVES[:1]
        return HALVES if self.view.editing == "both" else (self.view.editing,)

    def step_level(self, steps: int) -> bool:
        """Page Up / Page Down: the level L of the edited halves up or down by ``steps``, within
        [MIN_LEVEL, MAX_LEVEL] (S and W follow L down, as the sliders do); whether one changed."""
        from ..options import MAX_LEVEL, MIN_LEVEL
        changed = False
        for half in self.edited_halves():
            level = self.options[half].level
            new = min(max(level + int(steps), MIN_LEVEL), MAX_LEVEL)
            if new != level:
                self.set_options(half, level=new)
                changed = True
        return changed

    def set_both(self, **changes) -> None:
        """Change options of both halves alike."""
        for half in HALVES:
            self.set_options(half, **changes)

    def apply_preset(self, name: str) -> None:
        """Turn the split view on with one of COMPARE_PRESETS, from the left half's options (turning
        it off gives the single view back as it was, see set_split)."""
        _, _, left, right = next(p for p in COMPARE_PRESETS if p[0] == name)
        if not self.view.split:
            self._remember_single_view()
        base = self.options["left"]
        self.options["right"] = base
        self.set_options("left", **left)
        self.options["right"] = self.options["left"].with_(**right)
        if self._single_view is not None:
            self._single_view.split_left = self.options["left"]
        self.set_split(True)
        self._request("right")
        self.view.editing = "both"

    def set_split(self, on: bool) -> None:
        """Split the view in two halves (or join them); the camera frames the model for the new aspect.

        Joining them gives back the single view the split began from: the options both halves had
        then (except those changed on the left half since, which stay as changed) and, while the
        camera has not moved since the split framed it, the camera as it was."""
        if bool(on) == self.view.split:
            self.view.editing = "both" if on else "left"
            if on:
                self._request("right")
            else:
                self.view.difference = False
            return
        if on:
            if self._single_view is None:
                self._remember_single_view()
            self.request_frame()
            self.view.split = True
            self.view.editing = "both"
            self._request("right")
            return
        self.view.split = False
        self.view.editing = "left"
        self.view.difference = False
        if not self._restore_single_view():
            self.request_frame()

    def _remember_single_view(self) -> None:
        self._single_view = SingleView(dict(self.options), self.options["left"], self.camera.copy(), self.document)

    def _restore_single_view(self) -> bool:
        """Give back the single view remembered when the split began; whether the camera came back too."""
        single, self._single_view = self._single_view, None
        if single is None:
            return False
        now = self.options["left"]
        kept = {f.name: getattr(now, f.name) for f in FIELDS if getattr(now, f.name) != getattr(single.split_left, f.name)}
        target = single.options["left"].with_(clamp_levels=True, **kept)
        self.options["right"] = single.options["right"]
        self.set_options("left", **{f.name: getattr(target, f.name) for f in FIELDS
                                    if getattr(target, f.name) != getattr(now, f.name)})
        if single.document != self.document or (single.framed is not None
                                                 and camera_state(self.camera) != single.framed):
            return False                 # another model, or the user moved the camera in the split view
        cam, saved = self.camera, single.camera
        cam.target, cam.distance, cam.rotation = saved.target.copy(), saved.distance, saved.rotation.copy()
        cam.fov_y, cam.orthographic, cam.radius = saved.fov_y, saved.orthographic, saved.radius
        if self.frame_pending == "frame":
            self.frame_pending = None    # the split's framing, not done yet
        return True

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
            return (time.perf_counter() - self.last_motion >= MOTION_SETTLE and not self.building()
                    and not self.edit_waits_for_screen())
        return mode == "always"

    def edit_waits_for_screen(self) -> bool:
        """Whether the plan of an edit is ready and not drawn yet: that frame is drawn without
        multisampling (twice to four times as fast on a software rasteriser), the next one with."""
        return any(s is not None and s.edit and s.requested_at for s in (self.shown[h] for h in self.visible_halves()))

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
        single = self._single_view
        if single is not None and single.framed is None and self.view.split:
            single.framed = camera_state(self.camera)     # unmoved from here: V gives the old camera back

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
                discarded, self._discarded = self._discarded, None
                if done.error is not None:
                    text = one_line(done.error)    # the reader's errors name the file: not twice
                    named = text.startswith(f"{done.tag}:")
                    self.error = f"cannot open {text}" if named else f"cannot open {done.tag}: {text}"
                else:
                    if discarded is not None:
                        discarded.remove()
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
        """The scene drew this half's newest plan for the first time: note the latency (of an
        edit: the edit latency, from the change to this frame)."""
        shown = self.shown[half]
        if shown is not None and shown.requested_at:
            self.last_latency = time.perf_counter() - shown.requested_at
            shown.requested_at = 0.0
            if shown.edit and shown.generation == self.generation:
                self.last_edit = (self.last_latency, shown.cached)
                if not shown.cached:
                    self.edit_latencies.append(self.last_latency)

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
        """The viewer ends: unsaved edits not discarded are journalled before it returns."""
        if self.dirty and not self._edits_discarded:
            self.journal.write(self.mesh)
        if self.journal is not None:
            self.journal.wait()
        if self._owns_worker:
            self.worker.close()

    # ------------------------------------------------------------------ plans

    def _request(self, half: str, edit: bool = False) -> None:
        key = plan_key(self.options[half], self.mesh)
        wanted = (self.generation, key)
        shown = self.shown[half]
        if shown is not None and (shown.generation, shown.key) == wanted:
            self._wanted[half] = None
            self.worker.cancel(half)
            return
        now = time.perf_counter()
        self._edit_request[half] = edit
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
        document = self._generation_document.get(generation, self.document)
        self.shown[half] = Shown(plan, key, generation, seconds, at, cached,
                                 edit=self._edit_request.get(half, False), document=document)
        self._wanted[half] = None


def _count(n: int, kind: str) -> str:
    plural = {"vertex": "vertices", "edge": "edges", "face": "faces"}[kind]
    return f"{n} {kind if n == 1 else plural}"


def _same_faces(a: Mesh, b: Mesh) -> bool:
    return (a.num_vertices == b.num_vertices and np.array_equal(a.face_offsets, b.face_offsets)
            and np.array_equal(a.face_indices, b.face_indices))


def _cage_sharpness(mesh: Mesh, edges: np.ndarray) -> np.ndarray:
    """(E,) float32 crease sharpness of ``mesh`` on the cage's edges (0 where none)."""
    from ..indexing import find_edges
    out = np.zeros(len(edges), np.float32)
    pos, found = find_edges(edges, mesh.crease_edges, mesh.num_vertices)
    np.maximum.at(out, pos[found], np.asarray(mesh.crease_sharpness, np.float32)[found])
    return out


def _hole_flags(mesh: Mesh) -> np.ndarray:
    flags = np.zeros(mesh.num_faces, bool)
    flags[np.asarray(mesh.holes, np.int64)] = True
    return flags


def _control_cage(mesh: Mesh):
    """(edges (E, 2), sharpness (E,)) of the control cage."""
    try:
        from ..subdiv.cage import control_cage
        cage = control_cage(mesh)
        return cage.edges, cage.sharpness
    except ImportError:
        from ..gpu.render import cage_arrays
        return cage_arrays(mesh)
