"""Limit normals of crease sectors of a single face (the crease turns inside that face).

There the one-sided limit tangent plane is the osculating plane of the crease curve, spanned by
e0 - e1 and e0 + e1 - 2 v (e0, e1 the crease neighbours): the same plane at every level, and, for a
crease that is infinitely sharp from the control mesh on, the plane of the control face's corner at
v.  The face's own normal replaces it only where the crease runs straight through v.  Checked here:
the rule itself (numpy and GLSL), `refine --normals limit` at levels 1, 2, 3 (shipped OpenSubdiv
shapes, the authors' models from ../shared), OpenSubdiv's own limit normals, the straight-crease
fallback and the orientation at an angle above 180 degrees on small synthetic meshes, and the GPU
backend against numpy.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.spatial import cKDTree

from conftest import REPO, TEST_DATA
from helpers.osd_golden import golden_cases, load_golden
from viewer import api, cli
from viewer.mesh.mesh import Mesh
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import build_plan
from viewer.shading.evaluate import evaluate
from viewer.shading import limit_normals as limit

SHAPES = TEST_DATA / "opensubdiv-shapes"
PAPER_MODELS = {"Fandisk4": 4, "RockerArm": 18, "cube2and5": 4, "ItaPaperGeom5": 4}   # one-face sectors
ANGLE_TOL = 1e-4     # radians, between levels and against the exact plane
NORMAL_TOL = 1e-4    # GPU against numpy, as tests/test_gpu_pipeline.py
LEVELS = (1, 2, 3)


# --------------------------------------------------------------------------- helpers

def _sharpened_line(line: str) -> str:
    """A `t crease`, `fs` or `as` line with every sharpness > 0 made 10 (infinitely sharp)."""
    words = line.split()
    ten = lambda w: "10" if float(w) > 0 else w
    if words[:2] == ["t", "crease"]:
        ni, nf = (int(x) for x in words[2].split("/")[:2])
        return " ".join(words[:3 + ni] + [ten(w) for w in words[3 + ni:3 + ni + nf]] + words[3 + ni + nf:])
    if words[:1] == ["fs"]:
        return " ".join(["fs"] + [ten(w) for w in words[1:]])
    if words[:1] == ["as"]:
        return " ".join(words[:2] + [ten(w) for w in words[2:]])
    return line


def infinitely_sharp(path, tmp_path) -> Mesh:
    """The OBJ at ``path`` read with every crease made infinitely sharp (the reader keeps only edges
    of sharpness > 0, so every crease edge of the result is infinitely sharp)."""
    lines = open(path, encoding="utf-8-sig").read().splitlines()
    out = tmp_path / f"sharp-{path.name}"
    out.write_text("\n".join(_sharpened_line(ln) for ln in lines) + "\n")
    mesh = read_obj(str(out))
    assert len(mesh.crease_edges) > 0
    return mesh


def angle(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def sharp_edges(mesh: Mesh) -> set:
    """Edges (i < j) on the boundary or tagged sharp (the reader keeps only sharpness > 0)."""
    fo, fi = mesh.face_offsets, mesh.face_indices
    count: dict = {}
    for f in range(mesh.num_faces):
        vs = fi[fo[f]:fo[f + 1]]
        for a, b in zip(vs, np.roll(vs, -1)):
            key = (int(min(a, b)), int(max(a, b)))
            count[key] = count.get(key, 0) + 1
    sharp = {k for k, n in count.items() if n == 1}
    sharp |= {(int(min(a, b)), int(max(a, b))) for a, b in mesh.crease_edges}
    return sharp


def one_face_sectors(mesh: Mesh, rules: np.ndarray) -> list:
    """(v, control face, next, prev) for every control face corner whose two edges are sharp at a
    crease vertex v: a crease sector of that one face."""
    sharp = sharp_edges(mesh)
    fo, fi = mesh.face_offsets, mesh.face_indices
    out = []
    for f in range(mesh.num_faces):
        vs = [int(x) for x in fi[fo[f]:fo[f + 1]]]
        for i, v in enumerate(vs):
            nxt, prv = vs[(i + 1) % len(vs)], vs[i - 1]
            if rules[v] == 2 and (min(v, nxt), max(v, nxt)) in sharp and (min(v, prv), max(v, prv)) in sharp:
                out.append((v, f, nxt, prv))
    return out


def refine_levels(mesh: Mesh, boundary=None, backend="cpu", normals="limit", levels=LEVELS):
    kw = {} if boundary is None else {"boundary": boundary}
    return [api.refine(mesh, Options.create(level=l, **kw), normals=normals, backend=backend) for l in levels]


def corner_at(refined: list, control_corner: int, v: int) -> list:
    """The face-corner index at v, at each refined level, of the face that descends from control
    corner ``control_corner`` (child faces: one per parent corner, in corner order; vertex v keeps its
    index, see viewer/subdiv/refine.py)."""
    out, face = [], control_corner
    for i, r in enumerate(refined):
        if i > 0:
            prev = refined[i - 1]
            corners = np.arange(prev.face_offsets[face], prev.face_offsets[face + 1])
            face = int(corners[prev.face_indices[corners] == v][0])
        corners = np.arange(r.face_offsets[face], r.face_offsets[face + 1])
        hit = corners[r.face_indices[corners] == v]
        assert len(hit) == 1, "the descendant face does not hold the vertex"
        out.append(int(hit[0]))
    return out


def control_corner(mesh: Mesh, f: int, v: int) -> int:
    corners = np.arange(mesh.face_offsets[f], mesh.face_offsets[f + 1])
    return int(corners[mesh.face_indices[corners] == v][0])


def newell(points: np.ndarray) -> np.ndarray:
    return np.cross(points, np.roll(points, -1, axis=0)).sum(axis=0)


def exact_normal(mesh: Mesh, v: int, f: int, nxt: int, prv: int) -> np.ndarray:
    """The plane of the crease polygon at v in the control mesh, turned to the control face's side."""
    p = mesh.positions
    n = np.cross(p[nxt] - p[v], p[prv] - p[v])
    face = p[mesh.face_indices[mesh.face_offsets[f]:mesh.face_offsets[f + 1]]]
    return n if n @ newell(face) >= 0 else -n


