#!/usr/bin/env python3
"""Measure the start of N_S: the start weights (Options.normal_weights) x when linear averaging
normalizes (Options.renormalize), at shading levels S = 0, 1, 2, level 3, on every paper model
(../shared/data/paper-models), Suzanne (../shared/data/models), the bundled models and the
OpenSubdiv shapes with creases (tests/data/opensubdiv-shapes, those with `t crease` / `t corner`).

    python3 tools/normal_weights_study.py [--json docs/normal-weights.json]

Per choice it reports, summed or averaged over the models:
  away (face)   face corners whose N_S points more than 90 degrees from its face's area vector
                (at the limit positions), before the corner is turned to its face's side
                (viewer.shading.evaluate.face_side): what the start weights alone give
  away (N_L)    corners whose N_S is more than 90 degrees from their N_L
  mean, p99     the angle between N_S and N_L over the corners (degrees), the mean over models
  roughness     N_S's roughness (viewer.shading.quality.line_roughness over every mesh line of
                level 3, as `semisharp metrics` measures it per region), as the geometric mean
                over models of its ratio to area / end (the former default)
  smoothest     in how many of the models this choice has the lowest roughness
The tables do not depend on these two options, so each (model, S) plan is built once and
evaluated with each choice.  The numbers are in docs/subdivision-and-shading.md ("Start weights").
Takes about two minutes on two cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from viewer.atomic import write_text_atomic  # noqa: E402
from viewer.mesh.io import read_mesh  # noqa: E402
from viewer.options import NORMAL_WEIGHTS, RENORMALIZE, Options  # noqa: E402
from viewer.shading.build import build_plan_parts  # noqa: E402
from viewer.shading.evaluate import drawn_face_areas, evaluate, normalize  # noqa: E402
from viewer.shading.quality import angles, line_roughness, normal_lines  # noqa: E402

LEVEL = 3
CHOICES = [(w, r) for w in NORMAL_WEIGHTS for r in RENORMALIZE]


def models() -> list[Path]:
    shared = ROOT.parent / "shared" / "data"
    out = sorted((shared / "paper-models").glob("*.obj")) + [shared / "models" / "suzanne.obj"]
    out = [p for p in out if p.exists()]
    out += sorted((ROOT / "assets").glob("*.obj"))
    for p in sorted((ROOT / "tests" / "data" / "opensubdiv-shapes").glob("*.obj")):
        text = p.read_text(errors="replace")
        if "\nt crease" in text or "\nt corner" in text:
            out.append(p)
    return out


def measure(path: Path, S: int) -> dict:
    mesh = read_mesh(str(path), notify=lambda *a, **k: None)
    plan, parts = build_plan_parts(mesh, Options.create(level=LEVEL, shading_level=S))
    lines = normal_lines(parts.levels[LEVEL], parts.slots[LEVEL])
    out = {"corners": int(len(plan.faces.indices))}
    for weights, renormalize in CHOICES:
        p = dataclasses.replace(plan, normal_weights=weights, renormalize=renormalize)
        frame = evaluate(p, mesh.positions)
        area = normalize(drawn_face_areas(frame, p))
        n_s = frame.subdivided_normals[p.corner_slot]
        n_l = frame.limit_normals[p.corner_slot]
        a = angles(n_s, n_l)
        out[f"{weights}/{renormalize}"] = {
            "away_face": int((np.sum(n_s * area, axis=1) < 0).sum()),
            "away_NL": int((a > 90).sum()),
            "mean": float(a.mean()), "p99": float(np.percentile(a, 99)),
            "roughness": line_roughness(lines, frame.subdivided_normals)}
    return out


def summary(results: dict) -> list[str]:
    rows = ["| S | start weights / normalized | away (face) | away (N_L) | models with corners away | "
            "mean / p99 N_S-N_L (deg) | roughness / area-end | smoothest in |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for S in (0, 1, 2):
        cases = {k: v for k, v in results.items() if k.endswith(f"|{S}")}
        for weights, renormalize in CHOICES:
            c = f"{weights}/{renormalize}"
            rel = [v[c]["roughness"] / v["area/end"]["roughness"] for v in cases.values()
                   if v[c]["roughness"] and v["area/end"]["roughness"]]
            best = sum(1 for v in cases.values()
                       if v[c]["roughness"] is not None
                       and v[c]["roughness"] == min(v[x]["roughness"] for x in (f"{w}/{r}" for w, r in CHOICES)
                                                    if v[x]["roughness"] is not None))
            bad = sorted({k.split("|")[0] for k, v in cases.items() if v[c]["away_face"] or v[c]["away_NL"]})
            rows.append(f"| {S} | {weights} / {renormalize} | {sum(v[c]['away_face'] for v in cases.values())} | "
                        f"{sum(v[c]['away_NL'] for v in cases.values())} | {', '.join(bad) or '-'} | "
                        f"{np.mean([v[c]['mean'] for v in cases.values()]):.2f} / "
                        f"{np.mean([v[c]['p99'] for v in cases.values()]):.1f} | "
                        f"{np.exp(np.mean(np.log(rel))):.3f} | {best} of {len(cases)} |")
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write every case's numbers to this file")
    args = ap.parse_args()
    results = {}
    for path in models():
        for S in (0, 1, 2):
            results[f"{path.name}|{S}"] = measure(path, S)
        print(f"  {path.name}", file=sys.stderr, flush=True)
    print("\n".join(summary(results)))
    if args.json:           # 5 significant digits, one line
        def rounded(x):
            if isinstance(x, float):
                return float(f"{x:.5g}")
            return {k: rounded(v) for k, v in x.items()} if isinstance(x, dict) else x
        write_text_atomic(args.json, json.dumps(rounded(results), separators=(",", ":")) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
