"""What the GPU tests share: hand-built plans independent of the plan builder, the comparison of a
GPU frame with the numpy reference, running a pipeline, and the OpenSubdiv regression shapes' plans.

Plans: hand-built smooth Catmull-Clark plans of closed quad meshes (``smooth_plan``, the
"synthetic" plans), the same with fake sector slots (slots != vertices, sharp-vertex tables,
``with_fake_sectors``), a level-0 plan with n-gons (``ngon_plan``), and real plans of the
regression shapes (``real_plan``, ``check_real``).

Tolerances: the GPU computes in float32, the reference in float64 (see viewer/gpu/pipeline.py).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from viewer.gpu import programs
from viewer.gpu.programs import BINDINGS
from viewer.gpu.tables import float_buffer, make_buffer, read_floats
from viewer.shading.plan import Faces, Plan
from viewer.shading.evaluate import evaluate
from viewer.subdiv.tables import Table, from_triplets, identity

DATA = Path(__file__).resolve().parents[1] / "data"
SHAPES = DATA / "opensubdiv-shapes"

POSITION_TOL = 1e-5   # times the model size
NORMAL_TOL = 1e-4


# --------------------------------------------------------------------------- synthetic plans

def _corners(faces: Faces):
    """(face_of, next, prev) per face corner."""
    off = np.asarray(faces.offsets)
    sizes = np.diff(off)
    face_of = np.repeat(np.arange(len(sizes)), sizes)
    starts = np.repeat(off[:-1], sizes)
    ends = np.repeat(off[1:], sizes)
    ar = np.arange(len(faces.indices))
    return face_of, np.where(ar + 1 == ends, starts, ar + 1), np.where(ar == starts, ends - 1, ar - 1)


def cc_refine(n: int, faces: Faces) -> tuple[Table, Faces]:
    """One smooth Catmull-Clark step of a closed manifold mesh: (vertex table, child faces).

    Child vertices: vertex points 0..n-1, edge points n..n+E-1, face points n+E..n+E+F-1.
    """
    idx = np.asarray(faces.indices)
    face_of, nxt, prv = _corners(faces)
    sizes = np.diff(faces.offsets)
    F = len(sizes)
    key = np.minimum(idx, idx[nxt]) * n + np.maximum(idx, idx[nxt])
    ukeys, edge_of = np.unique(key, return_inverse=True)
    E = len(ukeys)
    ea, eb = ukeys // n, ukeys % n
    valence = np.bincount(np.concatenate([ea, eb]), minlength=n)
    rows, cols, ws = [], [], []

    def add(r, c, w):
        r, c, w = np.broadcast_arrays(np.asarray(r), np.asarray(c), np.asarray(w, float))
        rows.append(r.ravel()), cols.append(c.ravel()), ws.append(w.ravel())

    # face points
    add(n + E + face_of, idx, 1.0 / sizes[face_of])
    # edge points: (a + b + f0 + f1) / 4, face points expanded to their vertices
    add(n + np.arange(E), ea, 0.25)
    add(n + np.arange(E), eb, 0.25)
    for c in range(len(idx)):  # half-edge c -> nxt[c] of face f contributes f's face point to its edge
        f = face_of[c]
        verts = idx[faces.offsets[f]:faces.offsets[f + 1]]
        add(np.full(len(verts), n + edge_of[c]), verts, 0.25 / len(verts))
    # vertex points: (k-2)/k v + 1/k^2 sum(edge neighbours) + 1/k^2 sum(face points)
    k = valence.astype(float)
    add(np.arange(n), np.arange(n), (k - 2) / k)
    add(ea, eb, 1 / k[ea] ** 2)
    add(eb, ea, 1 / k[eb] ** 2)
    for c in range(len(idx)):
        v, f = idx[c], face_of[c]
        verts = idx[faces.offsets[f]:faces.offsets[f + 1]]
        add(np.full(len(verts), v), verts, 1 / (k[v] ** 2 * len(verts)))
    table = from_triplets(np.concatenate(rows), np.concatenate(cols), np.concatenate(ws), n + E + F, n)
    child = np.stack([idx, n + edge_of, n + E + face_of, n + edge_of[prv]], axis=1).ravel()
    return table, Faces(np.arange(0, len(child) + 1, 4, dtype=np.int64), child.astype(np.int64))


def _rings(n: int, faces: Faces):
    """Per vertex the CCW-ordered (edge neighbours, diagonal vertices, corners) of a closed quad mesh."""
    idx = np.asarray(faces.indices)
    _, nxt, prv = _corners(faces)
    by_next = [dict() for _ in range(n)]
    for c in range(len(idx)):
        by_next[idx[c]][idx[nxt[c]]] = c
    rings = []
    for v in range(n):
        c0 = next(iter(by_next[v].values()))
        es, ds, cs = [], [], []
        c = c0
        while True:
            es.append(idx[nxt[c]]), ds.append(idx[nxt[nxt[c]]]), cs.append(c)
            c = by_next[v][idx[prv[c]]]
            if c == c0:
                break
        rings.append((es, ds, cs))
    return rings


def smooth_plan(positions0, faces0: Faces, level: int, shading_level: int = 1, weights_level: int = 1,
                averaging: str = "linear") -> Plan:
    """A complete Plan of smooth Catmull-Clark on a closed manifold mesh (level >= 1).

    Limit position: (k^2 v + 4 sum e_j + sum d_j) / (k (k + 5)) on the level-L quads; N_L from the
    tangents sum cos(2 pi j/k) e_j, sum sin(2 pi j/k) e_j at regular vertices and from the corner
    normals at extraordinary ones; blend weights 1 at the EVs of level W.
    """
    n = len(positions0)
    tables, levels, counts = [], [faces0], [n]
    for _ in range(level):
        t, f = cc_refine(counts[-1], levels[-1])
        tables.append(t), levels.append(f), counts.append(t.num_rows)
    n_l, f_l = counts[-1], levels[-1]
    rings = _rings(n_l, f_l)
    lr, lc, lw, t1r, t1c, t1w, t2w, cr, ccc = [], [], [], [], [], [], [], [], []
    for v, (es, ds, cs) in enumerate(rings):
        k = len(es)
        lr += [v] * (2 * k + 1)
        lc += [v] + es + ds
        lw += [k * k / (k * (k + 5))] + [4 / (k * (k + 5))] * k + [1 / (k * (k + 5))] * k
        if k == 4:
            ang = 2 * np.pi * np.arange(k) / k
            t1r += [v] * k
            t1c += es
            t1w += list(np.cos(ang))
            t2w += list(np.sin(ang))
        else:
            cr += [v] * k
            ccc += cs
    limit = from_triplets(lr, lc, lw, n_l, n_l)
    tangent1 = from_triplets(t1r, t1c, t1w, n_l, n_l, merge=False)
    tangent2 = from_triplets(t1r, t1c, t2w, n_l, n_l, merge=False)
    corner_normal = from_triplets(cr, ccc, np.ones(len(cr)), n_l, len(f_l.indices))
    fs = levels[shading_level]
    face_of, _, _ = _corners(fs)
    slot_init = from_triplets(fs.indices, np.arange(len(fs.indices)), np.ones(len(face_of)), counts[shading_level],
                              len(fs.indices))
    valence_w = np.bincount(levels[weights_level].indices, minlength=counts[weights_level])
    return Plan(
        level=level, shading_level=shading_level, weights_level=weights_level,
        vertex_tables=tables, shading_faces=fs, slot_init=slot_init,
        normal_tables=tables[shading_level:], normal_limit=limit, limit_position=limit,
        tangent1=tangent1, tangent2=tangent2, corner_normal=corner_normal,
        regular_from_sectors=identity(n_l),
        control_blend_weights=(valence_w != 4).astype(np.float64),
        blend_weight_tables=tables[weights_level:], blend_weight_limit=limit, clamp_blend_weights=False,
        faces=f_l, corner_slot=f_l.indices.copy(), level_faces=f_l, num_slots=n_l,
        averaging=averaging, vertex_sectors=np.zeros(n_l, np.int64), rules=np.zeros(n_l, np.int64))


def cube_arrays():
    """The cube of [-1, 1]^3 as (positions, Faces) for the hand-built plans (its own vertex order, not
    helpers.meshes.cube's)."""
    p = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    return p, Faces(np.arange(0, 25, 4, dtype=np.int64), np.array(quads, dtype=np.int64).ravel())


def stretched_cube(seed: int = 0, noise: float = 0.0):
    """A cube stretched along x (an ellipsoid-like limit surface), optionally jittered."""
    p, f = cube_arrays()
    p = p * np.array([1.6, 1.0, 0.8]) + np.array([0.3, -0.2, 0.1])
    if noise:
        p = p + np.random.default_rng(seed).normal(scale=noise, size=p.shape)
    return p, f


def _jumble_row(table: Table, row: int, rng, extra_base: int, extra: int):
    """Row ``row`` of ``table`` with about half its inputs moved to extra slots (extra_base + r)."""
    a, b = table.offsets[row], table.offsets[row + 1]
    cols = table.indices[a:b].copy()
    swap = rng.random(b - a) < 0.5
    cols[swap] = extra_base + rng.integers(0, extra, swap.sum())
    return cols, table.weights[a:b]


def with_fake_sectors(plan: Plan, extra: int = 5, seed: int = 0) -> Plan:
    """The plan with ``extra`` sector-like slots per level S..L: slots != vertices, consistent sizes.

    The extra rows are rows of the original tables with some inputs moved to extra slots; some drawn
    corners and some regular slots (through regular_from_sectors) use them.
    """
    rng = np.random.default_rng(seed)

    def extend(table: Table, new_rows_from, in_base: int, in_extra: int, rows_extra: int) -> Table:
        r, c, w = [table.row_ids], [table.indices], [table.weights]
        for j in range(rows_extra):
            cols, ws = new_rows_from(j)
            r.append(np.full(len(cols), table.num_rows + j)), c.append(cols), w.append(ws)
        return from_triplets(np.concatenate(r), np.concatenate(c), np.concatenate(w),
                             table.num_rows + rows_extra, table.num_inputs + in_extra)

    C = plan.slot_init.num_inputs
    corners_of_extra = [rng.choice(C, 2, replace=False) for _ in range(extra)]
    slot_init = extend(plan.slot_init, lambda j: (corners_of_extra[j], np.ones(2)), 0, 0, extra)
    normal_tables = []
    for t in plan.normal_tables:
        base = t.num_inputs
        picks = rng.integers(0, t.num_rows, extra)
        normal_tables.append(extend(t, lambda j: _jumble_row(t, picks[j], rng, base, extra), base, extra, extra))
    nl = plan.normal_limit
    picks = rng.integers(0, nl.num_rows, extra)
    normal_limit = extend(nl, lambda j: _jumble_row(nl, picks[j], rng, nl.num_inputs, extra), nl.num_inputs, extra, extra)
    n_l = plan.num_slots
    owners = rng.choice(n_l, extra, replace=False)

    def copy_rows(t: Table) -> Table:
        return extend(t, lambda j: (t.indices[t.offsets[owners[j]]:t.offsets[owners[j] + 1]],
                                    t.weights[t.offsets[owners[j]]:t.offsets[owners[j] + 1]]), 0, 0, extra)

    rfs_r = list(range(n_l + extra))
    rfs_c = list(range(n_l + extra))
    for j, v in enumerate(owners[:3]):  # three "sharp vertices": regular slot = sum of their sectors
        rfs_c[v] = n_l + j
        rfs_r.append(v), rfs_c.append(n_l + (j + 1) % extra)
    regular_from_sectors = from_triplets(rfs_r, rfs_c, np.ones(len(rfs_r)), n_l + extra, n_l + extra)
    corner_slot = plan.corner_slot.copy()
    pick = rng.choice(len(corner_slot), 2 * extra, replace=False)
    corner_slot[pick] = n_l + rng.integers(0, extra, len(pick))
    return dataclasses.replace(
        plan, slot_init=slot_init, normal_tables=normal_tables, normal_limit=normal_limit,
        tangent1=copy_rows(plan.tangent1), tangent2=copy_rows(plan.tangent2),
        corner_normal=copy_rows(plan.corner_normal), regular_from_sectors=regular_from_sectors,
        corner_slot=corner_slot, num_slots=n_l + extra)


def ngon_plan():
    """A level-0 plan (L = S = W = 0) of an open mesh with a pentagon, quads and triangles (n-gon drawing)."""
    ang = 2 * np.pi * np.arange(5) / 5
    inner = np.stack([np.cos(ang), np.sin(ang), np.zeros(5)], 1)
    outer = np.stack([2 * np.cos(ang), 2 * np.sin(ang), 0.3 * np.ones(5)], 1)
    p = np.concatenate([inner, outer])[:, [0, 2, 1]] * [1, 1, -1]  # a rotation: y up
    faces = [[0, 1, 2, 3, 4]]
    for i in range(5):
        j = (i + 1) % 5
        faces.append([i, 5 + i, 5 + j, j] if i % 2 == 0 else [i, 5 + i, 5 + j])
        if i % 2:
            faces.append([i, 5 + j, j])
    sizes = [len(f) for f in faces]
    f = Faces(np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64), np.array(sum(faces, []), np.int64))
    n = len(p)
    face_of, _, _ = _corners(f)
    slot_init = from_triplets(f.indices, np.arange(len(f.indices)), np.ones(len(face_of)), n, len(f.indices))
    empty = Table(np.zeros(n + 1, np.int64), np.zeros(0, np.int64), np.zeros(0), n)
    corner_normal = from_triplets(f.indices, np.arange(len(f.indices)), np.ones(len(f.indices)), n, len(f.indices))
    plan = Plan(level=0, shading_level=0, weights_level=0, vertex_tables=[], shading_faces=f,
                slot_init=slot_init, normal_tables=[], normal_limit=identity(n), limit_position=identity(n),
                tangent1=empty, tangent2=empty, corner_normal=corner_normal, regular_from_sectors=identity(n),
                control_blend_weights=np.linspace(0, 1.5, n), blend_weight_tables=[], blend_weight_limit=identity(n),
                clamp_blend_weights=True, faces=f, corner_slot=f.indices.copy(), level_faces=f, num_slots=n)
    return p, plan


