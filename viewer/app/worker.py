"""A background thread for the work that must not freeze the window: reading meshes, building plans.

Jobs go into named slots ("load", "left", "right"); in each slot the newest request wins: a job
that has not started is replaced by a newer one, and the result of a job that was superseded while
it ran is dropped.  The window's thread collects finished jobs with ``poll()`` once per frame and
never waits.  Jobs are plain functions with no GL in them (a plan is numpy and scipy only).
``on_done`` (if set) is called on the worker's thread after each job, e.g. to wake the window's
event loop (glfw.post_empty_event) so that a result is shown at once.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any, Callable

from .clock import Clock, default_clock


@dataclass(frozen=True)
class Done:
    """A finished job: its slot, its ticket (increasing per worker), the value or the error, the time."""

    slot: str
    ticket: int
    value: Any
    error: BaseException | None
    seconds: float
    tag: Any = None
    started_at: float = 0.0     # the clock when the job began and ended (the phases of a latency)
    finished_at: float = 0.0


class Worker:
    """One daemon thread running the newest job of each slot, oldest request first; ``clock``
    times the jobs (``Done.seconds``)."""

    def __init__(self, name: str = "semisharp-worker", clock: Clock = default_clock):
        self.clock = clock
        self._lock = threading.Condition()
        self._pending: dict[str, tuple[int, Callable[[], Any], Any]] = {}
        self._latest: dict[str, int] = {}      # the newest ticket per slot (pending, running or done)
        self._running: str | None = None
        self._done: list[Done] = []
        self._ticket = 0
        self._closed = False
        self.on_done: Callable[[], None] | None = None
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, slot: str, job: Callable[[], Any], tag: Any = None) -> int:
        """Queue ``job`` in ``slot``, superseding what the slot held; returns its ticket."""
        with self._lock:
            self._ticket += 1
            self._pending[slot] = (self._ticket, job, tag)
            self._latest[slot] = self._ticket
            self._lock.notify()
            return self._ticket

    def cancel(self, slot: str) -> None:
        """Forget the slot's pending job, and drop the result of the one running in it."""
        with self._lock:
            self._pending.pop(slot, None)
            self._ticket += 1
            self._latest[slot] = self._ticket

    def poll(self) -> list[Done]:
        """The jobs finished since the last call that are still the newest of their slot."""
        with self._lock:
            done, self._done = self._done, []
            return [d for d in done if self._latest.get(d.slot) == d.ticket]

    def has_results(self) -> bool:
        """Whether a finished job waits for ``poll()``."""
        with self._lock:
            return bool(self._done)

    def busy(self, slot: str | None = None) -> bool:
        """Whether a job (of ``slot``, or any) is pending or running."""
        with self._lock:
            if slot is None:
                return bool(self._pending) or self._running is not None
            return slot in self._pending or self._running == slot

    def wait_idle(self, timeout: float = 60.0) -> bool:
        """Block until nothing is pending or running (tests and scripted runs); False on timeout."""
        with self._lock:
            return self._lock.wait_for(lambda: not self._pending and self._running is None, timeout)

    def close(self) -> None:
        """Stop the thread after the job it is running (pending jobs are dropped)."""
        with self._lock:
            self._closed = True
            self._pending.clear()
            self._lock.notify_all()
        self._thread.join(timeout=30.0)

    def _run(self) -> None:
        while True:
            with self._lock:
                while not self._pending and not self._closed:
                    self._lock.wait()
                if self._closed:
                    return
                slot = min(self._pending, key=lambda s: self._pending[s][0])
                ticket, job, tag = self._pending.pop(slot)
                self._running = slot
            start = self.clock()
            value, error = None, None
            try:
                value = job()
            except BaseException as exc:   # reported to the window's thread, which shows it
                error = exc
            end = self.clock()
            with self._lock:
                self._running = None
                self._done.append(Done(slot, ticket, value, error, end - start, tag, start, end))
                self._lock.notify_all()
            notify = self.on_done
            if notify is not None:
                try:
                    notify()
                except Exception:       # waking the window is a courtesy; the frame loop polls anyway
                    pass
