"""Taking a new plan into existing GPU objects (GpuPipeline.set_plan, Renderer.set_plan) and building
plans from a cached topology (PlanBuilder): the same arrays and pictures as building everything anew."""

from __future__ import annotations

import numpy as np
import pytest

from viewer.bench import edited_copy
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import PlanBuilder, build_plan
from viewer.shading.evaluate import evaluate

from conftest import TEST_DATA

SHAPES = TEST_DATA / "opensubdiv-shapes"


def same_plan(a, b) -> None:
    for name in ("vertex_tables", "normal_tables", "blend_weight_tables"):
        ta, tb = getattr(a, name), getattr(b, name)
        assert len(ta) == len(tb)
        for x, y in zip(ta, tb):
            assert np.array_equal(x.offsets, y.offsets) and np.array_equal(x.indices, y.indices)
            assert np.array_equal(x.weights, y.weights)
    for name in ("slot_init", "normal_limit", "limit_position", "tangent1", "tangent2", "corner_normal",
                 "regular_from_sectors", "blend_weight_limit"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.array_equal(x.offsets, y.offsets) and np.array_equal(x.indices, y.indices), name
        assert np.array_equal(x.weights, y.weights), name
    assert np.array_equal(a.corner_slot, b.corner_slot) and np.array_equal(a.control_blend_weights, b.control_blend_weights)


@pytest.mark.parametrize("options", [dict(level=2), dict(level=3, crease_method="chaikin"),
                                     dict(level=2, boundary="none", weights="inverse-limit")])
def test_cached_topology_gives_the_same_plan(options):
    mesh = read_obj(SHAPES / "catmark_cube_creases1.obj")
    builder = PlanBuilder(mesh, local=False)     # every table rebuilt (local rebuilds: tests/test_local_rebuild.py)
    opts = Options.create(**options)
    for edited in (mesh, edited_copy(mesh, 0.5), edited_copy(mesh, 10.0), mesh):
        same_plan(builder.build(edited, opts), build_plan(edited, opts))
    assert len(builder.topology.levels) == opts.level + 1     # made once, kept


def test_pipeline_takes_plans_of_other_levels_and_meshes(ctx):
    from viewer.gpu.pipeline import GpuPipeline

    cube = read_obj(SHAPES / "catmark_cube_creases1.obj")
    torus = read_obj(SHAPES / "catmark_torus_creases1.obj")
    steps = [(cube, dict(level=1)), (cube, dict(level=3, averaging="spherical")), (torus, dict(level=2)),
             (cube, dict(level=2, shading_level=2, weights_level=0))]
    with GpuPipeline(ctx, build_plan(*steps[0][:1], Options.create(**steps[0][1]))) as pipe:
        for mesh, kw in steps:
            plan = build_plan(mesh, Options.create(**kw))
            pipe.set_plan(plan)
            pipe.set_control_positions(mesh.positions)
            pipe.evaluate()
            got, ref = pipe.read_frame(), evaluate(plan, mesh.positions)
            size = np.ptp(mesh.positions, axis=0).max()
            assert np.abs(got.limit_positions - ref.limit_positions).max() < 1e-5 * size
            assert np.abs(got.limit_normals - ref.limit_normals).max() < 1e-4
            assert np.abs(got.subdivided_normals - ref.subdivided_normals).max() < 1e-4
            assert np.abs(got.blend_weights - ref.blend_weights).max() < 1e-5


def test_averaging_selects_the_kernel_without_a_new_plan(ctx):
    from viewer.gpu.pipeline import GpuPipeline

    mesh = read_obj(SHAPES / "catmark_pyramid_creases1.obj")
    plan = build_plan(mesh, Options.create(level=2))
    spherical = evaluate(build_plan(mesh, Options.create(level=2, averaging="spherical")), mesh.positions)
    with GpuPipeline(ctx, plan) as pipe:
        pipe.set_control_positions(mesh.positions)
        pipe.evaluate(averaging="spherical")
        got = pipe.read_frame()
    assert np.abs(got.subdivided_normals - spherical.subdivided_normals).max() < 1e-4
    linear = evaluate(plan, mesh.positions)
    assert np.abs(linear.subdivided_normals - spherical.subdivided_normals).max() > 1e-3   # they do differ


def test_one_edge_edit_on_the_car_swapped_into_the_renderer_draws_what_a_fresh_one_draws(ctx):
    from viewer.gpu.headless import render_with
    from viewer.gpu.render import Renderer
    from viewer.subdiv.cage import control_cage

    mesh = read_obj(SHAPES / "catmark_car.obj")
    opts = Options.create(level=3, mode="isophotes")
    lengths = np.linalg.norm(np.diff(mesh.positions[mesh.crease_edges], axis=1)[:, 0], axis=1)
    edited = edited_copy(mesh, 0.5, crease=int(np.argmax(lengths)))      # the longest crease, 6 -> 0.5
    builder = PlanBuilder(mesh)
    view, size = (-40.0, 25.0), (200, 150)
    with Renderer(ctx, builder.build(mesh, opts), opts) as live:
        live.update(mesh.positions)
        live.set_cage(*control_cage(mesh))
        before = render_with(live, size, view)
        live.set_plan(builder.build(edited, opts))
        live.set_cage(*control_cage(edited))
        swapped = render_with(live, size, view)
    with Renderer(ctx, build_plan(edited, opts), opts) as fresh:
        fresh.update(edited.positions)
        fresh.set_cage(*control_cage(edited))
        reference = render_with(fresh, size, view)
    assert np.array_equal(swapped, reference)
    assert (np.abs(before.astype(int) - reference.astype(int)).max(axis=2) > 8).sum() > 20   # the edit shows


def test_renderer_and_pipeline_release_what_they_own(ctx):
    from viewer.gpu.render import Renderer

    mesh = read_obj(SHAPES / "catmark_cube.obj")
    plan = build_plan(mesh, Options.create(level=1))
    renderer = Renderer(ctx, plan, Options())
    pipeline_objects = list(renderer.pipeline._objects.values())
    renderer.release()
    assert renderer.pipeline._objects == {} and renderer._owned == [] and pipeline_objects
    renderer.release()      # twice is harmless


@pytest.mark.parametrize("backend", ["cpu", "gpu"])
def test_both_evaluators_have_one_interface(backend, request):
    """CpuEvaluator and GpuPipeline through the same calls: plan, positions, evaluate, a new plan."""
    from viewer.api import make_evaluator

    if backend == "gpu":
        request.getfixturevalue("ctx")
    mesh = read_obj(SHAPES / "catmark_cube_creases1.obj")
    first = build_plan(mesh, Options.create(level=1))
    second = build_plan(edited_copy(mesh, 4.0), Options.create(level=2))
    with make_evaluator(first, backend) as ev:
        ev.set_control_positions(mesh.positions)
        ev.evaluate()
        a = ev.read_frame()
        ev.set_plan(second)
        assert ev.has_positions          # the same control mesh: its positions are kept
        ev.evaluate(averaging="spherical")
        b = ev.read_frame()
    ref_a = evaluate(first, mesh.positions)
    ref_b = evaluate(second, mesh.positions, averaging="spherical")
    for got, ref in ((a, ref_a), (b, ref_b)):
        assert got.limit_positions.shape == ref.limit_positions.shape
        assert np.abs(got.limit_positions - ref.limit_positions).max() < 1e-5
        assert np.abs(got.subdivided_normals - ref.subdivided_normals).max() < 1e-4
        assert np.abs(got.limit_normals - ref.limit_normals).max() < 1e-4
