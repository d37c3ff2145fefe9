"""USD subdivision meshes (UsdGeomMesh) read into a :class:`Mesh` and written back, with Pixar's
``usd-core`` (``pip install semisharp[usd]``; imported on first use, so everything else works
without it).

Reading (``.usd``, ``.usda``, ``.usdc``, ``.usdz``) opens the stage composed as authored
(sublayers, references, payloads, the authored variant selections; every payload loaded) and takes
one UsdGeomMesh prim:

* ``prim``: an absolute prim path; else the first mesh in stage order whose scheme can be
  subdivided (``catmullClark`` or ``loop``) and that would be drawn (visible, purpose default or
  render; the others after those) and reads: one that does not read (a bad topology) is passed
  over for the next, with a note.  Where the stage has several meshes, a one-line note says which
  one was read and names the others (a few, then a count).
* ``time``: the time code at which every attribute and transform is read; None is the stage's
  default time (``Usd.TimeCode.Default()``).  A mesh whose points (or topology) have time samples
  but no default value is then read at the stage's ``startTimeCode`` if it is authored, else at
  its first time sample, and a note says so.
* ``points`` become world positions: the prim's local-to-world transform at that time is applied
  in float64.  Without a transform they are the float32 values exactly.  A mesh written by
  semisharp also carries ``semisharp:doublePoints`` (double3[]): the float64 positions, used in
  place of ``points`` only while ``points`` is still exactly their float32 rounding (an edit of
  ``points`` by another tool wins).
* ``faceVertexCounts`` / ``faceVertexIndices``: the faces.  ``orientation = "leftHanded"`` flips
  every face's winding (its first vertex kept, the others reversed, as OpenSubdiv does); a
  transform with a negative determinant (a mirror) flips it too, as renderers do.
* ``creaseIndices`` / ``creaseLengths`` / ``creaseSharpnesses``: chains of vertices, each chain
  ``creaseLengths[k]`` (>= 2) vertices long; one sharpness per chain or one per edge of the chains
  (``sum(creaseLengths - 1)`` values).  Every consecutive pair must be an edge of the mesh.  Where
  two creases name the same edge the last one wins (as ``t crease`` tags); a sharpness of 0 is a
  smooth edge and is not stored.
* ``cornerIndices`` / ``cornerSharpnesses``: vertex sharpness (the last one of a vertex wins).
* ``holeIndices``: faces that are holes.
* ``interpolateBoundary`` (none, edgeOnly, edgeAndCorner) and ``triangleSubdivisionRule``
  (catmullClark, smooth): the mesh's boundary and smooth-triangles tags, where authored (the
  fallbacks are the defaults of the options anyway); ``semisharp:creaseMethod`` (uniform,
  chaikin) the crease method tag, which UsdGeomMesh has no attribute for.
* ``subdivisionScheme``: ``catmullClark`` or ``loop``, where authored the mesh's scheme (``catmark``,
  ``loop``), which the ``scheme`` option follows unless it is given (``Options.resolve_for``);
  ``bilinear`` and ``none`` meshes are no subdivision surfaces and are refused with one line.
* the stage's ``upAxis`` (``UsdGeom.GetStageUpAxis``): Z makes the mesh's up axis ``z``
  (``Mesh.up_axis``; Y, also USD's fallback, leaves it None, which is y), which the ``up`` option
  follows unless it is given.

Sharpness is float32 as in the file, and must be finite and >= 0 (10 or more is infinitely sharp).
Anything that is not a valid mesh is one SemisharpError ``"FILE:PRIM: message"``.

Writing (``.usda``, ``.usdc``, ``.usd`` as usdc) makes a stage with one UsdGeomMesh ``/NAME``
(NAME: the output file's name; the default prim; up axis Z for a mesh whose up axis is z, else Y;
``metersPerUnit`` authored: the source stage's, ``OBJ_METERS_PER_UNIT`` for a mesh read from OBJ): ``points`` (float32) and ``extent``,
the faces, the mesh's ``subdivisionScheme`` where it carries one (else the fallback, catmullClark), one crease of length 2 per crease edge with its
sharpness, the corners, the holes and the tags the mesh carries, plus ``semisharp:doublePoints``
where a position is not a float32 value.  So reading what was written gives the same mesh bit for
bit, and OBJ -> USD -> OBJ gives the same OBJ text.
"""

from __future__ import annotations

import re
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..atomic import atomic_output
from ..errors import SemisharpError
from ..indexing import offsets_from_sizes, run_index
from ..units import OBJ_METERS_PER_UNIT
from .mesh import Mesh, corner_neighbours

READ_SUFFIXES = (".usd", ".usda", ".usdc", ".usdz")
WRITE_SUFFIXES = (".usd", ".usda", ".usdc")
INSTALL_HINT = ("reading or writing USD files needs Pixar's usd-core, which is not installed: "
                "pip install 'semisharp[usd]' (or: pip install usd-core)")


