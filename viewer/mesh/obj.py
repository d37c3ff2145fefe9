"""Wavefront OBJ with creases: read into a :class:`Mesh` (recording the file for saving), write.

Reading (SPEC §2) accepts, in any mix:

* OpenSubdiv tags ``t NAME ni/nf/ns <ni ints> <nf floats> <ns strings>``:
  ``crease`` (the ints are DISJOINT vertex pairs, 0-based; one float for all pairs or one per
  pair), ``corner`` (one float for all vertices or one per vertex), ``hole`` (face indices),
  ``interpolateboundary`` (0 none, 1 edge-and-corner, 2 edge-only), ``creasemethod``
  (normal -> "uniform", chaikin) and ``smoothtriangles`` (catmark, smooth).  When tags name the
  same edge (or corner) twice, the last one wins.  The face-varying tags
  (``facevaryinginterpolateboundary``, ``facevaryingpropagatecorners``) have no effect on vertex
  data and are ignored silently; any other tag is ignored with a one-line warning on stderr.
* The paper authors' lines ``fs s1 .. sn`` (the edges of ONE face, in face order, in the edge order
  of the authors' tool: for a face v0 .. v(n-1), s1 is the edge v(n-2)v(n-1), s2 is v(n-1)v0, s3 is
  v0v1, ...) and ``as y s1 .. sn`` (the same list for the next y faces), after the faces or in a
  sidecar ``NAME.sharp`` next to ``NAME.obj`` (the same lines).
  Each source (the OBJ, the sidecar) starts at face 0.  Faces not covered give 0; where two faces
  (or the two sources) disagree on an edge the larger value wins, and between a ``t crease`` and
  fs/as the larger value wins.
* Ordinary OBJ noise: vt, vn, vp, o, g, s, usemtl, mtllib, l, p, comments (also after data),
  ``v/vt/vn`` and ``v//vn`` face tokens, negative (relative) indices, a UTF-8 byte-order mark,
  CRLF (or CR) line ends, a trailing backslash that continues a line, ``v`` lines with a w or
  colour values after x y z (only x y z are used).

Decisions (SPEC §2 leaves them open):

* Sharpness is float32 (``np.float32(float(text))``, as OpenSubdiv) and must be finite and >= 0
  (10 or more is infinitely sharp).  Zero sharpness is not stored: a crease of 0 is a smooth edge.
* Positive face indices may refer to vertices defined later in the file (checked at the end);
  negative ones count back from the vertices read so far.
* A face needs 3 or more distinct vertices.  A face that repeats a vertex is refused (file:line):
  it is degenerate or non-manifold (OpenSubdiv's non-manifold regression shapes do it on purpose,
  ``f 4 3 5 5``, ``f 95 96 95 97``), and non-manifold meshes are refused as a whole.
* A ``t crease`` must name an edge of some face (not a degenerate one).
* An fs/as line whose count of values differs from its face's count of edges is an error, unless
  all its values are 0: then it says nothing and only a warning is printed (the authors' Spot2.obj
  gives "fs 0 0 0 0" for its pentagons and triangles).  fs/as lines for more faces than the mesh
  has are an error.
* Edge order of fs/as is SPEC §2's, the one the authors' tool (objfile.cpp + mesh.cpp) reads: value
  k (0-based) belongs to the edge from the face's vertex k-2 to vertex k-1, indices mod n.  Read as
  the edge k -> k+1 instead, every line with unequal values would sharpen other edges: cube4Dart's
  crease chain would land on the mirrored side of the cube.

Every error is a SemisharpError ``"PATH:LINE: message"``; warnings go to stderr as
``semisharp: PATH:LINE: warning: ...``, once per kind and file.

The Mesh read carries an ``ObjLayout`` (``Mesh.layout``): the file's text and its sidecar's, the
lines of every ``v``, owned ``t`` and ``fs`` / ``as`` statement and the content as read, from
which viewer.mesh.obj_save writes the edited mesh back into the same file changing only the lines
of what was edited (the viewer's save).

Writing a mesh as new text (``format_obj``, ``write_obj``: ``convert`` and the recovery files)
produces ``v`` lines (``repr`` of each float64: shortest round-trip text), 1-based ``f`` lines,
then one ``t crease 2/1/0 i j s`` per crease edge, ``t corner 1/1/0 v s`` per corner, one
``t hole`` and the option tags the mesh carries, so that ``read_obj(write_obj(m))`` is ``m`` again
(positions and float32 sharpness bit-exact) and writing that again gives the same bytes.
"""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..atomic import write_text_atomic
from ..errors import SemisharpError
from ..options import SMOOTH_TRIANGLES
from .mesh import Mesh, corner_neighbours, offsets_from_sizes

