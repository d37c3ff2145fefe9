"""The paper's Figures 1-5 (SPEC §8) on the bundled models, one composed image each.

Each figure is a function ``(studio) -> image``; the views, lights and levels are chosen so that
what the paper's caption describes can be seen (docs/figures.md says what to look for in each).

1. cube_creases.obj: the control mesh, then its two creases at s = 0, 1, 2, 3, level 3.
2. suzanne_creases.obj (creases of s = 2): the control mesh, without subdivision shading (N_L) and
   with it (variant B, N_B), level 3; the bottom row zooms in on the left eye.
3. tripod_creases.obj (three flat pads bounded by infinitely sharp edges): shading, isophotes and
   blend weights for variant A (top row) and B (bottom), weights from level 3, level 4.
4. icosahedron_creases.obj (a loop of three sharp edges): the same layout, weights from level 3.
5. cube_creases.obj: darts treated as smooth (top row) or as sharp (bottom), level 3.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..mesh.mesh import Mesh
from ..mesh.obj import read_obj
from ..options import Options
from ..resources import asset_path
from .compose import Cell, colour_bar, compose, label_scale
from .draw import Canvas, View, control_plan, crease_cage, highlight_light
from ..gpu.render import Renderer
from ..shading.build import build_plan
from ..shading.evaluate import evaluate

DEFAULT_PANEL = (400, 300)


class Studio:
    """One figure's drawing state: a canvas of the panel size and one Renderer whose plan is swapped
    per panel (``set_plan``), so every panel goes through the same pipeline and camera code."""

    def __init__(self, ctx, size=DEFAULT_PANEL):
        self.ctx = ctx
        self.size = (int(size[0]), int(size[1]))
        self.canvas = Canvas(ctx, self.size)
        self.renderer: Renderer | None = None
        self._plans: dict = {}
        self._frames: dict = {}
        self.scale = label_scale(self.size[1])

    @property
    def aspect(self) -> float:
        return self.size[0] / self.size[1]

    def plan(self, mesh: Mesh, options: Options, key: str):
        """The plan of (mesh, options), built once per key."""
        if key not in self._plans:
            self._plans[key] = build_plan(mesh, options)
        return self._plans[key]

    def frame(self, mesh: Mesh, key: str):
        """The numpy evaluation of the plan ``key`` (for choosing lights and framing)."""
        if key not in self._frames:
            self._frames[key] = evaluate(self._plans[key], mesh.positions)
        return self._frames[key]

    def panel(self, mesh: Mesh, plan, options: Options, view: View, cage=None, points=None) -> np.ndarray:
        """Render ``plan`` (of ``mesh``) with the picture options of ``options``; ``cage``: None or
        (edges, sharpness) drawn on top; ``points``: what a view without a region frames (default:
        the control points, so that the panels of one model line up)."""
        if self.renderer is None:
            self.renderer = Renderer(self.ctx, plan, options)
            self.renderer.update(mesh.positions)
        elif self.renderer.plan is not plan:
            self.renderer.set_plan(plan, mesh.positions)
        self.renderer.set_cage(*(cage if cage is not None else (None,)))
        return self.canvas.render(self.renderer, view, options,
                                  points=mesh.positions if points is None else points)

    def control(self, mesh: Mesh, view: View, key: str = "control") -> np.ndarray:
        """The control mesh: its faces flat, its cage on top (sharp edges coloured by sharpness)."""
        if key not in self._plans:
            self._plans[key] = control_plan(mesh)
        return self.panel(mesh, self._plans[key], CONTROL_PICTURE, view, crease_cage(mesh))

    def release(self) -> None:
        if self.renderer is not None:
            self.renderer.release()
        self.canvas.release()

    def __enter__(self) -> "Studio":
        return self

    def __exit__(self, *exc) -> None:
        self.release()


CONTROL_PICTURE = Options.create(level=1, positions="level", normals="limit")


def highlight_at(studio: Studio, mesh: Mesh, key: str, view: View, target) -> View:
    """``view`` with its light placed so that the highlight falls on the limit surface (of plan
    ``key``) at the level-L vertex nearest ``target``, seen by the view's camera."""
    frame = studio.frame(mesh, key)
    i = int(np.argmin(np.linalg.norm(frame.limit_positions - np.asarray(target, np.float64), axis=1)))
    camera = view.camera(mesh.positions, studio.aspect)
    light = highlight_light(camera, frame.limit_positions[i], frame.limit_normals[i])
    return dataclasses.replace(view, light=light)


