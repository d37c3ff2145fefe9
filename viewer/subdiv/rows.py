"""Row algebra of tables, plain and patched (viewer.subdiv.patched.PatchedTable), on numpy alone.

What an evaluator needs to keep a patched table's copy up to date without materializing it: the
rows of a patch as they are uploaded (``grown_patch``), chosen rows of a maybe-patched table
(``rows_of``), which rows of two tables are equal entry by entry (``same_rows``, ``equal_rows``,
``rows_differing``), the rows that are not the identity (``non_identity``), and products of a
table from its base's product (``with_patch``, ``small_apply``).  Nothing here knows the GPU.
"""

from __future__ import annotations

import numpy as np

from ..indexing import csr_items, find_sorted, in_sorted, offsets_from_sizes, union_values
from .patched import PatchedTable, stack_rows, take_rows
from .tables import Table


def patch_parts(table):
    """(base, rows, patch, num_rows) of a table: a PatchedTable's parts, or (table, None, None, rows)."""
    if isinstance(table, PatchedTable):
        return table.base, table.rows, table.patch, table.num_rows
    return table, None, None, table.num_rows


def empty_rows(like, count: int, num_inputs: int):
    shape = (0,) + np.shape(like.weights)[1:]
    return type(like)(np.zeros(count + 1, np.int64), np.zeros(0, np.int64), np.zeros(shape), int(num_inputs))


def left_empty(rows: np.ndarray, start: int, num_rows: int) -> np.ndarray:
    """The rows ``start`` .. ``num_rows`` - 1 that a patch replacing ``rows`` (sorted) leaves empty."""
    extra = np.arange(start, num_rows, dtype=np.int64)
    return extra[~in_sorted(extra, rows)] if extra.size else extra


def grown_patch(base, rows, patch, num_rows: int):
    """(table, rows) of a patch for the GPU: the patch's rows, then an empty row for every row past
    the base's that it does not replace (those rows read as empty: zero)."""
    extra = left_empty(rows, base.num_rows, num_rows)
    if not extra.size:
        return patch, rows
    return (stack_rows([patch, empty_rows(patch, extra.size, patch.num_inputs)], patch.num_inputs),
            np.concatenate([rows, extra]))


def rows_of(table, wanted: np.ndarray):
    """(table, rows) of the rows ``wanted`` (sorted, distinct) of a maybe-patched table, taken from
    its patch or its base without materializing it (in some order: for a row-list table)."""
    base, rows, patch, num_rows = patch_parts(table)
    wanted = np.asarray(wanted, np.int64)
    pos, in_patch = find_sorted(rows if rows is not None else wanted[:0], wanted)
    in_base = ~in_patch & (wanted < base.num_rows)
    empty = ~in_patch & ~in_base
    pieces = [take_rows(base, wanted[in_base])]
    if in_patch.any():
        pieces.append(take_rows(patch, pos[in_patch]))
    if empty.any():
        pieces.append(empty_rows(base, int(empty.sum()), table.num_inputs))
    order = np.concatenate([wanted[in_base], wanted[in_patch], wanted[empty]])
    return stack_rows(pieces, table.num_inputs), order


def same_rows(a, a_rows: np.ndarray, a_weights: np.ndarray, b, b_rows: np.ndarray) -> np.ndarray:
    """(k,) bool: whether row ``a_rows[i]`` of table ``a`` has the entries of row ``b_rows[i]`` of
    table ``b``, in the same order with the same weights (``a_weights``: the weights of ``a``
    compared, e.g. a three-channel table's first)."""
    sizes = a.offsets[a_rows + 1] - a.offsets[a_rows]
    same = sizes == b.offsets[b_rows + 1] - b.offsets[b_rows]
    c = np.flatnonzero(same & (sizes > 0))
    if c.size:
        ea, eb = csr_items(a.offsets, a_rows[c]), csr_items(b.offsets, b_rows[c])
        equal = (a.indices[ea] == b.indices[eb]) & (a_weights[ea] == b.weights[eb])
        same[c] = np.logical_and.reduceat(equal, offsets_from_sizes(sizes[c])[:-1])
    return same


