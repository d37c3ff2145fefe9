"""What `semisharp view` does until the interactive window is part of the build: it builds the
tables of the model, reports what was built, and renders the model headlessly (EGL) to
out/view.png with the same pipeline the window will use."""

from __future__ import annotations

import time
from pathlib import Path

from ..options import Options


def preview(mesh_path: str, options: Options, out: str = "out/view.png") -> int:
    from ..mesh.obj import read_obj
    from ..shading.build import build_plan

    mesh = read_obj(mesh_path)
    t0 = time.perf_counter()
    plan = build_plan(mesh, options)
    build_ms = (time.perf_counter() - t0) * 1e3
    opts = options.resolve_for(mesh)
    print("semisharp view: the interactive window is not part of this build yet; rendering instead.")
    print(f"  model            {mesh_path}: {mesh.num_vertices} vertices, {mesh.num_faces} faces, "
          f"{len(mesh.crease_edges)} crease edges, {mesh.sharp_corner_count} corners")
    print(f"  level {plan.level}          {plan.limit_position.num_rows} vertices, {len(plan.faces.offsets) - 1} faces, "
          f"{plan.num_slots} normal slots, {int((plan.sectors > 0).sum())} sharp vertices")
    print(f"  options          {opts.crease_method}, boundary {opts.boundary}, shading level {plan.shading_level}, "
          f"weights {opts.weights} from level {plan.weights_level}, variant {opts.variant}, darts {opts.darts}")
    print(f"  tables built in  {build_ms:.1f} ms")
    from ..api import render_to_png  # writes the PNG atomically
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    render_to_png(mesh, options, out, size=(800, 600), view=(30.0, 20.0), cage=True, plan=plan)
    print(f"  rendered         {out} (800x600, {opts.mode}, {opts.normals} normals)")
    return 0
