"""viewer/cli.py: the semisharp command line (SPEC §7), in a subprocess and in-process with fakes."""

from __future__ import annotations

import argparse
import inspect
import os
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO, TEST_DATA
from viewer import __version__, cli
from viewer.mesh.obj import format_obj, read_obj
from viewer.options import FIELDS, Options
from viewer.resources import default_model_path

SHAPES = TEST_DATA / "opensubdiv-shapes"


def run(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    env.pop("SEMISHARP_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "viewer", *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=60)


def assert_user_error(proc, *fragments):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("semisharp: ") and "Traceback" not in proc.stderr
    for fragment in fragments:
        assert str(fragment) in lines[0]


# ---------------------------------------------------------------------------------------------
# subprocess: what a user sees

def test_version():
    proc = run("--version")
    assert proc.returncode == 0 and proc.stdout == f"semisharp {__version__}\n"


def test_help_names_every_command():
    proc = run("--help")
    assert proc.returncode == 0
    for command in ("view", "render", "refine", "convert", "figures", "metrics", "bench"):
        assert command in proc.stdout
        sub = run(command, "--help")
        assert sub.returncode == 0 and f"usage: semisharp {command}" in sub.stdout


def _subparsers():
    parser = cli.build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def test_every_option_help_names_its_values_and_default():
    for name, sub in _subparsers().items():
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction) or not action.option_strings:
                continue
            text = action.help or ""
            assert "default" in text or "(required)" in text, (name, action.option_strings)
            if action.metavar and str(action.metavar).startswith("{"):
                for value in str(action.metavar)[1:-1].split(","):
                    assert value in text, (name, action.option_strings, value)


def _action(sub, flag):
    return next(a for a in sub._actions if flag in a.option_strings)


@pytest.mark.parametrize("command", ["view", "render", "refine"])
def test_every_described_option_is_in_the_help_of_its_commands(command):
    """Flag, metavar, allowed values and default of every field of Options come from its description."""
    sub = _subparsers()[command]
    flags = {flag for a in sub._actions for flag in a.option_strings}
    for f in FIELDS:
        if not f.takes(command):
            if f.name != "normals":         # refine's --normals is its own (what it writes)
                assert f.flag not in flags, (command, f.flag)
            continue
        action = _action(sub, f.flag)
        assert action.dest == f.name and action.default is None
        assert action.help.startswith(f.help)
        if f.kind == "choice":
            assert action.metavar == "{" + ",".join(f.choices) + "}"
        else:
            assert f.values_text() in action.help
        if command in f.required_for:
            assert action.required and action.help.endswith("(required)")
        else:
            assert not action.required and action.help.endswith(f"(default: {f.default_text(command)})")


def _flat(text):
    return " ".join(text.split())


@pytest.mark.parametrize("command", ["view", "render", "refine"])
def test_help_shows_every_option_with_its_values_and_default(command):
    proc = run(command, "--help")
    assert proc.returncode == 0
    text = _flat(proc.stdout)
    for f in FIELDS:
        if not f.takes(command):
            continue
        if f.kind == "choice":
            assert f"{f.flag} {{{','.join(f.choices)}}}" in text, f.flag
            for choice in f.choices:
                assert choice in f.help
        elif f.kind == "bool":           # --wireframe, --no-wireframe
            assert f"{f.flag}, --no-{f.flag[2:]}" in text and f.values_text() in text, f.flag
        else:
            assert f"{f.flag} {f.cli_metavar()}" in text and f.values_text() in text, f.flag
        default = "(required)" if command in f.required_for else f"(default: {f.default_text(command)})"
        assert _flat(f.cli_help(command)) in text and _flat(f.cli_help(command)).endswith(default), f.flag


def test_command_dependent_defaults():
    help_of = {name: sub for name, sub in _subparsers().items()}
    assert _action(help_of["refine"], "--positions").help.endswith("(default: level)")
    assert _action(help_of["render"], "--positions").help.endswith("(default: limit)")
    assert _action(help_of["view"], "--positions").help.endswith("(default: limit)")
    assert _action(help_of["refine"], "--level").required
    assert not _action(help_of["view"], "--level").required
    assert "--mode" not in {flag for a in help_of["refine"]._actions for flag in a.option_strings}
    args = cli.build_parser().parse_args(["refine", "m.obj", "--level", "2", "-o", "x.obj"])
    assert cli.options_from_args(args) == Options.create(level=2, positions="level")
    args = cli.build_parser().parse_args(["render", "m.obj", "-o", "x.png", "--p", "2", "--variant", "A"])
    assert cli.options_from_args(args) == Options.create(p=2.0, variant="A", positions="limit")


def test_help_keeps_hyphenated_values_whole():
    text = run("refine", "--help").stdout
    for value in ("ev-bilinear", "inverse-limit", "edge-and-corner", "one-ring"):
        assert all(not line.rstrip().endswith(value.split("-")[0] + "-") for line in text.splitlines()), value


def test_convert_writes_the_same_as_write_obj(tmp_path):
    src = SHAPES / "catmark_hole_test2.obj"
    out = tmp_path / "out.obj"
    proc = run("convert", src, "-o", out)
    assert proc.returncode == 0 and proc.stderr == ""
    assert out.read_text() == format_obj(read_obj(src))
    assert os.listdir(tmp_path) == ["out.obj"]


def test_convert_fs_sidecar_to_t_tags(tmp_path):
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    (tmp_path / "m.sharp").write_text("fs 2 0 0 0\n")     # s1 is the edge v(n-2)v(n-1): (2, 3)
    proc = run("convert", tmp_path / "m.obj", "-o", tmp_path / "t.obj")
    assert proc.returncode == 0
    assert "t crease 2/1/0 2 3 2\n" in (tmp_path / "t.obj").read_text()


def test_convert_paper_model(tmp_path, shared_dir):
    src = shared_dir / "data" / "paper-models" / "cube2.obj"
    out = tmp_path / "cube2.obj"
    assert run("convert", src, "-o", out).returncode == 0
    assert out.read_text().count("t crease 2/1/0") == 7


def test_missing_input(tmp_path):
    out = tmp_path / "out.obj"
    proc = run("convert", tmp_path / "nope.obj", "-o", out)
    assert_user_error(proc, tmp_path / "nope.obj", "no such file")
    assert not out.exists()


def test_parse_error_names_file_and_line_and_leaves_no_output(tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 7\n")
    out = tmp_path / "out.obj"
    out.write_text("precious")
    proc = run("convert", bad, "-o", out)
    assert_user_error(proc, f"{bad}:4:", "out of range")
    assert out.read_text() == "precious"
    assert sorted(os.listdir(tmp_path)) == ["bad.obj", "out.obj"]


@pytest.mark.parametrize("args,fragments", [
    (["refine", "{mesh}", "--level", "2", "-o", "{out}", "--variant", "C"], ["--variant", "A, B"]),
    (["refine", "{mesh}", "--level", "2", "-o", "{out}", "--shading-level", "3"], ["--shading-level 3", "<= --level 2"]),
    (["refine", "{mesh}", "--level", "9", "-o", "{out}"], ["--level", "to 8"]),
    (["refine", "{mesh}", "--level", "two", "-o", "{out}"], ["--level", "invalid int"]),
    (["refine", "{mesh}", "-o", "{out}"], ["required", "--level"]),
    (["refine", "{mesh}", "--level", "1", "-o", "{out}", "--backend", "tpu"], ["--backend", "cpu"]),
    (["refine", "{mesh}", "--level", "1", "-o", "{out}", "--p", "nan"], ["--p"]),
    (["refine", "{mesh}", "--level", "1", "-o", "{out}", "--weights", "most"], ["--weights", "one-ring"]),
    (["render", "{mesh}", "-o", "{out}", "--size", "big"], ["--size", "WxH"]),
    (["render", "{mesh}", "-o", "{out}", "--view", "10,100"], ["--view", "-90 to 90"]),
    (["render", "{mesh}", "-o", "{out}", "--mode", "x-ray"], ["--mode", "isophotes"]),
    (["convert", "{mesh}"], ["required", "-o"]),
    (["frobnicate"], ["invalid choice", "convert"]),
    ([], ["required", "COMMAND"]),
    (["convert", "{mesh}", "-o", "{out}", "--levl", "2"], ["unrecognized", "--levl"]),
    (["render", "{mesh}", "-o", "{out}", "--variant", "b"], ["option variant (--variant): invalid value 'b'; allowed: A, B"]),
    (["render", "{mesh}", "-o", "{out}", "--level", "3", "--shading-level", "4"],
     ["option shading_level (--shading-level): --shading-level 4 must be <= --level 3"]),
    (["render", "{mesh}", "-o", "{out}", "--isophote-frequency", "0"],
     ["option isophote_frequency (--isophote-frequency): 0.0 is not a finite number > 0"]),
    (["refine", "{mesh}", "--level", "1", "-o", "{out}", "--boundary", "all"],
     ["option boundary (--boundary)", "edge-only, edge-and-corner, none"]),
    (["bench", "--quick=yes"], ["--quick", "ignored explicit argument"]),
])
def test_bad_arguments_are_one_line(tmp_path, args, fragments):
    out = tmp_path / "out.file"
    mesh = SHAPES / "catmark_cube.obj"
    proc = run(*[a.format(mesh=mesh, out=out) for a in args])
    assert_user_error(proc, *fragments)
    assert not out.exists()


def test_unwritable_outputs(tmp_path):
    mesh = SHAPES / "catmark_cube.obj"
    assert_user_error(run("convert", mesh, "-o", tmp_path / "missing" / "x.obj"), "missing", "cannot write")
    assert_user_error(run("convert", mesh, "-o", tmp_path), "is a directory")
    assert os.listdir(tmp_path) == []


def test_refine_end_to_end(tmp_path):
    out, limit = tmp_path / "cube.obj", tmp_path / "cube.txt"
    proc = run("refine", default_model_path(), "--level", "1", "-o", out, "--limit", limit, "--normals", "blended")
    assert proc.returncode == 0, proc.stderr
    lines = out.read_text().splitlines()
    assert sum(l.startswith("v ") for l in lines) == 26 and sum(l.startswith("f ") for l in lines) == 24
    assert sum(l.startswith("vn ") for l in lines) == 96 and lines[-1].count("//") == 4
    rows = [r.split() for r in limit.read_text().splitlines()]
    assert len(rows) == 26 and all(len(r) == 8 for r in rows)
    normals = np.array([[float(v) for v in r[3:6]] for r in rows])
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)
    assert {int(r[7]) for r in rows} <= {0, 1, 2, 3}


def test_refine_error_from_the_subdivider_is_one_line(tmp_path):
    bowtie = tmp_path / "fan.obj"       # a fan with one face given twice: edges with three faces
    bowtie.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 4 5\nf 1 3 4\nf 1 5 2\n"
                      "f 1 2 3\n")
    out = tmp_path / "out.obj"
    proc = run("refine", bowtie, "--level", "1", "-o", out)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert str(bowtie) in proc.stderr and not out.exists()


