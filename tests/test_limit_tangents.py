"""Limit tables made another way than before: LimitTables' tangent tables by sector stay the same
after ``tangents_over`` has built them over other rows (it lets the blocks go and reads the sector
rows back from its tables); over the normal slots, ``tangents_over_slots`` (patched tables over the
fused table's tangent channels, only the rows of sharp vertices built) stands for the tables
``tangents_over`` makes; and few_triplets makes the tables from_triplets makes."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import TEST_DATA
from viewer.mesh.io import read_mesh
from viewer.options import Options
from viewer.shading.build import build_plan_parts, scheme_steps
from viewer.subdiv.patched import PatchedTable, plain
from viewer.subdiv.tables import Table, few_triplets, from_triplets, relabel_rows

CASES = [("opensubdiv-shapes/catmark_cube_creases1.obj", "catmark"),
         ("opensubdiv-shapes/catmark_dart_edgeonly.obj", "catmark"),
         ("opensubdiv-loop-shapes/loop_cube.obj", "loop")]


def same(a, b):
    return (a.num_inputs == b.num_inputs and
            all(x.dtype == y.dtype and np.array_equal(x, y)
                for x, y in ((a.offsets, b.offsets), (a.indices, b.indices), (a.weights, b.weights))))


@pytest.mark.parametrize("path,scheme", CASES)
def test_tangents_by_sector_after_tangents_over(path, scheme):
    mesh = read_mesh(str(TEST_DATA / path))
    opts = Options(level=2, scheme=scheme)
    _, parts = build_plan_parts(mesh, opts)
    lvl, sec, slots = parts.levels[2], parts.sectors[2], parts.slots[2]
    build_limit = scheme_steps(scheme).build_limit
    fresh = build_limit(lvl, sec)
    by_sector = fresh.tangent1, fresh.tangent2

    lim = build_limit(lvl, sec)
    over_slots = lim.tangents_over(slots.sector_slot, slots.num_slots)
    for table, ref in zip(over_slots, by_sector):
        assert same(table, relabel_rows(ref, slots.sector_slot, slots.num_slots))
    # other rows again, then the tables by sector, read back from the slot tables
    S = sec.sector_vertex.shape[0]
    reverse = np.arange(S)[::-1].copy()
    for table, ref in zip(lim.tangents_over(reverse, S + 1), by_sector):
        assert same(table, relabel_rows(ref, reverse, S + 1))
    assert same(lim.tangent1, by_sector[0]) and same(lim.tangent2, by_sector[1])


def nonzero_entries(table):
    """The table without its zero-weight entries (rows in their order)."""
    t = plain(table)
    keep = t.weights != 0
    rows = np.repeat(np.arange(t.num_rows), np.diff(t.offsets))[keep]
    offsets = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=t.num_rows))]).astype(np.int64)
    return Table(offsets, t.indices[keep], np.ascontiguousarray(t.weights[keep]), t.num_inputs)


SLOT_CASES = ["catmark_cube_creases1", "catmark_cube_corner4", "catmark_dart_edgeonly", "catmark_hole_test1",
              "catmark_cubes_semisharp", "catmark_edgeonly", "catmark_car"]


@pytest.mark.parametrize("name", SLOT_CASES)
@pytest.mark.parametrize("level", [1, 2])
def test_tangents_over_slots_stand_for_tangents_over(name, level):
    mesh = read_mesh(str(TEST_DATA / "opensubdiv-shapes" / f"{name}.obj"))
    _, parts = build_plan_parts(mesh, Options(level=level))
    lvl, sec, slots = parts.levels[level], parts.sectors[level], parts.slots[level]
    build_limit = scheme_steps("catmark").build_limit
    ref = build_limit(lvl, sec).tangents_over(slots.sector_slot, slots.num_slots)
    lim = build_limit(lvl, sec)
    got = lim.tangents_over_slots(slots.sector_slot, slots.num_slots)
    sharp_v = np.flatnonzero(sec.vertex_sectors > 1)
    x = np.random.default_rng(level).normal(size=(lvl.num_vertices, 3))
    for table, want in zip(got, ref):
        assert isinstance(table, PatchedTable) and table.num_rows == slots.num_slots
        # the base: the fused table's tangent channel itself (no copy); the patch: sharp vertices' rows
        assert table.base.indices is lim.fused.indices and table.base.offsets is lim.fused.offsets
        assert np.array_equal(table.rows, np.concatenate([sharp_v, np.arange(lvl.num_vertices, slots.num_slots)]))
        # the same rows, the same entries in the same order, but for zero-weight ones
        assert same(nonzero_entries(table), want)
        assert np.array_equal(table.apply(x), want.apply(x))
    # the tables by sector are still there, as before
    fresh = build_limit(lvl, sec)
    assert same(lim.tangent1, fresh.tangent1) and same(lim.tangent2, fresh.tangent2)


def test_tangents_over_slots_elsewhere_are_tangents_over():
    """Rows that are not the normal slots' (a one-sector vertex's sector not at its own row), or no
    fused table (Loop): tangents_over's tables."""
    for path, scheme in CASES:
        mesh = read_mesh(str(TEST_DATA / path))
        _, parts = build_plan_parts(mesh, Options(level=2, scheme=scheme))
        lvl, sec = parts.levels[2], parts.sectors[2]
        build_limit = scheme_steps(scheme).build_limit
        S = sec.sector_vertex.shape[0]
        reverse = np.arange(S)[::-1].copy()
        want = build_limit(lvl, sec).tangents_over(reverse, S + 1)
        got = build_limit(lvl, sec).tangents_over_slots(reverse, S + 1)
        for table, ref in zip(got, want):
            assert not isinstance(table, PatchedTable) and same(table, ref)


@pytest.mark.parametrize("num_entries", [0, 1, 40])
def test_few_triplets_is_from_triplets(num_entries):
    rng = np.random.default_rng(num_entries)
    rows = rng.integers(0, 30, num_entries)
    cols = rng.integers(0, 5, num_entries)          # many duplicate (row, col) pairs
    weights = rng.integers(1, 4, num_entries).astype(np.float64)
    for num_rows in (30, 1000):
        assert same(few_triplets(rows, cols, weights, num_rows, 7), from_triplets(rows, cols, weights, num_rows, 7))
