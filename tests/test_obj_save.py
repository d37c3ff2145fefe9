"""viewer/mesh/obj_save.py: saving an edited model back into its own OBJ file changes only the
lines of what was edited; everything else (comments, materials, vt / vn, f tokens, line ends,
the byte-order mark) stays byte for byte, sharpness stays in the file's dialect (fs / as lines,
a .sharp sidecar, t tags), and undoing every edit gives the original bytes.

Each test edits a real export (the paper authors' Blender cubes from ../shared, a crafted
Blender-style export in tests/data/blender-export, OpenSubdiv's shapes with t tags), saves,
and diffs the bytes; then reads the file back and compares it with the edited mesh bit for bit.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
from pathlib import Path

import numpy as np
import pytest

from conftest import TEST_DATA, find_shared_dir
from helpers.compare import assert_same_mesh
from helpers.meshes import DEGENERATE
from viewer.app.edits import EditedMesh
from viewer.app.journal import save_document
from viewer.errors import SemisharpError
from viewer.mesh.mesh import Mesh
from viewer.mesh.obj import SourceText, parse_obj_sources, read_obj
from viewer.mesh.obj_save import rewrite_obj, save_obj, tags_needed
from viewer.resources import asset_path
from viewer.subdiv.cage import control_cage

SHAPES = TEST_DATA / "opensubdiv-shapes"
BLENDER = TEST_DATA / "blender-export" / "box_blender.obj"
OWNED_TAGS = {b"crease", b"corner", b"hole", b"interpolateboundary", b"creasemethod", b"smoothtriangles"}


def paper(name: str) -> Path:
    shared = find_shared_dir()
    if shared is None:
        pytest.skip("the shared material (../shared next to the repository) is not available")
    return shared / "data" / "paper-models" / name


def copy(source: Path, folder: Path, name: str | None = None) -> Path:
    target = folder / (name or source.name)
    target.write_bytes(source.read_bytes())
    return target


def lines(data: bytes) -> list[bytes]:
    return data.splitlines(keepends=True)      # bytes split on \r\n, \r, \n only


def diff(old: bytes, new: bytes) -> tuple[list[bytes], list[bytes]]:
    """(the old file's lines that went or were replaced, the new file's lines that came), in order."""
    a, b = lines(old), lines(new)
    gone, came = [], []
    for tag, i1, i2, j1, j2 in difflib.SequenceMatcher(None, a, b, autojunk=False).get_opcodes():
        if tag != "equal":
            gone += a[i1:i2]
            came += b[j1:j2]
    return gone, came


def owned(line: bytes) -> bool:
    """A line the viewer may rewrite: v, fs, as and its own t tags."""
    tokens = line.lstrip(b"\xef\xbb\xbf").split()
    if not tokens:
        return False
    return tokens[0] in (b"v", b"fs", b"as") or (tokens[0] == b"t" and len(tokens) > 1 and tokens[1] in OWNED_TAGS)


def editor(mesh: Mesh) -> EditedMesh:
    """The viewer's edited mesh; for a non-manifold shape (the viewer refuses those) over the
    faces' own edges."""
    from viewer.subdiv.topology import TopologyError
    try:
        cage = control_cage(mesh)
        return EditedMesh(mesh, cage.edges, cage.sharpness)
    except TopologyError:
        a = mesh.face_indices
        b = a[np.concatenate([np.arange(1, len(a)), [0]])]
        starts = mesh.face_offsets[:-1]
        ends = mesh.face_offsets[1:] - 1
        b[ends] = a[starts]
        edges = np.unique(np.stack([np.minimum(a, b), np.maximum(a, b)], 1), axis=0)
        sharpness = np.zeros(len(edges), np.float32)
        for (i, j), v in zip(mesh.crease_edges.tolist(), mesh.crease_sharpness):
            sharpness[np.flatnonzero((edges[:, 0] == i) & (edges[:, 1] == j))] = v
        return EditedMesh(mesh, edges, sharpness)


