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

Modal operations, as Blender's: B then a left drag selects with a box (``Box``; a plain left drag
keeps orbiting, also from the empty background: the left button is this viewer's orbit button); G
moves the selection (``Grab``: X / Y / Z lock a world axis, pressed again free it, a typed number is
the distance); Shift+E sets the selection's sharpness (``Crease``: a horizontal mouse motion or a
typed number).  While one is active, Enter or a left click confirms it, Esc or another button
cancels it, and ``state.message`` (the panel's status line) says what it does and the value typed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import glfw
import numpy as np

from ..mesh.mesh import INFINITE_SHARPNESS
from .edits import clamp_sharpness, sharpness_text
from .state import ZOOM_PER_SCROLL_STEP, ViewerState

SCROLL_ORBIT = 0.02     # view heights per horizontal scroll step
CLICK_SLOP = 3.0        # window units the cursor may move between press and release of a click
CREASE_PER_UNIT = 0.04  # sharpness per window unit of horizontal motion in crease mode (0 to 10 in 250)
AXES = "XYZ"            # the world axes a move can be locked to
NUMBER_CHARS = "0123456789.,-"   # what a typed value is made of ('-' changes its sign, ',' is '.')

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
    ("W", "wireframe of the level-L mesh on / off"),
    ("Tab", "selection mode: edges, vertices, faces (shows the cage)"),
    ("click", "select the cage element under the cursor (shift: add / remove)"),
    ("Alt + click", "select the edge loop through the edge"),
    ("Ctrl+A / Esc", "select all / none"),
    ("X", "x-ray: pick elements behind the surface too"),
    ("0 - 9, I", "sharpness of the selected edges (vertices) 0 - 9, infinite"),
    ("+ / -", "sharpness up / down by 0.5"),
    ("H", "selected faces: hole on / off"),
    ("B, then drag", "box select: the visible elements in the box (x-ray: all); shift: add, Ctrl: remove"),
    ("L / Ctrl+L", "select linked: the connected piece under the cursor / every piece of the selection"),
    ("Ctrl+E", "select the sharp edges (sharpness above 0; shift: add them)"),
    ("G, drag a selected element", "move the selection in the view plane (click or Enter: done, Esc: cancel)"),
    ("G, then X / Y / Z", "move along that world axis (the same key again: free); type a distance, Backspace"),
    ("Shift+E", "crease: drag left / right or type the sharpness of the selection (Enter: done, Esc: cancel)"),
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
_AXIS_KEYS = {glfw.KEY_X: 0, glfw.KEY_Y: 1, glfw.KEY_Z: 2}
_ENTER = (glfw.KEY_ENTER, glfw.KEY_KP_ENTER)


def typed_value(text: str | None) -> float | None:
    """The number a typed text says ('' or '-' alone: 0), None while nothing is typed."""
    if text is None:
        return None
    body = text.lstrip("-")
    value = float(body) if body not in ("", ".") else 0.0
    return -value if text.startswith("-") else value


def type_into(text: str | None, ch: str) -> str:
    """A typed value with one more character: a digit, '.' (or ','; once), '-' (changes the sign)."""
    text = text or ""
    if ch == "-":
        return text[1:] if text.startswith("-") else "-" + text
    if ch in ".,":
        return text if "." in text else text + "."
    return text + ch


@dataclass
class Press:
    """A left button press not yet known to be a click or a drag."""

    at: tuple
    mods: int
    on_selection: bool      # it is on a selected element: a drag moves the selection


@dataclass
class Grab:
    """A move of the selection (G, or a drag that started on a selected element): in the view
    plane, or along a world axis (``axis``), by the cursor or by a typed distance (``typed``)."""

    ids: np.ndarray         # control vertices moved
    start: np.ndarray       # their positions when it began (k, 3)
    at: tuple               # the cursor when it began
    right: np.ndarray       # world offset per window unit to the right ...
    down: np.ndarray        # ... and down
    gesture: object
    by_drag: bool           # ends when the button is released
    on_screen: np.ndarray = None   # (3, 2) window units per world unit along x, y, z at the centre
    axis: int | None = None        # 0, 1, 2: locked to the world's x, y or z axis
    typed: str | None = None       # the distance typed so far (along the axis; x when none is locked)
    offset: np.ndarray = None      # the move now (3,)


@dataclass
class Crease:
    """Shift+E: the sharpness of the selected edges (or vertices) set by a horizontal motion of the
    cursor from where it began, or typed; one undo step."""

    kind: str               # "crease" (edges) or "vertex"
    ids: np.ndarray
    start: np.ndarray       # their sharpness when it began (put back by a cancel)
    base: float             # the value at the starting point of the cursor
    at: tuple
    gesture: object
    typed: str | None = None
    value: float = 0.0      # the value now


@dataclass
class Box:
    """B: a box selection; ``start`` is None until the left button goes down."""

    mods: int = 0
    start: tuple | None = None


class Input:
    def __init__(self, state: ViewerState):
        self.state = state
        self.cursor = (0.0, 0.0)
        self.dragging: str | None = None        # "orbit" or "pan" while a button is held
        self.captured_mouse = False
        self.captured_keyboard = False
        self.quit_requested = False
        self.picker = None                      # (x, y, kind=None) -> picking.Hit or None (the window's)
        self.boxer = None                       # (x0, y0, x1, y1) -> element ids in the box (the window's)
        self.press: Press | None = None
        self.grab: Grab | None = None
        self.crease: Crease | None = None
        self.box: Box | None = None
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
        if self.crease is not None:
            self._move_crease()
            return
        if self.box is not None:                # the window draws the box from box.start to the cursor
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
            if button == glfw.MOUSE_BUTTON_LEFT and self.box is not None and self.box.start is not None:
                self._finish_box()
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
        if self.crease is not None:
            self.end_crease(confirm=button == glfw.MOUSE_BUTTON_LEFT)
            return
        if self.box is not None:
            if (button == glfw.MOUSE_BUTTON_LEFT and not self.captured_mouse and self.in_view(*self.cursor)
                    and self.state.prompt is None):
                self.box.start, self.box.mods = self.cursor, self.box.mods | mods
                return
            self.box = None                     # another button, or a click on the panel: no box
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
        return (hit is not None and (hit.mesh is None or hit.mesh == state.selected)
                and bool(np.isin(hit.index, state.selection)))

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
        self.box = None
        self.grab = Grab(ids, start, at, right * per_unit, -up * per_unit, ("move", self._gestures), by_drag,
                         on_screen=self._axes_on_screen(start.mean(0), at), offset=np.zeros(3))
        self.dragging = None
        self._grab_status()
        return True

    def _axes_on_screen(self, centre: np.ndarray, at) -> np.ndarray:
        """(3, 2) window units per world unit along x, y and z at ``centre``, in the half under ``at``."""
        from .picking import View
        rect = self._rect_at(*at)
        cam = self.state.camera.camera(rect[2] / max(rect[3], 1.0))
        step = 1e-3 * max(self.state.camera.distance, 1e-9)
        xy, _, _ = View(cam.view, cam.projection, rect).project(np.vstack([centre, centre + step * np.eye(3)]))
        return (xy[1:] - xy[0]) / step

    def _move_grab(self) -> None:
        g = self.grab
        dx, dy = self.cursor[0] - g.at[0], self.cursor[1] - g.at[1]
        if g.typed is not None:                 # a typed distance along the axis (x when none is locked)
            offset = np.zeros(3)
            offset[0 if g.axis is None else g.axis] = typed_value(g.typed)
        elif g.axis is not None:                # the cursor's motion along the axis' direction on screen
            a = g.on_screen[g.axis]
            length2 = float(a @ a)
            offset = np.zeros(3)
            offset[g.axis] = (dx * a[0] + dy * a[1]) / length2 if length2 > 1e-12 else 0.0
        else:
            offset = dx * g.right + dy * g.down
        g.offset = offset
        self.state.move_vertices(g.ids, g.start + offset, gesture=g.gesture)
        self._grab_status()

    def _grab_status(self) -> None:
        g = self.grab
        what = f"move {len(g.ids)} vert{'ex' if len(g.ids) == 1 else 'ices'}"
        if g.typed is not None:
            axis = AXES[0 if g.axis is None else g.axis]
            text = f"{what} along {axis} by {g.typed or '0'} (typed; Backspace; Enter: done, Esc: cancel)"
        elif g.axis is not None:
            text = (f"{what} along {AXES[g.axis]} by {g.offset[g.axis]:.4g} (type a distance; "
                    f"{AXES[g.axis]} again: free; click or Enter: done, Esc: cancel)")
        else:
            text = f"{what} in the view plane (X, Y, Z: along that axis; type a distance; click or Enter: done, Esc: cancel)"
        self.state.message = text

    def end_grab(self, confirm: bool = True) -> None:
        g, self.grab = self.grab, None
        if g is None:
            return
        if not confirm:
            self.state.move_vertices(g.ids, g.start, gesture=g.gesture)
        self.state.end_gesture()
        self.state.message = None

    # ------------------------------------------------------------------ crease mode, box select

    def start_crease(self) -> bool:
        """Shift+E: set the sharpness of the selected edges (vertex mode: the vertex sharpness)."""
        state = self.state
        mode = state.view.selection_mode
        if self.grab is not None or self.crease is not None:
            return False
        if mode == "face" or not len(state.selection):
            state.message = "Shift+E sets the sharpness of the selected edges or vertices: select some first"
            return False
        kind = "crease" if mode == "edge" else "vertex"
        start = state.edited.get(kind, state.selection)
        base = float(np.mean(np.minimum(start.astype(np.float64), float(INFINITE_SHARPNESS))))
        self._gestures += 1
        self.crease = Crease(kind, state.selection.copy(), start, base, self.cursor, ("crease", self._gestures),
                             value=base)
        self.press = self.dragging = self.box = None
        self._crease_status()
        return True

    def _move_crease(self) -> None:
        c = self.crease
        if c.typed is not None:
            value = typed_value(c.typed)
        else:
            value = round(c.base + (self.cursor[0] - c.at[0]) * CREASE_PER_UNIT, 2)
        c.value = float(clamp_sharpness(value))
        self.state.set_sharpness(c.value, gesture=c.gesture)     # the slider's path: one step per gesture
        self._crease_status()

    def _crease_status(self) -> None:
        c = self.crease
        noun = "edge" if c.kind == "crease" else "vertex"
        count = f"{len(c.ids)} {noun if len(c.ids) == 1 else ('edges' if noun == 'edge' else 'vertices')}"
        what = "sharpness" if c.kind == "crease" else "vertex sharpness"
        if c.typed is not None:
            text = f"{what} {c.typed or '0'} on {count} (typed: 10 or more is infinite; Backspace; Enter: done, Esc: cancel)"
        else:
            text = (f"{what} {sharpness_text(c.value)} on {count} (move left / right or type a value; "
                    "click or Enter: done, Esc: cancel)")
        self.state.message = text

    def end_crease(self, confirm: bool = True) -> None:
        c, self.crease = self.crease, None
        if c is None:
            return
        if not confirm:
            self.state.set_sharpness_values(c.kind, c.ids, c.start, gesture=c.gesture)
        self.state.end_gesture()
        self.state.message = None

    def _type(self, ch: str) -> None:
        """A character typed while moving or creasing: part of the value."""
        op = self.grab if self.grab is not None else self.crease
        op.typed = type_into(op.typed, ch)
        self._move_grab() if op is self.grab else self._move_crease()

    def _backspace(self) -> None:
        op = self.grab if self.grab is not None else self.crease
        if op.typed is not None:
            op.typed = op.typed[:-1] or None    # nothing left: the cursor rules again
            self._move_grab() if op is self.grab else self._move_crease()

    def start_box(self, mods: int = 0) -> None:
        """B: the next left drag selects with a box (shows the cage first)."""
        self.state.view.cage = True
        self.box = Box(mods=mods)
        self.press = self.dragging = None

    def _finish_box(self) -> None:
        box, self.box = self.box, None
        (x0, y0), (x1, y1) = box.start, self.cursor
        if self.boxer is None or max(abs(x1 - x0), abs(y1 - y0)) <= CLICK_SLOP:
            return
        how = "add" if box.mods & glfw.MOD_SHIFT else ("remove" if box.mods & glfw.MOD_CONTROL else "set")
        self.state.select_ids(self.boxer((x0, y0, x1, y1)), how)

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
        if self.grab is not None or self.crease is not None:
            end = self.end_grab if self.grab is not None else self.end_crease
            if key in _ENTER or key == glfw.KEY_ESCAPE:
                end(confirm=key != glfw.KEY_ESCAPE)
            elif key == glfw.KEY_BACKSPACE:
                self._backspace()
            elif self.grab is not None and key in _AXIS_KEYS and action == glfw.PRESS and not ctrl:
                axis = _AXIS_KEYS[key]
                self.grab.axis = None if self.grab.axis == axis else axis
                self._move_grab()
            return                              # digits, '.' and '-' come as characters (on_char)
        if self.box is not None and key == glfw.KEY_ESCAPE:
            self.box = None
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
            elif key == glfw.KEY_E:
                view.cage = True
                state.select_sharp_edges(add=shift)
            elif key == glfw.KEY_L:
                view.cage = True
                state.select_linked(None)
        elif mods & (glfw.MOD_ALT | glfw.MOD_SUPER):
            return
        elif key == glfw.KEY_E and shift:
            self.start_crease()
        elif key == glfw.KEY_B:
            self.start_box(mods)
        elif key == glfw.KEY_L:
            hit = self._pick(*self.cursor)
            if hit is None:
                state.message = "L selects the connected piece of the cage under the cursor (Ctrl+L: of the selection)"
            else:
                state.select_linked(hit)
        elif key in (glfw.KEY_PAGE_UP, glfw.KEY_PAGE_DOWN):
            state.step_level(+1 if key == glfw.KEY_PAGE_UP else -1)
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
        elif key == glfw.KEY_W:
            state.set_both(wireframe=not state.options["left"].wireframe)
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
        """Typed characters ('?' is one whatever the keyboard layout; while moving or creasing,
        digits, '.' and '-' are the value)."""
        if self.grab is not None or self.crease is not None:
            if chr(codepoint) in NUMBER_CHARS:
                self._type(chr(codepoint))
            return
        if chr(codepoint) == "?" and not self.captured_keyboard and self.state.prompt is None:
            self.state.view.show_help = not self.state.view.show_help

    def on_drop(self, paths) -> None:
        """Files dropped on the window: the first one is opened."""
        paths = list(paths)
        if paths:
            self.state.open(paths[0])
