"""The conversion's fast paths: the sqlite3 GeoPackage writer, the series Fresnel
integrals, batched object placements, lazy imports and the classic earcut of compat mode."""

from __future__ import annotations

import sqlite3
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pyogrio
import pytest
import shapely

from hdgis.errors import XodrWarning
from hdgis.xodr import FIELDS, LAYER_ORDER, convert, read_xodr
from hdgis.xodr.planview import fresnel

SAMPLE = """<?xml version="1.0"?>
<OpenDRIVE><header revMajor="1" revMinor="6"><geoReference><![CDATA[+proj=utm +zone=32 +datum=WGS84]]></geoReference></header>
<road id="1" length="60" junction="-1">
 <planView>
  <geometry s="0" x="0" y="0" hdg="0" length="20"><line/></geometry>
  <geometry s="20" x="20" y="0" hdg="0" length="20"><spiral curvStart="0" curvEnd="0.02"/></geometry>
  <geometry s="40" x="39.9" y="1.3" hdg="0.2" length="20"><arc curvature="0.02"/></geometry>
 </planView>
 <elevationProfile><elevation s="0" a="1" b="0.01" c="0" d="0"/></elevationProfile>
 <lanes><laneSection s="0">
  <left><lane id="1" type="driving" level="false"><width sOffset="0" a="3.5" b="0" c="0" d="0"/>
   <roadMark sOffset="0" type="broken" width="0.12"/></lane></left>
  <center><lane id="0" type="none"><roadMark sOffset="0" type="solid"/></lane></center>
  <right><lane id="-1" type="driving" level="false"><width sOffset="0" a="3.5" b="0.01" c="0" d="0"/>
   <roadMark sOffset="0" type="solid" width="0.15"/></lane></right>
 </laneSection></lanes>
 <objects>
  <object id="o1" s="5" t="-5" zOffset="0" type="pole" name="post" radius="0.1" height="1.2">
   <repeat s="5" length="30" distance="5" tStart="-5" tEnd="-6" heightStart="1" heightEnd="2" zOffsetStart="0" zOffsetEnd="0"/>
  </object>
  <object id="o2" s="10" t="6" zOffset="0" type="barrier" name="rail" length="1" width="0.3" height="0.8">
   <repeat s="10" length="20" distance="4" tStart="6" tEnd="6" widthStart="0.3" widthEnd="0.0" heightStart="0.8" heightEnd="0.8" zOffsetStart="0" zOffsetEnd="0"/>
  </object>
  <object id="o3" s="20" t="8" zOffset="0" type="barrier" name="wall">
   <repeat s="20" length="15" distance="0" tStart="8" tEnd="8" widthStart="0.2" widthEnd="0.2" heightStart="1" heightEnd="1" zOffsetStart="0" zOffsetEnd="0"/>
  </object>
  <object id="o4" s="30" t="-9" zOffset="0" type="building" name="kiosk" hdg="0.3">
   <outline><cornerLocal u="0" v="0" z="0" height="3"/><cornerLocal u="4" v="0" z="0" height="3"/>
    <cornerLocal u="4" v="3" z="0" height="3"/><cornerLocal u="0" v="3" z="0" height="3"/></outline>
  </object>
 </objects>
 <signals><signal id="s1" s="12" t="-4" zOffset="2" type="206" subtype="-1" orientation="+" dynamic="no" name="stop" width="0.6" height="0.6"/></signals>
</road>
</OpenDRIVE>
"""


