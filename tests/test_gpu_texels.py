"""Arrays larger than one storage block (viewer.gpu.storage): read and written as texels of an
imageBuffer over the same buffer, so that no binding passes the driver's storage-block size.

A small limit forced (storage.MAX_BUFFER_BYTES) sends every array of a small model down that path.
Every storage-buffer binding made meanwhile is recorded and must stay within the limit; frames,
incremental evaluations and pictures (surface, wireframe, cage, highlights, the difference view)
must be bit for bit those of the unforced path."""

from __future__ import annotations

import moderngl
import numpy as np
import pytest

from viewer.errors import SemisharpError
from viewer.gpu import storage
from viewer.gpu.pipeline import GpuPipeline
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import PlanBuilder
from viewer.subdiv.cage import control_cage

from conftest import TEST_DATA
from helpers.edits import mesh_edges, set_edges

SHAPES = TEST_DATA / "opensubdiv-shapes"
FIELDS = ("positions", "limit_positions", "limit_normals", "subdivided_normals", "blend_weights")
LIMIT = 4096           # bytes per storage binding: every array of these plans is larger


@pytest.fixture(scope="module")
def car():
    return read_obj(SHAPES / "catmark_car.obj")


class Bindings:
    """Every storage-buffer binding's size, how many arrays took the texel path, and how many
    bindings were windows of a buffer (an incremental pass's element list)."""

    def __init__(self, monkeypatch):
        self.sizes, self.texels, self.windows = [], 0, 0
        bind = moderngl.Buffer.bind_to_storage_buffer

        def record(buffer, binding=0, *, offset=0, size=-1):
            self.sizes.append(size if size >= 0 else buffer.size - offset)
            self.windows += size >= 0
            return bind(buffer, binding, offset=offset, size=size)

        take = storage.bind_storage

        def counted(*args, **kw):
            took = take(*args, **kw)
            self.texels += took
            return took

        monkeypatch.setattr(moderngl.Buffer, "bind_to_storage_buffer", record)
        for module in ("viewer.gpu.storage", "viewer.gpu.tables", "viewer.gpu.pipeline", "viewer.gpu.objects",
                       "viewer.gpu.render", "viewer.gpu.compare"):
            monkeypatch.setattr(f"{module}.bind_storage", counted)

    def check(self, limit: int) -> None:
        assert self.sizes and max(self.sizes) <= limit, max(self.sizes)
        assert self.texels > 0


def frame_of(ctx, plan, positions, averaging=None):
    with GpuPipeline(ctx, plan) as pipe:
        pipe.set_control_positions(positions)
        pipe.evaluate(averaging)
        return pipe.read_frame()


def assert_same(a, b):
    for field in FIELDS:
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    for x, y in zip(a.level_positions, b.level_positions):
        assert np.array_equal(x, y)


@pytest.mark.parametrize("averaging,renormalize", [("linear", "end"), ("linear", "level"), ("spherical", "end")])
def test_arrays_past_the_limit_evaluate_as_texels(ctx, monkeypatch, car, averaging, renormalize):
    plan = PlanBuilder(car).build(car, Options.create(level=2, renormalize=renormalize))
    whole = frame_of(ctx, plan, car.positions, averaging)
    bindings = Bindings(monkeypatch)
    monkeypatch.setattr(storage, "MAX_BUFFER_BYTES", LIMIT)
    texels = frame_of(ctx, plan, car.positions, averaging)
    bindings.check(LIMIT)
    assert bindings.texels >= 10, bindings.texels
    assert_same(texels, whole)


def test_incremental_evaluation_with_arrays_as_texels(ctx, monkeypatch, car):
    """Local edits (patches, row lists, active rows: their lists bound in windows) with every array
    as texels give the bits of the same edits evaluated without a limit."""
    options = Options.create(level=2)
    builder = PlanBuilder(car)
    edges = mesh_edges(car)
    rng = np.random.default_rng(5)
    mesh, plans = car, [builder.build(car, options)]
    for _ in range(5):
        mesh = set_edges(mesh, edges[[rng.integers(len(edges))]], float(rng.choice([0.0, 2.0, 4.0])))
        plans.append(builder.build(mesh, options))

    def run():
        frames, kinds = [], []
        with GpuPipeline(ctx, plans[0]) as pipe:
            pipe.set_control_positions(car.positions)
            for plan in plans:
                pipe.set_plan(plan)
                pipe.evaluate()
                kinds.append(pipe.last_evaluation)
                frames.append(pipe.read_frame())
        return frames, kinds

    whole, kinds = run()
    assert kinds.count("incremental") >= 2, kinds
    bindings = Bindings(monkeypatch)
    monkeypatch.setattr(storage, "MAX_BUFFER_BYTES", LIMIT)
    texels, kinds_texels = run()
    bindings.check(LIMIT)
    assert bindings.windows > 0
    assert kinds_texels == kinds
    for a, b in zip(texels, whole):
        assert_same(a, b)


