"""viewer/figures: `semisharp figures` writes the paper's five figures, deterministically, and what the
captions describe is there in the numbers behind them."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO
from viewer.figures import make_figures
from viewer.figures.compose import Cell, colour_bar, compose
from viewer.figures.font import GLYPHS, text_mask, text_size
from viewer.figures.paper import load
from viewer.gpu.png import read_png
from viewer.options import Options
from viewer.shading.build import build_plan, refine_options
from viewer.shading.evaluate import evaluate
from viewer.shading.quality import rings_around
from viewer.subdiv.hierarchy import build_hierarchy

SIZE = "160x120"
NAMES = [f"figure{n}.png" for n in range(1, 6)]


@pytest.fixture(scope="module")
def figures(tmp_path_factory, ctx):
    """The five figures, written once by the command line (in a subprocess, as a user runs it)."""
    out = tmp_path_factory.mktemp("figures")
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.run([sys.executable, "-m", "viewer", "figures", "-o", str(out), "--size", SIZE],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return out


def test_all_five_are_written_non_blank_and_different(figures):
    assert sorted(os.listdir(figures)) == NAMES
    images = [read_png(figures / n) for n in NAMES]
    for name, image in zip(NAMES, images):
        assert image.shape[0] > 120 and image.shape[1] > 160, name
        # most of a figure is paper and background, but a good part is drawn
        distinct = np.unique(image.reshape(-1, 3), axis=0).shape[0]
        assert distinct > 200, name
        assert image.std() > 20, name
    raw = [(figures / n).read_bytes() for n in NAMES]
    assert len(set(raw)) == 5


def test_the_same_bytes_every_time(figures, tmp_path, ctx):
    assert make_figures(tmp_path, size=(160, 120), quiet=True) == 0
    for name in NAMES:
        assert (tmp_path / name).read_bytes() == (figures / name).read_bytes(), name


def test_only_and_size(tmp_path, ctx):
    make_figures(tmp_path, only=5, size=(100, 80), quiet=True)
    assert os.listdir(tmp_path) == ["figure5.png"]
    small = read_png(tmp_path / "figure5.png")
    make_figures(tmp_path, only=5, size=(200, 160), quiet=True)
    assert read_png(tmp_path / "figure5.png").shape[1] > 1.6 * small.shape[1]


def _panels_differ(image_a, image_b):
    return np.abs(image_a.astype(int) - image_b.astype(int)).max() > 40


# ------------------------------------------------------------------------------ what the captions say

def _blend_weights(mesh, **kw):
    opts = Options.create(**kw)
    h = build_hierarchy(mesh, refine_options(opts.resolve_for(mesh)), opts.level)
    plan = build_plan(mesh, opts, h)
    return h, plan, evaluate(plan, mesh.positions)


@pytest.mark.parametrize("name,settings,a,b", [
    ("icosahedron_creases.obj", dict(level=4, weights_level=3), dict(variant="A"), dict(variant="B")),   # Figure 4
    ("tripod_creases.obj", dict(level=4, weights_level=3), dict(variant="A"), dict(variant="B")),        # Figure 3
])
def test_the_two_rows_differ_only_near_the_sharp_edges(name, settings, a, b):
    """The heat maps (and with them the shading) of the two rows differ, and only near the creases:
    within the reach of a level-W one-ring of the crease vertices (under B a sharp extraordinary
    vertex is no seed, so its one-ring's weights differ), of those vertices' own one-rings and of the
    limit stencil."""
    mesh = load(name)
    h, plan_a, frame_a = _blend_weights(mesh, **settings, **a)
    _, _, frame_b = _blend_weights(mesh, **settings, **b)
    differ = np.abs(frame_a.blend_weights - frame_b.blend_weights) > 1e-12
    L, W = plan_a.level, plan_a.weights_level
    crease_vertices = np.unique(mesh.crease_edges)
    # level-L vertices on the creases: the control crease vertices and everything the creases become
    on_crease = rings_around(h.levels[L], crease_vertices, 2 ** L) & (plan_a.vertex_sectors > 0)
    near = rings_around(h.levels[L], np.nonzero(on_crease)[0], 5 * 2 ** (L - W))
    assert differ.any()
    assert not (differ & ~near).any()
    assert differ.mean() < 0.5


def test_figure5_darts_change_the_weights_near_the_darts():
    """Figure 5: treating the darts as sharp takes the blend weight away around the darts."""
    mesh = load("cube_creases.obj")
    h, plan, smooth = _blend_weights(mesh, level=3, darts="smooth")
    _, _, sharp = _blend_weights(mesh, level=3, darts="sharp")
    darts = np.array([3, 6])                    # the far ends of the two creases
    assert (smooth.blend_weights[darts] - sharp.blend_weights[darts] > 0.3).all()
    drop = smooth.blend_weights - sharp.blend_weights
    assert (drop >= -1e-12).all()
    near = rings_around(h.levels[3], darts, 4)
    assert drop[near].mean() > 5 * drop[~near].mean()


def test_figure4_the_highlight_reaches_the_edge_with_b_only():
    """Figure 4: near the loop's right corner, N_B stays near N_L with B and departs from it with A."""
    from viewer.figures.paper import FIGURE4_HIGHLIGHT
    from viewer.shading.evaluate import blended_normals
    mesh = load("icosahedron_creases.obj")
    dev = {}
    for variant in "AB":
        _, plan, frame = _blend_weights(mesh, level=4, weights_level=3, variant=variant)
        near = np.linalg.norm(frame.limit_positions - np.asarray(FIGURE4_HIGHLIGHT), axis=1) < 0.5
        nb = blended_normals(frame, plan, 1.0)
        nl = frame.limit_normals[plan.corner_slot]
        angle = np.degrees(np.arccos(np.clip(np.sum(nb * nl, axis=1), -1, 1)))
        dev[variant] = angle[near[plan.faces.indices]].max()
    assert dev["A"] > 3 * dev["B"], dev


def test_figure1_shows_four_different_surfaces(figures):
    """Figure 1: the panels s = 0 .. 3 differ from one another (s = 0 and 1 least)."""
    f1 = read_png(figures / "figure1.png")
    h = f1.shape[0]
    # five panels side by side, 160 wide with 6-pixel gaps: each s panel (its surface fills it)
    middles = [f1[h // 6: 5 * h // 6, 6 + k * 166 + 10: 6 + k * 166 + 150] for k in range(1, 5)]
    assert _panels_differ(middles[1], middles[2]) and _panels_differ(middles[2], middles[3])
    assert _panels_differ(middles[0], middles[3])


# ------------------------------------------------------------------------------ font and layout

def test_font_covers_the_labels():
    for text in ("control mesh", "s = 2", "variant A", "isophotes", "blend weight b", "N_B, inset",
                 "darts sharp", "Figure 4: an icosahedron with 3 sharp edges (red); weights from level 3"):
        assert all(ch in GLYPHS for ch in text), text
        mask = text_mask(text, 2)
        assert mask.shape[::-1] == text_size(text, 2) and mask.any()


def test_compose_lays_out_labels_and_spans():
    red = np.zeros((20, 30, 3), np.uint8)
    red[..., 0] = 255
    image = compose([[Cell(red, "x", rows=2), Cell(red, "a")], [None, Cell(red, "b")]], "title",
                    row_labels=["one", "two"], row_labels_at=1, footer=colour_bar(60, 1))
    assert image.dtype == np.uint8 and image.shape[2] == 3
    assert (np.all(image == [255, 0, 0], axis=2)).sum() == 3 * 20 * 30