@pytest.fixture(scope="module")
def sample(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("fast") / "sample.xodr"
    path.write_text(SAMPLE)
    return path


@pytest.mark.parametrize("compat", [None, "gdal"])
def test_geopackage_holds_exactly_the_layers_read_xodr_gives(sample, tmp_path, compat):
    """The sqlite3 writer: same features, fields, dtypes, coordinates and CRS as read_xodr."""
    out = convert(sample, tmp_path / "out.gpkg", compat=compat, engine="native")
    layers = read_xodr(sample, compat=compat, engine="native")
    assert pyogrio.list_layers(out)[:6, 0].tolist() == list(LAYER_ORDER)  # then layer_styles
    for name in LAYER_ORDER:
        back = pyogrio.read_dataframe(out, layer=name)
        mine = layers[name]
        assert list(back.columns[:-1]) == list(FIELDS[name])
        for field, dtype in FIELDS[name].items():
            # pandas 3 reads text as its "str" dtype
            assert str(back[field].dtype) == dtype or (dtype == "object" and str(back[field].dtype) == "str")
            assert back[field].tolist() == mine[field].tolist()
        assert len(back) == len(mine) > 0
        for a, b in zip(back.geometry.values, mine.geometry.values):
            assert a.geom_type == b.geom_type and a.has_z
            assert np.array_equal(shapely.get_coordinates(a, include_z=True),
                                  shapely.get_coordinates(b, include_z=True))
        assert back.crs == mine.crs and back.crs.utm_zone == "32N"
    info = pyogrio.read_info(out, layer="Lane")
    assert info["geometry_type"] == "MultiPolygon Z"
    assert pyogrio.read_info(out, layer="LaneBorder")["geometry_type"] == "LineString Z"


def test_geopackage_has_gdal_metadata_and_a_spatial_index(sample, tmp_path):
    out = convert(sample, tmp_path / "out.gpkg", engine="native", styles=False)
    with sqlite3.connect(out) as db:
        assert db.execute("PRAGMA application_id").fetchone()[0] == 0x47504B47
        assert db.execute("PRAGMA user_version").fetchone()[0] == 10400
        counts = dict(db.execute("SELECT table_name, feature_count FROM gpkg_ogr_contents"))
        for name in LAYER_ORDER:
            n = db.execute(f'SELECT count(*) FROM "{name}"').fetchone()[0]
            assert counts[name] == n
            # every non-empty geometry is in the R-tree with its 2-D bounds
            rows = db.execute(f'SELECT id, minx, maxx, miny, maxy FROM "rtree_{name}_geom"').fetchall()
            assert len(rows) == n
        extent = db.execute("SELECT min_x, min_y, max_x, max_y FROM gpkg_contents "
                            "WHERE table_name = 'Lane'").fetchone()
    lanes = pyogrio.read_dataframe(out, layer="Lane")
    assert np.allclose(extent, lanes.total_bounds)
    # the R-tree answers a bounding-box query through GDAL
    hits = pyogrio.read_dataframe(out, layer="Lane", bbox=tuple(lanes.geometry.iloc[0].bounds))
    assert len(hits) >= 1


def test_dissolved_layers_and_signal_points_round_trip(sample, tmp_path):
    out = convert(sample, tmp_path / "out.gpkg", engine="native", dissolve_tin=True)
    assert pyogrio.read_info(out, layer="Lane")["geometry_type"] == "Polygon Z"
    points = pyogrio.read_dataframe(out, layer="RoadSignal")
    assert points.geometry.iloc[0].geom_type == "Point" and points.geometry.iloc[0].has_z


def test_map_without_crs_gets_gdals_undefined_srs(tmp_path):
    path = tmp_path / "nocrs.xodr"
    path.write_text(SAMPLE.replace("<geoReference><![CDATA[+proj=utm +zone=32 +datum=WGS84]]></geoReference>", ""))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)
        out = convert(path, tmp_path / "out.gpkg", engine="native")
    with sqlite3.connect(out) as db:
        assert {r[0] for r in db.execute("SELECT srs_id FROM gpkg_geometry_columns")} == {99999}
    assert pyogrio.read_dataframe(out, layer="Lane").crs is None


def test_series_fresnel_matches_scipy():
    scipy_special = pytest.importorskip("scipy.special")
    x = np.concatenate([np.linspace(-4, 4, 4001), [0.0, 2.0, -2.0, 1e-300, 50.0]])
    s, c = fresnel(x)
    s_ref, c_ref = scipy_special.fresnel(x)
    assert np.max(np.abs(s - s_ref)) < 1e-13 and np.max(np.abs(c - c_ref)) < 1e-13
    s0, c0 = fresnel(np.array(0.5))
    assert np.shape(s0) == () and abs(float(c0) - float(scipy_special.fresnel(0.5)[1])) < 1e-15


