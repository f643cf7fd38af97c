"""Assemble the six layers of GDAL's XODR driver from a parsed map.

Field names, order and dtypes, layer order and feature order follow GDAL 3.10+
(roads by id string, lane sections by s, lanes by id; objects and signals by id
within their road). Mesh layers: with ``mesh="inline"`` (GDAL's layout) MultiPolygon Z
with one triangle per polygon; with ``mesh="footprint"`` each feature's valid footprint
(:mod:`hdgis.xodr.footprint`), the triangles in a companion layer
(:data:`hdgis.layers.TRIANGLE_LAYERS`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from collections.abc import Iterable
from typing import TYPE_CHECKING, Callable

import numpy as np

from hdgis.errors import XodrError, XodrWarning
from hdgis.layers import LAYER_ORDER, TRIANGLE_FIELDS, TRIANGLE_LAYERS
from hdgis.xodr._poly import TooManySamples
from hdgis.xodr.elements import OpenDriveMap
from hdgis.xodr.road import RoadGeometry

if TYPE_CHECKING:  # heavy imports only where frames or shapely geometries are made
    import geopandas as gpd
    import pyproj

__all__ = ["LAYER_ORDER", "FIELDS", "MESH_MODES", "LayerTable", "build_tables", "build_layers", "map_crs",
           "to_frame", "fields_of"]

#: How mesh layers travel: ``"footprint"`` (valid footprints + triangle layers, the default)
#: or ``"inline"`` (GDAL's layout: the triangles in the layer itself, invalid under OGC).
MESH_MODES = ("footprint", "inline")


#: Field name -> numpy/pandas dtype, per layer, in GDAL's order.
FIELDS: dict[str, dict[str, str]] = {
    "ReferenceLine": {"ID": "object", "Length": "float64", "Junction": "object"},
    "LaneBorder": {"ID": "int32", "RoadID": "object", "Type": "object", "Predecessor": "int32",
                   "Successor": "int32"},
    "RoadMark": {"RoadID": "object", "LaneID": "int32", "Type": "object"},
    "RoadObject": {"ObjectID": "object", "RoadID": "object", "Type": "object", "Name": "object"},
    "Lane": {"LaneID": "int32", "RoadID": "object", "Type": "object", "Predecessor": "int32",
             "Successor": "int32"},
    "RoadSignal": {"SignalID": "object", "RoadID": "object", "Type": "object", "SubType": "object",
                   "HOffset": "float64", "Pitch": "float64", "Roll": "float64", "Orientation": "object",
                   "Name": "object", "Dynamic": "bool"},
}


def fields_of(layer: str) -> dict[str, str]:
    """The fields of a layer: one of :data:`FIELDS` or a triangle layer's."""
    return TRIANGLE_FIELDS if layer in _TRIANGLE_NAMES else FIELDS[layer]


_TRIANGLE_NAMES = frozenset(TRIANGLE_LAYERS.values())


def map_crs(odr: OpenDriveMap, override: pyproj.CRS | str | None = None) -> pyproj.CRS | None:
    """The map's CRS from ``<geoReference>`` (PROJ string or EPSG code), or ``override``."""
    text = (odr.proj or "").strip()
    if override is None and not text:
        warnings.warn(f"{odr.path}: no <geoReference>: layers have no CRS (set one with crs=/--crs)",
                      XodrWarning, stacklevel=3)
        return None  # without pyproj: its import alone costs ~0.1 s
    import pyproj

    from hdgis.crs import parse_crs, refuse_unsafe
    from hdgis.errors import InputError

    if override is not None:
        return parse_crs(override, "crs")
    refuse_unsafe(text, f"{odr.path}: <geoReference>")  # before the from_proj4 fallback below
    try:
        return parse_crs(text, "<geoReference>")
    except InputError:
        pass
    if "+proj" not in text:
        warnings.warn(f"{odr.path}: <geoReference> {text[:60]!r} is not a usable PROJ string: "
                      "layers have no CRS (set one with crs=/--crs)", XodrWarning, stacklevel=3)
        return None
    try:
        return pyproj.CRS.from_proj4(text)
    except pyproj.exceptions.CRSError as error:
        warnings.warn(f"{odr.path}: <geoReference> not understood ({error}); layers have no CRS",
                      XodrWarning, stacklevel=3)
        return None


