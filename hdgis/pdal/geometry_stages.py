"""Native stages that move or thin points: decimation, voxel filters, ICP, transformation,
reprojection, normals."""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import pyproj

from hdgis.errors import PipelineError
from hdgis.lasio import PointCloud
from hdgis.pdal.algorithms import apply_matrix, first_per_group, format_matrix, icp, normals, voxel_groups
from hdgis.pdal.las import View
from hdgis.pdal.options import (Opt, as_bool, as_count, as_float, as_matrix, as_point, as_positive_float,
                                as_positive_int, as_srs, choice, only)
from hdgis.pdal.stagedef import Context, Stage, StageDef, per_view
from hdgis.voxel import voxel_decimate

log = logging.getLogger(__name__)


# --- filters.decimation -------------------------------------------------------------

def _decimation(stage: Stage, cloud: PointCloud) -> PointCloud:
    o = stage.options
    stop = len(cloud) if o["limit"] is None else min(o["limit"], len(cloud))
    return cloud.subset(np.arange(o["offset"], stop, o["step"]))


FILTERS_DECIMATION = StageDef("filters.decimation", "filter", "Keep every step-th point.", {
    "step": Opt(as_positive_int, 1, doc="keep one point in every 'step'"),
    "offset": Opt(as_count, 0, doc="index of the first point considered"),
    "limit": Opt(as_count, None, doc="index past the last point considered [all]"),
}, per_view(_decimation))


# --- voxel filters ------------------------------------------------------------------

def _voxel_center_nn(stage: Stage, cloud: PointCloud) -> PointCloud:
    if len(cloud) == 0:
        return cloud
    cell = stage.options["cell"]
    index, group, corner = voxel_groups(cloud.xyz, cell)
    centre = corner + (index + 0.5) * cell
    distance = ((cloud.xyz - centre) ** 2).sum(axis=1)
    return cloud.subset(first_per_group(group, distance))


def _voxel_centroid_nn(stage: Stage, cloud: PointCloud) -> PointCloud:
    if len(cloud) == 0:
        return cloud
    cell = stage.options["cell"]
    index, group, corner = voxel_groups(cloud.xyz, cell)
    groups = group.max() + 1
    counts = np.bincount(group, minlength=groups)
    centroid = np.column_stack([np.bincount(group, cloud.xyz[:, a], groups) for a in range(3)])
    centroid /= counts[:, None]
    # One point: itself; two: the one nearest the voxel centre; more: nearest the centroid.
    target = np.where((counts[group] == 2)[:, None], corner + (index + 0.5) * cell, centroid[group])
    distance = ((cloud.xyz - target) ** 2).sum(axis=1)
    return cloud.subset(first_per_group(group, distance))


def _voxel_downsize(stage: Stage, cloud: PointCloud) -> PointCloud:
    if len(cloud) == 0:
        return cloud
    cell, mode = stage.options["cell"], stage.options["mode"]
    origin = cloud.xyz[0] - cell / 2  # PDAL anchors the grid on the first point
    first = voxel_decimate(cloud.xyz, cell, origin)
    out = cloud.subset(first)
    if mode == "center":
        out.xyz = (np.floor((out.xyz - origin) / cell) + 0.5) * cell + origin
    return out


_CELL = {"cell": Opt(as_positive_float, 1.0, doc="voxel edge length")}
FILTERS_VOXELCENTER = StageDef(
    "filters.voxelcenternearestneighbor", "filter",
    "Per voxel, the point nearest the voxel centre.", dict(_CELL), per_view(_voxel_center_nn))
FILTERS_VOXELCENTROID = StageDef(
    "filters.voxelcentroidnearestneighbor", "filter",
    "Per voxel, the point nearest the voxel centroid.", dict(_CELL), per_view(_voxel_centroid_nn))
FILTERS_VOXELDOWNSIZE = StageDef("filters.voxeldownsize", "filter",
                                 "First point per voxel (optionally moved to the voxel centre).", {
    "cell": Opt(as_positive_float, 0.001, doc="voxel edge length"),
    "mode": Opt(choice("center", "first"), "center", doc="'center' moves kept points to the voxel centre"),
}, per_view(_voxel_downsize))


# --- filters.icp --------------------------------------------------------------------

def _icp_init(value: Any) -> np.ndarray:
    # PDAL 2.10 maps the 16 numbers column-major (Eigen::Map) into the
    # demeaned frame; do the same so that the same pipeline gives the same result.
    return as_matrix(value).T.copy()


