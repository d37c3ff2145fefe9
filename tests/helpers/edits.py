"""Edits of a mesh's sharpness for the local-rebuild and incremental tests, and the check of random
local edits on the GPU (``check_incremental_edits``, for Catmull-Clark and Loop)."""

from __future__ import annotations

import dataclasses

import numpy as np

from helpers.gpu import assert_same_frames, check_frame, model_size
from viewer.gpu.pipeline import GpuPipeline
from viewer.shading.build import PlanBuilder


def mesh_edges(mesh):
    from viewer.subdiv.refine import control_topology
    return control_topology(mesh).edges


def set_edges(mesh, edges, value):
    """The mesh with the sharpness of ``edges`` ((m, 2) vertex pairs) set to ``value``."""
    ce = np.asarray(mesh.crease_edges, np.int64).reshape(-1, 2)
    cs = np.asarray(mesh.crease_sharpness, np.float32).copy()
    for a, b in np.sort(np.asarray(edges, np.int64).reshape(-1, 2), axis=1):
        hit = np.flatnonzero((ce[:, 0] == a) & (ce[:, 1] == b))
        if hit.size:
            cs[hit] = value
        else:
            ce = np.concatenate([ce, [[a, b]]])
            cs = np.concatenate([cs, np.float32([value])])
    order = np.lexsort((ce[:, 1], ce[:, 0]))
    return dataclasses.replace(mesh, crease_edges=ce[order], crease_sharpness=cs[order].astype(np.float32))


def set_vertices(mesh, vertices, value):
    vs = np.asarray(mesh.vertex_sharpness, np.float32).copy()
    vs[np.asarray(vertices)] = value
    return dataclasses.replace(mesh, vertex_sharpness=vs)


def random_edit(mesh, edges, rng, step):
    if step % 4 == 3:
        return set_vertices(mesh, [int(edges[rng.integers(len(edges)), 0])], float(rng.choice([0.0, 3.0])))
    return set_edges(mesh, edges[[rng.integers(len(edges))]], float(rng.choice([0.0, 1.5, 3.0, 10.0])))


FIELDS = ("positions", "limit_positions", "limit_normals", "subdivided_normals", "blend_weights")


def full_again(pipe, positions, averaging=None):
    """The full evaluation on the same pipeline (new positions, the same values)."""
    pipe.set_control_positions(positions)
    pipe.evaluate(averaging)
    assert pipe.last_evaluation == "full"
    return pipe.read_frame(), pipe.last_rows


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
