"""Images of the paper's claims about blend weights at sharp vertices and darts (Figures 3-5).

(a) Variant A vs B (paper §3.1, Figure 4): the bundled icosahedron with a loop of three infinitely
    sharp edges, level 3, weights from level 3, in the shaded, isophote and blend-weight modes.  The
    images differ, every differing pixel lies near the sharp edges, the rest is identical, and in the
    weights map B is blue (b = 0) at the sharp vertices where A is green-yellow/red.
(b) Darts smooth vs sharp (paper §3.2, Figure 5): a cube with the semi-sharp chain (4,5), (5,6), (6,7)
    (sharpness 4, level 3: still 1 there), so 4 and 7 are darts (and EVs); weights from level 3 as
    well (the paper does not say for Figure 5; W = L keeps the change local: at W = 1 a dart's weight
    reaches over most of the cube); the images differ only near the darts.
(c) A reference PNG per image (tests/data/render-reference/, test_render.py's tolerances, diff
    artefacts and SEMISHARP_REGEN_REFERENCES=1).

"Near" is measured on the level-L mesh and mapped to pixels: every covered pixel gets the level-L
vertex whose projection (same camera as the renderer: viewer.gpu.camera.framing_camera on the limit
positions) is closest among the vertices facing the camera (both shapes are convex), and a pixel is
near when that vertex is at most NEAR_HOPS edges from a feature vertex (a sharp-edge vertex, a dart).
The features are the vertices whose control weights differ: with W = L those are the feature
vertices and, since under variant B (and for sharp darts) a sharp extraordinary vertex is no seed,
the vertices of their faces (checked below).  NEAR_HOPS follows from the tables: the limit stencil
spreads a change over the one-ring faces (2 edges, to the diagonal vertices; checked), and a pixel
lies in a face with such a corner (2 more edges).  World distances
would not do: the limit of a corner of the sharp loop moves far inward (2/3 v + 1/6 (both crease
neighbours)), so the faces there are long and thin.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest

from helpers.meshes import cube
from helpers.render import check_reference, non_background
from viewer.options import Options

HERE = Path(__file__).parent
ICOSAHEDRON = HERE.parent / "assets" / "icosahedron_creases.obj"
SIZE = (200, 150)
PICTURE_MODES = ("shaded", "isophotes", "weights")
PIXEL_DIFF = 8           # a pixel "differs" when some channel differs by more than this
NEAR_FRACTION = 0.9      # at least this share of the differing pixels is near a feature (measured: 1.0)
NEAR_HOPS = 4            # see the module docstring
RING_HOPS = 2            # a feature's one-ring (the vertices of its faces) at level W = L, in edges
SPREAD_HOPS = 2          # how far (in level-L edges) the limit stencil takes a weight change

ICO_VIEW = (20.0, 60.0)  # the sharp loop faces the camera, as in Figure 4
ICO_OPTIONS = dict(level=3, weights_level=3)
ICO_LOOP = [(4, 9), (4, 10), (9, 10)]

DART_VIEW = (-40.0, 15.0)  # looking at the +z face from the side of the darts (x = -1)
DART_CHAIN = {(4, 5): 4.0, (5, 6): 4.0, (6, 7): 4.0}
DART_OPTIONS = dict(level=3, weights_level=3)
DARTS = (4, 7)


# --------------------------------------------------------------------------- scenes

@functools.lru_cache(maxsize=None)
def bundled_icosahedron():
    from viewer.mesh.obj import read_obj

    return read_obj(ICOSAHEDRON)


@functools.lru_cache(maxsize=None)
def dart_cube():
    return cube(DART_CHAIN)


@functools.lru_cache(maxsize=None)
def plan_and_frame(scene: str, key: tuple):
    """(mesh, plan, numpy frame) of a scene for the options in ``key`` (mode-free: plans do not depend on it)."""
    from viewer.shading.build import build_plan
    from viewer.shading.evaluate import evaluate

    mesh = bundled_icosahedron() if scene == "icosahedron" else dart_cube()
    plan = build_plan(mesh, Options.create(**dict(key)))
    return mesh, plan, evaluate(plan, mesh.positions)


def options_key(scene: str, which: str) -> tuple:
    if scene == "icosahedron":
        return tuple(sorted(dict(ICO_OPTIONS, variant=which).items()))
    return tuple(sorted(dict(DART_OPTIONS, darts=which).items()))


@functools.lru_cache(maxsize=None)
def image(scene: str, which: str, mode: str) -> np.ndarray:
    from viewer.gpu.context import shared_headless_context
    from viewer.gpu.headless import render_image

    key = options_key(scene, which)
    mesh, plan, _ = plan_and_frame(scene, key)
    view = ICO_VIEW if scene == "icosahedron" else DART_VIEW
    out = render_image(mesh.positions, plan, Options.create(**dict(key), mode=mode), size=SIZE, view=view,
                       ctx=shared_headless_context())
    out.setflags(write=False)
    return out


# --------------------------------------------------------------------------- geometry in pixels

def project(points: np.ndarray, camera, size=SIZE) -> np.ndarray:
    """(n, 2) continuous pixel coordinates (x right, y down; pixel (i, j) has its centre at (j + .5, i + .5))."""
    w, h = size
    clip = np.c_[points, np.ones(len(points))] @ (camera.projection @ camera.view).T
    ndc = clip[:, :3] / clip[:, 3:]
    return np.c_[(ndc[:, 0] + 1) / 2 * w, (1 - ndc[:, 1]) / 2 * h]


def level_edges(faces) -> np.ndarray:
    off, idx = np.asarray(faces.offsets), np.asarray(faces.indices)
    sizes = np.diff(off)
    starts, ends = np.repeat(off[:-1], sizes), np.repeat(off[1:], sizes)
    ar = np.arange(len(idx))
    nxt = np.where(ar + 1 == ends, starts, ar + 1)
    return np.unique(np.sort(np.stack([idx, idx[nxt]], 1), 1), axis=0)


def hops_from(plan, features) -> np.ndarray:
    """(n,) number of level-L edges from each level-L vertex to the nearest of ``features``."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    e = level_edges(plan.level_faces)
    n = plan.limit_position.num_rows
    graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()
    return dijkstra(graph, directed=False, unweighted=True, indices=np.asarray(features)).min(axis=0)


