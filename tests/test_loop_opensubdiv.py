"""Loop (--scheme loop) against OpenSubdiv's Loop scheme: refined positions, faces, vertex rules, edge
sharpness, limit positions and limit normals.

Golden data: tests/data/osd-golden-loop (OpenSubdiv 3.5.0, Sdc::SCHEME_LOOP, every Loop regression
shape and our own tests/data/loop-shapes (holes, semi-sharp creases and corners), levels 1-3,
uniform and chaikin; see its README).  Vertex orders differ, so vertices are
matched by position; faces are compared as vertex triples up to rotation.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from conftest import TEST_DATA
from helpers.osd_golden import (LOOP_GOLDEN_DIR, RULE_CORNER, RULE_CREASE, RULE_DART, RULE_SMOOTH, golden_cases,
                                load_golden)
from viewer.errors import SemisharpError
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import build_plan, refine_options
from viewer.shading.evaluate import evaluate
from viewer.subdiv.hierarchy import build_hierarchy, scheme_steps

SHAPES = TEST_DATA / "opensubdiv-loop-shapes"
OWN_SHAPES = TEST_DATA / "loop-shapes"
OUR_RULE = {RULE_SMOOTH: 0, RULE_DART: 1, RULE_CREASE: 2, RULE_CORNER: 3}
POSITION_TOL = 1e-6    # times the model size
NORMAL_TOL = 1e-5


def shape(name):
    path = SHAPES / f"{name}.obj"
    return read_obj(str(path if path.exists() else OWN_SHAPES / f"{name}.obj"))


def accepted(name):
    try:
        scheme_steps("loop").control_topology(shape(name))
        return True
    except SemisharpError:
        return False


CASES = golden_cases(directory=LOOP_GOLDEN_DIR)
NAMES = sorted({c[0] for c in CASES})
ACCEPTED = {n for n in NAMES if accepted(n)}
MANIFOLD = [c for c in CASES if c[0] in ACCEPTED]
NONMANIFOLD = [n for n in NAMES if n not in ACCEPTED]


def osd_nonmanifold(name):
    return load_golden(name, 1, "uniform", LOOP_GOLDEN_DIR)["header"].get("nonmanifold", 0) != 0


def test_golden_data_is_present():
    ours = {p.stem for p in OWN_SHAPES.glob("*.obj")}
    assert len(NAMES) == 31 + len(ours) and {p.stem for p in SHAPES.glob("*.obj")} | ours == set(NAMES)
    assert len(MANIFOLD) == (27 + len(ours)) * 6 - 2        # level 3 of loop_pole360 is not kept (size)


def test_exactly_the_non_manifold_shapes_are_refused():
    assert sorted(NONMANIFOLD) == sorted(n for n in NAMES if osd_nonmanifold(n))
    assert len(NONMANIFOLD) == 4


@pytest.mark.parametrize("name", NONMANIFOLD)
def test_non_manifold_shapes_are_refused_cleanly(name):
    with pytest.raises(SemisharpError, match="non-manifold|orient") as err:
        build_plan(shape(name), Options.create(scheme="loop", level=1))
    assert "\n" not in str(err.value) and name in str(err.value)


def match(ours, theirs, tol):
    """(our group per vertex, their group per vertex, max distance): theirs grouped by coincidence,
    ours mapped to the nearest."""
    tree = cKDTree(theirs)
    dist, nearest = tree.query(ours)
    groups = np.arange(len(theirs))
    for i, js in enumerate(tree.query_ball_point(theirs, tol)):
        groups[i] = min(js)
    return groups[nearest], groups, float(dist.max())


def canonical_triangles(offsets, indices, group):
    """The faces as rows of vertex groups, each rotated to start at its smallest entry, sorted."""
    assert (np.diff(offsets) == 3).all()
    t = group[np.asarray(indices)].reshape(-1, 3)
    k = np.argmin(t, axis=1)
    t = t[np.arange(len(t))[:, None], (k[:, None] + np.arange(3)[None, :]) % 3]
    return t[np.lexsort(t.T[::-1])]


def edge_keys(edges, group, n):
    g = np.sort(group[np.asarray(edges)], axis=1)
    return g[:, 0] * np.int64(n) + g[:, 1]


@pytest.mark.parametrize("name,level,method", MANIFOLD, ids=lambda v: str(v))
def test_matches_opensubdiv(name, level, method):
    g = load_golden(name, level, method, LOOP_GOLDEN_DIR)
    assert g["header"]["scheme"] == "loop"
    mesh = shape(name)
    opts = Options.create(scheme="loop", level=level, crease_method=method)
    h = build_hierarchy(mesh, refine_options(opts.resolve_for(mesh)), level)
    plan = build_plan(mesh, opts, h)
    frame = evaluate(plan, mesh.positions)
    size = float(np.linalg.norm(np.ptp(mesh.positions, axis=0)))
    tol = POSITION_TOL * size
    n = frame.positions.shape[0]
    assert n == len(g["positions"])
    ours, theirs, dmax = match(frame.positions, g["positions"], tol)
    assert dmax <= tol, f"refined positions differ by {dmax / size:.2e} (relative)"
    assert np.array_equal(theirs, np.arange(n)) and len(np.unique(ours)) == n   # no coincident vertices: one to one
    j = ours                                  # our vertex i is their vertex j[i]
    # the same faces with the same winding (hole faces left out on both sides)
    assert np.array_equal(canonical_triangles(plan.faces.offsets, plan.faces.indices, ours),
                          canonical_triangles(g["face_offsets"], g["face_indices"], theirs))
    # vertex rules and edge sharpness (every edge of s > 0 and its value) at level N
    assert np.array_equal(plan.rules, np.vectorize(OUR_RULE.get)(g["rule"][j]))
    lvl = h.levels[level]
    sharp = lvl.edge_sharpness > 0
    mine = edge_keys(lvl.edges[sharp], ours, n)
    theirs_keys = edge_keys(g["sharp_edges"], theirs, n)
    assert np.array_equal(np.sort(mine), np.sort(theirs_keys))
    np.testing.assert_array_equal(lvl.edge_sharpness[sharp][np.argsort(mine)],
                                  g["sharp_edge_sharpness"][np.argsort(theirs_keys)].astype(np.float32))
    # limit positions at every vertex
    lim_err = np.linalg.norm(frame.limit_positions - g["limit"][j], axis=1).max()
    assert lim_err <= tol, f"limit positions differ by {lim_err / size:.2e} (relative)"
    # limit normals where OpenSubdiv's are well defined: smooth and dart vertices, boundary creases
    rule = g["rule"][j]
    defined = (plan.vertex_sectors == 0) & (g["valence"][j] >= 3) & np.isfinite(g["normals"][j]).all(axis=1)
    defined &= (rule == RULE_SMOOTH) | (rule == RULE_DART) | ((rule == RULE_CREASE) & g["boundary"][j])
    assert defined.sum() > n // 5
    err = np.linalg.norm(frame.limit_normals[:n] - g["normals"][j], axis=1)
    assert err[defined].max() <= NORMAL_TOL, f"limit normals differ by {err[defined].max():.2e}"
    # interior crease vertices: OpenSubdiv's tangents span the sector from its first sharp edge
    # counter-clockwise to the second; that sector's normal slot must carry the same normal
    interior_crease = (rule == RULE_CREASE) & ~g["boundary"][j] & (plan.vertex_sectors == 2)
    interior_crease &= np.isfinite(g["normals"][j]).all(axis=1)
    if interior_crease.any():
        v = plan.faces.indices         # per drawn face corner: its vertex and its slot
        e = np.linalg.norm(frame.limit_normals[plan.corner_slot] - g["normals"][j][v], axis=1)
        best = np.full(n, np.inf)
        np.minimum.at(best, v, e)
        assert best[interior_crease].max() <= NORMAL_TOL, f"crease sector normals differ by {best[interior_crease].max():.2e}"


@pytest.mark.parametrize("name,level,method", [("loop_icos_semisharp", 2, "chaikin"), ("loop_xord_boundary", 3, "uniform")])
def test_refine_command_matches_opensubdiv(tmp_path, name, level, method):
    """`semisharp refine MESH --scheme loop --level N --crease-method M -o OUT --limit LIM`: the files
    hold OpenSubdiv's refined mesh, limit positions and normals."""
    from viewer import cli

    out, lim = tmp_path / "r.obj", tmp_path / "r.txt"
    path = SHAPES / f"{name}.obj"
    assert cli.main(["refine", str(path), "--scheme", "loop", "--level", str(level), "--crease-method", method,
                     "-o", str(out), "--limit", str(lim)]) == 0
    g = load_golden(name, level, method, LOOP_GOLDEN_DIR)
    refined = read_obj(str(out))
    rows = np.loadtxt(lim)
    size = float(np.linalg.norm(np.ptp(shape(name).positions, axis=0)))
    ours, theirs, dmax = match(refined.positions, g["positions"], POSITION_TOL * size)
    assert dmax <= POSITION_TOL * size and refined.num_vertices == len(g["positions"])
    assert np.array_equal(canonical_triangles(refined.face_offsets, refined.face_indices, ours),
                          canonical_triangles(g["face_offsets"], g["face_indices"], theirs))
    assert np.abs(rows[:, :3] - g["limit"][ours]).max() <= POSITION_TOL * size
    rule = g["rule"][ours]
    defined = (rows[:, 6] == 0) & ((rule == RULE_SMOOTH) | (rule == RULE_DART) | ((rule == RULE_CREASE) & g["boundary"][ours]))
    assert defined.sum() > 0
    assert np.abs(rows[defined, 3:6] - g["normals"][ours][defined]).max() <= NORMAL_TOL
    assert np.array_equal(rows[:, 7].astype(int), np.vectorize(OUR_RULE.get)(rule))
