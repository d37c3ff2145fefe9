"""Patched plans on the GPU (GpuPipeline.set_plan with viewer.subdiv.patched.PatchedTable tables).

A patched table on the GPU is its base's buffers, kept, and a small row-list patch run after them.
These tests check that the frame of a patched plan equals the numpy reference on that plan (which
reads ``.full``) and the frame of a pipeline given the plain tables; that only the patch is
uploaded when the base is the table uploaded before; that repeated patches, going back to the
base plan, tables that grow (more rows and inputs: new sector slots) and an unrelated plan work;
and that a patch over a base that is not the uploaded one is taken too.

Patched plans are made here without viewer.shading.local: a second full build with one crease's
sharpness changed, expressed over the first plan's tables by the rows that differ (``patched_over``),
and synthetic growth (``with_duplicated_slots``).  One test also takes the local rebuilds of
PlanBuilder where they are available.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from viewer.bench import edited_copy
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import build_plan
from viewer.shading.evaluate import evaluate
from viewer.subdiv.patched import PatchedTable, base_of, patch_table, plain, take_rows
from viewer.subdiv.tables import ChannelTable, Table, from_triplets

from conftest import TEST_DATA
from helpers.gpu import NORMAL_TOL, assert_same_frames, check_frame, model_size

SHAPES = TEST_DATA / "opensubdiv-shapes"

TABLE_FIELDS = ("slot_init", "normal_limit", "limit_position", "tangent1", "tangent2", "corner_normal",
                "regular_from_sectors", "blend_weight_limit", "limit_fused")
LIST_FIELDS = ("vertex_tables", "normal_tables", "blend_weight_tables")
DENSE_FIELDS = ("corner_slot", "vertex_sectors", "rules", "control_blend_weights")


# --------------------------------------------------------------------------- making patched plans

def differing_rows(a, b) -> np.ndarray:
    """The rows of plain table b (as many rows as a, or more) that are not those of a."""
    n = a.num_rows
    sa, sb = np.diff(a.offsets), np.diff(b.offsets)
    differ = np.ones(b.num_rows, bool)
    same_size = np.flatnonzero(sa == sb[:n])
    differ[same_size] = False
    # rows of equal size: compare their entries
    s = sa[same_size]
    ea = np.repeat(a.offsets[same_size], s) + np.arange(int(s.sum())) - np.repeat(np.cumsum(s) - s, s)
    eb = np.repeat(b.offsets[same_size], s) + np.arange(int(s.sum())) - np.repeat(np.cumsum(s) - s, s)
    wa, wb = a.weights[ea], b.weights[eb]
    bad = (a.indices[ea] != b.indices[eb]) | (wa != wb if wa.ndim == 1 else (wa != wb).any(axis=1))
    differ[np.repeat(same_size, s)[bad]] = True
    differ[n:] = np.diff(b.offsets)[n:] > 0      # rows past a's: those with entries
    return np.flatnonzero(differ)


def patched_over(old, new):
    """``new`` (a plan with tables as large as ``old``'s, or larger) with every table a PatchedTable
    over ``old``'s table (plain or patched) replacing the rows that differ; tables shared in ``old``
    stay shared.  Returns (plan, number of replaced rows)."""
    made, count = {}, [0]

    def patch(o, n):
        if o is None:
            return None
        key = id(o)
        if key not in made:
            base = plain(o)
            rows = differing_rows(base, plain(n))
            count[0] += rows.size
            made[key] = patch_table(o, rows, take_rows(plain(n), rows), plain(n).num_rows)
            assert made[key].num_inputs == plain(n).num_inputs
        return made[key]

    fields = {f: patch(getattr(old, f), getattr(new, f)) for f in TABLE_FIELDS}
    for f in LIST_FIELDS:
        fields[f] = [patch(o, n) for o, n in zip(getattr(old, f), getattr(new, f))]
    return dataclasses.replace(new, **fields), count[0]


def plain_plan(plan):
    """The plan with every table plain (``.full``)."""
    fields = {f: (None if getattr(plan, f) is None else plain(getattr(plan, f))) for f in TABLE_FIELDS}
    for f in LIST_FIELDS:
        fields[f] = [plain(t) for t in getattr(plan, f)]
    return dataclasses.replace(plan, **fields)


def grow(table, rows_from: np.ndarray, num_inputs: int | None = None):
    """``table`` (made plain) with rows ``table[rows_from]`` appended, over ``num_inputs`` inputs."""
    table = plain(table)
    extra = take_rows(table, rows_from)
    off = np.concatenate([table.offsets, table.offsets[-1] + extra.offsets[1:]])
    return type(table)(off, np.concatenate([table.indices, extra.indices]),
                       np.concatenate([table.weights, extra.weights]),
                       table.num_inputs if num_inputs is None else num_inputs)


def with_duplicated_slots(plan, owners: np.ndarray, dead: int = 0):
    """The plan (plain tables) with level-L slots appended: a copy of each slot of ``owners`` (rows
    of every level-L slot table copied, regular_from_sectors an identity row), then ``dead`` slots
    no table row gives entries to (they must read as zero).  Some drawn corners use the copies."""
    n = plan.num_slots
    k = owners.size
    grown = n + k + dead
    pad = np.concatenate([owners, np.zeros(dead, np.int64)])

    def slot_table(t, num_inputs=None):
        g = grow(t, pad, num_inputs)
        sizes = np.diff(g.offsets)
        sizes[n + k:] = 0             # the dead slots' rows are empty
        keep = np.repeat(np.arange(grown) < n + k, np.diff(g.offsets))
        return type(g)(np.concatenate([[0], np.cumsum(sizes)]), g.indices[keep], g.weights[keep], g.num_inputs)

    fields = {}
    if plan.normal_tables:
        fields["normal_tables"] = plan.normal_tables[:-1] + [slot_table(plan.normal_tables[-1])]
    else:
        fields["slot_init"] = slot_table(plan.slot_init)
    nl = plan.normal_limit       # reads level-L slots: a copy reads the owner's (its own) inputs
    fields["normal_limit"] = slot_table(Table(nl.offsets, nl.indices, nl.weights, grown))
    for f in ("tangent1", "tangent2", "corner_normal"):
        fields[f] = slot_table(getattr(plan, f))
    rfs = plan.regular_from_sectors
    ident = np.arange(n, n + k)
    r = np.concatenate([rfs.row_ids, ident])
    c = np.concatenate([rfs.indices, ident])
    w = np.concatenate([rfs.weights, np.ones(k)])
    fields["regular_from_sectors"] = from_triplets(r, c, w, grown, grown)
    corner_slot = plan.corner_slot.copy()
    for j, s in enumerate(owners):
        use = np.flatnonzero(corner_slot == s)[:2]
        corner_slot[use] = n + j
    return dataclasses.replace(plan, **fields, corner_slot=corner_slot, num_slots=grown)


# --------------------------------------------------------------------------- running

def frame_of(pipe, positions):
    pipe.set_control_positions(positions)
    pipe.evaluate()
    return pipe.read_frame()


def gpu_tables(pipe) -> dict:
    """name -> (GpuTable, its buffers' GL names) of every table the pipeline holds."""
    from viewer.gpu.tables import _GpuCsr

    return {name: (obj, tuple(b.glo for b in (obj.offsets, obj.entries, obj.rows) if b is not None))
            for name, obj in pipe._objects.items() if isinstance(obj, _GpuCsr)}


def read_ints(buffer, count):
    return np.frombuffer(buffer.read(size=4 * count), np.int32)


@pytest.fixture(scope="module")
def cube_plans():
    """Plans of catmark_cube_creases1 at level 3: the mesh's, and its crease of sharpness 0.1 made 1.5
    and 2.5 (smooth at level 3 all the same: the sectors stay, and so the slots)."""
    mesh = read_obj(SHAPES / "catmark_cube_creases1.obj")
    opts = Options.create(level=3)
    plans = [build_plan(m, opts) for m in (mesh, edited_copy(mesh, 1.5, 7), edited_copy(mesh, 2.5, 7))]
    assert len({p.num_slots for p in plans}) == 1        # the same sectors: slots keep their ids
    return mesh, opts, plans


# --------------------------------------------------------------------------- GpuTable with a patch

@pytest.mark.parametrize("seed", range(4))
def test_gpu_table_patch_replaces_rows_and_grows(ctx, seed):
    """A base with a patch: replaced rows, rows past the base's (some patched, the others empty),
    more inputs; and a row-list base with some of its rows dropped."""
    from viewer.gpu.tables import GpuTable, float_buffer, make_buffer, read_floats
    from helpers.tables import random_table

    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(50, 400)), int(rng.integers(20, 100))
    base = random_table(rng, n, m, 6 * n)
    grown_rows, grown_inputs = n + int(rng.integers(0, 30)), m + int(rng.integers(0, 10))
    rows = np.sort(rng.choice(grown_rows, int(rng.integers(1, 40)), replace=False))
    patch = random_table(rng, rows.size, grown_inputs, 5 * rows.size)
    table = PatchedTable(base, rows, patch, grown_rows)
    x = rng.normal(size=(grown_inputs, 3))
    ref = table.full.apply(x)
    g = GpuTable(ctx, base)
    from viewer.subdiv.rows import grown_patch
    g.set_patch(*grown_patch(base, rows, patch, grown_rows), grown_rows)
    assert g.num_outputs == grown_rows and g.num_inputs == grown_inputs
    src = float_buffer(ctx, x)
    dst = make_buffer(ctx, np.full(3 * grown_rows, 7.0, np.float32))    # what was there is overwritten
    g.apply(src, dst)
    np.testing.assert_allclose(read_floats(dst, grown_rows, 3), ref, rtol=0, atol=1e-4)
    # a row-list base: dropped rows (-1) are left as they were
    out_rows = rng.permutation(grown_rows)[:n]
    r = GpuTable(ctx, base, out_rows)
    drop = rng.random(n) < 0.3
    r.set_row_list(np.where(drop, -1, out_rows))
    dst2 = make_buffer(ctx, np.full(3 * grown_rows, 7.0, np.float32))
    r.apply(src, dst2)
    got = read_floats(dst2, grown_rows, 3)
    want = np.full((grown_rows, 3), 7.0)
    want[out_rows[~drop]] = base.apply(x[:m])[~drop]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-4)
    for t in (g, r):
        t.release()
    for b in (src, dst, dst2):
        b.release()