def check_levels(mesh: Mesh, boundary=None, expect_sectors=None):
    """Every one-face crease sector at a control vertex: the same N_L at levels 1, 2, 3 and equal to
    the exact plane.  Returns the number of sectors checked and the largest angles."""
    refined = refine_levels(mesh, boundary)
    assert len(refined[0].face_indices) == 4 * len(mesh.face_indices)   # no hole faces: one child per corner
    sectors = one_face_sectors(mesh, refined[0].rules)
    if expect_sectors is not None:
        assert len(sectors) == expect_sectors
    worst_levels = worst_exact = 0.0
    for v, f, nxt, prv in sectors:
        corners = corner_at(refined, control_corner(mesh, f, v), v)
        normals = np.array([r.corner_normals[c] for r, c in zip(refined, corners)])
        assert np.allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)
        between = max(angle(normals[i], normals[j]) for i in range(3) for j in range(i + 1, 3))
        exact = angle(normals, exact_normal(mesh, v, f, nxt, prv)[None, :]).max()
        worst_levels, worst_exact = max(worst_levels, between), max(worst_exact, exact)
        assert between <= ANGLE_TOL, f"vertex {v}, face {f}: N_L differs by {between:.2e} rad between levels"
        assert exact <= ANGLE_TOL, f"vertex {v}, face {f}: N_L is {exact:.2e} rad off the crease's plane"
        # --limit: a vertex whose only sector is this face has it as its regular slot
        if refined[0].vertex_sectors[v] == 0:
            for r, c in zip(refined, corners):
                assert np.allclose(r.limit_normals[v], r.corner_normals[c], atol=1e-12)
    return len(sectors), worst_levels, worst_exact


# --------------------------------------------------------------------------- the rule

