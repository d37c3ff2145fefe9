"""The viewer's document room: the control mesh being edited, its selection and its undo history.

No GL, no ImGui, no files, no plans.  ``Document`` owns the EditedMesh (the sharpness of every
cage edge and vertex, the hole flags, the control positions; viewer/app/edits.py) with its History
of undoable steps, the cage's topology for picking (viewer/app/picking.py), the selection (edges,
vertices or faces of the cage, in the view's selection mode), and what derives from the content:
the Mesh the plan builder reads, the cage's drawn sharpness, the status numbers (``MeshStats``)
and the *generation*: the same sharpness and holes of one document give the same generation, so
that undo finds the plan it had in the plans' cache.

Every change goes through ``edit`` (one undoable step per gesture) and ends in ``on_edit(kinds)``,
which the ViewerState sets to say what the change invalidates elsewhere (new plans for
sharpness and holes, an upload of control positions for moves, the journal).

A scene is one Document per mesh (viewer/app/outline.py) sharing one History: each step is owned
by the document it changed, and undo / redo tell each owner what changed.  A document that must not
be edited (an instance: it shares its prototype's topology) has ``read_only``, the one line an
edit is refused with (``on_refused``).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from ..mesh.mesh import INFINITE_SHARPNESS, Mesh
from .edits import SHARPNESS_STEP, EditedMesh, History, clamp_sharpness, sharpness_text
from .picking import MODES as SELECTION_MODES
from .picking import CageTopology, Hit

SHARPNESS_KINDS = frozenset({"crease", "vertex", "hole"})   # edits that change the plan (not moves)
_NUMBERS = itertools.count(1)    # document numbers, unique in the process (a scene's meshes have one each)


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


class Document:
    """The edited control mesh, its selection and history (see the module docstring).

    ``view`` is the object whose ``selection_mode`` says what the selection holds (the
    ViewerState's ViewSettings); ``scheme()`` the scheme the status numbers count extraordinary
    vertices for (the left half's)."""

    def __init__(self, view, scheme: Callable[[], str | None] = lambda: None):
        self.view = view
        self.scheme = scheme
        self.mesh: Mesh | None = None
        self.number = 0                      # bumped per document (file opened)
        self.generation = 0
        self.stats: MeshStats | None = None
        self.edited: EditedMesh | None = None
        self.history: History | None = None
        self.topology: CageTopology | None = None
        self.cage_edges = None               # (edges (E, 2), sharpness (E,)) of the control mesh
        self.cage_version = 0                # bumped when the cage's sharpness changes
        self.positions_version = 0           # bumped when control positions change (vertex edits)
        self.selection = np.zeros(0, np.int64)  # ids of the selected elements (of view.selection_mode)
        self.hover: Hit | None = None        # what a click would pick now
        self.on_edit: Callable[[set], None] = lambda kinds: None
        self.read_only: str | None = None    # why this document cannot be edited (None: it can)
        self.on_refused: Callable[[str], None] = lambda text: None
        self._generations: dict = {}         # (document, sharpness digest) -> generation
        self._generation_counter = 0

    # ------------------------------------------------------------------ content

    def start(self, mesh: Mesh, history: History | None = None, read_only: str | None = None) -> None:
        """A new document of ``mesh``: a fresh history (or a scene's shared ``history``), no selection."""
        self.mesh = mesh
        self.number = next(_NUMBERS)
        self.read_only = read_only
        edges, sharpness = control_cage_arrays(mesh)
        self.edited = EditedMesh(mesh, edges, sharpness)
        self.history = History(self.edited) if history is None else history
        self.topology = CageTopology.of(mesh, edges)
        self.selection = np.zeros(0, np.int64)
        self.hover = None
        self.cage_edges = (edges, np.asarray(sharpness, np.float32).copy())
        self.cage_version += 1
        self.stats = MeshStats.of(mesh, self.scheme())
        self._set_generation()

    def count_again(self) -> None:
        """The scheme the status numbers are for changed (extraordinary depends on it)."""
        if self.mesh is not None:
            self.stats = MeshStats.of(self.mesh, self.scheme())

    def same_faces(self, mesh: Mesh) -> bool:
        """Whether ``mesh`` has this document's faces (so that it can be taken in as an edit)."""
        return self.edited is not None and same_faces(self.mesh, mesh)

    def take_content(self, label: str, mesh: Mesh) -> bool:
        """Take the sharpness, holes and positions of ``mesh`` (of the same faces) as one step."""
        edges = self.topology.edges
        return self.edit(label, [("crease", np.arange(len(edges)), cage_sharpness(mesh, edges)),
                                 ("vertex", np.arange(mesh.num_vertices), mesh.vertex_sharpness),
                                 ("hole", np.arange(mesh.num_faces), hole_flags(mesh)),
                                 ("move", np.arange(mesh.num_vertices), mesh.positions)])

    def _set_generation(self) -> None:
        """The generation of the document's current content: the same sharpness and holes give
        the same generation (and so the cached plan) again."""
        key = (self.number, self.edited.sharpness_key())
        if key not in self._generations:
            self._generation_counter += 1
            self._generations[key] = self._generation_counter
        self.generation = self._generations[key]

    # ------------------------------------------------------------------ selection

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
                 f"on {count_text(len(self.selection), mode)}")
        return self.edit(label, [(kind, self.selection, value)], gesture)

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
                 f"on {count_text(len(self.selection), mode)}")
        return self.edit(label, [(kind, self.selection, new)])

    def set_holes(self, on: bool | None = None) -> bool:
        """Make the selected faces holes (``on`` None: toggle: holes unless all are holes already)."""
        if self.view.selection_mode != "face" or not len(self.selection):
            return False
        if on is None:
            on = not self.edited.get("hole", self.selection).all()
        label = f"{'hole' if on else 'no hole'} on {count_text(len(self.selection), 'face')}"
        return self.edit(label, [("hole", self.selection, bool(on))])

    def set_sharpness_values(self, kind: str, ids, values, gesture=None) -> bool:
        """Set the ``kind`` ("crease" or "vertex") sharpness of elements ``ids`` to ``values`` (one
        each, clamped to [0, 10]): what cancelling a crease gesture puts back (the same gesture
        key, so that one that ends where it began leaves no step)."""
        values = np.clip(np.asarray(values, np.float32), 0.0, float(INFINITE_SHARPNESS))
        ids = np.asarray(ids, np.int64)
        mode = "edge" if kind == "crease" else "vertex"
        return self.edit(f"{'sharpness' if kind == 'crease' else 'vertex sharpness'} on {count_text(len(ids), mode)}",
                         [(kind, ids, values)], gesture)

    def move_vertices(self, ids, positions, gesture=None) -> bool:
        """Move control vertices ``ids`` to ``positions`` (k, 3); one undo step per ``gesture``."""
        ids = np.asarray(ids, np.int64)
        return self.edit(f"move {count_text(len(ids), 'vertex')}", [("move", ids, positions)], gesture)

    def set_positions(self, positions: np.ndarray) -> None:
        """New control positions, same topology and sharpness (an undoable move of every vertex):
        no new tables, only the control positions are uploaded."""
        positions = np.asarray(positions, np.float64)
        if positions.shape != self.mesh.positions.shape:
            raise ValueError("control positions of another shape")
        self.edit("move the vertices", [("move", np.arange(len(positions)), positions)])

    def end_gesture(self) -> None:
        """A drag (slider, move) ended: the next change is a new undo step."""
        if self.history is not None:
            self.history.end_gesture()

    def undo(self) -> bool:
        return self.goto(self.history.index - 1)

    def redo(self) -> bool:
        return self.goto(self.history.index + 1)

    def goto(self, index: int) -> bool:
        """Undo or redo to the state after ``index`` steps (the panel's history list)."""
        self.end_gesture()
        before = self.history.index
        steps = self.history.walk(index)
        if self.history.index == before:
            return False
        changed: dict = {}                   # owner -> kinds (a scene's history walks several meshes)
        for step in steps:
            owner = step.owner if step.owner is not None else self
            changed.setdefault(owner, set()).update(step.kinds)
        for owner, kinds in changed.items():
            owner._edited(kinds)
        return True

    def edit(self, label: str, items, gesture=None) -> bool:
        """Apply ``items`` ((kind, ids, values), ...) as one undoable step (per ``gesture``); a
        read-only document refuses it (``on_refused`` with the reason)."""
        if self.read_only is not None:
            self.on_refused(self.read_only)
            return False
        if not self.history.change_many(label, items, gesture, target=self.edited, owner=self):
            return False
        self._edited({kind for kind, _, _ in items})
        return True

    def _edited(self, kinds: set) -> None:
        """Derive what the changed kinds of edit change here, then say so (``on_edit``)."""
        if kinds & SHARPNESS_KINDS:
            self.mesh = self.edited.mesh()
            self.cage_edges = (self.topology.edges, self.edited.arrays["crease"].copy())
            self.cage_version += 1
            self.stats = MeshStats.of(self.mesh, self.scheme())
            self._set_generation()
        elif "move" in kinds:
            self.mesh = replace(self.mesh, positions=self.edited.positions.copy())
        if "move" in kinds:
            self.positions_version += 1
        self.on_edit(kinds)


