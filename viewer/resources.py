"""Finding the bundled GLSL shaders and assets, in a source checkout and in an installed copy.

The files live at the top of the repository, in ``shaders/`` and ``assets/``.  An installed
(non-editable) copy carries them inside the package as ``viewer._shaders`` and ``viewer._assets``
(see ``[tool.setuptools.package-dir]`` in pyproject.toml).  A source checkout is recognised by the
``pyproject.toml`` beside the ``viewer`` package; otherwise the package copies are used, located
with importlib (they are plain directories without ``__init__.py``).
"""

from __future__ import annotations

import importlib.util
from functools import lru_cache
from pathlib import Path

from .errors import SemisharpError

_CHECKOUT = Path(__file__).resolve().parents[1]
_PACKAGES = {"shaders": "viewer._shaders", "assets": "viewer._assets"}
DEFAULT_MODEL = "cube_creases.obj"


@lru_cache(maxsize=None)
def resource_dir(kind: str) -> Path:
    """The directory of ``kind`` ("shaders" or "assets")."""
    source = _CHECKOUT / kind
    if (_CHECKOUT / "pyproject.toml").is_file() and source.is_dir():
        return source
    try:
        spec = importlib.util.find_spec(_PACKAGES[kind])
    except ModuleNotFoundError:
        spec = None
    for location in (spec.submodule_search_locations or []) if spec else []:
        if Path(location).is_dir():
            return Path(location)
    raise SemisharpError(f"the bundled {kind} directory is missing (neither {source} nor package "
                         f"{_PACKAGES[kind]} exists); reinstall semisharp")


def _file(kind: str, name: str, folder: str = "") -> Path:
    if not name or Path(name).name != name or name in (".", ".."):
        raise SemisharpError(f"{kind[:-1]} name {name!r} must be a plain file name")
    where = resource_dir(kind) / folder if folder else resource_dir(kind)
    path = where / name
    if not path.is_file():
        raise SemisharpError(f"no {kind[:-1]} {name!r} in {where}")
    return path


def shader_path(name: str) -> Path:
    """Path of the shader file ``name`` (e.g. "stencil.comp")."""
    return _file("shaders", name)


@lru_cache(maxsize=None)
def shader_source(name: str) -> str:
    """Text of the shader file ``name``, read once."""
    return shader_path(name).read_text(encoding="utf-8")


def asset_path(name: str) -> Path:
    """Path of the bundled asset ``name`` (e.g. "cube_creases.obj")."""
    return _file("assets", name)


def default_model_path() -> Path:
    """The model ``semisharp view`` opens without a MESH: a cube with two sharp edges (SPEC §8, Fig. 1)."""
    return asset_path(DEFAULT_MODEL)


def bench_model_path(name: str) -> Path:
    """Path of the bundled bench model ``name`` (e.g. "catmark_car.obj"), in ``assets/bench/``: the
    meshes ``semisharp bench`` measures that it does not generate (see assets/bench/README.txt)."""
    return _file("assets", name, "bench")
