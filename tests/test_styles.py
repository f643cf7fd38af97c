"""QGIS styles made from the class catalog: the .qml documents and their GeoPackage embedding."""

from __future__ import annotations

import shutil
import sqlite3
import xml.etree.ElementTree as ET
from pathlib import Path

import geopandas as gpd
import numpy as np
import pyogrio
import pytest
import shapely

from conftest import REFERENCE_XODR
from hdgis.catalog import load_catalog, parse_catalog
from hdgis.errors import InputError
from hdgis.xodr import styles
from hdgis.xodr.styles import (STYLE_NAME, STYLED_LAYERS, embed_styles, layer_categories,
                               qml_for_layer, write_style_files)

REPO = Path(__file__).resolve().parents[1]
STYLES_DIR = REPO / "styles"
CATEGORISED = ("Lane", "RoadMark", "RoadObject", "RoadSignal")
# The columns of layer_styles as QGIS (QgsOgrUtils::saveStyle) creates them.
QGIS_COLUMNS = ["id", "f_table_catalog", "f_table_schema", "f_table_name", "f_geometry_column",
                "styleName", "styleQML", "styleSLD", "useAsDefault", "description", "owner",
                "ui", "update_time"]


def shipped_text() -> str:
    return (REPO / "hdgis" / "data" / "classes.toml").read_text("utf-8")


def renderer(qml: str) -> ET.Element:
    root = ET.fromstring(qml)
    assert root.tag == "qgis"
    element = root.find("renderer-v2")
    assert element is not None
    return element


def category_colours(qml: str) -> dict[str, str]:
    """value -> "r,g,b,a" of the first symbol layer of each category."""
    element = renderer(qml)
    symbols = {s.get("name"): s for s in element.findall("symbols/symbol")}
    out = {}
    for category in element.findall("categories/category"):
        layer = symbols[category.get("symbol")].find("layer")
        out[category.get("value")] = layer.find("Option/Option[@name='color']").get("value")
    return out


def rgba(hex_colour: str) -> str:
    return ",".join(str(int(hex_colour[i:i + 2], 16)) for i in (1, 3, 5)) + ",255"


# ---- the committed files --------------------------------------------------------------------

@pytest.mark.parametrize("layer", STYLED_LAYERS)
def test_committed_style_is_what_the_generator_makes(layer):
    committed = STYLES_DIR / f"{layer}.qml"
    assert committed.is_file(), f"{committed} missing: run python -m hdgis.xodr.styles styles"
    assert committed.read_text("utf-8") == qml_for_layer(layer, load_catalog()), (
        f"{committed} drifted from the catalog: run python -m hdgis.xodr.styles styles")


def test_no_stray_style_files():
    # PointCloud.qml: the point-cloud style of hdgis.lasstyle (tests/test_lasstyle.py)
    assert sorted(p.stem for p in STYLES_DIR.glob("*.qml")) == sorted([*STYLED_LAYERS, "PointCloud"])


@pytest.mark.parametrize("layer", STYLED_LAYERS)
def test_style_is_a_qgis_document_with_the_expected_renderer(layer):
    text = (STYLES_DIR / f"{layer}.qml").read_text("utf-8")
    assert text.startswith("<!DOCTYPE qgis")
    root = ET.fromstring(text)
    assert root.get("version").startswith("3.22")
    element = renderer(text)
    geometry = root.findtext("layerGeometryType")
    if layer in CATEGORISED:
        assert element.get("type") == "categorizedSymbol"
        assert geometry == "2"
        categories = element.findall("categories/category")
        names = {s.get("name") for s in element.findall("symbols/symbol")}
        assert {c.get("symbol") for c in categories} == names  # every category has its symbol
        assert categories[-1].get("value") == ""  # the catch-all comes last
        assert all(s.get("type") == "fill" for s in element.findall("symbols/symbol"))
    else:
        assert element.get("type") == "singleSymbol"
        assert geometry == "1"
        assert element.find("symbols/symbol").get("type") == "line"


# ---- categories follow the catalog ------------------------------------------------------------

def test_lane_categories_have_the_catalog_colours():
    catalog = load_catalog()
    colours = category_colours(qml_for_layer("Lane", catalog))
    for value in ("driving", "onramp", "parking", "sidewalk", "walking", "shoulder", "biking",
                  "median", "restricted", "bidirectional", "border", "curb"):
        class_id = catalog.classify("Lane", [value])[0]
        assert colours[value] == rgba(catalog.by_id[class_id].color), value
    assert colours["stop"] == rgba(catalog.by_name["otherLane"].color)  # via the "*" rule
    assert colours[""] == rgba(catalog.by_name["otherLane"].color)


