"""Shader loading: files in shaders/, #include expansion, injected #defines, #line, a program cache.

Every shader is a file in the top-level ``shaders/`` folder (installed as ``viewer._shaders``).  The
loader

* expands ``#include "common.glsl"`` (recursively, each file once per program) and surrounds the
  included text with ``#line`` directives;
* injects ``#define``s right after the ``#version`` line: the buffer bindings of ``BINDINGS`` (one
  table shared by Python and GLSL, so the two can never disagree), ``SEMISHARP_BINDINGS`` (the guard
  that ``common.glsl`` checks with ``#error``), the host's values an included file needs
  (``INCLUDE_DEFINES``: ``colormap.glsl`` gets the heat map's stops from viewer.colormap) and the
  caller's defines, followed by ``#line`` so the compiler's line numbers are those of the file;
* caches compiled programs per (context, file names, defines).

Line numbers of included files are offset by ``_FILE_LINE_STRIDE * k`` (k = 1, 2, ... in include
order) in the ``#line`` directives, and ``k`` is also the source-string number.  Mesa reports the
source-string number only for preprocessor and syntax errors (``0`` for semantic ones), so the
offset is what identifies the file reliably.  A compile error is re-raised as ``SemisharpError``
``"shaders/FILE:LINE: error: ... (compiling NAME with DEFINES)"``.
"""

from __future__ import annotations

import re
import weakref
import moderngl

from .. import colormap
from ..errors import SemisharpError

# Shader storage buffer binding points, by role.  At most 16 per stage (GL 4.3 minimum is 8 for
# compute and 0 for vertex shaders; Mesa and every desktop driver give 16 or more).
BINDINGS = {
    # stencil tables (stencil.comp)
    "TABLE_OFFSETS_BINDING": 0,
    "TABLE_ENTRIES_BINDING": 1,       # (index, weight) pairs; (three weights, index) for limit_stencil.comp
    # generic kernel inputs / output
    "INPUT_BINDING": 3,
    "OUTPUT_BINDING": 4,
    "INPUT2_BINDING": 5,
    "INPUT3_BINDING": 6,
    # face CSR (start_vectors.comp, corner_cross.comp)
    "FACE_OFFSETS_BINDING": 7,
    "FACE_INDICES_BINDING": 8,
    "TABLE_ROWS_BINDING": 9,          # stencil.comp with ROW_LIST
    "OUTPUT2_BINDING": 10,            # limit_stencil.comp, stencil.comp with SECOND
    "OUTPUT3_BINDING": 11,
    "OUTPUT4_BINDING": 12,            # limit_stencil.comp with NORMAL_LIMIT
    "OUTPUT5_BINDING": 13,            # limit_stencil.comp with LIMIT_NORMALS
    "ACTIVE_ROWS_BINDING": 14,        # any compute kernel with ACTIVE_ROWS (common.glsl)
    # image units of the arrays read through imageBuffers (viewer.gpu.tables.GpuArray)
    "SRC_IMAGE_UNIT": 0,
    "SRC2_IMAGE_UNIT": 1,
    "OFFSETS_IMAGE_UNIT": 2,          # a table's offsets and entries (TABLE_IMAGES)
    "ENTRIES_IMAGE_UNIT": 3,
    # drawing (surface.vert, cage.vert)
    "POSITIONS_BINDING": 0,
    "LIMIT_NORMALS_BINDING": 1,
    "SUBDIVIDED_NORMALS_BINDING": 2,
    "BLEND_WEIGHTS_BINDING": 3,
    "CORNER_VERTEX_BINDING": 4,
    "CORNER_SLOT_BINDING": 5,
    "CAGE_EDGES_BINDING": 6,
    "CAGE_SHARPNESS_BINDING": 7,
    "FACE_AREA_BINDING": 8,           # draw_corner.glsl: per drawn face, its area vector
}

# What the host defines for a shared file when a program includes it (Python's values of the
# constants the file's code uses, so that the shaders and Python share one table).
INCLUDE_DEFINES = {
    "colormap.glsl": colormap.glsl_defines(),
}

LOCAL_SIZE = 64  # compute work-group size (x); see dispatch_size
MAX_GROUPS_X = 65535  # GL_MAX_COMPUTE_WORK_GROUP_COUNT guaranteed by GL 4.3 (per dimension)

#: arrays a program reads through imageBuffers (TEXELS_<binding>) use image unit TEXEL_UNIT_BASE +
#: the binding's number (units 0-3 are the GpuArrays' and tables' views: SRC_IMAGE_UNIT ...)
TEXEL_UNIT_BASE = 8

_FILE_LINE_STRIDE = 100000
_INCLUDE_RE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
_VERSION_RE = re.compile(r"^\s*#\s*version\b")
# a storage-buffer array, as every shader declares one: one line, one unsized array
_ARRAY_RE = re.compile(r"^(\s*)layout\(std430, binding = (\w+)\) (readonly |writeonly |)buffer \w+ "
                       r"\{ (float|int|vec4|ivec2) (\w+)\[\]; \};(.*)$")
