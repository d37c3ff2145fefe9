"""The viewer's application state: a thin facade over three rooms, and the view they are shown in.

No GL and no ImGui here: the window (viewer/app/window.py) draws this state with viewer/app/scene.py
and edits it through the actions below, from its input handlers and from the panel; tests drive the
same actions.  The state is cut in rooms, each with one owner:

* the document (viewer/app/document.py, ``state.doc``): the mesh being edited, the selection,
  sharpness, holes, moves and the undo history, and the generation of its content;
* files (viewer/app/files.py, ``state.files``): the document's file, opening, saving, the
  recovery journal and the prompts;
* plans (viewer/app/plans.py, ``state.plans``): the plan each half wants, the cache, the worker
  thread that builds them, what is shown and its latency to the screen.

``ViewerState`` keeps the view (camera, ViewSettings, the split view, animation, framing,
screenshots), reads its attributes of old through to the rooms (``state.mesh``, ``state.journal``,
``state.shown``, ...) and wires the rooms together: an edit of the document asks for new plans
and notes the change for the journal; a file read becomes a new document.

Scenes.  The model is a list of meshes (``entries``, viewer/app/outline.py MeshEntry): one for an
OBJ file, one per drawn mesh of a USD scene (``usd``: the viewer.mesh.scene.Scene read), each with
its own document and plans (the instances of one prototype share the plans of its first mesh), the
documents sharing one History.  One of them is *selected* (``selected``): ``state.doc`` and
``state.plans`` are its rooms, so the selection and edit tools act on it; picking an element of
another mesh selects that mesh.  An edit asks for the edited mesh's plans only; an option change
for every mesh's.  A mesh can be hidden (``set_visible``): it is neither drawn nor picked.

Time.  One clock (viewer/app/clock.py; ``time.perf_counter`` unless one is passed in) is shared
by the state, its rooms and the worker it makes: the motion settle, the journal's debounce, the
animation and the latency statistics all read it, so tests advance a clock instead of sleeping.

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
"left" is the one a single view shows.  A sharpness or hole edit asks for new plans as an option
change does; the plan builder keeps the topology, and a plan is keyed by the document's content,
so undo finds the plan it had in the cache.  A move only uploads control positions.  Unsaved edits
are journalled to a recovery file; saving, closing and opening another file with unsaved edits go
through a prompt (``prompt``, answered with ``answer``).
"""

from __future__ import annotations

import functools
import itertools
import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..gpu.camera import HOME_VIEW, OrbitCamera
from ..mesh.mesh import Mesh
from ..options import FIELDS, Options
from .clock import Clock, default_clock
from .document import SHARPNESS_KINDS, Document, MeshStats, count_text
from .files import JOURNAL_LATEST, JOURNAL_QUIET, Files, Prompt
from .outline import INSTANCE_READ_ONLY, MeshEntry, outline
from .plans import EDIT_HISTORY, HALVES, NOT_IN_PLAN, PLAN_CACHE_SIZE, Plans, Shown, plan_key
from .recent import RecentFiles
from .status import Status, one_line
from .worker import Worker

__all__ = ["ANTIALIAS", "COMPARE_PRESETS", "EDIT_HISTORY", "FRAME_HISTORY", "HALVES", "JOURNAL_LATEST",
           "JOURNAL_QUIET", "MOTION_SETTLE", "MeshStats", "NOT_IN_PLAN", "PLAN_CACHE_SIZE", "Prompt",
           "REFINEMENT", "Shown", "SingleView", "TABLE_KINDS", "ViewSettings", "ViewerState", "WAVE_AMPLITUDE",
           "WAVE_PERIOD", "ZOOM_PER_SCROLL_STEP", "camera_state", "one_line", "plan_key"]

FRAME_HISTORY = 240          # frame times kept for the plot
ZOOM_PER_SCROLL_STEP = 0.85  # one wheel notch (trackpads send fractions of it)
ANTIALIAS = ("when still", "always", "off")   # 4x multisampling of the 3D view
MOTION_SETTLE = 0.2          # seconds after the last camera motion before "when still" multisamples
WAVE_PERIOD = 2.0            # seconds per period of the animation's wave
WAVE_AMPLITUDE = 0.04        # of the model's bounding-box diagonal

