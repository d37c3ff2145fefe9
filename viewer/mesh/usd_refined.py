"""USD output of baked meshes (viewer.bake.BakedMesh): refined UsdGeomMeshes that renderers draw
as they are, with Pixar's usd-core.

``format_refined_stage(meshes, name)`` makes a stage with one UsdGeomMesh per source mesh.  A USD
scene's meshes (each BakedMesh with its ``prim_path`` and ``matrix``) stand at their own prim
paths (a PointInstancer's instance ``MESH[k]`` beside its prototype mesh as ``MESH_k``), under
Xforms without transforms of their own, each with its whole local-to-world transform as one
``xformOp:transform`` and its points in its own space (``orientation = leftHanded`` where that
transform mirrors, so that the faces still face out); the default prim is the first root prim.
Other meshes (an OBJ's) stand under one Xform ``/NAME`` (the default prim; NAME: the output
file's name), named as they are (the OBJ file's stem):

* ``subdivisionScheme = "none"``: the mesh is refined already, and a renderer must not subdivide
  it again;
* ``points`` (float32) and ``extent``, ``faceVertexCounts`` / ``faceVertexIndices``: the drawn
  level-N faces (hole faces left out), right-handed, as the bake's polygons (not split into
  triangles: a renderer splits them itself);
* ``normals`` with interpolation ``faceVarying``: one per face corner, in face-vertex order (each
  turned to its face's side, the normal the viewer draws at that corner), where the bake has them;
* ``primvars:semisharp:blendWeight`` (float, ``vertex`` interpolation): the limit blend weight b;
* the stage's ``upAxis`` and ``metersPerUnit`` are the source's (an OBJ: Y and --meters-per-unit): the positions
  are the source's numbers, in its world space.

The stage's layer documentation is the header of the bake (what it was made from and with).
This module is kept apart from viewer.mesh.usd (the control meshes it reads and writes), whose
helpers it uses.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import SemisharpError
from .usd import _int32, _pxr, export_stage

BLEND_WEIGHT_PRIMVAR = "semisharp:blendWeight"
_FLOAT32_MAX = float(np.finfo(np.float32).max)


def format_refined_stage(meshes, name: str = "Refined", documentation: str = ""):
    """An in-memory stage with ``meshes`` (viewer.bake.BakedMesh) under the Xform ``/name``."""
    Gf, Sdf, Tf, Usd, UsdGeom, UsdUtils, Vt = _pxr(name)
    if not meshes:
        raise SemisharpError("no mesh to write")
    units = {(m.up_axis, m.meters_per_unit) for m in meshes}
    if len(units) != 1:
        raise SemisharpError("the meshes of one USD file must share one up axis and unit")
    ((up, mpu),) = units
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z if up == "z" else UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, float(mpu))
    if documentation:
        stage.GetRootLayer().documentation = documentation
    if all(getattr(m, "prim_path", None) for m in meshes):
        _scene_layout(stage, meshes, (Gf, Sdf, Tf, UsdGeom, Vt))
        return stage
    root = UsdGeom.Xform.Define(stage, Sdf.Path.absoluteRootPath.AppendChild(Tf.MakeValidIdentifier(name or "Refined")))
    stage.SetDefaultPrim(root.GetPrim())
    taken = set()
    for m in meshes:
        prim_name = Tf.MakeValidIdentifier(m.name or "Mesh")
        base, k = prim_name, 1
        while prim_name in taken:
            k += 1
            prim_name = f"{base}_{k}"
        taken.add(prim_name)
        _define_mesh(stage, root.GetPath().AppendChild(prim_name), m, (Sdf, UsdGeom, Vt))
    return stage


def scene_prim_path(path: str, Tf) -> str:
    """A scene mesh's output path: its source path, a PointInstancer instance ``MESH[k]`` beside its
    prototype mesh as ``MESH_k`` (every name made a valid identifier)."""
    parts = [p for p in path.replace("[", "_").replace("]", "").split("/") if p]
    return "/" + "/".join(Tf.MakeValidIdentifier(p) for p in parts)


def _scene_layout(stage, meshes, modules) -> None:
    """A scene's meshes each at its own prim path, placed by its transform: the ancestors are Xforms
    without transforms of their own, each mesh carries its source's whole local-to-world transform
    as one ``xformOp:transform`` and its points in its own space (so the world positions are the
    refined ones)."""
    Gf, Sdf, Tf, UsdGeom, Vt = modules
    taken = set()
    for m in meshes:
        path = scene_prim_path(m.prim_path, Tf)
        base, k = path, 1
        while path in taken:
            k += 1
            path = f"{base}_{k}"
        taken.add(path)
        sdf_path = Sdf.Path(path)
        for ancestor in sdf_path.GetParentPath().GetPrefixes():      # root first
            if not stage.GetPrimAtPath(ancestor):
                UsdGeom.Xform.Define(stage, ancestor)
        matrix = np.eye(4) if m.matrix is None else np.asarray(m.matrix, np.float64).reshape(4, 4)
        local = m
        if not np.array_equal(matrix, np.eye(4)):
            h = np.concatenate([np.asarray(m.positions, np.float64), np.ones((len(m.positions), 1))], axis=1)
            h = h @ np.linalg.inv(matrix)
            from dataclasses import replace
            local = replace(m, positions=h[:, :3] / h[:, 3:])
            normals = None
            if m.corner_normals is not None:       # normals are covectors: the inverse transpose
                normals = np.asarray(m.corner_normals, np.float64) @ matrix[:3, :3].T
                normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
            local = replace(local, corner_normals=normals)
        mesh = _define_mesh(stage, sdf_path, local, (Sdf, UsdGeom, Vt))
        if not np.array_equal(matrix, np.eye(4)):
            UsdGeom.Xformable(mesh).AddTransformOp().Set(Gf.Matrix4d(*matrix.reshape(-1).tolist()))
            if np.linalg.det(matrix[:3, :3]) < 0:
                # the faces are wound as seen in the world; a mirroring transform flips them again
                mesh.CreateOrientationAttr(UsdGeom.Tokens.leftHanded)
    roots = [p for p in stage.GetPseudoRoot().GetChildren()]
    if roots:
        stage.SetDefaultPrim(roots[0])


def _define_mesh(stage, path, m, modules):
    Sdf, UsdGeom, Vt = modules
    positions = np.asarray(m.positions, np.float64).reshape(-1, 3)
    if positions.size and np.abs(positions).max() > _FLOAT32_MAX:
        raise SemisharpError("a position is beyond the float32 range of USD points")
    points = Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(positions.astype(np.float32)))
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    mesh.CreatePointsAttr(points)
    mesh.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(points))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(_int32(np.diff(m.face_offsets))))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(_int32(m.face_indices)))
    if m.corner_normals is not None:
        normals = np.ascontiguousarray(np.asarray(m.corner_normals, np.float64).astype(np.float32))
        mesh.CreateNormalsAttr(Vt.Vec3fArray.FromNumpy(normals))
        mesh.SetNormalsInterpolation(UsdGeom.Tokens.faceVarying)
    weights = np.ascontiguousarray(np.asarray(m.blend_weights, np.float64).astype(np.float32))
    primvar = UsdGeom.PrimvarsAPI(mesh.GetPrim()).CreatePrimvar(
        BLEND_WEIGHT_PRIMVAR, Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.vertex)
    primvar.Set(Vt.FloatArray.FromNumpy(weights))
    return mesh


def export_refined_usd(meshes, tmp, destination=None, name: str = "Refined", documentation: str = "") -> None:
    """Write ``format_refined_stage(meshes, name)`` to the file ``tmp`` (.usda text, .usdc or .usd
    crate, by its suffix); errors name ``destination`` (default: tmp)."""
    where = str(destination if destination is not None else tmp)
    _pxr(where)
    export_stage(format_refined_stage(meshes, name, documentation), Path(tmp), where)
