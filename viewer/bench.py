"""`semisharp bench`: how long the tables take to build and to apply, beside OpenSubdiv.

Cases (``bench_cases``): Suzanne at levels 1-4, OpenSubdiv's catmark_car at levels 3 and 4 and
catmark_pole360 (one vertex of valence 360) at level 3, synthetic cube-spheres (``cube_sphere``:
six n x n grids of quads on a sphere, eight valence-3 vertices, a semi-sharp and an infinitely
sharp loop) of growing size at level 2 (the largest ~50k control quads), a Loop case (the smallest
cube-sphere with its quads cut into triangles, ``cube_sphere_triangles``, at level 3; OpenSubdiv's
tool then refines with Loop's scheme too), the paper's Fandisk4 and RockerArm at level 3, the
Utah teapot of a USD scene (its base mesh, quads and triangles) at level 2, and the bundled
default model at level 3.

Where the meshes come from: catmark_car and catmark_pole360 ship with the package
(``assets/bench/``, ``viewer.resources.bench_model_path``), the cube-spheres are generated, the
default model is the bundled one; Suzanne, Fandisk4, RockerArm and the teapot are read from the
data folder beside the repository (``../shared/data``, ``SHARED_DATA``) where it is present, and
left out (and said so) where it is not.  A file that is not an OBJ with ``t`` tags (a USD file, an
OBJ in the fs/as format) is measured as an OBJ with ``t`` tags written from it, as the synthetic
meshes are, since the memory probe and OpenSubdiv's tool read that format.

Per case (the JSON's fields, in this order):

    model, level, scheme, control_faces, vertices     file stem, L, "catmark" or "loop",
                                                      control faces, level-L vertices
    refine_build_ms      the position tables alone (build_hierarchy, from the faces)
    build_ms             every table of the plan (build_plan, from the faces)
    table_entries        entries of every table of the plan
    table_bytes          their size as the GPU holds them (int32 offsets and indices, float32 weights)
    apply_cpu_ms         numpy, every table (viewer.shading.evaluate)
    apply_gpu_ms         one frame's compute, every table (GpuPipeline.evaluate + glFinish)
    apply_gpu_positions_ms   the position tables alone on the GPU
    frame_ms             control positions uploaded, compute, surface drawn at 1280x720, glFinish
    edit_ms              one edge's sharpness changed -> plan (PlanBuilder: topology kept, the rows
                         near the edge rebuilt, viewer.shading.local) -> Renderer.set_plan -> next
                         frame drawn -> glFinish (the printed table adds its parts: tables, upload,
                         and whether the tables were rebuilt locally; and the same edit as a
                         full rebuild into a new renderer)
    peak_rss_mb          peak resident memory of a process that reads the mesh and builds the plan
    table_bytes_per_vertex, gpu_bytes_per_vertex, rss_bytes_per_vertex   per level-L vertex:
                         table_bytes, the GPU pipeline's buffers (GpuPipeline.gpu_bytes: tables in
                         their parts, arrays, face lists; null without a GPU), peak_rss_mb
    osd_build_ms, osd_eval_ms   (--against-opensubdiv) OpenSubdiv 3.5's Far refiner +
                         StencilTableFactory, and Osd::CpuEvaluator::EvalStencils on float positions,
                         for the same mesh and level (tools/osd_reference/osd_timing.cpp), run
                         right after ours under this process's heap settings (viewer.memory), the
                         last level holding only what interpolation needs
    osd_gl_eval_ms       (--against-opensubdiv) OpenSubdiv's GPU evaluator on the same driver as
                         ours: Osd::GLComputeEvaluator::EvalStencils over an Osd::GLStencilTableSSBO
                         of that stencil table (positions only), in a headless EGL context, glFinish
                         around each run; null where the tool could not make the context or was
                         built without libosdGPU (the row's "osd" says why).  Compare it with
                         apply_gpu_ms (every table) and apply_gpu_positions_ms (positions only)
    osd_build_as_users_ms   (--against-opensubdiv) OpenSubdiv's build as its users get it: glibc's
                         default heap (the tool run without this process's heap settings), -O2, one
                         thread, fullTopologyInLastLevel (the last level's full topology, which our
                         tables build too): osd_timing --full-topology
    apply_gpu_min_ms, osd_gl_eval_min_ms   (--against-opensubdiv) the fastest run of ours (every
                         table) and of OpenSubdiv's GL evaluator over GPU_ROUNDS rounds taken in
                         turn (OpenSubdiv's tool, `osd_timing --gl-only`, then REPEAT runs of ours, and
                         again), after the medians above, and of the runs those medians are of: on a machine whose speed changes from one
                         second to the next (this one's llvmpipe runs fall into groups about 2x apart)
                         the medians of two measurements made at different moments can differ by that
                         much; the fastest of runs made in turn is what each side does undisturbed

Times are medians of REPEAT runs (``--quick``: QUICK_REPEAT) after one warm-up run, fewer (at least
3) where the runs of one measure pass MEASURE_BUDGET_S; OpenSubdiv's, from its tool, are medians
after a warm-up of max(REPEAT, 3) builds (fewer where they pass about 3 s) and max(REPEAT, 15)
evaluations, on the CPU and on the GL compute evaluator each (fewer past about 2 s); its build as
users get it is a second run of the tool (builds only).  The counts (vertices, entries, bytes) are exact, peak_rss_mb
is one process.  The printed table gives the min-max spread.
"""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .memory import heap_environment, keep_heap
from .mesh.io import read_mesh
from .mesh.mesh import Mesh
from .mesh.obj import read_obj, write_obj
from .options import Options
from .resources import bench_model_path, default_model_path

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"     # optional: its cases are left out where it is absent
OSD_TOOL_DIR = REPO / "tools" / "osd_reference"
OSD_INSTALL = "apt-get update && apt-get install -y libosd-dev g++"

