"""USD files on the command line and in the viewer: convert both ways, view / render / refine /
metrics on a USD file as on its OBJ twin, --prim and --time, and every bad input one line and exit 2.
"""

from __future__ import annotations

import os
import subprocess
import sys
import types

import numpy as np
import pytest

from conftest import REPO, TEST_DATA
from viewer import cli
from viewer.mesh.obj import read_obj

SHAPES = TEST_DATA / "opensubdiv-shapes"
CUBE_POINTS = [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1), (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)]
CUBE_FACES = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [3, 0, 4, 7]]


@pytest.fixture
def usd():
    """usd-core's modules; the test is skipped only where they cannot be imported."""
    pxr = pytest.importorskip("pxr", reason="usd-core is not installed (pip install semisharp[usd])")
    from pxr import Gf, Usd, UsdGeom, Vt
    return types.SimpleNamespace(pxr=pxr, Gf=Gf, Usd=Usd, UsdGeom=UsdGeom, Vt=Vt)


def cube_stage(usd, path, prim="/World/Cube", points=CUBE_POINTS, faces=CUBE_FACES, **attrs):
    """A stage file with an Xform /World and the cube mesh ``prim``; attrs: schema name -> value
    (None: leave unauthored)."""
    stage = usd.Usd.Stage.CreateNew(str(path))
    usd.UsdGeom.Xform.Define(stage, "/World")
    mesh = usd.UsdGeom.Mesh.Define(stage, prim)
    mesh.CreatePointsAttr(usd.Vt.Vec3fArray([usd.Gf.Vec3f(*map(float, p)) for p in points]))
    mesh.CreateFaceVertexCountsAttr(usd.Vt.IntArray([len(f) for f in faces]))
    mesh.CreateFaceVertexIndicesAttr(usd.Vt.IntArray([v for f in faces for v in f]))
    mesh.CreateCreaseIndicesAttr(usd.Vt.IntArray([0, 1, 2]))
    mesh.CreateCreaseLengthsAttr(usd.Vt.IntArray([3]))
    mesh.CreateCreaseSharpnessesAttr(usd.Vt.FloatArray([2.0]))
    for name, value in attrs.items():
        mesh.GetPrim().GetAttribute(name).Set(value)
    stage.GetRootLayer().Save()
    return path


CUBE_OBJ = ("".join(f"v {x} {y} {z}\n" for x, y, z in CUBE_POINTS)
            + "".join("f " + " ".join(str(v + 1) for v in f) + "\n" for f in CUBE_FACES)
            + "t crease 2/1/0 0 1 2\nt crease 2/1/0 1 2 2\n")


def one_line_error(capsys, *fragments):
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("semisharp: ") and "Traceback" not in err, err
    for fragment in fragments:
        assert str(fragment) in lines[0], lines[0]
    return lines[0]