# element type -> (image format, image type, a texel's element, an element as a texel)
_TEXEL_TYPES = {"float": ("r32f", "imageBuffer", ".x", "vec4({})"),
                "int": ("r32i", "iimageBuffer", ".x", "ivec4({})"),
                "vec4": ("rgba32f", "imageBuffer", "", "{}"),
                "ivec2": ("rg32i", "iimageBuffer", ".xy", "ivec4({}, 0, 0)")}
_ERROR_RE = re.compile(r"^\s*(\d+):(\d+)\((\d+)\):\s*(.*)$")

_cache: "weakref.WeakKeyDictionary[moderngl.Context, dict]" = weakref.WeakKeyDictionary()


# ----------------------------------------------------------------------------------------- files

def shader_text(name: str) -> str:
    """The text of shader file ``name`` (e.g. ``"stencil.comp"``), found by viewer.resources."""
    from ..resources import shader_source

    return shader_source(name)


def _define_lines(defines: dict) -> list[str]:
    lines = []
    for key, value in defines.items():
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", key):
            raise ValueError(f"bad define name {key!r}")
        if value is None or value is True:
            lines.append(f"#define {key}")
        elif value is False:
            continue
        else:
            lines.append(f"#define {key} {value}")
    return lines


def texel_unit(binding: int) -> int:
    """The image unit of the array at storage binding ``binding`` where a program reads it as texels."""
    return TEXEL_UNIT_BASE + int(binding)


def _array_lines(m: re.Match, values: dict, texels: set) -> list[str]:
    """A storage-buffer array's declaration and its AT / PUT (common.glsl): the buffer's elements,
    or where ``texels`` holds its binding, an imageBuffer of the same name over the buffer's texels."""
    indent, binding, access, kind, array, rest = m.groups()
    if binding not in texels:
        return [m.group(0), f"#define {array}_AT(i) {array}[i]", f"#define {array}_PUT(i, v) {array}[i] = (v)"]
    fmt, image, part, texel = _TEXEL_TYPES[kind]
    unit = texel_unit(values[binding])
    return [f"{indent}layout({fmt}, binding = {unit}) {access}uniform {image} {array}_texels;{rest}",
            f"#define {array}_AT(i) imageLoad({array}_texels, i){part}",
            f"#define {array}_PUT(i, v) imageStore({array}_texels, i, {texel.format('(v)')})"]


def preprocess(name: str, defines: dict | None = None) -> tuple[str, list[str]]:
    """The source to compile and the list of files it was made of (index = file number).

    File 0 is ``name``; included files follow in the order they are first included.  Every
    storage-buffer array is declared with its AT and PUT (``_array_lines``; TEXELS_<binding> in
    ``defines``: as an imageBuffer).
    """
    files = [name]
    values = {**BINDINGS, **(defines or {})}
    texels = {key[len("TEXELS_"):] for key, value in (defines or {}).items()
              if key.startswith("TEXELS_") and value is not False}

    def expand(fname: str, number: int, stack: tuple) -> list[str]:
        out = []
        lines = shader_text(fname).splitlines()
        base = number * _FILE_LINE_STRIDE
        for i, line in enumerate(lines, start=1):
            m = _INCLUDE_RE.match(line)
            if m:
                inc = m.group(1)
                if inc in stack:
                    raise SemisharpError(f"#include cycle: {' -> '.join(stack + (inc,))}", f"shaders/{fname}", i)
                if inc in files:  # already included in this program: include once
                    out.append(f"// {line.strip()} (already included)")
                    continue
                files.append(inc)
                k = len(files) - 1
                out.append(f"#line {k * _FILE_LINE_STRIDE + 1} {k}")
                out.extend(expand(inc, k, stack + (inc,)))
                out.append(f"#line {base + i + 1} {number}")
            elif (a := _ARRAY_RE.match(line)) is not None:
                out.extend(_array_lines(a, values, texels))
                out.append(f"#line {base + i + 1} {number}")
            else:
                out.append(line)
        return out

    body = expand(name, 0, (name,))
    shared = {key: value for f in files for key, value in INCLUDE_DEFINES.get(f, {}).items()}
    all_defines = {**BINDINGS, "SEMISHARP_BINDINGS": 1, **shared, **(defines or {})}
    for idx, line in enumerate(body):
        if _VERSION_RE.match(line):
            head = body[: idx + 1]
            # the line after #version in the file is line idx + 2 (1-based)
            return "\n".join(head + _define_lines(all_defines) + [f"#line {idx + 2} 0"] + body[idx + 1:]) + "\n", files
    raise SemisharpError("no #version line", f"shaders/{name}")


