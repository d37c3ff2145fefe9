"""Saving the document and journalling unsaved edits to a recovery file.  No GL, no ImGui.

Recovery files.  While a document has unsaved edits its current state is written, within a
second of each change, as an extended OBJ (viewer.mesh.obj.format_obj: positions, ``t crease``,
``t corner``, ``t hole`` and option tags, float32 sharpness exact) behind two comment lines naming
the model, to ``.NAME.obj.recovery`` next to the model, or, where that folder cannot be written,
to ``$XDG_CACHE_HOME/semisharp/recovery/HASH-NAME.obj.recovery`` (default ``~/.cache``; HASH
from the model's absolute path).  Every write is atomic (a temporary file renamed), so a killed
viewer leaves the previous complete recovery file, never half of one.  A recovery file newer than
its model is offered when the model is opened; saving (or discarding the edits) removes it.

A USD scene's recovery file (``SceneEdits``) has the same two comment lines, then the edited meshes'
arrays (crease, vertex, hole, move: viewer/app/edits.py EditedMesh) by prim path, as one base64
line of an ``.npz`` archive: exact, and read back without USD.

Saving (``save_document``) writes atomically: on any failure the old file is untouched and the
error says why.  A model read from OBJ is written back as its own file with only the lines of
what was edited changed (viewer.mesh.obj_save): ``fs`` / ``as`` lines (the paper authors' format,
in the file or in its ``NAME.sharp`` sidecar, which is rewritten then) stay ``fs`` / ``as`` lines,
``t`` tags stay tags, vertex sharpness and holes that fs / as cannot hold become ``t corner`` /
``t hole`` tags.  Any other mesh (from USD, a recovery file of other faces) is written as the
extended OBJ; a ``NAME.sharp`` beside it would be read again on top of its tags (the larger value
wins), so it is renamed ``NAME.sharp.bak``.
"""

from __future__ import annotations

import base64
import hashlib
import io
import json
import os
import re
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..atomic import write_text_atomic
from ..errors import SemisharpError
from ..mesh.mesh import Mesh
from ..mesh.obj import ObjLayout, format_obj
from ..mesh.obj_save import save_obj

SAVE_USD_SUFFIXES = (".usda", ".usdc", ".usd")   # what save writes as USD (a .usdz package cannot be)

SUFFIX = ".recovery"
HEADER = "# semisharp recovery file: unsaved edits of "
_FS_AS = re.compile(rb"^[ \t]*(fs|as)[ \t]", re.MULTILINE)


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "semisharp" / "recovery"


def recovery_paths(model) -> list[Path]:
    """Where the recovery file of ``model`` may be: next to it, then in the user's cache."""
    model = Path(model).resolve()
    digest = hashlib.sha256(str(model).encode("utf-8", "surrogateescape")).hexdigest()[:16]
    return [model.with_name(f".{model.name}{SUFFIX}"), cache_dir() / f"{digest}-{model.name}{SUFFIX}"]


def find_recovery(model) -> Path | None:
    """The newest recovery file of ``model`` that is newer than the model itself (or any one where
    the model is gone), or None."""
    try:
        model_time = Path(model).stat().st_mtime_ns
    except OSError:
        model_time = -1
    best, best_time = None, model_time
    for path in recovery_paths(model):
        try:
            t = path.stat().st_mtime_ns
        except OSError:
            continue
        if t > best_time and _is_recovery(path):
            best, best_time = path, t
    return best


def _is_recovery(path: Path) -> bool:
    try:
        with open(path, "rb") as f:
            return f.read(len(HEADER)).decode("utf-8", "replace") == HEADER
    except OSError:
        return False


def uses_face_sharpness(model) -> bool:
    """Whether ``model`` has sharpness in the authors' fs / as lines (in it or in NAME.sharp)."""
    model = Path(model)
    try:
        if model.with_suffix(".sharp").is_file() and model.suffix.lower() == ".obj":
            return True
        return _FS_AS.search(model.read_bytes()) is not None
    except OSError:
        return False


def recovery_text(mesh: Mesh, model) -> str:
    return (f"{HEADER}{Path(model).resolve()}\n"
            "# open the model in semisharp view to restore them, or open this file itself\n" + format_obj(mesh))


@dataclass(frozen=True)
class SceneEdits:
    """What a scene's recovery file keeps: prim path -> {kind: array} of each edited mesh."""

    meshes: dict


SCENE_MARK = "# scene edits (npz, base64):"


def scene_recovery_text(edits: SceneEdits, model) -> str:
    """The recovery file of a scene's edits (see the module docstring)."""
    paths = list(edits.meshes)
    arrays = {f"m{i}_{kind}": np.asarray(values) for i, p in enumerate(paths)
              for kind, values in edits.meshes[p].items()}
    buffer = io.BytesIO()
    np.savez(buffer, paths=np.array(json.dumps(paths)), **arrays)
    return (f"{HEADER}{Path(model).resolve()}\n"
            "# open the scene in semisharp view to restore them\n"
            f"{SCENE_MARK}\n{base64.b64encode(buffer.getvalue()).decode('ascii')}\n")


