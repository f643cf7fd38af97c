"""The GDAL engine: availability here, and its conversion logic against a fake osgeo."""

from __future__ import annotations

import struct
import types
from pathlib import Path

import numpy as np
import pytest
import shapely

from hdgis.errors import InputError, XodrError, XodrWarning
from hdgis.xodr import gdal_engine
from hdgis.xodr.gdal_engine import gdal_available, read_with_gdal, tin_wkb_to_multipolygon


def test_gdal_xodr_driver_is_not_available_here() -> None:
    # No GDAL with libOpenDRIVE exists on this project's machines (see the spec).
    assert gdal_available() is False
    assert gdal_available() is False  # cached, still False


def _triangle(points, order: str = "<", code: int = 1017) -> bytes:
    ring = list(points) + [points[0]]
    flat = [c for p in ring for c in p]
    return struct.pack(f"{order}BIII{len(flat)}d", 1 if order == "<" else 0, code, 1, len(ring), *flat)


def _tin(triangles, order: str = "<") -> bytes:
    return struct.pack(f"{order}BII", 1 if order == "<" else 0, 1016, len(triangles)) + b"".join(
        _triangle(t, order) for t in triangles)


TRIS = [[(0, 0, 1), (1, 0, 1), (0, 1, 1)], [(1, 0, 1), (1, 1, 2), (0, 1, 1)]]


@pytest.mark.parametrize("order", ["<", ">"])
def test_tin_becomes_multipolygon_of_triangles(order: str) -> None:
    geometry = shapely.from_wkb(tin_wkb_to_multipolygon(_tin(TRIS, order)))
    assert geometry.geom_type == "MultiPolygon" and geometry.has_z
    assert len(geometry.geoms) == 2
    coords = shapely.get_coordinates(geometry, include_z=True)
    np.testing.assert_array_equal(coords[:3], np.array(TRIS[0], float))
    np.testing.assert_array_equal(coords[4:7], np.array(TRIS[1], float))


def test_irregular_tin_takes_the_slow_path() -> None:
    # A polyhedral surface whose second face is a 5-vertex polygon: not the fast layout.
    quad = [(0, 0, 0), (2, 0, 0), (2, 2, 0), (1, 3, 0), (0, 2, 0)]
    ring = quad + [quad[0]]
    face = struct.pack("<BIII18d", 1, 1003, 1, 6, *[c for p in ring for c in p])
    wkb = struct.pack("<BII", 1, 1015, 2) + _triangle(TRIS[0]) + face
    geometry = shapely.from_wkb(tin_wkb_to_multipolygon(wkb))
    assert [len(g.exterior.coords) for g in geometry.geoms] == [4, 6]


def test_single_triangle_and_other_geometries() -> None:
    assert shapely.from_wkb(tin_wkb_to_multipolygon(_triangle(TRIS[0]))).geom_type == "Polygon"
    line = shapely.to_wkb(shapely.LineString([(0, 0, 0), (1, 1, 1)]), flavor="iso")
    assert tin_wkb_to_multipolygon(line) == line


# --------------------------------------------------------------------------- fake osgeo

class _FieldDefn:
    def __init__(self, name, kind, subtype=0):
        self._name, self._kind, self._subtype = name, kind, subtype

    def GetName(self):
        return self._name

    def GetType(self):
        return self._kind

    def GetSubType(self):
        return self._subtype


class _Geometry:
    def __init__(self, wkb):
        self._wkb = wkb

    def ExportToIsoWkb(self):
        return bytearray(self._wkb)


class _Feature:
    def __init__(self, values, wkb):
        self._values, self._wkb = values, wkb

    def GetField(self, i):
        return self._values[i]

    def GetGeometryRef(self):
        return None if self._wkb is None else _Geometry(self._wkb)


class _SpatialRef:
    def ExportToWkt(self):
        import pyproj

        return pyproj.CRS("EPSG:25832").to_wkt()


class _Layer:
    def __init__(self, fields, rows, srs=True):
        self._fields, self._rows, self._srs, self._i = fields, rows, srs, 0

    def GetLayerDefn(self):
        fields = self._fields
        return types.SimpleNamespace(GetFieldCount=lambda: len(fields), GetFieldDefn=lambda i: fields[i])

    def ResetReading(self):
        self._i = 0

    def GetNextFeature(self):
        if self._i >= len(self._rows):
            return None
        self._i += 1
        return _Feature(*self._rows[self._i - 1])

    def GetSpatialRef(self):
        return _SpatialRef() if self._srs else None


OFTInteger, OFTReal, OFTString, OFSTBoolean = 0, 2, 4, 1


