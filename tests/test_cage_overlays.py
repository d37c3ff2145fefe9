"""What is drawn over the surface (viewer/gpu/render.py): the cage, the highlights and the wireframe.

The cage and the highlights are depth-tested against the surface as picking (viewer/app/picking.py)
judges visibility: a point of an element counts as visible where it lies behind the surface by at
most VISIBLE_BEHIND times the element's size; visible parts are drawn at full strength, hidden
parts dimmed, with x-ray all at full strength.  The tests compare, point by point along every cage
edge, what the picture shows with what picking's rule says, on a model with concave parts (the
bishop, whose control points partly lie behind its surface).  The level-L wireframe is drawn only
where the surface does not cover it, and nothing drawn over the surface changes its depth buffer
(picking reads it back).  The selection colours are off the cage's sharpness ramp.
"""

from __future__ import annotations

import colorsys
from pathlib import Path

import moderngl
import numpy as np
import pytest

from viewer.app.picking import VISIBLE_BEHIND, View, _interpolated_depth
from viewer.gpu.camera import framing_camera
from viewer.gpu.render import CAGE_VISIBLE_BEHIND, HIDDEN_STRENGTH, Renderer, face_edges
from viewer.mesh.io import read_mesh
from viewer.options import Options
from viewer.shading.build import build_plan
from viewer.subdiv.cage import control_cage

SHAPES = Path(__file__).resolve().parent / "data" / "opensubdiv-shapes"
SIZE = (480, 360)
BACKGROUND = (0.92, 0.93, 0.95)


class Picture:
    """A single-sampled framebuffer (colour and depth) that a renderer is drawn into and read back."""

    def __init__(self, ctx, size=SIZE):
        self.ctx, self.size = ctx, size
        self.color = ctx.renderbuffer(size, 4)
        self.depth = ctx.depth_renderbuffer(size)
        self.fbo = ctx.framebuffer([self.color], self.depth)

    def draw(self, renderer: Renderer, camera, options: Options, xray: bool = False):
        """(rgb (h, w, 3) int, depth (h, w) float32 in [0, 1]), first row at the bottom (GL's)."""
        previous = self.ctx.fbo
        try:
            self.fbo.use()
            self.fbo.clear(*BACKGROUND, 1.0, depth=1.0)
            renderer.draw(self.fbo, camera, options, xray=xray)
            w, h = self.size
            rgb = np.frombuffer(self.fbo.read(components=3, alignment=1), np.uint8).reshape(h, w, 3).astype(int)
            depth = np.frombuffer(self.fbo.read(attachment=-1, dtype="f4", components=1, alignment=1),
                                  np.float32).reshape(h, w)
            return rgb, depth.copy()
        finally:
            (previous if previous is not None else self.ctx.detect_framebuffer(0)).use()

    def release(self):
        for obj in (self.fbo, self.color, self.depth):
            obj.release()


@pytest.fixture(scope="module")
def bishop(ctx):
    mesh = read_mesh(SHAPES / "catmark_bishop.obj")
    options = Options(level=2)
    renderer = Renderer(ctx, build_plan(mesh, options), options)
    renderer.update(mesh.positions)
    cage = control_cage(mesh)
    renderer.set_cage(cage.edges, cage.sharpness)
    picture = Picture(ctx)
    yield mesh, cage, renderer, picture
    picture.release()
    renderer.release()


def segment_distances(points, a, b):
    """(n, m): distance of each point to each segment a[j]-b[j] (2-D)."""
    d = b - a
    length2 = np.maximum((d * d).sum(1), 1e-12)
    t = np.clip(((points[:, None, :] - a[None]) * d[None]).sum(2) / length2[None], 0.0, 1.0)
    nearest = a[None] + t[..., None] * d[None]
    return np.linalg.norm(points[:, None, :] - nearest, axis=2)


def samples_on(edges, P, view, depth_buffer, slack, radius, on_surface=False):
    """Points along every edge (t = 0.2 .. 0.8) where picking's rule is clear-cut: (pixels (n, 2)
    as (column, GL row), expected visible (n,) bool).  Left out: points near the threshold, near a
    silhouette (the surface depth jumps around them), off the picture, or within 4 pixels of
    another edge's projection.  ``on_surface`` (edges of the surface itself): visible where the
    surface there is the edge's own (within 0.5% of the size), hidden where it is far in front."""
    xy, depth, front = view.project(P)
    h = depth_buffer.shape[0]
    surface = view.depth_from_buffer(depth_buffer)
    pixels, expected = [], []
    a_all, b_all = xy[edges[:, 0]], xy[edges[:, 1]]
    for e, (i, j) in enumerate(edges):
        if not (front[i] and front[j]):
            continue
        for t in (0.2, 0.35, 0.5, 0.65, 0.8):
            p = xy[i] + t * (xy[j] - xy[i])
            col, row = int(np.floor(p[0])), int(np.floor(p[1]))
            if not (2 <= col < SIZE[0] - 2 and 2 <= row < SIZE[1] - 2):
                continue
            grow = h - 1 - row
            block = surface[grow - 2:grow + 3, col - 2:col + 3]
            at = _interpolated_depth(depth[i], depth[j], t, view.perspective)
            if not np.isfinite(block).all():
                if np.isfinite(block).any():
                    continue                                  # a silhouette
                visible = True
            else:
                if np.ptp(block) > 0.02 * radius:
                    continue
                margin = block.mean() + slack[e] - at
                if on_surface:
                    if abs(margin) < 0.005 * radius:
                        visible = True
                    elif margin < -0.05 * radius:
                        visible = False
                    else:
                        continue
                elif abs(margin) < 0.02 * radius:
                    continue
                else:
                    visible = margin > 0
            near = segment_distances(p[None], a_all, b_all)[0]
            near[e] = np.inf
            if near.min() < 4.0:
                continue
            pixels.append((col, grow))
            expected.append(visible)
    return np.array(pixels), np.array(expected)


