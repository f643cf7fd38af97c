"""The built elements as GeoDataFrames with xodr2gpkg's layer names and fields (plus measures)."""

from __future__ import annotations

import numpy as np

from hdgis.mapbuild.points import PointElements, groups
from hdgis.xodr.footprint import MIN_FOOTPRINT

__all__ = ["object_frame", "signal_frame", "mark_frames", "border_frame"]

#: Fields of each layer: xodr2gpkg's first, then what a built element measures.
FIELDS = {
    "RoadObject": ["ObjectID", "RoadID", "Type", "Name", "ClassID", "X", "Y", "Z", "Height", "Radius", "Crown",
                   "Points"],
    "RoadSignal": ["SignalID", "RoadID", "Type", "SubType", "HOffset", "Pitch", "Roll", "Orientation", "Name",
                   "Dynamic", "ClassID", "X", "Y", "Z", "Height", "ZOffset", "Points"],
    "RoadMark": ["RoadID", "LaneID", "Type", "ClassID", "Length", "Width", "Points"],
    "LaneBorder": ["ID", "RoadID", "Type", "Predecessor", "Successor", "ClassID", "Length"],
}


def _frame(rows: list[dict], geoms: list, layer: str, crs):
    import geopandas as gpd
    import pandas as pd

    data = pd.DataFrame(rows, columns=FIELDS[layer])
    return gpd.GeoDataFrame(data, geometry=gpd.GeoSeries(geoms, crs=crs), crs=crs)


def _with_z(geom, z: float):
    import shapely

    return shapely.force_3d(geom, z)


def object_frame(objects: list[PointElements], buildings: list[tuple], catalog, crs):
    import shapely

    rows, geoms = [], []
    for el in objects:
        for k in range(len(el["x"])):
            name = catalog.by_id[int(el["class_id"][k])].name
            r = float(el["radius"][k])
            rows.append(dict(ObjectID=f"{name}_{len(rows) + 1}", RoadID="", Type=name, Name=name,
                             ClassID=int(el["class_id"][k]), X=el["x"][k], Y=el["y"][k], Z=el["z"][k],
                             Height=el["height"][k], Radius=r, Crown=el["crown"][k], Points=int(el["points"][k])))
            circle = shapely.Point(el["x"][k], el["y"][k]).buffer(max(r, 0.05), quad_segs=4)
            geoms.append(_with_z(shapely.MultiPolygon([circle]), float(el["z"][k])))
    building = catalog.by_name["building"].id if "building" in catalog.by_name else -1
    for poly, g, height, n in buildings:
        c = poly.centroid
        rows.append(dict(ObjectID=f"building_{len(rows) + 1}", RoadID="", Type="building", Name="building",
                         ClassID=building, X=c.x, Y=c.y, Z=g, Height=height, Radius=np.nan, Crown=np.nan, Points=n))
        if not poly.area:  # seen as one straight wall: its position kept in a thin valid strip
            poly = shapely.buffer(poly, MIN_FOOTPRINT, cap_style="square", join_style="mitre")
        geoms.append(_with_z(shapely.MultiPolygon([poly]) if poly.geom_type == "Polygon" else poly, g))
    return _frame(rows, geoms, "RoadObject", crs)


def signal_frame(signals: list[PointElements], catalog, crs):
    import shapely

    rows, geoms = [], []
    for el in signals:
        for k in range(len(el["x"])):
            name = catalog.by_id[int(el["class_id"][k])].name
            z = float(el["z"][k] + (el["bottom"][k] + el["height"][k]) / 2)
            rows.append(dict(SignalID=f"{name}_{len(rows) + 1}", RoadID="", Type=name, SubType="-1", HOffset=0.0,
                             Pitch=0.0, Roll=0.0, Orientation="none", Name=name, Dynamic=name == "trafficLight",
                             ClassID=int(el["class_id"][k]), X=el["x"][k], Y=el["y"][k], Z=el["z"][k],
                             Height=el["height"][k], ZOffset=el["bottom"][k], Points=int(el["points"][k])))
            geoms.append(shapely.Point(el["x"][k], el["y"][k], z))
    return _frame(rows, geoms, "RoadSignal", crs)


#: Clustering radius (m) of road-mark points: wider than the gap between a mobile scanner's
#: lines on the road at range (so a mark is one cluster, not one per scan line), narrower
#: than the gap between distinct lines (a lane's width, a dash gap).
MARK_EPS = 1.0
#: The smallest road mark (m²): a 1 m dash of a 0.1 m line.
MARK_AREA = 0.1


def mark_frames(points: dict[str, np.ndarray], ids: dict[str, int], ground, min_points: int):
    """RoadMark polygons of every mark cluster, and the centre lines of the elongated ones."""
    import shapely

    from hdgis.mapbuild.footprints import LINE_ASPECT
    from hdgis.mapbuild.footprints import elongation, mark_polygon, spread_aspect
    from hdgis.mapbuild.instances import sparse_clusters, voxel_thin
    from hdgis.mapbuild.lines import polylines

    rows, geoms, lines = [], [], []
    for name, xyz in points.items():
        xyz = xyz[voxel_thin(xyz, 0.02)]
        for idx in sparse_clusters(xyz, MARK_EPS, min_points, ground, MARK_AREA):
            p = xyz[idx]
            poly = mark_polygon(p[:, :2], MARK_EPS / 2)
            if poly.is_empty:
                continue
            aspect = elongation(poly)
            is_line = name == "roadmark" and max(aspect, spread_aspect(p[:, :2])) >= LINE_ASPECT
            width = 2 * poly.area / poly.length
            length = poly.length / 2 - width
            kind = "crosswalk" if name == "crosswalk" else ("line" if is_line else "other")
            z = float(np.median(p[:, 2]))
            rows.append(dict(RoadID="", LaneID=0, Type=kind, ClassID=ids[name], Length=length, Width=width,
                             Points=len(idx)))
            geoms.append(_with_z(poly if poly.geom_type == "MultiPolygon" else shapely.MultiPolygon([poly]), z))
            if is_line:
                lines += [("laneLine", ids[name], line) for line in polylines(p) if len(line) >= 2]
    return _frame(rows, geoms, "RoadMark", None), lines


def border_frame(lines: list[tuple], crs):
    import shapely

    rows, geoms = [], []
    for kind, class_id, xyz in lines:
        geom = shapely.LineString(xyz)
        rows.append(dict(ID=len(rows) + 1, RoadID="", Type=kind, Predecessor=0, Successor=0, ClassID=class_id,
                         Length=geom.length))
        geoms.append(geom)
    return _frame(rows, geoms, "LaneBorder", crs)
