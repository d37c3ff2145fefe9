"""Edits of the control mesh and their history: no GL, no ImGui, no files.

``EditedMesh`` keeps what the viewer lets a user change as flat arrays: the crease sharpness of
every cage edge (level-0 edge order, viewer.subdiv.cage), the vertex sharpness (``t corner``) of
every vertex, a hole flag per face and the control positions.  ``mesh()`` gives the Mesh the plan
builder reads (the nonzero sharpness as crease edges, exactly as the OBJ reader lists them).
Sharpness is float32, as in the file format; 10 or more is infinitely sharp.

``History`` applies changes to an EditedMesh and keeps them as undoable steps: one step per
gesture (a slider drag, a key press, a move, a restore), so undo goes back over a whole drag at
once.  ``dirty`` says whether the steps applied differ from the ones last saved.  A scene's meshes
share one History: each change names the EditedMesh it changes (``target``) and each step its
``owner`` (the mesh's document), so undo and redo walk one list across the meshes.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace

import numpy as np

from ..mesh.mesh import INFINITE_SHARPNESS, Mesh

KINDS = ("crease", "vertex", "hole", "move")     # edge sharpness, vertex sharpness, hole flag, position
SHARPNESS_STEP = np.float32(0.5)                 # the + / - keys


def clamp_sharpness(value) -> np.float32:
    """A sharpness as the file stores it: float32 in [0, 10] (10 = infinitely sharp)."""
    v = float(value)
    if not np.isfinite(v):
        v = float(INFINITE_SHARPNESS) if v > 0 else 0.0
    return np.float32(min(max(v, 0.0), float(INFINITE_SHARPNESS)))


class EditedMesh:
    """The edited control mesh (see the module docstring); ``edges`` (E, 2): the cage's edges."""

    def __init__(self, mesh: Mesh, edges: np.ndarray, edge_sharpness: np.ndarray):
        self.base = mesh
        self.edges = np.asarray(edges, np.int64).reshape(-1, 2)
        self.arrays = {
            "crease": np.asarray(edge_sharpness, np.float32).copy(),
            "vertex": np.asarray(mesh.vertex_sharpness, np.float32).copy(),
            "hole": np.zeros(mesh.num_faces, bool),
            "move": np.asarray(mesh.positions, np.float64).copy(),
        }
        self.arrays["hole"][np.asarray(mesh.holes, np.int64)] = True

    def get(self, kind: str, ids) -> np.ndarray:
        return self.arrays[kind][np.asarray(ids, np.int64)].copy()

    def set(self, kind: str, ids, values) -> None:
        self.arrays[kind][np.asarray(ids, np.int64)] = values

    @property
    def positions(self) -> np.ndarray:
        return self.arrays["move"]

    def mesh(self) -> Mesh:
        """The Mesh of the current values (new arrays: the result never changes under later edits)."""
        s = self.arrays["crease"]
        keep = s > 0
        return replace(self.base, positions=self.arrays["move"].copy(), crease_edges=self.edges[keep].copy(),
                       crease_sharpness=s[keep].copy(), vertex_sharpness=self.arrays["vertex"].copy(),
                       holes=np.flatnonzero(self.arrays["hole"]).astype(np.int64))

    def sharpness_key(self) -> bytes:
        """A digest of everything a plan depends on that edits change (not the positions)."""
        h = hashlib.blake2b(digest_size=16)
        for kind in ("crease", "vertex", "hole"):
            h.update(np.ascontiguousarray(self.arrays[kind]).tobytes())
        return h.digest()


@dataclass
class Change:
    kind: str
    ids: np.ndarray
    before: np.ndarray
    after: np.ndarray
    target: EditedMesh | None = None    # the EditedMesh changed (None: the history's own)


@dataclass
class Step:
    label: str
    changes: list
    gesture: object = None
    owner: object = None                # what the step edited (a scene's history: the mesh's document)

    @property
    def kinds(self) -> set:
        return {c.kind for c in self.changes}


