"""Small index helpers for flat CSR arrays, shared by every layer (they know no mesh).

    offsets_from_sizes([2, 3])  -> [0, 2, 5]
    run_index([2, 3])           -> [0, 1, 0, 1, 2]      position of each element inside its run
    find_edges(sorted (E, 2) pairs, query (m, 2) pairs, n) -> (edge id of each query, found)
"""

from __future__ import annotations

import numpy as np


def offsets_from_sizes(sizes) -> np.ndarray:
    """(n + 1,) int64 CSR offsets of consecutive runs of the given sizes (summed in place: no
    concatenated copy)."""
    sizes = np.asarray(sizes)
    out = np.empty(sizes.shape[0] + 1, np.int64)
    out[0] = 0
    np.cumsum(sizes, out=out[1:])
    return out


def run_index(sizes) -> np.ndarray:
    """(sum,) int64: for runs of the given sizes laid end to end, each element's index in its run."""
    sizes = np.asarray(sizes, dtype=np.int64)
    total = int(sizes.sum())
    return np.arange(total, dtype=np.int64) - np.repeat(np.cumsum(sizes) - sizes, sizes)


def run_ranges(starts, sizes) -> np.ndarray:
    """(sum,) int64: the ranges starts[i] .. starts[i] + sizes[i] - 1 laid end to end (e.g. the
    entries of some rows of a CSR table, the corners of some faces)."""
    sizes = np.asarray(sizes, dtype=np.int64)
    # one repeat: each range's start less its place in the result, plus the result's positions
    shift = np.asarray(starts, dtype=np.int64) - (np.cumsum(sizes) - sizes)
    out = np.repeat(shift, sizes)
    out += np.arange(out.shape[0], dtype=np.int64)
    return out


def csr_items(offsets: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """The item positions of the given rows of a CSR array with ``offsets``, row after row."""
    rows = np.asarray(rows, dtype=np.int64)
    return run_ranges(offsets[rows], offsets[rows + 1] - offsets[rows])


def find_sorted(sorted_set: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(position in ``sorted_set`` (sorted distinct) of each value, whether it is there): a binary
    search, without numpy's hashing or a mask as large as the values (a position where the value is
    not there is some position of the set, or 0 in an empty set)."""
    values = np.asarray(values)
    if not sorted_set.size or not values.size:
        return np.zeros(values.shape, np.int64), np.zeros(values.shape, bool)
    at = np.minimum(np.searchsorted(sorted_set, values), sorted_set.size - 1)
    return at, sorted_set[at] == values


def in_sorted(values: np.ndarray, sorted_set: np.ndarray) -> np.ndarray:
    """Whether each value is in ``sorted_set`` (sorted distinct): ``find_sorted``'s second."""
    return find_sorted(sorted_set, values)[1]


def union_values(*arrays) -> np.ndarray:
    """The sorted distinct values of the given int arrays (None: none)."""
    parts = [np.asarray(a, np.int64) for a in arrays if a is not None]
    return unique_values(np.concatenate(parts)) if parts else np.zeros(0, np.int64)


def edge_keys(pairs: np.ndarray, num_vertices: int) -> np.ndarray:
    """(m,) int64 keys min * n + max of vertex pairs (orientation-free)."""
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    n = np.int64(max(int(num_vertices), int(pairs.max(initial=-1)) + 1, 1))
    return np.minimum(pairs[:, 0], pairs[:, 1]) * n + np.maximum(pairs[:, 0], pairs[:, 1])


def find_edges(edges: np.ndarray, query: np.ndarray, num_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """Ids of ``query`` vertex pairs (any orientation) among ``edges``, rows (i, j) with i < j sorted
    by (i, j), as a level's edge list is: (m,) ids (0 where not found) and (m,) bool found."""
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    query = np.asarray(query, dtype=np.int64).reshape(-1, 2)
    if len(edges) == 0 or len(query) == 0:
        return np.zeros(len(query), np.int64), np.zeros(len(query), bool)
    n = max(int(num_vertices), int(edges.max()) + 1, int(query.max()) + 1)
    keys = edge_keys(edges, n)
    wanted = edge_keys(query, n)
    pos = np.minimum(np.searchsorted(keys, wanted), len(keys) - 1)
    found = keys[pos] == wanted
    return np.where(found, pos, 0), found


def unique_values(values) -> np.ndarray:
    """The sorted distinct values of an int array, as ``np.unique(values)``, by one sort: numpy 2's
    ``np.unique`` hashes, which for large int64 arrays is an order of magnitude slower."""
    s = np.sort(np.asarray(values).ravel())
    if s.size == 0:
        return s
    keep = np.empty(s.shape[0], bool)
    keep[0] = True
    np.not_equal(s[1:], s[:-1], out=keep[1:])
    return s[keep]


def small_values(values) -> np.ndarray:
    """The sorted distinct values of an array of small non-negative ints (valences, sizes)."""
    values = np.asarray(values).ravel()
    return np.flatnonzero(np.bincount(values)) if values.size else np.zeros(0, np.int64)


def item_windows(a: np.ndarray, n: int) -> np.ndarray:
    """The overlapping windows ``a[i : i + n]`` (along the first axis) of a C-contiguous array as
    one void item each: assigning items scatters whole rows of entries, one copy per row, with no
    (m, n) array of entry positions (which costs more to make than the scatter itself)."""
    step = a.strides[0]
    return np.ndarray((a.shape[0] - n + 1,), np.dtype((np.void, step * n)), buffer=a, strides=(step,))


def row_items(values: np.ndarray, m: int, row_shape: tuple) -> np.ndarray:
    """Values for m rows of shape ``row_shape`` (given as (m,) + row_shape, or as one row for all)
    as void items matching ``item_windows``: (m,) or (1,)."""
    per_row = values.ndim == 1 + len(row_shape) and values.shape[0] != 1
    rows = np.ascontiguousarray(np.broadcast_to(values, ((m,) if per_row else (1,)) + row_shape))
    flat = rows.reshape(rows.shape[0], -1)
    return flat.view(np.dtype((np.void, flat.dtype.itemsize * flat.shape[1]))).reshape(-1)
