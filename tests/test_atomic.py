"""viewer/atomic.py: outputs appear whole or not at all."""

from __future__ import annotations

import os

import pytest

from viewer.atomic import atomic_output, write_text_atomic
from viewer.errors import SemisharpError


def test_write_text_atomic_replaces_whole_file(tmp_path):
    out = tmp_path / "a.txt"
    out.write_text("old")
    write_text_atomic(out, "new\nlines\n")
    assert out.read_bytes() == b"new\nlines\n"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_failure_leaves_destination_untouched_and_no_temporary(tmp_path):
    out = tmp_path / "a.png"
    out.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_output(out) as tmp:
            assert tmp.parent == tmp_path and tmp.suffix == ".png" and tmp.exists()
            tmp.write_text("half")
            raise RuntimeError("renderer crashed")
    assert out.read_text() == "old"
    assert os.listdir(tmp_path) == ["a.png"]


def test_new_file_gets_umask_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        write_text_atomic(tmp_path / "b.txt", "x")
    finally:
        os.umask(old)
    assert (tmp_path / "b.txt").stat().st_mode & 0o777 == 0o644


def test_unwritable_destinations_are_one_line_errors(tmp_path):
    with pytest.raises(SemisharpError, match=f"^{tmp_path / 'no' / 'x.txt'}: cannot write: "):
        write_text_atomic(tmp_path / "no" / "x.txt", "x")
    with pytest.raises(SemisharpError, match="is a directory"):
        write_text_atomic(tmp_path, "x")
    assert os.listdir(tmp_path) == []
