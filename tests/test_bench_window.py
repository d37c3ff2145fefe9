"""viewer/app/bench_window.py's window bench (`semisharp bench --window`): the real viewer loop on Xvfb, one
quick case here, end to end; its JSON has the fields it promises and its phases add up to the
latency it reports.  No timing target is asserted (a test machine's load decides those)."""

from __future__ import annotations

import json

import pytest

from viewer import cli
from viewer.app import bench_window as bench
from viewer.resources import default_model_path

from helpers.viewer import display  # noqa: F401 (fixture)


def test_window_bench_quick_writes_its_table_and_json(display, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(bench, "window_cases", lambda: [("cube_creases", default_model_path())])
    out = tmp_path / "window.json"
    assert cli.main(["bench", "--window", "--quick", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "semisharp bench --window" in printed and "moving" in printed
    data = json.loads(out.read_text())
    assert set(data) == {"machine", "window"}
    rows = data["window"]
    assert [(r["model"], r["level"], r["load"]) for r in rows] == [("cube_creases", 3, "quiet"),
                                                                   ("cube_creases", 3, "loaded")]
    for row in rows:
        assert tuple(row) == bench.WINDOW_FIELDS
        assert row["faces"] > 0 and row["window_edit_ms"] > 0
        assert row["interactive_frame_ms"] > 0 and row["still_frame_ms"] > 0
        ph = row["window_edit_phases"]
        for key in ("request", "queued", "build", "wait", "frame", "frame_sync", "frame_draw", "frame_swap"):
            assert ph[key] >= 0, key
        assert ph["build"] > 0 and ph["frame_draw"] > 0
        # medians of each phase, not of one edit: they add up to about the median latency
        parts = ph["queued"] + ph["build"] + ph["wait"] + ph["frame"]
        assert parts == pytest.approx(ph["total"], rel=0.5)
    # the model was copied into a temporary folder: no recovery file beside the bundled one
    assert not any(p.name.startswith(".") for p in default_model_path().parent.iterdir() if p.suffix != ".md")


def test_the_loaded_runs_have_a_second_process_spinning(monkeypatch):
    spinner = bench.spin_one_core()
    try:
        assert spinner.poll() is None              # running
    finally:
        spinner.terminate()
        spinner.wait(timeout=10)
    assert spinner.returncode is not None


def test_smooth_edges_are_edges_without_sharpness():
    class Doc:
        class edited:
            arrays = {"crease": [0.0, 2.0, 0.0, 0.0, 10.0, 0.0, 0.0]}

    class State:
        doc = Doc

    edges = bench.smooth_edges(State, 3)
    assert len(edges) == 3 and len(set(edges.tolist())) == 3
    assert all(Doc.edited.arrays["crease"][e] == 0.0 for e in edges)
