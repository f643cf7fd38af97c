"""GDAL's own XODR driver as an alternative engine, where one is importable.

Neither Debian nor PyPI ship a GDAL built with libOpenDRIVE, so on most
machines :func:`gdal_available` is False and ``engine="gdal"`` is refused; the
native engine is the default everywhere (GDAL is used only when asked for, with
``compat="gdal"``, the only output it can give). Where a
GDAL >= 3.10 with the XODR driver *is* importable (``osgeo.ogr``), this module
reads the six layers through it and returns them in exactly the form of the
native engine: one GeoDataFrame per layer in GDAL's layer order, the driver's
field names and types, and every TIN Z converted to a MultiPolygon Z with one
triangle per polygon (GEOS, shapely and pyogrio cannot hold a TIN).

The TIN -> MultiPolygon conversion rewrites the ISO WKB type codes in place
(a Triangle is laid out exactly like a Polygon), vectorised with numpy, so
it needs neither GEOS support for TIN nor a per-triangle Python loop.
"""

from __future__ import annotations

import struct
import warnings
from collections.abc import Iterable
from functools import lru_cache
from pathlib import Path
from typing import Any

import geopandas as gpd
import numpy as np
import pandas as pd
import pyproj
import shapely

from hdgis.errors import InputError, XodrError, XodrWarning

__all__ = ["gdal_available", "read_with_gdal", "tin_wkb_to_multipolygon"]

from hdgis.layers import LAYER_ORDER as _LAYER_ORDER  # noqa: E402 - one definition of the order
from hdgis.layers import check_layer_names  # noqa: E402

# ISO WKB geometry type codes (+1000 for Z, +2000 M, +3000 ZM).
_POLYGON, _MULTIPOLYGON, _POLYHEDRAL, _TIN, _TRIANGLE = 3, 6, 15, 16, 17


def _import_ogr() -> tuple[Any, Any]:
    """``(osgeo.gdal, osgeo.ogr)``; raises ImportError where GDAL's bindings are absent.

    A separate function so that tests can substitute a fake GDAL.
    """
    from osgeo import gdal, ogr  # noqa: PLC0415 - optional dependency

    return gdal, ogr


@lru_cache(maxsize=1)
def gdal_available() -> bool:
    """True when ``osgeo.ogr`` imports and knows a driver named ``XODR`` (cached)."""
    try:
        _, ogr = _import_ogr()
    except Exception:  # ImportError, or a broken GDAL install raising anything else
        return False
    try:
        return ogr.GetDriverByName("XODR") is not None
    except Exception:
        return False


