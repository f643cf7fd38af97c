"""Ground overlay refinement: road-mark edges decided by scan intensity."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from hdgis.catalog import UNKNOWN
from hdgis.transfer.config import TransferConfig
from hdgis.transfer.relief import _cell_key, near_cells


def _mark_edges_by_intensity(pts: np.ndarray, label: np.ndarray, intensity: np.ndarray,
                             mark_classes: np.ndarray, config: TransferConfig) -> None:
    """Relabel ground points at road-mark edges by their brightness (in place)."""
    ground = np.flatnonzero(label != UNKNOWN)
    is_mark = np.isin(label[ground], mark_classes)
    if is_mark.sum() < 20 or (~is_mark).sum() < 20:
        return
    xy = pts[ground, :2]
    xy -= xy.min(axis=0)
    band = config.mark_edge_band
    # Only ground near a mark can be on its edge: a cheap cell test (cells of the band's
    # size, 3 x 3 around each point) keeps the trees and the medians off the rest.
    maybe = np.zeros(len(ground), bool)
    lane_idx, mark_idx = np.flatnonzero(~is_mark), np.flatnonzero(is_mark)
    maybe[lane_idx] = near_cells(xy[lane_idx], xy[mark_idx], band)
    maybe[mark_idx] = near_cells(xy[mark_idx], xy[lane_idx], band)
    # the edge band: points with a point of the other side within the band
    mark_xy = xy[is_mark]
    lane_near = np.flatnonzero(~is_mark & maybe)
    if len(lane_near) == 0:
        return
    lane_xy = xy[lane_near]
    d_to_mark, _ = cKDTree(mark_xy).query(lane_xy, k=1, distance_upper_bound=band, workers=-1)
    lane_tree = cKDTree(lane_xy)
    mark_near = np.flatnonzero(is_mark & maybe)
    d_to_lane, _ = lane_tree.query(xy[mark_near], k=1, distance_upper_bound=band, workers=-1)
    edge = np.zeros(len(ground), bool)
    edge[lane_near[np.isfinite(d_to_mark)]] = True
    edge[mark_near[np.isfinite(d_to_lane)]] = True
    # brightness relative to the local road: the median intensity of the cell's lane
    # points (not its marks: where paint fills a cell, its median is paint), for the
    # cells that hold a mark or an edge point
    near = edge | is_mark
    cell = _cell_key(xy, config.mark_background_cell)
    in_cells = np.isin(cell, np.unique(cell[near]))
    ratio = np.full(len(ground), np.nan)
    sub = np.flatnonzero(in_cells)
    ratio[sub] = _ratio_to_road_median(intensity[ground[sub]].astype(np.float64), cell[sub],
                                       ~is_mark[sub], label[ground[sub]])
    # Two populations near the marks (paint, road): Otsu's threshold on the log ratio.
    # Marks are often narrower than the band, so there may be no "deep" mark points.
    if near.sum() < 40:
        return
    log_ratio = np.log(np.maximum(ratio[near], 1e-6))
    # dropouts and saturated echoes must not stretch the histogram Otsu bins
    log_ratio = np.clip(log_ratio, *np.percentile(log_ratio, [1, 99]))
    threshold, low, high = _otsu(log_ratio)
    if not high - low > np.log(1.5):  # paint not clearly brighter than the road here
        return
    bright = np.log(np.maximum(ratio, 1e-6)) >= threshold  # NaN (far from marks): False
    # dark mark-labelled edge points take the nearest lane point's class
    to_lane = edge & is_mark & ~bright
    if to_lane.any():
        _, j = lane_tree.query(xy[to_lane], k=1, workers=-1)
        label[ground[to_lane]] = label[ground[lane_near[j]]]
    # bright lane-labelled edge points take the nearest mark point's class
    to_mark = edge & ~is_mark & bright
    if to_mark.any():
        _, j = cKDTree(mark_xy).query(xy[to_mark], k=1, workers=-1)
        label[ground[to_mark]] = label[ground[mark_idx[j]]]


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


def _group_median(values: np.ndarray, groups: np.ndarray, query: np.ndarray, fallback: float) -> np.ndarray:
    """The upper median of ``values`` per group, looked up for each of ``query``."""
    order = np.lexsort((values, groups))
    sorted_groups, sorted_values = groups[order], values[order]
    keys, start = np.unique(sorted_groups, return_index=True)
    stop = np.r_[start[1:], len(sorted_groups)]
    per_group = sorted_values[(start + stop - 1) // 2]
    pos = np.minimum(np.searchsorted(keys, query), len(keys) - 1)
    return np.where(keys[pos] == query, per_group[pos], fallback)


def _otsu(values: np.ndarray, bins: int = 256) -> tuple[float, float, float]:
    """Otsu's two-class threshold of ``values`` and the two classes' means.

    >>> t, lo, hi = _otsu(np.r_[np.zeros(50), np.ones(50)])
    >>> bool(0 < t <= 1), round(lo, 3), round(hi, 3)
    (True, 0.0, 1.0)
    """
    counts, edges = np.histogram(values, bins=bins)
    centres = (edges[:-1] + edges[1:]) / 2
    w0 = np.cumsum(counts)
    w1 = w0[-1] - w0
    m0 = np.cumsum(counts * centres) / np.maximum(w0, 1)
    m1 = ((counts * centres).sum() - np.cumsum(counts * centres)) / np.maximum(w1, 1)
    between = w0 * w1 * (m0 - m1) ** 2
    best = int(np.argmax(between))
    threshold = float(edges[best + 1])
    below = values < threshold
    if below.all() or not below.any():  # one population (constant values): no split
        mean = float(values.mean())
        return threshold, mean, mean
    return threshold, float(values[below].mean()), float(values[~below].mean())