def observed_strength(plain, drawn, xray, pixels):
    """Per pixel (column, GL row): the colour change the element made there, as a fraction of the
    change the x-ray picture (full strength) made, at the pixel of the 3 x 3 neighbourhood where
    x-ray changed most; NaN where x-ray changed little (a grey edge over a dark surface)."""
    out = []
    for col, row in pixels:
        sl = np.s_[row - 1:row + 2, col - 1:col + 2]
        full = np.abs(xray[sl] - plain[sl]).max(axis=2)
        k = np.unravel_index(np.argmax(full), full.shape)
        if full[k] < 40:
            out.append(np.nan)
            continue
        here = np.abs(drawn[sl] - plain[sl]).max(axis=2)[k]
        out.append(here / full[k])
    return np.array(out)


def test_the_cage_constant_is_pickings():
    assert CAGE_VISIBLE_BEHIND == VISIBLE_BEHIND


@pytest.mark.parametrize("view", [(30.0, 20.0), (-120.0, -15.0)])
def test_the_cage_is_dimmed_where_picking_calls_it_hidden_and_x_ray_shows_it(bishop, view):
    mesh, cage, renderer, picture = bishop
    options = renderer.options
    camera = framing_camera(renderer.framing_points(), *view, SIZE[0] / SIZE[1])
    renderer.set_cage(None)
    plain, surface_depth = picture.draw(renderer, camera, options)
    renderer.set_cage(cage.edges, cage.sharpness)
    drawn, depth_after = picture.draw(renderer, camera, options)
    xray, _ = picture.draw(renderer, camera, options, xray=True)
    # the cage writes no depth: the buffer holds the surface alone, as picking assumes
    np.testing.assert_array_equal(depth_after, surface_depth)

    view_ = View(camera.view, camera.projection, (0.0, 0.0, float(SIZE[0]), float(SIZE[1])))
    P = mesh.positions
    slack = VISIBLE_BEHIND * np.linalg.norm(P[cage.edges[:, 0]] - P[cage.edges[:, 1]], axis=1)
    radius = float(np.ptp(P, axis=0).max())
    pixels, expected = samples_on(cage.edges, P, view_, surface_depth, slack, radius)
    strength = observed_strength(plain, drawn, xray, pixels)
    ok = np.isfinite(strength)
    expected, strength = expected[ok], strength[ok]
    assert expected.sum() >= 50 and (~expected).sum() >= 50, (expected.sum(), (~expected).sum())
    shown_full = strength > 0.6
    agree = (shown_full == expected).mean()
    assert agree >= 0.98, agree
    # hidden parts: dimmed, not gone; visible parts: exactly as x-ray draws them
    assert np.median(strength[~expected]) == pytest.approx(HIDDEN_STRENGTH, abs=0.08)
    assert np.median(strength[expected]) == pytest.approx(1.0, abs=0.02)


def test_highlights_follow_the_same_rule_with_their_slack(bishop):
    mesh, cage, renderer, picture = bishop
    options = renderer.options
    camera = framing_camera(renderer.framing_points(), 30.0, 20.0, SIZE[0] / SIZE[1])
    renderer.set_cage(None)
    plain, surface_depth = picture.draw(renderer, camera, options)
    P = mesh.positions
    slack = VISIBLE_BEHIND * np.linalg.norm(P[cage.edges[:, 0]] - P[cage.edges[:, 1]], axis=1)
    try:
        renderer.set_highlights([("segments", cage.edges, (0.0, 0.78, 1.0, 1.0), 3.0, slack)])
        drawn, depth_after = picture.draw(renderer, camera, options)
        xray, _ = picture.draw(renderer, camera, options, xray=True)
    finally:
        renderer.set_highlights([])
        renderer.set_cage(cage.edges, cage.sharpness)
    np.testing.assert_array_equal(depth_after, surface_depth)
    view_ = View(camera.view, camera.projection, (0.0, 0.0, float(SIZE[0]), float(SIZE[1])))
    radius = float(np.ptp(P, axis=0).max())
    pixels, expected = samples_on(cage.edges, P, view_, surface_depth, slack, radius)
    strength = observed_strength(plain, drawn, xray, pixels)
    ok = np.isfinite(strength)
    expected, strength = expected[ok], strength[ok]
    assert expected.sum() >= 50 and (~expected).sum() >= 50
    assert ((strength > 0.6) == expected).mean() >= 0.98
    # without the slack (0) more of the cage counts as hidden: the slack is what is used
    renderer.set_highlights([("segments", cage.edges, (0.0, 0.78, 1.0, 1.0), 3.0)])
    try:
        strict, _ = picture.draw(renderer, camera, options)
    finally:
        renderer.set_highlights([])
    assert (np.abs(strict - plain).max(axis=2) > 100).sum() < (np.abs(drawn - plain).max(axis=2) > 100).sum()


