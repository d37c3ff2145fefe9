"""The registries of blend-weight methods (viewer.weight_methods) and picture modes
(viewer.picture_modes), and the one heat map (viewer.colormap, shaders/colormap.glsl): every reader
takes its names, help and needs from them, and a new entry needs no other table."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from viewer import colormap, picture_modes, weight_methods
from viewer.options import MODES, WEIGHT_METHODS, Options, option_field
from viewer.picture_modes import PICTURE_MODES, ColourBar, PictureMode, picture_mode
from viewer.weight_methods import WeightMethod, weight_method

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def cube_mesh():
    from viewer.mesh.io import read_mesh

    return read_mesh(REPO / "assets" / "cube_creases.obj")


# --------------------------------------------------------------------------- blend-weight methods

def test_the_weights_option_lists_the_methods_and_their_help():
    f = option_field("weights")
    assert f.choices == WEIGHT_METHODS == tuple(m.name for m in weight_methods.WEIGHT_METHODS)
    assert f.default == weight_methods.WEIGHT_METHODS[0].name
    for m in weight_methods.WEIGHT_METHODS:
        assert f"{m.name} ({m.help})" in f.help
    assert f.help.startswith("blend weight method: ") and " or none (b = 0: pure N_L)" in f.help


def test_every_method_has_its_seed_rule():
    from viewer.shading.blend_weights import SEED_RULES

    assert set(SEED_RULES) == set(weight_methods.SEEDS)
    for m in weight_methods.WEIGHT_METHODS:
        assert m.seeds in SEED_RULES or m.constant is not None


@pytest.mark.parametrize("bad", [dict(seeds=None), dict(seeds="ring"), dict(constant=1.0),
                                 dict(seeds=None, constant=1.0, own_limit_weight=True)])
def test_a_method_record_is_checked_when_made(bad):
    with pytest.raises(ValueError, match="weight method x"):
        WeightMethod("x", "some help", **bad)


@pytest.mark.parametrize("name", WEIGHT_METHODS)
def test_the_plan_follows_the_method_record(cube_mesh, name):
    from viewer.shading.build import build_plan

    m = weight_method(name)
    plan = build_plan(cube_mesh, Options(level=2, weights=name))
    assert plan.clamp_blend_weights == m.clamped
    limit = plan.blend_weight_limit
    bilinear_limit = limit.num_rows == limit.nnz and np.all(limit.weights == 1.0)   # the identity
    assert bilinear_limit == m.bilinear
    if m.constant is not None:
        assert np.all(plan.control_blend_weights == m.constant)
    else:
        assert set(np.unique(plan.control_blend_weights)) != {0.0}


def test_a_new_method_is_one_entry(cube_mesh, monkeypatch):
    """An entry the seeds code has never heard of by name (one-ring seeds, each 1 over its own
    limit-stencil weight) is computed from its record alone."""
    from viewer.shading import blend_weights
    from viewer.shading.build import build_plan_parts
    from viewer.subdiv.limit import build_limit

    new = WeightMethod("one-ring-inverse", "one-ring, 1 over the own limit weight", seeds="one-ring",
                       own_limit_weight=True, clamped=True)
    monkeypatch.setitem(weight_methods._BY_NAME, new.name, new)
    _, parts = build_plan_parts(cube_mesh, Options(level=2, weights_level=1))
    lvl, sec = parts.levels[1], parts.sectors[1]
    own = build_limit(lvl, sec).position.diagonal()
    b = blend_weights.control_blend_weights(lvl, sec, new.name, "B", "smooth", own)
    ring = blend_weights.control_blend_weights(lvl, sec, "one-ring", "B", "smooth")
    assert ring.any()
    np.testing.assert_array_equal(b, np.where(ring > 0, 1.0 / own, 0.0))


# --------------------------------------------------------------------------- picture modes

def test_the_mode_option_lists_the_modes_and_their_help():
    f = option_field("mode")
    assert f.choices == MODES == tuple(m.name for m in PICTURE_MODES)
    for m in PICTURE_MODES:
        assert f"{m.name} ({m.help})" in f.help


def test_every_mode_has_its_branch_in_surface_frag_and_a_number():
    from viewer.gpu.render import SURFACE_DEFINES
    from viewer.resources import shader_source

    text = shader_source("surface.frag")
    defines = picture_modes.shader_defines()
    assert sorted(defines.values()) == list(range(len(PICTURE_MODES)))
    for m in PICTURE_MODES:
        assert re.search(rf"#(el)?if SURFACE_MODE == {m.define}\b", text), m.name
        assert SURFACE_DEFINES[m.define] == defines[m.define]
        for name in m.uniforms:   # the draw's or an Options field's
            assert name in picture_modes.DRAW_UNIFORMS or hasattr(Options(), name), (m.name, name)


def test_the_colour_bars():
    assert picture_mode("weights").colour_bar.text(1.0) == ("blend weight b", "0", "1")
    assert picture_mode("weights").colour_bar.text(2.5) == ("blend weight b^2.5", "0", "1")
    assert picture_mode("difference").colour_bar.text(1.0) == ("angle N_B to N_L", "0", "10 deg")
    assert ColourBar("x", "{range:g}", "{range:g}!").text(1.0, 7.5) == ("x", "7.5", "7.5!")
    assert [m.name for m in PICTURE_MODES if m.colour_bar] == ["weights", "difference"]
    assert PictureMode("flat-grey", "one grey").define == "MODE_FLAT_GREY"


@pytest.mark.parametrize("mode", MODES)
def test_a_mode_reads_the_uniforms_its_record_lists(ctx, cube_mesh, mode):
    """The uniforms live in the mode's program (blended normals: every input in use) are the
    matrices, p, face_corners (draw_corner.glsl) and the record's uniforms, so the renderer sets
    each one it reads."""
    import moderngl

    from viewer.gpu.render import Renderer
    from viewer.shading.build import build_plan

    opts = Options(level=1, mode=mode)
    with Renderer(ctx, build_plan(cube_mesh, opts), opts) as renderer:
        prog, _ = renderer._surface(mode, "blended")
        live = {name for name in prog if isinstance(prog[name], moderngl.Uniform)}
    assert live == {"view", "projection", "p", "face_corners"} | set(picture_mode(mode).uniforms)


# --------------------------------------------------------------------------- the heat map

def test_the_heat_map_meets_its_stops():
    stops = colormap.HEAT_STOPS
    x = np.linspace(0.0, 1.0, len(stops))
    np.testing.assert_allclose(colormap.heat(x), stops, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(colormap.heat(np.array([-1.0, 2.0])), stops[[0, -1]])
    mid = colormap.heat(np.array([0.125]))[0]
    np.testing.assert_allclose(mid, (stops[0] + stops[1]) / 2, rtol=0, atol=1e-15)


def test_the_shaders_get_the_stops_from_python():
    from viewer.gpu.programs import preprocess

    source, files = preprocess("surface.frag", {"SURFACE_MODE": "MODE_WEIGHTS"})
    assert "colormap.glsl" in files
    line = next(l for l in source.splitlines() if l.startswith("#define HEAT_STOPS "))
    numbers = [float(v) for v in re.findall(r"vec3\(([^()]*)\)", line) for v in v.split(",")]
    np.testing.assert_array_equal(np.reshape(numbers, (-1, 3)), colormap.HEAT_STOPS)
    source, files = preprocess("stencil.comp")     # only a program that includes the file gets them
    assert "colormap.glsl" not in files and "HEAT_STOPS" not in source


def test_the_stops_are_written_once():
    """No shader or module but viewer/colormap.py spells a stop of the heat map."""
    stop = re.compile(r"0\.98?0?,\s*0\.90?,\s*0\.15")
    found = [p.relative_to(REPO).as_posix() for folder in ("viewer", "shaders") for p in (REPO / folder).rglob("*")
             if p.is_file() and p.suffix in (".py", ".glsl", ".frag", ".vert", ".comp")
             and stop.search(p.read_text(encoding="utf-8"))]
    assert found == ["viewer/colormap.py"]


def test_the_gpu_heat_map_is_pythons(ctx, monkeypatch):
    """heat() of colormap.glsl, run in a compute shader, against viewer.colormap.heat."""
    from viewer.gpu import programs

    kernel = """#version 430
#include "common.glsl"
#include "colormap.glsl"
layout(local_size_x = 64) in;
layout(std430, binding = OUTPUT_BINDING) writeonly buffer Out { float result[]; };
uniform int count;
void main()
{
    int i = int(gl_GlobalInvocationID.x);
    if (i >= count)
        return;
    STORE3(result, i, heat(float(i) / float(count - 1) * 1.2 - 0.1));
}
"""
    original = programs.shader_text
    monkeypatch.setattr(programs, "shader_text", lambda name: kernel if name == "heat_test.comp" else original(name))
    source, _ = programs.preprocess("heat_test.comp")
    prog = ctx.compute_shader(source)
    n = 257
    out = ctx.buffer(reserve=12 * n)
    try:
        out.bind_to_storage_buffer(programs.BINDINGS["OUTPUT_BINDING"])
        prog["count"] = n
        prog.run(-(-n // 64))
        ctx.finish()
        gpu = np.frombuffer(out.read(), np.float32).reshape(n, 3)
    finally:
        out.release()
        prog.release()
    x = np.arange(n) / (n - 1) * 1.2 - 0.1
    np.testing.assert_allclose(gpu, colormap.heat(x), rtol=0, atol=2e-6)