def pixel_hops(scene: str, which: str, features, view) -> np.ndarray:
    """(h, w) per covered pixel: hops from the level-L vertex it shows (the nearest front-facing projected
    one) to the nearest feature vertex; inf off the surface."""
    from scipy.spatial import cKDTree
    from viewer.gpu.camera import framing_camera

    _, plan, frame = plan_and_frame(scene, options_key(scene, which))
    p = frame.limit_positions
    camera = framing_camera(p, view[0], view[1], SIZE[0] / SIZE[1])
    facing = np.sum(frame.limit_normals[:len(p)] * (camera.eye - p), axis=1) > 0
    jj, ii = np.meshgrid(np.arange(SIZE[0]) + 0.5, np.arange(SIZE[1]) + 0.5)
    _, nearest = cKDTree(project(p[facing], camera)).query(np.c_[jj.ravel(), ii.ravel()])
    hops = hops_from(plan, features)[facing][nearest].reshape(SIZE[1], SIZE[0])
    return np.where(non_background(image(scene, which, "shaded")), hops, np.inf)


def locality(a: np.ndarray, b: np.ndarray, hops: np.ndarray) -> dict:
    """Where two images differ, in hops from the features.  Near: <= NEAR_HOPS; far: > NEAR_HOPS + 2
    (two edges of slack for the nearest-vertex lookup at the boundaries of the long, thin faces
    beside the loop's corners)."""
    diff = np.abs(a.astype(int) - b.astype(int)).max(axis=2)
    differs = diff > PIXEL_DIFF
    near = hops <= NEAR_HOPS
    far = (hops > NEAR_HOPS + 2) & np.isfinite(hops)
    return dict(changed=int((diff > 2).sum()), differing=int(differs.sum()), max_diff=int(diff.max()),
                mean_diff=float(diff.mean()),
                near_fraction=float(near[differs].mean()) if differs.any() else float("nan"),
                max_hops_changed=float(hops[diff > 0].max()) if (diff > 0).any() else 0.0,
                max_diff_far=int(diff[far].max()) if far.any() else 0,
                far_fraction=float(far.sum() / np.isfinite(hops).sum()))


def check_locality(label: str, a: np.ndarray, b: np.ndarray, hops: np.ndarray, min_far: float) -> dict:
    stats = locality(a, b, hops)
    print(f"\n  {label}: " + ", ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}" for k, v in stats.items()))
    assert stats["changed"] >= 20 and stats["max_diff"] >= 6, stats  # the pictures do differ
    assert stats["near_fraction"] >= NEAR_FRACTION, stats
    assert stats["max_diff_far"] <= 1, stats                         # far from the features: the same picture
    assert stats["far_fraction"] >= min_far, stats                   # and "far" is a good part of the surface
    return stats


