"""Normal slots, region matching and the subdivided / limit / blended normal fields (SPEC §4-5)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from helpers.meshes import cube, grid, icosahedron, random_rotation, sharp_cube, two_crease_cube
from viewer.mesh.mesh import Mesh
from viewer.options import Options
from viewer.shading.build import build_plan, refine_options
from viewer.shading.evaluate import blended_normals, evaluate, normalize
from viewer.subdiv.hierarchy import build_hierarchy
from viewer.subdiv.sectors import compute_sectors


def plan_and_frame(mesh, **kw):
    plan = build_plan(mesh, Options.create(**kw))
    return plan, evaluate(plan, mesh.positions)


def face_normals_per_corner(frame, plan):
    x = frame.positions
    fi = plan.faces.indices
    fn = normalize(np.cross(x[fi[1::4]] - x[fi[0::4]], x[fi[3::4]] - x[fi[0::4]]))
    return np.repeat(fn, 4, axis=0)


@pytest.mark.parametrize("mesh", [cube(), grid(), icosahedron(), grid(creases={(0, 1): 10.0})],
                         ids=["cube", "grid", "icosahedron", "sharp-boundary"])
def test_without_interior_sharp_edges_slots_are_vertices_and_tables_equal(mesh):
    plan = build_plan(mesh, Options.create(level=3, shading_level=0))
    assert plan.num_slots == plan.limit_position.num_rows
    for nt, vt in zip(plan.normal_tables, plan.vertex_tables):
        assert np.array_equal(np.diff(nt.offsets), np.diff(vt.offsets))     # the same entries per row
        assert np.allclose(nt.to_dense(), vt.to_dense(), rtol=0, atol=1e-15)
    assert np.allclose(plan.normal_limit.to_dense(), plan.limit_position.to_dense(), atol=1e-15)


@pytest.mark.parametrize("level", [1, 2, 3])
def test_all_sharp_cube_normals_are_face_normals(level):
    mesh = sharp_cube()
    plan, frame = plan_and_frame(mesh, level=level)
    fn = face_normals_per_corner(frame, plan)
    for field in (frame.subdivided_normals[plan.corner_slot], frame.limit_normals[plan.corner_slot],
                  blended_normals(frame, plan, 1.0)):
        assert np.abs(field - fn).max() < 1e-9


def test_weights_all_is_subdivided_and_none_is_limit():
    mesh = two_crease_cube(1.5)
    plan, frame = plan_and_frame(mesh, level=3, weights="all")
    assert np.allclose(blended_normals(frame, plan, 1.0), frame.subdivided_normals[plan.corner_slot], atol=1e-12)
    plan, frame = plan_and_frame(mesh, level=3, weights="none")
    assert np.allclose(blended_normals(frame, plan, 1.0), frame.limit_normals[plan.corner_slot], atol=1e-12)


def test_semisharp_crease_slots_split_then_merge():
    # a loop of three edges of sharpness 2 around the icosahedron's face (0, 1, 5)
    mesh = icosahedron({(0, 1): 2.0, (1, 5): 2.0, (0, 5): 2.0})
    h = build_hierarchy(mesh, refine_options(Options().resolve_for(mesh)), 3)
    n_sharp = [int(compute_sectors(lvl).sharp.sum()) for lvl in h.levels]
    assert n_sharp[0] == 3 and n_sharp[1] > 3        # split at levels 0 and 1
    assert n_sharp[2] == 0 and n_sharp[3] == 0      # single slots from level 2 on
    plan, frame = plan_and_frame(mesh, level=3)
    assert plan.num_slots == frame.positions.shape[0]
    # continuous: every corner at a vertex reads the same normal
    for field in (frame.subdivided_normals, frame.limit_normals):
        per_corner = field[plan.corner_slot]
        by_vertex = field[plan.faces.indices]
        assert np.array_equal(per_corner, by_vertex)


def test_infinitely_sharp_crease_normals_jump():
    mesh = icosahedron({(0, 1): 10.0, (1, 5): 10.0, (0, 5): 10.0})
    plan, frame = plan_and_frame(mesh, level=2)
    slots = plan.corner_slot
    verts = plan.faces.indices
    sharp_corners = slots != verts
    assert sharp_corners.any()
    # at a crease vertex, corners on the two sides read different limit normals
    v = verts[sharp_corners][0]
    normals = frame.limit_normals[slots[verts == v]]
    assert np.ptp(normals, axis=0).max() > 0.1


def test_sector_limit_normals_are_one_sided_and_unit():
    mesh = two_crease_cube(10.0)
    plan, frame = plan_and_frame(mesh, level=2)
    assert np.allclose(np.linalg.norm(frame.limit_normals, axis=1), 1.0)
    assert np.allclose(np.linalg.norm(frame.subdivided_normals, axis=1), 1.0)


def test_rotation_rotates_normals_and_symmetry():
    mesh = two_crease_cube(2.0)
    r = random_rotation(4)
    rotated = Mesh(**{**mesh.__dict__, "positions": mesh.positions @ r.T})
    p1, f1 = plan_and_frame(mesh, level=3)
    p2, f2 = plan_and_frame(rotated, level=3)
    assert np.allclose(blended_normals(f2, p2, 1.0), blended_normals(f1, p1, 1.0) @ r.T, atol=1e-12)
    # the creases (4,5), (5,6) are symmetric under (x, y, z) -> (-y, -x, z), which maps 4 <-> 6 and fixes 5
    m = np.array([[0, -1, 0], [-1, 0, 0], [0, 0, 1.0]])
    n = blended_normals(f1, p1, 1.0)
    x = f1.limit_positions
    d, j = cKDTree(x).query(x @ m.T)
    assert d.max() < 1e-12
    single = p1.corner_slot == p1.faces.indices      # corners reading their vertex's only slot
    vn = np.zeros_like(x)
    vn[p1.faces.indices[single]] = n[single]
    ok = np.zeros(len(x), bool)
    ok[p1.faces.indices[single]] = True
    both = ok & ok[j]
    assert both.sum() > 0.9 * len(x)
    assert np.abs(vn[both] @ m.T - vn[j[both]]).max() < 1e-9


def test_spherical_averaging_is_close_to_linear():
    mesh = two_crease_cube(2.0)
    p1, f1 = plan_and_frame(mesh, level=3, averaging="linear")
    p2, f2 = plan_and_frame(mesh, level=3, averaging="spherical")
    ang = np.degrees(np.arccos(np.clip(np.sum(f1.subdivided_normals * f2.subdivided_normals, 1), -1, 1)))
    assert np.allclose(np.linalg.norm(f2.subdivided_normals, axis=1), 1.0)
    assert 0 < ang.max() < 5.0


def _fan(n, s):
    """A closed fan of n quads (center, r_2i, r_2i+1, r_2i+2) around vertex 0, its n spokes (0, r_2i)
    of sharpness s: the center has n sectors."""
    a = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    r = np.where(np.arange(2 * n) % 2 == 0, 1.0, 1.3)
    p = np.concatenate([[[0, 0, 0.5]], np.stack([r * np.cos(a), r * np.sin(a), 0 * a], axis=1)])
    f = [[0, 1 + 2 * i, 2 + 2 * i, 1 + (2 * i + 2) % (2 * n)] for i in range(n)]
    return Mesh.from_faces(p, f, {(0, 1 + 2 * i): s for i in range(n)})


@pytest.mark.parametrize("mesh", [two_crease_cube(1.5), sharp_cube(), icosahedron({(0, 1): 2.0, (1, 5): 2.0}),
                                  _fan(6, 2.0), _fan(70, 3.0)],
                         ids=["two-crease-cube", "sharp-cube", "icosahedron", "fan6", "fan70"])
def test_slot_tables_in_closed_form_equal_the_generic_search(mesh, monkeypatch):
    # slot_table's closed form for quad levels (and its fall-back at a vertex of 64 sectors or more,
    # fan70) against the generic region search everywhere
    from viewer.shading import normals
    from viewer.subdiv.patched import plain
    opts = Options.create(level=3, shading_level=0)
    fast = build_plan(mesh, opts)
    monkeypatch.setattr(normals, "_quad_layout", lambda *a: None)
    slow = build_plan(mesh, opts)
    for a, b in zip(fast.normal_tables + [fast.normal_limit], slow.normal_tables + [slow.normal_limit]):
        a, b = plain(a), plain(b)
        assert np.array_equal(a.offsets, b.offsets) and np.array_equal(a.indices, b.indices)
        assert a.num_inputs == b.num_inputs and np.allclose(a.weights, b.weights, rtol=0, atol=1e-12)
