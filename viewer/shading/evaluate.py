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
    # N_S: slot normals at S, subdivided to L, limit, normalized
    area = face_area_vectors(levels[plan.shading_level], plan.shading_faces)
    slots = normalize(plan.slot_init.apply(area))
    for t in plan.normal_tables:
        slots = spherical_apply(t, slots) if spherical else t.apply(slots)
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


def blended_normals(frame: Frame, plan: Plan, p: float) -> np.ndarray:
    """N_B per drawn face corner: normalize((1 - b^p) N_L + b^p N_S)."""
    slot = plan.corner_slot
    vert = plan.faces.indices
    bp = np.power(np.clip(frame.blend_weights[vert], 0.0, None), p)[:, None]
    return normalize((1 - bp) * frame.limit_normals[slot] + bp * frame.subdivided_normals[slot])
