"""A USD file as a scene (viewer.mesh.scene): every drawn mesh, placed, instances sharing a prototype."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from viewer.errors import SemisharpError

pxr = pytest.importorskip("pxr")
from pxr import Gf, Sdf, Usd, UsdGeom, Vt  # noqa: E402

from viewer.mesh.scene import read_scene  # noqa: E402
from viewer.mesh.usd import read_usd  # noqa: E402

from helpers.meshes import CUBE_F, CUBE_P  # noqa: E402

# the cube of helpers.meshes as USD's counts and flat indices
CUBE_POINTS = CUBE_P
CUBE_COUNTS = [len(f) for f in CUBE_F]
CUBE_INDICES = [i for f in CUBE_F for i in f]


def cube(stage, path, scheme="catmullClark"):
    m = UsdGeom.Mesh.Define(stage, path)
    m.CreatePointsAttr(Vt.Vec3fArray([Gf.Vec3f(*p) for p in CUBE_POINTS]))
    m.CreateFaceVertexCountsAttr(CUBE_COUNTS)
    m.CreateFaceVertexIndicesAttr(CUBE_INDICES)
    m.CreateSubdivisionSchemeAttr(scheme)
    return m


def translate(prim, x, y, z):
    UsdGeom.Xformable(prim).AddTranslateOp().Set(Gf.Vec3d(x, y, z))


def notes():
    got = []
    return got, got.append


def test_every_drawn_mesh_is_in_the_scene_placed_in_the_world(tmp_path):
    stage = Usd.Stage.CreateNew(str(tmp_path / "s.usda"))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 0.5)
    UsdGeom.Xform.Define(stage, "/World")
    a = cube(stage, "/World/A")
    translate(a.GetPrim(), 10, 0, 0)
    cube(stage, "/World/B")
    UsdGeom.Imageable(cube(stage, "/World/Hidden")).MakeInvisible()
    cube(stage, "/World/Guide").CreatePurposeAttr(UsdGeom.Tokens.guide)
    cube(stage, "/World/Proxy").CreatePurposeAttr(UsdGeom.Tokens.proxy)
    cube(stage, "/World/Render").CreatePurposeAttr(UsdGeom.Tokens.render)
    cube(stage, "/World/Off").GetPrim().SetActive(False)
    cube(stage, "/World/Flat", scheme="none")
    stage.GetRootLayer().Save()
    got, note = notes()
    scene = read_scene(tmp_path / "s.usda", notify=note)
    assert [m.path for m in scene.meshes] == ["/World/A", "/World/B", "/World/Render"]
    assert scene.num_faces == 18
    assert scene.up_axis == "z" and scene.meters_per_unit == 0.5
    np.testing.assert_array_equal(scene.meshes[0].mesh.positions, np.array(CUBE_POINTS, float) + [10, 0, 0])
    assert scene.skipped == (("/World/Flat", "subdivisionScheme none"),)
    assert len(got) == 1 and "/World/Flat" in got[0]
    # each mesh as read_usd reads it alone
    for m in scene.meshes:
        alone = read_usd(tmp_path / "s.usda", prim=m.path, notify=None)
        np.testing.assert_array_equal(alone.positions, m.mesh.positions)
        np.testing.assert_array_equal(alone.face_indices, m.mesh.face_indices)
    # --scheme takes the none mesh too
    assert "/World/Flat" in [m.path for m in read_scene(tmp_path / "s.usda", scheme="catmark", notify=None).meshes]


def test_prims_narrow_the_scene_by_path_prefix(tmp_path):
    stage = Usd.Stage.CreateNew(str(tmp_path / "s.usda"))
    cube(stage, "/World/Left/A")
    cube(stage, "/World/Left/B")
    cube(stage, "/World/Right/C")
    stage.GetRootLayer().Save()
    assert [m.path for m in read_scene(tmp_path / "s.usda", prims=["/World/Left"], notify=None).meshes] == [
        "/World/Left/A", "/World/Left/B"]
    assert [m.path for m in read_scene(tmp_path / "s.usda", prims=["/World/Right/C", "/World/Left/B"],
                                       notify=None).meshes] == ["/World/Left/B", "/World/Right/C"]
    with pytest.raises(SemisharpError, match="no prim /Nope"):
        read_scene(tmp_path / "s.usda", prims=["/Nope"], notify=None)
    with pytest.raises(SemisharpError, match="absolute prim path"):
        read_scene(tmp_path / "s.usda", prims=["World"], notify=None)


def test_a_mesh_that_does_not_read_is_left_out_and_the_rest_go_on(tmp_path):
    stage = Usd.Stage.CreateNew(str(tmp_path / "s.usda"))
    bad = cube(stage, "/Bad")
    bad.CreateFaceVertexIndicesAttr([0, 0, 2, 1] + CUBE_INDICES[4:])
    cube(stage, "/Good")
    stage.GetRootLayer().Save()
    got, note = notes()
    scene = read_scene(tmp_path / "s.usda", notify=note)
    assert [m.path for m in scene.meshes] == ["/Good"]
    assert scene.skipped[0][0] == "/Bad" and "repeats vertex 0" in scene.skipped[0][1]
    assert "\n" not in got[0]


def test_a_scene_with_nothing_to_subdivide_is_one_line(tmp_path):
    stage = Usd.Stage.CreateNew(str(tmp_path / "s.usda"))
    cube(stage, "/A", scheme="bilinear")
    stage.GetRootLayer().Save()
    with pytest.raises(SemisharpError, match=r"no subdividable mesh \(its meshes: /A \(bilinear\).*--scheme"):
        read_scene(tmp_path / "s.usda", notify=None)
    UsdGeom.Imageable(cube(stage, "/Hidden")).MakeInvisible()
    stage.GetRootLayer().Save()
    with pytest.raises(SemisharpError, match=r"no drawn UsdGeomMesh in the scene \(1 invisible or guide: /Hidden\)"):
        read_scene(tmp_path / "s.usda", notify=None)
    with pytest.raises(SemisharpError, match=r"s.usda:/Bad: face 0 repeats vertex 0"):
        bad = cube(stage, "/Bad")
        bad.CreateFaceVertexIndicesAttr([0, 0, 2, 1] + CUBE_INDICES[4:])
        stage.GetRootLayer().Save()
        read_scene(tmp_path / "s.usda", notify=None)


def test_native_instances_share_one_prototype_each_placed(tmp_path):
    stage = Usd.Stage.CreateNew(str(tmp_path / "s.usda"))
    UsdGeom.Xform.Define(stage, "/Proto")
    cube(stage, "/Proto/Geom")
    stage.GetPrimAtPath("/Proto").SetSpecifier(Sdf.SpecifierClass)
    for k in range(3):
        inst = UsdGeom.Xform.Define(stage, f"/Inst{k}")
        inst.GetPrim().GetReferences().AddInternalReference("/Proto")
        inst.GetPrim().SetInstanceable(True)
        translate(inst.GetPrim(), 5 * k, 0, 0)
    stage.GetRootLayer().Save()
    scene = read_scene(tmp_path / "s.usda", notify=None)
    assert [m.path for m in scene.meshes] == ["/Inst0/Geom", "/Inst1/Geom", "/Inst2/Geom"]
    assert len(scene.prototypes()) == 1
    assert [m.instancer for m in scene.meshes] == ["/Inst0", "/Inst1", "/Inst2"]
    for k, m in enumerate(scene.meshes):
        np.testing.assert_allclose(m.mesh.positions, np.array(CUBE_POINTS, float) + [5 * k, 0, 0])


def test_point_instancer_instances_are_drawn_with_their_transforms(tmp_path):
    stage = Usd.Stage.CreateNew(str(tmp_path / "s.usda"))
    inst = UsdGeom.PointInstancer.Define(stage, "/Field")
    translate(inst.GetPrim(), 0, 0, 100)
    proto = UsdGeom.Xform.Define(stage, "/Field/Protos/Box")
    UsdGeom.Xformable(proto).AddScaleOp().Set(Gf.Vec3f(2, 2, 2))       # the prototype root's own transform
    cube(stage, "/Field/Protos/Box/Mesh")
    inst.CreatePrototypesRel().SetTargets([proto.GetPath()])
    inst.CreateProtoIndicesAttr([0, 0, 0, 0])
    inst.CreatePositionsAttr([Gf.Vec3f(10 * k, 0, 0) for k in range(4)])
    inst.CreateScalesAttr([Gf.Vec3f(1, 1, 1), Gf.Vec3f(1, 1, 1), Gf.Vec3f(1, 1, 1), Gf.Vec3f(-1, 1, 1)])
    stage.GetRootLayer().Save()
    scene = read_scene(tmp_path / "s.usda", notify=None)
    assert [m.path for m in scene.meshes] == [f"/Field/Protos/Box/Mesh[{k}]" for k in range(4)]
    assert len(scene.prototypes()) == 1 and {m.instancer for m in scene.meshes} == {"/Field"}
    for k, m in enumerate(scene.meshes):
        sx = -1 if k == 3 else 1
        want = np.array(CUBE_POINTS, float) * 2 * [sx, 1, 1] + [10 * k, 0, 100]
        np.testing.assert_allclose(m.mesh.positions, want, atol=1e-12)
    # the mirrored instance's faces are flipped so that they still face out
    from viewer.mesh.usd import flipped_faces
    np.testing.assert_array_equal(scene.meshes[3].mesh.face_indices,
                                  flipped_faces(scene.meshes[0].mesh.face_offsets, scene.meshes[0].mesh.face_indices))


def test_visibility_is_read_at_the_time_asked(tmp_path):
    stage = Usd.Stage.CreateNew(str(tmp_path / "s.usda"))
    cube(stage, "/A")
    blink = cube(stage, "/Blink")
    vis = UsdGeom.Imageable(blink).CreateVisibilityAttr()
    vis.Set(UsdGeom.Tokens.inherited, 1)
    vis.Set(UsdGeom.Tokens.invisible, 2)
    stage.GetRootLayer().Save()
    assert len(read_scene(tmp_path / "s.usda", time=1, notify=None).meshes) == 2
    assert len(read_scene(tmp_path / "s.usda", time=2, notify=None).meshes) == 1


SHARED_SCENES = {      # file: (meshes, level-0 faces, up axis)
    "ComplexSet.usda": (10, 55, "z"),
    "Cube.usda": (1, 6, "z"),
    "CubeWithHoles.usda": (1, 6, "z"),
    "MeshWithCreases.usda": (1, 434, "y"),
    "catmark_and_smooth_tris.usda": (2, 160, "z"),
    "lefthandedMesh.usda": (1, 434, "z"),
    "meshQuadrangulation.usda": (3, 15, "z"),
    "teapot.usda": (2, 8028, "y"),
    "testUsdImagingGLPrimvarRefinement.usda": (4, 54, "z"),
}


def test_every_shared_scene_reads_whole(shared_dir):
    folder = Path(shared_dir) / "data" / "usd-scenes"
    found = sorted(p.name for p in folder.iterdir() if p.suffix in (".usd", ".usda", ".usdc", ".usdz"))
    assert found == sorted(SHARED_SCENES)
    for name, (count, faces, up) in SHARED_SCENES.items():
        scene = read_scene(folder / name, notify=None)
        assert (len(scene.meshes), scene.num_faces, scene.up_axis) == (count, faces, up), name
        assert len({m.path for m in scene.meshes}) == count
