"""render and refine take a USD file as a scene: every drawn mesh, placed, framed together, written
at its own prim path with its transform, the stage's up axis kept and metersPerUnit authored."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from viewer.cli import main

pxr = pytest.importorskip("pxr")
from pxr import Gf, Usd, UsdGeom, Vt  # noqa: E402

from viewer.gpu.png import read_png  # noqa: E402

BOX = [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1), (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)]
BOX_INDICES = [0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7]


def box(stage, path, scale=(1, 1, 1), at=(0, 0, 0)):
    m = UsdGeom.Mesh.Define(stage, path)
    m.CreatePointsAttr(Vt.Vec3fArray([Gf.Vec3f(*(c * s for c, s in zip(p, scale))) for p in BOX]))
    m.CreateFaceVertexCountsAttr([4] * 6)
    m.CreateFaceVertexIndicesAttr(BOX_INDICES)
    m.CreateSubdivisionSchemeAttr("catmullClark")
    if at != (0, 0, 0):
        UsdGeom.Xformable(m).AddTranslateOp().Set(Gf.Vec3d(*at))
    return m


def silhouette(path: Path):
    image = read_png(path).astype(int)
    background = image[0, 0]
    ys, xs = np.nonzero(np.abs(image - background).sum(axis=2) > 30)
    return xs, ys


def test_a_z_up_tall_box_renders_upright(tmp_path):
    stage = Usd.Stage.CreateNew(str(tmp_path / "tall.usda"))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    box(stage, "/Tall", scale=(0.5, 0.5, 3))
    stage.GetRootLayer().Save()
    assert main(["render", str(tmp_path / "tall.usda"), "--level", "1", "--size", "160x160", "--view", "20,5",
                 "-o", str(tmp_path / "tall.png")]) == 0
    xs, ys = silhouette(tmp_path / "tall.png")
    assert np.ptp(ys) > 2 * np.ptp(xs)          # taller than wide: standing, not lying on its side


def two_boxes(tmp_path, instancer=False) -> Path:
    stage = Usd.Stage.CreateNew(str(tmp_path / "two.usda"))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 0.5)
    UsdGeom.Xform.Define(stage, "/World")
    box(stage, "/World/Left", at=(-4, 0, 0))
    box(stage, "/World/Right", scale=(1, 1, 2), at=(4, 0, 0))
    if instancer:
        inst = UsdGeom.PointInstancer.Define(stage, "/World/Field")
        proto = UsdGeom.Xform.Define(stage, "/World/Field/Protos/Box")
        box(stage, "/World/Field/Protos/Box/Mesh")
        inst.CreatePrototypesRel().SetTargets([proto.GetPath()])
        inst.CreateProtoIndicesAttr([0, 0])
        inst.CreatePositionsAttr([Gf.Vec3f(0, 0, 5), Gf.Vec3f(0, 0, -5)])
    stage.GetRootLayer().Save()
    return tmp_path / "two.usda"


def test_render_draws_every_mesh_framed_together(tmp_path):
    path = two_boxes(tmp_path)
    assert main(["render", str(path), "--level", "1", "--size", "200x100", "--view", "0,0",
                 "-o", str(tmp_path / "two.png")]) == 0
    xs, ys = silhouette(tmp_path / "two.png")
    columns = np.unique(xs)
    assert columns.min() < 60 and columns.max() > 140          # a box on either side, both in the frame
    assert not np.isin(np.arange(90, 110), columns).any()      # and the gap between them
    # one mesh of it: --prim
    assert main(["render", str(path), "--prim", "/World/Right", "--level", "1", "--size", "200x100",
                 "--view", "0,0", "-o", str(tmp_path / "right.png")]) == 0
    xs, _ = silhouette(tmp_path / "right.png")
    assert 40 < xs.mean() < 160                                  # framed on its own


def test_refine_writes_every_mesh_at_its_prim_path_with_its_transform(tmp_path):
    path = two_boxes(tmp_path, instancer=True)
    out = tmp_path / "out.usda"
    assert main(["refine", str(path), "--level", "1", "-o", str(out)]) == 0
    stage = Usd.Stage.Open(str(out))
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    assert stage.GetRootLayer().pseudoRoot.HasInfo("metersPerUnit")
    assert UsdGeom.GetStageMetersPerUnit(stage) == 0.5
    meshes = {str(p.GetPath()): p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)}
    assert sorted(meshes) == ["/World/Field/Protos/Box/Mesh_0", "/World/Field/Protos/Box/Mesh_1",
                              "/World/Left", "/World/Right"]
    assert sum(len(UsdGeom.Mesh(p).GetFaceVertexCountsAttr().Get()) for p in meshes.values()) == 4 * 24
    # world positions: the refined mesh of each placed source mesh
    cache = UsdGeom.XformCache()
    centres = {}
    for name, p in meshes.items():
        local = np.array(UsdGeom.Mesh(p).GetPointsAttr().Get(), np.float64)
        m = np.array(cache.GetLocalToWorldTransform(p)).reshape(4, 4)
        world = (np.c_[local, np.ones(len(local))] @ m)[:, :3]
        centres[name] = world.mean(axis=0)
        if name == "/World/Right":
            assert np.ptp(world[:, 2]) > 1.5 * np.ptp(world[:, 0])   # its scale kept
    np.testing.assert_allclose(centres["/World/Left"], [-4, 0, 0], atol=1e-6)
    np.testing.assert_allclose(centres["/World/Right"], [4, 0, 0], atol=1e-6)
    np.testing.assert_allclose(centres["/World/Field/Protos/Box/Mesh_0"], [0, 0, 5], atol=1e-6)
    np.testing.assert_allclose(centres["/World/Field/Protos/Box/Mesh_1"], [0, 0, -5], atol=1e-6)


def test_refine_to_obj_writes_a_group_per_mesh(tmp_path):
    path = two_boxes(tmp_path)
    out = tmp_path / "out.obj"
    assert main(["refine", str(path), "--level", "1", "--normals", "blended", "-o", str(out)]) == 0
    lines = out.read_text().splitlines()
    assert [x for x in lines if x.startswith("o ")] == ["o /World/Left", "o /World/Right"]
    assert sum(x.startswith("f ") for x in lines) == 48
    assert sum(x.startswith("v ") for x in lines) == 2 * 26
    last_face = [x for x in lines if x.startswith("f ")][-1]
    assert max(int(t.split("/")[0]) for t in last_face.split()[1:]) <= 52


def test_one_mesh_commands_refuse_several_prims_and_limit_refuses_a_scene(tmp_path, capsys):
    path = two_boxes(tmp_path)
    assert main(["convert", str(path), "--prim", "/World/Left", "--prim", "/World/Right",
                 "-o", str(tmp_path / "x.obj")]) == 2
    assert "--prim is given 2 times" in capsys.readouterr().err
    assert main(["refine", str(path), "--level", "1", "-o", str(tmp_path / "x.obj"),
                 "--limit", str(tmp_path / "x.limit")]) == 2
    err = capsys.readouterr().err
    assert "--limit writes one mesh's limit" in err and err.count("\n") == 1
    assert not (tmp_path / "x.obj").exists() and not (tmp_path / "x.limit").exists()
    assert main(["refine", str(path), "--prim", "/World/Left", "--level", "1", "-o", str(tmp_path / "x.obj"),
                 "--limit", str(tmp_path / "x.limit")]) == 0
    assert len((tmp_path / "x.limit").read_text().splitlines()) == 26


def level1_faces(stage_path: Path) -> int:
    """The level-1 faces of every drawn subdividable mesh, counted from the file with usd-core alone:
    a Catmull-Clark face of n corners makes n, a Loop triangle 4; hole faces make none."""
    stage = Usd.Stage.Open(str(stage_path))
    total = 0
    for p in stage.Traverse(Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
        if not p.IsA(UsdGeom.Mesh):
            continue
        image = UsdGeom.Imageable(p)
        if image.ComputeVisibility() == UsdGeom.Tokens.invisible or image.ComputePurpose() not in (
                UsdGeom.Tokens.default_, UsdGeom.Tokens.render):
            continue
        mesh = UsdGeom.Mesh(p)
        scheme = mesh.GetSubdivisionSchemeAttr().Get()
        if scheme not in ("catmullClark", "loop"):
            continue
        counts = np.array(mesh.GetFaceVertexCountsAttr().Get())
        holes = np.array(mesh.GetHoleIndicesAttr().Get() or [], int)
        keep = np.ones(len(counts), bool)
        keep[holes] = False
        total += int(counts[keep].sum()) if scheme == "catmullClark" else 4 * int(keep.sum())
    return total


def test_every_shared_scene_refines_whole(shared_dir, tmp_path):
    folder = Path(shared_dir) / "data" / "usd-scenes"
    for path in sorted(folder.glob("*.usda")):
        out = tmp_path / f"{path.stem}.usda"
        assert main(["refine", str(path), "--level", "1", "-o", str(out)]) == 0, path.name
        stage = Usd.Stage.Open(str(out))
        faces = sum(len(UsdGeom.Mesh(p).GetFaceVertexCountsAttr().Get()) for p in stage.Traverse()
                    if p.IsA(UsdGeom.Mesh))
        assert faces == level1_faces(path), path.name
        source = Usd.Stage.Open(str(path))
        assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.GetStageUpAxis(source), path.name
        assert stage.GetRootLayer().pseudoRoot.HasInfo("metersPerUnit"), path.name
        assert UsdGeom.GetStageMetersPerUnit(stage) == UsdGeom.GetStageMetersPerUnit(source), path.name
        assert metadata_errors(out) == [], path.name
        # convert: the same prims at the same paths, the metadata authored
        converted = tmp_path / f"{path.stem}-converted.usda"
        assert main(["convert", str(path), "-o", str(converted)]) == 0, path.name
        again = Usd.Stage.Open(str(converted))
        assert ([str(p.GetPath()) for p in again.Traverse(Usd.TraverseInstanceProxies())]
                == [str(p.GetPath()) for p in source.Traverse(Usd.TraverseInstanceProxies())]), path.name
        assert UsdGeom.GetStageUpAxis(again) == UsdGeom.GetStageUpAxis(source), path.name
        assert metadata_errors(converted) == [], path.name


def metadata_errors(path: Path) -> list:
    """usd-core's StageMetadataChecker (upAxis, metersPerUnit, defaultPrim) on a written file."""
    validation = pytest.importorskip("pxr.UsdValidation")
    checker = validation.ValidationRegistry().GetOrLoadValidatorByName("usdGeomValidators:StageMetadataChecker")
    return [e.GetMessage() for e in checker.Validate(Usd.Stage.Open(str(path)))]


