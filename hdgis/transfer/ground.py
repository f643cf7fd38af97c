"""Ground overlay refinement: road-mark edges decided by scan intensity."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from hdgis.catalog import UNKNOWN
from hdgis.transfer.config import TransferConfig
from hdgis.transfer.relief import _cell_key, near_cells

#: Mark points around an edge point whose brightness says how bright the paint is there.
_PAINT_NEIGHBOURS = 12
#: Percentile of the road's brightness (over its local median) that the threshold halfway
#: to the paint must exceed for intensity to decide an edge: else the map's geometry does.
_ROAD_QUANTILE = 98.0


def _mark_edges_by_intensity(pts: np.ndarray, label: np.ndarray, intensity: np.ndarray,
                             mark_classes: np.ndarray, config: TransferConfig,
                             unpainted: np.ndarray | None = None,
                             raised_under: np.ndarray | None = None) -> None:
    """Relabel ground points at road-mark edges by their brightness (in place).

    ``intensity`` should be calibrated (:func:`hdgis.transfer.intensity.calibrate_intensity`).
    Marks flagged ``unpainted`` (kerb marks) keep their geometry and are nobody's edge. A
    point changes side only where the paint around it is significantly brighter than the
    local asphalt: halfway (geometrically) between the road median of its cell and its
    nearby mark points' upper quartile must lie above the 98th percentile of the road's
    own ratios. Worn paint that is not stays as the map draws it. Paint the map lays over
    a raised lane (``raised_under``: its class, -1 where none) whose echo is nearer the
    road's than the scan's paint is under the kerb: the point goes to the lane.
    """
    ground = np.flatnonzero(label != UNKNOWN)
    is_mark = np.isin(label[ground], mark_classes)
    fixed = np.zeros(len(ground), bool) if unpainted is None else unpainted[ground] & is_mark
    paint = is_mark & ~fixed
    road = ~is_mark
    if paint.sum() < 20 or road.sum() < 20:
        return
    xy = pts[ground, :2]
    xy -= xy.min(axis=0)
    band = config.mark_edge_band
    # Only ground near a mark can be on its edge: a cheap cell test (cells of the band's
    # size, 3 x 3 around each point) keeps the trees and the medians off the rest.
    maybe = np.zeros(len(ground), bool)
    lane_idx, mark_idx = np.flatnonzero(road), np.flatnonzero(paint)
    maybe[lane_idx] = near_cells(xy[lane_idx], xy[mark_idx], band)
    maybe[mark_idx] = near_cells(xy[mark_idx], xy[lane_idx], band)
    # the edge band: points with a point of the other side within the band
    mark_tree = cKDTree(xy[mark_idx])
    lane_near = np.flatnonzero(road & maybe)
    if len(lane_near) == 0:
        return
    d_to_mark, _ = mark_tree.query(xy[lane_near], k=1, distance_upper_bound=band, workers=-1)
    lane_tree = cKDTree(xy[lane_near])
    mark_near = np.flatnonzero(paint & maybe)
    d_to_lane, _ = lane_tree.query(xy[mark_near], k=1, distance_upper_bound=band, workers=-1)
    edge = np.zeros(len(ground), bool)
    edge[lane_near[np.isfinite(d_to_mark)]] = True
    edge[mark_near[np.isfinite(d_to_lane)]] = True
    if edge.sum() < 40:
        return
    # brightness relative to the local road: the median intensity of the cell's lane
    # points (not its marks: where paint fills a cell, its median is paint), for the
    # cells that hold a mark or an edge point
    near = edge | paint
    cell = _cell_key(xy, config.mark_background_cell)
    in_cells = np.isin(cell, np.unique(cell[near]))
    log_ratio = np.full(len(ground), np.nan)
    sub = np.flatnonzero(in_cells)
    ratio = _ratio_to_road_median(intensity[ground[sub]].astype(np.float64), cell[sub], road[sub],
                                  label[ground[sub]])
    log_ratio[sub] = np.log(np.maximum(ratio, 1e-6))
    # the road's own spread around its local median (speckle, what calibration left)
    background = log_ratio[road & in_cells & ~edge]
    if len(background) < 20:
        return
    road_top = float(np.percentile(background, _ROAD_QUANTILE))
    # paint level around each edge point: its nearest mark points' upper quartile (up to
    # half of the points the map calls mark at an edge are road)
    at = np.flatnonzero(edge)
    k = min(_PAINT_NEIGHBOURS, len(mark_idx))
    _, j = mark_tree.query(xy[at], k=k, workers=-1)
    level = np.percentile(log_ratio[mark_idx[np.asarray(j).reshape(len(at), k)]], 75, axis=1)
    # paint separable from the road here: halfway between them (geometrically) lies
    # beyond all but the road's brightest few per cent
    threshold = level / 2
    clear = threshold > road_top
    value = log_ratio[at]
    bright = clear & (value >= threshold)
    # A dark mark-labelled edge point goes to the lane beside it only when it looks like
    # that lane: no brighter than the road's brightest few per cent over the road's median
    # (worn paint may lie beside fresh paint, halfway between the two) or over that
    # lane's own median (a concrete kerb is brighter than asphalt).
    cand = np.flatnonzero(clear & (value < threshold) & paint[at])
    if len(cand):
        _, j = lane_tree.query(xy[at[cand]], k=1, workers=-1)
        target = label[ground[lane_near[j]]]
        own = _own_median(intensity[ground].astype(np.float64), cell, road, label[ground],
                          at[cand], target)
        over_own = np.log(np.maximum(intensity[ground[at[cand]]], 1e-6) / own)
        alike = (value[cand] <= road_top) | (over_own <= road_top)
        label[ground[at[cand[alike]]]] = target[alike]
    # bright lane-labelled edge points take the nearest mark point's class
    to_mark = at[bright & road[at]]
    if len(to_mark):
        _, j = mark_tree.query(xy[to_mark], k=1, workers=-1)
        label[ground[to_mark]] = label[ground[mark_idx[j]]]
    if raised_under is not None:
        _hidden_paint(label, ground, np.flatnonzero(paint & (raised_under[ground] != UNKNOWN)), raised_under,
                      log_ratio, float(np.percentile(log_ratio[mark_idx], 75)), road_top)


def _hidden_paint(label: np.ndarray, ground: np.ndarray, over: np.ndarray, raised_under: np.ndarray,
                  log_ratio: np.ndarray, paint_level: float, road_top: float) -> None:
    """Mark points ``over`` a raised lane whose echo is nearer the road's than the scan's
    paint (``paint_level``: its upper quartile over the road, clearly brighter than the
    road) take that lane's class (in place): the map's paint there is under the kerb."""
    if not len(over) or not paint_level / 2 > road_top:
        return
    kerb = log_ratio[over] < paint_level / 2
    label[ground[over[kerb]]] = raised_under[ground[over[kerb]]]


def _ratio_to_road_median(intensity: np.ndarray, cell: np.ndarray, road: np.ndarray,
                          label: np.ndarray) -> np.ndarray:
    """Each intensity over a median intensity (the upper median) of the road around it:
    a lane point's, of its own class in its cell (a concrete kerb beside asphalt is
    brighter, not paint); a mark point's, of all lane points in its cell. Where a cell has
    none, the median of all lane points."""
    if not road.any():
        return np.full(len(cell), np.nan)
    fallback = float(np.median(intensity[road]))
    own = cell * 256 + (label.astype(np.int64) + 1)  # class ids are small catalog ids
    median = np.empty(len(cell))
    median[road] = _group_median(intensity[road], own[road], own[road], fallback)
    median[~road] = _group_median(intensity[road], cell[road], cell[~road], fallback)
    return intensity / np.maximum(median, 1e-9)


def _own_median(intensity: np.ndarray, cell: np.ndarray, road: np.ndarray, label: np.ndarray,
                where: np.ndarray, cls: np.ndarray) -> np.ndarray:
    """The median intensity of the lane points of class ``cls`` in the cell of each of ``where``."""
    own = cell * 256 + (label.astype(np.int64) + 1)  # class ids are small catalog ids
    query = cell[where] * 256 + (cls.astype(np.int64) + 1)
    return np.maximum(_group_median(intensity[road], own[road], query, float(np.median(intensity[road]))), 1e-9)


def _group_median(values: np.ndarray, groups: np.ndarray, query: np.ndarray, fallback: float) -> np.ndarray:
    """The upper median of ``values`` per group, looked up for each of ``query``."""
    order = np.lexsort((values, groups))
    sorted_groups, sorted_values = groups[order], values[order]
    keys, start = np.unique(sorted_groups, return_index=True)
    stop = np.r_[start[1:], len(sorted_groups)]
    per_group = sorted_values[(start + stop - 1) // 2]
    pos = np.minimum(np.searchsorted(keys, query), len(keys) - 1)
    return np.where(keys[pos] == query, per_group[pos], fallback)