def test_gpu_limit_table_patch(ctx):
    from viewer.gpu.tables import GpuLimitTable, float_buffer, make_buffer, read_floats

    rng = np.random.default_rng(3)
    n = 300
    sizes = rng.integers(0, 9, n)
    off = np.concatenate([[0], np.cumsum(sizes)])
    base = ChannelTable(off, rng.integers(0, n, off[-1]), rng.normal(size=(off[-1], 3)), n)
    rows = np.sort(rng.choice(n, 25, replace=False))
    ps = rng.integers(0, 12, rows.size)
    poff = np.concatenate([[0], np.cumsum(ps)])
    patch = ChannelTable(poff, rng.integers(0, n, poff[-1]), rng.normal(size=(poff[-1], 3)), n)
    table = PatchedTable(base, rows, patch, n)
    x = rng.normal(size=(n, 3))
    g = GpuLimitTable(ctx, base)
    g.set_patch(patch, rows, n)
    src = float_buffer(ctx, x)
    outs = [make_buffer(ctx, nbytes=12 * n) for _ in range(3)]
    g.apply(src, outs)
    for j, out in enumerate(outs):
        np.testing.assert_allclose(read_floats(out, n, 3), table.full.channel(j).apply(x), rtol=0, atol=1e-4)
    g.release()
    for b in [src] + outs:
        b.release()


