"""Picking on the control cage as it is drawn: which edge, vertex or face is under the cursor.

Everything here is numpy on the arrays the window drew with: the control positions it uploaded,
the camera matrices and the view rectangle of that frame, and (unless x-ray is on) the depth the
surface left in the frame's depth buffer.  No GL: the window reads the depth and passes a function.

Rules (``pick``):

* an element is a candidate when its projection is within ``radius`` window units of the cursor:
  a vertex's point, an edge's segment (the point of it nearest the cursor), a face's polygon (the
  cursor inside it counts as distance 0);
* it is visible when, at that point, it is not behind the drawn surface by more than half its own
  size (half the mean length of a vertex's edges, of an edge, of a face's edges): control points of
  a concave part lie a little behind the surface they control, the far side of the model lies far
  behind it; with x-ray every candidate is visible;
* the nearest visible candidate wins (ties: the one nearer the eye; faces: the frontmost face
  containing the cursor).

``box_select`` takes the elements whose projection lies in a rectangle (a vertex's point, both
ends of an edge, a face's centre) and that are visible by the same rule at that point (an edge at
its middle); with x-ray all of them.

``CageTopology`` holds the incidence the selection needs (edges of a vertex, faces of an edge,
edges of a face) for one control mesh, built once per mesh; ``edge_loop`` walks an edge loop
through interior valence-4 vertices; ``linked`` gives the connected pieces of the cage that
elements belong to; ``convert`` carries a selection from one mode to another.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..indexing import edge_keys, offsets_from_sizes, run_index
from ..mesh.mesh import corner_neighbours

MODES = ("edge", "vertex", "face")
PICK_RADIUS = 6.0           # window units: "a few pixels"
VISIBLE_BEHIND = 0.5        # an element may lie this fraction of its own size behind the surface


@dataclass(frozen=True)
class Hit:
    kind: str               # one of MODES
    index: int              # edge id (level-0 edge order), vertex id or face id
    distance: float         # window units from the cursor
    depth: float            # view-space depth of the picked point
    mesh: int | None = None  # the scene's mesh it is of (None: the one mesh)


@dataclass(frozen=True)
class View:
    """What one half of a frame was drawn with: (4, 4) view and projection matrices and the
    half's rectangle in window coordinates (x, y, w, h; y down)."""

    view: np.ndarray
    projection: np.ndarray
    rect: tuple

    def project(self, points: np.ndarray):
        """(window xy (n, 2), view depth (n,), in front of the eye (n,) bool) of world points."""
        p = np.asarray(points, np.float64).reshape(-1, 3)
        eye = p @ self.view[:3, :3].T + self.view[:3, 3]
        clip = eye @ self.projection[:3, :3].T + self.projection[:3, 3]
        w = eye @ self.projection[3, :3] + self.projection[3, 3]
        front = w > 1e-12
        safe = np.where(front, w, 1.0)
        ndc = clip[:, :2] / safe[:, None]
        x, y, rw, rh = self.rect
        xy = np.stack([x + (ndc[:, 0] + 1.0) / 2.0 * rw, y + (1.0 - ndc[:, 1]) / 2.0 * rh], axis=1)
        return xy, -eye[:, 2], front

    @property
    def perspective(self) -> bool:
        return abs(self.projection[3, 3]) < 0.5

    def depth_from_buffer(self, d: np.ndarray) -> np.ndarray:
        """View-space depth of depth-buffer values in [0, 1] (1: nothing drawn there -> inf)."""
        d = np.asarray(d, np.float64)
        ndc = 2.0 * d - 1.0
        P = self.projection
        if self.perspective:          # ndc_z = (P22 z + P23) / -z
            depth = P[2, 3] / (ndc + P[2, 2])
        else:                         # ndc_z = P22 z + P23
            depth = -(ndc - P[2, 3]) / P[2, 2]
        return np.where(d >= 1.0, np.inf, depth)


# ----------------------------------------------------------------------------- topology

