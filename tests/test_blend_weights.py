"""Blend weights: methods, variants A/B at sharp vertices, dart handling (SPEC §5)."""

import numpy as np
import pytest

from helpers.meshes import cube, icosahedron, two_crease_cube
from viewer.options import Options
from viewer.shading.build import build_plan, refine_options
from viewer.shading.evaluate import evaluate
from viewer.shading.blend_weights import control_blend_weights, darts, extraordinary
from viewer.subdiv.hierarchy import build_hierarchy
from viewer.subdiv.sectors import compute_sectors

ICO_LOOP = icosahedron({(0, 1): 10.0, (1, 5): 10.0, (0, 5): 10.0})


def weights_level(mesh, W=1, **kw):
    opts = Options.create(level=max(W, 1), weights_level=W, **kw).resolve_for(mesh)
    h = build_hierarchy(mesh, refine_options(opts), max(W, 1))
    lvl = h.levels[W]
    return lvl, compute_sectors(lvl)


@pytest.mark.parametrize("mesh", [ICO_LOOP, two_crease_cube(10.0), cube({(0, 1): 3.0, (1, 2): 3.0, (2, 3): 3.0})])
@pytest.mark.parametrize("W", [0, 1, 2])
@pytest.mark.parametrize("method", ["one-ring", "ev", "ev-bilinear"])
def test_variants_at_sharp_vertices(mesh, W, method):
    lvl, sec = weights_level(mesh, W)
    ev = extraordinary(lvl)
    b = control_blend_weights(lvl, sec, method, "B", "smooth")
    assert (b[sec.sharp] == 0).all()
    a = control_blend_weights(lvl, sec, method, "A", "smooth")
    # variant A: sharp vertices like any vertex -- 1 at EVs (and, for one-ring, in their one-rings)
    like_any = ev.copy()
    if method == "one-ring":
        ev_face = np.bincount(lvl.corner_face, weights=ev[lvl.face_indices], minlength=lvl.num_faces) > 0
        like_any |= np.bincount(lvl.face_indices, weights=ev_face[lvl.corner_face], minlength=lvl.num_vertices) > 0
    assert np.array_equal(a[sec.sharp], like_any[sec.sharp].astype(float))
    assert (a[sec.sharp & ev] == 1).all() and (a[sec.sharp & ~like_any] == 0).all()
    # variant B: sharp vertices are no seeds, so away from them b is what the non-sharp EVs give
    seeds = ev & ~sec.sharp
    expect = seeds.copy()
    if method == "one-ring":
        seed_face = np.bincount(lvl.corner_face, weights=seeds[lvl.face_indices], minlength=lvl.num_faces) > 0
        expect |= np.bincount(lvl.face_indices, weights=seed_face[lvl.corner_face], minlength=lvl.num_vertices) > 0
    assert np.array_equal(b[~sec.sharp], expect[~sec.sharp].astype(float))
    assert sec.sharp.any()


def _only_in_sharp_ev_rings(lvl, sharp):
    """(V,) vertices that lie in the one-ring (the vertices of the incident faces) of a sharp
    extraordinary vertex, in no non-sharp EV's one-ring, and are no EV themselves."""
    ev = extraordinary(lvl)

    def ring_of(seeds):
        face = np.bincount(lvl.corner_face, weights=seeds[lvl.face_indices], minlength=lvl.num_faces) > 0
        return np.bincount(lvl.face_indices, weights=face[lvl.corner_face], minlength=lvl.num_vertices) > 0

    return ring_of(ev & sharp) & ~ring_of(ev & ~sharp) & ~ev & ~sharp


def _paper_or_bundled(name):
    from pathlib import Path
    from viewer.mesh.io import read_mesh
    for folder in (Path(__file__).resolve().parents[1] / "assets",
                   Path(__file__).resolve().parents[2] / "shared" / "data" / "paper-models"):
        if (folder / name).exists():
            return read_mesh(str(folder / name), notify=lambda *a, **k: None)
    pytest.skip(f"{name} needs ../shared/data/paper-models (not present)")


@pytest.mark.parametrize("name, darts_mode", [("ItaPaperGeom5.obj", "smooth"), ("cube4Dart.obj", "sharp"),
                                              ("icosahedron_creases.obj", "smooth")])
def test_variant_b_one_ring_of_sharp_evs_starts_at_zero(name, darts_mode):
    """At level W, a vertex in the one-ring of sharp extraordinary vertices only (and no EV itself)
    starts with b = 0 under variant B and 1 under A (the paper authors' tool: sharp is 0, no seed)."""
    mesh = _paper_or_bundled(name)
    found = 0
    for W in (1, 3):
        plan_a = build_plan(mesh, Options.create(level=W, weights_level=W, variant="A", darts=darts_mode))
        plan_b = build_plan(mesh, Options.create(level=W, weights_level=W, variant="B", darts=darts_mode))
        lvl, sec = weights_level(mesh, W)
        sharp = sec.sharp | (darts(lvl) if darts_mode == "sharp" else False)
        only = _only_in_sharp_ev_rings(lvl, sharp)
        found += int(only.sum())
        assert (plan_b.control_blend_weights[only] == 0).all()
        assert (plan_a.control_blend_weights[only] == 1).all()
    assert found > 0, f"{name}: no vertex lies only in sharp EVs' one-rings at W = 1 or 3"


