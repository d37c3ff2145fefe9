"""Local rebuilds (viewer.shading.local): after any sharpness edit, the plan rebuilt near the edit
equals a full rebuild of the edited mesh, table by table (slots renumbered as a full build numbers
them), and evaluates to the same frame."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading import local
from viewer.shading.build import PlanBuilder, build_plan
from viewer.shading.evaluate import evaluate
from viewer.subdiv.patched import PatchedTable

from helpers.edits import mesh_edges, set_edges, set_vertices

SHAPES = Path(__file__).resolve().parent / "data" / "opensubdiv-shapes"


def check_equal(builder: PlanBuilder, plan, mesh, options):
    full = build_plan(mesh, options)
    a = local.canonical_plan(plan, builder.state.slot_states)
    b = local.canonical_plan(full)
    assert local.plan_differences(a, b) == []


def assert_same_frame(plan, mesh, options):
    """``plan`` evaluates to the frame of a full build of ``mesh``: positions, limit positions, blend
    weights, and the normals as the drawn corners read them."""
    full = build_plan(mesh, options)
    a, b = evaluate(plan, mesh.positions), evaluate(full, mesh.positions)
    assert np.allclose(a.positions, b.positions, atol=1e-12)
    assert np.allclose(a.limit_positions, b.limit_positions, atol=1e-12)
    assert np.allclose(a.blend_weights, b.blend_weights, atol=1e-12)
    for field in ("limit_normals", "subdivided_normals"):
        na = getattr(a, field)[plan.corner_slot]
        nb = getattr(b, field)[full.corner_slot]
        assert np.allclose(na, nb, atol=1e-10), field


def edit_and_compare(mesh, options, seed: int, edits: int = 8) -> PlanBuilder:
    """Random edits of ``mesh``, each rebuilt and compared with a full rebuild table by table; most
    are rebuilt locally (a patch that does not build, e.g. one whose faces around a vertex form two
    fans, is rebuilt in full).  Returns the builder."""
    edges = mesh_edges(mesh)
    builder = PlanBuilder(mesh)
    builder.build(mesh, options)
    assert builder.state is not None
    rng = np.random.default_rng(seed)
    kinds = []
    for _ in range(edits):
        mesh = random_edit(rng, mesh, edges)
        plan = builder.build(mesh, options)
        kinds.append(builder.why_full or "local")
        check_equal(builder, plan, mesh, options)
    assert kinds.count("local") >= 6, kinds
    return builder


def random_edit(rng, mesh, edges):
    kind = rng.choice(["edge", "edge", "edge", "edges", "vertex"])
    if kind == "edge":
        return set_edges(mesh, edges[[rng.integers(len(edges))]], float(rng.choice([0, 0.3, 1, 1.5, 2, 2.7, 4, 10])))
    if kind == "edges":   # a few edges at once (a selection), maybe far apart
        pick = rng.choice(len(edges), size=min(3, len(edges)), replace=False)
        return set_edges(mesh, edges[pick], float(rng.choice([0, 1, 2.5, 10])))
    return set_vertices(mesh, [rng.integers(mesh.num_vertices)], float(rng.choice([0, 1, 2.5, 10])))


CASES = [
    ("catmark_car.obj", dict(level=2)),
    ("catmark_car.obj", dict(level=3, crease_method="chaikin")),
    ("catmark_cube_creases1.obj", dict(level=3)),
    ("catmark_dart_edgeonly.obj", dict(level=2, boundary="edge-only", darts="sharp")),
    ("catmark_hole_test1.obj", dict(level=2, variant="B")),
    ("catmark_tent.obj", dict(level=2, weights="inverse-limit", weights_level=0)),
    ("catmark_torus_creases1.obj", dict(level=2, shading_level=0, weights="ev-bilinear")),
    ("catmark_rook.obj", dict(level=2, shading_level=2, weights_level=2, variant="A", darts="sharp")),
    ("catmark_pole64.obj", dict(level=2, weights="ev")),
    ("catmark_val2_interior.obj", dict(level=3, weights="one-ring")),
    ("catmark_nonquads.obj", dict(level=2, weights_level=0, variant="A")),
    ("catmark_helmet.obj", dict(level=2, boundary="none", smooth_triangles="smooth", averaging="spherical")),
]


@pytest.mark.parametrize("name,kw", CASES, ids=[f"{n[8:-4]}-{'-'.join(f'{k}={v}' for k, v in kw.items())}" for n, kw in CASES])
def test_random_edits_equal_a_full_rebuild_table_by_table(name, kw, monkeypatch):
    # small meshes too: a patch may be the whole mesh here (the builder would rebuild those in full)
    monkeypatch.setattr(local, "MAX_PATCH_SHARE", 1.0)
    monkeypatch.setattr(local, "MAX_PATCHED_SHARE", 1.0)
    path = SHAPES / name
    if not path.exists():
        pytest.skip(f"{name} not in tests/data")
    edit_and_compare(read_obj(path), Options.create(**kw), sum(map(ord, name)) + len(kw))


def test_edits_of_a_large_mesh_are_local_with_the_default_limits():
    mesh = read_obj(SHAPES / "catmark_car.obj")
    options = Options.create(level=2)
    edges = mesh_edges(mesh)
    builder = PlanBuilder(mesh)
    builder.build(mesh, options)
    for e in (10, 700, 1500, 2900):
        mesh = set_edges(mesh, edges[[e]], 2.5)
        builder.build(mesh, options)
        assert builder.last_build == "local"


@pytest.mark.parametrize("scheme", ["catmark", "loop"])
def test_a_local_plan_evaluates_to_the_frame_of_a_full_build(scheme):
    if scheme == "catmark":
        mesh, options, edited = read_obj(SHAPES / "catmark_car.obj"), Options.create(level=2), [100, 2000]
    else:
        mesh, options, edited = loop_mesh("cube_sphere_12"), Options.create(scheme="loop", level=2), [100, 500]
    builder = PlanBuilder(mesh)
    builder.build(mesh, options)
    edges = mesh_edges(mesh)
    for value in (3.0, 0.0, 10.0):
        mesh = set_edges(mesh, edges[edited], value)
        plan = builder.build(mesh, options)
        assert builder.last_build == "local"
        if scheme == "catmark":
            assert isinstance(plan.vertex_tables[-1], PatchedTable) and isinstance(plan.normal_limit, PatchedTable)
        assert_same_frame(plan, mesh, options)


def test_a_local_rebuild_replaces_only_rows_near_the_edit():
    mesh = read_obj(SHAPES / "catmark_car.obj")
    options = Options.create(level=3)
    builder = PlanBuilder(mesh)
    before = builder.build(mesh, options)
    edited = set_edges(mesh, mesh_edges(mesh)[[500]], 2.0)
    plan = builder.build(edited, options)
    assert builder.last_build == "local"
    last = plan.vertex_tables[-1]
    assert last.base is before.vertex_tables[-1]
    assert 0 < last.rows.size < 0.02 * last.num_rows
    # the plan says what it was rebuilt from and which rows this edit replaced
    assert plan.edit_of == before.serial and plan.serial != before.serial and before.edit_of is None
    assert np.array_equal(plan.edited_rows["vertex_tables.2"], last.rows)
    assert set(plan.edited_rows) >= {"vertex_tables.0", "normal_tables.1", "normal_limit", "limit_fused", "slot_init"}
    again = builder.build(set_edges(edited, mesh_edges(mesh)[[900]], 1.0), options)
    assert again.edit_of == plan.serial and again.vertex_tables[-1].base is before.vertex_tables[-1]
    assert np.isin(plan.edited_rows["vertex_tables.2"], again.vertex_tables[-1].rows).all()
    assert not np.array_equal(again.edited_rows["vertex_tables.2"], again.vertex_tables[-1].rows)
    # the rows it did not replace are the old ones, and the full build agrees with them there
    full = build_plan(edited, options).vertex_tables[-1]
    other = np.setdiff1d(np.arange(full.num_rows), last.rows)
    sizes_full, sizes_old = np.diff(full.offsets), np.diff(before.vertex_tables[-1].offsets)
    assert np.array_equal(sizes_full[other], sizes_old[other])


def test_edits_that_are_not_local_rebuild_in_full():
    mesh = read_obj(SHAPES / "catmark_car.obj")
    options = Options.create(level=2)
    builder = PlanBuilder(mesh)
    builder.build(mesh, options)
    holed = dataclasses.replace(mesh, holes=np.array([3], np.int64))
    builder.build(holed, options)
    assert builder.last_build == "full"
    builder.build(holed, options.with_(variant="A"))
    assert builder.last_build == "full"
    plan = builder.build(holed, options.with_(variant="A", averaging="spherical"))   # evaluation only
    assert builder.last_build == "local" and plan.averaging == "spherical"
    assert PlanBuilder(mesh, local=False).build(mesh, options) is not None


def test_repeated_edits_of_one_edge_stay_exact_and_bounded():
    mesh = read_obj(SHAPES / "catmark_car.obj")
    options = Options.create(level=2)
    builder = PlanBuilder(mesh)
    builder.build(mesh, options)
    edge = mesh_edges(mesh)[[1234]]
    kinds = []
    for value in [0.5, 1.0, 1.5, 2.0, 3.0, 0.0, 10.0, 0.0] * 4:
        mesh = set_edges(mesh, edge, value)
        plan = builder.build(mesh, options)
        kinds.append(builder.last_build)
        dead = sum(s.num_slots - s.live_slots() for s in builder.state.slot_states.values())
        total = sum(s.num_slots for s in builder.state.slot_states.values())
        assert dead <= local.MAX_DEAD_SHARE * total + 64
    check_equal(builder, plan, mesh, options)
    assert kinds.count("local") > len(kinds) // 2


def test_a_patch_that_is_not_manifold_is_rebuilt_in_full(monkeypatch):
    """Cutting faces out of the car can leave a patch vertex whose faces form two fans: such an edit
    is built in full (found by a sequence of random edits, with a core of two rings)."""
    monkeypatch.setattr(local, "CORE_RINGS", 2)
    mesh = read_obj(SHAPES / "catmark_car.obj")
    options = Options.create(level=2)
    builder = PlanBuilder(mesh)
    builder.build(mesh, options)
    edges = mesh_edges(mesh)
    rng = np.random.default_rng(0)
    reasons = []
    for _ in range(21):
        kind = rng.integers(3)
        if kind == 0:
            mesh = set_edges(mesh, edges[[rng.integers(len(edges))]], float(rng.choice([0, 0.5, 1.5, 3, 10])))
        elif kind == 1:
            mesh = set_vertices(mesh, [rng.integers(mesh.num_vertices)], float(rng.choice([0, 1, 3])))
        else:
            mesh = set_edges(mesh, edges[rng.choice(len(edges), 3)], float(rng.choice([0, 2, 10])))
        builder.build(mesh, options)
        reasons.append(builder.why_full)
    assert any(r and "does not build" in r for r in reasons), reasons
    check_equal(builder, builder.build(mesh, options), mesh, options)


@pytest.mark.parametrize("W", [1, 2, 3])
def test_an_edit_that_makes_an_extraordinary_vertex_sharp_moves_its_one_ring(W, monkeypatch):
    """Under variant B a sharp extraordinary vertex is no seed: making one sharp (a second sharp
    edge at it, so two sectors) takes the weight of its one-ring away at level W, and making it
    smooth again gives it back; the local rebuild reaches that far and equals a full rebuild."""
    from viewer.shading.blend_weights import extraordinary
    from viewer.shading.build import refine_options
    from viewer.subdiv.hierarchy import build_hierarchy

    monkeypatch.setattr(local, "MAX_PATCH_SHARE", 1.0)
    monkeypatch.setattr(local, "MAX_PATCHED_SHARE", 1.0)
    mesh = read_obj(SHAPES / "catmark_pole8.obj")
    options = Options.create(level=3, weights_level=W)
    edges = mesh_edges(mesh)
    valence = np.bincount(edges.ravel(), minlength=mesh.num_vertices)
    pole = int(np.argmax(valence))                      # the valence-8 pole: an EV at every level
    at_pole = edges[(edges == pole).any(axis=1)]
    builder = PlanBuilder(mesh)
    before = builder.build(mesh, options)
    one = set_edges(mesh, at_pole[:1], 10.0)            # one sharp edge: a dart, still a seed
    mid = builder.build(one, options)
    two = set_edges(one, at_pole[4:5], 10.0)            # an opposite second edge: a crease, sharp
    after = builder.build(two, options)
    assert builder.last_build == "local"
    check_equal(builder, after, two, options)
    lvl = build_hierarchy(two, refine_options(options.resolve_for(two)), W).levels[W]
    assert extraordinary(lvl)[pole]
    b_before, b_after = before.control_blend_weights, after.control_blend_weights
    assert mid.control_blend_weights[pole] == 1 and b_after[pole] == 0
    dropped = np.flatnonzero((mid.control_blend_weights == 1) & (b_after == 0))
    assert len(dropped) > 1                              # the pole and vertices of its faces
    back = builder.build(one, options)                   # a dart again: the weights come back
    check_equal(builder, back, one, options)
    assert np.array_equal(back.control_blend_weights, mid.control_blend_weights)
    assert np.array_equal(before.control_blend_weights[pole], mid.control_blend_weights[pole])


# ------------------------------------------------------------------------------------ Loop

LOOP_SHAPES = SHAPES.parent / "opensubdiv-loop-shapes"
OWN_LOOP_SHAPES = SHAPES.parent / "loop-shapes"


def loop_mesh(name):
    """A Loop test shape by file name, or ``cube_sphere_N``: the bench's cube-sphere with its quads cut
    into triangles (viewer.bench.cube_sphere_triangles; a mesh whose patches are a small share of it)."""
    if name.startswith("cube_sphere_"):
        from viewer.bench import cube_sphere_triangles
        return cube_sphere_triangles(int(name.rsplit("_", 1)[1]))
    path = OWN_LOOP_SHAPES / name if (OWN_LOOP_SHAPES / name).exists() else LOOP_SHAPES / name
    if not path.exists():
        pytest.skip(f"{name} not in tests/data")
    return read_obj(path)


LOOP_CASES = [
    ("loop_icos_semisharp.obj", dict(level=2)),
    ("loop_cube_creases1.obj", dict(level=3, crease_method="chaikin")),
    ("loop_xord_interior.obj", dict(level=2, weights="one-ring", variant="A")),
    ("loop_xord_boundary.obj", dict(level=2, boundary="edge-only", darts="sharp")),
    ("loop_semisharp_holes.obj", dict(level=2, variant="B")),                     # hole faces
    ("loop_pole64.obj", dict(level=2, weights="ev")),
    ("loop_triangle_edgenone.obj", dict(level=2, boundary="none", averaging="spherical")),
    ("loop_cubes_semisharp.obj", dict(level=2, shading_level=0, weights="ev-bilinear")),
    ("loop_saddle_edgecorner.obj", dict(level=2, weights="inverse-limit", weights_level=0)),
    ("loop_chaikin1.obj", dict(level=3, shading_level=2, weights_level=2, crease_method="chaikin")),
    ("cube_sphere_6", dict(level=2)),
    ("cube_sphere_6", dict(level=3, crease_method="chaikin", variant="A", weights="inverse-limit")),
]


@pytest.mark.parametrize("name,kw", LOOP_CASES,
                         ids=[f"{n.removesuffix('.obj')}-{'-'.join(f'{k}={v}' for k, v in kw.items())}" for n, kw in LOOP_CASES])
def test_random_loop_edits_equal_a_full_rebuild_table_by_table(name, kw, monkeypatch):
    """Loop's local rebuild (its own child numbering: vertex points, edge points, four triangles
    per face) equals a full rebuild table by table, as Catmull-Clark's does."""
    monkeypatch.setattr(local, "MAX_PATCH_SHARE", 1.0)
    monkeypatch.setattr(local, "MAX_PATCHED_SHARE", 1.0)
    builder = edit_and_compare(loop_mesh(name), Options.create(scheme="loop", **kw), sum(map(ord, name)) + len(kw))
    assert builder.topology.scheme == "loop"