BOUNDARY_FROM_TAG = {0: "none", 1: "edge-and-corner", 2: "edge-only"}
BOUNDARY_TO_TAG = {name: k for k, name in BOUNDARY_FROM_TAG.items()}
CREASE_METHOD_FROM_TAG = {"normal": "uniform", "uniform": "uniform", "chaikin": "chaikin"}
CREASE_METHOD_TO_TAG = {"uniform": "normal", "chaikin": "chaikin"}

# Statements that carry nothing for subdivision and are skipped without a word.
_IGNORED_STATEMENTS = frozenset(
    "vt vn vp o g s usemtl mtllib l p mg maplib usemap lod bevel c_interp d_interp "
    "shadow_obj trace_obj ctech stech".split())
_SILENT_TAGS = frozenset({"facevaryinginterpolateboundary", "facevaryingpropagatecorners"})
_MAX_INDEX = 1 << 40   # an index beyond this cannot be a real vertex count: refuse before numpy
_FLOAT32_OVERFLOW = 2.0 ** 128 - 2.0 ** 103   # the smallest float64 that rounds to inf in float32
_BOM = b"\xef\xbb\xbf"


# --------------------------------------------------------------------------------------------
# reading

def read_obj(path, sharp_sidecar: bool = True) -> Mesh:
    """Read an OBJ file (and, with sharp_sidecar, ``NAME.sharp`` beside it) into a Mesh.

    The Mesh's ``layout`` (an ObjLayout) records the file's text and which line each ``v``,
    ``t`` and ``fs`` / ``as`` statement came from, for writing it back losslessly
    (viewer.mesh.obj_save).  Raises SemisharpError naming the file (and line) for anything that is
    not a valid mesh.
    """
    path = Path(path)
    obj = _read_source(path)
    sidecar_path = path.with_suffix(".sharp")
    sidecar = None
    if sharp_sidecar and sidecar_path != path and sidecar_path.is_file():
        sidecar = _read_source(sidecar_path)
    return parse_obj_sources(obj, sidecar)


@dataclass(frozen=True)
class SourceText:
    """One file as read: its name, its text (decoded, without the byte-order mark, line ends as
    they are in the file) and whether it started with a byte-order mark."""

    path: str
    text: str
    bom: bool = False

    def encoded(self, text: str | None = None) -> bytes:
        """``text`` (default: the file's own) as the file's bytes: UTF-8, the mark if it had one."""
        return (_BOM if self.bom else b"") + (self.text if text is None else text).encode("utf-8")


def parse_obj_sources(obj: SourceText, sidecar: SourceText | None = None, quiet: bool = False) -> Mesh:
    """The Mesh of an OBJ text and its optional ``.sharp`` sidecar text (what read_obj reads);
    ``quiet``: no warnings on stderr."""
    parser = _Parser(obj.path, quiet=quiet)
    parser.parse(logical_lines(obj.text), obj.path)
    if sidecar is not None:
        parser.parse(logical_lines(sidecar.text), sidecar.path, sidecar=True)
    return parser.finish(obj, sidecar)