FIELDS = ("model", "level", "scheme", "control_faces", "vertices", "refine_build_ms", "build_ms",
          "table_entries", "table_bytes", "apply_cpu_ms", "apply_gpu_ms", "apply_gpu_positions_ms", "frame_ms",
          "edit_ms", "peak_rss_mb", "table_bytes_per_vertex", "gpu_bytes_per_vertex", "rss_bytes_per_vertex")
OSD_FIELDS = ("osd_build_ms", "osd_eval_ms", "osd_gl_eval_ms", "osd_build_as_users_ms", "apply_gpu_min_ms",
              "osd_gl_eval_min_ms")
GPU_ROUNDS = 3                       # (--against-opensubdiv) rounds of ours and OpenSubdiv's GL evaluation in turn
FRAME_SIZE = (1280, 720)
SYNTHETIC_SIZES = (24, 46, 92)       # cube-sphere grids: 3,456, 12,696 and 50,784 control quads
LOOP_SIZE = 24                       # the Loop case: that grid's quads cut in two, 6,912 triangles
REPEAT = 5
QUICK_REPEAT = 1
MEASURE_BUDGET_S = 6.0               # fewer repeats (at least 3) where one measurement takes long


# ------------------------------------------------------------------------------------ meshes

def cube_sphere(n: int) -> Mesh:
    """Six n x n grids (n even) of quads on the unit sphere (6 n^2 quads; the cube's eight corners have
    valence 3), with a semi-sharp loop (sharpness 2) around the equator and an infinitely sharp one
    through the poles, which cross in four sharp vertices of four sectors."""
    g = np.linspace(-1.0, 1.0, n + 1)
    u, v = np.meshgrid(g, g, indexing="ij")
    one = np.ones_like(u)
    sides = [(one, u, v), (-one, v, u), (u, one, v), (v, -one, u), (u, v, one), (v, u, -one)]
    pts = np.concatenate([np.stack(s, axis=-1).reshape(-1, 3) for s in sides])
    key = np.round(pts * n).astype(np.int64)
    uniq, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.ravel()
    positions = uniq / n
    positions = positions / np.linalg.norm(positions, axis=1, keepdims=True)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    quads = []
    for s in range(6):
        base = s * (n + 1) ** 2
        at = lambda a, b: base + a * (n + 1) + b
        quads.append(np.stack([at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)], axis=-1).reshape(-1, 4))
    faces = inv[np.concatenate(quads)]
    # orient every face outwards (the six grids do not share one orientation)
    centre = positions[faces].mean(axis=1)
    a, b, c = positions[faces[:, 0]], positions[faces[:, 1]], positions[faces[:, 2]]
    flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), centre) < 0
    faces[flip] = faces[flip][:, ::-1]
    edges = np.sort(np.stack([faces, np.roll(faces, -1, axis=1)], axis=-1).reshape(-1, 2), axis=1)
    edges = np.unique(edges, axis=0)
    p0, p1 = positions[edges[:, 0]], positions[edges[:, 1]]
    equator = (np.abs(p0[:, 2]) < 1e-9) & (np.abs(p1[:, 2]) < 1e-9)      # n even: a grid line at z = 0
    meridian = (np.abs(p0[:, 0]) < 1e-9) & (np.abs(p1[:, 0]) < 1e-9)
    sharp = equator | meridian
    ce = edges[sharp]
    cs = np.where(equator[sharp], 2.0, 10.0).astype(np.float32)
    return Mesh(positions, np.arange(0, 4 * len(faces) + 1, 4, dtype=np.int64), faces.ravel().astype(np.int64),
                ce.astype(np.int64), cs, source=f"<cube_sphere {n}>")


