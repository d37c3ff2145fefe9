"""The GL side of the viewer: the GPU objects derived from a ViewerState, and the drawing of its view.

``Scene(ctx)`` keeps one Renderer per half of the view and per mesh of the state's model (one for
an OBJ file, one per mesh of a USD scene: ``parts``, in the order of ``state.entries``); every
visible mesh is synced and drawn with the one camera, the highlights on the selected mesh (and the
element under the cursor on whichever mesh it is).  ``sync(state)`` brings them up to date
once per frame, on the window's thread: a plan that arrived from the worker is swapped into the
half's renderer (``Renderer.set_plan``, which keeps programs and buffers), a change of averaging
evaluates again, a change of the control positions (a move, the animation) uploads them, the
cage follows the view setting and the sharpness edits, the highlighted cage elements follow the
selection and the element under the cursor, the camera's up axis follows the left half's ``up``
option (resolved for the mesh: a USD stage's upAxis; a change frames the home view again), and a
pending "frame all" reads the drawn points back (the control points too while the cage is shown).
The cage and the highlights are drawn as picking judges visibility (Renderer.draw: hidden parts
dimmed unless x-ray), the highlights with the slack picking gives each element.
After drawing, ``views`` and ``drawn_positions`` say what each half was drawn with, and
``surface_depth`` reads the depth the surface left, for picking (viewer/app/picking.py).  ``draw(state, size, scale)``
draws the 3D view into a 4x multisampled framebuffer (or, while the camera moves, straight into
the picture: see ViewSettings.antialias) and resolves it into ``target``, the
window-sized picture the panel is drawn on, which ``present()`` copies to the window and
``read_pixels()`` reads back for screenshots and tests.
"""

from __future__ import annotations


import moderngl
import numpy as np

from ..errors import SemisharpError
from ..gpu.compare import DifferenceView
from ..gpu.render import Renderer
from .picking import VISIBLE_BEHIND, View, element_sizes
from .state import HALVES, ViewerState, one_line

SAMPLES = 4
# the interactive picture (while the camera moves, a slider drags, an edit reaches the screen): the
# surface drawn some levels coarser from the same tables (Renderer.draw's ``coarser``: fewer
# triangles, what a software rasteriser spends most on) and/or into a smaller framebuffer scaled
# up; the rungs of INTERACTIVE, cheapest last, (levels coarser, linear scale); Scene.adapt climbs
# them by the interactive frames' times to keep a frame within FRAME_BUDGET seconds
INTERACTIVE = ((0, 1.0), (0, 0.75), (1, 0.75), (1, 0.5), (2, 0.5), (2, 0.35), (3, 0.35), (3, 0.25))
FIRST_INTERACTIVE = 3                # the rung an interactive picture starts at
RUNG_MEMORY = 30                     # interactive frames a rung's time is trusted for (Scene.adapt)
FRAME_BUDGET = 0.05                  # seconds: >= 20 frames a second
# highlight colours (r, g, b, a) and sizes in pixels (times the framebuffer's scale): cyan and
# magenta, hues the cage's sharpness ramp (dark grey, green through yellow to red) never takes
SELECTED = (0.0, 0.78, 1.0, 1.0)
HOVERED = (1.0, 0.35, 1.0, 1.0)
FACE_SELECTED = (0.0, 0.78, 1.0, 0.38)
FACE_HOVERED = (1.0, 0.35, 1.0, 0.30)
VERTEX_DOT = (0.12, 0.12, 0.14, 1.0)
LINE_WIDTH = 3.0
POINT_SIZE = 8.0
DOT_SIZE = 4.0


class _Half:
    """One half's renderer and what it was last brought up to date with."""

    def __init__(self):
        self.renderer: Renderer | None = None
        self.shown = None               # the state's Shown now in the renderer
        self.averaging = None
        self.positions_version = None
        self.cage = None                # (cage version, on) the cage was last set for
        self.highlight = None           # what the highlights were last set for
        self.document = None            # the document (file) of the plan in the renderer
        self.fresh = False              # a new plan that has not been on screen yet