# --------------------------------------------------------------------------- comparison

def assert_frames_close(gpu, ref, size: float):
    assert len(gpu.level_positions) == len(ref.level_positions)
    for l, (a, b) in enumerate(zip(gpu.level_positions, ref.level_positions)):
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, rtol=0, atol=POSITION_TOL * size, err_msg=f"level {l} positions")
    np.testing.assert_allclose(gpu.positions, ref.positions, rtol=0, atol=POSITION_TOL * size)
    np.testing.assert_allclose(gpu.limit_positions, ref.limit_positions, rtol=0, atol=POSITION_TOL * size,
                               err_msg="limit positions")
    np.testing.assert_allclose(gpu.subdivided_normals, ref.subdivided_normals, rtol=0, atol=NORMAL_TOL,
                               err_msg="subdivided normals N_S")
    np.testing.assert_allclose(gpu.limit_normals, ref.limit_normals, rtol=0, atol=NORMAL_TOL,
                               err_msg="limit normals N_L")
    np.testing.assert_allclose(gpu.blend_weights, ref.blend_weights, rtol=0, atol=1e-5, err_msg="blend weights")


def assert_same_frames(a, b, size):
    for x, y, tol in ((a.positions, b.positions, POSITION_TOL * size),
                      (a.limit_positions, b.limit_positions, POSITION_TOL * size),
                      (a.limit_normals, b.limit_normals, NORMAL_TOL),
                      (a.subdivided_normals, b.subdivided_normals, NORMAL_TOL),
                      (a.blend_weights, b.blend_weights, 1e-5)):
        assert x.shape == y.shape
        np.testing.assert_allclose(x, y, rtol=0, atol=tol)


