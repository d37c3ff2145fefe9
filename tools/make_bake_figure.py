#!/usr/bin/env python3
"""Draw docs/bake.png and write docs/bake.json: what baking the shading buys.

    python3 tools/make_bake_figure.py [--out docs/bake.png] [--json docs/bake.json] [--size WxH]

For each model (Suzanne with its semi-sharp creases, the bundled assets/suzanne_creases.obj; the
paper authors' Fandisk4, ../shared/data/paper-models/Fandisk4.obj, creases of sharpness 4), three
pictures, as shading and as isophotes, each drawn the way an engine draws a mesh with vertex
normals (the normals interpolated over each triangle, normalized per pixel, lit as semisharp's
shaded and isophotes modes light theirs):

1. the level-2 mesh (limit positions) with its own area-weighted vertex normals: what an engine
   computes for a mesh that comes without normals (the triangles' cross products summed at each
   vertex; the level-2 vertices are shared across creases, so the creases are smoothed over);
2. the same level-2 mesh with the baked N_B (``semisharp refine --level 2 --positions limit
   --normals blended``: one normal per face corner);
3. the level-5 limit surface with its limit normals N_L (64 times as many faces): the reference.

The numbers: at every face corner of the level-5 mesh (a point of the limit surface, with its
limit normal N_L), the angle between that normal and the normal a level-2 picture shows at the
same surface point, mean and 99th percentile in degrees.  "The same surface point" is the same
parameter: each level-5 face lies in one level-2 face (Catmull-Clark makes four quads of each
quad, one per corner: (corner, the midpoint of the edge after it, the centre, the midpoint of the
edge before it), viewer/subdiv/refine.py), so every level-5 corner has (u, v) in its level-2 face,
and the level-2 picture's normal there is the interpolation of its corner normals over the
triangle of the renderer's split, (c0, c1, c2) or (c0, c2, c3), that holds (u, v).  The distance
between the level-5 limit point and the level-2 point of the same parameter is reported too: small
against the model's size, it shows the correspondence is right.  The baked N_L and N_S at level 2
are measured as well (in the JSON).

The pictures are drawn by a small renderer of this tool (triangles with per-corner normals, the
formulas of shaders/surface.frag); its level-5 picture is compared with semisharp's own render of
the same surface (viewer.gpu.render.Renderer, normals limit), and the difference is in the JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from viewer.api import make_evaluator  # noqa: E402
from viewer.bake import fan_triangles  # noqa: E402
from viewer.figures.compose import Cell, compose  # noqa: E402
from viewer.gpu.camera import framing_camera  # noqa: E402
from viewer.gpu.context import shared_headless_context  # noqa: E402
from viewer.gpu.headless import Offscreen  # noqa: E402
from viewer.gpu.png import write_png  # noqa: E402
from viewer.gpu.render import DEFAULT_LIGHT, Renderer  # noqa: E402
from viewer.mesh.io import read_mesh  # noqa: E402
from viewer.options import Options  # noqa: E402
from viewer.shading.build import build_plan  # noqa: E402
from viewer.shading.evaluate import corner_fields, normalize  # noqa: E402

SHARED = ROOT.parent / "shared"
MODELS = [("Suzanne", ROOT / "assets" / "suzanne_creases.obj", (25.0, 10.0)),
          ("Fandisk4", SHARED / "data" / "paper-models" / "Fandisk4.obj", (-35.0, 30.0))]
LEVEL, REFERENCE = 2, 5
ISOPHOTE_FREQUENCY = 10.0
COLUMNS = ("level 2, area-weighted vertex normals", "level 2, baked N_B", "level 5, limit normals N_L")

VERTEX = """
#version 330
in vec3 in_position;
in vec3 in_normal;
uniform mat4 view;
uniform mat4 projection;
out vec3 v_view_position;
out vec3 v_normal;
void main() {
    vec4 p = view * vec4(in_position, 1.0);
    v_view_position = p.xyz;
    v_normal = mat3(view) * in_normal;
    gl_Position = projection * p;
}
"""
# shaders/surface.frag's shaded and isophotes modes, for one interpolated normal
FRAGMENT = """
#version 330
in vec3 v_view_position;
in vec3 v_normal;
uniform vec3 light_direction;
uniform int mode;
uniform float isophote_frequency;
out vec4 frag_color;
const vec3 MATERIAL = vec3(0.70, 0.76, 0.86);
void main() {
    float len = length(v_normal);
    vec3 n = len > 0.0 ? v_normal / len : vec3(0.0);
    n = gl_FrontFacing ? n : -n;
    float diffuse = max(dot(n, light_direction), 0.0);
    vec3 color;
    if (mode == 0) {
        vec3 h = normalize(light_direction + normalize(-v_view_position));
        float x = max(dot(n, h), 0.0);
        float x2 = x * x, x4 = x2 * x2, x8 = x4 * x4, x16 = x8 * x8;
        color = MATERIAL * (0.16 + 0.78 * diffuse) + vec3(0.30 * x16 * x16 * x16);
    } else {
        float t = dot(n, light_direction) * isophote_frequency;
        float tri = abs(fract(t) - 0.5) * 2.0;
        float w = max(fwidth(t) * 2.0, 1e-4);
        float band = smoothstep(0.5 - w, 0.5 + w, tri);
        color = mix(vec3(0.05), vec3(1.0), band) * (0.55 + 0.45 * diffuse);
    }
    frag_color = vec4(color, 1.0);
}
"""


# --------------------------------------------------------------------------------------------
# the surfaces

class Surface:
    """A level-N mesh at its limit positions with its corner normal fields (turned to their faces'
    side, as the renderer draws them)."""

    def __init__(self, mesh, level: int):
        self.options = Options.create(level=level, positions="limit")
        self.plan = build_plan(mesh, self.options)
        with make_evaluator(self.plan) as evaluator:
            evaluator.set_control_positions(mesh.positions)
            evaluator.evaluate(self.options.averaging)
            frame = evaluator.read_frame()
        self.positions = frame.limit_positions[:frame.positions.shape[0]]
        self.offsets = np.asarray(self.plan.faces.offsets)
        self.indices = np.asarray(self.plan.faces.indices)
        n_l, n_s, n_b = corner_fields(frame, self.plan, self.options.p, "limit")
        self.fields = {"limit": n_l, "subdivided": n_s, "blended": n_b}
        if len(self.plan.faces.offsets) != len(self.plan.level_faces.offsets):
            raise SystemExit("the correspondence of levels needs a mesh without hole faces")

    def area_weighted_normals(self) -> np.ndarray:
        """(corners, 3): each corner's vertex normal, the sum of the cross products of the vertex's
        triangles (the renderer's split), normalized, as an engine makes them."""
        tri = self.indices[fan_triangles(self.offsets)]
        p = self.positions
        cross = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
        acc = np.zeros_like(p)
        for k in range(3):
            np.add.at(acc, tri[:, k], cross)
        return normalize(acc)[self.indices]

    def triangles(self, corner_normals: np.ndarray):
        """(positions, normals) per triangle corner, (3 T, 3) float32 each."""
        corners = fan_triangles(self.offsets).reshape(-1)
        return (self.positions[self.indices[corners]].astype(np.float32),
                np.asarray(corner_normals)[corners].astype(np.float32))


def corner_parameters(coarse: Surface, fine: Surface, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """(ancestor (fine faces,), uv (fine faces, 4, 2)): the coarse face each fine face lies in and
    the parameter of each fine corner in it (Catmull-Clark's child quads, module docstring)."""
    nf = len(coarse.offsets) - 1
    if not (np.all(np.diff(coarse.offsets) == 4) and len(fine.offsets) - 1 == nf * 4 ** steps):
        raise SystemExit("the correspondence of levels needs all quads (Catmull-Clark, level >= 1)")
    uv = np.broadcast_to(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]), (nf, 4, 2))
    for _ in range(steps):
        centre = uv.mean(axis=1)
        children = []
        for k in range(4):
            a, nxt, prv = uv[:, k], uv[:, (k + 1) % 4], uv[:, (k - 1) % 4]
            children.append(np.stack([a, (a + nxt) / 2, centre, (prv + a) / 2], axis=1))
        uv = np.stack(children, axis=1).reshape(-1, 4, 2)     # child 4 f + k of face f
    return np.arange(len(uv)) // 4 ** steps, uv


