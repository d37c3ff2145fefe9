"""Loop's local rebuilds on the GPU: after random sharpness edits of a Loop mesh (the bench's
cube-sphere cut into triangles, smaller), the pipeline takes the rebuilt plan's replaced rows and
evaluates only what they reach; the incremental frame is the full evaluation's on the same pipeline
bit for bit, and a fresh pipeline's and the numpy reference's within the GPU tolerances (as
tests/test_gpu_incremental.py checks for Catmull-Clark)."""

from __future__ import annotations

import pytest

from viewer.bench import cube_sphere_triangles
from viewer.options import Options

from helpers.edits import check_incremental_edits


@pytest.fixture(scope="module")
def sphere():
    return cube_sphere_triangles(12)          # 1,728 triangles


@pytest.mark.parametrize("kw", [dict(level=2), dict(level=3, crease_method="chaikin"),
                                dict(level=2, shading_level=0, weights_level=0, averaging="spherical")],
                         ids=["L2", "L3-chaikin", "S0W0-spherical"])
def test_incremental_evaluation_of_local_loop_edits(ctx, sphere, kw):
    local_builds, incremental_runs = check_incremental_edits(ctx, sphere, Options.create(scheme="loop", **kw),
                                                             5 + kw["level"])
    assert local_builds >= 5 and incremental_runs >= 3, (local_builds, incremental_runs)
