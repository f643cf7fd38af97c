"""Native stages that set dimensions: neighbour classifier, assign, overlay; and merge."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from hdgis._budget import check_memory
from hdgis.errors import PipelineError
from hdgis.lasio import PointCloud
from hdgis.pdal import expr
from hdgis.pdal.algorithms import majority_vote
from hdgis.pdal.dims import resolve
from hdgis.pdal.las import View, merge_clouds, read_las
from hdgis.pdal.options import Opt, as_positive_float, as_positive_int, as_str, as_str_list
from hdgis.pdal.stagedef import (Context, Stage, StageDef, dim_getter, per_view, readable_las, require_file,
                                 set_dim)


# --- filters.neighborclassifier -------------------------------------------------------

def _neighborclassifier_run(stage: Stage, views: list[View], ctx: Context) -> tuple[list[View], dict]:
    o = stage.options
    k, dimension = o["k"], o["dimension"]
    candidate_cloud = None
    if o.get("candidate"):
        candidate_cloud = read_las(o["candidate"])[0].cloud
    outputs = []
    for view in views:
        cloud = PointCloud(view.cloud.xyz, dict(view.cloud.dims), view.cloud.crs)
        source = candidate_cloud if candidate_cloud is not None else view.cloud
        key = resolve(dimension, cloud.dims)
        if key not in cloud.dims:
            raise PipelineError(f"{stage.label}: dimension {dimension!r} does not exist in the points")
        source_key = resolve(dimension, source.dims)
        if source_key not in source.dims:
            raise PipelineError(f"{stage.label}: dimension {dimension!r} does not exist in "
                                f"candidate {o.get('candidate')}")
        selected = np.ones(len(cloud), bool)
        if o["domain"]:
            get = dim_getter(cloud, stage.label)
            selected = np.zeros(len(cloud), bool)
            for dim_range in o["domain"]:
                selected |= dim_range.passes(get(dim_range.dimension))
        points = np.flatnonzero(selected)
        kk = min(k, len(source))
        # distances, indices and labels (40 bytes a neighbour), and the vote's k x k table a point
        check_memory(float(len(points)) * kk * (40 + kk), f"{stage.label}: k {k} over {len(points):,} points")
        if len(points) and kk:
            upper = o.get("hdgis_max_distance") or np.inf
            distance, nearest = cKDTree(source.xyz).query(cloud.xyz[points], k=kk,
                                                          distance_upper_bound=upper)
            distance, nearest = distance.reshape(len(points), kk), nearest.reshape(len(points), kk)
            valid = np.isfinite(distance)
            labels = np.zeros(nearest.shape, np.int64)
            source_values = np.trunc(source.dims[source_key]).astype(np.int64)
            labels[valid] = source_values[nearest[valid]]
            winner, votes = majority_vote(labels, valid)
            old = np.trunc(cloud.dims[key][points]).astype(np.int64)
            change = (votes > kk / 2.0) & (winner != old)
            values = cloud.dims[key].copy()
            values[points[change]] = winner[change].astype(values.dtype)
            cloud.dims[key] = values
        outputs.append(View(cloud, view.headers))
    return outputs, {}


def _neighborclassifier_check(stage: Stage, ctx: Context) -> None:
    require_file(stage, "candidate", ctx)
    readable_las(stage, "candidate")


def _ranges(value: Any) -> list[expr.DimRange]:
    items = value if isinstance(value, list) else str(value).split(",")
    return [expr.parse_range(str(item).strip(), "domain") for item in items if str(item).strip()]


FILTERS_NEIGHBORCLASSIFIER = StageDef(
    "filters.neighborclassifier", "filter",
    "Majority vote of the k nearest candidate points (no distance cut-off in PDAL).", {
        # PDAL 2.10 has no default for k (0 fails its check): required here too.
        "k": Opt(as_positive_int, required=True, doc="neighbours consulted"),
        "candidate": Opt(as_str, doc="LAS file whose points vote [the points themselves]"),
        "dimension": Opt(as_str, "Classification", doc="dimension voted on (as integer)"),
        "domain": Opt(_ranges, [], doc="ranges selecting the points to relabel, e.g. Classification[0:0]"),
        "hdgis_max_distance": Opt(as_positive_float, doc="hdgis only (real PDAL refuses it): "
                                  "neighbours farther than this do not vote", native_only=True),
    }, _neighborclassifier_run, _neighborclassifier_check)


# --- filters.assign -------------------------------------------------------------------

def _assign(stage: Stage, cloud: PointCloud) -> PointCloud:
    cloud = PointCloud(cloud.xyz.copy(), {k: v.copy() for k, v in cloud.dims.items()}, cloud.crs)
    get = dim_getter(cloud, stage.label)
    n = len(cloud)
    condition = stage.options.get("condition")
    gate = condition.passes(get(condition.dimension)) if condition is not None else np.ones(n, bool)
    old_forms = stage.options["assignment"]
    if old_forms:
        # The range form tests the values as they were when the filter began.
        tests = [(a, a.condition.passes(get(a.condition.dimension).copy())) for a in old_forms]
        for assignment, passed in tests:
            set_dim(cloud, assignment.dimension, assignment.value.evaluate(get, n), gate & passed)
    for assignment in stage.options["value"]:
        mask = gate.copy()
        if assignment.condition is not None:
            mask &= assignment.condition.evaluate(get, n).astype(bool)
        set_dim(cloud, assignment.dimension, assignment.value.evaluate(get, n), mask)
    return cloud


FILTERS_ASSIGN = StageDef("filters.assign", "filter",
                          "Set dimensions from expressions: 'Dim = expr [WHERE cond]'.", {
    "value": Opt(lambda v: [expr.parse_assignment(s) for s in as_str_list(v)], [],
                 doc="assignment expressions, applied in order"),
    "assignment": Opt(lambda v: [expr.parse_old_assignment(s) for s in as_str_list(v)], [],
                      doc="deprecated 'Dim[lo:hi]=value' form"),
    "condition": Opt(lambda v: expr.parse_range(as_str(v), "condition"),
                     doc="deprecated range every point must pass"),
}, per_view(_assign))


# --- filters.merge --------------------------------------------------------------------

def _merge_run(stage: Stage, views: list[View], ctx: Context) -> tuple[list[View], dict]:
    if not views:
        return [], {}
    merged = merge_clouds([v.cloud for v in views])
    return [View(merged, [h for v in views for h in v.headers])], {}


FILTERS_MERGE = StageDef("filters.merge", "filter", "Merge all input views into one.", {}, _merge_run)


# --- filters.overlay ------------------------------------------------------------------

def _overlay_read(stage: Stage):
    import pyogrio

    o = stage.options
    try:
        if o.get("query"):
            frame = pyogrio.read_dataframe(o["datasource"], sql=o["query"])
        else:
            frame = pyogrio.read_dataframe(o["datasource"], layer=o.get("layer"))
    except Exception as error:  # pyogrio raises several types for bad layers/SQL
        raise PipelineError(f"{stage.label}: cannot read {o['datasource']}"
                            f"{' layer ' + repr(o['layer']) if o.get('layer') else ''}: {error}") from None
    columns = [c for c in frame.columns if c != frame.geometry.name]
    column = o.get("column") or (columns[0] if columns else None)
    if column not in columns:
        raise PipelineError(f"{stage.label}: column {column!r} is not in {o['datasource']} "
                            f"(columns: {', '.join(columns) or 'none'})")
    kinds = set(frame.geometry.geom_type.dropna())
    if not kinds <= {"Polygon", "MultiPolygon"}:
        raise PipelineError(f"{stage.label}: {o['datasource']} must hold polygons, found "
                            f"{', '.join(sorted(kinds))}")
    return frame, column


def _overlay(stage: Stage, cloud: PointCloud) -> PointCloud:
    import shapely

    frame, column = _overlay_read(stage)
    cloud = PointCloud(cloud.xyz, dict(cloud.dims), cloud.crs)
    if len(cloud) == 0 or len(frame) == 0:
        return cloud
    geometries = np.asarray(frame.geometry.values)
    values = np.asarray(frame[column].values, dtype=np.float64)
    tree = shapely.STRtree(geometries)
    point_index, polygon_index = tree.query(shapely.points(cloud.xyz[:, :2]), predicate="within")
    # Later features overwrite earlier ones, as PDAL walks them in order.
    order = np.argsort(polygon_index, kind="stable")
    assigned = np.full(len(cloud), np.nan)
    assigned[point_index[order]] = values[polygon_index[order]]
    hit = np.isfinite(assigned)
    set_dim(cloud, stage.options["dimension"], np.nan_to_num(assigned), hit)
    return cloud


def _overlay_check(stage: Stage, ctx: Context) -> None:
    datasource = stage.options["datasource"]
    if not Path(datasource).exists():
        raise PipelineError(f"{stage.label}: datasource {datasource}: no such file")
    _overlay_read(stage)


FILTERS_OVERLAY = StageDef("filters.overlay", "filter",
                           "Set a dimension from the polygon (OGR layer) each point lies in (2D).", {
    "dimension": Opt(as_str, required=True, doc="dimension to set"),
    "datasource": Opt(as_str, required=True, doc="OGR-readable polygon file"),
    "column": Opt(as_str, doc="attribute to copy [first column]"),
    "query": Opt(as_str, doc="OGR SQL selecting features (run through pyogrio/GDAL)"),
    "layer": Opt(as_str, doc="layer [first layer]"),
}, per_view(_overlay), _overlay_check)
