#!/usr/bin/env python3
"""Draw docs/loop.png, the README's Loop picture: the bundled icosahedron with its loop of three
sharp edges (the model of the paper's Figure 4) under Catmull-Clark and under Loop, variant A and
variant B of the blend weights each: shading, isophotes and the blend weight b, level 4, weights
from level 3 (the settings of the paper's Figure 4).

    python3 tools/make_loop_figure.py [OUT.png] [--size WxH]

Every panel goes through the render pipeline (viewer.figures' Studio: one Renderer, plans swapped
in), so the picture is what ``semisharp render --scheme loop`` shows.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from viewer.figures.compose import colour_bar, compose  # noqa: E402
from viewer.figures.draw import View  # noqa: E402
from viewer.figures.paper import FIGURE4_HIGHLIGHT, FIGURE4_REGION, Studio, _variant_rows, load  # noqa: E402
from viewer.gpu.context import shared_headless_context  # noqa: E402
from viewer.gpu.png import write_png  # noqa: E402

ROWS = [("Catmull-Clark, A", dict(scheme="catmark", variant="A")),
        ("Catmull-Clark, B", dict(scheme="catmark", variant="B")),
        ("Loop, A", dict(scheme="loop", variant="A")),
        ("Loop, B", dict(scheme="loop", variant="B"))]


def loop_figure(studio: Studio):
    mesh = load("icosahedron_creases.obj")
    grid = _variant_rows(studio, mesh, ROWS, View(36.0, 62.0, light=(0.0, 0.3, 1.0)),
                         View(36.0, 62.0, region=FIGURE4_REGION), 4, 3, 10.0, highlight=FIGURE4_HIGHLIGHT)
    return compose(grid, "Catmull-Clark and Loop on the icosahedron with 3 sharp edges (red); level 4, "
                   "weights from level 3 (as Figure 4)", row_labels=[r for r, _ in ROWS], row_labels_at=1,
                   footer=colour_bar(studio.size[0], studio.scale), scale=studio.scale)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default=str(ROOT / "docs" / "loop.png"))
    parser.add_argument("--size", default="240x180", help="each panel's size (default: 240x180)")
    args = parser.parse_args()
    w, h = (int(v) for v in args.size.lower().split("x"))
    with Studio(shared_headless_context(), (w, h)) as studio:
        image = loop_figure(studio)
    write_png(args.out, image)
    print(f"wrote {args.out} ({image.shape[1]}x{image.shape[0]})")


if __name__ == "__main__":
    main()