def load(name: str) -> Mesh:
    return read_obj(str(asset_path(name)))


def with_sharpness(mesh: Mesh, s: float) -> Mesh:
    """The mesh with every crease edge at sharpness s (s = 0: no creases)."""
    keep = s > 0
    edges = mesh.crease_edges if keep else mesh.crease_edges[:0]
    return dataclasses.replace(mesh, crease_edges=edges,
                               crease_sharpness=np.full(len(edges), s, np.float32))


# --------------------------------------------------------------------------------------- figures

def figure1(studio: Studio) -> np.ndarray:
    """A cube with two sharp edges with s = 0, 1, 2, 3 after 3 subdivision steps, beside its control mesh."""
    cube = load("cube_creases.obj")
    view = View(35.0, 28.0, light=(0.1, 0.65, 0.75))
    opts = Options.create(level=3)
    meshes = {s: with_sharpness(cube, float(s)) for s in (0, 1, 2, 3)}
    for s, mesh in meshes.items():
        studio.plan(mesh, opts, f"s = {s}")
    # the refined panels frame the largest of the four surfaces, so that they compare in size
    largest = studio.frame(meshes[3], "s = 3").limit_positions
    cells = [Cell(studio.control(cube, view), "control mesh")]
    for s, mesh in meshes.items():
        cells.append(Cell(studio.panel(mesh, studio.plan(mesh, opts, f"s = {s}"), opts, view, points=largest),
                          f"s = {s}"))
    return compose([cells], "Figure 1: a cube with two sharp edges (green: s = 2 in the control mesh) "
                   "of sharpness s, level 3", scale=studio.scale)


FIGURE2_REGION = ((0.0, -0.2, 0.75), 0.3)      # the nose and the cheeks beside it


def figure2(studio: Studio) -> np.ndarray:
    """Suzanne with semi-sharp creases (s = 2): without subdivision shading (N_L) and with it (variant B)."""
    mesh = load("suzanne_creases.obj")
    opts = Options.create(level=3, variant="B", isophote_frequency=10.0)
    plan = studio.plan(mesh, opts, "B")
    light = (-0.4, 0.5, 1.0)
    whole = View(-30.0, 10.0, light=light)
    inset = View(-30.0, 10.0, region=FIGURE2_REGION, light=light)
    n_l, n_b = opts.with_(normals="limit"), opts.with_(normals="blended")
    rows = [
        [Cell(studio.control(mesh, whole), "control mesh"),
         Cell(studio.panel(mesh, plan, n_l, whole), "N_L: no subdivision shading"),
         Cell(studio.panel(mesh, plan, n_b, whole), "N_B: variant B")],
        [Cell(studio.control(mesh, inset), "control mesh, inset"),
         Cell(studio.panel(mesh, plan, n_l, inset), "N_L, inset"),
         Cell(studio.panel(mesh, plan, n_b, inset), "N_B, inset")],
        [Cell(studio.panel(mesh, plan, opts.with_(mode="weights"), inset), "blend weight b, inset"),
         Cell(studio.panel(mesh, plan, n_l.with_(mode="isophotes"), inset), "N_L isophotes, inset"),
         Cell(studio.panel(mesh, plan, n_b.with_(mode="isophotes"), inset), "N_B isophotes, inset")],
    ]
    return compose(rows, "Figure 2: Suzanne with semi-sharp creases (s = 2, green), level 3",
                   footer=colour_bar(studio.size[0], studio.scale), scale=studio.scale)