class CageTopology:
    """Incidence of a control mesh for selecting on it (cage edges in level-0 edge order)."""

    def __init__(self, num_vertices: int, face_offsets: np.ndarray, face_indices: np.ndarray, edges: np.ndarray):
        self.num_vertices = int(num_vertices)
        self.face_offsets = np.asarray(face_offsets, np.int64)
        self.face_indices = np.asarray(face_indices, np.int64)
        self.edges = np.asarray(edges, np.int64).reshape(-1, 2)
        n, E = self.num_vertices, len(self.edges)
        self.num_faces = len(self.face_offsets) - 1
        sizes = np.diff(self.face_offsets)
        nxt = corner_neighbours(self.face_offsets)[0]
        keys = edge_keys(np.stack([self.face_indices, self.face_indices[nxt]], 1), n)
        self.corner_edge = np.searchsorted(edge_keys(self.edges, n), keys)      # edge from corner to next
        self.corner_face = np.repeat(np.arange(self.num_faces), sizes)
        # faces of each edge (CSR over edges)
        order = np.argsort(self.corner_edge, kind="stable")
        self.edge_face_offsets = offsets_from_sizes(np.bincount(self.corner_edge, minlength=E))
        self.edge_faces = self.corner_face[order]
        # edges of each vertex (CSR over vertices)
        ends = self.edges.ravel()
        order = np.argsort(ends, kind="stable")
        self.vertex_edge_offsets = offsets_from_sizes(np.bincount(ends, minlength=n))
        self.vertex_edges = (order // 2).astype(np.int64)
        self.boundary_edge = np.diff(self.edge_face_offsets) == 1
        self.boundary_vertex = np.zeros(n, bool)
        self.boundary_vertex[self.edges[self.boundary_edge].ravel()] = True
        self.valence = np.diff(self.vertex_edge_offsets)
        # fan triangles of every face (face id, three vertex ids) for face picking and highlights
        tris = np.maximum(sizes - 2, 0)
        face = np.repeat(np.arange(self.num_faces), tris)
        j = run_index(tris) + 1
        first = self.face_offsets[:-1][face]
        self.fan_face = face
        self.fan = np.stack([self.face_indices[first], self.face_indices[first + j],
                             self.face_indices[first + j + 1]], axis=1)

    @classmethod
    def of(cls, mesh, edges: np.ndarray) -> "CageTopology":
        return cls(mesh.num_vertices, mesh.face_offsets, mesh.face_indices, edges)

    def edges_of_vertex(self, v: int) -> np.ndarray:
        return self.vertex_edges[self.vertex_edge_offsets[v]:self.vertex_edge_offsets[v + 1]]

    def faces_of_edge(self, e: int) -> np.ndarray:
        return self.edge_faces[self.edge_face_offsets[e]:self.edge_face_offsets[e + 1]]

    def face_vertices(self, f: int) -> np.ndarray:
        return self.face_indices[self.face_offsets[f]:self.face_offsets[f + 1]]

    def face_edges(self, faces) -> np.ndarray:
        """Edge ids of the given faces' sides (concatenated)."""
        faces = np.asarray(faces, np.int64)
        mask = np.isin(self.corner_face, faces)
        return self.corner_edge[mask]

    # -------------------------------------------------------------- selection helpers

    def edge_loop(self, edge: int) -> np.ndarray:
        """The edge loop through ``edge``: from each end, on through the edge opposite (sharing no
        face with the one arriving) while the vertex is interior with four edges; sorted ids."""
        found = [int(edge)]
        seen = {int(edge)}
        for end in (0, 1):
            e, v = int(edge), int(self.edges[edge, end])
            while not self.boundary_vertex[v] and self.valence[v] == 4:
                beside = set(self.faces_of_edge(e).tolist())
                nxt = [int(c) for c in self.edges_of_vertex(v) if c != e
                       and not beside.intersection(self.faces_of_edge(c).tolist())]
                if len(nxt) != 1 or nxt[0] in seen:
                    break
                e = nxt[0]
                seen.add(e)
                found.append(e)
                a, b = self.edges[e]
                v = int(b if a == v else a)
        return np.unique(np.asarray(found, np.int64))

    def convert(self, ids: np.ndarray, source: str, target: str) -> np.ndarray:
        """A selection of ``source`` elements as ``target`` elements: the vertices of edges or faces;
        the edges (faces) all of whose vertices are selected; the sides of faces."""
        ids = np.asarray(ids, np.int64)
        if source == target or len(ids) == 0:
            return np.unique(ids) if source == target else np.zeros(0, np.int64)
        if source == "face" and target == "edge":
            return np.unique(self.face_edges(ids))
        if source == "edge":
            vertices = np.unique(self.edges[ids].ravel())
        elif source == "face":
            vertices = np.unique(self.face_indices[np.isin(self.corner_face, ids)])
        else:
            vertices = np.unique(ids)
        if target == "vertex":
            return vertices
        chosen = np.zeros(self.num_vertices, bool)
        chosen[vertices] = True
        if target == "edge":
            return np.flatnonzero(chosen[self.edges].all(axis=1)).astype(np.int64)
        inside = chosen[self.face_indices]
        sizes = np.diff(self.face_offsets)
        return np.flatnonzero(np.add.reduceat(inside.astype(np.int64), self.face_offsets[:-1]) == sizes
                              ).astype(np.int64) if len(sizes) else np.zeros(0, np.int64)

    def vertex_ids(self, kind: str, ids) -> np.ndarray:
        """The control vertices of a selection (what a move moves)."""
        return self.convert(np.asarray(ids, np.int64), kind, "vertex")

    def pieces(self) -> np.ndarray:
        """(n,) the connected piece of every vertex (0, 1, ...; vertices joined by edges)."""
        if getattr(self, "_pieces", None) is None:
            from scipy.sparse import coo_matrix
            from scipy.sparse.csgraph import connected_components
            n, e = self.num_vertices, self.edges
            graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
            self._pieces = connected_components(graph, directed=False)[1].astype(np.int64)
        return self._pieces

    def linked(self, ids, kind: str) -> np.ndarray:
        """Every ``kind`` element of the connected pieces the given ``kind`` elements belong to (sorted)."""
        ids = np.asarray(ids, np.int64)
        pieces = self.pieces()
        if kind == "vertex":
            chosen = np.isin(pieces, pieces[ids])
            return np.flatnonzero(chosen).astype(np.int64)
        if kind == "edge":
            chosen = np.unique(pieces[self.edges[ids, 0]])
            return np.flatnonzero(np.isin(pieces[self.edges[:, 0]], chosen)).astype(np.int64)
        first = self.face_indices[self.face_offsets[:-1]]
        chosen = np.unique(pieces[first[ids]])
        return np.flatnonzero(np.isin(pieces[first], chosen)).astype(np.int64)

    def face_centres(self, positions: np.ndarray) -> np.ndarray:
        """(F, 3) the mean of each face's vertices."""
        P = np.asarray(positions, np.float64)
        sums = np.zeros((self.num_faces, 3))
        np.add.at(sums, self.corner_face, P[self.face_indices])
        return sums / np.maximum(np.diff(self.face_offsets), 1)[:, None]


# ----------------------------------------------------------------------------- picking

def _segment_distance(xy, a, b):
    """Distance from the point xy (2,) to segments a-b (n, 2), and the parameter t of the nearest point."""
    d = b - a
    length2 = (d * d).sum(1)
    t = np.where(length2 > 0, ((xy - a) * d).sum(1) / np.where(length2 > 0, length2, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    nearest = a + t[:, None] * d
    return np.sqrt(((nearest - xy) ** 2).sum(1)), t


def _interpolated_depth(d0, d1, t, perspective: bool):
    """View depth of the point at screen parameter t between two projected points (1/z is linear
    on screen under perspective)."""
    if perspective:
        return 1.0 / ((1.0 - t) / d0 + t / d1)
    return (1.0 - t) * d0 + t * d1


def pick(kind: str, cursor, positions: np.ndarray, topo: CageTopology, view: View,
         surface_depth=None, radius: float = PICK_RADIUS) -> Hit | None:
    """The ``kind`` element (see MODES) under ``cursor`` (window coordinates), or None.

    ``positions``: (n, 3) the control positions as drawn; ``surface_depth``: a function of window
    points (m, 2) giving the surface's view depth there (inf: nothing drawn), or None for x-ray
    (everything is visible).  See the module docstring for the rules.
    """
    cursor = np.asarray(cursor, np.float64)
    xy, depth, front = view.project(positions)
    x, y, w, h = view.rect
    if not (x <= cursor[0] < x + w and y <= cursor[1] < y + h):
        return None
    P = np.asarray(positions, np.float64)
    edges = topo.edges
    if kind == "vertex":
        dist = np.sqrt(((xy - cursor) ** 2).sum(1))
        cand = np.flatnonzero(front & (dist <= radius))
        if not len(cand):
            return None
        size = _vertex_sizes(P, topo)
        return _nearest_visible("vertex", cand, dist[cand], depth[cand], xy[cand], size[cand], surface_depth)
    if kind == "edge":
        ok = front[edges].all(axis=1)
        dist, t = _segment_distance(cursor, xy[edges[:, 0]], xy[edges[:, 1]])
        cand = np.flatnonzero(ok & (dist <= radius))
        if not len(cand):
            return None
        e = edges[cand]
        at = _interpolated_depth(depth[e[:, 0]], depth[e[:, 1]], t[cand], view.perspective)
        points = xy[e[:, 0]] + t[cand, None] * (xy[e[:, 1]] - xy[e[:, 0]])
        size = np.linalg.norm(P[e[:, 0]] - P[e[:, 1]], axis=1)
        return _nearest_visible("edge", cand, dist[cand], at, points, size, surface_depth)
    if kind == "face":
        return _pick_face(cursor, xy, depth, front, P, topo, view, surface_depth, radius)
    raise ValueError(f"unknown selection mode {kind!r} (one of {', '.join(MODES)})")


def element_sizes(kind: str, P: np.ndarray, topo: CageTopology) -> np.ndarray:
    """Per element of ``kind`` (edge, vertex, face) its size as picking measures it: an edge's
    length, the mean length of a vertex's edges, the mean length of a face's sides."""
    if kind == "edge":
        return np.linalg.norm(P[topo.edges[:, 0]] - P[topo.edges[:, 1]], axis=1)
    return _vertex_sizes(P, topo) if kind == "vertex" else _face_sizes(P, topo)


def _vertex_sizes(P: np.ndarray, topo: CageTopology) -> np.ndarray:
    """The mean length of each vertex's edges (a vertex's own size)."""
    edges = topo.edges
    lengths = np.linalg.norm(P[edges[:, 0]] - P[edges[:, 1]], axis=1)
    size = np.zeros(topo.num_vertices)
    np.add.at(size, edges.ravel(), np.repeat(lengths, 2))
    return size / np.maximum(topo.valence, 1)


def _face_sizes(P: np.ndarray, topo: CageTopology) -> np.ndarray:
    """The mean length of each face's sides."""
    sides = np.linalg.norm(P[topo.edges[:, 0]] - P[topo.edges[:, 1]], axis=1)
    size = np.bincount(topo.corner_face, weights=sides[topo.corner_edge], minlength=topo.num_faces)
    return size / np.maximum(np.diff(topo.face_offsets), 1)


def box_select(kind: str, box, positions: np.ndarray, topo: CageTopology, view: View,
               surface_depth=None) -> np.ndarray:
    """The ``kind`` elements (see MODES) whose projection lies in ``box`` (x0, y0, x1, y1 in window
    coordinates, any corner order; clipped to the view's rectangle) and which are visible there
    (see the module docstring; ``surface_depth`` None: x-ray, all of them); sorted ids."""
    if kind not in MODES:
        raise ValueError(f"unknown selection mode {kind!r} (one of {', '.join(MODES)})")
    rx, ry, rw, rh = view.rect
    x0, x1 = sorted((float(box[0]), float(box[2])))
    y0, y1 = sorted((float(box[1]), float(box[3])))
    x0, y0, x1, y1 = max(x0, rx), max(y0, ry), min(x1, rx + rw), min(y1, ry + rh)
    if x1 <= x0 or y1 <= y0:
        return np.zeros(0, np.int64)
    P = np.asarray(positions, np.float64)
    xy, depth, front = view.project(P)
    inside = front & (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)
    if kind == "vertex":
        ids = np.flatnonzero(inside)
        points, at, size = xy[ids], depth[ids], _vertex_sizes(P, topo)[ids]
    elif kind == "edge":
        e = topo.edges
        ids = np.flatnonzero(inside[e].all(axis=1))
        mid = (P[e[ids, 0]] + P[e[ids, 1]]) / 2
        points, at, _ = view.project(mid)
        size = np.linalg.norm(P[e[ids, 0]] - P[e[ids, 1]], axis=1)
    else:
        centres = topo.face_centres(P)
        cxy, cdepth, cfront = view.project(centres)
        ids = np.flatnonzero(cfront & (cxy[:, 0] >= x0) & (cxy[:, 0] <= x1) & (cxy[:, 1] >= y0) & (cxy[:, 1] <= y1))
        points, at, size = cxy[ids], cdepth[ids], _face_sizes(P, topo)[ids]
    if surface_depth is not None and len(ids):
        surface = np.asarray(surface_depth(points), np.float64)
        ids = ids[at <= surface + VISIBLE_BEHIND * size]
    return ids.astype(np.int64)


def _nearest_visible(kind, ids, dist, depth, points, size, surface_depth) -> Hit | None:
    order = np.lexsort((depth, np.round(dist * 2.0) / 2.0))      # nearest first, then nearer the eye
    visible = np.ones(len(ids), bool)
    if surface_depth is not None:
        surface = np.asarray(surface_depth(points), np.float64)
        visible = depth <= surface + VISIBLE_BEHIND * size
    for k in order:
        if visible[k]:
            return Hit(kind, int(ids[k]), float(dist[k]), float(depth[k]))
    return None


def _pick_face(cursor, xy, depth, front, P, topo, view, surface_depth, radius) -> Hit | None:
    tri = topo.fan
    ok = front[tri].all(axis=1)
    a, b, c = xy[tri[:, 0]], xy[tri[:, 1]], xy[tri[:, 2]]
    # barycentric coordinates of the cursor in every fan triangle (2-D)
    v0, v1, v2 = b - a, c - a, cursor - a
    den = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
    good = ok & (np.abs(den) > 1e-12)
    den = np.where(good, den, 1.0)
    beta = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / den
    gamma = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / den
    alpha = 1.0 - beta - gamma
    inside = good & (alpha >= 0) & (beta >= 0) & (gamma >= 0)
    face_size = _face_sizes(P, topo)
    if inside.any():
        k = np.flatnonzero(inside)
        d = depth[tri[k]]
        bary = np.stack([alpha[k], beta[k], gamma[k]], axis=1)
        at = 1.0 / (bary / d).sum(1) if view.perspective else (bary * d).sum(1)
        faces = topo.fan_face[k]
        points = np.repeat(cursor[None, :], len(k), axis=0)
        return _nearest_visible("face", faces, np.zeros(len(k)), at, points, face_size[faces], surface_depth)
    # not inside any: the face with the nearest side within the radius
    ce = topo.corner_edge
    e = topo.edges[ce]
    okc = front[e].all(axis=1)
    dist, t = _segment_distance(cursor, xy[e[:, 0]], xy[e[:, 1]])
    cand = np.flatnonzero(okc & (dist <= radius))
    if not len(cand):
        return None
    at = _interpolated_depth(depth[e[cand, 0]], depth[e[cand, 1]], t[cand], view.perspective)
    points = xy[e[cand, 0]] + t[cand, None] * (xy[e[cand, 1]] - xy[e[cand, 0]])
    faces = topo.corner_face[cand]
    return _nearest_visible("face", faces, dist[cand], at, points, face_size[faces], surface_depth)