def test_rule_keeps_every_other_slot():
    """Slots with only tangents or only a corner sum: exactly the former normalize(normalize(t1 x t2)
    + normalize(cc)); ill-conditioned tangents are kept."""
    rng = np.random.default_rng(4)
    t1, t2, cc = (rng.normal(size=(300, 3)) for _ in range(3))
    t1[:100] = t2[:100] = 0.0      # corner-rule slots
    cc[100:] = 0.0                 # smooth / crease slots
    t2[200:] = t1[200:] + 1e-9 * rng.normal(size=(100, 3))   # nearly parallel tangents
    t1[150], t2[150] = 0.0, 0.0    # no tangents, no corner sum
    cc[150] = 0.0
    got = limit.limit_normals(t1, t2, cc)

    def unit(x):
        n = np.linalg.norm(x, axis=1, keepdims=True)
        return x / np.where(n > 0, n, 1)

    old = unit(unit(np.cross(t1, t2)) + unit(cc))
    np.testing.assert_allclose(got, old, rtol=0, atol=1e-12)
    assert np.allclose(np.linalg.norm(got[200:], axis=1), 1.0)
    assert not got[150].any()


def test_rule_one_face_sector():
    """Both present: the tangent cross, on the corner sum's side; the corner sum where the cross is
    negligible against |t1|^2 + |t2|^2."""
    t1 = np.array([[1.0, 0, 0]] * 5)
    t2 = np.array([[0, 0.3, 0], [0, -0.3, 0], [0, 0.3, 0], [1e-4, 1e-4, 0], [0, 0, 0]])
    cc = np.array([[0, 0.5, 1.0], [0, 0.5, 1.0], [0, 0.5, -1.0], [0, 1.0, 1.0], [0, 1.0, 1.0]])
    got = limit.limit_normals(t1, t2, cc)
    s = 1 / np.sqrt(2)
    np.testing.assert_allclose(got, [[0, 0, 1], [0, 0, 1], [0, 0, -1], [0, s, s], [0, s, s]], atol=1e-15)
    # the threshold: |t1 x t2| = y against |t1|^2 + |t2|^2 = 1 + y^2
    for k, want in ((1.01, [0, 0, 1]), (0.99, [0, s, s])):
        t2b = np.array([[0, k * limit.FLAT_CREASE, 0]])
        np.testing.assert_allclose(limit.limit_normals(t1[:1], t2b, cc[3:4]), [want], atol=1e-12)


def test_shader_threshold_is_the_reference_one():
    text = (REPO / "shaders" / "limit_normals.comp").read_text()
    found = re.findall(r"const\s+float\s+FLAT_CREASE\s*=\s*([0-9.eE+-]+)\s*;", text)
    assert found and float(found[0]) == limit.FLAT_CREASE


def test_limit_normals_kernel_follows_the_rule(ctx):
    """shaders/limit_normals.comp on every kind of slot, including both branches of one-face sectors."""
    from helpers.gpu import run_limit_normals_kernel

    rng = np.random.default_rng(13)
    n = 800
    t1, t2, cc = (rng.normal(size=(n, 3)) for _ in range(3))
    t1[:100] = t2[:100] = 0.0                       # corner rule
    cc[100:300] = 0.0                               # tangents only
    # one-face sectors: a crease turning by a in the plane of t1, t2 (straight ones have a = 0)
    a = np.concatenate([np.zeros(100), rng.uniform(1e-5, 1e-4, 100), rng.uniform(0.01, 1.0, 300)])
    t1[300:] = rng.normal(size=(500, 3))
    side = np.cross(t1[300:], rng.normal(size=(500, 3)))
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    t2[300:] = 3 * np.linalg.norm(t1[300:], axis=1, keepdims=True) * np.tan(a)[:, None] * side
    expected = limit.limit_normals(t1, t2, cc)
    got = run_limit_normals_kernel(ctx, t1, t2, cc)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-5)
    unit_cc = cc[300:500] / np.linalg.norm(cc[300:500], axis=1, keepdims=True)
    np.testing.assert_allclose(got[300:500], unit_cc, rtol=0, atol=1e-5)   # straight or below the threshold


# --------------------------------------------------------------------------- refine --normals limit, levels 1-3

SHIPPED = [("catmark_single_crease", "edge-only", 4), ("catmark_inf_crease0", None, 1),
           ("catmark_inf_crease0", "edge-only", 5), ("catmark_inf_crease1", "edge-only", 24),
           ("catmark_car", None, 12), ("catmark_val2_interior", None, 6)]


@pytest.mark.parametrize("name,boundary,count", SHIPPED, ids=lambda v: str(v))
def test_shipped_shapes_same_at_every_level(tmp_path, name, boundary, count):
    mesh = infinitely_sharp(SHAPES / f"{name}.obj", tmp_path)
    check_levels(mesh, boundary, expect_sectors=count)


