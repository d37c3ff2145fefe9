"""``semisharp refine -o OUT.obj|.glb|.gltf|.usda|.usdc|.usd``: the bake of the shading into files
that other programs draw (viewer.bake).

* The same corners everywhere: for one mesh and options the OBJ, glTF and USD outputs carry the
  same position and normal at every face corner (to float32), the same faces (glTF: split as the
  renderer splits them), and glTF and USD the same blend weight per vertex.
* Every ``.glb`` / ``.gltf`` passes the Khronos glTF validator with no error and no warning
  (skipped where node or the npm package is missing: ./dev test installs it).
* Every USD output opens with usd-core: one UsdGeomMesh, subdivisionScheme none, faceVarying
  normals with one value per face corner, the blend weight primvar per vertex, the source's upAxis
  and metersPerUnit; glTF gets Y up and metres (a Z-up stage in centimetres gives the numbers of
  the same model made Y up in metres).
* Bad output paths and suffixes: one line, exit status 2, nothing written, before any work.
"""

from __future__ import annotations

import base64
import json
import os
import struct
import sys
from pathlib import Path

import numpy as np
import pytest

from helpers.stages import write_z_up_stage
from helpers.threejs import validate_gltf
from viewer import bake, cli
from viewer.mesh.mesh import Mesh
from viewer.mesh.obj import write_obj

REPO = Path(__file__).resolve().parents[1]
CUBE = REPO / "assets" / "cube_creases.obj"
ICOSAHEDRON = REPO / "assets" / "icosahedron_creases.obj"
SUFFIXES = (".obj", ".glb", ".gltf", ".usda", ".usdc", ".usd")


# --------------------------------------------------------------------------------------------
# readers of the three outputs, written for the test (not semisharp's own)

def read_obj_corners(path: Path) -> dict:
    """positions (n, 3), faces (list of vertex lists), corner normals (corners, 3) or None."""
    v, vn, faces, normal_ids = [], [], [], []
    for line in path.read_text().splitlines():
        parts = line.split()
        if not parts or parts[0] == "#":
            continue
        if parts[0] == "v":
            v.append([float(x) for x in parts[1:4]])
        elif parts[0] == "vn":
            vn.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            tokens = [t.split("//") for t in parts[1:]]
            faces.append([int(t[0]) - 1 for t in tokens])
            normal_ids.extend(int(t[1]) - 1 for t in tokens if len(t) == 2)
    normals = np.array(vn)[normal_ids] if vn else None
    return {"positions": np.array(v), "faces": faces, "normals": normals}


def read_gltf(path: Path) -> dict:
    """The JSON and the accessors' arrays of a .glb or a .gltf (data URI) file."""
    data = path.read_bytes()
    if data[:4] == b"glTF":
        (json_length,) = struct.unpack("<I", data[12:16])
        doc = json.loads(data[20:20 + json_length])
        start = 20 + json_length
        (bin_length,) = struct.unpack("<I", data[start:start + 4])
        assert data[start + 4:start + 8] == b"BIN\0"
        blob = data[start + 8:start + 8 + bin_length]
    else:
        doc = json.loads(data)
        uri = doc["buffers"][0]["uri"]
        assert uri.startswith("data:application/octet-stream;base64,")
        blob = base64.b64decode(uri.split(",", 1)[1])
    assert len(doc["buffers"]) == 1 and doc["buffers"][0]["byteLength"] == len(blob)
    types = {5126: np.float32, 5125: np.uint32, 5123: np.uint16}
    sizes = {"SCALAR": 1, "VEC3": 3}

    def accessor(i):
        a = doc["accessors"][i]
        view = doc["bufferViews"][a["bufferView"]]
        dtype = types[a["componentType"]]
        start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
        count = a["count"] * sizes[a["type"]]
        return np.frombuffer(blob, dtype, count, start).reshape(a["count"], -1).squeeze(-1 if a["type"] == "SCALAR" else None)

    return {"json": doc, "accessor": accessor}


