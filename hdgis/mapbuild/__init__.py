"""HD-map elements from a labelled point cloud, as the layers of ``xodr2gpkg``.

>>> from hdgis.lasio import read_cloud                          # doctest: +SKIP
>>> from hdgis.mapbuild import build_elements, write_elements  # doctest: +SKIP
>>> layers = build_elements(read_cloud("labelled.laz"))         # doctest: +SKIP
>>> write_elements(layers, "elements.gpkg")                     # doctest: +SKIP

Per class of the catalog (the point labels, ``class_id`` by default):

* pole, streetLamp, tree, building -> ``RoadObject`` (MultiPolygon Z: a pole's or trunk's
  circle, a building's footprint; fields X, Y, Z (ground), Height, Radius, Crown);
* trafficSign, trafficLight -> ``RoadSignal`` (Point Z at the sign's centre, Height, ZOffset);
* roadmark, crosswalk -> ``RoadMark`` (MultiPolygon Z), and each elongated mark's centre line
  as a ``LaneBorder`` of Type ``laneLine``: of the points the scan's intensity shows as paint
  (:mod:`hdgis.mapbuild.paint`), not a mapped line transferred onto bare road;
* curb -> ``LaneBorder`` of Type ``curb``.

Clusters are DBSCAN's in the horizontal plane with a radius from the cloud's own point
spacing; heights are above the ground the cloud's surface points give (labels without a
ground class: the points within 0.15 m of the lowest around them).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hdgis.errors import InputError
from hdgis.mapbuild.footprints import LINE_ASPECT  # noqa: F401  (the package's threshold; a leaf)

if TYPE_CHECKING:
    import geopandas as gpd

    from hdgis.catalog import Catalog
    from hdgis.lasio import PointCloud

__all__ = ["build_elements", "write_elements", "read_elements", "LAYERS", "OBJECT_CLASSES",
           "SIGNAL_CLASSES", "MARK_CLASSES"]

#: Output layers, in xodr2gpkg's order.
LAYERS = ("LaneBorder", "RoadMark", "RoadObject", "RoadSignal")
OBJECT_CLASSES = ("pole", "streetLamp", "tree", "building")
SIGNAL_CLASSES = ("trafficSign", "trafficLight")
MARK_CLASSES = ("roadmark", "crosswalk")
#: The smallest piece of kerb (m²) worth a line: 1 m of a 0.15 m kerb.
CURB_AREA = 0.15
#: Building pieces whose footprints come this close (m) are one building.
BUILDING_JOIN = 0.5


def build_elements(cloud: "PointCloud", catalog: "Catalog | None" = None, dim: str = "class_id",
                   min_points: int = 8) -> dict[str, "gpd.GeoDataFrame"]:
    """The elements of ``cloud``'s labelled points (``dim``), as GeoDataFrames per layer."""
    from hdgis.catalog import load_catalog
    from hdgis.mapbuild.ground import SURFACE_CLASSES, GroundModel
    from hdgis.mapbuild.points import point_elements, tree_elements

    catalog = catalog or load_catalog()
    if dim not in cloud.dims:
        raise InputError(f"the cloud has no dimension {dim!r} (has: {', '.join(sorted(cloud.dims))})")
    labels = np.asarray(cloud.dims[dim])
    ids = {name: catalog.by_name[name].id for name in catalog.by_name}
    surface = np.isin(labels, [ids[n] for n in SURFACE_CLASSES if n in ids])
    if not surface.any():  # labels without ground classes (a model's nine): the lowest echoes
        from hdgis.learn.features import height_above_ground

        surface = height_above_ground(cloud.xyz, 1.0) < 0.15
    ground = GroundModel(cloud.xyz[surface])

    def points_of(name: str) -> np.ndarray:
        return cloud.xyz[labels == ids[name]] if name in ids else np.empty((0, 3))

    objects = [point_elements(points_of(n), ids[n], ground, min_points, grounded=True)
               for n in ("pole", "streetLamp") if n in ids]
    if "tree" in ids:
        objects.append(tree_elements(points_of("tree"), ids["tree"], ground, min_points))
    signals = [point_elements(points_of(n), ids[n], ground, min_points) for n in SIGNAL_CLASSES if n in ids]
    from hdgis.mapbuild.layers import border_frame, mark_frames, object_frame, signal_frame

    buildings = _buildings(points_of("building"), ground, min_points) if "building" in ids else []
    marks, lines = mark_frames({n: _paint(cloud, labels, ids, n) for n in MARK_CLASSES if n in ids}, ids, ground,
                               min_points)
    curbs = _curbs(points_of("curb"), ids.get("curb", -1), min_points, ground) if "curb" in ids else []
    crs = cloud.crs
    return {"LaneBorder": border_frame(lines + curbs, crs), "RoadMark": marks.set_crs(crs, allow_override=True),
            "RoadObject": object_frame(objects, buildings, catalog, crs),
            "RoadSignal": signal_frame(signals, catalog, crs)}