@dataclass
class History:
    """Undoable steps over an EditedMesh.  ``index``: how many steps are applied; ``saved``: the
    index that is on disk (-1 when no index is: the saved steps were undone and replaced)."""

    edited: EditedMesh
    steps: list = field(default_factory=list)
    index: int = 0
    saved: int = 0
    _gesture: object = None

    @property
    def dirty(self) -> bool:
        return self.index != self.saved

    def mark_saved(self) -> None:
        self.saved = self.index

    def mark_unsaved(self) -> None:
        """The document differs from the file although no step says so (restored edits)."""
        self.saved = -1

    def change(self, label: str, kind: str, ids, values, gesture=None) -> bool:
        """Set ``kind`` of ``ids`` to ``values``; returns whether anything changed.  A change with
        the ``gesture`` of the step just made (same kind and ids) extends that step instead."""
        return self.change_many(label, [(kind, ids, values)], gesture)

    def change_many(self, label: str, items, gesture=None, target: EditedMesh | None = None,
                    owner=None) -> bool:
        """Set each (kind, ids, values) of ``items`` in ``target`` (default: the history's own
        EditedMesh) as one step of ``owner``; see ``change``."""
        edited = self.edited if target is None else target
        prepared = []
        for kind, ids, values in items:
            if kind not in KINDS:
                raise ValueError(f"unknown edit kind {kind!r}")
            ids = np.asarray(ids, np.int64).reshape(-1)
            target_array = edited.arrays[kind]
            values = np.broadcast_to(np.asarray(values, target_array.dtype),
                                     (len(ids),) + target_array.shape[1:]).copy()
            prepared.append((kind, ids, values))
        last = self.steps[self.index - 1] if self.index else None
        if (gesture is not None and gesture == self._gesture and last is not None and last.gesture == gesture
                and self.index == len(self.steps) and len(last.changes) == len(prepared) and last.owner is owner
                and all(c.kind == k and np.array_equal(c.ids, i) for c, (k, i, _) in zip(last.changes, prepared))):
            changed = False
            for c, (kind, ids, values) in zip(last.changes, prepared):
                changed |= not np.array_equal(edited.arrays[kind][ids], values)
                c.after = values
                edited.set(kind, ids, values)
            last.label = label
            return changed
        changes = []
        for kind, ids, values in prepared:
            before = edited.get(kind, ids)
            if not np.array_equal(before, values):
                changes.append(Change(kind, ids, before, values, target))
        if not changes:
            return False
        del self.steps[self.index:]
        if self.saved > self.index:
            self.saved = -1
        self.steps.append(Step(label, changes, gesture, owner))
        self.index += 1
        self._gesture = gesture
        for c in changes:
            edited.set(c.kind, c.ids, c.after)
        return True

    def _target(self, change: Change) -> EditedMesh:
        return self.edited if change.target is None else change.target

    def end_gesture(self) -> None:
        """The gesture is over: the next change makes a new step even with the same gesture key.
        A gesture that ended where it began (a slider dragged back) leaves no step."""
        if self._gesture is None:
            return
        self._gesture = None
        if not self.index:
            return
        last = self.steps[self.index - 1]
        last.gesture = None
        if self.index == len(self.steps) and all(np.array_equal(c.before, c.after) for c in last.changes):
            self.steps.pop()
            self.index -= 1
            if self.saved > self.index:
                self.saved = self.index if self.saved == self.index + 1 else -1

    def undo(self) -> Step | None:
        self.end_gesture()
        if self.index == 0:
            return None
        step = self.steps[self.index - 1]
        for c in reversed(step.changes):
            self._target(c).set(c.kind, c.ids, c.before)
        self.index -= 1
        return step

    def redo(self) -> Step | None:
        self.end_gesture()
        if self.index == len(self.steps):
            return None
        step = self.steps[self.index]
        for c in step.changes:
            self._target(c).set(c.kind, c.ids, c.after)
        self.index += 1
        return step

    def goto(self, index: int) -> set:
        """Undo or redo until ``index`` steps are applied; returns the kinds of edit that changed."""
        kinds: set = set()
        for step in self.walk(index):
            kinds |= step.kinds
        return kinds

    def walk(self, index: int) -> list:
        """Undo or redo until ``index`` steps are applied; returns the steps undone or redone."""
        steps = []
        index = min(max(int(index), 0), len(self.steps))
        while self.index > index:
            steps.append(self.undo())
        while self.index < index:
            steps.append(self.redo())
        return steps


def sharpness_text(value) -> str:
    """A sharpness as the panel and the history say it: 'inf' for 10 or more, else its float32 value."""
    v = np.float32(value)
    return "inf" if v >= INFINITE_SHARPNESS else f"{float(v):g}"
