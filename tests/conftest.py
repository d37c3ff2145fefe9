"""Shared pytest fixtures: where the repository and the read-only shared material are, the
headless GL context, and the release of the GPU pipelines the tests made.  The helpers the test
modules share are in tests/helpers/ (no test module imports another)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TEST_DATA = Path(__file__).resolve().parent / "data"


def find_shared_dir() -> Path | None:
    """The shared material (``docs/``, ``data/``) beside the repository (``../shared``), or None.

    SEMISHARP_SHARED overrides the location.
    """
    env = os.environ.get("SEMISHARP_SHARED")
    candidate = Path(env) if env else Path(__file__).resolve().parents[2] / "shared"
    return candidate if (candidate / "data").is_dir() else None


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """../shared (read-only material that is not shipped); skips the test where it is absent."""
    found = find_shared_dir()
    if found is None:
        pytest.skip("the shared material (../shared next to the repository) is not available")
    return found


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="session")
def ctx():
    """The shared headless OpenGL 4.3 context (EGL); skips only where none can be created."""
    from viewer.errors import SemisharpError
    from viewer.gpu.context import shared_headless_context

    try:
        return shared_headless_context()
    except SemisharpError as exc:
        pytest.skip(str(exc))


@pytest.fixture(autouse=True)
def _release_pipelines():
    """The pipelines helpers.gpu.run_pipeline made in a test are released after it."""
    yield
    gpu = sys.modules.get("helpers.gpu")
    if gpu is not None:
        gpu.release_pipelines()
