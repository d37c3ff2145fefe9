"""Topology of one subdivision level as flat int arrays (face CSR, edges, corners, twins).

Corner c is the c-th entry of the face CSR: vertex ``face_indices[c]`` of face ``corner_face[c]``.
``corner_edge[c]`` is the edge from that vertex to the next one of the face.  Every interior edge has
two corners that start it (one per face, in opposite directions); a boundary edge has one.

A refined level carries the record of the step that made it (``Refinement``, OpenSubdiv's
Vtr::Refinement: viewer.subdiv.quad_children, viewer.subdiv.triangle_children), which gives some
of its derived arrays in closed form from the parent's; the others are derived from its own arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SemisharpError
from ..indexing import offsets_from_sizes
from ..mesh.mesh import corner_neighbours


class TopologyError(SemisharpError):
    """A mesh the subdivider does not take; ``face`` is a face where it shows (for the message's line)."""

    def __init__(self, message: str, face: int):
        super().__init__(message)
        self.message, self.face = message, int(face)


class Refinement:
    """What one refinement step knows of its child level in closed form from the parent (OpenSubdiv's
    Vtr::Refinement): the child's face size and the makers of the derived arrays named in
    ``closed_forms`` (methods of the same name, called with the child level).

    ``Level`` takes each closed form once, the first time the array is asked for (``take``), and
    keeps it in its cache; after the last one is taken the record lets its parent go (a child level
    does not keep its parent's arrays alive longer than it needs them).
    """

    face_size = 0                        # the corners of every child face (0: not one size)
    closed_forms: tuple[str, ...] = ()   # the child's derived arrays this step makes in closed form

    def __init__(self, parent: "Level"):
        self.parent = parent
        self._pending = set(self.closed_forms)

    def has(self, name: str) -> bool:
        """Whether the closed form ``name`` is there still to be taken."""
        return name in self._pending

    def take(self, name: str, child: "Level", *args):
        """The closed form ``name`` of ``child`` (``getattr(self, name)(child, *args)``), once; None
        where this step has none or it was taken before."""
        if name not in self._pending:
            return None
        made = getattr(self, name)(child, *args)
        self._pending.discard(name)
        if not self._pending:
            self.parent = None
        return made


@dataclass
class Level:
    num_vertices: int
    face_offsets: np.ndarray      # (F+1,)
    face_indices: np.ndarray      # (C,) vertex of each corner
    edges: np.ndarray             # (E, 2) endpoints
    corner_edge: np.ndarray       # (C,) edge from corner vertex to the next corner's vertex
    edge_corners: np.ndarray      # (E, 2) corners starting the edge; -1 where none (boundary)
    edge_sharpness: np.ndarray    # (E,) float32
    vertex_sharpness: np.ndarray  # (V,) float32
    face_holes: np.ndarray        # (F,) bool
    refinement: Refinement | None = None    # the step that made this level (None: a control level)

    # ---- derived arrays, computed on demand and cached -------------------------------------
    # Every cached array depends on the topology alone, so levels that share a topology share it.
    def __post_init__(self):
        self._cache = {}
        if self.refinement is not None and self.refinement.face_size:
            self._cache["face_size"] = self.refinement.face_size

    def with_sharpness(self, edge_sharpness: np.ndarray, vertex_sharpness: np.ndarray,
                       face_holes: np.ndarray) -> "Level":
        """The same topology (arrays, refinement record and derived-array cache shared, not copied)
        with other sharpness."""
        other = Level(self.num_vertices, self.face_offsets, self.face_indices, self.edges, self.corner_edge,
                      self.edge_corners, edge_sharpness, vertex_sharpness, face_holes, self.refinement)
        other._cache = self._cache
        return other

    def _c(self, key, fn):
        """The derived value ``key`` of this topology, made by fn() when first asked for."""
        if key not in self._cache:
            self._cache[key] = fn()
        return self._cache[key]

    def made(self, name: str):
        """The derived array ``name`` where it was made already, else None (nothing is made)."""
        return self._cache.get(name)

    def _derived(self, name, fn):
        """As _c (key ``name``), but taken from the refinement's closed form ``name`` where it has one."""
        if name not in self._cache:
            made = self.refinement.take(name, self) if self.refinement is not None else None
            self._cache[name] = fn() if made is None else made
        return self._cache[name]

    @property
    def num_faces(self) -> int:
        return int(self.face_offsets.shape[0] - 1)

    @property
    def num_edges(self) -> int:
        return int(self.edges.shape[0])

    @property
    def num_corners(self) -> int:
        return int(self.face_indices.shape[0])

    @property
    def face_size(self) -> int:
        """The number of corners of every face where all faces have the same number (every level
        after a refinement step), else 0."""
        def f():
            s = self.face_sizes
            return int(s[0]) if s.size and (s == s[0]).all() else 0
        return self._c("face_size", f)

    def _made_uniform(self) -> int:
        # the face size of a level made with faces of one size (its Refinement says so: in the cache)
        return self._cache.get("face_size", 0)

    @property
    def face_sizes(self) -> np.ndarray:
        n = self._made_uniform()
        return self._c("face_sizes", lambda: np.full(self.num_faces, n, np.int64) if n else np.diff(self.face_offsets))

    @property
    def corner_face(self) -> np.ndarray:
        n = self._made_uniform()

        def f():
            if n == 3:           # corner // 3: numpy divides by a constant twice as fast as it repeats by 3
                c = np.arange(self.num_corners, dtype=np.int64)
                c //= 3
                return c
            if n:
                return np.repeat(np.arange(self.num_faces, dtype=np.int64), n)
            return np.repeat(np.arange(self.num_faces), self.face_sizes)
        return self._c("corner_face", f)

    def _neighbours(self):
        n = self._made_uniform()
        if not n:
            return corner_neighbours(self.face_offsets)
        corners = np.arange(self.num_corners, dtype=np.int64).reshape(-1, n)
        step = np.ones(n, np.int64)
        step[-1] = 1 - n
        return (corners + step).reshape(-1), (corners - np.roll(step, 1)).reshape(-1)

    @property
    def corner_next(self) -> np.ndarray:
        return self._c("corner_neighbours", self._neighbours)[0]

    @property
    def corner_prev(self) -> np.ndarray:
        return self._c("corner_neighbours", self._neighbours)[1]

    def next_corner(self, c: np.ndarray) -> np.ndarray:
        """``corner_next[c]`` (in closed form at a level of quads or triangles, without making corner_next)."""
        if self.face_size == 4:
            return _in_quad(c, 1)
        if self._triangles_in_closed_form():
            return _in_triangle(c, 1)
        return np.take(self.corner_next, c)

    def prev_corner(self, c: np.ndarray) -> np.ndarray:
        """``corner_prev[c]`` (in closed form at a level of quads or triangles, without making corner_prev)."""
        if self.face_size == 4:
            return _in_quad(c, 3)
        if self._triangles_in_closed_form():
            return _in_triangle(c, 2)
        return np.take(self.corner_prev, c)

    def _triangles_in_closed_form(self) -> bool:
        # at a level of triangles whose neighbour arrays are not made: a division per corner costs
        # less than making two arrays of all corners to look them up
        return self.face_size == 3 and "corner_neighbours" not in self._cache

    @property
    def edge_is_boundary(self) -> np.ndarray:
        return self._derived("edge_is_boundary", lambda: self.edge_corners[:, 1] < 0)

    @property
    def vertex_face_count(self) -> np.ndarray:
        return self._derived("vertex_face_count", lambda: np.bincount(self.face_indices, minlength=self.num_vertices))

    @property
    def vertex_edge_count(self) -> np.ndarray:
        return self._derived("vertex_edge_count", lambda: np.bincount(self.edges.ravel(), minlength=self.num_vertices))

    @property
    def vertex_boundary(self) -> np.ndarray:
        def f():
            b = np.zeros(self.num_vertices, bool)
            b[np.take(self.edges, np.flatnonzero(self.edge_is_boundary), axis=0).reshape(-1)] = True
            return b
        return self._c("vb", f)

    @property
    def corner_end(self) -> np.ndarray:
        """(C,) the edge end 2e + k of each corner's edge e = corner_edge[c] at the corner's vertex
        (edges[e, k] == face_indices[c]); the end of the previous corner's edge there is
        ``corner_end[prev(c)] ^ 1``."""
        def f():
            e = self.corner_edge
            return 2 * e + (np.take(self.edges[:, 1], e) == self.face_indices)
        return self._derived("corner_end", f)

    @property
    def corner_twin(self) -> np.ndarray:
        """(C,) the corner of the other face that starts the same edge (in the other direction), -1 on a boundary."""
        def f():
            ec = self.edge_corners
            e = self.corner_edge
            return np.where(ec[e, 0] == np.arange(self.num_corners), ec[e, 1], ec[e, 0])
        return self._c("twin", f)

    @property
    def ring(self):
        """Counter-clockwise corner rings around every vertex: (ring_offsets (V+1,), ring_corners (C,)).

        Around vertex v the corners c_0, c_1, ... are ordered so that face(c_i) lies between edge
        corner_edge[c_i] (edge i) and edge corner_edge[prev(c_i)] (edge i+1), and c_{i+1} is the corner
        of the face across edge i+1.  A boundary vertex's ring starts at the corner whose edge 0 is a
        boundary edge and ends at the corner whose edge i+1 is one.
        """
        return self._derived("ring", self._build_ring)

    @property
    def ring_position(self):
        """(C,) the ring position of every corner: ``ring[1][ring_position[c]] == c``."""
        def f():
            ring = self.ring[1]
            pos = np.empty(ring.shape[0], np.int64)
            pos[ring] = np.arange(ring.shape[0], dtype=np.int64)
            return pos
        return self._c("ring_position", f)

    @property
    def ring_fan(self):
        """The vertices seen from each ring position (``ring[1]`` order): (C,) the vertex after v in
        the position's face (the far end of its edge 0) and (C,) the vertex after that (opposite v in a
        quad, the far end of edge 1 in a triangle)."""
        def f():
            ring = self.ring[1]
            after = self.next_corner(ring)
            opposite = ring ^ 2 if self.face_size == 4 else self.next_corner(after)
            return np.take(self.face_indices, after), np.take(self.face_indices, opposite)
        return self._derived("ring_fan", f)

    @property
    def ring_neighbours(self) -> np.ndarray:
        """(C,) ``ring_fan[0]`` alone: the far end of each ring position's edge 0 (what a triangle
        level's tables read; its refinement gives it without the opposite vertices)."""
        return self._derived("ring_neighbours", lambda: self.ring_fan[0])

    def _build_ring(self):
        nv, nc = self.num_vertices, self.num_corners
        fv = self.face_indices
        # next corner counter-clockwise: across the incoming edge of c (the outgoing edge of prev(c))
        inc = self.corner_prev
        # prev(c) runs prev -> v; the face across traverses v -> prev, starting at its corner at v
        nxt = self.corner_twin[inc]
        # start corner per vertex: boundary -> corner whose outgoing edge is a boundary edge
        counts = np.bincount(fv, minlength=nv)
        offsets = offsets_from_sizes(counts)
        # the first corner of each vertex (by corner id) whose outgoing edge is a boundary edge, else
        # its first corner: the smallest ids, found by scatter-min (no sort of the corners)
        start = np.full(nv, nc, np.int64)
        np.minimum.at(start, fv, np.arange(nc, dtype=np.int64))
        at_b = np.flatnonzero(self.edge_is_boundary[self.corner_edge])
        if at_b.size:
            first_b = np.full(nv, nc, np.int64)
            np.minimum.at(first_b, np.take(fv, at_b), at_b)
            start = np.where(first_b < nc, first_b, start)
        has = counts > 0
        start[~has] = -1
        ring = np.full(nc, -1, np.int64)
        placed = np.zeros(nc, bool)
        verts = np.nonzero(has)[0]
        cur = start[verts]
        pos = offsets[verts].copy()
        while verts.size:
            ring[pos] = cur
            placed[cur] = True
            pos += 1
            cur = nxt[cur]
            keep = (cur >= 0) & (pos < offsets[verts + 1])
            keep &= ~placed[np.maximum(cur, 0)]
            verts, cur, pos = verts[keep], cur[keep], pos[keep]
        if not placed.all():
            corner = int(np.nonzero(~placed)[0][0])
            raise TopologyError(f"non-manifold vertex {int(fv[corner])} (its faces form several fans); "
                                "non-manifold meshes are not supported", self.corner_face[corner])
        return offsets, ring


def _in_quad(c: np.ndarray, step: int) -> np.ndarray:
    """The corner ``step`` places after corner c in its quad (corners 4q .. 4q+3), in place on one
    array: (c & ~3) | ((c + step) & 3)."""
    out = np.add(c, step, dtype=np.int64)
    out &= 3
    out |= np.bitwise_and(c, ~np.int64(3))
    return out


def _in_triangle(c: np.ndarray, step: int) -> np.ndarray:
    """The corner ``step`` (1 or 2) places after corner c in its triangle (corners 3t .. 3t+2)."""
    c = np.asarray(c, np.int64)
    at = c // 3                  # (c - 3 (c // 3): numpy divides by a constant much faster than it takes a remainder)
    at *= -3
    at += c
    out = c + step
    out -= 3 * (at >= 3 - step)
    return out


def build_level0(num_vertices: int, face_offsets: np.ndarray, face_indices: np.ndarray) -> Level:
    """Edges and corner/edge incidence of a control mesh; refuses non-manifold and non-orientable input
    (TopologyError naming a face where it shows)."""
    fo = np.asarray(face_offsets, np.int64)
    fv = np.asarray(face_indices, np.int64)
    nxt = corner_neighbours(fo)[0]
    a, b = fv, fv[nxt]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key = lo * np.int64(num_vertices) + hi
    uniq, inv, cnt = np.unique(key, return_inverse=True, return_counts=True)
    if (cnt > 2).any():
        e = int(np.nonzero(cnt > 2)[0][0])
        third = np.nonzero(inv == e)[0][2]
        raise TopologyError(f"non-manifold edge ({int(uniq[e] // num_vertices)}, {int(uniq[e] % num_vertices)}) "
                            f"has {int(cnt[e])} faces; non-manifold meshes are not supported",
                            np.searchsorted(fo, third, side="right") - 1)
    edges = np.stack([uniq // num_vertices, uniq % num_vertices], axis=1)
    ne = edges.shape[0]
    edge_corners = np.full((ne, 2), -1, np.int64)
    order = np.argsort(inv, kind="stable")
    inv_sorted = inv[order]
    firsts = np.concatenate([[True], inv_sorted[1:] != inv_sorted[:-1]])
    edge_corners[inv_sorted[firsts], 0] = order[firsts]
    edge_corners[inv_sorted[~firsts], 1] = order[~firsts]
    two = edge_corners[:, 1] >= 0
    same_dir = fv[edge_corners[two, 0]] == fv[edge_corners[two, 1]]
    if same_dir.any():
        e = int(np.nonzero(two)[0][np.nonzero(same_dir)[0][0]])
        raise TopologyError(f"faces on both sides of edge ({int(edges[e, 0])}, {int(edges[e, 1])}) are oriented "
                            "inconsistently (non-orientable or flipped faces are not supported)",
                            np.searchsorted(fo, edge_corners[e, 1], side="right") - 1)
    nf = fo.shape[0] - 1
    return Level(num_vertices, fo, fv, edges, inv.astype(np.int64), edge_corners,
                 np.zeros(ne, np.float32), np.zeros(num_vertices, np.float32), np.zeros(nf, bool))


def split_edges(edges: np.ndarray, first_edge_point: int, out: np.ndarray) -> None:
    """The two child halves of every parent edge e, (edges[e, 0], m_e) then (m_e, edges[e, 1]) with
    m_e = first_edge_point + e, written into ``out`` ((2E, 2) int64): both schemes split an edge so."""
    halves = out.reshape(len(edges), 4)
    halves[:, 0] = edges[:, 0]
    halves[:, 1] = np.arange(first_edge_point, first_edge_point + len(edges), dtype=np.int64)
    halves[:, 2] = halves[:, 1]
    halves[:, 3] = edges[:, 1]

