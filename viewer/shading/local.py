"""Local rebuilds: a sharpness edit re-makes only the table rows near the edited edges and vertices.

A sharpness change at level 0 alters, at every level, only the rows whose stencils reach the edited
elements (a few rings), and the normal slots of the vertices there.  Those rows are made by
building the whole plan of a small *patch* of the control mesh around the edit, with the ordinary
builder (viewer.shading.build), and carried over to the plan of the whole mesh:

* **Regions.**  Seeds are the ends of the edited edges and the edited vertices.  The *core* is the
  control faces within CORE_RINGS face rings of the seeds; the *patch* adds MARGIN_RINGS more.  Every
  row that an edit can change belongs to a vertex (or a slot of a vertex) of the core's faces, at
  every level; rows that far inside the patch do not see the patch's own boundary, so they equal
  the rows of the whole mesh.  Every row of the core is replaced (the unchanged ones by equal rows).
* **Numbering.**  The patch keeps the order of the mesh's faces and vertices, so the closed-form
  child numbering maps every patch element of every level to its element in the whole mesh, and
  rings and sectors start at the same corner.  Catmull-Clark (viewer.subdiv.refine): vertex points,
  face points, edge points; one child quad per corner; edge halves 2e, 2e+1 and inner edges 2E + c.
  Loop (viewer.subdiv.loop): vertex points, edge points; child triangles 4f + k (k < 3: the corner
  triangle of corner 3f + k, 3: the middle one), so 12 child corners per face; edges as for
  Catmull-Clark.  Both schemes' vertex stencils reach one ring of the parent and their limit
  stencils one ring of level L, so the same rings suffice.
* **Slots.**  A vertex whose number of sectors does not change keeps its slot ids; one whose
  number changes gets new sector slots appended after the last slot (its old ones are no longer
  read).  So a locally rebuilt plan numbers slots differently from a full build of the same mesh:
  ``canonical_plan`` renumbers them as a full build does, which is how the tests compare the two
  table by table.
* **Tables.**  Each table of the new plan is a viewer.subdiv.patched.PatchedTable over the old
  plan's table: only the core's rows are new, so building and uploading (viewer.gpu.pipeline) the
  edit costs the patch, not the mesh.

A check guards every carried row: an entry that reads an element whose patch counterpart is not
known to equal the whole mesh's (it cannot happen with the margins above, but a rebuild that is
not exact must never be shown) makes the edit a full rebuild.  So do option changes, hole
changes, and edits whose patch is not small beside the mesh.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from ..errors import SemisharpError
from ..indexing import csr_items, find_edges, offsets_from_sizes, run_ranges, union_values, unique_values
from ..mesh.mesh import Mesh, corner_neighbours
from ..options import Options
from ..subdiv.hierarchy import TopologyCache, scheme_steps
from ..subdiv.patched import PatchedTable, patch_table, plain, take_rows
from ..subdiv.tables import ChannelTable, Table
from .build import PlanParts, build_plan_parts, refine_options
from .plan import Plan
from .table_fields import TABLES, table_name
from .upload import PlanDelta

CORE_RINGS = 1            # face rings around the seeds whose rows are replaced
MARGIN_RINGS = 2          # more rings in the patch, so that the core does not see the patch's boundary
MAX_PATCH_SHARE = 0.25    # a patch with more of the mesh's faces than this: full rebuild
MAX_DEAD_SHARE = 0.25     # more dead slots than this share of the slots: full rebuild (compaction)
MAX_PATCHED_SHARE = 0.1   # more replaced rows than this share of a table's: full rebuild (compaction)


# ------------------------------------------------------------------------------------ slot state

@dataclass
class SlotState:
    """The slot numbering of one level: per vertex its first sector slot (-1 when not sharp) and its
    number of sectors (0 when not sharp); sector slots of a vertex are consecutive."""
    first: np.ndarray
    count: np.ndarray
    num_slots: int

    @staticmethod
    def of(slots) -> "SlotState":
        """The numbering of a full build (viewer.shading.slots.Slots)."""
        sec = slots.sectors
        sharp = sec.sharp
        base = offsets_from_sizes(sec.vertex_sectors)[:-1]
        first = np.where(sharp, slots.sector_slot[np.minimum(base, max(len(slots.sector_slot) - 1, 0))], -1)
        return SlotState(first.astype(np.int64), np.where(sharp, sec.vertex_sectors, 0).astype(np.int64),
                         int(slots.num_slots))

    def live_slots(self) -> int:
        return int(self.first.shape[0] + self.count.sum())

    def canonical(self) -> np.ndarray:
        """(num_slots,) the slot id a full build gives each slot (-1 for dead slots)."""
        V = self.first.shape[0]
        out = np.full(self.num_slots, -1, np.int64)
        out[:V] = np.arange(V)
        sharp = np.flatnonzero(self.count > 0)
        c = self.count[sharp]
        out[run_ranges(self.first[sharp], c)] = V + np.arange(int(c.sum()))
        return out


@dataclass
class LocalState:
    """What the last build (full or local) leaves for the next edit."""
    mesh: Mesh
    options: Options                 # resolved
    plan: Plan
    topology: TopologyCache          # of the whole mesh
    level0: object                   # the control level (with sharpness) of ``mesh``
    slot_states: dict                # level -> SlotState, levels S..L
    drawn_corner: np.ndarray         # (level-L corners,) index among the drawn corners, -1 for hole faces
    patch_topologies: dict           # patch faces (bytes) -> TopologyCache, for repeated edits of one region
    local_edits: int = 0             # local rebuilds since the last full one


# ------------------------------------------------------------------------------------ regions

def _face_rings(lvl0, seeds: np.ndarray, rings: int) -> np.ndarray:
    """Sorted faces within ``rings`` face rings of the seed vertices (ring 1: the faces at a seed)."""
    off, ring = lvl0.ring
    cface = lvl0.corner_face
    fo, fv = lvl0.face_offsets, lvl0.face_indices
    verts = unique_values(seeds)
    faces = np.zeros(0, np.int64)
    for _ in range(rings):
        faces = union_values(faces, cface[ring[csr_items(off, verts)]])
        verts = unique_values(fv[csr_items(fo, faces)])
    return faces


def _patch_mesh(mesh: Mesh, lvl0, faces: np.ndarray):
    """The control mesh of ``faces`` (in order), its vertices in order: (mesh, vertex map, face map)."""
    fo, fv = mesh.face_offsets, mesh.face_indices
    s = fo[faces + 1] - fo[faces]
    corners = csr_items(fo, faces)
    vmap = unique_values(fv[corners])
    indices = np.searchsorted(vmap, fv[corners])
    inside = np.zeros(mesh.num_vertices, bool)
    inside[vmap] = True
    ce = np.asarray(mesh.crease_edges, np.int64).reshape(-1, 2)
    keep = inside[ce[:, 0]] & inside[ce[:, 1]] if len(ce) else np.zeros(0, bool)
    ce_p = np.searchsorted(vmap, ce[keep]) if len(ce) else np.zeros((0, 2), np.int64)
    cs_p = np.asarray(mesh.crease_sharpness, np.float32)[keep] if len(ce) else np.zeros(0, np.float32)
    # creases between two patch vertices that are no edge of the patch (its outline's chords) are dropped
    ends = np.sort(np.stack([indices, indices[corner_neighbours(offsets_from_sizes(s))[0]]], axis=1), axis=1)
    pe = unique_values(ends[:, 0] * np.int64(len(vmap)) + ends[:, 1])
    pe = np.stack([pe // len(vmap), pe % len(vmap)], axis=1)
    _, found = find_edges(pe, ce_p, len(vmap))
    ce_p, cs_p = ce_p[found], cs_p[found]
    hole_face = np.zeros(mesh.num_faces, bool)
    hole_face[np.asarray(mesh.holes, np.int64)] = True
    holes = np.flatnonzero(hole_face[faces])
    patch = Mesh(np.asarray(mesh.positions)[vmap], offsets_from_sizes(s), indices, ce_p, cs_p,
                 np.asarray(mesh.vertex_sharpness, np.float32)[vmap], holes,
                 mesh.interpolate_boundary, mesh.crease_method, mesh.smooth_triangles, mesh.scheme,
                 source=mesh.source)
    return patch, vmap, faces


# ------------------------------------------------------------------------------------ element maps

@dataclass
class _Maps:
    """Patch element -> element of the whole mesh, per level: vertices, faces, edges, corners."""
    v: list
    f: list
    e: list
    c: list


def _child_faces(lvl, faces: np.ndarray, scheme: str) -> np.ndarray:
    """The child faces of ``faces`` of level ``lvl``, in order: Catmull-Clark's child quad q is parent
    corner q, Loop's child triangles of face f are 4f .. 4f + 3."""
    if scheme == "loop":
        return (4 * np.asarray(faces, np.int64)[:, None] + np.arange(4)).ravel()
    return csr_items(lvl.face_offsets, faces)


