"""The installed package is the whole program: a wheel built from a clean copy of the working tree,
installed (not editable) into a fresh virtual environment, runs every subcommand from outside the
repository, and holds every package and data file of the source tree.

Offline throughout: the wheel is built without build isolation (the setuptools and wheel of the
running environment), installed with --no-deps --no-index, and the fresh environment sees the
dependencies already installed for the tests through a .pth file that names their site
directories (as plain path entries, so that an editable install of semisharp there stays inert).
One wheel and one environment per module; the commands that render need a headless OpenGL
context (EGL), and skip, as the rest of the suite does (the ``ctx`` fixture), where there is none.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import json
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path, PurePosixPath

import pytest

from conftest import REPO
from viewer.gpu.png import read_png
from viewer.mesh.obj import read_obj

DATA_PACKAGES = {"viewer/_shaders": "shaders", "viewer/_assets": "assets"}   # wheel folder: source folder
MODEL = "cube_creases.obj"             # a bundled model, read from the installed copy
LEVEL = 2


def _cube_counts(level: int) -> tuple[int, int]:
    """(vertices, faces) of a closed cube refined ``level`` times: every quad makes four, and
    V - E + F = 2 with E = 2F."""
    faces = 6 * 4 ** level
    return faces + 2, faces


# ---------------------------------------------------------------------------------------------
# fixtures: a clean copy, its wheel, a fresh environment with the wheel installed

def _tracked_files() -> list[str] | None:
    """The working tree's files as git sees them (tracked and untracked, not ignored), or None."""
    if shutil.which("git") is None:
        return None
    proc = subprocess.run(["git", "-C", str(REPO), "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                          capture_output=True, timeout=60)
    if proc.returncode != 0:
        return None
    return [name for name in proc.stdout.decode().split("\0") if name]


@pytest.fixture(scope="module")
def source(tmp_path_factory) -> Path:
    """A clean copy of the working tree: git's files, else the tree without build artefacts."""
    src = tmp_path_factory.mktemp("clean") / "semisharp"
    names = _tracked_files()
    if names is None:
        shutil.copytree(REPO, src, symlinks=True, ignore=shutil.ignore_patterns(
            ".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache", "out"))
    else:
        for name in names:
            path = REPO / name
            if path.is_file():          # a tracked file deleted in the working tree is left out
                (src / name).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(path, src / name)
    return src


@pytest.fixture(scope="module")
def wheel(source, tmp_path_factory) -> Path:
    for module in ("setuptools", "wheel"):
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"{module} is needed to build the package offline (pip install -e '.[test]')")
    dist = tmp_path_factory.mktemp("dist")
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-index",
                           "--no-build-isolation", "--disable-pip-version-check", "-w", str(dist), str(source)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    wheels = sorted(dist.glob("semisharp-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def _wheel_requirements(whl: Path) -> list[str]:
    """The distribution names the wheel requires without extras (its METADATA's Requires-Dist)."""
    from packaging.requirements import Requirement
    with zipfile.ZipFile(whl) as z:
        meta = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
        lines = z.read(meta).decode().splitlines()
    reqs = [Requirement(line.split(":", 1)[1].strip()) for line in lines if line.startswith("Requires-Dist:")]
    return [r.name for r in reqs if r.marker is None or r.marker.evaluate({"extra": ""})]


def _dependency_dirs(names: list[str]) -> list[Path]:
    """The site directories of the installed distributions ``names`` and of what they require."""
    from packaging.requirements import Requirement
    dirs, seen, todo = [], set(), list(names)
    while todo:
        name = todo.pop()
        if name.lower() in seen:
            continue
        seen.add(name.lower())
        try:
            dist = importlib.metadata.distribution(name)
        except importlib.metadata.PackageNotFoundError:
            assert name not in names, f"semisharp's dependency {name} is not installed here"
            continue                                   # an optional dependency's own requirement
        where = Path(dist.locate_file("")).resolve()
        if where not in dirs:
            dirs.append(where)
        for line in dist.requires or []:
            req = Requirement(line)
            if req.marker is None or req.marker.evaluate({"extra": ""}):
                todo.append(req.name)
    return dirs


def _pip_has_python_option() -> bool:
    """pip >= 22.3 installs into another interpreter's environment (--python)."""
    try:
        major, minor = (int(v) for v in importlib.metadata.version("pip").split(".")[:2])
    except (importlib.metadata.PackageNotFoundError, ValueError):
        return False
    return (major, minor) >= (22, 3)


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory) -> Path:
    """A fresh virtual environment with the wheel installed; returns its directory."""
    env_dir = tmp_path_factory.mktemp("venv") / "env"
    use_outer_pip = _pip_has_python_option()
    proc = subprocess.run([sys.executable, "-m", "venv", *(["--without-pip"] if use_outer_pip else []), str(env_dir)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    python = env_dir / "bin" / "python"
    pip = [sys.executable, "-m", "pip", "--python", str(python)] if use_outer_pip else [str(python), "-m", "pip"]
    proc = subprocess.run([*pip, "install", "--quiet", "--no-deps", "--no-index", "--disable-pip-version-check",
                           str(wheel)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                               capture_output=True, text=True, check=True, timeout=60).stdout.strip())
    deps = _dependency_dirs(_wheel_requirements(wheel))
    (site / "_semisharp_test_dependencies.pth").write_text("".join(f"{d}\n" for d in deps))
    return env_dir


@pytest.fixture(scope="module")
def outside(tmp_path_factory) -> Path:
    """The working directory of the commands: a fresh folder outside the repository."""
    where = tmp_path_factory.mktemp("outside")
    if where.resolve().is_relative_to(REPO.resolve()):
        pytest.skip("the temporary directory is inside the repository")
    return where


def _run(venv: Path, cwd: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """``args`` run in the fresh environment (``semisharp`` its entry point), in ``cwd``, with no
    PYTHON* variable from this process (PYTHONPATH could point at the checkout)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env.update(PYTHONNOUSERSITE="1", SEMISHARP_DEBUG="1", PATH=f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}")
    program = str(venv / "bin" / args[0]) if args[0] in ("semisharp", "python") else args[0]
    return subprocess.run([program, *args[1:]], capture_output=True, text=True, cwd=cwd, env=env, timeout=timeout)


def _ok(proc: subprocess.CompletedProcess) -> subprocess.CompletedProcess:
    assert proc.returncode == 0, f"exit {proc.returncode}\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
    return proc


@pytest.fixture(scope="module")
def model(venv, outside) -> Path:
    """The bundled model inside the installed copy (so the command reads nothing of the checkout)."""
    proc = _ok(_run(venv, outside, "python", "-c",
                    f"from viewer.resources import asset_path; print(asset_path({MODEL!r}))"))
    path = Path(proc.stdout.strip())
    assert path.is_relative_to(venv) and path.is_file(), path
    return path


# ---------------------------------------------------------------------------------------------
# the wheel holds the source tree's packages and data files (no GL, no environment needed)

def _wheel_names(whl: Path) -> set[PurePosixPath]:
    with zipfile.ZipFile(whl) as z:
        return {PurePosixPath(n) for n in z.namelist() if not n.endswith("/")}


def test_wheel_packages_are_the_package_folders(wheel, source):
    names = _wheel_names(wheel)
    in_wheel = {str(n.parent) for n in names if n.name == "__init__.py"}
    folders = {p.parent.relative_to(source).as_posix() for p in (source / "viewer").rglob("__init__.py")
               if "__pycache__" not in p.parts}
    assert "viewer" in folders and "viewer/figures" in folders
    assert in_wheel == folders, f"missing from the wheel: {sorted(folders - in_wheel)}; " \
                                f"not in the source: {sorted(in_wheel - folders)}"
    # every module of the tree, and no module lost in a folder that is not a package
    modules = {p.relative_to(source).as_posix() for p in (source / "viewer").rglob("*.py")
               if "__pycache__" not in p.parts}
    orphans = sorted({m.rsplit("/", 1)[0] for m in modules} - folders)
    assert not orphans, f"folders with modules but no __init__.py (not packaged): {orphans}"
    assert {str(n) for n in names if n.suffix == ".py"} == modules


def test_wheel_holds_every_shader_and_asset(wheel, source):
    """Every file of shaders/ and assets/, and of their folders (assets/bench/: the bench's models)."""
    names = _wheel_names(wheel)
    for inside, folder in DATA_PACKAGES.items():
        files = {p.relative_to(source / folder).as_posix() for p in (source / folder).rglob("*") if p.is_file()}
        assert files, folder
        assert {n.relative_to(inside).as_posix() for n in names if str(n).startswith(inside + "/")} == files, folder


def test_wheel_declares_the_command(wheel):
    with zipfile.ZipFile(wheel) as z:
        entry = next(n for n in z.namelist() if n.endswith(".dist-info/entry_points.txt"))
        text = z.read(entry).decode()
    assert "semisharp = viewer.cli:main" in text


# ---------------------------------------------------------------------------------------------
# the installed copy: what it imports, and every subcommand from outside the repository

def test_installed_copy_is_the_one_imported(venv, outside):
    proc = _ok(_run(venv, outside, "python", "-c",
                    "import json, viewer, viewer.resources as r\n"
                    "print(json.dumps([viewer.__file__, str(r.resource_dir('shaders')), str(r.resource_dir('assets'))]))"))
    for path in json.loads(proc.stdout):
        assert Path(path).is_relative_to(venv), path
    # the entry point runs this environment's interpreter (pip writes a #!/bin/sh exec line for long paths)
    assert str(venv / "bin" / "python") in (venv / "bin" / "semisharp").read_text()[:1000]


def test_every_module_imports_from_the_installed_copy(venv, outside, source):
    modules = sorted(".".join(p.relative_to(source).with_suffix("").parts).removesuffix(".__init__")
                     for p in (source / "viewer").rglob("*.py") if "__pycache__" not in p.parts)
    assert "viewer.figures" in modules and "viewer.app.window" in modules
    code = ("import importlib, importlib.util, sys\n"
            "for name in sys.argv[1:]:\n"
            "    # viewer.__main__ is found, not run\n"
            "    m = importlib.util.find_spec(name) if name.endswith('__main__') else importlib.import_module(name)\n"
            "    where = m.origin if name.endswith('__main__') else m.__file__\n"
            f"    assert where.startswith({str(venv)!r}), (name, where)\n")
    _ok(_run(venv, outside, "python", "-c", code, *modules))


@pytest.mark.parametrize("command", ["view", "render", "refine", "convert", "figures", "metrics", "bench"])
def test_help(venv, outside, command):
    proc = _ok(_run(venv, outside, "semisharp", command, "--help"))
    assert proc.stdout.startswith(f"usage: semisharp {command}")


def test_version(venv, outside, wheel):
    proc = _ok(_run(venv, outside, "semisharp", "--version"))
    assert proc.stdout.split() == ["semisharp", wheel.name.split("-")[1]]


def test_figures(venv, outside, ctx):
    out = outside / "figures"
    proc = _ok(_run(venv, outside, "semisharp", "figures", "--only", "1", "-o", "figures", "--size", "160x120"))
    assert sorted(p.name for p in out.iterdir()) == ["figure1.png"], proc.stdout
    image = read_png(out / "figure1.png")
    assert image.shape[0] > 120 and image.shape[1] > 160
    assert image.std() > 20                              # drawn, not blank


def test_render(venv, outside, model, ctx):
    _ok(_run(venv, outside, "semisharp", "render", str(model), "-o", "cube.png", "--size", "64x48", "--level", "2"))
    image = read_png(outside / "cube.png")
    assert image.shape[:2] == (48, 64)
    assert image.reshape(-1, image.shape[-1]).std(axis=0).max() > 5    # the cube on the background


def test_metrics(venv, outside, model):
    proc = _ok(_run(venv, outside, "semisharp", "metrics", str(model), "--level", str(LEVEL), "--json", "m.json"))
    assert proc.stdout.startswith("semisharp metrics:")
    result = json.loads((outside / "m.json").read_text())
    assert result["options"]["level"] == LEVEL
    assert result["vertices"] == _cube_counts(LEVEL)[0]
    values = [v for region in result["regions"].values() for v in region["roughness"].values()]
    assert values and all(v is not None and math.isfinite(v) and v >= 0 for v in values)


def test_refine(venv, outside, model):
    _ok(_run(venv, outside, "semisharp", "refine", str(model), "--level", "1", "-o", "refined.obj",
             "--limit", "limit.txt", "--normals", "blended"))
    lines = (outside / "refined.obj").read_text().splitlines()
    vertices, faces = _cube_counts(1)
    assert sum(line.startswith("v ") for line in lines) == vertices
    assert sum(line.startswith("vn ") for line in lines) == 4 * faces
    assert sum(line.startswith("f ") for line in lines) == faces
    limit = (outside / "limit.txt").read_text().splitlines()
    assert len(limit) == vertices and all(len(line.split()) == 8 for line in limit)


def test_convert(venv, outside, model):
    _ok(_run(venv, outside, "semisharp", "convert", str(model), "-o", "tagged.obj"))
    assert "t crease" in (outside / "tagged.obj").read_text()
    before, after = read_obj(model), read_obj(outside / "tagged.obj")
    assert after.positions.tolist() == before.positions.tolist()
    assert after.face_indices.tolist() == before.face_indices.tolist()
    assert sorted(map(tuple, after.crease_edges.tolist())) == sorted(map(tuple, before.crease_edges.tolist()))
    assert sorted(after.crease_sharpness.tolist()) == sorted(before.crease_sharpness.tolist())


def test_bench_quick(venv, outside, ctx):
    _ok(_run(venv, outside, "semisharp", "bench", "--quick", "--json", "bench.json"))
    (case,) = json.loads((outside / "bench.json").read_text())["cases"]     # --quick: the bundled cube
    assert case["model"] == Path(MODEL).stem
    assert case["vertices"] == _cube_counts(case["level"])[0]
    assert case["peak_rss_mb"] > 0 and case["frame_ms"] > 0     # its fresh process and its GPU frame ran