# what a change of each kind of option needs (viewer.options.INVALIDATIONS)
TABLE_KINDS = ("refinement", "plan")
REFINEMENT = tuple(f.name for f in FIELDS if f.invalidates == "refinement")

# One click presets of the split view: (name, what the panel calls it, left changes, right changes).
COMPARE_PRESETS = (
    ("variants", "Variant A | B", {"variant": "A"}, {"variant": "B"}),
    ("limit-blended", "Limit | blended normals", {"normals": "limit"}, {"normals": "blended"}),
    ("subdivided-blended", "Subdivided | blended", {"normals": "subdivided"}, {"normals": "blended"}),
)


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
    reduce_while_moving: bool = True    # interactive frames at a reduced resolution (ViewerState.interactive_now)
    animate: bool = False               # deform the control points over time (a wave)

    def light(self) -> tuple:
        """The unit light (and isophote) direction in view space."""
        az, el = math.radians(self.light_azimuth), math.radians(self.light_elevation)
        return (math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az))


def _room_attribute(room: str, name: str, writable: bool = True) -> property:
    """An attribute of a room, read (and set) through the facade: ``state.mesh`` is ``state.doc.mesh``."""
    def get(self):
        return getattr(getattr(self, room), name)

    def put(self, value):
        setattr(getattr(self, room), name, value)
    return property(get, put if writable else None, doc=f"``{room}.{name}``")


def _room_action(room: str, cls, name: str):
    """A method of a room, called through the facade (same signature and docstring)."""
    @functools.wraps(getattr(cls, name))
    def call(self, *args, **kwargs):
        return getattr(getattr(self, room), name)(*args, **kwargs)
    return call


