"""Outputs are written atomically: nothing half-written, nothing the user had lost."""

from __future__ import annotations

import pytest

from hdgis._atomic import atomic_output
from hdgis.errors import OutputError


def test_success_replaces_target(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with atomic_output(target, overwrite=True) as tmp:
        assert tmp.name == "out.txt" and not tmp.exists()
        tmp.write_text("new")
    assert target.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_failure_keeps_old_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_output(target, overwrite=True) as tmp:
            tmp.write_text("half")
            raise RuntimeError("writer crashed")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_existing_output_needs_overwrite(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(OutputError, match="--overwrite"):
        with atomic_output(target):
            pass
    assert target.read_text() == "old"


@pytest.mark.parametrize("where", ["missing/out.txt", "/proc/out.txt"])
def test_unwritable_places_are_clear_errors(tmp_path, where):
    target = tmp_path / where if not where.startswith("/") else where
    with pytest.raises(OutputError):
        with atomic_output(target):
            pass
