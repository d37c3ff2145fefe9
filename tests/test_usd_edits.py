"""A scene's edits as a USD layer of their own (viewer.mesh.usd_edits): NAME.edits.usda sublayers
the stage, holds overs for the edited meshes' points, creases, corners and holes, opens as the
edited scene, and the stage's files keep every byte."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from viewer.errors import SemisharpError

pytest.importorskip("pxr")
from pxr import Gf, Sdf, Usd, UsdGeom, Vt  # noqa: E402

from helpers.meshes import cube as cube_mesh  # noqa: E402
from viewer.mesh.scene import read_scene  # noqa: E402
from viewer.mesh.usd_edits import edits_path, is_edits_layer, write_edits, write_flattened_edits  # noqa: E402


def define_cube(stage, path, at=(0, 0, 0), scale=1.0):
    m = cube_mesh()
    usd = UsdGeom.Mesh.Define(stage, path)
    usd.CreatePointsAttr(Vt.Vec3fArray([Gf.Vec3f(*p) for p in m.positions.tolist()]))
    usd.CreateFaceVertexCountsAttr(np.diff(m.face_offsets).tolist())
    usd.CreateFaceVertexIndicesAttr(m.face_indices.tolist())
    usd.CreateSubdivisionSchemeAttr("catmullClark")
    usd.CreateCreaseIndicesAttr([0, 1])
    usd.CreateCreaseLengthsAttr([2])
    usd.CreateCreaseSharpnessesAttr([2.0])
    UsdGeom.PrimvarsAPI(usd).CreatePrimvar("displayColor", Sdf.ValueTypeNames.Color3fArray).Set([Gf.Vec3f(1, 0, 0)])
    x = UsdGeom.Xformable(usd)
    x.AddTranslateOp().Set(Gf.Vec3d(*at))
    x.AddScaleOp().Set(Gf.Vec3f(scale, scale, scale))
    return usd


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "set.usda"
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.Xform.Define(stage, "/Set")
    define_cube(stage, "/Set/A")
    define_cube(stage, "/Set/B", at=(5, 0, 0), scale=2.0)
    stage.SetDefaultPrim(stage.GetPrimAtPath("/Set"))
    stage.GetRootLayer().Save()
    return path


def edit_b(scene):
    b = scene.meshes[1]
    m = b.mesh
    moved = m.positions.copy()
    moved[3] += (0.1, 0.2, 1.0 / 3.0)                    # not a float32 value: doublePoints
    edited = replace(m, positions=moved, crease_edges=np.array([[0, 1], [1, 2]]),
                     crease_sharpness=np.array([2.0, 4.5], np.float32),
                     vertex_sharpness=np.where(np.arange(m.num_vertices) == 6, 3.0, 0.0).astype(np.float32),
                     holes=np.array([2]))
    return b, edited


def test_the_edits_layer_opens_as_the_edited_scene_and_the_stage_is_untouched(scene_file):
    before = scene_file.read_bytes()
    scene = read_scene(scene_file, notify=None)
    b, edited = edit_b(scene)
    out = write_edits(scene_file, [(b, edited)])
    assert out == scene_file.with_name("set.edits.usda") == edits_path(scene_file)
    assert scene_file.read_bytes() == before
    assert is_edits_layer(out) and not is_edits_layer(scene_file)
    layer = Sdf.Layer.FindOrOpen(str(out))
    assert list(layer.subLayerPaths) == ["./set.usda"]
    spec = layer.GetPrimAtPath("/Set/B")
    assert spec.specifier == Sdf.SpecifierOver
    assert sorted(spec.attributes.keys()) == sorted([
        "points", "extent", "semisharp:doublePoints", "creaseIndices", "creaseLengths", "creaseSharpnesses",
        "cornerIndices", "cornerSharpnesses", "holeIndices"])
    assert layer.GetPrimAtPath("/Set/A") is None                 # an unedited mesh: no opinion
    again = read_scene(out, notify=None)
    assert [m.path for m in again.meshes] == ["/Set/A", "/Set/B"]
    a0, b1 = again.meshes
    np.testing.assert_array_equal(a0.mesh.positions, scene.meshes[0].mesh.positions)
    np.testing.assert_allclose(b1.mesh.positions, edited.positions, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(b1.mesh.crease_edges, edited.crease_edges)
    np.testing.assert_array_equal(b1.mesh.crease_sharpness, edited.crease_sharpness)
    np.testing.assert_array_equal(b1.mesh.vertex_sharpness, edited.vertex_sharpness)
    np.testing.assert_array_equal(b1.mesh.holes, edited.holes)
    np.testing.assert_array_equal(b1.mesh.face_indices, edited.face_indices)
    assert again.up_axis == "z" and again.meters_per_unit == 0.01
    stage = Usd.Stage.Open(str(out))                             # everything else from the stage below
    assert UsdGeom.PrimvarsAPI(stage.GetPrimAtPath("/Set/B")).GetPrimvar("displayColor").Get()[0] == Gf.Vec3f(1, 0, 0)
    assert stage.GetDefaultPrim().GetPath() == Sdf.Path("/Set")
    assert layer.pseudoRoot.GetInfo("upAxis") == "Z" and layer.pseudoRoot.GetInfo("metersPerUnit") == 0.01
    checker = pytest.importorskip("pxr.UsdValidation").ValidationRegistry().GetOrLoadValidatorByName(
        "usdGeomValidators:StageMetadataChecker")
    assert [e.GetMessage() for e in checker.Validate(stage)] == []


def test_saving_again_into_the_edits_layer_keeps_the_other_meshes_edits(scene_file):
    scene = read_scene(scene_file, notify=None)
    b, edited = edit_b(scene)
    out = write_edits(scene_file, [(b, edited)])
    before = scene_file.read_bytes()
    reopened = read_scene(out, notify=None)
    a = reopened.meshes[0]
    a_edited = replace(a.mesh, crease_edges=np.zeros((0, 2), np.int64), crease_sharpness=np.zeros(0, np.float32))
    assert edits_path(out) == out
    assert write_edits(out, [(a, a_edited)]) == out
    assert scene_file.read_bytes() == before
    third = read_scene(out, notify=None)
    assert len(third.meshes[0].mesh.crease_edges) == 0                        # the original's crease replaced
    np.testing.assert_array_equal(third.meshes[1].mesh.holes, [2])            # B's edits kept
    assert list(Sdf.Layer.FindOrOpen(str(out)).subLayerPaths) == ["./set.usda"]


def test_instances_are_refused_and_other_files_are_not_overwritten(scene_file, tmp_path):
    scene = read_scene(scene_file, notify=None)
    instance = replace(scene.meshes[0], instancer="/Set/Instancer")
    with pytest.raises(SemisharpError, match="instance of /Set/Instancer"):
        write_edits(scene_file, [(instance, instance.mesh)])
    assert not edits_path(scene_file).exists()
    (tmp_path / "mine.usda").write_text("#usda 1.0\n")
    with pytest.raises(SemisharpError, match="not an edits layer"):
        write_edits(scene_file, [(scene.meshes[0], scene.meshes[0].mesh)], tmp_path / "mine.usda")
    assert (tmp_path / "mine.usda").read_text() == "#usda 1.0\n"


def test_save_as_writes_one_flattened_stage_with_the_edits(scene_file, tmp_path):
    scene = read_scene(scene_file, notify=None)
    b, edited = edit_b(scene)
    out = tmp_path / "flat.usdc"
    write_flattened_edits(scene_file, [(b, edited)], out)
    layer = Sdf.Layer.FindOrOpen(str(out))
    assert list(layer.subLayerPaths) == []
    flat = read_scene(out, notify=None)
    np.testing.assert_allclose(flat.meshes[1].mesh.positions, edited.positions, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(flat.meshes[1].mesh.holes, [2])
    assert flat.up_axis == "z" and flat.meters_per_unit == 0.01
    # from an edits layer too
    edits = write_edits(scene_file, [(b, edited)])
    a = read_scene(edits, notify=None).meshes[0]
    write_flattened_edits(edits, [(a, replace(a.mesh, holes=np.array([0])))], tmp_path / "flat2.usda")
    both = read_scene(tmp_path / "flat2.usda", notify=None)
    np.testing.assert_array_equal(both.meshes[0].mesh.holes, [0])
    np.testing.assert_array_equal(both.meshes[1].mesh.holes, [2])