class ViewerState:
    """The view of a document, and the facade of its rooms; see the module docstring."""

    def __init__(self, mesh, path: str, options: Options, cage: bool = False,
                 worker: Worker | None = None, recent: RecentFiles | None = None,
                 plan_builder=None, clock: Clock = default_clock):
        self.clock = clock
        self._owns_worker = worker is None
        worker = worker if worker is not None else Worker(clock=clock)
        self.options = {half: options.validated(clamp_levels=True) for half in HALVES}
        self.camera = OrbitCamera()
        self.camera.set_view(*HOME_VIEW)
        self.view = ViewSettings(cage=bool(cage))
        self.status = Status()
        self._plan_slots = itertools.count(1)       # worker slot prefixes of the scene's other meshes
        self.model = 0                               # bumped per model (file) shown
        first = Document(self.view, scheme=self._scheme)
        self.entries: list[MeshEntry] = [MeshEntry("", first, Plans(worker, clock, plan_builder))]
        self.selected = 0                            # the entry the selection and edit tools act on
        self.usd = None                              # the viewer.mesh.scene.Scene shown, None for one mesh
        self.outline: list = []                      # the outliner's tree (outline.Node roots) of a scene
        self._wire(first)
        self.files = Files(lambda: self.doc, self.status, worker,
                           recent if recent is not None else RecentFiles.default(), clock, self._new_document,
                           model=self._model)
        self.frame_pending: str | None = None  # "home" (a new model) or "frame" (F): when a plan is on screen
        self.screenshot_requests: list = []  # paths (None: next to the model) to save after drawing
        self.frame_times = deque(maxlen=FRAME_HISTORY)  # seconds
        self.view_rect = (0.0, 0.0, 1.0, 1.0)   # the 3D view in window coordinates (x, y, w, h; y down)
        self.last_motion = float("-inf")        # the clock at the last camera motion
        self.interactive_picture = (0, 1.0)     # (levels coarser, linear scale) the window draws at now
        self.gpu_name = ""
        self.animation_start = clock()
        self.animation_frames = deque(maxlen=60)           # frame seconds while animating
        self._single_view: SingleView | None = None   # what turning the split view off gives back
        self.set_mesh(mesh, path)
        self.recent.add(path)

    # ------------------------------------------------------------------ the rooms, read through

    @property
    def doc(self) -> Document:
        """The selected mesh's document."""
        return self.entries[self.selected].doc

    @property
    def plans(self) -> Plans:
        """The selected mesh's plans (its prototype's)."""
        return self.entries[self.selected].plans

    def _scheme(self):
        return self.options["left"].scheme

    def _wire(self, doc: Document) -> None:
        doc.on_edit = lambda kinds, d=doc: self._edited(kinds, d)
        doc.on_refused = self._refused

    def _refused(self, text: str) -> None:
        self.status.error = text
        self.status.message = None

    def _model(self):
        """(the USD scene shown or None, the entries): what the files room saves and journals."""
        return self.usd, self.entries

    error = _room_attribute("status", "error")      # the last failure (load, build, save), one line
    message = _room_attribute("status", "message")  # the last success worth saying (screenshot saved)

    mesh = _room_attribute("doc", "mesh")
    document = _room_attribute("doc", "number")     # the document being edited (bumped per file opened)
    generation = _room_attribute("doc", "generation")
    stats = _room_attribute("doc", "stats")
    edited = _room_attribute("doc", "edited")
    history = _room_attribute("doc", "history")
    topology = _room_attribute("doc", "topology")
    selection = _room_attribute("doc", "selection")
    hover = _room_attribute("doc", "hover")
    cage_edges = _room_attribute("doc", "cage_edges")
    cage_version = _room_attribute("doc", "cage_version")
    positions_version = _room_attribute("doc", "positions_version")
    dirty = _room_attribute("doc", "dirty", writable=False)

    path = _room_attribute("files", "path")
    recent = _room_attribute("files", "recent")
    journal = _room_attribute("files", "journal")
    loading = _room_attribute("files", "loading")
    prompt = _room_attribute("files", "prompt")
    save_as_path = _room_attribute("files", "save_as_path")
    close_confirmed = _room_attribute("files", "close_confirmed")
    _edits_discarded = _room_attribute("files", "edits_discarded")

    worker = _room_attribute("plans", "worker", writable=False)
    shown = _room_attribute("plans", "shown", writable=False)
    _plan_builder = _room_attribute("plans", "builder")
    last_latency = _room_attribute("plans", "last_latency")
    edit_latencies = _room_attribute("plans", "edit_latencies", writable=False)
    last_edit = _room_attribute("plans", "last_edit")

    # the document's actions
    set_selection_mode = _room_action("doc", Document, "set_selection_mode")
    cycle_selection_mode = _room_action("doc", Document, "cycle_selection_mode")
    element_count = _room_action("doc", Document, "element_count")
    select_all = _room_action("doc", Document, "select_all")
    select_none = _room_action("doc", Document, "select_none")
    select_ids = _room_action("doc", Document, "select_ids")
    selection_values = _room_action("doc", Document, "selection_values")
    selected_vertices = _room_action("doc", Document, "selected_vertices")
    set_sharpness = _room_action("doc", Document, "set_sharpness")
    nudge_sharpness = _room_action("doc", Document, "nudge_sharpness")
    set_holes = _room_action("doc", Document, "set_holes")
    set_sharpness_values = _room_action("doc", Document, "set_sharpness_values")
    move_vertices = _room_action("doc", Document, "move_vertices")
    set_positions = _room_action("doc", Document, "set_positions")
    end_gesture = _room_action("doc", Document, "end_gesture")

    # the files' actions
    open = _room_action("files", Files, "open")
    is_bundled = _room_action("files", Files, "is_bundled")
    needs_save_as = _room_action("files", Files, "needs_save_as")
    save_suffix = _room_action("files", Files, "save_suffix")
    suggested_save_path = _room_action("files", Files, "suggested_save_path")
    save_notice = _room_action("files", Files, "save_notice")
    save = _room_action("files", Files, "save")
    open_save_as = _room_action("files", Files, "open_save_as")
    save_as = _room_action("files", Files, "save_as")
    cancel_save_as = _room_action("files", Files, "cancel_save_as")
    tick = _room_action("files", Files, "tick")
    journal_wait = _room_action("files", Files, "journal_wait")
    flush_journal = _room_action("files", Files, "flush_journal")
    request_close = _room_action("files", Files, "request_close")
    answer = _room_action("files", Files, "answer")
    restore = _room_action("files", Files, "restore")
    screenshot_path = _room_action("files", Files, "screenshot_path")

    @property
    def selection_mode(self) -> str:
        return self.view.selection_mode

    def select_sharp_edges(self, add: bool = False) -> int:
        """Ctrl+E: select the edges whose crease sharpness is above 0 (the selection mode becomes
        edges); ``add``: add them to the selection.  Returns how many are sharp."""
        n = self.doc.select_sharp_edges(add)
        self.message = f"{count_text(n, 'edge')} with sharpness above 0" + (" added" if add else " selected")
        return n

    def _builder(self):
        """The plan builder the worker runs (viewer.shading.build.PlanBuilder().build unless given)."""
        return self.plans.build_function()

    # ------------------------------------------------------------------ the document, wired

    def set_mesh(self, mesh, path: str | None = None, reframe: bool = True) -> None:
        """Show another control mesh: a file just read (``path``) starts a new document (a
        viewer.mesh.scene.Scene: one per mesh, see set_scene); the current one with other
        sharpness, holes or positions (same faces, no path) is one undoable edit of it.  New plans
        are requested for the shown halves; the old surface stays on screen until they arrive."""
        from ..mesh.scene import Scene
        if isinstance(mesh, Scene):
            self.set_scene(mesh, path, reframe)
            return
        if path is None and self.doc.same_faces(mesh):
            self.doc.take_content("set the mesh", mesh)
            if reframe:
                self.frame_pending = "home"
            return
        self._new_document(mesh, path, reframe)

    def _new_document(self, mesh: Mesh, path: str | None, reframe: bool) -> None:
        self._keep_entries([self.entries[0]])
        self.usd, self.outline = None, []
        self.files.start(path)
        self.doc.start(mesh)
        self._shown_model(reframe)

    def set_scene(self, scene, path: str | None = None, reframe: bool = True) -> None:
        """Show a USD scene (viewer.mesh.scene.Scene) read from ``path``: one document per mesh
        sharing one history, one Plans per prototype (its instances share the plan; instances are
        read-only), every mesh shown, the first selected."""
        first = self.entries[0]
        self._keep_entries([first])
        entries, owners, history = [], {}, None
        for i, placed in enumerate(scene.meshes):
            doc = first.doc if i == 0 else Document(self.view, scheme=self._scheme)
            self._wire(doc)
            owner = owners.get(placed.prototype)
            if owner is not None:
                plans = owner.plans
            elif i == 0:
                plans = first.plans
            else:
                plans = Plans(self.worker, self.clock, self.plans.builder, prefix=f"m{next(self._plan_slots)}:")
            read_only = INSTANCE_READ_ONLY.format(path=placed.path) if placed.instancer is not None else None
            doc.start(placed.mesh, history=history, read_only=read_only)
            history = doc.history
            entry = MeshEntry(placed.path, doc, plans, placed, owner)
            owners.setdefault(placed.prototype, entry)
            entries.append(entry)
        self.entries, self.selected = entries, 0
        self.usd = scene
        self.outline = outline([e.path for e in entries])
        self.files.start(path)
        self._shown_model(reframe)
        note = scene.skipped_note()
        if note:
            self.message = note

    def _keep_entries(self, keep: list) -> None:
        """Only ``keep`` stay: the builds the others wait for are dropped."""
        kept = {id(e.plans) for e in keep}
        for entry in self.entries:
            if id(entry.plans) not in kept:
                entry.plans.cancel()
        self.entries, self.selected = list(keep), 0

    def _shown_model(self, reframe: bool) -> None:
        """A new model is in the entries: framed, its plans asked for, a recovery file offered."""
        self.model += 1
        if reframe:
            self.frame_pending = "home"
        for half in self.visible_halves():
            self._request(half)
        self.files.offer_recovery()

    def _edited(self, kinds: set, doc: Document | None = None) -> None:
        """What the changed kinds of edit of ``doc`` (default: the selected mesh's) invalidate
        beyond the document: its plans (sharpness, holes; the other meshes keep theirs), cheap
        frames while a drag goes on; the change is noted for the journal."""
        entry = self.entry_of(doc) if doc is not None else self.entries[self.selected]
        if kinds & SHARPNESS_KINDS:
            for half in self.visible_halves():
                self._request(half, edit=True, entry=entry.plan_owner)
            self.note_motion()                   # a slider drag: cheap frames until it rests
        if "move" in kinds:
            self.note_motion()                   # frames of a drag are drawn as fast as they can be
        self.message = None
        self.files.note_change()

    def _request(self, half: str, edit: bool = False, entry: MeshEntry | None = None) -> None:
        """Ask for ``half``'s plan of ``entry`` (default: of every mesh, once per prototype)."""
        for owner in ([entry] if entry is not None else self.plan_owners()):
            doc = owner.doc
            owner.plans.request(half, self.options[half], doc.mesh, doc.generation, doc.number, edit)

    def plan_owners(self) -> list:
        """The entries plans are requested for: one per prototype."""
        return [e for e in self.entries if e.owner is None]

    def entry_of(self, doc: Document) -> MeshEntry:
        return next(e for e in self.entries if e.doc is doc)

    def name_of(self, doc) -> str:
        """The name of the mesh whose document ``doc`` is (the last part of its prim path)."""
        entry = next((e for e in self.entries if e.doc is doc), None)
        return entry.name if entry is not None else ""

    def undo(self) -> bool:
        return self.goto(self.history.index - 1)

    def redo(self) -> bool:
        return self.goto(self.history.index + 1)

    def goto(self, index: int) -> bool:
        """Undo or redo to the state after ``index`` steps (the panel's history list); in a scene
        the mesh of the last step undone or redone becomes the selected one (the edit is seen)."""
        before = self.history.index
        if not self.doc.goto(index):
            return False
        history = self.history
        if self.is_scene:
            step = history.steps[history.index] if history.index < before else history.steps[history.index - 1]
            mesh = next((i for i, e in enumerate(self.entries) if e.doc is step.owner), None)
            if mesh is not None:
                self.select_mesh(mesh)
        return True

    # ------------------------------------------------------------------ the scene's meshes

    @property
    def is_scene(self) -> bool:
        """Whether a USD scene is shown (its meshes in the outliner), not one mesh."""
        return self.usd is not None

    @property
    def selected_entry(self) -> MeshEntry:
        return self.entries[self.selected]

    def select_mesh(self, index: int) -> None:
        """Make mesh ``index`` the one the selection and edit tools act on."""
        index = int(index)
        if not 0 <= index < len(self.entries):
            raise ValueError(f"no mesh {index} (the scene has {len(self.entries)})")
        if index != self.selected:
            self.doc.end_gesture()
            self.doc.hover = None
            self.selected = index

    def set_visible(self, indices, on: bool) -> None:
        """Show or hide the meshes ``indices`` (an outliner row's: a mesh or a group)."""
        for i in indices:
            self.entries[int(i)].visible = bool(on)

    def visible_entries(self) -> list:
        """(index, entry) of the meshes drawn and picked."""
        return [(i, e) for i, e in enumerate(self.entries) if e.visible]

    def mesh_label(self) -> str:
        """The selected mesh as the panel and the status area name it ('' for one mesh)."""
        if not self.is_scene:
            return ""
        entry = self.selected_entry
        return entry.path + (" (instance)" if entry.instance else "")

    def select(self, hit=None, toggle: bool = False, loop: bool = False) -> None:
        """A click (see Document.select); a hit on another mesh selects that mesh first."""
        if hit is not None and getattr(hit, "mesh", None) is not None and hit.mesh != self.selected:
            self.select_mesh(hit.mesh)
            toggle = False
        self.doc.select(hit, toggle, loop)

    def select_linked(self, hit=None) -> int:
        """L (see Document.select_linked); a hit on another mesh selects that mesh first."""
        if hit is not None and getattr(hit, "mesh", None) is not None and hit.mesh != self.selected:
            self.select_mesh(hit.mesh)
        return self.doc.select_linked(hit)

    # ------------------------------------------------------------------ animation

    def animated_positions(self, now: float | None = None) -> np.ndarray:
        """The control positions as the animation deforms them at ``now`` (the clock's): a wave
        along the longest side of the bounding box, displacing the points along the next longest."""
        P = self.mesh.positions
        now = self.clock() if now is None else now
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
            self.animation_start = self.clock()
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
        if half == "left" and new.scheme != old.scheme:
            self.doc.count_again()                               # extraordinary depends on the scheme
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
        self._single_view = SingleView(dict(self.options), self.options["left"], self.camera.copy(), self.model)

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
        if single.document != self.model or (single.framed is not None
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
        self.last_motion = self.clock()

    def multisample_now(self) -> bool:
        """Whether this frame's 3D view is to be multisampled (ViewSettings.antialias): "when still"
        leaves it out while the camera moves and while tables are built (cheaper frames leave the
        worker more of the processor)."""
        mode = self.view.antialias
        if mode == "when still":
            return (self.clock() - self.last_motion >= MOTION_SETTLE and not self.building()
                    and not self.edit_waits_for_screen())
        return mode == "always"

    def interactive_now(self) -> bool:
        """Whether this frame is an interactive one (ViewSettings.reduce_while_moving): the camera
        moved or a slider dragged less than MOTION_SETTLE ago, or an edit's new plan waits for the
        screen.  The window then draws the 3D view at a reduced resolution that keeps it at 20
        frames a second or more (viewer/app/scene.py), and the full picture once still."""
        if not self.view.reduce_while_moving or self.view.animate:
            return False
        return self.clock() - self.last_motion < MOTION_SETTLE or self.edit_waits_for_screen()

    def interactive_note(self) -> str | None:
        """What the status area says while the picture is reduced (None: the full picture)."""
        steps, factor = self.interactive_picture
        if not steps and factor >= 1.0:
            return None
        parts = ([f"{steps} level{'s' if steps > 1 else ''} coarser"] if steps else []) \
            + ([f"{factor * 100:.0f}% resolution"] if factor < 1.0 else [])
        return f"moving: {', '.join(parts)}; the full picture when still"

    def edit_waits_for_screen(self) -> bool:
        """Whether the plan of an edit is ready and not drawn yet: that frame is drawn without
        multisampling (twice to four times as fast on a software rasteriser), the next one with."""
        halves = self.visible_halves()
        return any(e.plans.edit_waits_for_screen(halves) for e in self.plan_owners())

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

    # ------------------------------------------------------------------ per frame

    def poll(self) -> None:
        """Take what the worker finished (called once per frame, never waits)."""
        for done in self.worker.poll():
            if done.slot == "load":
                mesh = self.files.loaded(done)
                if mesh is not None:
                    self.set_mesh(mesh, done.tag)
                    self.recent.add(done.tag)
                    self.error = None
                continue
            plans = next((e.plans for e in self.plan_owners() if e.plans.owns(done.slot)), None)
            if plans is None:
                continue                         # a build for a mesh no longer shown
            error = plans.finished(done)
            if error is not None:
                self.error = error

    def building(self) -> list:
        """The halves whose requested plan is not on screen yet, of any mesh (and 'file' while
        reading one)."""
        out = ["file"] if self.loading else []
        halves = self.visible_halves()
        waiting = {h for e in self.plan_owners() for h in e.plans.waiting(halves)}
        return out + [h for h in halves if h in waiting]

    def plan_drawn(self, half: str, mesh: int | None = None) -> None:
        """The scene drew this half's newest plan of mesh ``mesh`` (default: the selected one) for
        the first time: note the latency (of an edit: the edit latency, from the change to this
        frame)."""
        entry = self.entries[self.selected if mesh is None else mesh]
        entry.plans.drawn(half, entry.plan_owner.doc.generation)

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
        self.files.close()
        if self._owns_worker:
            self.worker.close()