def test_categories_are_the_literal_rule_types_and_opendrive_types():
    catalog = load_catalog()
    lanes = [c.value for c in layer_categories("Lane", catalog)]
    for value in ("driving", "onramp", "parking", "sidewalk", "shoulder", "biking", "median",
                  "restricted", "bidirectional", "border", "curb", "stop"):
        assert value in lanes
    assert len(lanes) == len(set(lanes))
    assert not any(ch in v for v in lanes for ch in "*?[")  # wildcards are skipped
    marks = {c.value: c for c in layer_categories("RoadMark", catalog)}
    assert {"solid", "broken", "solid solid", "botts dots", ""} <= set(marks)
    assert {c.class_name for c in marks.values()} == {"roadmark"}
    # Labels keep OpenDRIVE's spelling although matching is on lower-cased types
    labels = {c.value: c.label for c in layer_categories("Lane", catalog)}
    assert labels["onramp"] == "onRamp"


def test_object_categories_are_classes_because_names_matter():
    # A "pole" named "streetLamp" is a lamp: Type alone cannot say so.
    values = [c.value for c in layer_categories("RoadObject")]
    assert values[:3] == ["streetLamp", "pole", "tree"]
    assert {"building", "barrier", "parking", "crosswalk", "obstacle", ""} <= set(values)
    expression = styles.classification_expression("RoadObject")
    assert "regexp_match(lower(coalesce(\"Name\", '')), '^(?:streetlamp.*)$')" in expression
    assert expression.endswith("ELSE 'obstacle' END")


def test_signal_categories_are_classes_from_the_rules():
    categories = layer_categories("RoadSignal")
    assert [c.value for c in categories] == ["trafficLight", "trafficSign", ""]
    expression = styles.classification_expression("RoadSignal")
    assert expression.startswith('CASE WHEN coalesce("Dynamic", false) THEN \'trafficLight\'')
    assert "regexp_match(lower(\"Type\"), '^(?:1000.*)$')" in expression
    assert expression.endswith("ELSE 'trafficSign' END")


def test_colours_and_rules_come_from_the_given_catalog():
    text = shipped_text().replace('color = "#505050"', 'color = "#123456"')
    text += ('\n[[rule]]\nlayer = "RoadSignal"\ntype = "it\'s*"\nname = ["a?c"]\n'
             'dynamic = false\nclass = "pole"\n')
    # The new rule comes after the signal catch-all: make it first so it is reachable
    catalog = parse_catalog(text, "custom.toml")
    catalog.rules.insert(0, catalog.rules.pop())
    assert category_colours(qml_for_layer("Lane", catalog))["driving"] == "18,52,86,255"
    expression = styles.classification_expression("RoadSignal", catalog)
    assert expression.startswith("CASE WHEN NOT coalesce(\"Dynamic\", false) AND "
                                 "regexp_match(lower(\"Type\"), '^(?:it''s.*)$') AND "
                                 "regexp_match(lower(coalesce(\"Name\", '')), '^(?:a.c)$') "
                                 "THEN 'pole'")
    assert "custom.toml" in qml_for_layer("Lane", catalog)
    assert [c.value for c in layer_categories("RoadSignal", catalog)][0] == "pole"


def test_unknown_layer_or_geometry_is_refused():
    with pytest.raises(InputError, match="no style for layer 'Lanes'"):
        qml_for_layer("Lanes")
    with pytest.raises(InputError, match="cannot be styled as 'fill'"):
        qml_for_layer("ReferenceLine", geometry="fill")


def test_point_signals_get_marker_symbols(tmp_path):
    """RoadSignal dissolved to Point Z: the embedded style draws dots, not fills."""
    path = tmp_path / "points.gpkg"
    signals = gpd.GeoDataFrame({"Type": ["1000001", "206"], "Name": ["", ""],
                                "Dynamic": [True, False]},
                               geometry=[shapely.Point(0, 0, 1), shapely.Point(3, 0, 1)],
                               crs="EPSG:25832")
    signals.to_file(path, layer="RoadSignal", engine="pyogrio")
    assert embed_styles(path) == ["RoadSignal"]
    qml = style_rows(path)[0][5]
    element = renderer(qml)
    assert {s.get("type") for s in element.findall("symbols/symbol")} == {"marker"}
    assert ET.fromstring(qml).findtext("layerGeometryType") == "0"
    assert category_colours(qml)["trafficLight"] == rgba(load_catalog().by_name["trafficLight"].color)


def test_write_style_files(tmp_path):
    written = write_style_files(tmp_path)
    assert [p.name for p in written] == [f"{name}.qml" for name in STYLED_LAYERS]
    assert all(p.read_text("utf-8") == qml_for_layer(p.stem) for p in written)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in written)


# ---- embedding into a GeoPackage ------------------------------------------------------------

def triangle(x: float) -> shapely.MultiPolygon:
    return shapely.MultiPolygon([shapely.Polygon([(x, 0, 1), (x + 1, 0, 1), (x, 1, 1)])])