class _MeshCollector:
    """Triangles of many features, turned into MultiPolygons in one vectorised pass."""

    #: Triangles with less area than this (m²) carry no surface: strips where a lane
    #: starts or ends at zero width, caps of collinear outline corners.
    MIN_AREA = 1e-9

    def __init__(self, keep_degenerate: bool = False) -> None:
        self.keep_degenerate = keep_degenerate  # GDAL writes them; --compat gdal keeps them too
        self.tris: list[np.ndarray] = []
        self.owner: list[np.ndarray] = []
        self.n = 0
        self.dropped = (np.empty((0, 3)), np.empty(0, dtype=np.int64))  # set by triangles()

    def add(self, tris: np.ndarray) -> None:
        if len(tris):
            self.tris.append(tris)
            self.owner.append(np.full(len(tris), self.n))
        self.n += 1

    def triangles(self, transform: Callable[[np.ndarray], np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """All kept triangles (M, 3, 3), transformed, and their feature index (M,), non-decreasing."""
        if not self.tris:
            return np.empty((0, 3, 3)), np.empty(0, dtype=np.int64)
        tris = np.concatenate(self.tris)
        owner = np.concatenate(self.owner)
        keep = np.isfinite(tris).all(axis=(1, 2))  # corrupt input values cannot be written
        if not self.keep_degenerate:
            area2 = np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
            keep &= area2 >= 2 * self.MIN_AREA
        # the faces dropped for lack of area, kept so that such a feature keeps its position
        flat = ~keep & np.isfinite(tris).all(axis=(1, 2))
        self.dropped = (transform(tris[flat].reshape(-1, 3)), np.repeat(owner[flat], 3))
        if not keep.all():
            tris, owner = tris[keep], owner[keep]
        return transform(tris.reshape(-1, 3)).reshape(-1, 3, 3), owner

    def geometries(self, transform: Callable[[np.ndarray], np.ndarray], rings: bool = False) -> np.ndarray:
        """One shapely MultiPolygon Z per feature (empty where it has no triangle); with
        ``rings``, a MultiLineString Z of the triangles' closed rings."""
        import shapely

        tris, owner = self.triangles(transform)
        out = np.full(self.n, None, dtype=object)
        out[:] = shapely.from_wkt("MULTILINESTRING Z EMPTY" if rings else "MULTIPOLYGON Z EMPTY")
        if not len(tris):
            return out
        closed = np.concatenate([tris, tris[:, :1]], axis=1)
        present, compact = np.unique(owner, return_inverse=True)
        if rings:
            lines = shapely.linestrings(closed.reshape(-1, 3), indices=np.repeat(np.arange(len(tris)), 4))
            out[present] = shapely.multilinestrings(lines, indices=compact)
        else:
            out[present] = shapely.multipolygons(shapely.polygons(closed), indices=compact)
        return out


def _clean_lines(lines: list[np.ndarray], transform: Callable[[np.ndarray], np.ndarray]) -> list[np.ndarray]:
    """Finite vertices only, transformed; a line left with fewer than 2 vertices becomes empty."""
    out = []
    for ln in lines:
        ln = ln[np.isfinite(ln).all(axis=1)] if len(ln) else ln
        out.append(transform(ln) if len(ln) >= 2 else np.empty((0, 3)))
    return out


def _line_geometries(lines: list[np.ndarray]) -> np.ndarray:
    import shapely

    out = np.empty(len(lines), dtype=object)
    ok = [i for i, ln in enumerate(lines) if len(ln) >= 2]
    if ok:
        coords = np.concatenate([lines[i] for i in ok])
        idx = np.repeat(np.arange(len(ok)), [len(lines[i]) for i in ok])
        out[ok] = shapely.linestrings(coords, indices=idx)
    for i, ln in enumerate(lines):
        if len(ln) < 2:
            out[i] = shapely.from_wkt("LINESTRING Z EMPTY")
    return out


@dataclass
class LayerTable:
    """One layer before it becomes a GeoDataFrame or a GeoPackage table.

    Exactly one geometry source is set: ``lines`` (LineString layers), ``mesh``
    (MultiPolygon-of-triangles layers) or ``geoms`` (shapely: dissolved layers, points).
    Coordinates are final (header offset applied).
    """

    name: str
    rows: dict[str, list]
    lines: list[np.ndarray] | None = None
    mesh: tuple[np.ndarray, np.ndarray, int] | None = None  # triangles, owner, feature count
    geoms: np.ndarray | None = None
    crs: "pyproj.CRS | None" = field(default=None, repr=False)

    def geometries(self) -> np.ndarray:
        """Shapely geometries, one per feature."""
        if self.geoms is not None:
            return self.geoms
        if self.lines is not None:
            return _line_geometries(self.lines)
        collector = _MeshCollector(keep_degenerate=True)  # already filtered
        tris, owner, n = self.mesh
        collector.tris, collector.owner, collector.n = ([tris], [owner], n) if len(tris) else ([], [], n)
        return collector.geometries(lambda c: c, rings=self.name in _TRIANGLE_NAMES)


def to_frame(table: LayerTable) -> "gpd.GeoDataFrame":
    """The layer as a GeoDataFrame with GDAL's field names and dtypes."""
    import geopandas as gpd
    import pandas as pd

    data = {name: pd.Series(table.rows.get(name, []), dtype=dtype)
            for name, dtype in fields_of(table.name).items()}
    geoms = table.geometries()
    crs = table.crs
    return gpd.GeoDataFrame(pd.DataFrame(data), geometry=gpd.GeoSeries(geoms if len(geoms) else [], crs=crs),
                            crs=crs)


def build_layers(odr: OpenDriveMap, *, eps: float, compat: bool, layers: Iterable[str] | None = None,
                 dissolve_tin: bool = False, apply_offset: bool = False,
                 crs: pyproj.CRS | str | None = None, mesh: str = "inline") -> dict[str, gpd.GeoDataFrame]:
    """The requested layers (default: all six) as GeoDataFrames, in GDAL's layer order."""
    tables = build_tables(odr, eps=eps, compat=compat, layers=layers, dissolve_tin=dissolve_tin,
                          apply_offset=apply_offset, crs=crs, mesh=mesh)
    return {name: to_frame(table) for name, table in tables.items()}


def build_tables(odr: OpenDriveMap, *, eps: float, compat: bool, layers: Iterable[str] | None = None,
                 dissolve_tin: bool = False, apply_offset: bool = False,
                 crs: pyproj.CRS | str | None = None, mesh: str = "inline") -> dict[str, LayerTable]:
    """The requested layers (default: all six) as :class:`LayerTable`, in GDAL's layer order;
    with ``mesh="footprint"`` the mesh layers' triangle layers follow, in the same order."""
    wanted = [name for name in LAYER_ORDER if layers is None or name in layers]
    need = set(wanted)
    crs_obj = map_crs(odr, crs)
    transform = _offset_transform(odr.offset if apply_offset else None)

    rows = {name: {f: [] for f in FIELDS[name]} for name in LAYER_ORDER}
    ref_lines, border_lines = [], []
    marks, objects, lanes_mesh, signals = (_MeshCollector(keep_degenerate=compat) for _ in range(4))
    signal_points, object_points = [], []  # each element's own position (s, t, zOffset)
    for road in odr.roads:
        try:
            _road_features(road, eps, compat, need, dissolve_tin, rows, ref_lines, border_lines, marks,
                           objects, lanes_mesh, signals, signal_points, object_points)
        except TooManySamples as error:
            # numbers out of any realistic range (checked before anything is allocated): name
            # the road. Any other exception here is an engine bug, not bad input: it surfaces.
            raise XodrError(f"road {road.id!r}: cannot evaluate its geometry: {error}", odr.path,
                            road.sourceline) from None
    return _assemble(wanted, rows, ref_lines, border_lines, marks, objects, lanes_mesh, signals,
                     signal_points, object_points, dissolve_tin, transform, crs_obj, mesh == "footprint")


def _add_row(columns: dict[str, list], **values) -> None:
    """Append one feature's attributes to a layer's column lists (a KeyError names a field
    the layer does not have)."""
    for name, value in values.items():
        columns[name].append(value)


def _road_features(road, eps, compat, need, dissolve_tin, rows, ref_lines, border_lines, marks, objects,
                   lanes_mesh, signals, signal_points, object_points) -> None:
    """Append one road's features to the per-layer collectors."""
    geo = RoadGeometry(road, eps, compat)
    if "ReferenceLine" in need:
        ref_lines.append(geo.reference_line())
        _add_row(rows["ReferenceLine"], ID=road.id, Length=road.length, Junction=road.junction)
    # features are planned first, then all their surface points evaluated in one pass
    pending_borders, pending_lanes, pending_marks = [], [], []
    for index, sec in enumerate(road.sections):
        for lane in sec.lanes.values():
            if "LaneBorder" in need:
                pending_borders.append(geo.lane_border(index, lane))
                _add_row(rows["LaneBorder"], ID=lane.id, RoadID=road.id, Type=lane.type,
                         Predecessor=lane.predecessor, Successor=lane.successor)
            if "Lane" in need and lane.id != 0:
                pending_lanes.append(geo.lane_mesh(index, lane))
                _add_row(rows["Lane"], LaneID=lane.id, RoadID=road.id, Type=lane.type,
                         Predecessor=lane.predecessor, Successor=lane.successor)
            if "RoadMark" in need:
                for piece in geo.mark_pieces(index, lane):
                    pending_marks.append(geo.mark_mesh(index, lane, piece))
                    _add_row(rows["RoadMark"], RoadID=road.id, LaneID=lane.id, Type=piece.type)
    pts = geo.resolve()
    border_lines.extend(f(pts) for f in pending_borders)
    for f in pending_lanes:
        lanes_mesh.add(f(pts))
    for f in pending_marks:
        marks.add(f(pts))
    pending_objects, pending_signals = [], []
    if "RoadObject" in need:
        for obj in road.objects:
            pending_objects.append(geo.object_mesh(obj))
            object_points.append(geo.xyz(np.array([obj.s0]), obj.t0, obj.z0)[0])
            _add_row(rows["RoadObject"], ObjectID=obj.id, RoadID=road.id, Type=obj.type, Name=obj.name)
    if "RoadSignal" in need:
        for sig in road.signals:
            signal_points.append(geo.signal_point(sig))
            if not dissolve_tin:
                pending_signals.append(geo.signal_mesh(sig))
            _add_row(rows["RoadSignal"], SignalID=sig.id, RoadID=road.id, Type=sig.type, SubType=sig.subtype,
                     HOffset=sig.h_offset, Pitch=sig.pitch, Roll=sig.roll, Orientation=sig.orientation,
                     Name=sig.name, Dynamic=sig.dynamic)
    placed = geo.resolve_placements()
    for f in pending_objects:
        objects.add(f(placed))
    for f in pending_signals:
        signals.add(f(placed))



def _assemble(wanted, rows, ref_lines, border_lines, marks, objects, lanes_mesh, signals, signal_points,
              object_points, dissolve_tin, transform, crs_obj, footprint: bool) -> dict[str, LayerTable]:
    out: dict[str, LayerTable] = {}
    companions: dict[str, LayerTable] = {}
    meshes = {"RoadMark": marks, "RoadObject": objects, "Lane": lanes_mesh, "RoadSignal": signals}
    for name in wanted:
        table = LayerTable(name, rows[name], crs=crs_obj)
        if name == "ReferenceLine":
            table.lines = _clean_lines(ref_lines, transform)
        elif name == "LaneBorder":
            table.lines = _clean_lines(border_lines, transform)
        elif name == "RoadSignal" and dissolve_tin:
            import shapely

            pts = np.array(signal_points).reshape(-1, 3)
            table.geoms = shapely.points(transform(pts)) if len(pts) else np.empty(0, dtype=object)
        elif dissolve_tin and name in ("RoadMark", "Lane"):
            table.geoms = _dissolve(meshes[name].geometries(transform))
        else:
            collector = meshes[name]
            tris, owner = collector.triangles(transform)
            if footprint:
                from hdgis.xodr.footprint import footprints

                anchors = {"RoadSignal": signal_points, "RoadObject": object_points}.get(name)
                if anchors is not None:
                    anchors = transform(np.array(anchors, dtype=float).reshape(-1, 3))
                table.geoms = footprints(tris, owner, collector.n, *collector.dropped, anchors=anchors)
                present, compact = np.unique(owner, return_inverse=True)
                companions[TRIANGLE_LAYERS[name]] = LayerTable(
                    TRIANGLE_LAYERS[name], {"FeatureID": (present + 1).tolist()},
                    mesh=(tris, compact.reshape(-1), len(present)), crs=crs_obj)
            else:
                table.mesh = (tris, owner, collector.n)
        out[name] = table
    return {**out, **companions}


def _dissolve(geoms: np.ndarray) -> np.ndarray:
    """One Polygon Z per feature: the union of its triangles (largest part if it falls apart)."""
    import shapely

    out = np.empty(len(geoms), dtype=object)
    for i, g in enumerate(geoms):
        if g is None or g.is_empty:
            out[i] = shapely.from_wkt("POLYGON Z EMPTY")
            continue
        parts = shapely.get_parts(g)
        u = shapely.union_all(shapely.make_valid(parts))
        if u.geom_type != "Polygon":
            polys = [p for p in shapely.get_parts(u) if p.geom_type == "Polygon"]
            u = max(polys, key=lambda p: p.area) if polys else shapely.from_wkt("POLYGON Z EMPTY")
        if not u.has_z and not u.is_empty:
            # interpolate z from the triangles' vertices at the dissolved outline
            src = shapely.get_coordinates(g, include_z=True)
            from scipy.spatial import cKDTree

            tree = cKDTree(src[:, :2])
            xy = shapely.get_coordinates(u)
            _, k = tree.query(xy)
            u = shapely.set_coordinates(u, np.column_stack([xy, src[k, 2]]))
        out[i] = u
    return out


def _offset_transform(offset):
    """Header <offset> (x, y, z, hdg): rotate by hdg, then shift; identity when absent."""
    if not offset or all(v == 0 for v in offset):
        return lambda c: c
    ox, oy, oz, hdg = offset
    ch, sh = math.cos(hdg), math.sin(hdg)

    def apply(c: np.ndarray) -> np.ndarray:
        c = np.array(c, dtype=float, copy=True)
        x, y = c[:, 0].copy(), c[:, 1].copy()
        c[:, 0] = ch * x - sh * y + ox
        c[:, 1] = sh * x + ch * y + oy
        c[:, 2] += oz
        return c

    return apply
