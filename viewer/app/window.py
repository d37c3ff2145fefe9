"""The viewer window: glfw + an OpenGL 4.3 core context + moderngl + ImGui (imgui-bundle's glfw and
OpenGL 3 backends).  ``run_viewer`` is what ``semisharp view`` calls.

Layers (viewer/app/): this module turns glfw events into calls of ``Input`` (input.py), which acts
on the ``ViewerState`` (state.py: the document and what derives from it, no GL, no ImGui); the
``Panel`` (panel.py) edits the same state; the ``Scene`` (scene.py) keeps the GPU objects and draws.

One frame (``ViewerWindow.step``): poll events; take finished work from the worker thread; lay
out the panel (ImGui); bring the GPU objects up to date (a plan that arrived is swapped in); draw
the 3D view into a 4x multisampled framebuffer, resolve it into the window-sized picture and draw
the panel on it; save a requested screenshot from that picture; copy it to the window and swap.
Rebuilds never block a frame: they run on the worker thread while the old surface is drawn.
"""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path

from ..errors import SemisharpError
from ..options import Options
from .clock import Clock, Deadline, default_clock, pause

MIN_SIZE = (320, 240)
FONT_SIZE = 15.0
IDLE_AFTER_FRAMES = 3       # frames drawn after the last input before the loop waits for events
IDLE_WAIT = 0.25            # seconds the idle loop sleeps at most (it wakes on any event)
BUILD_POLL = 0.02           # ... while the worker builds, so that its result is shown at once
BUILD_FRAME_INTERVAL = 0.1  # seconds between frames drawn for input while the worker builds
# the phases of a frame (ViewerWindow.frame_phases): the panel laid out (and the worker's results
# taken), the GPU objects brought up to date (a new plan's upload and evaluation), the 3D view and the
# panel drawn, the picture copied to the window and swapped
FRAME_PHASES = ("panel", "sync", "draw", "swap")
TEXT_POLL = 0.02            # seconds the loop waits at most for events while a text field is active


def _printable_key(glfw, key: int) -> bool:
    """Whether a key types a character (its character event carries what it types)."""
    return (glfw.KEY_SPACE <= key <= glfw.KEY_GRAVE_ACCENT or key in (glfw.KEY_WORLD_1, glfw.KEY_WORLD_2)
            or (glfw.KEY_KP_0 <= key <= glfw.KEY_KP_EQUAL and key != glfw.KEY_KP_ENTER))


class NoDisplay(SemisharpError):
    """No window can be opened here (no display server, or glfw cannot make a window)."""


def _no_display_message(reason: str) -> str:
    return (f"view needs a display and {reason}: for a picture without one use "
            "'semisharp render MESH -o OUT.png', or run the viewer on a virtual display: "
            "'xvfb-run semisharp view ...'")


def _release_current_egl():
    """Make a current EGL context (e.g. the headless one of viewer.gpu.context) not current, and
    return what makes it current again (or None where none was).

    libglvnd lets a thread have an EGL or a GLX context current, not both: glXMakeCurrent for the
    window fails with an X error (which ends the process) while an EGL context is current.
    """
    if not sys.platform.startswith("linux"):
        return None
    import ctypes.util
    try:
        egl = ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so.1")
    except OSError:
        return None
    for name in ("eglGetCurrentContext", "eglGetCurrentDisplay", "eglGetCurrentSurface"):
        getattr(egl, name).restype = ctypes.c_void_p
    egl.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
    context = egl.eglGetCurrentContext()
    if not context:
        return None
    display = egl.eglGetCurrentDisplay()
    draw, read = egl.eglGetCurrentSurface(0x3059), egl.eglGetCurrentSurface(0x305A)   # EGL_DRAW, EGL_READ
    egl.eglMakeCurrent(display, None, None, None)
    return lambda: egl.eglMakeCurrent(display, draw, read, context)


