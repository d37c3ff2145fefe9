"""CSR tables on the GPU: upload a viewer.subdiv.tables.Table once, apply it with shaders/stencil.comp.

The GPU copy holds offsets as int32 and each entry's index and weight side by side (int32 and
float32 bits; the numpy ``Table`` holds int64 / float64), one load per entry, read through
imageBuffers over those buffers where GL gives buffer textures (llvmpipe loads image texels faster
than storage-buffer elements); ``apply`` is ``Table.apply`` computed in float32, one invocation per
row.  vec3 data live in buffers as float32[3 n] (no std430 vec3 padding), or as vec4[n]
(``GpuArray``, the pipeline's own arrays).

Patches (viewer.subdiv.patched): a GPU table may carry a *patch*, a few rows given as a row-list
table, run after the table's own rows and written over them (``set_patch``).  A patched table on
the GPU is its base's buffers, uploaded once, and the patch's, so taking a locally rebuilt table
uploads only the patch.  A row-list table can also drop some of its own rows (``set_row_list`` with
-1 entries): shaders skip those.

An incremental evaluation runs a table over only the rows that write some output elements
(``apply(..., active=(ActiveRows, elements))``: the kernels' ACTIVE_ROWS, the rows' list in one
buffer per frame, ``ActiveRows``).

Buffer limits: a table whose entries do not fit in one storage block (GL_MAX_SHADER_STORAGE_BLOCK_SIZE,
128 MiB on llvmpipe) or one buffer texture (GL_MAX_TEXTURE_BUFFER_SIZE texels) is held as *parts*,
runs of consecutive rows each with its own offsets (from 0), entries and row list (``_Part``); a
pass runs the kernel once per part with the uniform ``row_base`` (the part's first row), so the
kernels index a part's buffers by its local row and write the table's row.  ``buffer_limit(ctx)``
(viewer.gpu.storage) is the bytes one buffer may hold: the driver's, or ``storage.MAX_BUFFER_BYTES``
/ the environment variable SEMISHARP_GPU_BUFFER_LIMIT where set (smaller, for tests: the split path
on small models).  Arrays are not split: one larger than a storage block is bound as texels
(viewer.gpu.storage.bind_storage).

``uploaded_bytes()`` counts the bytes written into buffers by this module (for tests and timings).
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..indexing import find_sorted
from . import programs
from .programs import BINDINGS
from .storage import _BufferTextures, _BufferView, bind_storage, buffer_limit

_INT32_MAX = np.iinfo(np.int32).max
_uploaded = [0]

#: rows of more entries than this are summed with compensation by the kernels (LONG_ROW in
#: stencil.comp and limit_stencil.comp); a table with none is run with SHORT_ROWS (no test per entry)
LONG_ROW = 32


def part_bounds(offsets: np.ndarray, max_entries: int, max_rows: int) -> list[tuple[int, int]]:
    """Row ranges [r0, r1) of consecutive rows covering a CSR table's rows, each of at most
    ``max_entries`` entries and ``max_rows`` rows (one range where the table fits); a row longer
    than ``max_entries`` cannot be split."""
    offsets = np.asarray(offsets, np.int64)
    n = offsets.shape[0] - 1
    if n <= 0 or (offsets[-1] - offsets[0] <= max_entries and n <= max_rows):
        return [(0, max(n, 0))]
    if np.diff(offsets).max(initial=0) > max_entries:
        raise ValueError("a table row has more entries than one GPU buffer holds")
    bounds, r0 = [], 0
    while r0 < n:
        # the last row end within max_entries of this part's first entry, and max_rows rows at most
        r1 = int(np.searchsorted(offsets, offsets[r0] + max_entries, side="right")) - 1
        r1 = min(max(r1, r0 + 1), r0 + max_rows, n)
        bounds.append((r0, r1))
        r0 = r1
    return bounds


def uploaded_bytes() -> int:
    """Bytes written into GPU buffers by make_buffer and fill_buffer so far (a running count)."""
    return _uploaded[0]


def make_buffer(ctx: moderngl.Context, data=None, nbytes: int = 0) -> moderngl.Buffer:
    """A buffer holding ``data`` (bytes-like / array) or ``nbytes`` zeros; never zero-sized (GL needs >= 1)."""
    if data is not None:
        raw = np.ascontiguousarray(data).tobytes()
        if raw:
            _uploaded[0] += len(raw)
            return ctx.buffer(raw)
        nbytes = 0
    return ctx.buffer(reserve=max(int(nbytes), 4))


def fill_buffer(buffer: moderngl.Buffer, values: np.ndarray, offset: int = 0) -> None:
    """Write ``values`` (already of the buffer's element type) at byte ``offset`` of ``buffer``,
    growing it (re-allocating, which loses what it held) only when they do not fit; what lies
    beyond them is left as it was."""
    raw = np.ascontiguousarray(values).tobytes()
    if offset + len(raw) > buffer.size:
        if offset:
            raise ValueError("fill_buffer: values past the end of the buffer")
        buffer.orphan(len(raw))
    if raw:
        _uploaded[0] += len(raw)
        buffer.write(raw, offset=offset)


def grow_buffer(ctx: moderngl.Context, buffer: moderngl.Buffer, nbytes: int) -> int:
    """Re-allocate ``buffer`` (the same GL buffer) to ``nbytes`` keeping what it held (copied out
    to a scratch buffer and back, on the GPU); the bytes past the old size are undefined.  Returns
    the old size."""
    old = buffer.size
    scratch = ctx.buffer(reserve=old)
    try:
        ctx.copy_buffer(scratch, buffer)
        buffer.orphan(int(nbytes))
        ctx.copy_buffer(buffer, scratch, size=old)
    finally:
        scratch.release()
    return old


def float_buffer(ctx: moderngl.Context, values: np.ndarray) -> moderngl.Buffer:
    return make_buffer(ctx, np.asarray(values, dtype=np.float32))


def _int32(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values)
    if values.size and (values.min() < -_INT32_MAX or values.max() > _INT32_MAX):
        raise ValueError("ids do not fit in int32")
    return values.astype(np.int32)


def int_buffer(ctx: moderngl.Context, values: np.ndarray) -> moderngl.Buffer:
    return make_buffer(ctx, _int32(values))


def read_floats(buffer: moderngl.Buffer, count: int, components: int = 1) -> np.ndarray:
    """The first ``count`` elements of a float32 buffer as float64, shape (count,) or (count, components)."""
    n = count * components
    data = np.frombuffer(buffer.read(size=4 * n), dtype=np.float32).astype(np.float64) if n else np.zeros(0)
    return data.reshape(count, components) if components > 1 else data


def _same_array(a, b) -> bool:
    a, b = (x.buffer if isinstance(x, GpuArray) else x for x in (a, b))
    return a.glo == b.glo


class GpuArray:
    """vec3 elements as vec4[n] (w unused) in a storage buffer, which kernels write, and an rgba32f
    buffer texture over it, through which kernels that gather from it read (an imageBuffer: llvmpipe
    loads image texels faster than storage-buffer elements, measured a third faster on the car's last
    vertex table at level 3; writes stay storage-buffer stores, which are cheaper than image stores).
    Where buffer textures cannot be made it is read as the buffer (``view`` None).  ``ensure(n)``
    makes room for n elements (re-allocating by a quarter more at least when it must grow, keeping
    the elements it held)."""

    def __init__(self, ctx: moderngl.Context, count: int):
        self.ctx = ctx
        self.buffer = make_buffer(ctx, nbytes=16 * max(int(count), 1))
        self._view = _BufferView(self.buffer, "rgba32f")

    @property
    def view(self):
        return self._view.name

    @property
    def capacity(self) -> int:
        return self.buffer.size // 16

    def ensure(self, count: int) -> bool:
        """Room for ``count`` elements; True when the buffer was re-allocated."""
        if count <= self.capacity:
            return False
        grow_buffer(self.ctx, self.buffer, max(16 * int(count), self.buffer.size + self.buffer.size // 4))
        self._view.attach()
        return True

    def read(self, count: int) -> np.ndarray:
        """The first ``count`` elements as (count, 3) float64."""
        return read_floats(self.buffer, count, 4)[:, :3] if count else np.zeros((0, 3))

    def bind_view(self, unit: int) -> None:
        self._view.bind(unit)

    def release(self) -> None:
        self._view.release()
        if self.buffer is not None:
            self.buffer.release()
            self.buffer = None


def bind_array(obj, vec4: bool, binding: str, unit: str, write: bool, defines: dict, name: str) -> int:
    """Bind a kernel's array (a storage buffer, float[3n] or with ``vec4`` vec4[n], or a GpuArray:
    read through its view where it has one) and note its layout in ``defines`` (NAME_IMAGE /
    NAME_VEC4); returns how many elements it holds."""
    if isinstance(obj, GpuArray):
        if not write and obj.view is not None:
            defines[f"{name}_IMAGE"] = True
            obj.bind_view(BINDINGS[unit])
            return obj.capacity
        obj, vec4 = obj.buffer, True
    if vec4:
        defines[f"{name}_VEC4"] = True
    bind_storage(obj, binding, defines, "vec4" if vec4 else "float")
    return obj.size // (16 if vec4 else 12)


class ActiveRows:
    """The element lists of an incremental evaluation's passes (kernels compiled with ACTIVE_ROWS,
    common.glsl), one after the other in one int32 buffer: ``add(ids)`` writes a list after the
    ones before it and returns (buffer, base) for ``programs.run``; ``reset()`` starts a frame."""

    def __init__(self, ctx: moderngl.Context):
        self.buffer = make_buffer(ctx, nbytes=4096)
        self._used = 0

    def reset(self) -> None:
        self._used = 0

    def add(self, ids: np.ndarray):
        ids = _int32(ids)
        need = 4 * (self._used + ids.size)
        if need > self.buffer.size:      # (new storage: the passes run so far keep the old one)
            self.buffer.orphan(max(need, 2 * self.buffer.size))
            self._used = 0
        base = self._used
        self.buffer.write(ids.tobytes(), offset=4 * base)
        _uploaded[0] += 4 * ids.size
        self._used += ids.size
        return self.buffer, base

    def over(self, ids: np.ndarray, defines: dict):
        """(invocations, (buffer, base) of their list or None) of a pass over the listed ``ids``
        (ACTIVE_ROWS set in ``defines``): no invocations where none are listed."""
        if not ids.size:
            return 0, None
        defines["ACTIVE_ROWS"] = True
        return int(ids.size), self.add(ids)

    def release(self) -> None:
        if self.buffer is not None:
            self.buffer.release()
            self.buffer = None


def _sorted_positions(values: np.ndarray, wanted: np.ndarray, cache: list) -> np.ndarray:
    """Sorted positions i with values[i] in ``wanted`` (sorted distinct; values distinct but for
    -1), the sort of ``values`` kept in ``cache`` while it is the same array."""
    if not cache or cache[0] is not values:
        order = np.argsort(values, kind="stable")
        cache[:] = [values, np.asarray(values)[order], order]
    sv, order = cache[1], cache[2]
    at, found = find_sorted(sv, wanted)
    return np.sort(order[at[found]])


class _Part:
    """Rows r0 .. r1 - 1 of a GPU table in buffers of their own: offsets (int32, from 0), entries,
    the row list's piece (or None), and image views over the first two."""

    def __init__(self, ctx: moderngl.Context, fmt: str):
        self.ctx, self.format = ctx, fmt
        self.r0 = self.r1 = 0
        self.longest = 0           # entries of the longest row
        self.offsets = self.entries = self.rows = None
        self.views = ()

    def fill(self, r0: int, r1: int, offsets: np.ndarray, entries: np.ndarray, rows) -> None:
        """(Re)fill the buffers with rows r0 .. r1 - 1: ``offsets`` from 0, their ``entries``, ``rows``
        (their piece of the row list, int32) or None."""
        self.r0, self.r1 = int(r0), int(r1)
        self.longest = int(np.diff(offsets).max(initial=0))
        if self.offsets is None:
            self.offsets = int_buffer(self.ctx, offsets)
            self.entries = make_buffer(self.ctx, entries)
            if rows is not None:
                self.rows = int_buffer(self.ctx, rows)
            self.views = (_BufferView(self.offsets, "r32i"), _BufferView(self.entries, self.format))
            return
        fill_buffer(self.offsets, _int32(offsets))
        fill_buffer(self.entries, entries)
        if rows is not None:
            fill_buffer(self.rows, _int32(rows))
        for view in self.views:       # (the buffers may have been re-allocated)
            view.attach()

    @property
    def images(self) -> bool:
        return bool(self.views) and all(v.name is not None for v in self.views)

    def bind(self, images: bool) -> None:
        if self.rows is not None:
            self.rows.bind_to_storage_buffer(BINDINGS["TABLE_ROWS_BINDING"])
        if images:
            self.views[0].bind(BINDINGS["OFFSETS_IMAGE_UNIT"])
            self.views[1].bind(BINDINGS["ENTRIES_IMAGE_UNIT"])
        else:
            self.offsets.bind_to_storage_buffer(BINDINGS["TABLE_OFFSETS_BINDING"])
            self.entries.bind_to_storage_buffer(BINDINGS["TABLE_ENTRIES_BINDING"])

    def nbytes(self) -> int:
        return sum(b.size for b in (self.offsets, self.entries, self.rows) if b is not None)

    def release(self) -> None:
        for v in self.views:
            v.release()
        self.views = ()
        for b in (self.offsets, self.entries, self.rows):
            if b is not None:
                b.release()
        self.offsets = self.entries = self.rows = None


