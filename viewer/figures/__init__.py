"""`semisharp figures`: the paper's Figures 1-5 (SPEC §8), one composed PNG each.

``make_figures(out_dir, only=None, size=None)`` writes ``figure1.png`` ... ``figure5.png`` (or only
figure ``only``) into ``out_dir`` (made if missing), each panel rendered at ``size`` = (w, h)
pixels (default 400x300) through the viewer's headless pipeline.  The output is deterministic: the
same build writes the same bytes.

    font.py     the bitmap font of the labels
    compose.py  panels laid out in a labelled grid, the heat map's colour bar
    draw.py     panels rendered with one Renderer per figure and framing cameras
    paper.py    the five figures
"""

from __future__ import annotations

import time
from pathlib import Path

from ..errors import SemisharpError

NUMBERS = (1, 2, 3, 4, 5)


def make_figures(out_dir, only: int | None = None, size=None, quiet: bool = False) -> int:
    """Write the figures into ``out_dir``; returns 0.  Each PNG is written atomically."""
    from ..gpu.context import shared_headless_context
    from ..gpu.png import write_png
    from .paper import DEFAULT_PANEL, FIGURES, Studio

    if only is not None and only not in FIGURES:
        raise SemisharpError(f"--only: expected a figure number 1-5 (got {only!r})")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise SemisharpError("is not a directory", str(out))
    out.mkdir(parents=True, exist_ok=True)
    ctx = shared_headless_context()
    for n in ([only] if only is not None else NUMBERS):
        t0 = time.perf_counter()
        with Studio(ctx, size or DEFAULT_PANEL) as studio:
            image = FIGURES[n](studio)
        path = out / f"figure{n}.png"
        write_png(path, image)
        if not quiet:
            print(f"wrote {path} ({image.shape[1]}x{image.shape[0]}, {time.perf_counter() - t0:.1f} s)")
    return 0
