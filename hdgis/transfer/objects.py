"""Object claims: footprint prisms over the scan, thin objects kept by instance."""

from __future__ import annotations

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from hdgis.transfer.config import TransferConfig
from hdgis.transfer.index import _Feature, _Grid2D


def _claim(feature: _Feature, pts: np.ndarray, height: np.ndarray, terrain: np.ndarray,
           grid: _Grid2D, config: TransferConfig, best_d: np.ndarray, best_cls: np.ndarray,
           best_conf: np.ndarray, best_dist: np.ndarray) -> None:
    """Let one object claim the points it explains better than the objects before it.

    ``height``: above the mapped ground (NaN off it); ``terrain``: the scan's own floor
    where the map has no ground (:func:`hdgis.transfer.relief.terrain_floor`)."""
    if feature.kind == "thin":
        # A signal's plate is mapped with its true height: what rises above it is the
        # pole it hangs on. A pole's own top is less certain (lamps, arms).
        reach = config.thin_gate
        top = feature.zmax + (config.thin_buffer if feature.standing else config.signal_bottom_margin)
        # A signal hangs on a post: what lies below its plate or head is that post. It is
        # the signal's only where no mapped pole claims it (see the score below).
        bottom = feature.zmin - config.thin_buffer if feature.standing else -np.inf
    elif feature.kind == "vegetation":
        tall = feature.zmax - feature.zmin
        reach, top = config.vegetation_buffer, feature.zmax + config.vegetation_top_margin
        if feature.class_id in config.tree_classes:
            # a map tree is often just its trunk: the crown reaches out with the height
            reach = max(reach, config.crown_ratio * tall)
            top = feature.zmax + max(config.vegetation_top_margin, 0.15 * tall)
        bottom = feature.zmin
    else:
        reach, top = config.object_buffer, feature.zmax + config.object_buffer
        bottom = feature.zmin
    xmin, ymin, xmax, ymax = feature.footprint.bounds
    everything = grid.query_bbox(xmin - reach, ymin - reach, xmax + reach, ymax + reach)
    # Solids decide point by point: in slices, so a long façade or barrier over a large
    # scan does not hold ten temporaries of every point in its box. A thin object decides
    # per cluster: all at once (its box is small).
    step = len(everything) if feature.kind == "thin" else _CLAIM_CHUNK
    for start in range(0, len(everything), max(step, 1)):
        _claim_points(feature, everything[start:start + step], pts, height, terrain, config,
                      reach, top, bottom, best_d, best_cls, best_conf, best_dist)


_CLAIM_CHUNK = 1_000_000


def _claim_points(feature: _Feature, cand: np.ndarray, pts: np.ndarray, height: np.ndarray,
                  terrain: np.ndarray, config: TransferConfig, reach: float, top: float,
                  bottom: float, best_d: np.ndarray, best_cls: np.ndarray, best_conf: np.ndarray,
                  best_dist: np.ndarray) -> None:
    z = pts[:, 2]
    # Above the ground: the mapped ground where known, else the base of an object that
    # stands on the ground (signals hang: no base). Off mapped ground, on the object's
    # own footprint (within foot_radius) a noise margin above its base suffices (a
    # kerb-high barrier); around it, the ground tolerance.
    h = height[cand]
    if feature.standing:
        # the terrain where it lies near the object's mapped base (not a roof seen alone)
        floor = terrain[cand]
        base = np.where(np.abs(floor - feature.zmin) <= config.terrain_window, floor, feature.zmin)
    else:
        base = np.full(len(cand), -np.inf)
    over = np.isfinite(h)
    keep = (z[cand] >= bottom) & (z[cand] <= top) & (~over | (h > config.ground_tolerance)) \
        & (over | (z[cand] - base > config.step_min))
    if not feature.standing:
        # a post below a signal stands on mapped ground: off it (terrain, unmapped
        # ground), nothing says how high above the ground a point is
        keep &= (z[cand] >= feature.zmin - config.signal_bottom_margin) | np.isfinite(h)
    cand = cand[keep]
    if len(cand) == 0:
        return
    x, y = pts[cand, 0], pts[cand, 1]
    d = np.zeros(len(cand))
    out = np.flatnonzero(~shapely.contains_xy(feature.footprint, x, y))
    if len(out):
        # distances only for the points within reach: a buffered footprint (2 % wider, as
        # its arcs are polygons inscribed in the true ones) tells which
        d[out] = np.inf
        ring = out[shapely.contains_xy(_buffered(feature, reach), x[out], y[out])]
        d[ring] = _distance_outside(feature, x[ring], y[ring])
    near = (d <= reach) & (over[keep] | (d <= config.foot_radius) | (z[cand] - base[keep] > config.ground_tolerance))
    if feature.kind == "vegetation" and feature.class_id in config.tree_classes:
        # beyond the trunk only the crown counts: not the clutter and ground under it
        crown_base = feature.zmin + config.crown_base * (feature.zmax - feature.zmin)
        near &= (d <= config.object_buffer) | (pts[cand, 2] >= crown_base)
    cand, d = cand[near], d[near]
    if len(cand) == 0:
        return
    if feature.kind == "thin":
        accept = _thin_instances(pts[cand], d, feature, config)
        cand, d = cand[accept], d[accept]
        if len(cand) == 0:
            return
    # A sign's footprint holds its own post: where a pole is as close, the pole wins.
    score = d + (config.signal_penalty if not feature.standing else 0.0)
    if feature.kind == "thin" and feature.standing:
        score = _pole_axis_score(pts[cand], d, feature, config)
    if not feature.standing:
        # below the plate: any other object within its reach wins
        score = score + np.where(pts[cand, 2] < feature.zmin - config.signal_bottom_margin,
                                 config.thin_gate + config.object_buffer, 0.0)
    better = score < best_d[cand]
    cand, d, score = cand[better], d[better], score[better]
    best_d[cand] = score
    best_dist[cand] = d
    best_cls[cand] = feature.class_id
    best_conf[cand] = (1.0 - 0.5 * d / reach).astype(np.float32)


