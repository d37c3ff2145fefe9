"""One call per command-line job: refine a mesh and evaluate everything the output files need (on
numpy, or with the GPU pipeline); render a mesh to a PNG file."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mesh.mesh import Mesh
from .options import Options


@dataclass
class Refined:
    positions: np.ndarray        # (n, 3) level-N positions
    limit_positions: np.ndarray  # (n, 3)
    limit_normals: np.ndarray    # (n, 3) unit limit normal of each vertex's regular slot
    vertex_sectors: np.ndarray   # (n,) number of sectors of sharp vertices, 0 elsewhere
    rules: np.ndarray            # (n,) limit rule: 0 smooth, 1 dart, 2 crease, 3 corner
    face_offsets: np.ndarray     # level-N faces without hole faces
    face_indices: np.ndarray
    corner_normals: np.ndarray | None  # (len(face_indices), 3) for the requested normal field
    blend_weights: np.ndarray | None = None  # (n,) the limit blend weight b of each vertex, in [0, 1]


def corner_normals(frame, plan, field: str, p: float, positions: str = "limit") -> np.ndarray:
    """(drawn corners, 3) the normal field ``field`` (limit, subdivided, blended) per drawn face
    corner, each turned to its face's side at ``positions`` (viewer.shading.evaluate.corner_fields)."""
    from .shading.evaluate import corner_fields
    n_l, n_s, n_b = corner_fields(frame, plan, p, positions)
    return {"limit": n_l, "subdivided": n_s, "blended": n_b}[field]


def make_evaluator(plan, backend: str = "cpu"):
    """An evaluator of ``plan``: numpy ("cpu") or the GPU pipeline on the shared headless context
    ("gpu"); both have the interface of viewer.shading.evaluate.CpuEvaluator."""
    if backend == "gpu":
        from .gpu.context import shared_headless_context
        from .gpu.pipeline import GpuPipeline
        return GpuPipeline(shared_headless_context(), plan)
    if backend != "cpu":
        raise ValueError(f"unknown backend {backend!r}")
    from .shading.evaluate import CpuEvaluator
    return CpuEvaluator(plan)


def refine(mesh: Mesh, options: Options, normals: str | None = None, backend: str = "cpu") -> Refined:
    """Refine to options.level and evaluate positions, limits and (optionally) per-corner normals.

    backend "gpu" evaluates the same plan with the GPU pipeline and reads the buffers back.
    """
    from .shading.build import build_plan
    return refine_with(build_plan(mesh, options), mesh, options, normals, backend)


def refine_with(plan, mesh: Mesh, options: Options, normals: str | None = None, backend: str = "cpu") -> Refined:
    """``refine`` with the mesh's plan built already (the instances of one prototype share one)."""
    with make_evaluator(plan, backend) as evaluator:
        evaluator.set_control_positions(mesh.positions)
        evaluator.evaluate(options.averaging)
        frame = evaluator.read_frame()
    n = frame.positions.shape[0]
    cn = corner_normals(frame, plan, normals, options.p, options.positions) if normals else None
    b = np.clip(np.asarray(frame.blend_weights, np.float64)[:n], 0.0, 1.0)   # as the blend uses it
    return Refined(frame.positions, frame.limit_positions, frame.limit_normals[:n], plan.vertex_sectors, plan.rules,
                   plan.faces.offsets, plan.faces.indices, cn, b)


def render_to_png(mesh: Mesh, options: Options, out, size=(640, 480), view=(30.0, 20.0), cage=False,
                  plan=None) -> np.ndarray:
    """Build the plan of ``mesh`` with ``options`` (unless given), render it headlessly and write
    ``out`` (PNG) atomically.  ``cage``: False, True (the mesh's own cage and crease sharpness) or
    (edges, sharpness).  Returns the (h, w, 3) image.
    """
    from .gpu.headless import render_image
    from .gpu.png import write_png
    from .shading.build import build_plan
    from .subdiv.cage import control_cage

    plan = plan if plan is not None else build_plan(mesh, options)
    cage_data = tuple(control_cage(mesh)) if cage is True else (cage or None)
    options = options.with_(up=options.resolve_for(mesh).up)      # the option, else the mesh's up axis
    image = render_image(mesh.positions, plan, options, size=size, view=view, cage=cage_data)
    write_png(out, image)
    return image