@pytest.fixture
def small_gpkg(tmp_path) -> Path:
    path = tmp_path / "small.gpkg"
    lanes = gpd.GeoDataFrame({"LaneID": [1, -1], "Type": ["driving", "parking"]},
                             geometry=[triangle(0), triangle(2)], crs="EPSG:25832")
    lanes.to_file(path, layer="Lane", engine="pyogrio")
    line = gpd.GeoDataFrame({"ID": ["1"]}, geometry=[shapely.LineString([(0, 0, 0), (5, 0, 0)])],
                            crs="EPSG:25832")
    line.to_file(path, layer="ReferenceLine", engine="pyogrio")
    other = gpd.GeoDataFrame({"a": [1]}, geometry=[shapely.Point(0, 0)], crs="EPSG:25832")
    other.to_file(path, layer="NotAMapLayer", engine="pyogrio")
    return path


def style_rows(path: Path) -> list[tuple]:
    with sqlite3.connect(path) as connection:
        return connection.execute(
            "SELECT f_table_schema, f_table_name, f_geometry_column, styleName, useAsDefault, "
            "styleQML FROM layer_styles ORDER BY id").fetchall()


def test_embed_styles_writes_qgis_layer_styles(small_gpkg):
    assert embed_styles(small_gpkg) == ["Lane", "ReferenceLine"]  # only layers present
    with sqlite3.connect(small_gpkg) as connection:
        columns = [row[1] for row in connection.execute("PRAGMA table_info(layer_styles)")]
        contents = connection.execute("SELECT data_type, identifier FROM gpkg_contents "
                                      "WHERE table_name = 'layer_styles'").fetchall()
    assert columns == QGIS_COLUMNS
    assert contents == [("attributes", "layer_styles")]
    rows = style_rows(small_gpkg)
    assert [(r[0], r[1], r[2], r[3], r[4]) for r in rows] == [
        ("", "Lane", "geom", STYLE_NAME, 1), ("", "ReferenceLine", "geom", STYLE_NAME, 1)]
    assert rows[0][5] == qml_for_layer("Lane")
    # GDAL still reads every layer, the styles table included
    layers = dict(pyogrio.list_layers(small_gpkg))
    assert layers["layer_styles"] is None
    assert len(pyogrio.read_dataframe(small_gpkg, layer="Lane")) == 2
    assert pyogrio.read_info(small_gpkg, layer="layer_styles")["features"] == 2
    table = pyogrio.read_dataframe(small_gpkg, layer="layer_styles", read_geometry=False)
    assert sorted(table["f_table_name"]) == ["Lane", "ReferenceLine"]


def test_embed_styles_again_replaces_its_own_rows_only(small_gpkg):
    embed_styles(small_gpkg)
    with sqlite3.connect(small_gpkg) as connection:
        connection.execute("INSERT INTO layer_styles (f_table_catalog, f_table_schema, "
                           "f_table_name, f_geometry_column, styleName, styleQML, useAsDefault) "
                           "VALUES ('', '', 'Lane', 'geom', 'mine', '<qgis/>', 1)")
    custom = parse_catalog(shipped_text().replace('color = "#505050"', 'color = "#010203"'))
    embed_styles(small_gpkg, custom)
    rows = style_rows(small_gpkg)
    assert sorted((r[1], r[3], r[4]) for r in rows) == [
        ("Lane", "hdgis", 1), ("Lane", "mine", 0), ("ReferenceLine", "hdgis", 1)]
    lane = next(r for r in rows if r[1] == "Lane" and r[3] == "hdgis")
    assert category_colours(lane[5])["driving"] == "1,2,3,255"


def test_embed_styles_refuses_what_is_not_a_geopackage(tmp_path):
    with pytest.raises(InputError, match="no such GeoPackage"):
        embed_styles(tmp_path / "missing.gpkg")
    sqlite_file = tmp_path / "plain.gpkg"
    sqlite3.connect(sqlite_file).execute("CREATE TABLE t (a)").connection.close()
    with pytest.raises(InputError, match="not a GeoPackage"):
        embed_styles(sqlite_file)
    text_file = tmp_path / "text.gpkg"
    text_file.write_text("not a database at all, just text " * 100)
    with pytest.raises(InputError):
        embed_styles(text_file)


@pytest.mark.shared
def test_embed_styles_on_a_reference_geopackage(tmp_path):
    source = REFERENCE_XODR / "esmini__parking_demo.gpkg"
    if not source.is_file():
        pytest.skip(f"{source} is absent")
    path = tmp_path / "parking.gpkg"
    shutil.copy(source, path)
    before = {name: pyogrio.read_dataframe(path, layer=name) for name, _ in pyogrio.list_layers(path)}
    assert embed_styles(path) == list(STYLED_LAYERS)
    for name, frame in before.items():
        after = pyogrio.read_dataframe(path, layer=name)
        assert len(after) == len(frame)
        assert np.array_equal(shapely.get_coordinates(after.geometry, include_z=True),
                              shapely.get_coordinates(frame.geometry, include_z=True))
    assert {r[1] for r in style_rows(path)} == set(STYLED_LAYERS)