def read_usd_mesh(path: Path) -> dict:
    from pxr import Usd, UsdGeom
    stage = Usd.Stage.Open(str(path))
    assert stage is not None
    meshes = [p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)]
    assert len(meshes) == 1, meshes
    mesh = UsdGeom.Mesh(meshes[0])
    primvar = UsdGeom.PrimvarsAPI(mesh.GetPrim()).GetPrimvar("semisharp:blendWeight")
    normals = mesh.GetNormalsAttr().Get()
    return {
        "stage": stage, "prim": meshes[0], "up": str(UsdGeom.GetStageUpAxis(stage)),
        "mpu": UsdGeom.GetStageMetersPerUnit(stage), "scheme": str(mesh.GetSubdivisionSchemeAttr().Get()),
        "points": np.array(mesh.GetPointsAttr().Get(), np.float32),
        "counts": np.array(mesh.GetFaceVertexCountsAttr().Get()), "indices": np.array(mesh.GetFaceVertexIndicesAttr().Get()),
        "normals": None if normals is None else np.array(normals, np.float32),
        "normals_interpolation": str(mesh.GetNormalsInterpolation()),
        "weights": np.array(primvar.Get(), np.float32), "weights_interpolation": str(primvar.GetInterpolation()),
        "default_prim": str(stage.GetDefaultPrim().GetPath()),
    }


# --------------------------------------------------------------------------------------------
# the same corners everywhere

def bake_all(source: Path, tmp: Path, args: list[str], stem: str = "bake") -> dict:
    outputs = {}
    for suffix in SUFFIXES:
        out = tmp / f"{stem}{suffix}"
        assert cli.main(["refine", str(source), *args, "-o", str(out)]) == 0
        outputs[suffix] = out
    return outputs


