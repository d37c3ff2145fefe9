"""``semisharp bench --window`` (under a display: ``xvfb-run -a semisharp bench --window``) drives the
real viewer window (viewer.app.window.ViewerWindow.run_once, the loop ``semisharp view`` runs) at
WINDOW_SIZE, once on a quiet machine and once with a second process spinning on one core, per case:

    window_edit_ms        a smooth edge made sharp (one undoable edit, as a click on the panel's
                          sharpness does) -> the first frame drawn with its tables, the window's
                          own "to the screen" latency (viewer.app.plans); median of WINDOW_EDITS
                          edits, each of another edge, each after the picture settled
    window_edit_phases    of those edits, the median of each phase (viewer.app.plans.phases):
                          queued, build (the worker), wait (built -> taken by a frame), frame (that
                          frame), and of that frame (ViewerWindow.frame_phases, GL finished per
                          phase): panel, sync (the new plan's upload and evaluation), draw, swap
    interactive_frame_ms  a frame while the camera orbits (one step of a drag per frame), median
                          of WINDOW_MOTION_FRAMES frames after a few to start the motion
    still_frame_ms        a frame once the camera is still and the full picture drawn (multisampled)
    interactive_note      what the status area says while the camera moves (the reduced picture)
    load_average          the machine's one-minute load after the case (the spinner counts 1)

It lives with the viewer (it drives the window) and takes the cases, the machine's description and
the heap setting from viewer.bench, the layer below."""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from ..bench import SHARED_DATA, machine_info
from ..memory import keep_heap
from ..options import Options
from ..resources import bench_model_path, default_model_path

WINDOW_SIZE = (1280, 800)
WINDOW_LEVELS = (3, 4)
WINDOW_EDITS = 5
WINDOW_MOTION_FRAMES = 30
WINDOW_FIELDS = ("model", "level", "load", "faces", "window_edit_ms", "window_edit_phases",
                 "interactive_frame_ms", "still_frame_ms", "interactive_note", "load_average")
EDIT_TIMEOUT_S = 60.0


def window_cases() -> list:
    """(model, path) of the window bench: Suzanne, Fandisk4, RockerArm and catmark_car."""
    return [("suzanne", SHARED_DATA / "models" / "suzanne.obj"),
            ("Fandisk4", SHARED_DATA / "paper-models" / "Fandisk4.obj"),
            ("RockerArm", SHARED_DATA / "paper-models" / "RockerArm.obj"),
            ("catmark_car", bench_model_path("catmark_car.obj"))]


def smooth_edges(state, count: int) -> np.ndarray:
    """``count`` edges of the selected mesh with no sharpness, spread over its edge list."""
    doc = state.doc
    sharp = np.asarray(doc.edited.arrays["crease"]) > 0
    free = np.flatnonzero(~sharp)
    return free[np.linspace(0, len(free) - 1, count + 2).astype(np.int64)[1:-1]]


def _settle(viewer, timeout: float = 30.0) -> None:
    """Run the loop until the picture is final (the full picture drawn, nothing pending)."""
    from .clock import Deadline
    deadline = Deadline(timeout)
    while not deadline.passed():
        if not viewer.run_once():
            return
        if viewer.idle() and not viewer.state.building():
            return


def window_edits(viewer, edits: int) -> tuple[list, list]:
    """(latencies ms, phases ms per edit) of ``edits`` edges made sharp, one by one, in the loop."""
    from .clock import Deadline
    state = viewer.state
    plans = state.plans
    latencies, phases = [], []
    for edge in smooth_edges(state, edits):
        _settle(viewer)
        seen = len(plans.edit_latencies)
        t0 = viewer.clock()
        state.doc.set_sharpness_values("crease", [int(edge)], [2.0])
        request = viewer.clock() - t0
        state.doc.end_gesture()
        deadline = Deadline(EDIT_TIMEOUT_S)
        while len(plans.edit_latencies) == seen and not deadline.passed():
            if not viewer.run_once():
                break
        if len(plans.edit_latencies) == seen:
            raise RuntimeError("an edit's tables never reached the window")
        latencies.append(plans.edit_latencies[-1] * 1e3)
        one = {k: v * 1e3 for k, v in (plans.last_phases or {}).items()}
        one["request"] = request * 1e3
        one.update({f"frame_{k}": v * 1e3 for k, v in viewer.frame_phases.items()})
        phases.append(one)
    return latencies, phases


def window_motion(viewer, frames: int) -> tuple[list, str | None]:
    """(frame times ms while the camera orbits, the status area's note meanwhile)."""
    state = viewer.state
    _settle(viewer)
    times, note = [], None
    for k in range(frames + 3):
        state.camera.orbit(0.01, 0.0)
        state.note_motion()
        t0 = viewer.clock()
        viewer.step()
        if k >= 3:
            times.append((viewer.clock() - t0) * 1e3)
            note = getattr(state, "interactive_note", lambda: None)() or note
    return times, note