SUBDIVIDED_SCHEMES = ("catmullClark", "loop")
SCHEME_FROM_USD = {"catmullClark": "catmark", "loop": "loop"}
SCHEME_TO_USD = {v: k for k, v in SCHEME_FROM_USD.items()}
BOUNDARY_FROM_USD = {"none": "none", "edgeOnly": "edge-only", "edgeAndCorner": "edge-and-corner"}
BOUNDARY_TO_USD = {v: k for k, v in BOUNDARY_FROM_USD.items()}
TRIANGLES_FROM_USD = {"catmullClark": "catmark", "smooth": "smooth"}
TRIANGLES_TO_USD = {v: k for k, v in TRIANGLES_FROM_USD.items()}
CREASE_METHODS = ("uniform", "chaikin")
CREASE_METHOD_ATTR = "semisharp:creaseMethod"
DOUBLE_POINTS_ATTR = "semisharp:doublePoints"

_NAMESPACE = re.compile(r"pxrInternal_v\d+_\d+_\d+__pxrReserved__::|\s*\(instantiating stage on stage [^)]*\)|"
                        r"\s*<0x[0-9a-fA-F]+>")
_FLOAT32_MAX = float(np.finfo(np.float32).max)


def _check_runs(sizes: np.ndarray, minimum: int, total: int, sizes_name: str, items_name: str, what: str,
                where: str) -> None:
    """Run lengths (face sizes, crease lengths) of at least ``minimum`` that add up to ``total`` items."""
    small = np.flatnonzero(sizes < minimum)
    if small.size:
        k = int(small[0])
        raise SemisharpError(f"{sizes_name}[{k}] is {int(sizes[k])}: {what} needs at least {minimum} vertices",
                             where)
    if int(sizes.sum()) != total:
        raise SemisharpError(f"{sizes_name} add up to {int(sizes.sum())} but {items_name} has {total} entries",
                             where)

def is_usd(path) -> bool:
    """Whether ``path`` names a USD file (by its suffix, any case)."""
    return Path(path).suffix.lower() in READ_SUFFIXES


def _pxr(path):
    """The usd-core modules; a one-line SemisharpError naming ``path`` where usd-core is missing."""
    try:
        from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdUtils, Vt
    except ImportError:
        raise SemisharpError(INSTALL_HINT, str(path)) from None
    return Gf, Sdf, Tf, Usd, UsdGeom, UsdUtils, Vt


_PARSER_RULE = re.compile(r"parse error matching \w*::(\w+)")
_CLOSERS = {"ListValueClose": "']'", "TupleValueClose": "')'", "DictionaryClose": "'}'", "MetadataClose": "')'"}


def _parser_rule(found) -> str:
    """A text parser's rule name in words: 'expected ']'' for ListValueClose, else its words."""
    rule = found.group(1)
    if rule in _CLOSERS:
        return f"syntax error: expected {_CLOSERS[rule]}"
    return "syntax error: expected " + re.sub(r"(?<=[a-z])(?=[A-Z])", " ", rule).lower()


def _clean(text) -> str:
    """A USD diagnostic as one short line in plain words (C++ namespaces and parser rule names dropped;
    "at ''" said as the end of the file)."""
    text = _PARSER_RULE.sub(_parser_rule, _NAMESPACE.sub("", str(text)))
    return " ".join(text.replace(" at '' in ", " at the end of the file, in ").split())


def stderr_note(message: str) -> None:
    print(f"semisharp: {message}", file=sys.stderr)


# --------------------------------------------------------------------------------------------
# reading

@dataclass(frozen=True)
class MeshPrim:
    """A UsdGeomMesh of a stage: its path and subdivision scheme."""

    path: str
    scheme: str
    drawn: bool = True      # visible at the default time and of purpose default or render

    @property
    def subdividable(self) -> bool:
        return self.scheme in SUBDIVIDED_SCHEMES


NOTE_NAMES = 4          # a note names this many meshes, then counts the rest


def _names(items, limit: int = NOTE_NAMES) -> str:
    """'a, b, c, d and 38 more': a bounded list for a one-line note."""
    items = list(items)
    shown = ", ".join(items[:limit])
    return shown + (f" and {len(items) - limit} more" if len(items) > limit else "")


