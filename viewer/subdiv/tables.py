"""Subdivision tables: CSR stencil records and their numpy application.

A table maps ``num_inputs`` input elements to ``num_rows`` output elements:

    out[i] = sum_{k = offsets[i]}^{offsets[i+1]-1} weights[k] * in[indices[k]]

Nothing in a table depends on positions; tables are built once per topology and sharpness and
then applied to positions, normals or blend weights as often as needed (on numpy here, in
``shaders/stencil.comp`` on the GPU).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy import sparse

from ..indexing import item_windows, offsets_from_sizes, row_items


#: Serials of tables (plain and patched: viewer.subdiv.patched), one per table made, never reused.
SERIALS = itertools.count(1)


@dataclass(frozen=True)
class _CSR:
    """The CSR arrays every table has: offsets (rows + 1,) int64, indices (nnz,) int64, weights, num_inputs.

    ``serial`` names the table: a table made (or copied with dataclasses.replace) gets a new one.
    What was made from a table, e.g. its GPU copy, is known to stand for it by its serial."""

    offsets: np.ndarray
    indices: np.ndarray
    weights: np.ndarray
    num_inputs: int
    serial: int = field(init=False, default_factory=lambda: next(SERIALS), compare=False, repr=False)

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


class PieceBlocks:
    """Assemble a table from blocks without sorting: each block gives, for a set of distinct rows,
    the same number of entries per row; rows keep their entries in the order the blocks were added,
    and building is a scatter (linear in the entries).  Each block's columns are given in pieces
    written straight into the table, one after the other:

        an (m,) or (m, w) int array, or a range   the piece's columns of every row;
        (values, positions, w)                     values[positions[i] : positions[i] + w] for
                                                   row i: a fan of consecutive ring positions.

    A block's rows are an (m,) array, or a range of consecutive rows whose pieces' positions are
    ranges too (row i's at start + i step): a run of fans of consecutive vertices.  Where every row
    of the table is in one block, such a block's entries are one (m, n) slice of the table, copied
    by slices with no index array at all.  ``channels`` k > 0: k weights per
    entry, and ``build`` gives a ChannelTable.

    (RowBlocks: blocks of one (m, n) array of columns each.)  The limit tables
    (viewer.subdiv.limit) are the largest tables of a plan and most of their rows are the fans of
    regular vertices, in long runs (refinement numbers a level's vertex, face and edge points
    block by block): a staged (m, w) block of columns, the copy of some of its columns that a
    tangent table needs, and a scatter through an index array per piece are each a pass over
    memory as large as the tables."""

    def __init__(self, num_rows: int, num_inputs: int, channels: int = 0):
        self.num_rows, self.num_inputs, self.channels = int(num_rows), int(num_inputs), int(channels)
        self.blocks = []

    def add(self, rows, pieces: list, weights: np.ndarray) -> None:
        """rows (m,) distinct, or a range; pieces as the class docstring says; weights (n,) (the
        same for every row) or (m, n), with a last axis of k where the table has k channels (n: the
        pieces' columns).  A block without rows or columns is left out."""
        if not isinstance(rows, range):
            rows = np.asarray(rows, np.int64)
        n = sum(_piece_width(p) for p in pieces)
        if len(rows) and n:
            self.blocks.append((rows, pieces, n, np.asarray(weights, np.float64)))

    def joined(self, other: "PieceBlocks") -> "PieceBlocks":
        """The blocks of both (of distinct rows) as one PieceBlocks."""
        out = type(self)(self.num_rows, self.num_inputs, self.channels)
        out.blocks = self.blocks + other.blocks
        return out

    def build(self, row_of: np.ndarray | None = None, num_rows: int | None = None):
        """The table; with ``row_of`` (one new row per row, injective) and ``num_rows``, the table
        whose row ``row_of[i]`` is row i (``relabel_rows`` of the table, without building it first)."""
        blocks = self._blocks_over(row_of)
        offsets, indices, places = self._place(blocks, self.num_rows if row_of is None else int(num_rows))
        k = self.channels
        weights = np.empty((indices.shape[0], k) if k else indices.shape[0], np.float64)
        for (rows, _, n, w), at in zip(blocks, places):
            m = len(rows)
            # each row's weights one item (a range of rows: every n-th item of one slice; a broadcast
            # of (m, n) weights row by row is several times slower)
            dest = item_windows(weights, n)
            dest[slice(at, at + m * n, n) if isinstance(at, int) else at] = row_items(w, m, (n, k) if k else (n,))
        if not k:
            return Table(offsets, indices, weights, self.num_inputs)
        return ChannelTable(offsets, indices, weights, self.num_inputs)

    def _blocks_over(self, row_of):
        return self.blocks if row_of is None else [(_mapped_rows(b[0], row_of),) + b[1:] for b in self.blocks]

    @staticmethod
    def _place(blocks: list, R: int):
        """Offsets (R + 1,), indices (nnz,) and, per block, where its rows' entries start: an int
        for a range of rows written as one slice, else (m,) positions."""
        # the entries per row, counted in place in the offsets' tail (no copies of them)
        offsets = np.zeros(R + 1, np.int64)
        counts = offsets[1:]
        for rows, _, n, _ in blocks:
            counts[slice(rows.start, rows.stop) if isinstance(rows, range) else rows] += n
        one_block = sum(len(b[0]) for b in blocks) == np.count_nonzero(counts)
        np.cumsum(counts, out=counts)
        indices = np.empty(int(offsets[-1]), np.int64)
        # every row in one block at most (as many rows placed as rows with entries, counted above): a
        # row's entries start at its offset, and a range of rows has its entries in one slice
        fill = offsets[:-1] if one_block else offsets[:-1].copy()
        places = []
        for rows, pieces, n, _ in blocks:
            if isinstance(rows, range) and one_block:
                m, at = len(rows), int(fill[rows.start])
                col = 0
                for p in pieces:             # each row's columns of a piece one item
                    width = _piece_width(p)
                    item_windows(indices, width)[at + col:at + col + m * n:n] = _piece_items(p, m)
                    col += width
                places.append(at)
                continue
            rows = _as_index(rows)
            m = rows.shape[0]
            at = np.take(fill, rows)
            col = 0
            for p in pieces:
                to = at + col if col else at
                width = _piece_width(p)
                if isinstance(p, tuple):
                    values, positions = p[0], _as_index(p[1])
                    if width == 1:
                        indices[to] = np.take(values, positions)
                    else:
                        item_windows(indices, width)[to] = item_windows(values, width)[positions]
                elif width == 1:
                    indices[to] = _as_index(p).reshape(-1)
                else:
                    item_windows(indices, width)[to] = row_items(p, m, (width,))
                col += width
            places.append(at)
            if not one_block:
                fill[rows] += n
        return offsets, indices, places


def _piece_width(p) -> int:
    """The columns of a PieceBlocks piece."""
    if isinstance(p, tuple):
        return int(p[2])
    return 1 if isinstance(p, range) or p.ndim == 1 else int(p.shape[1])


def _as_index(r) -> np.ndarray:
    """A range as an int64 array (an array as it is)."""
    return np.arange(r.start, r.stop, r.step, dtype=np.int64) if isinstance(r, range) else r


def _piece_items(p, m: int) -> np.ndarray:
    """(m,) the columns of a piece of a block of a range of rows (positions: a range), one void item
    per row (``item_windows``), as a view of its values where the piece is a fan."""
    if not isinstance(p, tuple):
        return row_items(_as_index(p).reshape(m, -1), m, (_piece_width(p),))
    values, positions, width = p
    return item_windows(values, width)[positions.start:positions.start + m * positions.step:positions.step]


def _mapped_rows(rows, row_of: np.ndarray):
    """The rows ``row_of[rows]``: a range where a range maps to consecutive rows."""
    if not isinstance(rows, range):
        return np.take(row_of, rows)
    mapped = row_of[rows.start:rows.stop:rows.step]
    first = int(mapped[0])
    if int(mapped[-1]) - first == len(rows) - 1 and (np.diff(mapped) == 1).all():
        return range(first, first + len(rows))
    return mapped


class RowBlocks(PieceBlocks):
    """PieceBlocks whose blocks give their columns as one (m, n) array each; a block's weights may
    also be left out (None) for a layout of the table (``layout``), weighted when its tables are
    made."""

    def add(self, rows: np.ndarray, cols: np.ndarray, weights: np.ndarray | None = None) -> None:
        """rows (m,) distinct; cols (m, n); weights (n,) (the same for every row) or (m, n), with a
        last axis of k where the table has k channels; None for a block of a layout.  A block
        without rows or columns is left out."""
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
        if cols.shape[1]:
            self.blocks.append((rows, [cols], cols.shape[1], weights))

    def layout(self) -> "TableLayout":
        """The table without its weights (one weight per entry): offsets, indices and where each
        block's entries went, so that tables of the same blocks with other weights are one scatter
        of weights each (TableLayout.table)."""
        offsets, indices, places = self._place(self.blocks, self.num_rows)
        return TableLayout(offsets, indices, [(at, n) for at, (_, _, n, _) in zip(places, self.blocks)],
                           self.num_inputs)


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
