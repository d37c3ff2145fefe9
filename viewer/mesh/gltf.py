"""glTF 2.0 output of baked meshes (viewer.bake.BakedMesh), written with pygltflib.

``format_gltf(meshes, binary)`` gives the bytes of a ``.glb`` (binary) or a ``.gltf`` (JSON with
the one buffer embedded as a base64 data URI, so that the output is one file, written atomically
like every other output).  Per source mesh: one node (no transform: the positions are converted
already) and one mesh with one triangle primitive:

* ``POSITION`` (float32 VEC3, with min / max), ``NORMAL`` (float32 VEC3, unit) where the bake has
  normals, ``_BLEND_WEIGHT`` (float32 SCALAR: the limit blend weight b in [0, 1], an
  application-specific attribute, which engines ignore or keep as a custom attribute);
* indices (unsigned short where every index is below 65535, else unsigned int): the faces split as
  the renderer splits them, (c0, c_j, c_j+1), into the glTF vertices of
  ``gltf_vertices`` (one per distinct vertex and normal pair);
* the positions in glTF's frame, Y up and metres (``gltf_frame``: a Z-up stage is
  turned by -90 degrees about x, and every length times the stage's metersPerUnit);
* one shared material, double-sided (semisharp draws both sides), dielectric, in the viewer's
  surface colour; the mesh's ``extras.semisharp`` say what it was baked from and with.
"""

from __future__ import annotations

import base64
from dataclasses import dataclass

import numpy as np

from ..errors import SemisharpError
from ..indexing import run_index

ARRAY_BUFFER = 34962
ELEMENT_ARRAY_BUFFER = 34963
FLOAT = 5126
UNSIGNED_SHORT = 5123
UNSIGNED_INT = 5125
TRIANGLES = 4
# the viewer's surface colour (shaders/surface.frag MATERIAL), which it writes to the screen as is:
# glTF base colours are linear, so these are its sRGB values decoded
VIEWER_COLOR_SRGB = (0.70, 0.76, 0.86)
GLTF_HINT = ("writing glTF needs pygltflib, which is not installed: pip install pygltflib "
             "(or reinstall semisharp: pip install -e .)")


# --------------------------------------------------------------------------------------------
# triangles and glTF vertices (viewer.bake.BakedMesh in, arrays out)

def fan_triangles(face_offsets) -> np.ndarray:
    """(T, 3) int64 face-corner ids of the triangles the renderer draws: face (c0, .., c_{k-1}) ->
    (c0, c_j, c_{j+1}), j = 1..k-2 (viewer.gpu.render.fan_triangles, without its GPU imports)."""
    off = np.asarray(face_offsets, dtype=np.int64)
    sizes = np.diff(off)
    tris = np.maximum(sizes - 2, 0)
    face = np.repeat(np.arange(len(sizes)), tris)
    j = run_index(tris) + 1
    first = off[:-1][face]
    return np.stack([first, first + j, first + j + 1], axis=1).reshape(-1, 3)


def gltf_frame(up_axis: str, meters_per_unit: float) -> tuple[np.ndarray, np.ndarray]:
    """(M, R): glTF position = M @ position (Y up, metres), glTF normal = R @ normal.  A Z-up
    world is turned by -90 degrees about x, (x, y, z) -> (x, z, -y); M = R * meters_per_unit."""
    r = np.eye(3) if up_axis != "z" else np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    return r * float(meters_per_unit), r


@dataclass
class GltfVertices:
    """The glTF vertices of a BakedMesh: one per distinct (vertex, float32 normal) pair."""

    vertex: np.ndarray        # (m,) the mesh vertex of each glTF vertex
    positions: np.ndarray     # (m, 3) float32, glTF frame (Y up, metres)
    normals: np.ndarray | None  # (m, 3) float32, glTF frame, or None
    blend_weights: np.ndarray   # (m,) float32
    of_corner: np.ndarray     # (corners,) the glTF vertex of each face corner
    triangles: np.ndarray     # (T, 3) glTF vertex ids