def _thin_instances(pts: np.ndarray, d: np.ndarray, feature: _Feature,
                    config: TransferConfig) -> np.ndarray:
    """Which candidate points belong to the thin object: decided per cluster."""
    n = len(pts)
    if n == 1:
        return d <= config.thin_core
    pairs = cKDTree(pts).query_pairs(config.thin_cluster_eps, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    count, comp = connected_components(graph, directed=False)
    accept = d <= config.thin_core
    height = max(feature.zmax - feature.zmin, 1e-3)
    fx0, fy0, fx1, fy1 = feature.footprint.bounds
    width = max(fx1 - fx0, fy1 - fy0)
    order = np.argsort(comp, kind="stable")
    bounds = np.searchsorted(comp[order], np.arange(count + 1))
    for c in range(count):
        members = order[bounds[c]:bounds[c + 1]]
        if len(members) < 3:
            continue
        hugs = np.median(d[members]) <= config.thin_buffer
        p = pts[members]
        cover = (p[:, 2].max() - p[:, 2].min()) / height
        span = max(np.ptp(p[:, 0]), np.ptp(p[:, 1]))
        shaped = cover >= config.thin_min_cover and span <= width + config.thin_gate
        if hugs or shaped:
            accept[members] = True
    return accept


def _distance_outside(feature: _Feature, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Distances of points outside the footprint to it, i.e. to its boundary: in numpy
    over the boundary's segments when they are few (creating a shapely point per scan
    point cost more than GEOS' distance itself), else through shapely."""
    segments = feature.segments
    if segments is None:
        rings = shapely.get_rings(shapely.get_parts(feature.footprint))
        parts = [np.asarray(shapely.get_coordinates(r)) for r in rings]
        segments = np.concatenate([np.hstack([c[:-1], c[1:]]) for c in parts if len(c) > 1]) \
            if parts else np.zeros((0, 4))
        feature.segments = segments
    if len(segments) == 0 or len(segments) > _MAX_SEGMENTS:
        return shapely.distance(feature.footprint, shapely.points(x, y))
    ax, ay, bx, by = segments.T
    ex, ey = bx - ax, by - ay
    inv_len2 = 1.0 / np.maximum(ex * ex + ey * ey, 1e-300)
    out = np.empty(len(x))
    step = max(1, _PAIRS_PER_CHUNK // len(segments))
    for start in range(0, len(x), step):
        px = x[start:start + step, None] - ax
        py = y[start:start + step, None] - ay
        t = np.clip((px * ex + py * ey) * inv_len2, 0.0, 1.0)
        px -= t * ex
        py -= t * ey
        out[start:start + step] = np.sqrt((px * px + py * py).min(axis=1))
    return out


_MAX_SEGMENTS = 64
_PAIRS_PER_CHUNK = 2_000_000


def _buffered(feature: _Feature, reach: float) -> shapely.Geometry:
    """The feature's footprint grown by a little more than ``reach``, prepared, cached."""
    key = round(reach, 9)
    shape = feature.buffers.get(key)
    if shape is None:
        shape = feature.footprint.buffer(reach * 1.02 + 1e-6)
        shapely.prepare(shape)
        feature.buffers[key] = shape
    return shape


def _pole_axis_score(pts: np.ndarray, d: np.ndarray, feature: _Feature,
                     config: TransferConfig) -> np.ndarray:
    """Scores of a pole's accepted points: the footprint distance, except that points
    within the pole's radius of its *observed* axis score below zero and beat every
    other claim (a sign plate mapped around the pole it hangs on, a barrier beside it).

    The axis is the median position of the accepted points in the lower 40 % of the
    pole, below where plates and arms hang; the radius is their 90th percentile distance
    to it, capped at ``thin_core``."""
    low = pts[:, 2] < feature.zmin + 0.4 * (feature.zmax - feature.zmin)
    if low.sum() < 5:
        return d
    axis = np.median(pts[low, :2], axis=0)
    to_axis = np.hypot(pts[:, 0] - axis[0], pts[:, 1] - axis[1])
    core = min(float(np.percentile(to_axis[low], 90)), config.thin_core)
    return np.where(to_axis <= core, to_axis - core - 1e-6, d)
