"""`semisharp refine --backend gpu` against `--backend cpu`, end to end through the command line.

Each case runs `python -m viewer refine MESH ... -o OUT.obj --limit OUT.txt --normals F` twice, with
`--backend cpu` and `--backend gpu` (two subprocesses side by side), parses both OBJ files (v, vn,
f v//vn) and both limit files (x y z nx ny nz k r) and asserts: the same face lines, positions within
1e-5 of the model size (bounding-box diagonal), every per-corner normal within 1e-4, limit positions
within 1e-5 of the size, limit normals within 1e-4, k and r identical.  The GPU computes in float32
(viewer/gpu/pipeline.py); measured worst cases are far inside these tolerances (Suzanne level 3:
positions 5e-8 of the size, normals 2e-5), so no case needs test_gpu_pipeline's float32-conditioning
allowance (normal_sensitivity).

Subprocesses, not cli.main in-process: viewer.api.refine(backend="gpu") creates an EGL context
of its own, leaves it current and never releases it, which breaks later drawing with the process's
shared context (see test_in_process_gpu_refine_keeps_the_shared_context_usable).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO, TEST_DATA
from helpers.gpu import NORMAL_TOL, POSITION_TOL

SHAPES = TEST_DATA / "opensubdiv-shapes"

# id: (where, path, arguments).  where: "shared" (../shared, skipped without it) or "tests".
CASES = {
    "suzanne-L2-limit": ("shared", "data/models/suzanne.obj", "--level 2 --normals limit"),
    "suzanne-L3-blended-limitpos": ("shared", "data/models/suzanne.obj",
                                    "--level 3 --normals blended --positions limit"),
    "ItaPaperGeom5-A-W3": ("shared", "data/paper-models/ItaPaperGeom5.obj",
                           "--level 3 --weights-level 3 --variant A --normals blended"),
    "ItaPaperGeom5-B-W3": ("shared", "data/paper-models/ItaPaperGeom5.obj",
                           "--level 3 --weights-level 3 --variant B --normals blended"),
    "cube4Dart-darts-sharp": ("shared", "data/paper-models/cube4Dart.obj",
                              "--level 3 --darts sharp --normals blended"),
    "dart-edgecorner-darts-sharp": ("tests", "catmark_dart_edgecorner.obj", "--level 3 --darts sharp --normals blended"),
    "dart-edgecorner-subdivided": ("tests", "catmark_dart_edgecorner.obj", "--level 2 --normals subdivided"),
    "chaikin1-chaikin": ("tests", "catmark_chaikin1.obj", "--level 3 --crease-method chaikin --normals subdivided"),
    # fractional sharpness: crease 0.1 and corner 1.4 (cubes_semisharp), creases 2.5 and corner 3.5 (pyramid)
    "cubes-semisharp-limitpos": ("tests", "catmark_cubes_semisharp.obj",
                                 "--level 3 --normals blended --positions limit"),
    "pyramid-creases1-limit": ("tests", "catmark_pyramid_creases1.obj", "--level 3 --normals limit"),
    "inverse-limit-p2": ("tests", "catmark_cube_creases1.obj", "--level 3 --weights inverse-limit --p 2 --normals blended"),
    "ev-bilinear-p0.5": ("tests", "catmark_cube_creases2.obj", "--level 3 --weights ev-bilinear --p 0.5 --normals blended"),
    "ev-W2": ("tests", "catmark_torus_creases1.obj", "--level 2 --weights ev --weights-level 2 --normals blended"),
    "spherical-subdivided": ("tests", "catmark_cube_creases1.obj", "--level 3 --averaging spherical --normals subdivided"),
    "spherical-blended-S2": ("tests", "catmark_cubes_semisharp.obj",
                             "--level 3 --averaging spherical --shading-level 2 --normals blended"),
}


# --------------------------------------------------------------------------- parsing

def parse_obj(path: Path):
    """(positions (n, 3), normals (m, 3), face lines) of a refine OBJ file."""
    v, vn, faces = [], [], []
    with open(path) as fh:
        for line in fh:
            if line.startswith("v "):
                v.append(line.split()[1:4])
            elif line.startswith("vn "):
                vn.append(line.split()[1:4])
            elif line.startswith("f "):
                faces.append(line.rstrip("\n"))
    return np.array(v, float).reshape(-1, 3), np.array(vn, float).reshape(-1, 3), faces


def parse_limit(path: Path):
    """(positions (n, 3), normals (n, 3), k (n,), r (n,)) of a limit file; k and r must be integers."""
    rows = [line.split() for line in open(path) if line.strip()]
    assert all(len(r) == 8 for r in rows), "limit lines have 8 columns"
    a = np.array([r[:6] for r in rows], float).reshape(-1, 6)
    kr = np.array([r[6:] for r in rows], np.int64).reshape(-1, 2)  # int(): fails on "2.0"
    return a[:, :3], a[:, 3:], kr[:, 0], kr[:, 1]


def corner_vertices(faces: list[str]):
    """(vertex index, normal index) per face corner, 1-based as written."""
    toks = [t.split("//") for line in faces for t in line.split()[1:]]
    return np.array([[int(a), int(b)] for a, b in toks], np.int64).reshape(-1, 2)


def interior_valence_2(faces: list[str], n: int) -> set[int]:
    """0-based vertices with exactly two edge neighbours and no boundary edge."""
    from collections import Counter

    edges = Counter()
    for line in faces:
        vs = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
        edges.update(tuple(sorted((a, b))) for a, b in zip(vs, vs[1:] + vs[:1]))
    neighbours = [set() for _ in range(n)]
    boundary = set()
    for (a, b), count in edges.items():
        neighbours[a].add(b), neighbours[b].add(a)
        if count == 1:
            boundary.update((a, b))
    return {v for v in range(n) if len(neighbours[v]) == 2 and v not in boundary}


# --------------------------------------------------------------------------- running

def mesh_path(request, where: str, rel: str) -> Path:
    if where == "shared":
        path = request.getfixturevalue("shared_dir") / rel
    else:
        path = SHAPES / rel
    assert path.exists(), path
    return path


def refine_both(mesh: Path, args: list[str], out: Path):
    """Run refine with both backends side by side; {backend: (obj, limit)} parsed."""
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("SEMISHARP_DEBUG", None)
    procs = {}
    for backend in ("cpu", "gpu"):
        obj, lim = out / f"{backend}.obj", out / f"{backend}.txt"
        cmd = [sys.executable, "-m", "viewer", "refine", str(mesh), *args, "-o", str(obj), "--limit", str(lim),
               "--backend", backend]
        procs[backend] = (subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                           text=True), obj, lim)
    result = {}
    for backend, (proc, obj, lim) in procs.items():
        try:
            _, err = proc.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            pytest.fail(f"refine --backend {backend} timed out")
        assert proc.returncode == 0, f"refine --backend {backend} failed ({proc.returncode}): {err.strip()}"
        result[backend] = (parse_obj(obj), parse_limit(lim))
    return result


def worst(err: np.ndarray):
    """(max, argmax) of per-row errors."""
    return (float(err.max()), int(err.argmax())) if err.size else (0.0, -1)


# --------------------------------------------------------------------------- the comparison

@pytest.mark.parametrize("case", list(CASES))
def test_gpu_backend_matches_cpu(ctx, request, tmp_path, case):
    where, rel, argline = CASES[case]
    mesh = mesh_path(request, where, rel)
    args = argline.split()
    res = refine_both(mesh, args, tmp_path)
    (c_v, c_vn, c_f), (c_lp, c_ln, c_k, c_r) = res["cpu"]
    (g_v, g_vn, g_f), (g_lp, g_ln, g_k, g_r) = res["gpu"]

    # topology: the very same face lines (with the same v//vn indices)
    assert len(c_f) == len(g_f) and len(c_f) > 0
    if c_f != g_f:
        i = next(i for i, (a, b) in enumerate(zip(c_f, g_f)) if a != b)
        pytest.fail(f"face line {i} differs: cpu {c_f[i]!r} gpu {g_f[i]!r}")
    corners = corner_vertices(c_f)
    assert len(c_v) == len(g_v) == len(c_lp) == len(g_lp)
    assert len(c_vn) == len(g_vn) == len(corners)                      # one vn per face corner
    assert (corners[:, 1] == np.arange(1, len(corners) + 1)).all()

    size = float(np.linalg.norm(c_v.max(0) - c_v.min(0)))
    pos_err, pos_at = worst(np.abs(c_v - g_v).max(1) / size)
    lp_err, lp_at = worst(np.abs(c_lp - g_lp).max(1) / size)
    vn_err, vn_at = worst(np.abs(c_vn - g_vn).max(1))
    ln_err, ln_at = worst(np.abs(c_ln - g_ln).max(1))
    print(f"\n  {case}: {len(c_v)} vertices, {len(corners)} corners, {int((c_k > 0).sum())} sharp, "
          f"rules {np.bincount(c_r, minlength=4).tolist()}; max |gpu - cpu|: positions {pos_err:.2e} of size "
          f"{size:.3g} (vertex {pos_at}), limit positions {lp_err:.2e} (vertex {lp_at}), corner normals "
          f"{vn_err:.2e} (corner {vn_at}, vertex {corners[vn_at, 0] - 1 if vn_at >= 0 else -1}), "
          f"limit normals {ln_err:.2e} (vertex {ln_at})")

    positions = "limit" if "--positions" in args and args[args.index("--positions") + 1] == "limit" else "level"
    assert pos_err <= POSITION_TOL, f"{positions} positions off by {pos_err:.2e} of the size at vertex {pos_at}"
    assert lp_err <= POSITION_TOL, f"limit positions off by {lp_err:.2e} of the size at vertex {lp_at}"
    assert vn_err <= NORMAL_TOL, (f"corner normal {vn_at} (vertex {corners[vn_at, 0] - 1}) off by {vn_err:.2e}: "
                                  f"cpu {c_vn[vn_at]} gpu {g_vn[vn_at]}")
    assert ln_err <= NORMAL_TOL, f"limit normal of vertex {ln_at} off by {ln_err:.2e}: cpu {c_ln[ln_at]} gpu {g_ln[ln_at]}"
    bad = np.flatnonzero((c_k != g_k) | (c_r != g_r))
    assert not bad.size, f"k / r differ at vertices {bad[:10]}"

    # the files say what they should: unit normals everywhere, and --positions picks the positions written
    for what, n in (("corner normals", c_vn), ("corner normals", g_vn), ("limit normals", c_ln), ("limit normals", g_ln)):
        assert np.abs(np.linalg.norm(n, axis=1) - 1).max() < 1e-5, f"{what} not unit length"
    if positions == "limit":
        assert np.array_equal(c_v, c_lp)
    else:
        assert not np.allclose(c_v, c_lp)


# --------------------------------------------------------------------------- found on the way

def test_limit_normal_at_interior_valence_2_vertices():
    # their two face-corner normals cancel exactly; the normal there is the sum of the two faces' normals
    from viewer.mesh.obj import read_obj
    from viewer.options import Options
    from viewer.api import refine

    mesh = read_obj(SHAPES / "catmark_val2_interior.obj")
    result = refine(mesh, Options.create(level=2, positions="level"), normals="limit", backend="cpu")
    faces = [" ".join(["f"] + [str(v + 1) for v in result.face_indices[a:b]])
             for a, b in zip(result.face_offsets[:-1], result.face_offsets[1:])]
    val2 = sorted(interior_valence_2(faces, len(result.positions)))
    assert val2, "the shape has interior valence-2 vertices"
    norms = np.linalg.norm(result.limit_normals[val2], axis=1)
    assert (np.abs(norms - 1) < 1e-6).all(), f"|N_L| at interior valence-2 vertices {val2[:8]}: {norms[:8]}"


# --------------------------------------------------------------------------- in-process use

def test_in_process_gpu_refine_keeps_the_shared_context_usable(ctx, tmp_path):
    from viewer import cli
    from viewer.api import render_to_png
    from viewer.mesh.obj import read_obj
    from viewer.options import Options

    mesh_file = SHAPES / "catmark_cube_creases0.obj"
    mesh = read_obj(mesh_file)
    before = render_to_png(mesh, Options.create(level=2), tmp_path / "before.png", size=(80, 60))
    try:
        assert cli.main(["refine", str(mesh_file), "--level", "2", "-o", str(tmp_path / "r.obj"),
                         "--normals", "blended", "--backend", "gpu"]) == 0
        after = render_to_png(mesh, Options.create(level=2), tmp_path / "after.png", size=(80, 60))
        assert np.array_equal(before, after), f"max pixel change {np.abs(before.astype(int) - after).max()}"
    finally:
        ctx.__enter__()  # make the shared context current again for the tests that follow
