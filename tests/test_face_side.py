"""Every face corner's N_L, N_S and N_B lie on its face's side (at most 90 degrees from the face's
area vector), at shading levels S = 0, 1, 2, on every shipped model, every OpenSubdiv shape and
every paper model (those from ../shared, skipped where it is absent); and the GPU turns the normals
of each drawn corner as the numpy reference does.

Two causes made corners face away before (docs/subdivision-and-shading.md, "Start weights" and
"Face side"): the limit surface of TripleTorus folds beside its creased hole at level 3 (its
oriented normal flips across a curve, so a drawn face straddles the fold), and area-weighted start
normals at S = 0 let Spot2's and catmark_car's large faces outweigh their thin parts.  The first is
handled per corner (viewer.shading.evaluate.face_side), the second by the start weights (uniform,
renormalized every level); this test checks the product of both.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from conftest import REPO, TEST_DATA, find_shared_dir
from viewer.mesh.io import read_mesh
from viewer.options import Options
from viewer.shading.build import build_plan, refine_options
from viewer.shading.evaluate import corner_fields, drawn_face_areas, evaluate
from viewer.subdiv.hierarchy import build_hierarchy

LEVEL = 3
LEVEL_FOR_LARGE = 2          # models of more than LARGE control faces are checked at level 2 (time)
LARGE = 10000


def _models():
    shipped = sorted((REPO / "assets").glob("*.obj"))
    shapes = sorted((TEST_DATA / "opensubdiv-shapes").glob("*.obj"))
    loop = sorted((TEST_DATA / "opensubdiv-loop-shapes").glob("*.obj"))
    shared = find_shared_dir()
    paper = sorted((shared / "data" / "paper-models").glob("*.obj")) if shared else []
    out = [pytest.param(p, "catmark", id=f"assets/{p.name}") for p in shipped]
    out += [pytest.param(p, "catmark", id=f"osd/{p.name}") for p in shapes]
    out += [pytest.param(p, "loop", id=f"osd-loop/{p.name}") for p in loop]
    out += [pytest.param(p, "catmark", id=f"paper/{p.name}") for p in paper]
    if shared is None:
        out.append(pytest.param(None, "catmark", id="paper-models",
                                marks=pytest.mark.skip(reason="the paper models need ../shared (not present)")))
    return out


def _quiet(*args, **kwargs):
    pass


@pytest.mark.parametrize("path,scheme", _models())
def test_every_corner_normal_lies_on_its_face_side(path, scheme):
    from viewer.errors import SemisharpError

    try:
        mesh = read_mesh(str(path), notify=_quiet)
        level = LEVEL if mesh.num_faces <= LARGE else LEVEL_FOR_LARGE
        base = Options.create(level=level, scheme=scheme)
        h = build_hierarchy(mesh, refine_options(base.resolve_for(mesh)), level)
    except SemisharpError as err:        # non-manifold shapes: refused with a clear error, never drawn
        assert "not supported" in str(err)
        pytest.skip(f"refused by the product: {err}")
    worst = {}
    for S in (0, 1, 2):
        opts = base.with_(shading_level=min(S, level))
        plan = build_plan(mesh, opts, h)
        frame = evaluate(plan, mesh.positions)
        for positions in ("limit", "level"):
            area = drawn_face_areas(frame, plan, positions)
            fields = corner_fields(frame, plan, opts.p, positions)
            lengths = np.linalg.norm(area, axis=1)
            live = lengths > 0                  # a degenerate face has no side
            for name, n in zip(("N_L", "N_S", "N_B"), fields):
                cos = np.sum(n[live] * area[live], axis=1) / lengths[live]
                worst[(S, positions, name)] = float(cos.min()) if cos.size else 1.0
    bad = {k: v for k, v in worst.items() if v < -1e-9}
    assert not bad, f"{Path(path).name}: corners facing away from their face (min cos) {bad}"


def test_the_fold_of_triple_torus_is_turned(shared_dir):
    """Beside TripleTorus's creased hole the level-3 limit normal points away from some of its faces
    (the surface folds there); the corners get it reflected to their face's side, and elsewhere
    the corner normals are the slot normals themselves."""
    mesh = read_mesh(str(shared_dir / "data" / "paper-models" / "TripleTorus.obj"), notify=_quiet)
    plan = build_plan(mesh, Options.create(level=3))
    frame = evaluate(plan, mesh.positions)
    area = drawn_face_areas(frame, plan)
    raw = frame.limit_normals[plan.corner_slot]
    away = np.sum(raw * area, axis=1) < 0
    assert 0 < away.sum() <= 16                                 # a few corners at the hole's corners
    n_l, _, _ = corner_fields(frame, plan, 1.0)
    assert np.allclose(n_l[~away], raw[~away])
    assert (np.sum(n_l[away] * area[away], axis=1) > 0).all()
    assert np.allclose(np.linalg.norm(n_l, axis=1), 1.0)


def test_gpu_turns_each_drawn_corner_as_numpy_does(ctx, shared_dir):
    """surface.vert's corner normals (captured with transform feedback, normals mode: world space)
    equal corner_fields' on TripleTorus at level 3, where some corners are turned."""
    import moderngl
    from viewer.gpu import programs
    from viewer.gpu.render import SURFACE_DEFINES, Renderer

    mesh = read_mesh(str(shared_dir / "data" / "paper-models" / "TripleTorus.obj"), notify=_quiet)
    opts = Options.create(level=3, mode="normals")
    plan = build_plan(mesh, opts)
    frame = evaluate(plan, mesh.positions)
    n_l, n_s, _ = corner_fields(frame, plan, opts.p)
    source, _ = programs.preprocess("surface.vert", {**SURFACE_DEFINES, "SURFACE_MODE": "MODE_NORMALS",
                                                     "SURFACE_FIELD": "FIELD_LIMIT"})
    prog = ctx.program(vertex_shader=source, varyings=["v_limit_normal", "v_subdivided_normal"])
    n = len(plan.faces.indices)
    out = ctx.buffer(reserve=n * 2 * 12)
    previous = ctx.fbo
    target = ctx.renderbuffer((1, 1))
    fbo = ctx.framebuffer([target])        # a draw needs a complete framebuffer, even one that rasterizes nothing
    fbo.use()
    with Renderer(ctx, plan, opts) as renderer:
        renderer.update(mesh.positions)
        renderer.bind_surface(opts)
        prog["view"].write(np.eye(4, dtype=np.float32).tobytes())
        prog["projection"].write(np.eye(4, dtype=np.float32).tobytes())
        prog["face_corners"] = renderer.face_corners       # (as Renderer.draw sets it)
        vao = ctx.vertex_array(prog, [])
        vao.transform(out, mode=moderngl.POINTS, vertices=n)
        got = np.frombuffer(out.read(), np.float32).reshape(n, 2, 3).astype(np.float64)
        vao.release()
    (previous if previous is not None else ctx.detect_framebuffer(0)).use()
    for obj in (out, prog, fbo, target):
        obj.release()
    assert np.abs(got[:, 0] - n_l).max() < 2e-3
    assert np.abs(got[:, 1] - n_s).max() < 2e-3
    turned = np.sum(frame.limit_normals[plan.corner_slot] * drawn_face_areas(frame, plan), axis=1) < 0
    assert turned.any() and (np.sum(got[turned, 0] * drawn_face_areas(frame, plan)[turned], axis=1) > 0).all()
