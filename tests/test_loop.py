"""Loop subdivision (viewer/subdiv/loop.py, loop_limit.py) and subdivision shading on it: the masks
against the eigenstructure of Loop's subdivision matrices, the closed-form child topology, the
tables, the limit stencils across levels, blend weights, sectors and slots, the paper's claims on
Loop surfaces, and the command line (--scheme loop; non-triangles refused)."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO, TEST_DATA
from helpers.meshes import icosahedron
from viewer.errors import SemisharpError
from viewer.mesh.mesh import Mesh
from viewer.mesh.obj import read_obj
from viewer.metrics import measure
from viewer.options import Options
from viewer.shading.blend_weights import control_blend_weights, extraordinary
from viewer.shading.build import PlanBuilder, build_plan, refine_options
from viewer.shading.evaluate import blended_normals, evaluate, normalize
from viewer.subdiv import rules
from viewer.subdiv.hierarchy import TopologyCache, build_hierarchy, scheme_steps
from viewer.subdiv.loop import loop_child_topology, loop_level_counts, smooth_vertex_weights
from viewer.subdiv.loop_limit import crease_cross_tangent_weights, smooth_limit_weights, smooth_tangent_weights
from viewer.subdiv.sectors import compute_sectors
from viewer.subdiv.topology import build_level0

LOOP_SHAPES = TEST_DATA / "opensubdiv-loop-shapes"


def loop_shape(name) -> Mesh:
    return read_obj(str(LOOP_SHAPES / f"{name}.obj"))


def loop_options(**kw) -> Options:
    return Options.create(scheme="loop", **kw)


def hierarchy(mesh, level, **kw):
    opts = loop_options(level=level, **kw).resolve_for(mesh)
    return build_hierarchy(mesh, refine_options(opts), level)


# ---------------------------------------------------------------------------------------------
# the masks, against the subdivision matrices they come from

def smooth_one_ring_matrix(n):
    """Loop's subdivision matrix of the one-ring (v, e_0 .. e_{n-1}) of a smooth vertex."""
    s = np.zeros((n + 1, n + 1))
    sw, ew = smooth_vertex_weights(n)
    s[0, 0], s[0, 1:] = sw, ew
    for i in range(n):
        s[1 + i, 0] = s[1 + i, 1 + i] = 3 / 8
        s[1 + i, 1 + (i - 1) % n] = s[1 + i, 1 + (i + 1) % n] = 1 / 8
    return s


def crease_one_ring_matrix(k):
    """The same for a crease vertex with k faces on one side (v, e_0 .. e_k; e_0, e_k on the crease)."""
    s = np.zeros((k + 2, k + 2))
    s[0, 0], s[0, 1], s[0, k + 1] = 3 / 4, 1 / 8, 1 / 8
    s[1, 0] = s[1, 1] = s[k + 1, 0] = s[k + 1, k + 1] = 1 / 2
    for i in range(1, k):
        s[1 + i, 0] = s[1 + i, 1 + i] = 3 / 8
        s[1 + i, i] = s[1 + i, 2 + i] = 1 / 8
    return s


def test_smooth_vertex_mask_is_loops():
    assert smooth_vertex_weights(6) == (0.625, 0.0625)
    sw, ew = smooth_vertex_weights(3)
    assert ew == pytest.approx(3 / 16) and sw == pytest.approx(7 / 16)
    for n in range(2, 40):
        sw, ew = smooth_vertex_weights(n)
        assert sw + n * ew == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7, 8, 12, 64])
def test_smooth_limit_masks_are_left_eigenvectors(n):
    s = smooth_one_ring_matrix(n)
    sw, ew = smooth_limit_weights(n)
    limit = np.r_[sw, np.full(n, ew)]
    assert limit.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(limit @ s, limit, atol=1e-14)
    lam = 3 / 8 + np.cos(2 * np.pi / n) / 4       # the subdominant eigenvalue
    for t in smooth_tangent_weights(n):
        tangent = np.r_[0.0, t]
        np.testing.assert_allclose(tangent @ s, lam * tangent, atol=1e-14)
    if n == 6:
        assert (sw, ew) == (0.5, pytest.approx(1 / 12))


