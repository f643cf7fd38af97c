"""A minimal GeoPackage writer for the converter's layers: sqlite3 + numpy, no GDAL.

Why not pyogrio: importing pyogrio imports geopandas and pandas (~0.5 s), which is
more than a whole conversion of most maps takes. The layers here are simple (Z
linestrings, MultiPolygon Z of triangles, a few typed fields), so the GeoPackage
1.4 tables are written directly, laid out as GDAL's GPKG driver lays them out
(same DDL, ISO WKB with an XYZ envelope, R-tree spatial index with GDAL's
triggers, ``gpkg_ogr_contents`` feature counts), so GDAL, pyogrio and QGIS read
the file exactly as before.

Geometry blobs are built with numpy: every triangle of a mesh layer becomes one
fixed-size 109-byte WKB polygon record in a single structured array.
"""

from __future__ import annotations

import sqlite3
import struct
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["GpkgLayer", "GpkgSrs", "write_gpkg", "mesh_blobs", "line_blobs", "UNDEFINED_SRS"]

_APPLICATION_ID = 0x47504B47  # "GPKG"
_USER_VERSION = 10400  # GeoPackage 1.4, as GDAL 3.x writes it
_SQL_TYPES = {"object": "TEXT", "float64": "REAL", "int32": "MEDIUMINT", "bool": "BOOLEAN"}
# WKB geometry type codes (ISO: + 1000 for Z)
_WKB_POLYGON_Z, _WKB_MULTIPOLYGON_Z, _WKB_LINESTRING_Z, _WKB_MULTILINESTRING_Z = 1003, 1006, 1002, 1005
# pyogrio/GDAL wrote shapely's empty geometries as 2-D empties: kept for identical output
_EMPTY = {"MULTIPOLYGON": 6, "LINESTRING": 2, "POLYGON": 3, "POINT": 1, "MULTILINESTRING": 5}
_TRIANGLE_RECORD = np.dtype([("order", "u1"), ("type", "<u4"), ("rings", "<u4"), ("points", "<u4"),
                             ("xyz", "<f8", (12,))])  # packed: 109 bytes
_RING_RECORD = np.dtype([("order", "u1"), ("type", "<u4"), ("points", "<u4"), ("xyz", "<f8", (12,))])  # 105
_HEADER = np.dtype([("magic", "S2"), ("version", "u1"), ("flags", "u1"), ("srs", "<i4"),
                    ("env", "<f8", (6,))])  # GP header + XYZ envelope (min x, max x, min y, ...)


@dataclass(frozen=True)
class GpkgSrs:
    """One ``gpkg_spatial_ref_sys`` row."""

    srs_id: int
    name: str
    organization: str
    organization_id: int
    definition: str
    description: str | None = None


#: GDAL's row for a layer without CRS.
UNDEFINED_SRS = GpkgSrs(99999, "Undefined SRS", "GDAL", 99999,
                        'LOCAL_CS["Undefined SRS",LOCAL_DATUM["unknown",32767],UNIT["unknown",0],'
                        'AXIS["Easting",EAST],AXIS["Northing",NORTH]]',
                        "Custom undefined coordinate reference system")


@dataclass
class GpkgLayer:
    """A feature table: typed columns, one GPKG geometry blob per row, per-row 2-D bounds."""

    name: str
    geometry_type: str  # GPKG name: LINESTRING, MULTIPOLYGON, POLYGON, POINT (all with Z)
    fields: dict[str, str]  # name -> numpy dtype name (object, float64, int32, bool)
    columns: dict[str, Sequence]
    blobs: list[bytes]
    bounds: np.ndarray = field(default_factory=lambda: np.empty((0, 4)))  # (n, 4) minx miny maxx maxy, NaN = empty


