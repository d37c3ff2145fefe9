"""Tables split over several GPU buffers (viewer.gpu.tables: parts of consecutive rows, one pass
per part) evaluate as the unsplit tables do, bit for bit: a small buffer limit forced
(storage.MAX_BUFFER_BYTES) makes small models take the split path."""

from __future__ import annotations

import numpy as np
import pytest

from viewer.gpu import storage, tables
from viewer.gpu.pipeline import GpuPipeline
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import PlanBuilder
from viewer.shading.evaluate import evaluate

from conftest import TEST_DATA
from helpers.gpu import assert_frames_close, model_size
from helpers.edits import mesh_edges, set_edges

SHAPES = TEST_DATA / "opensubdiv-shapes"
FIELDS = ("positions", "limit_positions", "limit_normals", "subdivided_normals", "blend_weights")
SMALL = 16 * 1024      # bytes per buffer: every table of these plans in several parts


@pytest.fixture(scope="module")
def car():
    return read_obj(SHAPES / "catmark_car.obj")


def frame_of(ctx, plan, positions, averaging=None):
    with GpuPipeline(ctx, plan) as pipe:
        pipe.set_control_positions(positions)
        pipe.evaluate(averaging)
        parts = {name: len(obj.parts) for name, obj in pipe._objects.items() if hasattr(obj, "parts")}
        parts["bytes"] = pipe.gpu_bytes()
        return pipe.read_frame(), parts


def assert_same(a, b):
    for field in FIELDS:
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    for x, y in zip(a.level_positions, b.level_positions):
        assert np.array_equal(x, y)


def test_part_bounds_cover_the_rows_within_the_limits():
    rng = np.random.default_rng(1)
    sizes = rng.integers(0, 9, 1000)
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    for max_entries, max_rows in ((8, 10**6), (50, 7), (10**6, 10**6), (10**6, 33)):
        bounds = tables.part_bounds(offsets, max_entries, max_rows)
        assert bounds[0][0] == 0 and bounds[-1][1] == 1000
        assert all(a[1] == b[0] for a, b in zip(bounds, bounds[1:]))
        for r0, r1 in bounds:
            assert r1 > r0 and r1 - r0 <= max_rows and offsets[r1] - offsets[r0] <= max_entries
    assert tables.part_bounds(offsets, 10**6, 10**6) == [(0, 1000)]
    with pytest.raises(ValueError):
        tables.part_bounds(offsets, 7, 10**6)


@pytest.mark.parametrize("views", [True, False], ids=["images", "buffers"])
@pytest.mark.parametrize("averaging", ["linear", "spherical"])
def test_split_tables_evaluate_as_unsplit(ctx, monkeypatch, car, views, averaging):
    if not views:
        monkeypatch.setattr(tables._BufferTextures, "functions", classmethod(lambda cls: None))
    plan = PlanBuilder(car).build(car, Options.create(level=2))
    whole, parts = frame_of(ctx, plan, car.positions, averaging)
    assert max(v for k, v in parts.items() if k != "bytes") == 1
    monkeypatch.setattr(storage, "MAX_BUFFER_BYTES", SMALL)
    split, parts = frame_of(ctx, plan, car.positions, averaging)
    assert parts["vertex table 1"] > 10 and parts["limit fused"] > 10, parts
    assert_same(split, whole)
    if averaging == "linear":
        assert_frames_close(split, evaluate(plan, car.positions), model_size(car.positions))


def test_split_by_the_environment_variable(ctx, monkeypatch):
    mesh = read_obj(SHAPES / "catmark_cube_creases1.obj")
    plan = PlanBuilder(mesh).build(mesh, Options.create(level=3))
    whole, one = frame_of(ctx, plan, mesh.positions)
    monkeypatch.setenv("SEMISHARP_GPU_BUFFER_LIMIT", "4096")
    split, parts = frame_of(ctx, plan, mesh.positions)
    assert parts["vertex table 2"] > 1
    # (the same entries; each part adds an offset and a buffer's rounding)
    assert one["bytes"] <= parts["bytes"] < 1.2 * one["bytes"]
    assert_same(split, whole)


def test_incremental_evaluation_of_split_tables(ctx, monkeypatch, car):
    """Local edits (patches, row lists, active rows) on split tables: the incremental evaluation
    gives the full one's bits, and those of a pipeline of unsplit tables taking the same plans."""
    options = Options.create(level=2)
    builder = PlanBuilder(car)
    mesh = car
    plan = builder.build(mesh, options)
    edges = mesh_edges(mesh)
    rng = np.random.default_rng(3)

    def limited(limit, fn, *args):
        monkeypatch.setattr(storage, "MAX_BUFFER_BYTES", limit)
        return fn(*args)

    incremental_runs = 0
    with limited(SMALL, GpuPipeline, ctx, plan) as pipe, limited(None, GpuPipeline, ctx, plan) as plain:
        for p in (pipe, plain):
            p.set_control_positions(mesh.positions)
            p.evaluate()
        assert max(len(o.parts) for o in plain._objects.values() if hasattr(o, "parts")) == 1
        for step in range(6):
            mesh = set_edges(mesh, edges[[rng.integers(len(edges))]], float(rng.choice([0.0, 1.5, 3.0])))
            plan = builder.build(mesh, options)
            limited(SMALL, pipe.set_plan, plan)
            limited(None, plain.set_plan, plan)
            pipe.evaluate()
            plain.evaluate()
            assert pipe.last_evaluation == plain.last_evaluation
            incremental_runs += pipe.last_evaluation == "incremental"
            frame = pipe.read_frame()
            assert_same(frame, plain.read_frame())
            pipe.set_control_positions(mesh.positions)
            pipe.evaluate()
            assert pipe.last_evaluation == "full"
            assert_same(frame, pipe.read_frame())
    assert incremental_runs >= 2