def test_convert_keeps_the_scene_as_authored(tmp_path, shared_dir):
    source = Path(shared_dir) / "data" / "usd-scenes" / "testUsdImagingGLPrimvarRefinement.usda"
    out = tmp_path / "out.usda"
    assert main(["convert", str(source), "-o", str(out)]) == 0
    a, b = Usd.Stage.Open(str(source)), Usd.Stage.Open(str(out))
    cache_a, cache_b = UsdGeom.XformCache(), UsdGeom.XformCache()
    meshes = [p for p in a.Traverse() if p.IsA(UsdGeom.Mesh)]
    assert len(meshes) == 4
    for p in meshes:
        q = b.GetPrimAtPath(p.GetPath())                                  # the same prim path
        assert q and q.IsA(UsdGeom.Mesh), p.GetPath()
        assert cache_a.GetLocalToWorldTransform(p) == cache_b.GetLocalToWorldTransform(q)
        names = {pv.GetName() for pv in UsdGeom.PrimvarsAPI(p).GetPrimvars()}
        assert names and names == {pv.GetName() for pv in UsdGeom.PrimvarsAPI(q).GetPrimvars()}
        for pv in UsdGeom.PrimvarsAPI(p).GetPrimvars():                   # displayColor, st, custom ones
            other = UsdGeom.PrimvarsAPI(q).GetPrimvar(pv.GetPrimvarName())
            assert other.Get() == pv.Get() and other.GetInterpolation() == pv.GetInterpolation()
    assert UsdGeom.GetStageUpAxis(b) == UsdGeom.GetStageUpAxis(a) == UsdGeom.Tokens.z
    assert b.GetRootLayer().pseudoRoot.HasInfo("metersPerUnit")
    assert metadata_errors(out) == []