def cube_sphere_triangles(n: int) -> Mesh:
    """cube_sphere(n) with every quad cut into two triangles along its diagonal from its first corner
    (12 n^2 triangles, the same creases): a Loop mesh."""
    mesh = cube_sphere(n)
    q = mesh.face_indices.reshape(-1, 4)
    tris = np.stack([q[:, [0, 1, 2]], q[:, [0, 2, 3]]], axis=1).reshape(-1)
    return dataclasses.replace(mesh, face_offsets=np.arange(0, tris.shape[0] + 1, 3, dtype=np.int64),
                               face_indices=tris, source=f"<cube_sphere triangles {n}>")


@dataclasses.dataclass(frozen=True)
class Case:
    model: str
    level: int
    path: Path | None = None          # a mesh file, or
    synthetic: int = 0                # a cube_sphere(n) (Loop: cube_sphere_triangles(n)), written to a
                                      # temporary OBJ for OpenSubdiv
    scheme: str = "catmark"
    rewrite: bool = False             # the file is not an OBJ with t tags (USD, fs/as): measured as the
                                      # OBJ with t tags written from it, like a synthetic mesh
    prim: str | None = None           # a USD file's mesh

    def mesh(self) -> Mesh:
        """The synthetic mesh."""
        return cube_sphere_triangles(self.synthetic) if self.scheme == "loop" else cube_sphere(self.synthetic)

    def key(self) -> tuple:
        """Cases of one key measure the same mesh (read once)."""
        return (self.path, self.prim, self.synthetic, self.scheme)

    def load(self, tmp: Path) -> tuple[Mesh, Path]:
        """The case's mesh and the OBJ file with t tags it is read from (in ``tmp`` where it is
        written: a synthetic or rewritten mesh), which peak_rss_mb and OpenSubdiv's tool read."""
        if not (self.synthetic or self.rewrite):
            return read_obj(str(self.path)), self.path
        source = self.mesh() if self.synthetic else read_mesh(self.path, prim=self.prim, notify=lambda note: None)
        path = Path(tmp) / f"{self.model}.obj"
        write_obj(source, path)
        return read_obj(str(path)), path


def bench_cases(quick: bool = False) -> list[Case]:
    """The cases measured (``quick``: the bundled model alone); those of SHARED_DATA are listed
    whether it is present or not (run_bench leaves out a missing file, and says so)."""
    default = Case(default_model_path().stem, 3, default_model_path())
    if quick:
        return [default]
    cases = [Case("suzanne", l, SHARED_DATA / "models" / "suzanne.obj") for l in (1, 2, 3, 4)]
    cases += [Case("catmark_car", l, bench_model_path("catmark_car.obj")) for l in (3, 4)]
    cases.append(Case("catmark_pole360", 3, bench_model_path("catmark_pole360.obj")))
    cases += [Case(f"cube_sphere_{6 * n * n}", 2, synthetic=n) for n in SYNTHETIC_SIZES]
    cases.append(Case(f"loop_cube_sphere_{12 * LOOP_SIZE ** 2}", 3, synthetic=LOOP_SIZE, scheme="loop"))
    cases += [Case(name, 3, SHARED_DATA / "paper-models" / f"{name}.obj", rewrite=True)
              for name in ("Fandisk4", "RockerArm")]
    cases.append(Case("teapot", 2, SHARED_DATA / "usd-scenes" / "teapot.usda", rewrite=True, prim="/teapot_Base"))
    cases.append(default)
    return cases


