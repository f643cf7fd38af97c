"""``hdgis info`` and hdgis.info.describe on GeoPackage, OpenDRIVE and LAS/LAZ."""

from __future__ import annotations

import json
from pathlib import Path

import geopandas as gpd
import numpy as np
import pyproj
import pytest
import shapely
from click.testing import CliRunner

from hdgis.catalog import load_catalog
from hdgis.cli.main import cli
from hdgis.errors import InputError, XodrError, XodrWarning
from hdgis.info import describe
from hdgis.lasio import PointCloud, write_cloud

from conftest import REFERENCE_XODR, SHARED_XODR

XODR = """<?xml version="1.0"?>
<OpenDRIVE>
  <header revMajor="1" revMinor="6" name="tiny" vendor="hdgis">
    <geoReference><![CDATA[+proj=utm +zone=32 +ellps=GRS80 +units=m +no_defs]]></geoReference>
    <offset x="100" y="200" z="0" hdg="0"/>
  </header>
  <road id="1" length="10" junction="-1">
    <planView><geometry s="0" x="0" y="0" hdg="0" length="10"><line/></geometry></planView>
    <lanes><laneSection s="0"><center><lane id="0" type="none"/></center></laneSection></lanes>
    <objects><object id="o1" s="1" t="2" type="pole"/><object id="o2" s="2" t="2" type="tree"/></objects>
    <signals><signal id="s1" s="3" t="-2"/></signals>
  </road>
  <road id="2" length="5.5" junction="9">
    <planView><geometry s="0" x="0" y="0" hdg="0" length="5.5"><arc curvature="0.1"/></geometry></planView>
  </road>
  <junction id="9"/>
</OpenDRIVE>
"""


