"""Incremental GPU evaluation (GpuPipeline.evaluate after set_plan of a local rebuild).

When the pipeline's buffers hold the evaluation of the plan a local rebuild was made from, for the
same control positions and averaging, ``evaluate()`` runs every pass only over the rows the edit
can change (viewer.shading.incremental).  These tests make random local edits of catmark_car and
check that the incremental frame is the full evaluation's on the same pipeline bit for bit, and a
fresh pipeline's and the numpy reference's within the GPU tolerances; that it ran few rows; and
that moving control points, another averaging, undo to an older plan and an unrelated plan are
evaluated in full.
"""

from __future__ import annotations

import numpy as np
import pytest

from viewer.gpu.pipeline import GpuPipeline
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import PlanBuilder

from conftest import TEST_DATA
from test_gpu_patched import assert_same_frames, check_frame
from test_gpu_pipeline import model_size
from test_local_rebuild import mesh_edges, set_edges, set_vertices

SHAPES = TEST_DATA / "opensubdiv-shapes"
FIELDS = ("positions", "limit_positions", "limit_normals", "subdivided_normals", "blend_weights")


@pytest.fixture(scope="module")
def car():
    return read_obj(SHAPES / "catmark_car.obj")


def full_again(pipe, positions, averaging=None):
    """The full evaluation on the same pipeline (new positions, the same values)."""
    pipe.set_control_positions(positions)
    pipe.evaluate(averaging)
    assert pipe.last_evaluation == "full"
    return pipe.read_frame(), pipe.last_rows


def random_edit(mesh, edges, rng, step):
    if step % 4 == 3:
        return set_vertices(mesh, [int(edges[rng.integers(len(edges)), 0])], float(rng.choice([0.0, 3.0])))
    return set_edges(mesh, edges[[rng.integers(len(edges))]], float(rng.choice([0.0, 1.5, 3.0, 10.0])))


@pytest.mark.parametrize("kw", [dict(level=2), dict(level=3), dict(level=2, crease_method="chaikin"),
                                dict(level=3, shading_level=0, weights_level=0),
                                dict(level=2, averaging="spherical")],
                         ids=["L2", "L3", "chaikin", "S0W0", "spherical"])
def test_incremental_evaluation_of_local_edits(ctx, car, kw):
    _, incremental_runs = check_incremental_edits(ctx, car, Options.create(**kw), 11 + kw["level"])
    assert incremental_runs >= 3


def check_incremental_edits(ctx, mesh, options, seed: int, edits: int = 6) -> tuple[int, int]:
    """Random local edits of ``mesh``: after each, an incremental evaluation ran few rows, equals the
    full evaluation on the same pipeline bit for bit, and a fresh pipeline's and the numpy
    reference's within the GPU tolerances.  Returns (local builds, incremental evaluations)."""
    builder = PlanBuilder(mesh)
    plan = builder.build(mesh, options)
    edges = mesh_edges(mesh)
    rng = np.random.default_rng(seed)
    positions = mesh.positions
    size = model_size(positions)
    local_builds = incremental_runs = 0
    with GpuPipeline(ctx, plan) as pipe:
        pipe.set_control_positions(positions)
        pipe.evaluate()
        assert pipe.last_evaluation == "full"
        full_rows = pipe.last_rows
        for step in range(edits):
            mesh = random_edit(mesh, edges, rng, step)
            plan = builder.build(mesh, options)
            pipe.set_plan(plan)
            pipe.evaluate()
            if builder.last_build != "local":
                assert pipe.last_evaluation == "full"
                continue
            local_builds += 1
            if pipe.last_evaluation != "incremental":     # (a buffer had to grow: new slots)
                continue
            incremental_runs += 1
            assert pipe.last_rows < 0.1 * full_rows, (pipe.last_rows, full_rows)
            frame = pipe.read_frame()
            again, _ = full_again(pipe, positions)
            for field in FIELDS:
                assert np.array_equal(getattr(frame, field), getattr(again, field)), (step, field)
            for a, b in zip(frame.level_positions, again.level_positions):
                assert np.array_equal(a, b)
            check_frame(frame, plan, positions)
            with GpuPipeline(ctx, plan) as fresh:
                fresh.set_control_positions(positions)
                fresh.evaluate()
                assert_same_frames(frame, fresh.read_frame(), size)
    return local_builds, incremental_runs


def test_what_falls_back_to_the_full_evaluation(ctx, car):
    mesh = car
    options = Options.create(level=2)
    builder = PlanBuilder(mesh)
    p0 = builder.build(mesh, options)
    edges = mesh_edges(mesh)
    rng = np.random.default_rng(5)
    positions = mesh.positions
    plans = [p0]
    with GpuPipeline(ctx, p0) as pipe:
        pipe.set_control_positions(positions)
        pipe.evaluate()
        for step in range(3):
            mesh = random_edit(mesh, edges, rng, 0)
            plans.append(builder.build(mesh, options))
            assert builder.last_build == "local"
        pipe.set_plan(plans[1])
        pipe.evaluate()
        pipe.set_plan(plans[2])
        pipe.evaluate()
        assert pipe.last_evaluation == "incremental"
        # moved control points
        pipe.set_plan(plans[3])
        moved = positions * np.array([1.02, 0.99, 1.0]) + np.array([0.1, 0.0, -0.05])
        pipe.set_control_positions(moved)
        pipe.evaluate()
        assert pipe.last_evaluation == "full"
        check_frame(pipe.read_frame(), plans[3], moved)
        pipe.set_control_positions(positions)
        pipe.evaluate()
        # undo to an older plan (not a rebuild of the last one) and redo
        pipe.set_plan(plans[1])
        pipe.evaluate()
        assert pipe.last_evaluation == "full"
        check_frame(pipe.read_frame(), plans[1], positions)
        pipe.set_plan(plans[2])          # a rebuild of plans[1]: incremental again
        pipe.evaluate()
        assert pipe.last_evaluation == "incremental"
        check_frame(pipe.read_frame(), plans[2], positions)
        # another averaging: full; then the same averaging again for the next edit
        pipe.set_plan(plans[3])
        pipe.evaluate("spherical")
        assert pipe.last_evaluation == "full"
        mesh = random_edit(mesh, edges, rng, 0)
        p4 = builder.build(mesh, options)
        pipe.set_plan(p4)
        pipe.evaluate()
        assert pipe.last_evaluation == "full"       # (spherical before, linear now)
        check_frame(pipe.read_frame(), p4, positions)
        # an unrelated plan
        other = PlanBuilder(car).build(car, Options.create(level=2, shading_level=0))
        pipe.set_plan(other)
        pipe.evaluate()
        assert pipe.last_evaluation == "full"
        check_frame(pipe.read_frame(), other, positions)