def edge_id(e: EditedMesh, i: int, j: int) -> int:
    i, j = min(i, j), max(i, j)
    found = np.flatnonzero((e.edges[:, 0] == i) & (e.edges[:, 1] == j))
    assert len(found) == 1, (i, j)
    return int(found[0])


def saved_and_back(mesh: Mesh, path: Path) -> Mesh:
    """Save ``mesh`` into ``path`` as the viewer does, read it back, check it is ``mesh``."""
    save_document(mesh, path)
    back = read_obj(path)
    assert_same_mesh(back, mesh)
    return back


# ----------------------------------------------------------------------------------------------
# the paper authors' cube2.obj (a Blender export with fs lines)

def test_cube2_edge_edit_changes_only_its_fs_lines(tmp_path):
    model = copy(paper("cube2.obj"), tmp_path)
    original = model.read_bytes()
    mesh = read_obj(model)
    e = editor(mesh)
    # face 2 is "f 8/8/3 7/9/3 5/10/3 6/11/3" (0-based 7 6 4 5), smooth: its edge 4-5 runs from
    # its vertex 2 to vertex 3, v(n-2) -> v(n-1): value s1
    e.arrays["crease"][edge_id(e, 4, 5)] = 3.0
    edited = e.mesh()
    saved_and_back(edited, model)
    data = model.read_bytes()
    assert data.startswith(b"\xef\xbb\xbf# Blender v2.81")
    gone, came = diff(original, data)
    # the edge 4-5 lies between face 2 and face 5 ("f 6 5 1 2": 5 4 0 1, from vertex 0 to vertex 1:
    # s3): both of their fs lines carry it, nothing else changes
    assert gone == [b"fs 0 0 0 0\n", b"fs 0 0 0 0\n"] and came == [b"fs 3 0 0 0\n", b"fs 0 0 3 0\n"]
    assert lines(data)[-6:] == [b"fs 2 2 2 2\n", b"fs 2 2 2 2\n", b"fs 3 0 0 0\n", b"fs 0 0 0 0\n",
                                b"fs 0 0 0 0\n", b"fs 0 0 3 0\n"]
    # undo: the original bytes
    saved_and_back(mesh, model)
    assert model.read_bytes() == original


def test_cube2_every_kind_of_edit_keeps_every_other_byte(tmp_path):
    model = copy(paper("cube2.obj"), tmp_path)
    original = model.read_bytes()
    mesh = read_obj(model)
    e = editor(mesh)
    e.arrays["crease"][edge_id(e, 0, 4)] = 0.0       # a sharp edge of face 0 made smooth ...
    e.arrays["crease"][edge_id(e, 0, 2)] = 0.5       # ... and one lowered
    e.arrays["vertex"][6] = 4.0                       # vertex sharpness: fs / as cannot hold it
    e.arrays["hole"][3] = True
    e.arrays["move"][1] = [1.25, -1.0, -1.5]         # vertex 2: x and z move, y stays
    edited = e.mesh()
    assert tags_needed(edited) == ["a t corner tag for 1 sharp vertex", "a t hole tag for 1 hole"]
    saved_and_back(edited, model)
    data = model.read_bytes()
    gone, came = diff(original, data)
    assert [line for line in gone if not owned(line)] == [] and [line for line in came if not owned(line)] == []
    assert b"v 1.250000 -1.000000 -1.500000\n" in came and b"v 1.000000 -1.000000 -1.000000\n" in gone
    assert [line for line in came if line.startswith(b"v ")] == [b"v 1.250000 -1.000000 -1.500000\n"]
    assert b"t crease" not in data and data.count(b"\nfs ") == 6          # fs stays fs
    assert data.endswith(b"t corner 1/1/0 6 4\nt hole 1/0/0 3\n")
    # every vt, vn, usemtl, mtllib, o, s line, comment and f line is there as it was, in its place
    keep = [line for line in lines(original) if not owned(line)]
    assert [line for line in lines(data) if not owned(line)] == keep
    assert sum(line.startswith(b"f ") and b"/" in line for line in keep) == 6
    saved_and_back(mesh, model)
    assert model.read_bytes() == original


