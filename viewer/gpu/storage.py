"""How a kernel or a draw reaches an array: a storage buffer, or its texels past one storage block.

A storage block holds at most GL_MAX_SHADER_STORAGE_BLOCK_SIZE bytes (128 MiB on llvmpipe and on
several Mesa drivers: 8.4M vec4 elements, e.g. catmark_pawn's 9.6M level-7 vertices do not fit).
Tables past it are split into parts of consecutive rows (viewer.gpu.tables); an array cannot
be, since kernels gather from it at any index and write it at any row of a row list.  So an array
larger than one block is read and written through an imageBuffer over the same buffer instead: a
buffer texture holds GL_MAX_TEXTURE_BUFFER_SIZE texels (2^27 on llvmpipe: 44M vertices as float[3n],
134M as vec4[n]), which is past what fits in this machine's memory by several times.

``bind_storage(buffer, binding, defines, kind)`` binds the buffer at the role ``binding`` (a name of
programs.BINDINGS, or of a program's own table) and, where it takes the texel path, defines
TEXELS_<binding> for the program, whose loader then declares that array as an imageBuffer at
``programs.texel_unit`` (programs.preprocess; every shader reads and writes arrays through AT and
PUT, common.glsl).  The program must be chosen after its arrays are bound, with the defines they set.

``block_limit(ctx)`` is the bytes an array may have to be bound as a storage buffer, and
``buffer_limit(ctx)`` those of one table part (read as a storage buffer or as texels): the
driver's, or smaller where ``MAX_BUFFER_BYTES`` or the environment variable
SEMISHARP_GPU_BUFFER_LIMIT is set (for tests: the split tables and the texel path on small models).

Buffer textures are made with a few GL calls (moderngl makes none), from the GL library that
dispatches to the current context.  A buffer's texel views are kept on the buffer, re-attached when
it was re-allocated, and deleted with it (when the buffer object is collected).
"""

from __future__ import annotations

import ctypes
import os
import weakref

import moderngl

from ..errors import SemisharpError
from . import programs
from .programs import BINDINGS

#: bytes one buffer may hold at most (None: the driver's limits; tests set a small one)
MAX_BUFFER_BYTES: int | None = None

_GL_TEXTURE_BUFFER, _GL_MAX_TEXTURE_BUFFER_SIZE, _GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT = 0x8C2A, 0x8C2B, 0x90DF
_GL_READ_ONLY, _GL_READ_WRITE, _GL_MAX_IMAGE_UNITS = 0x88B8, 0x88BA, 0x8F38
# image format -> (GL internal format, bytes per texel)
_GL_FORMATS = {"rgba32f": (0x8814, 16), "rg32i": (0x823B, 8), "r32i": (0x8235, 4), "r32f": (0x822E, 4)}
# an array's GLSL element type -> its texels' format (programs._TEXEL_TYPES declares the same)
KIND_FORMATS = {"float": "r32f", "int": "r32i", "vec4": "rgba32f", "ivec2": "rg32i"}


def _override() -> list[int]:
    limits = []
    env = os.environ.get("SEMISHARP_GPU_BUFFER_LIMIT")
    if env:
        limits.append(int(env))
    if MAX_BUFFER_BYTES is not None:
        limits.append(int(MAX_BUFFER_BYTES))
    return limits


def _driver_limit(ctx: moderngl.Context, key: str) -> int:
    return int(ctx.info.get(key, 0) or 0)


def block_limit(ctx: moderngl.Context) -> int:
    """The most bytes an array may have to be bound as a storage buffer (past it: its texels): the
    driver's storage-block size, or a smaller override (``MAX_BUFFER_BYTES``, SEMISHARP_GPU_BUFFER_LIMIT)."""
    limits = [x for x in (_driver_limit(ctx, "GL_MAX_SHADER_STORAGE_BLOCK_SIZE"),) if x > 0] + _override()
    return max(min(limits), 16) if limits else 1 << 62


