"""The control mesh as flat arrays: what the OBJ reader produces and everything downstream consumes."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..indexing import offsets_from_sizes

INFINITE_SHARPNESS = np.float32(10.0)


def corner_neighbours(face_offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(next, prev): for every corner of a face CSR, the next and the previous corner of its face."""
    sizes = np.diff(face_offsets)
    ar = np.arange(int(face_offsets[-1]))
    starts = np.repeat(face_offsets[:-1], sizes)
    ends = np.repeat(face_offsets[1:], sizes)
    return np.where(ar + 1 == ends, starts, ar + 1), np.where(ar == starts, ends - 1, ar - 1)


@dataclass
class Mesh:
    """A polygon mesh with creases.

    positions       (n, 3) float64
    face_offsets    (F + 1,) int64; face f has vertices face_indices[face_offsets[f]:face_offsets[f+1]]
    face_indices    (sum of face sizes,) int64, 0-based
    crease_edges    (m, 2) int64, each row (i, j) with i < j, unique, an edge of the mesh
    crease_sharpness (m,) float32 sharpness of each crease edge (>= 10 means infinitely sharp)
    vertex_sharpness (n,) float32 sharpness of each vertex (``t corner``; 0 for most), as a level's
    holes           (h,) int64 face indices, sorted unique
    face_lines      (F,) int or None: the source line of each face (for error messages)
    layout          None, or for a mesh read from OBJ the file's viewer.mesh.obj.ObjLayout: its text
                    and where each statement came from, so that a save keeps every other line
    interpolate_boundary  None (not given) | "none" | "edge-and-corner" | "edge-only"
    crease_method         None | "uniform" | "chaikin"   (the OBJ tag calls uniform "normal")
    smooth_triangles      None | "catmark" | "smooth"
    scheme                None | "catmark" | "loop"   (a USD file's subdivisionScheme; OBJ has no such tag)
    up_axis               None | "y" | "z"   (a USD stage's upAxis; the ``up`` option follows it unless given)
    meters_per_unit       None | float: a USD stage's metersPerUnit (its fallback 0.01 where not authored);
                          None for OBJ, which does not say
    """

    positions: np.ndarray
    face_offsets: np.ndarray
    face_indices: np.ndarray
    crease_edges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    crease_sharpness: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float32))
    vertex_sharpness: np.ndarray | None = None   # None: all zero (filled in when made)
    holes: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    interpolate_boundary: str | None = None
    crease_method: str | None = None
    smooth_triangles: str | None = None
    scheme: str | None = None
    up_axis: str | None = None
    meters_per_unit: float | None = None
    source: str = "<memory>"
    face_lines: np.ndarray | None = None   # (F,) line of each face in the source file, for error messages
    layout: object = field(default=None, compare=False, repr=False)   # an OBJ file's obj.ObjLayout (saving)

    def __post_init__(self):
        if self.vertex_sharpness is None:
            self.vertex_sharpness = np.zeros(int(np.shape(self.positions)[0]), np.float32)

    @property
    def sharp_corner_count(self) -> int:
        """How many vertices have a vertex sharpness (``t corner``)."""
        return int(np.count_nonzero(self.vertex_sharpness))

    def face_line(self, face: int) -> int | None:
        """The source line of a face, or None where the mesh was not read from a file."""
        return None if self.face_lines is None else int(self.face_lines[face])

    @property
    def num_vertices(self) -> int:
        return int(self.positions.shape[0])

    @property
    def num_faces(self) -> int:
        return int(self.face_offsets.shape[0] - 1)

    @property
    def face_sizes(self) -> np.ndarray:
        return np.diff(self.face_offsets)

    @staticmethod
    def from_faces(positions, faces, creases=None, corners=None, holes=None, **options) -> "Mesh":
        """Convenience constructor: faces as a list of vertex lists, creases as {(i, j): s}, corners as {v: s}."""
        positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
        offsets = offsets_from_sizes([len(f) for f in faces])
        indices = np.array([i for f in faces for i in f], dtype=np.int64)
        creases = creases or {}
        ce = np.array([sorted(k) for k in creases.keys()], dtype=np.int64).reshape(-1, 2)
        cv = np.array(list(creases.values()), dtype=np.float32)
        if len(ce):
            order = np.lexsort((ce[:, 1], ce[:, 0]))
            ce, cv = ce[order], cv[order]
        vs = np.zeros(len(positions), np.float32)
        for v, s in (corners or {}).items():
            vs[v] = s
        h = np.array(sorted(set(holes or [])), dtype=np.int64)
        return Mesh(positions, offsets, indices, ce, cv, vs, h, **options)
