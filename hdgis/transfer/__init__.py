"""Label transfer: map classes onto the points of a (registered) scan.

Two methods (:attr:`TransferConfig.method`):

``"knn"``
    The thesis' baseline: a k-nearest-neighbour vote among the synthetic cloud's points
    within ``max_distance``; farther points stay unknown (-1). Copying the class of nearby
    synthetic points fails on real scans (../shared/specs/transfer.md): marks and lanes are
    coplanar so the vote flips at every mark edge, tree crowns are bigger than the map's
    solids, thin poles have few map points, and clutter on mapped ground gets the ground's
    class.

``"map"`` (default when the map layers are given)
    Asks each kind of map element the question that fits it:

    1. **Ground** (Lane, RoadMark and flat RoadObjects such as parking spaces and
       crosswalks): a 2D overlay of their triangles, marks on top of flat objects on top of
       lanes, applied only to points whose height above the mapped ground surface (the
       containing triangle's plane) is within ``ground_tolerance``. Clutter standing on
       mapped ground is above it and is not labelled ground. When the scan has
       ``intensity``, ground points within ``mark_edge_band`` of a mark's edge are then
       decided by their own echo (paint is bright): the overlay alone cannot be sharper
       than the points' horizontal error. Then the relief (:mod:`hdgis.transfer.relief`),
       against the local ground of each class: a kerb's face and a kerb the map draws
       too low join the raised lane, and the bottom few centimetres of whatever stands
       on the ground (cars, barriers, walls) leave the ground for the objects below.
       The intensity is first calibrated (:mod:`hdgis.transfer.intensity`: the ground's
       distance and channel dependence divided out), and a point changes side only where
       the paint around it is significantly brighter than the local asphalt. Marks the
       catalog says are no paint (``painted = false``: kerb marks) and worn paint keep
       the map's geometry.
    2. **Solids** (buildings, barriers, obstacles...) and **vegetation** (trees, bushes):
       containment in the object's footprint buffered by ``object_buffer`` (vegetation:
       ``vegetation_buffer``) up to its height (vegetation: plus ``vegetation_top_margin``),
       for points above the ground. Off the mapped ground, "above" is measured from the
       scan's own terrain floor where it lies near the object's mapped base (grass
       undulates). A tree's buffer grows with its height (maps often hold only the trunk)
       and, beyond the trunk, starts at its crown base. A point claimed by several objects
       goes to the nearest footprint.
    3. **Thin vertical objects** (poles, street lamps, signs, traffic lights): the scan
       points above ground within ``thin_gate`` of the object's footprint are clustered
       (``thin_cluster_eps``); a cluster is the object when it hugs the footprint (median
       distance <= ``thin_buffer``) or when it is pole-shaped (covers ``thin_min_cover`` of
       the object's height and is no wider than the object plus ``thin_gate``). Points of
       other clusters keep their class only within ``thin_core`` of the footprint. A
       pole's points within its radius of its *observed* axis (from its lower part) beat
       every other claim: signs are often mapped around the pole they hang on.
    4. Everything else (unmapped clutter, unmapped ground) stays unknown (-1).

Output dims: ``class_id`` (int16, catalog id), ``confidence`` (float32, 0..1),
``distance`` (float32, m: to the labelling element; |height| above the ground for ground
classes; NaN where unknown) and ``classification`` (uint8, the catalog's ASPRS code).
"""

from __future__ import annotations

from pathlib import Path

import geopandas as gpd
import numpy as np

from hdgis.catalog import UNKNOWN, Catalog, load_catalog, with_class_ids
from hdgis.errors import InputError
from hdgis.lasio import PointCloud
from hdgis.transfer.config import TransferConfig, with_transform  # noqa: F401
from hdgis.transfer.ground import _mark_edges_by_intensity
from hdgis.transfer.intensity import IntensityFit, calibrate_intensity
from hdgis.transfer.index import PRIORITY_FLAT, PRIORITY_LANE, PRIORITY_MARK, PRIORITY_PAINT, MapIndex, _Grid2D  # noqa: F401
from hdgis.transfer import relief
from hdgis.transfer.knn import knn_labels
from hdgis.transfer.objects import _claim

__all__ = ["TransferConfig", "transfer_labels", "knn_labels", "MapIndex", "calibrate_intensity", "IntensityFit",
           "scan_channel"]


# ---------------------------------------------------------------------------- transfer

