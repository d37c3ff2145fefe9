"""The numpy evaluator of a Plan: the reference every other evaluator is tested against.

Two forms: the function ``evaluate(plan, control_positions, averaging)`` and ``CpuEvaluator``, which
has the interface of the GPU evaluator (viewer.gpu.pipeline.GpuPipeline) so that callers can
switch backends without other changes:

    evaluator.set_plan(plan)                     take (another) plan
    evaluator.set_control_positions(P0)          (n0, 3) control positions
    evaluator.evaluate(averaging=None)           compute every array of the frame
    evaluator.read_frame() -> Frame              the arrays, float64
    evaluator.release()                          free what it holds (a with block does it too)
"""

from __future__ import annotations

import numpy as np

from ..mesh.mesh import corner_neighbours
from ..subdiv.tables import Table
from .limit_normals import limit_normals
from .plan import Faces, Frame, Plan


class CpuEvaluator:
    """``evaluate`` behind the evaluators' common interface (module docstring)."""

    def __init__(self, plan: Plan):
        self.plan = plan
        self._positions = None
        self._frame = None

    def __enter__(self) -> "CpuEvaluator":
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def set_plan(self, plan: Plan) -> None:
        if self._positions is not None and len(self._positions) != _control_count(plan):
            self._positions = None
        self.plan, self._frame = plan, None

    @property
    def has_positions(self) -> bool:
        return self._positions is not None

    def set_control_positions(self, control_positions: np.ndarray) -> None:
        p = np.asarray(control_positions, dtype=np.float64)
        if p.shape != (_control_count(self.plan), 3):
            raise ValueError(f"expected ({_control_count(self.plan)}, 3) control positions, got {p.shape}")
        self._positions = p.copy()

    def evaluate(self, averaging: str | None = None) -> None:
        if self._positions is None:
            raise RuntimeError("set_control_positions() before evaluate()")
        self._frame = evaluate(self.plan, self._positions, averaging)

    def read_frame(self) -> Frame:
        if self._frame is None:
            raise RuntimeError("evaluate() before read_frame()")
        return self._frame

    def release(self) -> None:
        self._positions = self._frame = None


def _control_count(plan: Plan) -> int:
    return plan.vertex_tables[0].num_inputs if plan.vertex_tables else plan.limit_position.num_inputs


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


def start_vectors(positions: np.ndarray, faces: Faces, weights: str = "uniform") -> np.ndarray:
    """(corners, 3) the vector each face corner adds to its vertex's normal slots where N_S starts
    (plan.slot_init sums them per slot; the choice is Options.normal_weights):

        uniform      n_f                      the face's unit normal
        angle        n_f * angle(v)           times the face's corner angle at the vertex, in radians
        area         A_f                      the face's area vector (Newell, twice the area times n_f)
        corner-area  (next - v) x (prev - v)  the corner's own cross product (the paper authors' tool)

    A degenerate face (zero area vector) adds nothing.  docs/subdivision-and-shading.md has the
    measurements behind the default (uniform)."""
    if weights == "corner-area":
        return corner_cross(positions, faces)
    area = face_area_vectors(positions, faces)
    face = np.repeat(np.arange(len(faces.offsets) - 1), np.diff(faces.offsets))
    if weights == "area":
        return area[face]
    unit = normalize(area)[face]
    if weights == "uniform":
        return unit
    if weights != "angle":
        raise ValueError(f"unknown normal weights {weights!r}")
    idx = faces.indices
    nxt, prv = corner_neighbours(faces.offsets)
    a = positions[idx[nxt]] - positions[idx]
    b = positions[idx[prv]] - positions[idx]
    angle = np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.sum(a * b, axis=1))
    return unit * angle[:, None]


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


