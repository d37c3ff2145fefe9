"""The panel's file browser: a modal window over the view listing a folder's subfolders and mesh
files, for opening a model (``Browse...`` in the File section) and for saving it (``Browse...`` in
the save-as dialog).

imgui-bundle ships ImFileDialog (``imgui_bundle.im_file_dialog``), but it needs texture callbacks
for its icons that only hello_imgui's runner sets (``FileDialog.open`` asserts "CreateTexture
function pointer is not set" in this window, which runs ImGui's glfw + OpenGL 3 backends itself),
and ``portable_file_dialogs`` opens the desktop's native dialog; so the browser is drawn here, with
ImGui widgets, in the panel's style.

``Folder`` reads a folder (no ImGui: the tests call it); ``FileBrowser`` is the window: clickable
breadcrumbs, a folder field (Enter goes there), the list (a folder is entered with one click, the
parent with ``..``; a file is selected with one click and opened or saved with a double click),
the file name field and Open / Save, Cancel (or Esc).  ``draw`` returns what was chosen; the panel
passes it to the state's own actions (``ViewerState.open`` for opening, as the Open field does;
``ViewerState.save_as`` for saving), so a failed load keeps the model and shows the error line in
the panel, and a failed save keeps the browser open with its error.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ..mesh.io import MESH_SUFFIXES
from .journal import SAVE_USD_SUFFIXES

SAVE_SUFFIXES = (".obj",) + SAVE_USD_SUFFIXES
LIST_ROWS = 12               # entries visible without scrolling


@dataclass(frozen=True)
class Entry:
    name: str
    is_dir: bool
    size: int = 0            # bytes (files)


def size_text(n: int) -> str:
    for unit, step in (("B", 1), ("KB", 1 << 10), ("MB", 1 << 20), ("GB", 1 << 30)):
        if n < step * 1024 or unit == "GB":
            return f"{n} B" if unit == "B" else f"{n / step:.1f} {unit}"
    return f"{n} B"


class Folder:
    """A folder's subfolders and files with one of ``suffixes``, each sorted by name (case
    folded); hidden entries (a leading dot: recovery files, temporary files) are left out, as are
    entries that cannot be examined.  OSError where the folder itself cannot be read."""

    def __init__(self, path, suffixes=MESH_SUFFIXES):
        self.path = Path(path).expanduser().absolute()
        dirs, files = [], []
        with os.scandir(self.path) as it:
            for e in it:
                if e.name.startswith("."):
                    continue
                try:
                    if e.is_dir():
                        dirs.append(Entry(e.name, True))
                    elif e.is_file() and Path(e.name).suffix.lower() in suffixes:
                        files.append(Entry(e.name, False, e.stat().st_size))
                except OSError:
                    continue
        key = lambda entry: (entry.name.casefold(), entry.name)
        self.entries = sorted(dirs, key=key) + sorted(files, key=key)

    @property
    def folders(self) -> list[str]:
        return [e.name for e in self.entries if e.is_dir]

    @property
    def files(self) -> list[str]:
        return [e.name for e in self.entries if not e.is_dir]


def crumbs(folder: Path) -> list[tuple[str, Path]]:
    """(label, path) of each folder from the root down to ``folder``: ("/", /), ("work", /work), ..."""
    folder = Path(folder)
    chain = [folder] + list(folder.parents)
    return [(p.name or str(p), p) for p in reversed(chain)]


class FileBrowser:
    """The browser's widget state; see the module docstring.  ``mode`` is None while it is closed,
    else "open" or "save"."""

    def __init__(self):
        self.mode: str | None = None
        self.folder: Folder | None = None
        self.folder_text = ""                # the folder field
        self.name = ""                       # the file name field (the selected file)
        self.error: str | None = None        # why the last folder or file could not be taken, one line
        self.last_folder: Path | None = None  # where it was last (the next one starts there)
        self.rects: dict = {}                # item -> (x0, y0, x1, y1) in window units, of the last frame
        self._scroll_top = False

    # ------------------------------------------------------------------ without ImGui

    @property
    def suffixes(self) -> tuple:
        return SAVE_SUFFIXES if self.mode == "save" else MESH_SUFFIXES

    def start(self, mode: str, folder, name: str = "") -> None:
        """Open the browser ("open" or "save") on ``folder`` with ``name`` in the file field."""
        self.mode, self.error, self.name = mode, None, name
        self.folder = None
        if not self.go(folder):
            error = self.error
            self.go(Path.cwd())
            self.error = error

    def go(self, folder) -> bool:
        """List ``folder`` (it becomes the current one); False, with ``error``, where it cannot be read."""
        try:
            listing = Folder(folder, self.suffixes)
        except OSError as err:
            self.error = f"cannot list {folder}: {err.strerror or err}"
            return False
        self.folder, self.error = listing, None
        self.folder_text = str(listing.path)
        self.last_folder = listing.path
        self._scroll_top = True
        if self.mode == "open" and self.name not in listing.files:
            self.name = ""
        return True

    def refresh(self) -> None:
        if self.folder is not None:
            self.go(self.folder.path)

    def target(self) -> Path | None:
        """The file the name field names (absolute, or relative to the current folder); None when empty."""
        name = self.name.strip()
        if not name:
            return None
        path = Path(name).expanduser()
        return path if path.is_absolute() else self.folder.path / path

    def take(self, entry: Entry) -> tuple | None:
        """A double click (or Enter) on an entry: a folder is entered, a file chosen."""
        if entry.is_dir:
            self.go(self.folder.path / entry.name)
            return None
        self.name = entry.name
        return self.confirm()

    def confirm(self) -> tuple | None:
        """Open / Save: (mode, path) where the file field names something to take, else None (and
        ``error``); a folder named there is entered."""
        path = self.target()
        if path is None:
            self.error = "no file chosen" if self.mode == "open" else "no file name given"
            return None
        if path.is_dir():
            self.name = ""
            self.go(path)
            return None
        if self.mode == "open" and not path.is_file():
            self.error = f"{path}: no such file"
            return None
        return (self.mode, path)

    def close(self) -> None:
        self.mode = None

    # ------------------------------------------------------------------ ImGui

    def draw(self, rect, scale: float, take, save_error: str | None = None):
        """Draw the browser as a modal window centred on ``rect`` (x, y, w, h: the view, window
        units).  A file chosen is passed to ``take(mode, path)``, which returns whether it was taken
        (the browser closes then; a save that failed leaves it open).  Returns ("open", path) or
        ("save", path) when a file was chosen, ("cancel",) when the browser was dismissed, else
        None.  ``save_error``: a failed save's line, shown under the buttons."""
        from imgui_bundle import imgui

        if self.mode is None:
            return None
        title = ("Open a model" if self.mode == "open" else "Save the model as") + "###browser"
        if not imgui.is_popup_open("###browser"):
            imgui.open_popup("###browser")
        x, y, w, h = rect
        width = max(min(600 * scale, w - 24 * scale), 240 * scale)
        line = imgui.get_frame_height_with_spacing()
        height = min(line * (LIST_ROWS + 4.5), max(h - 24 * scale, line * 8))
        imgui.set_next_window_pos(imgui.ImVec2(x + w / 2, y + h / 2), imgui.Cond_.always, imgui.ImVec2(0.5, 0.5))
        imgui.set_next_window_size(imgui.ImVec2(width, height), imgui.Cond_.always)
        flags = (imgui.WindowFlags_.no_saved_settings | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_move
                 | imgui.WindowFlags_.no_resize)
        opened, _ = imgui.begin_popup_modal(title, None, flags)
        if not opened:
            return None
        self.rects = {}
        result = None

        def note(key):
            a, b = imgui.get_item_rect_min(), imgui.get_item_rect_max()
            self.rects[key] = (a.x, a.y, b.x, b.y)

        # breadcrumbs: one button per folder from the root, on as many lines as they need
        right = imgui.get_cursor_screen_pos().x + imgui.get_content_region_avail().x
        style = imgui.get_style()
        path = self.folder.path
        if imgui.button("Up"):
            self.go(path.parent)
        note("up")
        imgui.set_item_tooltip("The parent folder.")
        for i, (label, where) in enumerate(crumbs(path)):
            width_i = imgui.calc_text_size(label).x + style.frame_padding.x * 2
            imgui.same_line()
            if imgui.get_cursor_screen_pos().x + width_i > right:
                imgui.new_line()
            if imgui.button(f"{label}##crumb{i}"):
                self.go(where)
            note(f"crumb:{where}")
        imgui.align_text_to_frame_padding()
        imgui.text("Folder")
        imgui.same_line()
        imgui.push_item_width(-1)
        enter = imgui.InputTextFlags_.enter_returns_true
        submitted, self.folder_text = imgui.input_text("##folder", self.folder_text, enter)
        note("folder")
        imgui.pop_item_width()
        imgui.set_item_tooltip("A folder to go to (Enter); a file here is taken as the file name.")
        if submitted:
            typed = Path(self.folder_text.strip()).expanduser()
            if typed.is_file() or (self.mode == "save" and not typed.is_dir() and typed.parent.is_dir()):
                self.name = typed.name
                if self.go(typed.parent):
                    result = self.confirm()
            elif not self.go(typed):
                self.folder_text = self.folder_text.strip()

        # the list: .., subfolders, files
        error = self.error or save_error
        footer = line
        if error:
            footer += imgui.calc_text_size(error, False, imgui.get_content_region_avail().x).y + style.item_spacing.y
        if imgui.begin_child("##entries", imgui.ImVec2(-1, -footer), imgui.ChildFlags_.borders):
            if self._scroll_top:
                imgui.set_scroll_y(0.0)
                self._scroll_top = False
            select = imgui.SelectableFlags_.allow_double_click | imgui.SelectableFlags_.no_auto_close_popups
            entries = ([Entry("..", True)] if path.parent != path else []) + self.folder.entries
            size_x = imgui.get_content_region_avail().x
            for entry in entries:
                label = entry.name + ("/" if entry.is_dir else "")
                if entry.is_dir:
                    imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(0.55, 0.78, 1.0, 1.0))
                clicked, _ = imgui.selectable(f"{label}##entry", not entry.is_dir and entry.name == self.name, select)
                if entry.is_dir:
                    imgui.pop_style_color()
                note(f"entry:{entry.name}")
                if not entry.is_dir:
                    text = size_text(entry.size)
                    imgui.same_line(size_x - imgui.calc_text_size(text).x)
                    imgui.text_disabled(text)
                if clicked:
                    if entry.is_dir:          # one click enters a folder
                        self.go(path.parent if entry.name == ".." else path / entry.name)
                        break
                    self.name = entry.name
                    self.error = None
                    if imgui.is_mouse_double_clicked(imgui.MouseButton_.left):
                        result = self.take(entry)
        imgui.end_child()

        imgui.align_text_to_frame_padding()
        imgui.text("File")
        imgui.same_line()
        button = "Open" if self.mode == "open" else "Save"
        buttons = (imgui.calc_text_size(button).x + imgui.calc_text_size("Cancel").x + style.frame_padding.x * 4
                   + style.item_spacing.x * 2)
        imgui.push_item_width(-buttons)
        if self.mode == "save" and imgui.is_window_appearing():
            imgui.set_keyboard_focus_here()
        submitted, self.name = imgui.input_text("##name", self.name, enter)
        note("name")
        imgui.pop_item_width()
        imgui.set_item_tooltip("The file to open (a click in the list chooses one)." if self.mode == "open" else
                               "The name to save as, in the folder shown (.obj; .usda / .usdc: one UsdGeomMesh).")
        imgui.same_line()
        if imgui.button(button) or submitted:
            result = self.confirm()
        note("confirm")
        imgui.same_line()
        if imgui.button("Cancel") or imgui.is_key_pressed(imgui.Key.escape):
            result = ("cancel",)
        note("cancel")
        if error:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(imgui.ImVec4(0.95, 0.35, 0.3, 1.0), error)
            imgui.pop_text_wrap_pos()
        if result is not None and (result[0] == "cancel" or take(*result)):
            self.close()
            imgui.close_current_popup()
        imgui.end_popup()
        return result
