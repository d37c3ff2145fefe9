"""All levels of a uniform refinement and their vertex tables, built once per topology + sharpness."""

from __future__ import annotations

import os
from dataclasses import dataclass

from ..errors import SemisharpError
from ..mesh.mesh import Mesh
from .refine import RefineOptions, control_level, subdivide
from .topology import Level

# bytes per level-N vertex for topology and tables, measured loosely (and rounded up)
BYTES_PER_VERTEX = 1500
DEFAULT_BUDGET = 6 * 2**30


def level_counts(mesh_counts: tuple[int, int, int, int], level: int) -> tuple[int, int, int]:
    """(V, F, E) after `level` steps from (V0, F0, E0, C0) control counts, in closed form:
    V' = V + F + E,  F' = C,  E' = 2E + C,  C' = 4C."""
    v, f, e, c = mesh_counts
    for _ in range(level):
        v, f, e, c = v + f + e, c, 2 * e + c, 4 * c
    return v, f, e


def memory_estimate(lvl0: Level, level: int) -> int:
    v, _, _ = level_counts((lvl0.num_vertices, lvl0.num_faces, lvl0.num_edges, lvl0.num_corners), level)
    return int(v * BYTES_PER_VERTEX)


def memory_budget() -> int:
    try:
        return int(float(os.environ.get("SEMISHARP_MEMORY_BUDGET", DEFAULT_BUDGET)))
    except ValueError:
        return DEFAULT_BUDGET


@dataclass
class Hierarchy:
    options: RefineOptions
    levels: list            # [Level] 0..L
    vertex_tables: list     # [Table] level l -> l+1

    @property
    def final(self) -> Level:
        return self.levels[-1]


def build_hierarchy(mesh: Mesh, opts: RefineOptions, level: int) -> Hierarchy:
    lvl = control_level(mesh, opts)
    need = memory_estimate(lvl, level)
    if need > memory_budget():
        v, f, _ = level_counts((lvl.num_vertices, lvl.num_faces, lvl.num_edges, lvl.num_corners), level)
        raise SemisharpError(
            f"level {level} would need about {need / 2**30:.1f} GiB ({v} vertices, {f} faces), more than the "
            f"budget of {memory_budget() / 2**30:.1f} GiB (SEMISHARP_MEMORY_BUDGET); choose a lower level", mesh.source)
    levels, tables = [lvl], []
    for _ in range(level):
        lvl, t = subdivide(lvl, opts)
        levels.append(lvl)
        tables.append(t)
    return Hierarchy(opts, levels, tables)
