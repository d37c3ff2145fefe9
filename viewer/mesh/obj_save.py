"""Saving an edited mesh back into the OBJ file it was read from, changing only what it owns.

``read_obj`` records the file's text and where each statement came from (``Mesh.layout``, an
``obj.ObjLayout``).  ``rewrite_obj(mesh, layout)`` gives the new texts of the OBJ and of its
``.sharp`` sidecar: every line stays as it was, byte for byte (comments, groups, materials,
``vt`` / ``vn``, ``f`` tokens with their ``/vt/vn`` parts, line ends, a byte-order mark), except
the lines of what the viewer edits:

* **positions**: the ``v`` line of a moved vertex, only its changed coordinates (in the number
  format of the one it replaces where that reads back exactly, else the shortest exact text);
* **edge sharpness** in the dialect the file uses.  A file with ``fs`` / ``as`` lines (in it or
  in its sidecar) keeps them: the values of an edited edge are rewritten on the lines of its
  faces (a line whose values did not change stays as it was; an ``as y`` run that must change
  for some of its faces is split into the fewest runs), and an edge whose faces no line covers
  gets new lines after the last one.  A file with ``t crease`` tags keeps tags: the tag that
  gives an edge its value is rewritten (removed where it was the edge's only tag and the edge
  is smooth now), an edge without one gets a new tag at the end.  Between a tag and fs / as the
  larger value wins, and of several tags for an edge the last one: an edit rewrites the one
  that decides, and lowers the others where they would win;
* **vertex sharpness** and **holes** as ``t corner`` / ``t hole`` tags the same way (fs / as
  cannot hold them: new tags go at the end of the OBJ);
* **option tags** (``t interpolateboundary``, ``creasemethod``, ``smoothtriangles``): the last
  tag of a kind rewritten, or one added.

The result reads back to exactly the edited mesh (``save_obj`` checks that before writing), and
with no edits it is the file itself, byte for byte: so undoing every edit and saving gives the
original file.  ``save_obj`` writes atomically (a temporary file renamed), and the OBJ only when
its text changed (a sidecar edit leaves the OBJ untouched).
"""

from __future__ import annotations

import contextlib
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..atomic import atomic_output
from ..errors import SemisharpError
from ..indexing import edge_keys
from .mesh import Mesh, corner_neighbours
from .obj import (BOUNDARY_TO_TAG, CREASE_METHOD_TO_TAG, ObjLayout, SourceText, format_float32, logical_lines,
                  parse_obj_sources, physical_lines)

# the option tags: (tag name, Mesh attribute, the tag's statement for a value)
_OPTION_TAGS = (
    ("interpolateboundary", "interpolate_boundary", lambda v: f"t interpolateboundary 1/0/0 {BOUNDARY_TO_TAG[v]}"),
    ("creasemethod", "crease_method", lambda v: f"t creasemethod 0/0/1 {CREASE_METHOD_TO_TAG[v]}"),
    ("smoothtriangles", "smooth_triangles", lambda v: f"t smoothtriangles 0/0/1 {v}"),
)
_NUMBER = re.compile(r"[+-]?(\d*)(?:\.(\d*))?")
_TOKEN = re.compile(r"\S+")


@dataclass
class Rewrite:
    """The new texts (without byte-order marks)."""

    obj: str
    sidecar: str | None         # None: the file had no sidecar


def tags_needed(mesh: Mesh) -> list[str]:
    """What saving ``mesh`` into its fs / as file writes as ``t`` tags because fs / as lines cannot
    hold it: e.g. ['t corner tags for 3 sharp vertices', 'a t hole tag for 1 hole'] (empty where
    the file has no fs / as lines or the mesh nothing of the kind)."""
    layout = mesh.layout
    if not isinstance(layout, ObjLayout) or not layout.uses_face_sharpness:
        return []
    out = []
    corners = int(np.count_nonzero(np.asarray(mesh.vertex_sharpness) > 0))
    holes = len(mesh.holes)
    if corners:
        out.append("a t corner tag for 1 sharp vertex" if corners == 1 else
                   f"t corner tags for {corners} sharp vertices")
    if holes:
        out.append(f"a t hole tag for {holes} {'hole' if holes == 1 else 'holes'}")
    return out


# ----------------------------------------------------------------------------------------------
# the lines of one file

def _split_ending(line: str) -> tuple[str, str]:
    if line.endswith("\r\n"):
        return line[:-2], "\r\n"
    if line.endswith(("\n", "\r")):
        return line[:-1], line[-1]
    return line, ""


