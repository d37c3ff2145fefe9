#!/usr/bin/env python3
"""Regenerate the bundled models in assets/ (our own geometry, public domain; see assets/README.md).

    python3 tools/make_assets.py
"""

from __future__ import annotations

import itertools
import math
import sys
from collections import Counter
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


CENTRE_RAISE = 0.4


def tripod() -> Mesh:
    """A flat three-legged body whose legs end in flat pads bounded by infinitely sharp edges (Figure 3).

    The body is a planar quad layout in the xy plane, thickened along z: a hexagon split into three
    quads around a centre vertex of valence 3, with a leg of two quads on every other edge of the
    hexagon (three-fold symmetric).  The front (z = +T) faces of each leg form a pad whose boundary,
    six edges, is infinitely sharp, so the pad stays flat and its outline becomes a rounded B-spline
    curve.  The sides are two quads high (a middle ring pushed outwards).  Vertices on the pads'
    boundaries with other than four edges (the leg tips: 3, the inner corners next to the centre: 5)
    are extraordinary sharp vertices: variant A gives them blend weight 1, variant B gives them 0.
    """
    radius, step, leg_steps = 1.0, 0.75, 2
    pts = [(0.0, 0.0)]
    hexagon = []
    for j in range(6):
        a = math.radians(90 + 60 * j)
        pts.append((radius * math.cos(a), radius * math.sin(a)))
        hexagon.append(len(pts) - 1)
    faces2 = [[0, hexagon[2 * k], hexagon[2 * k + 1], hexagon[(2 * k + 2) % 6]] for k in range(3)]
    loops = []
    for k in range(3):
        p, q = hexagon[2 * k + 1], hexagon[(2 * k + 2) % 6]
        P, Q = np.array(pts[p]), np.array(pts[q])
        out = (P + Q) / np.linalg.norm(P + Q)
        side_p, side_q = [p], [q]
        for s in range(1, leg_steps + 1):
            pts.append(tuple(P + out * step * s))
            pts.append(tuple(Q + out * step * s))
            side_p.append(len(pts) - 2)
            side_q.append(len(pts) - 1)
            faces2.append([side_p[-2], side_p[-1], side_q[-1], side_q[-2]])
        loops.append(side_p + side_q[::-1])
    pts2 = np.array(pts)

    def area(f):
        x = pts2[f]
        return np.sum(x[:, 0] * np.roll(x[:, 1], -1) - np.roll(x[:, 0], -1) * x[:, 1])

    faces2 = [f if area(f) > 0 else f[::-1] for f in faces2]     # counter-clockwise seen from +z
    positions, faces = thicken(pts2, faces2, half_thickness=0.35, bulge=0.15)
    positions[0, 2] += CENTRE_RAISE      # a dome between the pads: curved surface next to their corners
    creases = {}
    for loop in loops:
        for a, b in zip(loop, loop[1:] + loop[:1]):
            creases[(a, b)] = 10.0
    return Mesh.from_faces(positions, faces, creases=creases)


def thicken(pts2: np.ndarray, faces2: list[list[int]], half_thickness: float, bulge: float):
    """A closed solid from a planar quad layout (faces counter-clockwise seen from +z): the layout at
    z = +T (vertex i stays vertex i), its mirror at z = -T (vertex i + n), and around the outline two
    rows of side quads through a middle ring at z = 0 pushed outwards by ``bulge``."""
    n = len(pts2)
    directed = [(f[i], f[(i + 1) % len(f)]) for f in faces2 for i in range(len(f))]
    count = Counter(tuple(sorted(e)) for e in directed)
    outline = [e for e in directed if count[tuple(sorted(e))] == 1]
    outward = {v: np.zeros(2) for e in outline for v in e}
    for a, b in outline:
        d = pts2[b] - pts2[a]
        o = np.array([d[1], -d[0]]) / np.linalg.norm(d)
        outward[a] += o
        outward[b] += o
    positions = [[x, y, half_thickness] for x, y in pts2] + [[x, y, -half_thickness] for x, y in pts2]
    middle = {}
    for v in sorted(outward):
        o = outward[v] / np.linalg.norm(outward[v])
        positions.append([*(pts2[v] + bulge * o), 0.0])
        middle[v] = len(positions) - 1
    faces = [list(f) for f in faces2] + [[v + n for v in f[::-1]] for f in faces2]
    for a, b in outline:
        faces.append([b, a, middle[a], middle[b]])
        faces.append([middle[b], middle[a], a + n, b + n])
    return np.array(positions, dtype=np.float64), faces