@pytest.mark.parametrize("k,lam", [(1, 0.25), (2, 0.375), (3, 0.5)])
def test_crease_cross_tangents_are_left_eigenvectors(k, lam):
    """For up to three faces OpenSubdiv's cross tangents are eigenvectors of the crease's matrix
    (k = 1: the crease curve's second difference); for more faces its published formula is not, and
    only OpenSubdiv's results check it (tests/test_loop_opensubdiv.py)."""
    vw, ew = crease_cross_tangent_weights(k)
    t = np.r_[vw, ew]
    assert t.sum() == pytest.approx(0.0, abs=1e-14)
    np.testing.assert_allclose(t @ crease_one_ring_matrix(k), lam * t, atol=1e-14)
    along = np.zeros(k + 2)
    along[[1, k + 1]] = 0.5, -0.5
    np.testing.assert_allclose(along @ crease_one_ring_matrix(k), 0.5 * along, atol=1e-15)
    crease_limit = np.zeros(k + 2)
    crease_limit[[0, 1, k + 1]] = 2 / 3, 1 / 6, 1 / 6
    np.testing.assert_allclose(crease_limit @ crease_one_ring_matrix(k), crease_limit, atol=1e-15)


@pytest.mark.parametrize("k", [4, 5, 9])
def test_crease_cross_tangents_point_into_the_sector(k):
    vw, ew = crease_cross_tangent_weights(k)
    assert vw == 0 and (ew[1:k] > 0).all() and ew[0] == ew[k] < 0
    assert ew.sum() == pytest.approx(0.0, abs=1e-12)


# ---------------------------------------------------------------------------------------------
# topology

TOPOLOGY_SHAPES = ["loop_tetrahedron", "loop_icos_infsharp", "loop_xord_boundary", "loop_triangle_edgeonly",
                   "loop_toroidal_tet", "loop_saddle_edgecorner"]


@pytest.mark.parametrize("name", TOPOLOGY_SHAPES)
def test_closed_form_child_topology(name):
    mesh = loop_shape(name)
    lvl = scheme_steps("loop").control_topology(mesh)
    for _ in range(2):
        child = loop_child_topology(lvl)
        ref = build_level0(child.num_vertices, child.face_offsets, child.face_indices)
        # the same edges (as vertex pairs), each corner on the edge it starts, each edge started by its corners
        ours = {tuple(sorted(e)) for e in child.edges.tolist()}
        assert ours == {tuple(sorted(e)) for e in ref.edges.tolist()} and len(ours) == child.num_edges
        fv, nxt = child.face_indices, child.corner_next
        ends = np.sort(np.stack([fv, fv[nxt]], axis=1), axis=1)
        assert np.array_equal(np.sort(child.edges[child.corner_edge], axis=1), ends)
        for k in (0, 1):
            c = child.edge_corners[:, k]
            ok = c >= 0
            assert np.array_equal(child.corner_edge[c[ok]], np.nonzero(ok)[0])
        assert (child.edge_corners[:, 0] >= 0).all()
        assert np.array_equal(child.edge_is_boundary, ref.edge_is_boundary[
            [{tuple(sorted(e)): i for i, e in enumerate(ref.edges.tolist())}[tuple(sorted(e))]
             for e in child.edges.tolist()]])
        # Euler characteristic kept; counts in closed form; valences: vertex points keep theirs, edge
        # points have 6 (4 on a boundary)
        euler = lambda l: l.num_vertices - l.num_edges + l.num_faces
        assert euler(child) == euler(lvl)
        assert loop_level_counts((lvl.num_vertices, lvl.num_faces, lvl.num_edges, lvl.num_corners), 1) == \
            (child.num_vertices, child.num_faces, child.num_edges)
        val = child.vertex_edge_count
        assert np.array_equal(val[: lvl.num_vertices], lvl.vertex_edge_count)
        assert np.array_equal(val[lvl.num_vertices:], np.where(lvl.edge_is_boundary, 4, 6))
        _ = child.ring           # a consistent manifold fan at every vertex
        lvl = child


