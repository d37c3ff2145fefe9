"""The ImGui panel and the overlays of the view.  Everything here only reads the ViewerState and
calls its actions; the option controls are generated from viewer.options.FIELDS (label, allowed
values, help text in the paper's terms, what a change invalidates), so the panel, the command line
and the renderer share one description of every option.

The Edit section shows the selection (mode, x-ray, the selected elements and their sharpness),
the sharpness slider (a drag is one undo step; the surface follows while it moves), the vertex
sharpness and hole controls, and the history (a row per undo step; clicking one goes back or
forward to it).  Questions (unsaved edits, a recovery file), the save-as dialog and the file
browser (viewer/app/browser.py) are modal windows over the view.

Over the 3D view (``draw_overlays``): in the single view a label in the top left corner names the
picture (mode, normal field, variant, level; S and W where they are not the defaults); in split
view each half's label names what differs; a picture mode with a colour bar (viewer.picture_modes:
weights, difference; and the split view's difference heat map) has it, its ends labelled, at the
bottom right of its picture, in the heat map of viewer.colormap.
Messages are wrapped to the width they have, never cut off.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from imgui_bundle import imgui, implot

from ..colormap import HEAT_STOPS
from ..mesh.mesh import INFINITE_SHARPNESS
from ..options import FIELDS, MAX_LEVEL, Options, option_field
from ..picture_modes import picture_mode
from .browser import FileBrowser
from .edits import sharpness_text
from .input import KEYS
from .outline import rows as outline_rows
from .picking import MODES as SELECTION_MODES
from .recent import distinct_names
from .state import COMPARE_PRESETS, HALVES, ViewerState

PANEL_WIDTH = 310            # window units at scale 1 ...
PANEL_MIN_WIDTH = 230        # ... narrower in a narrow window, down to this, to leave it half the view
ERROR_COLOUR = imgui.ImVec4(0.95, 0.35, 0.3, 1.0)
NOTE_COLOUR = imgui.ImVec4(0.95, 0.8, 0.35, 1.0)
DIM_COLOUR = imgui.ImVec4(0.65, 0.68, 0.72, 1.0)

# the panel's sections: which option fields go where (a field not named here joins "Picture")
SECTIONS = (
    ("Subdivision", ("scheme", "level", "crease_method", "boundary", "smooth_triangles", "positions")),
    ("Shading", ("shading_level", "weights_level", "weights", "variant", "darts", "p", "normal_weights",
                 "renormalize", "averaging")),
    ("Picture", ("mode", "normals", "isophote_frequency")),
)

EFFECT = {
    "refinement": "A change rebuilds the subdivision tables and the plan (on a worker thread).",
    "plan": "A change rebuilds the plan's shading tables (on a worker thread).",
    "evaluation": "A change keeps the tables and evaluates them with the other kernel.",
    "picture": "A change only alters the picture (next frame, no rebuild).",
}

NORMAL_NAMES = {"limit": "limit normals N_L", "subdivided": "subdivided normals N_S",
                "blended": "blended normals N_B"}
SELECTION_ROWS = 10          # selected elements listed by name (the rest are counted)
HISTORY_ROWS = 8             # history rows visible without scrolling
OUTLINER_ROWS = 12           # outliner rows visible without scrolling
LABEL_TEXT = 0xFFFFFFFF      # labels over the view: white on a dark, translucent box (ImU32: ABGR)
LABEL_BOX = 0xB0302A26


def apply_style() -> None:
    """The panel's changes to ImGui's dark style (window.py sets it up): pop-ups (combo lists,
    tooltips, menus) and modal windows are opaque, so the panel and the model do not show through
    the list being chosen from."""
    style = imgui.get_style()
    for col in (imgui.Col_.popup_bg,):
        c = style.color_(col)
        style.set_color_(col, imgui.ImVec4(c.x, c.y, c.z, 1.0))


def panel_width(window_width: float, scale: float) -> int:
    """The panel's width in window units: PANEL_WIDTH, or half a narrow window (not below the minimum)."""
    return round(min(PANEL_WIDTH * scale, max(window_width / 2, PANEL_MIN_WIDTH * scale)))


def _sections() -> list:
    named = {n for _, names in SECTIONS for n in names}
    out = [(title, [option_field(n) for n in names]) for title, names in SECTIONS]
    out[-1][1].extend(f for f in FIELDS if f.name not in named)
    return out


def tooltip(text: str, width: float = 360.0) -> None:
    """A wrapped tooltip for the last item, shown for disabled items too."""
    flags = imgui.HoveredFlags_.for_tooltip | imgui.HoveredFlags_.allow_when_disabled
    if imgui.is_item_hovered(flags):
        imgui.begin_tooltip()
        imgui.push_text_wrap_pos(width * imgui.get_font_size() / 13.0)
        imgui.text_unformatted(text)
        imgui.pop_text_wrap_pos()
        imgui.end_tooltip()


def field_tooltip(f) -> str:
    return (f"{f.help}.\n\n{f.values_text()[0].upper()}{f.values_text()[1:]}; default: {f.default_text('view')}; "
            f"command line: {f.flag}.\n{EFFECT[f.invalidates]}")


def describe(name: str, value) -> str:
    """A value as the labels of the view say it: 'variant A', 'limit normals N_L', 'level L 3'."""
    if name == "normals":
        return NORMAL_NAMES[value]
    if name == "variant":
        return f"variant {value}"
    f = option_field(name)
    text = f"{value:g}" if isinstance(value, float) else str(value)
    return f"{f.label.lower()} {text}"