# ------------------------------------------------------------------------------------ timing

def timed(fn, repeat: int, setup=None) -> list[float]:
    """Milliseconds of ``repeat`` runs of fn() after one warm-up run (at least 3 where repeat >= 3,
    fewer than ``repeat`` when the runs exceed MEASURE_BUDGET_S); ``setup()`` runs untimed before each."""
    if setup:
        setup()
    fn()
    out = []
    start = time.perf_counter()
    for k in range(repeat):
        if setup:
            setup()
        t0 = time.perf_counter()
        fn()
        out.append((time.perf_counter() - t0) * 1e3)
        if k >= 2 and time.perf_counter() - start > MEASURE_BUDGET_S:
            break
    return out


def edited_copy(mesh: Mesh, sharpness: float, crease: int = 0) -> Mesh:
    """The mesh with the sharpness of one edge (its crease number ``crease``, else its first edge) set
    to ``sharpness``."""
    if len(mesh.crease_edges):
        values = np.asarray(mesh.crease_sharpness, np.float32).copy()
        values[crease] = sharpness
        return dataclasses.replace(mesh, crease_sharpness=values)
    f = mesh.face_indices
    edge = np.sort(np.array([[f[0], f[1]]], np.int64), axis=1)
    return dataclasses.replace(mesh, crease_edges=edge, crease_sharpness=np.array([sharpness], np.float32))


def plan_tables(plan) -> list:
    """The plan's tables as counted in table_entries and table_bytes (the fused limit table, which
    holds the limit-position and tangent rows again, left out)."""
    from .shading.plan import TABLE_FIELDS, named_tables
    return [t for _, t in named_tables(plan, tuple(f for f in TABLE_FIELDS if f != "limit_fused"))]


def peak_rss_mb(path: Path, level: int, scheme: str = "catmark") -> float:
    """Peak RSS (MiB) of a fresh process that reads the mesh and builds the plan."""
    # VmHWM, not ru_maxrss: on Linux a child's ru_maxrss starts from its parent's peak (fork)
    code = ("from viewer.mesh.obj import read_obj\nfrom viewer.options import Options\n"
            "from viewer.shading.build import build_plan\n"
            f"build_plan(read_obj({str(path)!r}), Options.create(level={int(level)}, scheme={scheme!r}))\n"
            "import os, resource\n"
            "hwm = [l.split()[1] for l in open('/proc/self/status') if l.startswith('VmHWM')] "
            "if os.path.exists('/proc/self/status') else []\n"
            "print(hwm[0] if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n")
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
    if out.returncode != 0:
        raise RuntimeError(f"peak_rss_mb: {out.stderr.strip().splitlines()[-1:]}")
    return int(out.stdout.split()[-1]) / 1024.0   # kB


def bench_case(case: Case, mesh: Mesh, path: Path, repeat: int, spread: dict, osd_tool: Path | None) -> dict:
    from .shading.build import build_plan, refine_options
    from .shading.evaluate import evaluate
    from .subdiv.hierarchy import build_hierarchy

    L = case.level
    opts = Options.create(level=L, scheme=case.scheme)
    ropts = refine_options(opts.resolve_for(mesh))
    row: dict = {"model": case.model, "level": L, "scheme": case.scheme, "control_faces": mesh.num_faces}
    h = build_hierarchy(mesh, ropts, L)
    row["vertices"] = h.final.num_vertices
    del h

    def put(name, times):
        row[name] = statistics.median(times)
        spread[name] = (min(times), max(times))

    put("refine_build_ms", timed(lambda: build_hierarchy(mesh, ropts, L), repeat))
    put("build_ms", timed(lambda: build_plan(mesh, opts), repeat))
    plan = build_plan(mesh, opts)
    tables = plan_tables(plan)
    row["table_entries"] = int(sum(t.nnz for t in tables))
    row["table_bytes"] = int(sum(8 * t.nnz + 4 * (t.num_rows + 1) for t in tables))
    put("apply_cpu_ms", timed(lambda: evaluate(plan, mesh.positions), repeat))
    row.update({k: None for k in ("apply_gpu_ms", "apply_gpu_positions_ms", "frame_ms", "edit_ms")})
    osd_gl = None
    if osd_tool is not None:
        osd_gl = lambda: run_osd_gl(osd_tool, path, L, ropts.crease_method, repeat, case.scheme)
    _bench_gpu(row, put, mesh, plan, opts, repeat, osd_gl)
    gpu_bytes = row.pop("gpu_bytes", None)
    row["peak_rss_mb"] = peak_rss_mb(path, L, case.scheme)
    n = max(row["vertices"], 1)
    row["table_bytes_per_vertex"] = row["table_bytes"] / n
    row["gpu_bytes_per_vertex"] = None if gpu_bytes is None else gpu_bytes / n
    row["rss_bytes_per_vertex"] = row["peak_rss_mb"] * 2**20 / n
    if osd_tool is not None:
        row.update(run_osd(osd_tool, path, L, ropts.crease_method, repeat, case.scheme))
        # (OpenSubdiv's fastest GL run: of the rounds and of its full run)
        full = row["osd"].get("gl_eval_min_ms") if isinstance(row.get("osd"), dict) else None
        if row.get("osd_gl_eval_min_ms") is not None and full is not None:
            row["osd_gl_eval_min_ms"] = min(row["osd_gl_eval_min_ms"], full)
    return row