@pytest.mark.parametrize("name", TOPOLOGY_SHAPES + ["loop_triangle_edgecorner", "loop_pole64", "loop_cubes_semisharp"])
def test_child_rings_in_closed_form_are_the_rings_found_corner_by_corner(name):
    """loop_child_ring (the rings a child level takes from its parent) equals the generic search of
    Level.ring on the child: the same corners in the same order from the same first corner."""
    from viewer.subdiv.loop import loop_child_ring
    lvl = scheme_steps("loop").control_topology(loop_shape(name))
    for _ in range(3):
        child = loop_child_topology(lvl)
        offsets, ring = loop_child_ring(lvl)
        want_offsets, want_ring = child._build_ring()
        assert np.array_equal(offsets, want_offsets) and np.array_equal(ring, want_ring)
        assert offsets.dtype == ring.dtype == np.int64
        assert child.ring[1] is not want_ring and np.array_equal(child.ring[1], want_ring)   # (made closed)
        lvl = child


def test_child_faces_keep_the_orientation():
    mesh = icosahedron()
    h = hierarchy(mesh, 2)
    x = h.vertex_tables[0].apply(mesh.positions)
    x = h.vertex_tables[1].apply(x)
    fi = h.levels[2].face_indices.reshape(-1, 3)
    n = np.cross(x[fi[:, 1]] - x[fi[:, 0]], x[fi[:, 2]] - x[fi[:, 0]])
    assert (np.sum(n * x[fi].mean(axis=1), axis=1) > 0).all()      # outward on a convex shape


# ---------------------------------------------------------------------------------------------
# tables

@pytest.mark.parametrize("name,method", [("loop_icos_semisharp", "uniform"), ("loop_chaikin0", "chaikin"),
                                         ("loop_cube_creases1", "chaikin"), ("loop_xord_boundary", "uniform"),
                                         ("loop_triangle_edgenone", "uniform")])
def test_tables_are_affine(name, method):
    mesh = loop_shape(name)
    h = hierarchy(mesh, 3, crease_method=method)
    rng = np.random.default_rng(0)
    a, t = rng.normal(size=(3, 3)), rng.normal(size=3)
    x, y = mesh.positions, mesh.positions @ a + t
    for table in h.vertex_tables:
        np.testing.assert_allclose(table.row_sums(), 1.0, atol=1e-14)
        x, y = table.apply(x), table.apply(y)
        np.testing.assert_allclose(y, x @ a + t, atol=1e-12)


def test_semisharp_edges_decay_and_then_are_smooth():
    """An edge of sharpness 2.5 (uniform decay) is sharp at levels 0-2 (2.5, 1.5, 0.5), its edge
    points from level 2 blend the midpoint and the smooth mask with weight 0.5, smooth after."""
    mesh = icosahedron({(0, 1): 2.5})
    h = hierarchy(mesh, 4)
    sharp = [int((lvl.edge_sharpness > 0).sum()) for lvl in h.levels]
    assert sharp == [1, 2, 4, 0, 0]
    lvl2 = h.levels[2]
    e = np.nonzero(lvl2.edge_sharpness > 0)[0]
    assert (lvl2.edge_sharpness[e] == np.float32(0.5)).all()
    t = h.vertex_tables[2]
    for row in lvl2.num_vertices + e:
        w = np.sort(t.weights[t.offsets[row]:t.offsets[row + 1]])
        np.testing.assert_allclose(w, [0.0625, 0.0625, 0.4375, 0.4375])     # 0.5 (1/2) + 0.5 (3/8), 0.5 (1/8)
    t1 = h.vertex_tables[1]
    for row in h.levels[1].num_vertices + np.nonzero(h.levels[1].edge_sharpness > 0)[0]:   # 1.5: a crease
        w = t1.weights[t1.offsets[row]:t1.offsets[row + 1]]
        np.testing.assert_allclose(np.sort(w[w != 0]), [0.5, 0.5])


# ---------------------------------------------------------------------------------------------
# limit stencils

@pytest.mark.parametrize("name", ["loop_icosahedron", "loop_icos_infsharp", "loop_xord_boundary", "loop_pole8",
                                  "loop_triangle_edgeonly", "loop_cubes_infsharp"])
