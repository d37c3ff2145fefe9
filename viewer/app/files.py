"""The viewer's files room: the document's file, opening, saving, the recovery journal, prompts.

No GL, no ImGui.  ``Files`` owns the path of the document, the recent-files list, the Journal of
unsaved edits (viewer/app/journal.py, written within a second of a change: ``JOURNAL_QUIET``
after the last change, never later than ``JOURNAL_LATEST`` after the first one not journalled,
timed by the clock it is given) and the questions the panel asks as modal dialogs (``Prompt``:
unsaved edits before closing or opening another file, a recovery file to restore).  It reads and
writes the Document (viewer/app/document.py) it is given; what a new document means beyond the
document itself (plans, framing) is the ``start_document`` hook the ViewerState passes in.

A USD file opens as a scene (viewer.mesh.scene.read_scene: every drawn mesh).  Its files are never
written: Ctrl+S writes the edits as a layer of their own, ``NAME.edits.usda`` beside the stage
(viewer.mesh.usd_edits: it sublayers the stage and holds overs of the edited meshes' creases,
corners, holes and points), save as writes one flattened stage (.usda / .usdc).  Its recovery file
holds the edited meshes' arrays by prim path (journal.scene_recovery_text), taken back into the
meshes of those paths.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from pathlib import Path
from typing import Callable

from ..errors import SemisharpError
from .clock import Clock
from .document import Document
from .journal import SAVE_USD_SUFFIXES, Journal, find_recovery, save_document
from .recent import RecentFiles
from .status import Status, one_line

JOURNAL_QUIET = 0.3          # seconds without a change before unsaved edits are journalled ...
JOURNAL_LATEST = 0.8         # ... but never later than this after the first change not journalled


@dataclass
class Prompt:
    """A question the panel shows as a modal dialog; ``answer`` takes one of ``choices``' keys."""

    kind: str                   # "unsaved" (before closing or opening another file) or "recover"
    text: str
    choices: tuple              # ((key, button label), ...); the first is the default (Enter)
    action: tuple = ()          # what waits on an "unsaved" prompt: ("close",) or ("open", path)
    path: str = ""              # the recovery file of a "recover" prompt