def _headers(n: int, srs_id: int, env: np.ndarray | None) -> np.ndarray:
    """n GPKG binary headers; ``env`` (n, 6) min/max x, y, z, NaN rows meaning empty."""
    head = np.zeros(n, dtype=_HEADER)
    head["magic"] = b"GP"
    head["srs"] = srs_id
    head["flags"] = 0x05  # little endian, XYZ envelope
    if env is not None:
        head["env"] = env
    return head


def _empty_blob(srs_id: int, geometry_type: str) -> bytes:
    out = np.zeros(1, dtype=np.dtype([("magic", "S2"), ("version", "u1"), ("flags", "u1"), ("srs", "<i4"),
                                      ("order", "u1"), ("type", "<u4"), ("count", "<u4")]))
    out["magic"], out["flags"], out["srs"] = b"GP", 0x11, srs_id  # little endian, empty, no envelope
    out["order"], out["type"] = 1, _EMPTY[geometry_type]
    return out.tobytes()


def mesh_blobs(tris: np.ndarray, owner: np.ndarray, n_features: int, srs_id: int, rings: bool = False
               ) -> tuple[list[bytes], np.ndarray]:
    """MultiPolygon Z blobs, one triangle per polygon, and (n, 4) bounds; with ``rings``,
    MultiLineString Z blobs, one closed 4-point ring per triangle.

    ``tris`` (M, 3, 3) with ``owner`` (M,) non-decreasing feature indices in [0, n).
    """
    bounds = np.full((n_features, 4), np.nan)
    empty = _empty_blob(srs_id, "MULTILINESTRING" if rings else "MULTIPOLYGON")
    if not len(tris):
        return [empty] * n_features, bounds
    if rings:
        records = np.zeros(len(tris), dtype=_RING_RECORD)
        records["order"], records["type"], records["points"] = 1, _WKB_LINESTRING_Z, 4
    else:
        records = np.zeros(len(tris), dtype=_TRIANGLE_RECORD)
        records["order"], records["type"], records["rings"], records["points"] = 1, _WKB_POLYGON_Z, 1, 4
    ring = records["xyz"].reshape(-1, 4, 3)
    ring[:, :3] = tris
    ring[:, 3] = tris[:, 0]  # closed ring
    body = records.tobytes()
    present, first, counts = np.unique(owner, return_index=True, return_counts=True)
    # per feature min/max of x, y, z over its triangles' vertices
    lo = np.minimum.reduceat(tris.min(axis=1), first)
    hi = np.maximum.reduceat(tris.max(axis=1), first)
    env = np.stack([lo[:, 0], hi[:, 0], lo[:, 1], hi[:, 1], lo[:, 2], hi[:, 2]], axis=1)
    heads = _headers(len(present), srs_id, env).tobytes()
    bounds[present] = np.column_stack([lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]])
    # multipolygon header per feature: byte order, type, polygon count
    multi = np.zeros(len(present), dtype=np.dtype([("order", "u1"), ("type", "<u4"), ("count", "<u4")]))
    multi["order"], multi["type"], multi["count"] = 1, _WKB_MULTILINESTRING_Z if rings else _WKB_MULTIPOLYGON_Z, counts
    multi_bytes = multi.tobytes()
    out = [empty] * n_features
    size, hsize, msize = records.dtype.itemsize, _HEADER.itemsize, multi.dtype.itemsize
    for k, (feature, start, count) in enumerate(zip(present.tolist(), first.tolist(), counts.tolist())):
        out[feature] = b"".join((heads[k * hsize:(k + 1) * hsize], multi_bytes[k * msize:(k + 1) * msize],
                                 body[start * size:(start + count) * size]))
    return out, bounds