def test_convert_narrowed_by_prim_keeps_the_path_to_it(tmp_path):
    path = two_boxes(tmp_path)
    out = tmp_path / "right.usdc"
    assert main(["convert", str(path), "--prim", "/World/Right", "-o", str(out)]) == 0
    stage = Usd.Stage.Open(str(out))
    assert [str(p.GetPath()) for p in stage.Traverse()] == ["/World", "/World/Right"]
    right = stage.GetPrimAtPath("/World/Right")
    assert np.array(UsdGeom.XformCache().GetLocalToWorldTransform(right))[3, 0] == 4
    assert UsdGeom.GetStageMetersPerUnit(stage) == 0.5


def test_every_usd_output_passes_the_stage_metadata_checker(tmp_path):
    path = two_boxes(tmp_path)
    outputs = []
    for args in (["refine", str(path), "--level", "1"], ["convert", str(path)],
                 ["refine", str(tmp_path / "box.obj"), "--level", "1"], ["convert", str(tmp_path / "box.obj")]):
        (tmp_path / "box.obj").write_text("".join(f"v {x} {y} {z}\n" for x, y, z in BOX) + "".join(
            "f " + " ".join(str(BOX_INDICES[4 * f + k] + 1) for k in range(4)) + "\n" for f in range(6)))
        out = tmp_path / f"out{len(outputs)}.usda"
        assert main([*args, "-o", str(out)]) == 0
        outputs.append(out)
    for out in outputs:
        assert metadata_errors(out) == [], out.read_text()[:400]