def interpolate(values: np.ndarray, offsets: np.ndarray, ancestor: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """(fine corners, d): per-corner ``values`` of the coarse faces interpolated at (u, v) over the
    renderer's triangles (c0, c1, c2) where v <= u, else (c0, c2, c3)."""
    c = offsets[:-1][ancestor][:, None] + np.arange(4)            # (fine faces, 4) coarse corner ids
    u, v = uv[..., 0].reshape(-1), uv[..., 1].reshape(-1)
    face = np.repeat(np.arange(len(ancestor)), 4)
    lower = v <= u
    w = np.stack([np.where(lower, 1 - u, 1 - v), np.where(lower, u - v, 0.0),
                  np.where(lower, v, u), np.where(lower, 0.0, v - u)], axis=1)
    return np.einsum("nk,nkd->nd", w, values[c[face]])


def angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a, b = normalize(a), normalize(b)
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.sum(a * b, axis=1)))


def stats(x: np.ndarray) -> dict:
    return {"mean": round(float(x.mean()), 3), "p99": round(float(np.percentile(x, 99)), 3),
            "max": round(float(x.max()), 3)}


# --------------------------------------------------------------------------------------------
# drawing

class Painter:
    """Triangles with per-corner normals, 4x multisampled, as the headless renderer draws."""

    def __init__(self, ctx, size):
        self.ctx, self.size = ctx, size
        self.program = ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)

    def draw(self, positions, normals, camera, mode: str) -> np.ndarray:
        ctx = self.ctx
        vbo_p, vbo_n = ctx.buffer(positions.tobytes()), ctx.buffer(normals.tobytes())
        vao = ctx.vertex_array(self.program, [(vbo_p, "3f", "in_position"), (vbo_n, "3f", "in_normal")])
        try:
            with Offscreen(ctx, self.size) as target:
                ctx.enable(ctx.DEPTH_TEST)
                ctx.disable(ctx.CULL_FACE)
                prog = self.program
                prog["view"].write(np.asarray(camera.view, np.float32).T.tobytes())
                prog["projection"].write(np.asarray(camera.projection, np.float32).T.tobytes())
                light = np.asarray(DEFAULT_LIGHT, float)
                prog["light_direction"] = tuple(light / np.linalg.norm(light))
                prog["mode"] = 0 if mode == "shaded" else 1
                if "isophote_frequency" in prog:
                    prog["isophote_frequency"] = ISOPHOTE_FREQUENCY
                vao.render()
                return target.pixels()
        finally:
            for obj in (vao, vbo_p, vbo_n):
                obj.release()