def check_agreement(outputs: dict, up: str = "Y", mpu: float = 1.0) -> dict:
    """Every check of the module docstring's first three points on one set of outputs; returns the
    OBJ's corners and the glTF positions."""
    obj = read_obj_corners(outputs[".obj"])
    faces = obj["faces"]
    sizes = np.array([len(f) for f in faces])
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    corner_vertex = np.array([v for f in faces for v in f])
    p32 = obj["positions"].astype(np.float32)
    n32 = None if obj["normals"] is None else obj["normals"].astype(np.float32)
    if n32 is not None:
        assert n32.shape == (len(corner_vertex), 3)
        assert np.allclose(np.linalg.norm(obj["normals"], axis=1), 1.0, atol=1e-12)

    # ---- USD: the same points, faces, normals per corner
    for suffix in (".usda", ".usdc", ".usd"):
        usd = read_usd_mesh(outputs[suffix])
        assert usd["scheme"] == "none" and usd["up"] == up and usd["mpu"] == pytest.approx(mpu, rel=1e-12)
        from pxr import Tf
        # an OBJ's mesh under /NAME (the output's name); a USD scene's meshes at their own prim paths
        root = "/" + str(usd["prim"].GetPath()).split("/")[1]
        assert usd["default_prim"] == (root if up == "Z" else f"/{Tf.MakeValidIdentifier(outputs[suffix].stem)}")
        assert np.array_equal(usd["points"], p32)
        assert np.array_equal(usd["counts"], sizes) and np.array_equal(usd["indices"], corner_vertex)
        if n32 is None:
            assert usd["normals"] is None
        else:
            assert usd["normals_interpolation"] == "faceVarying"
            assert usd["normals"].shape == (len(usd["indices"]), 3)     # one per face corner
            assert np.array_equal(usd["normals"], n32)
        assert usd["weights_interpolation"] == "vertex" and usd["weights"].shape == (len(p32),)
        assert ((usd["weights"] >= 0) & (usd["weights"] <= 1)).all()
        weights = usd["weights"]
    assert outputs[".usda"].read_text().startswith("#usda")
    assert outputs[".usdc"].read_bytes()[:8] == outputs[".usd"].read_bytes()[:8] == b"PXR-USDC"

    # ---- glTF: triangles as the renderer's fan, the same corners in glTF's frame
    m, r = bake.gltf_frame("z" if up == "Z" else "y", mpu)
    fan = np.stack([np.repeat(offsets[:-1], sizes - 2),
                    np.concatenate([offsets[f] + np.arange(1, s - 1) for f, s in enumerate(sizes)]),
                    np.concatenate([offsets[f] + np.arange(2, s) for f, s in enumerate(sizes)])], axis=1)
    for suffix in (".glb", ".gltf"):
        g = read_gltf(outputs[suffix])
        doc = g["json"]
        assert doc["asset"]["version"] == "2.0" and len(doc["meshes"]) == 1 and len(doc["nodes"]) == 1
        (prim,) = doc["meshes"][0]["primitives"]
        assert prim.get("mode", 4) == 4
        attributes = prim["attributes"]
        positions = g["accessor"](attributes["POSITION"])
        tri = g["accessor"](prim["indices"]).astype(np.int64).reshape(-1, 3)
        assert tri.shape == fan.shape
        corner_of = np.full(len(corner_vertex), -1)          # the glTF vertex of each face corner
        corner_of[fan.ravel()] = tri.ravel()
        assert (corner_of >= 0).all()                        # every corner is in its face's fan
        # a corner in two triangles of its face names the same glTF vertex in both
        assert np.array_equal(corner_of[fan], tri)
        expect_p = (obj["positions"] @ m.T).astype(np.float32)[corner_vertex]
        assert np.array_equal(positions[corner_of], expect_p)
        assert np.array_equal(g["accessor"](attributes["_BLEND_WEIGHT"])[corner_of], weights[corner_vertex])
        if n32 is None:
            assert "NORMAL" not in attributes
            assert len(positions) == len(np.unique(corner_vertex))
        else:
            normals = g["accessor"](attributes["NORMAL"])
            expect_n = (obj["normals"] @ r.T).astype(np.float32)
            assert np.array_equal(normals[corner_of], expect_n)
            # one glTF vertex per distinct (vertex, normal) pair
            pairs = {(v, *n.view(np.int32).tolist()) for v, n in zip(corner_vertex.tolist(), expect_n)}
            assert len(positions) == len(pairs)
            assert np.allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)
        acc = doc["accessors"][attributes["POSITION"]]
        assert acc["min"] == positions.min(axis=0).tolist() and acc["max"] == positions.max(axis=0).tolist()
    return {"obj": obj, "gltf_positions": expect_p}


def _grid_with_a_hole(tmp: Path) -> Path:
    """A 3 x 3 grid of quads, bent, with its middle face a hole and a semi-sharp crease."""
    xs = np.arange(4.0)
    positions = [(x, 0.1 * x * y, y) for y in xs for x in xs]
    faces = [[4 * y + x, 4 * (y + 1) + x, 4 * (y + 1) + x + 1, 4 * y + x + 1] for y in range(3) for x in range(3)]
    grid = Mesh.from_faces(positions, faces, creases={(1, 5): 2.0, (5, 9): 2.0}, holes=[4], source="grid")
    write_obj(grid, tmp / "grid.obj")
    return tmp / "grid.obj"


