"""The viewer's plans room: which plan each half wants, the cache, the worker that builds, what is
shown, and how long it took to reach the screen.

No GL, no ImGui.  A plan depends on the document's content (its *generation*, see
viewer/app/document.py) and on the table options (``plan_key``: resolved for the mesh, the
evaluation and picture fields at their defaults).  ``request`` shows a cached plan at once or asks
the worker thread for a new one (a newer request supersedes an older one, viewer/app/worker.py);
``finished`` takes a built plan and shows it when it is still the one wanted.  ``Shown`` is what a
half has on (or for) the screen; the scene swaps it in and calls ``drawn`` on the first frame
that shows it, which gives the latency from the request to the screen (of an edit: the edit
latency), timed by the clock the room is given.

A scene has one Plans per prototype (its meshes' instances share the plan), each with worker slots
of its own (``prefix`` + half: the first mesh's are "left" and "right"), so that an edit of one
mesh asks for that mesh's plans only and the others keep theirs.
"""

from __future__ import annotations

from collections import OrderedDict, deque
from dataclasses import dataclass

from ..mesh.mesh import Mesh
from ..options import FIELDS, Options
from .clock import Clock
from .status import one_line

HALVES = ("left", "right")
PLAN_CACHE_SIZE = 4
EDIT_HISTORY = 30            # edit latencies kept for the status area

NOT_IN_PLAN = tuple(f.name for f in FIELDS if f.invalidates in ("evaluation", "picture"))


def plan_key(options: Options, mesh: Mesh) -> Options:
    """The options a plan depends on: resolved for the mesh, evaluation and picture fields at defaults."""
    resolved = options.resolve_for(mesh)
    return resolved.with_(**{name: getattr(Options(), name) for name in NOT_IN_PLAN})


@dataclass
class Shown:
    """A plan ready for (or on) the screen for one half."""

    plan: object
    key: Options
    generation: int             # the mesh it was built for
    build_seconds: float
    requested_at: float         # the clock at the request (for the latency to the screen)
    cached: bool = False
    edit: bool = False          # requested by an edit of the mesh (its latency is the edit latency)
    document: int = 0           # the document (file opened) it was built for
    built: tuple = ()           # (started, finished, taken by the window) on the clock: the phases


def phases(shown: Shown, drawn_at: float) -> dict:
    """Where the time from a plan's request to its first frame went, in seconds: ``queued``
    (request -> the worker starts it), ``build`` (the worker's job), ``wait`` (built -> the window
    takes it, at the start of a frame), ``frame`` (that frame: the swap-in, upload, evaluation,
    drawing and swap), ``total``.  A cached plan has only ``frame`` and ``total``."""
    total = drawn_at - shown.requested_at
    if not shown.built:
        return {"total": total, "frame": total}
    started, finished, taken = shown.built
    return {"total": total, "queued": started - shown.requested_at, "build": finished - started,
            "wait": taken - finished, "frame": drawn_at - taken}