def test_the_wireframe_shows_the_level_l_edges_in_front_only(ctx):
    mesh = read_mesh(Path(__file__).resolve().parents[1] / "assets" / "cube_creases.obj")
    options = Options(level=2, positions="level")
    with Renderer(ctx, build_plan(mesh, options), options) as renderer:
        renderer.update(mesh.positions)
        picture = Picture(ctx)
        try:
            camera = framing_camera(renderer.framing_points(), 30.0, 20.0, SIZE[0] / SIZE[1])
            plain, surface_depth = picture.draw(renderer, camera, options)
            wired, wired_depth = picture.draw(renderer, camera, options.with_(wireframe=True))
        finally:
            picture.release()
        edges = face_edges(renderer.plan.faces)
        assert len(edges) == 2 * len(renderer.plan.faces.offsets) - 2        # a closed quad mesh: E = 2 F
        from viewer.gpu.tables import read_floats
        p = renderer.pipeline
        points = read_floats(p.positions, p.level_counts[-1], 3) + p.origin
    # the surface was drawn with a polygon offset under the lines; its own depth is back after them
    np.testing.assert_array_equal(wired_depth, surface_depth)
    view_ = View(camera.view, camera.projection, (0.0, 0.0, float(SIZE[0]), float(SIZE[1])))
    radius = float(np.ptp(points, axis=0).max())
    pixels, expected = samples_on(edges, points, view_, surface_depth, np.zeros(len(edges)), radius, on_surface=True)
    assert expected.sum() >= 50 and (~expected).sum() >= 50
    change = np.array([np.abs(wired[r - 1:r + 2, c - 1:c + 2] - plain[r - 1:r + 2, c - 1:c + 2]).max()
                       for c, r in pixels])
    assert (change[expected] > 5).mean() > 0.97         # thin, dim lines where the edge is in front
    assert np.median(change[expected]) > 20             # (dark lines: faint on the dark side)
    assert (change[expected] < 90).all()                # dim: not a black line
    assert (change[~expected] == 0).all()               # nothing where the surface covers it


def test_wireframe_is_a_picture_option_of_render(tmp_path):
    from viewer.api import render_to_png
    mesh = read_mesh(SHAPES / "catmark_cube_creases1.obj")
    a = render_to_png(mesh, Options(level=2), str(tmp_path / "a.png"), (160, 120))
    b = render_to_png(mesh, Options(level=2, wireframe=True), str(tmp_path / "b.png"), (160, 120))
    assert Options(wireframe=True).changes(Options()) == {"picture"}
    changed = np.abs(a.astype(int) - b.astype(int)).max(axis=2) > 8
    assert 0.02 < changed.mean() < 0.5


def ramp(s: float) -> np.ndarray:
    """cage.frag's colour of an edge of sharpness s."""
    if s <= 0:
        return np.array([0.22, 0.22, 0.22])
    t = min(max(s / 10.0, 0.0), 1.0)
    green, yellow, red = np.array([0.05, 0.70, 0.15]), np.array([0.95, 0.80, 0.05]), np.array([0.90, 0.05, 0.05])
    return green + (yellow - green) * t * 2 if t < 0.5 else yellow + (red - yellow) * (t * 2 - 1)


def test_the_selection_colours_are_off_the_sharpness_ramp():
    from viewer.app import scene
    ramp_colours = np.array([ramp(s) for s in np.linspace(0.0, 10.0, 1001)])
    ramp_hues = np.array([colorsys.rgb_to_hsv(*c)[0] for c in ramp_colours[1:]])      # 0 (red) to 1/3 (green)
    for colour in (scene.SELECTED, scene.HOVERED, scene.FACE_SELECTED, scene.FACE_HOVERED):
        rgb = np.asarray(colour[:3])
        assert np.linalg.norm(ramp_colours - rgb, axis=1).min() > 0.5, colour
        hue = colorsys.rgb_to_hsv(*rgb)[0]
        gap = np.abs(ramp_hues - hue)
        assert np.minimum(gap, 1 - gap).min() > 0.15, colour                        # > 54 degrees of hue
    assert np.linalg.norm(np.subtract(scene.SELECTED[:3], scene.HOVERED[:3])) > 0.5   # and not each other