# ----------------------------------------------------------------------------------------------
# a crafted Blender-style export: BOM, CRLF, groups, two materials, as runs, lines for 8 faces

def test_blender_export_keeps_crlf_bom_and_splits_an_as_run_minimally(tmp_path):
    model = copy(BLENDER, tmp_path)
    original = model.read_bytes()
    mesh = read_obj(model)
    faces = [mesh.face_indices[mesh.face_offsets[f]:mesh.face_offsets[f + 1]].tolist() for f in range(24)]
    e = editor(mesh)
    # an edge of face 1 or 2 (of the faces 0-3 of "as 4 0 0 0 0") whose other face no line covers:
    # the run splits in three, around the one face whose list changes
    f, p = next((f, p) for f in (1, 2) for p in range(4)
                if min(g for g in range(24) if g != f and {faces[f][p], faces[f][(p + 1) % 4]} <= set(faces[g])) >= 8)
    e.arrays["crease"][edge_id(e, faces[f][p], faces[f][(p + 1) % 4])] = 2.5
    edited = e.mesh()
    saved_and_back(edited, model)
    data = model.read_bytes()
    gone, came = diff(original, data)
    values = [b"0"] * 4
    values[(p + 2) % 4] = b"2.5"            # the edge from vertex k - 2 to vertex k - 1 is value k
    before = b"fs 0 0 0 0\r\n" if f == 1 else b"as 2 0 0 0 0\r\n"
    after = b"fs 0 0 0 0\r\n" if f == 2 else b"as 2 0 0 0 0\r\n"
    assert gone == [b"as 4 0 0 0 0\r\n"]
    assert came == [before, b"fs " + b" ".join(values) + b"\r\n", after]
    assert data.startswith(b"\xef\xbb\xbf# Blender v2.93.1") and data.count(b"\r\n") == data.count(b"\n")
    saved_and_back(mesh, model)
    assert model.read_bytes() == original


def test_blender_export_edges_beyond_the_lines_get_new_lines_after_them(tmp_path):
    model = copy(BLENDER, tmp_path)
    original = model.read_bytes()
    mesh = read_obj(model)
    faces = [mesh.face_indices[mesh.face_offsets[f]:mesh.face_offsets[f + 1]].tolist() for f in range(24)]
    e = editor(mesh)
    # an edge whose two faces are both beyond face 7 (the last one the fs / as lines cover)
    for k in range(len(e.edges)):
        i, j = e.edges[k]
        on = [f for f in range(24) if i in faces[f] and j in faces[f]]
        if min(on) >= 11:
            break
    first = min(on)
    e.arrays["crease"][k] = 10.0
    edited = e.mesh()
    saved_and_back(edited, model)
    data = model.read_bytes()
    gone, came = diff(original, data)
    assert gone == []
    # faces 8 .. first - 1 get zeros (as runs), face ``first`` the value, right after "as 2 1 1 1 1"
    assert came[-1].startswith(b"fs ") and b" 10" in came[-1] and came[-1].endswith(b"\r\n")
    assert all(line.startswith(b"as ") for line in came[:-1])
    assert sum(int(line.split()[1]) for line in came[:-1]) == first - 8
    assert lines(data)[-len(came) - 1:] == [b"as 2 1 1 1 1\r\n"] + came
    saved_and_back(mesh, model)
    assert model.read_bytes() == original