def _element_maps(patch_levels: list, full_levels: list, vmap0: np.ndarray, fmap0: np.ndarray,
                  scheme: str = "catmark") -> _Maps:
    p0, w0 = patch_levels[0], full_levels[0]
    emap0, ok = find_edges(w0.edges, vmap0[p0.edges], w0.num_vertices)
    if not ok.all():
        raise _NotLocal("a patch edge is not an edge of the mesh")
    cmap0 = csr_items(w0.face_offsets, fmap0)
    maps = _Maps([vmap0], [fmap0], [emap0], [cmap0])
    for l in range(len(patch_levels) - 1):
        w = full_levels[l]
        V, F, E = w.num_vertices, w.num_faces, w.num_edges
        vm, fm, em, cm = maps.v[l], maps.f[l], maps.e[l], maps.c[l]
        halves = (2 * em[:, None] + np.arange(2)[None, :]).ravel()
        maps.e.append(np.concatenate([halves, 2 * E + cm]))
        if scheme == "loop":
            # vertex points, edge points; triangles 4f + k; three corners per child triangle
            maps.v.append(np.concatenate([vm, V + em]))
            child_f = (4 * fm[:, None] + np.arange(4)[None, :]).ravel()
            maps.f.append(child_f)
            maps.c.append((3 * child_f[:, None] + np.arange(3)[None, :]).ravel())
        else:
            # vertex points, face points, edge points; child quad c per parent corner c
            maps.v.append(np.concatenate([vm, V + fm, V + F + em]))
            maps.f.append(cm)
            maps.c.append((4 * cm[:, None] + np.arange(4)[None, :]).ravel())
    return maps


