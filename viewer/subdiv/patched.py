"""Patched tables: a table equal to a base table except for a few replaced rows.

A local rebuild (viewer.shading.local) changes only the rows of each table near an edit.  Rather
than splicing them into new CSR arrays (work linear in the whole table), the new table is the old
one with those rows replaced.  A normal-slot table is one too from its first build: its level's
vertex table with the rows at sharp vertices replaced (viewer.shading.normals.slot_table).

    PatchedTable(base, rows, patch, num_rows)
        row r of the table = row k of ``patch``     where rows[k] == r
                           = row r of ``base``      for every other r < base.num_rows
                           = empty                  for every other r >= base.num_rows

``rows`` is sorted and distinct; ``patch`` has ``len(rows)`` rows.  A table may grow (more rows,
more inputs) but never shrinks.  ``base`` is always a plain Table or ChannelTable: patching a
patched table merges the two patches (the newer rows win), so a GPU that holds ``base`` needs only
the patch (see viewer.gpu.pipeline).

Everything else reads a patched table as the table it stands for: ``full`` is that table (built on
first use, linear in its size, and kept), and the CSR fields and methods of Table are ``full``'s
(``apply`` excepted: the base's product with the patch's rows over it).
"""

from __future__ import annotations

import numpy as np

from ..indexing import csr_items, in_sorted, offsets_from_sizes, union_values
from .tables import SERIALS, ChannelTable, Table


def take_rows(table, rows: np.ndarray):
    """The table (Table or ChannelTable) of the given rows of ``table`` (plain, or patched: then made
    whole first), in that order."""
    table = plain(table)
    rows = np.asarray(rows, np.int64)
    offsets = offsets_from_sizes(table.offsets[rows + 1] - table.offsets[rows])
    ent = csr_items(table.offsets, rows)
    return type(table)(offsets, table.indices[ent], table.weights[ent], table.num_inputs)


def stack_rows(tables, num_inputs: int | None = None):
    """The rows of ``tables`` (of one kind) one after the other, over ``num_inputs`` inputs (default:
    the most any of them has)."""
    sizes = np.concatenate([np.diff(t.offsets) for t in tables])
    n = max(t.num_inputs for t in tables) if num_inputs is None else num_inputs
    return type(tables[-1])(offsets_from_sizes(sizes), np.concatenate([t.indices for t in tables]),
                            np.concatenate([t.weights for t in tables]), int(n))


class PatchedTable:
    """``base`` with the rows ``rows`` replaced by the rows of ``patch`` (module docstring)."""

    def __init__(self, base, rows: np.ndarray, patch, num_rows: int):
        rows = np.asarray(rows, np.int64)
        if isinstance(base, PatchedTable):
            raise TypeError("the base of a patched table is a plain table (use patch_table)")
        if patch.num_rows != rows.shape[0]:
            raise ValueError("one patch row per replaced row")
        if num_rows < base.num_rows or patch.num_inputs < base.num_inputs:
            raise ValueError("a patched table does not shrink")
        if rows.size and (rows[0] < 0 or rows[-1] >= num_rows or (rows[1:] <= rows[:-1]).any()):
            raise ValueError("replaced rows must be sorted, distinct and in range")
        self.base, self.rows, self.patch = base, rows, patch
        self.serial = next(SERIALS)      # (viewer.subdiv.tables.SERIALS: one numbering for all tables)
        self._num_rows = int(num_rows)
        self._full = None

    # ---- what it stands for
    @property
    def num_rows(self) -> int:
        return self._num_rows

    @property
    def num_inputs(self) -> int:
        return int(self.patch.num_inputs)

    @property
    def nnz(self) -> int:
        """The entries of the table it stands for (without making ``full``)."""
        base, rows = self.base, self.rows
        replaced = rows[rows < base.num_rows]
        dropped = int((base.offsets[replaced + 1] - base.offsets[replaced]).sum())
        return int(base.nnz - dropped + self.patch.nnz)

    @property
    def full(self):
        """The plain table this stands for (made on first use)."""
        if self._full is None:
            self._full = self._materialize()
        return self._full

    def _materialize(self):
        base, rows, patch = self.base, self.rows, self.patch
        n = self._num_rows
        sizes = np.zeros(n, np.int64)
        sizes[:base.num_rows] = np.diff(base.offsets)
        sizes[rows] = np.diff(patch.offsets)
        offsets = offsets_from_sizes(sizes)
        from_patch = np.zeros(n, bool)
        from_patch[rows] = True
        keep = np.flatnonzero(~from_patch[:base.num_rows])
        # base rows that stay, then patch rows, scattered to their place
        kept = take_rows(base, keep)
        src = stack_rows([kept, patch])
        order = np.concatenate([keep, rows])
        dest_start = offsets[:-1][order]
        s = np.diff(src.offsets)
        dest = np.repeat(dest_start - src.offsets[:-1], s) + np.arange(src.nnz, dtype=np.int64)
        indices = np.empty(int(offsets[-1]), np.int64)
        weights = np.empty((int(offsets[-1]),) + src.weights.shape[1:], np.float64)
        indices[dest] = src.indices
        weights[dest] = src.weights
        return type(base)(offsets, indices, weights, self.num_inputs)

    def apply(self, values: np.ndarray) -> np.ndarray:
        """Table.apply without making ``full``: the base's rows, then the patch's over them (rows past
        the base's that the patch does not replace are zero)."""
        values = np.asarray(values, dtype=np.float64)
        if values.shape[0] != self.num_inputs:
            raise ValueError(f"table expects {self.num_inputs} inputs, got {values.shape[0]}")
        base = self.base
        out = np.zeros((self._num_rows,) + values.shape[1:])
        out[:base.num_rows] = base.apply(values[:base.num_inputs])
        if self.rows.size:
            out[self.rows] = self.patch.apply(values)
        return out

    # ---- the rest of the Table interface, through ``full``
    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self.full, name)

    def __repr__(self) -> str:
        return (f"PatchedTable({self._num_rows} rows, {self.rows.shape[0]} replaced, "
                f"base {self.base.num_rows} rows)")


