"""Real input for window tests: key presses, typed text, pointer motion and clicks sent to the X
server (Xvfb) through its XTEST extension, so that glfw receives them as it receives a user's (in
its own poll or wait for events), with nothing of the viewer called directly.

``XInput(display)`` opens its own connection to the display (usable from another thread than the
window's, which keeps its own); ``available()`` says why not where libX11 / libXtst or the XTEST
extension are missing.
"""

from __future__ import annotations

import ctypes
import ctypes.util

# keysyms of keys that are not a character
KEYSYMS = {"Return": 0xFF0D, "BackSpace": 0xFF08, "Escape": 0xFF1B, "Tab": 0xFF09, "Shift_L": 0xFFE1,
           "Control_L": 0xFFE3, "Page_Up": 0xFF55, "Page_Down": 0xFF56, "Home": 0xFF50, "End": 0xFF57}


def _libraries():
    names = {"X11": "libX11.so.6", "Xtst": "libXtst.so.6"}
    libs = {}
    for short, soname in names.items():
        try:
            libs[short] = ctypes.CDLL(ctypes.util.find_library(short) or soname)
        except OSError:
            return None, f"lib{short} is not installed"
    return libs, None


def available(display: str) -> str | None:
    """None where real events can be sent to ``display``, else why not."""
    libs, why = _libraries()
    if libs is None:
        return why
    try:
        XInput(display).close()
    except OSError as err:
        return str(err)
    return None


class XInput:
    """Send real key and pointer events to an X display (see the module docstring)."""

    def __init__(self, display: str):
        libs, why = _libraries()
        if libs is None:
            raise OSError(why)
        x11, xtst = libs["X11"], libs["Xtst"]
        x11.XOpenDisplay.restype = ctypes.c_void_p
        x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
        x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
        x11.XFlush.argtypes = [ctypes.c_void_p]
        x11.XSync.argtypes = [ctypes.c_void_p, ctypes.c_int]
        x11.XKeysymToKeycode.restype = ctypes.c_ubyte
        x11.XKeysymToKeycode.argtypes = [ctypes.c_void_p, ctypes.c_ulong]
        x11.XkbKeycodeToKeysym.restype = ctypes.c_ulong
        x11.XkbKeycodeToKeysym.argtypes = [ctypes.c_void_p, ctypes.c_ubyte, ctypes.c_int, ctypes.c_int]
        xtst.XTestQueryExtension.argtypes = [ctypes.c_void_p] + [ctypes.POINTER(ctypes.c_int)] * 4
        xtst.XTestFakeKeyEvent.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_ulong]
        xtst.XTestFakeButtonEvent.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_ulong]
        xtst.XTestFakeMotionEvent.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int, ctypes.c_int,
                                              ctypes.c_ulong]
        self._x11, self._xtst = x11, xtst
        self._dpy = x11.XOpenDisplay(display.encode())
        if not self._dpy:
            raise OSError(f"cannot open the X display {display}")
        ints = [ctypes.c_int() for _ in range(4)]
        if not xtst.XTestQueryExtension(self._dpy, *(ctypes.byref(i) for i in ints)):
            self.close()
            raise OSError(f"the X display {display} has no XTEST extension")

    def close(self) -> None:
        if self._dpy:
            self._x11.XCloseDisplay(self._dpy)
            self._dpy = None

    def flush(self) -> None:
        self._x11.XSync(self._dpy, 0)

    # ------------------------------------------------------------------ keys

    def _keycode(self, keysym: int) -> tuple[int, bool]:
        """(keycode, whether Shift is needed) of a keysym in the server's keymap."""
        code = self._x11.XKeysymToKeycode(self._dpy, keysym)
        if not code:
            raise ValueError(f"keysym {keysym:#x} is not on the keyboard")
        plain = self._x11.XkbKeycodeToKeysym(self._dpy, code, 0, 0)
        return code, plain != keysym

    def key(self, name: str, press: bool | None = None) -> None:
        """Press and release (or only press / release) a key named as in KEYSYMS, or a character."""
        keysym = KEYSYMS[name] if name in KEYSYMS else ord(name)
        code, shift = self._keycode(keysym)
        shift_code = self._keycode(KEYSYMS["Shift_L"])[0]
        fake = self._xtst.XTestFakeKeyEvent
        if press is not False:
            if shift:
                fake(self._dpy, shift_code, 1, 0)
            fake(self._dpy, code, 1, 0)
        if press is not True:
            fake(self._dpy, code, 0, 0)
            if shift:
                fake(self._dpy, shift_code, 0, 0)
        self.flush()

    def chord(self, modifier: str, name: str) -> None:
        """A key with a modifier held (e.g. Control_L + a)."""
        mod = self._keycode(KEYSYMS[modifier])[0]
        self._xtst.XTestFakeKeyEvent(self._dpy, mod, 1, 0)
        self.key(name)
        self._xtst.XTestFakeKeyEvent(self._dpy, mod, 0, 0)
        self.flush()

    def type(self, text: str) -> None:
        """Type ``text`` key by key (Shift where a character needs it)."""
        for ch in text:
            self.key(ch)

    # ------------------------------------------------------------------ pointer

    def move(self, x: int, y: int) -> None:
        """Move the pointer to screen position (x, y)."""
        self._xtst.XTestFakeMotionEvent(self._dpy, -1, int(round(x)), int(round(y)), 0)
        self.flush()

    def click(self, x: int, y: int, button: int = 1) -> None:
        self.move(x, y)
        self._xtst.XTestFakeButtonEvent(self._dpy, button, 1, 0)
        self._xtst.XTestFakeButtonEvent(self._dpy, button, 0, 0)
        self.flush()