def picture_label(state: ViewerState, half: str = "left") -> str:
    """What the single view shows: 'weights, blended normals N_B, variant B, level 3' (and S, W
    where they are not the defaults)."""
    opts, default = state.options[half], Options()
    parts = [opts.mode, NORMAL_NAMES[opts.normals], f"variant {opts.variant}", f"level {opts.level}"]
    for name, short in (("shading_level", "S"), ("weights_level", "W")):
        if getattr(opts, name) != getattr(default, name):
            parts.append(f"{short} {getattr(opts, name)}")
    return ", ".join(parts)


def colour_bar(state: ViewerState, half: str) -> tuple | None:
    """(title, low end, high end) of the colour bar of a half's picture, None for a picture without one
    (its mode's ``colour_bar``, viewer.picture_modes: the weights mode shows b^p from 0 to 1, the
    difference mode the angle between N_B and N_L from 0 to the renderer's range, degrees)."""
    opts = state.options[half]
    bar = picture_mode(opts.mode).colour_bar
    return None if bar is None else bar.text(opts.p)


def half_label(state: ViewerState, half: str) -> str:
    """What distinguishes this half: the options that differ from the other half's."""
    mine, other = state.options[half], state.options[HALVES[1 - HALVES.index(half)]]
    differ = [describe(f.name, getattr(mine, f.name)) for f in FIELDS
              if getattr(mine, f.name) != getattr(other, f.name)]
    return ", ".join(differ) if differ else "same options"


# ----------------------------------------------------------------------------- the panel


def tables_note(plan, cached: bool, build_seconds: float) -> str:
    """How the shown tables were made, for the status area: cached, or the build time (and, for a
    local rebuild, how many of the level-L rows it made)."""
    if cached:
        return "cached"
    text = f"{build_seconds * 1e3:.0f} ms"
    if plan.built == "local":
        rows = (plan.edited_rows or {}).get(f"vertex_tables.{plan.level - 1}")
        if rows is not None and plan.vertex_tables:
            return text + f" (rebuilt near the edit: {len(rows):,} of {plan.vertex_tables[-1].num_rows:,} level-L rows)"
        return text + " (rebuilt near the edit)"
    return text

def recent_files(state: ViewerState) -> list[tuple[str, str]]:
    """(path, name shown) of the recent files but the model's own, newest first: each name is as much
    of the end of its path as tells it apart from the others and from the model's (recent.distinct_names)."""
    current = str(Path(state.path).resolve())
    paths = list(state.recent.paths) + ([] if current in state.recent.paths else [current])
    names = dict(zip(paths, distinct_names(paths)))
    return [(p, names[p]) for p in state.recent.paths if p != current]


