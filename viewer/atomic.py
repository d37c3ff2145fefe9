"""Output files that are never seen half-written.

Everything is first written to a temporary file in the destination's own directory (so the rename
stays on one file system) and then moved over the destination with ``os.replace``, which is atomic
on POSIX and Windows.  On any error the temporary file is removed and the destination is untouched.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from pathlib import Path
from typing import Iterator

from .errors import SemisharpError


@contextlib.contextmanager
def atomic_output(path) -> Iterator[Path]:
    """Yield a fresh, empty temporary path next to ``path`` that replaces ``path`` on success.

    The temporary name keeps the destination's suffix (``.png``, ``.obj``) for writers that look at
    it.  An OSError while creating or renaming becomes a SemisharpError naming ``path``.
    """
    path = Path(path)
    if path.is_dir():
        raise SemisharpError("is a directory, not a file", str(path))
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp{path.suffix}")
    try:
        # os.open with 0o666 honours the umask, unlike tempfile.mkstemp's 0o600.
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    except OSError as err:
        raise SemisharpError(f"cannot write: {err.strerror}", str(path)) from None
    try:
        yield tmp
        try:
            os.replace(tmp, path)
        except OSError as err:
            raise SemisharpError(f"cannot write: {err.strerror}", str(path)) from None
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)


def write_text_atomic(path, text: str) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically."""
    with atomic_output(path) as tmp:
        try:
            with open(tmp, "w", encoding="utf-8", newline="\n") as f:
                f.write(text)
        except OSError as err:
            raise SemisharpError(f"cannot write: {err.strerror}", str(path)) from None


def write_texts_atomic(outputs) -> None:
    """Write several (path, text) files all or none: every temporary file is created and written
    before any of them is renamed into place, so a failure on any path leaves no output at all."""
    paths = [Path(p).resolve() for p, _ in outputs]
    if len(set(paths)) != len(paths):
        raise SemisharpError("the same file is named for two outputs", str(outputs[0][0]))
    with contextlib.ExitStack() as stack:
        temps = [stack.enter_context(atomic_output(p)) for p, _ in outputs]
        for (path, text), tmp in zip(outputs, temps):
            try:
                with open(tmp, "w", encoding="utf-8", newline="\n") as f:
                    f.write(text)
            except OSError as err:
                raise SemisharpError(f"cannot write: {err.strerror}", str(path)) from None
