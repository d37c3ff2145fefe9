"""Baking: the refined mesh with its per-corner normals as a file that other programs draw.

``semisharp refine MESH --level N --normals limit|subdivided|blended -o OUT`` writes the level-N
mesh in the format of OUT's suffix (``OUTPUT_FORMATS``):

    .obj                    ``v`` and ``f`` lines; with --normals a ``vn`` per face corner, ``f v//vn``
    .glb / .gltf            glTF 2.0 (viewer.mesh.gltf, with pygltflib): one mesh (and node) per
                            source mesh, the faces split into triangles as the renderer splits
                            them (``fan_triangles``), POSITION and NORMAL per glTF vertex (one
                            vertex per distinct vertex and normal pair, indexed), the limit blend
                            weight b as ``_BLEND_WEIGHT``; converted to glTF's Y up and metres
    .usda / .usdc / .usd    the refined UsdGeomMesh (viewer.mesh.usd_refined): subdivisionScheme
                            none, faceVarying ``normals``, ``primvars:semisharp:blendWeight``, the
                            source's upAxis and metersPerUnit

Every output carries the same position and normal at every face corner (to float32): they all
come from one ``BakedMesh``, the drawn faces of ``viewer.api.refine`` (hole faces left out) with
its ``corner_normals``, each already turned to its face's side, which is what the renderer draws
at that corner.  The OBJ and USD files keep the source's axes and units; the glTF file alone
converts them (``gltf_frame``).

Units and axes.  A USD stage says them (``upAxis``, ``metersPerUnit``; USD's fallbacks Y and 0.01
where they are not authored); an OBJ file says neither and is taken as Y up in centimetres
(``OBJ_UP_AXIS``, ``OBJ_METERS_PER_UNIT``: USD's own default unit) unless ``--meters-per-unit``
gives its unit: the glTF positions of an OBJ are its numbers times that unit.  A USD scene's
meshes are written together (viewer.scenes): one stage with each mesh at its prim path, one glTF
node per mesh, one OBJ with an ``o`` group per mesh.

The output path is checked before any work (``check_output``): an unknown suffix is one line, exit
status 2, and nothing is written; the writer's module (pygltflib, usd-core) must be importable.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import SemisharpError
from .mesh.gltf import GLTF_HINT, fan_triangles, gltf_frame, gltf_vertices  # noqa: F401 (used by the tests and tools)
from .units import OBJ_METERS_PER_UNIT, OBJ_UP_AXIS  # noqa: F401 (one value for every output of an OBJ)

OUTPUT_FORMATS = {".obj": "obj", ".glb": "glb", ".gltf": "gltf", ".usda": "usd", ".usdc": "usd", ".usd": "usd"}
USD_FALLBACK_METERS_PER_UNIT = 0.01   # UsdGeom's fallback (centimetres) where a stage does not say

# --------------------------------------------------------------------------------------------
# the output path

def output_format(path) -> str:
    """The format of a refine output by its suffix: "obj", "glb", "gltf" or "usd"; a one-line
    SemisharpError naming the file for any other suffix."""
    suffix = Path(path).suffix.lower()
    fmt = OUTPUT_FORMATS.get(suffix)
    if fmt is not None:
        return fmt
    if suffix == ".usdz":
        why = "cannot write a .usdz package: write .usda or .usdc (and package it with usdzip)"
    else:
        why = (f"cannot write {suffix or 'a file without a suffix'}: the output's suffix picks its format, "
               f"one of {', '.join(OUTPUT_FORMATS)}")
    raise SemisharpError(why, str(path))


def check_output(path) -> str:
    """``output_format(path)``, and the writer's module importable: checked before any work."""
    fmt = output_format(path)
    if fmt in ("glb", "gltf"):
        try:
            import pygltflib  # noqa: F401
        except ImportError:
            raise SemisharpError(GLTF_HINT, str(path)) from None
    elif fmt == "usd":
        from .mesh.usd import _pxr
        _pxr(path)
    return fmt


# --------------------------------------------------------------------------------------------
# the baked mesh

@dataclass
class BakedMesh:
    """One refined mesh as every output writes it.

    positions       (n, 3) float64, the level-N (or limit) positions in the source's axes and units
    face_offsets    (F + 1,) int64, the drawn faces (hole faces left out)
    face_indices    (corners,) int64
    corner_normals  (corners, 3) float64 unit, one per face corner (turned to its face's side), or None
    blend_weights   (n,) float64 in [0, 1]: the limit blend weight b of each vertex
    name            the mesh's name (the source prim's, or the file's stem)
    up_axis         "y" | "z"; meters_per_unit: the length of one unit in metres
    """

    positions: np.ndarray
    face_offsets: np.ndarray
    face_indices: np.ndarray
    corner_normals: np.ndarray | None
    blend_weights: np.ndarray
    name: str = "Mesh"
    up_axis: str = OBJ_UP_AXIS
    meters_per_unit: float = OBJ_METERS_PER_UNIT
    info: dict = field(default_factory=dict)   # what it was baked with (level, positions, normals, source)
    prim_path: str | None = None    # a scene's mesh: its source prim path (``PATH[k]``: a PointInstancer's instance k)
    matrix: np.ndarray | None = None    # and the (4, 4) local-to-world transform it was placed with (row vectors)


