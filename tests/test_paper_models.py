"""The authors' models (../shared/data/paper-models, not shipped): every option combination runs and
gives unit, outward normals; and the paper's claims hold on our output at level 3."""

import itertools

import numpy as np
import pytest

from helpers.meshes import icosahedron
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import build_plan, refine_options
from viewer.shading.evaluate import blended_normals, evaluate, normalize
from viewer.shading.quality import deviation, rings_around, roughness
from viewer.shading.blend_weights import darts, extraordinary
from viewer.subdiv.hierarchy import build_hierarchy

MODELS = ["ItaPaperGeom5", "cube4Dart", "Tetrahedron4Dart", "cube2"]
COMBOS = list(itertools.product(["one-ring", "ev", "ev-bilinear", "inverse-limit", "all", "none"],
                                ["A", "B"], ["smooth", "sharp"], ["linear", "spherical"]))


def corner_face_normals(frame, plan):
    x = frame.positions
    fi = plan.faces.indices
    return np.repeat(normalize(np.cross(x[fi[2::4]] - x[fi[0::4]], x[fi[3::4]] - x[fi[1::4]])), 4, axis=0)


@pytest.mark.parametrize("name", MODELS)
def test_every_option_combination(shared_dir, name):
    mesh = read_obj(str(shared_dir / "data" / "paper-models" / f"{name}.obj"))
    for method, variant, dart, averaging in COMBOS:
        for S, W in ((1, 1), (0, 2)):
            opts = Options.create(level=2, shading_level=S, weights_level=W, weights=method, variant=variant,
                                  darts=dart, averaging=averaging, p=2.0 if method == "ev" else 1.0)
            plan = build_plan(mesh, opts)
            frame = evaluate(plan, mesh.positions)
            for field in (frame.limit_normals, frame.subdivided_normals):
                assert np.allclose(np.linalg.norm(field, axis=1), 1.0, atol=1e-9)
            nb = blended_normals(frame, plan, opts.p)
            assert np.allclose(np.linalg.norm(nb, axis=1), 1.0, atol=1e-9)
            # outward: every blended corner normal agrees with its (level-L) face's orientation
            assert (np.sum(nb * corner_face_normals(frame, plan), axis=1) > 0).all(), (method, variant, dart)
            assert frame.blend_weights.min() >= -1e-9 or method == "inverse-limit"


def vertex_field(plan, frame, which):
    n = frame.positions.shape[0]
    nl, ns = frame.limit_normals[:n], frame.subdivided_normals[:n]
    if which == "L":
        return nl
    b = frame.blend_weights[:, None]
    return normalize((1 - b) * nl + b * ns)


def level3(mesh, **kw):
    opts = Options.create(level=3, **kw)
    h = build_hierarchy(mesh, refine_options(opts.resolve_for(mesh)), 3)
    plan = build_plan(mesh, opts, h)
    return h, plan, evaluate(plan, mesh.positions)


def test_blended_field_is_smoother_than_limit_near_evs(shared_dir):
    suzanne = read_obj(str(shared_dir / "data" / "models" / "suzanne.obj"))
    pole8 = read_obj(str(shared_dir / "data" / "opensubdiv-shapes" / "catmark_pole8.obj"))
    for mesh in (suzanne, pole8):
        h, plan, frame = level3(mesh)
        ev = np.nonzero(extraordinary(h.levels[0]))[0]
        region = rings_around(h.levels[3], ev, 4)
        r_l = roughness(h.levels[3], vertex_field(plan, frame, "L"), region)
        r_b = roughness(h.levels[3], vertex_field(plan, frame, "B"), region)
        assert r_b < 0.7 * r_l, (mesh.source, r_b, r_l)


def sharp_corners_near(plan, h, W):
    """Level-3 corners near the sharp vertices of level W (vertex ids carry over between levels)."""
    from viewer.subdiv.sectors import compute_sectors
    sharp = np.nonzero(compute_sectors(h.levels[W]).sharp)[0]
    near = rings_around(h.levels[3], sharp, 2 ** (3 - W))
    return near[plan.faces.indices]


def suzanne_with_creases(mesh, s=2.0, angle=35.0):
    """Suzanne with semi-sharp creases (s = 2) on her most bent edges (dihedral angle > 35 degrees)."""
    from viewer.subdiv.refine import RefineOptions, control_level
    lvl = control_level(mesh, RefineOptions())
    x = mesh.positions
    fo, fi = mesh.face_offsets, mesh.face_indices
    from viewer.shading.plan import Faces
    from viewer.shading.evaluate import face_area_vectors
    fn = normalize(face_area_vectors(x, Faces(fo, fi)))
    ec = lvl.edge_corners
    two = ec[:, 1] >= 0
    f0, f1 = lvl.corner_face[ec[two, 0]], lvl.corner_face[ec[two, 1]]
    ang = np.degrees(np.arccos(np.clip(np.sum(fn[f0] * fn[f1], axis=1), -1, 1)))
    edges = lvl.edges[two][ang > angle]
    from viewer.mesh.mesh import Mesh
    return Mesh(**{**mesh.__dict__, "crease_edges": edges, "crease_sharpness": np.full(len(edges), s, np.float32)})


def test_variant_b_stays_closer_to_the_limit_normal_near_sharp_edges(shared_dir):
    ico = icosahedron({(0, 1): 10.0, (1, 5): 10.0, (0, 5): 10.0})
    suzanne = suzanne_with_creases(read_obj(str(shared_dir / "data" / "models" / "suzanne.obj")))
    assert len(suzanne.crease_edges) > 10
    for mesh, W in ((ico, 3), (suzanne, 1)):
        dev = {}
        for variant in "AB":
            h, plan, frame = level3(mesh, variant=variant, weights_level=W)
            near = sharp_corners_near(plan, h, W)       # the same corners for both variants
            nb = blended_normals(frame, plan, 1.0)
            dev[variant] = deviation(nb, frame.limit_normals[plan.corner_slot], near)
        assert dev["B"] < dev["A"], (mesh.source, dev)


def test_smooth_darts_give_a_smoother_field_than_sharp_darts(shared_dir):
    mesh = read_obj(str(shared_dir / "data" / "paper-models" / "cube4Dart.obj"))
    rough = {}
    for mode in ("smooth", "sharp"):
        h, plan, frame = level3(mesh, darts=mode)
        d = np.nonzero(darts(h.levels[1]))[0]
        assert len(d) > 0
        region = rings_around(h.levels[3], d, 6)
        rough[mode] = roughness(h.levels[3], vertex_field(plan, frame, "B"), region)
    assert rough["smooth"] < rough["sharp"], rough