def test_limit_is_the_same_point_and_normal_at_every_level(name):
    """A vertex's limit position and limit normal do not depend on the level they are taken at (no
    semi-sharp features here): level 2 against level 3 for every level-2 vertex whose masks are left
    eigenvectors of its subdivision matrix: limit positions at smooth, crease and corner vertices
    (not at darts, where OpenSubdiv takes the smooth mask although the sharp edge's points are
    midpoints), normals at smooth vertices and crease sectors of up to three faces."""
    mesh = loop_shape(name)
    f2 = evaluate(build_plan(mesh, loop_options(level=2)), mesh.positions)
    plan3 = build_plan(mesh, loop_options(level=3))
    f3 = evaluate(plan3, mesh.positions)
    n2 = f2.positions.shape[0]
    size = float(np.linalg.norm(np.ptp(mesh.positions, axis=0)))
    rule = plan3.rules[:n2]
    lvl2 = hierarchy(mesh, 2).levels[2]
    sec = compute_sectors(lvl2)
    exact = rule != rules.DART
    np.testing.assert_allclose(f3.limit_positions[:n2][exact], f2.limit_positions[exact], atol=1e-12 * size)
    good = (rule == rules.SMOOTH) | ((rule == rules.CREASE) & (sec.vertex_sectors == 1) & (np.diff(sec.ring_offsets) <= 3))
    good &= lvl2.vertex_edge_count >= 3
    assert good.sum() > n2 // 2 and exact.sum() > n2 // 2
    np.testing.assert_allclose(f3.limit_normals[:n2][good], f2.limit_normals[:n2][good], atol=1e-10)
    if (rule == rules.DART).any():    # darts: close, not equal
        dart = rule == rules.DART
        assert np.abs(f3.limit_positions[:n2][dart] - f2.limit_positions[dart]).max() < 1e-2 * size


# ---------------------------------------------------------------------------------------------
# blend weights, sectors, slots

def test_extraordinary_vertices_by_loop_valences():
    mesh = icosahedron()
    h = hierarchy(mesh, 1)
    assert extraordinary(h.levels[0], "loop").all()                 # valence 5
    ev1 = extraordinary(h.levels[1], "loop")
    assert ev1[:12].all() and not ev1[12:].any()                     # edge points: valence 6
    assert extraordinary(h.levels[1]).all()                          # Catmull-Clark's valences: all
    # a boundary: regular with four edges (three faces), corners (one face) are not extraordinary
    seen = np.zeros(3, bool)
    for name in ("loop_triangle_edgecorner", "loop_xord_boundary"):
        lvl = hierarchy(loop_shape(name), 2).levels[2]
        ev = extraordinary(lvl, "loop")
        b = lvl.vertex_boundary
        ne, nf = lvl.vertex_edge_count, lvl.vertex_face_count
        assert np.array_equal(ev[b], (ne[b] != 4) & (nf[b] != 1))
        assert np.array_equal(ev[~b], ne[~b] != 6)
        seen |= [(b & (ne == 4)).any(), (b & (nf == 1)).any(), ev[b].any()]
    assert seen.all()


def test_sharp_vertices_have_a_slot_per_sector_and_variant_b_keeps_the_limit_normal():
    mesh = read_obj(str(REPO / "assets" / "icosahedron_creases.obj"))       # three sharp edges, one face
    plan_b = build_plan(mesh, loop_options(level=3, variant="B"))
    plan_a = build_plan(mesh, loop_options(level=3, variant="A"))
    sharp = plan_b.vertex_sectors >= 2
    assert sharp.sum() > 0 and plan_b.num_slots > plan_b.limit_position.num_rows
    assert np.array_equal(plan_a.vertex_sectors, plan_b.vertex_sectors)
    fb, fa = evaluate(plan_b, mesh.positions), evaluate(plan_a, mesh.positions)
    # across a sharp edge the two sector normals of a vertex differ by about the dihedral angle
    v = np.nonzero(sharp)[0][0]
    corner_slots = np.unique(plan_b.corner_slot[plan_b.faces.indices == v])
    assert len(corner_slots) == plan_b.vertex_sectors[v]
    n = fb.limit_normals[corner_slots]
    assert np.degrees(np.arccos(np.clip(n[0] @ n[1], -1, 1))) > 20
    # variant B: weight 0 at sharp vertices, so N_B = N_L there; A blends
    assert (fb.blend_weights[sharp] == 0).all()
    assert (fa.blend_weights[sharp] > 0).any()
    at_sharp = sharp[plan_b.faces.indices]
    nb_b, nb_a = blended_normals(fb, plan_b, 1.0), blended_normals(fa, plan_a, 1.0)
    nl = fb.limit_normals[plan_b.corner_slot]
    np.testing.assert_allclose(nb_b[at_sharp], nl[at_sharp], atol=1e-12)
    assert np.abs(nb_a[at_sharp] - nl[at_sharp]).max() > 1e-3


