"""The compute kernels against their numpy definitions, and the shader loader (defines, #line, errors).

Needs an OpenGL 4.3 context (Mesa llvmpipe through EGL on a machine without GPU); skips with the
reason only when none can be created.
"""

from __future__ import annotations

import re

import moderngl
import numpy as np
import pytest

from viewer.errors import SemisharpError
from viewer.gpu import context as gpu_context
from viewer.gpu import programs, tables
from viewer.gpu.programs import BINDINGS
from viewer.gpu.tables import GpuTable, float_buffer, int_buffer, make_buffer, read_floats
from viewer.shading.plan import Faces
from viewer.shading.evaluate import corner_cross, face_area_vectors, normalize, spherical_apply
from viewer.shading.limit_normals import limit_normals
from viewer.subdiv.tables import Table

from helpers.gpu import run_limit_normals_kernel
from helpers.tables import random_table


def apply_on_gpu(ctx, table: Table, values: np.ndarray, **variant) -> np.ndarray:
    components = 1 if values.ndim == 1 else values.shape[1]
    g = GpuTable(ctx, table)
    src = float_buffer(ctx, values)
    dst = make_buffer(ctx, nbytes=4 * components * table.num_rows)
    g.apply(src, dst, components, **variant)
    return read_floats(dst, table.num_rows, components)


# --------------------------------------------------------------------------- gather kernel

@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("components", [1, 3])
def test_gather_matches_table_apply(ctx, seed, components):
    rng = np.random.default_rng(seed)
    num_rows, num_inputs = int(rng.integers(1, 3000)), int(rng.integers(1, 500))
    table = random_table(rng, num_rows, num_inputs, int(rng.integers(0, 8 * num_rows)))
    values = rng.normal(size=(num_inputs, components) if components == 3 else num_inputs) * 10
    ref = table.apply(values)
    out = apply_on_gpu(ctx, table, values)
    scale = np.abs(table.weights).sum() / max(table.num_rows, 1) * 10 + 1
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-5 * scale)
    empty = np.diff(table.offsets) == 0
    assert (out[empty] == 0).all()


def test_gather_all_rows_empty_and_no_rows(ctx):
    t = Table(np.zeros(11, np.int64), np.zeros(0, np.int64), np.zeros(0), 4)
    assert (apply_on_gpu(ctx, t, np.ones((4, 3))) == 0).all()
    t0 = Table(np.zeros(1, np.int64), np.zeros(0, np.int64), np.zeros(0), 4)
    assert apply_on_gpu(ctx, t0, np.ones(4)).shape == (0,)


def test_normalize_and_clamp_variants(ctx):
    rng = np.random.default_rng(7)
    t = random_table(rng, 800, 200, 3000)
    v3 = rng.normal(size=(200, 3))
    np.testing.assert_allclose(apply_on_gpu(ctx, t, v3, normalize_output=True), normalize(t.apply(v3)),
                               rtol=0, atol=1e-5)
    v1 = rng.normal(size=200)
    np.testing.assert_allclose(apply_on_gpu(ctx, t, v1, clamp_output=True), np.clip(t.apply(v1), 0, 1),
                               rtol=0, atol=1e-5)


@pytest.mark.parametrize("spread", [0.05, 0.4, 1.5])
def test_spherical_matches_spherical_apply(ctx, spread):
    rng = np.random.default_rng(int(spread * 100))
    t = random_table(rng, 1500, 300, 6000, unit_rows=True)
    normals = normalize(np.array([0.2, -0.3, 1.0]) + spread * rng.normal(size=(300, 3)))
    normals *= rng.uniform(0.5, 2.0, (300, 1))  # the kernel normalizes its inputs, as spherical_apply
    ref = spherical_apply(t, normals)
    out = apply_on_gpu(ctx, t, normals, spherical=True)
    np.testing.assert_allclose(out, ref, rtol=0, atol=2e-5)