def window_still(viewer, frames: int = 5) -> list:
    """Frame times (ms) of the full picture once still (multisampled as the settings say)."""
    from .clock import Deadline
    deadline = Deadline(30.0)
    while not (viewer.idle() and viewer.scene.multisampled == bool(viewer.scene.samples)) \
            and not deadline.passed():
        viewer.run_once()
    times = []
    for _ in range(frames):
        viewer._events += 1                 # a frame drawn for an input that changes nothing
        t0 = viewer.clock()
        viewer.step()
        times.append((viewer.clock() - t0) * 1e3)
    return times


def window_case(model: str, path: Path, level: int, load: str, tmp: Path, edits: int, frames: int) -> dict:
    """One window case (see the section's comment); the model is copied into ``tmp`` (the viewer
    writes a recovery file beside a document it edits)."""
    from .recent import RecentFiles
    from .window import ViewerWindow
    copy = Path(tmp) / path.name
    shutil.copy(path, copy)
    with ViewerWindow(str(copy), Options(level=level), size=WINDOW_SIZE,
                      recent=RecentFiles(Path(tmp) / "recent.txt")) as viewer:
        viewer.profile = True
        viewer.wait_until_shown(timeout=600)
        row = {"model": model, "level": level, "load": load,
               "faces": len(viewer.scene.renderer("left").plan.faces.offsets) - 1}
        latencies, phases = window_edits(viewer, edits)
        row["window_edit_ms"] = statistics.median(latencies)
        row["window_edit_spread"] = (min(latencies), max(latencies))
        keys = sorted({k for p in phases for k in p})
        row["window_edit_phases"] = {k: round(statistics.median(p.get(k, 0.0) for p in phases), 2) for k in keys}
        motion, note = window_motion(viewer, frames)
        row["interactive_frame_ms"] = statistics.median(motion)
        row["interactive_note"] = note
        still = window_still(viewer)
        row["still_frame_ms"] = statistics.median(still)
    # the machine's load over the last minute, after the case (another user's work shows here)
    row["load_average"] = round(os.getloadavg()[0], 2) if hasattr(os, "getloadavg") else None
    copy.unlink(missing_ok=True)
    return row


def spin_one_core():
    """A second process that keeps one core busy (the "loaded" runs); terminate() it after."""
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def run_window_bench(json_path: str | None, quick: bool = False, loads=("quiet", "loaded")) -> int:
    """The window bench (see above): a table per load, and the JSON (``{"machine", "window"}``);
    ``quick``: Suzanne L3 alone (or the bundled model where ../shared/data is absent), 2 edits."""
    from .window import NoDisplay
    cases = [(m, p) for m, p in window_cases() if p.exists()]
    levels = WINDOW_LEVELS
    edits, frames = WINDOW_EDITS, WINDOW_MOTION_FRAMES
    if quick:
        cases = cases[:1] or [(default_model_path().stem, default_model_path())]
        levels, edits, frames = (3,), 2, 8
    machine = machine_info()
    machine["heap_kept"] = keep_heap()
    rows = []
    with tempfile.TemporaryDirectory(prefix="semisharp-bench-window-") as tmp:
        for load in loads:
            spinner = spin_one_core() if load == "loaded" else None
            try:
                for model, path in cases:
                    for level in levels:
                        try:
                            rows.append(window_case(model, path, level, load, Path(tmp), edits, frames))
                        except NoDisplay as err:
                            print(f"semisharp bench: {err}", file=sys.stderr)
                            return 2
                        print(f"  measured {model} L{level} ({load})", file=sys.stderr, flush=True)
            finally:
                if spinner is not None:
                    spinner.terminate()
                    spinner.wait()
    print(f"semisharp bench --window: ms at {WINDOW_SIZE[0]}x{WINDOW_SIZE[1]}, edits: median of {edits} "
          f"(min-max), frames: median of {frames}; {machine.get('cpu', machine['processor'])}, "
          f"{machine['cpu_count']} cores")
    print(format_window_table(rows))
    if json_path:
        out = [{k: r.get(k) for k in WINDOW_FIELDS} for r in rows]
        Path(json_path).write_text(json.dumps({"machine": machine, "window": out}, indent=2) + "\n")
    return 0


def format_window_table(rows) -> str:
    phase_keys = ("request", "queued", "build", "wait", "frame", "frame_panel", "frame_sync", "frame_draw", "frame_swap")
    head = ["model", "L", "load", "faces", "edit", "(min-max)"] + list(phase_keys) + ["moving", "still"]
    body = []
    for r in rows:
        ph = r.get("window_edit_phases") or {}
        lo, hi = r.get("window_edit_spread", (0.0, 0.0))
        body.append([r["model"], str(r["level"]), r["load"], f"{r['faces']:,}", f"{r['window_edit_ms']:.0f}",
                     f"{lo:.0f}-{hi:.0f}"] + [f"{ph.get(k, 0.0):.0f}" for k in phase_keys]
                    + [f"{r['interactive_frame_ms']:.0f}", f"{r['still_frame_ms']:.0f}"])
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(head)]
    line = lambda cells: "  ".join(c.rjust(w) for c, w in zip(cells, widths))
    return "\n".join([line(head)] + [line(b) for b in body])