@pytest.fixture
def tiny_xodr(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.xodr"
    path.write_text(XODR)
    return path


@pytest.fixture
def tiny_gpkg(tmp_path: Path) -> Path:
    path = tmp_path / "t.gpkg"
    tri = shapely.MultiPolygon([shapely.Polygon([(0, 0, 1), (4, 0, 1), (0, 3, 1)])])
    gpd.GeoDataFrame({"LaneID": np.array([-1, 1], np.int32), "Type": ["driving", "sidewalk"]},
                     geometry=[tri, shapely.affinity.translate(tri, 10, 20)],
                     crs="EPSG:25832").to_file(path, layer="Lane", driver="GPKG")
    gpd.GeoDataFrame({"ID": ["1"]}, geometry=[shapely.LineString([(0, 0, 0), (1, 1, 0)])],
                     crs="EPSG:25832").to_file(path, layer="ReferenceLine", driver="GPKG")
    return path


@pytest.fixture
def tiny_laz(tmp_path: Path) -> Path:
    catalog = load_catalog()
    rng = np.random.default_rng(0)
    xyz = rng.random((500, 3)) * 10 + [500_000, 5_400_000, 50]
    classification = np.repeat(np.array([9, 11, 64], np.uint8), [100, 150, 250])
    class_id = np.repeat(np.array([-1, 0], np.int16), [200, 300])
    path = tmp_path / "c.laz"
    write_cloud(path, PointCloud(xyz, {"classification": classification, "class_id": class_id},
                                 pyproj.CRS("EPSG:25832")), class_table=catalog.lookup_table())
    return path


def test_describe_gpkg(tiny_gpkg: Path) -> None:
    summary = describe(tiny_gpkg)
    assert summary["format"] == "GeoPackage"
    by_name = {layer["name"]: layer for layer in summary["layers"]}
    lane = by_name["Lane"]
    assert lane["features"] == 2
    assert lane["geometry_type"] == "MultiPolygon Z"
    assert lane["crs"]["epsg"] == 25832
    assert lane["bounds"] == [0.0, 0.0, 14.0, 23.0]
    assert by_name["ReferenceLine"]["geometry_type"] == "LineString Z"


def test_describe_xodr(tiny_xodr: Path) -> None:
    summary = describe(tiny_xodr)
    assert summary["format"] == "OpenDRIVE"
    assert summary["revision"] == "1.6"
    assert summary["header"]["name"] == "tiny"
    assert summary["counts"] == {"roads": 2, "junctions": 1, "objects": 2, "signals": 1,
                                 "lane_sections": 1}
    assert summary["total_road_length_m"] == 15.5
    assert summary["planview_geometry"] == {"arc": 1, "line": 1}
    assert summary["geo_reference"].startswith("+proj=utm +zone=32")
    assert summary["crs"]["name"]
    assert summary["offset"] == {"x": "100", "y": "200", "z": "0", "hdg": "0"}
    assert "layers" not in summary


def test_describe_bad_xodr_is_located(tmp_path: Path) -> None:
    bad = tmp_path / "bad.xodr"
    bad.write_text("<OpenDRIVE>\n<road>")
    with pytest.raises(XodrError, match=r"bad.xodr:2:\d+:"):
        describe(bad)


def test_describe_las(tiny_laz: Path) -> None:
    summary = describe(tiny_laz)
    assert summary["format"] == "LAZ" and summary["points"] == 500
    assert summary["crs"]["epsg"] == 25832
    assert "class_id" in summary["extra_dimensions"]
    lo, hi = summary["bounds"]["min"], summary["bounds"]["max"]
    assert 500_000 <= lo[0] < hi[0] <= 500_010
    histogram = {row["code"]: (row["name"], row["points"]) for row in summary["classification"]}
    assert histogram[9] == ("water", 100)  # a standard code no class of the catalog has
    assert histogram[64] == ("roadmark", 250)  # named from the file's lookup VLR / catalog
    assert {row["id"]: (row["name"], row["points"]) for row in summary["class_id"]} == {
        -1: ("unknown", 200), 0: ("roadmark", 300)}


def test_describe_refuses_unknown_and_missing(tmp_path: Path) -> None:
    other = tmp_path / "x.csv"
    other.write_text("a,b\n")
    with pytest.raises(InputError, match="unknown kind"):
        describe(other)
    with pytest.raises(InputError, match="no such file"):
        describe(tmp_path / "nope.gpkg")
    corrupt = tmp_path / "bad.laz"
    corrupt.write_bytes(b"not a las file")
    with pytest.raises(InputError, match="not a readable LAS"):
        describe(corrupt)


def test_cli_info_text_and_json(tiny_gpkg: Path, tiny_xodr: Path, tiny_laz: Path) -> None:
    runner = CliRunner()
    result = runner.invoke(cli, ["info", str(tiny_gpkg)])
    assert result.exit_code == 0, result.output
    assert "Lane" in result.output and "MultiPolygon Z" in result.output
    assert "EPSG:25832" in result.output
    result = runner.invoke(cli, ["info", str(tiny_xodr)])
    assert result.exit_code == 0, result.output
    assert "2 roads, 1 junctions, 2 objects, 1 signals" in result.output
    assert "offset: x=100" in result.output
    result = runner.invoke(cli, ["info", str(tiny_laz), "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.output)["points"] == 500
    result = runner.invoke(cli, ["info", str(tiny_laz)])
    assert "roadmark" in result.output and "250" in result.output


def test_cli_info_errors(tmp_path: Path) -> None:
    result = CliRunner().invoke(cli, ["info", str(tmp_path / "nope.xodr")])
    assert result.exit_code == 2
    assert "no such file" in result.output
    assert "Traceback" not in result.output


@pytest.mark.skipif(not REFERENCE_XODR.is_dir(), reason="../shared reference outputs absent")
def test_describe_reference_gpkg() -> None:
    summary = describe(REFERENCE_XODR / "esmini__crest-curve.gpkg")
    assert [(l["name"], l["features"]) for l in summary["layers"]] == [
        ("ReferenceLine", 1), ("LaneBorder", 5), ("RoadMark", 34), ("RoadObject", 9),
        ("Lane", 4), ("RoadSignal", 0)]


@pytest.mark.skipif(not SHARED_XODR.is_dir(), reason="../shared OpenDRIVE files absent")
def test_describe_public_xodr_with_layers() -> None:
    path = SHARED_XODR / "esmini__crest-curve.xodr"
    with pytest.warns(XodrWarning, match="geoReference"):  # this map has none
        summary = describe(path, layers=True)
    assert summary["counts"]["roads"] == 1
    names = [layer["name"] for layer in summary["layers"]]
    assert names == ["ReferenceLine", "LaneBorder", "RoadMark", "RoadObject", "Lane", "RoadSignal", *["RoadMarkTriangles", "RoadObjectTriangles", "LaneTriangles", "RoadSignalTriangles"]]
    counts = {layer["name"]: layer["features"] for layer in summary["layers"]}
    assert counts["ReferenceLine"] == 1 and counts["Lane"] == 4  # as GDAL's driver gives


def test_geopackage_summary_names_the_crs_once_and_skips_style_tables(tmp_path):
    from hdgis.cli.main import cli
    from hdgis.xodr import convert

    gpkg = convert(Path(__file__).resolve().parents[1] / "sample_data" / "town.xodr",
                   tmp_path / "town.gpkg")
    result = CliRunner().invoke(cli, ["info", str(gpkg)])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert [line for line in lines if "CRS" in line] == [
        "  CRS: UTM 32N: +proj=utm +zone=32 +ellps=GRS80 +towgs84=0,0,0,0,0,0,0 +units=m +no_defs"]
    assert not any(line.lstrip().startswith("layer_styles") for line in lines)
    assert lines[-1] == "  tables without geometry: layer_styles"