def _fake_osgeo(calls: list):
    line = shapely.to_wkb(shapely.LineString([(0, 0, 0), (10, 0, 0.5)]), flavor="iso")
    tin = _tin(TRIS)
    string = lambda n: _FieldDefn(n, OFTString)  # noqa: E731
    layers = {
        "ReferenceLine": _Layer([string("ID"), _FieldDefn("Length", OFTReal), string("Junction")],
                                [(["1", 10.0, "-1"], line)]),
        "LaneBorder": _Layer([_FieldDefn("ID", OFTInteger), string("RoadID"), string("Type"),
                              _FieldDefn("Predecessor", OFTInteger), _FieldDefn("Successor", OFTInteger)],
                             [([0, "1", "none", 0, 0], line), ([-1, "1", "driving", -1, -1], line)]),
        "RoadMark": _Layer([string("RoadID"), _FieldDefn("LaneID", OFTInteger), string("Type")],
                           [(["1", 0, "solid"], tin)]),
        "RoadObject": _Layer([string("ObjectID"), string("RoadID"), string("Type"), string("Name")], []),
        "Lane": _Layer([_FieldDefn("LaneID", OFTInteger), string("RoadID"), string("Type"),
                        _FieldDefn("Predecessor", OFTInteger), _FieldDefn("Successor", OFTInteger)],
                       [([-1, "1", "driving", -1, -1], tin)]),
        "RoadSignal": _Layer([string("SignalID"), string("RoadID"), string("Type"), string("SubType"),
                              _FieldDefn("HOffset", OFTReal), _FieldDefn("Pitch", OFTReal),
                              _FieldDefn("Roll", OFTReal), string("Orientation"), string("Name"),
                              _FieldDefn("Dynamic", OFTInteger, OFSTBoolean)],
                             [(["s1", "1", "274", "", 0.0, 0.0, 0.0, "+", "speed", 0], tin)]),
    }

    def open_ex(path, flags, allowed_drivers=None, open_options=None):
        calls.append({"path": path, "drivers": allowed_drivers, "options": open_options})
        return types.SimpleNamespace(GetLayerByName=layers.get)

    gdal = types.SimpleNamespace(OpenEx=open_ex, OF_VECTOR=4)
    ogr = types.SimpleNamespace(GetDriverByName=lambda name: object() if name == "XODR" else None,
                                OFTInteger=OFTInteger, OFTInteger64=12, OFTReal=OFTReal,
                                OFTString=OFTString, OFSTBoolean=OFSTBoolean)
    return gdal, ogr


@pytest.fixture
def fake_gdal(monkeypatch):
    calls: list = []
    modules = _fake_osgeo(calls)
    monkeypatch.setattr(gdal_engine, "_import_ogr", lambda: modules)
    gdal_engine.gdal_available.cache_clear()
    yield calls
    gdal_engine.gdal_available.cache_clear()


