"""`semisharp metrics`: measures of the normal fields N_L, N_S and N_B of a mesh at the display level.

For one mesh and one set of options (the shared options of view, render and refine) it builds the
plan, evaluates it on numpy (the reference the GPU is tested against) and reports, in three regions
of the level-L mesh:

``extraordinary``  within half a control edge (2^(L-1) level-L edge rings) of the extraordinary
                   points that lie on no crease (the extraordinary vertices of level 1, i.e. the
                   control mesh's and the centres of its non-quads, with no incident edge of s > 0
                   at level 0), leaving out the other two regions: the extraordinary points alone
``sharp``          within half a control edge of the ends of the control mesh's interior edges of
                   s > 0 (semi-sharp and sharp creases): the creases and their surroundings
``dart``           within half a control edge of the darts (one interior edge of s > 0 at the vertex)

the roughness of N_L, N_S and N_B (viewer.shading.quality: the root mean square second difference
along the mesh lines, each side of a crease on its own; smaller is smoother; compare at equal
levels), the roughness of N_B - N_L (what the blending adds to the surface's own normal field: 0
where N_B follows N_L, large where the shading wiggles on its own) and the angle between N_B and
N_L over the region's face corners (mean and maximum, in degrees: how far the shading normal
departs from the surface's own normal).

It also counts the normal slots whose limit blend weight b is exactly 0 at level L (N_B = N_L
there, so N_S is not needed), those with b below 0.001, and, following the normal tables back from the slots with b > 0, how
many of the normal-table entries (levels S..L and the limit) would still be needed if N_S were
computed only where b > 0.

``measure(mesh, options)`` returns all of it as a JSON-ready dict; ``format_report`` gives one line
per measure; ``run_metrics`` is the command.
"""

from __future__ import annotations

import json

import numpy as np

from .mesh.mesh import Mesh
from .options import Options

REGIONS = ("extraordinary", "sharp", "dart")
REGION_WORDS = {"extraordinary": "extraordinary points", "sharp": "sharp edges", "dart": "darts"}
FIELD_NAMES = ("N_L", "N_S", "N_B", "N_B-N_L")
SMALL_WEIGHT = 1e-3     # b below this turns N_B from N_L by about a thousandth of the angle between N_L and N_S


def region_seeds(levels, scheme: str = "catmark") -> dict:
    """Seed vertices (level-0 / level-1 ids, the same ids at every finer level) of each region
    (extraordinary vertices by ``scheme``'s regular valences; for Loop those of the control mesh)."""
    from .shading.blend_weights import darts, extraordinary

    lvl0, lvl1 = levels[0], levels[1]
    interior_sharp = (lvl0.edge_sharpness > 0) & ~lvl0.edge_is_boundary
    on_crease = np.zeros(lvl0.num_vertices, bool)
    on_crease[lvl0.edges[interior_sharp].ravel()] = True
    ev = extraordinary(lvl1, scheme)
    ev[: lvl0.num_vertices] &= ~on_crease
    return {"extraordinary": np.nonzero(ev)[0], "sharp": np.nonzero(on_crease)[0],
            "dart": np.nonzero(darts(lvl0))[0]}


def regions_of(lvl, seeds: dict, rings: int) -> dict:
    """(V,) bool per region: within ``rings`` of its seeds; the extraordinary region leaves out what
    lies in the other two, so that it measures the extraordinary points alone."""
    from .shading.quality import rings_around

    marks = {name: rings_around(lvl, s, rings) if s.size else np.zeros(lvl.num_vertices, bool)
             for name, s in seeds.items()}
    marks["extraordinary"] &= ~(marks["sharp"] | marks["dart"])
    return marks


def needed_entries(plan, needed_slots: np.ndarray) -> tuple[int, int]:
    """(entries needed, entries in all) of the normal tables (S..L-1 and the limit) when N_S is
    computed only for the level-L slots marked in ``needed_slots``: a row is needed when a needed row
    of the next table reads it."""
    from .indexing import run_index

    tables = list(plan.normal_tables) + [plan.normal_limit]
    need = np.asarray(needed_slots, bool)
    used = 0
    for t in reversed(tables):
        rows = np.nonzero(need)[0]
        lengths = np.diff(t.offsets)[rows]
        used += int(lengths.sum())
        need = np.zeros(t.num_inputs, bool)
        need[t.indices[np.repeat(t.offsets[rows], lengths) + run_index(lengths)]] = True
    return used, int(sum(t.nnz for t in tables))