def _bench_gpu(row, put, mesh, plan, opts, repeat, osd_gl=None) -> None:
    """The GPU fields of a case; ``osd_gl`` (--against-opensubdiv): a function giving OpenSubdiv's
    fastest GL evaluation now (or None), for the rounds taken in turn with ours (GPU_ROUNDS)."""
    from .shading.build import PlanBuilder, build_plan
    try:
        from .gpu.context import shared_headless_context
        ctx = shared_headless_context()
    except Exception as err:   # no OpenGL 4.3: the GPU fields stay null, the table says why
        row["gpu"] = f"unavailable: {str(err).splitlines()[0]}"
        return
    from .gpu.camera import framing_camera
    from .gpu.render import Renderer

    made = []
    try:
        renderer = Renderer(ctx, plan, opts)
        made.append(renderer)
        pipe = renderer.pipeline
        renderer.update(mesh.positions)
        ctx.finish()
        row["gpu_bytes"] = pipe.gpu_bytes()

        def compute():
            pipe.evaluate()
            ctx.finish()

        def positions():
            pipe.evaluate_positions()
            ctx.finish()

        every = timed(compute, repeat)
        put("apply_gpu_ms", every)
        put("apply_gpu_positions_ms", timed(positions, repeat))
        if osd_gl is not None:
            ours, theirs = [min(every)], []
            for _ in range(GPU_ROUNDS):
                t = osd_gl()
                if t is None:
                    break
                theirs.append(t)
                ours.append(min(timed(compute, repeat)))
            row["apply_gpu_min_ms"] = min(ours) if theirs else None
            row["osd_gl_eval_min_ms"] = min(theirs) if theirs else None
        color = ctx.renderbuffer(FRAME_SIZE, 4)
        depth = ctx.depth_renderbuffer(FRAME_SIZE)
        fbo = ctx.framebuffer([color], depth)
        made += [fbo, color, depth]
        camera = framing_camera(renderer.framing_points(), 30.0, 20.0, FRAME_SIZE[0] / FRAME_SIZE[1])

        def draw():
            fbo.use()
            fbo.clear(0.9, 0.9, 0.9, 1.0, depth=1.0)
            renderer.draw(fbo, camera)

        def frame():
            renderer.update(mesh.positions)
            draw()
            ctx.finish()

        put("frame_ms", timed(frame, repeat))
        builder = PlanBuilder(mesh)
        edits = [edited_copy(mesh, s) for s in (2.0, 3.0)]
        renderer.set_plan(builder.build(edits[1], opts))
        state = {"k": 1}
        parts = {"tables": [], "upload": []}

        def edit():
            state["k"] ^= 1
            t0 = time.perf_counter()
            plan = builder.build(edits[state["k"]], opts)
            t1 = time.perf_counter()
            renderer.set_plan(plan)
            parts["tables"].append((t1 - t0) * 1e3)
            parts["upload"].append((time.perf_counter() - t1) * 1e3)
            draw()
            ctx.finish()

        put("edit_ms", timed(edit, repeat))
        # printed beside edit_ms (not JSON fields): its tables and their upload, and how they were made
        put("edit_tables_ms", parts["tables"][1:])
        put("edit_upload_ms", parts["upload"][1:])
        row["edit_built"] = builder.last_build

        def rebuild():       # the same edit without reuse: a new plan, pipeline and renderer
            state["k"] ^= 1
            with Renderer(ctx, build_plan(edits[state["k"]], opts), opts) as fresh:
                fresh.update(mesh.positions)
                fbo.use()
                fbo.clear(0.9, 0.9, 0.9, 1.0, depth=1.0)
                fresh.draw(fbo, camera)
                ctx.finish()

        put("edit_rebuild_ms", timed(rebuild, repeat))   # printed beside edit_ms, not a JSON field
        row["gpu"] = ctx.info.get("GL_RENDERER", "?")
    finally:
        ctx.detect_framebuffer(0).use()
        for obj in made:
            obj.release()