class Files:
    """The document's file and what is written of it (see the module docstring).

    ``worker`` reads files ("load" slot); ``start_document(mesh, path, reframe)`` makes a mesh
    the new document (the ViewerState's, which also asks for its plans)."""

    def __init__(self, document: Callable[[], Document], status: Status, worker, recent: RecentFiles,
                 clock: Clock, start_document: Callable, model: Callable | None = None):
        self._document = document
        self._model = model if model is not None else (lambda: (None, []))
        self.status = status
        self.worker = worker
        self.recent = recent
        self.clock = clock
        self.start_document = start_document
        self.path = ""
        self.journal: Journal | None = None
        self.loading: str | None = None      # the path being read
        self.prompt: Prompt | None = None
        self.save_as_path: str | None = None  # the save-as dialog is open with this path
        self.close_confirmed = False         # the window may close (nothing unsaved, or the user said so)
        self.edits_discarded = False         # the user closed the window discarding the edits
        self._journal_first = self._journal_last = None   # unjournalled change times
        self._after_save: tuple = ()         # the action an unsaved prompt's "save" continues with
        self._discarded: Journal | None = None  # the journal of edits discarded for a file being opened
        self._restored: set = set()          # ids of the scene's documents a restore changed
        self._opened = ""                    # the file the document was opened from

    @property
    def document(self) -> Document:
        """The selected mesh's document (all of a scene's share one history)."""
        return self._document()

    @property
    def scene(self):
        """The USD scene shown (viewer.mesh.scene.Scene), None for one mesh."""
        return self._model()[0]

    def edited_meshes(self) -> list:
        """[(SceneMesh as read, edited Mesh in world space)] of the scene's meshes edited since it
        was opened (a step of the history, undone or not, or a restore changed them)."""
        _, entries = self._model()
        steps = self.document.history.steps
        touched = {id(step.owner) for step in steps} | self._restored
        return [(e.source, e.doc.mesh) for e in entries if id(e.doc) in touched and not e.instance]

    # ------------------------------------------------------------------ a new document, opening

    def start(self, path: str | None) -> None:
        """A new document (from ``path``, or None: still the current file): a journal of its own."""
        if path is not None:
            self.path = str(path)
        self.journal = Journal(self.path, beside=not self.is_bundled())
        self._journal_first = self._journal_last = None
        self.close_confirmed = False
        self._restored = set()               # ids of the documents a restore changed
        self._opened = self.path             # the file the document was opened from (a scene's files stay unwritten)

    def open(self, path: str, confirmed: bool = False) -> None:
        """Read a mesh file on the worker thread; on success it replaces the model, on failure the
        model stays exactly as it is and ``error`` says why.  With unsaved edits it asks first
        (save / discard / cancel)."""
        path = str(path)
        if self.document.dirty and not confirmed:
            self._ask_unsaved(("open", path), f"open {Path(path).name}")
            return
        self.loading = path
        self.status.error = None
        from ..mesh.io import is_usd, read_mesh
        if is_usd(path):
            from ..mesh.scene import read_scene
            self.worker.submit("load", lambda: read_scene(path, notify=lambda text: None), tag=path)
        else:
            self.worker.submit("load", lambda: read_mesh(path), tag=path)

    def loaded(self, done):
        """A finished read (the worker's Done of the "load" slot): the mesh to show, or None when it
        failed (``error`` says why)."""
        self.loading = None
        discarded, self._discarded = self._discarded, None
        if done.error is not None:
            text = one_line(done.error)    # the reader's errors name the file: not twice
            named = text.startswith(f"{done.tag}:")
            self.status.error = f"cannot open {text}" if named else f"cannot open {done.tag}: {text}"
            return None
        if discarded is not None:
            discarded.remove()
        return done.value

    # ------------------------------------------------------------------ saving

    def is_bundled(self) -> bool:
        """Whether the model is one of the package's own (never overwritten: saved as another file)."""
        from ..resources import resource_dir
        try:
            return Path(self.path).resolve().parent == resource_dir("assets").resolve()
        except (SemisharpError, OSError):
            return False

    def needs_save_as(self) -> bool:
        """Saving needs a new name: a bundled model, or one mesh read from a USD file (a stage may
        compose more than that mesh, which saving would replace, so its edits go to a new file of
        the same format: ``NAME-edited.usda`` / ``.usdc``).  A scene never does: its edits go to
        their own layer (edits_target)."""
        if self.scene is not None:
            return False
        return self.is_bundled() or Path(self.path).suffix.lower() != ".obj"

    def edits_target(self) -> Path:
        """Where Ctrl+S writes a scene's edits: NAME.edits.usda beside the stage."""
        from ..mesh.usd_edits import edits_path
        return edits_path(self.path)

    def save_suffix(self) -> str:
        """The format saving keeps: the opened file's (.obj, .usda; .usdc for .usdc / .usd / .usdz)."""
        suffix = Path(self.path).suffix.lower()
        if self.is_bundled() or suffix == ".obj":
            return ".obj"
        return ".usda" if suffix == ".usda" or self.scene is not None else ".usdc"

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
        if self.scene is not None:
            return None
        needed = tags_needed(self.document.mesh)          # (cheap: the panel asks every frame)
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
        if self.scene is not None:
            return self._write_scene(str(self.edits_target()), flattened=False)
        return self._write(self.path)

    def open_save_as(self) -> None:
        self.save_as_path = (self.suggested_save_path() if self.needs_save_as() or self.scene is not None
                             else self.path)

    def save_as(self, path: str) -> bool:
        """Write the document to ``path`` (OBJ, or USD for .usda / .usdc / .usd; another name gets
        the document's own format's suffix) and make it the document's file from now on."""
        path = str(Path(path).expanduser())
        if not path.strip():
            self.status.error = "not saved: no file name given"
            return False
        if self.scene is not None:
            suffix = Path(path).suffix.lower()
            if suffix == ".obj":
                self.status.error = ("not saved: a scene is saved as one flattened USD stage (.usda / .usdc); "
                                     "Ctrl+S writes its edits as a layer of their own")
                return False
            if suffix not in SAVE_USD_SUFFIXES:
                path += ".usda"
            return self._write_scene(path, flattened=True)
        if Path(path).suffix.lower() not in (".obj",) + SAVE_USD_SUFFIXES:
            path += self.save_suffix()
        return self._write(path)

    def cancel_save_as(self) -> None:
        self.save_as_path = None
        self._after_save = ()

    def _write(self, path: str) -> bool:
        status = self.status
        try:
            notes = save_document(self.document.mesh, path)
        except Exception as err:        # a bug too is one line (one_line), the edits stay in the journal
            status.error = f"not saved: {one_line(err)}; the file on disk is unchanged"
            status.message = None
            return False
        old_journal = self.journal
        if str(Path(path).resolve()) != str(Path(self.path).resolve()):
            self.path = path
            self.recent.add(path)
            self.journal = Journal(path, beside=not self.is_bundled())
        old_journal.remove()
        self.journal.remove()
        self.document.history.mark_saved()
        self._journal_first = self._journal_last = None
        status.error, self.save_as_path = None, None
        status.message = "; ".join([f"saved {Path(path).name}"] + notes)
        action, self._after_save = self._after_save, ()
        if action:
            self._continue(action)
        return True

    def _write_scene(self, path: str, flattened: bool) -> bool:
        """Write a scene's edits: as the edits layer ``path`` over the stage, or (``flattened``) as
        one flattened stage that becomes the model's file."""
        from ..mesh.usd_edits import write_edits, write_flattened_edits
        status = self.status
        try:
            if flattened and str(Path(path).resolve()) in self._stage_files():
                raise SemisharpError("is a file of the scene opened, which is never written: choose another name",
                                     path)
            edited = self.edited_meshes()
            if flattened:
                write_flattened_edits(self.path, edited, path)
            else:
                write_edits(self.path, edited, path)
        except Exception as err:        # a bug too is one line (one_line), the edits stay in the journal
            status.error = f"not saved: {one_line(err)}; the files on disk are unchanged"
            status.message = None
            return False
        self.journal.remove()
        if flattened and str(Path(path).resolve()) != str(Path(self.path).resolve()):
            self.path = path
            self.recent.add(path)
            self.journal = Journal(path, beside=True)
            self.journal.remove()
        self.document.history.mark_saved()
        self._journal_first = self._journal_last = None
        status.error, self.save_as_path = None, None
        status.message = f"saved {Path(path).name}" + ("" if flattened else f" (the edits of {Path(self.path).name})")
        action, self._after_save = self._after_save, ()
        if action:
            self._continue(action)
        return True

    def _stage_files(self) -> set:
        """The resolved paths of every layer the scene composes, as opened and as now saved (the
        user's files, which saving never writes)."""
        from ..mesh.usd import open_stage
        out = set()
        for path in dict.fromkeys(p for p in (self._opened, self.path) if p):
            stage, _, diagnostics = open_stage(path)
            diagnostics.TakeUncoalescedDiagnostics()
            out |= {str(Path(layer.realPath).resolve()) for layer in stage.GetUsedLayers() if layer.realPath}
        return out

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

    # ------------------------------------------------------------------ the journal

    def note_change(self) -> None:
        """The document changed: the journal is due (see journal_wait)."""
        now = self.clock()
        self._journal_first = self._journal_first or now
        self._journal_last = now

    def tick(self, now: float | None = None) -> None:
        """Once per frame: journal unsaved edits when due (see journal_wait)."""
        wait = self.journal_wait(now)
        if wait is not None and wait <= 0:
            self.flush_journal()

    def journal_wait(self, now: float | None = None) -> float | None:
        """Seconds until the journal is to be written (<= 0: now), None when nothing waits."""
        if self._journal_first is None:
            return None
        now = self.clock() if now is None else now
        due = min(self._journal_last + JOURNAL_QUIET, self._journal_first + JOURNAL_LATEST)
        return due - now

    def flush_journal(self) -> None:
        """Write the recovery file now (or remove it when nothing is unsaved any more)."""
        self._journal_first = self._journal_last = None
        if self.document.dirty:
            self.journal.write(self._journalled())
        else:
            self.journal.remove()

    def _journalled(self):
        """What the journal writes: the mesh, or a scene's edited meshes (SceneEdits)."""
        if self.scene is None:
            return self.document.mesh
        from .journal import SceneEdits
        _, entries = self._model()
        touched = {id(step.owner) for step in self.document.history.steps} | self._restored
        return SceneEdits({e.path: {k: v.copy() for k, v in e.doc.edited.arrays.items()}
                           for e in entries if id(e.doc) in touched})

    def close(self) -> None:
        """The viewer ends: unsaved edits not discarded are journalled before it returns."""
        if self.document.dirty and not self.edits_discarded:
            self.journal.write(self._journalled())
        if self.journal is not None:
            self.journal.wait()

    # ------------------------------------------------------------------ prompts

    def request_close(self) -> bool:
        """The window is asked to close: True when it may; with unsaved edits it asks first."""
        if self.close_confirmed or not self.document.dirty:
            return True
        self._ask_unsaved(("close",), "close the window")
        return False

    def _ask_unsaved(self, action: tuple, what: str) -> None:
        n = self.document.history.index
        self.prompt = Prompt("unsaved", f"{Path(self.path).name} has unsaved edits ({n} step{'s' if n != 1 else ''}). "
                             f"Save them before you {what}?",
                             (("save", "Save"), ("discard", "Discard the edits"), ("cancel", "Cancel")), action)

    def offer_recovery(self) -> None:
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
                elif not (self._write_scene(str(self.edits_target()), flattened=False) if self.scene is not None
                          else self._write(self.path)):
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
                self.edits_discarded = True
            self.close_confirmed = True
        elif action[0] == "open":
            if discard:
                self._discarded = self.journal
            self.open(action[1], confirmed=True)

    def restore(self, recovery: str) -> bool:
        """Take the edits kept in a recovery file into the document (one undoable step; unsaved)."""
        if self.scene is not None:
            return self._restore_scene(recovery)
        from ..mesh.obj import read_obj
        try:
            mesh = read_obj(recovery, sharp_sidecar=False)
        except (SemisharpError, OSError) as err:
            self.status.error = f"cannot restore: {one_line(err)}"
            return False
        document = self.document
        if document.same_faces(mesh):
            document.take_content("restore the unsaved edits", mesh)
        else:                            # the model's faces changed since: the recovered mesh as it is
            keep = self.path         # (saved as the extended OBJ: the file's lines are not the recovered faces')
            self.start_document(replace(mesh, source=keep, layout=None), keep, True)
            self.prompt = None
        if not document.history.dirty:
            document.history.mark_unsaved()
        self.status.message = f"restored the unsaved edits from {Path(recovery).name}"
        self._journal_first = self._journal_last = self.clock()
        return True

    def _restore_scene(self, recovery: str) -> bool:
        """A scene's recovery file: each mesh's arrays taken back (one undoable step per mesh)."""
        from .journal import read_scene_recovery
        try:
            kept = read_scene_recovery(recovery)
        except (SemisharpError, OSError) as err:
            self.status.error = f"cannot restore: {one_line(err)}"
            return False
        _, entries = self._model()
        by_path = {e.path: e for e in entries}
        missing, restored = [], 0
        for path, arrays in kept.items():
            entry = by_path.get(path)
            doc = entry.doc if entry is not None else None
            if doc is None or set(arrays) != set(doc.edited.arrays) or any(
                    arrays[k].shape != doc.edited.arrays[k].shape for k in arrays):
                missing.append(path)
                continue
            items = [(kind, np.arange(len(values)), values) for kind, values in arrays.items()]
            if doc.read_only is None:
                doc.edit("restore the unsaved edits", items)
                self._restored.add(id(doc))
            restored += 1
        history = self.document.history
        if not history.dirty:
            history.mark_unsaved()
        gone = f"; not in the scene (or of other topology): {', '.join(missing)}" if missing else ""
        self.status.message = f"restored the unsaved edits of {restored} mesh(es) from {Path(recovery).name}{gone}"
        self._journal_first = self._journal_last = self.clock()
        return True