def count_text(n: int, kind: str) -> str:
    plural = {"vertex": "vertices", "edge": "edges", "face": "faces"}[kind]
    return f"{n} {kind if n == 1 else plural}"


def same_faces(a: Mesh, b: Mesh) -> bool:
    return (a.num_vertices == b.num_vertices and np.array_equal(a.face_offsets, b.face_offsets)
            and np.array_equal(a.face_indices, b.face_indices))


def cage_sharpness(mesh: Mesh, edges: np.ndarray) -> np.ndarray:
    """(E,) float32 crease sharpness of ``mesh`` on the cage's edges (0 where none)."""
    from ..indexing import find_edges
    out = np.zeros(len(edges), np.float32)
    pos, found = find_edges(edges, mesh.crease_edges, mesh.num_vertices)
    np.maximum.at(out, pos[found], np.asarray(mesh.crease_sharpness, np.float32)[found])
    return out


def hole_flags(mesh: Mesh) -> np.ndarray:
    flags = np.zeros(mesh.num_faces, bool)
    flags[np.asarray(mesh.holes, np.int64)] = True
    return flags


def control_cage_arrays(mesh: Mesh):
    """(edges (E, 2), sharpness (E,)) of the control cage (viewer.subdiv.cage)."""
    from ..subdiv.cage import control_cage
    cage = control_cage(mesh)
    return cage.edges, cage.sharpness
