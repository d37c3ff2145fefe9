"""The one way in and out for mesh files: the suffix picks the format.

    read_mesh(path, prim=None, time=None)   .usd .usda .usdc .usdz: USD (viewer.mesh.usd, needs
                                            usd-core); anything else: OBJ (viewer.mesh.obj, with
                                            its NAME.sharp sidecar)
    write_mesh(mesh, path)                  .usda .usdc .usd: one UsdGeomMesh; .obj (or any other
                                            suffix but .usdz): OBJ with t tags

``prim`` and ``time`` choose the mesh of a USD stage and the time it is read at; for an OBJ file
they are refused, since an OBJ file has one mesh and no time.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import SemisharpError
from .mesh import Mesh
from .obj import read_obj, write_obj
from .usd import READ_SUFFIXES, WRITE_SUFFIXES, stderr_note, is_usd, read_usd, write_usd

MESH_SUFFIXES = (".obj",) + READ_SUFFIXES   # what the viewer's open dialog and drop accept

__all__ = ["MESH_SUFFIXES", "is_usd", "read_mesh", "write_mesh"]


def read_mesh(path, prim: str | None = None, time: float | None = None, notify=stderr_note,
              scheme: str | None = None) -> Mesh:
    """The mesh of an OBJ or USD file (see the module docstring); SemisharpError naming the file
    for anything that is not a valid mesh.  ``notify`` receives USD's one-line notes (which of
    several meshes was read, ...); they go to stderr by default.  ``scheme``: the scheme the user
    asked for explicitly (a USD mesh whose subdivisionScheme is none or bilinear is then read)."""
    if is_usd(path):
        return read_usd(path, prim=prim, time=time, notify=notify, scheme=scheme)
    if prim is not None or time is not None:
        what = "--prim" if prim is not None else "--time"
        raise SemisharpError(f"{what} applies to USD files ({', '.join(READ_SUFFIXES)}) only; "
                             "an OBJ file has one mesh and no time", str(path))
    return read_obj(path)


def write_mesh(mesh: Mesh, path, notify=stderr_note) -> None:
    """Write ``mesh`` in the format of ``path``'s suffix, atomically (``notify``: what OBJ cannot keep)."""
    suffix = Path(path).suffix.lower()
    if suffix in WRITE_SUFFIXES:
        write_usd(mesh, path)
    elif suffix == ".usdz":
        raise SemisharpError("cannot write a .usdz package: write .usda or .usdc (and package it with usdzip)",
                             str(path))
    else:
        write_obj(mesh, path)
        if mesh.scheme == "loop":     # OBJ has no tag for the scheme
            notify(f"{path}: warning: OBJ cannot say that this is a Loop mesh: read it with --scheme loop")
