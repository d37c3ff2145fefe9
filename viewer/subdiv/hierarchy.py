"""All levels of a uniform refinement and their vertex tables, built once per topology + sharpness."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import SemisharpError
from ..mesh.mesh import Mesh
from . import loop, quad_children, triangle_children
from .limit import build_limit
from .loop_limit import build_loop_limit
from .quad_children import level_counts      # (Catmull-Clark's, read from here)
from .refine import RefineOptions, control_level, control_topology, subdivide
from .topology import Level

# bytes per level-N vertex for topology and tables, measured loosely (and rounded up)
BYTES_PER_VERTEX = 1500
DEFAULT_BUDGET = 6 * 2**30


@dataclass(frozen=True)
class SchemeSteps:
    """What differs between the subdivision schemes, as functions of the same signatures:
    control_topology(mesh), control_level(mesh, opts, topology), child_topology(level),
    subdivide(level, opts, topology) -> (child, table), level_counts((V, F, E, C), level),
    child_corner_parent_face(parent, child) -> (child corners,) parent face of each child corner,
    build_limit(level, sectors) -> LimitTables."""
    name: str
    control_topology: Callable
    control_level: Callable
    child_topology: Callable
    subdivide: Callable
    level_counts: Callable
    child_corner_parent_face: Callable
    build_limit: Callable


# the entry points (refine, loop) and the child topology of each scheme (quad_children, triangle_children)
SCHEMES = {
    "catmark": SchemeSteps("catmark", control_topology, control_level, quad_children.child_topology, subdivide,
                           level_counts, quad_children.child_corner_parent_face, build_limit),
    "loop": SchemeSteps("loop", loop.loop_control_topology, loop.loop_control_level, triangle_children.child_topology,
                        loop.loop_subdivide, triangle_children.level_counts,
                        triangle_children.child_corner_parent_face, build_loop_limit),
}


def scheme_steps(scheme: str) -> SchemeSteps:
    """The steps of the scheme ``scheme`` (catmark or loop)."""
    try:
        return SCHEMES[scheme]
    except KeyError:
        raise ValueError(f"unknown subdivision scheme {scheme!r}") from None


def memory_estimate(lvl0: Level, level: int, scheme: str = "catmark") -> int:
    counts = scheme_steps(scheme).level_counts
    v, _, _ = counts((lvl0.num_vertices, lvl0.num_faces, lvl0.num_edges, lvl0.num_corners), level)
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


class TopologyCache:
    """The sharpness-free topology of every level of one control mesh and scheme, made on demand
    and kept.

    Topology depends on the faces (and the scheme) alone; a sharpness edit or other refinement
    options reuse it (with its derived arrays: rings, corner faces, ...), so only sharpness and
    tables are rebuilt.
    """

    def __init__(self, mesh: Mesh, scheme: str = "catmark"):
        self.scheme = scheme
        self._steps = scheme_steps(scheme)
        self.levels = [self._steps.control_topology(mesh)]
        self._faces = (mesh.num_vertices, mesh.face_offsets, mesh.face_indices)

    def fits(self, mesh: Mesh, scheme: str | None = None) -> bool:
        """Whether ``mesh`` has the faces this cache was made for (and ``scheme``, where given, is its scheme)."""
        n, off, idx = self._faces
        if scheme is not None and scheme != self.scheme:
            return False
        return (mesh.num_vertices == n and mesh.face_offsets.shape == off.shape and
                mesh.face_indices.shape == idx.shape and (mesh.face_offsets is off or np.array_equal(mesh.face_offsets, off))
                and (mesh.face_indices is idx or np.array_equal(mesh.face_indices, idx)))

    def level(self, l: int) -> Level:
        while len(self.levels) <= l:
            self.levels.append(self._steps.child_topology(self.levels[-1]))
        return self.levels[l]


def build_hierarchy(mesh: Mesh, opts: RefineOptions, level: int, topology: TopologyCache | None = None) -> Hierarchy:
    """Levels 0..level and their vertex tables (``topology``: a cache made for the same faces)."""
    if topology is not None and not topology.fits(mesh, opts.scheme):
        raise ValueError("the topology cache was made for other faces or another scheme")
    steps = scheme_steps(opts.scheme)
    lvl = steps.control_level(mesh, opts, topology.level(0) if topology is not None else None)
    need = memory_estimate(lvl, level, opts.scheme)
    if need > memory_budget():
        v, f, _ = steps.level_counts((lvl.num_vertices, lvl.num_faces, lvl.num_edges, lvl.num_corners), level)
        raise SemisharpError(
            f"level {level} would need about {need / 2**30:.1f} GiB ({v} vertices, {f} faces), more than the "
            f"budget of {memory_budget() / 2**30:.1f} GiB (SEMISHARP_MEMORY_BUDGET); choose a lower level", mesh.source)
    levels, tables = [lvl], []
    for l in range(level):
        lvl, t = steps.subdivide(lvl, opts, topology.level(l + 1) if topology is not None else None)
        levels.append(lvl)
        tables.append(t)
    return Hierarchy(opts, levels, tables)