def _split_comment(content: str) -> tuple[str, str]:
    """(statement, '  # comment' with the blanks before it) of a line without its line end."""
    at = content.find("#")
    if at < 0:
        return content, ""
    body = content[:at]
    kept = body.rstrip()
    return kept, body[len(kept):] + content[at:]


class _Lines:
    """A file's physical lines and the edits to them: statements replaced (by first line),
    statements inserted after a line, statements appended at the end."""

    def __init__(self, source: SourceText):
        self.lines = physical_lines(source.text)
        self.ending = next((e for e in (_split_ending(x)[1] for x in self.lines) if e), "\n")
        self.replaced: dict[int, tuple[int, str]] = {}
        self.inserted: dict[int, list[str]] = {}
        self.appended: list[str] = []

    def tokens(self, first: int, last: int) -> list[str]:
        """The tokens of the statement on lines first .. last (as the reader splits them)."""
        (_, _, body), = logical_lines("".join(self.lines[first - 1:last]))
        return body.split()

    def edit_tokens(self, first: int, last: int, changes: dict) -> None:
        """Replace tokens (by index) of a statement, keeping the blanks, comment and line end."""
        if not changes:
            return
        if first != last:           # a continued statement: one line now
            tokens = self.tokens(first, last)
            for k, text in changes.items():
                tokens[k] = text
            self.set_statements(first, last, [" ".join(tokens)])
            return
        content, ending = _split_ending(self.lines[first - 1])
        at = content.find("#")
        body, comment = (content, "") if at < 0 else (content[:at], content[at:])
        out, pos = [], 0
        for k, match in enumerate(_TOKEN.finditer(body)):
            if k in changes:
                out += [body[pos:match.start()], changes[k]]
                pos = match.end()
        out.append(body[pos:])
        self.replaced[first] = (last, "".join(out) + comment + ending)

    def set_statements(self, first: int, last: int, statements: list[str]) -> None:
        """Replace the statement on lines first .. last by ``statements`` (one line each; none:
        the statement goes, a comment on its line stays), keeping its comment and line end."""
        content, ending = _split_ending(self.lines[last - 1])
        _, comment = _split_comment(content)
        if not statements:
            self.replaced[first] = (last, comment.lstrip() + ending if comment else "")
            return
        separator = ending or self.ending
        self.replaced[first] = (last, "".join(s + separator for s in statements[:-1]) + statements[-1]
                                + comment + ending)

    def insert_after(self, line: int, statements: list[str]) -> None:
        self.inserted.setdefault(line, []).extend(statements)

    def text(self) -> str:
        out: list[str] = []

        def open_end() -> bool:     # the text so far does not end with a line end
            for piece in reversed(out):
                if piece:
                    return not piece.endswith(("\n", "\r"))
            return False

        i, n = 1, len(self.lines)
        while i <= n:
            last, piece = self.replaced.get(i, (i, None))
            out.append(self.lines[i - 1] if piece is None else piece)
            extra = self.inserted.get(last)
            if extra:
                if open_end():
                    out.append(self.ending)
                out.extend(s + self.ending for s in extra)
            i = last + 1
        if self.appended:
            if open_end():
                out.append(self.ending)
            out.extend(s + self.ending for s in self.appended)
        return "".join(out)


# ----------------------------------------------------------------------------------------------
# t tags of vertices and edges (crease, corner)

