"""viewer/mesh/usd.py and viewer/mesh/io.py: USD subdivision meshes read and written with usd-core.

Every stage is built here in code; each mesh read is compared with the equivalent OBJ with t tags
(positions, faces, every sharpness, the tags), bit for bit, and so is its refinement.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

pxr = pytest.importorskip("pxr", reason="usd-core is not installed (pip install semisharp[usd])")
from pxr import Gf, Sdf, Usd, UsdGeom, Vt  # noqa: E402

from conftest import TEST_DATA  # noqa: E402
from helpers.compare import assert_same_mesh  # noqa: E402
from helpers.meshes import DEGENERATE  # noqa: E402
from viewer.api import refine  # noqa: E402
from viewer.errors import SemisharpError  # noqa: E402
from viewer.mesh.io import read_mesh, write_mesh  # noqa: E402
from viewer.mesh.obj import format_obj, read_obj  # noqa: E402
from viewer.mesh.usd import format_usd_stage, read_usd, write_usd  # noqa: E402
from viewer.options import Options  # noqa: E402

# a cube: the 8 corners of [-1, 1]^3 and 6 outward (counter-clockwise, right-handed) quads
CUBE_POINTS = [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1), (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)]
CUBE_FACES = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [3, 0, 4, 7]]
# three creases of several lengths: 0-1-2 (2 edges), 4-5-6-7 (3 edges), 3-7 (1 edge)
CREASE_INDICES = [0, 1, 2, 4, 5, 6, 7, 3, 7]
CREASE_LENGTHS = [3, 4, 2]


def assert_same_refinement(a, b, level=2, options_b=None):
    options = Options(level=level)
    ra = refine(a, options, normals="blended")
    rb = refine(b, options_b or options, normals="blended")
    for name in ("positions", "limit_positions", "limit_normals", "vertex_sectors", "rules", "face_offsets",
                 "face_indices", "corner_normals"):
        x, y = getattr(ra, name), getattr(rb, name)
        assert x.shape == y.shape and x.tobytes() == y.tobytes(), name


def obj(tmp_path, text, name="expected.obj"):
    path = tmp_path / name
    path.write_text(text)
    return read_obj(path)


def obj_text(points, faces, tags=()):
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in np.asarray(points, np.float64).tolist()]
    lines += ["f " + " ".join(str(v + 1) for v in f) for f in faces]
    return "\n".join(lines + list(tags)) + "\n"


def define_mesh(stage, path, points=CUBE_POINTS, faces=CUBE_FACES, **attrs):
    """A UsdGeomMesh at ``path``; attrs: attribute name (as in the schema) -> value."""
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr(Vt.Vec3fArray([Gf.Vec3f(*map(float, p)) for p in points]))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([len(f) for f in faces]))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray([v for f in faces for v in f]))
    for name, value in attrs.items():
        mesh.GetPrim().GetAttribute(name).Set(value)
    return mesh


def save(tmp_path, build, name="scene.usda") -> Path:
    path = tmp_path / name
    stage = Usd.Stage.CreateNew(str(path))
    build(stage)
    stage.GetRootLayer().Save()
    return path


def notes_of(path, **kw):
    notes = []
    mesh = read_usd(path, notify=notes.append, **kw)
    return mesh, notes


# ---------------------------------------------------------------------------------------------
# the cube with creases of several lengths, corners and a hole equals its tagged OBJ

CUBE_TAGS = [
    # chain 0-1-2 at 2.5, chain 4-5-6-7 at 1 (per crease) or 2, 1 / 0.1, 10, 0.3 (per edge)
    "t corner 1/1/0 0 3", "t corner 1/1/0 6 1.5", "t hole 1/0/0 5",
    "t interpolateboundary 1/0/0 2", "t smoothtriangles 0/0/1 smooth",
]


@pytest.mark.parametrize("per", ["crease", "edge"])
def test_cube_with_creases_corners_and_a_hole_equals_the_tagged_obj(tmp_path, per):
    if per == "crease":
        sharpness = [2.5, 1.0, 0.3]
        creases = ["t crease 2/1/0 0 1 2.5", "t crease 2/1/0 1 2 2.5", "t crease 2/1/0 4 5 1",
                   "t crease 2/1/0 5 6 1", "t crease 2/1/0 6 7 1", "t crease 2/1/0 3 7 0.3"]
    else:
        sharpness = [2.5, 2.0, 1.0, 0.1, 10.0, 0.3]
        creases = ["t crease 2/1/0 0 1 2.5", "t crease 2/1/0 1 2 2", "t crease 2/1/0 4 5 1",
                   "t crease 2/1/0 5 6 0.1", "t crease 2/1/0 6 7 10", "t crease 2/1/0 3 7 0.3"]
    path = save(tmp_path, lambda stage: define_mesh(
        stage, "/World/Cube", creaseIndices=Vt.IntArray(CREASE_INDICES), creaseLengths=Vt.IntArray(CREASE_LENGTHS),
        creaseSharpnesses=Vt.FloatArray(sharpness), cornerIndices=Vt.IntArray([0, 6]),
        cornerSharpnesses=Vt.FloatArray([3.0, 1.5]), holeIndices=Vt.IntArray([5]),
        interpolateBoundary="edgeOnly", triangleSubdivisionRule="smooth"))
    mesh = read_mesh(path)
    expected = obj(tmp_path, obj_text(CUBE_POINTS, CUBE_FACES, creases + CUBE_TAGS))
    assert_same_mesh(mesh, expected, scheme=True)
    assert mesh.crease_sharpness.dtype == np.float32
    assert mesh.source == f"{path}:/World/Cube" and mesh.face_lines is None
    assert_same_refinement(mesh, expected)


def test_untagged_cube_reads_without_tags_and_refines_like_the_obj(tmp_path):
    path = save(tmp_path, lambda stage: define_mesh(stage, "/Cube"), "cube.usdc")
    mesh = read_mesh(path)
    expected = obj(tmp_path, obj_text(CUBE_POINTS, CUBE_FACES))
    assert_same_mesh(mesh, expected, scheme=True)
    assert (mesh.interpolate_boundary, mesh.smooth_triangles, mesh.crease_method) == (None, None, None)
    assert_same_refinement(mesh, expected, level=3)


def test_the_last_crease_of_an_edge_wins_and_zero_is_smooth(tmp_path):
    path = save(tmp_path, lambda stage: define_mesh(
        stage, "/Cube", creaseIndices=Vt.IntArray([0, 1, 2, 1, 0, 4, 5]), creaseLengths=Vt.IntArray([3, 2, 2]),
        creaseSharpnesses=Vt.FloatArray([4, 7, 0])))
    mesh = read_mesh(path)
    assert mesh.crease_edges.tolist() == [[0, 1], [1, 2]]           # 4-5 at 0 is smooth: not stored
    assert mesh.crease_sharpness.tolist() == [7.0, 4.0]             # 1-0 named again at 7 wins over 4


# ---------------------------------------------------------------------------------------------
# winding, transforms, composition, time

def flipped(faces):
    """Each face's winding reversed, its first vertex kept (as OpenSubdiv reads leftHanded)."""
    return [[f[0]] + f[:0:-1] for f in faces]