class Plans:
    """The plans of the halves (see the module docstring).  ``builder(mesh, key) -> Plan`` runs on
    the worker's thread (default: one viewer.shading.build.PlanBuilder, which keeps the topology
    across sharpness and option edits)."""

    def __init__(self, worker, clock: Clock, builder=None, prefix: str = ""):
        self.worker = worker
        self.clock = clock
        self.builder = builder
        self.prefix = prefix         # of the worker slots: prefix + half
        self.shown: dict[str, Shown | None] = {h: None for h in HALVES}
        self.last_latency: float | None = None  # request -> on screen of the last new plan, seconds
        self.edit_latencies = deque(maxlen=EDIT_HISTORY)   # seconds, edits whose tables were built
        self.last_edit: tuple | None = None  # (seconds to the screen, cached) of the last edit
        self.last_phases: dict | None = None  # of the last new plan drawn: seconds per phase (``phases``)
        self._wanted: dict[str, tuple | None] = {h: None for h in HALVES}
        self._requested_at: dict[str, float] = {}
        self._cache: OrderedDict = OrderedDict()
        self._edit_request: dict[str, bool] = {}      # whether a half's newest request came from an edit
        self._documents: dict[int, int] = {}          # generation -> the document it belongs to

    def build_function(self):
        """The plan builder the worker runs (made on first use)."""
        if self.builder is None:
            from ..shading.build import PlanBuilder
            self.builder = PlanBuilder().build   # keeps topology across sharpness/option edits
        return self.builder

    def request(self, half: str, options: Options, mesh: Mesh, generation: int, document: int,
                edit: bool = False) -> None:
        """``half`` wants the plan of ``options`` for ``mesh`` (of ``generation``, in ``document``)."""
        key = plan_key(options, mesh)
        wanted = (generation, key)
        self._documents[generation] = document
        shown = self.shown[half]
        if shown is not None and (shown.generation, shown.key) == wanted:
            self._wanted[half] = None
            self.worker.cancel(self.prefix + half)
            return
        now = self.clock()
        self._edit_request[half] = edit
        cached = self._cache.get(wanted)
        if cached is not None:
            self._cache.move_to_end(wanted)
            self.worker.cancel(self.prefix + half)
            self._show(half, cached[0], key, generation, cached[1], cached=True, requested_at=now)
            return
        if self._wanted[half] == wanted:
            return                       # already being built
        self._wanted[half] = wanted
        self._requested_at[half] = now
        builder = self.build_function()
        self.worker.submit(self.prefix + half, lambda: builder(mesh, key), tag=wanted)

    def owns(self, slot: str) -> bool:
        """Whether the worker slot ``slot`` is one of this room's."""
        return slot.startswith(self.prefix) and slot[len(self.prefix):] in HALVES

    def finished(self, done) -> str | None:
        """A plan the worker built (its Done): cached, and shown when still wanted; the error's
        one line when the build failed."""
        generation, key = done.tag
        half = done.slot[len(self.prefix):]
        if done.error is not None:
            self._wanted[half] = None
            return one_line(done.error)
        self._remember((generation, key), done.value, done.seconds)
        if (generation, key) == self._wanted[half]:
            self._show(half, done.value, key, generation, done.seconds, cached=False)
            self.shown[half].built = (done.started_at, done.finished_at, self.clock())
        return None

    def cancel(self) -> None:
        """Nothing more is wanted (the mesh left the viewer): the pending builds are dropped."""
        for half in HALVES:
            self.worker.cancel(self.prefix + half)
            self._wanted[half] = None

    def waiting(self, halves) -> list:
        """The ones of ``halves`` whose requested plan is not on screen yet."""
        return [h for h in halves if self._wanted[h] is not None]

    def drawn(self, half: str, generation: int) -> None:
        """The scene drew this half's newest plan for the first time: note the latency (of an
        edit of the current ``generation``: the edit latency, from the change to this frame)."""
        shown = self.shown[half]
        if shown is not None and shown.requested_at:
            now = self.clock()
            self.last_latency = now - shown.requested_at
            self.last_phases = phases(shown, now)
            shown.requested_at = 0.0
            if shown.edit and shown.generation == generation:
                self.last_edit = (self.last_latency, shown.cached)
                if not shown.cached:
                    self.edit_latencies.append(self.last_latency)

    def edit_waits_for_screen(self, halves) -> bool:
        """Whether the plan of an edit is ready and not drawn yet (in one of ``halves``)."""
        return any(s is not None and s.edit and s.requested_at for s in (self.shown[h] for h in halves))

    def _remember(self, key, plan, seconds) -> None:
        self._cache[key] = (plan, seconds)
        self._cache.move_to_end(key)
        while len(self._cache) > PLAN_CACHE_SIZE:
            self._cache.popitem(last=False)

    def _show(self, half, plan, key, generation, seconds, cached, requested_at=None) -> None:
        at = requested_at if requested_at is not None else self._requested_at.get(half, self.clock())
        self.shown[half] = Shown(plan, key, generation, seconds, at, cached,
                                 edit=self._edit_request.get(half, False),
                                 document=self._documents.get(generation, 0))
        self._wanted[half] = None
