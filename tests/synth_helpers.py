"""Small programmatic maps for the synth and render tests."""

from __future__ import annotations

import geopandas as gpd
import numpy as np
import shapely

CRS = "EPSG:25832"


def tin(tris: np.ndarray) -> shapely.MultiPolygon:
    """One MultiPolygon Z of triangles, the layer contract of hdgis.layers."""
    return shapely.MultiPolygon([shapely.Polygon(t) for t in np.asarray(tris, float)])


def strip(x0: float, x1: float, y0: float, y1: float, z: float = 0.0, step: float = 1.0,
          slope: float = 0.0) -> np.ndarray:
    """A lane-like triangle strip over [x0, x1] x [y0, y1], z = z + slope * x."""
    xs = np.arange(x0, x1 + 1e-9, step)
    lo = np.column_stack([xs, np.full_like(xs, y0), z + slope * xs])
    hi = np.column_stack([xs, np.full_like(xs, y1), z + slope * xs])
    first = np.stack([lo[:-1], lo[1:], hi[1:]], axis=1)
    second = np.stack([lo[:-1], hi[1:], hi[:-1]], axis=1)
    return np.concatenate([first, second])


def box(x0, y0, z0, dx, dy, dz) -> np.ndarray:
    """The 12 triangles of a closed box."""
    v = np.array([[x0 + i * dx, y0 + j * dy, z0 + k * dz] for k in (0, 1) for j in (0, 1) for i in (0, 1)])
    faces = [(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4),
             (2, 6, 3), (3, 6, 7), (0, 4, 2), (2, 4, 6), (1, 3, 5), (3, 7, 5)]
    return v[np.array(faces)]


def small_map() -> dict[str, gpd.GeoDataFrame]:
    """Two lanes with a road mark on their shared border, a tree and a sign."""
    lanes = gpd.GeoDataFrame(
        {"LaneID": [-1, 1], "RoadID": ["1", "1"], "Type": ["driving", "sidewalk"]},
        geometry=[tin(strip(0, 40, -3.5, 0.0, step=2.0, slope=0.01)),
                  tin(strip(0, 40, 0.0, 3.5, step=2.0, slope=0.01))], crs=CRS)
    mark_tris = strip(0, 40, -0.06, 0.06, step=2.0, slope=0.01)
    marks = gpd.GeoDataFrame({"RoadID": ["1"], "LaneID": [0], "Type": ["solid"]},
                             geometry=[tin(mark_tris)], crs=CRS)
    objects = gpd.GeoDataFrame(
        {"ObjectID": ["7"], "RoadID": ["1"], "Type": ["tree"], "Name": ["oak"]},
        geometry=[tin(box(10, 6, 0, 2, 2, 2))], crs=CRS)
    signals = gpd.GeoDataFrame(
        {"SignalID": ["9"], "RoadID": ["1"], "Type": ["206"], "SubType": [""], "Name": [""],
         "Dynamic": [0]},
        geometry=[tin(box(20, -5, 2, 0.6, 0.2, 0.6))], crs=CRS)
    return {"Lane": lanes, "RoadMark": marks, "RoadObject": objects, "RoadSignal": signals}


def tri_area(tris: np.ndarray) -> float:
    cross = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    return float(0.5 * np.linalg.norm(cross, axis=1).sum())
