"""The paper authors' fs/as edge order on their own models (../shared/data/paper-models, not shipped).

SPEC §2: for a face v0 .. v(n-1), value k (0-based) of an fs/as list belongs to the edge from vertex
k-2 to vertex k-1 (indices mod n).  Here every model is converted with ``semisharp convert`` and the
``t crease`` tags it writes are compared with the edges that rule gives, worked out in this file from
the raw lines (v, f, fs, as; a ``NAME.sharp`` next to the OBJ where there is one) without the reader.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
import pytest

from conftest import find_shared_dir
from viewer.cli import main
from viewer.mesh.obj import read_obj


def _paper_models():
    shared = find_shared_dir()
    folder = shared / "data" / "paper-models" if shared else None
    if folder is None or not folder.is_dir():
        return [pytest.param(None, id="paper-models", marks=pytest.mark.skip(reason="../shared is absent"))]
    return [pytest.param(p.name, id=p.stem) for p in sorted(folder.glob("*.obj"))]


def _statements(path: Path):
    """Token lists of the file's lines (byte-order mark, CR line ends and # comments removed)."""
    text = path.read_bytes().decode("utf-8-sig").replace("\r\n", "\n").replace("\r", "\n")
    for raw in text.split("\n"):
        tokens = raw.split("#", 1)[0].split()
        if tokens:
            yield tokens


def _sharp_lists(statements):
    """The fs/as lines as one value list per covered face, in face order."""
    lists = []
    for tokens in statements:
        if tokens[0] == "fs":
            lists.append([float(t) for t in tokens[1:]])
        elif tokens[0] == "as":
            lists.extend([[float(t) for t in tokens[2:]]] * int(tokens[1]))
    return lists


def raw_model(path: Path):
    """(faces as 0-based vertex lists, [fs/as value lists of the OBJ, of the sidecar if any])."""
    faces, nv = [], 0
    statements = list(_statements(path))
    for tokens in statements:
        if tokens[0] == "v":
            nv += 1
        elif tokens[0] == "f":
            refs = [int(t.split("/")[0]) for t in tokens[1:]]
            faces.append([r - 1 if r > 0 else nv + r for r in refs])
    sources = [_sharp_lists(statements)]
    sidecar = path.with_suffix(".sharp")
    if sidecar.is_file():
        sources.append(_sharp_lists(_statements(sidecar)))
    return faces, sources


def expected_creases(faces, sources, edge_of):
    """{(i, j) with i < j: sharpness}: every source starts at face 0; the larger value wins; 0 is absent.

    edge_of(face, k) is the (a, b) vertex pair that value k of the face belongs to.
    """
    best: dict = {}
    for lists in sources:
        for face, values in zip(faces, lists):
            if not any(values):
                continue                # all-zero lines say nothing (also the misfit ones, which only warn)
            assert len(values) == len(face)
            for k, s in enumerate(values):
                a, b = edge_of(face, k)
                key = (min(a, b), max(a, b))
                best[key] = max(best.get(key, 0.0), float(np.float32(s)))
    return {e: s for e, s in best.items() if s > 0}


def authors_edge(face, k):
    """SPEC §2: value k belongs to the edge from vertex k-2 to vertex k-1."""
    n = len(face)
    return face[(k - 2) % n], face[(k - 1) % n]


def next_edge(face, k):
    """The other reading, k -> k+1 (only to show which models tell the two apart)."""
    return face[k], face[(k + 1) % len(face)]


def written_creases(text: str) -> dict:
    out = {}
    for line in text.splitlines():
        tokens = line.split()
        if tokens[:3] == ["t", "crease", "2/1/0"]:
            i, j, s = int(tokens[3]), int(tokens[4]), float(tokens[5])
            assert (i, j) not in out and i < j
            out[(i, j)] = float(np.float32(s))
        else:
            assert not tokens or tokens[0] != "t" or tokens[1] != "crease", line
    return out


# the models whose lines with unequal values make the two readings differ
ORDER_SENSITIVE = {"cube4Dart", "Tetrahedron4Dart", "ItaPaperGeomDart", "cube2and5", "pipes-triangle3",
                   "loop-irregular-mid4"}


@pytest.mark.parametrize("name", _paper_models())
def test_convert_writes_the_creases_of_the_authors_edge_order(shared_dir, tmp_path, name):
    src = shared_dir / "data" / "paper-models" / name
    faces, sources = raw_model(src)
    expected = expected_creases(faces, sources, authors_edge)

    out = tmp_path / "converted.obj"
    with contextlib.redirect_stderr(io.StringIO()):
        assert main(["convert", str(src), "-o", str(out)]) == 0
    text = out.read_text()
    assert written_creases(text) == expected

    # reading the converted file again gives the same creases, and the same mesh as the source
    again = read_obj(out)
    assert {tuple(e): float(s) for e, s in zip(again.crease_edges.tolist(), again.crease_sharpness)} == expected
    with contextlib.redirect_stderr(io.StringIO()):
        source = read_obj(src)
    assert np.array_equal(again.crease_edges, source.crease_edges)
    assert again.crease_sharpness.tobytes() == source.crease_sharpness.tobytes()
    assert again.face_indices.tobytes() == source.face_indices.tobytes()

    # the test can tell the orders apart exactly where the authors' lines have unequal values
    differs = expected != expected_creases(faces, sources, next_edge)
    assert differs == (src.stem in ORDER_SENSITIVE), src.stem


def test_cube4dart_crease_chain(shared_dir):
    """cube4Dart's one line, fs 4 4 4 0 on face 1 5 7 3: the chain 7-3-1-5 (1-based), edge 5-7 smooth."""
    mesh = read_obj(shared_dir / "data" / "paper-models" / "cube4Dart.obj")
    faces, _ = raw_model(shared_dir / "data" / "paper-models" / "cube4Dart.obj")
    v0, v1, v2, v3 = faces[0]
    chain = {tuple(sorted(e)): 4.0 for e in ((v2, v3), (v3, v0), (v0, v1))}
    assert {tuple(e): float(s) for e, s in zip(mesh.crease_edges.tolist(), mesh.crease_sharpness)} == chain
