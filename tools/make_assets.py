#!/usr/bin/env python3
"""Regenerate the bundled models in assets/ (our own geometry, public domain; see assets/README.md).

    python3 tools/make_assets.py
"""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from viewer.mesh.mesh import Mesh  # noqa: E402
from viewer.mesh.obj import format_obj  # noqa: E402
from viewer.atomic import write_text_atomic  # noqa: E402


def outward(positions: np.ndarray, faces: list[list[int]]) -> list[list[int]]:
    """Orient each face of a convex solid centred at the origin counter-clockwise seen from outside."""
    out = []
    for f in faces:
        p = positions[f]
        normal = np.cross(p[1] - p[0], p[2] - p[0])
        out.append(f if normal @ p.mean(axis=0) > 0 else f[::-1])
    return out


def cube() -> Mesh:
    """Side 2, centred at the origin, y up; the top face's corner (1, 1, 1) has two sharp edges (s = 2)."""
    positions = np.array([[x, y, z] for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)], dtype=np.float64)
    index = {tuple(p): i for i, p in enumerate(positions.astype(int).tolist())}
    faces = []
    for axis in range(3):
        for side in (-1, 1):
            quad = [p for p in index if p[axis] == side]
            # order the four corners around the face centre
            centre = np.array([side if a == axis else 0 for a in range(3)], float)
            u, v = [a for a in range(3) if a != axis]
            quad.sort(key=lambda p: np.arctan2(p[v] - centre[v], p[u] - centre[u]))
            faces.append([index[p] for p in quad])
    faces = outward(positions, faces)
    corner, along_x, along_z = index[(1, 1, 1)], index[(-1, 1, 1)], index[(1, 1, -1)]
    return Mesh.from_faces(positions, faces, creases={(corner, along_x): 2.0, (corner, along_z): 2.0})


def icosahedron() -> Mesh:
    """Regular, edge length 2, centred at the origin; the three edges of its top-front face infinitely sharp."""
    phi = (1 + 5 ** 0.5) / 2
    positions = []
    for a, b in itertools.product((-1, 1), repeat=2):
        positions += [[0, a, b * phi], [a, b * phi, 0], [b * phi, 0, a]]
    positions = np.array(positions, dtype=np.float64)
    d = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    faces = [list(t) for t in itertools.combinations(range(12), 3)
             if all(abs(d[i, j] - 2) < 1e-9 for i, j in itertools.combinations(t, 2))]
    assert len(faces) == 20
    faces = outward(positions, faces)
    centroid_score = [positions[f].mean(axis=0) @ np.array([0.0, 1.0, 0.5]) for f in faces]
    top = faces[int(np.argmax(centroid_score))]
    creases = {(top[k], top[(k + 1) % 3]): 10.0 for k in range(3)}
    return Mesh.from_faces(positions, faces, creases=creases)


HEADERS = {
    "cube_creases.obj": "A cube (side 2, centred at the origin, y up) whose top-face corner (1, 1, 1) has two\n"
                        "# sharp edges of sharpness 2, as in Figure 1 of Semi-Sharp Subdivision Shading.",
    "icosahedron_creases.obj": "A regular icosahedron (edge length 2, centred at the origin, y up) with the three\n"
                               "# edges of one face infinitely sharp (sharpness 10), as in Figure 4.",
}


def main() -> None:
    for name, mesh in (("cube_creases.obj", cube()), ("icosahedron_creases.obj", icosahedron())):
        text = f"# {HEADERS[name]}\n# semisharp bundled model; public domain (see README.md).\n" + format_obj(mesh)
        write_text_atomic(ROOT / "assets" / name, text)
        print(f"wrote assets/{name}")


if __name__ == "__main__":
    main()
