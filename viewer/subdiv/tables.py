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
from scipy import sparse

from ..indexing import item_windows, offsets_from_sizes, row_items


@dataclass(frozen=True)
class _CSR:
    """The CSR arrays every table has: offsets (rows + 1,) int64, indices (nnz,) int64, weights, num_inputs."""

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


@dataclass(frozen=True)
class Table(_CSR):
    """offsets (rows + 1,) int64, indices (nnz,) int64, weights (nnz,) float64, num_inputs int."""

    @property
    def row_ids(self) -> np.ndarray:
        """(nnz,) the row of every entry."""
        return np.repeat(np.arange(self.num_rows, dtype=np.int64), np.diff(self.offsets))

    def apply(self, values: np.ndarray) -> np.ndarray:
        """Apply to (num_inputs,) or (num_inputs, k) values; returns (num_rows,) or (num_rows, k) float64."""
        values = np.asarray(values, dtype=np.float64)
        if values.shape[0] != self.num_inputs:
            raise ValueError(f"table expects {self.num_inputs} inputs, got {values.shape[0]}")
        return np.asarray(to_sparse(self) @ values)

    def diagonal(self) -> np.ndarray:
        """(min(rows, inputs),) the weight of entry (i, i) of every row."""
        return to_sparse(self).diagonal()

    def row_sums(self) -> np.ndarray:
        return np.bincount(self.row_ids, weights=self.weights, minlength=self.num_rows)

    def to_dense(self) -> np.ndarray:
        dense = np.zeros((self.num_rows, self.num_inputs))
        np.add.at(dense, (self.row_ids, self.indices), self.weights)
        return dense

    def compose(self, first: "Table") -> "Table":
        """The table of ``self.apply(first.apply(x))`` (self after first)."""
        if first.num_rows != self.num_inputs:
            raise ValueError("table sizes do not chain")
        m = to_sparse(self) @ to_sparse(first)
        m.sum_duplicates()
        return Table(m.indptr.astype(np.int64), m.indices.astype(np.int64), m.data, first.num_inputs)


def from_triplets(rows, cols, weights, num_rows: int, num_inputs: int, merge: bool = True) -> Table:
    """Build a table from (row, col, weight) triplets; duplicate (row, col) pairs are summed.

    Entries within a row are ordered by column.  The grouping is a counting sort (scipy.sparse's
    COO -> CSR conversion, linear in the number of entries), which is what keeps table building fast.
    """
    rows = np.asarray(rows, dtype=np.int64)
    cols = np.asarray(cols, dtype=np.int64)
    weights = np.asarray(weights, dtype=np.float64)
    m = sparse.csr_matrix((weights, (rows, cols)), shape=(int(num_rows), int(num_inputs)))
    if merge:
        m.sum_duplicates()
    return Table(m.indptr.astype(np.int64), m.indices.astype(np.int64), m.data, int(num_inputs))


def few_triplets(rows: np.ndarray, cols: np.ndarray, weights: np.ndarray, num_rows: int, num_inputs: int) -> Table:
    """``from_triplets`` (entries by row, then by column; duplicate (row, col) pairs summed) for a
    few entries in many rows: one sort of the entries, and the offsets from the entries counted by
    row (the sparse matrix conversion makes several passes over the rows)."""
    rows = np.asarray(rows, np.int64)
    cols = np.asarray(cols, np.int64)
    key = rows * np.int64(num_inputs) + cols
    order = np.argsort(key, kind="stable")
    key = key[order]
    first = np.flatnonzero(np.concatenate([[True], key[1:] != key[:-1]])) if key.size else np.zeros(0, np.int64)
    summed = np.add.reduceat(np.asarray(weights, np.float64)[order], first) if first.size else np.zeros(0)
    kept = order[first]
    offsets = offsets_from_sizes(np.bincount(rows[kept], minlength=int(num_rows)))
    return Table(offsets, cols[kept], summed, int(num_inputs))


