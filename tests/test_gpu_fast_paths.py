"""The evaluation's shortcuts change no bit: a table without long rows runs with SHORT_ROWS (no
test of the row length per entry), and the fused limit pass leaves the corner sums to a second
pass over the few rows that have one (viewer.gpu.pipeline.FEW_CORNER_ROWS).  Each is compared
with the pipeline run without it, full and incremental evaluations, for plans that take it."""

from __future__ import annotations

import numpy as np
import pytest

from viewer.gpu import pipeline as gpu_pipeline
from viewer.gpu import tables
from viewer.gpu.pipeline import GpuPipeline
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import PlanBuilder

from conftest import TEST_DATA
from helpers.edits import FIELDS, mesh_edges, random_edit

SHAPES = TEST_DATA / "opensubdiv-shapes"


def assert_same(a, b, what):
    for field in FIELDS:
        assert np.array_equal(getattr(a, field), getattr(b, field)), (what, field)


def frames_over_edits(ctx, mesh, options, edits=5, seed=4):
    """The frame of the plan and of ``edits`` random local edits on one pipeline, and whether
    each evaluation was incremental."""
    builder = PlanBuilder(mesh)
    rng = np.random.default_rng(seed)
    edges = mesh_edges(mesh)
    out = []
    with GpuPipeline(ctx, builder.build(mesh, options)) as pipe:
        pipe.set_control_positions(mesh.positions)
        for step in range(edits + 1):
            if step:
                mesh = random_edit(mesh, edges, rng, step)
                pipe.set_plan(builder.build(mesh, options))
            pipe.evaluate()
            out.append((pipe.read_frame(), pipe.last_evaluation, pipe._corner_rows))
    return out


@pytest.mark.parametrize("shape, level", [("catmark_car", 2), ("catmark_pole64", 2), ("catmark_cube_corner2", 3)])
def test_short_rows_change_no_bit(ctx, monkeypatch, shape, level):
    mesh = read_obj(SHAPES / f"{shape}.obj")
    options = Options.create(level=level)
    fast = frames_over_edits(ctx, mesh, options)
    seen = []
    real = tables._GpuCsr._dispatch

    def without_short_rows(self, shader, defines, step, active=None, outputs=()):
        longest = [part.longest for part in self.parts]
        seen.append(max(longest, default=0) <= tables.LONG_ROW)
        for part in self.parts:        # (as if each part had a long row: the test per entry)
            part.longest = tables.LONG_ROW + 1
        try:
            return real(self, shader, defines, step, active, outputs)
        finally:
            for part, n in zip(self.parts, longest):
                part.longest = n

    monkeypatch.setattr(tables._GpuCsr, "_dispatch", without_short_rows)
    slow = frames_over_edits(ctx, mesh, options)
    assert any(seen), "no table took SHORT_ROWS"
    if shape == "catmark_pole64":
        assert not all(seen), "the pole's rows are long"
    if shape == "catmark_car":
        assert any(kind == "incremental" for _, kind, _ in fast)
    for k, ((a, ka, _), (b, kb, _)) in enumerate(zip(fast, slow)):
        assert ka == kb
        assert_same(a, b, k)


def test_corner_sums_in_a_second_pass_change_no_bit(ctx, monkeypatch):
    # the car: a few slots with corner sums (corner-rule sectors, one-face crease sectors)
    mesh = read_obj(SHAPES / "catmark_car.obj")
    options = Options.create(level=2)
    split = frames_over_edits(ctx, mesh, options, edits=6)
    assert all(rows is not None and rows.size for _, _, rows in split), "the car's plans take the second pass"
    monkeypatch.setattr(gpu_pipeline, "FEW_CORNER_ROWS", -1.0)     # one pass reading every row's sum
    one = frames_over_edits(ctx, mesh, options, edits=6)
    assert all(rows is None for _, _, rows in one)
    assert sum(kind == "incremental" for _, kind, _ in split) >= 2
    for k, ((a, ka, _), (b, kb, _)) in enumerate(zip(split, one)):
        assert ka == kb
        assert_same(a, b, k)


def test_rows_with_entries_of_patched_tables():
    # the rows of the table a patched table stands for that have entries, over a series of edits
    mesh = read_obj(SHAPES / "catmark_car.obj")
    options = Options.create(level=2)
    builder = PlanBuilder(mesh)
    rng = np.random.default_rng(7)
    edges = mesh_edges(mesh)
    held, patched = None, 0
    for step in range(8):
        if step:
            mesh = random_edit(mesh, edges, rng, step)
        table = builder.build(mesh, options).corner_normal
        rows, held = gpu_pipeline.rows_with_entries(table, held)
        full = table.full if hasattr(table, "full") else table
        assert np.array_equal(rows, np.flatnonzero(np.diff(full.offsets) > 0)), step
        patched += hasattr(table, "full")
    assert patched >= 2


def test_a_growing_buffer_keeps_what_it_held(ctx):
    from viewer.gpu.objects import GpuObjects
    from viewer.gpu.tables import read_floats

    objs = GpuObjects(ctx)
    try:
        values = np.arange(1, 101, dtype=np.float32)
        buf = objs.buffer("work", 400)
        buf.write(values.tobytes())
        zero = objs.zero_filled("zeros", 400, writers="w")
        zero.write(values.tobytes())
        arr = objs.array("array", 25)
        arr.buffer.write(values.tobytes())
        objs.lost = False
        assert objs.buffer("work", 4000) is buf and buf.size >= 4000
        assert np.array_equal(read_floats(buf, 100), values)
        assert objs.zero_filled("zeros", 4000, writers="w") is zero
        got = read_floats(zero, zero.size // 4)
        assert np.array_equal(got[:100], values) and not got[100:].any()
        assert objs.array("array", 250) is arr and arr.capacity >= 250
        assert np.array_equal(arr.read(25).ravel(), values.reshape(25, 4)[:, :3].ravel())
        assert not objs.lost
    finally:
        objs.release_all()