def patch_table(table, rows: np.ndarray, patch, num_rows: int | None = None) -> PatchedTable:
    """``table`` (plain or patched) with the rows ``rows`` (sorted, distinct) replaced by ``patch``'s;
    ``num_rows`` (default: the table's) may grow it.  A patched table's patch is merged (newer rows win)."""
    rows = np.asarray(rows, np.int64)
    num_rows = table.num_rows if num_rows is None else int(num_rows)
    if not isinstance(table, PatchedTable):
        return PatchedTable(table, rows, patch, num_rows)
    old_rows = table.rows
    if old_rows.shape == rows.shape and np.array_equal(old_rows, rows):   # the same rows again
        return PatchedTable(table.base, rows, patch, num_rows)
    return PatchedTable(table.base, *_merge(old_rows, table.patch, rows, patch), num_rows)


def _merge(old_rows: np.ndarray, old, rows: np.ndarray, new):
    """(rows, patch) of two patches merged, ``new``'s rows winning: one gather of the entries of
    both (a local rebuild merges a few new rows into a patch of many: the old patch's entries are
    copied as runs, and there are few runs)."""
    merged = union_values(old_rows, rows)
    from_new = in_sorted(merged, rows)
    sizes = np.empty(merged.shape[0], np.int64)
    starts = np.empty(merged.shape[0], np.int64)      # in the old patch's entries, then the new one's
    k = np.searchsorted(rows, merged[from_new])
    sizes[from_new] = np.diff(new.offsets)[k]
    starts[from_new] = old.nnz + new.offsets[k]
    j = np.searchsorted(old_rows, merged[~from_new])
    sizes[~from_new] = np.diff(old.offsets)[j]
    starts[~from_new] = old.offsets[j]
    # runs of rows whose entries follow one another in the sources: each run is one shift
    offsets = offsets_from_sizes(sizes)
    run = np.ones(merged.shape[0], bool)
    run[1:] = starts[1:] != starts[:-1] + sizes[:-1]
    first = np.flatnonzero(run)
    run_sizes = np.diff(np.append(offsets[first], offsets[-1]))
    src = np.arange(int(offsets[-1]), dtype=np.int64)
    src += np.repeat(starts[first] - offsets[first], run_sizes)
    indices = np.concatenate([old.indices, new.indices])[src]
    weights = np.concatenate([old.weights, new.weights])[src]
    return merged, type(new)(offsets, indices, weights, int(max(old.num_inputs, new.num_inputs)))


def plain(table):
    """The plain table a (maybe patched) table stands for."""
    return table.full if isinstance(table, PatchedTable) else table


def base_of(table):
    """The plain table a patched table patches (the table itself when it is plain)."""
    return table.base if isinstance(table, PatchedTable) else table


__all__ = ["PatchedTable", "patch_table", "plain", "base_of", "take_rows", "stack_rows", "Table", "ChannelTable"]
