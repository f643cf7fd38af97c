"""An engine bug on a valid map is an internal error (exit 1), never "bad input" (exit 2).

``hdgis/xodr/build.py`` once turned any ValueError, IndexError, KeyError or MemoryError
into an XodrError: a bug looked like a broken map, exited 2, and the fuzz test counted
it as a clean refusal.
"""

from __future__ import annotations

import traceback

import pytest
from click.testing import CliRunner

from hdgis.cli.main import cli, internal_error_message
from hdgis.errors import XodrError
from hdgis.xodr import read_xodr
from hdgis.xodr.road import RoadGeometry
from hdgis.xodr.samples import lane_xml, single_road


def _boom(*args, **kwargs):
    raise ValueError("operands could not be broadcast together with shapes (3,) (4,)")


@pytest.fixture
def valid_map(tmp_path):
    path = tmp_path / "valid.xodr"
    path.write_text(single_road(geometry="<line/>", length=20.0, right=[lane_xml(-1), lane_xml(-2, 2.0)]))
    return path


def test_the_valid_map_converts(valid_map, tmp_path):
    result = CliRunner().invoke(cli, ["-q", "xodr2gpkg", str(valid_map), "-o", str(tmp_path / "ok.gpkg")])
    assert result.exit_code == 0, result.output


def test_an_engine_bug_surfaces_from_the_library_as_itself(valid_map, monkeypatch):
    monkeypatch.setattr(RoadGeometry, "lane_mesh", _boom)
    with pytest.raises(ValueError, match="could not be broadcast") as caught:
        read_xodr(valid_map, engine="native")
    assert not isinstance(caught.value, XodrError)


def test_an_engine_bug_is_exit_1_with_one_line_and_the_traceback_only_with_v(valid_map, tmp_path,
                                                                            monkeypatch):
    monkeypatch.setattr(RoadGeometry, "lane_mesh", _boom)
    out = tmp_path / "out.gpkg"
    result = CliRunner().invoke(cli, ["-q", "xodr2gpkg", str(valid_map), "-o", str(out)])
    assert result.exit_code == 1, result.output
    assert result.stderr.splitlines() == [
        "hdgis: internal error: ValueError: operands could not be broadcast together with shapes (3,) (4,) "
        "(please report it at the hdgis issue tracker; rerun with -v for the traceback)"]
    assert not out.exists()
    verbose = CliRunner().invoke(cli, ["-v", "xodr2gpkg", str(valid_map), "-o", str(out)])
    assert verbose.exit_code == 1
    assert "Traceback (most recent call last)" in verbose.stderr
    assert "in _boom" in verbose.stderr
    assert verbose.stderr.rstrip().splitlines()[-1].startswith("hdgis: internal error: ValueError:")


def test_bad_input_is_still_exit_2(tmp_path):
    path = tmp_path / "bad.xodr"
    path.write_text(single_road(geometry="<line/>", length=10.0)[:300])
    result = CliRunner().invoke(cli, ["xodr2gpkg", str(path), "-o", str(tmp_path / "bad.gpkg")])
    assert result.exit_code == 2
    assert result.stderr.startswith("hdgis: error: ") and "internal error" not in result.stderr


def test_a_long_message_is_kept_to_one_short_line():
    line = internal_error_message(KeyError("x\n" * 500))
    assert "\n" not in line and len(line) < 330


def test_the_fuzz_harness_counts_an_engine_bug_as_a_failure(monkeypatch):
    fuzz = pytest.importorskip("test_xodr_fuzz")
    if not fuzz.FILES:
        pytest.skip("../shared/data/xodr absent")
    monkeypatch.setattr(RoadGeometry, "lane_mesh", _boom)
    outcome, _, error = fuzz.run_one(fuzz.Mutation(fuzz.FILES[0], "drop-attribute", 10**6))
    assert outcome == "failed" and isinstance(error, ValueError), "".join(traceback.format_exception(error))