def test_loop_element_maps_follow_loops_child_numbering():
    """The patch -> mesh maps of every level, checked against the levels themselves: a mapped
    patch face has the mapped vertices, a mapped edge the mapped ends (the patch is a strict part)."""
    mesh = loop_mesh("cube_sphere_6")
    options = Options.create(scheme="loop", level=3).resolve_for(mesh)
    from viewer.shading.build import build_plan_parts
    from viewer.subdiv.hierarchy import TopologyCache
    topo = TopologyCache(mesh, "loop")
    faces = local._face_rings(topo.level(0), np.array([0, 1]), 3)
    assert 0 < faces.size < mesh.num_faces // 4
    patch, vmap, fmap = local._patch_mesh(mesh, topo.level(0), faces)
    _, parts = build_plan_parts(patch, options)
    full = [topo.level(l) for l in range(4)]
    maps = local._element_maps(parts.levels, full, vmap, fmap, "loop")
    for l in range(4):
        p, w = parts.levels[l], full[l]
        assert np.array_equal(maps.v[l][p.face_indices], w.face_indices[maps.c[l]])
        assert np.array_equal(maps.c[l], np.concatenate([np.arange(3 * f, 3 * f + 3) for f in maps.f[l]]))
        assert np.array_equal(maps.v[l][p.edges], w.edges[maps.e[l]])
        assert np.array_equal(maps.e[l][p.corner_edge], w.corner_edge[maps.c[l]])