def source_units(path, obj_unit: float | None = None) -> tuple[str, float]:
    """(up axis "y" | "z", metersPerUnit) of a mesh file: a USD stage's (USD's fallbacks Y and 0.01
    where not authored), else an OBJ's (Y, and ``obj_unit``, by default OBJ_METERS_PER_UNIT)."""
    from .mesh.usd import is_usd
    if not is_usd(path):
        return OBJ_UP_AXIS, float(obj_unit) if obj_unit is not None else OBJ_METERS_PER_UNIT
    from pxr import Sdf, UsdGeom
    layer = Sdf.Layer.FindOrOpen(str(path))      # stage metadata lives on the root layer
    root = layer.pseudoRoot if layer is not None else None
    up = str(root.GetInfo("upAxis")) if root is not None and root.HasInfo("upAxis") else str(UsdGeom.GetFallbackUpAxis())
    mpu = (float(root.GetInfo("metersPerUnit")) if root is not None and root.HasInfo("metersPerUnit")
           else USD_FALLBACK_METERS_PER_UNIT)
    if not (np.isfinite(mpu) and mpu > 0):
        raise SemisharpError(f"metersPerUnit {mpu!r} is not a positive number", str(path))
    return ("z" if up.upper() == "Z" else "y"), mpu


def mesh_name(mesh, path) -> str:
    """A USD mesh's prim name (the reader's source is 'FILE:/PRIM/PATH'), else the file's stem."""
    from .mesh.usd import is_usd
    prim = str(getattr(mesh, "source", "") or "").rpartition(":")[2]
    if is_usd(path) and prim.startswith("/") and prim.rsplit("/", 1)[-1]:
        return prim.rsplit("/", 1)[-1]
    return Path(path).stem or "Mesh"


def bake(refined, up_axis: str = OBJ_UP_AXIS, meters_per_unit: float = OBJ_METERS_PER_UNIT,
         positions: str = "level", name: str = "Mesh", info: dict | None = None) -> BakedMesh:
    """The BakedMesh of a viewer.api.Refined: its ``positions`` ("level" or "limit") and faces, its
    corner normals (where it has them) and blend weights.  A corner normal of zero length (a
    degenerate point) becomes its face's unit normal, or +z where the face has no area, so that
    every output holds unit normals (glTF requires them)."""
    x = np.asarray(refined.limit_positions if positions == "limit" else refined.positions, np.float64)
    offsets = np.asarray(refined.face_offsets, np.int64)
    indices = np.asarray(refined.face_indices, np.int64)
    normals = None
    if refined.corner_normals is not None:
        normals = np.array(refined.corner_normals, np.float64).reshape(-1, 3)
        length = np.linalg.norm(normals, axis=1)
        bad = ~(np.isfinite(length) & (length > 1e-12))
        if bad.any():
            from .shading.evaluate import face_area_vectors, normalize
            from .shading.plan import Faces
            face = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
            area = normalize(face_area_vectors(x, Faces(offsets, indices))[face[bad]])
            area[np.linalg.norm(area, axis=1) == 0] = (0.0, 0.0, 1.0)
            normals[bad] = area
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    b = getattr(refined, "blend_weights", None)
    b = np.zeros(len(x)) if b is None else np.clip(np.asarray(b, np.float64).reshape(-1), 0.0, 1.0)
    return BakedMesh(x, offsets, indices, normals, b, name, up_axis, float(meters_per_unit), dict(info or {}))


# --------------------------------------------------------------------------------------------
# writing

def obj_group_name(m: BakedMesh) -> str:
    """The ``o`` name of a mesh in an OBJ output of several: its prim path (no spaces), else its name."""
    return "".join(c if not c.isspace() else "_" for c in (m.prim_path or m.name or "Mesh"))


def format_output(fmt: str, meshes: list, header: str):
    """The bytes of an "obj", "glb" or "gltf" output of ``meshes`` (BakedMesh); an OBJ of several meshes
    has an ``o PRIMPATH`` group per mesh (one mesh: plain ``v`` and ``f`` lines, as before)."""
    if fmt == "obj":
        from .mesh.obj import format_plain_obj, format_plain_obj_groups
        if not meshes:
            raise SemisharpError("no mesh to write")
        if len(meshes) == 1:
            (m,) = meshes
            return format_plain_obj(m.positions, m.face_offsets, m.face_indices, m.corner_normals,
                                    header=header).encode("utf-8")
        return format_plain_obj_groups(((obj_group_name(m), m.positions, m.face_offsets, m.face_indices,
                                         m.corner_normals) for m in meshes), header=header).encode("utf-8")
    from .mesh.gltf import format_gltf
    return format_gltf(meshes, binary=(fmt == "glb"), generator=header)


def write_output(fmt: str, meshes: list, tmp, destination, header: str) -> None:
    """Write ``meshes`` in format ``fmt`` into the (temporary) file ``tmp``, which ends in the
    destination's suffix; errors name ``destination``."""
    if fmt == "usd":
        from .mesh.usd_refined import export_refined_usd
        export_refined_usd(meshes, tmp, destination, Path(destination).stem, header)
        return
    data = format_output(fmt, meshes, header)
    try:
        with open(tmp, "wb") as f:
            f.write(data)
    except OSError as err:
        raise SemisharpError(f"cannot write: {err.strerror}", str(destination)) from None
