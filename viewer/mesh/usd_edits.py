"""A scene's edits as a USD layer of their own: the user's files are never written.

``write_edits(stage_path, edited, out_path)`` writes ``NAME.edits.usda`` (``edits_path``): a layer
whose only sublayer is the stage it edits (its path relative to the edits file) and which holds,
for each edited mesh, an ``over`` at the mesh's prim path with its

* ``points`` (float32, in the mesh's own space: the world positions brought back through the
  inverse of its local-to-world transform) and, where a position is not a float32 value,
  ``semisharp:doublePoints`` (double3[]; the reader takes them while ``points`` is still their
  float32 rounding), and ``extent``;
* ``creaseIndices`` / ``creaseLengths`` / ``creaseSharpnesses`` (one crease of length 2 per crease
  edge), ``cornerIndices`` / ``cornerSharpnesses`` and ``holeIndices``: every one of them, also
  when empty, so that they replace the original's.

Nothing else: topology, primvars, transforms and every other opinion come from the stage below.
Opening the edits file composes the stage with these opinions over it, which is the edited scene.
Writing again into an edits file (``stage_path`` is one) keeps its sublayers and the opinions it
holds for other meshes, and replaces those of the meshes edited now.  The layer says what it is in
its custom layer data (``semisharp:edits = 1``).

An instance (a native instance's proxy, a PointInstancer's instance) shares its prototype's
topology with the others and is not edited one by one: ``write_edits`` refuses it.

``write_flattened_edits`` writes the edited scene as one flattened stage instead.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..atomic import atomic_output
from ..errors import SemisharpError
from .usd import DOUBLE_POINTS_ATTR, _FLOAT32_MAX, _int32, _pxr, export_stage

EDITS_SUFFIX = ".edits.usda"
EDITS_MARK = "semisharp:edits"


def is_edits_layer(path) -> bool:
    """Whether ``path`` is an edits layer written by write_edits (its custom layer data says so)."""
    if not str(path).lower().endswith(EDITS_SUFFIX):
        return False
    from pxr import Sdf
    layer = Sdf.Layer.FindOrOpen(str(path))
    return bool(layer is not None and layer.customLayerData.get(EDITS_MARK))


def edits_path(stage_path) -> Path:
    """Where a scene's edits are saved: ``NAME.edits.usda`` beside the stage ``NAME.usd*``; an
    edits layer is its own."""
    path = Path(stage_path)
    if is_edits_layer(path):
        return path
    name = path.name
    stem = name[: -len(path.suffix)] if path.suffix else name
    return path.with_name(stem + EDITS_SUFFIX)


def _local_points(scene_mesh, mesh) -> np.ndarray:
    positions = np.asarray(mesh.positions, np.float64).reshape(-1, 3)
    matrix = np.asarray(scene_mesh.matrix, np.float64).reshape(4, 4)
    if not np.array_equal(matrix, np.eye(4)):
        h = np.concatenate([positions, np.ones((len(positions), 1))], axis=1) @ np.linalg.inv(matrix)
        positions = h[:, :3] / h[:, 3:]
    if positions.size and not (np.isfinite(positions).all() and np.abs(positions).max() <= _FLOAT32_MAX):
        raise SemisharpError("a position is beyond the float32 range of USD points", scene_mesh.path)
    return positions


def _author(layer, scene_mesh, mesh, modules) -> None:
    """The over of one edited mesh in ``layer`` (replacing what the layer held for it)."""
    Sdf, UsdGeom, Vt = modules
    if scene_mesh.instancer is not None:
        raise SemisharpError(f"{scene_mesh.path} is an instance of {scene_mesh.instancer}: instances share "
                             "their prototype's topology and are not edited one by one", str(layer.identifier))
    path = Sdf.Path(scene_mesh.path)
    spec = layer.GetPrimAtPath(path) or Sdf.CreatePrimInLayer(layer, path)
    names = ("points", "extent", DOUBLE_POINTS_ATTR, "creaseIndices", "creaseLengths", "creaseSharpnesses",
             "cornerIndices", "cornerSharpnesses", "holeIndices")
    for name in names:
        if name in spec.attributes:
            spec.RemoveProperty(spec.attributes[name])

    def attr(name, type_name, value):
        a = Sdf.AttributeSpec(spec, name, type_name)
        a.default = value

    positions = _local_points(scene_mesh, mesh)
    points32 = np.ascontiguousarray(positions.astype(np.float32))
    points = Vt.Vec3fArray.FromNumpy(points32)
    attr("points", Sdf.ValueTypeNames.Point3fArray, points)
    attr("extent", Sdf.ValueTypeNames.Float3Array, UsdGeom.PointBased.ComputeExtent(points))
    if not np.array_equal(points32.astype(np.float64), positions):
        attr(DOUBLE_POINTS_ATTR, Sdf.ValueTypeNames.Double3Array,
             Vt.Vec3dArray.FromNumpy(np.ascontiguousarray(positions)))
    ce = np.asarray(mesh.crease_edges, np.int64).reshape(-1, 2)
    cs = np.asarray(mesh.crease_sharpness, np.float32)
    keep = cs > 0
    attr("creaseIndices", Sdf.ValueTypeNames.IntArray, Vt.IntArray.FromNumpy(_int32(ce[keep].reshape(-1))))
    attr("creaseLengths", Sdf.ValueTypeNames.IntArray, Vt.IntArray.FromNumpy(np.full(int(keep.sum()), 2, np.int32)))
    attr("creaseSharpnesses", Sdf.ValueTypeNames.FloatArray, Vt.FloatArray.FromNumpy(np.ascontiguousarray(cs[keep])))
    vs = np.asarray(mesh.vertex_sharpness, np.float32)
    corners = np.flatnonzero(vs > 0)
    attr("cornerIndices", Sdf.ValueTypeNames.IntArray, Vt.IntArray.FromNumpy(_int32(corners)))
    attr("cornerSharpnesses", Sdf.ValueTypeNames.FloatArray, Vt.FloatArray.FromNumpy(np.ascontiguousarray(vs[corners])))
    attr("holeIndices", Sdf.ValueTypeNames.IntArray, Vt.IntArray.FromNumpy(_int32(np.asarray(mesh.holes, np.int64))))


def _edits_layer(stage_path, edited, out_path, modules_all):
    """The edits layer (in memory) for ``edited`` over ``stage_path``, to be written at ``out_path``."""
    Gf, Sdf, Tf, Usd, UsdGeom, UsdUtils, Vt = modules_all
    stage_path, out_path = Path(stage_path), Path(out_path)
    if is_edits_layer(stage_path):
        layer = Sdf.Layer.CreateAnonymous(EDITS_SUFFIX)
        layer.TransferContent(Sdf.Layer.FindOrOpen(str(stage_path)))
        base = Path(os.path.abspath(stage_path)).parent
        # its sublayers, as paths from where it is written now
        layer.subLayerPaths = [_relative(base / p if not os.path.isabs(p) else Path(p), out_path)
                               for p in list(layer.subLayerPaths)]
    else:
        layer = Sdf.Layer.CreateAnonymous(EDITS_SUFFIX)
        layer.subLayerPaths = [_relative(Path(os.path.abspath(stage_path)), out_path)]
        source = Sdf.Layer.FindOrOpen(str(stage_path))
        if source is not None:              # the stage's metadata: a stage reads it from its root layer
            for key in ("defaultPrim", "startTimeCode", "endTimeCode", "timeCodesPerSecond",
                        "framesPerSecond"):
                if source.pseudoRoot.HasInfo(key):
                    layer.pseudoRoot.SetInfo(key, source.pseudoRoot.GetInfo(key))
        below = Usd.Stage.Open(str(stage_path))     # its frame, authored (USD's fallbacks where it says none)
        layer.pseudoRoot.SetInfo("upAxis", str(UsdGeom.GetStageUpAxis(below)))
        layer.pseudoRoot.SetInfo("metersPerUnit", float(UsdGeom.GetStageMetersPerUnit(below)))
    data = dict(layer.customLayerData)
    data[EDITS_MARK] = 1
    layer.customLayerData = data
    layer.documentation = (f"semisharp edits of {stage_path.name}: overs for the edited meshes' points, "
                           "creases, corners and holes; the stage below is never written")
    for scene_mesh, mesh in edited:
        _author(layer, scene_mesh, mesh, (Sdf, UsdGeom, Vt))
    return layer


def _relative(target: Path, out_path: Path) -> str:
    rel = os.path.relpath(os.path.abspath(target), os.path.dirname(os.path.abspath(out_path)))
    rel = rel.replace(os.sep, "/")
    return rel if rel.startswith(".") else "./" + rel


def write_edits(stage_path, edited, out_path=None) -> Path:
    """Write the edits layer of ``edited`` ((SceneMesh as read, edited Mesh in world space) each)
    over the stage ``stage_path`` to ``out_path`` (default ``edits_path(stage_path)``), atomically.
    Returns the path written.  SemisharpError (one line, naming the file) where it cannot."""
    out_path = Path(out_path) if out_path is not None else edits_path(stage_path)
    where = str(out_path)
    if not where.lower().endswith(".usda"):
        raise SemisharpError("an edits layer is a .usda file", where)
    if os.path.abspath(out_path) != os.path.abspath(stage_path) and os.path.exists(out_path) \
            and not is_edits_layer(out_path):
        raise SemisharpError("exists and is not an edits layer written by semisharp: not overwritten", where)
    modules = _pxr(where)
    Tf = modules[2]
    try:
        layer = _edits_layer(stage_path, edited, out_path, modules)
    except Tf.ErrorException as err:
        from .usd import _first_error
        raise SemisharpError(f"cannot make the edits layer: {_first_error(err)}", where) from None
    with atomic_output(out_path) as tmp:
        if not layer.Export(str(tmp)):
            raise SemisharpError("cannot write the edits layer", where)
    return out_path


def write_flattened_edits(stage_path, edited, out_path) -> None:
    """The edited scene as one flattened stage at ``out_path`` (.usda, .usdc, .usd), atomically."""
    where = str(out_path)
    modules = _pxr(where)
    Gf, Sdf, Tf, Usd, UsdGeom, UsdUtils, Vt = modules
    from .usd import _first_error
    try:
        here = Path(os.path.abspath(stage_path)).parent
        layer = _edits_layer(stage_path, edited, here / "in-memory.usda", modules)
        # an anonymous layer has no folder of its own: its sublayers by absolute paths
        layer.subLayerPaths = [os.path.abspath(here / p) for p in list(layer.subLayerPaths)]
        stage = Usd.Stage.Open(layer)
        flat = Usd.Stage.Open(stage.Flatten())
        source = Usd.Stage.Open(str(stage_path))
        UsdGeom.SetStageUpAxis(flat, UsdGeom.GetStageUpAxis(source))
        UsdGeom.SetStageMetersPerUnit(flat, UsdGeom.GetStageMetersPerUnit(source))
        flat.GetRootLayer().customLayerData = {}
    except Tf.ErrorException as err:
        raise SemisharpError(f"cannot flatten the edited scene: {_first_error(err)}", where) from None
    with atomic_output(out_path) as tmp:
        export_stage(flat, tmp, where)