def read_with_gdal(path: str | Path, *, epsilon: float = 0.1, layers: Iterable[str] | None = None,
                   dissolve_tin: bool = False, crs: str | pyproj.CRS | None = None,
                   apply_offset: bool | None = None, compat: str | None = "gdal"
                   ) -> dict[str, gpd.GeoDataFrame]:
    """The map's layers read by GDAL's XODR driver, in the native engine's form.

    Parameters
    ----------
    path
        The ``.xodr`` file. It is first checked with :func:`hdgis.xodr.xml.load_xml`
        because libOpenDRIVE reads a corrupt file partly without an error.
    epsilon
        GDAL's ``EPSILON`` open option (metres, > 0).
    layers
        Layer names to return (default: all six, in GDAL's order).
    dissolve_tin
        GDAL's ``DISSOLVE_TIN`` open option.
    crs
        Overrides the CRS the driver derives from ``<geoReference>``.
    apply_offset
        GDAL never applies the header ``<offset>``; ``True`` warns that it is ignored.
    compat
        Must be ``"gdal"``: the driver gives GDAL's own output, the native engine's
        ``compat="gdal"`` one. ``None`` (the native defaults: ``<offset>`` applied,
        broken marks dashed, every curve to ``epsilon``) is refused rather than ignored.

    Returns
    -------
    dict[str, geopandas.GeoDataFrame]
        Layer name -> features; mesh layers as MultiPolygon Z of triangles.
    """
    path = Path(path)
    if not (epsilon > 0 and np.isfinite(epsilon)):
        raise InputError(f"epsilon must be a finite number > 0, got {epsilon}")
    wanted = check_layer_names(layers)
    if compat != "gdal":
        raise InputError(f"GDAL's XODR driver gives only GDAL's own output (compat 'gdal'), not "
                         f"compat {compat!r}: pass --compat gdal, or use the native engine")
    if not gdal_available():
        raise InputError("GDAL's XODR driver is not available (osgeo.ogr is missing or was "
                         "built without libOpenDRIVE); use the native engine")
    if apply_offset:
        warnings.warn(f"{path}: GDAL's XODR driver ignores the header <offset>; "
                      "use the native engine to apply it", XodrWarning, stacklevel=2)
    from hdgis.xodr.xml import load_xml

    load_xml(path)  # refuse corrupt XML with file:line:column before GDAL half-reads it
    gdal, ogr = _import_ogr()
    override = None if crs is None else _crs(crs)
    options = [f"EPSILON={epsilon!r}", f"DISSOLVE_TIN={'YES' if dissolve_tin else 'NO'}"]
    try:
        dataset = gdal.OpenEx(str(path), gdal.OF_VECTOR, allowed_drivers=["XODR"],
                              open_options=options)
    except Exception as error:  # gdal.UseExceptions() turns failures into RuntimeError
        raise XodrError(f"GDAL's XODR driver cannot open it: {error}", path) from None
    if dataset is None:
        raise XodrError("GDAL's XODR driver cannot open it", path)
    out: dict[str, gpd.GeoDataFrame] = {}
    for name in (n for n in _LAYER_ORDER if n in wanted):
        layer = dataset.GetLayerByName(name)
        if layer is None:
            raise XodrError(f"GDAL's XODR driver returned no layer {name}", path)
        out[name] = _read_layer(layer, ogr, override)
    return out


def _crs(value: str | pyproj.CRS) -> pyproj.CRS:
    from hdgis.crs import parse_crs

    return parse_crs(value, "--crs")


def _read_layer(layer: Any, ogr: Any, override: pyproj.CRS | None) -> gpd.GeoDataFrame:
    """One OGR layer -> GeoDataFrame with the driver's fields, in its feature order."""
    definition = layer.GetLayerDefn()
    fields = [definition.GetFieldDefn(i) for i in range(definition.GetFieldCount())]
    names = [f.GetName() for f in fields]
    kinds = [_dtype(f, ogr) for f in fields]
    columns: list[list] = [[] for _ in fields]
    wkbs: list[bytes | None] = []
    layer.ResetReading()
    feature = layer.GetNextFeature()
    while feature is not None:
        for i, column in enumerate(columns):
            column.append(feature.GetField(i))
        geometry = feature.GetGeometryRef()
        wkbs.append(None if geometry is None else tin_wkb_to_multipolygon(bytes(geometry.ExportToIsoWkb())))
        feature = layer.GetNextFeature()
    data = {name: _column(values, kind) for name, values, kind in zip(names, columns, kinds)}
    geometry = shapely.from_wkb(np.array(wkbs, dtype=object)) if wkbs else np.empty(0, object)
    if override is not None:
        crs = override
    else:
        reference = layer.GetSpatialRef()
        crs = pyproj.CRS.from_wkt(reference.ExportToWkt()) if reference is not None else None
    return gpd.GeoDataFrame(data, geometry=gpd.GeoSeries(geometry, crs=crs), crs=crs)


def _dtype(field: Any, ogr: Any) -> str:
    kind, subtype = field.GetType(), field.GetSubType()
    if kind == ogr.OFTInteger:
        return "bool" if subtype == ogr.OFSTBoolean else "int32"
    if kind == ogr.OFTInteger64:
        return "int64"
    if kind == ogr.OFTReal:
        return "float64"
    return "object"


def _column(values: list, kind: str) -> pd.Series:
    if kind == "object":
        return pd.Series(values, dtype=object)
    if any(v is None for v in values):  # nulls: keep them visible rather than invent a 0
        return pd.Series(values, dtype={"bool": "boolean", "int32": "Int32", "int64": "Int64",
                                        "float64": "float64"}[kind])
    return pd.Series(np.asarray(values, dtype=kind))


