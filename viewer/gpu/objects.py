"""The GL objects of a GPU pipeline, each a typed record with one owner.

``GpuObjects`` owns every object a pipeline (viewer.gpu.pipeline) holds: tables (viewer.gpu.tables),
face lists (``GpuFaces``), work buffers and arrays.  Each is held under a key, a name ("slot init";
``Key("vertex table", 2)`` for the objects of one level, named "vertex table 2", its group and
number kept), as a ``Held`` record: the object and what it was made from, by serial.  A plan with fewer levels drops
the numbered objects past its own (``drop``); ``release`` frees one object and forgets its record,
``release_all`` everything.

The rule "an object made for a table stands for it while the table is the same" has one owner,
``same``: two tables (or face lists) are the same when they have the same serial
(viewer.subdiv.tables.SERIALS), or, where that is asked for, equal arrays.  A local rebuild
(viewer.shading.local) keeps its bases, so the pipeline uploads only their patches.

``lost`` says that some object lost or changed its contents since the pipeline last cleared it
(made, cleared, released): an incremental evaluation then cannot follow.  A work buffer or array
that must grow (a local rebuild adds slots) keeps what it held (``tables.grow_buffer``), so it
is not lost.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import moderngl
import numpy as np

from ..shading.plan import Faces
from ..subdiv.rows import grown_patch, patch_parts
from .storage import bind_storage
from .tables import ActiveRows, GpuArray, GpuTable, fill_buffer, grow_buffer, int_buffer, make_buffer


def same(old, new, arrays: bool = False) -> bool:
    """Whether ``old`` (what an object was made from, or None) stands for ``new``: the same serial, or
    (``arrays``) equal arrays (tables: offsets, indices, weights, num_inputs; face lists: offsets,
    indices)."""
    if old is None or new is None:
        return False
    if old.serial == new.serial:
        return True
    if not arrays:
        return False
    if isinstance(new, Faces):
        pairs = ((old.offsets, new.offsets), (old.indices, new.indices))
    else:
        if old.num_inputs != new.num_inputs:
            return False
        pairs = ((old.offsets, new.offsets), (old.indices, new.indices), (old.weights, new.weights))
    return all(a.shape == b.shape and np.array_equal(a, b) for a, b in pairs)


class GpuFaces:
    """A face CSR (offsets, indices) in two int32 buffers, refilled in place by ``set``."""

    def __init__(self, ctx: moderngl.Context, faces: Faces):
        self.offsets = int_buffer(ctx, faces.offsets)
        try:
            self.indices = int_buffer(ctx, faces.indices)
        except Exception:
            self.offsets.release()
            raise
        self._counts(faces)

    def _counts(self, faces: Faces) -> None:
        self.num_faces = int(len(faces.offsets) - 1)
        self.num_corners = int(len(faces.indices))

    def set(self, faces: Faces) -> None:
        fill_buffer(self.offsets, np.asarray(faces.offsets).astype(np.int32))
        fill_buffer(self.indices, np.asarray(faces.indices).astype(np.int32))
        self._counts(faces)

    def bind(self, defines: dict) -> None:
        """Bind both for a face kernel (before its program is chosen: ``defines`` as storage.bind_storage)."""
        bind_storage(self.offsets, "FACE_OFFSETS_BINDING", defines, "int")
        bind_storage(self.indices, "FACE_INDICES_BINDING", defines, "int")

    def nbytes(self) -> int:
        return self.offsets.size + self.indices.size

    def release(self) -> None:
        self.offsets.release()
        self.indices.release()


class Key(str):
    """The key of one of a group of numbered objects (one per level): its name, "vertex table 2"
    (or with a suffix, "normal table 0 rest"), that keeps its group and number for ``drop``."""

    def __new__(cls, group: str, index: int, suffix: str = ""):
        key = super().__new__(cls, f"{group} {index}{suffix}")
        key.group, key.index = group + suffix, int(index)
        return key


@dataclass
class Held:
    """One object of a pipeline and what it holds."""

    obj: object                 # GpuTable | GpuLimitTable | GpuFaces | GpuArray | ActiveRows | moderngl.Buffer
    base: object = None         # the plain table (or face list) in the object's own buffers
    source: object = None       # the table it was given last (a patched one: its base and patch are held)
    derived: object = None      # a derived table's (table, row list) held (``row_table``)
    patch_of: object = None     # the table whose patch a rest table holds (viewer.gpu.derived.pair)
    values: np.ndarray | None = None   # an int list's values (``int_list``)
    zeroed: object = None       # a zero-filled buffer: the record of what wrote it since it was cleared

    def nbytes(self) -> int:
        obj = self.obj
        if hasattr(obj, "nbytes"):
            return obj.nbytes()
        if isinstance(obj, (GpuArray, ActiveRows)):
            return obj.buffer.size if obj.buffer is not None else 0
        return obj.size


class GpuObjects(Mapping):
    """The one owner of a pipeline's GL objects (module docstring): a mapping key -> object, each
    held as a Held record (``held``).  ``records`` holds the record of each derived table
    (viewer.gpu.derived) under its key, forgotten with it."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._held: dict = {}
        self.records: dict = {}
        self.lost = True

    def __getitem__(self, key):
        return self._held[key].obj

    def __iter__(self):
        return iter(self._held)

    def __len__(self) -> int:
        return len(self._held)

    def held(self, key) -> Held | None:
        return self._held.get(key)

    def obj(self, key):
        held = self._held.get(key)
        return None if held is None else held.obj

    # ------------------------------------------------------------------ tables and faces

    def table(self, key, table, kind=GpuTable):
        """The GPU copy of ``table`` (plain or patched) under ``key``: its base made, refilled in
        place or kept as it is (the same table, or equal arrays), then its patch, if any."""
        base, rows, patch, num_rows = patch_parts(table)
        held = self._held.get(key)
        if held is None:
            held = self._held[key] = Held(kind(self.ctx, base))
        elif not same(held.base, base, arrays=rows is None):
            held.obj.set(base)
        held.base = base
        gpu = held.obj
        if rows is None:
            gpu.set_patch(None)
        elif not same(held.source, table) or gpu.patch is None:
            gpu.set_patch(*grown_patch(base, rows, patch, num_rows), num_rows)
        held.source = table
        return gpu

    def tables(self, group: str, tables) -> list:
        """The GPU copies of a list of tables, one per level: Key(group, k)."""
        self.drop(group, len(tables))
        return [self.table(Key(group, k), t) for k, t in enumerate(tables)]

    def row_table(self, key, table, rows, kind=GpuTable):
        """The GPU copy of a derived table with a row list (the kernels' ROW_LIST) or without one
        under ``key``: made, refilled in place, or kept (equal arrays).  Drops its patch."""
        held = self._held.get(key)
        if held is not None and (held.obj.rows is None) != (rows is None):
            self.release(key)
            held = None
        if held is None:
            held = self._held[key] = Held(kind(self.ctx, table, rows))
        else:
            gpu, source = held.obj, held.derived
            same_rows = (rows is None) or (source is not None and source[1] is not None
                                           and np.array_equal(source[1], rows))
            if not (same_rows and same(source[0] if source else None, table, arrays=True)):
                gpu.set(table, rows)
            elif rows is not None:
                gpu.set_row_list(rows)     # (undoes rows a patch had taken over)
            gpu.set_patch(None)
        held.derived = (table, rows)
        return held.obj

    def faces(self, key, faces: Faces) -> GpuFaces:
        held = self._held.get(key)
        if held is None:
            held = self._held[key] = Held(GpuFaces(self.ctx, faces))
        elif not same(held.source, faces, arrays=True):
            held.obj.set(faces)
        held.source = faces
        return held.obj

    def int_list(self, key, values: np.ndarray) -> moderngl.Buffer:
        """An int32 buffer of ``values``, refilled only when they change."""
        held = self._held.get(key)
        if held is None:
            held = self._held[key] = Held(int_buffer(self.ctx, values))
        elif held.values is None or not np.array_equal(held.values, values):
            fill_buffer(held.obj, values.astype(np.int32))
        held.values = values
        return held.obj

    # ------------------------------------------------------------------ buffers and arrays

    def buffer(self, key, nbytes: int) -> moderngl.Buffer:
        """A work buffer of at least ``nbytes`` under ``key``, re-allocated only when it must grow
        (then by a quarter more at least: slot arrays grow by a few slots per edit), keeping what
        it held (a zero-filled buffer's new bytes are zeros)."""
        held = self._held.get(key)
        if held is not None and isinstance(held.obj, GpuArray):      # (an array under that key before)
            self.release(key)
            held = None
        if held is None:
            held = self._held[key] = Held(make_buffer(self.ctx, nbytes=nbytes))
            self.lost = True
        elif held.obj.size < nbytes:
            old = grow_buffer(self.ctx, held.obj, max(int(nbytes), held.obj.size + held.obj.size // 4, 4))
            if held.zeroed is not None:
                held.obj.write(bytes(held.obj.size - old), offset=old)
        return held.obj

    def buffers(self, group: str, sizes) -> list:
        self.drop(group, len(sizes))
        return [self.buffer(Key(group, k), n) for k, n in enumerate(sizes)]

    def array(self, key, count: int) -> GpuArray:
        """A vec3 array of the pipeline's own that kernels gather from, under ``key``: a GpuArray
        (vec4[n], read through an imageBuffer; grown keeping its elements)."""
        held = self._held.get(key)
        if held is not None and not isinstance(held.obj, GpuArray):
            self.release(key)
            held = None
        if held is None:
            held = self._held[key] = Held(GpuArray(self.ctx, count))
            self.lost = True
        else:
            held.obj.ensure(count)
        return held.obj

    def zero_filled(self, key, nbytes: int, writers) -> moderngl.Buffer:
        """``buffer`` for an array whose elements that no kernel writes read as zero: filled with
        zeros (all of it) when it is new or ``writers`` (what writes it: the derived tables'
        record) are not those of the last fill, its new bytes when it grows; elements a patch wrote
        since stay written by the patches that follow (viewer.gpu.derived)."""
        buf = self.buffer(key, nbytes)
        held = self._held[key]
        if held.zeroed is not writers:
            fill_buffer(buf, np.zeros(buf.size // 4, np.float32))
            held.zeroed = writers
            self.lost = True
        return buf

    def put(self, key, obj):
        """Hold ``obj`` (made by the caller) under ``key``."""
        self._held[key] = Held(obj)
        return obj

    # ------------------------------------------------------------------ releasing

    def release(self, key) -> None:
        """Free the object under ``key`` and forget what it was made from."""
        held = self._held.pop(key, None)
        if held is not None:
            held.obj.release()
            self.lost = True
        self.records.pop(key, None)

    def drop(self, group: str, keep: int) -> None:
        """Release the numbered objects Key(group, k) for k >= keep (a plan with fewer levels)."""
        for key in [k for k in self._held if isinstance(k, Key) and k.group == group and k.index >= keep]:
            self.release(key)

    def nbytes(self) -> int:
        """Bytes of every GPU buffer held."""
        return sum(held.nbytes() for held in self._held.values())

    def release_all(self) -> None:
        for held in self._held.values():
            held.obj.release()
        self._held.clear()
        self.records.clear()