def test_blender_export_a_move_rewrites_only_the_moved_coordinates(tmp_path):
    model = copy(BLENDER, tmp_path)
    original = model.read_bytes()
    mesh = read_obj(model)
    e = editor(mesh)
    e.arrays["move"][4] = [-1.0, 0.1, 0.3333333333333333]        # x stays; z has no exact 6-decimal text
    e.arrays["move"][7] = [-1.0, 1.5, -0.25]
    saved_and_back(e.mesh(), model)
    gone, came = diff(original, model.read_bytes())
    assert gone == [b"v -1.000000 0.000000 0.000000\r\n", b"v -1.000000 1.000000 0.000000\r\n"]
    assert came == [b"v -1.000000 0.100000 0.3333333333333333\r\n", b"v -1.000000 1.500000 -0.250000\r\n"]


def test_vertex_sharpness_in_an_fs_file_is_said_before_saving_and_goes_to_t_corner(tmp_path):
    model = copy(BLENDER, tmp_path)
    mesh = read_obj(model)
    assert tags_needed(mesh) == []
    e = editor(mesh)
    e.arrays["vertex"][[3, 9]] = [2.0, 10.0]
    edited = e.mesh()
    assert tags_needed(edited) == ["t corner tags for 2 sharp vertices"]
    saved_and_back(edited, model)
    assert model.read_bytes().endswith(b"as 2 1 1 1 1\r\nt corner 1/1/0 3 2\r\nt corner 1/1/0 9 10\r\n")
    # a file with t tags only needs nothing said
    tags = read_obj(SHAPES / "catmark_cube_creases1.obj")
    e = editor(tags)
    e.arrays["vertex"][0] = 1.0
    assert tags_needed(e.mesh()) == []


# ----------------------------------------------------------------------------------------------
# t tags (OpenSubdiv's shapes)

def test_opensubdiv_shape_tags_are_rewritten_in_place(tmp_path):
    model = copy(SHAPES / "catmark_torus_creases0.obj", tmp_path)
    original = model.read_bytes()
    mesh = read_obj(model)
    tag_lines = [line for line in lines(original) if line.startswith(b"t crease")]
    i, j, s = tag_lines[0].split()[3:]
    e = editor(mesh)
    e.arrays["crease"][edge_id(e, int(i), int(j))] = 4.5            # a tagged edge: its tag changes
    e.arrays["crease"][edge_id(e, *map(int, tag_lines[1].split()[3:5]))] = 0.0   # its only tag goes
    free = next(k for k in range(len(e.edges)) if e.arrays["crease"][k] == 0 and k != edge_id(
        e, *map(int, tag_lines[1].split()[3:5])))
    e.arrays["crease"][free] = 1.0                                    # an untagged edge: a new tag
    e.arrays["hole"][2] = True
    edited = e.mesh()
    saved_and_back(edited, model)
    data = model.read_bytes()
    gone, came = diff(original, data)
    a, b = e.edges[free]
    assert gone == [tag_lines[0], tag_lines[1]]
    assert came == [b"t crease 2/1/0 %s %s 4.5\n" % (i, j), b"t crease 2/1/0 %d %d 1\n" % (a, b),
                    b"t hole 1/0/0 2\n"]
    saved_and_back(mesh, model)
    assert model.read_bytes() == original