# --------------------------------------------------------------------------- pipelines

def test_patched_plan_equals_numpy_and_the_plain_plan_and_uploads_only_the_patch(ctx, cube_plans, monkeypatch):
    from viewer.gpu.pipeline import GpuPipeline
    from viewer.gpu.tables import uploaded_bytes

    mesh, opts, (a, b, _) = cube_plans
    pb, replaced = patched_over(a, b)
    assert 0 < replaced
    assert pb.blend_weight_limit is pb.limit_position
    assert pb.blend_weight_tables[0] is pb.vertex_tables[opts.weights_level]
    with GpuPipeline(ctx, a) as pipe, GpuPipeline(ctx, b) as fresh:
        check_frame(frame_of(pipe, mesh.positions), a, mesh.positions)
        before = gpu_tables(pipe)
        u0 = uploaded_bytes()
        with monkeypatch.context() as m:     # the patched tables are never made whole
            m.setattr(PatchedTable, "_materialize", lambda self: pytest.fail("a patched table was materialized"))
            pipe.set_plan(pb)
        patch_bytes = uploaded_bytes() - u0
        after = gpu_tables(pipe)
        # the base tables are the same GPU objects with the same buffers, each with a patch now
        for name, (obj, glos) in before.items():
            assert after[name][0] is obj and after[name][1] == glos, name
        assert any(obj.patch is not None for obj, _ in after.values())
        # and their buffers still hold the base (not rewritten)
        vt = pipe.vertex_tables[-1]
        assert np.array_equal(read_ints(vt.offsets, a.vertex_tables[-1].num_rows + 1), a.vertex_tables[-1].offsets)
        got = frame_of(pipe, mesh.positions)
        check_frame(got, pb, mesh.positions)
        assert_same_frames(got, frame_of(fresh, mesh.positions), model_size(mesh.positions))
    # uploading the plan whole is several times more (on this small model: the patch replaces 232 rows,
    # and the dense arrays, zero fills and blend weights are a share of it)
    u1 = uploaded_bytes()
    GpuPipeline(ctx, b).release()
    full_bytes = uploaded_bytes() - u1
    assert patch_bytes * 5 < full_bytes, (patch_bytes, full_bytes)


