"""Input: window events (mouse, wheel, keys, characters, dropped files) -> actions on the ViewerState.

``Input(state)`` has one handler per kind of event, taking plain numbers (glfw's key and button
codes, cursor positions in window coordinates, y down), so tests and scripts drive the viewer
exactly as the window does.  ``captured_mouse`` / ``captured_keyboard`` say that the panel owns the
event (ImGui's want_capture_* flags); the window sets them each frame.  ``picker(x, y)`` (set by
the window) returns the cage element under a window point as the last frame drew it.

Mouse: a left click (press and release without moving) selects the cage element under the cursor
(shift: adds or removes it, alt: its edge loop); a left drag orbits, or moves the selection when it
starts on a selected element; middle drag (or shift + left drag) pans; the wheel zooms towards the
cursor (trackpads' fractional steps zoom smoothly), a horizontal scroll orbits.  KEYS lists every
shortcut; the keys-help overlay and the README show that list.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import glfw
import numpy as np

from .state import ZOOM_PER_SCROLL_STEP, ViewerState

SCROLL_ORBIT = 0.02     # view heights per horizontal scroll step
CLICK_SLOP = 3.0        # window units the cursor may move between press and release of a click

# (keys, what they do): the keys-help overlay shows this table
KEYS = (
    ("left drag", "orbit (over the poles too)"),
    ("middle drag, shift + left drag", "pan"),
    ("wheel, two-finger scroll", "zoom towards the cursor"),
    ("F", "frame all"),
    ("Home", "reset the view (as the model was opened)"),
    ("O", "orthographic / perspective"),
    ("numpad 1, 3, 7", "front, right, top view (Ctrl: back, left, bottom); 1, 3, 7 too with nothing selected"),
    ("M / N", "next picture mode / normal field"),
    ("C", "control cage on / off"),
    ("Tab", "selection mode: edges, vertices, faces (shows the cage)"),
    ("click", "select the cage element under the cursor (shift: add / remove)"),
    ("Alt + click", "select the edge loop through the edge"),
    ("Ctrl+A / Esc", "select all / none"),
    ("X", "x-ray: pick elements behind the surface too"),
    ("0 - 9, I", "sharpness of the selected edges (vertices) 0 - 9, infinite"),
    ("+ / -", "sharpness up / down by 0.5"),
    ("H", "selected faces: hole on / off"),
    ("G, drag a selected element", "move the selection in the view plane (click or Enter: done, Esc: cancel)"),
    ("Ctrl+Z / Ctrl+Shift+Z, Ctrl+Y", "undo / redo"),
    ("Ctrl+S / Ctrl+Shift+S", "save / save as (only the edited lines of the file change)"),
    ("V", "split view: variant A | B; V again: the single view as it was (options, camera)"),
    ("Page Up / Page Down", "level L up / down (S and W follow it down)"),
    ("D", "difference heat map of the two halves"),
    ("S", "screenshot next to the model"),
    ("P", "hide / show the panel"),
    ("? or F1", "this help (Esc closes it)"),
    ("drop an OBJ or USD file", "open it"),
    ("Ctrl+Q, closing the window", "quit (asks first when edits are unsaved)"),
)

_PRESET_KEYS = {
    glfw.KEY_KP_1: ("front", "back"), glfw.KEY_KP_3: ("right", "left"), glfw.KEY_KP_7: ("top", "bottom"),
}
_DIGITS = {getattr(glfw, f"KEY_{d}"): d for d in range(10)}
_DIGIT_PRESETS = {glfw.KEY_1: ("front", "back"), glfw.KEY_3: ("right", "left"), glfw.KEY_7: ("top", "bottom")}
_PLUS = (glfw.KEY_EQUAL, glfw.KEY_KP_ADD)
_MINUS = (glfw.KEY_MINUS, glfw.KEY_KP_SUBTRACT)
_REPEATING = set(_PRESET_KEYS) | set(_PLUS) | set(_MINUS) | {glfw.KEY_Z, glfw.KEY_Y}


@dataclass
class Press:
    """A left button press not yet known to be a click or a drag."""

    at: tuple
    mods: int
    on_selection: bool      # it is on a selected element: a drag moves the selection


@dataclass
class Grab:
    """A move of the selection in the view plane (G, or a drag that started on a selected element)."""

    ids: np.ndarray         # control vertices moved
    start: np.ndarray       # their positions when it began (k, 3)
    at: tuple               # the cursor when it began
    right: np.ndarray       # world offset per window unit to the right ...
    down: np.ndarray        # ... and down
    gesture: object
    by_drag: bool           # ends when the button is released


class Input:
    def __init__(self, state: ViewerState):
        self.state = state
        self.cursor = (0.0, 0.0)
        self.dragging: str | None = None        # "orbit" or "pan" while a button is held
        self.captured_mouse = False
        self.captured_keyboard = False
        self.quit_requested = False
        self.picker = None                      # (x, y, kind=None) -> picking.Hit or None (the window's)
        self.press: Press | None = None
        self.grab: Grab | None = None
        self._gestures = 0

    # ------------------------------------------------------------------ geometry

    def _rect_at(self, x: float, y: float):
        """(x, y, w, h) of the half of the view under the cursor (the whole view if none)."""
        rects = self.state.half_rects()
        for _, rect in rects:
            rx, ry, rw, rh = rect
            if rx <= x < rx + rw and ry <= y < ry + rh:
                return rect
        return rects[0][1]

    def in_view(self, x: float, y: float) -> bool:
        vx, vy, vw, vh = self.state.view_rect
        return vx <= x < vx + vw and vy <= y < vy + vh

    def _pick(self, x: float, y: float, kind: str | None = None):
        return self.picker(x, y, kind) if self.picker is not None else None

    # ------------------------------------------------------------------ mouse

    def on_cursor(self, x: float, y: float) -> None:
        px, py = self.cursor
        self.cursor = (float(x), float(y))
        if self.grab is not None:
            self._move_grab()
            return
        if self.press is not None and self.dragging is None:
            sx, sy = self.press.at
            if math.hypot(x - sx, y - sy) <= CLICK_SLOP:
                return
            mods = self.press.mods
            if self.press.on_selection and not mods & (glfw.MOD_SHIFT | glfw.MOD_ALT):
                self.press = None
                self.start_grab(by_drag=True, at=(sx, sy))
                self._move_grab()
                return
            self.dragging = "pan" if mods & glfw.MOD_SHIFT else "orbit"
            self.press = None
            px, py = sx, sy                     # the drag starts where the button went down
        if self.dragging is None:
            return
        _, _, _, h = self._rect_at(px, py)
        dx, dy = (x - px) / max(h, 1.0), (y - py) / max(h, 1.0)
        if self.dragging == "orbit":
            self.state.camera.orbit(dx, dy)
        else:
            self.state.camera.pan(dx, dy)
        self.state.note_motion()

    def on_mouse_button(self, button: int, action: int, mods: int = 0) -> None:
        if action == glfw.RELEASE:
            if button == glfw.MOUSE_BUTTON_LEFT and self.press is not None:
                press, self.press = self.press, None
                self._click(press.mods)
            if self.grab is not None and self.grab.by_drag and button == glfw.MOUSE_BUTTON_LEFT:
                self.end_grab(confirm=True)
            self.dragging = None
            return
        if action != glfw.PRESS:
            return
        if self.grab is not None:
            self.end_grab(confirm=button == glfw.MOUSE_BUTTON_LEFT)
            return
        if self.captured_mouse or not self.in_view(*self.cursor) or self.state.prompt is not None:
            return
        if button == glfw.MOUSE_BUTTON_MIDDLE:
            self.dragging = "pan"
        elif button == glfw.MOUSE_BUTTON_LEFT:
            self.press = Press(self.cursor, mods, self._on_selection())

    def _on_selection(self) -> bool:
        state = self.state
        if not len(state.selection):
            return False
        hit = self._pick(*self.cursor)
        return hit is not None and bool(np.isin(hit.index, state.selection))

    def _click(self, mods: int) -> None:
        """A left click in the view: select (see the module docstring)."""
        state = self.state
        if not state.view.cage:
            return
        loop = bool(mods & glfw.MOD_ALT)
        hit = self._pick(*self.cursor, "edge" if loop else None)
        if loop and hit is None:
            return
        state.select(hit, toggle=bool(mods & glfw.MOD_SHIFT), loop=loop)

    def on_scroll(self, dx: float, dy: float) -> None:
        if self.captured_mouse or not self.in_view(*self.cursor):
            return
        rx, ry, rw, rh = self._rect_at(*self.cursor)
        x, y = self.cursor
        ndc = (2.0 * (x - rx) / max(rw, 1.0) - 1.0, 1.0 - 2.0 * (y - ry) / max(rh, 1.0))
        if dy:
            self.state.camera.zoom(ZOOM_PER_SCROLL_STEP ** dy, ndc, rw / max(rh, 1.0))
        if dx:
            self.state.camera.orbit(-dx * SCROLL_ORBIT, 0.0)
        self.state.note_motion()

    # ------------------------------------------------------------------ moving the selection

    def start_grab(self, by_drag: bool = False, at=None) -> bool:
        """Start moving the selected elements' vertices with the cursor, in the plane through
        their centre facing the camera (one undo step when it ends)."""
        state = self.state
        ids = state.selected_vertices()
        if not len(ids) or self.grab is not None:
            return False
        at = tuple(at) if at is not None else self.cursor
        start = state.edited.positions[ids].copy()
        cam = state.camera
        right, up, back = cam.axes()
        _, _, _, h = self._rect_at(*at)
        if cam.orthographic:
            height = 2.0 * cam.half_height()
        else:
            depth = max(float(np.dot(start.mean(0) - cam.eye, -back)), 1e-9 * cam.distance)
            height = 2.0 * depth * math.tan(math.radians(cam.fov_y) / 2)
        per_unit = height / max(h, 1.0)
        self._gestures += 1
        self.grab = Grab(ids, start, at, right * per_unit, -up * per_unit, ("move", self._gestures), by_drag)
        self.dragging = None
        return True

    def _move_grab(self) -> None:
        g = self.grab
        dx, dy = self.cursor[0] - g.at[0], self.cursor[1] - g.at[1]
        self.state.move_vertices(g.ids, g.start + dx * g.right + dy * g.down, gesture=g.gesture)

    def end_grab(self, confirm: bool = True) -> None:
        g, self.grab = self.grab, None
        if g is None:
            return
        if not confirm:
            self.state.move_vertices(g.ids, g.start, gesture=g.gesture)
        self.state.end_gesture()

    # ------------------------------------------------------------------ keyboard

    def on_key(self, key: int, action: int, mods: int = 0) -> None:
        if action not in (glfw.PRESS, glfw.REPEAT):
            return
        state, view = self.state, self.state.view
        ctrl, shift = bool(mods & glfw.MOD_CONTROL), bool(mods & glfw.MOD_SHIFT)
        if state.prompt is not None:            # a question is open: Enter answers its first choice
            if action == glfw.PRESS and key in (glfw.KEY_ENTER, glfw.KEY_KP_ENTER):
                state.answer(state.prompt.choices[0][0])
            elif action == glfw.PRESS and key == glfw.KEY_ESCAPE:
                state.answer(state.prompt.choices[-1][0])
            return
        if key == glfw.KEY_Q and ctrl:
            self.quit_requested = True
            return
        if self.grab is not None:
            if key in (glfw.KEY_ENTER, glfw.KEY_KP_ENTER, glfw.KEY_ESCAPE):
                self.end_grab(confirm=key != glfw.KEY_ESCAPE)
            return
        if key == glfw.KEY_ESCAPE and view.show_help:
            view.show_help = False
            return
        if key == glfw.KEY_F1:
            view.show_help = not view.show_help
            return
        if self.captured_keyboard or state.save_as_path is not None or action == glfw.REPEAT and key not in _REPEATING:
            return
        # the digits set the sharpness of selected edges or vertices, else 1, 3, 7 are views
        sharpening = len(state.selection) > 0 and view.selection_mode != "face"
        if key in _PRESET_KEYS or (key in _DIGIT_PRESETS and (ctrl or not sharpening)):
            state.camera.preset((_PRESET_KEYS.get(key) or _DIGIT_PRESETS[key])[1 if ctrl else 0])
        elif ctrl:
            if key == glfw.KEY_S and shift:
                state.open_save_as()
            elif key == glfw.KEY_S:
                state.save()
            elif key == glfw.KEY_Z and shift:
                state.redo()
            elif key == glfw.KEY_Z:
                state.undo()
            elif key == glfw.KEY_Y:
                state.redo()
            elif key == glfw.KEY_A:
                state.select_all()
        elif mods & (glfw.MOD_ALT | glfw.MOD_SUPER):
            return
        elif key in _DIGITS:
            state.set_sharpness(_DIGITS[key])
        elif key == glfw.KEY_I:
            state.set_sharpness(float("inf"))
        elif key in _PLUS:
            state.nudge_sharpness(+1)
        elif key in _MINUS:
            state.nudge_sharpness(-1)
        elif key == glfw.KEY_H:
            state.set_holes(None)
        elif key in (glfw.KEY_PAGE_UP, glfw.KEY_PAGE_DOWN):
            state.step_level(+1 if key == glfw.KEY_PAGE_UP else -1)
        elif key == glfw.KEY_G:
            self.start_grab()
        elif key == glfw.KEY_ESCAPE:
            state.select_none()
        elif key == glfw.KEY_TAB:
            if not view.cage:
                view.cage = True
            else:
                state.cycle_selection_mode()
        elif key == glfw.KEY_X:
            view.xray = not view.xray
        elif key == glfw.KEY_F:
            state.request_frame()
        elif key == glfw.KEY_HOME:
            state.reset_view()
        elif key == glfw.KEY_O:
            state.camera.toggle_orthographic()
        elif key == glfw.KEY_S:
            state.request_screenshot()
        elif key == glfw.KEY_C:
            view.cage = not view.cage
        elif key == glfw.KEY_P:
            view.show_panel = not view.show_panel
        elif key == glfw.KEY_V:
            if view.split:
                state.set_split(False)
            else:
                state.apply_preset("variants")
        elif key == glfw.KEY_D:
            state.toggle_difference()
        elif key in (glfw.KEY_M, glfw.KEY_N):
            name = "mode" if key == glfw.KEY_M else "normals"
            from ..options import option_field
            choices = option_field(name).choices
            for half in state.visible_halves():
                current = getattr(state.options[half], name)
                state.set_options(half, **{name: choices[(choices.index(current) + 1) % len(choices)]})

    def on_char(self, codepoint: int) -> None:
        """Typed characters ('?' is one whatever the keyboard layout)."""
        if chr(codepoint) == "?" and not self.captured_keyboard and self.state.prompt is None:
            self.state.view.show_help = not self.state.view.show_help

    def on_drop(self, paths) -> None:
        """Files dropped on the window: the first one is opened."""
        paths = list(paths)
        if paths:
            self.state.open(paths[0])