def open_stage(path):
    """The composed stage of the USD file ``path`` (every payload loaded), the composition warning
    as one note ("" where none), and the diagnostics delegate that keeps USD's later warnings off
    stderr (drain it with ``TakeUncoalescedDiagnostics()`` when done).  SemisharpError naming the file
    (and line) where it cannot be read."""
    name = str(path)
    _check_readable(Path(path))
    Gf, Sdf, Tf, Usd, UsdGeom, UsdUtils, Vt = _pxr(name)
    diagnostics = UsdUtils.CoalescingDiagnosticDelegate()   # USD's warnings become notes, not stderr noise
    try:
        stage = Usd.Stage.Open(name, Usd.Stage.LoadAll)
    except Tf.ErrorException as err:
        text = _first_error(err)
        for named in dict.fromkeys((name, str(Path(name).absolute()), str(Path(name).resolve()))):
            found = re.match(re.escape(named) + r"(?::(\d+)(?::(\d+))?)?: *", text)   # USD names the file: once
            if found:
                line, column = found.groups()
                at = (f"line {line}" + (f", column {column}" if column else "") + ": ") if line else ""
                text = at + text[found.end():]
                break
        raise SemisharpError(f"cannot read as USD: {text}", name) from None
    if stage is None:
        raise SemisharpError("cannot read as USD", name)
    warnings = [_clean(d.commentary) for d in diagnostics.TakeUncoalescedDiagnostics()]
    warning = ""
    if warnings:     # composition problems (a reference that cannot be opened, ...): a note, or part of the error
        more = f" (and {len(warnings) - 1} more)" if len(warnings) > 1 else ""
        warning = f"USD warning: {warnings[0]}{more}"
    return stage, warning, diagnostics


@contextmanager
def reading_stage(name: str, warning: str, diagnostics):
    """Around the reading of an open stage (see open_stage): USD's own errors become one line naming
    the file, the composition warning (if any) goes with an error, and USD's diagnostics are
    drained at the end."""
    from pxr import Tf
    try:
        yield
    except Tf.ErrorException as err:
        raise SemisharpError(f"cannot read the stage: {_first_error(err)}" + (f" ({warning})" if warning else ""),
                             name) from None
    except SemisharpError as err:
        if warning:
            raise SemisharpError(f"{err} ({warning})") from None
        raise
    finally:
        diagnostics.TakeUncoalescedDiagnostics()


def read_usd(path, prim: str | None = None, time: float | None = None, notify=stderr_note,
             scheme: str | None = None) -> Mesh:
    """The UsdGeomMesh ``prim`` (or the first subdividable, drawn one that reads) of the USD file ``path`` at ``time``
    (None: the default time) as a Mesh in world space (see the module docstring).

    ``notify(line)`` receives the notes (which mesh of several was read, the time of an animated
    mesh, composition warnings); by default they go to stderr as ``semisharp: ...``.
    ``scheme`` (``catmark`` / ``loop``, the user's explicit ``--scheme``; None: not given) lets a
    mesh whose subdivisionScheme is ``none`` or ``bilinear`` be read and subdivided with it, with a
    note; without it such meshes are refused.
    Raises SemisharpError ``"FILE[:PRIM]: message"`` for anything that is not a valid mesh.
    """
    name = str(path)
    _check_readable(Path(path))
    Gf, Sdf, Tf, Usd, UsdGeom, UsdUtils, Vt = _pxr(name)
    if time is not None and not np.isfinite(time):
        raise SemisharpError(f"time {time!r} is not a finite number", name)
    notify = notify or (lambda line: None)
    stage, warning, diagnostics = open_stage(path)
    skipped = []        # (path, why) of candidates that did not read, without --prim
    with reading_stage(name, warning, diagnostics):
        meshes = list_meshes(stage)
        candidates = ([_choose(stage, meshes, prim, name, scheme)] if prim is not None
                      else _candidates(meshes, name, scheme))
        for k, chosen in enumerate(candidates):
            where = f"{name}:{chosen}"
            try:
                try:
                    mesh = _read_prim(stage.GetPrimAtPath(chosen), time, where, notify, (Gf, Sdf, Usd, UsdGeom),
                                      scheme)
                except Tf.ErrorException as err:
                    raise SemisharpError(f"cannot read the mesh: {_first_error(err)}", where) from None
                break
            except SemisharpError as err:
                if k + 1 == len(candidates):
                    if skipped:     # none read: the first one's error
                        raise SemisharpError(skipped[0][1]) from None
                    raise
                skipped.append((chosen, str(err)))
    if warning:
        notify(f"{name}: {warning}")
    if skipped:
        notify(f"{name}: {len(skipped)} mesh(es) before {chosen} did not read: "
               + _names(f"{path} ({why.split(': ', 1)[-1] if why.startswith(name) else why})" for path, why in skipped))
    if prim is None and len(meshes) > 1:
        others = [m.path + ("" if m.subdividable else f" ({m.scheme})") + ("" if m.drawn else " (not drawn)")
                  for m in meshes if m.path != chosen]
        notify(f"{name}: read the mesh {chosen}; the file has {len(meshes) - 1} other(s): {_names(others)} "
               "(choose one with --prim PATH)")
    return mesh


UNSUBDIVIDED_SCHEMES = ("none", "bilinear")    # read only where --scheme says how to subdivide them


def _usable(m: MeshPrim, scheme: str | None) -> bool:
    return m.subdividable or (scheme is not None and m.scheme in UNSUBDIVIDED_SCHEMES)