@pytest.mark.parametrize("averaging", ["linear", "spherical"])
def test_repeated_patches_undo_and_an_unrelated_plan(ctx, cube_plans, averaging):
    from viewer.gpu.pipeline import GpuPipeline
    from viewer.gpu.tables import uploaded_bytes

    mesh, opts, (a, b, c) = cube_plans
    a, b, c = (dataclasses.replace(p, averaging=averaging) for p in (a, b, c))
    pb, _ = patched_over(a, b)
    pc, _ = patched_over(pb, c)           # patched again: the patches merge over a's tables
    assert pc.tangent1.base is base_of(a.tangent1)   # (a's own tangent tables are patched: the rows of sharp vertices)
    torus = read_obj(SHAPES / "catmark_torus_creases1.obj")
    other = build_plan(torus, Options.create(level=2, averaging=averaging))
    size = model_size(mesh.positions)
    with GpuPipeline(ctx, a) as pipe:
        u0 = uploaded_bytes()
        GpuPipeline(ctx, a).release()
        whole = uploaded_bytes() - u0
        first = {}
        for plan in (a, pb, pc, a, pc, pb):
            u0 = uploaded_bytes()
            pipe.set_plan(plan)
            if plan is a and first:     # back to the base: nothing but the dense arrays
                assert uploaded_bytes() - u0 < 40 * a.num_slots
            elif plan is pb:
                patch_bytes = uploaded_bytes() - u0
                assert patch_bytes * 5 < whole
            frame = frame_of(pipe, mesh.positions)
            check_frame(frame, plan, mesh.positions)
            if id(plan) in first:       # a plan taken again gives the same frame, bit for bit
                for field in ("positions", "limit_positions", "limit_normals", "subdivided_normals", "blend_weights"):
                    assert np.array_equal(getattr(frame, field), getattr(first[id(plan)], field)), field
            first.setdefault(id(plan), frame)
        pipe.set_plan(other)
        check_frame(frame_of(pipe, torus.positions), other, torus.positions)
        # a patched plan whose base is not what is uploaded: its base is uploaded, then the patch
        pipe.set_plan(pc)
        got = frame_of(pipe, mesh.positions)
        check_frame(got, pc, mesh.positions)
        with GpuPipeline(ctx, plain_plan(pc)) as fresh:
            assert_same_frames(got, frame_of(fresh, mesh.positions), size)
        # and now patches over that base are small again (the normal tables' patched rows are held as
        # pc's: pb differs from them in the rows of both edits)
        u0 = uploaded_bytes()
        pipe.set_plan(pb)
        assert uploaded_bytes() - u0 <= 2 * patch_bytes
        check_frame(frame_of(pipe, mesh.positions), pb, mesh.positions)


