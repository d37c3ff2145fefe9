"""viewer/mesh/obj.py: reading OBJ with t tags and fs/as lines, validation errors, lossless writing."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from conftest import TEST_DATA, find_shared_dir
from helpers.compare import assert_same_mesh
from helpers.meshes import DEGENERATE
from viewer.errors import SemisharpError
from viewer.mesh.mesh import Mesh
from viewer.mesh.obj import format_float32, format_obj, format_plain_obj, read_obj, write_obj


def _obj_files():
    shipped = sorted((TEST_DATA / "opensubdiv-shapes").glob("*.obj")) + \
        sorted((TEST_DATA / "opensubdiv-reference").glob("*.obj"))
    params = [pytest.param(p, id=str(p.relative_to(TEST_DATA))) for p in shipped]
    shared = find_shared_dir()
    if shared is None:
        params.append(pytest.param(None, id="shared", marks=pytest.mark.skip(reason="../shared is absent")))
    else:
        params += [pytest.param(p, id="shared/" + str(p.relative_to(shared)))
                   for p in sorted((shared / "data").rglob("*.obj"))]
    return params


def write(tmp_path: Path, text, name="m.obj") -> Path:
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    return path


def edge_sharpness(mesh: Mesh) -> dict:
    return {tuple(e): float(s) for e, s in zip(mesh.crease_edges.tolist(), mesh.crease_sharpness)}


SQUARE = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
TWO_QUADS = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\nf 1 2 5 4\nf 2 3 6 5\n"


# ---------------------------------------------------------------------------------------------
# every model loads, and load -> save -> load is exact

def test_all_opensubdiv_shapes_are_shipped():
    assert len(list((TEST_DATA / "opensubdiv-shapes").glob("catmark_*.obj"))) == 87
    assert (TEST_DATA / "opensubdiv-shapes" / "README.txt").is_file()


# OpenSubdiv's non-manifold shapes whose faces repeat a vertex: refused with the line
@pytest.mark.parametrize("path", _obj_files())
def test_load_save_load_is_exact(path, tmp_path):
    if path.stem in DEGENERATE:
        with pytest.raises(SemisharpError, match=r"\.obj:\d+: face repeats vertex"):
            read_obj(path)
        return
    mesh = read_obj(path)
    assert mesh.num_faces > 0 and mesh.source == str(path)
    assert np.all(mesh.crease_edges[:, 0] < mesh.crease_edges[:, 1])
    assert mesh.crease_sharpness.dtype == np.float32 and np.all(mesh.crease_sharpness > 0)
    out = tmp_path / "out.obj"
    write_obj(mesh, out)
    again = read_obj(out)
    assert_same_mesh(mesh, again)
    assert format_obj(again).encode() == out.read_bytes()
    assert os.listdir(tmp_path) == ["out.obj"]       # no temporary file left behind


def test_shape_tags_are_read():
    shapes = TEST_DATA / "opensubdiv-shapes"
    m = read_obj(shapes / "catmark_hole_test2.obj")
    assert m.holes.tolist() == [5, 6, 9, 10] and m.interpolate_boundary == "edge-and-corner"
    assert edge_sharpness(m) == {(6, 7): 7.5}
    assert read_obj(shapes / "catmark_chaikin1.obj").crease_method == "chaikin"
    assert read_obj(shapes / "catmark_smoothtris1.obj").smooth_triangles == "smooth"
    assert read_obj(shapes / "catmark_edgeonly.obj").interpolate_boundary == "edge-only"
    corner = read_obj(shapes / "catmark_cube_corner1.obj")
    assert corner.sharp_corner_count and corner.vertex_sharpness.dtype == np.float32


def test_paper_cube2_first_two_faces_have_all_edges_at_2(shared_dir):
    m = read_obj(shared_dir / "data" / "paper-models" / "cube2.obj")
    faces = [m.face_indices[m.face_offsets[f]:m.face_offsets[f + 1]].tolist() for f in range(m.num_faces)]
    expected = {tuple(sorted((f[k], f[(k + 1) % 4]))) for f in faces[:2] for k in range(4)}
    assert edge_sharpness(m) == {e: 2.0 for e in expected}
    assert len(expected) == 7


def test_paper_models_that_misfit_only_with_zeros_load_with_a_warning(shared_dir, capsys):
    m = read_obj(shared_dir / "data" / "paper-models" / "Spot2.obj")
    assert m.crease_edges.shape[0] > 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Spot2.obj:" in err[0] and "warning" in err[0]


# ---------------------------------------------------------------------------------------------
# tags and fs/as semantics

def test_crease_pairs_are_disjoint_and_take_one_or_per_pair_values(tmp_path):
    base = SQUARE + "f 1 2 3 4\n"
    m = read_obj(write(tmp_path, base + "t crease 4/1/0 0 1 2 3 1.5\n"))
    assert edge_sharpness(m) == {(0, 1): 1.5, (2, 3): 1.5}
    m = read_obj(write(tmp_path, base + "t crease 4/2/0 1 0 3 2 1 2\n"))
    assert edge_sharpness(m) == {(0, 1): 1.0, (2, 3): 2.0}


def test_repeated_tags_last_wins_and_zero_is_smooth(tmp_path):
    m = read_obj(write(tmp_path, SQUARE + "f 1 2 3 4\nt crease 2/1/0 0 1 5\nt crease 2/1/0 1 0 2\n"
                       "t crease 2/1/0 1 2 3\nt crease 2/1/0 1 2 0\n"
                       "t corner 1/1/0 3 4\nt corner 1/1/0 3 1\n"))
    assert edge_sharpness(m) == {(0, 1): 2.0}
    assert np.flatnonzero(m.vertex_sharpness).tolist() == [3] and m.vertex_sharpness[3] == 1.0


def test_fs_edge_order_and_as_and_max_rules(tmp_path):
    # face 1 = 1 2 5 4 (0-based v0..v3 = 0 1 4 3): s1 is the edge v2v3, s2 v3v0, s3 v0v1, s4 v1v2;
    # face 2 = 2 3 6 5 (1 2 5 4): its s1 is (5, 4), its s2 the shared edge (4, 1)
    m = read_obj(write(tmp_path, TWO_QUADS + "fs 1 2 3 4\nfs 6 0 0 0\n"))
    assert edge_sharpness(m) == {(3, 4): 1.0, (0, 3): 2.0, (0, 1): 3.0, (1, 4): 4.0, (4, 5): 6.0}
    # the larger value wins on the shared edge, from either face
    m = read_obj(write(tmp_path, TWO_QUADS + "fs 1 2 3 4\nfs 0 9 0 0\n"))
    assert edge_sharpness(m) == {(3, 4): 1.0, (0, 3): 2.0, (0, 1): 3.0, (1, 4): 9.0}
    m = read_obj(write(tmp_path, TWO_QUADS + "fs 1 2 3 4\nfs 0 3 0 0\n"))
    assert edge_sharpness(m) == {(3, 4): 1.0, (0, 3): 2.0, (0, 1): 3.0, (1, 4): 4.0}
    # as y: the same list for the next y faces
    m = read_obj(write(tmp_path, TWO_QUADS + "as 2 0 0 0 1\n"))
    assert edge_sharpness(m) == {(1, 4): 1.0, (2, 5): 1.0}
    # between a t crease and fs the larger wins, whatever the order
    m = read_obj(write(tmp_path, TWO_QUADS + "t crease 2/1/0 0 1 7\nt crease 2/1/0 3 4 0.5\nfs 2 0 1 0\n"))
    assert edge_sharpness(m) == {(0, 1): 7.0, (3, 4): 2.0}
    # fs lines may cover fewer faces than the mesh has
    assert edge_sharpness(read_obj(write(tmp_path, TWO_QUADS + "fs 0 0 2.5 0\n"))) == {(0, 1): 2.5}


def test_fs_order_pins_s1_to_the_edge_before_the_last_vertex(tmp_path):
    # a quad 0 1 2 3 and a triangle 1 4 2 sharing the edge (1, 2); every value different, so each value
    # shows which edge it went to: s1 -> v(n-2)v(n-1), s2 -> v(n-1)v0, s3 -> v0v1, s4 -> v1v2
    text = ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0.5 0\nf 1 2 3 4\nf 2 5 3\n"
            "fs 1 2 3 4\nfs 5 6 0.5\n")
    m = read_obj(write(tmp_path, text))
    # quad: s1 (2, 3), s2 (3, 0), s3 (0, 1), s4 (1, 2); triangle 1 4 2: s1 (4, 2), s2 (2, 1), s3 (1, 4);
    # the shared edge (1, 2) gets the larger of the quad's s4 and the triangle's s2
    assert edge_sharpness(m) == {(2, 3): 1.0, (0, 3): 2.0, (0, 1): 3.0, (1, 2): 6.0, (2, 4): 5.0, (1, 4): 0.5}
    # the same values from a sidecar go to the same edges, and convert writes them as those t crease tags
    obj = write(tmp_path, text.split("fs")[0], "side.obj")
    write(tmp_path, "fs 1 2 3 4\nfs 5 6 0.5\n", "side.sharp")
    side = read_obj(obj)
    assert edge_sharpness(side) == edge_sharpness(m)
    out = tmp_path / "tags.obj"
    write_obj(side, out)
    tags = [line.split()[3:] for line in out.read_text().splitlines() if line.startswith("t crease")]
    assert {(int(i), int(j)): float(s) for i, j, s in tags} == edge_sharpness(m)
    assert_same_mesh(read_obj(out), side)


def test_sharp_sidecar(tmp_path):
    obj = write(tmp_path, TWO_QUADS + "fs 0 0 0 1\n", "model.obj")
    write(tmp_path, "# sharpness\nfs 3 0 0 0\r\nfs 0 0 0 0\n", "model.sharp")
    assert edge_sharpness(read_obj(obj)) == {(3, 4): 3.0, (1, 4): 1.0}
    assert edge_sharpness(read_obj(obj, sharp_sidecar=False)) == {(1, 4): 1.0}


def test_option_tags_and_ignored_tags(tmp_path, capsys):
    path = write(tmp_path, SQUARE + "f 1 2 3 4\nt interpolateboundary 1/0/0 0\nt creasemethod 0/0/1 normal\n"
                 "t smoothtriangles 0/0/1 smooth\nt facevaryinginterpolateboundary 1/0/0 1\n"
                 "t vertexedit 1/0/1 0 set\nt vertexedit 1/0/1 0 set\nt hole 1/0/0 0\n")
    m = read_obj(path)
    assert (m.interpolate_boundary, m.crease_method, m.smooth_triangles) == ("none", "uniform", "smooth")
    assert m.holes.tolist() == [0]
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"semisharp: {path}:10: warning: unknown tag 't vertexedit' ignored"]
    for k, name in ((1, "edge-and-corner"), (2, "edge-only")):
        assert read_obj(write(tmp_path, SQUARE + f"f 1 2 3 4\nt interpolateboundary 1/0/0 {k}\n")) \
            .interpolate_boundary == name
    assert read_obj(write(tmp_path, SQUARE + "f 1 2 3 4\nt creasemethod 0/0/1 chaikin\n")).crease_method == "chaikin"


def test_sharpness_is_float32(tmp_path):
    m = read_obj(write(tmp_path, SQUARE + "f 1 2 3 4\nt crease 2/1/0 0 1 0.1\n"))
    assert m.crease_sharpness[0] == np.float32(0.1) and float(m.crease_sharpness[0]) == 0.10000000149011612


# ---------------------------------------------------------------------------------------------
# OBJ noise

def test_obj_noise_is_accepted(tmp_path):
    text = ("\ufeff# exported\r\nmtllib x.mtl\r\no thing\r\ng group\r\nv 0 0 0 1.0\r\nv 1 0 0 0.5 0.5 0.5\r\n"
            "v 1 1 0\r\nv 0 1 0 # a comment\r\nvt 0 0\r\nvt 1 0\r\nvn 0 0 1\r\nusemtl red\r\ns off\r\n"
            "f 1/1/1 2/2/1 \\\r\n  3//1 -1\r\nl 1 2\r\n")
    m = read_obj(write(tmp_path, text))
    assert m.positions.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    assert m.face_indices.tolist() == [0, 1, 2, 3] and m.face_offsets.tolist() == [0, 4]


def test_relative_indices_and_later_vertices(tmp_path):
    m = read_obj(write(tmp_path, "v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\nv 0 1 0\nf 1 3 4\n"))
    assert m.face_indices.tolist() == [0, 1, 2, 0, 2, 3]
    m = read_obj(write(tmp_path, "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 1 1 0\n"))   # forward references
    assert m.face_indices.tolist() == [0, 1, 2]


def test_faces_repeating_a_vertex_are_refused(tmp_path):
    for text in ("f 1 2 3 3\n", "f 1 1 1\n", "f 1 2 1 3\n"):
        path = write(tmp_path, SQUARE + text)
        with pytest.raises(SemisharpError, match=r":5: face repeats vertex"):
            read_obj(path)


# ---------------------------------------------------------------------------------------------
# validation: one SemisharpError naming the file and (where there is one) the line

BAD = [
    ("empty", "", None, "no faces"),
    ("only vertices", SQUARE, None, "no faces"),
    ("only comments", "# nothing\n\n", None, "no faces"),
    ("NUL byte", SQUARE + "f 1 2\0 3\n", 5, "binary"),
    ("not UTF-8", SQUARE.encode() + b"# \xff\xfe\nf 1 2 3\n", 5, "UTF-8"),
    ("face index 0", SQUARE + "f 0 1 2\n", 5, "index 0"),
    ("face index out of range", SQUARE + "f 1 2 5\n", 5, "out of range"),
    ("face index absurdly large", SQUARE + "f 1 2 99999999999999999999999\n", 5, "absurdly large"),
    ("relative index before the first vertex", SQUARE + "f -1 -2 -5\n", 5, "before the first vertex"),
    ("face index not a number", SQUARE + "f 1 2 x\n", 5, "not an integer"),
    ("face with 2 vertices", SQUARE + "f 1 2\n", 5, "at least 3"),
    ("v with 2 numbers", "v 0 0\n", 1, "3 numbers"),
    ("v not a number", "v 0 zero 0\n", 1, "not a number"),
    ("v nan", "v 0 nan 0\n", 1, "finite"),
    ("v inf", "v 0 0 -inf\n", 1, "finite"),
    ("v overflow", "v 1e999 0 0\n", 1, "finite"),
    ("t without counts", SQUARE + "f 1 2 3\nt crease\n", 6, "counts"),
    ("t bad counts", SQUARE + "f 1 2 3\nt crease 2/1 0 1 1\n", 6, "counts"),
    ("t too few values", SQUARE + "f 1 2 3\nt crease 2/1/0 0 1\n", 6, "values"),
    ("t too many values", SQUARE + "f 1 2 3\nt crease 2/1/0 0 1 2 3\n", 6, "values"),
    ("t unparsable sharpness", SQUARE + "f 1 2 3\nt crease 2/1/0 0 1 sharp\n", 6, "not a number"),
    ("t unparsable int", SQUARE + "f 1 2 3\nt crease 2/1/0 0 one 1\n", 6, "not an integer"),
    ("t negative sharpness", SQUARE + "f 1 2 3\nt crease 2/1/0 0 1 -1\n", 6, ">= 0"),
    ("t nan sharpness", SQUARE + "f 1 2 3\nt corner 1/1/0 0 nan\n", 6, "finite"),
    ("t float32 overflow", SQUARE + "f 1 2 3\nt crease 2/1/0 0 1 1e39\n", 6, "finite"),
    ("crease odd ints", SQUARE + "f 1 2 3\nt crease 3/1/0 0 1 2 1\n", 6, "pairs"),
    ("crease wrong float count", SQUARE + "f 1 2 3 4\nt crease 4/3/0 0 1 2 3 1 1 1\n", 6, "per pair"),
    ("crease missing vertex", SQUARE + "f 1 2 3\nt crease 2/1/0 0 9 1\n", 6, "out of range"),
    ("crease not an edge", SQUARE + "f 1 2 3 4\nt crease 2/1/0 0 2 1\n", 6, "not an edge"),
    ("crease on one vertex", SQUARE + "f 1 2 3 4\nt crease 2/1/0 1 1 1\n", 6, "not an edge"),
    ("corner missing vertex", SQUARE + "f 1 2 3\nt corner 1/1/0 4 1\n", 6, "out of range"),
    ("hole out of range", SQUARE + "f 1 2 3\nt hole 1/0/0 1\n", 6, "out of range"),
    ("interpolateboundary 3", SQUARE + "f 1 2 3\nt interpolateboundary 1/0/0 3\n", 6, "interpolateboundary"),
    ("creasemethod unknown", SQUARE + "f 1 2 3\nt creasemethod 0/0/1 loop\n", 6, "normal or chaikin"),
    ("smoothtriangles unknown", SQUARE + "f 1 2 3\nt smoothtriangles 0/0/1 loop\n", 6, "catmark or smooth"),
    ("fs too many values", TWO_QUADS + "fs 1 1 1 1 1\n", 9, "has 4 edges"),
    ("fs too few values", TWO_QUADS + "fs 1 1 1 1\nfs 2 2 2\n", 10, "has 4 edges"),
    ("fs more lines than faces", TWO_QUADS + "fs 0 0 0 0\nfs 0 0 0 0\nfs 1 1 1 1\n", 11, "more faces"),
    ("as more faces than the mesh", TWO_QUADS + "fs 0 0 0 0\nas 2 1 1 1 1\n", 10, "more faces"),
    ("as absurdly many faces", TWO_QUADS + "as 1099511627776 1 1 1 1\n", 9, "more faces"),
    ("fs misfit after zero misfits", TWO_QUADS + "fs 0 0 0\nfs 1 1 1\n", 10, "has 4 edges"),
    ("as bad count", TWO_QUADS + "as 0 1 1 1 1\n", 9, ">= 1"),
    ("as without count", TWO_QUADS + "as\n", 9, "face count"),
    ("fs negative", TWO_QUADS + "fs 1 -1 1 1\n", 9, ">= 0"),
    ("fs not a number", TWO_QUADS + "fs 1 x 1 1\n", 9, "not a number"),
    ("continued line keeps its first line number", SQUARE + "f 1 \\\n 2 \\\n 0\n", 5, "index 0"),
    ("line numbers count CRLF and BOM", "\ufeffv 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nf 1 2 4\r\n", 4, "out of range"),
]


@pytest.mark.parametrize("content,line,fragment", [pytest.param(c, l, f, id=i) for i, c, l, f in BAD])
def test_invalid_input_is_one_clear_error(tmp_path, content, line, fragment):
    path = write(tmp_path, content)
    with pytest.raises(SemisharpError) as info:
        read_obj(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}:{line}: " if line else f"{path}: ")
    assert fragment in message


def test_sidecar_errors_name_the_sidecar(tmp_path):
    obj = write(tmp_path, TWO_QUADS, "model.obj")
    sidecar = write(tmp_path, "fs 0 0 0 0\nv 0 0 0\n", "model.sharp")
    with pytest.raises(SemisharpError, match=f"^{sidecar}:2: only fs and as"):
        read_obj(obj)
    write(tmp_path, "fs 1 1 1\n", "model.sharp")
    with pytest.raises(SemisharpError, match=f"^{sidecar}:1: 3 sharpness values"):
        read_obj(obj)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(SemisharpError, match=f"^{tmp_path / 'nope.obj'}: no such file$"):
        read_obj(tmp_path / "nope.obj")
    with pytest.raises(SemisharpError, match=f"^{tmp_path}: is a directory"):
        read_obj(tmp_path)


# ---------------------------------------------------------------------------------------------
# writing

def _random_mesh(seed=1) -> Mesh:
    rng = np.random.default_rng(seed)
    positions = rng.normal(size=(6, 3)) * 10.0 ** rng.integers(-30, 30, size=(6, 3))
    positions[0] = [-0.0, 5e-324, 1.7976931348623157e308]
    faces = [[0, 1, 4, 3], [1, 2, 5, 4]]
    sharp = rng.random(5).astype(np.float32) * np.float32(12)
    sharp[0] = np.float32(0.1)
    sharp[1] = np.float32(1e-30)
    creases = dict(zip([(0, 1), (1, 4), (3, 4), (1, 2), (2, 5)], sharp))
    return Mesh.from_faces(positions, faces, creases, {2: np.float32(2.7), 5: np.float32(10)}, holes=[1],
                           interpolate_boundary="edge-only", crease_method="chaikin", smooth_triangles="catmark")


def test_write_read_is_bit_exact_and_idempotent(tmp_path):
    mesh = _random_mesh()
    out = tmp_path / "r.obj"
    write_obj(mesh, out)
    again = read_obj(out)
    assert_same_mesh(mesh, again)
    write_obj(again, tmp_path / "s.obj")
    assert (tmp_path / "s.obj").read_bytes() == out.read_bytes()


def test_written_format(tmp_path):
    text = format_obj(_random_mesh())
    lines = text.splitlines()
    assert lines[0].startswith("# semisharp OBJ")
    assert lines[1] == "v -0.0 5e-324 1.7976931348623157e+308"
    assert "f 1 2 5 4" in lines and "f 2 3 6 5" in lines
    assert "t crease 2/1/0 0 1 0.1" in lines
    assert "t corner 1/1/0 5 10" in lines and "t hole 1/0/0 1" in lines
    assert lines[-3:] == ["t interpolateboundary 1/0/0 2", "t creasemethod 0/0/1 chaikin",
                          "t smoothtriangles 0/0/1 catmark"]
    assert text.endswith("\n") and "\r" not in text


def test_zero_sharpness_is_not_written():
    mesh = Mesh.from_faces(np.eye(3), [[0, 1, 2]], {(0, 1): 0.0, (1, 2): 1.0}, {0: 0.0})
    text = format_obj(mesh)
    assert "t crease 2/1/0 1 2 1" in text and "0 1 0" not in text and "t corner" not in text


@pytest.mark.parametrize("value", [0.1, 1 / 3, 2.0, 10.0, 1e-30, 3.4028234663852886e38, 1.401298464324817e-45, 7.5])
def test_format_float32_round_trips(value):
    x = np.float32(value)
    assert np.float32(float(format_float32(x))).tobytes() == x.tobytes()


def test_format_float32_is_short():
    assert [format_float32(v) for v in (0.1, 2.0, 10.0, 7.5)] == ["0.1", "2", "10", "7.5"]


def test_format_plain_obj_with_normals():
    text = format_plain_obj(np.eye(3), [0, 3], [0, 1, 2], corner_normals=np.ones((3, 3)) / 3 ** 0.5, header="x")
    lines = text.splitlines()
    assert lines[0] == "# x" and lines[1] == "v 1.0 0.0 0.0"
    assert lines[4] == f"vn {1 / 3 ** 0.5!r} {1 / 3 ** 0.5!r} {1 / 3 ** 0.5!r}"
    assert lines[-1] == "f 1//1 2//2 3//3"


def test_write_to_a_missing_directory_fails_cleanly(tmp_path):
    with pytest.raises(SemisharpError, match="cannot write"):
        write_obj(_random_mesh(), tmp_path / "missing" / "x.obj")
    assert os.listdir(tmp_path) == []