def buffer_limit(ctx: moderngl.Context, texel_bytes: int = 4) -> int:
    """The most bytes one table part's buffer may hold (read as a storage buffer or as texels of
    ``texel_bytes``): ``block_limit``, and the driver's buffer-texture size."""
    texels = texel_limit(ctx)
    return min(block_limit(ctx), max(texels * int(texel_bytes), 16)) if texels > 0 else block_limit(ctx)


def texel_limit(ctx: moderngl.Context) -> int:
    """Texels one buffer texture may hold (0: unknown)."""
    return _driver_limit(ctx, "GL_MAX_TEXTURE_BUFFER_SIZE")


def _integer(key: int, default: int = 0) -> int:
    """glGetIntegerv(key) of the current context (``default`` where no GL library can be called)."""
    fns = _BufferTextures.functions()
    if fns is None:
        return default
    value = ctypes.c_int(0)
    fns["glGetIntegerv"](key, ctypes.byref(value))
    return int(value.value)


def storage_alignment(ctx: moderngl.Context) -> int:
    """GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT: the bytes a storage range's offset is a multiple of."""
    return max(_integer(_GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT, 256), 4)   # (256: the largest any driver asks)


class _BufferTextures:
    """Buffer textures (moderngl makes none): the few GL calls, from the GL library that dispatches
    to the current context (libOpenGL, else libGL).  ``functions()`` is None where there is none."""

    _loaded = None

    @classmethod
    def functions(cls):
        if cls._loaded is None:
            cls._loaded = False
            for name in ("libOpenGL.so.0", "libGL.so.1"):
                try:
                    lib = ctypes.CDLL(name)
                    fns = {f: getattr(lib, f) for f in ("glGenTextures", "glDeleteTextures", "glBindTexture",
                                                        "glTexBuffer", "glBindImageTexture", "glGetIntegerv")}
                except (OSError, AttributeError):
                    continue
                cls._loaded = fns
                break
        return cls._loaded or None


def _attach(fns, name, buffer: moderngl.Buffer, fmt: str):
    """Point the buffer texture ``name`` (made where None) at ``buffer``'s current storage as texels
    of ``fmt``; returns its name, or None where the buffer has more texels than a buffer texture
    holds (the texture, if any, deleted)."""
    gl_format, texel = _GL_FORMATS[fmt]
    if buffer.size // texel > _integer(_GL_MAX_TEXTURE_BUFFER_SIZE):
        if name is not None:
            fns["glDeleteTextures"](1, ctypes.byref(ctypes.c_uint(name)))
        return None
    if name is None:
        handle = ctypes.c_uint(0)
        fns["glGenTextures"](1, ctypes.byref(handle))
        name = handle.value
    fns["glBindTexture"](_GL_TEXTURE_BUFFER, name)
    fns["glTexBuffer"](_GL_TEXTURE_BUFFER, gl_format, buffer.glo)
    fns["glBindTexture"](_GL_TEXTURE_BUFFER, 0)
    return name


class _BufferView:
    """An image view (a buffer texture of ``fmt``) over a storage buffer, for kernels that read it
    through an imageBuffer: llvmpipe loads image texels faster than storage-buffer elements.
    ``name`` is None where buffer textures cannot be made (no GL library to call, a driver limit);
    ``attach()`` again after the buffer is re-allocated."""

    def __init__(self, buffer: moderngl.Buffer, fmt: str):
        self.buffer, self.format = buffer, fmt
        self.name = None
        self._fns = _BufferTextures.functions()
        self.attach()

    def attach(self) -> None:
        if self._fns is not None:     # (None after: too many texels, the texture deleted)
            self.name = _attach(self._fns, self.name, self.buffer, self.format)

    def bind(self, unit: int) -> None:
        self._fns["glBindImageTexture"](unit, self.name, 0, 0, 0, _GL_READ_ONLY, _GL_FORMATS[self.format][0])

    def release(self) -> None:
        if self.name is not None:
            self._fns["glDeleteTextures"](1, ctypes.byref(ctypes.c_uint(self.name)))
        self.name = None