def _read_source(path: Path) -> SourceText:
    name = str(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise SemisharpError("no such file", name) from None
    except IsADirectoryError:
        raise SemisharpError("is a directory, not an OBJ file", name) from None
    except OSError as err:
        raise SemisharpError(f"cannot read: {err.strerror}", name) from None
    return decode_source(data, name)


def decode_source(data: bytes, name: str) -> SourceText:
    """The SourceText of a file's bytes; SemisharpError for NUL bytes or text that is not UTF-8."""
    bom = data.startswith(_BOM)
    if bom:
        data = data[len(_BOM):]
    nul = data.find(b"\0")
    if nul >= 0:
        raise SemisharpError("binary data (NUL byte), not an OBJ text file", name, data.count(b"\n", 0, nul) + 1)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise SemisharpError("not UTF-8 text", name, data.count(b"\n", 0, err.start) + 1) from None
    return SourceText(name, text, bom)


def logical_lines(text: str):
    """The text's logical lines as (first line number, last line number, text without comment);
    CRLF, CR and LF end lines, a trailing backslash continues one."""
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    pending, start = "", 0
    for number, raw in enumerate(text.split("\n"), 1):
        body = raw.split("#", 1)[0]
        stripped = body.rstrip()
        if stripped.endswith("\\"):
            if not pending:
                start = number
            pending += stripped[:-1] + " "
            continue
        if pending:
            yield start, number, pending + body
            pending = ""
        elif body and not body.isspace():
            yield number, number, body
    if pending:
        yield start, number, pending


def physical_lines(text: str) -> list[str]:
    """The text's physical lines, each with its own line end (CRLF, CR or LF; the last may have
    none), numbered as the reader numbers them (line k is element k - 1)."""
    return _PHYSICAL_LINE.findall(text)


_PHYSICAL_LINE = re.compile(r"[^\r\n]*(?:\r\n|\r|\n)|[^\r\n]+\Z")


@dataclass(frozen=True)
class TagRecord:
    """A ``t`` statement the viewer owns (crease, corner, hole, interpolateboundary, creasemethod,
    smoothtriangles): its lines, its name and its values as written (floats as their text)."""

    name: str
    first: int                  # first and last physical line (1-based)
    last: int
    ints: tuple
    floats: tuple               # texts
    strings: tuple


@dataclass(frozen=True)
class SharpRecord:
    """An ``fs`` (y = 1) or ``as y`` statement: its lines, the faces it covers and its value texts."""

    keyword: str                # "fs" or "as"
    first: int
    last: int
    y: int
    values: tuple               # texts


@dataclass(frozen=True)
class ObjLayout:
    """What the reader saw, to write the file back changing only the lines of what was edited
    (viewer.mesh.obj_save): the texts of the OBJ and of its ``.sharp`` sidecar (None: none was
    read), the line of every vertex, the tag and fs / as statements, and the content they gave
    (the Mesh as read: positions, faces, sharpness, holes, option tags; copies)."""

    obj: SourceText
    sidecar: SourceText | None
    vertex_lines: np.ndarray    # (n, 2) first and last physical line of each vertex's v statement
    tags: tuple                 # TagRecords in file order
    sharp: tuple                # (OBJ records, sidecar records): SharpRecords in face order
    content: Mesh               # the mesh as read (its own arrays, no layout)

    @property
    def uses_face_sharpness(self) -> bool:
        """Whether the file (or its sidecar) holds sharpness in fs / as lines."""
        return any(self.sharp)


class _Parser:
    """Collects the statements of one OBJ (plus sidecar) and turns them into a Mesh at the end."""

    def __init__(self, path: str, quiet: bool = False):
        self.path = path
        self.quiet = quiet
        self.vertex_lines: list[int] = []          # first, last physical line of each v statement
        self.tag_records: list[TagRecord] = []
        self.positions: list[float] = []
        self.indices: list[int] = []
        self.sizes: list[int] = []
        self.face_lines: list[int] = []
        # tag records, in file order: (i, j, s, line), (v, s, line), (f, line)
        self.creases: list[tuple[int, int, float, int]] = []
        self.corners: list[tuple[int, float, int]] = []
        self.holes: list[tuple[int, int]] = []
        self.options: dict[str, str] = {}
        self.warned: set[str] = set()
        # fs/as records per source (file): [(y faces, values, line)] in face order, and as SharpRecords
        self.sharp_sources: list[tuple[str, list]] = []
        self.sharp_records: list[list] = []

    # ---- statements ------------------------------------------------------------------------
    def parse(self, lines, where: str, sidecar: bool = False):
        """Take the statements of ``lines`` (from file ``where``; a sidecar has only fs/as lines)."""
        records: list = []
        self.sharp_sources.append((where, records))
        kept: list = []
        self.sharp_records.append(kept)
        for line, last, text in lines:
            tokens = text.split()
            if not tokens:
                continue
            key = tokens[0]
            if sidecar and key not in ("fs", "as"):
                raise SemisharpError(f"only fs and as lines may appear in a .sharp file (got {key!r})", where, line)
            if key == "v":
                self._vertex(tokens, line)
                self.vertex_lines += (line, last)
            elif key == "f":
                self._face(tokens, line)
            elif key == "t":
                self._tag(tokens, line, last)
            elif key == "fs":
                records.append((1, self._sharpnesses(tokens[1:], "fs", line, where), line))
                kept.append(SharpRecord("fs", line, last, 1, tuple(tokens[1:])))
            elif key == "as":
                if len(tokens) < 2:
                    raise SemisharpError("as needs a face count y and values", where, line)
                y, = self._ints(tokens[1:2], "as", line, where)
                if y < 1:
                    raise SemisharpError(f"as: face count must be >= 1 (got {y})", where, line)
                if y > _MAX_INDEX:
                    raise SemisharpError(f"as: face count {y} is absurdly large", where, line)
                records.append((y, self._sharpnesses(tokens[2:], "as", line, where), line))
                kept.append(SharpRecord("as", line, last, y, tuple(tokens[2:])))
            elif key in _IGNORED_STATEMENTS:
                continue
            else:
                self._warn(f"unknown statement {key!r} ignored", line, key)

    def _vertex(self, tokens, line):
        if len(tokens) < 4:
            raise SemisharpError(f"v needs 3 numbers (got {len(tokens) - 1})", self.path, line)
        xyz = self._floats(tokens[1:4], "v", line)
        for tok, value in zip(tokens[1:4], xyz):
            if not math.isfinite(value):
                raise SemisharpError(f"v: coordinate {tok!r} is not a finite number", self.path, line)
        self.positions.extend(xyz)

    def _face(self, tokens, line):
        if len(tokens) < 4:
            raise SemisharpError(f"face has {len(tokens) - 1} vertices (at least 3 needed)", self.path, line)
        refs = self._ints([tok.split("/", 1)[0] for tok in tokens[1:]], "f", line)
        if min(refs) > 0 and max(refs) <= _MAX_INDEX:
            face = [k - 1 for k in refs]
        else:
            nv = len(self.positions) // 3
            face = []
            for k in refs:
                if k == 0:
                    raise SemisharpError("face index 0 (OBJ indices start at 1)", self.path, line)
                if abs(k) > _MAX_INDEX:
                    raise SemisharpError(f"face index {k} is absurdly large", self.path, line)
                if k < 0 and k + nv < 0:
                    raise SemisharpError(f"relative face index {k} reaches before the first vertex", self.path, line)
                face.append(k + nv if k < 0 else k - 1)     # relative: -1 is the last vertex read so far
        # A face that repeats a vertex is degenerate (OpenSubdiv's non-manifold regression shapes do it on
        # purpose: "f 4 3 5 5", "f 95 96 95 97"); non-manifold input is refused, so it is refused here.
        if len(set(face)) < len(face):
            dup = next(v for v in face if face.count(v) > 1)
            raise SemisharpError(f"face repeats vertex {dup + 1} (degenerate or non-manifold faces are not supported)",
                                 self.path, line)
        self.indices.extend(face)
        self.sizes.append(len(face))
        self.face_lines.append(line)

    def _tag(self, tokens, line, last=None):
        last = line if last is None else last
        if len(tokens) == 6 and tokens[1] == "crease" and tokens[2] == "2/1/0":   # by far the most common tag
            i, j = self._ints(tokens[3:5], "t crease", line)
            if max(abs(i), abs(j)) <= _MAX_INDEX:
                self.creases.append((i, j, self._sharpnesses(tokens[5:], "t crease", line)[0], line))
                self.tag_records.append(TagRecord("crease", line, last, (i, j), (tokens[5],), ()))
                return
        if len(tokens) < 3:
            raise SemisharpError("t needs a name and counts ni/nf/ns", self.path, line)
        name, counts = tokens[1], tokens[2].split("/")
        try:
            ni, nf, ns = (int(c) for c in counts)
            if min(ni, nf, ns) < 0:
                raise ValueError
        except ValueError:
            raise SemisharpError(f"t {name}: bad counts {tokens[2]!r} (expected ni/nf/ns)", self.path, line) from None
        values = tokens[3:]
        if len(values) != ni + nf + ns:
            raise SemisharpError(f"t {name}: counts {tokens[2]} need {ni + nf + ns} values, got {len(values)}",
                                 self.path, line)
        if name in _SILENT_TAGS:
            return
        if name not in ("crease", "corner", "hole", "interpolateboundary", "creasemethod", "smoothtriangles"):
            self._warn(f"unknown tag 't {name}' ignored", line, "t " + name)
            return
        ints = self._ints(values[:ni], f"t {name}", line)
        if ints and max(abs(min(ints)), abs(max(ints))) > _MAX_INDEX:
            raise SemisharpError(f"t {name}: index is absurdly large", self.path, line)
        floats_text = values[ni:ni + nf]
        strings = values[ni + nf:]
        record = TagRecord(name, line, last, tuple(ints), tuple(floats_text), tuple(strings))
        if name == "crease":
            if ni % 2:
                raise SemisharpError(f"t crease: needs vertex pairs (an even number of ints, got {ni})", self.path, line)
            pairs = ni // 2
            if pairs and nf not in (1, pairs):
                raise SemisharpError(f"t crease: needs 1 sharpness or one per pair ({pairs}), got {nf}",
                                     self.path, line)
            sharp = self._sharpnesses(floats_text, "t crease", line) * (pairs if nf == 1 else 1)
            for p in range(pairs):
                self.creases.append((ints[2 * p], ints[2 * p + 1], sharp[p], line))
        elif name == "corner":
            if ni and nf not in (1, ni):
                raise SemisharpError(f"t corner: needs 1 sharpness or one per vertex ({ni}), got {nf}", self.path, line)
            sharp = self._sharpnesses(floats_text, "t corner", line) * (ni if nf == 1 else 1)
            for v, s in zip(ints, sharp):
                self.corners.append((v, s, line))
        elif name == "hole":
            self.holes.extend((f, line) for f in ints)
        elif name == "interpolateboundary":
            if ni < 1 or ints[0] not in BOUNDARY_FROM_TAG:
                raise SemisharpError("t interpolateboundary: needs one int 0 (none), 1 (edge-and-corner) "
                                     "or 2 (edge-only)", self.path, line)
            self.options["interpolate_boundary"] = BOUNDARY_FROM_TAG[ints[0]]
        elif name == "creasemethod":
            if ns < 1 or strings[0] not in CREASE_METHOD_FROM_TAG:
                raise SemisharpError("t creasemethod: needs one string, normal or chaikin", self.path, line)
            self.options["crease_method"] = CREASE_METHOD_FROM_TAG[strings[0]]
        elif name == "smoothtriangles":
            if ns < 1 or strings[0] not in SMOOTH_TRIANGLES:
                raise SemisharpError("t smoothtriangles: needs one string, catmark or smooth", self.path, line)
            self.options["smooth_triangles"] = strings[0]
        self.tag_records.append(record)

    # ---- numbers -----------------------------------------------------------------------------
    # Python's float() and int() also accept "1_000"; OBJ does not, hence the "_" checks.
    def _numbers(self, kind, toks, what, line, where=None) -> list:
        try:
            if "_" in "".join(toks):
                raise ValueError
            return [kind(t) for t in toks]
        except ValueError:
            bad = next(t for t in toks if "_" in t or not _parses(kind, t))
            noun = "a number" if kind is float else "an integer"
            raise SemisharpError(f"{what}: {bad!r} is not {noun}", where or self.path, line) from None

    def _floats(self, toks, what, line, where=None) -> list[float]:
        return self._numbers(float, toks, what, line, where)

    def _ints(self, toks, what, line, where=None) -> list[int]:
        return self._numbers(int, toks, what, line, where)

    def _sharpnesses(self, toks, what, line, where=None) -> list[float]:
        """Sharpness values as float64, known to be >= 0 and finite once rounded to float32 (in finish)."""
        values = self._floats(toks, what, line, where)
        for tok, value in zip(toks, values):
            if not 0 <= value < _FLOAT32_OVERFLOW:      # also refuses nan
                raise SemisharpError(f"{what}: sharpness {tok!r} must be a finite number >= 0 "
                                     "(10 or more is infinitely sharp)", where or self.path, line)
        return values

    def _warn(self, what, line, key, where=None):
        if key in self.warned or self.quiet:      # once per kind and file is enough
            return
        self.warned.add(key)
        print(f"semisharp: {where or self.path}:{line}: warning: {what}", file=sys.stderr)

    # ---- assembly ----------------------------------------------------------------------------
    def finish(self, obj: SourceText | None = None, sidecar: SourceText | None = None) -> Mesh:
        mesh = self._assemble()
        if obj is not None:
            lines = np.array(self.vertex_lines, np.int64).reshape(-1, 2)
            content = replace(mesh, positions=mesh.positions.copy(), face_offsets=mesh.face_offsets.copy(),
                              face_indices=mesh.face_indices.copy(), crease_edges=mesh.crease_edges.copy(),
                              crease_sharpness=mesh.crease_sharpness.copy(),
                              vertex_sharpness=mesh.vertex_sharpness.copy(), holes=mesh.holes.copy(), face_lines=None)
            sharp = tuple(tuple(r) for r in self.sharp_records) + ((),) * (2 - len(self.sharp_records))
            mesh.layout = ObjLayout(obj, sidecar, lines, tuple(self.tag_records), sharp, content)
        return mesh

    def _assemble(self) -> Mesh:
        path = self.path
        if not self.sizes:
            raise SemisharpError("no faces", path)
        positions = np.array(self.positions, dtype=np.float64).reshape(-1, 3)
        nv = positions.shape[0]
        indices = np.array(self.indices, dtype=np.int64)
        offsets = offsets_from_sizes(self.sizes)
        nf = offsets.shape[0] - 1
        bad = np.flatnonzero(indices >= nv)
        if bad.size:
            face = int(np.searchsorted(offsets, bad[0], side="right") - 1)
            raise SemisharpError(f"face index {int(indices[bad[0]]) + 1} out of range ({nv} vertices)",
                                 path, self.face_lines[face])
        edge_keys = _edge_keys(indices, offsets, nv)
        mesh_edge_keys = np.unique(edge_keys[edge_keys >= 0])

        keys, values = [], []
        if self.creases:
            ci, cj, cs, cl = (np.array(col) for col in zip(*self.creases))
            self._check_vertices(np.concatenate([ci, cj]), np.concatenate([cl, cl]), nv, "t crease")
            k = np.minimum(ci, cj) * nv + np.maximum(ci, cj)
            missing = np.flatnonzero((ci == cj) | ~np.isin(k, mesh_edge_keys))
            if missing.size:
                m = missing[0]
                raise SemisharpError(f"t crease: ({ci[m]}, {cj[m]}) is not an edge of any face", path, int(cl[m]))
            # the last tag naming an edge wins: keep the last occurrence of every key
            uk, first_in_reversed = np.unique(k[::-1], return_index=True)
            keys.append(uk)
            values.append(cs.astype(np.float32)[::-1][first_in_reversed])
        for where, records in self.sharp_sources:
            if records:
                k, v = self._face_sharpness(where, records, offsets, edge_keys)
                keys.append(k)
                values.append(v)
        crease_edges = np.zeros((0, 2), np.int64)
        crease_sharpness = np.zeros(0, np.float32)
        if keys:
            uk, inverse = np.unique(np.concatenate(keys), return_inverse=True)
            best = np.zeros(len(uk), np.float32)
            np.maximum.at(best, inverse, np.concatenate(values).astype(np.float32))
            keep = best > 0
            uk = uk[keep]
            crease_edges = np.stack([uk // nv, uk % nv], axis=1).astype(np.int64)
            crease_sharpness = best[keep]

        vertex_sharpness = np.zeros(nv, np.float32)
        if self.corners:
            cv, cs, cl = (np.array(col) for col in zip(*self.corners))
            self._check_vertices(cv, cl, nv, "t corner")
            uv, first_in_reversed = np.unique(cv[::-1], return_index=True)   # the last tag of a vertex wins
            vertex_sharpness[uv] = cs.astype(np.float32)[::-1][first_in_reversed]

        holes = np.zeros(0, np.int64)
        if self.holes:
            hf, hl = (np.array(col) for col in zip(*self.holes))
            bad = np.flatnonzero((hf < 0) | (hf >= nf))
            if bad.size:
                raise SemisharpError(f"t hole: face {hf[bad[0]]} out of range ({nf} faces, 0-based)", path,
                                     int(hl[bad[0]]))
            holes = np.unique(hf).astype(np.int64)

        return Mesh(positions, offsets, indices, crease_edges, crease_sharpness, vertex_sharpness, holes, source=path, face_lines=np.asarray(self.face_lines, np.int64), **self.options)

    def _check_vertices(self, v, lines, nv, what):
        bad = np.flatnonzero((v < 0) | (v >= nv))
        if bad.size:
            raise SemisharpError(f"{what}: vertex {v[bad[0]]} out of range ({nv} vertices, 0-based)", self.path,
                                 int(lines[bad[0]]))

    def _face_sharpness(self, where, records, offsets, edge_keys):
        """(edge keys, values) of one source's fs/as records (y faces, values, line), in face order:
        value k (0-based) of a covered face v0 .. v(n-1) belongs to the edge from its vertex k-2 to
        vertex k-1, indices mod n (s1 is v(n-2)v(n-1), s2 is v(n-1)v0, s3 is v0v1, ...).

        A face whose count of values is not its count of edges is an error, unless all the values
        are 0 (they then say nothing; the authors' Spot2.obj has such lines): a warning only.
        """
        sizes = np.diff(offsets)
        nf = sizes.shape[0]
        ys = np.array([y for y, _, _ in records], dtype=np.int64)
        ends = np.cumsum(ys)
        if ends[-1] > nf:
            r = int(np.searchsorted(ends, nf, side="right"))
            raise SemisharpError(f"fs/as lines cover more faces ({int(ends[-1])}) than the mesh has ({nf})",
                                 where, records[r][2])
        lengths = np.array([len(v) for _, v, _ in records], dtype=np.int64)
        nonzero = np.array([any(v) for _, v, _ in records], dtype=bool)
        record = np.repeat(np.arange(len(records)), ys)           # the record of each covered face
        fits = lengths[record] == sizes[:record.shape[0]]
        misfits = np.flatnonzero(~fits)
        if misfits.size:
            wrong = misfits[nonzero[record[misfits]]]
            f = int((wrong if wrong.size else misfits)[0])
            message = f"{lengths[record[f]]} sharpness values for face {f + 1}, which has {sizes[f]} edges"
            if wrong.size:
                raise SemisharpError(message, where, records[record[f]][2])
            self._warn(f"{message} (all 0, ignored)", records[record[f]][2], "misfit " + where, where)
        faces = np.flatnonzero(fits & nonzero[record])
        counts = sizes[faces]
        # value k of face f: entry k of its record's values, at corner offsets[f] + k
        starts = np.concatenate([[0], np.cumsum(lengths)])
        within = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        flat = np.array([x for _, v, _ in records for x in v], dtype=np.float64).astype(np.float32)
        values = flat[np.repeat(starts[record[faces]], counts) + within]
        # ... and it belongs to the edge from the face's vertex k-2 to vertex k-1 (mod n): edge_keys holds,
        # at corner c, the edge from c to the next corner, so value k is read at corner (k - 2) mod n
        turned = (within - 2) % np.repeat(counts, counts)
        keys = edge_keys[np.repeat(offsets[faces], counts) + turned]
        real = keys >= 0                 # a degenerate edge (a vertex repeated as neighbour) carries nothing
        return keys[real], values[real]


def _parses(kind, text) -> bool:
    try:
        kind(text)
        return True
    except ValueError:
        return False


def _edge_keys(indices: np.ndarray, offsets: np.ndarray, nv: int) -> np.ndarray:
    """(corners,) key i * nv + j (i < j) of the edge from each face corner to the next one; -1 where i == j."""
    a, b = indices, indices[corner_neighbours(offsets)[0]]
    keys = np.minimum(a, b) * nv + np.maximum(a, b)
    keys[a == b] = -1
    return keys


# --------------------------------------------------------------------------------------------
# writing

def format_float32(x) -> str:
    """Shortest text that reads back (via float64, then float32) as exactly the float32 ``x``."""
    x32 = np.float32(x)
    text = np.format_float_positional(x32, unique=True, trim="-")
    if np.float32(float(text)).tobytes() != x32.tobytes():
        text = repr(float(x32))   # exact in float64, hence exact after the float32 rounding
    return text


def format_plain_obj(positions, face_offsets, face_indices, corner_normals=None, header: str | None = None) -> str:
    """``v`` lines (repr of each float) and 1-based ``f`` lines of a polygon mesh.

    corner_normals: None or (len(face_indices), 3): then one ``vn`` per face corner (in corner
    order) and ``f v//vn`` tokens.
    """
    positions = np.asarray(positions, dtype=np.float64)
    offsets = np.asarray(face_offsets, dtype=np.int64)
    idx = (np.asarray(face_indices, dtype=np.int64) + 1).tolist()
    lines = [f"# {header}"] if header else []
    lines.extend(f"v {x!r} {y!r} {z!r}" for x, y, z in positions.tolist())
    if corner_normals is not None:
        normals = np.asarray(corner_normals, dtype=np.float64)
        lines.extend(f"vn {x!r} {y!r} {z!r}" for x, y, z in normals.tolist())
        tokens = [f"{v}//{c}" for c, v in enumerate(idx, 1)]
    else:
        tokens = [str(v) for v in idx]
    bounds = offsets.tolist()
    lines.extend("f " + " ".join(tokens[s:e]) for s, e in zip(bounds[:-1], bounds[1:]))
    return "\n".join(lines) + "\n"


def format_plain_obj_groups(groups, header: str | None = None) -> str:
    """Several polygon meshes in one OBJ text: per mesh an ``o NAME`` line, then its ``v``/``vn``/``f``
    lines (as format_plain_obj), the indices counted on across the meshes.  ``groups``: (name,
    positions, face_offsets, face_indices, corner_normals or None) each."""
    lines = [f"# {header}"] if header else []
    v0 = n0 = 0
    for name, positions, offsets, indices, normals in groups:
        lines.append(f"o {name}")
        positions = np.asarray(positions, dtype=np.float64)
        lines.extend(f"v {x!r} {y!r} {z!r}" for x, y, z in positions.tolist())
        idx = (np.asarray(indices, dtype=np.int64) + 1 + v0).tolist()
        if normals is not None:
            normals = np.asarray(normals, dtype=np.float64)
            lines.extend(f"vn {x!r} {y!r} {z!r}" for x, y, z in normals.tolist())
            tokens = [f"{v}//{c}" for c, v in enumerate(idx, 1 + n0)]
            n0 += len(normals)
        else:
            tokens = [str(v) for v in idx]
        bounds = np.asarray(offsets, dtype=np.int64).tolist()
        lines.extend("f " + " ".join(tokens[s:e]) for s, e in zip(bounds[:-1], bounds[1:]))
        v0 += len(positions)
    return "\n".join(lines) + "\n"


def format_obj(mesh: Mesh) -> str:
    """The OBJ text of ``mesh`` with its creases, corners, holes and option tags (see module doc)."""
    ce = np.asarray(mesh.crease_edges, dtype=np.int64).reshape(-1, 2)
    cv = np.asarray(mesh.crease_sharpness, dtype=np.float32)
    vs_all = np.asarray(mesh.vertex_sharpness, dtype=np.float32)
    vv = np.flatnonzero(vs_all > 0).astype(np.int64)
    vs = vs_all[vv]
    holes = np.asarray(mesh.holes, dtype=np.int64)
    header = (f"semisharp OBJ: {mesh.num_vertices} vertices, {mesh.num_faces} faces, {len(ce)} crease edges, "
              f"{len(vv)} corners, {len(holes)} holes (t tags: 0-based, OpenSubdiv)")
    text = format_plain_obj(mesh.positions, mesh.face_offsets, mesh.face_indices, header=header)
    tags = []
    keep = cv > 0
    tags.extend(f"t crease 2/1/0 {i} {j} {s}" for (i, j), s in zip(ce[keep].tolist(), _float32_texts(cv[keep])))
    keep = vs > 0
    tags.extend(f"t corner 1/1/0 {v} {s}" for v, s in zip(vv[keep].tolist(), _float32_texts(vs[keep])))
    if len(holes):
        tags.append(f"t hole {len(holes)}/0/0 " + " ".join(map(str, holes.tolist())))
    if mesh.interpolate_boundary is not None:
        tags.append(f"t interpolateboundary 1/0/0 {BOUNDARY_TO_TAG[mesh.interpolate_boundary]}")
    if mesh.crease_method is not None:
        tags.append(f"t creasemethod 0/0/1 {CREASE_METHOD_TO_TAG[mesh.crease_method]}")
    if mesh.smooth_triangles is not None:
        tags.append(f"t smoothtriangles 0/0/1 {mesh.smooth_triangles}")
    return text + "".join(t + "\n" for t in tags)


def _float32_texts(values: np.ndarray) -> list[str]:
    """format_float32 of every value, formatting each distinct value once."""
    uniq, inverse = np.unique(values, return_inverse=True)
    texts = [format_float32(u) for u in uniq]
    return [texts[i] for i in inverse.tolist()]


def write_obj(mesh: Mesh, path) -> None:
    """Write ``format_obj(mesh)`` to ``path`` atomically (temporary file, then rename)."""
    write_text_atomic(path, format_obj(mesh))
