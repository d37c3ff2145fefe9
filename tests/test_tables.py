import numpy as np

from helpers.tables import random_table
from viewer.subdiv.tables import from_triplets, identity


def test_apply_matches_dense():
    rng = np.random.default_rng(1)
    t = random_table(rng)
    x = rng.normal(size=(5, 3))
    assert np.allclose(t.apply(x), t.to_dense() @ x)
    assert np.allclose(t.apply(x[:, 0]), t.to_dense() @ x[:, 0])


def test_duplicates_are_merged_and_empty_rows_allowed():
    t = from_triplets([0, 0, 2], [1, 1, 0], [0.25, 0.5, 1.0], 3, 2)
    assert list(t.offsets) == [0, 1, 1, 2]
    assert t.weights[0] == 0.75
    assert np.allclose(t.apply(np.array([3.0, 4.0])), [3.0, 0.0, 3.0])


def test_compose_is_matrix_product():
    rng = np.random.default_rng(2)
    a = random_table(rng, 6, 7, 25)
    b = random_table(rng, 7, 5, 25)
    assert np.allclose(a.compose(b).to_dense(), a.to_dense() @ b.to_dense())
    assert np.allclose(identity(6).compose(a).to_dense(), a.to_dense())


def test_row_sums_and_diagonal():
    t = from_triplets([0, 0, 1], [0, 1, 1], [0.3, 0.7, 2.0], 2, 2)
    assert np.allclose(t.row_sums(), [1.0, 2.0])
    assert np.allclose(t.diagonal(), [0.3, 2.0])


def _reference_rows(num_rows, blocks):
    # each row's entries block after block, in the order the blocks were added
    rows = [[] for _ in range(num_rows)]
    for r, cols, w in blocks:
        for i, row in enumerate(r):
            for j in range(cols.shape[1]):
                rows[row].append((cols[i, j], w[i, j]))
    return rows


def test_row_blocks_match_a_row_by_row_assembly():
    from viewer.subdiv.tables import RowBlocks, TableLayout
    rng = np.random.default_rng(3)
    R, V = 12, 9
    for one_block in (True, False):
        rb = RowBlocks(R, V)
        lay = RowBlocks(R, V)
        blocks = []
        order = rng.permutation(R)
        parts = [order[:4], order[4:9], order[9:]] if one_block else [order[:6], order[3:10], order[8:]]
        for n, rows in zip((3, 1, 5), parts):
            cols = rng.integers(0, V, (rows.size, n))
            shared = n == 3                  # the same weights for every row
            w = rng.normal(size=n) if shared else rng.normal(size=(rows.size, n))
            rb.add(rows, cols, w)
            lay.add(rows, cols)
            blocks.append((rows, cols, np.broadcast_to(w, cols.shape)))
        ref = _reference_rows(R, blocks)
        t = rb.build()
        assert list(np.diff(t.offsets)) == [len(r) for r in ref]
        assert [(int(c), float(w)) for r in ref for c, w in r] == list(zip(t.indices.tolist(), t.weights.tolist()))
        layout = lay.layout()
        t2 = layout.table([b[2] for b in blocks])
        assert np.array_equal(t2.indices, t.indices) and np.array_equal(t2.weights, t.weights)
        # a layout given its entry positions as (m, n) arrays makes the same tables
        t3 = TableLayout(layout.offsets, layout.indices, layout.dests, V).table([b[2] for b in blocks])
        assert np.array_equal(t3.weights, t.weights)
        # relabelled rows
        row_of = rng.permutation(R + 3)[:R]
        t4 = rb.build(row_of, R + 3)
        for i in range(R):
            a, b = t.offsets[i], t.offsets[i + 1]
            c, d = t4.offsets[row_of[i]], t4.offsets[row_of[i] + 1]
            assert np.array_equal(t.indices[a:b], t4.indices[c:d]) and np.array_equal(t.weights[a:b], t4.weights[c:d])


def test_row_blocks_with_channels():
    from viewer.subdiv.tables import RowBlocks
    rng = np.random.default_rng(4)
    R, V, k = 8, 6, 3
    rb = RowBlocks(R, V, channels=k)
    rows_a, rows_b = np.array([5, 1, 2]), np.array([0, 7, 3, 4])
    cols_a, cols_b = rng.integers(0, V, (3, 2)), rng.integers(0, V, (4, 3))
    w_a, w_b = rng.normal(size=(3, 2, k)), rng.normal(size=(3, k))      # per row; shared by the rows
    rb.add(rows_a, cols_a, w_a)
    rb.add(rows_b, cols_b, w_b)
    t = rb.build()
    for j in range(k):
        blocks = [(rows_a, cols_a, w_a[:, :, j]), (rows_b, cols_b, np.broadcast_to(w_b[:, j], cols_b.shape))]
        ref = _reference_rows(R, blocks)
        assert list(np.diff(t.offsets)) == [len(r) for r in ref]
        assert [(int(c), float(w)) for r in ref for c, w in r] == list(zip(t.indices.tolist(), t.weights[:, j].tolist()))