def test_left_handed_winding_is_flipped(tmp_path):
    left_faces = flipped(CUBE_FACES)           # the same cube, authored clockwise
    path = save(tmp_path, lambda stage: define_mesh(
        stage, "/Cube", faces=left_faces, orientation="leftHanded",
        creaseIndices=Vt.IntArray([0, 1, 2]), creaseLengths=Vt.IntArray([3]), creaseSharpnesses=Vt.FloatArray([2])))
    mesh = read_mesh(path)
    expected = obj(tmp_path, obj_text(CUBE_POINTS, CUBE_FACES, ["t crease 2/1/0 0 1 2", "t crease 2/1/0 1 2 2"]))
    assert_same_mesh(mesh, expected, scheme=True)
    assert_same_refinement(mesh, expected)
    # the same faces read right-handed are the inside-out cube
    right = save(tmp_path, lambda stage: define_mesh(stage, "/Cube", faces=left_faces), "right.usda")
    assert read_mesh(right).face_indices.tolist() == [v for f in left_faces for v in f]


def test_a_referenced_and_transformed_prim_is_read_in_world_space(tmp_path):
    def asset(stage):
        UsdGeom.Xform.Define(stage, "/Asset")
        body = define_mesh(stage, "/Asset/Body", cornerIndices=Vt.IntArray([2]), cornerSharpnesses=Vt.FloatArray([5]))
        UsdGeom.Xformable(body).AddScaleOp().Set(Gf.Vec3f(2, 2, 2))
        stage.SetDefaultPrim(stage.GetPrimAtPath("/Asset"))
    save(tmp_path, asset, "asset.usda")

    def scene(stage):
        world = UsdGeom.Xform.Define(stage, "/World")
        world.AddTranslateOp().Set(Gf.Vec3d(1, 2, 3))
        thing = UsdGeom.Xform.Define(stage, "/World/Thing")
        thing.GetPrim().GetReferences().AddReference("./asset.usda")
        thing.AddTranslateOp().Set(Gf.Vec3d(0.5, 0, 0))
    path = save(tmp_path, scene, "scene.usda")
    mesh, notes = notes_of(path)
    assert notes == []
    world = np.asarray(CUBE_POINTS, np.float64) * 2 + [1.5, 2, 3]
    expected = obj(tmp_path, obj_text(world, CUBE_FACES, ["t corner 1/1/0 2 5"]))
    assert_same_mesh(mesh, expected, scheme=True)
    assert mesh.source.endswith("scene.usda:/World/Thing/Body")
    assert_same_refinement(mesh, expected)


