"""Properties of the refinement step (one Catmull-Clark level with creases)."""

import numpy as np
import pytest

from helpers.meshes import cube, grid, random_affine, sharp_cube, two_crease_cube, icosahedron
from viewer.errors import SemisharpError
from viewer.mesh.mesh import Mesh
from viewer.subdiv import rules
from viewer.subdiv.hierarchy import build_hierarchy, level_counts
from viewer.subdiv.refine import RefineOptions, control_level

OPTS = [RefineOptions(), RefineOptions(crease_method="chaikin"), RefineOptions(boundary="edge-only"),
        RefineOptions(smooth_triangles="smooth")]
MESHES = {
    "cube": cube(),
    "two_crease_cube": two_crease_cube(2.5),
    "semisharp_cube": cube({(0, 1): 0.3, (1, 2): 1.7, (2, 3): 4.0, (4, 5): 10.0}, {6: 1.5}),
    "grid": grid(creases={(0, 4): 2.0}),
    "icosahedron": icosahedron({(0, 1): 3.0, (1, 5): 3.0, (0, 5): 3.0}),
}


def refine(mesh, level, opts=RefineOptions()):
    h = build_hierarchy(mesh, opts, level)
    x = mesh.positions
    for t in h.vertex_tables:
        x = t.apply(x)
    return h, x


@pytest.mark.parametrize("name", MESHES)
@pytest.mark.parametrize("opts", OPTS, ids=lambda o: f"{o.crease_method}-{o.boundary}-{o.smooth_triangles}")
def test_rows_sum_to_one(name, opts):
    h = build_hierarchy(MESHES[name], opts, 3)
    for t in h.vertex_tables:
        assert np.allclose(t.row_sums(), 1.0, atol=1e-12)


@pytest.mark.parametrize("name", MESHES)
def test_affine_invariance(name):
    mesh = MESHES[name]
    a, t = random_affine(3)
    _, x = refine(mesh, 3)
    moved = Mesh(**{**mesh.__dict__, "positions": mesh.positions @ a.T + t})
    _, y = refine(moved, 3)
    assert np.allclose(y, x @ a.T + t, atol=1e-12)


def test_sharp_cube_stays_on_the_cube():
    for level in (1, 2, 3, 4):
        _, x = refine(sharp_cube(), level)
        # every vertex lies on the cube's surface: max |coordinate| == 1
        assert np.allclose(np.abs(x).max(axis=1), 1.0, atol=1e-12)
        assert (np.abs(x) <= 1 + 1e-12).all()


def test_mirror_symmetry():
    # the cube with two symmetric creases under the mirror x -> -x (which maps vertex i to its partner)
    mesh = cube({(0, 1): 2.0, (4, 5): 1.5})  # both edges along x: symmetric under x -> -x
    _, x = refine(mesh, 3)
    mirrored = x * np.array([-1, 1, 1])
    d = np.linalg.norm(mirrored[:, None, :] - x[None, :, :], axis=2).min(axis=1)
    assert d.max() < 1e-12


def test_level_counts_formula():
    mesh = icosahedron()
    h = build_hierarchy(mesh, RefineOptions(), 3)
    lvl0 = h.levels[0]
    for level, lvl in enumerate(h.levels):
        v, f, e = level_counts((lvl0.num_vertices, lvl0.num_faces, lvl0.num_edges, lvl0.num_corners), level)
        assert (lvl.num_vertices, lvl.num_faces, lvl.num_edges) == (v, f, e)
        assert v - e + f == 2  # a sphere


def test_child_sharpness_decays_uniformly_and_by_chaikin():
    s = np.float32([2.0, 0.5, 10.0, 0.0, 1.0])
    assert list(rules.decay(s)) == [1.0, 0.0, 10.0, 0.0, 0.0]
    # chaikin at a vertex with another semi-sharp edge of 1: 0.75*2 + 0.25*1 - 1
    out = rules.chaikin_decay(np.float32([2.0]), np.float32([1.0]), np.array([1]))
    assert out[0] == np.float32(0.75) * np.float32(2.0) + np.float32(0.25) - np.float32(1.0)