class Panel:
    """The panel's own widget state (the path being typed, the file browser)."""

    def __init__(self, state: ViewerState):
        self.open_path = state.path
        self._open_key = (state.document, state.path)   # the document the Open field shows
        self._path_active = False
        self._gestures = 0
        self._slider_gesture = None
        self._finite = {"crease": 2.0, "vertex": 2.0}   # the slider's value before "infinitely sharp"
        self.browser = FileBrowser()
        self.item_rects: dict = {}       # a few items' (x0, y0, x1, y1) of the last frame (tests click them)
        if imgui.get_current_context() is not None:
            apply_style()

    def draw(self, state: ViewerState, size, scale: float, scene_info: dict) -> float:
        """Draw the panel at the left of a window of ``size`` (window units) and the dialogs over
        the view (save as, the file browser); returns the panel's width (0 if hidden)."""
        width = self._panel(state, size, scale, scene_info) if state.view.show_panel else 0
        self._dialogs(state, (width, 0.0, max(size[0] - width, 1.0), float(size[1])), scale)
        return float(width)

    def _note_rect(self, key: str) -> None:
        a, b = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        self.item_rects[key] = (a.x, a.y, b.x, b.y)

    def _panel(self, state: ViewerState, size, scale: float, scene_info: dict) -> int:
        width, height = panel_width(size[0], scale), size[1]
        imgui.set_next_window_pos(imgui.ImVec2(0, 0))
        imgui.set_next_window_size(imgui.ImVec2(width, height))
        flags = (imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse
                 | imgui.WindowFlags_.no_saved_settings)
        imgui.begin(f"semisharp - {Path(state.path).name}###panel", None, flags)
        imgui.push_item_width(-round(118 * width / PANEL_WIDTH))     # room for the labels
        self._file(state)
        if imgui.collapsing_header("Status", imgui.TreeNodeFlags_.default_open):
            self._status(state, scene_info, scale)
        if state.is_scene and imgui.collapsing_header("Outliner", imgui.TreeNodeFlags_.default_open):
            self._outliner(state)
        if imgui.collapsing_header("Edit", imgui.TreeNodeFlags_.default_open):
            self._edit(state)
        halves = self._editing(state)
        for title, fields in _sections():
            if imgui.collapsing_header(title, imgui.TreeNodeFlags_.default_open):
                for f in fields:
                    self._field(state, f, halves)
                if title == "Picture":
                    self._picture(state)
        if imgui.collapsing_header("Compare", imgui.TreeNodeFlags_.default_open):
            self._compare(state)
        if imgui.collapsing_header("View", imgui.TreeNodeFlags_.default_open):
            self._view(state)
        imgui.pop_item_width()
        imgui.end()
        return width

    def _dialogs(self, state: ViewerState, rect, scale: float) -> None:
        """The modal windows the panel opens: the file browser, else the save-as dialog; none while
        the state asks a question (draw_overlays shows it; they come back once it is answered)."""
        if self.browser.mode == "save" and state.save_as_path is None:
            self.browser.close()          # the save-as it browsed for was given up
        if state.prompt is not None:
            return
        if self.browser.mode is not None:
            error = state.error if self.browser.mode == "save" and state.error and \
                state.error.startswith("not saved") else None
            self.browser.draw(rect, scale, lambda mode, path: self._take(state, mode, path), error)
        elif state.save_as_path is not None:
            self._save_as(state, rect, scale)

    def _take(self, state: ViewerState, mode: str, path) -> bool:
        """A file chosen in the browser: opened as the Open field opens one, or saved as."""
        if mode == "open":
            self.open_path = str(path)
            state.open(str(path))
            return True
        state.save_as_path = str(path)
        return state.save_as(str(path))

    def _save_as(self, state: ViewerState, rect, scale: float) -> None:
        """The save-as dialog: a path (an OBJ file, or a USD file for a model opened from USD),
        Browse... (the file browser, for saving), Save or Cancel."""
        if not imgui.is_popup_open("###saveas"):
            imgui.open_popup("###saveas")
        x, y, w, h = rect
        imgui.set_next_window_pos(imgui.ImVec2(x + w / 2, y + h / 2), imgui.Cond_.always, imgui.ImVec2(0.5, 0.5))
        opened, _ = imgui.begin_popup_modal("Save as###saveas", None, _MODAL_FLAGS)
        if opened:
            if state.is_scene:
                imgui.text("Save the scene with its edits as one flattened stage (.usda / .usdc); Ctrl+S")
                imgui.text(f"writes the edits alone, as {state.files.edits_target().name} over the stage:")
            else:
                imgui.text("Save the model with its edits as (OBJ: the file's own lines, the edited ones changed;")
                imgui.text(".usda / .usdc: one UsdGeomMesh):")
            if imgui.is_window_appearing():
                imgui.set_keyboard_focus_here()
            imgui.push_item_width(380 * scale)
            enter = imgui.InputTextFlags_.enter_returns_true
            submitted, state.save_as_path = imgui.input_text("##saveas", state.save_as_path, enter)
            imgui.pop_item_width()
            imgui.same_line()
            if imgui.button("Browse...##saveas"):
                self.start_browser(state, "save")
            self._note_rect("browse-save")
            tooltip("Choose the folder and name in a list of the folders and mesh files.")
            if state.error and state.error.startswith("not saved"):
                imgui.push_text_wrap_pos(imgui.get_cursor_pos_x() + 380 * scale)
                imgui.text_colored(ERROR_COLOUR, state.error)
                imgui.pop_text_wrap_pos()
            if imgui.button("Save") or submitted:
                if state.save_as(state.save_as_path):
                    imgui.close_current_popup()
            imgui.same_line()
            if imgui.button("Cancel") or imgui.is_key_pressed(imgui.Key.escape):
                state.cancel_save_as()
                imgui.close_current_popup()
            imgui.end_popup()

    def start_browser(self, state: ViewerState, mode: str = "open") -> None:
        """Open the file browser: for opening, in the folder it was last in (else the model's; a
        bundled model's: the current directory); for saving, on the save-as dialog's path."""
        if mode == "save":
            target = Path(state.save_as_path or state.suggested_save_path()).expanduser()
            self.browser.start("save", target.parent, target.name)
            return
        model = Path(state.path)
        folder = self.browser.last_folder or (Path.cwd() if state.is_bundled() else model.parent)
        self.browser.start("open", folder, model.name if model.parent == folder else "")

    # ------------------------------------------------------------------ sections

    def _file(self, state: ViewerState) -> None:
        if state.loading:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(NOTE_COLOUR, f"reading {Path(state.loading).name}...")
            imgui.pop_text_wrap_pos()
        if state.error:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(ERROR_COLOUR, state.error)
            imgui.pop_text_wrap_pos()
        if state.message:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(DIM_COLOUR, state.message)
            imgui.pop_text_wrap_pos()
        notice = state.save_notice()      # before the save: what it writes as t tags (wrapped: all of it)
        if notice:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(NOTE_COLOUR, notice)
            imgui.pop_text_wrap_pos()
        if not imgui.collapsing_header("File", imgui.TreeNodeFlags_.default_open):
            return
        key = (state.document, state.path)
        if key != self._open_key and not self._path_active:     # the field follows the document
            self.open_path, self._open_key = state.path, key
        enter = imgui.InputTextFlags_.enter_returns_true
        browse = "Browse..."
        style = imgui.get_style()
        imgui.push_item_width(-(imgui.calc_text_size("Open").x + imgui.calc_text_size(browse).x
                                + style.frame_padding.x * 4 + style.item_spacing.x * 2))
        submitted, self.open_path = imgui.input_text("##path", self.open_path, enter)
        imgui.pop_item_width()
        self._path_active = imgui.is_item_active()
        self._note_rect("path")
        tooltip(f"{state.path}\n\nPath of an OBJ or USD file to open (Enter or Open); it shows the model's "
                "file. Dropping a file on the window, or Browse..., opens one too. A file that fails to load "
                "leaves the current model as it is.")
        imgui.same_line()
        if imgui.button("Open") or submitted:
            state.open(self.open_path.strip())
        self._note_rect("open")
        imgui.same_line()
        if imgui.button(browse):
            self.start_browser(state)
        self._note_rect("browse")
        tooltip("Choose a file to open in a list of the folders and OBJ / USD files (.obj, .usd, .usda, "
                ".usdc, .usdz).")
        if imgui.button("Save (Ctrl+S)"):
            state.save()
        tooltip("Write the model with its edits back into the file it came from. Only the lines of what was "
                "edited change (moved vertices' v lines, the sharpness, hole and option lines); comments, "
                "materials, vt / vn, f tokens and line ends stay byte for byte. Sharpness stays in the file's "
                "own form: fs / as lines (also in a NAME.sharp beside it) or t crease tags; vertex sharpness "
                "and holes are t corner / t hole tags. The file is written to a temporary file and renamed: "
                "a failed save leaves it as it was. A bundled model or a USD file is saved under a new name.")
        imgui.same_line()
        if imgui.button("Save as..."):
            state.open_save_as()
        self._note_rect("save-as")
        tooltip("Write the model with its edits to another file (the OBJ's own lines with the edited ones "
                "changed), which the model belongs to from then on.")
        if state.dirty:
            imgui.same_line()
            imgui.text_colored(NOTE_COLOUR, "unsaved")
            journal = state.journal
            if journal is not None and journal.error:
                imgui.push_text_wrap_pos(0.0)
                imgui.text_colored(ERROR_COLOUR, journal.error)
                imgui.pop_text_wrap_pos()
            elif journal is not None and journal.path is not None:
                tooltip(f"Unsaved edits are kept in {journal.path} within a second of each change; "
                        "opening the model again offers them back.")
        recent = recent_files(state)
        shown = recent and imgui.tree_node("Recent files")
        if recent:
            self._note_rect("recent")
        if shown:
            for path, name in recent:
                if imgui.selectable(f"{name}##{path}", False)[0]:
                    self.open_path = path
                    state.open(path)
                self._note_rect(f"recent:{path}")
                tooltip(path)
            imgui.tree_pop()

    def _edit(self, state: ViewerState) -> None:
        """The selection, its sharpness, holes, and the undo history."""
        view = state.view
        imgui.text("Select:")
        for mode in SELECTION_MODES:
            imgui.same_line()
            if imgui.radio_button(f"{mode}s" if mode != "vertex" else "vertices", view.selection_mode == mode):
                state.set_selection_mode(mode)
        tooltip("What a click in the view selects (Tab cycles; the cage is shown while editing). "
                "Click: the element under the cursor; shift-click adds or removes; Alt-click an edge: its edge "
                "loop; Ctrl+A / Esc: all / none. Hidden elements are picked only with x-ray.")
        _, view.xray = imgui.checkbox("X-ray (X)", view.xray)
        tooltip("Pick (and highlight under the cursor) cage elements behind the surface too.")
        imgui.same_line()
        changed, cage = imgui.checkbox("Cage (C)##edit", view.cage)
        if changed:
            view.cage = cage
        mode, sel = view.selection_mode, state.selection
        values = state.selection_values()
        if not len(sel):
            imgui.text_colored(DIM_COLOUR, "nothing selected" + ("" if view.cage else " (the cage is hidden: C)"))
        else:
            self._selection_list(state, mode, sel, values)
        if mode in ("edge", "vertex"):
            self._sharpness(state, mode, values)
        else:
            imgui.begin_disabled(not len(sel))
            holes = bool(len(values)) and bool(values.all())
            changed, on = imgui.checkbox("Hole (H)", holes)
            if changed:
                state.set_holes(on)
            imgui.end_disabled()
            tooltip("Selected faces are holes: not drawn, their edges bound the surface (t hole).")
        imgui.begin_disabled(state.history.index == 0)
        if imgui.button("Undo (Ctrl+Z)"):
            state.undo()
        imgui.end_disabled()
        imgui.same_line()
        imgui.begin_disabled(state.history.index == len(state.history.steps))
        if imgui.button("Redo (Ctrl+Y)"):
            state.redo()
        imgui.end_disabled()
        self._history(state)

    def _outliner(self, state: ViewerState) -> None:
        """The scene's meshes as a tree by prim path: a box per row shows or hides the mesh (a group:
        every mesh below it), a click on a mesh's name selects it (the edit tools act on it)."""
        rows = outline_rows(state.outline)
        height = min(len(rows), OUTLINER_ROWS) * imgui.get_frame_height_with_spacing() \
            + imgui.get_style().frame_padding.y * 2
        imgui.begin_child("##outliner", imgui.ImVec2(-1, height), imgui.ChildFlags_.borders)
        indent = imgui.get_style().indent_spacing
        for node in rows:
            shown = [state.entries[i].visible for i in node.meshes]
            imgui.set_cursor_pos_x(imgui.get_cursor_pos_x() + indent * node.depth * 0.75)
            changed, on = imgui.checkbox(f"##visible{node.path}", all(shown))
            if changed:
                state.set_visible(node.meshes, on)
            self._note_rect(f"outliner-visible:{node.path}")
            n = len(node.meshes)
            tooltip(f"Show or hide {node.path}" + ("" if node.mesh is not None
                                                   else f" ({n} mesh{'es' if n != 1 else ''} below it)"))
            imgui.same_line()
            if node.mesh is None:
                imgui.text_colored(DIM_COLOUR, node.name)
                continue
            entry = state.entries[node.mesh]
            label = node.name + ("  (instance)" if entry.instance else "")
            if not all(shown):
                imgui.push_style_color(imgui.Col_.text, DIM_COLOUR)
            clicked, _ = imgui.selectable(f"{label}##mesh{node.mesh}", node.mesh == state.selected)
            if not all(shown):
                imgui.pop_style_color()
            self._note_rect(f"outliner:{node.path}")
            if clicked:
                state.select_mesh(node.mesh)
            tooltip(f"{node.path}: {entry.doc.mesh.num_vertices} vertices, {entry.doc.mesh.num_faces} faces"
                    + (". An instance: it shares its prototype's topology and cannot be edited on its own."
                       if entry.instance else ". Click to select it: the edit tools act on it."))
        imgui.end_child()

    def _selection_list(self, state, mode, sel, values) -> None:
        noun = {"edge": ("edge", "edges"), "vertex": ("vertex", "vertices"), "face": ("face", "faces")}[mode]
        imgui.text(f"{len(sel)} {noun[0] if len(sel) == 1 else noun[1]} selected")
        for i, v in zip(sel[:SELECTION_ROWS].tolist(), values[:SELECTION_ROWS].tolist()):
            if mode == "edge":
                a, b = state.topology.edges[i].tolist()
                text = f"edge {i} ({a}-{b}): sharpness {sharpness_text(v)}"
            elif mode == "vertex":
                text = f"vertex {i}: vertex sharpness {sharpness_text(v)}"
            else:
                text = f"face {i}" + (": hole" if v else "")
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(DIM_COLOUR, text)
            imgui.pop_text_wrap_pos()
        if len(sel) > SELECTION_ROWS:
            imgui.text_colored(DIM_COLOUR, f"... and {len(sel) - SELECTION_ROWS} more")

    def _sharpness(self, state, mode, values) -> None:
        kind = "crease" if mode == "edge" else "vertex"
        label = "Sharpness" if mode == "edge" else "Vertex sharpness"
        imgui.begin_disabled(not len(values))
        value = float(values[0]) if len(values) else 0.0
        mixed = len(values) > 1 and not np.all(values == values[0])
        infinite = bool(len(values)) and bool(np.all(values >= INFINITE_SHARPNESS))
        fmt = "mixed" if mixed else ("inf" if infinite else "%.2f")
        changed, new = imgui.slider_float(f"{label}##{kind}", min(value, float(INFINITE_SHARPNESS)), 0.0,
                                          float(INFINITE_SHARPNESS), fmt)
        if imgui.is_item_activated():
            self._gestures += 1
            self._slider_gesture = ("slider", kind, self._gestures)
        if changed:
            state.set_sharpness(new, gesture=self._slider_gesture)
        if imgui.is_item_deactivated():
            state.end_gesture()
            self._slider_gesture = None
        tooltip(("Crease sharpness s of the selected edges" if mode == "edge" else
                 "Vertex sharpness of the selected vertices (t corner)") +
                ", 0 (smooth) to 10 (infinitely sharp), float32 as in the file. The surface follows while the "
                "slider moves (the newest value wins); one drag is one undo step. Keys: 0-9, I (infinite), "
                "+ / - (by 0.5).")
        if len(values) and not infinite:
            self._finite[kind] = value
        changed, on = imgui.checkbox(f"infinitely sharp (I)##{kind}", infinite)
        if changed:
            state.set_sharpness(INFINITE_SHARPNESS if on else self._finite[kind])
        imgui.end_disabled()
        tooltip("Sharpness 10 or more: infinitely sharp at every level (SPEC section 1).")

    def _history(self, state: ViewerState) -> None:
        history = state.history
        rows = min(len(history.steps) + 1, HISTORY_ROWS)
        height = rows * imgui.get_text_line_height_with_spacing() + imgui.get_style().frame_padding.y * 2
        if imgui.begin_list_box("##history", imgui.ImVec2(-1, height)):
            for i in range(len(history.steps) + 1):
                label = f"opened {Path(state.path).name}" if i == 0 else history.steps[i - 1].label
                if i and state.is_scene:
                    label = f"{state.name_of(history.steps[i - 1].owner)}: {label}"   # the step's mesh
                if i == history.saved and i:
                    label += "  (saved)"
                future = i > history.index
                if future:
                    imgui.push_style_color(imgui.Col_.text, DIM_COLOUR)
                row = f"{i}. {label}"
                clicked, _ = imgui.selectable(f"{row}##step{i}", i == history.index)
                if future:
                    imgui.pop_style_color()
                if imgui.get_item_rect_size().x < imgui.calc_text_size(row).x + imgui.get_style().frame_padding.x:
                    tooltip(row)             # a row cut off by the list's width: all of it
                if clicked and i != history.index:
                    state.goto(i)
            imgui.end_list_box()
        tooltip("Every edit as one step (a slider drag or a move is one). Click a row to go back (or forward) "
                "to the model as it was after that step; a new edit then drops the steps after it.")

    def _editing(self, state: ViewerState) -> tuple:
        """Which halves the option controls edit (split view: left, right or both)."""
        if not state.view.split:
            return ("left",)
        imgui.text("Edit:")
        for name in ("left", "right", "both"):
            imgui.same_line()
            if imgui.radio_button(name, state.view.editing == name):
                state.view.editing = name
        tooltip("The split view's halves have their own options: the controls below edit the left "
                "half, the right half or both alike. A control marked * differs between the halves.")
        return HALVES if state.view.editing == "both" else (state.view.editing,)

    def _field(self, state: ViewerState, f, halves: tuple) -> None:
        opts = state.options[halves[0]]
        value = getattr(opts, f.name)
        differs = state.view.split and getattr(state.options["left"], f.name) != getattr(state.options["right"], f.name)
        label = f"{f.label}{' *' if differs else ''}##{f.name}"
        changed, new = False, value
        if f.kind == "int":
            top = getattr(opts, f.at_most) if f.at_most else int(f.maximum)   # S <= L, W <= L
            changed, new = imgui.slider_int(label, value, int(f.minimum), min(top, MAX_LEVEL))
        elif f.kind == "float":
            lo, hi = f.panel_range or (f.minimum or 0.0, f.maximum or 1.0)
            changed, new = imgui.slider_float(label, value, lo, hi, "%.3g", imgui.SliderFlags_.logarithmic)
            if f.open_minimum and new <= (f.minimum or 0.0):
                changed = False
        elif f.kind == "bool":
            changed, new = imgui.checkbox(label, value)
        else:
            items = list(f.choices)
            if f.unset is not None:
                resolved = getattr(opts.resolve_for(state.mesh), f.name)
                items = [f"mesh ({resolved})"] + items
                index = 0 if value is None else items.index(value)
            else:
                index = items.index(value)
            changed, index = imgui.combo(label, index, items)
            if changed:
                new = None if f.unset is not None and index == 0 else items[index]
        self._note_rect(f"field:{f.name}")
        tooltip(field_tooltip(f))
        if changed:
            for half in halves:
                if getattr(state.options[half], f.name) != new:
                    state.set_options(half, **{f.name: new})

    def _picture(self, state: ViewerState) -> None:
        view = state.view
        _, view.cage = imgui.checkbox("Control cage (C)", view.cage)
        tooltip("Draw the control mesh on top; edges coloured by their crease sharpness s.")
        light = [view.light_azimuth, view.light_elevation]
        changed, (az, el) = imgui.slider_float2("Light", light, -89.0, 89.0, "%.0f")
        if changed:
            view.light_azimuth, view.light_elevation = az, el
        tooltip("Direction of the light and of the isophotes' fixed direction, in view space: azimuth "
                "and elevation in degrees (0, 0: from the eye). It turns with the camera.")
        from .state import ANTIALIAS
        changed, index = imgui.combo("Antialiasing", ANTIALIAS.index(view.antialias), list(ANTIALIAS))
        if changed:
            view.antialias = ANTIALIAS[index]
        tooltip("4x multisampling of the 3D view: always, only when the camera is still (while it moves "
                "frames are drawn without it: a software rasteriser such as llvmpipe takes about four "
                "times as long with it), or off. Screenshots are taken as shown.")
        changed, colour = imgui.color_edit3("Background", list(view.background), imgui.ColorEditFlags_.no_inputs)
        if changed:
            view.background = tuple(colour)
        tooltip("Colour behind the model (window and screenshots).")

    def _compare(self, state: ViewerState) -> None:
        view = state.view
        changed, on = imgui.checkbox("Split view (V)", view.split)
        if changed:
            if on:
                state.apply_preset("variants")
            else:
                state.set_split(False)
        tooltip("Two halves, each with its own options, one linked camera. Turning it on compares "
                "variant A (left) with variant B (right), as the paper's figures do.")
        for name, title, left, right in COMPARE_PRESETS:
            if imgui.button(title):
                state.apply_preset(name)
            tooltip("Split the view: left " + ", ".join(describe(k, v) for k, v in left.items()) +
                    ", right " + ", ".join(describe(k, v) for k, v in right.items()) + "; other options as now.")
        reason = state.difference_unavailable()
        imgui.begin_disabled(reason is not None)
        changed, on = imgui.checkbox("Difference (D)", view.difference and reason is None)
        if changed:
            view.difference = on
        imgui.end_disabled()
        tooltip("Show the angle between the two halves' normal fields (each as its own options form it) "
                "as a heat map: blue 0 degrees to red at the range below." +
                (f"\n\nNot available: {reason}." if reason else ""))
        changed, rng = imgui.slider_float("Range##difference", view.difference_range, 0.5, 90.0, "%.1f deg",
                                          imgui.SliderFlags_.logarithmic)
        if changed:
            view.difference_range = rng
        tooltip("The angle shown as full red in the difference heat maps.")

    def _view(self, state: ViewerState) -> None:
        cam = state.camera
        if imgui.button("Frame (F)"):
            state.request_frame()
        tooltip("Frame all: aim at the model's bounding-box centre from the current direction.")
        imgui.same_line()
        if imgui.button("Reset (Home)"):
            state.reset_view()
        tooltip("Back to the view the model was opened with.")
        imgui.same_line()
        if imgui.button("Perspective (O)" if cam.orthographic else "Orthographic (O)"):
            cam.toggle_orthographic()
        tooltip("Switch between perspective and orthographic projection.")
        for key, name in (("1", "front"), ("3", "right"), ("7", "top")):
            if imgui.button(f"{name.capitalize()} ({key})"):
                cam.preset(name)
            tooltip(f"The {name} view (Blender's numpad {key}); with Ctrl the opposite one.")
            imgui.same_line()
        imgui.new_line()
        changed, on = imgui.checkbox("Animate", state.view.animate)
        if changed:
            state.set_animate(on)
        tooltip("Deform the control points over time (a wave along the model's longest side): every frame "
                "uploads the control positions and applies every table on the GPU, with the tables kept. "
                "The status area shows the frame time.")
        if imgui.button("Screenshot (S)"):
            state.request_screenshot()
        tooltip("Save the window's picture, panel included, next to the model as NAME-001.png, ... "
                "(a bundled model: in the current directory).")
        imgui.same_line()
        if imgui.button("Keys (?)"):
            state.view.show_help = not state.view.show_help
        tooltip("Every shortcut.")

    def _status(self, state: ViewerState, info: dict, scale: float) -> None:
        s = state.stats
        rows = []
        if state.is_scene:
            usd = state.usd
            rows.append(("scene", f"{len(state.entries)} meshes, {usd.num_faces} control faces; "
                                  f"{len(state.plan_owners())} plans"))
            rows.append(("selected", state.mesh_label()))
        rows += [("control mesh", f"{s.vertices} vertices, {s.faces} faces"),
                ("", f"{s.extraordinary} extraordinary vertices, {s.crease_edges} crease edges")]
        for half in state.visible_halves():
            shown = state.shown[half]
            if shown is None:
                continue
            plan = shown.plan
            name = f"{half} " if state.view.split else ""
            faces = len(plan.faces.offsets) - 1
            sharp = int((np.asarray(plan.vertex_sectors) > 0).sum()) if plan.vertex_sectors is not None else 0
            rows.append((f"{name}level {plan.level}", f"{faces} faces, {plan.num_slots} normal slots"))
            rows.append(("", f"{sharp} sharp vertices; tables " + tables_note(plan, shown.cached, shown.build_seconds)))
        if state.last_latency is not None:
            rows.append(("last rebuild", f"{state.last_latency * 1e3:.0f} ms to the screen"))
        if state.last_edit is not None:
            seconds, cached = state.last_edit
            text = f"{seconds * 1e3:.0f} ms to the screen" + (" (tables cached)" if cached else "")
            lat = np.asarray(state.edit_latencies, np.float64) * 1e3
            if len(lat) > 1:
                text += f"; last {len(lat)}: median {np.median(lat):.0f}, {lat.min():.0f}-{lat.max():.0f} ms"
            rows.append(("edit", text))
        if state.view.animate and len(state.animation_frames):
            anim = np.asarray(state.animation_frames, np.float64) * 1e3
            rows.append(("animation", f"{anim.mean():.1f} ms per frame ({1e3 / max(anim.mean(), 1e-6):.0f} fps): "
                                      "control points uploaded, every table applied, drawn"))
        building = state.building()
        if building:
            rows.append(("", "building " + ", ".join(building) + "..."))
        note = state.interactive_note()
        if note is not None:
            rows.append(("picture", note))
        times = np.asarray(state.frame_times, np.float64) * 1e3
        if len(times):
            recent = times[-30:]
            rows.append(("frame", f"{recent.mean():.1f} ms ({1e3 / max(recent.mean(), 1e-6):.0f} fps)"))
        rows.append(("GPU", info.get("gpu", "")))
        for key, value in rows:
            imgui.text_colored(DIM_COLOUR, f"{key:<13}")
            imgui.same_line()
            imgui.text_wrapped(value)
        if len(times) > 1:
            flags = (implot.Flags_.no_title | implot.Flags_.no_legend | implot.Flags_.no_menus
                     | implot.Flags_.no_box_select | implot.Flags_.no_mouse_text)
            if implot.begin_plot("##frame times", imgui.ImVec2(-1, round(70 * scale)), flags):
                implot.setup_axes("", "ms", implot.AxisFlags_.no_tick_labels, implot.AxisFlags_.auto_fit)
                implot.setup_axis_limits(implot.ImAxis_.x1, 0, len(times) - 1, implot.Cond_.always)
                implot.plot_line("frame ms", np.ascontiguousarray(times))
                implot.end_plot()
            tooltip("Frame time in milliseconds over the last frames: what each option costs to draw.")