def test_ev_definition():
    lvl, _ = weights_level(icosahedron(), 0)
    assert extraordinary(lvl).all()                  # valence 5 everywhere
    lvl, _ = weights_level(icosahedron(), 1)
    ev = extraordinary(lvl)
    assert ev[:12].all() and ev[12:].sum() == 20     # the 12 old vertices and the 20 triangle centres
    lvl, _ = weights_level(cube(), 1)
    assert extraordinary(lvl).sum() == 8


def test_one_ring_variant_a_limit_weight_is_one_at_every_ev():
    for mesh in (icosahedron(), ICO_LOOP, cube(), two_crease_cube(10.0)):
        plan = build_plan(mesh, Options.create(level=3, weights="one-ring", variant="A"))
        b = evaluate(plan, mesh.positions).blend_weights
        lvl, _ = weights_level(mesh, 1)
        ev = np.nonzero(extraordinary(lvl))[0]      # EVs keep their index through refinement
        assert len(ev) > 0 and np.allclose(b[ev], 1.0, atol=1e-12)


@pytest.mark.parametrize("variant", ["A", "B"])
def test_one_ring_limit_weight_is_one_at_evs(variant):
    for mesh in (icosahedron(), ICO_LOOP, cube()):
        plan = build_plan(mesh, Options.create(level=3, weights="one-ring", variant=variant))
        frame = evaluate(plan, mesh.positions)
        lvl, sec = weights_level(mesh, 1)
        ev = np.nonzero(extraordinary(lvl) & (plan.control_blend_weights > 0))[0]
        # EVs keep their index through refinement (vertex points come first)
        b = frame.blend_weights
        # an EV whose one-ring at level W is untouched by variant B has limit weight 1
        untouched = [v for v in ev if _ring_all_one(lvl, plan.control_blend_weights, v)]
        assert len(untouched) > 0
        assert np.allclose(b[untouched], 1.0, atol=1e-12)


def _ring_all_one(lvl, b, v):
    faces = lvl.corner_face[lvl.face_indices == v]
    verts = np.unique(np.concatenate([lvl.face_indices[lvl.face_offsets[f]:lvl.face_offsets[f + 1]] for f in faces]))
    return bool((b[verts] == 1).all())


def test_methods_all_none_and_inverse_limit():
    mesh = icosahedron()
    for method, expect in (("all", 1.0), ("none", 0.0)):
        plan = build_plan(ICO_LOOP, Options.create(level=2, weights=method, variant="B"))
        assert np.all(plan.control_blend_weights == expect)
        assert np.allclose(evaluate(plan, ICO_LOOP.positions).blend_weights, expect)
    plan = build_plan(mesh, Options.create(level=2, weights="inverse-limit", weights_level=1))
    b = evaluate(plan, mesh.positions).blend_weights
    assert b.min() >= 0 and b.max() <= 1
    assert np.allclose(b[:12], 1.0)                   # the limit at an EV is 1 (clamped)
    assert plan.control_blend_weights.max() > 1             # 1 / own weight > 1 before the limit


def test_ev_bilinear_has_no_limit_step():
    plan = build_plan(icosahedron(), Options.create(level=2, weights="ev-bilinear"))
    assert np.allclose(plan.blend_weight_limit.to_dense(), np.eye(plan.blend_weight_limit.num_rows))


def test_darts_smooth_and_sharp_differ_only_near_darts():
    mesh = cube({(4, 5): 4.0, (5, 6): 4.0, (6, 7): 4.0})    # ends 4 and 7 are darts
    lvl, sec = weights_level(mesh, 2)
    d = darts(lvl)
    assert d.sum() == 2
    smooth = build_plan(mesh, Options.create(level=3, weights_level=2, darts="smooth"))
    sharp = build_plan(mesh, Options.create(level=3, weights_level=2, darts="sharp"))
    diff = smooth.control_blend_weights != sharp.control_blend_weights
    # only the darts and, since a sharp dart is no seed, their one-rings change at level W
    dart_face = np.bincount(lvl.corner_face, weights=d[lvl.face_indices], minlength=lvl.num_faces) > 0
    near = d | (np.bincount(lvl.face_indices, weights=dart_face[lvl.corner_face], minlength=lvl.num_vertices) > 0)
    assert diff[d].any() and (diff <= near).all()
    d = diff
    bs = evaluate(smooth, mesh.positions).blend_weights
    bh = evaluate(sharp, mesh.positions).blend_weights
    changed = np.abs(bs - bh) > 1e-12
    assert changed.any()
    # the change stays within the support of the darts' level-W weights
    m = smooth.blend_weight_limit
    for t in reversed(smooth.blend_weight_tables):
        m = m.compose(t)
    influenced = (m.to_dense()[:, np.nonzero(d)[0]] != 0).any(axis=1)
    assert (changed <= influenced).all()
    assert influenced.mean() < 0.5                     # two darts and their one-rings on a small cube