# ---------------------------------------------------------------------------------------------
# in-process, with fakes for the layers other modules provide

def _fake_result(with_normals=True):
    positions = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.1, 1.0, 0.0]])
    return types.SimpleNamespace(
        positions=positions, limit_positions=positions * 0.5,
        limit_normals=np.tile([0.0, 0.0, 1.0], (4, 1)), vertex_sectors=np.array([0, 2, 0, 0]),
        rules=np.array([0, 2, 3, 1]), face_offsets=np.array([0, 3, 6]), face_indices=np.array([0, 1, 2, 0, 2, 3]),
        corner_normals=np.tile([0.0, 0.6, 0.8], (6, 1)) if with_normals else None)


@pytest.fixture
def fake_api(monkeypatch):
    """viewer.api replaced by a fake with the same signature: refine(mesh, options, normals, backend)."""
    calls = []

    def refine(mesh, options, normals=None, backend="cpu"):
        calls.append((mesh, options, normals, backend))
        if mesh.num_faces == 1:
            from viewer.errors import SemisharpError
            raise SemisharpError("non-manifold edge", mesh.source)
        return _fake_result(with_normals=normals is not None)

    module = types.ModuleType("viewer.api")
    module.refine = refine
    monkeypatch.setitem(sys.modules, "viewer.api", module)
    return calls