# ----------------------------------------------------------------------------- overlays

def draw_overlays(state: ViewerState, scale: float) -> None:
    """Labels of the picture (of the halves), the split line, notes (building, errors), the colour
    bars and the keys help, drawn over the 3D view."""
    dl = imgui.get_background_draw_list()     # under every window (the panel, the dialogs), over the 3D view
    pad = 6 * scale
    x, y, w, h = state.view_rect
    wrap = max(w - 4 * pad, 40 * scale)

    def label(px, py, text, colour=LABEL_TEXT, width=wrap):
        return _label(dl, px, py, text, colour, pad, scale, width)

    rects = state.half_rects()
    if state.difference_shown():
        label(x + pad * 2, y + pad * 2, f"angle between the normals: left ({half_label(state, 'left')}) "
              f"vs right ({half_label(state, 'right')})")
        _colour_bar(dl, state.view_rect, ("angle", "0", f"{state.view.difference_range:g} deg"), scale)
    else:
        for half, (rx, ry, rw, rh) in rects:
            text = f"{half}: {half_label(state, half)}" if state.view.split else picture_label(state, half)
            label(rx + pad * 2, ry + pad * 2, text, width=max(rw - 4 * pad, 40 * scale))
            bar = colour_bar(state, half)
            if bar is not None:
                _colour_bar(dl, (rx, ry, rw, rh), bar, scale)
        if state.view.split:
            sx = rects[1][1][0]
            dl.add_line(imgui.ImVec2(sx, y), imgui.ImVec2(sx, y + h), 0xFF5A5048, max(1.0, 2 * scale))
    notes = []
    if state.building():
        notes.append(("building " + ", ".join(state.building()) + "...", 0xFF60D0F0))
    if state.error and not state.view.show_panel:
        notes.append((state.error, 0xFF5050F0))
    bottom = y + h - pad * 2
    for text, colour in notes:           # from the bottom up, each wrapped to the view's width
        size = imgui.calc_text_size(text, False, wrap)
        bottom -= size.y
        label(x + pad * 2, bottom, text, colour)
        bottom -= pad * 2
    if state.view.show_help:
        _keys_help(state, scale)
    if state.prompt is not None:
        _prompt(state, scale)


