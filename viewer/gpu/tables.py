"""CSR tables on the GPU: upload a viewer.subdiv.tables.Table once, apply it with shaders/stencil.comp.

The GPU copy holds offsets and indices as int32 and weights as float32 (the numpy ``Table`` holds
int64 / float64); ``apply`` is ``Table.apply`` computed in float32, one invocation per row.
vec3 data live in buffers as float32[3 n] (no std430 vec3 padding).
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..subdiv.tables import ChannelTable, Table
from . import programs
from .programs import BINDINGS

_INT32_MAX = np.iinfo(np.int32).max


def make_buffer(ctx: moderngl.Context, data=None, nbytes: int = 0) -> moderngl.Buffer:
    """A buffer holding ``data`` (bytes-like / array) or ``nbytes`` zeros; never zero-sized (GL needs >= 1)."""
    if data is not None:
        raw = np.ascontiguousarray(data).tobytes()
        if raw:
            return ctx.buffer(raw)
        nbytes = 0
    return ctx.buffer(reserve=max(int(nbytes), 4))


def fill_buffer(buffer: moderngl.Buffer, values: np.ndarray) -> None:
    """Write ``values`` (already of the buffer's element type) at the start of ``buffer``, growing it
    (re-allocating) only when they do not fit; what lies beyond them is left as it was."""
    raw = np.ascontiguousarray(values).tobytes()
    if len(raw) > buffer.size:
        buffer.orphan(len(raw))
    if raw:
        buffer.write(raw)


def float_buffer(ctx: moderngl.Context, values: np.ndarray) -> moderngl.Buffer:
    return make_buffer(ctx, np.asarray(values, dtype=np.float32))


def int_buffer(ctx: moderngl.Context, values: np.ndarray) -> moderngl.Buffer:
    values = np.asarray(values)
    if values.size and (values.min() < -_INT32_MAX or values.max() > _INT32_MAX):
        raise ValueError("ids do not fit in int32")
    return make_buffer(ctx, values.astype(np.int32))


def read_floats(buffer: moderngl.Buffer, count: int, components: int = 1) -> np.ndarray:
    """The first ``count`` elements of a float32 buffer as float64, shape (count,) or (count, components)."""
    n = count * components
    data = np.frombuffer(buffer.read(size=4 * n), dtype=np.float32).astype(np.float64) if n else np.zeros(0)
    return data.reshape(count, components) if components > 1 else data


class GpuTable:
    """A Table's CSR arrays in three GPU buffers; ``apply(src, dst)`` runs stencil.comp.

    ``rows`` (optional, one output element per table row): row i is written to element rows[i] of
    the output and the other elements are left as they are (stencil.comp's ROW_LIST), for a table
    that changes only a few elements of an array.
    """

    def __init__(self, ctx: moderngl.Context, table: Table, rows: np.ndarray | None = None):
        self._check(table)
        self.ctx = ctx
        self._counts(table, rows)
        made = []
        try:
            for name, make, values in (("offsets", int_buffer, table.offsets), ("indices", int_buffer, table.indices),
                                       ("weights", float_buffer, table.weights)):
                made.append(make(ctx, values))
                setattr(self, name, made[-1])
            self.rows = None
            if rows is not None:
                made.append(int_buffer(ctx, rows))
                self.rows = made[-1]
        except Exception:
            for b in made:
                b.release()
            raise

    @staticmethod
    def _check(table: Table) -> None:
        if table.nnz > _INT32_MAX:
            raise ValueError("table too large for int32 offsets")
        if table.nnz and (table.indices.min() < 0 or table.indices.max() >= table.num_inputs):
            raise ValueError("table index out of range")

    def _counts(self, table: Table, rows=None) -> None:
        self.num_rows = table.num_rows
        self.num_inputs = table.num_inputs
        self.nnz = table.nnz
        if rows is not None and len(rows) != table.num_rows:
            raise ValueError("one output element per row")
        self.num_outputs = int(np.max(rows, initial=-1)) + 1 if rows is not None else table.num_rows

    def set(self, table: Table, rows: np.ndarray | None = None) -> None:
        """Refill the buffers with another table's arrays (in place where they fit); ``rows`` as in
        the constructor (only for a GpuTable made with rows)."""
        self._check(table)
        if (rows is None) != (self.rows is None):
            raise ValueError("a GpuTable keeps having (or not having) a row list")
        fill_buffer(self.offsets, np.asarray(table.offsets).astype(np.int32))
        fill_buffer(self.indices, np.asarray(table.indices).astype(np.int32))
        fill_buffer(self.weights, np.asarray(table.weights).astype(np.float32))
        if rows is not None:
            fill_buffer(self.rows, np.asarray(rows).astype(np.int32))
        self._counts(table, rows)

    def apply(self, src: moderngl.Buffer, dst: moderngl.Buffer, components: int = 3, *,
              normalize_output: bool = False, spherical: bool = False, clamp_output: bool = False,
              iterations: int = 8, step: str = "stencil") -> None:
        """dst[i] = sum_k w[k] src[idx[k]] over ``components`` floats per element (1 or 3).

        normalize_output / spherical (3 components) and clamp_output (1) select stencil.comp's
        variants; see the shader.  Buffers must hold num_inputs (src) and num_rows (dst) elements.
        """
        if components not in (1, 3):
            raise ValueError("components must be 1 or 3")
        if (normalize_output or spherical) and components != 3:
            raise ValueError("normalize_output / spherical need 3 components")
        if clamp_output and components != 1:
            raise ValueError("clamp_output needs 1 component")
        if self.num_rows == 0:
            return
        if src.glo == dst.glo and self.rows is None:
            # (with a row list the caller makes sure that no row reads an element a row writes)
            raise ValueError(f"{step}: a table cannot be applied in place")
        if src.size < 4 * components * self.num_inputs or dst.size < 4 * components * self.num_outputs:
            raise ValueError(f"{step}: buffer too small for a {self.num_rows} x {self.num_inputs} table")
        defines = {"COMPONENTS": components}
        if spherical:
            defines["SPHERICAL"] = True
            defines["SPHERICAL_ITERATIONS"] = int(iterations)
        elif normalize_output:
            defines["NORMALIZE_OUTPUT"] = True
        if clamp_output:
            defines["CLAMP_OUTPUT"] = True
        if self.rows is not None:
            defines["ROW_LIST"] = True
            self.rows.bind_to_storage_buffer(BINDINGS["TABLE_ROWS_BINDING"])
        prog = programs.compute_program(self.ctx, "stencil.comp", defines)
        self.offsets.bind_to_storage_buffer(BINDINGS["TABLE_OFFSETS_BINDING"])
        self.indices.bind_to_storage_buffer(BINDINGS["TABLE_INDICES_BINDING"])
        self.weights.bind_to_storage_buffer(BINDINGS["TABLE_WEIGHTS_BINDING"])
        src.bind_to_storage_buffer(BINDINGS["INPUT_BINDING"])
        dst.bind_to_storage_buffer(BINDINGS["OUTPUT_BINDING"])
        programs.run(self.ctx, prog, self.num_rows, step)

    def release(self) -> None:
        for b in (self.offsets, self.indices, self.weights, self.rows):
            if b is not None:
                b.release()


class GpuLimitTable:
    """A three-channel table (viewer.subdiv.tables.ChannelTable: limit position, tangent1,
    tangent2 over one set of entries) in three GPU buffers; ``apply`` runs limit_stencil.comp."""

    def __init__(self, ctx: moderngl.Context, table: ChannelTable):
        GpuTable._check(table)
        self.ctx = ctx
        self.offsets = self.indices = self.weights = None
        try:
            self.offsets = int_buffer(ctx, table.offsets)
            self.indices = int_buffer(ctx, table.indices)
            self.weights = float_buffer(ctx, table.weights.ravel())
        except Exception:
            self.release()
            raise
        self._counts(table)

    def _counts(self, table: ChannelTable) -> None:
        if table.weights.shape != (table.nnz, 3):
            raise ValueError("a limit table has three weights per entry")
        self.num_rows, self.num_inputs, self.nnz = table.num_rows, table.num_inputs, table.nnz

    def set(self, table: ChannelTable) -> None:
        GpuTable._check(table)
        fill_buffer(self.offsets, np.asarray(table.offsets).astype(np.int32))
        fill_buffer(self.indices, np.asarray(table.indices).astype(np.int32))
        fill_buffer(self.weights, np.asarray(table.weights, np.float32).ravel())
        self._counts(table)

    def apply(self, src: moderngl.Buffer, outputs, step: str = "limit stencil") -> None:
        """outputs: three buffers of num_rows vec3 (limit positions, tangent1, tangent2)."""
        if self.num_rows == 0:
            return
        prog = programs.compute_program(self.ctx, "limit_stencil.comp")
        self.offsets.bind_to_storage_buffer(BINDINGS["TABLE_OFFSETS_BINDING"])
        self.indices.bind_to_storage_buffer(BINDINGS["TABLE_INDICES_BINDING"])
        self.weights.bind_to_storage_buffer(BINDINGS["TABLE_WEIGHTS_BINDING"])
        src.bind_to_storage_buffer(BINDINGS["INPUT_BINDING"])
        for out, name in zip(outputs, ("OUTPUT_BINDING", "OUTPUT2_BINDING", "OUTPUT3_BINDING")):
            if out.size < 12 * self.num_rows:
                raise ValueError(f"{step}: output buffer too small")
            out.bind_to_storage_buffer(BINDINGS[name])
        programs.run(self.ctx, prog, self.num_rows, step)

    def release(self) -> None:
        for b in (self.offsets, self.indices, self.weights):
            if b is not None:
                b.release()