def test_refine_writes_obj_and_limit(tmp_path, fake_api, capsys):
    out, limit = tmp_path / "r.obj", tmp_path / "r.txt"
    mesh = SHAPES / "catmark_cube.obj"
    assert cli.main(["refine", str(mesh), "--level", "2", "-o", str(out), "--limit", str(limit),
                     "--crease-method", "chaikin", "--shading-level", "2"]) == 0
    (_, options, normals, backend), = fake_api
    assert options == Options.create(level=2, crease_method="chaikin", shading_level=2, positions="level")
    assert (normals, backend) == (None, "cpu")
    lines = out.read_text().splitlines()
    assert lines[0].startswith("# semisharp")
    assert lines[1:] == ["v 0.0 0.0 0.0", "v 1.0 0.0 0.0", "v 1.0 1.0 0.0", "v 0.1 1.0 0.0", "f 1 2 3", "f 1 3 4"]
    assert limit.read_text().splitlines() == [
        "0.0 0.0 0.0 0.0 0.0 1.0 0 0", "0.5 0.0 0.0 0.0 0.0 1.0 2 2", "0.5 0.5 0.0 0.0 0.0 1.0 0 3",
        "0.05 0.5 0.0 0.0 0.0 1.0 0 1"]
    assert capsys.readouterr().err == ""


