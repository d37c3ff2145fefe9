"""The subdivider against OpenSubdiv: refined positions, faces, limit positions and limit normals.

Golden data: tests/data/osd-golden (every regression shape, levels 1-3, uniform and chaikin; see its
README) and tests/data/opensubdiv-reference (OpenSubdiv 3.6.0 for a subset).  Vertex orders differ, so
vertices are matched by position (coincident vertices as groups).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from helpers.osd_golden import RULE_CREASE, RULE_DART, RULE_SMOOTH, golden_cases, load_golden
from viewer.errors import SemisharpError
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import build_plan
from viewer.shading.evaluate import evaluate
from viewer.subdiv.refine import RefineOptions, control_level

DATA = Path(__file__).resolve().parent / "data"
SHAPES = DATA / "opensubdiv-shapes"


def shape(name):
    return read_obj(str(SHAPES / f"{name}.obj"))


def accepted(name):
    """Whether the subdivider takes the shape (non-manifold ones are refused; isolated vertices are fine)."""
    try:
        control_level(shape(name), RefineOptions())
        return True
    except SemisharpError:
        return False


def osd_nonmanifold(name):
    return load_golden(name, 1, "uniform")["header"].get("nonmanifold", 0) != 0


CASES = [c for c in golden_cases() if (SHAPES / f"{c[0]}.obj").exists()]
NAMES = sorted({c[0] for c in CASES})
ACCEPTED = {n for n in NAMES if accepted(n)}
MANIFOLD = [c for c in CASES if c[0] in ACCEPTED]
NONMANIFOLD = [n for n in NAMES if n not in ACCEPTED]


def evaluate_shape(name, level, method):
    mesh = shape(name)
    opts = Options.create(level=level, crease_method=method)
    plan = build_plan(mesh, opts)
    return mesh, plan, evaluate(plan, mesh.positions)


def canonical_faces(offsets, indices, vertex_group):
    out = []
    for f in range(len(offsets) - 1):
        g = [int(vertex_group[i]) for i in indices[offsets[f]:offsets[f + 1]]]
        rots = [tuple(g[k:] + g[:k]) for k in range(len(g))]
        out.append(min(rots))
    return sorted(out)


def match(ours, theirs, tol):
    """Group ids: theirs grouped by coincidence; ours mapped to the nearest group. Returns
    (our group per vertex, their group per vertex, max distance)."""
    tree = cKDTree(theirs)
    dist, nearest = tree.query(ours)
    groups = np.arange(len(theirs))
    for i, js in enumerate(tree.query_ball_point(theirs, tol)):
        groups[i] = min(js)
    return groups[nearest], groups, float(dist.max())


def folded(x, plan):
    """(n,) vertices where the surface folds back onto itself (two incident faces with opposite
    normals, as where the two sheets of val2_back2back meet): no tangent plane exists there."""
    fo, fi = plan.faces.offsets, plan.faces.indices
    fn = np.cross(x[fi[fo[:-1] + 2]] - x[fi[fo[:-1]]], x[fi[fo[:-1] + 3]] - x[fi[fo[:-1] + 1]])
    fn /= np.maximum(np.linalg.norm(fn, axis=1), 1e-300)[:, None]
    face = np.repeat(np.arange(len(fo) - 1), np.diff(fo))
    n = x.shape[0]
    mean = np.zeros((n, 3))
    np.add.at(mean, fi, fn[face])
    lo = np.full(n, 1.0)
    np.minimum.at(lo, fi, np.sum(fn[face] * (mean[fi] / np.maximum(np.linalg.norm(mean[fi], axis=1), 1e-300)[:, None]), axis=1))
    return (lo < 0.0) | (np.linalg.norm(mean, axis=1) < 1e-9)


def test_golden_data_is_present():
    assert len(CASES) >= 80 * 6, "tests/data/osd-golden is incomplete"


def test_only_non_manifold_shapes_are_refused():
    # every shape that OpenSubdiv itself calls manifold is accepted
    assert all(osd_nonmanifold(n) for n in NONMANIFOLD)
    assert len(ACCEPTED) >= 75


@pytest.mark.parametrize("name,level,method", MANIFOLD, ids=lambda v: str(v))
def test_matches_opensubdiv(name, level, method):
    g = load_golden(name, level, method)
    mesh, plan, frame = evaluate_shape(name, level, method)
    size = float(np.linalg.norm(np.ptp(mesh.positions, axis=0)))
    tol = 1e-6 * size
    ours, theirs, dmax = match(frame.positions, g["positions"], tol)
    assert dmax <= tol, f"refined positions differ by {dmax / size:.2e} (relative)"
    assert len(frame.positions) == len(g["positions"])
    # same faces with the same winding
    assert canonical_faces(plan.faces.offsets, plan.faces.indices, ours) == \
        canonical_faces(g["face_offsets"], g["face_indices"], theirs)
    # limit positions at every vertex (coincident vertices: the closest partner of the group)
    tree = cKDTree(g["positions"])
    _, j = tree.query(frame.positions)
    lim_err = np.linalg.norm(frame.limit_positions - g["limit"][j], axis=1)
    for i in np.nonzero(lim_err > tol)[0]:
        members = np.nonzero(theirs == ours[i])[0]
        lim_err[i] = np.linalg.norm(g["limit"][members] - frame.limit_positions[i], axis=1).min()
    lim_err = lim_err.max()
    assert lim_err <= tol, f"limit positions differ by {lim_err / size:.2e} (relative)"
    # limit normals where OpenSubdiv's are well defined
    n = frame.positions.shape[0]
    rule = g["rule"][j]
    defined = (plan.vertex_sectors == 0) & (g["valence"][j] >= 3) & np.isfinite(g["normals"][j]).all(axis=1)
    defined &= (rule == RULE_SMOOTH) | (rule == RULE_DART) | ((rule == RULE_CREASE) & g["boundary"][j])
    # coincident vertices (val2 shapes) have ambiguous partners: compare those only when unique
    _, counts = np.unique(theirs, return_counts=True)
    unique = counts[np.searchsorted(np.unique(theirs), theirs[j])] == 1
    defined &= unique & ~folded(frame.positions, plan)
    err = np.linalg.norm(frame.limit_normals[:n] - g["normals"][j], axis=1)
    # every shape has well-defined normals somewhere, except the two sheets lying on each other
    assert defined.sum() > 0 or name == "catmark_val2_back2back"
    if defined.any():
        assert err[defined].max() <= 1e-5, f"limit normals differ by {err[defined].max():.2e}"


@pytest.mark.parametrize("name", NONMANIFOLD)
def test_non_manifold_shapes_are_refused_cleanly(name):
    with pytest.raises(SemisharpError, match="non-manifold|orient") as err:
        evaluate_shape(name, 1, "uniform")
    assert "\n" not in str(err.value) and name in str(err.value)


REFERENCE = DATA / "opensubdiv-reference"


@pytest.mark.parametrize("path", sorted(REFERENCE.glob("*.refined.obj")) if REFERENCE.exists() else [],
                         ids=lambda p: p.name)
def test_matches_opensubdiv_3_6_reference(path):
    stem = path.name[: -len(".refined.obj")]
    parts = stem.split(".")
    name, level = parts[0], int(parts[1][1:])
    method = "chaikin" if "chaikin" in parts else "uniform"
    mesh, plan, frame = evaluate_shape(name, level, method)
    ref = read_obj(str(path))
    lim = np.loadtxt(str(path).replace(".refined.obj", ".limit.txt"))
    size = float(np.linalg.norm(np.ptp(mesh.positions, axis=0)))
    tree = cKDTree(ref.positions)
    d, j = tree.query(frame.positions)
    assert d.max() <= 1e-6 * size
    assert np.linalg.norm(frame.limit_positions - lim[j, :3], axis=1).max() <= 1e-6 * size
    ok = (plan.vertex_sectors == 0) & (plan.rules < 3)
    n = frame.positions.shape[0]
    assert np.linalg.norm(frame.limit_normals[:n][ok] - lim[j][ok, 3:], axis=1).max() <= 1e-5