def test_variant_misuse_is_refused(ctx):
    t = random_table(np.random.default_rng(0), 10, 5, 20)
    g = GpuTable(ctx, t)
    b = make_buffer(ctx, nbytes=4 * 3 * 10)
    with pytest.raises(ValueError):
        g.apply(b, b)  # in place
    with pytest.raises(ValueError):
        g.apply(make_buffer(ctx, nbytes=4), b)  # too small
    with pytest.raises(ValueError):
        g.apply(b, make_buffer(ctx, nbytes=120), 1, normalize_output=True)
    with pytest.raises(ValueError):
        GpuTable(ctx, Table(np.array([0, 1]), np.array([7]), np.array([1.0]), 5))


def test_two_dimensional_dispatch(ctx, monkeypatch):
    """Past MAX_GROUPS_X work groups the dispatch becomes 2-D; every row is still written once."""
    monkeypatch.setattr(programs, "MAX_GROUPS_X", 3)
    assert programs.dispatch_size(64 * 3) == (3, 1)
    gx, gy = programs.dispatch_size(64 * 10 + 1)
    assert gy > 1 and gx <= 3 and gx * gy * 64 >= 64 * 10 + 1
    rng = np.random.default_rng(3)
    t = random_table(rng, 64 * 10 + 1, 50, 2000)
    v = rng.normal(size=(50, 3))
    np.testing.assert_allclose(apply_on_gpu(ctx, t, v), t.apply(v), rtol=0, atol=1e-5)


# --------------------------------------------------------------------------- other kernels

def _ngon_faces(rng, n_vertices, n_faces):
    sizes = rng.integers(3, 8, n_faces)
    idx = np.concatenate([rng.choice(n_vertices, s, replace=False) for s in sizes])
    return Faces(np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64), idx.astype(np.int64))


def _run_face_kernel(ctx, name, faces, positions, out_count, defines=None):
    prog = programs.compute_program(ctx, name, defines)
    fo, fi = int_buffer(ctx, faces.offsets), int_buffer(ctx, faces.indices)
    fo.bind_to_storage_buffer(BINDINGS["FACE_OFFSETS_BINDING"])
    fi.bind_to_storage_buffer(BINDINGS["FACE_INDICES_BINDING"])
    float_buffer(ctx, positions).bind_to_storage_buffer(BINDINGS["INPUT_BINDING"])
    out = make_buffer(ctx, nbytes=12 * out_count)
    out.bind_to_storage_buffer(BINDINGS["OUTPUT_BINDING"])
    programs.run(ctx, prog, len(faces.offsets) - 1, name)
    return read_floats(out, out_count, 3)


@pytest.mark.parametrize("weights", ["uniform", "angle", "area", "corner-area"])
def test_start_vectors_kernel(ctx, weights):
    from viewer.gpu.pipeline import START_WEIGHTS
    from viewer.shading.evaluate import start_vectors

    rng = np.random.default_rng(11)
    p = rng.normal(size=(60, 3)) + 5.0  # away from the origin: the kernel works relative to v0
    faces = _ngon_faces(rng, 60, 200)
    out = _run_face_kernel(ctx, "start_vectors.comp", faces, p, len(faces.indices),
                           {"START_WEIGHTS": START_WEIGHTS[weights]})
    np.testing.assert_allclose(out, start_vectors(p, faces, weights), rtol=0, atol=1e-4)
    if weights == "area":   # every corner carries its face's area vector
        face = np.repeat(np.arange(200), np.diff(faces.offsets))
        np.testing.assert_allclose(out, face_area_vectors(p, faces)[face], rtol=0, atol=1e-4)


def test_corner_cross_kernel(ctx):
    rng = np.random.default_rng(12)
    p = rng.normal(size=(60, 3))
    faces = _ngon_faces(rng, 60, 200)
    out = _run_face_kernel(ctx, "corner_cross.comp", faces, p, len(faces.indices))
    np.testing.assert_allclose(out, corner_cross(p, faces), rtol=0, atol=1e-5)


