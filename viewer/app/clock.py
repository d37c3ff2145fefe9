"""The viewer's clock: where viewer/app reads the time, and the only place.

A clock is any callable returning seconds as a float (only differences matter).  The window
passes one clock to the ViewerState, which shares it with its rooms and its worker, so that the
motion settle ("when still" antialiasing), the journal's debounce, the animation and the latency
statistics all read the same time; tests pass a clock they advance by hand instead of sleeping
(tests/helpers/viewer.py).

``Deadline`` is the other kind of time: how long a caller is willing to *wait* for another
thread (the worker, the window's first plan).  That is real time whatever the clock says, so a
test clock that stands still never turns a bounded wait into an endless one.
"""

from __future__ import annotations

import time
from typing import Callable

Clock = Callable[[], float]

default_clock: Clock = time.perf_counter


class Deadline:
    """A limit on a wait, in real seconds from now (independent of the viewer's clock)."""

    def __init__(self, seconds: float):
        self._end = time.monotonic() + float(seconds)

    def left(self) -> float:
        """Seconds until the deadline (<= 0: passed)."""
        return self._end - time.monotonic()

    def passed(self) -> bool:
        return self.left() <= 0


def pause(seconds: float) -> None:
    """Let other threads run for ``seconds`` of real time (a polling loop's breath)."""
    time.sleep(seconds)
