"""Build the evaluation plan (viewer/shading/plan.py) from a mesh and the options, once per topology,
sharpness and options."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..indexing import offsets_from_sizes
from ..mesh.mesh import Mesh
from ..options import Options
from ..weight_methods import weight_method
from ..subdiv.hierarchy import Hierarchy, TopologyCache, build_hierarchy, scheme_steps
from ..subdiv.loop import loop_bilinear_table
from ..subdiv.refine import RefineOptions
from ..subdiv.sectors import compute_sectors
from ..subdiv.tables import identity
from .limit_normals import slot_limit_tables
from .normals import slot_init_table, slot_table
from .slots import number_slots
from .plan import Faces, Plan
from .blend_weights import bilinear_table, control_blend_weights
from .upload import UploadPreparer


def refine_options(opts: Options) -> RefineOptions:
    return RefineOptions(crease_method=opts.crease_method or "uniform",
                         boundary=opts.boundary or "edge-and-corner",
                         smooth_triangles=opts.smooth_triangles or "catmark",
                         scheme=opts.scheme or "catmark")


class PlanBuilder:
    """Builds the plans of one control mesh as its sharpness and the options change, keeping what
    such an edit does not touch: the topology of every level (viewer.subdiv.hierarchy.TopologyCache)
    and, for a change of edge or vertex sharpness, every table row away from the edit
    (viewer.shading.local: only the rows near the edited elements are rebuilt; ``local=False``
    rebuilds every table).  ``last_build`` says which the last plan was: "full" or "local" (and
    ``why_full`` why a plan was not rebuilt locally).  A mesh with other faces starts a new cache.
    Not for use from two threads at once."""

    def __init__(self, mesh: Mesh | None = None, local: bool = True):
        self.topology = TopologyCache(mesh) if mesh is not None else None
        self.local = local
        self.state = None            # viewer.shading.local.LocalState of the last plan
        self.last_build = None
        self.why_full = None
        self.uploads = UploadPreparer()   # each plan's upload (viewer.shading.upload), made here

    def build(self, mesh: Mesh, options: Options) -> Plan:
        from . import local
        scheme = options.resolve_for(mesh).scheme     # the option, else the mesh's own scheme
        if self.topology is None or not self.topology.fits(mesh, scheme):
            self.topology = TopologyCache(mesh, scheme)
            self.state = None
        self.why_full = "the first plan of this mesh" if self.state is None else None
        if self.local and self.state is not None:
            plan, state, self.why_full = local.local_rebuild(self.state, mesh, options)
            if plan is not None:
                self.state = state
                self.last_build = "local"
                return self.uploads.prepare_into(plan)
        plan, parts = build_plan_parts(mesh, options, topology=self.topology)
        self.state = local.start_state(mesh, options.resolve_for(mesh), plan, parts, self.topology) \
            if self.local else None
        if self.state is not None:
            # what an evaluator needs to re-evaluate only what a later local rebuild reaches
            # (viewer.shading.incremental): made here, on the builder's thread, not when the plan
            # is taken into the GPU objects
            from .incremental import prepare
            prepare(plan, weights=False)
        self.last_build = "full"
        return self.uploads.prepare_into(plan)


@dataclass(frozen=True)
class PlanParts:
    """What a plan is built from, kept for local rebuilds (viewer.shading.local): the levels 0..L,
    the sectors of levels min(S, W)..L and the slots of levels S..L (dicts by level)."""
    levels: list
    sectors: dict
    slots: dict


def build_plan(mesh: Mesh, options: Options, hierarchy: Hierarchy | None = None,
               topology: TopologyCache | None = None) -> Plan:
    """All tables of the plan for `mesh` with `options` (a hierarchy of at least options.level levels,
    built with the same refinement options, may be passed in to reuse it; or a topology cache made
    for the mesh's faces)."""
    return build_plan_parts(mesh, options, hierarchy, topology)[0]


def build_plan_parts(mesh: Mesh, options: Options, hierarchy: Hierarchy | None = None,
                     topology: TopologyCache | None = None) -> tuple[Plan, PlanParts]:
    """build_plan, and the parts it was built from."""
    opts = options.resolve_for(mesh).validated()
    L, S, W = opts.level, opts.shading_level, opts.weights_level
    h = hierarchy or build_hierarchy(mesh, refine_options(opts), L, topology)
    levels = h.levels
    steps = scheme_steps(opts.scheme)
    build_limit = steps.build_limit
    lvl_L = levels[L]          # L >= 1 (Options): every face is a quad (a triangle for Loop), as the limit stencils need
    secs = {l: compute_sectors(levels[l]) for l in range(min(S, W), L + 1)}
    slots = {l: number_slots(secs[l]) for l in range(S, L + 1)}

    normal_tables = []
    for l in range(S, L):
        parent, child = levels[l], levels[l + 1]
        c2f = steps.child_corner_parent_face(parent, child)
        normal_tables.append(slot_table(h.vertex_tables[l], slots[l + 1], c2f, parent, slots[l]))

    lim = build_limit(lvl_L, secs[L])
    normal_limit = slot_table(lim.position, slots[L], lvl_L.corner_face, lvl_L, slots[L])
    slot_limit = slot_limit_tables(lvl_L, lim, slots[L])

    # blend weights
    own = None
    if weight_method(opts.weights).own_limit_weight:
        lvl_W = levels[W]
        if W == L:
            own = lim.position.diagonal()          # the display level's limit stencils, made above
        elif W >= 1:
            own = build_limit(lvl_W, secs[W]).position.diagonal()
        else:
            composed = build_limit(levels[1]).position.compose(h.vertex_tables[0])
            own = composed.diagonal()[: lvl_W.num_vertices]
    b0 = control_blend_weights(levels[W], secs[W], opts.weights, opts.variant, opts.darts, own, opts.scheme)
    if weight_method(opts.weights).bilinear:
        bilinear = loop_bilinear_table if opts.scheme == "loop" else bilinear_table
        blend_weight_tables = [bilinear(levels[l]) for l in range(W, L)]
        blend_weight_limit = identity(lvl_L.num_vertices)
    else:
        blend_weight_tables = list(h.vertex_tables[W:L])
        blend_weight_limit = lim.position

    level_faces = Faces(lvl_L.face_offsets, lvl_L.face_indices)
    if lvl_L.face_holes.any():
        draw = ~lvl_L.face_holes[lvl_L.corner_face]
        sizes = lvl_L.face_sizes[~lvl_L.face_holes]
        faces = Faces(offsets_from_sizes(sizes), lvl_L.face_indices[draw])
        corner_slot = slots[L].corner_slot[draw]
    else:                                          # every face is drawn: the level's own arrays
        faces, corner_slot = level_faces, slots[L].corner_slot
    plan = Plan(
        level=L, shading_level=S, weights_level=W,
        vertex_tables=list(h.vertex_tables[:L]),
        shading_faces=Faces(levels[S].face_offsets, levels[S].face_indices),
        slot_init=slot_init_table(levels[S], slots[S]),
        normal_tables=normal_tables,
        normal_limit=normal_limit,
        limit_position=lim.position,
        tangent1=slot_limit.tangent1, tangent2=slot_limit.tangent2,
        corner_normal=slot_limit.corner_normal,
        regular_from_sectors=slot_limit.regular_from_sectors,
        control_blend_weights=b0,
        blend_weight_tables=blend_weight_tables,
        blend_weight_limit=blend_weight_limit,
        clamp_blend_weights=weight_method(opts.weights).clamped,
        faces=faces,
        corner_slot=corner_slot,
        level_faces=level_faces,
        num_slots=slots[L].num_slots,
        averaging=opts.averaging,
        normal_weights=opts.normal_weights,
        renormalize=opts.renormalize,
        vertex_sectors=np.where(secs[L].sharp, secs[L].vertex_sectors, 0),
        rules=lim.rules.astype(np.int64),
        limit_fused=lim.fused,
    )
    return plan, PlanParts(levels, secs, slots)