def _paint(cloud: "PointCloud", labels: np.ndarray, ids: dict[str, int], name: str) -> np.ndarray:
    """The points of mark class ``name`` that the scan's intensity shows as paint
    (:func:`~hdgis.mapbuild.paint.painted`); all of them without intensity or bare road."""
    from hdgis.mapbuild.paint import ROAD_CLASSES, painted

    mark = labels == ids[name]
    if "intensity" not in cloud.dims or not mark.any():
        return cloud.xyz[mark]
    intensity = np.asarray(cloud.dims["intensity"], dtype=float)
    road = np.isin(labels, [ids[n] for n in ROAD_CLASSES if n in ids])
    keep = painted(cloud.xyz[mark, :2], intensity[mark], cloud.xyz[road, :2], intensity[road])
    return cloud.xyz[mark][keep]


def _buildings(xyz: np.ndarray, ground, min_points: int) -> list[tuple]:
    """(polygon, ground z, height, points) per building: clusters whose footprints touch
    (within :data:`BUILDING_JOIN` m) are one building seen in pieces (through trees, past cars)."""
    import shapely
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from hdgis.mapbuild.footprints import footprint
    from hdgis.mapbuild.instances import clusters, voxel_thin
    from hdgis.mapbuild.points import groups

    xyz = xyz[voxel_thin(xyz, 0.2)]
    # facades of one building are continuous; 1 m keeps neighbours a lane apart separate
    parts = groups(clusters(xyz[:, :2], 1.0, min_points))
    if not parts:
        return []
    rects = np.array([footprint(xyz[idx, :2]) for idx in parts], dtype=object)
    i, j = shapely.STRtree(rects).query(shapely.buffer(rects, BUILDING_JOIN), predicate="intersects")
    _, owner = connected_components(coo_matrix((np.ones(len(i)), (i, j)), shape=(len(parts),) * 2), directed=False)
    out = []
    for k in range(owner.max() + 1):
        idx = np.concatenate([parts[m] for m in np.flatnonzero(owner == k)])
        p = xyz[idx]
        poly = footprint(p[:, :2])
        g = float(ground.height(np.array([[poly.centroid.x, poly.centroid.y]]))[0])
        g = g if np.isfinite(g) else float(p[:, 2].min())
        out.append((poly, g, float(p[:, 2].max() - g), len(idx)))
    return out


def _curbs(xyz: np.ndarray, class_id: int, min_points: int, ground=None) -> list[tuple]:
    from hdgis.mapbuild.instances import sparse_clusters
    from hdgis.mapbuild.lines import polylines

    return [("curb", class_id, line) for idx in sparse_clusters(xyz, 0.5, min_points, ground, CURB_AREA)
            for line in polylines(xyz[idx]) if len(line) >= 2]


def write_elements(layers: dict[str, "gpd.GeoDataFrame"], output: str | Path, *, overwrite: bool = False,
                   inputs=(), styles: bool = True) -> Path:
    """Write the layers to a GeoPackage atomically, QGIS styles embedded as xodr2gpkg does."""
    import pyogrio

    from hdgis._atomic import atomic_output
    from hdgis.xodr import _fsync

    with atomic_output(output, overwrite, inputs) as tmp:
        for name in LAYERS:
            frame = layers[name]
            kind = {"LaneBorder": "LineString Z", "RoadSignal": "Point Z"}.get(name, "MultiPolygon Z")
            pyogrio.write_dataframe(frame, tmp, layer=name, driver="GPKG", geometry_type=kind,
                                    promote_to_multi=kind.startswith("Multi"))
        _fsync(tmp)
        if styles:
            from hdgis.xodr.styles import embed_styles

            embed_styles(tmp)
    return Path(output)


def read_elements(path: str | Path) -> dict[str, "gpd.GeoDataFrame"]:
    """The layers :func:`write_elements` wrote."""
    import pyogrio

    from hdgis.errors import refuse_special_file

    if not Path(path).is_file():
        raise InputError(f"{path}: no such file")
    refuse_special_file(path)
    try:
        present = {name for name, _ in pyogrio.list_layers(path)}
    except pyogrio.errors.DataSourceError as error:
        raise InputError(f"{path}: not a GeoPackage of hdgis mapbuild ({error})") from None
    missing = [n for n in LAYERS if n not in present]
    if missing:
        raise InputError(f"{path}: lacks layer(s) {', '.join(missing)}; expected the output of hdgis mapbuild")
    return {name: pyogrio.read_dataframe(path, layer=name) for name in LAYERS}
