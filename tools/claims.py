#!/usr/bin/env python3
"""Measure the paper's claims and its two open questions; the numbers of the README's "Claims,
measured" and "Open questions" sections.

    python3 tools/claims.py             # print the tables; write docs/claims.json and
                                        # docs/figures/question1.png, question2.png
    python3 tools/claims.py --readme    # also put the tables into README.md (between the
                                        # <!-- claims:begin --> / <!-- claims:end --> lines and the
                                        # <!-- questions:begin --> / <!-- questions:end --> lines)

Every number is a measure of ``semisharp metrics`` (viewer.metrics.measure) or computed here from the
same plan and numpy evaluation; docs/claims.json holds each case's full metrics result, so that
``semisharp metrics MODEL [options] --json`` can be compared with it (tests/test_metrics.py does).
Models: the bundled ones (assets/) and OpenSubdiv regression shapes (tests/data/opensubdiv-shapes);
rows marked "Loop" are measured with --scheme loop (bundled triangle models and OpenSubdiv's Loop
shapes, tests/data/opensubdiv-loop-shapes).
Takes about a minute on two cores.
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

from viewer.atomic import write_text_atomic  # noqa: E402
from viewer.mesh.obj import read_obj  # noqa: E402
from viewer.metrics import measure  # noqa: E402
from viewer.options import Options  # noqa: E402

SHAPES = "tests/data/opensubdiv-shapes"
LOOP_SHAPES = "tests/data/opensubdiv-loop-shapes"
LOOP = {"scheme": "loop"}
FIG34 = dict(level=4, weights_level=3)          # the settings of Figures 3 and 4 (weights from level 3)

# (label, model, options) per claim; every case is measured with variant and darts as given
CLAIM_A = [
    ("cube_creases", "assets/cube_creases.obj", {}),
    ("icosahedron_creases", "assets/icosahedron_creases.obj", {}),
    ("icosahedron_creases, Figure 4 settings", "assets/icosahedron_creases.obj", FIG34),
    ("tripod_creases", "assets/tripod_creases.obj", {}),
    ("tripod_creases, Figure 3 settings", "assets/tripod_creases.obj", FIG34),
    ("suzanne_creases", "assets/suzanne_creases.obj", {}),
    ("catmark_pole8", f"{SHAPES}/catmark_pole8.obj", {}),
    ("catmark_bishop", f"{SHAPES}/catmark_bishop.obj", {}),
    ("catmark_rook", f"{SHAPES}/catmark_rook.obj", {}),
    ("catmark_car", f"{SHAPES}/catmark_car.obj", {}),
    ("icosahedron_creases, Loop", "assets/icosahedron_creases.obj", LOOP),
    ("icosahedron_creases, Loop, Figure 4 settings", "assets/icosahedron_creases.obj", {**LOOP, **FIG34}),
    ("loop_pole8, Loop", f"{LOOP_SHAPES}/loop_pole8.obj", LOOP),
    ("loop_xord_interior, Loop", f"{LOOP_SHAPES}/loop_xord_interior.obj", LOOP),
    ("loop_toroidal_tet, Loop", f"{LOOP_SHAPES}/loop_toroidal_tet.obj", LOOP),
]
CLAIM_B = [
    ("cube_creases", "assets/cube_creases.obj", {}),
    ("icosahedron_creases", "assets/icosahedron_creases.obj", {}),
    ("icosahedron_creases, Figure 4 settings", "assets/icosahedron_creases.obj", FIG34),
    ("tripod_creases", "assets/tripod_creases.obj", {}),
    ("tripod_creases, Figure 3 settings", "assets/tripod_creases.obj", FIG34),
    ("suzanne_creases", "assets/suzanne_creases.obj", {}),
    ("catmark_chaikin0", f"{SHAPES}/catmark_chaikin0.obj", {}),
    ("catmark_cubes_infsharp", f"{SHAPES}/catmark_cubes_infsharp.obj", {}),
    ("catmark_bishop", f"{SHAPES}/catmark_bishop.obj", {}),
    ("catmark_rook", f"{SHAPES}/catmark_rook.obj", {}),
    ("catmark_car", f"{SHAPES}/catmark_car.obj", {}),
    ("icosahedron_creases, Loop", "assets/icosahedron_creases.obj", LOOP),
    ("icosahedron_creases, Loop, Figure 4 settings", "assets/icosahedron_creases.obj", {**LOOP, **FIG34}),
    ("loop_icos_semisharp, Loop", f"{LOOP_SHAPES}/loop_icos_semisharp.obj", LOOP),
    ("loop_cube_creases1, Loop", f"{LOOP_SHAPES}/loop_cube_creases1.obj", LOOP),
    ("loop_chaikin0, Loop", f"{LOOP_SHAPES}/loop_chaikin0.obj", LOOP),
    ("loop_cubes_semisharp, Loop", f"{LOOP_SHAPES}/loop_cubes_semisharp.obj", LOOP),
]
CLAIM_C = [
    ("cube_creases", "assets/cube_creases.obj", {}),
    ("suzanne_creases", "assets/suzanne_creases.obj", {}),
    ("catmark_torus_creases1", f"{SHAPES}/catmark_torus_creases1.obj", {}),
    ("catmark_tent_creases0", f"{SHAPES}/catmark_tent_creases0.obj", {}),
    ("catmark_car", f"{SHAPES}/catmark_car.obj", {}),
    ("loop_icos_infsharp, Loop", f"{LOOP_SHAPES}/loop_icos_infsharp.obj", LOOP),
    ("loop_cubes_semisharp, Loop", f"{LOOP_SHAPES}/loop_cubes_semisharp.obj", LOOP),
]
BUNDLED = [("cube_creases", "assets/cube_creases.obj", {}),
           ("icosahedron_creases", "assets/icosahedron_creases.obj", {}),
           ("icosahedron_creases, Figure 4 settings", "assets/icosahedron_creases.obj", FIG34),
           ("tripod_creases", "assets/tripod_creases.obj", {}),
           ("tripod_creases, Figure 3 settings", "assets/tripod_creases.obj", FIG34),
           ("suzanne_creases", "assets/suzanne_creases.obj", {})]


def case_key(model: str, options: dict) -> str:
    """The key of a measured case in docs/claims.json: the model and its non-default options."""
    return model + "".join(f" --{k.replace('_', '-')} {v}" for k, v in sorted(options.items()))


class Cases:
    """Measures each (model, options) once."""

    def __init__(self):
        self.results: dict = {}
        self._meshes: dict = {}

    def get(self, model: str, **options) -> dict:
        key = case_key(model, options)
        if key not in self.results:
            if model not in self._meshes:
                self._meshes[model] = read_obj(str(ROOT / model))
            self.results[key] = measure(self._meshes[model], Options.create(**options), source=model)
        return self.results[key]


def setting(options: dict) -> str:
    o = Options.create(**options)
    return f"L = {o.level}, W = {o.weights_level}"


def fmt(x, digits=3) -> str:
    return "n/a" if x is None else f"{x:.{digits}g}"


def ang(x) -> str:
    return "n/a" if x is None else f"{x:.2f}"


def percent_change(new, old) -> float:
    return 100.0 * (new - old) / old


# ------------------------------------------------------------------------------------------ claims

def claim_a(cases: Cases):
    """(a) near extraordinary points, N_B is smoother than N_L (variant B)."""
    rows, data = [], []
    for label, model, kw in CLAIM_A:
        r = cases.get(model, **kw)["regions"]["extraordinary"]
        rl, rs, rb = (r["roughness"][f] for f in ("N_L", "N_S", "N_B"))
        ratio = rb / rl if rl else None
        verdict = ("no extraordinary point" if ratio is None else
                   "yes" if ratio < 0.8 else "weakly" if ratio < 0.95 else
                   "no: N_B is rougher" if ratio > 1.0 else "no")
        data.append(dict(label=label, model=model, options=kw, roughness_N_L=rl, roughness_N_S=rs,
                         roughness_N_B=rb, ratio=ratio, verdict=verdict))
        rows.append(f"| {label} | {setting(kw)} | {r['seeds']} | {fmt(rl)} | {fmt(rs)} | {fmt(rb)} | "
                    f"{fmt(ratio, 2)} | {verdict} |")
    head = ["| model | setting | extraordinary points | roughness N_L | N_S | N_B | N_B / N_L | holds? |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    return head + rows, data


def claim_b(cases: Cases):
    """(b) near sharp edges, variant B keeps N_B faithful to N_L where variant A lets it drift:
    the angle between N_B and N_L, and the roughness N_B adds to N_L's (roughness of N_B - N_L)."""
    rows, data = [], []
    for label, model, kw in CLAIM_B:
        ra = cases.get(model, variant="A", **kw)["regions"]["sharp"]
        rb = cases.get(model, variant="B", **kw)["regions"]["sharp"]
        ma, mb = ra["angle_N_B_N_L"]["mean"], rb["angle_N_B_N_L"]["mean"]
        xa, xb = ra["angle_N_B_N_L"]["max"], rb["angle_N_B_N_L"]["max"]
        da, db = ra["roughness"]["N_B-N_L"], rb["roughness"]["N_B-N_L"]
        ga, gb, gl = ra["roughness"]["N_B"], rb["roughness"]["N_B"], rb["roughness"]["N_L"]
        if ma is None:
            verdict = "no sharp edge"
        elif abs(ma - mb) <= 1e-9 * max(ma, 1e-300):
            verdict = "no difference"
        elif mb < 0.7 * ma and db < 0.7 * da:
            verdict = "yes"
        elif mb < ma and db < da:
            verdict = "weakly: the added roughness falls by less than 30%" if mb < 0.7 * ma else "weakly"
        else:
            verdict = "no"
        data.append(dict(label=label, model=model, options=kw, angle_mean_A=ma, angle_mean_B=mb, angle_max_A=xa,
                         angle_max_B=xb, added_roughness_A=da, added_roughness_B=db, roughness_N_B_A=ga,
                         roughness_N_B_B=gb, roughness_N_L=gl, verdict=verdict))
        rows.append(f"| {label} | {setting(kw)} | {ang(ma)} / {ang(mb)} | {ang(xa)} / {ang(xb)} | "
                    f"{fmt(da)} / {fmt(db)} | {fmt(gl)} | {fmt(ga)} / {fmt(gb)} | {verdict} |")
    head = ["| model | setting | angle N_B-N_L, mean, A / B (deg) | max, A / B (deg) | roughness of N_B - N_L, "
            "A / B | roughness N_L | roughness N_B, A / B | holds? |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    return head + rows, data


def claim_c(cases: Cases):
    """(c) darts treated as smooth give a smoother transition than darts treated as sharp (variant B)."""
    rows, data = [], []
    for label, model, kw in CLAIM_C:
        rs = cases.get(model, darts="smooth", **kw)["regions"]["dart"]
        rh = cases.get(model, darts="sharp", **kw)["regions"]["dart"]
        gs, gh = rs["roughness"]["N_B"], rh["roughness"]["N_B"]
        ms, mh = rs["angle_N_B_N_L"]["mean"], rh["angle_N_B_N_L"]["mean"]
        ratio = gs / gh if gh else None
        if ratio is None:
            verdict = "no dart"
        elif abs(ratio - 1.0) < 1e-9:
            verdict = "no difference (b = 0 at the darts either way)"
        elif ratio < 0.95:
            verdict = "yes"
        elif ratio < 1.0:
            verdict = "weakly"
        else:
            verdict = "no"
        data.append(dict(label=label, model=model, options=kw, roughness_N_B_smooth=gs, roughness_N_B_sharp=gh,
                         ratio=ratio, angle_mean_smooth=ms, angle_mean_sharp=mh, verdict=verdict))
        rows.append(f"| {label} | {rs['seeds']} | {fmt(rs['roughness']['N_L'])} | {fmt(gs)} / {fmt(gh)} | "
                    f"{fmt(ratio, 2)} | {ang(ms)} / {ang(mh)} | {verdict} |")
    head = ["| model | darts | roughness N_L | roughness N_B, smooth / sharp | smooth / sharp | "
            "angle N_B-N_L mean, smooth / sharp (deg) | holds? |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    return head + rows, data


def all_sharp_cube():
    import dataclasses
    from viewer.subdiv.cage import control_cage
    cube = read_obj(str(ROOT / "assets" / "cube_creases.obj"))
    edges = control_cage(cube).edges
    return dataclasses.replace(cube, crease_edges=edges, crease_sharpness=np.full(len(edges), 10.0, np.float32))


def claim_d():
    """(d) on an all-sharp cube every normal equals its face normal."""
    from viewer.shading.build import build_plan
    from viewer.shading.evaluate import blended_normals, evaluate
    from viewer.shading.quality import angles

    cube = all_sharp_cube()
    rows, data = [], []
    for kw in (dict(variant="B"), dict(variant="A"), dict(variant="A", weights="all"), dict(level=1), dict(level=5)):
        opts = Options.create(**kw)
        plan = build_plan(cube, opts)
        frame = evaluate(plan, cube.positions)
        x = frame.limit_positions
        fi = plan.faces.indices      # quads (level L >= 1)
        face_n = np.cross(x[fi[2::4]] - x[fi[0::4]], x[fi[3::4]] - x[fi[1::4]])
        face_n = np.repeat(face_n / np.linalg.norm(face_n, axis=1, keepdims=True), 4, axis=0)
        worst = {}
        for name, field in (("N_L", frame.limit_normals[plan.corner_slot]),
                            ("N_S", frame.subdivided_normals[plan.corner_slot]),
                            ("N_B", blended_normals(frame, plan, opts.p))):
            worst[name] = float(angles(field, face_n).max())
        verdict = "yes" if max(worst.values()) < 1e-6 else "no"
        data.append(dict(options=kw, max_angle_deg=worst, verdict=verdict))
        rows.append(f"| {', '.join(f'{k} {v}' for k, v in kw.items())} (L = {opts.level}) | "
                    f"{worst['N_L']:.1e} | {worst['N_S']:.1e} | {worst['N_B']:.1e} | {verdict} |")
    head = ["| options | max angle to the face normal: N_L (deg) | N_S | N_B | holds? |",
            "| --- | --- | --- | --- | --- |"]
    return head + rows, data


# ------------------------------------------------------------------------------------------ questions

def question1():
    """Artefacts near the sharp loop of Figure 4: shading or geometry?  Roughness of N_L and N_B
    (variant B, weights from level 3) at the loop's corners (its extraordinary crease vertices) and
    along its middle, levels 3-7; the angle between N_B and N_L at the corners; the same for B'
    (the former reading of variant B: sharp extraordinary vertices still make their one-ring 1)."""
    import dataclasses
    from viewer.figures.questions import one_ring_with_sharp_seeds
    from viewer.indexing import find_edges
    from viewer.shading.build import build_plan, refine_options
    from viewer.shading.evaluate import blended_normals, evaluate
    from viewer.shading.quality import (angles, blended_slot_normals, line_roughness, normal_lines,
                                        rings_around, slot_vertices)
    from viewer.shading.slots import number_slots
    from viewer.subdiv.hierarchy import build_hierarchy
    from viewer.subdiv.sectors import compute_sectors

    mesh = read_obj(str(ROOT / "assets" / "icosahedron_creases.obj"))
    corners = np.unique(mesh.crease_edges)
    out = []
    for L in (3, 4, 5, 6, 7):
        opts = Options.create(level=L, weights_level=3, variant="B").resolve_for(mesh)
        h = build_hierarchy(mesh, refine_options(opts), L)
        lvl = h.levels[L]
        slots = number_slots(compute_sectors(lvl))
        lines = normal_lines(lvl, slots)
        l0 = h.levels[0]
        pos, _ = find_edges(l0.edges, mesh.crease_edges, l0.num_vertices)
        middles = l0.num_vertices + l0.num_faces + pos        # the loop edges' level-1 edge points
        rings = 2 ** (L - 2)                                   # a quarter of a control edge
        at_corners = rings_around(lvl, corners, rings)
        along = rings_around(lvl, middles, rings) & ~at_corners
        row = {"level": L}
        plan_b = build_plan(mesh, opts, h)
        plan_b1 = dataclasses.replace(plan_b, control_blend_weights=one_ring_with_sharp_seeds(h.levels[3]))
        for name, plan in (("B", plan_b), ("B'", plan_b1)):
            frame = evaluate(plan, mesh.positions)
            n_b = blended_slot_normals(frame.limit_normals, frame.subdivided_normals, frame.blend_weights,
                                       slot_vertices(slots), 1.0)
            if name == "B":
                for where, region in (("corners", at_corners), ("middle", along)):
                    row[f"N_L {where}"] = line_roughness(lines, frame.limit_normals, region)
                    row[f"N_S {where}"] = line_roughness(lines, frame.subdivided_normals, region)
            row[f"N_B {name} corners"] = line_roughness(lines, n_b, at_corners)
            row[f"N_B-N_L {name} corners"] = line_roughness(lines, n_b - frame.limit_normals, at_corners)
            a = angles(blended_normals(frame, plan, 1.0), frame.limit_normals[plan.corner_slot])
            a = a[at_corners[plan.faces.indices]]
            row[f"angle {name} corners"] = {"mean": float(a.mean()), "max": float(a.max())}
        out.append(row)
    lines_md = ["| level | N_L at the corners | N_L along the middle | corners / middle | N_L falls per level, "
                "corners / middle | N_B (B) at the corners | N_B - N_L (B) | angle N_B-N_L (B), mean / max (deg) | "
                "N_B - N_L (B') | angle (B'), max (deg) |",
                "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for i, r in enumerate(out):
        fall = "" if i == 0 else (f"{out[i - 1]['N_L corners'] / r['N_L corners']:.2f} / "
                                  f"{out[i - 1]['N_L middle'] / r['N_L middle']:.2f}")
        b1_added, b1_angle = r["N_B-N_L B' corners"], r["angle B' corners"]["max"]
        lines_md.append(
            f"| {r['level']} | {fmt(r['N_L corners'])} | {fmt(r['N_L middle'])} | "
            f"{r['N_L corners'] / r['N_L middle']:.1f} | {fall} | {fmt(r['N_B B corners'])} | "
            f"{fmt(r['N_B-N_L B corners'])} | {ang(r['angle B corners']['mean'])} / {ang(r['angle B corners']['max'])} | "
            f"{fmt(b1_added)} | {ang(b1_angle)} |")
    return lines_md, out


def question2(cases: Cases):
    """How many normal slots have a limit blend weight of 0 at the display level, variants A and B."""
    rows, data = [], []
    for label, model, kw in BUNDLED:
        entry = {"label": label, "model": model, "options": kw}
        cells = {}
        for variant in "AB":
            r = cases.get(model, variant=variant, **kw)
            n = r["normal_table_entries"]
            entry[variant] = {"slots": r["slots"], "zero_weight_slots": r["zero_weight_slots"],
                              "small_weight_slots": r["small_weight_slots"],
                              "table_entries_needed": n["needed"], "table_entries": n["total"]}
            cells[variant] = (f"{r['zero_weight_slots']} ({100.0 * r['zero_weight_slots'] / r['slots']:.0f}%)",
                              f"{100.0 * r['small_weight_slots'] / r['slots']:.0f}%",
                              f"{100.0 * n['needed'] / n['total']:.0f}%")
        data.append(entry)
        a, b = cells["A"], cells["B"]
        rows.append(f"| {label} | {setting(kw)} | {entry['A']['slots']} | {a[0]} / {b[0]} | {a[1]} / {b[1]} | "
                    f"{a[2]} / {b[2]} |")
    head = ["| model | setting | normal slots | b = 0, A / B | b < 0.001, A / B | normal-table entries still "
            "needed for N_S where b > 0, A / B |",
            "| --- | --- | --- | --- | --- | --- |"]
    return head + rows, data


def pictures(out_dir: Path) -> list:
    from viewer.figures.paper import Studio
    from viewer.figures.questions import question1 as picture1, question2 as picture2
    from viewer.gpu.context import shared_headless_context
    from viewer.gpu.png import write_png

    written = []
    for name, make in (("question1.png", picture1), ("question2.png", picture2)):
        with Studio(shared_headless_context()) as studio:
            write_png(out_dir / name, make(studio))
        written.append(out_dir / name)
    return written


# ------------------------------------------------------------------------------------------ main

def markdown(tables: dict) -> str:
    return "\n\n".join(f"**{title}**\n\n" + "\n".join(lines) for title, lines in tables.items())


def put_into_readme(blocks: dict) -> None:
    """Replace the text between <!-- NAME:begin --> and <!-- NAME:end --> for each NAME."""
    path = ROOT / "README.md"
    readme = path.read_text(encoding="utf-8")
    for name, text in blocks.items():
        begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
        if begin not in readme or end not in readme:
            raise SystemExit(f"README.md has no {begin} ... {end} block")
        head, rest = readme.split(begin, 1)
        _, tail = rest.split(end, 1)
        readme = head + begin + "\n" + text + "\n" + end + tail
    write_text_atomic(path, readme)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--readme", action="store_true", help="also put the tables into README.md")
    parser.add_argument("--no-pictures", action="store_true", help="do not render docs/figures/question*.png")
    args = parser.parse_args()
    t0 = time.perf_counter()
    cases = Cases()
    tables, questions, data = {}, {}, {}
    for key, title, fn in (("a", "(a) Near extraordinary points N_B is smoother than N_L (variant B)", claim_a),
                           ("b", "(b) Near sharp edges variant B keeps N_B faithful to N_L where variant A lets "
                                 "it drift", claim_b),
                           ("c", "(c) Darts treated as smooth give a smoother field near the darts than darts "
                                 "treated as sharp (variant B)", claim_c)):
        tables[title], data[key] = fn(cases)
    tables["(d) On a cube with all twelve edges infinitely sharp every normal is its face's normal"], data["d"] = claim_d()
    q1_lines, q1 = question1()
    q2_lines, q2 = question2(cases)
    questions["Question 1: roughness at the sharp loop of Figure 4 (icosahedron_creases, W = 3; corners: within "
              "a quarter of a control edge of the loop's three vertices)"] = q1_lines
    questions["Question 2: normal slots with limit blend weight b = 0 at the display level"] = q2_lines
    result = {"claims": data, "questions": {"1": q1, "2": q2}, "cases": cases.results}
    write_text_atomic(ROOT / "docs" / "claims.json", json.dumps(result, indent=1) + "\n")
    blocks = {"claims": markdown(tables), "questions": markdown(questions)}
    print(blocks["claims"] + "\n\n" + blocks["questions"])
    if not args.no_pictures:
        for path in pictures(ROOT / "docs" / "figures"):
            print(f"wrote {path.relative_to(ROOT)}", file=sys.stderr)
    if args.readme:
        put_into_readme(blocks)
        print("README.md updated", file=sys.stderr)
    print(f"wrote docs/claims.json ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)


if __name__ == "__main__":
    main()
