"""Input: window events (mouse, wheel, keys, characters, dropped files) -> actions on the ViewerState.

``Input(state)`` has one handler per kind of event, taking plain numbers (glfw's key and button
codes, cursor positions in window coordinates, y down), so tests and scripts drive the viewer
exactly as the window does.  ``captured_mouse`` / ``captured_keyboard`` say that the panel owns the
event (ImGui's want_capture_* flags); the window sets them each frame.

Mouse: left drag orbits, middle drag (or shift + left drag) pans, the wheel zooms towards the
cursor (trackpads' fractional steps zoom smoothly), a horizontal scroll orbits.  KEYS lists every
shortcut; the keys-help overlay and the README show that list.
"""

from __future__ import annotations

import glfw

from .state import ZOOM_PER_SCROLL_STEP, ViewerState

SCROLL_ORBIT = 0.02     # view heights per horizontal scroll step

# (keys, what they do): the keys-help overlay shows this table
KEYS = (
    ("left drag", "orbit (over the poles too)"),
    ("middle drag, shift + left drag", "pan"),
    ("wheel, two-finger scroll", "zoom towards the cursor"),
    ("F", "frame all"),
    ("Home", "reset the view (as the model was opened)"),
    ("O", "orthographic / perspective"),
    ("1, 3, 7", "front, right, top view (Ctrl: back, left, bottom)"),
    ("M / N", "next picture mode / normal field"),
    ("C", "control cage on / off"),
    ("V", "split view: variant A | B"),
    ("D", "difference heat map of the two halves"),
    ("S", "screenshot next to the model"),
    ("Tab", "hide / show the panel"),
    ("? or F1", "this help (Esc closes it)"),
    ("drop an OBJ or USD file", "open it"),
    ("Ctrl+Q, closing the window", "quit"),
)

_PRESET_KEYS = {
    glfw.KEY_1: ("front", "back"), glfw.KEY_KP_1: ("front", "back"),
    glfw.KEY_3: ("right", "left"), glfw.KEY_KP_3: ("right", "left"),
    glfw.KEY_7: ("top", "bottom"), glfw.KEY_KP_7: ("top", "bottom"),
}


class Input:
    def __init__(self, state: ViewerState):
        self.state = state
        self.cursor = (0.0, 0.0)
        self.dragging: str | None = None        # "orbit" or "pan" while a button is held
        self.captured_mouse = False
        self.captured_keyboard = False
        self.quit_requested = False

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

    # ------------------------------------------------------------------ mouse

    def on_cursor(self, x: float, y: float) -> None:
        px, py = self.cursor
        self.cursor = (float(x), float(y))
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
            self.dragging = None
            return
        if action != glfw.PRESS or self.captured_mouse or not self.in_view(*self.cursor):
            return
        if button == glfw.MOUSE_BUTTON_MIDDLE or (button == glfw.MOUSE_BUTTON_LEFT and mods & glfw.MOD_SHIFT):
            self.dragging = "pan"
        elif button == glfw.MOUSE_BUTTON_LEFT:
            self.dragging = "orbit"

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

    # ------------------------------------------------------------------ keyboard

    def on_key(self, key: int, action: int, mods: int = 0) -> None:
        if action not in (glfw.PRESS, glfw.REPEAT):
            return
        state, view = self.state, self.state.view
        if key == glfw.KEY_Q and mods & glfw.MOD_CONTROL:
            self.quit_requested = True
            return
        if key == glfw.KEY_ESCAPE and view.show_help:
            view.show_help = False
            return
        if key == glfw.KEY_F1:
            view.show_help = not view.show_help
            return
        if self.captured_keyboard or action == glfw.REPEAT and key not in _PRESET_KEYS:
            return
        ctrl = bool(mods & glfw.MOD_CONTROL)
        if key in _PRESET_KEYS:
            state.camera.preset(_PRESET_KEYS[key][1 if ctrl else 0])
        elif mods & (glfw.MOD_CONTROL | glfw.MOD_ALT | glfw.MOD_SUPER):
            return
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
        elif key == glfw.KEY_TAB:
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
        if chr(codepoint) == "?" and not self.captured_keyboard:
            self.state.view.show_help = not self.state.view.show_help

    def on_drop(self, paths) -> None:
        """Files dropped on the window: the first one is opened."""
        paths = list(paths)
        if paths:
            self.state.open(paths[0])