def check_frame(frame, plan, positions, what=""):
    """The frame against the numpy reference on the (patched) plan."""
    ref = evaluate(plan, positions)
    assert_frames_close(frame, ref, model_size(positions))
    return ref


def model_size(p):
    p = np.asarray(p)
    return float(np.linalg.norm(p.max(0) - p.min(0))) or 1.0


_MADE = []   # pipelines made by run_pipeline, released after each test (tests/conftest.py)


def release_pipelines() -> None:
    """Release the pipelines run_pipeline made (conftest.py calls it after each test)."""
    while _MADE:
        _MADE.pop().release()


def run_pipeline(ctx, plan, p0):
    from viewer.gpu.pipeline import GpuPipeline

    pipe = GpuPipeline(ctx, plan)
    _MADE.append(pipe)
    pipe.set_control_positions(p0)
    pipe.evaluate()
    frame = pipe.read_frame()
    return pipe, frame


# --------------------------------------------------------------------------- real plans

# Shapes whose normals are undefined, so float32 and float64 legitimately disagree on them.
ILL_POSED_NORMALS = {
    "catmark_val2_back2back": "two sheets back to back: area vectors cancel and tangent rows sum to "
                              "round-off, so N_S / N_L are normalized round-off",
}


def load_real(name):
    from viewer.mesh.obj import read_obj

    return read_obj(SHAPES / f"{name}.obj")


