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
from helpers.edits import check_incremental_edits, mesh_edges, random_edit
from helpers.gpu import check_frame

SHAPES = TEST_DATA / "opensubdiv-shapes"


@pytest.fixture(scope="module")
def car():
    return read_obj(SHAPES / "catmark_car.obj")


@pytest.mark.parametrize("kw", [dict(level=2), dict(level=3), dict(level=2, crease_method="chaikin"),
                                dict(level=3, shading_level=0, weights_level=0),
                                dict(level=2, averaging="spherical")],
                         ids=["L2", "L3", "chaikin", "S0W0", "spherical"])
def test_incremental_evaluation_of_local_edits(ctx, car, kw):
    _, incremental_runs = check_incremental_edits(ctx, car, Options.create(**kw), 11 + kw["level"])
    assert incremental_runs >= 3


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