def test_rotation_is_applied_and_a_mirror_flips_the_winding(tmp_path):
    def build(stage):
        turned = define_mesh(stage, "/Turned")
        UsdGeom.Xformable(turned).AddRotateZOp().Set(90.0)
        mirrored = define_mesh(stage, "/Mirrored")
        UsdGeom.Xformable(mirrored).AddScaleOp().Set(Gf.Vec3f(-1, 1, 1))
    path = save(tmp_path, build)
    cube = np.asarray(CUBE_POINTS, np.float64)
    turned = read_usd(path, prim="/Turned", notify=None)
    np.testing.assert_allclose(turned.positions, np.stack([-cube[:, 1], cube[:, 0], cube[:, 2]], 1), atol=1e-12)
    assert turned.face_indices.tolist() == [v for f in CUBE_FACES for v in f]
    mirrored = read_usd(path, prim="/Mirrored", notify=None)
    assert mirrored.positions.tolist() == (cube * [-1, 1, 1]).tolist()
    # mirrored, the outward faces wind the other way: flipped, they stay outward
    assert mirrored.face_indices.tolist() == [v for f in flipped(CUBE_FACES) for v in f]


def test_payloads_and_the_authored_variant_are_composed(tmp_path):
    square = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]

    def asset(stage):
        root = UsdGeom.Xform.Define(stage, "/Prop").GetPrim()
        stage.SetDefaultPrim(root)
        vset = root.GetVariantSets().AddVariantSet("shape")
        for name in ("cube", "square"):
            vset.AddVariant(name)
            vset.SetVariantSelection(name)
            with vset.GetVariantEditContext():
                if name == "cube":
                    define_mesh(stage, "/Prop/Shape")
                else:
                    define_mesh(stage, "/Prop/Shape", points=square, faces=[[0, 1, 2, 3]],
                                cornerIndices=Vt.IntArray([1]), cornerSharpnesses=Vt.FloatArray([0.25]))
        vset.SetVariantSelection("cube")
    save(tmp_path, asset, "prop.usda")

    def scene(stage):
        prim = stage.DefinePrim("/World/Prop")
        prim.GetPayloads().AddPayload("./prop.usda")
        prim.GetVariantSets().GetVariantSet("shape").SetVariantSelection("square")
    mesh = read_mesh(save(tmp_path, scene))
    assert_same_mesh(mesh, obj(tmp_path, obj_text(square, [[0, 1, 2, 3]], ["t corner 1/1/0 1 0.25"])), scheme=True)
    # without the scene's selection the asset's own one (cube) is read
    assert read_mesh(tmp_path / "prop.usda").num_vertices == 8


