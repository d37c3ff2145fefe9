"""The evaluation plan: everything the per-frame evaluation needs, built once per topology + sharpness + options.

Data flows:  control positions P0 --(vertex tables)--> P_L --(limit tables)--> limit positions,
tangents --> N_L;  level-S positions --(face normals, slot init)--> slot normals at S --(normal
tables)--> slots at L --(normal limit)--> N_S;  control blend weights at W --(weight tables,
weight limit)--> b.  Only positions change per frame; everything in the plan is position-free.

Slots: at every level the first ``num_vertices`` slots are the vertices' regular slots (slot i is
vertex i's); sector slots of sharp vertices follow.  A mesh without interior sharp edges has one slot
per vertex.

The numpy ``evaluate`` below is the reference; the GPU pipeline (viewer/gpu) computes the same arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..mesh.mesh import corner_neighbours
from ..subdiv.tables import Table


@dataclass(frozen=True)
class Faces:
    """A level's faces as CSR: offsets (F+1,), indices (sum,) vertex ids."""

    offsets: np.ndarray
    indices: np.ndarray


@dataclass(frozen=True)
class Plan:
    level: int                      # L, the displayed level
    shading_level: int              # S
    weights_level: int              # W
    vertex_tables: list             # [Table] level l -> l+1, l = 0..L-1 (rows: level l+1 vertices)
    shading_faces: Faces            # level-S faces (hole faces included) for the initial slot normals
    slot_init: Table                # rows: level-S slots; inputs: level-S faces; weights 1 (sum of area vectors)
    normal_tables: list             # [Table] level l -> l+1 over slots, l = S..L-1
    normal_limit: Table             # level-L slots -> their limit (then normalize) = N_S
    limit_position: Table           # level-L vertices -> limit positions
    tangent1: Table                 # rows: level-L slots; inputs: level-L vertices
    tangent2: Table                 # rows: level-L slots; inputs: level-L vertices
    corner_normal: Table            # rows: level-L slots; inputs: level-L face corners (see corner_cross)
    regular_from_sectors: Table     # rows: level-L slots; identity except the regular slots of sharp vertices
    control_weights: np.ndarray     # (num level-W vertices,) blend weights at level W
    weight_tables: list             # [Table] level l -> l+1, l = W..L-1
    weight_limit: Table             # level-L vertices -> limit weight
    clamp_weights: bool             # inverse-limit: clamp b to [0, 1] after the limit
    faces: Faces                    # level-L faces to draw (holes excluded); all quads for L >= 1
    corner_slot: np.ndarray         # (len(faces.indices),) the normal slot each drawn face corner uses
    level_faces: Faces              # level-L faces incl. holes (for corner_cross)
    num_slots: int                  # level-L slots
    averaging: str = "linear"
    sectors: np.ndarray = field(default=None)   # (level-L vertices,) number of sectors of sharp vertices, else 0
    rules: np.ndarray = field(default=None)     # (level-L vertices,) limit rule 0 smooth 1 dart 2 crease 3 corner


@dataclass
class Frame:
    positions: np.ndarray           # (nL, 3) level-L positions
    limit_positions: np.ndarray     # (nL, 3)
    limit_normals: np.ndarray       # (slots, 3) N_L, unit
    subdivided_normals: np.ndarray  # (slots, 3) N_S, unit
    blend_weights: np.ndarray       # (nL,) b (limit), clamped where the method says so
    level_positions: list           # [P_0 .. P_L]


def face_area_vectors(positions: np.ndarray, faces: Faces) -> np.ndarray:
    """(F, 3) twice-area-weighted face normals (Newell): sum_k v_k x v_{k+1}."""
    idx = faces.indices
    nxt = corner_neighbours(faces.offsets)[0]
    cr = np.cross(positions[idx], positions[idx[nxt]])
    return np.add.reduceat(cr, faces.offsets[:-1], axis=0)   # corners are grouped by face, none empty