def test_tags_with_several_values_repeats_and_options(tmp_path):
    text = ("# a strip of three quads\nv 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\nv 3 1 0\n"
            "f 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\n"
            "t crease 6/1/0 0 1 1 2 2 3 2.0  # the bottom row\n"
            "t crease 2/1/0 4 5 5\nt crease 2/1/0 5 4 1\n"
            "t corner 2/2/0 0 3 1 1\n"
            "t hole 2/0/0 0 2\n"
            "t interpolateboundary 1/0/0 1\nt interpolateboundary 1/0/0 2\n"
            "t vertexedit 1/0/1 0 set\n")
    model = tmp_path / "strip.obj"
    model.write_text(text)
    mesh = read_obj(model)
    e = editor(mesh)
    e.arrays["crease"][edge_id(e, 1, 2)] = 3.0        # one pair of a shared-value tag
    e.arrays["crease"][edge_id(e, 4, 5)] = 0.0        # two tags name it: the last one becomes 0
    e.arrays["vertex"][3] = 0.0                       # one vertex of a two-vertex corner tag
    e.arrays["hole"][0] = False
    edited = dataclasses.replace(e.mesh(), interpolate_boundary="none", crease_method="chaikin")
    saved_and_back(edited, model)
    new = model.read_text().splitlines()
    assert new[12:] == ["t crease 6/3/0 0 1 1 2 2 3 2.0 3 2.0  # the bottom row", "t crease 2/1/0 4 5 5",
                        "t crease 2/1/0 5 4 0", "t corner 1/1/0 0 1", "t hole 1/0/0 2",
                        "t interpolateboundary 1/0/0 1", "t interpolateboundary 1/0/0 0",
                        "t vertexedit 1/0/1 0 set", "t creasemethod 0/0/1 chaikin"]
    # an option unset: its tags go
    saved_and_back(dataclasses.replace(edited, interpolate_boundary=None), model)
    assert "interpolateboundary" not in model.read_text()
    saved_and_back(mesh, model)
    assert model.read_text() == text


def test_a_tag_and_fs_on_one_edge_the_larger_wins_both_are_lowered(tmp_path):
    text = ("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\nf 1 2 5 4\nf 2 3 6 5\n"
            "t crease 2/1/0 0 1 7\nfs 0 0 2 0\nfs 0 4 0 0\n")
    model = tmp_path / "mixed.obj"
    model.write_text(text)
    mesh = read_obj(model)
    e = editor(mesh)
    assert e.arrays["crease"][edge_id(e, 0, 1)] == 7 and e.arrays["crease"][edge_id(e, 1, 4)] == 4
    e.arrays["crease"][edge_id(e, 0, 1)] = 1.0        # the tag decides: it becomes 1, the fs 2 comes down
    e.arrays["crease"][edge_id(e, 1, 4)] = 6.0        # fs decides (face 2's s2): it rises
    saved_and_back(e.mesh(), model)
    assert model.read_text().splitlines()[8:] == ["t crease 2/1/0 0 1 1", "fs 0 0 1 0", "fs 0 6 0 0"]
    saved_and_back(mesh, model)
    assert model.read_text() == text
    # lowered below every value that gives it: the tag (3) where fs (5) decides, and both faces'
    # unequal values (2 and 4) of the shared edge 1-4
    text = ("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\nf 1 2 5 4\nf 2 3 6 5\n"
            "t crease 2/1/0 0 1 3\nfs 0 0 5 2\nfs 0 4 0 0\n")
    model.write_text(text)
    mesh = read_obj(model)
    e = editor(mesh)
    assert e.arrays["crease"][edge_id(e, 0, 1)] == 5 and e.arrays["crease"][edge_id(e, 1, 4)] == 4
    e.arrays["crease"][[edge_id(e, 0, 1), edge_id(e, 1, 4)]] = 1.0
    saved_and_back(e.mesh(), model)
    assert model.read_text().splitlines()[8:] == ["t crease 2/1/0 0 1 1", "fs 0 0 1 1", "fs 0 1 0 0"]


# ----------------------------------------------------------------------------------------------
# the .sharp sidecar, line ends, continued lines