def test_darts_sharp_treats_darts_as_sharp_vertices():
    mesh = icosahedron({(0, 1): 10.0})                 # one sharp edge: two darts
    lvl = hierarchy(mesh, 1).levels[1]
    sec = compute_sectors(lvl)
    smooth = control_blend_weights(lvl, sec, "one-ring", "B", "smooth", scheme="loop")
    sharp = control_blend_weights(lvl, sec, "one-ring", "B", "sharp", scheme="loop")
    assert not sec.sharp[[0, 1]].any()                 # one sector each: not sharp vertices
    assert smooth[[0, 1]].tolist() == [1.0, 1.0]       # extraordinary (valence 5), weighted as such
    assert sharp[[0, 1]].tolist() == [0.0, 0.0]        # as sharp vertices under variant B
    assert np.array_equal(np.nonzero(smooth != sharp)[0], [0, 1])


COMBOS = list(itertools.product(["one-ring", "ev", "ev-bilinear", "inverse-limit", "all", "none"],
                                ["A", "B"], ["smooth", "sharp"], ["linear", "spherical"]))


@pytest.mark.parametrize("name", ["loop_icos_semisharp", "loop_xord_boundary"])
def test_every_option_combination(name):
    mesh = loop_shape(name)
    for method, variant, dart, averaging in COMBOS:
        for S, W in ((1, 1), (0, 2), (2, 0)):
            opts = loop_options(level=2, shading_level=S, weights_level=W, weights=method, variant=variant,
                                darts=dart, averaging=averaging, p=2.0 if method == "ev" else 1.0)
            plan = build_plan(mesh, opts)
            assert (np.diff(plan.faces.offsets) == 3).all()
            frame = evaluate(plan, mesh.positions)
            for field in (frame.limit_normals, frame.subdivided_normals):
                assert np.allclose(np.linalg.norm(field, axis=1), 1.0, atol=1e-9)
            nb = blended_normals(frame, plan, opts.p)
            x, fi = frame.positions, plan.faces.indices.reshape(-1, 3)
            face_n = np.repeat(normalize(np.cross(x[fi[:, 1]] - x[fi[:, 0]], x[fi[:, 2]] - x[fi[:, 0]])), 3, axis=0)
            assert (np.sum(nb * face_n, axis=1) > 0).all(), (method, variant, dart, S, W)
            b = frame.blend_weights
            assert b.min() >= -1e-9 and b.max() <= 1 + 1e-9, method
            if method == "all":
                np.testing.assert_allclose(nb, frame.subdivided_normals[plan.corner_slot], atol=1e-12)
            if method == "none":
                np.testing.assert_allclose(nb, frame.limit_normals[plan.corner_slot], atol=1e-12)


def test_subdivided_normals_approach_the_limit_normals():
    """On a smooth surface N_S is a few degrees from N_L, and the nearer the finer the level S it
    starts from (level-S face normals approach the surface's)."""
    mesh = loop_shape("loop_icosahedron")
    worst = []
    for S in (1, 2, 3, 4):
        f = evaluate(build_plan(mesh, loop_options(level=4, shading_level=S)), mesh.positions)
        worst.append(np.degrees(np.arccos(np.clip(np.sum(f.limit_normals * f.subdivided_normals, 1), -1, 1))).max())
    # (measured with the default start, unit face normals normalized at every level: 1.64, 1.20,
    # 0.56, 0.24 degrees; with area vectors normalized at the end the first step fell faster)
    assert worst[0] < 3 and all(b < 0.8 * a for a, b in zip(worst, worst[1:])), worst
    assert worst[-1] < 0.2 * worst[0], worst


