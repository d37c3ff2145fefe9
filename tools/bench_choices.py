"""semisharp's measured choices (dev tool, beside `semisharp bench`): usage  python tools/bench_choices.py MESH.obj LEVEL

Measured choices: per-level vs composed, fused limit kernel, N_S skipped where b = 0,
float16 vs float32 weights, work-group sizes.  One process, alternating, medians of 15."""
import sys, time, statistics
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[1]))
import numpy as np
from viewer.mesh.obj import read_obj
from viewer.options import Options
from viewer.shading.build import build_plan
from viewer.shading.evaluate import evaluate
from viewer.subdiv.tables import Table
from viewer.gpu.context import shared_headless_context
from viewer.gpu.pipeline import GpuPipeline
from viewer.gpu.tables import GpuTable, make_buffer
from viewer.gpu import programs as P
path, L = sys.argv[1], int(sys.argv[2])
mesh = read_obj(path); opts = Options.create(level=L)
plan = build_plan(mesh, opts)
ctx = shared_headless_context()
def med(f, n=15):
    f(); ctx.finish(); ts = []
    for _ in range(n):
        t = time.perf_counter(); f(); ctx.finish(); ts.append((time.perf_counter() - t) * 1e3)
    return statistics.median(ts), min(ts), max(ts)
fmt = lambda r: f"{r[0]:.2f} ({r[1]:.2f}-{r[2]:.2f})"
pipe = GpuPipeline(ctx, plan); pipe.set_control_positions(mesh.positions); pipe.evaluate(); ctx.finish()
print(f"== {path.split('/')[-1]} L{L}: {plan.limit_position.num_rows} vertices, {plan.num_slots} slots")
print("frame all tables", fmt(med(pipe.evaluate)), " positions", fmt(med(pipe.evaluate_positions)))

# 1. per-level vs composed positions
c = plan.vertex_tables[0]
for t in plan.vertex_tables[1:]: c = t.compose(c)
src = pipe.level_positions[0]
gc = GpuTable(ctx, c); dst = make_buffer(ctx, nbytes=12 * c.num_rows)
print(f"positions per level: {sum(t.nnz for t in plan.vertex_tables):,} entries {fmt(med(pipe.evaluate_positions))};"
      f" composed 0->L: {c.nnz:,} entries {fmt(med(lambda: gc.apply(src, dst)))}")

# 2. fused limit: limit position + tangents as one table with three weights (limit_stencil.comp)
#    against the three tables apart (stencil.comp three times)
gp, g1, g2 = GpuTable(ctx, plan.limit_position), GpuTable(ctx, plan.tangent1), GpuTable(ctx, plan.tangent2)
o = [make_buffer(ctx, nbytes=12 * plan.num_slots) for _ in range(3)]
def separate():
    gp.apply(pipe.positions, o[0]); g1.apply(pipe.positions, o[1]); g2.apply(pipe.positions, o[2])
def fused():
    pipe.limit_fused.apply(pipe.positions, o); pipe.tangent1.apply(pipe.positions, o[1]); pipe.tangent2.apply(pipe.positions, o[2])
print(f"limit position + tangents: three tables ({plan.limit_position.nnz + plan.tangent1.nnz + plan.tangent2.nnz:,} entries) "
      f"{fmt(med(separate))}; fused ({plan.limit_fused.nnz:,} entries x 3 weights) {fmt(med(fused))}")
# 3. N_S skipped where the limit blend weight b is 0
frame = evaluate(plan, mesh.positions)
b = frame.blend_weights
V = plan.limit_position.num_rows
# slot -> vertex: regular slots v, sector slots via corner_slot / faces
sv = np.empty(plan.num_slots, np.int64); sv[plan.corner_slot] = plan.faces.indices; sv[:V] = np.arange(V)
need = b[sv] > 0
print(f"N_S needed (b > 0) at {int(need.sum()):,} of {plan.num_slots:,} slots: {100 * (1 - need.mean()):.1f}% skipped")
tabs = [plan.slot_init] + list(plan.normal_tables) + [plan.normal_limit]
needs = [None] * len(tabs); needs[-1] = need
for i in range(len(tabs) - 1, 0, -1):
    t = tabs[i]; rr = np.flatnonzero(needs[i]); s = np.diff(t.offsets)[rr]
    ent = np.repeat(t.offsets[:-1][rr], s) + (np.arange(s.sum()) - np.repeat(np.cumsum(s) - s, s))
    nd = np.zeros(t.num_inputs, bool); nd[t.indices[ent]] = True; needs[i - 1] = nd