class _NotLocal(Exception):
    """This edit is rebuilt in full (the reason is the message)."""


# ------------------------------------------------------------------------------------ carrying rows

def _carry(old, new_rows: np.ndarray, patch_table_rows, patch_rows: np.ndarray, col_map: np.ndarray,
           num_rows: int, num_inputs: int, replaced: dict):
    """``old`` with rows ``new_rows`` (whole-mesh ids) replaced by the rows ``patch_rows`` of the patch's
    table, their columns mapped by ``col_map`` (patch input -> whole-mesh input, -1 unknown); the
    rows replaced are noted in ``replaced`` under the new table's serial (with the rows carried and
    the old table's serial)."""
    order = np.argsort(new_rows, kind="stable")
    rows = new_rows[order]
    taken = take_rows(patch_table_rows, patch_rows[order])
    cols = col_map[taken.indices]
    if cols.size and cols.min() < 0:
        raise _NotLocal("a carried row reads an element outside the exact part of the patch")
    part = type(taken)(taken.offsets, cols, taken.weights, int(num_inputs))
    new = patch_table(old, rows, part, num_rows)
    replaced[new.serial] = (rows, part, old.serial)
    return new


def _slot_map(patch_slots, state: SlotState, vmap: np.ndarray) -> np.ndarray:
    """(patch slots,) the whole-mesh slot of every patch slot (-1 where the patch vertex's sectors
    differ in number from the whole mesh's)."""
    sec = patch_slots.sectors
    out = np.full(patch_slots.num_slots, -1, np.int64)
    pv = sec.vertex_sectors.shape[0]
    out[:pv] = vmap
    sharp = sec.sharp
    sv = sec.sector_vertex
    sharp_sector = sharp[sv]
    if sharp_sector.any():
        base = offsets_from_sizes(sec.vertex_sectors)[:-1]
        s_ids = np.flatnonzero(sharp_sector)
        v = sv[s_ids]
        w = vmap[v]
        agree = state.count[w] == sec.vertex_sectors[v]
        slot = patch_slots.sector_slot[s_ids]
        out[slot[agree]] = state.first[w[agree]] + (s_ids[agree] - base[v[agree]])
    return out


