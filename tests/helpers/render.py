"""Reference images of the render tests: tests/data/render-reference/NAME.png.

A comparison passes when the mean absolute difference is below 2/255 and fewer than 1% of the
pixels differ by more than 32 in some channel (small rasteriser differences between Mesa versions
stay within that).  On failure the actual image and an amplified difference image go to
tests/artifacts/.  With SEMISHARP_REGEN_REFERENCES=1 the references are rewritten from the current
renders.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from viewer.gpu.png import read_png, write_png

TESTS = Path(__file__).resolve().parents[1]
REFERENCES = TESTS / "data" / "render-reference"
ARTIFACTS = TESTS / "artifacts"
BACKGROUND = np.array([235, 238, 242])

MEAN_TOLERANCE = 2.0 / 255.0
PIXEL_TOLERANCE = 32
FRACTION_TOLERANCE = 0.01


def non_background(image) -> np.ndarray:
    return np.abs(image.astype(int) - BACKGROUND).max(axis=2) > 6


def compare_images(actual: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """(mean absolute difference in [0, 1], fraction of pixels off by more than PIXEL_TOLERANCE)."""
    diff = np.abs(actual.astype(int) - reference.astype(int))
    return float(diff.mean() / 255.0), float((diff.max(axis=2) > PIXEL_TOLERANCE).mean())


def check_reference(name: str, image: np.ndarray, artifacts: Path = ARTIFACTS) -> None:
    path = REFERENCES / f"{name}.png"
    if os.environ.get("SEMISHARP_REGEN_REFERENCES") == "1":
        REFERENCES.mkdir(parents=True, exist_ok=True)
        write_png(path, image)
        return
    if not path.exists():
        pytest.fail(f"no reference image {path}; run with SEMISHARP_REGEN_REFERENCES=1 to create it")
    reference = read_png(path)
    ok = reference.shape == image.shape
    if ok:
        mean, fraction = compare_images(image, reference)
        ok = mean < MEAN_TOLERANCE and fraction < FRACTION_TOLERANCE
    if not ok:
        artifacts.mkdir(parents=True, exist_ok=True)
        write_png(artifacts / f"{name}-actual.png", image)
        if reference.shape == image.shape:
            diff = np.abs(image.astype(int) - reference.astype(int)).max(axis=2)
            write_png(artifacts / f"{name}-diff.png",
                      np.repeat(np.clip(diff * 4, 0, 255).astype(np.uint8)[:, :, None], 3, axis=2))
            pytest.fail(f"{name}: mean difference {mean * 255:.2f}/255, {fraction:.2%} of pixels off by > "
                        f"{PIXEL_TOLERANCE}; see {artifacts}")
        pytest.fail(f"{name}: size {image.shape} != reference {reference.shape}")
