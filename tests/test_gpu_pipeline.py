"""GpuPipeline.read_frame against the numpy reference viewer.shading.evaluate, array by array.

Plans (tests/helpers/gpu.py): hand-built smooth Catmull-Clark plans of closed quad meshes
(``smooth_plan``, the "synthetic" plans, independent of the project's plan builder), the same with
fake sector slots (slots != vertices, sharp-vertex tables), a level-0 plan with n-gons, and real
plans of the OpenSubdiv regression shapes.

Tolerances: the GPU computes in float32, the reference in float64 (see viewer/gpu/pipeline.py).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from helpers.gpu import (SHAPES, assert_frames_close, check_real, model_size, ngon_plan, real_plan, run_pipeline,
                         smooth_plan, stretched_cube, with_fake_sectors)
from viewer.errors import SemisharpError
from viewer.shading.evaluate import evaluate


# --------------------------------------------------------------------------- tests

def test_synthetic_plan_is_consistent():
    p, f = stretched_cube()
    plan = smooth_plan(p, f, 2)
    for t in plan.vertex_tables + [plan.limit_position]:
        np.testing.assert_allclose(t.row_sums(), 1.0)
    frame = evaluate(plan, p)
    # outward normals: N_L and N_S point away from the centre of this convex shape
    c = frame.limit_positions - frame.limit_positions.mean(0)
    assert (np.sum(frame.limit_normals * c, 1) > 0).all()
    assert (np.sum(frame.subdivided_normals * c, 1) > 0).all()


@pytest.mark.parametrize("level,S,W", [(1, 0, 0), (2, 1, 1), (3, 1, 2), (3, 3, 3)])
@pytest.mark.parametrize("averaging", ["linear", "spherical"])
def test_smooth_plan(ctx, level, S, W, averaging):
    p, f = stretched_cube(seed=level, noise=0.15)
    plan = smooth_plan(p, f, level, S, W, averaging)
    _, frame = run_pipeline(ctx, plan, p)
    assert_frames_close(frame, evaluate(plan, p), model_size(p))


@pytest.mark.parametrize("averaging", ["linear", "spherical"])
def test_fake_sectors(ctx, averaging):
    p, f = stretched_cube(seed=3, noise=0.1)
    plan = with_fake_sectors(smooth_plan(p, f, 2, 1, 1, averaging), extra=6, seed=1)
    assert plan.num_slots > plan.limit_position.num_rows
    _, frame = run_pipeline(ctx, plan, p)
    assert_frames_close(frame, evaluate(plan, p), model_size(p))


def test_level0_ngons_and_clamp(ctx):
    p, plan = ngon_plan()
    _, frame = run_pipeline(ctx, plan, p)
    ref = evaluate(plan, p)
    assert ref.blend_weights.max() == 1.0  # the clamp is exercised
    assert_frames_close(frame, ref, model_size(p))


def test_positions_change_per_frame(ctx):
    """Only positions are re-uploaded; a second frame matches the reference for the new positions."""
    p, f = stretched_cube()
    plan = smooth_plan(p, f, 2)
    pipe, _ = run_pipeline(ctx, plan, p)
    q = p * np.array([1.0, 2.0, 0.5]) + 3.0
    pipe.set_control_positions(q)
    pipe.evaluate()
    assert_frames_close(pipe.read_frame(), evaluate(plan, q), model_size(q))
    with pytest.raises(ValueError):
        pipe.set_control_positions(q[:-1])


def test_inconsistent_plan_is_refused(ctx):
    from viewer.gpu.pipeline import GpuPipeline

    p, f = stretched_cube()
    plan = smooth_plan(p, f, 2)
    with pytest.raises(SemisharpError, match="inconsistent plan"):
        GpuPipeline(ctx, dataclasses.replace(plan, num_slots=plan.num_slots + 1))


def test_evaluate_is_repeatable_bit_for_bit(ctx):
    """Evaluating the same positions again gives the same bits (no atomics, nothing accumulated in
    place); the per-frame time is a bench case (semisharp bench), not a test."""
    p, f = stretched_cube()
    plan = smooth_plan(p, f, 4)
    pipe, _ = run_pipeline(ctx, plan, p)
    first = pipe.read_frame()
    pipe.set_control_positions(p * 1.5)
    pipe.evaluate()
    pipe.set_control_positions(p)
    pipe.evaluate()
    again = pipe.read_frame()
    for name in ("positions", "limit_positions", "limit_normals", "subdivided_normals", "blend_weights"):
        assert np.array_equal(getattr(first, name), getattr(again, name)), name


@pytest.mark.parametrize("views", [True, False])
def test_arrays_read_through_buffer_textures_or_as_buffers(ctx, monkeypatch, views):
    """The pipeline's own arrays are read through imageBuffers where GL gives buffer textures, as
    storage buffers where it does not (no GL library to call): the same frame either way."""
    from viewer.gpu import tables

    if not views:
        monkeypatch.setattr(tables._BufferTextures, "functions", classmethod(lambda cls: None))
    mesh, plan = real_plan("catmark_cube_creases1", level=3)
    pipe, frame = run_pipeline(ctx, plan, mesh.positions)
    arrays = [obj for obj in pipe._objects.values() if isinstance(obj, tables.GpuArray)]
    assert arrays and all((a.view is not None) == views for a in arrays)
    check_real(ctx, "catmark_cube_creases1", mesh, plan)
    assert_frames_close(frame, evaluate(plan, mesh.positions), model_size(mesh.positions))


# --------------------------------------------------------------------------- real plans


def _accepted(path) -> bool:
    """Whether the subdivider takes the shape: the non-manifold ones are refused (tests/test_opensubdiv.py
    checks that refusal); only the accepted ones are compared here."""
    from viewer.mesh.obj import read_obj
    from viewer.subdiv.refine import RefineOptions, control_level

    try:
        control_level(read_obj(path), RefineOptions())
        return True
    except SemisharpError:
        return False


ALL_SHAPES = sorted(p.stem for p in SHAPES.glob("*.obj") if _accepted(p))


@pytest.mark.parametrize("name", ALL_SHAPES)
def test_real_shape(ctx, name):
    """Every regression shape the builder accepts, level 2, default options: GPU == numpy."""
    mesh, plan = real_plan(name, level=2)
    check_real(ctx, name, mesh, plan)


OPTION_CASES = [
    ("catmark_cube_creases1", dict(level=3, averaging="spherical")),
    ("catmark_pyramid_creases0", dict(level=3, crease_method="chaikin")),
    ("catmark_torus_creases1", dict(level=3, shading_level=0, weights_level=2, weights="ev")),
    ("catmark_dart_edgecorner", dict(level=2, variant="A", darts="sharp", weights="ev-bilinear")),
    ("catmark_cubes_semisharp", dict(level=4, shading_level=2, weights="inverse-limit", p=2.0)),
    ("catmark_smoothtris0", dict(level=1, smooth_triangles="smooth", weights="all")),
    ("catmark_xord_boundary", dict(level=3, weights="none", averaging="spherical", boundary="edge-only")),
    ("catmark_hole_test2", dict(level=3, boundary="none", weights_level=0)),
    ("catmark_helmet", dict(level=3, averaging="spherical", weights="inverse-limit")),
]


@pytest.mark.parametrize("name,opts", OPTION_CASES, ids=[f"{n}-{'-'.join(map(str, o.values()))}" for n, o in OPTION_CASES])
def test_real_shape_options(ctx, name, opts):
    mesh, plan = real_plan(name, **opts)
    check_real(ctx, name, mesh, plan)


def test_plans_too_large_for_the_drivers_buffers_are_refused(ctx, monkeypatch):
    """An array past one storage block is bound as texels; past one buffer texture too, the plan
    is refused (tests/test_gpu_texels.py runs the texel path)."""
    from viewer.gpu import pipeline as gp

    p, f = stretched_cube()
    plan = smooth_plan(p, f, 2)
    nbytes, texels = max(gp.largest_arrays(plan))
    assert nbytes > 0 and texels > 0
    monkeypatch.setattr(type(ctx), "info", property(lambda self: {"GL_MAX_SHADER_STORAGE_BLOCK_SIZE": nbytes - 1,
                                                                  "GL_MAX_TEXTURE_BUFFER_SIZE": texels - 1}))
    with pytest.raises(SemisharpError, match=r"level 2 needs an array of .* texels.*lower level"):
        gp.GpuPipeline(ctx, plan)
