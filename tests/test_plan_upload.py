"""The plan's upload, prepared by its builder (viewer.shading.upload), its edits as PlanDeltas, and the
one description of its tables (viewer.shading.table_fields).

* A plan from PlanBuilder carries its PlanUpload (blend weights, translation response); a plan changed
  with dataclasses.replace does not (it is prepared again, by the pipeline).
* GpuPipeline.set_plan of a prepared plan runs no scipy and none of the analyses of the tables it
  derives (pairing, corner lists, identity rows): they raise while it runs, for a full build and for
  local rebuilds; the frame is that of the same plan set without its upload.
* A local rebuild lists one PlanDelta per table it changed, naming the table it patched by serial.
* TABLES describes every table field of a Plan, with the right row and input spaces.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import PlanBuilder, build_plan
from viewer.shading.table_fields import TABLE_FIELDS, TABLES, table_items, table_name
from viewer.shading.upload import UploadPreparer, upload_of
from viewer.subdiv.patched import PatchedTable, base_of

from conftest import TEST_DATA

SHAPES = TEST_DATA / "opensubdiv-shapes"


def _creased(mesh, value: float, crease: int = 0):
    values = np.asarray(mesh.crease_sharpness, np.float32).copy()
    values[crease] = value
    return dataclasses.replace(mesh, crease_sharpness=values)


def _plans(level: int = 2):
    """A full build of catmark_car and two local rebuilds after it, all from one PlanBuilder."""
    mesh = read_obj(SHAPES / "catmark_car.obj")
    assert len(mesh.crease_sharpness) > 2
    options = Options.create(level=level)
    builder = PlanBuilder(mesh)
    plans = [builder.build(mesh, options)]
    for crease, value in ((0, 3.0), (2, 0.5)):
        mesh = _creased(mesh, value, crease)
        plans.append(builder.build(mesh, options))
        assert builder.last_build == "local"
    return plans, mesh


def test_the_builder_prepares_each_plan_s_upload():
    plans, _ = _plans()
    for plan in plans:
        up = upload_of(plan)
        assert up is not None and up.serial == plan.serial and up.translation is not None
        fresh = UploadPreparer().prepare(plan)
        np.testing.assert_allclose(up.blend_weights, fresh.blend_weights, rtol=0, atol=1e-12)
        for a, b in zip(up.translation.shift, fresh.translation.shift):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
        assert up.translation.exact == fresh.translation.exact
    changed = dataclasses.replace(plans[-1], control_blend_weights=np.zeros_like(plans[-1].control_blend_weights))
    assert upload_of(changed) is None       # a changed plan is not taken for the one prepared


def _raising(*_args, **_kw):
    raise AssertionError("scipy or a table product on the window thread")


def test_set_plan_of_a_prepared_plan_runs_no_scipy(ctx, monkeypatch):
    from scipy import sparse

    import viewer.gpu.pipeline as pipeline_module
    from viewer.gpu import derived
    import viewer.shading.upload as upload_module
    import viewer.subdiv.tables as tables_module
    from viewer.gpu.pipeline import GpuPipeline

    plans, mesh = _plans()
    with GpuPipeline(ctx, build_plan(read_obj(SHAPES / "catmark_cube.obj"), Options.create(level=1))) as pipe, \
            GpuPipeline(ctx, dataclasses.replace(plans[0])) as unprepared:
        for k, plan in enumerate(plans):
            with monkeypatch.context() as m:
                for name in ("csr_matrix", "csc_matrix", "coo_matrix", "csr_array", "csc_array"):
                    m.setattr(sparse, name, _raising)
                m.setattr(tables_module, "to_sparse", _raising)
                m.setattr(upload_module, "to_sparse", _raising)
                m.setattr(tables_module.Table, "apply", _raising)
                m.setattr(tables_module.Table, "diagonal", _raising)
                m.setattr(PatchedTable, "apply", _raising)
                m.setattr(UploadPreparer, "prepare", _raising)
                m.setattr(UploadPreparer, "blend_weights", _raising)
                m.setattr(UploadPreparer, "translation", _raising)
                for name in ("pair_prep", "rest_prep", "corner_prep", "regular_prep"):    # (the pairing work)
                    m.setattr(derived, name, _raising)
                assert upload_of(plan) is not None
                pipe.set_plan(plan)
                assert pipe._translation is upload_of(plan).translation    # (reads no table)
            if k:
                unprepared.set_plan(dataclasses.replace(plan))       # (prepared by the pipeline itself)
            positions = np.asarray(mesh.positions, np.float64)
            for p in (pipe, unprepared):
                p.set_control_positions(positions)
                p.evaluate()
            a, b = pipe.read_frame(), unprepared.read_frame()
            for name in ("positions", "limit_positions", "limit_normals", "subdivided_normals", "blend_weights"):
                np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert pipeline_module.UploadPreparer is UploadPreparer


def test_a_local_rebuild_lists_its_edit_as_deltas():
    plans, _ = _plans(level=3)
    for before, plan in zip(plans, plans[1:]):
        assert plan.edit_of == before.serial and plan.deltas
        old = {table_name(f, k): t for f, k, t in table_items(before)}
        new = {table_name(f, k): t for f, k, t in table_items(plan)}
        assert {d.table for d in plan.deltas} == set(plan.edited_rows) - {"control_blend_weights"}
        for d in plan.deltas:
            assert d.of == old[d.table].serial and d.serial == new[d.table].serial
            assert np.array_equal(d.rows, plan.edited_rows[d.table])
            assert d.patch.num_rows == d.rows.size
            table = new[d.table]
            assert isinstance(table, PatchedTable) and base_of(table) is base_of(old[d.table])
        # tables shared in the old plan stay shared (one object, one serial)
        for f, k, t in table_items(plan):
            if f.name == "blend_weight_limit" and before.blend_weight_limit is before.limit_position:
                assert t.serial == plan.limit_position.serial
    assert plans[0].deltas is None


def test_tables_describe_every_table_field():
    from viewer.shading.plan import Plan

    table_like = {f.name for f in dataclasses.fields(Plan)
                  if "Table" in str(f.type) or f.name.endswith("_tables") or f.name == "limit_fused"}
    assert set(TABLE_FIELDS) == table_like
    plans, _ = _plans()
    for plan in plans:
        counts = [plan.vertex_tables[0].num_inputs] + [t.num_rows for t in plan.vertex_tables]
        slots = {plan.shading_level: plan.slot_init.num_rows}
        for k, t in enumerate(plan.normal_tables):
            slots[plan.shading_level + k + 1] = t.num_rows
        corners = {plan.shading_level: len(plan.shading_faces.indices), plan.level: len(plan.level_faces.indices)}
        size = {"vertices": counts, "slots": slots, "corners": corners}
        seen = set()
        for f, k, t in table_items(plan):
            seen.add(f.name)
            assert t.num_rows == size[f.rows][f.row_level(plan, k)], (f.name, k)
            assert t.num_inputs == size[f.inputs][f.input_level(plan, k)], (f.name, k)
            if f.per_level:
                assert len(getattr(plan, f.name)) == plan.level - f.levels(plan.level, plan.shading_level,
                                                                           plan.weights_level)
        assert seen >= {f.name for f in TABLES if not f.optional and not f.per_level}


@pytest.mark.parametrize("level", [1, 2])
def test_serials_name_tables(level):
    plan = build_plan(read_obj(SHAPES / "catmark_cube.obj"), Options.create(level=level))
    serials = [t.serial for _, _, t in table_items(plan)]
    copy = dataclasses.replace(plan.limit_position)
    assert copy.serial not in serials and copy == plan.limit_position