def read_scene_recovery(path) -> dict:
    """prim path -> {kind: array} from a scene's recovery file; SemisharpError if it is none."""
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    if len(lines) < 4 or not lines[0].startswith(HEADER) or lines[2] != SCENE_MARK:
        raise SemisharpError("not a recovery file of a scene's edits", str(path))
    try:
        data = np.load(io.BytesIO(base64.b64decode(lines[3], validate=True)), allow_pickle=False)
        paths = json.loads(str(data["paths"]))
        out = {}
        for i, p in enumerate(paths):
            out[p] = {kind: data[f"m{i}_{kind}"] for kind in ("crease", "vertex", "hole", "move")
                      if f"m{i}_{kind}" in data.files}
        return out
    except (ValueError, KeyError, OSError) as err:
        raise SemisharpError(f"the scene's recovery file is damaged ({err})", str(path)) from None


class Journal:
    """The recovery file of one model.  ``write(mesh)`` is called by the window's thread; the
    text is formatted and written on a thread of its own (the newest state wins), so a large mesh
    never holds up a frame.  ``wait()`` blocks until what was handed over is on disk."""

    def __init__(self, model, beside: bool = True):
        self.model = Path(model)
        self.places = recovery_paths(model)[0 if beside else 1:]   # where to write, in order
        self.path: Path | None = None       # where the last write went
        self.error: str | None = None       # the last failure, one line (none of the places writable)
        self._lock = threading.Condition()
        self._pending: Mesh | None = None
        self._busy = False
        self._written = 0                    # writes completed (tests wait on it)
        self._thread: threading.Thread | None = None

    def write(self, mesh: Mesh) -> None:
        with self._lock:
            self._pending = mesh
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="semisharp-journal", daemon=True)
                self._thread.start()
            self._lock.notify_all()

    def wait(self, timeout: float = 10.0) -> bool:
        with self._lock:
            return self._lock.wait_for(lambda: self._pending is None and not self._busy, timeout)

    @property
    def writes(self) -> int:
        return self._written

    def _run(self) -> None:
        while True:
            with self._lock:
                self._lock.wait_for(lambda: self._pending is not None)
                mesh, self._pending = self._pending, None
                self._busy = True
            try:
                self._write_now(mesh)
            finally:
                with self._lock:
                    self._busy = False
                    self._written += 1
                    self._lock.notify_all()

    def _write_now(self, mesh) -> None:
        text = (scene_recovery_text(mesh, self.model) if isinstance(mesh, SceneEdits)
                else recovery_text(mesh, self.model))
        problems = []
        for path in self.places:
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                write_text_atomic(path, text)
            except (OSError, SemisharpError) as err:
                problems.append(str(err))
                continue
            for other in recovery_paths(self.model):
                if other != path:
                    _remove(other)
            self.path, self.error = path, None
            return
        self.error = "unsaved edits cannot be journalled: " + "; ".join(problems)

    def remove(self) -> None:
        """Forget the recovery file (after a save, or when the edits are discarded)."""
        with self._lock:
            self._pending = None
            self._lock.wait_for(lambda: not self._busy, 10.0)
        for path in recovery_paths(self.model):
            _remove(path)
        self.path = None


def _remove(path: Path) -> None:
    try:
        path.unlink()
    except FileNotFoundError:
        pass
    except OSError:
        pass


def save_document(mesh: Mesh, path) -> list[str]:
    """Write ``mesh`` to ``path`` atomically: as one UsdGeomMesh for a USD suffix (.usda, .usdc,
    .usd); a mesh read from OBJ as its own file with only the edited lines changed
    (viewer.mesh.obj_save: comments, materials, vt / vn, f tokens, fs / as or t tags stay as they
    were); any other mesh as the extended OBJ.  Returns notes worth saying (a sidecar rewritten or
    moved aside).  Raises SemisharpError (naming the path) when it cannot be written."""
    path = Path(path)
    notes = []
    if path.suffix.lower() in SAVE_USD_SUFFIXES:
        from ..mesh.io import write_mesh
        write_mesh(mesh, path, notify=notes.append)
        return notes
    if isinstance(mesh.layout, ObjLayout) and _same_faces(mesh.layout.content, mesh):
        return save_obj(mesh, path)
    write_text_atomic(path, format_obj(mesh))
    sidecar = path.with_suffix(".sharp")
    if path.suffix.lower() == ".obj" and sidecar.is_file():
        backup = sidecar.with_name(sidecar.name + ".bak")
        try:
            os.replace(sidecar, backup)
            notes.append(f"{sidecar.name} renamed {backup.name} (it would add its values on reading)")
        except OSError as err:
            notes.append(f"{sidecar.name} is still beside it and adds its values on reading ({err.strerror})")
    return notes


def _same_faces(a: Mesh, b: Mesh) -> bool:
    return (a.num_vertices == b.num_vertices and np.array_equal(a.face_offsets, b.face_offsets)
            and np.array_equal(a.face_indices, b.face_indices))