# ------------------------------------------------------------------------------------ the builder

def start_state(mesh: Mesh, options: Options, plan: Plan, parts: PlanParts, topology: TopologyCache) -> LocalState:
    """The state after a full build."""
    L, S = plan.level, plan.shading_level
    lvl_L = parts.levels[L]
    drawn = ~lvl_L.face_holes[lvl_L.corner_face]
    drawn_corner = np.where(drawn, np.cumsum(drawn) - 1, -1)
    return LocalState(mesh, options, plan, topology, parts.levels[0],
                      {l: SlotState.of(parts.slots[l]) for l in range(S, L + 1)}, drawn_corner, {})


def local_rebuild(state: LocalState, mesh: Mesh, options: Options):
    """(plan, state, None): the plan for ``mesh`` (the state's mesh with other edge or vertex
    sharpness) rebuilt near the edit, and the new state; or (None, None, why) where the edit must
    be rebuilt in full (module docstring)."""
    try:
        plan, new_state = _local(state, mesh, options)
    except _NotLocal as why:
        return None, None, str(why)
    return plan, new_state, None


def _local(state: LocalState, mesh: Mesh, options: Options):
    opts = options.resolve_for(mesh).validated()
    plan = state.plan
    scheme = opts.scheme
    if scheme != state.topology.scheme:
        raise _NotLocal("another scheme")
    if opts.changes(state.options) & {"refinement", "plan"}:
        raise _NotLocal("other options")
    if not state.topology.fits(mesh, opts.scheme):
        raise _NotLocal("other faces")
    lvl0_new = scheme_steps(scheme).control_level(mesh, refine_options(opts), state.topology.level(0))
    lvl0_old = state.level0
    if not np.array_equal(lvl0_new.face_holes, lvl0_old.face_holes):
        raise _NotLocal("other holes")
    edge_changed = np.flatnonzero(lvl0_new.edge_sharpness != lvl0_old.edge_sharpness)
    vert_changed = np.flatnonzero(lvl0_new.vertex_sharpness != lvl0_old.vertex_sharpness)
    if edge_changed.size == 0 and vert_changed.size == 0:
        new_plan = plan if opts.averaging == plan.averaging else \
            dataclasses.replace(plan, averaging=opts.averaging, edit_of=None, edited_rows=None, deltas=None)
        return new_plan, dataclasses.replace(state, mesh=mesh, options=opts, plan=new_plan, level0=lvl0_new)
    dead = sum(s.num_slots - s.live_slots() for s in state.slot_states.values())
    if dead > MAX_DEAD_SHARE * sum(s.num_slots for s in state.slot_states.values()):
        raise _NotLocal("too many dead slots: compact")
    # (the vertex tables and the limit stencils are plain after a full build; the normal tables are
    # patched tables over them from the start: viewer.shading.normals.slot_table)
    for t in (*plan.vertex_tables, plan.limit_position):
        if isinstance(t, PatchedTable) and t.rows.size > MAX_PATCHED_SHARE * t.num_rows:
            raise _NotLocal("many rows replaced since the last full build: compact")
    seeds = np.concatenate([lvl0_old.edges[edge_changed].ravel(), vert_changed])
    topo0 = state.topology.level(0)
    core = _face_rings(topo0, seeds, CORE_RINGS)
    patch_faces = _face_rings(topo0, seeds, CORE_RINGS + MARGIN_RINGS)
    if patch_faces.size > MAX_PATCH_SHARE * mesh.num_faces:
        raise _NotLocal("the patch is not small beside the mesh")
    patch, vmap0, fmap0 = _patch_mesh(mesh, topo0, patch_faces)
    key = patch_faces.tobytes()
    try:
        cache = state.patch_topologies.get(key)
        if cache is None or not cache.fits(patch, scheme):
            cache = TopologyCache(patch, scheme)
            if len(state.patch_topologies) >= 8:
                state.patch_topologies.pop(next(iter(state.patch_topologies)))
            state.patch_topologies[key] = cache
        p_plan, parts = build_plan_parts(patch, opts, topology=cache)
    except SemisharpError as err:      # e.g. a vertex whose patch faces form two fans
        raise _NotLocal(f"the patch does not build: {err}") from None
    L, S, W = plan.level, plan.shading_level, plan.weights_level
    full_levels = [state.topology.level(l) for l in range(L + 1)]
    maps = _element_maps(parts.levels, full_levels, vmap0, fmap0, scheme)

    # the core's faces and vertices at every level, as patch ids
    core_faces = [np.searchsorted(fmap0, core)]
    for l in range(L):
        core_faces.append(_child_faces(parts.levels[l], core_faces[l], scheme))
    core_verts = []
    for l in range(L + 1):
        lv = parts.levels[l]
        core_verts.append(unique_values(lv.face_indices[csr_items(lv.face_offsets, core_faces[l])]))

    # new slot numbering of the core's vertices, then patch slot -> whole-mesh slot
    states = {}
    slot_maps = {}
    core_slots = {}
    for l in range(S, L + 1):
        old = state.slot_states[l]
        psec = parts.slots[l].sectors
        pv = core_verts[l]
        wv = maps.v[l][pv]
        n_new = np.where(psec.sharp[pv], psec.vertex_sectors[pv], 0).astype(np.int64)
        first, count = old.first.copy(), old.count.copy()
        changed = n_new != count[wv]
        num = old.num_slots
        grow = changed & (n_new > 0)
        add = n_new[grow]
        first[wv[changed]] = -1
        first[wv[grow]] = num + offsets_from_sizes(add)[:-1]
        count[wv[changed]] = n_new[changed]
        num += int(add.sum())
        st = SlotState(first, count, num)
        states[l] = st
        slot_maps[l] = _slot_map(parts.slots[l], st, maps.v[l])
        # the core's slots: regular slots of its vertices and the sector slots of its sharp ones
        p_sector_slots = parts.slots[l].sector_slot[psec.sharp[psec.sector_vertex] & np.isin(psec.sector_vertex, pv)]
        ps = np.concatenate([pv, p_sector_slots])
        core_slots[l] = ps

    replaced = {}   # serial of a new table -> (the rows this edit replaced in it, their rows, the old table's serial)
    made = {}       # serial of an old table -> its new table: tables shared in the old plan stay shared
    columns = {"vertices": maps.v, "slots": slot_maps, "corners": maps.c}

    def carried(f, k, old):
        """The new table of ``old``, item ``k`` of the plan's field ``f`` (a TableField): the core's
        rows of the patch's table carried over, in the field's row and input spaces."""
        new = made.get(old.serial)
        if new is not None:
            return new
        at, read = f.row_level(plan, k), f.input_level(plan, k)
        if f.rows == "vertices":
            pr = core_verts[at]
            rows, num_rows = maps.v[at][pr], old.num_rows
        else:
            pr = core_slots[at]
            rows, num_rows = slot_maps[at][pr], states[at].num_slots
        num_inputs = states[read].num_slots if f.inputs == "slots" else old.num_inputs
        p_table = getattr(p_plan, f.name) if k is None else getattr(p_plan, f.name)[k]
        new = made[old.serial] = _carry(old, rows, p_table, pr, columns[f.inputs][read], num_rows, num_inputs,
                                        replaced)
        return new

    tables = {}
    for f in TABLES:
        value = getattr(plan, f.name)
        if f.per_level:
            tables[f.name] = [carried(f, k, t) for k, t in enumerate(value)]
        else:
            tables[f.name] = None if value is None else carried(f, None, value)
    deltas, rows_of = [], {}
    for f in TABLES:
        items = enumerate(tables[f.name]) if f.per_level else [(None, tables[f.name])]
        for k, t in items:
            if t is not None and t.serial in replaced:
                rows, part, base = replaced[t.serial]
                name = table_name(f, k)
                rows_of[name] = rows
                deltas.append(PlanDelta(name, base, t.serial, rows, part))
    rows_of["control_blend_weights"] = np.sort(maps.v[W][core_verts[W]])

    # the dense arrays
    pv_L, wv_L = core_verts[L], maps.v[L][core_verts[L]]
    vertex_sectors = np.array(plan.vertex_sectors, copy=True)
    vertex_sectors[wv_L] = p_plan.vertex_sectors[pv_L]
    rules = np.array(plan.rules, copy=True)
    rules[wv_L] = p_plan.rules[pv_L]
    pv_W = core_verts[W]
    b0 = np.array(plan.control_blend_weights, copy=True)
    b0[maps.v[W][pv_W]] = p_plan.control_blend_weights[pv_W]
    corner_slot = np.array(plan.corner_slot, copy=True)
    pc = csr_items(parts.levels[L].face_offsets, core_faces[L])
    dc = state.drawn_corner[maps.c[L][pc]]
    drawn = dc >= 0
    new_slot = slot_maps[L][parts.slots[L].corner_slot[pc[drawn]]]
    if new_slot.size and new_slot.min() < 0:
        raise _NotLocal("a drawn corner reads a slot outside the exact part of the patch")
    corner_slot[dc[drawn]] = new_slot

    new_plan = dataclasses.replace(
        plan, **tables, control_blend_weights=b0, corner_slot=corner_slot, num_slots=states[L].num_slots, averaging=opts.averaging,
        vertex_sectors=vertex_sectors, rules=rules, built="local", edit_of=plan.serial, edited_rows=rows_of,
        deltas=tuple(deltas))
    new_state = dataclasses.replace(state, mesh=mesh, options=opts, plan=new_plan, level0=lvl0_new,
                                    slot_states={**state.slot_states, **states}, local_edits=state.local_edits + 1)
    return new_plan, new_state


