"""Control blend weights at level W (SPEC §5) and the tables that take them to the limit.

EV (at level W): an interior vertex of valence != 4, or a boundary vertex with != 2 faces other than
a corner (a boundary vertex with one face).  For Loop (``scheme="loop"``) the regular valences are
Loop's: an interior vertex of valence (edges) != 6, or a boundary vertex of valence != 4 (3 faces)
other than a corner (a boundary vertex with one face), as for Catmull-Clark.  The methods are the
records of viewer.weight_methods (what each needs); their seeds are the rules of ``SEED_RULES``:

    one-ring       1 at EVs and at every vertex of their incident faces (BBK18)
    ev             1 at EVs (AB08); ev-bilinear seeds so too, subdivided with bilinear rules, no
                   limit step (AB08)
    inverse-limit  1 / (the EV's own weight in its limit stencil) at the seeds of ev; b is clamped
                   to [0, 1] after the limit (BBK18)
    all / none     b = 1 / b = 0 everywhere; the variant does not change them

Sharp vertices (two or more sectors at level W; with darts "sharp" also darts, i.e. vertices with one
interior edge of s > 0):  variant B makes them no seeds (a sharp EV neither gets 1 nor, under
one-ring, spreads 1 to the vertices of its incident faces) and sets them to 0 after everything else,
as the paper authors' tool does.  So under B a vertex that lies only in the one-ring of sharp EVs
starts at 0.  Variant A treats them like any vertex: an extraordinary sharp vertex is an EV (with its
one-ring, for one-ring, so that its limit weight is 1), a regular one gets 0 unless it lies in an
EV's one-ring, as any regular vertex does.
"""

from __future__ import annotations

import numpy as np

from ..subdiv.sectors import Sectors
from ..subdiv.tables import Table, from_triplets
from ..subdiv.topology import Level
from ..weight_methods import weight_method


def extraordinary(lvl: Level, scheme: str = "catmark") -> np.ndarray:
    """(V,) the extraordinary vertices (EVs) of a level for ``scheme`` (module docstring)."""
    nf = lvl.vertex_face_count
    boundary = lvl.vertex_boundary
    if scheme == "loop":
        ne = lvl.vertex_edge_count
        return np.where(boundary, (ne != 4) & (nf != 1), (ne != 6) & (nf > 0))
    return np.where(boundary, (nf != 2) & (nf != 1), (nf != 4) & (nf > 0))


def darts(lvl: Level) -> np.ndarray:
    """(V,) interior vertices with exactly one incident interior edge of s > 0."""
    s = lvl.edge_sharpness
    sharp_int = (s > 0) & ~lvl.edge_is_boundary
    cnt = np.bincount(np.take(lvl.edges, np.flatnonzero(sharp_int), axis=0).reshape(-1), minlength=lvl.num_vertices)
    return (cnt == 1) & ~lvl.vertex_boundary


def ev_seeds(lvl: Level, ev: np.ndarray) -> np.ndarray:
    """(V,) float64: 1 at the seeding EVs ``ev``, 0 elsewhere (AB08)."""
    return ev.astype(float)


def one_ring_seeds(lvl: Level, ev: np.ndarray) -> np.ndarray:
    """(V,) float64: 1 at the seeding EVs ``ev`` and at every vertex of their faces (BBK18)."""
    V = lvl.num_vertices
    ev_face = np.bincount(lvl.corner_face, weights=ev[lvl.face_indices], minlength=lvl.num_faces) > 0
    b = (np.bincount(lvl.face_indices, weights=ev_face[lvl.corner_face], minlength=V) > 0).astype(float)
    b[ev] = 1.0
    return b


#: The seed rules by viewer.weight_methods.WeightMethod.seeds: (level, seeding EVs) -> (V,) b.
SEED_RULES = {"ev": ev_seeds, "one-ring": one_ring_seeds}


def control_blend_weights(lvl: Level, sec: Sectors, method: str, variant: str, dart_mode: str,
                    own_limit_weight: np.ndarray | None = None, scheme: str = "catmark") -> np.ndarray:
    """(V,) float64 control blend weights at level W (EVs for ``scheme``) of the method named
    ``method``; ``own_limit_weight`` (V,): each vertex's own weight in its limit stencil, for a
    method that needs it (``WeightMethod.own_limit_weight``)."""
    m = weight_method(method)
    V = lvl.num_vertices
    if m.constant is not None:
        return np.full(V, m.constant)
    ev = extraordinary(lvl, scheme)
    sharp = sec.sharp.copy()
    if dart_mode == "sharp":
        sharp |= darts(lvl)
    if variant == "B":
        ev &= ~sharp               # sharp vertices are no seeds
    b = SEED_RULES[m.seeds](lvl, ev)
    if m.own_limit_weight:         # 1 over its own limit-stencil weight where b starts at 1
        start = b > 0
        b[start] = b[start] / np.asarray(own_limit_weight, np.float64)[start]
    if variant == "B":
        b[sharp] = 0.0
    return b


def bilinear_table(parent: Level) -> Table:
    """Bilinear refinement: vertex points = v, edge points = midpoints, face points = centroids."""
    V, F, E = parent.num_vertices, parent.num_faces, parent.num_edges
    sizes = parent.face_sizes
    cf = parent.corner_face
    rows = np.concatenate([np.arange(V), V + cf, V + F + np.repeat(np.arange(E), 2)])
    cols = np.concatenate([np.arange(V), parent.face_indices, parent.edges.ravel()])
    w = np.concatenate([np.ones(V), 1.0 / sizes[cf], np.full(2 * E, 0.5)])
    return from_triplets(rows, cols, w, V + F + E, V)
