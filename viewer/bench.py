"""`semisharp bench`: the performance table.

For each model: the time to build the tables (refinement, limit stencils, every shading table), the
per-frame evaluation on numpy (all tables) and on the GPU (all tables; EGL), and the measured choice of
SPEC §3 between per-level tables and one composed table (level 0 -> L) for positions.

Models: the bundled default model, ../shared/data/models/suzanne.obj and the OpenSubdiv shape
catmark_car (tests/data) when they are present; all at level 3.  Times are the best of several runs.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from .mesh.obj import read_obj
from .options import Options
from .resources import default_model_path

LEVEL = 3
REPO = Path(__file__).resolve().parents[1]


def candidate_models() -> list[Path]:
    found = [default_model_path()]
    for p in (REPO.parent / "shared" / "data" / "models" / "suzanne.obj",
              REPO / "tests" / "data" / "opensubdiv-shapes" / "catmark_car.obj"):
        if p.exists():
            found.append(p)
    extra = os.environ.get("SEMISHARP_BENCH_MODELS")
    if extra:
        found += [Path(x) for x in extra.split(os.pathsep) if x]
    return found


def best_of(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best * 1e3


def bench_model(path: Path, repeat: int = 5) -> dict:
    from .shading.build import build_plan, refine_options
    from .shading.evaluate import evaluate
    from .subdiv.hierarchy import build_hierarchy
    from .subdiv.limit import build_limit

    mesh = read_obj(str(path))
    opts = Options.create(level=LEVEL)
    ropts = refine_options(opts.resolve_for(mesh))
    row: dict = {"model": path.name, "level": LEVEL}
    h = build_hierarchy(mesh, ropts, LEVEL)
    row["vertices"] = h.final.num_vertices
    row["faces"] = h.final.num_faces
    row["refine_ms"] = best_of(lambda: build_hierarchy(mesh, ropts, LEVEL), repeat)
    finals = [build_hierarchy(mesh, ropts, LEVEL).final for _ in range(repeat)]   # fresh: no cached rings
    row["limit_ms"] = best_of(lambda: build_limit(finals.pop()), repeat)
    row["all_tables_ms"] = best_of(lambda: build_plan(mesh, opts), repeat)
    plan = build_plan(mesh, opts)
    row["numpy_frame_ms"] = best_of(lambda: evaluate(plan, mesh.positions), repeat)
    # per-level tables vs one composed table, positions only (numpy)
    composed = _compose(plan.vertex_tables)
    row["compose_ms"] = best_of(lambda: _compose(plan.vertex_tables), repeat)
    row["per_level_nnz"] = int(sum(t.nnz for t in plan.vertex_tables))
    row["composed_nnz"] = composed.nnz

    def per_level():
        x = mesh.positions
        for t in plan.vertex_tables:
            x = t.apply(x)
        return x

    row["numpy_positions_per_level_ms"] = best_of(per_level, repeat)
    row["numpy_positions_composed_ms"] = best_of(lambda: composed.apply(mesh.positions), repeat)
    row.update(_bench_gpu(plan, mesh, composed, repeat))
    row.update(_bench_edit(mesh, opts, repeat))
    return row


def edited_copy(mesh, sharpness: float, crease: int = 0):
    """The mesh with the sharpness of one edge (its crease number ``crease``, else its first edge) set
    to ``sharpness``."""
    import dataclasses

    if len(mesh.crease_edges):
        values = np.asarray(mesh.crease_sharpness, np.float32).copy()
        values[crease] = sharpness
        return dataclasses.replace(mesh, crease_sharpness=values)
    f = mesh.face_indices
    edge = np.sort(np.array([[f[0], f[1]]], np.int64), axis=1)
    return dataclasses.replace(mesh, crease_edges=edge, crease_sharpness=np.array([sharpness], np.float32))


def _bench_edit(mesh, opts, repeat) -> dict:
    """One edge's sharpness edited: a full rebuild (new plan, pipeline and renderer) against a plan from
    the cached topology taken into the existing renderer (Renderer.set_plan); both evaluated, on the GPU."""
    from .shading.build import PlanBuilder, build_plan
    try:
        from .gpu.context import shared_headless_context
        from .gpu.render import Renderer
        ctx = shared_headless_context()
    except Exception:
        return {}
    edits = [edited_copy(mesh, s) for s in (2.0, 3.0)]
    builder = PlanBuilder(mesh)
    out = {}
    with Renderer(ctx, builder.build(mesh, opts), opts) as renderer:
        renderer.update(mesh.positions)

        def rebuild():
            with Renderer(ctx, build_plan(edits[0], opts), opts) as fresh:
                fresh.update(mesh.positions)
                ctx.finish()

        state = {"k": 0}

        def swap():
            state["k"] ^= 1
            renderer.set_plan(builder.build(edits[state["k"]], opts))
            ctx.finish()

        out["edit_rebuild_ms"] = best_of(rebuild, repeat)
        swap()
        out["edit_ms"] = best_of(swap, repeat)
        t0 = time.perf_counter()
        builder.build(edits[0], opts)
        out["edit_plan_ms"] = (time.perf_counter() - t0) * 1e3
    return out


def _compose(tables):
    c = tables[0]
    for t in tables[1:]:
        c = t.compose(c)
    return c


def _bench_gpu(plan, mesh, composed, repeat) -> dict:
    try:
        from .gpu.context import shared_headless_context
        from .gpu.pipeline import GpuPipeline
        from .gpu.tables import GpuTable
        ctx = shared_headless_context()
    except Exception as err:  # no GL 4.3: the table says why
        return {"gpu": f"unavailable: {str(err).splitlines()[0]}"}
    out = {"gpu": ctx.info.get("GL_RENDERER", "?")}
    made = []
    try:
        pipe = GpuPipeline(ctx, plan)
        made.append(pipe)

        def upload():
            pipe.set_control_positions(mesh.positions)
            ctx.finish()

        def frame():
            pipe.evaluate()
            ctx.finish()

        out["gpu_upload_positions_ms"] = best_of(upload, repeat)
        frame()
        out["gpu_frame_ms"] = best_of(frame, repeat)
        # per-level vs composed on the GPU, positions only
        src = ctx.buffer(np.asarray(mesh.positions, np.float32).tobytes())
        bufs = [ctx.buffer(reserve=max(t.num_rows, 1) * 12) for t in plan.vertex_tables]
        gts = [GpuTable(ctx, t) for t in plan.vertex_tables]
        gc = GpuTable(ctx, composed)
        dst = ctx.buffer(reserve=max(composed.num_rows, 1) * 12)
        made += [src, dst, gc] + bufs + gts

        def per_level():
            s = src
            for g, b in zip(gts, bufs):
                g.apply(s, b, 3)
                s = b
            ctx.finish()

        def comp():
            gc.apply(src, dst, 3)
            ctx.finish()

        per_level()
        comp()
        out["gpu_positions_per_level_ms"] = best_of(per_level, repeat)
        out["gpu_positions_composed_ms"] = best_of(comp, repeat)
    finally:
        for obj in made:
            obj.release()
    return out


COLUMNS = [("model", "model", "{}"), ("vertices", "V(L3)", "{}"), ("refine_ms", "refine", "{:.1f}"),
           ("limit_ms", "limit", "{:.1f}"), ("all_tables_ms", "all tables", "{:.1f}"),
           ("numpy_frame_ms", "numpy frame", "{:.1f}"), ("gpu_frame_ms", "GPU frame", "{:.1f}"),
           ("numpy_positions_per_level_ms", "np pos/level", "{:.2f}"),
           ("numpy_positions_composed_ms", "np pos composed", "{:.2f}"),
           ("gpu_positions_per_level_ms", "GPU pos/level", "{:.2f}"),
           ("gpu_positions_composed_ms", "GPU pos composed", "{:.2f}"),
           ("per_level_nnz", "nnz/level", "{}"), ("composed_nnz", "nnz composed", "{}"),
           ("edit_rebuild_ms", "edit: rebuild", "{:.1f}"), ("edit_ms", "edit: set_plan", "{:.1f}")]


def format_table(rows) -> str:
    head = [c[1] for c in COLUMNS]
    body = [[(c[2].format(r[c[0]]) if c[0] in r else "-") for c in COLUMNS] for r in rows]
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(head)]
    line = lambda cells: "  ".join(c.rjust(w) for c, w in zip(cells, widths))
    return "\n".join([line(head)] + [line(b) for b in body])


REPEAT = 5
QUICK_REPEAT = 1


def run_bench(json_path: str | None, quick: bool = False, against_opensubdiv: bool = False) -> int:
    """Print the table (and write it as JSON); ``quick``: the bundled model only, one run each."""
    from .errors import SemisharpError
    if against_opensubdiv:
        raise SemisharpError("bench --against-opensubdiv is not in this build yet")
    repeat = QUICK_REPEAT if quick else REPEAT
    models = candidate_models()[:1] if quick else candidate_models()
    rows = [bench_model(p, repeat) for p in models]
    print(f"semisharp bench: level {LEVEL}, times in ms (best of {repeat}), {platform.processor() or platform.machine()}")
    print(format_table(rows))
    gpu = {r.get("gpu") for r in rows}
    print("GPU:", ", ".join(sorted(str(g) for g in gpu)))
    if json_path:
        Path(json_path).write_text(json.dumps({"level": LEVEL, "rows": rows}, indent=2) + "\n")
    return 0