def relabel_rows(table: Table, row_of: np.ndarray, num_rows: int) -> Table:
    """The table whose row ``row_of[i]`` is row i of ``table`` (``row_of`` injective; the other rows
    empty), entries kept in their order."""
    row_of = np.asarray(row_of, dtype=np.int64)
    if row_of.shape != (table.num_rows,):
        raise ValueError("one new row per row")
    sizes = np.diff(table.offsets)
    new_sizes = np.zeros(int(num_rows), np.int64)
    new_sizes[row_of] = sizes
    offsets = offsets_from_sizes(new_sizes)
    if row_of.size == 0 or (row_of[1:] > row_of[:-1]).all():
        # rows keep their order: the entries too (the arrays are shared, tables are not modified)
        return Table(offsets, table.indices, table.weights, table.num_inputs)
    # entry k of old row r goes to new_offsets[row_of[r]] + (k - old_offsets[r])
    dest = np.repeat(offsets[:-1][row_of] - table.offsets[:-1], sizes) + np.arange(table.nnz)
    indices = np.empty(table.nnz, np.int64)
    weights = np.empty(table.nnz, np.float64)
    indices[dest] = table.indices
    weights[dest] = table.weights
    return Table(offsets, indices, weights, table.num_inputs)


def to_sparse(table: Table) -> "sparse.csr_matrix":
    return sparse.csr_matrix((table.weights, table.indices, table.offsets), shape=(table.num_rows, table.num_inputs))


def identity(n: int) -> Table:
    ar = np.arange(n, dtype=np.int64)
    return Table(np.arange(n + 1, dtype=np.int64), ar, np.ones(n), n)


@dataclass(frozen=True)
class ChannelTable(_CSR):
    """A CSR table with ``k`` weights per entry: k tables over the same entries,
    ``out_j[i] = sum_k weights[k, j] in[indices[k]]`` (offsets (rows + 1,), indices (nnz,) int64,
    weights (nnz, k) float64)."""

    def channel(self, j: int) -> Table:
        """Table j (entries whose weight is 0 included), over the same arrays (its weights a view of
        column j)."""
        return Table(self.offsets, self.indices, self.weights[:, j], self.num_inputs)