@pytest.mark.parametrize("name", PAPER_MODELS)
def test_paper_models_same_at_every_level(tmp_path, shared_dir, name):
    mesh = infinitely_sharp(shared_dir / "data" / "paper-models" / f"{name}.obj", tmp_path)
    check_levels(mesh, expect_sectors=PAPER_MODELS[name])


def test_catmark_single_crease_corners_through_the_cli(tmp_path):
    """The boundary corners of catmark_single_crease under edge-only, from the OBJ that `semisharp
    refine --normals limit` writes (f v//vn): one normal at every level, the crease's plane; the
    face normal there (the former N_L) is far from it."""
    src = tmp_path / "single_crease.obj"
    src.write_text("\n".join(map(_sharpened_line, (SHAPES / "catmark_single_crease.obj").read_text().splitlines())))
    mesh = read_obj(str(src))
    outputs = []
    for level in LEVELS:
        out = tmp_path / f"l{level}.obj"
        assert cli.main(["refine", str(src), "--level", str(level), "--boundary", "edge-only",
                         "--normals", "limit", "-o", str(out)]) == 0
        lines = out.read_text().splitlines()
        v = np.array([[float(x) for x in ln.split()[1:]] for ln in lines if ln.startswith("v ")])
        vn = np.array([[float(x) for x in ln.split()[1:]] for ln in lines if ln.startswith("vn ")])
        faces = [[tuple(int(t) - 1 for t in tok.split("//")) for tok in ln.split()[1:]]
                 for ln in lines if ln.startswith("f ")]
        outputs.append((v, vn, faces))
    corners = [v for v in range(mesh.num_vertices) if np.sum(mesh.face_indices == v) == 1]
    assert len(corners) == 4
    face_normal_off = 0.0
    for v in corners:
        c = int(np.nonzero(mesh.face_indices == v)[0][0])
        f = int(np.searchsorted(mesh.face_offsets, c, side="right") - 1)
        vs = [int(x) for x in mesh.face_indices[mesh.face_offsets[f]:mesh.face_offsets[f + 1]]]
        i = vs.index(v)
        want = exact_normal(mesh, v, f, vs[(i + 1) % len(vs)], vs[i - 1])
        for level, (pos, vn, faces) in zip(LEVELS, outputs):
            (face,) = [fc for fc in faces if v in [u for u, _ in fc]]
            (n,) = [vn[k] for u, k in face if u == v]
            assert angle(n, want) <= ANGLE_TOL, f"corner {v}, level {level}"
            if level == 2:
                face_normal_off = max(face_normal_off, angle(newell(pos[[u for u, _ in face]]), want))
    assert face_normal_off > np.radians(13)   # corners 0 and 20: 13.4 degrees


def test_interior_valence_2_crease_vertex(tmp_path):
    """catmark_val2_interior: an interior crease vertex with two faces has two one-face sectors on
    the same crease, whose normals are opposite; its own normal (`--limit`) is that of its faces."""
    mesh = read_obj(str(SHAPES / "catmark_val2_interior.obj"))
    found = 0
    for r in refine_levels(mesh):
        for v in np.nonzero((r.rules == 2) & (r.vertex_sectors == 2))[0]:
            corners = np.nonzero(r.face_indices == v)[0]
            if len(corners) != 2:
                continue
            found += 1
            n = r.corner_normals[corners]
            assert np.allclose(n[0], -n[1], atol=1e-12)
            faces = np.searchsorted(r.face_offsets, corners, side="right") - 1
            area = sum(newell(r.positions[r.face_indices[r.face_offsets[f]:r.face_offsets[f + 1]]]) for f in faces)
            assert angle(r.limit_normals[v], area) <= 1e-12
    assert found >= 3


# --------------------------------------------------------------------------- OpenSubdiv's limit normals

GOLDEN_SHAPES = ["catmark_car", "catmark_inf_crease0", "catmark_val2_interior", "catmark_tent", "catmark_bishop",
                 "catmark_rook", "catmark_fvar_project0", "catmark_pyramid_creases2", "catmark_edgeonly",
                 "catmark_cubes_semisharp", "catmark_hole_test3"]