def weight_change_spread(scene: str, ab: tuple, features) -> np.ndarray:
    """Hops from ``features`` of every level-L vertex whose limit blend weight differs between the two options."""
    _, plan, f0 = plan_and_frame(scene, options_key(scene, ab[0]))
    _, _, f1 = plan_and_frame(scene, options_key(scene, ab[1]))
    changed = np.flatnonzero(np.abs(f0.blend_weights - f1.blend_weights) > 1e-12)
    return hops_from(plan, features)[changed]


# --------------------------------------------------------------------------- (a) variants A and B

def icosahedron_sharp_vertices() -> np.ndarray:
    _, plan, _ = plan_and_frame("icosahedron", options_key("icosahedron", "B"))
    return np.flatnonzero(plan.vertex_sectors > 0)


def test_icosahedron_has_a_loop_of_three_sharp_edges():
    mesh = bundled_icosahedron()
    got = sorted(tuple(sorted(map(int, e))) for e, s in zip(np.reshape(mesh.crease_edges, (-1, 2)),
                                                            mesh.crease_sharpness) if s >= 10)
    assert got == ICO_LOOP
    # a loop: every loop vertex is on two of the edges (a crease vertex with 2 sectors at every level)
    _, plan, _ = plan_and_frame("icosahedron", options_key("icosahedron", "B"))
    sharp = icosahedron_sharp_vertices()
    assert set(sharp) >= {4, 9, 10} and (plan.vertex_sectors[sharp] == 2).all()
    assert len(sharp) == 3 * 8  # level 3: each edge split into 8, 3 * 8 vertices on the closed loop


def one_ring(faces, seeds) -> np.ndarray:
    """The vertices of the faces (CSR ``faces``) that have a vertex in ``seeds``, seeds included."""
    idx = np.asarray(faces.indices)
    face = np.repeat(np.arange(len(faces.offsets) - 1), np.diff(faces.offsets))
    touched = np.unique(face[np.isin(idx, seeds)])
    return np.union1d(np.unique(idx[np.isin(face, touched)]), seeds)


def test_variants_differ_only_at_the_sharp_extraordinary_vertices():
    """Control weights at W = 3 differ exactly at the one-ring of the loop's three valence-5 (EV)
    vertices: variant A weights them like any vertex (1, and 1 at the vertices of their faces),
    variant B makes them no seeds (0 there, as the paper authors' tool does); the limit stencil
    takes that at most SPREAD_HOPS edges from that one-ring."""
    _, a, _ = plan_and_frame("icosahedron", options_key("icosahedron", "A"))
    _, b, _ = plan_and_frame("icosahedron", options_key("icosahedron", "B"))
    differ = np.flatnonzero(a.control_blend_weights != b.control_blend_weights)
    sharp = icosahedron_sharp_vertices()
    ring = one_ring(a.level_faces, [4, 9, 10])
    assert np.array_equal(differ, ring)
    assert (a.control_blend_weights[differ] == 1).all() and (b.control_blend_weights[differ] == 0).all()
    assert (b.control_blend_weights[sharp] == 0).all()
    spread = weight_change_spread("icosahedron", ("A", "B"), [4, 9, 10])
    assert len(spread) and spread.max() <= RING_HOPS + SPREAD_HOPS + 1


@pytest.mark.parametrize("mode", PICTURE_MODES)
def test_variants_differ_near_the_sharp_edges(ctx, mode):
    a, b = image("icosahedron", "A", mode), image("icosahedron", "B", mode)
    # near the sharp edges (the loop and its corners' one-rings fill much of this view: "far" is the rest, about a sixteenth) ...
    hops = pixel_hops("icosahedron", "A", icosahedron_sharp_vertices(), ICO_VIEW)
    check_locality(f"icosahedron A vs B, {mode}, from the sharp edges", a, b, hops, min_far=0.05)
    # ... and, more precisely, near the loop's three corners, the sharp EVs where the weights differ
    hops = pixel_hops("icosahedron", "A", [4, 9, 10], ICO_VIEW)
    check_locality(f"icosahedron A vs B, {mode}, from the loop corners", a, b, hops, min_far=0.1)