class _GpuCsr:
    """CSR arrays in GPU buffers and an optional patch: ``offsets`` (int32), ``entries`` (each
    entry's index and weight side by side, one load per entry: (index, weight bits) int32 pairs, or
    for three weights per entry (weights, index bits) float32 quadruples), ``rows`` (a row list or
    None).

    ``rows`` (optional, one output element per table row): row i is written to element rows[i] of
    the output and the other elements are left as they are (the kernels' ROW_LIST), for a table
    that changes only a few elements of an array; an entry -1 skips its row.

    The buffers are those of ``parts`` (``_Part``: runs of rows, one where the table fits in one
    buffer, see ``buffer_limit``); ``offsets``, ``entries`` and ``rows`` are the first part's.
    """

    channels = 0     # weights per entry: 0 (a Table) or 3 (a ChannelTable)

    def __init__(self, ctx: moderngl.Context, table, rows: np.ndarray | None = None):
        self._check(table)
        self.ctx = ctx
        self.parts: list[_Part] = []
        self._has_rows = rows is not None
        self.patch = None          # a row-list table of the same kind, run after this one's rows
        self.patch_rows = None     # (np) the elements the patch writes
        self._spare_patch = None   # a patch no longer in use, kept for its buffers
        self.row_list = None       # (np) the row list (rows), for ``rows_for``
        self._row_sort: list = []
        self._counts(table, rows)
        try:
            self._fill(table, rows)
        except Exception:
            self.release()
            raise

    @property
    def offsets(self):
        return self.parts[0].offsets if self.parts else None

    @property
    def entries(self):
        return self.parts[0].entries if self.parts else None

    @property
    def rows(self):
        return self.parts[0].rows if self.parts else None

    def _bounds(self, table) -> list[tuple[int, int]]:
        """The parts' row ranges for ``table`` under this context's buffer limit."""
        entry_bytes = 16 if self.channels else 8
        max_entries = max(buffer_limit(self.ctx, entry_bytes) // entry_bytes, 1)
        max_rows = max(buffer_limit(self.ctx, 4) // 4 - 1, 1)
        return part_bounds(table.offsets, max_entries, max_rows)

    def _fill(self, table, rows) -> None:
        """Split ``table`` (and its row list) into parts and fill their buffers, in place where
        there were parts before."""
        bounds = self._bounds(table)
        entries = self._entries(table)
        offsets = np.asarray(table.offsets, np.int64)
        rows = None if rows is None else _int32(rows)
        while len(self.parts) > len(bounds):
            self.parts.pop().release()
        fmt = "rgba32f" if self.channels else "rg32i"
        for k, (r0, r1) in enumerate(bounds):
            if k == len(self.parts):
                self.parts.append(_Part(self.ctx, fmt))
            e0, e1 = int(offsets[r0]), int(offsets[r1])
            self.parts[k].fill(r0, r1, offsets[r0:r1 + 1] - e0, entries[e0:e1],
                               None if rows is None else rows[r0:r1])

    def _check(self, table) -> None:
        if table.nnz > _INT32_MAX:
            raise ValueError("table too large for int32 offsets")
        if table.nnz and (table.indices.min() < 0 or table.indices.max() >= table.num_inputs):
            raise ValueError("table index out of range")
        if self.channels and np.shape(table.weights) != (table.nnz, self.channels):
            raise ValueError(f"a limit table has {self.channels} weights per entry")

    def _entries(self, table) -> np.ndarray:
        idx = _int32(table.indices)
        if self.channels:
            out = np.empty((table.nnz, self.channels + 1), np.float32)
            out[:, :self.channels] = table.weights
            out[:, self.channels] = idx.view(np.float32)
        else:
            out = np.empty((table.nnz, 2), np.int32)
            out[:, 0] = idx
            out[:, 1] = np.asarray(table.weights, np.float32).view(np.int32)
        return out

    def _counts(self, table, rows=None) -> None:
        self.num_rows = table.num_rows
        self.num_inputs = table.num_inputs
        self.nnz = table.nnz
        if rows is not None and len(rows) != table.num_rows:
            raise ValueError("one output element per row")
        self.num_outputs = int(np.max(rows, initial=-1)) + 1 if rows is not None else table.num_rows
        self._own_outputs, self._own_inputs = self.num_outputs, self.num_inputs
        self.row_list = None if rows is None else np.asarray(rows, np.int64)

    def rows_for(self, elements: np.ndarray) -> np.ndarray:
        """Sorted rows of this table (not its patch's) that write one of the output ``elements``
        (sorted distinct): those rows themselves, or with a row list the rows listed to them."""
        if self.row_list is None:
            return elements[:np.searchsorted(elements, self.num_rows)]
        return _sorted_positions(self.row_list, elements, self._row_sort)

    def set(self, table, rows: np.ndarray | None = None) -> None:
        """Refill the buffers with another table's arrays (in place where they fit); ``rows`` as in
        the constructor (only for a table made with rows).  Drops the patch."""
        self._check(table)
        if (rows is None) != (not self._has_rows):
            raise ValueError("a GpuTable keeps having (or not having) a row list")
        self._fill(table, rows)
        self._counts(table, rows)
        self.set_patch(None)

    def set_row_list(self, rows: np.ndarray) -> None:
        """A new row list of the same length (entries -1 skip their rows), e.g. to drop rows that a
        patch takes over."""
        if not self._has_rows or len(rows) != self.num_rows:
            raise ValueError("set_row_list: a row-list table keeps its number of rows")
        ids = _int32(rows)
        for part in self.parts:
            fill_buffer(part.rows, ids[part.r0:part.r1])
        self.row_list = np.asarray(rows, np.int64)
        self._own_outputs = int(np.max(rows, initial=-1)) + 1
        self._patched_counts()

    def set_patch(self, table, rows: np.ndarray | None = None, num_outputs: int = 0) -> None:
        """Rows run after this table's, written over its output: row i of ``table`` to element
        rows[i] (sorted or not; -1 skips).  ``num_outputs`` (default: what the rows reach) is the
        number of output elements the whole table writes.  None removes the patch."""
        if table is None:
            if self.patch is not None:
                self._spare_patch, self.patch = self.patch, None
            self.patch_rows = None
            self._patched_counts()
            return
        rows = np.asarray(rows, np.int64)
        self.patch_rows = rows
        patch = self.patch or self._spare_patch
        if patch is None:
            patch = type(self)(self.ctx, table, rows)
        else:
            patch.set(table, rows)
        self.patch, self._spare_patch = patch, None
        self._patched_counts(num_outputs)

    def _patched_counts(self, num_outputs: int = 0) -> None:
        self.num_outputs, self.num_inputs = self._own_outputs, self._own_inputs
        if self.patch is not None:
            self.num_outputs = max(self.num_outputs, self.patch.num_outputs, int(num_outputs))
            self.num_inputs = max(self.num_inputs, self.patch.num_inputs)


    def _stencil(self, src, dst, components: int, normalize_output: bool, spherical: bool,
                 clamp_output: bool, iterations: int, src_vec4: bool, dst_vec4: bool, second, step: str,
                 extra: dict | None = None, copy=None, plain_sums: bool = False, active=None) -> None:
        """Check and run stencil.comp over these entries (see GpuTable.apply)."""
        if components not in (1, 3):
            raise ValueError("components must be 1 or 3")
        if (normalize_output or spherical) and components != 3:
            raise ValueError("normalize_output / spherical need 3 components")
        if clamp_output and components != 1:
            raise ValueError("clamp_output needs 1 component")
        if _same_array(src, dst) and not self._has_rows and self.num_rows:
            # (with a row list the caller makes sure that no row reads an element a row writes)
            raise ValueError(f"{step}: a table cannot be applied in place")
        if components != 3 and (src_vec4 or dst_vec4 or isinstance(src, GpuArray) or isinstance(dst, GpuArray)):
            raise ValueError("vec4 buffers and images need 3 components")
        defines = {"COMPONENTS": components, **(extra or {})}
        if plain_sums and components == 3 and not spherical:
            defines["PLAIN_SUMS"] = True
        if components == 1:
            bind_storage(src, "INPUT_BINDING", defines, "float")
            bind_storage(dst, "OUTPUT_BINDING", defines, "float")
            room = (src.size // 4, dst.size // 4)
        else:
            room = (bind_array(src, src_vec4, "INPUT_BINDING", "SRC_IMAGE_UNIT", False, defines, "SRC"),
                    bind_array(dst, dst_vec4, "OUTPUT_BINDING", "DST_IMAGE_UNIT", True, defines, "DST"))
        if room[0] < self.num_inputs or room[1] < self.num_outputs:
            raise ValueError(f"{step}: buffer too small for a {self.num_rows} x {self.num_inputs} table")
        if spherical:
            defines["SPHERICAL"] = True
            defines["SPHERICAL_ITERATIONS"] = int(iterations)
        elif normalize_output:
            defines["NORMALIZE_OUTPUT"] = True
        if clamp_output:
            defines["CLAMP_OUTPUT"] = True
        if second is not None:
            src2, dst2, src2_vec4, dst2_vec4 = second[:4]
            if spherical or normalize_output or components != 3 or self._has_rows:
                raise ValueError(f"{step}: a second input needs plain sums of a whole table")
            defines["SECOND"] = True
            defines["SECOND_PLAIN_SUMS"] = True      # (the second outputs are normals)
            if len(second) > 4 and second[4]:
                defines["SECOND_NORMALIZE"] = True
            if (bind_array(src2, src2_vec4, "INPUT2_BINDING", "SRC2_IMAGE_UNIT", False, defines, "SECOND_SRC")
                    < self.num_inputs or
                    bind_array(dst2, dst2_vec4, "OUTPUT2_BINDING", "DST2_IMAGE_UNIT", True, defines, "SECOND_DST")
                    < self.num_rows):
                raise ValueError(f"{step}: second buffers too small")
        if copy is not None:
            if components != 3 or bind_array(copy, True, "OUTPUT3_BINDING", "COPY_IMAGE_UNIT", True, defines,
                                              "COPY") < self.num_outputs:
                raise ValueError(f"{step}: copy buffer too small")
        self._dispatch("stencil.comp", defines, step, active)

    def _dispatch(self, shader: str, defines: dict, step: str, active=None, outputs=()) -> None:
        """Run ``shader`` over the table's rows (or, with ``active`` = (ActiveRows, output
        elements), the rows that write those elements: ACTIVE_ROWS), once per part (the uniform
        ``row_base``: its first row), the part bound, ``outputs`` ((buffer, GLSL element type)
        pairs) bound to the output bindings in order."""
        if self.num_rows == 0:
            return
        listed = None
        if active is not None:
            listed = self.rows_for(active[1])
            if not listed.size:
                return
            defines["ACTIVE_ROWS"] = True
        if self._has_rows:
            defines["ROW_LIST"] = True
        defines["LONG_ROW"] = LONG_ROW
        if all(part.longest <= LONG_ROW for part in self.parts):
            defines["SHORT_ROWS"] = True
        images = all(part.images for part in self.parts)
        if images:
            defines["TABLE_IMAGES"] = True
        for (out, kind), name in zip(outputs, ("OUTPUT_BINDING", "OUTPUT2_BINDING", "OUTPUT3_BINDING")):
            bind_storage(out, name, defines, kind)
        prog = programs.compute_program(self.ctx, shader, defines)
        many = len(self.parts) > 1
        for part in self.parts:
            if listed is None:
                count, where = part.r1 - part.r0, None
            else:   # (the part's rows of the list; each added right before its pass: add() may re-allocate)
                a, b = np.searchsorted(listed, (part.r0, part.r1)) if many else (0, listed.size)
                count = int(b - a)
                where = active[0].add(listed[a:b]) if count else None
            if not count:
                continue
            part.bind(images)
            base = prog.get("row_base", None)     # (compiled out where nothing needs the table's row)
            if base is not None:
                base.value = part.r0
            programs.run(self.ctx, prog, count, f"{step} (part {part.r0}..{part.r1})" if many else step, where)

    def nbytes(self) -> int:
        """Bytes of this table's buffers (its parts', its patch's and a spare patch's)."""
        return (sum(part.nbytes() for part in self.parts)
                + sum(p.nbytes() for p in (self.patch, self._spare_patch) if p is not None))

    def release(self) -> None:
        for part in self.parts:
            part.release()
        self.parts = []
        for b in (self.patch, self._spare_patch):
            if b is not None:
                b.release()
        self.patch = self._spare_patch = None


class GpuTable(_GpuCsr):
    """A Table's CSR arrays in GPU buffers; ``apply(src, dst)`` runs stencil.comp (then the
    patch's rows, if any)."""

    def apply(self, src: moderngl.Buffer, dst: moderngl.Buffer, components: int = 3, *,
              normalize_output: bool = False, spherical: bool = False, clamp_output: bool = False,
              iterations: int = 8, src_vec4: bool = False, dst_vec4: bool = False, second=None,
              copy=None, plain_sums: bool = False, patch: bool = True, step: str = "stencil",
              active=None) -> None:
        """dst[i] = sum_k w[k] src[idx[k]] over ``components`` floats per element (1 or 3).

        normalize_output / spherical (3 components) and clamp_output (1) select stencil.comp's
        variants; see the shader.  src_vec4 / dst_vec4 (3 components): that buffer holds vec4[n],
        not float[3n].  Buffers must hold num_inputs (src) and num_outputs (dst) elements.
        ``second`` = (src2, dst2, src2_vec4, dst2_vec4[, normalize2]): the table's own rows (not the
        patch's) applied to src2 as well, written to dst2 in the same pass (plain sums only;
        normalized where normalize2 is true).
        ``copy``: a buffer the output is written to as well, as vec4[n].  ``plain_sums``: summed
        without compensation (3 components, not spherical).  ``patch=False``: the table's own rows only.
        ``active`` = (ActiveRows, sorted output elements): only the rows (own and the patch's) that
        write those elements (an incremental evaluation).
        """
        self._stencil(src, dst, components, normalize_output, spherical, clamp_output, iterations,
                      src_vec4, dst_vec4, second, step, copy=copy, plain_sums=plain_sums, active=active)
        if patch and self.patch is not None:
            self.patch._stencil(src, dst, components, normalize_output, spherical, clamp_output, iterations,
                                src_vec4, dst_vec4, None, f"{step} (patch)", copy=copy, plain_sums=plain_sums,
                                active=active)


class GpuLimitTable(_GpuCsr):
    """A three-channel table (viewer.subdiv.tables.ChannelTable: limit position, tangent1,
    tangent2 over one set of entries) in GPU buffers; ``apply`` runs limit_stencil.comp (then the
    patch's rows, if any)."""

    channels = 3

    def apply(self, src: moderngl.Buffer, outputs, step: str = "limit stencil", *, src_vec4: bool = False,
              tangents_vec4: bool = False, normals=None, limit_normals=None, active=None) -> None:
        """outputs: three buffers of num_outputs vec3 (limit positions, tangent1, tangent2); src_vec4
        / tangents_vec4: the positions read / the tangents written are vec4[n], not float[3n].
        ``normals`` = (slot normals, output, slot normals are vec4): the table's own rows' first
        weights applied to the slot normals too, normalized (plan.normal_limit's rows that are
        the limit-position rows), float[3n].  ``limit_normals`` = (corner sums, output, output is
        vec4): each row's slot's N_L from its tangents and corner sum (as limit_normals.comp),
        for the table's rows and the patch's; the corner sums as the tangents (tangents_vec4), or
        None: N_L as for a zero corner sum (the same bits where the sum is zero), without reading them."""
        for k, out in enumerate(outputs):
            if out.size < (16 if tangents_vec4 and k else 12) * self.num_outputs:
                raise ValueError(f"{step}: output buffer too small")
        defines = {"TANGENTS_VEC4": tangents_vec4}
        if bind_array(src, src_vec4, "INPUT_BINDING", "SRC_IMAGE_UNIT", False, defines, "SRC") < self.num_inputs:
            raise ValueError(f"{step}: input buffer too small")
        if limit_normals is not None:
            corners, out, out_vec4 = limit_normals
            if (corners is not None and corners.size < (16 if tangents_vec4 else 12) * self.num_outputs) or \
                    out.size < (16 if out_vec4 else 12) * self.num_outputs:
                raise ValueError(f"{step}: limit-normal buffers too small")
            # (the tangents are then not written: only N_L reads them)
            defines.update(LIMIT_NORMALS=True, LIMIT_NORMALS_VEC4=bool(out_vec4), NO_TANGENTS=True)
            if corners is not None:
                defines["CORNER_SUMS"] = True
                bind_storage(corners, "INPUT3_BINDING", defines, "vec4" if tangents_vec4 else "float")
            bind_storage(out, "OUTPUT5_BINDING", defines, "vec4" if out_vec4 else "float")
        own = dict(defines)
        if normals is not None:
            n_src, n_dst, n_vec4 = normals
            own["NORMAL_LIMIT"] = True
            own["NORMALS_PLAIN_SUMS"] = True
            if (bind_array(n_src, n_vec4, "INPUT2_BINDING", "SRC2_IMAGE_UNIT", False, own, "NORMALS") < self.num_inputs
                    or n_dst.size < 12 * self.num_rows):
                raise ValueError(f"{step}: normal buffers too small")
            bind_storage(n_dst, "OUTPUT4_BINDING", own, "float")
        kinds = ("float",) + ("vec4" if tangents_vec4 else "float",) * 2
        self._dispatch("limit_stencil.comp", own, step, active, tuple(zip(outputs, kinds)))
        if self.patch is not None:
            self.patch._dispatch("limit_stencil.comp", dict(defines), f"{step} (patch)", active,
                                 tuple(zip(outputs, kinds)))

    def apply_first_channel(self, src: moderngl.Buffer, dst: moderngl.Buffer, *, spherical: bool = False,
                            normalize_output: bool = False, src_vec4: bool = False, step: str = "first channel",
                            active=None):
        """The table's own rows' first weights alone, by stencil.comp (its variants as in
        GpuTable.apply, 3 components): e.g. the normal-limit rows that are limit-position rows,
        spherically averaged."""
        self._stencil(src, dst, 3, normalize_output, spherical, False, 8, src_vec4, False, None, step,
                      {"CHANNEL_ENTRIES": True}, active=active)