@pytest.mark.parametrize("name,level,method", golden_cases(GOLDEN_SHAPES, methods=["uniform"]), ids=lambda v: str(v))
def test_opensubdiv_normal_is_one_of_the_sectors(name, level, method):
    """At a crease vertex with a one-face sector OpenSubdiv evaluates the tangents of one side: its
    normal is one of the vertex's sector normals (boundary corners: the only one)."""
    mesh = read_obj(str(SHAPES / f"{name}.obj"))
    g = load_golden(name, level, method)
    plan = build_plan(mesh, Options.create(level=level, crease_method=method))
    frame = evaluate(plan, mesh.positions)
    _, j = cKDTree(g["positions"]).query(frame.positions)
    slots, uses = np.unique(plan.corner_slot, return_counts=True)
    vert = plan.faces.indices
    one = np.isin(plan.corner_slot, slots[uses == 1]) & (plan.rules[vert] == 2)
    checked = 0
    for v in np.unique(vert[one]):
        want = g["normals"][j[v]]
        assert np.isfinite(want).all()
        mine = frame.limit_normals[np.unique(plan.corner_slot[vert == v])]
        err = np.linalg.norm(mine - want, axis=1).min()
        assert err <= 1e-9, f"vertex {v}: OpenSubdiv's normal is {err:.2e} from every sector normal"
        checked += 1
    assert checked > 0


# --------------------------------------------------------------------------- synthetic meshes

def rotation(seed=3):
    q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    return q * np.sign(np.linalg.det(q))


def straight_crease_mesh(interior: bool, bend: float = 0.0):
    """A hexagon A V B r2 r1 r0 whose side A V B runs straight through V (a 180-degree angle there;
    ``bend`` moves V into the face), under two rows of non-planar quads; rotated and moved off the
    origin so that no coordinate is exact.  interior: two quads below A V B, A V and V B creases.
    Returns the mesh and V."""
    rng = np.random.default_rng(1)
    pts = [(0, 0, 0), (1, bend, 0), (2, 0, 0)]
    rows = [[3 + 3 * j + i for i in range(3)] for j in range(3)]
    for j in range(3):
        pts += [(i, j + 1, 0.3 * rng.standard_normal()) for i in range(3)]
    faces = [[0, 1, 2, rows[0][2], rows[0][1], rows[0][0]]]
    for j in range(2):
        faces += [[rows[j][i], rows[j][i + 1], rows[j + 1][i + 1], rows[j + 1][i]] for i in range(2)]
    creases = None
    if interior:
        below = [len(pts) + i for i in range(3)]
        pts += [(i, -1, 0.3 * rng.standard_normal()) for i in range(3)]
        faces += [[below[0], below[1], 1, 0], [below[1], below[2], 2, 1]]
        creases = {(0, 1): 10.0, (1, 2): 10.0}
    p = np.array(pts, float) @ rotation().T * 7.0 + [120.0, -35.0, 8.0]
    return Mesh.from_faces(p, faces, creases=creases), 1


def corner_neighbours(r, c):
    """The positions of the next and the previous vertex of face corner c of a refined mesh."""
    face = np.searchsorted(r.face_offsets, c, side="right") - 1
    lo, hi = r.face_offsets[face], r.face_offsets[face + 1]
    return r.positions[r.face_indices[lo + (c - lo + 1) % (hi - lo)]], r.positions[r.face_indices[lo + (c - lo - 1) % (hi - lo)]]


def v_corner_in_hexagon(mesh, refined, v):
    return corner_at(refined, control_corner(mesh, 0, v), v)


@pytest.mark.parametrize("interior", [False, True])
def test_straight_crease_uses_the_face_normal(interior):
    mesh, v = straight_crease_mesh(interior)
    refined = refine_levels(mesh, "edge-only", levels=(1, 2, 3, 4))
    assert refined[0].rules[v] == 2
    for r, c in zip(refined, v_corner_in_hexagon(mesh, refined, v)):
        face = np.searchsorted(r.face_offsets, c, side="right") - 1
        pts = r.positions[r.face_indices[r.face_offsets[face]:r.face_offsets[face + 1]]]
        want = newell(pts)
        assert angle(r.corner_normals[c], want) <= 1e-9
        # the crease through V at level L is straight to round-off: no plane of its own
        e0, e1 = corner_neighbours(r, c)
        x = r.positions[v]
        assert np.linalg.norm(np.cross(e0 - x, e1 - x)) <= 1e-12 * np.linalg.norm(e0 - e1) ** 2