def test_refine_limit_positions_and_normals(tmp_path, fake_api):
    out = tmp_path / "r.obj"
    assert cli.main(["refine", str(SHAPES / "catmark_cube.obj"), "--level", "1", "-o", str(out),
                     "--positions", "limit", "--normals", "limit"]) == 0
    lines = out.read_text().splitlines()
    assert "v 0.05 0.5 0.0" in lines
    assert lines.count("vn 0.0 0.6 0.8") == 6 and lines[-1] == "f 1//4 3//5 4//6"
    assert fake_api[0][1].normals == "limit" and fake_api[0][2:] == ("limit", "cpu")


def test_refine_gpu_backend_is_passed_on(tmp_path, fake_api):
    assert cli.main(["refine", str(SHAPES / "catmark_cube.obj"), "--level", "1", "-o", str(tmp_path / "r.obj"),
                     "--backend", "gpu"]) == 0
    assert fake_api[0][3] == "gpu"


def test_refine_errors_leave_no_output(tmp_path, fake_api, capsys):
    out, limit = tmp_path / "r.obj", tmp_path / "r.txt"
    one_face = tmp_path / "tri.obj"
    one_face.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert cli.main(["refine", str(one_face), "--level", "1", "-o", str(out), "--limit", str(limit)]) == 2
    assert capsys.readouterr().err == f"semisharp: {one_face}: non-manifold edge\n"
    assert os.listdir(tmp_path) == ["tri.obj"]


@pytest.mark.parametrize("command,module", [
    (["render", str(SHAPES / "catmark_cube.obj"), "-o", "{tmp}/x.png"], "viewer.api"),
    (["bench"], "viewer.bench"),
    (["refine", str(SHAPES / "catmark_cube.obj"), "--level", "1", "-o", "{tmp}/x.obj"], "viewer.api"),
])
def test_commands_not_built_yet_say_so(tmp_path, monkeypatch, capsys, command, module):
    monkeypatch.setitem(sys.modules, module, None)     # makes the import fail as if the module were absent
    assert cli.main([a.format(tmp=tmp_path) for a in command]) == 2
    assert capsys.readouterr().err == f"semisharp: {command[0]} is not available in this build\n"
    assert os.listdir(tmp_path) == []


