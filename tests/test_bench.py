"""viewer/bench.py: `semisharp bench --quick` runs once here, end to end, and its JSON has exactly
the fields it promises; the synthetic mesh is a closed quad mesh with its creases.  No timing is
asserted (a test machine's load decides those)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import REPO, TEST_DATA
from viewer import bench, cli
from viewer.subdiv.topology import build_level0


def test_bench_quick_writes_its_table_and_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert cli.main(["bench", "--quick", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "semisharp bench" in printed and "edit" in printed and "GPU all" in printed
    data = json.loads(out.read_text())
    assert set(data) == {"machine", "cases"}
    assert data["machine"]["cpu_count"] >= 1
    cases = data["cases"]
    assert len(cases) == 1
    row = cases[0]
    assert tuple(row) == bench.FIELDS
    assert row["model"] == "cube_creases" and row["level"] == 3 and row["scheme"] == "catmark"
    assert row["control_faces"] == 6 and row["vertices"] > 0
    for key in ("refine_build_ms", "build_ms", "apply_cpu_ms", "peak_rss_mb"):
        assert row[key] > 0, key
    assert row["table_entries"] > 0 and row["table_bytes"] >= 8 * row["table_entries"]
    for key in ("apply_gpu_ms", "apply_gpu_positions_ms", "frame_ms", "edit_ms"):
        assert row[key] is None or row[key] > 0, key


def test_against_opensubdiv_says_what_to_install(monkeypatch, capsys):
    monkeypatch.setattr(bench.shutil, "which", lambda name: None)
    assert bench.run_bench(None, quick=True, against_opensubdiv=True) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "g++" in err[0] and "apt-get install" in err[0]


def test_cube_sphere_is_a_closed_quad_mesh_with_two_crease_loops():
    n = 6
    mesh = bench.cube_sphere(n)
    assert mesh.num_faces == 6 * n * n and (mesh.face_sizes == 4).all()
    lvl = build_level0(mesh.num_vertices, mesh.face_offsets, mesh.face_indices)
    assert not lvl.edge_is_boundary.any()
    assert mesh.num_vertices - lvl.num_edges + mesh.num_faces == 2          # a sphere
    assert np.sort(np.bincount(mesh.face_indices))[:8].tolist() == [3] * 8   # the cube's corners
    assert len(mesh.crease_edges) == 2 * 4 * n
    assert sorted(set(mesh.crease_sharpness.tolist())) == [2.0, 10.0]


def test_the_loop_case_is_a_closed_triangle_mesh_with_the_same_creases():
    n = 6
    quads, mesh = bench.cube_sphere(n), bench.cube_sphere_triangles(n)
    assert mesh.num_faces == 12 * n * n and (mesh.face_sizes == 3).all()
    lvl = build_level0(mesh.num_vertices, mesh.face_offsets, mesh.face_indices)
    assert not lvl.edge_is_boundary.any()
    assert mesh.num_vertices - lvl.num_edges + mesh.num_faces == 2
    assert np.array_equal(mesh.crease_edges, quads.crease_edges)
    assert np.array_equal(mesh.positions, quads.positions)
    loop = [c for c in bench.bench_cases() if c.scheme == "loop"]
    assert len(loop) == 1 and loop[0].model.startswith("loop_") and (loop[0].mesh().face_sizes == 3).all()


def test_a_loop_case_is_measured_with_loop_tables(tmp_path):
    """bench_case on a small Loop case: every field, and the level-L vertex count Loop gives
    (V + E at each step), not Catmull-Clark's."""
    from viewer.mesh.obj import read_obj, write_obj

    case = bench.Case("loop_small", 1, synthetic=2, scheme="loop")
    path = tmp_path / "loop_small.obj"
    write_obj(case.mesh(), path)
    mesh = read_obj(str(path))
    row = bench.bench_case(case, mesh, path, 1, {}, None)
    lvl = build_level0(mesh.num_vertices, mesh.face_offsets, mesh.face_indices)
    assert row["vertices"] == mesh.num_vertices + lvl.num_edges
    for key in bench.FIELDS[bench.FIELDS.index("refine_build_ms"):]:
        assert row[key] is None or row[key] > 0, key
    assert row["build_ms"] > 0 and row["peak_rss_mb"] > 0
    assert row["scheme"] == "loop"