def test_pictures_with_arrays_as_texels(ctx, monkeypatch, car):
    """The surface (every array as texels, its wireframe and depth pass), the cage, highlights and
    the coarser interactive surface draw the same pixels as with storage buffers."""
    from viewer.gpu.camera import framing_camera
    from viewer.gpu.headless import Offscreen
    from viewer.gpu.render import Renderer

    plan = PlanBuilder(car).build(car, Options.create(level=2))
    cage = tuple(control_cage(car))

    def pictures():
        out = []
        for options, coarser in ((Options(wireframe=True), 0), (Options(mode="isophotes", normals="limit"), 0),
                                 (Options(mode="weights"), 0), (Options(), 1)):
            with Renderer(ctx, plan, options) as renderer, Offscreen(ctx, (96, 72)) as target:
                renderer.update(car.positions)
                renderer.set_cage(*cage)
                renderer.set_highlights([("points", [0, 5, 9], (1, 0, 0, 1), 6.0),
                                         ("segments", [0, 1, 2, 3], (0, 1, 0, 1), 3.0),
                                         ("triangles", [0, 1, 2], (0, 0, 1, 0.5), 1.0)])
                camera = framing_camera(renderer.framing_points(), 30.0, 20.0, 96 / 72)
                renderer.draw(target.fbo, camera, coarser=coarser)
                out.append(target.pixels())
        return out

    whole = pictures()
    bindings = Bindings(monkeypatch)
    monkeypatch.setattr(storage, "MAX_BUFFER_BYTES", LIMIT)
    texels = pictures()
    bindings.check(LIMIT)
    for a, b in zip(texels, whole):
        assert (a != a[0, 0]).any(axis=2).mean() > 0.1       # (something drawn)
        assert np.array_equal(a, b)


def test_the_difference_view_with_arrays_as_texels(ctx, monkeypatch, car):
    from viewer.gpu.camera import framing_camera
    from viewer.gpu.compare import DifferenceView
    from viewer.gpu.headless import Offscreen
    from viewer.gpu.render import DEFAULT_LIGHT, Renderer

    plan = PlanBuilder(car).build(car, Options.create(level=2))
    left_options, right_options = Options(normals="limit"), Options(normals="subdivided")

    def heat_map():
        view = DifferenceView(ctx)
        if not view.available:
            pytest.skip("the driver offers too few vertex storage buffers for the difference view")
        try:
            with Renderer(ctx, plan, left_options) as left, Renderer(ctx, plan, right_options) as right, \
                    Offscreen(ctx, (96, 72)) as target:
                left.update(car.positions), right.update(car.positions)
                camera = framing_camera(left.framing_points(), 30.0, 20.0, 96 / 72)
                view.draw(target.fbo, left, right, camera, left_options, right_options, DEFAULT_LIGHT, 10.0)
                return target.pixels()
        finally:
            view.release()

    whole = heat_map()
    bindings = Bindings(monkeypatch)
    monkeypatch.setattr(storage, "MAX_BUFFER_BYTES", LIMIT)
    texels = heat_map()
    bindings.check(LIMIT)
    assert (whole != whole[0, 0]).any(axis=2).mean() > 0.1
    assert np.array_equal(texels, whole)


def test_the_environment_variable_sets_the_limit(ctx, monkeypatch):
    mesh = read_obj(SHAPES / "catmark_cube_creases1.obj")
    plan = PlanBuilder(mesh).build(mesh, Options.create(level=3))
    whole = frame_of(ctx, plan, mesh.positions)
    bindings = Bindings(monkeypatch)
    monkeypatch.setenv("SEMISHARP_GPU_BUFFER_LIMIT", str(LIMIT))
    texels = frame_of(ctx, plan, mesh.positions)
    bindings.check(LIMIT)
    assert_same(texels, whole)


def test_arrays_past_a_buffer_texture_too_are_refused(ctx, monkeypatch, car):
    """Only an array larger than one storage block and than one buffer texture is refused, with
    one line, before anything is uploaded; past the block alone it runs (as texels)."""
    plan = PlanBuilder(car).build(car, Options.create(level=2))
    info = dict(ctx.info)
    monkeypatch.setattr(type(ctx), "info", property(lambda self: info))
    info["GL_MAX_SHADER_STORAGE_BLOCK_SIZE"] = LIMIT
    with GpuPipeline(ctx, plan) as pipe:
        pipe.set_control_positions(car.positions)
        pipe.evaluate()
    info["GL_MAX_TEXTURE_BUFFER_SIZE"] = 1000
    with pytest.raises(SemisharpError, match=r"^level 2 needs an array of \d+ texels; this OpenGL driver allows "
                                             r"1000 per buffer texture: choose a lower level$"):
        GpuPipeline(ctx, plan)


def test_too_few_image_units_for_the_texel_path_are_refused(ctx, monkeypatch, car):
    """A driver with fewer image units than the texel path binds (programs.texel_unit) is told so
    in one line, before anything is uploaded (and, should a binding get there, at the binding)."""
    from viewer.gpu.storage import bind_storage

    plan = PlanBuilder(car).build(car, Options.create(level=2))
    monkeypatch.setattr(storage, "MAX_BUFFER_BYTES", LIMIT)
    integer = storage._integer
    monkeypatch.setattr(storage, "_integer", lambda key, default=0: 8 if key == storage._GL_MAX_IMAGE_UNITS
                        else integer(key, default))
    with pytest.raises(SemisharpError, match=r"^level 2 needs an array of \d+ MiB, more than one storage block of "
                                             r"this OpenGL driver, and its 8 image units are too few"):
        GpuPipeline(ctx, plan)
    buffer = ctx.buffer(reserve=2 * LIMIT)
    try:
        with pytest.raises(SemisharpError, match=r"image units are too few to read it as texels: choose a lower level$"):
            bind_storage(buffer, "OUTPUT_BINDING", {}, "float")
    finally:
        buffer.release()
