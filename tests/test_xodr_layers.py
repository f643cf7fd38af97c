"""The layer contract: names, order, fields and dtypes, dissolve_tin, GeoPackage output."""

from __future__ import annotations

import math
from pathlib import Path
import warnings

import numpy as np
import pyogrio
import pytest
import shapely

from hdgis.errors import InputError, OutputError, XodrWarning
from hdgis.xodr import FIELDS, LAYER_ORDER, convert, read_xodr
from hdgis.xodr.samples import lane_xml, single_road

PROJ = "+proj=utm +zone=32 +ellps=GRS80 +towgs84=0,0,0,0,0,0,0 +units=m +no_defs"


def _is_utm32(crs) -> bool:
    """The map's CRS (a PROJ string with towgs84 is a BoundCRS without an EPSG code)."""
    import pyproj

    return crs is not None and crs.equals(pyproj.CRS.from_user_input(PROJ))


# a UTM-sized map: 32N eastings/northings with a bit of everything on it
E0, N0 = 691234.5678, 5334567.8912
SIGNAL = ('<signal s="20" t="-5" id="s1" name="stop" dynamic="no" orientation="+" zOffset="1.5" '
          'type="206" subtype="-1" country="DE" height="0.8" width="0.8" hOffset="0.1"/>')
OBJECT = ('<object id="o1" type="pole" name="p" s="30" t="6" zOffset="0" radius="0.1" height="2"/>'
          '<object id="o2" type="barrier" s="0" t="-6" zOffset="0" length="1" width="0.3" height="1">'
          '<repeat s="5" length="40" distance="0" tStart="-6" tEnd="-6" widthStart="0.3" widthEnd="0.3" '
          'heightStart="1" heightEnd="1" zOffsetStart="0" zOffsetEnd="0"/></object>')
DOC = single_road(geometry='<arc curvature="0.004"/>', length=80.0, x=E0, y=N0, hdg=0.7,
                  left=[lane_xml(2, 2.0, lane_type="sidewalk"), lane_xml(1)],
                  right=[lane_xml(-1), lane_xml(-2, 3.0, lane_type="parking")],
                  elevation='<elevation s="0" a="100" b="0.01" c="0" d="0"/>',
                  objects=OBJECT, signals=SIGNAL,
                  geo_reference=PROJ)


@pytest.fixture
def xodr(tmp_path):
    path = tmp_path / "utm.xodr"
    path.write_text(DOC)
    return path


def _read(path, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)
        return read_xodr(path, engine="native", **options)


def test_layers_fields_and_dtypes_follow_gdal(xodr):
    layers = _read(xodr, mesh="inline")  # GDAL's layout: the six layers, triangles inline
    assert tuple(layers) == LAYER_ORDER
    for name, gdf in layers.items():
        fields = [c for c in gdf.columns if c != "geometry"]
        assert fields == list(FIELDS[name]), name
        for field, dtype in FIELDS[name].items():
            assert str(gdf[field].dtype) == dtype or (dtype == "object" and gdf[field].dtype.kind in "OT")
    assert layers["ReferenceLine"].ID.dtype == object
    assert str(layers["LaneBorder"].ID.dtype) == "int32"
    assert layers["RoadSignal"].Dynamic.dtype == bool
    # LaneBorder has the centre lane, Lane skips it
    assert sorted(layers["LaneBorder"].ID) == [-2, -1, 0, 1, 2]
    assert list(layers["Lane"].LaneID) == [-2, -1, 1, 2]
    assert set(layers["ReferenceLine"].geom_type) == {"LineString"}
    for name in ("RoadMark", "RoadObject", "Lane", "RoadSignal"):
        parts = shapely.get_parts(layers[name].geometry.values)
        assert set(layers[name].geom_type) == {"MultiPolygon"}, name
        assert (shapely.get_num_coordinates(parts) == 4).all(), name  # triangles
        assert shapely.has_z(parts).all()


def test_selected_layers_only(xodr):
    assert list(_read(xodr, layers=["Lane", "ReferenceLine"])) == ["ReferenceLine", "Lane", "LaneTriangles"]
    assert list(_read(xodr, layers=["Lane", "ReferenceLine"], mesh="inline")) == ["ReferenceLine", "Lane"]
    with pytest.raises(InputError, match="unknown layer"):
        _read(xodr, layers=["Lanes"])
    with pytest.raises(InputError, match="epsilon"):
        _read(xodr, epsilon=0)


def test_dissolve_tin_geometry_types(xodr):
    layers = _read(xodr, dissolve_tin=True)
    assert set(layers["Lane"].geom_type) == {"Polygon"}
    assert set(layers["RoadMark"].geom_type) == {"Polygon"}
    assert set(layers["RoadSignal"].geom_type) == {"Point"}
    assert set(layers["RoadObject"].geom_type) == {"MultiPolygon"}  # never dissolved
    tin = _read(xodr, mesh="inline")
    for name in ("Lane", "RoadMark"):
        for dissolved, triangles in zip(layers[name].geometry, tin[name].geometry):
            assert dissolved.has_z
            assert dissolved.area == pytest.approx(triangles.area, rel=1e-6)
    point = layers["RoadSignal"].geometry.iloc[0]
    assert point.z == pytest.approx(100 + 0.01 * 20 + 1.5, abs=0.01)


