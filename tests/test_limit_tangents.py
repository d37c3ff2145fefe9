"""Limit tables made another way than before: LimitTables' tangent tables by sector stay the same
after ``tangents_over`` has built them over other rows (it lets the blocks go and reads the sector
rows back from its tables), and few_triplets makes the tables from_triplets makes."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import TEST_DATA
from viewer.mesh.io import read_mesh
from viewer.options import Options
from viewer.shading.build import build_plan_parts, scheme_steps
from viewer.subdiv.tables import few_triplets, from_triplets, relabel_rows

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


@pytest.mark.parametrize("num_entries", [0, 1, 40])
def test_few_triplets_is_from_triplets(num_entries):
    rng = np.random.default_rng(num_entries)
    rows = rng.integers(0, 30, num_entries)
    cols = rng.integers(0, 5, num_entries)          # many duplicate (row, col) pairs
    weights = rng.integers(1, 4, num_entries).astype(np.float64)
    for num_rows in (30, 1000):
        assert same(few_triplets(rows, cols, weights, num_rows, 7), from_triplets(rows, cols, weights, num_rows, 7))