def compact(t, nd):
    rr = np.flatnonzero(nd); s = np.diff(t.offsets)[rr]
    ent = np.repeat(t.offsets[:-1][rr], s) + (np.arange(s.sum()) - np.repeat(np.cumsum(s) - s, s))
    return Table(np.concatenate([[0], np.cumsum(s)]), t.indices[ent], t.weights[ent], t.num_inputs), rr
ctabs = [compact(t, nd) for t, nd in zip(tabs, needs)]
print("   entries of the N_S tables:", f"{sum(t.nnz for t in tabs):,} -> {sum(c.nnz for c, _ in ctabs):,};",
      "rows per table:", [f"{int(nd.sum())}/{t.num_rows}" for t, nd in zip(tabs, needs)])
g_full = [GpuTable(ctx, t) for t in tabs]; g_cmp = [GpuTable(ctx, c, rows=r) for c, r in ctabs]
bufs = [pipe._area] + list(pipe._slots) + [pipe.subdivided_normals]
def ns(gs):
    for k, g in enumerate(gs):
        if g.num_rows: g.apply(bufs[k], bufs[k + 1], normalize_output=(k == 0 or k == len(gs) - 1))
print(f"   N_S tables on llvmpipe: all rows {fmt(med(lambda: ns(g_full)))}; only where b > 0 {fmt(med(lambda: ns(g_cmp)))}")

# 4. float16 vs float32 weights (positions, last level table)
t = plan.vertex_tables[-1]
g32 = pipe.vertex_tables[-1]
def run_table(prog, wbuf):
    g32.offsets.bind_to_storage_buffer(0); g32.indices.bind_to_storage_buffer(1); wbuf.bind_to_storage_buffer(2)
    pipe.level_positions[-2].bind_to_storage_buffer(3); pipe.level_positions[-1].bind_to_storage_buffer(4)
    prog["count"] = t.num_rows; gx, gy = P.dispatch_size(t.num_rows); prog.run(gx, gy, 1)
src, _ = P.preprocess("stencil.comp", {"LOCAL_SIZE": P.LOCAL_SIZE, "COMPONENTS": 3})
p32 = ctx.compute_shader(src)
src_h = src.replace("readonly buffer TableWeights { float weights[]; };", "readonly buffer TableWeights { uint weights_h[]; };\nfloat wt(int k) { vec2 h = unpackHalf2x16(weights_h[k >> 1]); return (k & 1) == 0 ? h.x : h.y; }")
src_h = src_h.replace("weights[k] * LOAD3(src, indices[k])", "wt(k) * LOAD3(src, indices[k])")
p16 = ctx.compute_shader(src_h)
w16 = np.asarray(t.weights, np.float16)
if w16.size % 2: w16 = np.concatenate([w16, np.zeros(1, np.float16)])
b16 = make_buffer(ctx, w16.view(np.uint32))
print(f"last vertex table ({t.nnz:,} entries): float32 weights {fmt(med(lambda: run_table(p32, g32.weights)))}; float16 {fmt(med(lambda: run_table(p16, b16)))}"
      f"; float16 weight error up to {float(np.abs(w16[:t.nnz].astype(np.float64) - t.weights).max()):.1e}")

# 5. work-group sizes (the whole frame)
for local in (32, 64, 128, 256):
    P.LOCAL_SIZE = local; P._cache.clear()
    q = GpuPipeline(ctx, plan); q.set_control_positions(mesh.positions)
    print(f"work-group size {local}: frame {fmt(med(q.evaluate))}")
    q.release()
P.LOCAL_SIZE = 64; P._cache.clear()