@pytest.fixture
def tiny_xodr(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.xodr"
    path.write_text('<OpenDRIVE><header revMajor="1" revMinor="4"/><road id="1" length="10"/></OpenDRIVE>')
    return path


def test_fake_gdal_is_detected(fake_gdal) -> None:
    assert gdal_available() is True


def test_read_with_gdal_gives_the_native_form(fake_gdal, tiny_xodr: Path) -> None:
    frames = read_with_gdal(tiny_xodr, epsilon=0.25, dissolve_tin=True, compat="gdal")
    assert list(frames) == ["ReferenceLine", "LaneBorder", "RoadMark", "RoadObject", "Lane", "RoadSignal"]
    assert fake_gdal == [{"path": str(tiny_xodr), "drivers": ["XODR"],
                          "options": ["EPSILON=0.25", "DISSOLVE_TIN=YES"]}]
    lane = frames["Lane"]
    assert list(lane.columns) == ["LaneID", "RoadID", "Type", "Predecessor", "Successor", "geometry"]
    assert lane["LaneID"].dtype == np.int32 and lane["RoadID"].dtype == object
    geometry = lane.geometry.iloc[0]
    assert geometry.geom_type == "MultiPolygon" and geometry.has_z and len(geometry.geoms) == 2
    assert frames["RoadSignal"]["Dynamic"].dtype == bool
    assert frames["RoadSignal"]["HOffset"].dtype == np.float64
    assert frames["ReferenceLine"].geometry.iloc[0].geom_type == "LineString"
    assert len(frames["RoadObject"]) == 0
    assert list(frames["RoadObject"].columns) == ["ObjectID", "RoadID", "Type", "Name", "geometry"]
    assert all(f.crs is not None and f.crs.to_epsg() == 25832 for f in frames.values())


def test_read_with_gdal_layers_and_crs_override(fake_gdal, tiny_xodr: Path) -> None:
    frames = read_with_gdal(tiny_xodr, layers=["Lane", "ReferenceLine"], crs="EPSG:32633")
    assert list(frames) == ["ReferenceLine", "Lane"]  # dataset order, whatever was asked
    assert frames["Lane"].crs.to_epsg() == 32633
    assert fake_gdal[0]["options"] == ["EPSILON=0.1", "DISSOLVE_TIN=NO"]


def test_read_with_gdal_validates_before_opening(fake_gdal, tmp_path: Path, tiny_xodr: Path) -> None:
    bad = tmp_path / "bad.xodr"
    bad.write_text("<OpenDRIVE><road>")
    with pytest.raises(XodrError, match=r"bad.xodr:1:\d+: truncated"):
        read_with_gdal(bad)
    with pytest.raises(InputError, match="epsilon"):
        read_with_gdal(tiny_xodr, epsilon=0)
    with pytest.raises(InputError, match="unknown layer"):
        read_with_gdal(tiny_xodr, layers=["Lanes"])
    with pytest.raises(InputError, match="not a CRS"):
        read_with_gdal(tiny_xodr, crs="EPSG:0")
    assert fake_gdal == []  # GDAL was never asked to open anything


def test_apply_offset_warns_with_gdal(fake_gdal, tiny_xodr: Path) -> None:
    with pytest.warns(XodrWarning, match="offset"):
        read_with_gdal(tiny_xodr, apply_offset=True, layers=["Lane"])


def test_read_with_gdal_without_gdal_is_a_clear_error(tiny_xodr: Path) -> None:
    gdal_engine.gdal_available.cache_clear()
    with pytest.raises(InputError, match="XODR driver is not available"):
        read_with_gdal(tiny_xodr)


# ------------------------------------------------------------- engine selection: GDAL only when asked

def test_auto_engine_is_native_even_where_gdal_has_the_driver(fake_gdal, tiny_xodr: Path, monkeypatch) -> None:
    """GDAL cannot give the native defaults, so finding it installed must not switch to it."""
    import hdgis.xodr as xodr
    from hdgis.layers import TRIANGLE_LAYERS

    # the native default: the six layers, then the footprints' triangle companions
    expected = [*xodr.LAYER_ORDER, *(TRIANGLE_LAYERS[n] for n in xodr.LAYER_ORDER if n in TRIANGLE_LAYERS)]
    # the old rule switched to GDAL wherever osgeo was importable: make it so here
    monkeypatch.setattr(xodr, "_gdal_engine_present", lambda: True, raising=False)
    for engine in ("auto", "native"):
        native = xodr.read_xodr(tiny_xodr, engine=engine)
        assert fake_gdal == [], f"engine {engine!r} opened the file with GDAL"
        assert list(native) == expected
    assert list(xodr.read_xodr(tiny_xodr)) == expected and fake_gdal == []


def test_gdal_engine_refuses_the_native_defaults_instead_of_ignoring_them(fake_gdal, tiny_xodr: Path) -> None:
    from hdgis.xodr import read_xodr

    with pytest.raises(InputError, match="only GDAL's own output.*--compat gdal"):
        read_xodr(tiny_xodr, engine="gdal")
    with pytest.raises(InputError, match="only GDAL's own output"):
        read_with_gdal(tiny_xodr, compat=None)
    assert fake_gdal == []  # refused before GDAL opened anything
    assert list(read_xodr(tiny_xodr, engine="gdal", compat="gdal")) == ["ReferenceLine", "LaneBorder", "RoadMark",
                                                                         "RoadObject", "Lane", "RoadSignal"]


REAL_GDAL_REASON = ("no GDAL with the XODR driver is importable (neither Debian nor PyPI ship GDAL "
                    "built with libOpenDRIVE); this test runs where one is")


@pytest.mark.skipif(not gdal_available(), reason=REAL_GDAL_REASON)
def test_real_gdal_engine_writes_the_same_file_as_native_compat(tmp_path: Path) -> None:
    """With a real GDAL: ``--engine gdal --compat gdal`` and ``--engine native --compat gdal``
    write the same layers (the README's claim), at the parity tolerance of 1e-6 m."""
    import pyogrio

    from hdgis.xodr import LAYER_ORDER, convert
    from hdgis.xodr.parity import compare_layer

    town = Path(__file__).resolve().parents[1] / "sample_data" / "town.xodr"
    files = {engine: convert(town, tmp_path / f"{engine}.gpkg", engine=engine, compat="gdal", styles=False)
             for engine in ("gdal", "native")}
    for layer in LAYER_ORDER:
        gdal_frame, native_frame = (pyogrio.read_dataframe(files[e], layer=layer) for e in ("gdal", "native"))
        result = compare_layer(native_frame, gdal_frame, layer, 1e-6)
        assert result.n_ours == result.n_ref and result.attributes_equal, layer
        assert list(native_frame.columns) == list(gdal_frame.columns), layer
        assert len(result.over) == 0, f"{layer}: max {result.max_hausdorff:.3g} m"