def test_animated_points_are_read_at_the_time_asked(tmp_path):
    low = np.asarray(CUBE_POINTS, np.float64)

    def build(stage):
        mesh = define_mesh(stage, "/Wave")
        points = mesh.GetPointsAttr()
        points.Clear()
        points.Set(Vt.Vec3fArray([Gf.Vec3f(*p) for p in low.tolist()]), 1.0)
        points.Set(Vt.Vec3fArray([Gf.Vec3f(*p) for p in (low * 3).tolist()]), 3.0)
    path = save(tmp_path, build)
    at2 = read_mesh(path, time=2.0)
    assert at2.positions.tolist() == (low * 2).tolist()
    assert read_mesh(path, time=3).positions.tolist() == (low * 3).tolist()
    assert read_mesh(path, time=10).positions.tolist() == (low * 3).tolist()   # held after the last sample
    # no default value: the first sample, and a note says so
    first, notes = notes_of(path)
    assert first.positions.tolist() == low.tolist()
    assert len(notes) == 1 and "read at time 1" in notes[0] and "--time" in notes[0] and "/Wave" in notes[0]
    assert_same_mesh(at2, obj(tmp_path, obj_text(low * 2, CUBE_FACES)), scheme=True)

    # the stage's startTimeCode, where authored; a default value, where there is one
    stage = Usd.Stage.Open(str(path))
    stage.SetStartTimeCode(3)
    stage.GetRootLayer().Save()
    del stage
    started, notes = notes_of(path)
    assert started.positions.tolist() == (low * 3).tolist() and "startTimeCode" in notes[0]

    def with_default(stage):
        mesh = define_mesh(stage, "/Wave")
        mesh.GetPointsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(*p) for p in (low * 5).tolist()]), 1.0)
    both = save(tmp_path, with_default, "both.usda")
    mesh, notes = notes_of(both)
    assert mesh.positions.tolist() == low.tolist() and notes == []
    assert read_mesh(both, time=1).positions.tolist() == (low * 5).tolist()


# ---------------------------------------------------------------------------------------------
# several meshes

def test_several_meshes_the_first_subdividable_one_is_read_and_the_others_named(tmp_path):
    def build(stage):
        define_mesh(stage, "/World/Proxy", subdivisionScheme="none")
        define_mesh(stage, "/World/Body", cornerIndices=Vt.IntArray([1]), cornerSharpnesses=Vt.FloatArray([2]))
        define_mesh(stage, "/World/Other", points=[(p[0] + 5, p[1], p[2]) for p in CUBE_POINTS])
        UsdGeom.Xform.Define(stage, "/World/Group")
    path = save(tmp_path, build)
    mesh, notes = notes_of(path)
    assert mesh.source.endswith(":/World/Body") and mesh.sharp_corner_count == 1
    assert len(notes) == 1
    assert "read the mesh /World/Body" in notes[0] and "/World/Proxy (none)" in notes[0]
    assert "/World/Other" in notes[0] and "--prim" in notes[0]
    other, notes = notes_of(path, prim="/World/Other")
    assert other.positions[:, 0].min() == 4 and notes == []


def test_only_one_mesh_means_no_note(tmp_path):
    _, notes = notes_of(save(tmp_path, lambda stage: define_mesh(stage, "/Only")))
    assert notes == []


# ---------------------------------------------------------------------------------------------
# writing and round trips

def _obj_models():
    """Every shipped OBJ the reader takes: the shapes whose faces repeat a vertex are refused on
    purpose (tests/test_obj.py tests that), so they have nothing to round-trip."""
    models = sorted((TEST_DATA / "opensubdiv-shapes").glob("*.obj"))
    models += sorted((TEST_DATA / "opensubdiv-loop-shapes").glob("*.obj"))
    models += sorted((Path(__file__).resolve().parents[1] / "assets").glob("*.obj"))
    return [pytest.param(p, id=p.name) for p in models if p.stem not in DEGENERATE]


@pytest.mark.parametrize("model", _obj_models())
def test_obj_to_usd_to_obj_is_exact(tmp_path, model, capsys):
    mesh = read_obj(model)
    for suffix in (".usda", ".usdc"):
        out = tmp_path / f"m{suffix}"
        write_mesh(mesh, out)
        back = read_mesh(out)
        assert_same_mesh(back, mesh, scheme=True)
        assert format_obj(back) == format_obj(mesh)