def test_loop_edits_of_a_large_mesh_are_local_with_the_default_limits():
    from viewer.bench import LOOP_SIZE
    mesh = loop_mesh(f"cube_sphere_{LOOP_SIZE}")          # the bench's Loop mesh, 6,912 triangles
    options = Options.create(scheme="loop", level=2)
    edges = mesh_edges(mesh)
    builder = PlanBuilder(mesh)
    before = builder.build(mesh, options)
    for e in (10, 3000, 7000, 10000):
        mesh = set_edges(mesh, edges[[e]], 2.5)
        plan = builder.build(mesh, options)
        assert builder.last_build == "local", builder.why_full
    last = plan.vertex_tables[-1]
    assert isinstance(last, PatchedTable) and last.base is before.vertex_tables[-1]
    assert 0 < last.rows.size < 0.02 * last.num_rows
    check_equal(builder, plan, mesh, options)


def test_a_loop_hole_or_scheme_change_rebuilds_in_full():
    mesh = loop_mesh("cube_sphere_12")
    options = Options.create(scheme="loop", level=2)
    builder = PlanBuilder(mesh)
    builder.build(mesh, options)
    builder.build(dataclasses.replace(mesh, holes=np.array([3], np.int64)), options)
    assert builder.last_build == "full"
    builder.build(mesh, options.with_(scheme="catmark"))
    assert builder.last_build == "full" and builder.topology.scheme == "catmark"
    builder.build(set_edges(mesh, mesh_edges(mesh)[[7]], 2.0), options.with_(scheme="catmark"))
    assert builder.last_build == "local"