# ------------------------------------------------------------------------------------ OpenSubdiv

def osd_missing() -> str | None:
    """What is missing to build the OpenSubdiv timing tool, or None."""
    missing = []
    if shutil.which("g++") is None:
        missing.append("g++")
    if not Path("/usr/include/opensubdiv/far/stencilTableFactory.h").exists():
        missing.append("libosd-dev")
    if not (OSD_TOOL_DIR / "osd_timing.cpp").exists():
        return "tools/osd_reference/osd_timing.cpp is not in this copy of semisharp (run bench from the repository)"
    if missing:
        return f"bench --against-opensubdiv needs {' and '.join(missing)}: {OSD_INSTALL}"
    return None


def build_osd_tool() -> Path:
    out = OSD_TOOL_DIR / "build" / "osd_timing"
    src = OSD_TOOL_DIR / "osd_timing.cpp"
    script = OSD_TOOL_DIR / "build.sh"
    if not out.exists() or out.stat().st_mtime < max(src.stat().st_mtime, script.stat().st_mtime):
        subprocess.run(["sh", str(OSD_TOOL_DIR / "build.sh"), "--timing", str(out)], check=True,
                       stdout=subprocess.DEVNULL)
    return out


def _run_tool(args: list[str], env: dict) -> subprocess.CompletedProcess:
    """Run OpenSubdiv's timing tool (one place, which the tests replace)."""
    return subprocess.run(args, capture_output=True, text=True, timeout=900, env=env)


def run_osd_gl(tool: Path, path: Path, level: int, crease_method: str, repeat: int, scheme: str = "catmark"):
    """OpenSubdiv's fastest GL evaluation (ms) in one run of its tool (``--gl-only``: one build,
    max(repeat, 15) evaluations), under this process's heap settings; None where it gives none."""
    args = [str(tool), str(path), str(level), crease_method, "--repeat", str(max(repeat, 3)), "--gl-only"]
    out = _run_tool(args + (["--loop"] if scheme == "loop" else []), dict(os.environ, **heap_environment()))
    if out.returncode != 0:
        return None
    return json.loads(out.stdout).get("gl_eval_min_ms")


def run_osd(tool: Path, path: Path, level: int, crease_method: str, repeat: int, scheme: str = "catmark") -> dict:
    """OpenSubdiv's fields for one case: two runs of the tool, (1) under this process's heap
    settings, last level minimal, with the GL compute evaluator; (2) as OpenSubdiv's users get it:
    glibc's default heap, --full-topology, builds only."""
    loop = ["--loop"] if scheme == "loop" else []
    base = [str(tool), str(path), str(level), crease_method, "--repeat", str(max(repeat, 3))] + loop
    row = {k: None for k in OSD_FIELDS if not k.endswith("_min_ms")}     # (the rounds' are _bench_gpu's)
    out = _run_tool(base, dict(os.environ, **heap_environment()))
    if out.returncode != 0:
        row["osd"] = out.stderr.strip() or f"osd_timing exited with {out.returncode}"
        return row
    data = json.loads(out.stdout)
    row.update(osd_build_ms=data["build_ms"], osd_eval_ms=data["eval_ms"], osd_gl_eval_ms=data.get("gl_eval_ms"))
    if row["osd_gl_eval_ms"] is None:
        data.setdefault("gl_note", "the tool gave no gl_eval_ms")
    default_heap = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    users = _run_tool(base + ["--full-topology", "--no-gl"], default_heap)
    if users.returncode == 0:
        as_users = json.loads(users.stdout)
        row["osd_build_as_users_ms"] = as_users["build_ms"]
        data["as_users"] = as_users
    else:
        data["as_users"] = users.stderr.strip() or f"osd_timing exited with {users.returncode}"
    row["osd"] = data
    return row