def measure(mesh: Mesh, options: Options, source: str | None = None) -> dict:
    """All measures of ``mesh`` with ``options`` (see the module docstring), as a JSON-ready dict."""
    from .shading.build import build_plan, refine_options
    from .shading.evaluate import blended_normals, evaluate
    from .shading.quality import angles, blended_slot_normals, line_roughness, normal_lines, slot_vertices
    from .subdiv.hierarchy import build_hierarchy
    from .shading.slots import number_slots
    from .subdiv.sectors import compute_sectors

    opts = options.resolve_for(mesh)
    L = opts.level
    h = build_hierarchy(mesh, refine_options(opts), L)
    plan = build_plan(mesh, options, h)
    frame = evaluate(plan, mesh.positions)
    lvl = h.levels[L]
    slots = number_slots(compute_sectors(lvl))
    if slots.num_slots != plan.num_slots:    # the plan's slots are these (a mistake otherwise)
        raise RuntimeError("the level-L sectors disagree with the plan's normal slots")
    slot_vertex = slot_vertices(slots)
    fields = {"N_L": frame.limit_normals, "N_S": frame.subdivided_normals,
              "N_B": blended_slot_normals(frame.limit_normals, frame.subdivided_normals, frame.blend_weights,
                                          slot_vertex, opts.p)}
    fields["N_B-N_L"] = fields["N_B"] - fields["N_L"]      # what the blending adds to the surface's normals
    lines = normal_lines(lvl, slots, 6 if opts.scheme == "loop" else 4)
    corner_vertex = plan.faces.indices
    corner_angle = angles(blended_normals(frame, plan, opts.p), frame.limit_normals[plan.corner_slot])
    rings = 2 ** (L - 1)
    regions = {}
    seeds = region_seeds(h.levels, opts.scheme)
    for name, region in regions_of(lvl, seeds, rings).items():
        entry = {"seeds": int(seeds[name].size), "rings": rings, "vertices": int(region.sum()), "lines": 0,
                 "roughness": {f: None for f in FIELD_NAMES}, "angle_N_B_N_L": {"mean": None, "max": None}}
        if region.any():
            entry["lines"] = int(region[lines[:, 3]].sum())
            entry["roughness"] = {f: line_roughness(lines, fields[f], region) for f in FIELD_NAMES}
            a = corner_angle[region[corner_vertex]]
            if a.size:
                entry["angle_N_B_N_L"] = {"mean": float(a.mean()), "max": float(a.max())}
        regions[name] = entry
    b_slot = frame.blend_weights[slot_vertex]
    needed = b_slot > 0
    used, total = needed_entries(plan, needed)
    return {
        "mesh": source or mesh.source,
        "options": {f: getattr(opts, f) for f in ("level", "crease_method", "boundary", "smooth_triangles",
                                                    "shading_level", "weights_level", "weights", "variant",
                                                    "darts", "p", "normal_weights", "renormalize", "averaging")}
                   | ({"scheme": opts.scheme} if opts.scheme != "catmark" else {}),
        "vertices": int(lvl.num_vertices),
        "slots": int(plan.num_slots),
        "regions": regions,
        "zero_weight_slots": int((~needed).sum()),
        "small_weight_slots": int((b_slot < SMALL_WEIGHT).sum()),
        "normal_table_entries": {"needed": used, "total": total},
    }


def _number(x, digits: int = 4) -> str:
    return "n/a" if x is None else f"{x:.{digits}g}"