def gltf_vertices(mesh) -> GltfVertices:
    """The glTF vertices of ``mesh`` (a viewer.bake.BakedMesh): corners with the same vertex and the
    same float32 normal share one (in order of their first corner); the triangles are
    ``fan_triangles`` of the faces."""
    m, r = gltf_frame(mesh.up_axis, mesh.meters_per_unit)
    corner_vertex = mesh.face_indices
    if mesh.corner_normals is None:
        vertex, of_corner = np.unique(corner_vertex, return_inverse=True)
        normals = None
    else:
        n32 = np.ascontiguousarray((mesh.corner_normals @ r.T).astype(np.float32))
        key = np.concatenate([corner_vertex[:, None].astype(np.int64),
                              n32.view(np.int32).astype(np.int64)], axis=1)
        _, first_corner, of_corner = np.unique(key, axis=0, return_index=True, return_inverse=True)
        # number the glTF vertices in order of their first corner
        order = np.argsort(first_corner, kind="stable")
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        of_corner = rank[of_corner.reshape(-1)]
        first = first_corner[order]
        vertex = corner_vertex[first]
        normals = n32[first]
    positions = (np.asarray(mesh.positions, np.float64)[vertex] @ m.T).astype(np.float32)
    triangles = of_corner.reshape(-1)[fan_triangles(mesh.face_offsets)]
    return GltfVertices(np.asarray(vertex, np.int64), positions, normals,
                        mesh.blend_weights[vertex].astype(np.float32), of_corner.reshape(-1), triangles)


# --------------------------------------------------------------------------------------------
# the file

def srgb_to_linear(c: float) -> float:
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def format_gltf(meshes, binary: bool = True, generator: str = "semisharp") -> bytes:
    """The glTF file of ``meshes`` (a list of viewer.bake.BakedMesh): .glb bytes if ``binary``, else
    the .gltf JSON text (UTF-8) with the buffer embedded."""
    try:
        import pygltflib as g
    except ImportError:
        raise SemisharpError(GLTF_HINT) from None

    blob = bytearray()
    views, accessors = [], []

    def add(array: np.ndarray, kind: str, component: int, target: int, bounds: bool = False) -> int:
        data = np.ascontiguousarray(array).tobytes()
        blob.extend(b"\0" * (-len(blob) % 4))
        views.append(g.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(data), target=target))
        blob.extend(data)
        acc = g.Accessor(bufferView=len(views) - 1, byteOffset=0, componentType=component,
                         count=int(array.shape[0]), type=kind)
        if bounds:
            a = np.asarray(array).reshape(len(array), -1)
            acc.min = [float(v) for v in a.min(axis=0)]
            acc.max = [float(v) for v in a.max(axis=0)]
        accessors.append(acc)
        return len(accessors) - 1

    material = g.Material(
        name="semisharp surface", doubleSided=True,
        pbrMetallicRoughness=g.PbrMetallicRoughness(
            baseColorFactor=[srgb_to_linear(c) for c in VIEWER_COLOR_SRGB] + [1.0],
            metallicFactor=0.0, roughnessFactor=0.5))
    nodes, gmeshes = [], []
    for mesh in meshes:
        v = gltf_vertices(mesh)
        if len(v.triangles) == 0:
            raise SemisharpError(f"mesh {mesh.name}: no faces to write")
        attributes = {"POSITION": add(v.positions, "VEC3", FLOAT, ARRAY_BUFFER, bounds=True)}
        if v.normals is not None:
            attributes["NORMAL"] = add(v.normals, "VEC3", FLOAT, ARRAY_BUFFER)
        attributes["_BLEND_WEIGHT"] = add(v.blend_weights, "SCALAR", FLOAT, ARRAY_BUFFER)
        small = len(v.positions) < 65535        # 65535 is the primitive restart value of unsigned short
        index_type = (np.uint16, UNSIGNED_SHORT) if small else (np.uint32, UNSIGNED_INT)
        indices = add(v.triangles.reshape(-1).astype(index_type[0]), "SCALAR", index_type[1], ELEMENT_ARRAY_BUFFER)
        primitive = g.Primitive(attributes=g.Attributes(**attributes), indices=indices, material=0, mode=TRIANGLES)
        extras = {"semisharp": {**mesh.info, "sourceUpAxis": mesh.up_axis.upper(),
                                "sourceMetersPerUnit": mesh.meters_per_unit}}
        gmeshes.append(g.Mesh(name=mesh.name, primitives=[primitive], extras=extras))
        nodes.append(g.Node(name=mesh.name, mesh=len(gmeshes) - 1))
    blob.extend(b"\0" * (-len(blob) % 4))

    gltf = g.GLTF2(asset=g.Asset(version="2.0", generator=generator), scene=0,
                   scenes=[g.Scene(nodes=list(range(len(nodes))))], nodes=nodes, meshes=gmeshes,
                   materials=[material], accessors=accessors, bufferViews=views,
                   buffers=[g.Buffer(byteLength=len(blob))])
    if binary:
        gltf.set_binary_blob(bytes(blob))
        return b"".join(gltf.save_to_bytes())
    gltf.buffers[0].uri = "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode("ascii")
    return gltf.gltf_to_json().encode("utf-8")