def test_inverse_limit_weights_are_one_over_the_own_limit_weight():
    mesh = icosahedron()
    for W in (0, 1, 2):
        plan = build_plan(mesh, loop_options(level=2, weights_level=W, weights="inverse-limit"))
        lvl = hierarchy(mesh, max(W, 1)).levels[W]
        ev = extraordinary(lvl, "loop")
        b = plan.control_blend_weights
        sw, _ = smooth_limit_weights(5)
        if W == 0:    # through level 1: the composed limit stencil of the control vertex
            assert (b[ev] > 1.0).all()
        else:
            np.testing.assert_allclose(b[ev], 1.0 / sw)
        assert (b[~ev] == 0).all()


# ---------------------------------------------------------------------------------------------
# the paper's claims, on Loop surfaces (level 3)

def test_blended_normals_are_smoother_than_limit_normals_near_extraordinary_points():
    for name in ("loop_pole8", "loop_xord_interior"):
        r = measure(loop_shape(name), loop_options(level=3))["regions"]["extraordinary"]
        assert r["seeds"] > 0 and r["lines"] > 0
        assert r["roughness"]["N_B"] < 0.8 * r["roughness"]["N_L"], name


def test_variant_b_stays_closer_to_the_limit_normals_near_sharp_edges():
    mesh = read_obj(str(REPO / "assets" / "icosahedron_creases.obj"))
    a = measure(mesh, loop_options(level=3, variant="A"))["regions"]["sharp"]
    b = measure(mesh, loop_options(level=3, variant="B"))["regions"]["sharp"]
    assert b["angle_N_B_N_L"]["mean"] < 0.5 * a["angle_N_B_N_L"]["mean"]


def test_paper_triangle_models(shared_dir):
    """The paper authors' triangle models: every one refines with Loop and shades; darts as smooth
    give a smoother field near the darts than darts as sharp (Tetrahedron4Dart)."""
    models = shared_dir / "data" / "paper-models"
    names = ["pipes-triangle3", "loop-irregular-mid4", "Tetrahedron", "Tetrahedron1", "Tetrahedron2",
             "Tetrahedron3", "Tetrahedron4", "Tetrahedron4Dart", "Tetrahedron6"]
    for name in names:
        mesh = read_obj(str(models / f"{name}.obj"))
        frame = evaluate(build_plan(mesh, loop_options(level=3)), mesh.positions)
        assert np.allclose(np.linalg.norm(frame.limit_normals, axis=1), 1.0) and np.isfinite(frame.positions).all()
    mesh = read_obj(str(models / "Tetrahedron4Dart.obj"))
    smooth = measure(mesh, loop_options(level=3, darts="smooth"))["regions"]["dart"]
    sharp = measure(mesh, loop_options(level=3, darts="sharp"))["regions"]["dart"]
    assert smooth["seeds"] > 0 and smooth["roughness"]["N_B"] < sharp["roughness"]["N_B"]


# ---------------------------------------------------------------------------------------------
# the scheme option, the topology cache, the command line

def test_topology_cache_is_per_scheme():
    mesh = icosahedron({(0, 1): 2.0})
    cache = TopologyCache(mesh, "loop")
    assert cache.fits(mesh) and cache.fits(mesh, "loop") and not cache.fits(mesh, "catmark")
    with pytest.raises(ValueError, match="scheme"):
        build_hierarchy(mesh, refine_options(Options.create(level=1).resolve_for(mesh)), 1, cache)
    builder = PlanBuilder(mesh)
    loop_plan = builder.build(mesh, loop_options(level=2))
    catmark_plan = builder.build(mesh, Options.create(level=2))
    again = builder.build(mesh, loop_options(level=2))
    assert (np.diff(loop_plan.faces.offsets) == 3).all() and (np.diff(catmark_plan.faces.offsets) == 4).all()
    assert np.array_equal(again.faces.indices, loop_plan.faces.indices)
    assert Options.create(scheme="loop").changes(Options.create()) == frozenset({"refinement"})