def test_the_cases_come_from_the_package_or_the_shared_data_not_from_the_tests():
    """catmark_car and catmark_pole360 ship in assets/bench/ (the same bytes as the test data's
    copies); every other file of a case is the bundled model or lies in SHARED_DATA (optional)."""
    for name in ("catmark_car.obj", "catmark_pole360.obj"):
        assert bench.bench_model_path(name).read_bytes() == (TEST_DATA / "opensubdiv-shapes" / name).read_bytes()
    cases = bench.bench_cases()
    assert {"Fandisk4", "RockerArm", "teapot"} <= {c.model for c in cases}
    for case in cases:
        if case.path is not None:
            assert REPO / "tests" not in case.path.parents, case
            assert case.path.parent == bench.bench_model_path("catmark_car.obj").parent or \
                bench.SHARED_DATA in case.path.parents or case.path == bench.default_model_path(), case
    assert all(c.scheme in ("catmark", "loop") for c in cases)


def test_a_missing_shared_case_is_left_out_with_a_note(tmp_path, monkeypatch, capsys):
    absent = tmp_path / "absent" / "suzanne.obj"
    default = bench.bench_cases(quick=True)[0]
    monkeypatch.setattr(bench, "bench_cases", lambda quick=False: [bench.Case("suzanne", 1, absent), default])
    out = tmp_path / "bench.json"
    assert bench.run_bench(str(out), quick=True) == 0
    printed = capsys.readouterr().out
    assert f"left out: suzanne L1 ({absent} not found)" in printed
    assert [c["model"] for c in json.loads(out.read_text())["cases"]] == [default.model]


def test_a_rewritten_case_is_measured_from_an_obj_with_t_tags(tmp_path):
    """A case whose file is not an OBJ with t tags (here an OBJ in the fs/as format) is read and
    written to an OBJ with t tags, which is what the memory probe and OpenSubdiv's tool read."""
    from viewer.mesh.obj import read_obj

    source = tmp_path / "quad.obj"
    source.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\n"
                      "f 1 2 3 4\nf 2 5 6 3\nfs 0 0 0 2\n")     # the shared edge 2-3 of sharpness 2
    written = tmp_path / "out"
    written.mkdir()
    mesh, path = bench.Case("quad", 1, source, rewrite=True).load(written)
    assert path == written / "quad.obj"
    text = path.read_text()
    assert "\nt crease " in text and "\nfs " not in text
    again = read_obj(str(path))
    original = read_obj(str(source))
    assert original.crease_edges.tolist() == [[1, 2]] and original.crease_sharpness.tolist() == [2.0]
    for m in (mesh, again):
        assert np.array_equal(m.positions, original.positions)
        assert np.array_equal(m.face_indices, original.face_indices)
        assert np.array_equal(m.crease_edges, original.crease_edges)
        assert np.array_equal(m.crease_sharpness, original.crease_sharpness)


def _fake_tool(gl_eval_ms, returncode=0):
    """A stand-in for OpenSubdiv's timing tool (nothing compiled): its JSON, or a failure."""
    import subprocess

    calls = []

    def run(args, env):
        calls.append((args, env))
        if returncode:
            return subprocess.CompletedProcess(args, returncode, "", "osd_timing: error: refused")
        data = {"build_ms": 2.0, "eval_ms": 0.5, "opensubdiv": "3.5.0", "full_topology": "--full-topology" in args}
        if "--no-gl" in args:
            data.update(gl_eval_ms=None, gl_note="--no-gl", build_ms=3.0)
        elif gl_eval_ms is None:
            data.update(gl_eval_ms=None, gl_note="no OpenGL 4.3 core context (eglCreateContext failed)")
        else:
            data.update(gl_eval_ms=gl_eval_ms, gl_eval_min_ms=gl_eval_ms - 0.05 * len(calls), gl_renderer="llvmpipe")
        return subprocess.CompletedProcess(args, 0, json.dumps(data), "")
    return run, calls