def test_sharpness_is_float32():
    mesh = cube({(0, 1): 0.1})
    lvl = control_level(mesh, RefineOptions())
    assert lvl.edge_sharpness.dtype == np.float32
    e = np.nonzero(lvl.edge_sharpness == np.float32(0.1))[0]
    assert len(e) == 1 and float(lvl.edge_sharpness[e[0]]) == 0.10000000149011612


def test_fractional_edge_blends_smooth_and_sharp():
    # s = 0.25: edge point = 0.25 * midpoint + 0.75 * smooth point
    mesh = cube({(0, 1): 0.25})
    smooth_h, xs = refine(cube(), 1)
    sharp_h, xh = refine(cube({(0, 1): 10.0}), 1)
    h, x = refine(mesh, 1)
    lvl = h.levels[0]
    e = int(np.nonzero((lvl.edges == [0, 1]).all(axis=1))[0][0])
    row = lvl.num_vertices + lvl.num_faces + e
    mid = 0.5 * (mesh.positions[0] + mesh.positions[1])
    assert np.allclose(x[row], 0.25 * mid + 0.75 * xs[row])


def test_boundary_modes():
    g = grid()
    eac = control_level(g, RefineOptions())
    eo = control_level(g, RefineOptions(boundary="edge-only"))
    corners = [0, 4 * 4 + 0, 3, 4 * 4 + 3]  # grid corners (n=4, m=3): indices i*(m+1)+j
    assert (eac.vertex_sharpness[corners] == 10).all()
    assert (eo.vertex_sharpness == 0).all()
    assert (eac.edge_sharpness[eac.edge_is_boundary] == 10).all()
    none = control_level(g, RefineOptions(boundary="none"))
    # every face touches a boundary vertex in a 4x3 grid except none: interior faces exist?
    assert none.face_holes.sum() == 12 - 2  # all but the 2 faces with no boundary vertex


def test_holes_propagate_to_children():
    mesh = cube(holes=[1])
    h = build_hierarchy(mesh, RefineOptions(), 2)
    assert h.levels[1].face_holes.sum() == 4 and h.levels[2].face_holes.sum() == 16


def test_non_manifold_is_refused_cleanly():
    p = np.zeros((5, 3)); p[:, 0] = np.arange(5)
    mesh = Mesh.from_faces(np.random.default_rng(0).normal(size=(5, 3)), [[0, 1, 2], [0, 1, 3], [0, 1, 4]])
    with pytest.raises(SemisharpError, match="non-manifold"):
        build_hierarchy(mesh, RefineOptions(), 1)
    flipped = Mesh.from_faces(np.random.default_rng(0).normal(size=(4, 3)), [[0, 1, 2], [0, 1, 3]])
    with pytest.raises(SemisharpError, match="orient"):
        build_hierarchy(flipped, RefineOptions(), 1)


def test_memory_budget_refuses_before_allocating(monkeypatch):
    monkeypatch.setenv("SEMISHARP_MEMORY_BUDGET", "1000000")
    with pytest.raises(SemisharpError, match="GiB"):
        build_hierarchy(cube(), RefineOptions(), 6)


def test_crease_on_a_non_edge_is_refused():
    with pytest.raises(SemisharpError, match="not an edge"):
        build_hierarchy(cube({(0, 6): 1.0}), RefineOptions(), 1)


def test_topology_errors_name_the_face_line(tmp_path):
    from viewer.mesh.obj import read_obj
    path = tmp_path / "nm.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nf 1 2 3\nf 1 2 4\nf 2 1 5\n")
    with pytest.raises(SemisharpError, match=rf"^{path}:8: non-manifold edge \(0, 1\) has 3 faces"):
        build_hierarchy(read_obj(path), RefineOptions(), 1)
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n")
    with pytest.raises(SemisharpError, match=rf"^{path}:6: faces on both sides of edge \(0, 1\)"):
        build_hierarchy(read_obj(path), RefineOptions(), 1)
    # two cones touching at vertex 0 (a bow tie of fans)
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv -1 0 0\nv 0 -1 0\nv -1 -1 0\n"
                    "f 1 2 4\nf 1 4 3\nf 1 5 7\nf 1 7 6\n")
    with pytest.raises(SemisharpError, match=rf"^{path}:\d+: non-manifold vertex 0"):
        build_hierarchy(read_obj(path), RefineOptions(), 1)
