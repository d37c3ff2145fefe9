"""Small named test shapes built in code (our own), shared by the test modules: the cube (plain,
every edge sharp, the paper's two-crease cube), the icosahedron, the bumped grid and the flat grid,
and random affine maps and rotations."""

from __future__ import annotations

import numpy as np

from viewer.mesh.mesh import Mesh

# the regression shapes whose faces repeat a vertex: read_obj refuses them (test_obj.py checks it)
DEGENERATE = {"catmark_nonman_edges", "catmark_nonman_quadpole8", "catmark_nonman_quadpole64",
              "catmark_nonman_quadpole360", "loop_nonman_edges"}

CUBE_P = [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1], [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]]
CUBE_F = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]


def cube(creases=None, corners=None, **kw) -> Mesh:
    return Mesh.from_faces(CUBE_P, CUBE_F, creases, corners, **kw)


def all_edges(faces):
    return sorted({tuple(sorted((f[i], f[(i + 1) % len(f)]))) for f in faces for i in range(len(f))})


def sharp_cube(s=10.0) -> Mesh:
    return cube({e: s for e in all_edges(CUBE_F)})


def two_crease_cube(s=2.0) -> Mesh:
    """The paper's Figure 1 cube: two adjacent top edges sharp."""
    return cube({(4, 5): s, (5, 6): s})


def icosahedron(creases=None) -> Mesh:
    t = (1 + 5 ** 0.5) / 2
    p = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], float)
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
         [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
         [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    return Mesh.from_faces(p, f, creases)


def grid(n=4, m=3, creases=None, **kw) -> Mesh:
    """An open n x m grid of quads in the z=0 plane with a bump."""
    xs, ys = np.meshgrid(np.arange(n + 1, dtype=float), np.arange(m + 1, dtype=float), indexing="ij")
    z = 0.3 * np.sin(xs) * np.cos(ys)
    p = np.stack([xs, ys, z], -1).reshape(-1, 3)
    idx = lambda i, j: i * (m + 1) + j
    f = [[idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)] for i in range(n) for j in range(m)]
    return Mesh.from_faces(p, f, creases, **kw)


def flat_grid(n=6, creases=None) -> Mesh:
    """A flat n x n grid of unit quads in the xy plane (z = 0), x and y from 0 to n; vertex
    y * (n + 1) + x is at (x, y)."""
    pts = [(x, y, 0.0) for y in range(n + 1) for x in range(n + 1)]
    faces = [[y * (n + 1) + x, y * (n + 1) + x + 1, (y + 1) * (n + 1) + x + 1, (y + 1) * (n + 1) + x]
             for y in range(n) for x in range(n)]
    return Mesh.from_faces(pts, faces, creases=creases or {})


def random_affine(seed=0):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(3, 3)) + 2 * np.eye(3)
    return a, rng.normal(size=3)


def random_rotation(seed=0):
    rng = np.random.default_rng(seed)
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q