def tin_wkb_to_multipolygon(wkb: bytes) -> bytes:
    """ISO WKB of a TIN / PolyhedralSurface / Triangle -> the same as (Multi)Polygon.

    Other geometries are returned unchanged. A Triangle's body (rings of
    points) is byte-for-byte a Polygon's, so only the type codes change. The
    common case, a little-endian TIN Z of closed 4-point triangles, is
    rewritten with one numpy view; anything else by walking the bytes.

    >>> tri = struct.pack("<BIII12d", 1, 1017, 1, 4, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 0, 0)
    >>> tin = struct.pack("<BII", 1, 1016, 1) + tri
    >>> shapely.from_wkb(tin_wkb_to_multipolygon(tin)).wkt
    'MULTIPOLYGON Z (((0 0 0, 0 1 0, 1 0 0, 0 0 0)))'
    """
    if len(wkb) < 5:
        return wkb
    order = "<" if wkb[0] == 1 else ">"
    code = struct.unpack_from(order + "I", wkb, 1)[0]
    base, dims = code % 1000, code // 1000
    if base not in (_TIN, _POLYHEDRAL, _TRIANGLE) or dims > 3:
        return wkb
    if base == _TRIANGLE:
        return wkb[:1] + struct.pack(order + "I", dims * 1000 + _POLYGON) + wkb[5:]
    fast = _fast_tin(wkb, order, dims)
    if fast is not None:
        return fast
    out = bytearray(wkb)
    struct.pack_into(order + "I", out, 1, dims * 1000 + _MULTIPOLYGON)
    offset = 9
    for _ in range(struct.unpack_from(order + "I", wkb, 5)[0]):
        part_order = "<" if wkb[offset] == 1 else ">"
        part_code = struct.unpack_from(part_order + "I", wkb, offset + 1)[0]
        if part_code % 1000 in (_TRIANGLE, _POLYGON):
            struct.pack_into(part_order + "I", out, offset + 1, part_code // 1000 * 1000 + _POLYGON)
        offset += 5
        part_dims = part_code // 1000
        ncoord = 2 + (part_dims in (1, 2)) + 2 * (part_dims == 3)
        offset = _skip_polygon_body(wkb, offset, part_order, ncoord)
    return bytes(out)


def _skip_polygon_body(wkb: bytes, offset: int, order: str, ncoord: int) -> int:
    """Offset just past a polygon body (numRings, then each ring's numPoints + points)."""
    nrings = struct.unpack_from(order + "I", wkb, offset)[0]
    offset += 4
    for _ in range(nrings):
        npoints = struct.unpack_from(order + "I", wkb, offset)[0]
        offset += 4 + npoints * ncoord * 8
    return offset


def _fast_tin(wkb: bytes, order: str, dims: int) -> bytes | None:
    """Vectorised rewrite when every part is a 1-ring, 4-point Triangle of the same kind."""
    ncoord = 2 + (dims in (1, 2)) + 2 * (dims == 3)
    count = struct.unpack_from(order + "I", wkb, 5)[0]
    part = 1 + 4 + 4 + 4 + 4 * ncoord * 8
    if len(wkb) != 9 + count * part:
        return None
    header = np.dtype([("order", "u1"), ("code", order + "u4"), ("rings", order + "u4"),
                       ("points", order + "u4"), ("xyz", order + "f8", (4 * ncoord,))])
    parts = np.frombuffer(wkb, dtype=header, count=count, offset=9).copy()
    if not (np.all(parts["order"] == wkb[0]) and np.all(parts["code"] == dims * 1000 + _TRIANGLE)
            and np.all(parts["rings"] == 1) and np.all(parts["points"] == 4)):
        return None
    parts["code"] = dims * 1000 + _POLYGON
    return wkb[:1] + struct.pack(order + "II", dims * 1000 + _MULTIPOLYGON, count) + parts.tobytes()
