"""The recent-files list of the viewer: the last files opened, newest first, kept between runs in
``$XDG_CONFIG_HOME/semisharp/recent.txt`` (default ``~/.config``), one path per line, written
atomically.  A list that cannot be read or written is simply empty or not saved: it is a
convenience, never a reason for an error."""

from __future__ import annotations

import os
from pathlib import Path

from ..atomic import write_text_atomic
from ..errors import SemisharpError

MAX_RECENT = 8


class RecentFiles:
    def __init__(self, store: Path | None = None, limit: int = MAX_RECENT):
        self.store = store
        self.limit = limit
        self.paths: list[str] = []
        if store is not None:
            try:
                lines = Path(store).read_text(encoding="utf-8").splitlines()
            except (OSError, UnicodeDecodeError):
                lines = []
            self.paths = [line for line in lines if line.strip()][:limit]

    @classmethod
    def default(cls) -> "RecentFiles":
        base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
        return cls(Path(base) / "semisharp" / "recent.txt")

    def add(self, path: str) -> None:
        """Put ``path`` (made absolute) first and save the list."""
        path = str(Path(path).resolve())
        self.paths = [path] + [p for p in self.paths if p != path][: self.limit - 1]
        if self.store is None:
            return
        try:
            Path(self.store).parent.mkdir(parents=True, exist_ok=True)
            write_text_atomic(self.store, "".join(p + "\n" for p in self.paths))
        except (OSError, SemisharpError):
            pass