def _candidates(meshes, name, scheme: str | None = None) -> list:
    """Without --prim, the meshes to try in order: the subdividable ones (with an explicit
    ``scheme`` also the none / bilinear ones) that are drawn (visible, purpose default or render),
    then the other usable ones; each is tried until one reads."""
    usable = [m for m in meshes if _usable(m, scheme)]
    if not usable:
        _choose(None, meshes, None, name)        # the refusal of a stage without a subdividable mesh
    return [m.path for m in usable if m.drawn] + [m.path for m in usable if not m.drawn]


def _check_readable(path: Path) -> None:
    name = str(path)
    try:
        with open(path, "rb") as f:
            head = f.read(1)
    except FileNotFoundError:
        raise SemisharpError("no such file", name) from None
    except IsADirectoryError:
        raise SemisharpError("is a directory, not a USD file", name) from None
    except OSError as err:
        raise SemisharpError(f"cannot read: {err.strerror}", name) from None
    if not head:
        raise SemisharpError("empty file, not a USD stage", name)


def _first_error(err) -> str:
    """The first (most specific) message of a Tf.ErrorException."""
    for e in getattr(err, "args", ()):
        text = _clean(getattr(e, "commentary", e))
        if text:
            return text
    return _clean(err) or "unknown error"


def list_meshes(stage) -> list:
    """Every UsdGeomMesh of a composed stage (instance proxies included), in stage order."""
    from pxr import Usd, UsdGeom
    found = []
    for p in stage.Traverse(Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
        if p.IsA(UsdGeom.Mesh):
            scheme = UsdGeom.Mesh(p).GetSubdivisionSchemeAttr().Get()
            image = UsdGeom.Imageable(p)
            drawn = (image.ComputeVisibility() != UsdGeom.Tokens.invisible
                     and image.ComputePurpose() in (UsdGeom.Tokens.default_, UsdGeom.Tokens.render))
            found.append(MeshPrim(str(p.GetPath()), str(scheme), bool(drawn)))
    return found


def _list(meshes) -> str:
    if not meshes:
        return "the file has no UsdGeomMesh"
    return "its meshes: " + _names(m.path + ("" if m.subdividable else f" ({m.scheme})") for m in meshes)


def _choose(stage, meshes, prim, name, scheme: str | None = None) -> str:
    """The path of the mesh to read (checked)."""
    from pxr import Sdf, UsdGeom
    if prim is None:
        usable = [m for m in meshes if m.subdividable]
        if not usable:
            if meshes:
                hint = ("; --scheme catmark or loop subdivides a none or bilinear mesh anyway"
                        if any(m.scheme in ("none", "bilinear") for m in meshes) else "")
                raise SemisharpError(f"no subdividable mesh ({_list(meshes)}; a subdivisionScheme of "
                                     f"{_scheme_words()} is needed{hint})", name)
            raise SemisharpError("no UsdGeomMesh in the stage", name)
        return usable[0].path
    text = str(prim)
    if not Sdf.Path.IsValidPathString(text) or not text.startswith("/"):
        raise SemisharpError(f"--prim {text!r} is not an absolute prim path such as /World/Mesh", name)
    p = stage.GetPrimAtPath(text)
    if not p or not p.IsValid():
        raise SemisharpError(f"no prim {text} ({_list(meshes)})", name)
    if not p.IsA(UsdGeom.Mesh):
        kind = p.GetTypeName() or "typeless prim"
        raise SemisharpError(f"{kind}, not a UsdGeomMesh ({_list(meshes)})", f"{name}:{text}")
    if not p.IsActive():
        raise SemisharpError("the prim is inactive", f"{name}:{text}")
    authored = str(UsdGeom.Mesh(p).GetSubdivisionSchemeAttr().Get())
    if authored not in SUBDIVIDED_SCHEMES and not (scheme is not None and authored in UNSUBDIVIDED_SCHEMES):
        raise SemisharpError(_scheme_refusal(authored), f"{name}:{text}")
    return str(p.GetPath())


def _scheme_words() -> str:
    return " or ".join(SUBDIVIDED_SCHEMES)


def _scheme_refusal(scheme: str) -> str:
    if scheme in ("none", "bilinear"):
        return (f"subdivisionScheme is {scheme}: the mesh is not a subdivision surface "
                f"(semisharp subdivides {_scheme_words()} meshes; --scheme catmark or loop subdivides it anyway)")
    return f"unknown subdivisionScheme {scheme!r} (semisharp subdivides {_scheme_words()} meshes)"


def _read_time(stage, mesh, time, where, notify, Usd):
    """The time code to read at (see the module docstring)."""
    if time is not None:
        return Usd.TimeCode(float(time))
    default = Usd.TimeCode.Default()
    attrs = (mesh.GetPointsAttr(), mesh.GetFaceVertexCountsAttr(), mesh.GetFaceVertexIndicesAttr())
    sampled_only = [a for a in attrs if a.GetNumTimeSamples() > 0 and a.Get(default) is None]
    if not sampled_only:
        return default
    if stage.HasAuthoredMetadata("startTimeCode"):
        t, why = stage.GetStartTimeCode(), "the stage's startTimeCode"
    else:
        t, why = sampled_only[0].GetTimeSamples()[0], "its first time sample"
    notify(f"{where}: animated {sampled_only[0].GetName()} without a default value: read at time {t:g}, "
           f"{why} (choose another with --time T)")
    return Usd.TimeCode(t)


def world_matrix(prim, t) -> np.ndarray:
    """The prim's local-to-world transform at time code ``t`` (4x4 float64, row vectors)."""
    from pxr import UsdGeom
    return np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(t), dtype=np.float64).reshape(4, 4)