@pytest.mark.parametrize("dissolve", [False, True])
def test_geopackage_round_trip_pyogrio_and_fiona(xodr, tmp_path, dissolve):
    out = convert(xodr, tmp_path / "map.gpkg", styles=False, engine="native", dissolve_tin=dissolve)
    layers = _read(xodr, dissolve_tin=dissolve)
    assert [name for name, _ in pyogrio.list_layers(out)] == list(layers)
    for name in layers:
        back = pyogrio.read_dataframe(out, layer=name)
        assert list(back.columns) == list(layers[name].columns), name
        assert len(back) == len(layers[name])
        assert back.crs is not None and back.crs.is_projected
        assert back.crs.to_wkt() == layers[name].crs.to_wkt() or _is_utm32(back.crs)
        if len(back):
            assert shapely.equals_exact(back.geometry.values, layers[name].geometry.values, 1e-9).all()
    import fiona

    with fiona.open(out, layer="Lane") as src:
        assert src.crs is not None
        assert list(src.schema["properties"]) == list(FIELDS["Lane"])
        assert src.schema["properties"]["LaneID"].startswith("int")
        assert len(list(src)) == len(layers["Lane"])
    with fiona.open(out, layer="RoadSignal") as src:
        assert src.schema["properties"]["Dynamic"] in ("int32", "bool", "int")


def test_empty_layers_are_written(tmp_path):
    path = tmp_path / "plain.xodr"
    path.write_text(single_road(geometry="<line/>", length=10.0))
    out = convert(path, tmp_path / "plain.gpkg", styles=False, engine="native")
    info = pyogrio.read_info(out, layer="RoadSignal")
    assert info["features"] == 0 and info["crs"] is not None
    assert list(info["fields"]) == list(FIELDS["RoadSignal"])


def test_convert_refuses_to_overwrite_and_leaves_nothing_on_failure(xodr, tmp_path):
    out = tmp_path / "map.gpkg"
    convert(xodr, out, styles=False, engine="native")
    with pytest.raises(OutputError):
        convert(xodr, out, styles=False, engine="native")
    convert(xodr, out, styles=False, engine="native", overwrite=True)
    bad = tmp_path / "bad.xodr"
    bad.write_text(DOC[:300])
    from hdgis.errors import XodrError

    with pytest.raises(XodrError):
        convert(bad, tmp_path / "bad.gpkg", styles=False, engine="native")
    assert not list(tmp_path.glob("*bad.gpkg*"))


def test_crs_written_and_overridable(xodr):
    assert _is_utm32(_read(xodr)["Lane"].crs)
    assert _read(xodr, crs="EPSG:4647")["Lane"].crs.to_epsg() == 4647


def test_utm_coordinates_keep_millimetres(xodr, tmp_path):
    """A straight 32N road: vertices must land on the analytic line to < 1 mm after a GPKG trip."""
    path = tmp_path / "line.xodr"
    path.write_text(single_road(geometry="<line/>", length=50.0, x=E0, y=N0, hdg=0.3))
    out = convert(path, tmp_path / "line.gpkg", styles=False, engine="native")
    line = pyogrio.read_dataframe(out, layer="ReferenceLine").geometry.iloc[0]
    xy = np.array(line.coords)[:, :2]
    assert np.allclose(xy[0], [E0, N0], atol=1e-6)
    assert np.allclose(xy[-1], [E0 + 50 * math.cos(0.3), N0 + 50 * math.sin(0.3)], atol=1e-6)
    border = pyogrio.read_dataframe(out, layer="LaneBorder")
    right = np.array(border[border.ID == -1].geometry.iloc[0].coords)[:, :2]
    normal = np.array([math.sin(0.3), -math.cos(0.3)])
    offsets = (right - [E0, N0]) @ normal
    assert np.abs(offsets - 3.5).max() < 1e-3


def test_signal_box_size(xodr):
    sig = _read(xodr, mesh="inline")["RoadSignal"].geometry.iloc[0]
    pts = shapely.get_coordinates(sig, include_z=True)
    assert pts[:, 2].max() - pts[:, 2].min() == pytest.approx(0.8, rel=0.01)  # on a 1 % slope
    extent = np.ptp(pts[:, :2], axis=0)
    assert math.hypot(*extent) == pytest.approx(math.hypot(0.8, 0.2), rel=0.35)


def test_default_mode_writes_no_zero_area_triangles():
    from hdgis.layers import triangles

    town = Path(__file__).resolve().parents[1] / "sample_data" / "town.xodr"
    layers = read_xodr(town, layers=["Lane", "RoadMark"], mesh="inline")
    for name, frame in layers.items():
        tri, _ = triangles(frame)
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        assert area.min() > 1e-9, name