# ------------------------------------------------------------------------------------ the report

COLUMNS = [("model", "model", "{}"), ("level", "L", "{}"), ("scheme", "scheme", "{}"), ("vertices", "V(L)", "{:,}"),
           ("refine_build_ms", "refine", "{:.1f}"), ("build_ms", "build", "{:.1f}"),
           ("apply_cpu_ms", "numpy", "{:.1f}"), ("apply_gpu_ms", "GPU all", "{:.2f}"),
           ("apply_gpu_positions_ms", "GPU pos", "{:.2f}"), ("frame_ms", "frame", "{:.1f}"),
           ("edit_ms", "edit", "{:.1f}"), ("edit_tables_ms", "of it tables", "{:.1f}"),
           ("edit_upload_ms", "upload", "{:.1f}"), ("edit_built", "built", "{}"),
           ("edit_rebuild_ms", "edit, full rebuild", "{:.1f}"),
           ("table_entries", "entries", "{:,}"),
           ("peak_rss_mb", "RSS MB", "{:.0f}"), ("table_bytes_per_vertex", "B/V tables", "{:.0f}"),
           ("gpu_bytes_per_vertex", "B/V GPU", "{:.0f}"), ("rss_bytes_per_vertex", "B/V RSS", "{:.0f}"),
           ("osd_build_ms", "OSD build", "{:.1f}"),
           ("osd_eval_ms", "OSD CPU eval", "{:.2f}"), ("osd_gl_eval_ms", "OSD GL eval", "{:.2f}"),
           ("osd_build_as_users_ms", "OSD build as users", "{:.1f}")]


def _cell(row, spread, key, fmt) -> str:
    value = row.get(key)
    if value is None:
        return "-"
    text = fmt.format(value)
    if key in spread:
        lo, hi = spread[key]
        text += f" ({fmt.format(lo)}-{fmt.format(hi)})" if hi > lo else ""
    return text


def format_table(rows, spreads, columns=COLUMNS) -> str:
    columns = [c for c in columns if any(r.get(c[0]) is not None for r in rows)]
    head = [c[1] for c in columns]
    body = [[_cell(r, s, key, fmt) for key, _, fmt in columns] for r, s in zip(rows, spreads)]
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(head)]
    line = lambda cells: "  ".join(c.rjust(w) for c, w in zip(cells, widths))
    return "\n".join([line(head)] + [line(b) for b in body])


def ratio_table(rows) -> str:
    """Ours / OpenSubdiv's per case (< 1: faster than OpenSubdiv).  Builds against OpenSubdiv's in
    this run (heap as ours, last level minimal) and as its users get it (default heap, full
    topology); the GPU against OpenSubdiv's GL compute evaluator (positions) on the same driver."""
    lines = ["ratios to OpenSubdiv:  build / OSD build   build / OSD as users   refine / OSD build   "
             "GPU all / OSD GL   GPU pos / OSD GL   GPU all / OSD GL, fastest in turn"]
    notes = set()
    for r in rows:
        if not r.get("osd_build_ms"):
            continue
        q = lambda a, b: f"{r[a] / r[b]:.2f}x" if r.get(a) is not None and r.get(b) else "-"
        lines.append(f"  {r['model']:>20} L{r['level']}   {q('build_ms', 'osd_build_ms'):>8}   "
                     f"{q('build_ms', 'osd_build_as_users_ms'):>8}   "
                     f"{q('refine_build_ms', 'osd_build_ms'):>8}   {q('apply_gpu_ms', 'osd_gl_eval_ms'):>8}   "
                     f"{q('apply_gpu_positions_ms', 'osd_gl_eval_ms'):>8}   "
                     f"{q('apply_gpu_min_ms', 'osd_gl_eval_min_ms'):>8}")
        osd = r.get("osd")
        if r.get("osd_gl_eval_ms") is None and isinstance(osd, dict) and osd.get("gl_note"):
            notes.add(osd["gl_note"])
    lines += [f"  OpenSubdiv's GL evaluator left out: {n}" for n in sorted(notes)]
    return "\n".join(lines)


