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


def distinct_names(paths) -> list[str]:
    """For each path the shortest tail of it (its file name, then one folder more, ...) that no
    other path of ``paths`` ends with: two ``model.obj`` in different folders are ``a/model.obj``
    and ``b/model.obj``, a name that occurs once stays the name.  Paths are compared as given
    (the list keeps them absolute); the same path twice gets its name."""
    parts = [Path(p).parts or (str(p),) for p in paths]

    def tail(i: int, n: int) -> tuple:
        return parts[i][-n:]

    out = []
    for i, mine in enumerate(parts):
        others = [j for j in range(len(parts)) if j != i and parts[j] != mine]
        n = 1
        while n < len(mine) and any(tail(j, n) == tail(i, n) for j in others):
            n += 1
        out.append(str(Path(*tail(i, n))) if n > 1 else mine[-1])
    return out
