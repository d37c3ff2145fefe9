"""Composing rendered panels into one figure: a grid of labelled cells, row labels on the left, a
title on top and, where a figure shows blend weights, a colour bar of the heat map (viewer.colormap,
the shaders' map).

Everything is plain numpy on (h, w, 3) uint8 images; the labels are drawn with the bitmap font of
viewer.figures.font, so a figure needs no imaging library and is the same bytes on every run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..colormap import heat
from .font import HEIGHT, DESCENT, draw_text, text_size

PAPER = (255, 255, 255)     # around the panels
INK = (35, 35, 35)
GAP = 6                     # pixels between panels


def label_scale(panel_height: int) -> int:
    """The font's integer scale for panels of this height: 1 up to 300 pixels, 2 above."""
    return 1 if panel_height <= 300 else 2


@dataclass
class Cell:
    """One panel of a figure: its image, a label under it, and how many grid rows it spans."""

    image: np.ndarray
    label: str = ""
    rows: int = 1


def colour_bar(width: int, scale: int, left: str = "b = 0", right: str = "b = 1") -> np.ndarray:
    """A horizontal bar of the heat map with its two ends labelled."""
    line_h = (HEIGHT + DESCENT) * scale
    bar_h = 6 * scale
    tw_l = text_size(left, scale)[0]
    tw_r = text_size(right, scale)[0]
    bar_w = max(width - tw_l - tw_r - 8 * scale, 16)
    image = np.full((max(line_h, bar_h) + 2, tw_l + tw_r + bar_w + 8 * scale, 3), PAPER, np.uint8)
    y_bar = (image.shape[0] - bar_h) // 2
    x_bar = tw_l + 4 * scale
    image[y_bar:y_bar + bar_h, x_bar:x_bar + bar_w] = (heat(np.linspace(0, 1, bar_w)) * 255).round().astype(np.uint8)
    y_text = (image.shape[0] - line_h) // 2
    draw_text(image, left, 0, y_text, scale, INK)
    draw_text(image, right, x_bar + bar_w + 4 * scale, y_text, scale, INK)
    return image


def compose(grid: list[list[Cell | None]], title: str = "", row_labels: list[str] | None = None,
            footer: np.ndarray | None = None, scale: int = 1, row_labels_at: int = 0) -> np.ndarray:
    """Lay the cells out in rows and columns (every panel of a row has the same height; a cell with
    rows = 2 fills its column in the next row too, which holds None there), each with its label
    centred under it; the row labels in a column of their own before column ``row_labels_at``, the
    title on top, an optional footer image (a colour bar) under the last column."""
    line_h = (HEIGHT + DESCENT) * scale
    label_h = line_h + 2 * GAP // 2 + 2
    nrows = len(grid)
    ncols = max(len(r) for r in grid)
    # column widths and row heights from the single-row panels
    col_w = [0] * ncols
    row_h = [0] * nrows
    for r, row in enumerate(grid):
        for c, cell in enumerate(row):
            if cell is None:
                continue
            h, w = cell.image.shape[:2]
            col_w[c] = max(col_w[c], w)
            if cell.rows == 1:
                row_h[r] = max(row_h[r], h)
    row_h = [h or 1 for h in row_h]
    label_w = max([text_size(t, scale)[0] for t in (row_labels or [])] + [0])
    label_col = label_w + GAP if label_w else 0
    left = GAP
    top = GAP + (line_h + GAP if title else 0)
    cell_h = [h + label_h for h in row_h]
    width = left + label_col + sum(col_w) + GAP * ncols
    height = top + sum(cell_h) + GAP * nrows
    if footer is not None:
        height += footer.shape[0] + GAP
    image = np.full((height, width, 3), PAPER, np.uint8)
    if title:
        draw_text(image, title, GAP, GAP, scale, INK)
    y = top
    row_y = []
    for r in range(nrows):
        row_y.append(y)
        y += cell_h[r] + GAP
    col_x = []
    x = left
    label_x = left
    for c in range(ncols):
        if c == row_labels_at:
            label_x = x
            x += label_col
        col_x.append(x)
        x += col_w[c] + GAP
    for r, row in enumerate(grid):
        if row_labels and r < len(row_labels) and row_labels[r]:
            tw, th = text_size(row_labels[r], scale)
            draw_text(image, row_labels[r], label_x, row_y[r] + (row_h[r] - th) // 2, scale, INK)
        for c, cell in enumerate(row):
            if cell is None:
                continue
            h, w = cell.image.shape[:2]
            span_h = sum(cell_h[r:r + cell.rows]) + GAP * (cell.rows - 1) - label_h
            x0 = col_x[c] + (col_w[c] - w) // 2
            y0 = row_y[r] + (span_h - h) // 2
            image[y0:y0 + h, x0:x0 + w] = cell.image
            if cell.label:
                tw, _ = text_size(cell.label, scale)
                draw_text(image, cell.label, col_x[c] + (col_w[c] - tw) // 2, y0 + h + GAP // 2 + 1, scale, INK)
    if footer is not None:
        fh, fw = footer.shape[:2]
        x0 = max(width - GAP - fw, 0)
        image[height - GAP - fh:height - GAP, x0:x0 + fw] = footer[:, : width - x0]
    return image
