"""PieceBlocks (viewer.subdiv.tables) builds what RowBlocks builds from the same blocks staged as
(m, n) columns, over its own rows and over others; sectors.ring_positions finds every corner."""

import numpy as np
import pytest

from viewer.mesh.io import read_mesh
from viewer.options import Options
from viewer.shading.build import build_plan_parts
from viewer.subdiv.limit import fan_pieces
from viewer.subdiv.tables import PieceBlocks
from viewer.subdiv.sectors import ring_positions
from viewer.subdiv.tables import RowBlocks

CAR = "tests/data/opensubdiv-shapes/catmark_car.obj"


def _blocks(rng, channels, shared_row):
    """Blocks over 40 rows of 30 inputs, each as PieceBlocks pieces and as RowBlocks columns: fans
    read in place (positions an array), a run of fans (rows and positions ranges), plain columns.
    ``shared_row``: one row in two blocks (its entries block after block)."""
    values = rng.integers(0, 30, 200)
    k = (channels,) if channels else ()
    out = []
    # fans at scattered rows: columns 0, 2 of the edge half and all of the opposite half (n = 4)
    rows = np.array([3, 7, 8, 20, 31])
    start = rng.integers(0, 150, rows.shape[0])
    nbr, opp = (values, start), (values, start + 40)
    pieces = fan_pieces([0, 2, 4, 5, 6, 7], nbr, opp, 4)
    cols = np.stack([values[start], values[start + 2]] + [values[start + 40 + j] for j in range(4)], axis=1)
    out.append((rows, pieces, cols, rng.standard_normal((6,) + k)))
    # a run of fans at rows 10..17, each 4 positions after the one before
    first = 11
    run = range(first, first + 8 * 4, 4)
    pieces = [range(10, 18)] + fan_pieces(range(8), (values, run), (values, range(first + 60, first + 60 + 32, 4)), 4)
    r = np.arange(8)
    cols = np.stack([10 + r] + [values[first + 4 * r + j] for j in range(4)]
                    + [values[first + 60 + 4 * r + j] for j in range(4)], axis=1)
    out.append((range(10, 18), pieces, cols, rng.standard_normal((9,) + k)))
    # plain columns, per-row weights
    rows = np.array([0, 1, 25, 39] + ([12] if shared_row else []))
    cols = rng.integers(0, 30, (rows.shape[0], 3))
    out.append((rows, [cols[:, 0], cols[:, 1:]], cols, rng.standard_normal((rows.shape[0], 3) + k)))
    return out


def _row_blocks(blocks, channels):
    rb = RowBlocks(40, 30, channels=channels)
    for rows, _, cols, w in blocks:
        rb.add(np.arange(rows.start, rows.stop) if isinstance(rows, range) else rows, cols, w)
    return rb


def _same(a, b):
    assert a.num_inputs == b.num_inputs
    np.testing.assert_array_equal(a.offsets, b.offsets)
    np.testing.assert_array_equal(a.indices, b.indices)
    np.testing.assert_array_equal(a.weights, b.weights)
    assert a.offsets.dtype == b.offsets.dtype and a.indices.dtype == b.indices.dtype


@pytest.mark.parametrize("channels", [0, 3])
@pytest.mark.parametrize("shared_row", [False, True])
def test_piece_blocks_match_row_blocks(channels, shared_row):
    rng = np.random.default_rng(7)
    blocks = _blocks(rng, channels, shared_row)
    pb = PieceBlocks(40, 30, channels=channels)
    for rows, pieces, _, w in blocks:
        pb.add(rows, pieces, w)
    rb = _row_blocks(blocks, channels)
    _same(pb.build(), rb.build())
    # over other rows: a shift (the run stays consecutive) and a shuffle (it does not)
    for row_of in (np.arange(40) + 5, rng.permutation(50)[:40]):
        _same(pb.build(row_of, 50), rb.build(row_of, 50))


def test_ring_positions_search():
    """Without Level.ring_position made, each corner is found in its vertex's ring."""
    mesh = read_mesh(CAR)
    _, parts = build_plan_parts(mesh, Options(level=2))
    for lvl in parts.levels[1:]:
        corners = np.random.default_rng(3).integers(0, lvl.num_corners, 500)
        lvl._cache.pop("ring_position", None)
        found = ring_positions(lvl, corners)
        np.testing.assert_array_equal(found, lvl.ring_position[corners])
        assert found.dtype == np.int64
