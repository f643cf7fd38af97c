"""Ground overlay refinement: road-mark edges decided by scan intensity."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from hdgis.catalog import UNKNOWN
from hdgis.transfer.config import TransferConfig


def _mark_edges_by_intensity(pts: np.ndarray, label: np.ndarray, intensity: np.ndarray,
                             mark_classes: np.ndarray, config: TransferConfig) -> None:
    """Relabel ground points at road-mark edges by their brightness (in place)."""
    ground = np.flatnonzero(label != UNKNOWN)
    is_mark = np.isin(label[ground], mark_classes)
    if is_mark.sum() < 20 or (~is_mark).sum() < 20:
        return
    # brightness relative to the local ground: the median intensity per grid cell
    xy = pts[ground, :2]
    cell = np.floor((xy - xy.min(axis=0)) / config.mark_background_cell).astype(np.int64)
    key = cell[:, 0] * (int(cell[:, 1].max()) + 1) + cell[:, 1]
    order = np.lexsort((intensity[ground], key))
    sorted_key = key[order]
    start = np.searchsorted(sorted_key, sorted_key, side="left")
    stop = np.searchsorted(sorted_key, sorted_key, side="right")
    median = np.empty(len(ground))
    median[order] = intensity[ground][order[(start + stop - 1) // 2]]
    ratio = intensity[ground] / np.maximum(median, 1e-9)
    # the edge band: points with a point of the other side within the band
    band = config.mark_edge_band
    mark_xy, lane_xy = xy[is_mark], xy[~is_mark]
    d_to_mark, _ = cKDTree(mark_xy).query(lane_xy, k=1, distance_upper_bound=band, workers=-1)
    lane_tree = cKDTree(lane_xy)
    d_to_lane, nearest_lane = lane_tree.query(mark_xy, k=1, distance_upper_bound=band, workers=-1)
    edge = np.zeros(len(ground), bool)
    edge[np.flatnonzero(~is_mark)[np.isfinite(d_to_mark)]] = True
    edge[np.flatnonzero(is_mark)[np.isfinite(d_to_lane)]] = True
    # Two populations near the marks (paint, road): Otsu's threshold on the log ratio.
    # Marks are often narrower than the band, so there may be no "deep" mark points.
    near = edge | is_mark
    if near.sum() < 40:
        return
    log_ratio = np.log(np.maximum(ratio[near], 1e-6))
    # dropouts and saturated echoes must not stretch the histogram Otsu bins
    log_ratio = np.clip(log_ratio, *np.percentile(log_ratio, [1, 99]))
    threshold, low, high = _otsu(log_ratio)
    if not high - low > np.log(1.5):  # paint not clearly brighter than the road here
        return
    bright = np.log(np.maximum(ratio, 1e-6)) >= threshold
    # dark mark-labelled edge points take the nearest lane point's class
    to_lane = edge & is_mark & ~bright
    if to_lane.any():
        _, j = lane_tree.query(xy[to_lane], k=1, workers=-1)
        label[ground[to_lane]] = label[ground[np.flatnonzero(~is_mark)[j]]]
    # bright lane-labelled edge points take the nearest mark point's class
    to_mark = edge & ~is_mark & bright
    if to_mark.any():
        _, j = cKDTree(mark_xy).query(xy[to_mark], k=1, workers=-1)
        label[ground[to_mark]] = label[ground[np.flatnonzero(is_mark)[j]]]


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