def test_metrics_reports_every_mesh_and_the_total(tmp_path, capsys):
    import json
    path = two_boxes(tmp_path)
    assert main(["metrics", str(path), "--level", "2", "--json", str(tmp_path / "m.json")]) == 0
    report = capsys.readouterr().out
    assert f"{path}:/World/Left" in report and f"{path}:/World/Right" in report
    assert "total of 2 meshes" in report.splitlines()[-1]
    data = json.loads((tmp_path / "m.json").read_text())
    assert [m["mesh"] for m in data["meshes"]] == [f"{path}:/World/Left", f"{path}:/World/Right"]
    assert data["total"]["vertices"] == sum(m["vertices"] for m in data["meshes"]) == 2 * 98
    assert main(["metrics", str(path), "--prim", "/World/Left", "--level", "2"]) == 0
    assert "total" not in capsys.readouterr().out


@pytest.mark.parametrize("text", ['#usda 1.0\ndef Mesh "A" {\n  point3f[] points = [(1,2',
                                  '#usda 1.0\ndef Mesh "A" {\n  int[] faceVertexCounts = [4\n',
                                  '#usda 1.0\n(\n'])
def test_usd_parse_errors_are_one_line_in_plain_words(tmp_path, capsys, text):
    path = tmp_path / "cut.usda"
    path.write_text(text)
    assert main(["render", str(path), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"semisharp: {path}: cannot read as USD: line ")
    for internal in ("pxrInternal", "pxrReserved", "pegtl", "Sdf_", "::", "at ''"):
        assert internal not in err, err


def test_the_unit_of_an_obj_is_centimetres_unless_given(tmp_path, capsys):
    obj = tmp_path / "box.obj"
    obj.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in BOX) + "".join(
        "f " + " ".join(str(BOX_INDICES[4 * f + k] + 1) for k in range(4)) + "\n" for f in range(6)))
    for args, unit in (([], 0.01), (["--meters-per-unit", "0.3048"], 0.3048)):
        for command in (["convert", str(obj)], ["refine", str(obj), "--level", "1"]):
            out = tmp_path / "out.usda"
            assert main([*command, *args, "-o", str(out)]) == 0
            assert UsdGeom.GetStageMetersPerUnit(Usd.Stage.Open(str(out))) == pytest.approx(unit, rel=1e-12)
    stage = two_boxes(tmp_path)
    assert main(["refine", str(stage), "--level", "1", "--meters-per-unit", "1", "-o", str(tmp_path / "x.usda")]) == 2
    assert "a USD stage says its own" in capsys.readouterr().err
    assert main(["convert", str(obj), "--meters-per-unit", "0", "-o", str(tmp_path / "y.usda")]) == 2
    assert "positive number" in capsys.readouterr().err
    assert not (tmp_path / "x.usda").exists() and not (tmp_path / "y.usda").exists()