def equal_rows(first, table) -> np.ndarray:
    """(table.num_rows,) bool: the rows of ``table`` that are the rows of ``first`` with the same
    numbers (the same entries in the same order, the same weights; for a three-channel ``first``
    its first weights); rows past ``first``'s are not."""
    out = np.zeros(table.num_rows, bool)
    n = min(first.num_rows, table.num_rows)
    if first.serial == table.serial or (first.offsets is table.offsets and first.indices is table.indices
                                        and first.weights is table.weights):    # (the same arrays: viewer.shading.normals)
        out[:n] = True
        return out
    fw = first.weights if first.weights.ndim == 1 else first.weights[:, 0]
    fo, to = first.offsets[:n + 1], table.offsets[:n + 1]
    if np.array_equal(fo, to):      # the same row sizes (then the same entry positions), entry by entry
        m = int(fo[-1])
        same = (first.indices[:m] == table.indices[:m]) & (fw[:m] == table.weights[:m])
        nonempty = np.flatnonzero(np.diff(fo) > 0)
        out[:n] = True
        if nonempty.size:
            out[nonempty] = np.logical_and.reduceat(same, fo[nonempty])
    else:
        rows = np.arange(n, dtype=np.int64)
        out[:n] = same_rows(first, rows, fw, table, rows)
    return out


def rows_differing(standing: PatchedTable, table: PatchedTable) -> np.ndarray:
    """Sorted rows in which two patched tables over the same base differ: rows of ``table``'s patch
    that ``standing``'s patch does not hold as they are (the same entries, the same weights), rows
    of ``standing``'s patch that ``table`` reads from the base, and the rows ``table`` grew by that it
    leaves empty (nothing else writes them)."""
    r0, p0, r1, p1 = standing.rows, standing.patch, table.rows, table.patch
    same = np.zeros(r1.shape[0], bool)
    pos, found = find_sorted(r0, r1)
    there = np.flatnonzero(found)
    if there.size:
        same[there] = same_rows(p1, there, p1.weights, p0, pos[there])
    gone = r0[~in_sorted(r0, r1)]
    return union_values(r1[~same], gone, left_empty(r1, standing.num_rows, table.num_rows))


def non_identity(table, row_ids: np.ndarray):
    """(mask of the rows that are not the identity row of their id, the table of those rows)."""
    sizes = np.diff(table.offsets)
    n = sizes.shape[0]
    if table.nnz:
        first = np.minimum(table.offsets[:-1], table.nnz - 1)
        identity = (sizes == 1) & (table.indices[first] == row_ids) & (table.weights[first] == 1.0)
    else:
        identity = np.zeros(n, bool)
    keep = np.repeat(~identity, sizes)
    return ~identity, Table(offsets_from_sizes(sizes[~identity]), table.indices[keep], table.weights[keep],
                            table.num_inputs)


def reads_written(read: np.ndarray, written: np.ndarray) -> bool:
    """Whether any of the elements ``read`` is one of the elements ``written``."""
    if not read.size or not written.size:
        return False
    mask = np.zeros(int(max(read.max(), written.max())) + 1, bool)
    mask[written] = True
    return bool(mask[read].any())


def corner_triples(faces, corners: np.ndarray) -> np.ndarray:
    """(3 len(corners),) int32: per face corner its vertex, the next and the previous one of its face."""
    if not corners.size:
        return np.zeros(3, np.int32)
    off = np.asarray(faces.offsets)
    idx = np.asarray(faces.indices)
    f = np.searchsorted(off, corners, side="right") - 1
    nxt = np.where(corners + 1 == off[f + 1], off[f], corners + 1)
    prv = np.where(corners == off[f], off[f + 1] - 1, corners - 1)
    return np.stack([idx[corners], idx[nxt], idx[prv]], axis=1).ravel().astype(np.int32)


def with_patch(y: np.ndarray, rows, patch, num_rows: int, x: np.ndarray) -> np.ndarray:
    """A patched table's product from its base's (``y``): the patch's rows over it, rows past the
    base's zero (``y`` itself for a plain table)."""
    if rows is None:
        return y
    out = np.zeros((num_rows,) + y.shape[1:])
    out[:y.shape[0]] = y
    if rows.size:
        out[rows] = small_apply(patch, x) if x.ndim == 1 else patch.apply(x[:patch.num_inputs])
    return out


def small_apply(table, x: np.ndarray) -> np.ndarray:
    """``table.apply(x[:table.num_inputs])`` for a 1-D x, without scipy (whose set-up is most of the
    cost for a small table)."""
    rows = np.repeat(np.arange(table.num_rows), np.diff(table.offsets))
    return np.bincount(rows, weights=table.weights * x[table.indices], minlength=table.num_rows)
