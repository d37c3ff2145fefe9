"""viewer/resources.py: shaders and assets are found in the checkout and in a non-editable install;
the bundled models are what assets/README.md says."""

from __future__ import annotations

import importlib.util
import itertools
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO
from viewer import resources
from viewer.errors import SemisharpError
from viewer.mesh.obj import read_obj

SHADER_FILES = sorted(p.name for p in (REPO / "shaders").iterdir() if p.is_file()) \
    if (REPO / "shaders").is_dir() else []
ASSET_FILES = sorted(p.name for p in (REPO / "assets").iterdir() if p.is_file())


# ---------------------------------------------------------------------------------------------
# source checkout

def test_checkout_directories():
    assert resources.resource_dir("assets") == REPO / "assets"
    if SHADER_FILES:
        assert resources.resource_dir("shaders") == REPO / "shaders"


@pytest.mark.parametrize("name", SHADER_FILES)
def test_every_shader_in_the_repository_is_found(name):
    path = resources.shader_path(name)
    assert path == REPO / "shaders" / name
    text = resources.shader_source(name)
    assert text == path.read_text(encoding="utf-8")
    assert resources.shader_source(name) is text          # cached


def test_assets_and_default_model():
    assert resources.default_model_path() == REPO / "assets" / "cube_creases.obj"
    assert resources.asset_path("icosahedron_creases.obj").is_file()
    assert {"README.md", "cube_creases.obj", "icosahedron_creases.obj"} <= set(ASSET_FILES)


@pytest.mark.parametrize("name", ["", ".", "..", "../pyproject.toml", "sub/x.obj", "missing.obj"])
def test_bad_or_missing_names_are_clean_errors(name):
    with pytest.raises(SemisharpError):
        resources.asset_path(name)


# ---------------------------------------------------------------------------------------------
# non-editable install: the package carries its own copies

_PROBE = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
from viewer import resources
shaders, assets = json.loads(sys.argv[2]), json.loads(sys.argv[3])
print(json.dumps({
    "module": resources.__file__,
    "shaders": [str(resources.shader_path(n)) for n in shaders],
    "sources": [len(resources.shader_source(n)) for n in shaders],
    "assets": [str(resources.asset_path(n)) for n in assets],
    "default": str(resources.default_model_path()),
}))
"""


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    for module in ("setuptools", "wheel"):
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"{module} is needed to build the package offline (pip install -e '.[test]')")
    work = tmp_path_factory.mktemp("install")
    src, target = work / "src", work / "site"
    # build from a clean copy of what the package is made of, so that no build/ or egg-info
    # appears in the repository
    src.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md", "LICENSE"):
        shutil.copy2(REPO / name, src / name)
    for name in ("viewer", "shaders", "assets"):
        shutil.copytree(REPO / name, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                           "--disable-pip-version-check", "--target", str(target), str(src)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return target


def test_installed_copy_finds_shaders_and_assets(installed):
    # -S: no site-packages, so neither the checkout nor an editable install can answer instead
    proc = subprocess.run([sys.executable, "-S", "-c", _PROBE, str(installed), json.dumps(SHADER_FILES),
                           json.dumps(ASSET_FILES)], capture_output=True, text=True, cwd=installed, timeout=60)
    assert proc.returncode == 0, proc.stderr
    found = json.loads(proc.stdout)
    assert Path(found["module"]).is_relative_to(installed)
    for kind in ("shaders", "assets"):
        for path, name in zip(found[kind], SHADER_FILES if kind == "shaders" else ASSET_FILES):
            path = Path(path)
            assert path.is_relative_to(installed / "viewer") and path.name == name and path.is_file()
            assert path.read_bytes() == (REPO / kind / name).read_bytes()
    assert Path(found["default"]) == installed / "viewer" / "_assets" / "cube_creases.obj"


def test_installed_copy_runs_the_command_line(installed, tmp_path):
    out = tmp_path / "cube.obj"
    proc = subprocess.run([sys.executable, "-m", "viewer", "convert", str(installed / "viewer" / "_assets" /
                                                                            "cube_creases.obj"), "-o", str(out)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=60,
                          env={"PYTHONPATH": str(installed), "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr
    assert "t crease 2/1/0" in out.read_text()


# ---------------------------------------------------------------------------------------------
# the bundled models

def _faces(mesh):
    return [mesh.face_indices[a:b].tolist() for a, b in zip(mesh.face_offsets[:-1], mesh.face_offsets[1:])]


def _assert_closed_and_outward(mesh):
    faces = _faces(mesh)
    p = mesh.positions
    directed = [(f[k], f[(k + 1) % len(f)]) for f in faces for k in range(len(f))]
    assert len(set(directed)) == len(directed)                      # consistently oriented ...
    assert {(b, a) for a, b in directed} == set(directed)          # ... and closed
    for f in faces:                                                 # convex, centred: outward = away from 0
        q = p[f]
        normal = sum(np.cross(q[k], q[(k + 1) % len(f)]) for k in range(len(f)))
        assert normal @ q.mean(axis=0) > 0


def test_cube_asset():
    mesh = read_obj(resources.asset_path("cube_creases.obj"))
    assert mesh.num_vertices == 8 and mesh.num_faces == 6 and set(mesh.face_sizes.tolist()) == {4}
    assert sorted(map(tuple, mesh.positions.tolist())) == sorted(itertools.product((-1.0, 1.0), repeat=3))
    _assert_closed_and_outward(mesh)
    assert mesh.crease_sharpness.tolist() == [2.0, 2.0]
    (a, b), (c, d) = mesh.crease_edges.tolist()
    shared = {a, b} & {c, d}
    assert len(shared) == 1
    ends = [mesh.positions[v] for v in (a, b, c, d)]
    assert all(e[1] == 1.0 for e in ends)                           # both on the top face (y up)
    assert mesh.sharp_corner_count == 0 and mesh.holes.size == 0


def test_icosahedron_asset():
    mesh = read_obj(resources.asset_path("icosahedron_creases.obj"))
    assert mesh.num_vertices == 12 and mesh.num_faces == 20 and set(mesh.face_sizes.tolist()) == {3}
    _assert_closed_and_outward(mesh)
    edges = {tuple(sorted((f[k], f[(k + 1) % 3]))) for f in _faces(mesh) for k in range(3)}
    lengths = [np.linalg.norm(mesh.positions[i] - mesh.positions[j]) for i, j in edges]
    assert len(edges) == 30 and np.allclose(lengths, 2.0)
    radii = np.linalg.norm(mesh.positions, axis=1)
    assert np.allclose(radii, radii[0])
    assert mesh.crease_sharpness.tolist() == [10.0, 10.0, 10.0]
    loop = {v for e in mesh.crease_edges.tolist() for v in e}
    assert sorted(loop) in [sorted(f) for f in _faces(mesh)]        # the boundary of one face
