"""What the panel's status line says, shared by the viewer's rooms: the last failure and the last
success worth saying, and an error as the one line it shows (as the command line prints it)."""

from __future__ import annotations

import os
import sys
import traceback
from dataclasses import dataclass

from ..errors import SemisharpError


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


@dataclass
class Status:
    """What the panel's status line says: the last failure and the last success worth saying."""

    error: str | None = None        # the last failure (load, build, save), one line
    message: str | None = None      # the last success worth saying (screenshot saved)