def test_weights_map_blue_at_sharp_vertices_in_variant_b(ctx):
    """Weights mode at the loop's corners (4, 9, 10): B shows b = 0 (blue), A b = 1 (red): variant A
    weights the sharp EVs and their one-rings like any EV, so the limit weight there is 1."""
    from viewer.gpu.camera import framing_camera

    _, _, frame_a = plan_and_frame("icosahedron", options_key("icosahedron", "A"))
    _, _, frame_b = plan_and_frame("icosahedron", options_key("icosahedron", "B"))
    corners = [4, 9, 10]
    sharp = icosahedron_sharp_vertices()
    assert np.allclose(frame_b.blend_weights[sharp], 0)
    assert np.allclose(frame_a.blend_weights[corners], 1.0)
    camera = framing_camera(frame_a.limit_positions, *ICO_VIEW, SIZE[0] / SIZE[1])
    a = image("icosahedron", "A", "weights").astype(int)
    b = image("icosahedron", "B", "weights").astype(int)
    for (x, y), v in zip(np.floor(project(frame_a.limit_positions[corners], camera)).astype(int), corners):
        pa = a[y - 1:y + 2, x - 1:x + 2].reshape(-1, 3).mean(0)
        pb = b[y - 1:y + 2, x - 1:x + 2].reshape(-1, 3).mean(0)
        print(f"\n  weights map at vertex {v} (pixel {x},{y}, 3x3 mean): A {pa.round()}  B {pb.round()}")
        assert pb[2] > pb[0] + 100, (v, pb)                 # blue: b = 0
        assert pa[0] > pa[2] + 100 and pa[0] > pa[1] + 100, (v, pa)  # red: b = 1
    # on every sharp-edge vertex B is blue
    px = np.floor(project(frame_a.limit_positions[sharp], camera)).astype(int)
    colours = b[px[:, 1], px[:, 0]]
    assert (colours[:, 2] > colours[:, 0] + 60).all(), colours


# --------------------------------------------------------------------------- (b) darts

def test_dart_cube_has_two_darts():
    _, plan, _ = plan_and_frame("darts", options_key("darts", "smooth"))
    assert plan.rules[list(DARTS)].tolist() == [1, 1]           # dart limit rule at level 3 (s = 1 left)
    assert plan.vertex_sectors[list(DARTS)].tolist() == [0, 0]         # one sector: not sharp vertices
    assert (plan.rules[[5, 6]] == 2).all() and (plan.vertex_sectors[[5, 6]] == 2).all()
    _, sharp, _ = plan_and_frame("darts", options_key("darts", "sharp"))
    # sharp darts are no seeds: their weights and those of the vertices of their faces change
    differ = np.flatnonzero(plan.control_blend_weights != sharp.control_blend_weights)
    assert set(DARTS) <= set(differ) and set(differ) <= set(one_ring(plan.level_faces, list(DARTS)))
    spread = weight_change_spread("darts", ("smooth", "sharp"), list(DARTS))
    assert len(spread) and spread.max() <= RING_HOPS + SPREAD_HOPS


@pytest.mark.parametrize("mode", PICTURE_MODES)
def test_darts_smooth_and_sharp_differ_only_near_the_darts(ctx, mode):
    a, b = image("darts", "smooth", mode), image("darts", "sharp", mode)
    _, plan, _ = plan_and_frame("darts", options_key("darts", "smooth"))
    hops = pixel_hops("darts", "smooth", one_ring(plan.level_faces, list(DARTS)), DART_VIEW)
    check_locality(f"darts smooth vs sharp, {mode}", a, b, hops, min_far=0.1)


def test_darts_weights_lower_when_sharp(ctx):
    _, _, smooth = plan_and_frame("darts", options_key("darts", "smooth"))
    _, _, sharp = plan_and_frame("darts", options_key("darts", "sharp"))
    d = list(DARTS)
    print(f"\n  limit b at the darts: smooth {smooth.blend_weights[d]}, sharp {sharp.blend_weights[d]}")
    assert (sharp.blend_weights[d] < smooth.blend_weights[d] - 0.2).all()
    assert np.allclose(smooth.blend_weights[[5, 6]], 0) and np.allclose(sharp.blend_weights[[5, 6]], 0)


# --------------------------------------------------------------------------- (c) reference images

REFERENCE_CASES = ([("icosahedron", v, m) for v in "AB" for m in PICTURE_MODES]
                   + [("darts", d, m) for d in ("smooth", "sharp") for m in PICTURE_MODES])


@pytest.mark.parametrize("scene,which,mode", REFERENCE_CASES,
                         ids=[f"{s}-{w}-{m}" for s, w, m in REFERENCE_CASES])
def test_reference(ctx, scene, which, mode):
    name = f"variants-{scene}-{which}-{mode}"  # e.g. variants-icosahedron-B-weights, variants-darts-sharp-shaded
    picture = image(scene, which, mode)
    assert 0.15 < non_background(picture).mean() < 0.9
    check_reference(name, np.array(picture))
