"""A Loop child level's arrays made in closed form from its parent (viewer.subdiv.triangle_children)
equal the ones its topology alone gives (a Level of the same arrays, nothing cached)."""

import numpy as np
import pytest

from conftest import TEST_DATA
from helpers.meshes import icosahedron
from viewer.mesh.obj import read_obj
from viewer.subdiv.loop import loop_control_topology
from viewer.subdiv.triangle_children import child_topology
from viewer.subdiv.topology import Level

SHAPES = {"icosahedron": lambda: icosahedron(),
          "holes": lambda: read_obj(str(TEST_DATA / "loop-shapes" / "loop_semisharp_holes.obj")),
          "boundary": lambda: read_obj(str(TEST_DATA / "opensubdiv-loop-shapes" / "loop_xord_boundary.obj"))}


def _bare(lvl: Level) -> Level:
    return Level(lvl.num_vertices, lvl.face_offsets, lvl.face_indices, lvl.edges, lvl.corner_edge,
                 lvl.edge_corners, lvl.edge_sharpness, lvl.vertex_sharpness, lvl.face_holes)


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_closed_forms_match_the_topology(name):
    lvl = loop_control_topology(SHAPES[name]())
    for _ in range(3):
        lvl = child_topology(lvl)
        bare = _bare(lvl)
        for got, want in zip(lvl.ring, bare.ring):       # the generic ring search starts where the closed form does
            assert got.dtype == want.dtype and np.array_equal(got, want)
        assert np.array_equal(lvl.ring_neighbours, bare.ring_fan[0])
        for field in ("corner_end", "vertex_face_count", "vertex_edge_count", "edge_is_boundary"):
            got, want = getattr(lvl, field), getattr(bare, field)
            assert got.dtype == want.dtype and np.array_equal(got, want), field
        assert lvl.refinement.parent is None         # every closed form taken: the parent let go
