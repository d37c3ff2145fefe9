"""Meshes in and out: the flat Mesh record (mesh.py), OBJ (obj.py, obj_save.py), one USD mesh
(usd.py), a USD file as a scene of placed meshes (scene.py) and its edits layer (usd_edits.py),
the refined outputs (gltf.py, usd_refined.py), and read_mesh / write_mesh by suffix (io.py)."""

from .mesh import Mesh

__all__ = ["Mesh"]