def _bench_against_fake(tmp_path, monkeypatch, run):
    monkeypatch.setattr(bench, "osd_missing", lambda: None)
    monkeypatch.setattr(bench, "build_osd_tool", lambda: tmp_path / "osd_timing")
    monkeypatch.setattr(bench, "_run_tool", run)
    out = tmp_path / "bench.json"
    assert bench.run_bench(str(out), quick=True, against_opensubdiv=True) == 0
    return json.loads(out.read_text())["cases"][0]


def test_against_opensubdiv_records_its_gl_evaluator_and_its_build_as_users_get_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "12345")
    run, calls = _fake_tool(0.25)
    row = _bench_against_fake(tmp_path, monkeypatch, run)
    assert tuple(row) == bench.FIELDS + bench.OSD_FIELDS
    assert {"osd_gl_eval_ms", "osd_build_as_users_ms"} <= set(bench.OSD_FIELDS)
    assert row["osd_build_ms"] == 2.0 and row["osd_eval_ms"] == 0.5
    assert row["osd_gl_eval_ms"] == 0.25 and row["osd_build_as_users_ms"] == 3.0
    # the rounds in turn: OpenSubdiv's GL evaluation alone (--gl-only), GPU_ROUNDS times, before its
    # full run and its build as users get it; the fastest of its runs and of ours
    rounds, ((first, _), (users, users_env)) = calls[:-2], calls[-2:]
    assert len(rounds) == bench.GPU_ROUNDS and all("--gl-only" in args for args, _ in rounds)
    assert row["osd_gl_eval_min_ms"] == pytest.approx(0.25 - 0.05 * (bench.GPU_ROUNDS + 1))   # (its full run too)
    assert 0 < row["apply_gpu_min_ms"] <= row["apply_gpu_ms"]
    assert "--full-topology" not in first and "--gl-only" not in first
    assert "--full-topology" in users and "--no-gl" in users
    assert not any(k.startswith("MALLOC_") for k in users_env)         # glibc's default heap
    printed = capsys.readouterr().out
    assert "GPU pos / OSD GL" in printed and "OSD as users" in printed and "fastest in turn" in printed


def test_opensubdivs_gl_evaluator_is_null_with_a_note_where_its_context_is_missing(tmp_path, monkeypatch, capsys):
    run, _ = _fake_tool(None)
    row = _bench_against_fake(tmp_path, monkeypatch, run)
    assert row["osd_gl_eval_ms"] is None and row["osd_build_ms"] == 2.0 and row["osd_build_as_users_ms"] == 3.0
    assert row["osd_gl_eval_min_ms"] is None and row["apply_gpu_min_ms"] is None
    assert "eglCreateContext failed" in capsys.readouterr().out


def test_a_failing_opensubdiv_tool_leaves_its_fields_null_not_the_bench(tmp_path, monkeypatch):
    run, _ = _fake_tool(None, returncode=2)
    row = _bench_against_fake(tmp_path, monkeypatch, run)
    assert all(row[k] is None for k in bench.OSD_FIELDS)
    assert row["build_ms"] > 0


def test_the_device_script_measures_the_car_and_writes_its_json(tmp_path, capsys):
    # tools/device/bench.py, the real-GPU run (tools/device/run.sh), on this machine's GPU: one level
    import importlib.util

    script = REPO / "tools" / "device" / "bench.py"
    if not script.exists():
        pytest.skip("tools/ is not in this copy of semisharp")
    spec = importlib.util.spec_from_file_location("device_bench", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--out", str(tmp_path), "--levels", "1", "--repeat", "1"]) == 0
    data = json.loads((tmp_path / "device_bench.json").read_text())
    (row,) = data["rows"]
    assert row["model"] == "catmark_car" and row["level"] == 1 and row["vertices"] > 1642
    assert row["apply_gpu_ms"] > 0 and row["frame_ms"] > 0 and row.get("osd_gl_eval_ms") is None
    assert "catmark_car 1" in capsys.readouterr().out
