"""Random tables for the table and kernel tests."""

from __future__ import annotations

import numpy as np

from viewer.subdiv.tables import Table, from_triplets


def random_table(rng, num_rows=7, num_inputs=5, nnz=20, empty_fraction=0.2, unit_rows=False) -> Table:
    """A random CSR table; about ``empty_fraction`` of the rows are empty."""
    live = np.flatnonzero(rng.random(num_rows) >= empty_fraction)
    if live.size == 0 or nnz == 0:
        return Table(np.zeros(num_rows + 1, np.int64), np.zeros(0, np.int64), np.zeros(0), num_inputs)
    t = from_triplets(rng.choice(live, nnz), rng.integers(0, num_inputs, nnz), rng.uniform(-0.5, 1.0, nnz),
                      num_rows, num_inputs)
    if unit_rows:  # positive weights summing to 1 per row (the spherical average needs them)
        w = np.abs(t.weights) + 0.05
        sums = np.bincount(t.row_ids, w, minlength=num_rows)
        t = Table(t.offsets, t.indices, w / sums[t.row_ids], num_inputs)
    return t