def _icp_run(stage: Stage, views: list[View], ctx: Context) -> tuple[list[View], dict]:
    if len(views) < 2:
        raise PipelineError(f"{stage.label}: filters.icp must have two point view inputs "
                            f"(fixed, then moving), got {len(views)}")
    o = stage.options
    fixed = views[0]
    outputs, metadata = [], {}
    for moving in views[1:]:
        result = icp(fixed.cloud.xyz, moving.cloud.xyz, max_iter=o["max_iter"], rt=o["rt"],
                     tt=o["tt"], mse_abs=o["mse_abs"], max_similar=o["max_similar"],
                     max_dist=o.get("max_dist"), init=o.get("init"), scale=o["scale"])
        moved = PointCloud(moving.cloud.xyz, dict(moving.cloud.dims), moving.cloud.crs)
        c = result.centroid
        moved.xyz = (moving.cloud.xyz - c) @ result.transform[:3, :3].T + result.transform[:3, 3] + c
        outputs.append(View(moved, moving.headers))
        metadata = {"centroid": format_matrix(c[:, None]), "composed": format_matrix(result.composed),
                    "converged": result.converged, "fitness": result.fitness,
                    "transform": format_matrix(result.transform)}
        log.info("filters.icp: %d iterations, converged %s, fitness %.6g m",
                 result.iterations, result.converged, result.fitness)
    return outputs, metadata


FILTERS_ICP = StageDef("filters.icp", "filter",
                       "Point-to-point ICP (PDAL 2.10 semantics): registers input 2 to input 1.", {
    "max_iter": Opt(as_positive_int, 100, doc="maximum iterations"),
    "max_similar": Opt(as_count, 0, doc="similar increments needed before stopping"),
    "mse_abs": Opt(as_float, 1e-12, doc="stop when the mean distance changes less than this"),
    "rt": Opt(as_float, 0.99999, doc="rotation threshold: cos(angle) of the increment"),
    "tt": Opt(as_float, 9e-8, doc="translation threshold: squared length of the increment (m²)"),
    "max_dist": Opt(as_positive_float, doc="maximum correspondence distance [unlimited]"),
    "init": Opt(_icp_init, doc="initial 4x4 matrix, 16 numbers (PDAL 2.10 reads them column-major)"),
    "scale": Opt(as_bool, False, doc="also solve a scale (PDAL > 2.10 only)"),
}, _icp_run)


# --- filters.transformation -----------------------------------------------------------

def _transformation(stage: Stage, cloud: PointCloud) -> PointCloud:
    matrix = stage.options["matrix"]
    if stage.options["invert"]:
        matrix = np.linalg.inv(matrix)
    return PointCloud(apply_matrix(cloud.xyz, matrix), dict(cloud.dims), cloud.crs)


def _transformation_check(stage: Stage, ctx: Context) -> None:
    if stage.options["invert"] and abs(np.linalg.det(stage.options["matrix"])) < 1e-300:
        raise PipelineError(f"{stage.label}: matrix is singular and cannot be inverted")


FILTERS_TRANSFORMATION = StageDef("filters.transformation", "filter",
                                  "Apply a 4x4 matrix (row-major) to X, Y, Z.", {
    "matrix": Opt(as_matrix, required=True, doc="16 numbers, row-major"),
    "invert": Opt(as_bool, False, doc="apply the inverse"),
}, per_view(_transformation), _transformation_check)


# --- filters.reprojection ---------------------------------------------------------------

def _reprojection(stage: Stage, cloud: PointCloud) -> PointCloud:
    source = stage.options.get("in_srs") or cloud.crs
    if source is None:
        raise PipelineError(f"{stage.label}: the points have no SRS; set in_srs")
    target = stage.options["out_srs"]
    transformer = pyproj.Transformer.from_crs(source, target, always_xy=True)
    x, y, z = transformer.transform(cloud.xyz[:, 0], cloud.xyz[:, 1], cloud.xyz[:, 2])
    xyz = np.column_stack([x, y, z])
    if not np.all(np.isfinite(xyz)):
        raise PipelineError(f"{stage.label}: some points cannot be projected to {target.name}")
    return PointCloud(xyz, dict(cloud.dims), target)


FILTERS_REPROJECTION = StageDef("filters.reprojection", "filter", "Reproject X, Y, Z (pyproj).", {
    "in_srs": Opt(as_srs, doc="SRS of the points, replacing theirs"),
    "out_srs": Opt(as_srs, required=True, doc="SRS to project to"),
}, per_view(_reprojection))


# --- filters.normal ---------------------------------------------------------------------

def _normal(stage: Stage, cloud: PointCloud) -> PointCloud:
    o = stage.options
    viewpoint = o.get("viewpoint")
    dims = dict(cloud.dims)
    if len(cloud):
        normal, curvature = normals(cloud.xyz, o["knn"], viewpoint,
                                    o["always_up"] and viewpoint is None)
    else:
        normal, curvature = np.zeros((0, 3)), np.zeros(0)
    dims.update(NormalX=normal[:, 0].copy(), NormalY=normal[:, 1].copy(),
                NormalZ=normal[:, 2].copy(), Curvature=curvature)
    return PointCloud(cloud.xyz, dims, cloud.crs)


FILTERS_NORMAL = StageDef("filters.normal", "filter",
                          "Normals (NormalX/Y/Z) and Curvature from k nearest neighbours.", {
    "knn": Opt(as_positive_int, 8, doc="neighbours per point (itself included)"),
    "viewpoint": Opt(as_point, doc="orient normals towards this point (WKT/GeoJSON)"),
    "always_up": Opt(as_bool, True, doc="orient normals to +Z (ignored with viewpoint)"),
    "refine": Opt(only(False, "no minimum-spanning-tree refinement"), False,
                  doc="only false is supported natively"),
}, per_view(_normal))