class _TexelViews:
    """One buffer's texel views by format (GL texture names), deleted when the buffer is collected
    (``weakref.finalize``: this holds no reference to the buffer)."""

    def __init__(self):
        self.fns = _BufferTextures.functions()
        self.names: dict = {}
        self.sizes: dict = {}

    def view(self, buffer: moderngl.Buffer, fmt: str):
        """The name of the buffer's view of ``fmt``, attached to its current storage (None: the
        buffer has more texels than a buffer texture holds)."""
        name = self.names.get(fmt)
        if name is not None and self.sizes[fmt] == buffer.size:
            return name
        name = _attach(self.fns, name, buffer, fmt)
        if name is None:
            self.names.pop(fmt, None)
            return None
        self.names[fmt], self.sizes[fmt] = name, buffer.size
        return name

    def delete(self) -> None:
        for name in self.names.values():
            self.fns["glDeleteTextures"](1, ctypes.byref(ctypes.c_uint(name)))
        self.names.clear()


def _texel_view(buffer: moderngl.Buffer, fmt: str):
    """The name of ``buffer``'s texel view of ``fmt`` (kept on the buffer; None: too many texels)."""
    views = buffer.__dict__.get("_semisharp_texels")
    if views is None:
        views = buffer._semisharp_texels = _TexelViews()
        weakref.finalize(buffer, views.delete)
    return views.view(buffer, fmt)


def takes_texels(ctx: moderngl.Context, nbytes: int) -> bool:
    """Whether an array of ``nbytes`` is bound as texels (it does not fit in one storage block and
    buffer textures can be made)."""
    return nbytes > block_limit(ctx) and _BufferTextures.functions() is not None


def texel_units_missing(ctx: moderngl.Context) -> int:
    """The image units this context's driver has (0: enough, or unknown) where it has fewer than the
    texel path may bind (programs.texel_unit of every storage binding)."""
    units = _integer(_GL_MAX_IMAGE_UNITS)
    # (the difference view's own bindings, viewer.gpu.compare, lie below the compute kernels' highest)
    need = programs.texel_unit(max(v for k, v in BINDINGS.items() if k.endswith("_BINDING"))) + 1
    return units if 0 < units < need else 0


def bind_storage(buffer: moderngl.Buffer, binding: str, defines: dict, kind: str, bindings=BINDINGS) -> bool:
    """Bind ``buffer``, an array of GLSL ``kind`` (float, int, vec4, ivec2), at the storage role
    ``binding`` (a key of ``bindings``): as a storage buffer where it fits in one block, else as
    texels at programs.texel_unit, with TEXELS_<binding> set in ``defines``.  Returns whether it
    took the texel path."""
    if not takes_texels(buffer.ctx, buffer.size):
        buffer.bind_to_storage_buffer(bindings[binding])
        return False
    fmt = KIND_FORMATS[kind]
    name = _texel_view(buffer, fmt)
    if name is None:
        texels = buffer.size // _GL_FORMATS[fmt][1]
        raise SemisharpError(f"an array of {texels} {kind} elements is more than this OpenGL driver holds in one "
                             f"buffer texture ({texel_limit(buffer.ctx)} texels): choose a lower level")
    unit = programs.texel_unit(bindings[binding])
    units = _integer(_GL_MAX_IMAGE_UNITS)
    if unit >= units:
        raise SemisharpError(f"an array of {buffer.size / 2**20:.0f} MiB is more than one storage block of this "
                             f"OpenGL driver holds, and its {units} image units are too few to read it as texels: "
                             f"choose a lower level")
    _BufferTextures.functions()["glBindImageTexture"](unit, name, 0, 0, 0, _GL_READ_WRITE, _GL_FORMATS[fmt][0])
    defines[f"TEXELS_{binding}"] = True
    return True