def transfer_labels(scan: PointCloud, synthetic: PointCloud | None,
                    layers: dict[str, gpd.GeoDataFrame] | None,
                    config: TransferConfig | None = None,
                    catalog: Catalog | str | Path | None = None,
                    details: dict | None = None) -> PointCloud:
    """Label ``scan`` from the map: a copy of it with ``class_id``, ``confidence``,
    ``distance`` and ``classification`` set (see the module docstring).

    With ``layers`` None (or ``config.method == "knn"``) the k-NN baseline on the
    ``synthetic`` cloud is used. ``details``, a dict, receives what the transfer
    estimated: ``"intensity"``, the :class:`IntensityFit` of the scan's calibration.
    """
    if not isinstance(catalog, Catalog):
        catalog = load_catalog(catalog)
    config = with_class_ids(config or TransferConfig(), catalog)
    to_map = None if config.transform is None else np.linalg.inv(np.asarray(config.transform))
    method = "knn" if layers is None else config.method
    _check_overlap(scan, synthetic, layers, to_map, config)
    if method == "knn":
        if synthetic is None:
            raise InputError("the k-NN transfer needs the synthetic cloud")
        xyz = scan.xyz
        if to_map is not None:
            from hdgis._matrix import apply_transform

            xyz = apply_transform(xyz, to_map)
        label, conf, dist = knn_labels(xyz, synthetic, config.k, config.max_distance)
    else:
        intensity = scan.dims.get("intensity") if config.mark_intensity else None
        label, conf, dist = map_labels(scan.xyz, layers, config, catalog, intensity, transform=to_map,
                                       gps_time=scan.dims.get("gps_time"), channel=scan_channel(scan),
                                       details=details)
    dims = dict(scan.dims)
    dims["class_id"] = label.astype(np.int16)
    dims["confidence"] = conf.astype(np.float32)
    dims["distance"] = dist.astype(np.float32)
    dims["classification"] = catalog.asprs(label).astype(np.uint8)
    return PointCloud(scan.xyz, dims, scan.crs)


def scan_channel(scan: PointCloud) -> np.ndarray | None:
    """The laser channel of each point, where the file keeps it: LAS ``user_data`` (as
    multi-beam drivers and hdgis' simulator write it), else None. A user_data that is
    something else costs nothing: its "channels" then show no gain of their own."""
    values = scan.dims.get("user_data")
    return None if values is None or not len(values) else np.asarray(values)


def _check_overlap(scan: PointCloud, synthetic: PointCloud | None,
                   layers: dict[str, gpd.GeoDataFrame] | None, to_map: np.ndarray | None,
                   config: TransferConfig) -> None:
    """Refuse a scan that lies wholly off the map (every point would stay unknown).

    As annotate refuses it: no synthetic point (or map feature) within a few
    metres of the scan, in the map's frame, is a wrong transform or CRS.
    """
    from hdgis._matrix import apply_transform
    from hdgis.register.geometry import _bbox_text, within_footprint

    if not len(scan):
        return
    xyz = scan.xyz if to_map is None else apply_transform(scan.xyz, to_map)
    margin = max(1.0, config.max_distance)
    if synthetic is not None and len(synthetic):
        reference = synthetic.xyz
        overlap = within_footprint(reference, xyz, margin).any()
    else:
        bounds = np.array([f.total_bounds for f in (layers or {}).values() if len(f)]).reshape(-1, 4)
        bounds = bounds[np.isfinite(bounds).all(axis=1)]
        if not len(bounds):
            return
        lo, hi = bounds[:, :2].min(axis=0), bounds[:, 2:].max(axis=0)
        reference = np.array([[*lo, 0.0], [*hi, 0.0]])
        overlap = bool(np.all(lo <= xyz[:, :2].max(axis=0) + margin)
                       and np.all(hi >= xyz[:, :2].min(axis=0) - margin))
    if not overlap:
        raise InputError(f"the scan and the map do not overlap: nothing of the map lies within "
                         f"{margin:g} m of the scan (scan, in the map's frame, covers {_bbox_text(xyz)}; "
                         f"the map {_bbox_text(reference)}); check --transform and the CRS")


def _refine_marks(pts: np.ndarray, label: np.ndarray, intensity: np.ndarray, mark_classes: np.ndarray,
                  index: MapIndex, config: TransferConfig, gps_time: np.ndarray | None,
                  channel: np.ndarray | None, details: dict | None, raised_under: np.ndarray) -> None:
    """Calibrate the intensity on the ground off the marks, then decide the marks' edges by it."""
    on_mark = np.isin(label, mark_classes)
    if config.intensity_calibration:
        road = (label != UNKNOWN) & ~on_mark
        intensity, fit = calibrate_intensity(pts, intensity, road, gps_time, channel, label)
        if details is not None:
            details["intensity"] = fit
    marks = np.flatnonzero(on_mark)
    unpainted = np.zeros(len(label), bool)
    unpainted[marks] = index.unpainted(pts[marks], np.inf)
    _mark_edges_by_intensity(pts, label, intensity, mark_classes, config, unpainted, raised_under)