def _variant_rows(studio: Studio, mesh: Mesh, rows, control_view: View, view: View, level: int,
                  weights_level: int, frequency: float, highlight=None):
    """The control mesh (spanning the rows), then shading, isophotes and blend weights for each
    (label, options) row.  ``highlight``: a world point where the light puts the highlight (the
    first row's surface decides, the same light serves every row)."""
    grid = []
    for r, (label, kw) in enumerate(rows):
        opts = Options.create(level=level, weights_level=weights_level, isophote_frequency=frequency, **kw)
        plan = studio.plan(mesh, opts, label)
        if highlight is not None and r == 0:
            view = highlight_at(studio, mesh, label, view, highlight)
        row = [Cell(studio.control(mesh, control_view), "control mesh", rows=len(rows)) if r == 0 else None]
        row.append(Cell(studio.panel(mesh, plan, opts.with_(mode="shaded"), view), "shading"))
        row.append(Cell(studio.panel(mesh, plan, opts.with_(mode="isophotes"), view), "isophotes"))
        row.append(Cell(studio.panel(mesh, plan, opts.with_(mode="weights"), view), "blend weight b"))
        grid.append(row)
    return grid


VARIANTS = [("variant A", dict(variant="A")), ("variant B", dict(variant="B"))]
FIGURE3_REGION = ((0.0, 0.1, 0.45), 1.25)     # the dome between the pads and the pads' inner corners


def figure3(studio: Studio) -> np.ndarray:
    """Three flat pads bounded by sharp edges: variant A (top) and B (bottom), weights from level 3."""
    mesh = load("tripod_creases.obj")
    light = (-0.35, 0.25, 1.0)
    grid = _variant_rows(studio, mesh, VARIANTS, View(-10.0, 25.0, light=light),
                         View(-10.0, 25.0, region=FIGURE3_REGION, light=light), 4, 3, 14.0)
    return compose(grid, "Figure 3: flat pads bounded by sharp edges (red); weights from level 3, level 4",
                   row_labels=[r for r, _ in VARIANTS], row_labels_at=1,
                   footer=colour_bar(studio.size[0], studio.scale), scale=studio.scale)


FIGURE4_REGION = ((0.2, 1.35, 0.45), 0.95)     # the sharp loop and the surface around it
FIGURE4_HIGHLIGHT = (0.75, 1.42, 0.1)          # just outside the loop, beside its right corner


def figure4(studio: Studio) -> np.ndarray:
    """An icosahedron with a loop of 3 sharp edges: variant A (top) and B (bottom), weights from level 3."""
    mesh = load("icosahedron_creases.obj")
    grid = _variant_rows(studio, mesh, VARIANTS, View(36.0, 62.0, light=(0.0, 0.3, 1.0)),
                         View(36.0, 62.0, region=FIGURE4_REGION), 4, 3, 10.0, highlight=FIGURE4_HIGHLIGHT)
    return compose(grid, "Figure 4: an icosahedron with 3 sharp edges (red); weights from level 3, level 4",
                   row_labels=[r for r, _ in VARIANTS], row_labels_at=1,
                   footer=colour_bar(studio.size[0], studio.scale), scale=studio.scale)


DARTS = [("darts smooth", dict(darts="smooth")), ("darts sharp", dict(darts="sharp"))]
FIGURE5_REGION = ((0.05, 0.6, 0.6), 0.75)    # the crease from the corner (1, 1, 1) to the dart (-1, 1, 1)


def figure5(studio: Studio) -> np.ndarray:
    """The cube with two sharp edges: darts treated as smooth (top) or as sharp (bottom)."""
    mesh = load("cube_creases.obj")
    light = (-0.3, 0.5, 1.0)
    grid = _variant_rows(studio, mesh, DARTS, View(-10.0, 30.0, light=(0.25, 0.55, 1.0)),
                         View(-10.0, 30.0, region=FIGURE5_REGION, light=light), 3, 1, 16.0)
    return compose(grid, "Figure 5: the cube of Figure 1 (s = 2), darts smooth (top) or sharp (bottom), "
                   "variant B, level 3", row_labels=[r for r, _ in DARTS], row_labels_at=1,
                   footer=colour_bar(studio.size[0], studio.scale), scale=studio.scale)


FIGURES = {1: figure1, 2: figure2, 3: figure3, 4: figure4, 5: figure5}