def transformed(positions: np.ndarray, matrix: np.ndarray, where: str) -> tuple[np.ndarray, bool]:
    """``positions`` (n, 3) moved by the 4x4 ``matrix`` (row vectors, float64; the identity leaves
    them as they are), and whether the matrix mirrors (a negative determinant: faces then flip)."""
    if np.array_equal(matrix, np.eye(4)):
        return positions, False
    if not np.isfinite(matrix).all():
        raise SemisharpError("the world transform is not finite", where)
    h = np.concatenate([positions, np.ones((positions.shape[0], 1))], axis=1) @ matrix
    positions = h[:, :3] / h[:, 3:]
    if not np.isfinite(positions).all():
        raise SemisharpError("the world transform makes points infinite", where)
    return positions, bool(np.linalg.det(matrix[:3, :3]) < 0)


def flipped_faces(offsets: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Every face's winding reversed, its first vertex kept (as OpenSubdiv flips left-handed faces)."""
    counts = np.diff(offsets)
    within = run_index(counts)
    start = np.repeat(offsets[:-1], counts)
    return indices[np.where(within == 0, start, start + np.repeat(counts, counts) - within)]


def _array(value, dtype, shape=None) -> np.ndarray:
    a = np.zeros(0, dtype) if value is None else np.array(value, dtype=dtype)
    return a.reshape(shape) if shape is not None else a.reshape(-1)


def _read_prim(prim, time, where, notify, modules, scheme: str | None = None, matrix=None) -> Mesh:
    """The mesh of ``prim`` placed by ``matrix`` (4x4, row vectors as USD's; None: the prim's
    local-to-world transform at the time read)."""
    Gf, Sdf, Usd, UsdGeom = modules
    mesh = UsdGeom.Mesh(prim)
    t = _read_time(prim.GetStage(), mesh, time, where, notify, Usd)

    points32 = _array(mesh.GetPointsAttr().Get(t), np.float32, (-1, 3))
    counts = _array(mesh.GetFaceVertexCountsAttr().Get(t), np.int64)
    indices = _array(mesh.GetFaceVertexIndicesAttr().Get(t), np.int64)
    nv, nf = points32.shape[0], counts.shape[0]
    if not np.isfinite(points32).all():
        k = int(np.flatnonzero(~np.isfinite(points32).all(axis=1))[0])
        raise SemisharpError(f"points[{k}] is not finite", where)
    positions = points32.astype(np.float64)
    doubles = prim.GetAttribute(DOUBLE_POINTS_ATTR)
    if doubles and doubles.HasValue():
        d = _array(doubles.Get(t), np.float64, (-1, 3))
        # the float64 positions only while points are still exactly their float32 rounding
        if d.shape == positions.shape and np.isfinite(d).all() and np.array_equal(d.astype(np.float32), points32):
            positions = d

    # ---- faces
    if nf == 0:
        raise SemisharpError("no faces (faceVertexCounts is empty)", where)
    _check_runs(counts, 3, indices.shape[0], "faceVertexCounts", "faceVertexIndices", "a face", where)
    bad = np.flatnonzero((indices < 0) | (indices >= nv))
    if bad.size:
        k = int(bad[0])
        raise SemisharpError(f"faceVertexIndices[{k}] is {int(indices[k])}, out of range ({nv} points)", where)
    offsets = offsets_from_sizes(counts)
    face_of = np.repeat(np.arange(nf, dtype=np.int64), counts)
    keys = face_of * nv + indices
    sorted_keys = np.sort(keys)
    repeated = sorted_keys[1:][sorted_keys[1:] == sorted_keys[:-1]]
    if repeated.size:
        f, v = divmod(int(repeated[0]), nv)
        raise SemisharpError(f"face {f} repeats vertex {v} (degenerate or non-manifold faces are not "
                             "supported)", where)

    # ---- winding and world transform
    left = mesh.GetOrientationAttr().Get(t) == UsdGeom.Tokens.leftHanded
    if matrix is None:
        matrix = world_matrix(prim, t)
    positions, mirror = transformed(positions, matrix, where)
    if left != mirror:
        indices = flipped_faces(offsets, indices)

    # ---- creases
    edge_keys = _face_edge_keys(indices, offsets, nv)
    crease_edges, crease_sharpness = _creases(mesh, t, nv, edge_keys, where)

    # ---- corners
    vertex_sharpness = np.zeros(nv, np.float32)
    ci = _array(mesh.GetCornerIndicesAttr().Get(t), np.int64)
    cs = _array(mesh.GetCornerSharpnessesAttr().Get(t), np.float32)
    if ci.shape[0] != cs.shape[0]:
        raise SemisharpError(f"cornerIndices has {ci.shape[0]} entries but cornerSharpnesses {cs.shape[0]}", where)
    if ci.size:
        bad = np.flatnonzero((ci < 0) | (ci >= nv))
        if bad.size:
            k = int(bad[0])
            raise SemisharpError(f"cornerIndices[{k}] is {int(ci[k])}, out of range ({nv} points)", where)
        _check_sharpness(cs, "cornerSharpnesses", where)
        uv, last = np.unique(ci[::-1], return_index=True)     # the last corner of a vertex wins
        vertex_sharpness[uv] = cs[::-1][last]

    # ---- holes
    holes = _array(mesh.GetHoleIndicesAttr().Get(t), np.int64)
    bad = np.flatnonzero((holes < 0) | (holes >= nf))
    if bad.size:
        k = int(bad[0])
        raise SemisharpError(f"holeIndices[{k}] is {int(holes[k])}, out of range ({nf} faces)", where)
    holes = np.unique(holes).astype(np.int64)

    # ---- tags
    tags = {}
    authored = mesh.GetSubdivisionSchemeAttr()
    if authored.HasAuthoredValue():
        value = str(authored.Get(t))
        if value in SCHEME_FROM_USD:                             # (checked by _choose / _candidates)
            tags["scheme"] = SCHEME_FROM_USD[value]
        else:                                                    # none / bilinear with an explicit --scheme
            tags["scheme"] = scheme
            notify(f"{where}: subdivisionScheme is {value}: subdivided with --scheme {scheme} as asked")
    boundary = mesh.GetInterpolateBoundaryAttr()
    if boundary.HasAuthoredValue():
        value = str(boundary.Get(t))
        if value not in BOUNDARY_FROM_USD:
            raise SemisharpError(f"interpolateBoundary {value!r} is not one of {', '.join(BOUNDARY_FROM_USD)}", where)
        tags["interpolate_boundary"] = BOUNDARY_FROM_USD[value]
    rule = mesh.GetTriangleSubdivisionRuleAttr()
    if rule.HasAuthoredValue():
        value = str(rule.Get(t))
        if value not in TRIANGLES_FROM_USD:
            raise SemisharpError(f"triangleSubdivisionRule {value!r} is not one of "
                                 f"{', '.join(TRIANGLES_FROM_USD)}", where)
        tags["smooth_triangles"] = TRIANGLES_FROM_USD[value]
    method = prim.GetAttribute(CREASE_METHOD_ATTR)
    if method and method.HasAuthoredValue():
        value = str(method.Get(t))
        if value not in CREASE_METHODS:
            raise SemisharpError(f"{CREASE_METHOD_ATTR} {value!r} is not one of {', '.join(CREASE_METHODS)}", where)
        tags["crease_method"] = value
    if str(UsdGeom.GetStageUpAxis(prim.GetStage())).upper() == "Z":
        tags["up_axis"] = "z"        # Y, USD's fallback, is the option's own default: not recorded
    tags["meters_per_unit"] = float(UsdGeom.GetStageMetersPerUnit(prim.GetStage()))

    return Mesh(np.ascontiguousarray(positions, np.float64), offsets, np.ascontiguousarray(indices, np.int64),
                crease_edges, crease_sharpness, vertex_sharpness, holes, source=where, **tags)


def _face_edge_keys(indices, offsets, nv) -> np.ndarray:
    """Sorted unique keys i * nv + j (i < j) of the mesh's edges."""
    a, b = indices, indices[corner_neighbours(offsets)[0]]
    return np.unique(np.minimum(a, b) * nv + np.maximum(a, b))


def _check_sharpness(values: np.ndarray, what: str, where: str) -> None:
    bad = np.flatnonzero(~np.isfinite(values) | (values < 0))
    if bad.size:
        k = int(bad[0])
        raise SemisharpError(f"{what}[{k}] is {float(values[k])!r}: sharpness must be a finite number >= 0 "
                             "(10 or more is infinitely sharp)", where)


def _creases(mesh, t, nv, edge_keys, where):
    """(crease_edges (m, 2) i < j sorted, crease_sharpness (m,) float32) of the crease chains."""
    idx = _array(mesh.GetCreaseIndicesAttr().Get(t), np.int64)
    lengths = _array(mesh.GetCreaseLengthsAttr().Get(t), np.int64)
    sharp = _array(mesh.GetCreaseSharpnessesAttr().Get(t), np.float32)
    empty = np.zeros((0, 2), np.int64), np.zeros(0, np.float32)
    if not (idx.size or lengths.size or sharp.size):
        return empty
    _check_runs(lengths, 2, idx.shape[0], "creaseLengths", "creaseIndices", "a crease", where)
    num_edges = int((lengths - 1).sum())
    if sharp.shape[0] not in (lengths.shape[0], num_edges):
        raise SemisharpError(f"creaseSharpnesses has {sharp.shape[0]} values: one per crease "
                             f"({lengths.shape[0]}) or one per crease edge ({num_edges}) is needed", where)
    bad = np.flatnonzero((idx < 0) | (idx >= nv))
    if bad.size:
        k = int(bad[0])
        raise SemisharpError(f"creaseIndices[{k}] is {int(idx[k])}, out of range ({nv} points)", where)
    _check_sharpness(sharp, "creaseSharpnesses", where)
    # edge e of the chains joins creaseIndices[p] and [p + 1], p running over every chain but its last vertex
    ends = offsets_from_sizes(lengths)[1:] - 1
    first = np.ones(idx.shape[0], bool)
    first[ends] = False
    p = np.flatnonzero(first)
    a, b = idx[p], idx[p + 1]
    chain = np.repeat(np.arange(lengths.shape[0]), lengths - 1)
    values = sharp if sharp.shape[0] == num_edges else sharp[chain]
    keys = np.minimum(a, b) * nv + np.maximum(a, b)
    pos = np.minimum(np.searchsorted(edge_keys, keys), len(edge_keys) - 1)
    missing = np.flatnonzero((a == b) | (edge_keys[pos] != keys))
    if missing.size:
        e = int(missing[0])
        raise SemisharpError(f"crease {int(chain[e])}: creaseIndices[{int(p[e])}], [{int(p[e]) + 1}] = "
                             f"({int(a[e])}, {int(b[e])}) is not an edge of the mesh", where)
    uk, last = np.unique(keys[::-1], return_index=True)     # the last crease naming an edge wins
    uv = values[::-1][last]
    keep = uv > 0
    uk, uv = uk[keep], uv[keep]
    return np.stack([uk // nv, uk % nv], axis=1).astype(np.int64).reshape(-1, 2), uv.astype(np.float32)


# --------------------------------------------------------------------------------------------
# writing

def format_usd_stage(mesh: Mesh, name: str = "Mesh"):
    """An in-memory stage with the mesh as one UsdGeomMesh ``/name`` (see the module docstring)."""
    Gf, Sdf, Tf, Usd, UsdGeom, UsdUtils, Vt = _pxr(mesh.source)
    positions = np.asarray(mesh.positions, np.float64).reshape(-1, 3)
    if positions.size and np.abs(positions).max() > _FLOAT32_MAX:
        raise SemisharpError("a position is beyond the float32 range of USD points", mesh.source)
    points = np.ascontiguousarray(positions.astype(np.float32))
    prim_name = Tf.MakeValidIdentifier(name) if name else "Mesh"
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z if getattr(mesh, "up_axis", None) == "z" else UsdGeom.Tokens.y)
    # the unit of the stage it was read from (or --meters-per-unit); an OBJ says none: OBJ_METERS_PER_UNIT
    UsdGeom.SetStageMetersPerUnit(stage, mesh.meters_per_unit if mesh.meters_per_unit else OBJ_METERS_PER_UNIT)
    usd_mesh = UsdGeom.Mesh.Define(stage, Sdf.Path.absoluteRootPath.AppendChild(prim_name))
    stage.SetDefaultPrim(usd_mesh.GetPrim())
    vt_points = Vt.Vec3fArray.FromNumpy(points)
    usd_mesh.CreatePointsAttr(vt_points)
    usd_mesh.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(vt_points))
    usd_mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(_int32(np.diff(mesh.face_offsets))))
    usd_mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(_int32(mesh.face_indices)))
    if mesh.scheme is not None:
        usd_mesh.CreateSubdivisionSchemeAttr(SCHEME_TO_USD[mesh.scheme])
    ce = np.asarray(mesh.crease_edges, np.int64).reshape(-1, 2)
    cs = np.asarray(mesh.crease_sharpness, np.float32)
    keep = cs > 0
    if keep.any():
        usd_mesh.CreateCreaseIndicesAttr(Vt.IntArray.FromNumpy(_int32(ce[keep].reshape(-1))))
        usd_mesh.CreateCreaseLengthsAttr(Vt.IntArray.FromNumpy(np.full(int(keep.sum()), 2, np.int32)))
        usd_mesh.CreateCreaseSharpnessesAttr(Vt.FloatArray.FromNumpy(np.ascontiguousarray(cs[keep])))
    vs = np.asarray(mesh.vertex_sharpness, np.float32)
    corners = np.flatnonzero(vs > 0)
    if corners.size:
        usd_mesh.CreateCornerIndicesAttr(Vt.IntArray.FromNumpy(_int32(corners)))
        usd_mesh.CreateCornerSharpnessesAttr(Vt.FloatArray.FromNumpy(np.ascontiguousarray(vs[corners])))
    if len(mesh.holes):
        usd_mesh.CreateHoleIndicesAttr(Vt.IntArray.FromNumpy(_int32(np.unique(mesh.holes))))
    if mesh.interpolate_boundary is not None:
        usd_mesh.CreateInterpolateBoundaryAttr(BOUNDARY_TO_USD[mesh.interpolate_boundary])
    if mesh.smooth_triangles is not None:
        usd_mesh.CreateTriangleSubdivisionRuleAttr(TRIANGLES_TO_USD[mesh.smooth_triangles])
    prim = usd_mesh.GetPrim()
    if mesh.crease_method is not None:
        prim.CreateAttribute(CREASE_METHOD_ATTR, Sdf.ValueTypeNames.Token, custom=True).Set(mesh.crease_method)
    if not np.array_equal(points.astype(np.float64), positions):
        prim.CreateAttribute(DOUBLE_POINTS_ATTR, Sdf.ValueTypeNames.Double3Array, custom=True).Set(
            Vt.Vec3dArray.FromNumpy(np.ascontiguousarray(positions)))
    return stage