def test_usd_to_obj_to_usd_is_exact_and_writing_is_repeatable(tmp_path):
    path = save(tmp_path, lambda stage: define_mesh(
        stage, "/World/Cube", faces=flipped(CUBE_FACES), orientation="leftHanded",
        creaseIndices=Vt.IntArray(CREASE_INDICES), creaseLengths=Vt.IntArray(CREASE_LENGTHS),
        creaseSharpnesses=Vt.FloatArray([0.1, 1.7, 12.0]), cornerIndices=Vt.IntArray([3]),
        cornerSharpnesses=Vt.FloatArray([0.7]), holeIndices=Vt.IntArray([2]), interpolateBoundary="none"))
    mesh = read_mesh(path)
    write_mesh(mesh, tmp_path / "a.obj")
    write_mesh(read_mesh(tmp_path / "a.obj"), tmp_path / "b.usda")
    again = read_mesh(tmp_path / "b.usda")
    assert_same_mesh(again, mesh, scheme=True)
    write_mesh(again, tmp_path / "c.usda")
    text = (tmp_path / "b.usda").read_text()
    assert (tmp_path / "c.usda").read_text().replace('"c"', '"b"') == text
    assert np.float32(0.1) in again.crease_sharpness         # float32 all the way (0.100000001490116)