def run(*args):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    env.pop("SEMISHARP_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "viewer", *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=120)


# ---------------------------------------------------------------------------------------------
# without usd-core (runs everywhere)

@pytest.mark.parametrize("args", [
    ["convert", "{dir}/model.usda", "-o", "{out}/m.obj"],
    ["convert", str(SHAPES / "catmark_cube.obj"), "-o", "{out}/m.usdc"],
    ["refine", "{dir}/model.usdz", "--level", "1", "-o", "{out}/r.obj"],
    ["render", "{dir}/model.usd", "-o", "{out}/r.png"],
    ["metrics", "{dir}/model.usda", "--json", "{out}/m.json"],
])
def test_without_usd_core_a_usd_file_says_how_to_install_it(tmp_path, monkeypatch, capsys, args):
    monkeypatch.setitem(sys.modules, "pxr", None)           # as if usd-core were not installed
    for name in ("model.usda", "model.usdz", "model.usd"):
        (tmp_path / name).write_bytes(b"#usda 1.0\n")
    out = tmp_path / "out"
    out.mkdir()
    argv = [a.format(dir=tmp_path, out=out) for a in args]
    assert cli.main(argv) == 2
    one_line_error(capsys, "usd-core", "pip install 'semisharp[usd]'")
    assert os.listdir(out) == []


def test_prim_and_time_are_for_usd_files_only(tmp_path, capsys):
    model = SHAPES / "catmark_cube.obj"
    assert cli.main(["convert", str(model), "--prim", "/Cube", "-o", str(tmp_path / "a.obj")]) == 2
    one_line_error(capsys, str(model), "--prim", "USD files")
    assert cli.main(["refine", str(model), "--level", "1", "--time", "2", "-o", str(tmp_path / "a.obj")]) == 2
    one_line_error(capsys, "--time")
    assert cli.main(["convert", str(model), "--time", "inf", "-o", str(tmp_path / "a.obj")]) == 2
    one_line_error(capsys, "--time", "finite")
    assert os.listdir(tmp_path) == []


# ---------------------------------------------------------------------------------------------
# convert

def test_convert_obj_to_usd_to_obj_gives_the_same_file(tmp_path, usd):
    for model in (SHAPES / "catmark_cube_creases2.obj", SHAPES / "catmark_hole_test1.obj",
                  REPO / "assets" / "suzanne_creases.obj"):
        direct, via = tmp_path / "direct.obj", tmp_path / "via.obj"
        assert cli.main(["convert", str(model), "-o", str(direct)]) == 0
        for suffix in (".usda", ".usdc", ".usd"):
            stage = tmp_path / f"model{suffix}"
            assert cli.main(["convert", str(model), "-o", str(stage)]) == 0
            assert cli.main(["convert", str(stage), "-o", str(via)]) == 0
            assert via.read_bytes() == direct.read_bytes(), (model, suffix)
        assert (tmp_path / "model.usda").read_text().startswith("#usda 1.0")
        assert (tmp_path / "model.usdc").read_bytes().startswith(b"PXR-USDC")


def test_convert_says_which_mesh_it_read_and_prim_picks_another(tmp_path, usd, capsys):
    path = cube_stage(usd, tmp_path / "two.usda")
    stage = usd.Usd.Stage.Open(str(path))
    other = usd.UsdGeom.Mesh.Define(stage, "/World/Second")
    other.CreatePointsAttr(usd.Vt.Vec3fArray([usd.Gf.Vec3f(0, 0, 0), usd.Gf.Vec3f(1, 0, 0), usd.Gf.Vec3f(0, 1, 0)]))
    other.CreateFaceVertexCountsAttr(usd.Vt.IntArray([3]))
    other.CreateFaceVertexIndicesAttr(usd.Vt.IntArray([0, 1, 2]))
    stage.GetRootLayer().Save()
    del stage, other
    out = tmp_path / "out.obj"
    assert cli.main(["convert", str(path), "-o", str(out)]) == 0
    note = capsys.readouterr().err
    assert note.count("\n") == 1 and "read the mesh /World/Cube" in note and "/World/Second" in note
    assert read_obj(out).num_vertices == 8
    assert cli.main(["convert", str(path), "--prim", "/World/Second", "-o", str(out)]) == 0
    assert capsys.readouterr().err == ""
    assert read_obj(out).num_faces == 1


# ---------------------------------------------------------------------------------------------
# bad input: one line naming the file (and prim), exit 2, nothing written

def _bad_stages(usd, tmp_path):
    """name -> (path, fragments the message must hold) for every kind of bad USD input."""
    V = usd.Vt
    cases = {
        "counts sum": dict(faceVertexCounts=V.IntArray([4, 4, 4, 4, 4, 3])),
        "count below 3": dict(faceVertexCounts=V.IntArray([4, 4, 4, 4, 4, 2, 2])),
        "index out of range": dict(faceVertexIndices=V.IntArray([0, 3, 2, 8] + [0] * 20)),
        "negative index": dict(faceVertexIndices=V.IntArray([0, 3, 2, -1] + [0] * 20)),
        "repeated vertex": dict(faceVertexIndices=V.IntArray([0, 0, 2, 1] + [v for f in CUBE_FACES[1:] for v in f])),
        "crease not an edge": dict(creaseIndices=V.IntArray([0, 6]), creaseLengths=V.IntArray([2])),
        "crease lengths": dict(creaseLengths=V.IntArray([2])),
        "crease of 1 vertex": dict(creaseIndices=V.IntArray([0, 0, 1]), creaseLengths=V.IntArray([1, 2])),
        "sharpness count": dict(creaseSharpnesses=V.FloatArray([1, 2, 3])),
        "negative crease": dict(creaseSharpnesses=V.FloatArray([-1])),
        "nan crease": dict(creaseSharpnesses=V.FloatArray([float("nan")])),
        "crease out of range": dict(creaseIndices=V.IntArray([0, 1, 9])),
        "negative corner": dict(cornerIndices=V.IntArray([0]), cornerSharpnesses=V.FloatArray([-0.5])),
        "corner counts": dict(cornerIndices=V.IntArray([0, 1]), cornerSharpnesses=V.FloatArray([1])),
        "corner out of range": dict(cornerIndices=V.IntArray([8]), cornerSharpnesses=V.FloatArray([1])),
        "hole out of range": dict(holeIndices=V.IntArray([6])),
        "no faces": dict(faceVertexCounts=V.IntArray([]), faceVertexIndices=V.IntArray([])),
        "infinite point": dict(points=V.Vec3fArray([usd.Gf.Vec3f(float("inf"), 0, 0)] + [usd.Gf.Vec3f(*p) for p in CUBE_POINTS[1:]])),
        "scheme none": dict(subdivisionScheme="none"),
        "scheme bilinear": dict(subdivisionScheme="bilinear"),
        "bad boundary token": dict(interpolateBoundary="sometimes"),
    }
    expected = {
        "counts sum": ["faceVertexCounts add up to 23", "24"],
        "count below 3": ["faceVertexCounts[5] is 2"],
        "index out of range": ["faceVertexIndices[3] is 8", "8 points"],
        "negative index": ["faceVertexIndices[3] is -1"],
        "repeated vertex": ["face 0 repeats vertex 0"],
        "crease not an edge": ["(0, 6) is not an edge"],
        "crease lengths": ["creaseLengths add up to 2", "3 entries"],
        "crease of 1 vertex": ["creaseLengths[0] is 1"],
        "sharpness count": ["creaseSharpnesses has 3 values", "one per crease (1)", "(2)"],
        "negative crease": ["creaseSharpnesses[0] is -1.0", ">= 0"],
        "nan crease": ["creaseSharpnesses[0] is nan"],
        "crease out of range": ["creaseIndices[2] is 9"],
        "negative corner": ["cornerSharpnesses[0] is -0.5"],
        "corner counts": ["cornerIndices has 2 entries but cornerSharpnesses 1"],
        "corner out of range": ["cornerIndices[0] is 8"],
        "hole out of range": ["holeIndices[0] is 6", "6 faces"],
        "no faces": ["no faces"],
        "infinite point": ["points[0] is not finite"],
        "scheme none": ["subdivisionScheme is none", "not a subdivision surface"],
        "scheme bilinear": ["subdivisionScheme is bilinear"],
        "bad boundary token": ["interpolateBoundary 'sometimes'"],
    }
    out = {}
    for k, (name, attrs) in enumerate(cases.items()):
        path = cube_stage(usd, tmp_path / f"bad{k}.usda", **attrs)
        out[name] = (path, [f"{path}:/World/Cube: "] + expected[name], ["--prim", "/World/Cube"])
    good = cube_stage(usd, tmp_path / "good.usda")
    out["missing prim"] = (good, [f"{good}: no prim /World/Nope", "its meshes: /World/Cube"],
                           ["--prim", "/World/Nope"])
    # an Xform with no mesh below it: convert reads one mesh ("Xform, not a UsdGeomMesh"); refine
    # takes the scene's meshes at or below a prim path, and there are none
    holder = cube_stage(usd, tmp_path / "holder.usda")
    stage = usd.Usd.Stage.Open(str(holder))
    usd.UsdGeom.Xform.Define(stage, "/World/Empty")
    stage.GetRootLayer().Save()
    out["not a mesh"] = (holder, [f"{holder}", "/World/Empty", "UsdGeomMesh"], ["--prim", "/World/Empty"])
    out["relative prim"] = (good, ["not an absolute prim path"], ["--prim", "World/Cube"])
    out["no subdividable mesh"] = (out["scheme none"][0], ["no subdividable mesh", "/World/Cube (none)"], [])
    # unreadable files
    text = good.read_text()
    truncated = tmp_path / "truncated.usda"
    truncated.write_text(text[: len(text) // 2])
    out["truncated text"] = (truncated, [f"{truncated}: cannot read as USD"], [])
    crate = tmp_path / "good.usdc"
    cube_stage(usd, crate)
    cut = tmp_path / "cut.usdc"
    cut.write_bytes(crate.read_bytes()[: crate.stat().st_size // 2])
    out["truncated crate"] = (cut, [f"{cut}: cannot read as USD"], [])
    garbage = tmp_path / "garbage.usd"
    garbage.write_text("v 0 0 0\nf 1 2 3\n")
    out["not usd"] = (garbage, [f"{garbage}: cannot read as USD"], [])
    empty = tmp_path / "empty.usda"
    empty.write_bytes(b"")
    out["empty"] = (empty, [f"{empty}: empty file"], [])
    out["missing file"] = (tmp_path / "nowhere.usda", ["nowhere.usda: no such file"], [])
    folder = tmp_path / "folder.usda"
    folder.mkdir()
    out["directory"] = (folder, ["folder.usda: is a directory"], [])
    unreadable_ref = tmp_path / "broken_ref.usda"
    unreadable_ref.write_text('#usda 1.0\ndef Xform "W" (references = @truncated.usda@) {}\n')
    out["broken reference"] = (unreadable_ref, ["no UsdGeomMesh", "USD warning", "truncated.usda"], [])
    return out


BAD = ["counts sum", "count below 3", "index out of range", "negative index", "repeated vertex",
       "crease not an edge", "crease lengths", "crease of 1 vertex", "sharpness count", "negative crease",
       "nan crease", "crease out of range", "negative corner", "corner counts", "corner out of range",
       "hole out of range", "no faces", "infinite point", "scheme none", "scheme bilinear",
       "bad boundary token", "missing prim", "not a mesh", "relative prim", "no subdividable mesh",
       "truncated text", "truncated crate", "not usd", "empty", "missing file", "directory", "broken reference"]


@pytest.fixture(scope="module")
def bad_stages(tmp_path_factory):
    pytest.importorskip("pxr", reason="usd-core is not installed (pip install semisharp[usd])")
    from pxr import Gf, Usd, UsdGeom, Vt
    usd = types.SimpleNamespace(Gf=Gf, Usd=Usd, UsdGeom=UsdGeom, Vt=Vt)
    return _bad_stages(usd, tmp_path_factory.mktemp("bad"))


def test_every_bad_input_is_listed(bad_stages):
    assert sorted(bad_stages) == sorted(BAD)


@pytest.mark.parametrize("name", BAD)
def test_bad_usd_input_is_one_line_naming_the_file_and_writes_nothing(tmp_path, bad_stages, capsys, name):
    path, fragments, extra = bad_stages[name]
    out = tmp_path / "out"
    out.mkdir()
    assert cli.main(["convert", str(path), *extra, "-o", str(out / "m.obj")]) == 2
    one_line_error(capsys, *fragments)
    assert cli.main(["refine", str(path), *extra, "--level", "1", "-o", str(out / "r.obj")]) == 2
    one_line_error(capsys, *fragments)
    assert os.listdir(out) == []


@pytest.mark.parametrize("name", ["crease not an edge", "truncated crate", "missing prim"])
def test_bad_usd_input_in_a_process_of_its_own(tmp_path, bad_stages, name):
    path, fragments, extra = bad_stages[name]
    proc = run("convert", path, *extra, "-o", tmp_path / "m.usda")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and all(f in lines[0] for f in fragments), proc.stderr
    assert os.listdir(tmp_path) == []


# ---------------------------------------------------------------------------------------------
# refine, metrics, render, view on a USD file as on its OBJ twin

@pytest.fixture
def twins(tmp_path, usd):
    """(USD file, OBJ file) of the same cube with a crease chain, a corner and a hole."""
    stage = cube_stage(usd, tmp_path / "cube.usda", cornerIndices=usd.Vt.IntArray([6]),
                       cornerSharpnesses=usd.Vt.FloatArray([1.5]), holeIndices=usd.Vt.IntArray([3]))
    twin = tmp_path / "cube.obj"
    twin.write_text(CUBE_OBJ + "t corner 1/1/0 6 1.5\nt hole 1/0/0 3\n")
    return stage, twin


@pytest.mark.parametrize("made", ["in code", "by convert"])
def test_refine_of_a_usd_file_equals_refine_of_its_obj(tmp_path, twins, made):
    stage, twin = twins
    if made == "by convert":
        stage = tmp_path / "converted.usdc"
        assert cli.main(["convert", str(twin), "-o", str(stage)]) == 0
    outputs = []
    for source in (stage, twin):
        out, limit = tmp_path / f"{source.suffix[1:]}.out.obj", tmp_path / f"{source.suffix[1:]}.txt"
        assert cli.main(["refine", str(source), "--level", "2", "-o", str(out), "--limit", str(limit),
                         "--normals", "blended"]) == 0
        header, body = out.read_text().split("\n", 1)       # the header names the source file
        assert str(source) in header
        outputs.append((body, limit.read_bytes()))
    assert outputs[0] == outputs[1]


def test_metrics_of_a_usd_file_equals_metrics_of_its_obj(tmp_path, twins, capsys):
    import json
    results = []
    for source in twins:
        out = tmp_path / f"{source.suffix[1:]}.json"
        assert cli.main(["metrics", str(source), "--level", "2", "--json", str(out)]) == 0
        results.append(json.loads(out.read_text()))
        assert results[-1].pop("mesh") == str(source)
    assert results[0] == results[1]
    report = capsys.readouterr().out.replace(str(twins[0]), "MESH").replace(str(twins[1]), "MESH").splitlines()
    half = len(report) // 2
    assert len(report) == 2 * half and report[:half] == report[half:]


def test_render_of_a_usd_file_equals_render_of_its_obj(tmp_path, twins, ctx):
    pictures = []
    for source in twins:
        out = tmp_path / f"{source.suffix[1:]}.png"
        assert cli.main(["render", str(source), "-o", str(out), "--size", "96x72", "--level", "2", "--cage"]) == 0
        pictures.append(out.read_bytes())
    assert pictures[0] == pictures[1]


def test_view_hands_the_chosen_prim_to_the_viewer(tmp_path, twins, monkeypatch, capsys):
    calls = []

    def run_viewer(path, options, size=(1280, 800), frames=None, screenshot=None, cage=False, **kw):
        calls.append((path, kw))
        return 0

    monkeypatch.setitem(sys.modules, "viewer.app.window", types.SimpleNamespace(run_viewer=run_viewer))
    stage, twin = twins
    assert cli.main(["view", str(stage)]) == 0
    assert cli.main(["view", str(stage), "--prim", "/World/Cube", "--time", "0"]) == 0
    assert calls[0] == (str(stage), {})
    path, kw = calls[1]
    assert path == str(stage) and kw["mesh"].source == f"{stage}:/World/Cube"
    assert kw["mesh"].face_indices.tobytes() == read_obj(twin).face_indices.tobytes()
    assert cli.main(["view", str(stage), "--prim", "/World/Gone"]) == 2
    one_line_error(capsys, "no prim /World/Gone")
    assert len(calls) == 2


def test_the_viewer_opens_a_usd_file(tmp_path, twins):
    pytest.importorskip("glfw")
    from viewer.app.recent import RecentFiles
    from viewer.app.state import ViewerState
    from viewer.app.worker import Worker
    from viewer.options import Options

    stage, twin = twins
    worker = Worker()
    try:
        state = ViewerState(read_obj(SHAPES / "catmark_cube.obj"), str(SHAPES / "catmark_cube.obj"),
                            Options(level=1), worker=worker, recent=RecentFiles(tmp_path / "recent.txt"))
        for path in (stage, tmp_path / "missing.usda"):
            state.open(str(path))
            assert worker.wait_idle(60)
            state.poll()
        assert "missing.usda: no such file" in state.error           # the failed open keeps the model
        assert state.path == str(stage) and state.mesh.source == f"{stage}:/World/Cube"
        expected = read_obj(twin)
        assert state.mesh.positions.tobytes() == expected.positions.tobytes()
        assert state.mesh.holes.tolist() == [3] and state.mesh.sharp_corner_count == 1
        state.close()
    finally:
        worker.close()


def test_animated_points_through_time(tmp_path, usd, capsys):
    path = cube_stage(usd, tmp_path / "anim.usda")
    stage = usd.Usd.Stage.Open(str(path))
    points = usd.UsdGeom.Mesh(stage.GetPrimAtPath("/World/Cube")).GetPointsAttr()
    points.Clear()
    cube = np.asarray(CUBE_POINTS, np.float32)
    for t, scale in ((0.0, 1.0), (10.0, 3.0)):
        points.Set(usd.Vt.Vec3fArray.FromNumpy(cube * scale), t)
    stage.GetRootLayer().Save()
    del stage, points
    out = tmp_path / "at.obj"
    assert cli.main(["convert", str(path), "--time", "5", "-o", str(out)]) == 0
    assert capsys.readouterr().err == ""
    assert read_obj(out).positions.tolist() == (cube * 2).astype(np.float64).tolist()
    assert cli.main(["convert", str(path), "-o", str(out)]) == 0
    assert "read at time 0" in capsys.readouterr().err
    assert read_obj(out).positions.tolist() == cube.astype(np.float64).tolist()


def test_refine_of_a_loop_usd_file_is_loop_and_quads_are_refused(tmp_path, usd, capsys):
    triangles = [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]]
    tetra = [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)]
    stage = cube_stage(usd, tmp_path / "tetra.usda", points=tetra, faces=triangles, subdivisionScheme="loop")
    twin = tmp_path / "tetra.obj"
    twin.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in tetra)
                    + "".join("f " + " ".join(str(v + 1) for v in f) + "\n" for f in triangles)
                    + "t crease 2/1/0 0 1 2\nt crease 2/1/0 1 2 2\n")
    bodies = []
    for source, extra in ((stage, []), (twin, ["--scheme", "loop"])):
        out = tmp_path / "out.obj"
        assert cli.main(["refine", str(source), "--level", "2", "-o", str(out), *extra]) == 0
        bodies.append(out.read_text().split("\n", 1)[1])
    assert bodies[0] == bodies[1] and bodies[0].count("\nf ") == 4 * 16   # Loop: 4 triangles per triangle per level
    quads = cube_stage(usd, tmp_path / "quads.usda", subdivisionScheme="loop")
    assert cli.main(["refine", str(quads), "--level", "1", "-o", str(tmp_path / "q.obj")]) == 2
    one_line_error(capsys, f"{quads}:/World/Cube")
    assert not (tmp_path / "q.obj").exists()


def test_a_none_scheme_mesh_is_subdivided_when_scheme_is_given_explicitly(tmp_path, usd):
    """subdivisionScheme none: refused (pointing to --scheme) unless --scheme says how to subdivide it;
    then refined with that scheme, and a note says so."""
    path = cube_stage(usd, tmp_path / "flat.usda", subdivisionScheme="none")
    refused = run("refine", path, "--level", "1", "-o", tmp_path / "r.obj")
    assert refused.returncode == 2 and "(none)" in refused.stderr and len(refused.stderr.splitlines()) == 1
    assert "--scheme" in refused.stderr and not (tmp_path / "r.obj").exists()
    done = run("refine", path, "--level", "1", "--scheme", "catmark", "-o", tmp_path / "r.obj")
    assert done.returncode == 0, done.stderr
    assert "subdivided with --scheme catmark as asked" in done.stderr
    refined = read_obj(str(tmp_path / "r.obj"))
    assert refined.num_faces == 24                    # the cube's 6 quads, refined once
    # with --prim as well
    done = run("refine", path, "--prim", "/World/Cube", "--level", "1", "--scheme", "catmark", "-o", tmp_path / "p.obj")
    assert done.returncode == 0, done.stderr