def line_blobs(lines: list[np.ndarray], srs_id: int) -> tuple[list[bytes], np.ndarray]:
    """LineString Z blobs (lines with fewer than 2 points are empty) and (n, 4) bounds."""
    bounds = np.full((len(lines), 4), np.nan)
    empty = _empty_blob(srs_id, "LINESTRING")
    out = [empty] * len(lines)
    ok = [i for i, ln in enumerate(lines) if len(ln) >= 2]
    if not ok:
        return out, bounds
    lo = np.array([lines[i].min(axis=0) for i in ok])
    hi = np.array([lines[i].max(axis=0) for i in ok])
    env = np.stack([lo[:, 0], hi[:, 0], lo[:, 1], hi[:, 1], lo[:, 2], hi[:, 2]], axis=1)
    heads = _headers(len(ok), srs_id, env).tobytes()
    bounds[ok] = np.column_stack([lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]])
    hsize = _HEADER.itemsize
    wkb_head = np.zeros(1, dtype=np.dtype([("order", "u1"), ("type", "<u4")]))
    wkb_head["order"], wkb_head["type"] = 1, _WKB_LINESTRING_Z
    prefix = wkb_head.tobytes()
    for k, i in enumerate(ok):
        coords = np.ascontiguousarray(lines[i], dtype="<f8")
        out[i] = b"".join((heads[k * hsize:(k + 1) * hsize], prefix,
                           np.uint32(len(coords)).astype("<u4").tobytes(), coords.tobytes()))
    return out, bounds


def shapely_blobs(geoms: np.ndarray, srs_id: int, geometry_type: str) -> tuple[list[bytes], np.ndarray]:
    """Blobs of arbitrary shapely geometries (dissolved layers); points get no envelope."""
    import shapely

    bounds = np.full((len(geoms), 4), np.nan)
    empty = _empty_blob(srs_id, geometry_type)
    out = [empty] * len(geoms)
    for i, g in enumerate(geoms):
        if g is None or g.is_empty:
            continue
        wkb = shapely.to_wkb(g, flavor="iso", output_dimension=3, byte_order=1)
        xyz = shapely.get_coordinates(g, include_z=True)
        lo, hi = xyz.min(axis=0), xyz.max(axis=0)
        bounds[i] = (lo[0], lo[1], hi[0], hi[1])
        if geometry_type == "POINT":
            # little endian, no envelope (GDAL writes none for points)
            out[i] = struct.pack("<2sBBi", b"GP", 0, 0x01, srs_id) + wkb
        else:
            env = np.array([[lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]]])
            out[i] = _headers(1, srs_id, env).tobytes() + wkb
    return out, bounds