# case: (source, refine arguments, stage up axis, metersPerUnit)
LEVEL2 = ["--level", "2", "--positions", "limit"]
CASES = {      # an OBJ counts as centimetres unless --meters-per-unit says otherwise
    "blended": (CUBE, LEVEL2 + ["--normals", "blended", "--meters-per-unit", "1"], "Y", 1.0),
    "limit": (CUBE, LEVEL2 + ["--normals", "limit"], "Y", 0.01),
    "subdivided": (CUBE, LEVEL2 + ["--normals", "subdivided"], "Y", 0.01),
    "level-positions": (CUBE, ["--level", "2", "--positions", "level", "--normals", "blended"], "Y", 0.01),
    "no-normals": (CUBE, LEVEL2, "Y", 0.01),
    "hole": ("grid", LEVEL2 + ["--normals", "blended", "--meters-per-unit", "0.3048"], "Y", 0.3048),   # feet
    "loop": (ICOSAHEDRON, ["--level", "1", "--scheme", "loop", "--normals", "blended"], "Y", 0.01),   # triangles
    "z-up-cm": ("z-up", LEVEL2 + ["--normals", "blended"], "Z", 0.01),
}


@pytest.fixture(scope="module")
def baked(tmp_path_factory) -> dict:
    """Every case of CASES baked to every suffix: {case: {suffix: path}} (made on first use)."""
    tmp = tmp_path_factory.mktemp("bake")
    made = {}

    def get(case):
        if case not in made:
            source, args, _, _ = CASES[case]
            if source == "grid":
                source = _grid_with_a_hole(tmp)
            elif source == "z-up":
                source = tmp / "stage-zup.usda"
                write_z_up_stage(CUBE, source)
            made[case] = bake_all(source, tmp, args, f"bake-{case}")
        return made[case]
    return get


@pytest.mark.parametrize("case", list(CASES))
def test_the_outputs_agree_corner_by_corner(baked, case):
    _, _, up, mpu = CASES[case]
    corners = check_agreement(baked(case), up, mpu)
    faces = corners["obj"]["faces"]
    if case == "hole":
        assert len(faces) == 8 * 16           # the hole's 16 level-2 faces are left out
    if case == "loop":
        assert {len(f) for f in faces} == {3}


def test_every_gltf_output_passes_the_khronos_validator(baked):
    files = [baked(case)[s] for case in CASES for s in (".glb", ".gltf")]
    reports = validate_gltf(*files)
    assert len(reports) == len(files)
    bad = [r for r in reports if (r["errors"], r["warnings"]) != (0, 0)]
    assert not bad, bad


def test_a_z_up_stage_in_centimetres_becomes_y_up_metres_in_gltf(baked):
    """The cube as a Z-up stage in centimetres: its USD and OBJ outputs keep the stage's numbers,
    axes and unit; its glTF positions and normals are those of the Y-up cube in metres (to float32
    rounding), and the names are the source prim's."""
    from pxr import Sdf
    zup = check_agreement(baked("z-up-cm"), "Z", 0.01)
    yup = check_agreement(baked("blended"))
    assert read_gltf(baked("z-up-cm")[".glb"])["json"]["meshes"][0]["name"] == "Body"
    usd = read_usd_mesh(baked("z-up-cm")[".usda"])
    assert usd["prim"].GetPath() == Sdf.Path("/World/Body")        # the source prim's own path
    np.testing.assert_allclose(zup["gltf_positions"], yup["gltf_positions"], rtol=0, atol=2e-6)
    z_normals = zup["obj"]["normals"] @ bake.gltf_frame("z", 0.01)[1].T
    np.testing.assert_allclose(z_normals, yup["obj"]["normals"], rtol=0, atol=2e-6)
    # the OBJ keeps the stage's numbers: centimetres, Z up
    np.testing.assert_allclose(zup["obj"]["positions"][:, [0, 2, 1]] * [1, 1, -1] / 100, yup["obj"]["positions"],
                               rtol=0, atol=2e-6)


def test_fan_triangles_are_the_renderers():
    from viewer.gpu.render import fan_triangles
    from viewer.shading.plan import Faces
    offsets = np.array([0, 4, 7, 12, 16])
    faces = Faces(offsets, np.arange(16))
    assert np.array_equal(bake.fan_triangles(offsets).ravel(), fan_triangles(faces))