# ------------------------------------------------------------------------------------ comparing

def canonical_plan(plan: Plan, slot_states: dict | None = None) -> Plan:
    """The plan with plain tables and slots numbered as a full build numbers them (dead slots
    dropped), entries of every row sorted by column, duplicates summed, zero weights dropped: two
    plans for the same mesh and options are equal table by table exactly when their canonical plans
    are.  ``slot_states``: the numbering (LocalState.slot_states); None for a plan of a full build."""
    L, S = plan.level, plan.shading_level
    if slot_states is None:
        counts = [plan.slot_init.num_rows] + [t.num_rows for t in plan.normal_tables]
        canon = {S + k: np.arange(n, dtype=np.int64) for k, n in enumerate(counts)}
        live = {S + k: int(n) for k, n in enumerate(counts)}
    else:
        canon = {l: slot_states[l].canonical() for l in range(S, L + 1)}
        live = {l: int(slot_states[l].live_slots()) for l in range(S, L + 1)}

    def relabel(table, row_map=None, n_rows=None, col_map=None, n_cols=None):
        t = plain(table)
        rows = np.repeat(np.arange(t.num_rows, dtype=np.int64), np.diff(t.offsets))
        cols = t.indices
        w = t.weights
        if row_map is not None:
            rows = row_map[rows]
        if col_map is not None:
            cols = col_map[cols]
        keep = rows >= 0
        if (col_map is not None) and (cols[keep] < 0).any():
            raise AssertionError("a live row reads a dead slot")
        nr = t.num_rows if n_rows is None else n_rows
        nc = t.num_inputs if n_cols is None else n_cols
        return _csr(rows[keep], cols[keep], w[keep], nr, nc, isinstance(t, ChannelTable))

    def canonical(f, k, t):
        """``t`` (item ``k`` of field ``f``) relabelled: its slot rows and slot inputs renumbered."""
        if t is None:
            return None
        at, read = f.row_level(plan, k), f.input_level(plan, k)
        rows = (canon[at], live[at]) if f.rows == "slots" else (None, None)
        cols = (canon[read], live[read]) if f.inputs == "slots" else (None, None)
        return relabel(t, *rows, *cols)

    tables = {f.name: [canonical(f, k, t) for k, t in enumerate(getattr(plan, f.name))] if f.per_level
              else canonical(f, None, getattr(plan, f.name)) for f in TABLES}
    return dataclasses.replace(
        plan, **tables,
        corner_slot=canon[L][np.asarray(plan.corner_slot)],
        num_slots=live[L],
        built="full", edit_of=None, edited_rows=None, deltas=None,
    )