def _compile_error(exc: Exception, files: list[str], what: str) -> SemisharpError:
    """Turn moderngl's compiler log into one line naming the file and line of the first error."""
    log = str(exc)
    errors = []
    for line in log.splitlines():
        m = _ERROR_RE.match(line)
        if m:
            source, lineno, col, msg = int(m.group(1)), int(m.group(2)), int(m.group(3)), m.group(4)
            number = lineno // _FILE_LINE_STRIDE
            if number == 0 and 0 < source < len(files):
                number = source
            number = min(number, len(files) - 1)
            errors.append((files[number], lineno % _FILE_LINE_STRIDE, col, msg))
    if not errors:
        text = " ".join(part for part in log.split() if part)
        return SemisharpError(f"shader program {what} failed to build: {text}")
    fname, lineno, col, msg = errors[0]
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    return SemisharpError(f"shaders/{fname}:{lineno}:{col}: {msg}{more} (compiling {what})")


def _describe(names: tuple, defines: dict | None) -> str:
    d = ", ".join(k if v is None or v is True else f"{k}={v}" for k, v in (defines or {}).items() if v is not False)
    return "+".join(names) + (f" with {d}" if d else "")


def _key(names: tuple, defines: dict | None) -> tuple:
    return names, tuple(sorted((k, str(v)) for k, v in (defines or {}).items()))


def compute_program(ctx: moderngl.Context, name: str, defines: dict | None = None) -> moderngl.ComputeShader:
    """The compiled compute shader ``shaders/name`` with ``defines`` (cached per context)."""
    cache = _cache.setdefault(ctx, {})
    key = _key((name,), defines)
    prog = cache.get(key)
    if prog is None:
        source, files = preprocess(name, {"LOCAL_SIZE": LOCAL_SIZE, **(defines or {})})
        try:
            prog = ctx.compute_shader(source)
        except Exception as exc:
            raise _compile_error(exc, files, _describe((name,), defines)) from None
        cache[key] = prog
    return prog


def render_program(ctx: moderngl.Context, vertex: str, fragment: str,
                   defines: dict | None = None) -> moderngl.Program:
    """The linked program of ``shaders/vertex`` + ``shaders/fragment`` with ``defines`` (cached per context)."""
    cache = _cache.setdefault(ctx, {})
    key = _key((vertex, fragment), defines)
    prog = cache.get(key)
    if prog is None:
        vs, vfiles = preprocess(vertex, defines)
        fs, ffiles = preprocess(fragment, defines)
        what = _describe((vertex, fragment), defines)
        try:
            prog = ctx.program(vertex_shader=vs, fragment_shader=fs)
        except Exception as exc:
            log = str(exc)
            # moderngl names the failing stage; map the line numbers with that stage's files
            files = ffiles if "fragment_shader" in log and "vertex_shader" not in log else vfiles
            raise _compile_error(exc, files, what) from None
        cache[key] = prog
    return prog


def dispatch_size(count: int) -> tuple[int, int]:
    """Work groups (x, y) covering ``count`` invocations of LOCAL_SIZE; y > 1 past 65535 groups.

    Kernels compute their element as ``gl_GlobalInvocationID.x + gl_GlobalInvocationID.y *
    gl_NumWorkGroups.x * LOCAL_SIZE`` (``element_index()`` in common.glsl) and skip past ``count``.
    """
    groups = max(1, -(-count // LOCAL_SIZE))
    if groups <= MAX_GROUPS_X:
        return groups, 1
    gy = -(-groups // MAX_GROUPS_X)
    return -(-groups // gy), gy


_dispatched = [0]


def dispatched() -> int:
    """Invocations dispatched by ``run`` so far (a running count, for tests and timings)."""
    return _dispatched[0]


def run(ctx: moderngl.Context, program: moderngl.ComputeShader, count: int, step: str, active=None) -> None:
    """Dispatch ``program`` over ``count`` elements (uniform ``count``), then a storage barrier.
    ``active`` = (buffer, base): a program compiled with ACTIVE_ROWS does elements buffer[base + i]
    (common.glsl)."""
    from .context import check_gl

    if count <= 0:
        return
    if active is None:
        _run(ctx, program, count)
    else:
        # the list bound whole, or where the buffer is larger than one storage block, in windows
        # of consecutive elements (the offset aligned as GL asks), one dispatch each
        from .storage import block_limit, storage_alignment

        buffer, base = active[0], int(active[1])
        binding = BINDINGS["ACTIVE_ROWS_BINDING"]
        if buffer.size <= block_limit(ctx):
            buffer.bind_to_storage_buffer(binding)
            program["active_base"] = base
            _run(ctx, program, count)
        else:
            align = max(storage_alignment(ctx) // 4, 1)
            window = max((block_limit(ctx) // 4 - align) // align * align, align)
            for first in range(base, base + count, window):
                start = first - first % align
                n = min(window, base + count - first)
                buffer.bind_to_storage_buffer(binding, offset=4 * start, size=4 * (first - start + n))
                program["active_base"] = first - start
                _run(ctx, program, n)
    check_gl(ctx, step)


def _run(ctx: moderngl.Context, program: moderngl.ComputeShader, count: int) -> None:
    _dispatched[0] += int(count)
    program["count"] = int(count)
    gx, gy = dispatch_size(count)
    program.run(gx, gy, 1)
    ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT | moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT)
