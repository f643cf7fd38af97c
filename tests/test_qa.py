"""hdgis qa: each defect made on purpose is found with its check id and nothing else."""

from __future__ import annotations

import math
import warnings

import pytest

from conftest import SAMPLE_DATA, shared_xodr_files
from hdgis.errors import XodrWarning
from hdgis.qa import CHECKS, check_map
from hdgis.qa.testmaps import DEFECTS, KINK as _KINK, make_map

def _check(tmp_path, text: str, name: str = "m.xodr"):
    path = tmp_path / name
    path.write_text(text)
    return check_map(path)


def test_clean_map_has_no_finding(tmp_path):
    report = _check(tmp_path, make_map())
    assert report.findings == []
    assert report.stats["contacts"] == 2  # the road link and A's lane-section boundary


@pytest.mark.parametrize("defect", sorted(DEFECTS))
def test_each_defect_found_with_its_id_and_nothing_else(tmp_path, defect):
    change, expected, road, lane = DEFECTS[defect]
    report = _check(tmp_path, make_map(**change))
    assert {f.id for f in report.findings} == {expected}, report.to_text()
    first = report.findings[0]
    assert (first.road, first.lane) == (road, lane)
    assert first.severity == CHECKS[expected][0] == "error"
    assert report.errors == len(report.findings)


def test_measured_values_at_the_tolerance(tmp_path):
    """The gap and kink values are the ones made, and 0.009 m / 0.0009 rad pass."""
    gap = _check(tmp_path, make_map(b_x=100.3)).findings[0]
    assert gap.value == pytest.approx(0.3, abs=1e-9) and gap.tolerance == 0.01
    assert (gap.x, gap.y) == pytest.approx((100.0, 0.0))
    kink = _check(tmp_path, make_map(**_KINK)).findings[0]
    assert kink.value == pytest.approx(0.002, abs=1e-9)
    assert _check(tmp_path, make_map(b_x=100.009)).findings == []
    assert _check(tmp_path, make_map(b_hdg=0.0009)).findings == []  # borders 5.5 m out: 0.005 m
    lane_gap = _check(tmp_path, make_map(b_lane1=3.3)).findings
    assert sorted(f.lane for f in lane_gap) == ["-1", "-2"]  # lane -2 follows lane -1's border
    assert all(f.value == pytest.approx(0.2, abs=1e-9) for f in lane_gap)
    dip = _check(tmp_path, make_map(a_dip=True)).findings[0]
    assert dip.value == pytest.approx(0.5, abs=0.01) and 60 < dip.s < 80


def test_schema_errors(tmp_path):
    text = make_map().replace('<laneSection s="40">', '<laneSection s="140">').replace('revMinor="6"', 'revMinor="x"')
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)
        report = _check(tmp_path, text)
    assert {"schema.value"} <= set(report.counts())
    assert any("revMinor" in f.message for f in report.findings)
    assert any("laneSection s=140" in f.message for f in report.findings)


def test_sample_town_is_clean():
    assert check_map(SAMPLE_DATA / "town.xodr").findings == []


@pytest.mark.parametrize("path", shared_xodr_files(), ids=lambda p: p.stem)
def test_every_shared_map_runs(path):
    report = check_map(path)
    assert set(report.counts()) <= set(CHECKS)
    assert all(math.isfinite(f.x) == math.isfinite(f.y) for f in report.findings)


def test_cli_exit_status_and_outputs(tmp_path):
    from click.testing import CliRunner

    from hdgis.cli.main import cli

    bad = tmp_path / "bad.xodr"
    bad.write_text(make_map(b_x=100.3))
    good = tmp_path / "good.xodr"
    good.write_text(make_map())
    runner = CliRunner()
    ok = runner.invoke(cli, ["qa", str(good)])
    assert ok.exit_code == 0, ok.output
    out, html = tmp_path / "f.gpkg", tmp_path / "f.html"
    res = runner.invoke(cli, ["qa", str(bad), "-o", str(out), "--html", str(html)])
    assert res.exit_code == 1 and "road.link.gap" in res.output
    import pyogrio

    frame = pyogrio.read_dataframe(out, layer="QaFinding")
    assert frame["CheckID"].tolist() == ["road.link.gap"]
    assert frame.geometry.iloc[0].x == pytest.approx(100.0)
    assert "road.link.gap" in html.read_text()
    again = runner.invoke(cli, ["qa", str(bad), "-o", str(out)])
    assert again.exit_code == 1 and "exists" in again.output  # refused before any work


def test_gpkg_input_schema(tmp_path):
    from hdgis.xodr import convert

    gpkg = convert(SAMPLE_DATA / "town.xodr", tmp_path / "town.gpkg")
    assert check_map(gpkg).findings == []
    import sqlite3

    with sqlite3.connect(gpkg) as con:
        con.execute('ALTER TABLE "Lane" RENAME COLUMN "Type" TO "Kind"')
    report = check_map(gpkg)
    assert report.counts() == {"schema.structure": 1} and "Lane" in report.findings[0].message