class RowBlocks:
    """Assemble a table from blocks without sorting: each block gives, for a set of distinct rows,
    the same number of entries per row.  Building is a scatter (linear in the entries), and rows
    keep their entries in the order the blocks were added.  ``channels`` k > 0: every entry has k
    weights (blocks give weights (n, k) or (m, n, k)) and ``build`` gives a ChannelTable."""

    def __init__(self, num_rows: int, num_inputs: int, channels: int = 0):
        self.num_rows, self.num_inputs = int(num_rows), int(num_inputs)
        self.channels = int(channels)
        self.blocks = []

    def add(self, rows: np.ndarray, cols: np.ndarray, weights: np.ndarray | None = None) -> None:
        """rows (m,) distinct; cols (m, n); weights (n,) (the same for every row) or (m, n); None
        for a block of a layout (``layout``), weighted when its tables are made.  A block without
        rows is left out."""
        rows = np.asarray(rows, np.int64)
        if rows.size == 0:
            return
        cols = np.asarray(cols, np.int64).reshape(rows.shape[0], -1)
        if weights is not None:
            weights = np.asarray(weights, np.float64)
            shape = cols.shape + ((self.channels,) if self.channels else ())
            if weights.shape != shape:
                np.broadcast_shapes(weights.shape, shape)   # refuse what does not broadcast
                if weights.ndim == len(shape) and weights.shape[0] != 1:
                    weights = np.broadcast_to(weights, shape)
        self.blocks.append((rows, cols, weights))

    def layout(self) -> "TableLayout":
        """The table without its weights (one weight per entry): offsets, indices and where each
        block's entries went, so that tables of the same blocks with other weights are one scatter
        of weights each (TableLayout.table)."""
        offsets, indices, starts = self._place(self.blocks, self.num_rows)
        return TableLayout(offsets, indices, [(at, cols.shape[1]) for at, (_, cols, _) in zip(starts, self.blocks)],
                           self.num_inputs)

    def build(self, row_of: np.ndarray | None = None, num_rows: int | None = None) -> Table:
        """The table; with ``row_of`` (one new row per row, injective) and ``num_rows``, the table
        whose row ``row_of[i]`` is row i (``relabel_rows`` of the table, without building it first)."""
        blocks = self.blocks
        R = self.num_rows
        if row_of is not None:
            row_of = np.asarray(row_of, np.int64)
            blocks = [(row_of[rows], cols, w) for rows, cols, w in blocks]
            R = int(num_rows)
        offsets, indices, starts = self._place(blocks, R)
        k = self.channels
        weights = np.empty((indices.shape[0], k) if k else indices.shape[0], np.float64)
        for at, (rows, cols, w) in zip(starts, blocks):
            n = cols.shape[1]
            if n:
                item_windows(weights, n)[at] = row_items(w, rows.shape[0], (n, k) if k else (n,))
        if k:
            return ChannelTable(offsets, indices, weights, self.num_inputs)
        return Table(offsets, indices, weights, self.num_inputs)

    @staticmethod
    def _place(blocks: list, R: int):
        """Offsets (R + 1,), indices (nnz,) and, per block, the position (m,) of its rows' first
        entries: a row's entries follow each other, block after block."""
        counts = np.zeros(R, np.int64)
        rows_placed = 0
        for rows, cols, _ in blocks:
            if cols.shape[1]:
                counts[rows] += cols.shape[1]
                rows_placed += rows.shape[0]
        offsets = offsets_from_sizes(counts)
        indices = np.empty(int(offsets[-1]), np.int64)
        # rows distinct within a block: every row is in one block at most where the rows placed are
        # as many as the rows with entries, and then a row's entries start at its offset
        one_block = rows_placed == np.count_nonzero(counts)
        fill = offsets[:-1] if one_block else offsets[:-1].copy()
        starts = []
        for rows, cols, _ in blocks:
            n = cols.shape[1]
            at = np.take(fill, rows)
            if n:
                item_windows(indices, n)[at] = row_items(cols, rows.shape[0], (n,))
                if not one_block:
                    fill[rows] += n
            starts.append(at)
        return offsets, indices, starts


class TableLayout:
    """A table's offsets and indices and where the entries of each of its blocks are
    (RowBlocks.layout): the tables of the same blocks with other weights share them."""

    def __init__(self, offsets: np.ndarray, indices: np.ndarray, dests: list, num_inputs: int):
        """``dests``: per block, where its entries are: the (m, n) positions of its rows' entries
        (each row's at consecutive positions), or (the first positions (m,), n)."""
        self.offsets, self.indices, self.num_inputs = offsets, indices, int(num_inputs)
        self._starts = [d if isinstance(d, tuple) else (d[:, 0], d.shape[1]) for d in dests]

    @property
    def dests(self) -> list:
        """Per block, the (m, n) positions of its rows' entries."""
        return [at[:, None] + np.arange(n)[None, :] for at, n in self._starts]

    @property
    def num_blocks(self) -> int:
        return len(self._starts)

    def table(self, weights: list) -> Table:
        """The table whose block j has the weights ``weights[j]``, (n,) or (m, n) as RowBlocks.add
        takes them (the offsets and indices arrays are this layout's, shared)."""
        if len(weights) != len(self._starts):
            raise ValueError("one set of weights per block")
        out = np.empty(self.indices.shape[0], np.float64)
        for (at, n), w in zip(self._starts, weights):
            if n:
                item_windows(out, n)[at] = row_items(np.asarray(w, np.float64), at.shape[0], (n,))
        return Table(self.offsets, self.indices, out, self.num_inputs)
