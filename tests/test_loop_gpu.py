"""The GPU pipeline on Loop plans against the numpy reference, array by array, at the Catmull-Clark
tolerances (tests/test_gpu_pipeline.py): every Loop regression shape the builder accepts at level 2,
option combinations, the paper authors' triangle models; and a Loop picture drawn as triangles."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import REPO, TEST_DATA
from helpers.gpu import check_real
from viewer.errors import SemisharpError
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import build_plan
from viewer.subdiv.hierarchy import scheme_steps

SHAPES = TEST_DATA / "opensubdiv-loop-shapes"


def _accepted(path) -> bool:
    try:
        scheme_steps("loop").control_topology(read_obj(str(path)))
        return True
    except SemisharpError:
        return False


LOOP_SHAPES = sorted(p.stem for p in SHAPES.glob("*.obj") if _accepted(p))


def loop_plan(mesh, **opts):
    return build_plan(mesh, Options.create(scheme="loop", **opts))


@pytest.mark.parametrize("name", LOOP_SHAPES)
def test_loop_shape(ctx, name):
    mesh = read_obj(str(SHAPES / f"{name}.obj"))
    check_real(ctx, name, mesh, loop_plan(mesh, level=2))


OPTION_CASES = [
    ("loop_cube_creases1", dict(level=3, averaging="spherical")),
    ("loop_chaikin0", dict(level=3, crease_method="chaikin")),
    ("loop_icos_semisharp", dict(level=3, shading_level=0, weights_level=2, weights="ev")),
    ("loop_icos_infsharp", dict(level=2, variant="A", darts="sharp", weights="ev-bilinear")),
    ("loop_cubes_semisharp", dict(level=4, shading_level=2, weights="inverse-limit", p=2.0)),
    ("loop_xord_boundary", dict(level=3, weights="none", averaging="spherical", boundary="edge-only")),
    ("loop_triangle_edgenone", dict(level=3, weights_level=0, weights="inverse-limit")),
    ("loop_pole64", dict(level=2, weights="all")),
]


@pytest.mark.parametrize("name,opts", OPTION_CASES, ids=[f"{n}-{'-'.join(map(str, o.values()))}" for n, o in OPTION_CASES])
def test_loop_shape_options(ctx, name, opts):
    mesh = read_obj(str(SHAPES / f"{name}.obj"))
    check_real(ctx, name, mesh, loop_plan(mesh, **opts))


@pytest.mark.parametrize("name", ["pipes-triangle3", "loop-irregular-mid4", "Tetrahedron4Dart"])
def test_paper_triangle_models(ctx, shared_dir, name):
    mesh = read_obj(str(shared_dir / "data" / "paper-models" / f"{name}.obj"))
    check_real(ctx, name, mesh, loop_plan(mesh, level=3))


def test_loop_picture(ctx):
    """The bundled icosahedron drawn with Loop: a surface fills the middle, its shading varies, and
    Loop's picture differs from Catmull-Clark's."""
    from viewer.gpu.headless import render_image

    mesh = read_obj(str(REPO / "assets" / "icosahedron_creases.obj"))
    images = {}
    for scheme in ("loop", "catmark"):
        opts = Options.create(scheme=scheme, level=3)
        images[scheme] = render_image(mesh.positions, build_plan(mesh, opts), opts, size=(96, 72))
    loop = images["loop"].astype(float)
    background = loop[0, 0]
    covered = np.abs(loop - background).sum(axis=2) > 6
    assert covered[36, 48] and 0.2 < covered.mean() < 0.9
    assert loop[covered].std(axis=0).max() > 10
    assert np.abs(loop - images["catmark"].astype(float)).mean() > 1.0