def check_display() -> None:
    """Refuse early, with one line, where no display server is named (Linux and the BSDs)."""
    if sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
            raise NoDisplay(_no_display_message("none is set (no DISPLAY or WAYLAND_DISPLAY)"))


class ViewerWindow:
    """A glfw window showing a ViewerState; ``step()`` draws one frame.  Use as a context manager
    or call ``close()``.  Only one at a time per process (glfw and ImGui are global).  ``clock``
    (viewer/app/clock.py) is the state's and times the frames."""

    def __init__(self, path: str, options: Options, size=(1280, 800), cage: bool = False, mesh=None,
                 worker=None, recent=None, clock: Clock = default_clock):
        from ..mesh.io import is_usd, read_mesh

        if mesh is None and is_usd(path):         # a USD file is a scene: every mesh it draws
            from ..mesh.scene import read_scene
            mesh = read_scene(path)
        mesh = mesh if mesh is not None else read_mesh(path)
        check_display()
        import glfw
        import moderngl
        from imgui_bundle import imgui, implot

        from ..gpu.context import check_capabilities
        from .input import Input
        from .panel import Panel
        from .scene import Scene
        from .state import ViewerState

        self._glfw, self._imgui, self._implot = glfw, imgui, implot
        self.clock = clock
        self._errors: list[str] = []
        glfw.set_error_callback(lambda code, text: self._errors.append(
            text.decode(errors="replace") if isinstance(text, bytes) else str(text)))
        if not glfw.init():
            raise NoDisplay(_no_display_message(f"glfw cannot start ({self._last_error()})"))
        self.window = None
        self._imgui_ready = False
        self.state = self.scene = None
        self._restore_egl = _release_current_egl()
        try:
            self._open_window(path, size)
            self.ctx = moderngl.create_context(require=430)
            check_capabilities(self.ctx)
            self._start_imgui()
            self.state = ViewerState(mesh, path, options, cage=cage, worker=worker, recent=recent, clock=clock)
            self.state.gpu_name = self.ctx.info.get("GL_RENDERER", "")
            self.state.worker.on_done = glfw.post_empty_event      # show a finished plan at once
            self.scene = Scene(self.ctx)
            self.input = Input(self.state)
            self.input.picker = self.pick
            self.input.boxer = self.box_select
            self.panel = Panel(self.state)
            self._install_callbacks()
        except BaseException:
            self.close()
            raise
        self._title = None
        self._events = self._events_seen = 0     # input events so far / at the last frame
        self._quiet_frames = 0
        self._text_click = False                 # a left press into a text field not taken by ImGui yet
        self.frames = 0
        self.profile = False                     # the bench's phases: see _finish_for_profile
        self.frame_phases: dict = {}             # the last frame's seconds per FRAME_PHASES
        self.last_pixels = None
        self._last_step = float("-inf")

    # ------------------------------------------------------------------ setup

    def _last_error(self) -> str:
        return self._errors[-1] if self._errors else "no reason given"

    def _open_window(self, path: str, size) -> None:
        glfw = self._glfw
        glfw.default_window_hints()
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 4)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.SCALE_TO_MONITOR, True)        # high-DPI: window units follow the monitor
        glfw.window_hint(glfw.RESIZABLE, True)
        glfw.window_hint(glfw.DEPTH_BITS, 0)                  # the 3D view draws offscreen (4x MSAA)
        w, h = (max(int(v), m) for v, m in zip(size, MIN_SIZE))
        self.window = glfw.create_window(w, h, f"semisharp - {Path(path).name}", None, None)
        if not self.window:
            raise NoDisplay(_no_display_message(
                f"glfw cannot open an OpenGL 4.3 core window ({self._last_error()})"))
        glfw.set_window_size_limits(self.window, *MIN_SIZE, glfw.DONT_CARE, glfw.DONT_CARE)
        glfw.make_context_current(self.window)
        glfw.swap_interval(1)                                 # vsync

    def _start_imgui(self) -> None:
        imgui, implot = self._imgui, self._implot
        imgui.create_context()
        implot.create_context()
        io = imgui.get_io()
        io.set_ini_filename("")                               # no imgui.ini in the user's directory
        self.ui_scale = self._ui_scale()
        import imgui_bundle
        font = Path(imgui_bundle.__file__).parent / "assets" / "fonts" / "DroidSans.ttf"
        if font.is_file():
            io.fonts.add_font_from_file_ttf(str(font), FONT_SIZE * self.ui_scale)
        style = imgui.get_style()
        imgui.style_colors_dark(style)
        style.window_rounding = 0.0
        style.scale_all_sizes(self.ui_scale)
        address = ctypes.cast(self.window, ctypes.c_void_p).value
        self._address = address
        if not imgui.backends.glfw_init_for_opengl(address, False):
            raise SemisharpError("the ImGui glfw backend could not start")
        if not imgui.backends.opengl3_init("#version 430"):
            raise SemisharpError("the ImGui OpenGL 3 backend could not start")
        self._imgui_ready = True

    def _ui_scale(self) -> float:
        """Panel scale: the monitor's content scale, less what the framebuffer already scales."""
        glfw = self._glfw
        sx, _ = glfw.get_window_content_scale(self.window)
        fw, _ = glfw.get_framebuffer_size(self.window)
        ww, _ = glfw.get_window_size(self.window)
        return max(1.0, float(sx) / (fw / ww if ww and fw else 1.0))

    def _install_callbacks(self) -> None:
        glfw, backends = self._glfw, self._imgui.backends
        win = self.window
        # each event goes to ImGui first, then to the viewer unless ImGui wants it
        glfw.set_cursor_pos_callback(win, lambda w, x, y: self.mouse_move(x, y))
        glfw.set_mouse_button_callback(win, lambda w, b, act, mods: self.mouse_button(b, act, mods))
        glfw.set_scroll_callback(win, lambda w, dx, dy: self.scroll(dx, dy))
        glfw.set_key_callback(win, lambda w, k, sc, act, mods: self.key(k, act, mods, sc))
        glfw.set_char_callback(win, lambda w, c: self.char(c))
        glfw.set_drop_callback(win, lambda w, paths: self.drop(paths))
        glfw.set_window_focus_callback(win, lambda w, f: self._other_event(backends.glfw_window_focus_callback, int(f)))
        glfw.set_cursor_enter_callback(win, lambda w, e: self._other_event(backends.glfw_cursor_enter_callback, int(e)))
        glfw.set_window_refresh_callback(win, lambda w: self._other_event())
        glfw.set_framebuffer_size_callback(win, lambda w, width, height: self._other_event())

    # ------------------------------------------------------------------ events (what glfw calls; tests too)

    def _other_event(self, forward=None, *args) -> None:
        self._events += 1
        if forward is not None:
            forward(self._address, *args)

    def drop(self, paths) -> None:
        self._events += 1
        self.input.on_drop(paths)

    def mouse_move(self, x: float, y: float) -> None:
        self._events += 1
        self._imgui.backends.glfw_cursor_pos_callback(self._address, float(x), float(y))
        self.input.on_cursor(x, y)

    def mouse_button(self, button: int, action: int, mods: int = 0) -> None:
        self._events += 1
        imgui = self._imgui
        if action == self._glfw.PRESS and button == self._glfw.MOUSE_BUTTON_LEFT:
            # a click into a text field makes it take the keys typed next, even before the frame
            # that activates it (at a few frames a second the first letters would be shortcuts);
            # a click elsewhere gives them back to the viewer
            self._text_click = imgui.get_mouse_cursor() == imgui.MouseCursor_.text_input
            self.input.captured_keyboard = self._text_click
        imgui.backends.glfw_mouse_button_callback(self._address, button, action, mods)
        self.input.on_mouse_button(button, action, mods)

    def scroll(self, dx: float, dy: float) -> None:
        self._events += 1
        self._imgui.backends.glfw_scroll_callback(self._address, float(dx), float(dy))
        self.input.on_scroll(dx, dy)

    def key(self, key: int, action: int, mods: int = 0, scancode: int = 0) -> None:
        self._events += 1
        glfw = self._glfw
        typing = self.typing()
        # Tab is the selection mode's key: ImGui would move its keyboard focus into the panel.  While
        # text is typed, the keys of characters stay out of ImGui: their character events carry the
        # text, and ImGui takes every character queued since the last frame in one frame, but a key
        # pressed and released between two frames over two (its input queue "trickles"), so that
        # at a few frames a second the keys of a path typed fast would fall behind
        chars = typing and _printable_key(glfw, key) and not mods & (glfw.MOD_CONTROL | glfw.MOD_ALT | glfw.MOD_SUPER)
        if (key != glfw.KEY_TAB or typing) and not chars:
            self._imgui.backends.glfw_key_callback(self._address, key, scancode, action, mods)
        self.input.on_key(key, action, mods)

    def char(self, codepoint: int) -> None:
        self._events += 1
        self._imgui.backends.glfw_char_callback(self._address, codepoint)
        self.input.on_char(codepoint)

    # ------------------------------------------------------------------ frames

    @property
    def should_close(self) -> bool:
        """Whether the window is to close now.  Closing it (the window manager's close button,
        Ctrl+Q) with unsaved edits opens the save / discard / cancel prompt instead."""
        state = self.state
        if state.close_confirmed:
            return True
        if not (self._glfw.window_should_close(self.window) or self.input.quit_requested):
            return False
        self._glfw.set_window_should_close(self.window, False)
        self.input.quit_requested = False
        if state.request_close():
            state.close_confirmed = True
            return True
        self._events += 1                       # draw the prompt
        return False

    def pick(self, x: float, y: float, kind: str | None = None):
        """The cage element (of ``kind``, default the selection mode) under window point (x, y) as
        the last frame drew it (viewer/app/picking.py), or None; nothing while the cage is hidden.
        Every shown mesh is picked from: the nearest hit wins, and says its mesh (``Hit.mesh``)."""
        import dataclasses

        from .picking import pick
        state, scene = self.state, self.scene
        if not state.view.cage or scene is None or scene.drawn_positions is None:
            return None
        for half, view in scene.views.items():
            rx, ry, rw, rh = view.rect
            if rx <= x < rx + rw and ry <= y < ry + rh:
                depth = None if state.view.xray else scene.surface_depth(view)
                best = None
                for i, entry in state.visible_entries():
                    positions, topology = scene.positions_of(i), entry.doc.topology
                    if positions is None or len(positions) != topology.num_vertices:
                        continue
                    hit = pick(kind or state.view.selection_mode, (x, y), positions, topology, view, depth)
                    if hit is not None and (best is None or (hit.distance, hit.depth) < (best.distance, best.depth)):
                        best = dataclasses.replace(hit, mesh=i)
                if best is not None and not state.is_scene:
                    best = dataclasses.replace(best, mesh=None)   # one mesh: a hit as it always was
                return best
        return None

    def box_select(self, box):
        """The cage elements (of the selection mode) in the window rectangle ``box`` (x0, y0, x1, y1;
        in the half where it began) that the last frame shows (viewer/app/picking.py; x-ray: all)."""
        import numpy as np

        from .picking import box_select
        state, scene = self.state, self.scene
        if not state.view.cage or scene is None or scene.drawn_positions is None \
                or len(scene.drawn_positions) != state.topology.num_vertices:
            return np.zeros(0, np.int64)
        for half, view in scene.views.items():
            rx, ry, rw, rh = view.rect
            if rx <= box[0] < rx + rw and ry <= box[1] < ry + rh:
                depth = None if state.view.xray else scene.surface_depth(view)
                return box_select(state.view.selection_mode, box, scene.drawn_positions, state.topology, view, depth)
        return np.zeros(0, np.int64)

    def _draw_box(self) -> None:
        """B: lines through the cursor until the button goes down, then the box (over the view)."""
        box = self.input.box
        if box is None:
            return
        imgui = self._imgui
        dl = imgui.get_foreground_draw_list()
        x, y = self.input.cursor
        vx, vy, vw, vh = self.state.view_rect
        line, fill = 0xD0302A26, 0x30302A26
        if box.start is None:
            dl.add_line(imgui.ImVec2(vx, y), imgui.ImVec2(vx + vw, y), line, 1.0)
            dl.add_line(imgui.ImVec2(x, vy), imgui.ImVec2(x, vy + vh), line, 1.0)
            return
        (x0, y0), (x1, y1) = box.start, (x, y)
        lo, hi = imgui.ImVec2(min(x0, x1), min(y0, y1)), imgui.ImVec2(max(x0, x1), max(y0, y1))
        dl.add_rect_filled(lo, hi, fill)
        dl.add_rect(lo, hi, line, 0.0, 0, 1.5)

    def _update_hover(self) -> None:
        """What a click would pick now (highlighted): nothing while dragging or off the view."""
        state, inp = self.state, self.input
        hover = None
        if state.view.cage and inp.dragging is None and inp.grab is None and inp.crease is None \
                and not inp.captured_mouse and inp.in_view(*inp.cursor) and state.prompt is None:
            hover = self.pick(*inp.cursor)
        state.hover = hover

    def framebuffer_size(self) -> tuple:
        return tuple(self._glfw.get_framebuffer_size(self.window))

    def window_size(self) -> tuple:
        return tuple(self._glfw.get_window_size(self.window))

    def step(self) -> bool:
        """Draw one frame; False once the window should close."""
        glfw, imgui = self._glfw, self._imgui
        glfw.poll_events()
        if self.should_close:
            return False
        state = self.state
        state.poll()
        fb, win = self.framebuffer_size(), self.window_size()
        if fb[0] <= 0 or fb[1] <= 0 or win[0] <= 0 or win[1] <= 0:   # minimised
            glfw.wait_events_timeout(0.1)
            return True
        clock = self.clock
        start = self._last_step = clock()
        marks = [start]
        state.tick(start)
        mesh = f" - {state.mesh_label()}" if state.is_scene else ""
        title = f"semisharp - {Path(state.path).name}{mesh}{' *' if state.dirty else ''}"
        if title != self._title:
            glfw.set_window_title(self.window, title)
            self._title = title

        interactive = state.interactive_now()
        state.interactive_picture = self.scene.interactive_picture() if interactive else (0, 1.0)
        imgui.backends.opengl3_new_frame()
        imgui.backends.glfw_new_frame()
        imgui.new_frame()
        panel_width = self.panel.draw(state, win, self.ui_scale, {"gpu": state.gpu_name})
        state.view_rect = (panel_width, 0.0, max(win[0] - panel_width, 1.0), float(win[1]))
        from .panel import draw_overlays
        draw_overlays(state, self.ui_scale)
        self._draw_box()
        imgui.render()
        io = imgui.get_io()
        self.input.captured_mouse = io.want_capture_mouse
        # the panel takes keys only while text is typed into it (a path, a number): it has no
        # keyboard navigation, and a modal question the viewer answers keys for itself
        self.input.captured_keyboard = self.typing()
        if not self.input_queued():
            self._text_click = False

        self._update_hover()
        marks.append(clock())
        self.scene.sync(state)
        self._finish_for_profile()
        marks.append(clock())
        drawn = self.scene.draw(state, fb, (fb[0] / win[0], fb[1] / win[1]), state.multisample_now(),
                                interactive)
        imgui.backends.opengl3_render_draw_data(imgui.get_draw_data())   # into the scene's picture
        self._finish_for_profile()
        marks.append(clock())
        if state.screenshot_requests:
            self._save_screenshots()
        self.scene.present()
        glfw.swap_buffers(self.window)
        marks.append(clock())
        self.frame_phases = dict(zip(FRAME_PHASES, (b - a for a, b in zip(marks, marks[1:]))))
        for mesh, half in drawn:
            state.plan_drawn(half, mesh)
        self.frames += 1
        self._quiet_frames = 0 if self._events != self._events_seen else self._quiet_frames + 1
        self._events_seen = self._events
        state.frame_times.append(self.clock() - start)
        if interactive:
            self.scene.adapt(state.frame_times[-1])    # the next interactive frame's resolution
        if state.view.animate:
            state.animation_frames.append(state.frame_times[-1])
        return True

    def _finish_for_profile(self) -> None:
        """With ``profile`` set (the bench), wait for the GL work queued so far, so that each phase
        of ``frame_phases`` holds its own GPU time (else it lands wherever the driver waits)."""
        if self.profile:
            self.ctx.finish()

    def idle(self) -> bool:
        """Whether the picture is settled: no input since the last frame and none for a few frames
        before (ImGui needs them to settle its hover states), no screenshot due, no new plan to
        show, multisampled as asked, drawn at full resolution once no longer interactive.  While the worker builds, the few frames are not waited for:
        the "building..." note is drawn already, and not drawing leaves the worker the processor
        (and Python's interpreter lock); they follow when the new plan is shown."""
        state = self.state
        settled = self._quiet_frames >= IDLE_AFTER_FRAMES or state.worker.busy()
        journal = state.journal_wait()
        if state.view.animate or (journal is not None and journal <= 0) or self.input_queued():
            return False
        return (settled and self._events == self._events_seen and not state.screenshot_requests
                and not state.frame_pending and not any(h.fresh for h in self.scene.all_halves())
                and (self.scene.multisampled or not state.multisample_now() or not self.scene.samples)
                and (self.scene.reduced >= 1.0 or state.interactive_now()))

    def typing(self) -> bool:
        """Whether keys go to a text field of the panel: one is active (also in the frame that
        activated it, before ImGui says it wants text input), or a click into one waits in ImGui's
        input queue."""
        imgui = self._imgui
        context = imgui.get_current_context()
        active = context.active_id != 0 and context.active_id == context.input_text_state.id_
        return bool(imgui.get_io().want_text_input or active or (self._text_click and self.input_queued()))

    def input_queued(self) -> bool:
        """Whether ImGui holds input it has not taken yet: it takes a key pressed and released
        between two frames over two frames (and so, at a slow frame rate, a burst of typing over
        many); the loop draws on until it has taken all of it."""
        return self._imgui.get_current_context().input_events_queue.size() > 0

    def run_once(self) -> bool:
        """One turn of the interactive loop: while idle, sleep until an event (while the worker
        builds, only briefly, to show its result at once; while a text field is active, polling
        every TEXT_POLL seconds) and draw nothing if none came; otherwise draw a frame.  Input ImGui
        has not taken yet is never left waiting for the next event.  False once the window is
        closing."""
        worker = self.state.worker
        if worker.has_results():
            return self.step()         # new tables: on screen now (their wake-up event may be spent)
        wait = self._last_step + BUILD_FRAME_INTERVAL - self.clock()
        if worker.busy() and wait > 0:
            # input while tables build (a slider dragged): fewer frames leave the worker the
            # processor, so the newest value reaches the screen sooner; the events wait for the next
            self._glfw.wait_events_timeout(wait)
            return not self.should_close
        if self.idle():
            timeout = BUILD_POLL if worker.busy() else IDLE_WAIT
            if self.input.captured_keyboard:
                timeout = min(timeout, TEXT_POLL)
            journal = self.state.journal_wait()
            if journal is not None:
                timeout = min(timeout, max(journal, 0.0))
            if self.scene.reduced < 1.0:      # the full picture once still, not an idle wait later
                from .state import MOTION_SETTLE
                timeout = min(timeout, max(self.state.last_motion + MOTION_SETTLE - self.clock(), 0.0))
            self._glfw.wait_events_timeout(timeout)
            if journal is not None and self.state.journal_wait() <= 0:
                return self.step()
            if self._events == self._events_seen and not worker.has_results():
                return not self.should_close
        return self.step()

    def pixels(self):
        """The last frame's picture (panel included): (h, w, 3) uint8, first row at the top."""
        return self.scene.read_pixels()

    def _save_screenshots(self) -> None:
        from ..gpu.png import write_png
        from .state import one_line
        state = self.state
        requests, state.screenshot_requests = state.screenshot_requests, []
        image = self.scene.read_pixels()
        for path in requests:
            try:
                target = Path(path) if path is not None else state.screenshot_path()
                write_png(target, image)        # a temporary file renamed into place
                state.message = f"saved {target.name}"
            except (SemisharpError, OSError) as err:
                if path is not None:
                    raise
                state.error = f"screenshot not saved: {one_line(err)}"

    def wait_until_shown(self, timeout: float = 60.0) -> None:
        """Step frames until every requested plan is on screen (tests and scripted runs)."""
        deadline = Deadline(timeout)
        while True:
            if not self.step():
                return
            state = self.state
            ready = not state.building() and all(
                self.scene.parts[i][h].shown is e.plans.shown[h] and e.plans.shown[h] is not None
                for i, e in state.visible_entries() for h in state.visible_halves()
                if i < len(self.scene.parts))
            if ready and not state.frame_pending:
                return
            if state.shown["left"] is None and state.error:
                raise SemisharpError(state.error)
            if deadline.passed():
                raise SemisharpError("the viewer's tables took too long to build")
            pause(0.002)
            # while the worker builds, its result is waited for rather than frames drawn that show
            # only "building..." (a scene's frame draws every mesh; the worker gets the processor)
            worker = state.worker
            while worker.busy() and not worker.has_results() and not deadline.passed():
                pause(BUILD_POLL / 4)

    def run(self, frames: int | None = None, screenshot: str | None = None) -> int:
        """The event loop until the window closes (0); with ``frames``, draw that many frames once
        the model is on screen, save the last one to ``screenshot`` (if given) and return 0."""
        if frames is None:
            while self.run_once():      # idle: sleeps until an event (no busy redrawing)
                pass
            return 0
        self.wait_until_shown()
        for i in range(max(int(frames), 1)):
            if i == max(int(frames), 1) - 1 and screenshot is not None:
                self.state.request_screenshot(str(screenshot))
            if not self.step():
                break
        return 0

    def close(self) -> None:
        """Release the GPU objects, ImGui and the window (glfw is terminated)."""
        glfw = self._glfw
        if self.scene is not None:
            self.scene.release()
            self.scene = None
        if self.state is not None:
            self.state.close()
        if self._imgui_ready:
            self._imgui.backends.opengl3_shutdown()
            self._imgui.backends.glfw_shutdown()
            self._implot.destroy_context()
            self._imgui.destroy_context()
            self._imgui_ready = False
        if self.window is not None:
            glfw.destroy_window(self.window)
            self.window = None
        glfw.terminate()
        if self._restore_egl is not None:
            self._restore_egl()
            self._restore_egl = None

    def __enter__(self) -> "ViewerWindow":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def run_viewer(path: str, options: Options, size=(1280, 800), frames: int | None = None,
               screenshot: str | None = None, cage: bool = False, mesh=None) -> int:
    """Open the viewer on ``path`` (what ``semisharp view`` runs; ``mesh``: already read from it);
    returns the exit status.

    0 when the window is closed (or after ``frames`` frames, the last one saved to ``screenshot``);
    2 with one line on stderr when the mesh cannot be read, no window can be opened (no display:
    it points to ``semisharp render`` and ``xvfb-run``) or the screenshot cannot be written.
    """
    from .state import one_line
    try:
        with ViewerWindow(path, options, size=size, cage=cage, mesh=mesh) as viewer:
            return viewer.run(frames, screenshot)
    except (SemisharpError, OSError) as err:
        print(f"semisharp: {one_line(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("semisharp: interrupted", file=sys.stderr)
        return 130