def test_a_pipeline_made_with_a_patched_plan(ctx, cube_plans):
    from viewer.gpu.pipeline import GpuPipeline

    mesh, _, (a, b, c) = cube_plans
    pc, _ = patched_over(patched_over(a, b)[0], c)
    with GpuPipeline(ctx, pc) as pipe:
        check_frame(frame_of(pipe, mesh.positions), pc, mesh.positions)
        pipe.set_plan(patched_over(a, b)[0])
        check_frame(frame_of(pipe, mesh.positions), b, mesh.positions)


@pytest.mark.parametrize("name,level", [("catmark_cube_creases1", 2), ("catmark_pyramid_creases0", 3)])
def test_grown_slot_tables(ctx, name, level):
    """Slot tables that grow: copies of some slots appended (patched rows past the base's) and dead
    slots (rows past the base's that no patch row gives: they read as zero)."""
    from viewer.gpu.pipeline import GpuPipeline

    mesh = read_obj(SHAPES / f"{name}.obj")
    a = build_plan(mesh, Options.create(level=level))
    rng = np.random.default_rng(1)
    sharp = np.flatnonzero(np.asarray(a.vertex_sectors) > 0)
    owners = np.concatenate([rng.choice(a.num_slots, 6, replace=False),
                             sharp[:3], np.arange(a.limit_position.num_rows, a.num_slots)[:3]])
    owners = np.unique(owners)
    g = with_duplicated_slots(a, owners, dead=4)
    pg, _ = patched_over(a, g)
    assert pg.num_slots == a.num_slots + owners.size + 4
    assert pg.tangent1.num_rows == pg.num_slots and pg.normal_limit.num_inputs == pg.num_slots
    with GpuPipeline(ctx, a) as pipe:
        frame_of(pipe, mesh.positions)
        before = gpu_tables(pipe)
        pipe.set_plan(pg)
        for nm, (obj, glos) in before.items():
            assert gpu_tables(pipe)[nm][0] is obj, nm
        got = frame_of(pipe, mesh.positions)
    ref = check_frame(got, pg, mesh.positions)
    n, k = a.num_slots, owners.size
    pre = evaluate(a, mesh.positions)
    # the copies: N_S as their owners'; dead slots zero
    np.testing.assert_allclose(got.subdivided_normals[n:n + k], pre.subdivided_normals[owners], atol=NORMAL_TOL)
    assert (got.subdivided_normals[n + k:] == 0).all() and (got.limit_normals[n + k:] == 0).all()
    assert (ref.limit_normals[n + k:] == 0).all()


def test_regular_from_sectors_patch_that_reads_a_written_row(ctx, cube_plans):
    """A patched regular_from_sectors row that reads another replaced row: no longer in place."""
    from viewer.gpu.pipeline import GpuPipeline

    mesh, _, (a, b, _) = cube_plans
    rfs = a.regular_from_sectors
    sizes = np.diff(rfs.offsets)
    replaced = np.flatnonzero(sizes > 1)[:2]
    assert replaced.size == 2
    r, q = replaced
    row = take_rows(rfs, [r])
    patch = Table(np.array([0, row.nnz + 1]), np.concatenate([row.indices, [q]]),
                  np.concatenate([row.weights, [0.5]]), rfs.num_inputs)
    pa = dataclasses.replace(a, regular_from_sectors=PatchedTable(rfs, np.array([r]), patch, rfs.num_rows))
    with GpuPipeline(ctx, a) as pipe:
        frame_of(pipe, mesh.positions)
        assert pipe._in_place
        pipe.set_plan(pa)
        assert not pipe._in_place
        check_frame(frame_of(pipe, mesh.positions), pa, mesh.positions)
        pipe.set_plan(a)
        check_frame(frame_of(pipe, mesh.positions), a, mesh.positions)


