"""The renderer after a local edit (Renderer.set_plan of a local rebuild): the face areas are made
again only for the faces the edit can move (Renderer._moved_faces), and must equal a full pass over
every face bit for bit; a plan already drawn (an edit that changed no table) is not evaluated
again and draws the same picture."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from viewer.bench import cube_sphere_triangles
from viewer.gpu import programs
from viewer.gpu.render import Renderer
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import PlanBuilder

from conftest import TEST_DATA
from helpers.edits import mesh_edges, random_edit

SHAPES = TEST_DATA / "opensubdiv-shapes"


def with_holes(mesh):
    """The mesh with every seventh face a hole."""
    return dataclasses.replace(mesh, holes=np.arange(3, mesh.num_faces, 7, dtype=np.int64))

CASES = {
    "car-L2": (lambda: read_obj(SHAPES / "catmark_car.obj"), dict(level=2)),
    "holes-L2": (lambda: with_holes(read_obj(SHAPES / "catmark_car.obj")), dict(level=2)),  # drawn faces != level faces
    "loop-L2": (lambda: cube_sphere_triangles(8), dict(level=2, scheme="loop")),
}


def face_areas(renderer: Renderer, options: Options) -> tuple[bytes, int]:
    """(the corner-area buffer's bytes after binding the surface with ``options``, invocations run)."""
    before = programs.dispatched()
    renderer.bind_surface(options)
    renderer.ctx.finish()
    return renderer.face_area.read(), programs.dispatched() - before


def full_face_areas(renderer: Renderer, options: Options) -> bytes:
    renderer._areas_of = None          # forget what they are of: every face again
    areas, ran = face_areas(renderer, options)
    assert ran == len(renderer.plan.faces.offsets) - 1
    return areas


@pytest.mark.parametrize("positions", ["limit", "level"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_face_areas_after_local_edits_equal_a_full_pass(ctx, case, positions):
    make, kw = CASES[case]
    mesh = make()
    options = Options.create(positions=positions, **kw)
    builder = PlanBuilder(mesh)
    plan = builder.build(mesh, options)
    edges = mesh_edges(mesh)
    rng = np.random.default_rng(3)
    incremental_passes = 0
    with Renderer(ctx, plan, options) as renderer:
        renderer.update(mesh.positions)
        faces = len(plan.faces.offsets) - 1
        assert face_areas(renderer, options)[1] == faces
        for step in range(8):
            mesh = random_edit(mesh, edges, rng, step)
            plan = builder.build(mesh, options)
            renderer.set_plan(plan)
            got, ran = face_areas(renderer, options)
            if renderer.pipeline.last_evaluation == "incremental" and plan.edit_of is not None:
                assert ran < faces
                incremental_passes += 1
            else:
                assert ran in (0, faces)
            assert got == full_face_areas(renderer, options), f"edit {step}"
            assert face_areas(renderer, options)[1] == 0        # made once per evaluation
    assert incremental_passes >= 3


def test_areas_of_another_drawn_buffer_are_made_in_full(ctx):
    """An incremental evaluation, then the other positions drawn (limit -> level): their areas were
    never made at the evaluation before, so every face is done again."""
    mesh = read_obj(SHAPES / "catmark_car.obj")
    options = Options.create(level=2)
    builder = PlanBuilder(mesh)
    plan = builder.build(mesh, options)
    edges = mesh_edges(mesh)
    rng = np.random.default_rng(8)
    level = options.with_(positions="level")
    with Renderer(ctx, plan, options) as renderer:
        renderer.update(mesh.positions)
        for step in range(8):
            face_areas(renderer, options)
            mesh = random_edit(mesh, edges, rng, step)
            renderer.set_plan(builder.build(mesh, options))
            if renderer.pipeline.last_evaluation == "incremental":
                break
        assert renderer.pipeline.last_evaluation == "incremental"
        got, ran = face_areas(renderer, level)
        assert ran == len(renderer.plan.faces.offsets) - 1
        assert got == full_face_areas(renderer, level)


def test_the_plan_drawn_already_is_not_evaluated_again(ctx):
    mesh = read_obj(SHAPES / "catmark_car.obj")
    options = Options.create(level=2)
    builder = PlanBuilder(mesh)
    plan = builder.build(mesh, options)
    with Renderer(ctx, plan, options) as renderer:
        renderer.update(mesh.positions)
        renderer.bind_surface()
        before = renderer.pipeline.evaluations
        same = builder.build(mesh, options)       # nothing changed: the same plan
        assert same is plan
        renderer.set_plan(same)
        assert renderer.pipeline.evaluations == before
        renderer.set_plan(same, mesh.positions)    # new control positions: evaluated
        assert renderer.pipeline.evaluations == before + 1
        renderer.options = options.with_(averaging="spherical")
        renderer.set_plan(same)                    # another averaging: evaluated
        assert renderer.pipeline.evaluations == before + 2
        renderer.pipeline.evaluate("linear")       # evaluated by someone else: the renderer's
        renderer.set_plan(same)                    # own averaging again
        assert renderer.pipeline.evaluations == before + 4
        assert renderer.pipeline.last_evaluation == "full"


@pytest.mark.parametrize("case", sorted(CASES))
def test_moved_vertices_hold_every_vertex_an_edit_moves(case):
    """incremental.moved_vertices (what the renderer remakes the face areas of, from the
    pipeline's last Affected): a superset of the level-L vertices whose position or limit position
    the edit changed (the numpy evaluation of both plans)."""
    from viewer.shading import incremental
    from viewer.shading.evaluate import evaluate

    make, kw = CASES[case]
    mesh = make()
    options = Options.create(**kw)
    builder = PlanBuilder(mesh)
    old = builder.build(mesh, options)
    edges = mesh_edges(mesh)
    rng = np.random.default_rng(11)
    checked = 0
    for step in range(6):
        mesh = random_edit(mesh, edges, rng, step)
        plan = builder.build(mesh, options)
        if plan.edit_of is not None:
            moved = incremental.moved_vertices(incremental.affected(plan, weights=False))
            before, after = evaluate(old, mesh.positions), evaluate(plan, mesh.positions)
            differ = np.flatnonzero(np.any(before.positions != after.positions, axis=1)
                                    | np.any(before.limit_positions != after.limit_positions, axis=1))
            assert np.isin(differ, moved).all()
            checked += differ.size > 0
        old = plan
    assert checked >= 2


def test_coarser_quad_levels_are_coarser_quads_of_each_level():
    from viewer.gpu.render import coarser_quad_levels, coarser_quads
    from viewer.shading.build import build_plan

    mesh = read_obj(SHAPES / "catmark_car.obj")
    faces = build_plan(mesh, Options.create(level=3)).faces
    levels = coarser_quad_levels(faces, 5)
    assert len(levels) == 4                    # levels 3, 2, 1, 0 (the car's control faces are quads)
    for k, quads in enumerate(levels):
        assert np.array_equal(quads, coarser_quads(faces, k))
    assert coarser_quads(faces, 4) is None
    assert [len(q) for q in coarser_quad_levels(faces, 1)] == [len(faces.offsets) - 1, (len(faces.offsets) - 1) // 4]
    assert coarser_quad_levels(build_plan(cube_sphere_triangles(4), Options.create(level=2, scheme="loop")).faces, 2) == []