def corner_cross(positions: np.ndarray, faces: Faces) -> np.ndarray:
    """(corners, 3) per face corner at v: (next - v) x (prev - v), the face-corner normal."""
    idx = faces.indices
    nxt, prv = corner_neighbours(faces.offsets)
    v = positions[idx]
    return np.cross(positions[idx[nxt]] - v, positions[idx[prv]] - v)


def normalize(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def spherical_apply(table: Table, normals: np.ndarray, iterations: int = 8) -> np.ndarray:
    """Weighted spherical average of unit vectors per row (AB08): iterate q <- normalize(sum w_k log_q(n_k)) ...

    Implemented as the fixed-point iteration of Buss & Fillmore: start from the normalized linear
    average, map the inputs to the tangent plane at q (log map), average, map back (exp map).
    """
    n_in = normalize(normals)
    q = normalize(table.apply(n_in))
    rows = table.row_ids
    for _ in range(iterations):
        p = n_in[table.indices]
        qq = q[rows]
        c = np.clip(np.sum(p * qq, axis=1), -1.0, 1.0)
        theta = np.arccos(c)
        perp = p - c[:, None] * qq
        s = np.linalg.norm(perp, axis=1)
        scale = np.where(s > 1e-12, theta / np.where(s > 1e-12, s, 1.0), 1.0)
        logv = perp * scale[:, None] * table.weights[:, None]
        u = np.zeros_like(q)
        np.add.at(u, rows, logv)
        ul = np.linalg.norm(u, axis=1)
        q = normalize(np.cos(ul)[:, None] * q + np.where(ul > 1e-15, np.sin(ul) / np.where(ul > 1e-15, ul, 1), 1.0)[:, None] * u)
    return q


def evaluate(plan: Plan, control_positions: np.ndarray) -> Frame:
    """The numpy reference evaluation of a plan for one set of control positions."""
    levels = [np.asarray(control_positions, dtype=np.float64)]
    for t in plan.vertex_tables:
        levels.append(t.apply(levels[-1]))
    p_l = levels[-1]
    # N_S: slot normals at S, subdivided to L, limit, normalized
    area = face_area_vectors(levels[plan.shading_level], plan.shading_faces)
    slots = normalize(plan.slot_init.apply(area))
    for t in plan.normal_tables:
        slots = spherical_apply(t, slots) if plan.averaging == "spherical" else t.apply(slots)
    if plan.averaging == "spherical":
        n_s = spherical_apply(plan.normal_limit, slots)
    else:
        n_s = normalize(plan.normal_limit.apply(slots))
    # N_L: from limit tangents, or corner normals where the tangent plane is not used (the rule:
    # viewer.subdiv.limit.limit_normals)
    from ..subdiv.limit import limit_normals
    t1 = plan.tangent1.apply(p_l)
    t2 = plan.tangent2.apply(p_l)
    cc = plan.corner_normal.apply(corner_cross(p_l, plan.level_faces))
    n_l = limit_normals(t1, t2, cc)
    n_l = normalize(plan.regular_from_sectors.apply(n_l))
    # blend weights
    b = plan.control_weights.astype(np.float64)
    for t in plan.weight_tables:
        b = t.apply(b)
    b = plan.weight_limit.apply(b)
    if plan.clamp_weights:
        b = np.clip(b, 0.0, 1.0)
    return Frame(p_l, plan.limit_position.apply(p_l), n_l, n_s, b, levels)


def blended_normals(frame: Frame, plan: Plan, p: float) -> np.ndarray:
    """N_B per drawn face corner: normalize((1 - b^p) N_L + b^p N_S)."""
    slot = plan.corner_slot
    vert = plan.faces.indices
    bp = np.power(np.clip(frame.blend_weights[vert], 0.0, None), p)[:, None]
    return normalize((1 - bp) * frame.limit_normals[slot] + bp * frame.subdivided_normals[slot])