def per_vertex_table(rows) -> str:
    """Build and apply time per 1,000 level-L vertices (linear cost: the columns stay level)."""
    lines = ["per 1,000 level-L vertices (ms):        build   refine    numpy   GPU all"]
    series = [r for r in rows if r["model"] == "suzanne"] + [r for r in rows if r["model"].startswith("cube_sphere")]
    for r in series:
        k = r["vertices"] / 1000.0
        g = f"{r['apply_gpu_ms'] / k:8.3f}" if r.get("apply_gpu_ms") is not None else "       -"
        lines.append(f"  {r['model']:>20} L{r['level']} ({r['vertices']:>7,})  {r['build_ms'] / k:7.3f}  "
                     f"{r['refine_build_ms'] / k:7.3f}  {r['apply_cpu_ms'] / k:7.3f}  {g}")
    return "\n".join(lines)


def machine_info() -> dict:
    import scipy

    info = {"system": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(), "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__}
    try:
        with open("/proc/cpuinfo") as f:
            names = [l.split(":", 1)[1].strip() for l in f if l.startswith("model name")]
        if names:
            info["cpu"] = names[0]
    except OSError:
        pass
    if hasattr(os, "getloadavg"):
        info["load_average"] = [round(x, 2) for x in os.getloadavg()]
    return info


def run_bench(json_path: str | None, quick: bool = False, against_opensubdiv: bool = False) -> int:
    """Print the table (and write it as JSON); ``quick``: the bundled model only, one run after the
    warm-up.  ``against_opensubdiv``: OpenSubdiv's timings beside ours, or exit status 2 with one
    line saying what to install."""
    tool = None
    if against_opensubdiv:
        missing = osd_missing()
        if missing:
            print(f"semisharp bench: {missing}", file=sys.stderr)
            return 2
        tool = build_osd_tool()
    repeat = QUICK_REPEAT if quick else REPEAT
    rows, spreads, skipped = [], [], []
    machine = machine_info()
    # the heap kept between builds and frames (a setting of the whole process, viewer.memory, which
    # the command line makes at start): set before the first case, so that every number of the run
    # is measured under the same heap settings; OpenSubdiv's timing runs under the same ones
    machine["heap_kept"] = keep_heap()
    with tempfile.TemporaryDirectory(prefix="semisharp-bench-") as tmp:
        meshes = {}
        for case in bench_cases(quick):
            if not case.synthetic and not case.path.exists():
                skipped.append(f"{case.model} L{case.level} ({case.path} not found)")
                continue
            if case.key() not in meshes:
                meshes[case.key()] = case.load(Path(tmp))
            mesh, path = meshes[case.key()]
            spread: dict = {}
            row = bench_case(case, mesh, path, repeat, spread, tool)
            rows.append(row)
            spreads.append(spread)
            print(f"  measured {case.model} L{case.level}", file=sys.stderr, flush=True)
    machine["gl_renderer"] = sorted({str(r.get("gpu")) for r in rows})
    if tool is not None:
        machine["opensubdiv"] = next((r["osd"]["opensubdiv"] for r in rows if isinstance(r.get("osd"), dict)), None)
        machine["opensubdiv_gl_renderer"] = next((r["osd"].get("gl_renderer") for r in rows
                                                  if isinstance(r.get("osd"), dict) and r["osd"].get("gl_renderer")), None)
    print(f"semisharp bench: times in ms, median of {repeat} after a warm-up (min-max); "
          f"{machine.get('cpu', machine['processor'])}, {machine['cpu_count']} cores; GPU: "
          f"{', '.join(machine['gl_renderer'])}")
    print(format_table(rows, spreads))
    if skipped:
        print("left out: " + "; ".join(skipped))
    if tool is not None:
        print(ratio_table(rows))
    if not quick:
        print(per_vertex_table(rows))
    if json_path:
        keys = FIELDS + (OSD_FIELDS if tool is not None else ())
        cases = [{k: r.get(k) for k in keys} for r in rows]
        Path(json_path).write_text(json.dumps({"machine": machine, "cases": cases}, indent=2) + "\n")
    return 0