def plan_differences(a: Plan, b: Plan, atol: float = 1e-12) -> list[str]:
    """The fields in which two canonical plans (canonical_plan) differ: tables by their CSR arrays
    (weights within ``atol``), arrays exactly, everything else by equality."""
    out = []

    def same(x, y) -> bool:
        if isinstance(x, list):
            return len(x) == len(y) and all(same(u, v) for u, v in zip(x, y))
        if hasattr(x, "num_inputs"):
            return (x.num_rows == y.num_rows and x.num_inputs == y.num_inputs and np.array_equal(x.offsets, y.offsets)
                    and np.array_equal(x.indices, y.indices) and x.weights.shape == y.weights.shape
                    and np.allclose(x.weights, y.weights, rtol=0, atol=atol))
        if hasattr(x, "offsets"):        # Faces
            return np.array_equal(x.offsets, y.offsets) and np.array_equal(x.indices, y.indices)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            return np.array_equal(x, y)
        return x == y

    for f in dataclasses.fields(a):
        if f.compare and not same(getattr(a, f.name), getattr(b, f.name)):
            out.append(f.name)
    return out


def _csr(rows, cols, weights, n_rows, n_cols, channels: bool):
    """A plain table from triplets without their zero weights, entries of a row sorted by column,
    duplicates summed (per channel).  (Which zero-weight entries a row holds depends on how the
    builder assembled its level: all quads or not, so a patch and its mesh may differ there.)"""
    nonzero = (weights != 0).any(axis=1) if channels else weights != 0
    rows, cols, weights = rows[nonzero], cols[nonzero], weights[nonzero]
    order = np.lexsort((cols, rows))
    rows, cols, weights = rows[order], cols[order], weights[order]
    key = rows * np.int64(max(n_cols, 1)) + cols
    first = np.ones(key.shape[0], bool)
    first[1:] = key[1:] != key[:-1]
    group = np.cumsum(first) - 1
    if channels:
        w = np.zeros((int(first.sum()), weights.shape[1]))
        np.add.at(w, group, weights)
    else:
        w = np.bincount(group, weights=weights, minlength=int(first.sum()))
    r, c = rows[first], cols[first]
    offsets = offsets_from_sizes(np.bincount(r, minlength=n_rows))
    return (ChannelTable if channels else Table)(offsets, c, w, int(n_cols))


def full_state_slots(parts: PlanParts, plan: Plan) -> dict:
    """The slot states of a full build (for canonical_plan)."""
    return {l: SlotState.of(parts.slots[l]) for l in range(plan.shading_level, plan.level + 1)}


__all__ = ["LocalState", "SlotState", "start_state", "local_rebuild", "canonical_plan", "plan_differences",
           "full_state_slots", "PatchedTable"]
