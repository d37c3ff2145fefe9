"""viewer/bench.py: `semisharp bench --quick` runs once here, end to end, and its JSON says what it measured."""

from __future__ import annotations

import json

from viewer import cli


def test_bench_quick_writes_its_table_and_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert cli.main(["bench", "--quick", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "semisharp bench" in printed and "edit: set_plan" in printed
    data = json.loads(out.read_text())
    rows = data["rows"]
    assert len(rows) == 1 and rows[0]["model"].endswith(".obj")
    row = rows[0]
    for key in ("refine_ms", "all_tables_ms", "numpy_frame_ms"):
        assert row[key] > 0, key
    assert row["vertices"] > 0 and row["per_level_nnz"] > 0
    if "unavailable" not in str(row.get("gpu")):
        for key in ("gpu_frame_ms", "edit_ms", "edit_rebuild_ms"):
            assert row[key] > 0, key