def test_a_sharp_sidecar_is_rewritten_and_the_obj_left_alone(tmp_path):
    obj = copy(SHAPES / "catmark_cube.obj", tmp_path, "cube.obj")
    sidecar = tmp_path / "cube.sharp"
    sidecar.write_bytes(b"# edges of the first two faces\r\nas 2 1 1 1 1\r\n")
    original_obj, original_sidecar = obj.read_bytes(), sidecar.read_bytes()
    os.utime(obj, ns=(1_000_000_000, 1_000_000_000))
    mesh = read_obj(obj)
    assert mesh.layout.sidecar is not None and mesh.layout.uses_face_sharpness
    e = editor(mesh)
    k = int(np.flatnonzero(e.arrays["crease"] == 1)[0])
    e.arrays["crease"][k] = 2.0
    edited = e.mesh()
    assert save_document(edited, obj) == ["sharpness written to cube.sharp"]
    assert obj.read_bytes() == original_obj and obj.stat().st_mtime_ns == 1_000_000_000   # not written
    data = sidecar.read_bytes()
    assert data.startswith(b"# edges of the first two faces\r\n") and b"t crease" not in data
    assert_same_mesh(read_obj(obj), edited)
    # save as: a new OBJ (its own lines) and a new sidecar beside it; the old ones stay
    other = tmp_path / "other.obj"
    save_document(edited, other)
    assert other.read_bytes() == original_obj and (tmp_path / "other.sharp").read_bytes() == data
    assert_same_mesh(read_obj(other), edited)
    # a move changes the OBJ's v line, the sidecar as it is
    e.arrays["move"][0] = [0.0, 0.0, 0.0]
    saved_and_back(e.mesh(), obj)
    assert sidecar.read_bytes() == data and len(diff(original_obj, obj.read_bytes())[0]) == 1
    saved_and_back(mesh, obj)
    assert obj.read_bytes() == original_obj and sidecar.read_bytes() == original_sidecar


@pytest.mark.parametrize("ending", [b"\n", b"\r\n", b"\r"])
def test_line_ends_and_a_missing_last_line_end(tmp_path, ending):
    body = [b"# two quads", b"v 0 0 0", b"v 1 0 0", b"v 2 0 0", b"v 0 1 0", b"v 1 1 0", b"v 2 1 0",
            b"f 1 2 5 4", b"f 2 3 6 5", b"fs 1 0 0 0"]
    model = tmp_path / "ends.obj"
    model.write_bytes(ending.join(body))                      # no line end after the last line
    mesh = read_obj(model)
    e = editor(mesh)
    e.arrays["crease"][edge_id(e, 1, 2)] = 2.0                # face 2's s3: beyond the fs line
    e.arrays["vertex"][0] = 3.0
    saved_and_back(e.mesh(), model)
    assert model.read_bytes() == ending.join(body + [b"fs 0 0 2 0", b"t corner 1/1/0 0 3"]) + ending
    saved_and_back(mesh, model)
    assert model.read_bytes() == ending.join(body)


def test_continued_lines_and_comments_after_statements(tmp_path):
    text = ("v 0 0 0 # origin\nv 1 \\\n  0 0\nv 1 1 0\nv 0 1 0\n"
            "f 1//1 2//1 3//1 4//1\nvn 0 0 1\nfs 1 1 0 0   # two edges\n")
    model = tmp_path / "cont.obj"
    model.write_text(text)
    mesh = read_obj(model)
    e = editor(mesh)
    e.arrays["move"][0] = [0.5, 0.0, 0.0]
    e.arrays["move"][1] = [1.0, 0.25, 0.0]
    e.arrays["crease"][edge_id(e, 3, 0)] = 0.0                # s2: v3 -> v0
    saved_and_back(e.mesh(), model)
    assert model.read_text() == ("v 0.5 0 0 # origin\nv 1 0.25 0\nv 1 1 0\nv 0 1 0\n"
                                 "f 1//1 2//1 3//1 4//1\nvn 0 0 1\nfs 1 0 0 0   # two edges\n")
    saved_and_back(mesh, model)
    assert model.read_text() == text


# ----------------------------------------------------------------------------------------------
# every model: no edit gives the same bytes; random edits read back exactly and touch only owned lines

