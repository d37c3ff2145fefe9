"""Subdivision tables: CSR stencil records and their numpy application.

A table maps ``num_inputs`` input elements to ``num_rows`` output elements:

    out[i] = sum_{k = offsets[i]}^{offsets[i+1]-1} weights[k] * in[indices[k]]

Nothing in a table depends on positions; tables are built once per topology and sharpness and
then applied to positions, normals or blend weights as often as needed (on numpy here, in
``shaders/stencil.comp`` on the GPU).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Table:
    """offsets (rows + 1,) int64, indices (nnz,) int64, weights (nnz,) float64, num_inputs int."""

    offsets: np.ndarray
    indices: np.ndarray
    weights: np.ndarray
    num_inputs: int

    @property
    def num_rows(self) -> int:
        return int(self.offsets.shape[0] - 1)

    @property
    def nnz(self) -> int:
        return int(self.indices.shape[0])

    @property
    def row_ids(self) -> np.ndarray:
        """(nnz,) the row of every entry."""
        return np.repeat(np.arange(self.num_rows, dtype=np.int64), np.diff(self.offsets))

    def apply(self, values: np.ndarray) -> np.ndarray:
        """Apply to (num_inputs,) or (num_inputs, k) values; returns (num_rows,) or (num_rows, k) float64."""
        values = np.asarray(values, dtype=np.float64)
        if values.shape[0] != self.num_inputs:
            raise ValueError(f"table expects {self.num_inputs} inputs, got {values.shape[0]}")
        gathered = values[self.indices]
        w = self.weights if values.ndim == 1 else self.weights[:, None]
        prod = gathered * w
        out = np.zeros((self.num_rows,) + values.shape[1:], dtype=np.float64)
        np.add.at(out, self.row_ids, prod) if self.nnz < 64 else _segment_sum(prod, self.offsets, out)
        return out

    def row_sums(self) -> np.ndarray:
        return _segment_sum(self.weights, self.offsets, np.zeros(self.num_rows))

    def to_dense(self) -> np.ndarray:
        dense = np.zeros((self.num_rows, self.num_inputs))
        np.add.at(dense, (self.row_ids, self.indices), self.weights)
        return dense

    def compose(self, first: "Table") -> "Table":
        """The table of ``self.apply(first.apply(x))`` (self after first)."""
        if first.num_rows != self.num_inputs:
            raise ValueError("table sizes do not chain")
        # For each entry (i, j, w) of self and (j, k, u) of first: (i, k, w*u).
        counts = np.diff(first.offsets)[self.indices]
        rows = np.repeat(self.row_ids, counts)
        src = np.repeat(np.arange(self.nnz), counts)
        starts = np.repeat(first.offsets[self.indices], counts)
        within = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        pos = starts + within
        return from_triplets(rows, first.indices[pos], self.weights[src] * first.weights[pos],
                             self.num_rows, first.num_inputs)


def _segment_sum(values: np.ndarray, offsets: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Row sums of CSR-ordered values (rows may be empty)."""
    if values.shape[0] == 0:
        return out
    csum = np.concatenate([np.zeros((1,) + values.shape[1:]), np.cumsum(values, axis=0)])
    out[...] = csum[offsets[1:]] - csum[offsets[:-1]]
    return out


def from_triplets(rows, cols, weights, num_rows: int, num_inputs: int, merge: bool = True) -> Table:
    """Build a table from (row, col, weight) triplets; duplicate (row, col) pairs are summed.

    Entries within a row are ordered by column; zero-weight entries are kept only if merge is False.
    """
    rows = np.asarray(rows, dtype=np.int64)
    cols = np.asarray(cols, dtype=np.int64)
    weights = np.asarray(weights, dtype=np.float64)
    if merge and rows.size:
        key = rows * np.int64(num_inputs) + cols
        order = np.argsort(key, kind="stable")
        key = key[order]
        w_sorted = weights[order]
        uniq_mask = np.concatenate([[True], key[1:] != key[:-1]])
        group = np.cumsum(uniq_mask) - 1
        w = np.zeros(int(group[-1]) + 1)
        # Sum small weights first for precision: sort within group by magnitude is overkill here;
        # np.add.at sums in order, which is deterministic.
        np.add.at(w, group, w_sorted)
        ukey = key[uniq_mask]
        rows = ukey // num_inputs
        cols = ukey % num_inputs
        weights = w
    elif rows.size:
        order = np.lexsort((cols, rows))
        rows, cols, weights = rows[order], cols[order], weights[order]
    counts = np.bincount(rows, minlength=num_rows) if rows.size else np.zeros(num_rows, np.int64)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return Table(offsets, cols, weights, int(num_inputs))


def identity(n: int) -> Table:
    ar = np.arange(n, dtype=np.int64)
    return Table(np.arange(n + 1, dtype=np.int64), ar, np.ones(n), n)