def _quote(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


_CORE_DDL = (
    "CREATE TABLE gpkg_spatial_ref_sys (srs_name TEXT NOT NULL,srs_id INTEGER NOT NULL PRIMARY KEY,"
    "organization TEXT NOT NULL,organization_coordsys_id INTEGER NOT NULL,definition  TEXT NOT NULL,"
    "description TEXT)",
    "CREATE TABLE gpkg_contents (table_name TEXT NOT NULL PRIMARY KEY,data_type TEXT NOT NULL,"
    "identifier TEXT UNIQUE,description TEXT DEFAULT '',last_change DATETIME NOT NULL DEFAULT "
    "(strftime('%Y-%m-%dT%H:%M:%fZ','now')),min_x DOUBLE, min_y DOUBLE,max_x DOUBLE, max_y DOUBLE,"
    "srs_id INTEGER,CONSTRAINT fk_gc_r_srs_id FOREIGN KEY (srs_id) REFERENCES gpkg_spatial_ref_sys(srs_id))",
    "CREATE TABLE gpkg_ogr_contents(table_name TEXT NOT NULL PRIMARY KEY,feature_count INTEGER DEFAULT NULL)",
    "CREATE TABLE gpkg_geometry_columns (table_name TEXT NOT NULL,column_name TEXT NOT NULL,"
    "geometry_type_name TEXT NOT NULL,srs_id INTEGER NOT NULL,z TINYINT NOT NULL,m TINYINT NOT NULL,"
    "CONSTRAINT pk_geom_cols PRIMARY KEY (table_name, column_name),CONSTRAINT uk_gc_table_name UNIQUE "
    "(table_name),CONSTRAINT fk_gc_tn FOREIGN KEY (table_name) REFERENCES gpkg_contents(table_name),"
    "CONSTRAINT fk_gc_srs FOREIGN KEY (srs_id) REFERENCES gpkg_spatial_ref_sys (srs_id))",
    "CREATE TABLE gpkg_extensions (table_name TEXT,column_name TEXT,extension_name TEXT NOT NULL,"
    "definition TEXT NOT NULL,scope TEXT NOT NULL,CONSTRAINT ge_tce UNIQUE (table_name, column_name, "
    "extension_name))",
)
_DEFAULT_SRS = (
    ("Undefined Cartesian SRS", -1, "NONE", -1, "undefined", "undefined Cartesian coordinate reference system"),
    ("Undefined geographic SRS", 0, "NONE", 0, "undefined", "undefined geographic coordinate reference system"),
    ("WGS 84 geodetic", 4326, "EPSG", 4326,
     'GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563,AUTHORITY["EPSG","7030"]],'
     'AUTHORITY["EPSG","6326"]],PRIMEM["Greenwich",0,AUTHORITY["EPSG","8901"]],UNIT["degree",'
     '0.0174532925199433,AUTHORITY["EPSG","9122"]],AXIS["Latitude",NORTH],AXIS["Longitude",EAST],'
     'AUTHORITY["EPSG","4326"]]', "longitude/latitude coordinates in decimal degrees on the WGS 84 spheroid"),
)


def _rtree_triggers(table: str) -> list[str]:
    """GDAL's triggers keeping ``rtree_<table>_geom`` in step with later edits (by GDAL/QGIS)."""
    t, r = _quote(table), _quote(f"rtree_{table}_geom")
    bbox = 'ST_MinX(NEW."geom"), ST_MaxX(NEW."geom"),ST_MinY(NEW."geom"), ST_MaxY(NEW."geom")'
    name = lambda suffix: _quote(f"rtree_{table}_geom_{suffix}")  # noqa: E731
    return [
        f'CREATE TRIGGER {name("insert")} AFTER INSERT ON {t} WHEN (new."geom" NOT NULL AND NOT '
        f'ST_IsEmpty(NEW."geom")) BEGIN INSERT OR REPLACE INTO {r} VALUES (NEW."fid",{bbox}); END',
        f'CREATE TRIGGER {name("update6")} AFTER UPDATE OF "geom" ON {t} WHEN OLD."fid" = NEW."fid" AND '
        f'(NEW."geom" NOTNULL AND NOT ST_IsEmpty(NEW."geom")) AND (OLD."geom" NOTNULL AND NOT '
        f'ST_IsEmpty(OLD."geom")) BEGIN UPDATE {r} SET minx = ST_MinX(NEW."geom"), maxx = '
        f'ST_MaxX(NEW."geom"),miny = ST_MinY(NEW."geom"), maxy = ST_MaxY(NEW."geom") WHERE id = NEW."fid";END',
        f'CREATE TRIGGER {name("update7")} AFTER UPDATE OF "geom" ON {t} WHEN OLD."fid" = NEW."fid" AND '
        f'(NEW."geom" NOTNULL AND NOT ST_IsEmpty(NEW."geom")) AND (OLD."geom" ISNULL OR '
        f'ST_IsEmpty(OLD."geom")) BEGIN INSERT INTO {r} VALUES (NEW."fid",{bbox}); END',
        f'CREATE TRIGGER {name("update2")} AFTER UPDATE OF "geom" ON {t} WHEN OLD."fid" = NEW."fid" AND '
        f'(NEW."geom" ISNULL OR ST_IsEmpty(NEW."geom")) BEGIN DELETE FROM {r} WHERE id = OLD."fid"; END',
        f'CREATE TRIGGER {name("update5")} AFTER UPDATE ON {t} WHEN OLD."fid" != NEW."fid" AND '
        f'(NEW."geom" NOTNULL AND NOT ST_IsEmpty(NEW."geom")) BEGIN DELETE FROM {r} WHERE id = OLD."fid"; '
        f'INSERT OR REPLACE INTO {r} VALUES (NEW."fid",{bbox}); END',
        f'CREATE TRIGGER {name("update4")} AFTER UPDATE ON {t} WHEN OLD."fid" != NEW."fid" AND '
        f'(NEW."geom" ISNULL OR ST_IsEmpty(NEW."geom")) BEGIN DELETE FROM {r} WHERE id IN '
        f'(OLD."fid", NEW."fid"); END',
        f'CREATE TRIGGER {name("delete")} AFTER DELETE ON {t} WHEN old."geom" NOT NULL BEGIN DELETE FROM '
        f'{r} WHERE id = OLD."fid"; END',
    ]


def _column_values(values: Sequence, dtype: str) -> list:
    """Python values for sqlite3: NaN/None as NULL, numpy scalars as int/float/bool."""
    if dtype == "object":
        return [None if v is None or (isinstance(v, float) and v != v) else str(v) for v in values]
    if dtype == "float64":
        arr = np.asarray(values, dtype=float)
        return [None if v != v else v for v in arr.tolist()]
    if dtype == "bool":
        return [int(bool(v)) for v in values]
    return np.asarray(values, dtype=np.int64).tolist()


def write_gpkg(path: str | Path, layers: list[GpkgLayer], srs: GpkgSrs) -> None:
    """Write ``layers`` (in order) into a new GeoPackage at ``path`` (which must not exist).

    Written unsynchronised and without a journal: the caller writes a temporary file and
    renames it only on success (:func:`hdgis._atomic.atomic_output`), fsyncing first.
    """
    connection = sqlite3.connect(path, isolation_level=None)
    try:
        connection.execute("PRAGMA journal_mode = OFF")
        connection.execute("PRAGMA synchronous = OFF")
        connection.execute(f"PRAGMA application_id = {_APPLICATION_ID}")
        connection.execute(f"PRAGMA user_version = {_USER_VERSION}")
        connection.execute("BEGIN")
        for ddl in _CORE_DDL:
            connection.execute(ddl)
        connection.executemany("INSERT INTO gpkg_spatial_ref_sys VALUES (?, ?, ?, ?, ?, ?)", _DEFAULT_SRS)
        if srs.srs_id not in (-1, 0, 4326):
            connection.execute("INSERT INTO gpkg_spatial_ref_sys VALUES (?, ?, ?, ?, ?, ?)",
                               (srs.name, srs.srs_id, srs.organization, srs.organization_id, srs.definition,
                                srs.description))
        for layer in layers:
            _write_layer(connection, layer, srs.srs_id)
        connection.execute("COMMIT")
    finally:
        connection.close()


def _write_layer(connection: sqlite3.Connection, layer: GpkgLayer, srs_id: int) -> None:
    table = _quote(layer.name)
    columns = "".join(f", {_quote(name)} {_SQL_TYPES[dtype]}" for name, dtype in layer.fields.items())
    connection.execute(f'CREATE TABLE {table} ( "fid" INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, '
                       f'"geom" {layer.geometry_type}{columns})')
    n = len(layer.blobs)
    values = [_column_values(layer.columns[name], dtype) for name, dtype in layer.fields.items()]
    placeholders = ", ".join("?" * (1 + len(values)))
    names = ", ".join(['"geom"'] + [_quote(name) for name in layer.fields])
    connection.executemany(f"INSERT INTO {table} ({names}) VALUES ({placeholders})",
                           zip(layer.blobs, *values) if values else ((b,) for b in layer.blobs))
    bounds = layer.bounds if len(layer.bounds) == n else np.full((n, 4), np.nan)
    present = np.isfinite(bounds).all(axis=1)
    extent = (None,) * 4
    if present.any():
        b = bounds[present]
        # 16 significant digits, as GDAL writes the extent
        extent = tuple(float(f"{v:.16g}") for v in (b[:, 0].min(), b[:, 1].min(), b[:, 2].max(), b[:, 3].max()))
    connection.execute("INSERT INTO gpkg_contents (table_name, data_type, identifier, description, "
                       "min_x, min_y, max_x, max_y, srs_id) VALUES (?, 'features', ?, '', ?, ?, ?, ?, ?)",
                       (layer.name, layer.name, *extent, srs_id))
    connection.execute("INSERT INTO gpkg_geometry_columns VALUES (?, 'geom', ?, ?, 1, 0)",
                       (layer.name, layer.geometry_type, srs_id))
    connection.execute("INSERT INTO gpkg_ogr_contents VALUES (?, ?)", (layer.name, n))
    # spatial index: filled from the bounds computed with the blobs (GDAL's own layout)
    rtree = _quote(f"rtree_{layer.name}_geom")
    connection.execute(f"CREATE VIRTUAL TABLE {rtree} USING rtree(id, minx, maxx, miny, maxy)")
    fids = np.flatnonzero(present) + 1  # fids are 1..n in insertion order
    b = bounds[present]
    connection.executemany(f"INSERT INTO {rtree} VALUES (?, ?, ?, ?, ?)",
                           zip(fids.tolist(), b[:, 0].tolist(), b[:, 2].tolist(), b[:, 1].tolist(),
                               b[:, 3].tolist()))
    connection.execute("INSERT INTO gpkg_extensions VALUES (?, 'geom', 'gpkg_rtree_index', "
                       "'http://www.geopackage.org/spec120/#extension_rtree', 'write-only')", (layer.name,))
    for trigger in _rtree_triggers(layer.name):
        connection.execute(trigger)
    lower = layer.name.replace("'", "''")
    connection.execute(f'CREATE TRIGGER {_quote("trigger_insert_feature_count_" + layer.name)} AFTER INSERT '
                       f"ON {table} BEGIN UPDATE gpkg_ogr_contents SET feature_count = feature_count + 1 "
                       f"WHERE lower(table_name) = lower('{lower}'); END")
    connection.execute(f'CREATE TRIGGER {_quote("trigger_delete_feature_count_" + layer.name)} AFTER DELETE '
                       f"ON {table} BEGIN UPDATE gpkg_ogr_contents SET feature_count = feature_count - 1 "
                       f"WHERE lower(table_name) = lower('{lower}'); END")


_GDAL_TYPE_NAMES = {"LINESTRING": "LineString", "MULTIPOLYGON": "MultiPolygon", "POLYGON": "Polygon",
                    "POINT": "Point", "MULTILINESTRING": "MultiLineString", "MULTIPOINT": "MultiPoint",
                    "GEOMETRY": "Unknown"}


def feature_tables(path: str | Path) -> list[tuple[str, str, int]]:
    """(layer, geometry type as GDAL names it, feature count) of each feature table, in order.

    What ``pyogrio.list_layers`` + ``read_info`` report for the files :func:`write_gpkg`
    makes, read with sqlite3 alone (pyogrio's import costs ~0.5 s, see the module docstring);
    meant for ``hdgis xodr2gpkg``'s summary.
    """
    with sqlite3.connect(f"file:{Path(path)}?mode=ro", uri=True) as connection:
        rows = connection.execute(
            "SELECT g.table_name, g.geometry_type_name, g.z, o.feature_count FROM gpkg_geometry_columns g "
            "JOIN gpkg_contents c ON c.table_name = g.table_name "
            "LEFT JOIN gpkg_ogr_contents o ON o.table_name = g.table_name ORDER BY c.rowid").fetchall()
        out = []
        for name, type_name, has_z, count in rows:
            if count is None:  # a file written without GDAL's feature counts
                count = connection.execute(f"SELECT count(*) FROM {_quote(name)}").fetchone()[0]
            gdal_name = _GDAL_TYPE_NAMES.get(str(type_name).upper(), str(type_name))
            out.append((name, gdal_name + (" Z" if has_z else ""), int(count)))
    return out
