"""Catmull-Clark and Loop rules with (semi-)sharp creases as pure, vectorised functions.

They know no mesh: inputs are valences, sharpness values (float32) and rule codes; outputs are
weights.  The rules are those of the de-facto standard (RenderMan / OpenSubdiv "catmark"):

    smooth vertex     v' = (n-2)/n v + 1/n^2 sum(edge neighbours) + 1/n^2 sum(face points)
    crease vertex     v' = 3/4 v + 1/8 (a + b)            a, b: the two sharp-edge neighbours
    corner vertex     v' = v
    smooth edge       e' = (v0 + v1 + f0 + f1) / 4
    sharp edge        e' = (v0 + v1) / 2
    transitions       mask = w * parent_mask + (1 - w) * child_mask (DeRose et al. 1998)

Loop's smooth masks (triangles; the crease, corner and transition rules are the same):

    smooth vertex     v' = (1 - n beta) v + beta sum(edge neighbours),  n = number of faces,
                      beta = 1/16 for n = 6, else (5/8 - (3/8 + 1/4 cos(2 pi / n))^2) / n  (Loop 1987)
    smooth edge       e' = 3/8 (v0 + v1) + 1/8 (o0 + o1)  o0, o1: the opposite vertices

Sharpness is float32 and decays in float32, as in OpenSubdiv (so 0.1 is 0.100000001490116).
What a level's masks are made of these rules is viewer.subdiv.masks.
"""

from __future__ import annotations

import numpy as np

SMOOTH, DART, CREASE, CORNER = 0, 1, 2, 3
RULE_NAMES = ("smooth", "dart", "crease", "corner")

F32 = np.float32
INFINITE = F32(10.0)
SMOOTH_TRI_EDGE_WEIGHT = float(np.float32(0.47))  # OpenSubdiv's constant is a float literal


def is_infinite(s: np.ndarray) -> np.ndarray:
    return s >= INFINITE


def is_semisharp(s: np.ndarray) -> np.ndarray:
    return (s > 0) & (s < INFINITE)


def decay(s: np.ndarray) -> np.ndarray:
    """Uniform decay: s - 1 clamped at 0; infinite stays infinite.  float32 in, float32 out."""
    s = np.asarray(s, dtype=F32)
    out = np.where(s > F32(1.0), s - F32(1.0), F32(0.0)).astype(F32)
    return np.where(is_infinite(s), INFINITE, out).astype(F32)


def chaikin_decay(s: np.ndarray, other_semisharp_sum: np.ndarray, other_semisharp_count: np.ndarray) -> np.ndarray:
    """Chaikin decay of one edge end: s' = 0.75 s + 0.25 avg(other semi-sharp edges at the vertex) - 1.

    Where no other incident edge is semi-sharp this is the uniform decay; smooth and infinite
    edges keep their state.
    """
    s = np.asarray(s, dtype=F32)
    cnt = np.asarray(other_semisharp_count)
    avg = (np.asarray(other_semisharp_sum, dtype=F32) / np.maximum(cnt, 1).astype(F32)).astype(F32)
    blended = (F32(0.75) * s + F32(0.25) * avg).astype(F32)
    mixed = np.where(cnt > 0, blended, s).astype(F32)
    out = decay(mixed)
    out = np.where(s <= 0, F32(0.0), out)
    return np.where(is_infinite(s), INFINITE, out).astype(F32)


def vertex_rule(vertex_sharpness: np.ndarray, sharp_edge_count: np.ndarray) -> np.ndarray:
    """Rule from the vertex sharpness and the number of incident edges with s > 0."""
    c = np.asarray(sharp_edge_count)
    rule = np.minimum(c, 3).astype(np.int8)      # 0 smooth, 1 dart, 2 crease, 3+ corner
    return np.where(np.asarray(vertex_sharpness) > 0, np.int8(CORNER), rule).astype(np.int8)


def fractional_weight(trans_sum: np.ndarray, trans_count: np.ndarray) -> np.ndarray:
    """Weight of the parent mask in a rule transition: mean sharpness of the features that
    become smooth in this step, clamped to 1 (computed in float32 like OpenSubdiv)."""
    cnt = np.asarray(trans_count)
    w = (np.asarray(trans_sum, dtype=F32) / np.maximum(cnt, 1).astype(F32)).astype(F32)
    return np.where(cnt > 0, np.minimum(w, F32(1.0)), F32(0.0)).astype(np.float64)


