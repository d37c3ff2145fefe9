import numpy as np

from viewer.subdiv.tables import from_triplets, identity


def random_table(rng, rows=7, inputs=5, nnz=20):
    return from_triplets(rng.integers(0, rows, nnz), rng.integers(0, inputs, nnz), rng.normal(size=nnz), rows, inputs)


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