def real_plan(name, **opts):
    from viewer.options import Options
    from viewer.shading.build import build_plan

    mesh = load_real(name)
    return mesh, build_plan(mesh, Options.create(**opts))


def normal_sensitivity(plan, p0, ref, size, trials=2, seed=0):
    """Per slot, how far the reference N_L and N_S move when P0 moves by float32 round-off.

    Where a normal is ill-conditioned (nearly parallel limit tangents, sliver faces near poles) the
    float32 GPU result may differ by more than NORMAL_TOL; the tests allow 30 times this change.
    """
    rng = np.random.default_rng(seed)
    sens_l = np.zeros(plan.num_slots)
    sens_s = np.zeros(plan.num_slots)
    for _ in range(trials):
        q = evaluate(plan, p0 + rng.uniform(-1, 1, p0.shape) * 2.0 ** -23 * size)
        sens_l = np.maximum(sens_l, np.abs(q.limit_normals - ref.limit_normals).max(1))
        sens_s = np.maximum(sens_s, np.abs(q.subdivided_normals - ref.subdivided_normals).max(1))
    return sens_l, sens_s


def check_real(ctx, name, mesh, plan):
    p0 = mesh.positions
    size = model_size(p0)
    _, frame = run_pipeline(ctx, plan, p0)
    ref = evaluate(plan, p0)
    if name in ILL_POSED_NORMALS:
        frame.limit_normals, frame.subdivided_normals = ref.limit_normals, ref.subdivided_normals
        assert_frames_close(frame, ref, size)
        return
    sens_l, sens_s = normal_sensitivity(plan, p0, ref, size)
    for got, want, sens, what in ((frame.limit_normals, ref.limit_normals, sens_l, "N_L"),
                                  (frame.subdivided_normals, ref.subdivided_normals, sens_s, "N_S")):
        err = np.abs(got - want).max(1)
        bad = np.flatnonzero(err > NORMAL_TOL + 30 * sens)
        assert not bad.size, f"{what} off at slots {bad[:10]}: {err[bad[:10]]}"
        assert (np.abs(np.linalg.norm(got, axis=1) - 1) < 1e-5)[np.linalg.norm(want, axis=1) > 0.5].all()
    frame.limit_normals, frame.subdivided_normals = ref.limit_normals, ref.subdivided_normals
    assert_frames_close(frame, ref, size)


# --------------------------------------------------------------------------- kernels

def run_limit_normals_kernel(ctx, t1, t2, cc) -> np.ndarray:
    """shaders/limit_normals.comp on (n, 3) tangents and corner sums: (n, 3) N_L read back."""
    n = len(t1)
    prog = programs.compute_program(ctx, "limit_normals.comp")
    made = [float_buffer(ctx, values) for values in (t1, t2, cc)] + [make_buffer(ctx, nbytes=12 * n)]
    try:
        for name, buffer in zip(("INPUT_BINDING", "INPUT2_BINDING", "INPUT3_BINDING", "OUTPUT_BINDING"), made):
            buffer.bind_to_storage_buffer(BINDINGS[name])
        programs.run(ctx, prog, n, "limit normals")
        return read_floats(made[-1], n, 3)
    finally:
        for buffer in made:
            buffer.release()