def test_view_without_a_display_is_one_line_and_exit_2(monkeypatch, capsys):
    """The window needs a display; without one view says where to go instead (no window opened)."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert cli.main(["view", "--level", "2"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1 and captured.err.startswith("semisharp: ")
    assert "semisharp render" in captured.err and "xvfb-run" in captured.err


def test_missing_third_party_module_is_named(tmp_path, monkeypatch, capsys):
    class NoGlfw:
        """An import of viewer.figures that fails inside, as where glfw is not installed."""

        @staticmethod
        def find_spec(name, path=None, target=None):
            if name == "viewer.figures":
                raise ModuleNotFoundError("No module named 'glfw'", name="glfw")
            return None

    monkeypatch.delitem(sys.modules, "viewer.figures", raising=False)
    monkeypatch.setattr(sys, "meta_path", [NoGlfw, *sys.meta_path])
    assert cli.main(["figures", "-o", str(tmp_path / "figs")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("semisharp: figures needs the Python module 'glfw'") and err.count("\n") == 1


def test_a_failing_import_inside_a_layer_is_an_internal_error(tmp_path, monkeypatch, capsys):
    """A name missing inside the layer's own imports is a bug, not a command missing from the build."""
    class Broken:
        @staticmethod
        def find_spec(name, path=None, target=None):
            if name == "viewer.figures":
                raise ImportError("cannot import name 'gone' from 'viewer.errors'", name="viewer.errors")
            return None

    monkeypatch.delitem(sys.modules, "viewer.figures", raising=False)
    monkeypatch.setattr(sys, "meta_path", [Broken, *sys.meta_path])
    monkeypatch.delenv("SEMISHARP_DEBUG", raising=False)
    assert cli.main(["figures", "-o", str(tmp_path / "figs")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("semisharp: internal error: ImportError: cannot import name 'gone'") and err.count("\n") == 1


@pytest.fixture
def fake_window(monkeypatch):
    """viewer.app.window replaced by a fake run_viewer that records its calls and, when asked, saves
    a screenshot; ``fake_window.rc`` is what it returns."""
    record = types.SimpleNamespace(calls=[], rc=0)

    def run_viewer(path, options, size=(1280, 800), frames=None, screenshot=None, cage=False):
        record.calls.append(dict(path=path, options=options, size=size, frames=frames, screenshot=screenshot,
                                 cage=cage))
        if screenshot is not None and record.rc == 0:
            Path(screenshot).write_bytes(b"\x89PNG window")
        return record.rc

    monkeypatch.setitem(sys.modules, "viewer.app.window", types.SimpleNamespace(run_viewer=run_viewer))
    return record


def test_view_dispatch_uses_the_bundled_model_by_default(fake_window):
    assert cli.main(["view"]) == 0
    assert cli.main(["view", "other.obj", "--level", "4", "--mode", "isophotes", "--darts", "sharp"]) == 0
    first, second = fake_window.calls
    assert first == dict(path=str(default_model_path()), options=Options.create(positions="limit"),
                         size=(1280, 800), frames=None, screenshot=None, cage=False)
    assert second["path"] == "other.obj"
    assert second["options"] == Options.create(level=4, mode="isophotes", darts="sharp")


def test_view_window_arguments_are_passed_on(tmp_path, fake_window):
    shot = tmp_path / "shot.png"
    assert cli.main(["view", "--size", "640x360", "--frames", "3", "--screenshot", str(shot), "--cage"]) == 0
    (call,) = fake_window.calls
    assert (call["size"], call["frames"], call["cage"]) == ((640, 360), 3, True)
    # written through a temporary file beside the destination, then renamed
    assert call["screenshot"] != str(shot) and Path(call["screenshot"]).parent == tmp_path
    assert call["screenshot"].endswith(".png")
    assert shot.read_bytes() == b"\x89PNG window" and os.listdir(tmp_path) == ["shot.png"]


def test_view_screenshot_is_checked_before_the_window_opens(tmp_path, fake_window, capsys):
    assert cli.main(["view", "--frames", "1", "--screenshot", str(tmp_path / "missing" / "s.png")]) == 2
    assert cli.main(["view", "--frames", "1", "--screenshot", str(tmp_path)]) == 2
    assert cli.main(["view", "--screenshot", str(tmp_path / "s.png")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert "missing" in err[0] and "cannot write" in err[0]
    assert "is a directory" in err[1]
    assert err[2] == "semisharp: --screenshot needs --frames N: the picture saved is the last frame's"
    assert fake_window.calls == [] and os.listdir(tmp_path) == []


def test_view_failing_leaves_no_screenshot(tmp_path, fake_window, capsys):
    shot = tmp_path / "s.png"
    shot.write_bytes(b"precious")
    fake_window.rc = 3                    # the viewer failed: its status is returned, nothing replaced
    assert cli.main(["view", "--frames", "2", "--screenshot", str(shot)]) == 3
    assert shot.read_bytes() == b"precious" and os.listdir(tmp_path) == ["s.png"]
    sys.modules["viewer.app.window"].run_viewer = lambda *a, **kw: 0      # succeeds, saves nothing
    assert cli.main(["view", "--frames", "2", "--screenshot", str(shot)]) == 2
    assert capsys.readouterr().err == f"semisharp: {shot}: the viewer saved no screenshot\n"
    assert shot.read_bytes() == b"precious" and os.listdir(tmp_path) == ["s.png"]


@pytest.mark.parametrize("args,fragments", [
    (["--frames", "0"], ["--frames", "positive integer", "'0'"]),
    (["--frames", "-2"], ["--frames", "positive integer"]),
    (["--frames", "many"], ["--frames", "positive integer", "'many'"]),
    (["--size", "1280"], ["--size", "WxH"]),
    (["--size", "0x10"], ["--size", "1-16384"]),
    (["--level", "0"], ["option level (--level)", "from 1 to 8"]),
    (["--level", "2", "--weights-level", "3"], ["option weights_level (--weights-level)", "<= --level 2"]),
])
def test_view_bad_arguments(fake_window, capsys, args, fragments):
    assert cli.main(["view", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("semisharp: ")
    for fragment in fragments:
        assert fragment in err
    assert fake_window.calls == []


def test_view_without_the_window_module_says_so_and_writes_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "viewer.app.window", None)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["view", "--frames", "1", "--screenshot", str(tmp_path / "s.png")]) == 2
    assert capsys.readouterr().err == "semisharp: view is not available in this build\n"
    assert os.listdir(tmp_path) == []


def test_render_dispatch_writes_through_a_temporary_file(tmp_path, monkeypatch):
    seen = {}

    def render_to_png(mesh, options, out, size, view, cage):
        seen.update(mesh=mesh, options=options, out=out, size=size, view=view, cage=cage)
        Path(out).write_bytes(b"\x89PNG fake")

    monkeypatch.setattr("viewer.api.render_to_png", render_to_png)
    out = tmp_path / "pic.png"
    assert cli.main(["render", str(SHAPES / "catmark_cube.obj"), "-o", str(out), "--size", "320x200",
                     "--view", "-45,30.5", "--cage", "--normals", "limit", "--weights-level", "0"]) == 0
    assert out.read_bytes() == b"\x89PNG fake" and os.listdir(tmp_path) == ["pic.png"]
    assert seen["out"] != str(out) and Path(seen["out"]).parent == tmp_path and seen["out"].endswith(".png")
    assert (seen["size"], seen["view"], seen["cage"]) == ((320, 200), (-45.0, 30.5), True)
    assert seen["options"] == Options.create(normals="limit", weights_level=0)
    assert seen["mesh"].num_faces == 6


def test_render_failure_leaves_no_file(tmp_path, monkeypatch, capsys):
    def render_to_png(mesh, options, out, size, view, cage):
        Path(out).write_bytes(b"half")
        raise RuntimeError("EGL exploded")

    monkeypatch.setattr("viewer.api.render_to_png", render_to_png)
    assert cli.main(["render", str(SHAPES / "catmark_cube.obj"), "-o", str(tmp_path / "p.png")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("semisharp: internal error: RuntimeError: EGL exploded") and err.count("\n") == 1
    assert os.listdir(tmp_path) == []


def test_figures_and_bench_dispatch(tmp_path, monkeypatch):
    seen = []
    monkeypatch.setitem(sys.modules, "viewer.figures", types.SimpleNamespace(
        make_figures=lambda out, only=None, size=None: seen.append(out)))

    def run_bench(path, quick=False, against_opensubdiv=False):
        seen.append((path, quick, against_opensubdiv))
        if path:
            Path(path).write_text("{}")

    monkeypatch.setitem(sys.modules, "viewer.bench", types.SimpleNamespace(run_bench=run_bench))
    assert cli.main(["figures", "-o", str(tmp_path / "figs")]) == 0
    assert cli.main(["bench"]) == 0
    assert cli.main(["bench", "--json", str(tmp_path / "b.json")]) == 0
    assert cli.main(["bench", "--quick", "--against-opensubdiv"]) == 0
    assert seen[0] == str(tmp_path / "figs")
    assert seen[1] == (None, False, False) and seen[3] == (None, True, True)
    assert seen[2][1:] == (False, False) and Path(seen[2][0]).parent == tmp_path
    assert (tmp_path / "b.json").read_text() == "{}" and os.listdir(tmp_path) == ["b.json"]


def test_bench_passes_its_flags_as_keywords(monkeypatch):
    """run_bench is called as run_bench(json_path, quick=..., against_opensubdiv=...)."""
    seen = []
    monkeypatch.setitem(sys.modules, "viewer.bench", types.SimpleNamespace(
        run_bench=lambda path, *, quick, against_opensubdiv: seen.append((path, quick, against_opensubdiv))))
    assert cli.main(["bench", "--quick"]) == 0
    assert seen == [(None, True, False)]


def test_refine_interface_matches_the_api():
    """The fake above has the real api's signature."""
    from viewer import api
    assert list(inspect.signature(api.refine).parameters) == ["mesh", "options", "normals", "backend"]


def test_refine_failing_on_the_limit_file_leaves_no_obj(tmp_path, capsys):
    out = tmp_path / "x.obj"
    assert cli.main(["refine", str(SHAPES / "catmark_cube.obj"), "--level", "1", "-o", str(out),
                     "--limit", str(tmp_path / "missing" / "l.txt")]) == 2
    assert "missing" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []
    assert cli.main(["refine", str(SHAPES / "catmark_cube.obj"), "--level", "1", "-o", str(out),
                     "--limit", str(out)]) == 2
    assert "two outputs" in capsys.readouterr().err and os.listdir(tmp_path) == []


def test_figures_flags_reach_make_figures(tmp_path, monkeypatch, capsys):
    seen = []
    monkeypatch.setitem(sys.modules, "viewer.figures", types.SimpleNamespace(
        make_figures=lambda out, only=None, size=None: seen.append((out, only, size))))
    assert cli.main(["figures", "-o", str(tmp_path), "--only", "3", "--size", "200x150"]) == 0
    assert cli.main(["figures", "-o", str(tmp_path)]) == 0
    assert seen == [(str(tmp_path), 3, (200, 150)), (str(tmp_path), None, (400, 300))]
    for bad, fragment in ((["--only", "6"], "--only: expected a figure number 1-5"),
                          (["--only", "x"], "--only: expected a figure number 1-5"),
                          (["--size", "0x10"], "--size: expected WxH")):
        assert cli.main(["figures", "-o", str(tmp_path), *bad]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and fragment in err, err
    assert len(seen) == 2


def test_metrics_takes_the_shared_options_and_writes_json_atomically(tmp_path, monkeypatch, capsys):
    seen = []

    def run_metrics(mesh, options, json_path):
        seen.append((mesh, options, json_path))
        if json_path:
            Path(json_path).write_text("{}")

    monkeypatch.setitem(sys.modules, "viewer.metrics", types.SimpleNamespace(run_metrics=run_metrics))
    mesh = str(SHAPES / "catmark_cube.obj")
    assert cli.main(["metrics", mesh, "--level", "2", "--variant", "A", "--darts", "sharp"]) == 0
    assert seen[0][0] == mesh and seen[0][2] is None
    assert seen[0][1] == Options.create(level=2, variant="A", darts="sharp")
    assert cli.main(["metrics", mesh, "--json", str(tmp_path / "m.json")]) == 0
    assert (tmp_path / "m.json").read_text() == "{}" and os.listdir(tmp_path) == ["m.json"]
    assert cli.main(["metrics", mesh, "--variant", "C"]) == 2
    assert capsys.readouterr().err == "semisharp: option variant (--variant): invalid value 'C'; allowed: A, B\n"
    assert cli.main(["metrics", mesh, "--positions", "level"]) == 2   # positions do not change the normals
    assert len(seen) == 2
    flags = {a.option_strings[0] for a in _subparsers()["metrics"]._actions if a.option_strings}
    shared = {f.flag for f in FIELDS if f.commands == "shared" and f.name != "positions"}
    assert shared <= flags and "--mode" not in flags and "--positions" not in flags


@pytest.mark.parametrize("command, out", [
    (["render", "{mesh}", "-o", "{out}", "--size", "32x24"], "picture.jpg"),
    (["render", "{mesh}", "-o", "{out}", "--size", "32x24"], "picture"),
    (["convert", "{mesh}", "-o", "{out}"], "mesh.txt"),
    (["convert", "{mesh}", "-o", "{out}"], "mesh.usdz"),
    (["view", "{mesh}", "--frames", "1", "--screenshot", "{out}"], "shot.jpg"),
])
def test_an_output_suffix_the_command_cannot_write_is_refused_before_any_work(tmp_path, command, out):
    """One line naming the file, exit 2, nothing written (the mesh is not even read: a missing mesh
    would give another error)."""
    target = tmp_path / out
    args = [a.format(mesh=tmp_path / "missing.obj", out=target) for a in command]
    result = subprocess.run([sys.executable, "-m", "viewer", *args], capture_output=True, text=True,
                            env={**os.environ, "DISPLAY": ""})
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and str(target) in lines[0] and "cannot write" in lines[0], lines
    assert "Traceback" not in result.stderr and not target.exists()
    assert not list(tmp_path.iterdir())