def map_labels(xyz: np.ndarray, layers: dict[str, gpd.GeoDataFrame], config: TransferConfig,
               catalog: Catalog, intensity: np.ndarray | None = None, *,
               transform: np.ndarray | None = None, gps_time: np.ndarray | None = None,
               channel: np.ndarray | None = None,
               details: dict | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ``"map"`` method (``intensity``: the scan's, to sharpen road-mark edges, with
    ``gps_time`` and the laser ``channel`` to calibrate it; see :class:`TransferConfig`).
    ``transform`` (4x4) maps ``xyz`` into the map frame; None: they are in it already.
    ``details`` (a dict) receives the intensity calibration's :class:`IntensityFit`.

    Memory: one shifted float64 copy of the coordinates, dropped once the ground is done
    (1.3 GB on a 54 M point scan), plus a few bytes per point of labels and heights."""
    config = with_class_ids(config, catalog)
    n = len(xyz)
    label = np.full(n, UNKNOWN, np.int16)
    conf = np.zeros(n, np.float32)
    dist = np.full(n, np.nan, np.float32)
    if n == 0:
        return label, conf, dist
    if transform is not None:
        from hdgis._matrix import apply_transform

        pts = apply_transform(xyz, transform)
        origin = np.floor(pts.min(axis=0))
        pts -= origin
    else:
        origin = np.floor(xyz.min(axis=0))
        pts = xyz - origin
    index = MapIndex(layers, catalog, config, origin)
    tol = config.ground_tolerance

    # 1. ground overlay, chunked to bound the memory of the point-triangle pairs
    height = np.full(n, np.nan)
    under = np.full(n, UNKNOWN, np.int16)

    def overlay(rows, points: np.ndarray) -> np.ndarray:
        """Ground class, height, confidence and distance of the cloud's ``rows`` (at
        ``points``) from the 2D overlay; returns the raised lane under each."""
        g_label, g_height, g_abs, g_under = index.ground(points, tol)
        on = g_label != UNKNOWN
        label[rows], height[rows] = g_label, g_height
        conf[rows] = np.where(on, 1.0 - 0.5 * np.nan_to_num(g_abs) / tol, 0.0)
        dist[rows] = np.where(on, g_abs, np.nan)
        return g_under

    for start in range(0, n, config.chunk_size):
        rows = slice(start, min(n, start + config.chunk_size))
        under[rows] = overlay(rows, pts[rows])
    if config.ground_window > 0:
        # Where the map's road is off the scan's (height drift), measure from the scan's
        # ground instead: over the whole cloud, then again only for the points it moves.
        # Not over kerbs and sidewalks, which the kerb rules judge against the map.
        shift = relief.ground_offset(pts[:, :2], height, under == UNKNOWN, 2 * config.relief_cell,
                                     config.ground_window, tol)
        moved = np.flatnonzero(shift)
        for start in range(0, len(moved), config.chunk_size):
            rows = moved[start:start + config.chunk_size]
            overlay(rows, pts[rows] - np.column_stack([np.zeros((len(rows), 2)), shift[rows]]))
        del shift, moved
    raised = np.asarray(config.raised_classes, np.int16)
    relief.raise_kerbs(label, height, under, raised, config)
    if intensity is not None and len(index.g_cls):
        mark_classes = np.unique(index.g_cls[index.g_pri == PRIORITY_MARK])
        if len(mark_classes):
            _refine_marks(pts, label, np.asarray(intensity), mark_classes, index, config, gps_time, channel,
                          details, under)
    del under
    # 1b. relief: the bottoms of standing things leave the ground, kerb faces join the kerb
    hloc = relief.local_height(pts[:, :2], height, label, raised, config.relief_cell,
                               tol + config.raised_margin)
    feet = relief.release_feet(pts[:, :2], label, hloc, config)
    label[feet] = UNKNOWN
    relief.step_faces(pts[:, :2], label, hloc, raised, config, feet)
    del hloc
    ground = label != UNKNOWN
    conf[~ground] = 0.0
    dist[~ground] = np.nan
    moved = ground & np.isnan(dist)  # labelled by the relief, not the overlay
    conf[moved] = 0.5
    dist[moved] = np.abs(height[moved])
    # what leaves the ground stands on it: above the ground tolerance for the objects below
    height[feet] = np.maximum(height[feet], 2 * tol)

    # 2./3. objects compete for the points above the ground
    free = np.flatnonzero(~ground)
    if len(free) and index.features:
        best_d = np.full(len(free), np.inf)
        best_cls = np.full(len(free), UNKNOWN, np.int16)
        best_conf = np.zeros(len(free), np.float32)
        best_dist = np.full(len(free), np.nan, np.float32)
        fpts = pts[free]
        fh = height[free]
        del pts, height  # the free points' copies are all the objects need
        grid = _Grid2D(fpts[:, :2], config.grid_cell)
        # off the mapped ground, the lowest scan points around stand in for the terrain
        off = np.isnan(fh)
        terrain = np.full(len(free), np.nan)
        terrain[off] = relief.terrain_floor(fpts[off, 0], fpts[off, 1], fpts[off, 2], config.terrain_cell)
        for feature in index.features:
            _claim(feature, fpts, fh, terrain, grid, config, best_d, best_cls, best_conf, best_dist)
        hit = best_cls != UNKNOWN
        label[free[hit]] = best_cls[hit]
        conf[free[hit]] = best_conf[hit]
        dist[free[hit]] = best_dist[hit]
    return label, conf, dist
