"""viewer/shading/quality.py and viewer/metrics.py: the measures, and `semisharp metrics` reproducing
the numbers of docs/claims.json and the README's claims table (made by tools/claims.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import REPO
from helpers.meshes import flat_grid
from viewer import cli
from viewer.mesh.obj import read_obj
from viewer.metrics import FIELD_NAMES, REGIONS, format_report, measure, region_seeds
from viewer.options import Options
from viewer.shading.build import refine_options
from viewer.shading.quality import (angles, blended_slot_normals, line_roughness, normal_lines, rings_around,
                                    slot_vertices)
from viewer.shading.slots import number_slots
from viewer.subdiv.hierarchy import build_hierarchy
from viewer.subdiv.sectors import compute_sectors

CLAIMS = json.loads((REPO / "docs" / "claims.json").read_text())
README = (REPO / "README.md").read_text(encoding="utf-8")


def level_of(mesh, **kw):
    opts = Options.create(**kw).resolve_for(mesh)
    h = build_hierarchy(mesh, refine_options(opts), opts.level)
    lvl = h.levels[opts.level]
    return h, lvl, number_slots(compute_sectors(lvl))


# ------------------------------------------------------------------------------ the measures

def test_a_linear_field_has_no_roughness_and_a_bent_one_has():
    _, lvl, slots = level_of(flat_grid(), level=1)
    lines = normal_lines(lvl, slots)
    assert len(lines) > 0
    x = np.zeros((slots.num_slots, 3))
    x[:, 2] = 1.0
    assert line_roughness(lines, x) == 0.0
    ramp = x.copy()
    ramp[:, 0] = np.arange(slots.num_slots) * 0.0   # constant again
    assert line_roughness(lines, ramp) == 0.0
    bumpy = x.copy()
    bumpy[lines[0, 1], 0] = 0.5                     # one slot off: second differences there only
    assert line_roughness(lines, bumpy) > 0.0
    assert line_roughness(lines, x, np.zeros(lvl.num_vertices, bool)) is None


def test_lines_do_not_cross_a_sharp_edge_but_run_along_it():
    n = 4
    crease = {(2 + y * (n + 1), 2 + (y + 1) * (n + 1)): 10.0 for y in range(n)}   # the line x = 2
    mesh = flat_grid(n, crease)
    h, lvl, slots = level_of(mesh, level=1)
    lines = normal_lines(lvl, slots)
    x = h.vertex_tables[0].apply(mesh.positions)
    # the side of the crease each slot's faces lie on (a sector slot's faces are all on one side)
    centroid_x = np.add.reduceat(x[lvl.face_indices, 0], lvl.face_offsets[:-1]) / 4
    c_slot = slots.corner_slot
    side_sum = np.bincount(c_slot, weights=np.sign(centroid_x[lvl.corner_face] - 2.0), minlength=slots.num_slots)
    left = side_sum < 0
    field = np.where(left[:, None], [0.0, 0.0, 1.0], [0.6, 0.0, 0.8])
    # a field that jumps across the crease and is constant on each side has no roughness at all:
    # no line crosses the crease, and the lines along it read each side's own slots
    assert line_roughness(lines, field) == 0.0
    along = lines[:, 1] >= slots.num_vertices           # middle slot a sector slot: a line on the crease
    assert along.any() and (~along).any()
    assert (slot_vertices(slots)[lines[:, 1]] == lines[:, 3]).all()
    # read through the vertices' regular slots instead, the field would jump on the lines along it
    regular = np.where(lines[:, :3] >= slots.num_vertices, slot_vertices(slots)[lines[:, :3]], lines[:, :3])
    assert line_roughness(np.c_[regular, lines[:, 3]], field) > 0.0


def test_blended_slot_normals_and_angles():
    n_l = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    n_s = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    b = np.array([0.0, 1.0])
    nb = blended_slot_normals(n_l, n_s, np.array([0.5, 0.0]), np.array([0, 0]), 1.0)
    assert np.allclose(nb[0], np.array([1.0, 0.0, 1.0]) / math.sqrt(2))
    assert np.allclose(angles(nb, n_l), [45.0, 0.0])
    assert np.allclose(blended_slot_normals(n_l, n_s, b, np.array([1, 1]), 2.0), n_s)
    assert angles(n_l, n_l)[0] == 0.0


def test_regions_of_the_bundled_cube():
    cube = read_obj(str(REPO / "assets" / "cube_creases.obj"))
    h, lvl, _ = level_of(cube, level=2)
    seeds = region_seeds(h.levels)
    assert sorted(seeds["sharp"].tolist()) == [3, 6, 7]          # the two creases' three vertices
    assert sorted(seeds["dart"].tolist()) == [3, 6]              # their far ends
    assert sorted(seeds["extraordinary"].tolist()) == [0, 1, 2, 4, 5]   # the other five corners
    assert rings_around(lvl, np.array([7]), 0).sum() == 1


def test_report_has_one_line_per_measure():
    cube = read_obj(str(REPO / "assets" / "cube_creases.obj"))
    result = measure(cube, Options.create(level=2))
    lines = format_report(result).splitlines()
    assert len(lines) == 1 + len(REGIONS) * (1 + len(FIELD_NAMES) + 1) + 3
    assert sum("roughness N_B:" in line for line in lines) == 3
    json.dumps(result)   # JSON-ready


def test_without_blending_n_b_is_n_l():
    cube = read_obj(str(REPO / "assets" / "cube_creases.obj"))
    r = measure(cube, Options.create(level=2, weights="none"))
    for name in REGIONS:
        region = r["regions"][name]
        assert region["roughness"]["N_B"] == pytest.approx(region["roughness"]["N_L"], rel=1e-12)
        assert region["roughness"]["N_B-N_L"] == 0.0 and region["angle_N_B_N_L"]["max"] < 1e-9
    assert r["zero_weight_slots"] == r["slots"] and r["normal_table_entries"]["needed"] == 0


# ------------------------------------------------------------------------------ the committed numbers

def _close(a, b, path=""):
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            _close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, float) or isinstance(b, float):
        assert a == pytest.approx(b, rel=1e-6, abs=1e-12), path
    else:
        assert a == b, path


@pytest.mark.parametrize("args,key", [
    (["assets/cube_creases.obj"], "assets/cube_creases.obj"),
    (["assets/icosahedron_creases.obj", "--level", "4", "--weights-level", "3", "--variant", "A"],
     "assets/icosahedron_creases.obj --level 4 --variant A --weights-level 3"),
])
def test_metrics_command_reproduces_the_committed_numbers(tmp_path, monkeypatch, capsys, args, key):
    monkeypatch.chdir(REPO)
    out = tmp_path / "m.json"
    assert cli.main(["metrics", *args, "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith(f"semisharp metrics: {args[0]}, level ")
    _close(json.loads(out.read_text()), CLAIMS["cases"][key])


def _fmt(x, digits=3):
    return f"{x:.{digits}g}"


def test_readme_table_shows_the_committed_numbers():
    """The README's claims block is what tools/claims.py printed for docs/claims.json."""
    assert "<!-- claims:begin -->" in README and "<!-- claims:end -->" in README
    a = next(r for r in CLAIMS["claims"]["a"] if r["label"] == "cube_creases")
    row = (f"| cube_creases | L = 3, W = 1 | 5 | {_fmt(a['roughness_N_L'])} | {_fmt(a['roughness_N_S'])} | "
           f"{_fmt(a['roughness_N_B'])} | {_fmt(a['ratio'], 2)} | {a['verdict']} |")
    assert row in README
    b = next(r for r in CLAIMS["claims"]["b"] if r["label"] == "icosahedron_creases, Figure 4 settings")
    assert f"| {b['angle_mean_A']:.2f} / {b['angle_mean_B']:.2f} |" in README
    for claim in "abcd":
        for r in CLAIMS["claims"][claim]:
            assert r["verdict"] in README