def test_limit_normals_kernel(ctx):
    rng = np.random.default_rng(13)
    n = 500
    t1, t2, cc = (rng.normal(size=(n, 3)) for _ in range(3))
    t1[:100] = 0.0   # corner-rule slots: no tangents
    cc[100:300] = 0.0  # tangent slots: no corner normals
    ref = limit_normals(t1, t2, cc)   # the rule of viewer.shading.limit_normals
    np.testing.assert_allclose(run_limit_normals_kernel(ctx, t1, t2, cc), ref, rtol=0, atol=1e-5)


# --------------------------------------------------------------------------- loader

@pytest.fixture
def fake_shaders(monkeypatch):
    """Serve the given {name: text} as shader files (others from shaders/)."""
    files = {}
    real = programs.shader_text
    monkeypatch.setattr(programs, "shader_text", lambda name: files[name] if name in files else real(name))
    return files


GOOD = """#version 430
#include "common.glsl"
layout(local_size_x = LOCAL_SIZE) in;
layout(std430, binding = OUTPUT_BINDING) writeonly buffer Out { float dst[]; };
uniform int count;
void main() {
    int i = element_index();
    if (i >= count) return;
    dst[i] = float(VALUE);
}
"""


def test_defines_are_injected_and_programs_cached(ctx, fake_shaders):
    fake_shaders["t_good.comp"] = GOOD
    a = programs.compute_program(ctx, "t_good.comp", {"VALUE": 3})
    assert programs.compute_program(ctx, "t_good.comp", {"VALUE": 3}) is a
    b = programs.compute_program(ctx, "t_good.comp", {"VALUE": 5})
    assert b is not a
    out = make_buffer(ctx, nbytes=4 * 10)
    out.bind_to_storage_buffer(BINDINGS["OUTPUT_BINDING"])
    programs.run(ctx, b, 10, "t_good")
    assert (read_floats(out, 10) == 5).all()
    source, files = programs.preprocess("t_good.comp", {"VALUE": 5})
    lines = source.splitlines()
    assert lines[0] == "#version 430"
    assert "#define VALUE 5" in lines
    assert files == ["t_good.comp", "common.glsl"]


def test_compile_error_names_file_and_line(ctx, fake_shaders):
    lines = GOOD.splitlines()
    lines[7] = "    if (i >= count) return undefined_thing;"  # line 8 of the file
    fake_shaders["t_bad.comp"] = "\n".join(lines) + "\n"
    with pytest.raises(SemisharpError) as err:
        programs.compute_program(ctx, "t_bad.comp", {"VALUE": 1, "OTHER": 2, "FLAG": None})
    msg = str(err.value)
    assert msg.startswith("shaders/t_bad.comp:8:"), msg
    assert "undefined_thing" in msg and "\n" not in msg


def test_error_in_include_names_the_include(ctx, fake_shaders):
    fake_shaders["t_inc.glsl"] = "// helper\n\nfloat helper() { return missing_name; }\n"
    fake_shaders["t_main.comp"] = GOOD.replace('#include "common.glsl"', '#include "common.glsl"\n#include "t_inc.glsl"')
    with pytest.raises(SemisharpError) as err:
        programs.compute_program(ctx, "t_main.comp", {"VALUE": 1})
    assert str(err.value).startswith("shaders/t_inc.glsl:3:"), str(err.value)
    # an error after the includes is reported at its own line of the main file
    fake_shaders["t_main2.comp"] = fake_shaders["t_main.comp"].replace("dst[i] = float(VALUE);", "dst[i] = nope;")
    fake_shaders["t_inc.glsl"] = "float helper() { return 1.0; }\n"
    with pytest.raises(SemisharpError) as err:
        programs.compute_program(ctx, "t_main2.comp", {"VALUE": 1})
    assert str(err.value).startswith("shaders/t_main2.comp:10:"), str(err.value)