def format_report(result: dict) -> str:
    """One line per measure (plus a first line saying what was measured)."""
    o = result["options"]
    scheme = "Loop " if o.get("scheme") == "loop" else ""
    lines = [f"semisharp metrics: {result['mesh']}, {scheme}level {o['level']} ({result['vertices']} vertices, "
             f"{result['slots']} normal slots); variant {o['variant']}, darts {o['darts']}, weights {o['weights']} "
             f"from level {o['weights_level']}, shading from level {o['shading_level']}, p {o['p']:g}, "
             f"{o.get('normal_weights', 'area')} start weights normalized "
             f"{'at every level' if o.get('renormalize', 'end') == 'level' else 'at the end'}, "
             f"{o['averaging']} averaging"]
    for name in REGIONS:
        r = result["regions"][name]
        where = f"near {REGION_WORDS[name]}"
        seeds = {"extraordinary": "extraordinary points", "sharp": "crease ends", "dart": "darts"}[name]
        lines.append(f"{name:13s} region: {r['vertices']} vertices within {r['rings']} rings of {r['seeds']} "
                     f"{seeds}, {r['lines']} line sides")
        for f in FIELD_NAMES:
            lines.append(f"{name:13s} roughness {f}: {_number(r['roughness'][f])}  ({where})")
        a = r["angle_N_B_N_L"]
        lines.append(f"{name:13s} angle N_B-N_L: mean {_number(a['mean'])} deg, max {_number(a['max'])} deg  ({where})")
    n = result["normal_table_entries"]
    zero = result["zero_weight_slots"]
    lines.append(f"slots with b = 0: {zero} of {result['slots']} ({100.0 * zero / max(result['slots'], 1):.1f}%)")
    small = result["small_weight_slots"]
    lines.append(f"slots with b < {SMALL_WEIGHT:g}: {small} of {result['slots']} "
                 f"({100.0 * small / max(result['slots'], 1):.1f}%)")
    lines.append(f"normal-table entries needed for N_S where b > 0: {n['needed']} of {n['total']} "
                 f"({100.0 * n['needed'] / max(n['total'], 1):.1f}%)")
    return "\n".join(lines) + "\n"


TOTALLED = ("vertices", "slots", "zero_weight_slots", "small_weight_slots")


def scene_total(results: list) -> dict:
    """The counts of several meshes' results added up (the roughness and angles stay per mesh)."""
    total = {k: sum(r[k] for r in results) for k in TOTALLED}
    total["normal_table_entries"] = {k: sum(r["normal_table_entries"][k] for r in results)
                                     for k in ("needed", "total")}
    total["meshes"] = len(results)
    return total


def format_total(total: dict, source: str) -> str:
    n, slots = total["normal_table_entries"], max(total["slots"], 1)
    return (f"semisharp metrics: {source}, total of {total['meshes']} meshes: {total['vertices']} vertices, "
            f"{total['slots']} normal slots, b = 0 in {total['zero_weight_slots']} "
            f"({100.0 * total['zero_weight_slots'] / slots:.1f}%), b < {SMALL_WEIGHT:g} in "
            f"{total['small_weight_slots']} ({100.0 * total['small_weight_slots'] / slots:.1f}%), "
            f"normal-table entries needed {n['needed']} of {n['total']}\n")


def run_metrics(mesh_path: str, options: Options, json_path: str | None = None, prim=None,
                time: float | None = None, scheme: str | None = None) -> int:
    """The command: measure, print one line per measure, optionally write the JSON.  A USD file is
    a scene (viewer.mesh.scene; ``prim``: a path or a list of paths narrowing it, ``time``): each
    drawn mesh is measured and reported under its prim path, then the counts in total (JSON:
    ``{"scene", "meshes": [result, ...], "total"}``); a scene of one mesh reports as a plain file."""
    from .atomic import write_text_atomic
    from .mesh.io import is_usd, read_mesh

    if not is_usd(mesh_path):
        results = [measure(read_mesh(mesh_path, prim=prim, time=time), options, source=mesh_path)]
    else:
        from .mesh.scene import read_scene
        scene = read_scene(mesh_path, prims=prim, time=time, scheme=scheme)
        results = [measure(m.mesh, options, source=mesh_path if len(scene.meshes) == 1 else f"{mesh_path}:{m.path}")
                   for m in scene.meshes]
    if len(results) == 1:
        document, report = results[0], format_report(results[0])
    else:
        total = scene_total(results)
        document = {"scene": mesh_path, "meshes": results, "total": total}
        report = "".join(format_report(r) for r in results) + format_total(total, mesh_path)
    if json_path is not None:
        write_text_atomic(json_path, json.dumps(document, indent=2) + "\n")
    print(report, end="")
    return 0