_MODAL_FLAGS = (imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_saved_settings
                | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_move)


def _centre_next(state: ViewerState) -> None:
    x, y, w, h = state.view_rect
    imgui.set_next_window_pos(imgui.ImVec2(x + w / 2, y + h / 2), imgui.Cond_.always, imgui.ImVec2(0.5, 0.5))


def _prompt(state: ViewerState, scale: float) -> None:
    """The open question as a modal window: its text and one button per choice (Enter: the first,
    Esc: the last)."""
    prompt = state.prompt
    title = {"unsaved": "Unsaved edits", "recover": "Recover unsaved edits"}[prompt.kind] + "###prompt"
    if not imgui.is_popup_open("###prompt"):
        imgui.open_popup("###prompt")
    _centre_next(state)
    wrap = max(min(400 * scale, state.view_rect[2] - 40 * scale), 160 * scale)
    opened, _ = imgui.begin_popup_modal(title, None, _MODAL_FLAGS)
    if opened:
        imgui.push_text_wrap_pos(wrap)
        imgui.text_wrapped(prompt.text)
        imgui.pop_text_wrap_pos()
        for i, (key, label) in enumerate(prompt.choices):
            if i:
                imgui.same_line()
            if imgui.button(label):
                state.answer(key)
                imgui.close_current_popup()
        imgui.end_popup()


