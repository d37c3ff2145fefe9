"""What an edit can change (viewer.shading.incremental.affected): after a local rebuild, every array
of the evaluation differs from the old plan's only in the rows it names, and it names few."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading import incremental
from viewer.shading.build import PlanBuilder
from viewer.shading.evaluate import evaluate
from helpers.edits import mesh_edges, set_edges, set_vertices

SHAPES = Path(__file__).resolve().parent / "data" / "opensubdiv-shapes"


def differing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rows of b (the new array, maybe longer) that differ from a's."""
    n = min(len(a), len(b))
    d = np.abs(np.asarray(a[:n]) - np.asarray(b[:n])).reshape(n, -1).max(axis=1) > 1e-12
    return np.flatnonzero(d)


@pytest.mark.parametrize("kw", [dict(level=3), dict(level=2, shading_level=0, weights_level=0, weights="inverse-limit"),
                                dict(level=2, averaging="spherical", variant="A")])
def test_an_edit_changes_only_the_affected_rows(kw):
    mesh = read_obj(SHAPES / "catmark_car.obj")
    options = Options.create(**kw)
    builder = PlanBuilder(mesh)
    plan = builder.build(mesh, options)
    edges = mesh_edges(mesh)
    rng = np.random.default_rng(7)
    for step in range(4):
        old = plan
        old_frame = evaluate(old, mesh.positions)
        if step == 3:
            mesh = set_vertices(mesh, [int(edges[rng.integers(len(edges)), 0])], 3.0)
        else:
            mesh = set_edges(mesh, edges[[rng.integers(len(edges))]], float(rng.choice([0.0, 1.5, 3.0, 10.0])))
        plan = builder.build(mesh, options)
        assert builder.last_build == "local"
        a = incremental.affected(plan)
        frame = evaluate(plan, mesh.positions)
        for l in range(plan.level + 1):
            assert np.isin(differing(old_frame.level_positions[l], frame.level_positions[l]), a.positions[l]).all()
        assert np.isin(differing(old_frame.limit_positions, frame.limit_positions), a.limit_positions).all()
        assert np.isin(differing(old_frame.blend_weights, frame.blend_weights), a.blend_weights).all()
        # slots keep their ids across a local rebuild (new ones are appended): compare the old ones
        assert np.isin(differing(old_frame.subdivided_normals, frame.subdivided_normals), a.subdivided).all()
        assert np.isin(differing(old_frame.limit_normals, frame.limit_normals), a.limit_normals).all()
        new_slots = np.arange(old.num_slots, plan.num_slots)
        assert np.isin(new_slots, a.limit_normals).all() and np.isin(new_slots, a.subdivided).all()
        # few: a small share of each array
        n_l = len(frame.positions)
        assert 0 < a.positions[-1].size < 0.05 * n_l
        assert a.limit_normals.size < 0.05 * plan.num_slots and a.subdivided.size < 0.05 * plan.num_slots


def test_a_plan_that_is_no_local_rebuild_has_no_affected_rows():
    mesh = read_obj(SHAPES / "catmark_cube_creases1.obj")
    plan = PlanBuilder(mesh).build(mesh, Options.create(level=2))
    assert incremental.affected(plan) is None


def test_readers_of_a_patched_table_read_the_patch_for_replaced_rows():
    from viewer.subdiv.patched import patch_table
    from viewer.subdiv.tables import from_triplets
    base = from_triplets([0, 0, 1, 2, 3], [0, 1, 1, 2, 3], np.ones(5), 4, 4)
    assert list(incremental.readers(base, np.array([1]))) == [0, 1]
    patched = patch_table(base, np.array([1, 4]), from_triplets([0, 1], [2, 1], np.ones(2), 2, 4), 5)
    assert list(incremental.readers(patched, np.array([1]))) == [0, 4]
    assert list(incremental.readers(patched, np.array([2]))) == [1, 2]