def test_preprocessor_error_line(ctx, fake_shaders):
    fake_shaders["t_pp.comp"] = GOOD.replace("uniform int count;", '#error "stop here"\nuniform int count;')
    with pytest.raises(SemisharpError, match=r"^shaders/t_pp\.comp:5:.*stop here"):
        programs.compute_program(ctx, "t_pp.comp", {"VALUE": 1})


def test_common_refuses_without_bindings(ctx):
    """common.glsl #errors unless the host defined its bindings (compiling it outside the loader)."""
    raw = "#version 430\n" + programs.shader_text("common.glsl") + "\nlayout(local_size_x = 1) in;\nvoid main() {}\n"
    with pytest.raises(Exception, match="bindings are not defined"):
        ctx.compute_shader(raw)


def test_every_shader_compiles(ctx):
    rows = {"LONG_ROW": tables.LONG_ROW}
    for name, defines in (("stencil.comp", {"COMPONENTS": 1, **rows}),
                          ("stencil.comp", {"COMPONENTS": 3, "SPHERICAL": True, **rows}),
                          ("stencil.comp", {"COMPONENTS": 1, "CLAMP_OUTPUT": True, **rows}),
                          ("stencil.comp", {"COMPONENTS": 3, "PLAIN_SUMS": True, "SHORT_ROWS": True, **rows}),
                          ("limit_stencil.comp", {"SHORT_ROWS": True, **rows}), ("limit_stencil.comp", rows),
                          ("start_vectors.comp", {"START_WEIGHTS": "START_ANGLE"}), ("corner_cross.comp", None), ("limit_normals.comp", None)):
        assert isinstance(programs.compute_program(ctx, name, defines), moderngl.ComputeShader)
    with pytest.raises(SemisharpError, match=r"shaders/stencil\.comp:\d+:.*COMPONENTS"):
        programs.compute_program(ctx, "stencil.comp")
    from viewer.gpu.render import SURFACE_DEFINES

    programs.render_program(ctx, "surface.vert", "surface.frag", SURFACE_DEFINES)
    programs.render_program(ctx, "cage.vert", "cage.frag")


def test_limit_kernels_share_the_flat_crease_threshold():
    """limit_stencil.comp applies limit_normals.comp's rule (LIMIT_NORMALS): the same FLAT_CREASE,
    the reference's."""
    from viewer.shading.limit_normals import FLAT_CREASE

    for name in ("limit_normals.comp", "limit_stencil.comp"):
        found = re.findall(r"const\s+float\s+FLAT_CREASE\s*=\s*([0-9.eE+-]+)\s*;", programs.shader_text(name))
        assert found and float(found[0]) == FLAT_CREASE, name


# --------------------------------------------------------------------------- context

def test_context_failure_message(monkeypatch):
    def fail(**kw):
        raise Exception("eglInitialize failed\n(0x3001)")
    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    with pytest.raises(SemisharpError) as err:
        gpu_context.create_headless_context()
    msg = str(err.value)
    assert "no OpenGL 4.3 context could be created" in msg
    assert "apt-get install libegl1 libgl1-mesa-dri libegl-mesa0" in msg
    assert "\n" not in msg


def test_debug_mode_names_the_step(ctx, monkeypatch):
    buf = make_buffer(ctx, nbytes=16)
    monkeypatch.setenv("SEMISHARP_GL_DEBUG", "1")
    assert ctx.error == "GL_NO_ERROR"
    gpu_context.check_gl(ctx, "nothing")
    buf.bind_to_storage_buffer(10000)  # beyond GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS: GL_INVALID_VALUE
    with pytest.raises(SemisharpError, match=re.escape("OpenGL error GL_INVALID_VALUE after bad binding")):
        gpu_context.check_gl(ctx, "bad binding")
    monkeypatch.setenv("SEMISHARP_GL_DEBUG", "0")
    buf.bind_to_storage_buffer(10000)
    gpu_context.check_gl(ctx, "ignored")  # off: no check
    assert ctx.error == "GL_INVALID_VALUE"  # (and clear it)