def _label(dl, px, py, text, colour, pad, scale, wrap) -> imgui.ImVec2:
    """Text on a dark, translucent box at (px, py), wrapped at ``wrap`` window units; its size."""
    size = imgui.calc_text_size(text, False, wrap)
    dl.add_rect_filled(imgui.ImVec2(px - pad / 2, py - pad / 2),
                       imgui.ImVec2(px + size.x + pad / 2, py + size.y + pad / 2), LABEL_BOX, 3 * scale)
    dl.add_text(imgui.get_font(), imgui.get_font_size(), imgui.ImVec2(px, py), colour, text, wrap)
    return size


def _colour_bar(dl, rect, bar, scale: float) -> None:
    """The heat map's colour bar (viewer.colormap.HEAT_STOPS, as the shaders draw it) at the
    bottom right of ``rect``: its title at its left, its ends' values under its ends."""
    x, y, w, h = rect
    title, low, high = bar
    pad = 6 * scale
    line = imgui.get_text_line_height()
    bw = min(160 * scale, max(w - imgui.calc_text_size(title).x - 6 * pad, 40 * scale))
    bh = 10 * scale
    bx = x + w - bw - 2 * pad - imgui.calc_text_size(high).x / 2
    by = y + h - 2 * pad - line - 2 * scale - bh
    tx = bx - imgui.calc_text_size(title).x - pad
    dl.add_rect_filled(imgui.ImVec2(tx - pad, by - pad), imgui.ImVec2(x + w - pad, by + bh + 2 * scale + line + pad),
                       LABEL_BOX, 3 * scale)
    dl.add_text(imgui.ImVec2(tx, by + bh / 2 - line / 2), LABEL_TEXT, title)
    n = len(HEAT_STOPS) - 1
    colours = [imgui.get_color_u32(imgui.ImVec4(*map(float, c), 1.0)) for c in HEAT_STOPS]
    for i in range(n):
        a, b = colours[i], colours[i + 1]
        dl.add_rect_filled_multi_color(imgui.ImVec2(bx + i * bw / n, by), imgui.ImVec2(bx + (i + 1) * bw / n, by + bh),
                                       a, b, b, a)
    ty = by + bh + 2 * scale
    dl.add_text(imgui.ImVec2(bx - imgui.calc_text_size(low).x / 2, ty), LABEL_TEXT, low)
    dl.add_text(imgui.ImVec2(bx + bw - imgui.calc_text_size(high).x / 2, ty), LABEL_TEXT, high)


def _keys_help(state: ViewerState, scale: float) -> None:
    x, y, w, h = state.view_rect
    imgui.set_next_window_pos(imgui.ImVec2(x + w / 2, y + h / 2), imgui.Cond_.always, imgui.ImVec2(0.5, 0.5))
    imgui.set_next_window_bg_alpha(0.92)
    flags = (imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_saved_settings
             | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_move)
    _, still_open = imgui.begin("Keys###keys", True, flags)
    if imgui.begin_table("keys", 2):
        for keys, what in KEYS:
            imgui.table_next_row()
            imgui.table_next_column()
            imgui.text_colored(NOTE_COLOUR, keys)
            imgui.table_next_column()
            imgui.text(what)
        imgui.end_table()
    imgui.end()
    if still_open is False:
        state.view.show_help = False