SUZANNE = ROOT.parent / "shared" / "data" / "models" / "suzanne.obj"
SUZANNE_FOLD_DEGREES = 70.0


def suzanne(path: Path = SUZANNE) -> tuple[Mesh, str]:
    """Blender's Suzanne turned y up (Blender's OBJ export: x, z, -y), facing +z, with semi-sharp
    creases of sharpness 2 on the edges where the control mesh folds most: the two faces of the edge
    meet at more than 70 degrees (the angle between their normals).  Returns the mesh and the
    comment that says which edges these are."""
    from viewer.mesh.obj import read_obj
    from viewer.shading.plan import Faces
    from viewer.shading.evaluate import face_area_vectors, normalize
    from viewer.subdiv.topology import build_level0

    source = read_obj(str(path))
    p = source.positions
    positions = np.stack([p[:, 0], p[:, 2], -p[:, 1]], axis=1)
    lvl = build_level0(source.num_vertices, source.face_offsets, source.face_indices)
    normals = normalize(face_area_vectors(positions, Faces(source.face_offsets, source.face_indices)))
    two = lvl.edge_corners[:, 1] >= 0
    f0, f1 = lvl.corner_face[lvl.edge_corners[two, 0]], lvl.corner_face[lvl.edge_corners[two, 1]]
    fold = np.degrees(np.arccos(np.clip(np.sum(normals[f0] * normals[f1], axis=1), -1.0, 1.0)))
    edges = lvl.edges[two][fold > SUZANNE_FOLD_DEGREES]
    mesh = Mesh(positions, source.face_offsets, source.face_indices, edges.astype(np.int64),
                np.full(len(edges), 2.0, np.float32))
    comment = (f"Blender's Suzanne (the monkey primitive, bpy.ops.mesh.primitive_monkey_add(size=2), Blender 5.0.1),\n"
               f"# turned y up as Blender's OBJ export does (x, z, -y), facing +z, {source.num_vertices} vertices,\n"
               f"# {source.num_faces} faces.  Open: the eyes are separate pieces and there are boundary loops.\n"
               f"# Semi-sharp creases of sharpness 2, as in Figure 2 of Semi-Sharp Subdivision Shading, on\n"
               f"# the {len(edges)} edges where the control mesh folds by more than {SUZANNE_FOLD_DEGREES:g} degrees (the angle\n"
               f"# between the normals of the edge's two faces): the brow ridge over the eyes, the rims of\n"
               f"# the eye sockets and of the eyes, the rims of the ears, the nostrils and the lips.  These\n"
               f"# are the folds a modeller would make crisper; at s = 2 they stay rounded after two steps.")
    return mesh, comment


HEADERS = {
    "cube_creases.obj": "A cube (side 2, centred at the origin, y up) whose top-face corner (1, 1, 1) has two\n"
                        "# sharp edges of sharpness 2, as in Figure 1 of Semi-Sharp Subdivision Shading.",
    "icosahedron_creases.obj": "A regular icosahedron (edge length 2, centred at the origin, y up) with the three\n"
                               "# edges of one face infinitely sharp (sharpness 10), as in Figure 4.",
    "tripod_creases.obj": "A flat body with three legs (y up, its front facing +z) whose legs end in three flat\n"
                          "# pads bounded by infinitely sharp edges (sharpness 10), for Figure 3.",
}


def main() -> None:
    for name, mesh in (("cube_creases.obj", cube()), ("icosahedron_creases.obj", icosahedron()),
                       ("tripod_creases.obj", tripod())):
        text = f"# {HEADERS[name]}\n# semisharp bundled model; public domain (see README.md).\n" + format_obj(mesh)
        write_text_atomic(ROOT / "assets" / name, text)
        print(f"wrote assets/{name}")
    if SUZANNE.is_file():
        mesh, comment = suzanne()
        text = (f"# {comment}\n# Geometry from Blender (see README.md); the crease tags are ours, public domain.\n"
                + format_obj(mesh))
        write_text_atomic(ROOT / "assets" / "suzanne_creases.obj", text)
        print("wrote assets/suzanne_creases.obj")
    else:
        print(f"{SUZANNE} not found: assets/suzanne_creases.obj kept as it is")


if __name__ == "__main__":
    main()