class _Tags:
    """The ``t crease`` (arity 2) or ``t corner`` (arity 1) tags of a file: which tag occurrences
    name each edge (vertex) key, the value that decides (the last tag's), and the edits."""

    def __init__(self, layout: ObjLayout, name: str, arity: int, nv: int):
        self.name, self.arity, self.nv = name, arity, nv
        self.occurrences: dict[int, list] = {}         # key -> [(record index, element)] in file order
        for index, r in enumerate(layout.tags):
            if r.name != name:
                continue
            for p in range(len(r.ints) // arity):
                self.occurrences.setdefault(self.key(r.ints[p * arity:(p + 1) * arity]), []).append((index, p))
        self.tags = layout.tags
        self.changes: dict[tuple, str | None] = {}      # (record, element) -> new value text (None: drop it)
        self.new: dict[int, str] = {}                   # key -> value text of a tag to append

    def key(self, ints) -> int:
        if self.arity == 1:
            return int(ints[0])
        i, j = ints
        return min(i, j) * self.nv + max(i, j)

    def value(self, occurrence) -> np.float32:
        r = self.tags[occurrence[0]]
        text = r.floats[0] if len(r.floats) == 1 else r.floats[occurrence[1]]
        return np.float32(float(text))

    def deciding(self, key):
        """The occurrence whose value the reader takes for ``key`` (the last), or None."""
        found = self.occurrences.get(key)
        return found[-1] if found else None

    def put(self, key: int, value: np.float32) -> None:
        """Make the tags give ``key`` the value (0: no tag, or a tag of 0 where an earlier one
        for the key would otherwise decide)."""
        found = self.occurrences.get(key)
        if found:
            if value == 0 and len(found) == 1:
                self.changes[found[-1]] = None
            else:
                self.changes[found[-1]] = format_float32(value)
        elif value > 0:
            self.new[key] = format_float32(value)

    def apply(self, lines: _Lines) -> None:
        """Rewrite the records with changes: in place where only values change, else rebuilt."""
        by_record: dict[int, dict] = {}
        for (index, p), text in self.changes.items():
            by_record.setdefault(index, {})[p] = text
        for index, changes in sorted(by_record.items()):
            r = self.tags[index]
            count = len(r.ints) // self.arity
            texts = [r.floats[0] if len(r.floats) == 1 else r.floats[p] for p in range(count)]
            dropped = {p for p, t in changes.items() if t is None}
            for p, t in changes.items():
                if t is not None:
                    texts[p] = t
            keep = [p for p in range(count) if p not in dropped]
            if not keep:
                lines.set_statements(r.first, r.last, [])
            elif not dropped and len(r.floats) == count:          # one value per element: edit in place
                lines.edit_tokens(r.first, r.last, {3 + len(r.ints) + p: texts[p] for p in changes})
            else:
                ints = [str(v) for p in keep for v in r.ints[p * self.arity:(p + 1) * self.arity]]
                values = [texts[p] for p in keep]
                if len(set(values)) == 1 and (len(r.floats) == 1 or len(keep) == 1):
                    values = values[:1]
                counts = f"{len(ints)}/{len(values)}/{len(r.strings)}"
                lines.set_statements(r.first, r.last, [f"t {r.name} {counts} " + " ".join(ints + values + list(r.strings))])

    def appended(self) -> list[str]:
        out = []
        for key in sorted(self.new):
            ints = f"{key}" if self.arity == 1 else f"{key // self.nv} {key % self.nv}"
            out.append(f"t {self.name} {self.arity}/1/0 {ints} {self.new[key]}")
        return out


# ----------------------------------------------------------------------------------------------
# fs / as lines

class _FaceSharpness:
    """The fs / as lines of the OBJ (source 0) and of its sidecar (source 1): which record covers
    each face, the per-face value lists as edited, and lines added for faces no line covered."""

    def __init__(self, layout: ObjLayout, sizes: np.ndarray):
        self.layout = layout
        self.sizes = sizes
        self.sources = []           # per source: (records, first face of each record, record of each face)
        for records in layout.sharp:
            ys = np.array([r.y for r in records], np.int64)
            starts = np.concatenate([[0], np.cumsum(ys)]).astype(np.int64)
            self.sources.append((records, starts, np.repeat(np.arange(len(records)), ys)))
        self.lists: list[dict[int, list]] = [{}, {}]     # per source: face -> its edited value texts
        # new lines go to the sidecar where it holds fs / as lines, else to the OBJ
        self.extend_source = 1 if layout.sharp[1] else 0

    def covered(self, source: int, face: int):
        """(record, whether its values fit the face) of a face in a source, or None."""
        records, _, record_of = self.sources[source]
        if face >= len(record_of):
            return None
        r = records[record_of[face]]
        return r, len(r.values) == self.sizes[face]

    def values(self, source: int, face: int) -> list:
        """The face's value texts as edited so far (a list the caller may change)."""
        if face not in self.lists[source]:
            found = self.covered(source, face)
            if found is not None and found[1]:
                self.lists[source][face] = list(found[0].values)
            else:                   # a line that did not fit (all 0) or none: zeros of the right count
                self.lists[source][face] = ["0"] * int(self.sizes[face])
        return self.lists[source][face]

    def apply(self, editors) -> None:
        for source, (records, starts, record_of) in enumerate(self.sources):
            lists = self.lists[source]
            if not lists:
                continue
            lines = editors[source]
            touched = sorted({int(record_of[f]) for f in lists if f < len(record_of)})
            for index in touched:
                r = records[index]
                faces = range(int(starts[index]), int(starts[index + 1]))
                runs = _runs([tuple(lists.get(f, r.values)) for f in faces])
                if len(runs) == 1 and len(runs[0][0]) == len(r.values):     # the same values for all: in place
                    offset = 1 if r.keyword == "fs" else 2
                    values = runs[0][0]
                    lines.edit_tokens(r.first, r.last, {offset + k: values[k] for k in range(len(values))
                                                        if values[k] != r.values[k]})
                elif len(runs) == 1 and r.y == 1:
                    lines.set_statements(r.first, r.last, [_sharp_statement(runs[0][0], 1, r.keyword)])
                else:
                    lines.set_statements(r.first, r.last, [_sharp_statement(v, n) for v, n in runs])
            beyond = sorted(f for f in lists if f >= len(record_of))
            if beyond:
                zero = lambda f: ("0",) * int(self.sizes[f])
                faces = range(len(record_of), beyond[-1] + 1)
                runs = _runs([tuple(lists[f]) if f in lists else zero(f) for f in faces])
                statements = [_sharp_statement(v, n) for v, n in runs]
                if records:
                    lines.insert_after(records[-1].last, statements)
                else:
                    lines.appended.extend(statements)


def _runs(lists: list) -> list:
    """[(values, how many consecutive faces have them)]."""
    out: list = []
    for values in lists:
        if out and out[-1][0] == values:
            out[-1][1] += 1
        else:
            out.append([values, 1])
    return [(v, n) for v, n in out]


def _sharp_statement(values, count: int, keyword: str | None = None) -> str:
    if keyword == "as" or (keyword is None and count > 1):
        return f"as {count} " + " ".join(values)
    return "fs " + " ".join(values)


# ----------------------------------------------------------------------------------------------
# the rewrite

def _keys_and_values(mesh: Mesh, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """(sorted edge keys i * nv + j, i < j, float32 sharpness) of the mesh's creases."""
    keys = edge_keys(mesh.crease_edges, nv)
    values = np.asarray(mesh.crease_sharpness, np.float32)
    order = np.argsort(keys, kind="stable")
    return keys[order], values[order]


def _lookup(keys: np.ndarray, values: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    at = np.minimum(np.searchsorted(keys, wanted), max(len(keys) - 1, 0))
    found = (keys[at] == wanted) if len(keys) else np.zeros(len(wanted), bool)
    return np.where(found, values[at] if len(keys) else 0, 0).astype(np.float32)


def _coordinate_text(x: float, like: str) -> str:
    """A coordinate in the number format of ``like`` (the text it replaces: as many decimals)
    where that reads back exactly, else the shortest text that does."""
    match = _NUMBER.fullmatch(like)
    if match and (match.group(1) or match.group(2)) and abs(x) < 1e15:
        text = f"{x:.{len(match.group(2) or '')}f}"
        if np.float64(float(text)).tobytes() == np.float64(x).tobytes():
            return text
    return repr(float(x))


def _same_faces(a: Mesh, b: Mesh) -> bool:
    return (a.num_vertices == b.num_vertices and np.array_equal(a.face_offsets, b.face_offsets)
            and np.array_equal(a.face_indices, b.face_indices))


def rewrite_obj(mesh: Mesh, layout: ObjLayout) -> Rewrite:
    """The texts of ``layout``'s OBJ (and sidecar) rewritten for ``mesh`` (see the module
    docstring).  ``mesh`` must have the faces the file has."""
    base = layout.content
    if not _same_faces(base, mesh):
        raise SemisharpError("the mesh's faces are not the file's: it cannot be saved into it", layout.obj.path)
    nv = base.num_vertices
    obj = _Lines(layout.obj)
    editors = (obj, _Lines(layout.sidecar) if layout.sidecar is not None else None)

    # positions: the changed coordinates of moved vertices
    old = np.ascontiguousarray(base.positions, np.float64)
    new = np.ascontiguousarray(mesh.positions, np.float64)
    moved = np.flatnonzero((old.view(np.int64) != new.view(np.int64)).any(axis=1))
    for v in moved.tolist():
        first, last = (int(x) for x in layout.vertex_lines[v])
        tokens = obj.tokens(first, last)
        changes = {1 + a: _coordinate_text(float(new[v, a]), tokens[1 + a]) for a in range(3)
                   if old[v, a].tobytes() != new[v, a].tobytes()}
        obj.edit_tokens(first, last, changes)

    # edge sharpness
    creases = _Tags(layout, "crease", 2, nv)
    face = _FaceSharpness(layout, np.diff(base.face_offsets))
    old_keys, old_values = _keys_and_values(base, nv)
    new_keys, new_values = _keys_and_values(mesh, nv)
    keys = np.union1d(old_keys, new_keys)
    before, after = _lookup(old_keys, old_values, keys), _lookup(new_keys, new_values, keys)
    changed = np.flatnonzero(before != after)
    if len(changed):
        _edit_edges(keys[changed], after[changed], base, layout, creases, face, nv)
    creases.apply(obj)
    face.apply(editors)

    # vertex sharpness
    corners = _Tags(layout, "corner", 1, nv)
    old_vs = np.asarray(base.vertex_sharpness, np.float32)
    new_vs = np.asarray(mesh.vertex_sharpness, np.float32)
    for v in np.flatnonzero(old_vs != new_vs).tolist():
        corners.put(v, new_vs[v])
    corners.apply(obj)

    # holes
    old_holes, new_holes = set(np.asarray(base.holes).tolist()), set(np.asarray(mesh.holes).tolist())
    gone, added = old_holes - new_holes, sorted(new_holes - old_holes)
    if gone:
        for r in layout.tags:
            if r.name == "hole" and gone & set(r.ints):
                ints = [f for f in r.ints if f not in gone]
                lines = [] if not ints else [f"t hole {len(ints)}/{len(r.floats)}/{len(r.strings)} "
                                             + " ".join([str(f) for f in ints] + list(r.floats) + list(r.strings))]
                obj.set_statements(r.first, r.last, lines)

    # option tags: the last tag of a kind decides
    options = []
    for name, attribute, statement in _OPTION_TAGS:
        was, now = getattr(base, attribute), getattr(mesh, attribute)
        if was == now:
            continue
        records = [r for r in layout.tags if r.name == name]
        if now is None:
            for r in records:
                obj.set_statements(r.first, r.last, [])
        elif records:
            obj.set_statements(records[-1].first, records[-1].last, [statement(now)])
        else:
            options.append(statement(now))

    obj.appended += creases.appended() + corners.appended()
    if added:
        obj.appended.append(f"t hole {len(added)}/0/0 " + " ".join(map(str, added)))
    obj.appended += options
    return Rewrite(obj.text(), editors[1].text() if editors[1] is not None else None)


def _edit_edges(keys, values, base: Mesh, layout: ObjLayout, creases: _Tags, face: _FaceSharpness, nv: int):
    """Give each edge key its new value, in the dialect that holds it (see the module docstring)."""
    offsets = np.asarray(base.face_offsets, np.int64)
    indices = np.asarray(base.face_indices, np.int64)
    corner_keys = edge_keys(np.stack([indices, indices[corner_neighbours(offsets)[0]]], axis=1), nv)
    corners = np.flatnonzero(np.isin(corner_keys, keys))
    faces_of = np.searchsorted(offsets, corners, side="right") - 1
    at_key: dict[int, list] = {}
    for c, f in zip(corners.tolist(), faces_of.tolist()):
        n = int(offsets[f + 1] - offsets[f])
        # value k of a face belongs to the edge from its vertex k - 2 to vertex k - 1: the edge from
        # corner p to corner p + 1 is value (p + 2) mod n
        at_key.setdefault(int(corner_keys[c]), []).append((f, (c - int(offsets[f]) + 2) % n))
    uses_fs = layout.uses_face_sharpness
    for key, x in zip(keys.tolist(), values.tolist()):
        x = np.float32(x)
        text = format_float32(x)
        fitting, unfit = [], []         # (source, face, k, value) of the edge's values on fs / as lines
        for f, k in sorted(at_key.get(key, ())):
            for source in (0, 1):
                found = face.covered(source, f)
                if found is None:
                    continue
                if found[1]:
                    fitting.append((source, f, k, np.float32(float(face.values(source, f)[k]))))
                else:
                    unfit.append((source, f, k))
        fs_max = max((v for *_, v in fitting), default=np.float32(0))
        deciding = creases.deciding(key)
        tag = creases.value(deciding) if deciding is not None else None
        if uses_fs and not (tag is not None and tag >= fs_max):
            # fs / as decide: the values at the old maximum become x, and any above x come down to it
            if fitting:
                for source, f, k, v in fitting:
                    if v > x or v == fs_max:
                        face.values(source, f)[k] = text
            elif x > 0:                 # no line gives the edge a value: a line for its first face
                where = unfit[0][:2] if unfit else (face.extend_source, min(f for f, _ in at_key[key]))
                k = next(k for f, k in at_key[key] if f == where[1])
                face.values(*where)[k] = text
            if tag is not None and tag > x:
                creases.put(key, x)
        else:
            creases.put(key, x)
            for source, f, k, v in fitting:
                if v > x:
                    face.values(source, f)[k] = text


# ----------------------------------------------------------------------------------------------
# saving

def _differences(want: Mesh, got: Mesh) -> list[str]:
    """What differs between the mesh to save and the mesh its text reads back as."""
    out = []
    if got.positions.shape != want.positions.shape or \
            got.positions.tobytes() != np.ascontiguousarray(want.positions, np.float64).tobytes():
        out.append("positions")
    if not _same_faces(want, got):
        out.append("faces")
    nv = want.num_vertices
    a, b = _keys_and_values(want, nv), _keys_and_values(got, nv)
    keep = a[1] > 0
    if not (np.array_equal(a[0][keep], b[0]) and np.array_equal(a[1][keep], b[1])):
        out.append("crease sharpness")
    if not np.array_equal(np.asarray(want.vertex_sharpness, np.float32), got.vertex_sharpness):
        out.append("vertex sharpness")
    if sorted(set(np.asarray(want.holes).tolist())) != got.holes.tolist():
        out.append("holes")
    for _, attribute, _ in _OPTION_TAGS:
        if getattr(want, attribute) != getattr(got, attribute):
            out.append(attribute.replace("_", " "))
    return out


def save_obj(mesh: Mesh, path) -> list[str]:
    """Write ``mesh`` (read from an OBJ file: ``mesh.layout``) to ``path`` as that file with only
    the edited lines changed (and its ``.sharp`` sidecar beside ``path`` where it had one), each
    atomically; a file whose text is what is on disk already is not written.  Returns notes
    worth saying; raises SemisharpError naming the path when it cannot be written."""
    layout = mesh.layout
    path = Path(path)
    if not isinstance(layout, ObjLayout):
        raise SemisharpError("the mesh was not read from an OBJ file", str(path))
    result = rewrite_obj(mesh, layout)
    sidecar_path = path.with_suffix(".sharp") if path.with_suffix(".sharp") != path else None
    obj_source = SourceText(str(path), result.obj, layout.obj.bom)
    side_source = None
    if result.sidecar is not None and sidecar_path is not None:
        side_source = SourceText(str(sidecar_path), result.sidecar, layout.sidecar.bom)
    try:
        back = parse_obj_sources(obj_source, side_source, quiet=True)
        wrong = _differences(mesh, back)
    except SemisharpError as err:
        wrong = [str(err)]
    if wrong:
        raise SemisharpError("internal error: the rewritten file would not read back as the edited model "
                             f"({', '.join(wrong)}); nothing was written", str(path))
    notes = []
    outputs = [(path, obj_source.encoded())]
    if side_source is not None:
        outputs.append((sidecar_path, layout.sidecar.encoded(result.sidecar)))
    outputs = [(p, data) for p, data in outputs if _disk_bytes(p) != data]
    _write_all(outputs)
    if side_source is not None and any(p == sidecar_path for p, _ in outputs):
        notes.append(f"sharpness written to {sidecar_path.name}")
    if side_source is None and sidecar_path is not None and sidecar_path.is_file():
        # a sidecar the model was not read with would add its values when the file is read again
        backup = sidecar_path.with_name(sidecar_path.name + ".bak")
        try:
            sidecar_path.replace(backup)
            notes.append(f"{sidecar_path.name} renamed {backup.name} (it would add its values on reading)")
        except OSError as err:
            notes.append(f"{sidecar_path.name} is still beside it and adds its values on reading ({err.strerror})")
    return notes


def _disk_bytes(path: Path) -> bytes | None:
    try:
        return path.read_bytes()
    except OSError:
        return None


def _write_all(outputs) -> None:
    """Write (path, bytes) pairs, each to a temporary file renamed over it, all written first."""
    with contextlib.ExitStack() as stack:
        for path, data in outputs:
            tmp = stack.enter_context(atomic_output(path))
            try:
                tmp.write_bytes(data)
            except OSError as err:
                raise SemisharpError(f"cannot write: {err.strerror}", str(path)) from None