def evaluate(plan: Plan, control_positions: np.ndarray, averaging: str | None = None) -> Frame:
    """The numpy reference evaluation of a plan for one set of control positions.

    ``averaging`` ("linear" / "spherical", default: the plan's) selects how normals are averaged;
    it needs no other tables.
    """
    spherical = (averaging or plan.averaging) == "spherical"
    levels = [np.asarray(control_positions, dtype=np.float64)]
    for t in plan.vertex_tables:
        levels.append(t.apply(levels[-1]))
    p_l = levels[-1]
    # N_S: slot normals at S (normalized), subdivided to L (normalized after every level where the
    # plan says so), limit, normalized
    start = start_vectors(levels[plan.shading_level], plan.shading_faces, plan.normal_weights)
    slots = normalize(plan.slot_init.apply(start))
    every_level = plan.renormalize == "level"
    for t in plan.normal_tables:
        if spherical:
            slots = spherical_apply(t, slots)
        else:
            slots = t.apply(slots)
            if every_level:
                slots = normalize(slots)
    if spherical:
        n_s = spherical_apply(plan.normal_limit, slots)
    else:
        n_s = normalize(plan.normal_limit.apply(slots))
    # N_L: from limit tangents, or corner normals where the tangent plane is not used (the rule:
    # viewer.shading.limit_normals.limit_normals)
    t1 = plan.tangent1.apply(p_l)
    t2 = plan.tangent2.apply(p_l)
    cc = plan.corner_normal.apply(corner_cross(p_l, plan.level_faces))
    n_l = limit_normals(t1, t2, cc)
    n_l = normalize(plan.regular_from_sectors.apply(n_l))
    # blend weights
    b = plan.control_blend_weights.astype(np.float64)
    for t in plan.blend_weight_tables:
        b = t.apply(b)
    b = plan.blend_weight_limit.apply(b)
    if plan.clamp_blend_weights:
        b = np.clip(b, 0.0, 1.0)
    return Frame(p_l, plan.limit_position.apply(p_l), n_l, n_s, b, levels)


def face_side(normals: np.ndarray, area: np.ndarray) -> np.ndarray:
    """(n, 3) each normal turned to the side of its face: one that points away from the face's area
    vector (dot(n, a) < 0) is reflected across the face's plane, n - 2 dot(n, a) / |a|^2 a (same
    length, the part along the face kept).  Where the limit surface folds (its oriented normal
    flips across a curve, as beside the creased hole of the paper authors' TripleTorus at level 3)
    a drawn face straddles the fold; and a subdivided normal may lag behind a sharp turn of a
    coarse start level.  Turning each corner's normal to its own face's side keeps such faces from
    being lit from behind.  shaders/draw_corner.glsl does the same per drawn corner."""
    d = np.sum(normals * area, axis=-1, keepdims=True)
    a2 = np.sum(area * area, axis=-1, keepdims=True)
    return np.where(d < 0, normals - (2.0 * d / np.where(a2 > 0, a2, 1.0)) * area, normals)


def drawn_face_areas(frame: Frame, plan: Plan, positions: str = "limit") -> np.ndarray:
    """(drawn corners, 3) the area vector (Newell) of each drawn face corner's face, at the limit
    positions or the level-L ones (Options.positions)."""
    x = frame.limit_positions if positions == "limit" else frame.positions
    face = np.repeat(np.arange(len(plan.faces.offsets) - 1), np.diff(plan.faces.offsets))
    return face_area_vectors(x, plan.faces)[face]


def corner_fields(frame: Frame, plan: Plan, p: float, positions: str = "limit") -> tuple:
    """(N_L, N_S, N_B) per drawn face corner, each (drawn corners, 3) unit: the corner's slot
    normals turned to its face's side (``face_side``; the face at ``positions``), and
    N_B = normalize((1 - b^p) N_L + b^p N_S) of those (a blend of two normals on the face's side
    stays on it)."""
    area = drawn_face_areas(frame, plan, positions)
    slot = plan.corner_slot
    n_l = face_side(frame.limit_normals[slot], area)
    n_s = face_side(frame.subdivided_normals[slot], area)
    # b is in [0, 1] by construction; clipped so that a rounding above 1 (a sum of weights that is
    # 1 + 2e-16) cannot turn (1 - b^p) negative, which would flip N_B where N_S vanishes
    bp = np.power(np.clip(frame.blend_weights[plan.faces.indices], 0.0, 1.0), p)[:, None]
    return n_l, n_s, normalize((1 - bp) * n_l + bp * n_s)


def blended_normals(frame: Frame, plan: Plan, p: float, positions: str = "limit") -> np.ndarray:
    """N_B per drawn face corner (corner_fields): normalize((1 - b^p) N_L + b^p N_S), the corner's
    N_L and N_S turned to its face's side."""
    return corner_fields(frame, plan, p, positions)[2]