def test_the_written_stage_is_one_usdgeommesh_with_the_crease_attributes(tmp_path):
    mesh = obj(tmp_path, obj_text([(0.1, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (2, 0, 0), (2, 1, 0)],
                                  [[0, 1, 2, 3], [1, 4, 5, 2]],
                                  ["t crease 2/1/0 1 2 2.5", "t corner 1/1/0 0 1", "t hole 1/0/0 1",
                                   "t interpolateboundary 1/0/0 1", "t creasemethod 0/0/1 chaikin",
                                   "t smoothtriangles 0/0/1 catmark"]))
    out = tmp_path / "two quads.usdc"
    write_usd(mesh, out)
    stage = Usd.Stage.Open(str(out))
    prims = [p for p in stage.Traverse()]
    assert [str(p.GetPath()) for p in prims] == ["/two_quads"] and stage.GetDefaultPrim() == prims[0]
    m = UsdGeom.Mesh(prims[0])
    assert UsdGeom.GetStageUpAxis(stage) == "Y"
    assert m.GetSubdivisionSchemeAttr().Get() == "catmullClark"
    assert list(m.GetFaceVertexCountsAttr().Get()) == [4, 4]
    assert list(m.GetFaceVertexIndicesAttr().Get()) == [0, 1, 2, 3, 1, 4, 5, 2]
    assert list(m.GetCreaseIndicesAttr().Get()) == [1, 2] and list(m.GetCreaseLengthsAttr().Get()) == [2]
    assert list(m.GetCreaseSharpnessesAttr().Get()) == [2.5]
    assert list(m.GetCornerIndicesAttr().Get()) == [0] and list(m.GetCornerSharpnessesAttr().Get()) == [1.0]
    assert list(m.GetHoleIndicesAttr().Get()) == [1]
    assert m.GetInterpolateBoundaryAttr().Get() == "edgeAndCorner"
    assert m.GetTriangleSubdivisionRuleAttr().Get() == "catmullClark"
    assert prims[0].GetAttribute("semisharp:creaseMethod").Get() == "chaikin"
    extent = np.array(m.GetExtentAttr().Get())
    assert extent.tolist() == [[0, 0, 0], [2, 1, 0]]
    # 0.1 is no float32: the float64 positions ride along, and are used while points agree with them
    assert prims[0].GetAttribute("semisharp:doublePoints").Get()[0][0] == 0.1
    assert read_mesh(out).positions[0, 0] == 0.1
    del stage


def test_points_edited_elsewhere_win_over_the_double_positions(tmp_path):
    mesh = obj(tmp_path, obj_text([(0.1, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], [[0, 1, 2, 3]]))
    out = tmp_path / "m.usda"
    write_usd(mesh, out)
    assert read_mesh(out).positions[0, 0] == 0.1
    stage = Usd.Stage.Open(str(out))
    points = UsdGeom.Mesh(stage.GetPrimAtPath("/m")).GetPointsAttr()
    moved = np.array(points.Get())
    moved[0, 0] = 0.5
    points.Set(Vt.Vec3fArray.FromNumpy(moved))
    stage.GetRootLayer().Save()
    del stage, points
    assert read_mesh(out).positions[0].tolist() == [0.5, 0, 0]


def test_float32_positions_need_no_double_copy(tmp_path):
    out = tmp_path / "cube.usda"
    write_usd(obj(tmp_path, obj_text(CUBE_POINTS, CUBE_FACES)), out)
    assert "doublePoints" not in out.read_text() and "creaseIndices" not in out.read_text()


def test_writing_refuses_usdz_and_leaves_nothing(tmp_path):
    mesh = obj(tmp_path, obj_text(CUBE_POINTS, CUBE_FACES))
    with pytest.raises(SemisharpError, match="usdz"):
        write_mesh(mesh, tmp_path / "out.usdz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["expected.obj"]


def test_usdz_packages_are_read(tmp_path):
    from pxr import UsdUtils
    inner = save(tmp_path, lambda stage: define_mesh(stage, "/Cube", cornerIndices=Vt.IntArray([4]),
                                                      cornerSharpnesses=Vt.FloatArray([1])), "inner.usdc")
    package = tmp_path / "cube.usdz"
    assert UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(str(inner)), str(package))
    assert_same_mesh(read_mesh(package), read_mesh(inner), scheme=True)


def test_format_usd_stage_is_in_memory(tmp_path):
    stage = format_usd_stage(obj(tmp_path, obj_text(CUBE_POINTS, CUBE_FACES)), "cube")
    assert stage.GetRootLayer().anonymous and stage.GetPrimAtPath("/cube").IsA(UsdGeom.Mesh)


# ---------------------------------------------------------------------------------------------
# Loop: the file's scheme is the scheme option's default

LOOP_MODEL = TEST_DATA / "opensubdiv-loop-shapes" / "loop_cubes_semisharp.obj"   # float32 positions


def loop_stage(tmp_path, name="loop.usda", scheme="loop"):
    """loop_cubes_semisharp as a UsdGeomMesh built here: its creases one chain per edge."""
    m = read_obj(LOOP_MODEL)
    faces = [m.face_indices[a:b].tolist() for a, b in zip(m.face_offsets[:-1], m.face_offsets[1:])]
    return save(tmp_path, lambda stage: define_mesh(
        stage, "/Cubes", points=m.positions.tolist(), faces=faces, subdivisionScheme=scheme,
        creaseIndices=Vt.IntArray(m.crease_edges.reshape(-1).tolist()),
        creaseLengths=Vt.IntArray([2] * len(m.crease_edges)),
        creaseSharpnesses=Vt.FloatArray(m.crease_sharpness.tolist()),
        cornerIndices=Vt.IntArray(np.flatnonzero(m.vertex_sharpness).tolist()),
        cornerSharpnesses=Vt.FloatArray(m.vertex_sharpness[m.vertex_sharpness > 0].tolist())), name)


def test_a_loop_mesh_is_subdivided_with_loop_unless_the_scheme_is_given(tmp_path):
    mesh = read_mesh(loop_stage(tmp_path))
    expected = read_obj(LOOP_MODEL)
    assert mesh.scheme == "loop" and expected.scheme is None
    assert_same_mesh(mesh, dataclasses.replace(expected, scheme="loop"), scheme=True)
    assert Options().resolve_for(mesh).scheme == "loop" and Options().resolve_for(expected).scheme == "catmark"
    # without --scheme the file's scheme: the OBJ twin needs --scheme loop for the same surface
    assert_same_refinement(mesh, expected, options_b=Options(level=2, scheme="loop"))
    # a scheme given wins over the file's
    ra = refine(mesh, Options(level=2, scheme="catmark"))
    rb = refine(expected, Options(level=2))
    assert ra.positions.tobytes() == rb.positions.tobytes()
    assert ra.positions.shape != refine(mesh, Options(level=2)).positions.shape


def test_a_catmull_clark_mesh_authored_as_such_carries_its_scheme(tmp_path):
    mesh = read_mesh(save(tmp_path, lambda stage: define_mesh(stage, "/Cube", subdivisionScheme="catmullClark")))
    assert mesh.scheme == "catmark" and Options(scheme="loop").resolve_for(mesh).scheme == "loop"


def test_loop_meshes_round_trip_through_usd_and_obj_says_what_it_cannot_keep(tmp_path):
    mesh = read_mesh(loop_stage(tmp_path))
    write_mesh(mesh, tmp_path / "again.usdc")
    back = read_mesh(tmp_path / "again.usdc")
    assert_same_mesh(back, mesh, scheme=True)
    notes = []
    write_mesh(mesh, tmp_path / "loop.obj", notify=notes.append)
    assert len(notes) == 1 and "--scheme loop" in notes[0] and "loop.obj" in notes[0]
    assert format_obj(read_obj(tmp_path / "loop.obj")) == format_obj(mesh)


def test_the_first_subdividable_mesh_may_be_a_loop_mesh(tmp_path):
    def build(stage):
        define_mesh(stage, "/A", subdivisionScheme="bilinear")
        define_mesh(stage, "/B", points=[(0, 0, 0), (1, 0, 0), (0, 1, 0)], faces=[[0, 1, 2]], subdivisionScheme="loop")
    mesh, notes = notes_of(save(tmp_path, build))
    assert mesh.scheme == "loop" and mesh.source.endswith(":/B") and "/A (bilinear)" in notes[0]


def test_meshes_inside_instances_are_found_and_placed(tmp_path):
    def asset(stage):
        stage.SetDefaultPrim(UsdGeom.Xform.Define(stage, "/Asset").GetPrim())
        define_mesh(stage, "/Asset/Body", cornerIndices=Vt.IntArray([0]), cornerSharpnesses=Vt.FloatArray([1]))
    save(tmp_path, asset, "asset.usda")

    def scene(stage):
        for name, x in (("A", 10.0), ("B", 20.0)):
            copy = UsdGeom.Xform.Define(stage, f"/World/{name}")
            copy.GetPrim().GetReferences().AddReference("./asset.usda")
            copy.GetPrim().SetInstanceable(True)
            copy.AddTranslateOp().Set(Gf.Vec3d(x, 0, 0))
    path = save(tmp_path, scene)
    first, notes = notes_of(path)
    assert first.source.endswith(":/World/A/Body") and "/World/B/Body" in notes[0]
    second = read_usd(path, prim="/World/B/Body", notify=None)
    assert second.positions.tolist() == (np.asarray(CUBE_POINTS, np.float64) + [20, 0, 0]).tolist()
    assert second.sharp_corner_count == 1


def test_without_prim_the_first_drawn_mesh_that_reads_is_taken(tmp_path):
    """An invisible mesh, a guide and a mesh whose topology does not read come first in stage order;
    the mesh read is the visible one after them, with a note for the one passed over."""
    def build(stage):
        define_mesh(stage, "/A_hidden").CreateVisibilityAttr(UsdGeom.Tokens.invisible)
        define_mesh(stage, "/B_guide").CreatePurposeAttr(UsdGeom.Tokens.guide)
        define_mesh(stage, "/C_bad", faces=[[0, 1, 2, 3], [0, 1, 2]] + CUBE_FACES[2:],
                    **{"faceVertexIndices": Vt.IntArray([0, 1, 2, 3, 0, 1, 9] + [v for f in CUBE_FACES[2:] for v in f])})
        define_mesh(stage, "/D_good")

    path = save(tmp_path, build)
    mesh, notes = notes_of(path)
    assert np.allclose(mesh.positions, np.asarray(CUBE_POINTS, float))
    text = " ".join(notes)
    assert "/D_good" in text and "did not read" in text and "/C_bad" in text
    assert "/A_hidden (not drawn)" in text and "/B_guide (not drawn)" in text
    # with --prim the hidden mesh is read as asked
    assert read_usd(path, prim="/A_hidden", notify=lambda line: None).num_faces == 6


def test_the_note_of_other_meshes_is_bounded(tmp_path):
    def build(stage):
        for k in range(42):
            define_mesh(stage, f"/Mesh_{k:02d}")

    _, notes = notes_of(save(tmp_path, build))
    line = next(n for n in notes if "other(s)" in n)
    assert "41 other(s)" in line and "and 37 more" in line and len(line) < 300, line