def _int32(values) -> np.ndarray:
    values = np.asarray(values, np.int64)
    if values.size and values.max() > np.iinfo(np.int32).max:
        raise SemisharpError("the mesh is too large for USD's int indices")
    return np.ascontiguousarray(values.astype(np.int32))


def write_usd(mesh: Mesh, path) -> None:
    """Write ``mesh`` as one UsdGeomMesh to ``path`` (.usda text, .usdc or .usd crate), atomically."""
    path = Path(path)
    name = str(path)
    suffix = path.suffix.lower()
    if suffix not in WRITE_SUFFIXES:
        raise SemisharpError(f"cannot write {suffix or 'a file without suffix'} as USD: use .usda, .usdc or .usd",
                             name)
    _pxr(name)
    stage = format_usd_stage(mesh, path.name[: -len(path.suffix)])
    with atomic_output(path) as tmp:   # the temporary name ends in the destination's suffix, which picks the format
        export_stage(stage, tmp, name)


def export_stage(stage, path, where: str) -> None:
    """Export ``stage``'s root layer to ``path`` (.usda text, .usdc or .usd crate, by its suffix);
    USD's errors become one line naming ``where``."""
    Gf, Sdf, Tf, Usd, UsdGeom, UsdUtils, Vt = _pxr(where)
    diagnostics = UsdUtils.CoalescingDiagnosticDelegate()
    try:
        ok = stage.GetRootLayer().Export(str(path))
    except Tf.ErrorException as err:
        raise SemisharpError(f"cannot write: {_first_error(err)}", where) from None
    finally:
        diagnostics.TakeUncoalescedDiagnostics()
    if not ok:
        raise SemisharpError("cannot write the USD file", where)


