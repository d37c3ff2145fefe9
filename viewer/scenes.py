"""The commands' work on a USD scene (viewer.mesh.scene.Scene): one plan per prototype, every drawn
mesh refined, baked or drawn, framed together.

* ``scene_plans(scene, options)``: prototype key -> (plan, options resolved for that mesh): the
  instances of one prototype have one topology, so one plan (built once) serves them all;
* ``refine_scene``: every mesh refined (``viewer.api.refine_with`` its prototype's plan);
* ``bake_scene``: those as BakedMeshes at their prim paths with their transforms, in the stage's
  up axis and unit (the writers of viewer.bake write one stage, or one OBJ with an ``o`` group per
  mesh);
* ``render_scene``: every mesh into one picture, one camera framing all of them, the stage's up
  axis unless ``--up`` says otherwise.
"""

from __future__ import annotations

import numpy as np

from .mesh.scene import Scene
from .options import Options

USD_FALLBACK_METERS_PER_UNIT = 0.01


def scene_plans(scene: Scene, options: Options) -> dict:
    """prototype key -> (plan, options resolved for the prototype's mesh)."""
    from .shading.build import build_plan
    out = {}
    for key, members in scene.prototypes().items():
        resolved = options.resolve_for(members[0].mesh)
        out[key] = (build_plan(members[0].mesh, resolved), resolved)
    return out


def refine_scene(scene: Scene, options: Options, normals: str | None = None, backend: str = "cpu") -> list:
    """[(SceneMesh, viewer.api.Refined)] in scene order."""
    from .api import refine_with
    plans = scene_plans(scene, options)
    out = []
    for m in scene.meshes:
        plan, resolved = plans[m.prototype]
        out.append((m, refine_with(plan, m.mesh, resolved, normals=normals, backend=backend)))
    return out


def bake_scene(scene: Scene, refined: list, positions: str, info: dict) -> list:
    """The BakedMeshes of ``refine_scene``'s results, at their prim paths with their transforms."""
    from dataclasses import replace
    from .bake import bake
    mpu = scene.meters_per_unit if scene.meters_per_unit is not None else USD_FALLBACK_METERS_PER_UNIT
    out = []
    for m, result in refined:
        baked = bake(result, scene.up_axis, mpu, positions, m.path.rsplit("/", 1)[-1], dict(info, prim=m.path))
        out.append(replace(baked, prim_path=m.path, matrix=np.asarray(m.matrix, np.float64)))
    return out


def render_scene(scene: Scene, options: Options, size=(640, 480), view=(30.0, 20.0), cage: bool = False,
                 plans=None) -> np.ndarray:
    """Every mesh of the scene in one (h, w, 3) picture, framed together (``cage``: each mesh's
    control cage over it)."""
    from .gpu.headless import render_scene_image
    from .subdiv.cage import control_cage
    plans = plans if plans is not None else scene_plans(scene, options)
    groups = [(plans[key][0], plans[key][1], [m.mesh.positions for m in members],
               tuple(control_cage(members[0].mesh)) if cage else None)
              for key, members in scene.prototypes().items()]
    up = options.up if options.up is not None else scene.up_axis
    return render_scene_image(groups, up=up, size=size, view=view)