def test_local_rebuilds_of_the_plan_builder(ctx):
    """PlanBuilder's local rebuilds (viewer.shading.local), where there are: edits that add and
    remove sectors (slots appended), one after the other, through the renderer."""
    from viewer.gpu.render import Renderer
    from viewer.shading.build import PlanBuilder

    mesh = read_obj(SHAPES / "catmark_car.obj")
    builder = PlanBuilder(mesh)
    if not hasattr(builder, "last_build"):
        pytest.skip("PlanBuilder makes no local rebuilds here")
    opts = Options.create(level=2)
    plan = builder.build(mesh, opts)
    lengths = np.linalg.norm(np.diff(mesh.positions[mesh.crease_edges], axis=1)[:, 0], axis=1)
    order = np.argsort(lengths)
    edits = [edited_copy(mesh, 0.0, int(order[-1]))]                  # a crease removed
    edits.append(edited_copy(edits[-1], 3.0, int(order[-2])))
    edits.append(edited_copy(edits[-1], 10.0, int(order[-1])))        # and back, infinitely sharp
    local_builds = 0
    with Renderer(ctx, plan, opts) as live:
        live.update(mesh.positions)
        plans, frames = [plan], [live.pipeline.read_frame()]
        for edited in edits:
            plan = builder.build(edited, opts)
            local_builds += builder.last_build == "local"
            live.set_plan(plan)
            frames.append(live.pipeline.read_frame())
            plans.append(plan)
            check_frame(frames[-1], plan, mesh.positions)
        for k in (0, 2, 1, 3, 0):     # undo and redo (the viewer keeps the plans): the same frames exactly
            live.set_plan(plans[k])
            again = live.pipeline.read_frame()
            for field in ("positions", "limit_positions", "limit_normals", "subdivided_normals", "blend_weights"):
                assert np.array_equal(getattr(again, field), getattr(frames[k], field)), (k, field)
    if local_builds == 0:
        pytest.skip("no edit was rebuilt locally")


def test_tangent_rows_the_fused_table_covers_and_coverage_that_changes(ctx, cube_plans):
    """Patched tangent rows of slots the fused limit table writes, a vertex that becomes sharp (its
    tangents then come from its tangent rows) and one that stops being sharp; and back, bit for bit."""
    from viewer.gpu.pipeline import GpuPipeline

    mesh, _, (a, _, _) = cube_plans
    vs = np.asarray(a.vertex_sectors)
    smooth = np.flatnonzero((vs == 0) & (np.diff(a.tangent1.offsets)[:vs.size] > 0))
    sharp = np.flatnonzero(vs > 0)
    scaled, made_sharp, unsharp = smooth[:5], smooth[5:8], sharp[:2]
    fused = a.limit_fused
    fw = fused.weights.copy()
    ent = lambda rows: np.concatenate([np.arange(fused.offsets[r], fused.offsets[r + 1]) for r in rows])
    fw[ent(scaled), 1:] *= 2.0
    fw[ent(made_sharp), 1:] = 0.0
    fw[ent(unsharp), 1:] = 0.0
    new_fused = ChannelTable(fused.offsets, fused.indices, fw, fused.num_inputs)

    def tangent(t):
        w = t.weights.copy()
        w[np.concatenate([np.arange(t.offsets[r], t.offsets[r + 1]) for r in scaled])] *= 2.0
        keep = np.ones(t.nnz, bool)
        sizes = np.diff(t.offsets)
        for r in unsharp:                      # their regular slots' rows emptied
            keep[t.offsets[r]:t.offsets[r + 1]] = False
            sizes[r] = 0
        return Table(np.concatenate([[0], np.cumsum(sizes)]), t.indices[keep], w[keep], t.num_inputs)

    new_vs = vs.copy()
    new_vs[made_sharp] = 2
    new_vs[unsharp] = 0
    b = dataclasses.replace(a, tangent1=tangent(a.tangent1), tangent2=tangent(a.tangent2), limit_fused=new_fused,
                            vertex_sectors=new_vs)
    pb, replaced = patched_over(a, b)
    assert isinstance(pb.tangent1, PatchedTable) and isinstance(pb.limit_fused, PatchedTable)
    with GpuPipeline(ctx, a) as pipe:
        f_a = frame_of(pipe, mesh.positions)
        for plan, ref in ((pb, b), (a, a), (pb, b)):
            pipe.set_plan(plan)
            got = frame_of(pipe, mesh.positions)
            check_frame(got, ref, mesh.positions)
        pipe.set_plan(a)
        again = frame_of(pipe, mesh.positions)
    assert np.array_equal(again.limit_normals, f_a.limit_normals)
    t1 = b.tangent1.apply(evaluate(b, mesh.positions).positions)
    assert np.abs(t1[made_sharp]).max() > 0          # the rows the fused table no longer writes matter
