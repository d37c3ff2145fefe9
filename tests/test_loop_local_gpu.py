"""Loop's local rebuilds on the GPU: after random sharpness edits of a Loop mesh (the bench's
cube-sphere cut into triangles, smaller), the pipeline takes the rebuilt plan's replaced rows and
evaluates only what they reach; the incremental frame is the full evaluation's on the same pipeline
bit for bit, and a fresh pipeline's and the numpy reference's within the GPU tolerances (as
tests/test_gpu_incremental.py checks for Catmull-Clark)."""

from __future__ import annotations

import numpy as np
import pytest

from viewer.bench import cube_sphere_triangles
from viewer.gpu.pipeline import GpuPipeline
from viewer.options import Options
from viewer.shading.build import PlanBuilder

from test_gpu_incremental import FIELDS, full_again, random_edit
from test_gpu_patched import assert_same_frames, check_frame
from test_gpu_pipeline import model_size
from test_local_rebuild import mesh_edges


@pytest.fixture(scope="module")
def sphere():
    return cube_sphere_triangles(12)          # 1,728 triangles


@pytest.mark.parametrize("kw", [dict(level=2), dict(level=3, crease_method="chaikin"),
                                dict(level=2, shading_level=0, weights_level=0, averaging="spherical")],
                         ids=["L2", "L3-chaikin", "S0W0-spherical"])
def test_incremental_evaluation_of_local_loop_edits(ctx, sphere, kw):
    mesh = sphere
    options = Options.create(scheme="loop", **kw)
    builder = PlanBuilder(mesh)
    plan = builder.build(mesh, options)
    edges = mesh_edges(mesh)
    rng = np.random.default_rng(5 + kw["level"])
    positions = mesh.positions
    size = model_size(positions)
    local_builds = incremental_runs = 0
    with GpuPipeline(ctx, plan) as pipe:
        pipe.set_control_positions(positions)
        pipe.evaluate()
        assert pipe.last_evaluation == "full"
        full_rows = pipe.last_rows
        for step in range(6):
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
            check_frame(frame, plan, positions)
            with GpuPipeline(ctx, plan) as fresh:
                fresh.set_control_positions(positions)
                fresh.evaluate()
                assert_same_frames(frame, fresh.read_frame(), size)
    assert local_builds >= 5 and incremental_runs >= 3, (local_builds, incremental_runs)
