"""A refined level's fields made in closed form from its parent (viewer.subdiv.refine.child_topology)
equal the ones its topology alone gives (a Level of the same arrays, nothing cached)."""

import numpy as np
import pytest

from helpers.meshes import cube, grid, icosahedron
from viewer.subdiv.refine import _QuadLayout, child_topology, control_topology
from viewer.subdiv.topology import Level


def _bare(lvl: Level) -> Level:
    """The same arrays with nothing cached but the rings (a ring may start at any of an interior
    vertex's corners: the fans and layouts compared read the same one)."""
    bare = Level(lvl.num_vertices, lvl.face_offsets, lvl.face_indices, lvl.edges, lvl.corner_edge,
                 lvl.edge_corners, lvl.edge_sharpness, lvl.vertex_sharpness, lvl.face_holes)
    bare._cache["ring"] = lvl.ring
    return bare


@pytest.mark.parametrize("mesh", [cube(), grid(), icosahedron()], ids=["cube", "grid", "icosahedron"])
def test_closed_forms_match_the_topology(mesh):
    lvl = control_topology(mesh)
    for _ in range(3):
        lvl = child_topology(lvl)
        bare = _bare(lvl)
        for name in ("corner_end", "vertex_face_count", "vertex_edge_count", "edge_is_boundary"):
            got, want = getattr(lvl, name), getattr(bare, name)
            assert got.dtype == want.dtype and np.array_equal(got, want), name
        for got, want in zip(lvl.ring_fan, bare.ring_fan):
            assert np.array_equal(got, want)
        # the layout's inner edge points and halves' gathered pairs (refined level) against its
        # gathers by corner (the same level without its parent's makers)
        a, b = _QuadLayout(lvl), _QuadLayout(bare)
        assert np.array_equal(a.offsets, b.offsets) and np.array_equal(a.indices, b.indices)
        assert np.array_equal(a.end_entry, b.end_entry)


def test_a_refinement_lets_its_parent_go_once_its_closed_forms_are_taken():
    lvl = child_topology(control_topology(cube()))
    step = lvl.refinement
    assert step.parent is not None and step.face_size == 4 and lvl.face_size == 4
    for name in ("ring", "ring_fan", "corner_end", "vertex_face_count", "vertex_edge_count", "edge_is_boundary"):
        getattr(lvl, name)
    assert step.parent is not None and step.has("inner_edge_rows")     # the vertex table's, still to come
    _QuadLayout(lvl)
    assert step.parent is None and not any(step.has(name) for name in step.closed_forms)
    assert step.take("ring", lvl) is None                              # each closed form once
