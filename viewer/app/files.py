"""The viewer's files room: the document's file, opening, saving, the recovery journal, prompts.

No GL, no ImGui.  ``Files`` owns the path of the document, the recent-files list, the Journal of
unsaved edits (viewer/app/journal.py, written within a second of a change: ``JOURNAL_QUIET``
after the last change, never later than ``JOURNAL_LATEST`` after the first one not journalled,
timed by the clock it is given) and the questions the panel asks as modal dialogs (``Prompt``:
unsaved edits before closing or opening another file, a recovery file to restore).  It reads and
writes the Document (viewer/app/document.py) it is given; what a new document means beyond the
document itself (plans, framing) is the ``start_document`` hook the ViewerState passes in.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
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

    def __init__(self, document: Document, status: Status, worker, recent: RecentFiles, clock: Clock,
                 start_document: Callable):
        self.document = document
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

    # ------------------------------------------------------------------ a new document, opening

    def start(self, path: str | None) -> None:
        """A new document (from ``path``, or None: still the current file): a journal of its own."""
        if path is not None:
            self.path = str(path)
        self.journal = Journal(self.path, beside=not self.is_bundled())
        self._journal_first = self._journal_last = None
        self.close_confirmed = False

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
        from ..mesh.io import read_mesh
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
        return self._write(self.path)

    def open_save_as(self) -> None:
        self.save_as_path = self.suggested_save_path() if self.needs_save_as() else self.path

    def save_as(self, path: str) -> bool:
        """Write the document to ``path`` (OBJ, or USD for .usda / .usdc / .usd; another name gets
        the document's own format's suffix) and make it the document's file from now on."""
        path = str(Path(path).expanduser())
        if not path.strip():
            self.status.error = "not saved: no file name given"
            return False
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
            self.journal.write(self.document.mesh)
        else:
            self.journal.remove()

    def close(self) -> None:
        """The viewer ends: unsaved edits not discarded are journalled before it returns."""
        if self.document.dirty and not self.edits_discarded:
            self.journal.write(self.document.mesh)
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
                self.edits_discarded = True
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