def test_non_triangles_are_refused_naming_file_and_line(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\nv 2 0.5 0\n# a comment\nf 1 2 3\n\nf 1 3 4 5\nf 2 6 3\n"
    path = tmp_path / "mixed.obj"
    path.write_text(text)
    mesh = read_obj(str(path))
    with pytest.raises(SemisharpError, match=r"mixed\.obj:10: face 2 has 4 vertices") as err:
        build_plan(mesh, loop_options(level=1))
    assert "\n" not in str(err.value)
    build_plan(mesh, Options.create(level=1))                 # Catmull-Clark takes any polygons


def run_cli(*args):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    env.pop("SEMISHARP_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "viewer", *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=120)


@pytest.mark.parametrize("command", ["refine", "render", "metrics"])
def test_cli_refuses_non_triangles_with_one_line(tmp_path, command):
    out = tmp_path / ("out.png" if command == "render" else "out.obj")
    args = [command, REPO / "assets" / "cube_creases.obj", "--scheme", "loop", "--level", "1"]
    if command != "metrics":
        args += ["-o", out]
    proc = run_cli(*args)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    line = read_obj(str(REPO / "assets" / "cube_creases.obj")).face_line(0)
    assert lines[0].startswith(f"semisharp: {REPO / 'assets' / 'cube_creases.obj'}:{line}: face 1 has 4 vertices")
    assert not out.exists()


def test_cli_refine_loop_limit_file(tmp_path):
    out, lim = tmp_path / "r.obj", tmp_path / "r.txt"
    proc = run_cli("refine", LOOP_SHAPES / "loop_icos_infsharp.obj", "--scheme", "loop", "--level", "2",
                   "-o", out, "--limit", lim, "--normals", "blended")
    assert proc.returncode == 0, proc.stderr
    refined = read_obj(str(out))
    assert (refined.face_sizes == 3).all() and refined.num_faces == 4 ** 2 * loop_shape("loop_icos_infsharp").num_faces
    rows = np.loadtxt(lim)
    assert rows.shape == (refined.num_vertices, 8)
    np.testing.assert_allclose(np.linalg.norm(rows[:, 3:6], axis=1), 1.0, atol=1e-12)
    assert set(np.unique(rows[:, 7]).astype(int)) <= {0, 1, 2, 3} and (rows[:, 6] >= 2).any()


def test_cli_render_and_metrics_with_loop(tmp_path):
    pytest.importorskip("moderngl")
    out = tmp_path / "ico.png"
    proc = run_cli("render", REPO / "assets" / "icosahedron_creases.obj", "--scheme", "loop", "--level", "3",
                   "-o", out, "--size", "64x48")
    if proc.returncode == 2 and "EGL" in proc.stderr:
        pytest.skip(proc.stderr.strip())
    assert proc.returncode == 0 and out.stat().st_size > 0, proc.stderr
    proc = run_cli("metrics", REPO / "assets" / "icosahedron_creases.obj", "--scheme", "loop", "--level", "2")
    assert proc.returncode == 0, proc.stderr
    assert "Loop level 2" in proc.stdout.splitlines()[0]


def test_cli_view_with_loop(tmp_path):
    """The viewer window with --scheme loop (on a virtual display): the model is drawn."""
    import shutil

    if shutil.which("xvfb-run") is None:
        pytest.skip("xvfb-run is not installed (./dev test installs Xvfb)")
    from viewer.gpu.png import read_png

    out = tmp_path / "view.png"
    env = dict(os.environ, PYTHONPATH=str(REPO), XDG_CONFIG_HOME=str(tmp_path / "config"))
    env.pop("SEMISHARP_DEBUG", None)
    proc = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24", sys.executable, "-m", "viewer", "view",
                           str(REPO / "assets" / "icosahedron_creases.obj"), "--scheme", "loop", "--level", "3",
                           "--frames", "2", "--screenshot", str(out), "--size", "480x320"],
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    image = read_png(out)
    assert image.shape == (320, 480, 3)
    view = image[:, 240:].astype(float)
    covered = np.abs(view - view[2, -3]).sum(axis=2) > 20
    assert 0.1 < covered.mean() < 0.9