class Scene:
    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.parts: list = [self._part()]   # per mesh of the state's entries: half -> _Half
        self.difference = DifferenceView(ctx)
        self.samples = min(SAMPLES, ctx.max_samples) if ctx.max_samples > 1 else 0
        self.multisampled = False     # whether the last draw used the multisampled framebuffer
        self._size = None
        self._msaa = self._target = None
        self._owned: list = []
        self._low = None                # the reduced picture's framebuffer (made on first use)
        self._low_size = None
        self._low_owned: list = []
        self._upscale = self._upscale_vao = None
        self.rung = FIRST_INTERACTIVE   # into INTERACTIVE, while interactive
        self._rung_seconds: dict = {}   # rung -> (a running mean of its frames' seconds, when: adapt)
        self._interactive_frames = 0
        self.reduced = 1.0              # the linear scale the last frame's 3D view was drawn at
        self.coarser = 0                # and how many levels coarser its surfaces (at most)
        self.views: dict = {}           # half -> picking.View of the last frame
        self._frame_counter = 0
        self._positions: list = []      # per mesh: (control positions, key) of this frame
        self._selected = 0
        self.pixel_scale = (1.0, 1.0)   # framebuffer pixels per window unit of the last frame

    @staticmethod
    def _part() -> dict:
        return {h: _Half() for h in HALVES}

    @property
    def halves(self) -> dict:
        """The first mesh's halves (the one mesh of an OBJ file)."""
        return self.parts[0]

    @property
    def drawn_positions(self):
        """The control positions the selected mesh was last drawn with."""
        return self.positions_of(self._selected)

    def positions_of(self, mesh: int):
        """The control positions mesh ``mesh`` was last drawn with (None before the first frame)."""
        return self._positions[mesh][0] if mesh < len(self._positions) else None

    def all_halves(self):
        """Every mesh's _Half objects."""
        return [half for part in self.parts for half in part.values()]

    # ------------------------------------------------------------------ state -> GPU objects

    def sync(self, state: ViewerState) -> None:
        self._frame_counter += 1
        self._up_axis(state)
        self._meshes(state)
        for i, entry in state.visible_entries():
            for name in state.visible_halves():
                half = self.parts[i][name]
                try:
                    self._sync_half(state, i, entry, name, half)
                except SemisharpError as err:     # e.g. a level whose buffers the driver refuses
                    state.error = one_line(err)
                    entry.plans.shown[name] = half.shown
        if state.frame_pending:
            points = []
            for i, entry in state.visible_entries():
                left = self.parts[i]["left"]
                ready = left.renderer is not None and left.shown is not None
                if not ready or (state.frame_pending != "frame"
                                 and left.shown.document != entry.plan_owner.doc.number):
                    return
                points.append(left.renderer.framing_points(state.options["left"]))
            if points:
                state.frame_points(np.concatenate(points))
            else:
                state.frame_pending = None      # every mesh hidden: nothing to frame

    def _meshes(self, state: ViewerState) -> None:
        """One part per mesh of the state (the renderers of meshes gone released), and each mesh's
        control positions for this frame."""
        while len(self.parts) > len(state.entries):
            for half in self.parts.pop().values():
                if half.renderer is not None:
                    half.renderer.release()
        while len(self.parts) < len(state.entries):
            self.parts.append(self._part())
        self._selected = state.selected
        self._positions = [self._control_positions(state, i, e) for i, e in enumerate(state.entries)]

    def _sync_half(self, state: ViewerState, index: int, entry, name: str, half: _Half) -> None:
        shown, options = entry.plans.shown[name], state.options[name]
        if shown is None:
            return
        doc = entry.doc
        current = shown.document == entry.plan_owner.doc.number   # the plan is for the document's faces
        positions, positions_key = self._positions[index]
        positions = positions if current else None
        if shown is not half.shown:
            if half.renderer is None:
                if not current:
                    return
                half.renderer = Renderer(self.ctx, shown.plan, options)
                half.renderer.update(positions, options.averaging)
            else:
                half.renderer.options = options          # set_plan evaluates with its averaging
                # the control positions only where they changed since the renderer took them: an
                # upload of them makes the pipeline evaluate every table again, where a local
                # rebuild of the same positions evaluates only the rows the edit reaches
                moved = half.positions_version != positions_key or half.document != shown.document
                if half.document != shown.document:      # cage and highlights belong to the old mesh
                    half.renderer.set_cage(None)
                    half.renderer.set_highlights([])
                    half.cage = half.highlight = None
                half.renderer.set_plan(shown.plan, positions if moved else None)
            half.shown, half.fresh, half.document = shown, True, shown.document
            half.averaging, half.positions_version = options.averaging, positions_key
        renderer = half.renderer
        if not current:
            return
        if half.positions_version != positions_key or half.averaging != options.averaging:
            renderer.options = options
            renderer.update(positions, options.averaging)
            half.averaging, half.positions_version = options.averaging, positions_key
        cage = (doc.number, doc.cage_version, state.view.cage)
        if half.cage != cage:
            if state.view.cage:
                renderer.set_cage(*doc.cage_edges)
            else:
                renderer.set_cage(None)
            half.cage = cage
        hover = state.hover
        if index == state.selected:
            highlight = self._highlight_key(state) + (positions_key,)
            layers = (lambda: self._highlight_layers(state, positions)) if state.view.cage else list
        elif state.view.cage and hover is not None and hover.mesh == index:   # under the cursor: another mesh's
            highlight = (doc.number, state.view.selection_mode, hover.kind, hover.index, positions_key)
            layers = lambda: self._hover_layers(state, doc, positions)      # noqa: E731
        else:
            highlight, layers = None, list
        if half.highlight != highlight:
            renderer.set_highlights(layers())
            half.highlight = highlight

    @staticmethod
    def _up_axis(state: ViewerState) -> None:
        """The camera's up axis: the left half's ``up`` option, else the mesh's (a USD stage's
        upAxis), else y; a change shows the home view again, framed (the model stands up)."""
        if state.mesh is None:
            return
        up = state.options["left"].resolve_for(state.mesh).up
        if state.camera.up != up:
            state.camera.up = up
            state.frame_pending = "home"

    def _control_positions(self, state: ViewerState, index: int, entry) -> tuple:
        """(the control positions to draw mesh ``index`` with this frame, their key): the
        document's, or (the selected mesh) the animation's."""
        if state.view.animate and index == state.selected:
            return state.animated_positions(), ("animate", self._frame_counter)
        doc = entry.doc
        return doc.mesh.positions, (doc.number, doc.positions_version)

    @staticmethod
    def _highlight_key(state: ViewerState):
        hover = state.hover
        return (state.document, state.view.cage, state.view.selection_mode, state.selection.tobytes(),
                None if hover is None else (hover.kind, hover.index, hover.mesh))

    @staticmethod
    def _hover_layers(state: ViewerState, doc, positions) -> list:
        """The element under the cursor on a mesh that is not the selected one (magenta)."""
        hover, topo = state.hover, doc.topology
        if hover.kind != state.view.selection_mode:
            return []
        slack = element_slack(topo, positions, hover.kind)
        one = np.array([hover.index])
        if hover.kind == "edge":
            return [("segments", topo.edges[one], HOVERED, LINE_WIDTH, slack[one])]
        if hover.kind == "vertex":
            return [("points", one, HOVERED, POINT_SIZE, slack[one])]
        mine = topo.fan_face == hover.index
        return [("triangles", topo.fan[mine], FACE_HOVERED, 0.0, slack[topo.fan_face[mine]])]

    @staticmethod
    def _highlight_layers(state: ViewerState, positions=None) -> list:
        """What the selection and the element under the cursor look like (see the colours above),
        each element with the slack picking allows it behind the surface (``element_slack``) at
        ``positions`` (default: the document's control positions)."""
        topo, mode, sel, hover = state.topology, state.view.selection_mode, state.selection, state.hover
        slack = element_slack(topo, state.mesh.positions if positions is None else positions, mode)
        layers = []
        elsewhere = hover is not None and hover.mesh is not None and hover.mesh != state.selected
        hovered = None if hover is None or hover.kind != mode or elsewhere else np.array([hover.index])
        if mode == "edge":
            layers.append(("segments", topo.edges[sel], SELECTED, LINE_WIDTH, slack[sel]))
            if hovered is not None:
                layers.append(("segments", topo.edges[hovered], HOVERED, LINE_WIDTH, slack[hovered]))
        elif mode == "vertex":
            layers.append(("points", np.arange(topo.num_vertices), VERTEX_DOT, DOT_SIZE, slack))
            layers.append(("points", sel, SELECTED, POINT_SIZE, slack[sel]))
            if hovered is not None:
                layers.append(("points", hovered, HOVERED, POINT_SIZE, slack[hovered]))
        else:
            chosen = np.isin(topo.fan_face, sel)
            layers.append(("triangles", topo.fan[chosen], FACE_SELECTED, 0.0, slack[topo.fan_face[chosen]]))
            if hovered is not None:
                mine = topo.fan_face == hovered[0]
                layers.append(("triangles", topo.fan[mine], FACE_HOVERED, 0.0, slack[topo.fan_face[mine]]))
        return layers

    def renderer(self, name: str, mesh: int = 0) -> Renderer | None:
        return self.parts[mesh][name].renderer

    # ------------------------------------------------------------------ drawing

    def _framebuffers(self, size) -> None:
        if size == self._size:
            return
        for obj in self._owned:
            obj.release()
        ctx, w, h = self.ctx, size[0], size[1]
        self._owned = []
        made = self._owned.append
        if self.samples:
            color = ctx.renderbuffer((w, h), 4, samples=self.samples)
            depth = ctx.depth_renderbuffer((w, h), samples=self.samples)
            made(color), made(depth)
            self._msaa = ctx.framebuffer([color], depth)
            made(self._msaa)
        picture = ctx.texture((w, h), 4)
        depth = ctx.depth_renderbuffer((w, h))
        made(picture), made(depth)
        self._target = ctx.framebuffer([picture], depth)
        made(self._target)
        self._size = size

    @property
    def target(self) -> moderngl.Framebuffer:
        """The resolved picture of the last ``draw`` (the panel is drawn into it)."""
        return self._target

    def draw(self, state: ViewerState, size, scale, multisample: bool = True, interactive: bool = False) -> list:
        """Draw the view of ``state`` into a framebuffer of ``size`` pixels (``scale`` pixels per
        window unit), 4x multisampled unless ``multisample`` is False (or the driver has none);
        ``interactive``: as the rung ``rung`` of INTERACTIVE says (some levels coarser, into a
        smaller framebuffer scaled up; never multisampled); returns (mesh, half) of the halves that showed a new plan for the first time."""
        size = (max(int(size[0]), 1), max(int(size[1]), 1))
        self._framebuffers(size)
        full = size
        self.pixel_scale = tuple(scale)    # of the full picture (picking reads its depth)
        coarser, factor = INTERACTIVE[self.rung] if interactive else (0, 1.0)
        if factor < 1.0:
            size = (max(int(round(size[0] * factor)), 1), max(int(round(size[1] * factor)), 1))
            self._reduced_framebuffer(size)
            scale = (scale[0] * size[0] / full[0], scale[1] * size[1] / full[1])
        self.reduced, self.coarser = factor, coarser
        self.multisampled = bool(multisample and self.samples and factor == 1.0)
        ctx = self.ctx
        msaa = self._low if factor < 1.0 else self._msaa if self.multisampled else self._target
        msaa.use()
        ctx.viewport = (0, 0, *size)
        msaa.clear(*state.view.background, 1.0, depth=1.0)
        light = state.view.light()
        drawn = []
        self.views = {}
        difference = state.difference_shown()
        for name, rect in state.half_rects():
            viewport = _pixels(rect, size, scale)
            if viewport[2] <= 0 or viewport[3] <= 0:
                continue
            camera = state.camera.camera(viewport[2] / viewport[3])
            for i, entry in state.visible_entries():
                half = self.parts[i][name]
                if half.renderer is None:
                    continue
                if half.document == entry.plan_owner.doc.number:
                    self.views[name] = View(camera.view, camera.projection, tuple(rect))
                if difference:
                    right = self.parts[i]["right"]
                    if right.renderer is None:
                        continue
                    self.difference.draw(msaa, half.renderer, right.renderer, camera, state.options["left"],
                                         state.options["right"], light, state.view.difference_range, viewport)
                    drawn += self._first_draw(half, i, name) + self._first_draw(right, i, "right")
                else:
                    half.renderer.draw(msaa, camera, state.options[name], light=light, viewport=viewport,
                                       xray=state.view.xray, coarser=coarser)
                    drawn += self._first_draw(half, i, name)
        if self.multisampled:
            ctx.copy_framebuffer(self._target, msaa)
        elif factor < 1.0:
            self._scale_up(full)
        self._target.use()
        ctx.viewport = (0, 0, *full)
        return drawn

    def _reduced_framebuffer(self, size) -> None:
        """The framebuffer of the reduced picture: a colour and a depth texture of ``size``."""
        if size == self._low_size:
            return
        for obj in self._low_owned:
            obj.release()
        ctx = self.ctx
        color = ctx.texture(size, 4)
        color.filter = (moderngl.LINEAR, moderngl.LINEAR)
        depth = ctx.depth_texture(size)
        depth.filter = (moderngl.NEAREST, moderngl.NEAREST)
        depth.compare_func = ""                 # read as values, not compared
        self._low = ctx.framebuffer([color], depth)
        self._low_owned = [self._low, color, depth]
        self._low_size = size

    def _scale_up(self, full) -> None:
        """Draw the reduced picture's colour over the whole picture (filtered); its depth stays in
        the reduced framebuffer (Scene.surface_depth reads it there)."""
        ctx = self.ctx
        if self._upscale is None:
            from ..gpu import programs
            self._upscale = programs.render_program(ctx, "upscale.vert", "upscale.frag")
            self._upscale_vao = ctx.vertex_array(self._upscale, [])
        _, color, _ = self._low_owned
        self._target.use()
        ctx.viewport = (0, 0, *full)
        color.use(0)
        self._upscale["color_image"] = 0
        ctx.disable(moderngl.DEPTH_TEST)
        self._upscale_vao.render(moderngl.TRIANGLES, vertices=3)
        ctx.enable(moderngl.DEPTH_TEST)

    def interactive_picture(self) -> tuple:
        """(levels coarser, linear scale) the next interactive frame is drawn at: its rung, the
        levels no more than the drawn surfaces allow (Renderer.coarser_steps)."""
        steps, factor = INTERACTIVE[self.rung]
        renderers = [h.renderer for h in self.all_halves() if h.renderer is not None]
        if steps and renderers:
            steps = max(r.coarser_steps(steps) for r in renderers)
        return steps, factor

    def adapt(self, frame_seconds: float) -> None:
        """After an interactive frame of ``frame_seconds``: a cheaper rung where it took longer than
        FRAME_BUDGET; a dearer one where that rung's frames (a running mean, forgotten after
        RUNG_MEMORY interactive frames: the view or the model changes) fit 85% of the budget, or,
        not known, where this frame took under half of it."""
        self._interactive_frames += 1
        now, times = self._interactive_frames, self._rung_seconds
        last = times.get(self.rung)
        mean = frame_seconds if last is None or now - last[1] > RUNG_MEMORY else 0.5 * (last[0] + frame_seconds)
        times[self.rung] = (mean, now)
        if frame_seconds > FRAME_BUDGET:
            if self.rung < len(INTERACTIVE) - 1:
                self.rung += 1
            return
        if self.rung > 0:
            dearer = times.get(self.rung - 1)
            if dearer is not None and now - dearer[1] > RUNG_MEMORY:
                dearer = None
            if (dearer is None and frame_seconds < FRAME_BUDGET / 2) or (dearer is not None and dearer[0] < 0.85 * FRAME_BUDGET):
                self.rung -= 1

    @staticmethod
    def _first_draw(half: _Half, mesh: int, name: str) -> list:
        if half.fresh:
            half.fresh = False
            return [(mesh, name)]
        return []

    def surface_depth(self, view: View):
        """A function of window points (m, 2) -> the view depth the last frame's surface has there
        (inf where nothing was drawn), read from the picture's depth buffer."""
        sx, sy = self.pixel_scale
        w, h = self._size
        source = self._target
        if self.reduced < 1.0:           # the last frame's depth is the reduced picture's
            lw, lh = self._low_size
            sx, sy, w, h, source = sx * lw / w, sy * lh / h, lw, lh, self._low

        def depth(points):
            pts = np.asarray(points, np.float64).reshape(-1, 2)
            if not len(pts):
                return np.zeros(0)
            px = np.clip(np.floor(pts[:, 0] * sx).astype(int), 0, w - 1)
            py = np.clip(h - 1 - np.floor(pts[:, 1] * sy).astype(int), 0, h - 1)     # GL rows go up
            x0, y0 = int(px.min()), int(py.min())
            bw, bh = int(px.max()) - x0 + 1, int(py.max()) - y0 + 1
            data = source.read(viewport=(x0, y0, bw, bh), attachment=-1, dtype="f4", components=1,
                                     alignment=1)
            block = np.frombuffer(data, np.float32).reshape(bh, bw)
            return view.depth_from_buffer(block[py - y0, px - x0])
        return depth

    def present(self) -> None:
        """Copy the picture (with whatever was drawn on it since) to the window's framebuffer."""
        screen = self.ctx.detect_framebuffer(0) if self.ctx.screen is None else self.ctx.screen
        self.ctx.copy_framebuffer(screen, self._target)

    def read_pixels(self) -> np.ndarray:
        """The picture as (h, w, 3) uint8, first row at the top."""
        w, h = self._size
        data = self._target.read(components=3, alignment=1)
        return np.ascontiguousarray(np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1])

    def release(self) -> None:
        for half in self.all_halves():
            if half.renderer is not None:
                half.renderer.release()
                half.renderer = None
        self.difference.release()
        for obj in self._owned + self._low_owned:
            obj.release()
        self._owned, self._low_owned = [], []
        self._size = self._low_size = None
        if self._upscale_vao is not None:
            self._upscale_vao.release()
            self._upscale_vao = None


def element_slack(topo, positions, mode: str) -> np.ndarray:
    """Per element of ``mode`` (edge, vertex, face), how far it may lie behind the surface and still
    count as visible: picking.VISIBLE_BEHIND times its size as picking measures it (an edge's
    length, the mean length of a vertex's edges, the mean length of a face's sides)."""
    size = element_sizes(mode, np.asarray(positions, np.float64), topo)
    return VISIBLE_BEHIND * size


def _pixels(rect, size, scale) -> tuple:
    """A window-coordinate rectangle (x, y, w, h; y down) as a GL viewport (pixels, y up)."""
    x, y, w, h = rect
    x0, x1 = round(x * scale[0]), round((x + w) * scale[0])
    y0, y1 = round(y * scale[1]), round((y + h) * scale[1])
    return (x0, size[1] - y1, x1 - x0, y1 - y0)