@pytest.mark.parametrize("bend", [0.01, -0.01])
@pytest.mark.parametrize("interior", [False, True])
def test_slightly_bent_crease_keeps_its_plane(interior, bend):
    """A turn of about 1 degree (V moved into the face: an angle above 180 degrees there; or out of
    it) is far above the threshold: the crease's plane, not the face's."""
    mesh, v = straight_crease_mesh(interior, bend=bend)
    refined = refine_levels(mesh, "edge-only")
    want = exact_normal(mesh, v, 0, 2, 0)
    for r, c in zip(refined, v_corner_in_hexagon(mesh, refined, v)):
        assert angle(r.corner_normals[c], want) <= 1e-9
        face = np.searchsorted(r.face_offsets, c, side="right") - 1
        pts = r.positions[r.face_indices[r.face_offsets[face]:r.face_offsets[face + 1]]]
        assert angle(newell(pts), want) > 0.01   # the face normal is a different answer


def reflex_quad():
    """A planar quad with an angle above 180 degrees at vertex 3 (all four corners are one-face
    crease sectors under edge-only)."""
    return Mesh.from_faces([(0, 0, 0), (2, 0, 0), (2, 2, 0), (1.2, 1.0, 0)], [[0, 1, 2, 3]])


def test_angle_above_180_degrees_faces_its_own_way():
    for r in refine_levels(reflex_quad(), "edge-only"):
        np.testing.assert_allclose(r.corner_normals, np.tile([0, 0, 1.0], (len(r.corner_normals), 1)), atol=1e-12)


# --------------------------------------------------------------------------- GPU == numpy

def assert_backends_agree(mesh, boundary=None, levels=LEVELS, normals=("limit", "blended")):
    for field in normals:
        cpu = refine_levels(mesh, boundary, "cpu", field, levels)
        gpu = refine_levels(mesh, boundary, "gpu", field, levels)
        for level, a, b in zip(levels, cpu, gpu):
            np.testing.assert_allclose(b.corner_normals, a.corner_normals, rtol=0, atol=NORMAL_TOL,
                                       err_msg=f"--normals {field}, level {level}")
            np.testing.assert_allclose(b.limit_normals, a.limit_normals, rtol=0, atol=NORMAL_TOL,
                                       err_msg=f"--limit normals, level {level}")


@pytest.mark.parametrize("name,boundary", [("catmark_single_crease", "edge-only"), ("catmark_inf_crease1", "edge-only"),
                                           ("catmark_inf_crease0", None)])
def test_gpu_equals_numpy_shipped(ctx, tmp_path, name, boundary):
    assert_backends_agree(infinitely_sharp(SHAPES / f"{name}.obj", tmp_path), boundary)


@pytest.mark.parametrize("name", PAPER_MODELS)
def test_gpu_equals_numpy_paper_models(ctx, tmp_path, shared_dir, name):
    """Levels 1 and 2: the crease's plane is a second difference of level-L positions, and its float32
    error grows about fourfold a level (RockerArm's corners: 1.6e-4 at level 3, over NORMAL_TOL)."""
    mesh = infinitely_sharp(shared_dir / "data" / "paper-models" / f"{name}.obj", tmp_path)
    assert_backends_agree(mesh, levels=(1, 2), normals=("limit",))


def test_gpu_equals_numpy_synthetic(ctx):
    """The straight crease (the face normal, not float32 noise) and an angle above 180 degrees up to
    level 5; the bent crease at levels 1 and 2 only: its plane comes from a turn that halves with
    every level, so its float32 error grows about eightfold a level (1.4e-4 at level 3, 2e-3 at
    level 5, still well below the 0.6 degrees by which the face normal misses it)."""
    for mesh in (straight_crease_mesh(False)[0], straight_crease_mesh(True)[0], reflex_quad()):
        assert_backends_agree(mesh, "edge-only", levels=(1, 3, 5), normals=("limit",))
    for interior in (False, True):
        assert_backends_agree(straight_crease_mesh(interior, bend=0.01)[0], "edge-only", levels=(1, 2),
                              normals=("limit",))