def smooth_edge_weights(face0_is_tri: np.ndarray, face1_is_tri: np.ndarray, smooth_triangles: bool):
    """(vertex weight, weight per face point) of the smooth edge rule; the "smooth triangles"
    option uses 0.47 per adjacent triangle: fw = (f0 + f1) / 2, vw = (1 - 2 fw) / 2."""
    n = np.shape(face0_is_tri)
    if not smooth_triangles:
        return np.full(n, 0.25), np.full(n, 0.25)
    f0 = np.where(face0_is_tri, SMOOTH_TRI_EDGE_WEIGHT, 0.25)
    f1 = np.where(face1_is_tri, SMOOTH_TRI_EDGE_WEIGHT, 0.25)
    fw = 0.5 * (f0 + f1)
    return 0.5 * (1.0 - 2.0 * fw), fw


def smooth_vertex_weights(valence: np.ndarray):
    """(self, per edge neighbour, per face point) of the smooth vertex rule."""
    n = np.maximum(np.asarray(valence, dtype=np.float64), 1.0)
    return (n - 2.0) / n, 1.0 / (n * n), 1.0 / (n * n)


LOOP_SMOOTH_EDGE_VERTEX = 0.375     # Loop's smooth edge: each end
LOOP_SMOOTH_EDGE_OPPOSITE = 0.125   # Loop's smooth edge: each opposite vertex


def loop_smooth_vertex_weights(num_faces) -> tuple[np.ndarray, np.ndarray]:
    """(self, per edge neighbour) of Loop's smooth vertex mask for n faces (float64, as OpenSubdiv)."""
    n = np.maximum(np.asarray(num_faces, dtype=np.float64), 1.0)
    beta = 0.25 * np.cos(2.0 * np.pi / n) + 0.375
    ew = np.where(n == 6, 0.0625, (0.625 - beta * beta) / n)
    return np.where(n == 6, 0.625, 1.0 - ew * n), ew


# ---------------------------------------------------------------------------------------------
# Limit masks (at a level where every face is a quad).  Face weights apply to the vertex of the
# quad opposite the centre vertex.  Ring order: edge i, then face i, then edge i+1, counter-
# clockwise seen from outside, so tangent1 x tangent2 points outward.

def smooth_limit_weights(valence: np.ndarray):
    """(self, per edge neighbour, per opposite face vertex): n^2, 4, 1 over n(n+5)."""
    n = np.asarray(valence, dtype=np.float64)
    fw = 1.0 / (n * (n + 5.0))
    ew = 4.0 * fw
    return 1.0 - n * (ew + fw), ew, fw


def smooth_tangent_weights(valence: int):
    """Edge and face weights (each (n,)) of the first limit tangent of a smooth vertex of valence n;
    the second tangent is the same rotated by one position."""
    n = int(valence)
    i = np.arange(n)
    if n == 4:
        return np.array([4.0, 0.0, -4.0, 0.0]), np.array([1.0, -1.0, -1.0, 1.0])
    theta = 2.0 * np.pi / n
    lam = 5.0 / 16.0 + (np.cos(theta) + np.cos(theta / 2) * np.sqrt(2.0 * (9.0 + np.cos(theta)))) / 16.0
    ew = 4.0 * np.cos(i * theta)
    fw = (np.cos(i * theta) + np.cos((i + 1) * theta)) / (4.0 * lam - 1.0)
    return ew, fw


def crease_cross_tangent_weights(num_faces: int):
    """Cross-crease tangent over a span of k faces between the two crease edges (edges 0..k, faces
    0..k-1): returns (self, edge weights (k+1,), face weights (k,)), oriented into the span
    (Biermann et al. 2000 for k > 2; the cubic B-spline cross tangent for k = 2)."""
    k = int(num_faces)
    if k == 1:
        return -6.0, np.array([3.0, 3.0]), np.array([0.0])
    if k == 2:
        return -4.0 / 6.0, np.array([-1.0, 4.0, -1.0]) / 6.0, np.array([1.0, 1.0]) / 6.0
    theta = np.pi / k
    c, s = np.cos(theta), np.sin(theta)
    denom = 1.0 / (k * (3.0 + c))
    r = (c + 1.0) / s
    ew = np.zeros(k + 1)
    ew[0] = ew[k] = -r * (1.0 + 2.0 * c) * denom
    i = np.arange(1, k)
    ew[1:k] = 4.0 * np.sin(i * theta) * denom
    j = np.arange(k)
    fw = (np.sin(j * theta) + np.sin((j + 1) * theta)) * denom
    return 4.0 * r * (c - 1.0) * denom, ew, fw
