"""USD stages the tests build (usd-core: a test that needs it is skipped without it)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest


def write_z_up_stage(source: Path, path: Path) -> None:
    """The OBJ ``source`` as a Z-up stage in centimetres: (x, y, z) -> 100 (x, -z, y), the mesh
    /World/Body with its creases."""
    pytest.importorskip("pxr")
    from pxr import Gf, Usd, UsdGeom, Vt
    from viewer.mesh.io import read_mesh
    mesh = read_mesh(source)
    turned = 100.0 * np.stack([mesh.positions[:, 0], -mesh.positions[:, 2], mesh.positions[:, 1]], axis=1)
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.Xform.Define(stage, "/World")
    usd_mesh = UsdGeom.Mesh.Define(stage, "/World/Body")
    usd_mesh.CreatePointsAttr(Vt.Vec3fArray([Gf.Vec3f(*p) for p in turned.tolist()]))
    usd_mesh.CreateFaceVertexCountsAttr(Vt.IntArray(np.diff(mesh.face_offsets).tolist()))
    usd_mesh.CreateFaceVertexIndicesAttr(Vt.IntArray(mesh.face_indices.tolist()))
    usd_mesh.CreateCreaseIndicesAttr(Vt.IntArray(mesh.crease_edges.ravel().tolist()))
    usd_mesh.CreateCreaseLengthsAttr(Vt.IntArray([2] * len(mesh.crease_edges)))
    usd_mesh.CreateCreaseSharpnessesAttr(Vt.FloatArray(mesh.crease_sharpness.tolist()))
    stage.GetRootLayer().Save()