def test_repeated_objects_are_placed_like_single_instances(sample):
    """Batched placements: one cylinder per 5 m, boxes only where the width is positive."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)
        objects = read_xodr(sample, engine="native", mesh="inline")["RoadObject"].set_index("ObjectID")
        compat = read_xodr(sample, engine="native", compat="gdal")["RoadObject"].set_index("ObjectID")
    poles = shapely.get_parts(objects.geometry["o1"])
    verts = shapely.get_coordinates(objects.geometry["o1"], include_z=True)
    assert len(poles) % 7 == 0 and len(poles) > 0  # 7 instances (s = 5, 10, ..., 35)
    assert verts[:, 2].max() - verts[:, 2].min() == pytest.approx(2.0 + 0.35, abs=0.5)
    # o2: width 0.3 -> 0 over 20 m every 4 m: 6 instances, the last (width 0) a marker cube
    # in default mode and nothing in compat mode; each box or cube has 12 triangles
    assert len(shapely.get_parts(objects.geometry["o2"])) == 6 * 12
    assert len(shapely.get_parts(compat.geometry["o2"])) == 5 * 12
    cube = shapely.get_coordinates(shapely.get_parts(objects.geometry["o2"])[-12:], include_z=True)
    assert np.ptp(cube[:, 2]) == pytest.approx(0.1, abs=0.02)
    assert len(shapely.get_parts(objects.geometry["o3"])) > 4  # swept wall
    assert len(shapely.get_parts(objects.geometry["o4"])) == 2 + 8  # cap + walls of the kiosk


def test_conversion_imports_no_dataframe_library(sample, tmp_path):
    """geopandas/pandas/pyogrio/scipy cost ~1 s of start-up: a conversion needs none of them."""
    code = ("import sys, warnings; warnings.simplefilter('ignore')\n"
            "from hdgis.xodr import convert\n"
            f"convert({str(sample)!r}, {str(tmp_path / 'o.gpkg')!r}, engine='native')\n"
            "heavy = sorted(m for m in ('geopandas', 'pandas', 'pyogrio', 'scipy', 'matplotlib') if m in sys.modules)\n"
            "print(','.join(heavy))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == ""


def test_compat_caps_with_the_classic_earcut():
    """The classic earcut (libOpenDRIVE 0.6) skips a vertex after each ear: other diagonals."""
    pytest.importorskip("earcut.earcut")
    from hdgis.xodr.objects import _cap

    hexagon = np.array([[0.0, 0], [2, 0], [3, 1], [2, 2], [0, 2], [-1, 1]])
    classic, current = _cap(hexagon, True), _cap(hexagon, False)
    assert len(classic) == len(current) == 4
    edges = lambda tris: {tuple(sorted(e)) for t in tris for e in ((t[0], t[1]), (t[1], t[2]), (t[0], t[2]))}  # noqa: E731
    assert edges(classic) != edges(current)
    # degenerate rings never raise: zero extent with the z-order hash, NaN corners
    assert len(_cap(np.zeros((100, 2)), True)) == 0
    assert _cap(np.array([[0.0, 0], [1, 0], [np.nan, 1]]), True).shape[1] == 3


@pytest.mark.parametrize("dissolve", [False, True])
def test_feature_tables_lists_what_pyogrio_lists(sample, tmp_path, dissolve):
    from hdgis.xodr._gpkg import feature_tables

    out = convert(sample, tmp_path / "out.gpkg", engine="native", dissolve_tin=dissolve)
    expected = [(str(name), str(kind), int(pyogrio.read_info(out, layer=name)["features"]))
                for name, kind in pyogrio.list_layers(out) if name != "layer_styles"]
    assert feature_tables(out) == expected
