"""The native stages: PDAL's names, options, defaults and metadata, vectorised.

Each stage is a :class:`StageDef` in :data:`NATIVE_STAGES`: its options (see
:mod:`hdgis.pdal.options`), a ``check`` run at validation time (files exist,
expressions parse) and a ``run`` that maps input views to output views and
returns the stage's metadata node, keyed as PDAL keys it.

Semantics follow PDAL 2.10 (checked against real PDAL 2.10.2 outputs in
``tests/test_pdal_reference.py``):

* ``filters.voxelcenternearestneighbor`` keeps, per populated voxel, the point
  *of that voxel* nearest the voxel centre; voxels are
  ``trunc((p - min) / cell)`` from the view's minimum corner, output in
  (Y, X, Z) voxel order.
* ``filters.icp`` registers the second view to the first: both demeaned by the
  fixed centroid, nearest neighbours (optionally within ``max_dist``), Umeyama
  point-to-point, the increment composed on the right
  (``final = final @ T``, as PDAL 2.10 does), stopping on ``|Δmse| < mse_abs`` or
  on ``cos(angle) >= rt`` and ``|t|² <= tt`` of the increment. Its "mse" and
  ``fitness`` are *mean nearest-neighbour distances* in metres (PDAL 2.10's
  ``sqrt`` accumulation), fitness over all moving points without ``max_dist``.
* ``filters.neighborclassifier`` sets the dimension to the majority value of
  the ``k`` nearest candidates when it has more than half the votes; ties go to
  the smallest value; no distance cut-off (hdgis adds ``hdgis_max_distance``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyproj
from scipy.spatial import cKDTree

from hdgis._atomic import check_output
from hdgis._budget import check_memory
from hdgis.errors import PipelineError
from hdgis.lasio import PointCloud
from hdgis.pdal import expr
from hdgis.pdal.algorithms import (IcpResult, apply_matrix, first_per_group, format_matrix, icp, majority_vote,
                                   normals, parse_matrix, umeyama, voxel_groups)
from hdgis.pdal.dims import pdal_name, resolve
from hdgis.pdal.las import View, merge_clouds, parse_extra_dims, parse_forward, pdal_cast, read_las, write_las
from hdgis.pdal.options import (
    Opt, OptionValueError, as_bool, as_count, as_float, as_int, as_matrix, as_offset, as_point,
    as_positive_float, as_positive_int, as_scale, as_srs, as_str, as_str_list, choice, only,
)
from hdgis.voxel import voxel_decimate

log = logging.getLogger(__name__)


@dataclass
class Stage:
    """One stage of a parsed pipeline: type, tag, inputs and parsed options."""

    index: int
    type: str
    tag: str
    inputs: list[str]
    options: dict[str, Any]
    raw: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return f"stage {self.index + 1} ({self.type}, tag {self.tag!r})"


@dataclass
class Context:
    """What a running pipeline shares.

    ``forward_headers``: the header of every readers.las file in the pipeline,
    which ``writers.las forward`` draws on (PDAL shares them table-wide).
    """

    overwrite: bool = False
    forward_headers: list[dict] | None = None
    #: stage tag -> files that writers upstream of it will have written when it runs
    upstream_outputs: dict[str, set[str]] = field(default_factory=dict)


Runner = Callable[[Stage, list[View], Context], tuple[list[View], dict]]


@dataclass(frozen=True)
class StageDef:
    """A native stage: kind (reader/filter/writer), options, checks and runner."""

    name: str
    kind: str
    description: str
    options: dict[str, Opt]
    run: Runner
    check: Callable[[Stage, Context], None] | None = None


def _require_file(stage: Stage, option: str, ctx: Context | None = None) -> None:
    """The file an option names exists, or a writer upstream of the stage makes it."""
    value = stage.options.get(option)
    if not value or Path(value).is_file():
        return
    made = ctx.upstream_outputs.get(stage.tag, set()) if ctx is not None else set()
    if str(Path(value).resolve()) in made:
        return
    raise PipelineError(f"{stage.label}: {option} {value}: no such file")


def _per_view(function: Callable[[Stage, PointCloud], PointCloud]) -> Runner:
    """A filter PDAL applies to each input view independently."""
    def run(stage: Stage, views: list[View], ctx: Context) -> tuple[list[View], dict]:
        return [View(function(stage, v.cloud), v.headers) for v in views], {}
    return run


def _getter(cloud: PointCloud, where: str) -> Callable[[str], np.ndarray]:
    def get(name: str) -> np.ndarray:
        key = resolve(name, cloud.dims)
        if key in ("X", "Y", "Z"):
            return cloud.xyz[:, "XYZ".index(key)]
        if key not in cloud.dims:
            raise PipelineError(f"{where}: dimension {name!r} does not exist "
                                f"(the points have X, Y, Z, {', '.join(map(pdal_name, cloud.dims))})")
        return cloud.dims[key]
    return get


def _set_dim(cloud: PointCloud, name: str, values: np.ndarray, mask: np.ndarray | None = None) -> None:
    """Write values into a dimension (created as double if new, as PDAL >= 2.7)."""
    key = resolve(name, cloud.dims)
    values = np.broadcast_to(np.asarray(values, dtype=np.float64), (len(cloud),))
    if key in ("X", "Y", "Z"):
        target = cloud.xyz[:, "XYZ".index(key)]
    else:
        if key not in cloud.dims:
            cloud.dims[key] = np.zeros(len(cloud), np.float64)
        target = cloud.dims[key]
    mask = np.ones(len(cloud), bool) if mask is None else np.asarray(mask, bool)
    if target.dtype.kind in "iu":
        target[mask] = pdal_cast(values[mask], target.dtype)
    elif target.dtype.kind == "b":
        target[mask] = np.round(values[mask]).astype(bool)
    else:
        target[mask] = values[mask]


# --- readers.las ------------------------------------------------------------------

def _read_las_run(stage: Stage, views: list[View], ctx: Context) -> tuple[list[View], dict]:
    o = stage.options
    srs = o.get("override_srs") or o.get("spatialreference")
    view, metadata = read_las(o["filename"], start=o["start"], count=o.get("count"),
                              srs=srs, default_srs=o.get("default_srs"), nosrs=o["nosrs"])
    return [view], metadata


def _read_las_check(stage: Stage, ctx: Context) -> None:
    _require_file(stage, "filename")
    _readable_las(stage, "filename")


def _readable_las(stage: Stage, option: str) -> None:
    """Refuse a file that is not LAS/LAZ now rather than halfway through the run."""
    from hdgis.errors import InputError
    from hdgis.pdal.las import header_info

    value = stage.options.get(option)
    if value and Path(value).is_file():
        try:
            header_info(value)
        except InputError as error:
            raise PipelineError(f"{stage.label}: {option} {error}") from None


READERS_LAS = StageDef("readers.las", "reader", "Read LAS/LAZ (laspy + lazrs).", {
    "filename": Opt(as_str, required=True, doc="LAS/LAZ file to read"),
    "spatialreference": Opt(as_srs, doc="SRS to assign (deprecated PDAL name of override_srs)"),
    "override_srs": Opt(as_srs, doc="SRS to assign, replacing the file's"),
    "default_srs": Opt(as_srs, doc="SRS to assign when the file has none"),
    "nosrs": Opt(as_bool, False, doc="don't read the file's SRS"),
    "start": Opt(as_count, 0, doc="index of the first point to read"),
    "count": Opt(as_count, doc="maximum number of points to read"),
}, _read_las_run, _read_las_check)


# --- writers.las ------------------------------------------------------------------

def _write_las_run(stage: Stage, views: list[View], ctx: Context) -> tuple[list[View], dict]:
    o = dict(stage.options)
    filename = o.pop("filename")
    if "#" in filename and len(views) > 1:
        names = [filename.replace("#", str(i + 1), 1) for i in range(len(views))]
        groups = [[v] for v in views]
    else:
        names, groups = [filename.replace("#", "1", 1)], [views]
    for name, group in zip(names, groups):
        write_las(name, group, o, ctx.overwrite, ctx.forward_headers)
    return views, {"filename": names}


def _write_las_check(stage: Stage, ctx: Context) -> None:
    filename = stage.options["filename"]
    check_output(filename.replace("#", "1", 1), ctx.overwrite)
    fmt, minor = stage.options.get("dataformat_id"), stage.options.get("minor_version")
    if fmt is not None and fmt >= 6 and minor is not None and minor < 4:
        raise PipelineError(f"{stage.label}: dataformat_id {fmt} needs minor_version 4")


def _format_id(value: Any) -> int:
    number = as_int(value)
    if number not in (0, 1, 2, 3, 6, 7, 8):
        raise OptionValueError(f"point format {number} is not supported (0-3, 6-8)")
    return number


def _minor(value: Any) -> int:
    number = as_int(value)
    if number not in (1, 2, 3, 4):
        raise OptionValueError(f"minor_version must be 1-4, got {value!r}")
    return number


WRITERS_LAS = StageDef("writers.las", "writer", "Write LAS/LAZ (atomically).", {
    "filename": Opt(as_str, required=True, doc="output file; '#' is replaced by the view number"),
    "forward": Opt(parse_forward, set(), doc="header fields to keep from the source LAS: "
                   "'all', 'header', 'scale', 'offset', 'vlr' or field names"),
    "minor_version": Opt(_minor, doc="LAS 1.x minor version [4]"),
    "dataformat_id": Opt(_format_id, doc="point format [7 for LAS 1.4, else 3]"),
    "extra_dims": Opt(parse_extra_dims, doc="'all' or 'Name=type, ...': dims beyond the point format"),
    "scale_x": Opt(as_scale, doc="X scale, or 'auto' [0.01]"),
    "scale_y": Opt(as_scale, doc="Y scale, or 'auto' [0.01]"),
    "scale_z": Opt(as_scale, doc="Z scale, or 'auto' [0.01]"),
    "offset_x": Opt(as_offset, doc="X offset, or 'auto' (minimum) [0]"),
    "offset_y": Opt(as_offset, doc="Y offset, or 'auto' (minimum) [0]"),
    "offset_z": Opt(as_offset, doc="Z offset, or 'auto' (minimum) [0]"),
    "a_srs": Opt(as_srs, doc="SRS to write, replacing the points' SRS"),
    "compression": Opt(as_str, doc="'true' (or lazperf/laszip) writes LAZ; also by .laz suffix"),
    "software_id": Opt(as_str, doc="generating software [hdgis VERSION]"),
    "system_id": Opt(as_str, doc="system identifier [hdgis]"),
    "filesource_id": Opt(as_count, doc="file source id [0]"),
    "global_encoding": Opt(as_count, doc="global encoding bits [0]"),
    "project_id": Opt(as_str, doc="project GUID"),
    "creation_doy": Opt(as_count, doc="creation day of year [today]"),
    "creation_year": Opt(as_count, doc="creation year [today]"),
}, _write_las_run, _write_las_check)


# --- filters.decimation -------------------------------------------------------------

def _decimation(stage: Stage, cloud: PointCloud) -> PointCloud:
    o = stage.options
    stop = len(cloud) if o["limit"] is None else min(o["limit"], len(cloud))
    return cloud.subset(np.arange(o["offset"], stop, o["step"]))


FILTERS_DECIMATION = StageDef("filters.decimation", "filter", "Keep every step-th point.", {
    "step": Opt(as_positive_int, 1, doc="keep one point in every 'step'"),
    "offset": Opt(as_count, 0, doc="index of the first point considered"),
    "limit": Opt(as_count, None, doc="index past the last point considered [all]"),
}, _per_view(_decimation))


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
    "Per voxel, the point nearest the voxel centre.", dict(_CELL), _per_view(_voxel_center_nn))
FILTERS_VOXELCENTROID = StageDef(
    "filters.voxelcentroidnearestneighbor", "filter",
    "Per voxel, the point nearest the voxel centroid.", dict(_CELL), _per_view(_voxel_centroid_nn))
FILTERS_VOXELDOWNSIZE = StageDef("filters.voxeldownsize", "filter",
                                 "First point per voxel (optionally moved to the voxel centre).", {
    "cell": Opt(as_positive_float, 0.001, doc="voxel edge length"),
    "mode": Opt(choice("center", "first"), "center", doc="'center' moves kept points to the voxel centre"),
}, _per_view(_voxel_downsize))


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
            get = _getter(cloud, stage.label)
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
    _require_file(stage, "candidate", ctx)
    _readable_las(stage, "candidate")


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
    get = _getter(cloud, stage.label)
    n = len(cloud)
    condition = stage.options.get("condition")
    gate = condition.passes(get(condition.dimension)) if condition is not None else np.ones(n, bool)
    old_forms = stage.options["assignment"]
    if old_forms:
        # The range form tests the values as they were when the filter began.
        tests = [(a, a.condition.passes(get(a.condition.dimension).copy())) for a in old_forms]
        for assignment, passed in tests:
            _set_dim(cloud, assignment.dimension, assignment.value.evaluate(get, n), gate & passed)
    for assignment in stage.options["value"]:
        mask = gate.copy()
        if assignment.condition is not None:
            mask &= assignment.condition.evaluate(get, n).astype(bool)
        _set_dim(cloud, assignment.dimension, assignment.value.evaluate(get, n), mask)
    return cloud


FILTERS_ASSIGN = StageDef("filters.assign", "filter",
                          "Set dimensions from expressions: 'Dim = expr [WHERE cond]'.", {
    "value": Opt(lambda v: [expr.parse_assignment(s) for s in as_str_list(v)], [],
                 doc="assignment expressions, applied in order"),
    "assignment": Opt(lambda v: [expr.parse_old_assignment(s) for s in as_str_list(v)], [],
                      doc="deprecated 'Dim[lo:hi]=value' form"),
    "condition": Opt(lambda v: expr.parse_range(as_str(v), "condition"),
                     doc="deprecated range every point must pass"),
}, _per_view(_assign))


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
}, _per_view(_transformation), _transformation_check)


# --- filters.merge --------------------------------------------------------------------

def _merge_run(stage: Stage, views: list[View], ctx: Context) -> tuple[list[View], dict]:
    if not views:
        return [], {}
    merged = merge_clouds([v.cloud for v in views])
    return [View(merged, [h for v in views for h in v.headers])], {}


FILTERS_MERGE = StageDef("filters.merge", "filter", "Merge all input views into one.", {}, _merge_run)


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
}, _per_view(_reprojection))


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
}, _per_view(_normal))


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
    _set_dim(cloud, stage.options["dimension"], np.nan_to_num(assigned), hit)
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
}, _per_view(_overlay), _overlay_check)


#: Every stage the native executor runs, by PDAL name.
NATIVE_STAGES: dict[str, StageDef] = {s.name: s for s in (
    READERS_LAS, WRITERS_LAS, FILTERS_DECIMATION, FILTERS_VOXELCENTER, FILTERS_VOXELCENTROID,
    FILTERS_VOXELDOWNSIZE, FILTERS_ICP, FILTERS_NEIGHBORCLASSIFIER, FILTERS_ASSIGN,
    FILTERS_TRANSFORMATION, FILTERS_MERGE, FILTERS_REPROJECTION, FILTERS_NORMAL, FILTERS_OVERLAY,
)}

#: Options PDAL accepts on every stage; the native executor ignores them.
COMMON_OPTIONS = {"user_data": Opt(lambda v: v, doc="free-form, ignored")}

__all__ = ["NATIVE_STAGES", "Stage", "StageDef", "Context", "icp", "IcpResult", "umeyama",
           "normals", "majority_vote", "format_matrix", "parse_matrix", "apply_matrix"]