def _models():
    params = [pytest.param(p, id=p.name) for p in sorted(SHAPES.glob("*.obj")) if p.stem not in DEGENERATE]
    params.append(pytest.param(BLENDER, id="blender-export"))
    params += [pytest.param(asset_path(n), id="asset-" + n) for n in ("cube_creases.obj", "suzanne_creases.obj")]
    shared = find_shared_dir()
    if shared is None:
        params.append(pytest.param(None, id="paper-models", marks=pytest.mark.skip(reason="../shared is absent")))
    else:
        params += [pytest.param(p, id="paper-" + p.name)
                   for p in sorted((shared / "data" / "paper-models").glob("*.obj"))]
    return params


@pytest.mark.parametrize("path", _models())
def test_random_edits_read_back_exactly_and_touch_only_their_lines(path):
    mesh = read_obj(path)
    layout = mesh.layout
    original = path.read_bytes()
    assert layout.obj.encoded(rewrite_obj(mesh, layout).obj) == original       # no edit: the same bytes
    rng = np.random.default_rng(sum(path.name.encode()))
    for trial in range(3):
        e = editor(mesh)
        moved = set()
        for _ in range(int(rng.integers(1, 8))):
            kind = rng.choice(["crease", "crease", "crease", "vertex", "hole", "move"])
            if kind == "crease":
                e.arrays["crease"][rng.integers(len(e.edges))] = rng.choice([0.0, 0.5, 1.0, 2.5, 3.0, 10.0])
            elif kind == "vertex":
                e.arrays["vertex"][rng.integers(mesh.num_vertices)] = rng.choice([0.0, 1.0, 4.0])
            elif kind == "hole" and mesh.num_faces > 1:
                f = rng.integers(mesh.num_faces)
                e.arrays["hole"][f] = not e.arrays["hole"][f]
            elif kind == "move":
                v = int(rng.integers(mesh.num_vertices))
                e.arrays["move"][v] += rng.normal(size=3) * 0.1
                moved.add(v)
        edited = e.mesh()
        result = rewrite_obj(edited, layout)
        new = layout.obj.encoded(result.obj)
        side = None if result.sidecar is None else SourceText("x.sharp", result.sidecar)
        assert_same_mesh(parse_obj_sources(SourceText(str(path), result.obj, layout.obj.bom), side, quiet=True),
                         edited)
        assert new.startswith(b"\xef\xbb\xbf") == original.startswith(b"\xef\xbb\xbf")
        keep = [line for line in lines(original) if not owned(line)]
        assert [line for line in lines(new) if not owned(line)] == keep
        old_v = [line for line in lines(original) if line.startswith(b"v ")]
        new_v = [line for line in lines(new) if line.startswith(b"v ")]
        assert [k for k in range(len(old_v)) if old_v[k] != new_v[k]] == sorted(moved)


def test_a_rewrite_that_would_not_read_back_is_refused_and_nothing_written(tmp_path, monkeypatch):
    import viewer.mesh.obj_save as obj_save
    model = copy(SHAPES / "catmark_cube_creases1.obj", tmp_path)
    original = model.read_bytes()
    mesh = read_obj(model)
    e = editor(mesh)
    e.arrays["crease"][0] += 1.0
    real = obj_save.rewrite_obj
    monkeypatch.setattr(obj_save, "rewrite_obj", lambda m, layout: real(mesh, layout))   # a bug: the edit lost
    with pytest.raises(SemisharpError, match="would not read back as the edited model .crease sharpness.; "
                                             "nothing was written"):
        save_obj(e.mesh(), model)
    assert model.read_bytes() == original and sorted(p.name for p in tmp_path.iterdir()) == [model.name]


def test_a_mesh_with_other_faces_is_saved_as_the_extended_obj(tmp_path):
    model = copy(SHAPES / "catmark_cube.obj", tmp_path)
    mesh = read_obj(model)
    square = Mesh.from_faces([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2, 3]], creases={(0, 1): 2.0})
    save_document(dataclasses.replace(square, layout=mesh.layout), model)       # faces differ from the file's
    text = model.read_text()
    assert text.startswith("# semisharp OBJ: 4 vertices, 1 faces") and "t crease 2/1/0 0 1 2" in text