def write_flattened(source, path, destination=None, prims=None) -> None:
    """The composed stage of the USD file ``source`` flattened into one layer at ``path`` (.usda,
    .usdc, .usd by its suffix): every prim at its own path with its transforms, and every attribute,
    primvar (displayColor, st, normals, custom ones), relationship and time sample as authored.
    ``upAxis`` is kept (authored as USD's fallback, Y, where the source does not say) and
    ``metersPerUnit`` authored (USD's fallback 0.01 where the source does not say).  ``prims``: keep
    only the prims at or below these paths (and their ancestors).  Errors name ``destination``."""
    where = str(destination if destination is not None else path)
    Gf, Sdf, Tf, Usd, UsdGeom, UsdUtils, Vt = _pxr(where)
    stage, warning, diagnostics = open_stage(source)
    try:
        layer = stage.Flatten()
        if prims:
            wanted = [Sdf.Path(p) for p in prims]

            def prune(spec):
                for child in list(spec.nameChildren):
                    path = child.path
                    if any(path.HasPrefix(w) for w in wanted):
                        continue                      # wanted: kept whole
                    if any(w.HasPrefix(path) for w in wanted):
                        prune(child)                  # an ancestor of a wanted prim: kept, its other children not
                    else:
                        del spec.nameChildren[child.name]
            prune(layer.pseudoRoot)
        out = Usd.Stage.Open(layer)
        UsdGeom.SetStageUpAxis(out, UsdGeom.GetStageUpAxis(stage))
        UsdGeom.SetStageMetersPerUnit(out, UsdGeom.GetStageMetersPerUnit(stage))
    except Tf.ErrorException as err:
        raise SemisharpError(f"cannot flatten the stage: {_first_error(err)}", str(source)) from None
    finally:
        diagnostics.TakeUncoalescedDiagnostics()
    export_stage(out, path, where)