def semisharp_render(ctx, mesh, surface: Surface, camera, size) -> np.ndarray:
    """semisharp's own picture of ``surface`` (its plan, normals limit) with ``camera``."""
    options = surface.options.with_(normals="limit")
    with Renderer(ctx, surface.plan, options) as renderer, Offscreen(ctx, size) as target:
        renderer.update(mesh.positions)
        renderer.draw(target.fbo, camera)
        return target.pixels()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "bake.png"))
    ap.add_argument("--json", default=str(ROOT / "docs" / "bake.json"))
    ap.add_argument("--size", default="360x300", help="each panel, WxH (default 360x300)")
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.lower().split("x"))
    ctx = shared_headless_context()
    painter = Painter(ctx, size)
    grid, labels, results = [], [], {}
    for name, path, view in MODELS:
        t0 = time.perf_counter()
        mesh = read_mesh(path)
        coarse, fine = Surface(mesh, LEVEL), Surface(mesh, REFERENCE)
        ancestor, uv = corner_parameters(coarse, fine, REFERENCE - LEVEL)
        reference = fine.fields["limit"]
        fields = {"area-weighted vertex normals": coarse.area_weighted_normals(),
                  "baked N_B": coarse.fields["blended"], "baked N_L": coarse.fields["limit"],
                  "baked N_S": coarse.fields["subdivided"]}
        at = {k: angles(interpolate(v, coarse.offsets, ancestor, uv), reference) for k, v in fields.items()}
        # the correspondence: level-5 limit points against the level-2 points of the same parameter
        coarse_x = coarse.positions[coarse.indices]
        gap = np.linalg.norm(interpolate(coarse_x, coarse.offsets, ancestor, uv) - fine.positions[fine.indices], axis=1)
        diagonal = float(np.linalg.norm(np.ptp(fine.positions, axis=0)))
        camera = framing_camera(fine.positions, view[0], view[1], size[0] / size[1])
        panels = {"shaded": [], "isophotes": []}
        for normals, surface in ((fields["area-weighted vertex normals"], coarse), (fields["baked N_B"], coarse),
                                 (reference, fine)):
            p, n = surface.triangles(normals)
            for mode in panels:
                panels[mode].append(painter.draw(p, n, camera, mode))
        own = semisharp_render(ctx, mesh, fine, camera, size)
        check = np.abs(own.astype(float) - panels["shaded"][2].astype(float)).mean(axis=2)
        captions = [f"{COLUMNS[k]}: mean {at[f].mean():.1f}, p99 {np.percentile(at[f], 99):.1f} deg"
                    for k, f in enumerate(("area-weighted vertex normals", "baked N_B"))] + [f"{COLUMNS[2]}: the reference"]
        # the expensive version of the same shading: the level-5 N_B
        at_blended = {k: angles(interpolate(v, coarse.offsets, ancestor, uv), fine.fields["blended"])
                      for k, v in fields.items()}
        for mode in ("shaded", "isophotes"):
            grid.append([Cell(img, captions[k] if mode == "isophotes" else "") for k, img in enumerate(panels[mode])])
            labels.append(f"{name}, {'shading' if mode == 'shaded' else 'isophotes'}")
        results[name] = {
            "file": str(path.relative_to(ROOT) if path.is_relative_to(ROOT) else Path("../shared") / path.relative_to(SHARED)),
            "level": LEVEL, "reference_level": REFERENCE, "view": list(view),
            "level_faces": int(len(coarse.offsets) - 1), "reference_faces": int(len(fine.offsets) - 1),
            "samples": int(len(reference)),
            "angle_to_level5_limit_normals_degrees": {k: stats(v) for k, v in at.items()},
            "angle_to_level5_blended_normals_degrees": {k: stats(v) for k, v in at_blended.items()},
            "correspondence_gap_over_diagonal": {"mean": float(gap.mean() / diagonal), "max": float(gap.max() / diagonal)},
            "painter_vs_semisharp_render_level5": {"mean_abs_diff": round(float(check.mean()), 3),
                                                    "p99_abs_diff": round(float(np.percentile(check, 99)), 3)},
            "seconds": round(time.perf_counter() - t0, 1),
        }
        print(name, json.dumps(results[name]["angle_to_level5_limit_normals_degrees"]),
              json.dumps(results[name]["angle_to_level5_blended_normals_degrees"]),
              results[name]["correspondence_gap_over_diagonal"], results[name]["painter_vs_semisharp_render_level5"])
    figure = compose(grid, title="Level 2 with its own vertex normals, level 2 with the baked N_B, level 5 (the limit):"
                     " angle to the level-5 limit normals at the same surface points", row_labels=labels)
    write_png(args.out, figure)
    Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    print("wrote", args.out, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
