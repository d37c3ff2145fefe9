"""Comparing meshes in tests: the same arrays bit for bit (dtype, shape, bytes: -0.0 and all) and
the same tags."""

from __future__ import annotations

from viewer.mesh.mesh import Mesh

MESH_ARRAYS = ("positions", "face_offsets", "face_indices", "crease_edges", "crease_sharpness", "vertex_sharpness",
               "holes")
MESH_TAGS = ("interpolate_boundary", "crease_method", "smooth_triangles")


def assert_same_mesh(a: Mesh, b: Mesh, scheme: bool = False) -> None:
    """Every array of MESH_ARRAYS bit for bit and every tag of MESH_TAGS equal; ``scheme``: the
    scheme too (a USD file names it, an OBJ file does not)."""
    for name in MESH_ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), name        # bit-exact, -0.0 and all
    for name in MESH_TAGS + (("scheme",) if scheme else ()):
        assert getattr(a, name) == getattr(b, name), name
