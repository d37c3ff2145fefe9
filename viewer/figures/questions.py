"""Pictures for the paper's two open questions (its section 4.3), drawn like the figures.

1. ``question1``: are the small artefacts near the sharp loop of Figure 4 in the shading or in the
   geometry?  Isophotes near the loop's right corner of N_B (variant B, as Figure 4), of the limit
   surface's own normals N_L at the same level 4 and at level 6, and of N_B when the sharp
   extraordinary vertices still make their one-ring 1 (B', the former reading of variant B,
   ``one_ring_with_sharp_seeds``).
2. ``question2``: where is N_S needed at all?  Red where the limit blend weight b is above 0 at the
   display level (N_S must be computed), blue where b = 0 exactly (N_B = N_L, N_S could be
   skipped), for variants A and B.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..options import Options
from ..subdiv.tables import identity
from .compose import Cell, compose
from .draw import View
from .paper import FIGURE4_HIGHLIGHT, FIGURE4_REGION, Studio, highlight_at, load

QUESTION1_REGION = ((0.5, 1.5, 0.27), 0.35)     # the loop's right corner (vertex 10's limit point)


def one_ring_with_sharp_seeds(lvl) -> np.ndarray:
    """Control blend weights of a level as one-ring gives them when sharp extraordinary vertices
    still make their one-ring 1 before they are set to 0 themselves: "B'", the reading of variant B
    that SPEC §5 no longer takes (under B a sharp vertex is no seed, as the paper authors' tool has it)."""
    from ..shading.blend_weights import extraordinary
    from ..subdiv.sectors import compute_sectors

    sharp = compute_sectors(lvl).sharp
    ev = extraordinary(lvl)
    ev_face = np.bincount(lvl.corner_face, weights=ev[lvl.face_indices], minlength=lvl.num_faces) > 0
    b = (np.bincount(lvl.face_indices, weights=ev_face[lvl.corner_face], minlength=lvl.num_vertices) > 0).astype(float)
    b[sharp] = 0.0
    return b


def question1(studio: Studio) -> np.ndarray:
    from ..shading.build import refine_options
    from ..subdiv.hierarchy import build_hierarchy

    mesh = load("icosahedron_creases.obj")
    base = dict(weights_level=3, variant="B", isophote_frequency=14.0, mode="isophotes")
    o4 = Options.create(level=4, **base)
    o6 = Options.create(level=6, **base)
    p4 = studio.plan(mesh, o4, "level 4")
    p6 = studio.plan(mesh, o6, "level 6")
    w3 = build_hierarchy(mesh, refine_options(o4.resolve_for(mesh)), 3).levels[3]
    p4b = dataclasses.replace(p4, control_blend_weights=one_ring_with_sharp_seeds(w3))
    # the light of Figure 4 (its highlight beside the corner), seen closer
    lit = highlight_at(studio, mesh, "level 4", View(36.0, 62.0, region=FIGURE4_REGION), FIGURE4_HIGHLIGHT)
    view = dataclasses.replace(lit, region=QUESTION1_REGION)
    cells = [Cell(studio.panel(mesh, p4, o4.with_(normals="blended"), view), "N_B, variant B, level 4"),
             Cell(studio.panel(mesh, p4, o4.with_(normals="limit"), view), "N_L, level 4"),
             Cell(studio.panel(mesh, p6, o6.with_(normals="limit"), view), "N_L, level 6"),
             Cell(studio.panel(mesh, p4b, o4.with_(normals="blended"), view), "N_B, B' (sharp EVs seed their one-ring), level 4")]
    return compose([cells], "Open question 1: isophotes at the right corner of Figure 4's sharp loop",
                   scale=studio.scale)


def needed_plan(plan, frame):
    """A copy of ``plan`` whose blend weight is 1 where the limit weight b is above 0 at level L and
    0 where b = 0 (the weights given at level L, no tables, no limit), for the heat map."""
    b = (frame.blend_weights > 0).astype(np.float64)
    n = b.shape[0]
    return dataclasses.replace(plan, weights_level=plan.level, control_blend_weights=b, blend_weight_tables=[],
                               blend_weight_limit=identity(n), clamp_blend_weights=False)


def question2(studio: Studio) -> np.ndarray:
    rows = []
    for name, view, kw in (("tripod_creases.obj", View(-10.0, 25.0, light=(-0.35, 0.25, 1.0)),
                            dict(level=4, weights_level=3)),
                           ("suzanne_creases.obj", View(-30.0, 10.0, light=(-0.4, 0.5, 1.0)), dict(level=3))):
        mesh = load(name)
        row = []
        for variant in "AB":
            opts = Options.create(variant=variant, mode="weights", **kw)
            key = f"{name} {variant}"
            plan = studio.plan(mesh, opts, key)
            frame = studio.frame(mesh, key)
            zero = int((frame.blend_weights == 0).sum())
            shown = needed_plan(plan, frame)
            row.append(Cell(studio.panel(mesh, shown, opts, view),
                            f"variant {variant}: b = 0 at {100.0 * zero / len(frame.blend_weights):.0f}% of the vertices"))
        rows.append(row)
    return compose(rows, "Open question 2: red, N_S needed (b > 0); blue, b = 0 (N_S could be skipped)",
                   scale=studio.scale)