def test_a_zero_normal_becomes_its_faces_normal():
    import types
    refined = types.SimpleNamespace(
        positions=np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]), limit_positions=None,
        face_offsets=np.array([0, 4]), face_indices=np.arange(4),
        corner_normals=np.array([[0.0, 0, 2], [0, 0, 0], [np.nan, 0, 0], [0, 0.6, 0.8]]), blend_weights=None)
    m = bake.bake(refined, positions="level")
    assert np.array_equal(m.corner_normals, [[0, 0, 1], [0, 0, 1], [0, 0, 1], [0, 0.6, 0.8]])
    assert np.array_equal(m.blend_weights, np.zeros(4))


# --------------------------------------------------------------------------------------------
# the command line: bad outputs

def _one_line_error(capsys, *fragments):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("semisharp: "), err
    for f in fragments:
        assert f in err, err
    return err


@pytest.mark.parametrize("name,fragments", [
    ("x.jpg", ["x.jpg", "cannot write .jpg", ".glb"]),
    ("x.usdz", ["x.usdz", "usdz", ".usda or .usdc"]),
    ("refined", ["refined", "without a suffix"]),
])
def test_unwritable_suffixes_are_refused_before_any_work(tmp_path, capsys, name, fragments):
    missing = tmp_path / "no-such-input.obj"       # never read: the suffix is refused first
    assert cli.main(["refine", str(missing), "--level", "1", "-o", str(tmp_path / name)]) == 2
    err = _one_line_error(capsys, *fragments)
    assert "no-such-input" not in err
    assert os.listdir(tmp_path) == []


def test_bad_output_paths_write_nothing(tmp_path, capsys):
    assert cli.main(["refine", str(CUBE), "--level", "1", "-o", str(tmp_path / "missing" / "x.glb")]) == 2
    _one_line_error(capsys, "missing", "cannot write")
    (tmp_path / "d.glb").mkdir()
    assert cli.main(["refine", str(CUBE), "--level", "1", "-o", str(tmp_path / "d.glb")]) == 2
    _one_line_error(capsys, "is a directory")
    assert cli.main(["refine", str(CUBE), "--level", "1", "-o", str(tmp_path / "x.usda"),
                     "--limit", str(tmp_path / "x.usda")]) == 2
    _one_line_error(capsys, "same file")
    assert sorted(os.listdir(tmp_path)) == ["d.glb"] and os.listdir(tmp_path / "d.glb") == []


def test_a_failed_bake_leaves_the_old_output(tmp_path, capsys):
    bowtie = tmp_path / "fan.obj"      # an edge with three faces: the subdivider refuses it
    bowtie.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 4 5\nf 1 3 4\nf 1 5 2\nf 1 2 3\n")
    for suffix in (".glb", ".usda"):
        out = tmp_path / f"old{suffix}"
        out.write_bytes(b"precious")
        assert cli.main(["refine", str(bowtie), "--level", "1", "--normals", "blended", "-o", str(out),
                         "--limit", str(tmp_path / "old.txt")]) == 2
        _one_line_error(capsys, str(bowtie))
        assert out.read_bytes() == b"precious"
    assert sorted(os.listdir(tmp_path)) == ["fan.obj", "old.glb", "old.usda"]


def test_a_missing_writer_module_is_one_line_before_any_work(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "pygltflib", None)      # import fails as if not installed
    missing = tmp_path / "no-such-input.obj"
    assert cli.main(["refine", str(missing), "--level", "1", "-o", str(tmp_path / "x.glb")]) == 2
    _one_line_error(capsys, "x.glb", "pygltflib")
    assert os.listdir(tmp_path) == []


def test_help_says_which_positions_a_bake_should_use(capsys):
    assert cli.main(["refine", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for fragment in (".glb", ".gltf", ".usda", "_BLEND_WEIGHT", "subdivisionScheme none",
                     "A bake for other programs to draw as the viewer does: --positions limit"):
        assert fragment in text, fragment
