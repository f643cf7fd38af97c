"""The baseline: labels voted by the nearest synthetic points."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from hdgis._budget import check_memory
from hdgis.catalog import UNKNOWN, UNMAPPED
from hdgis.errors import InputError
from hdgis.lasio import PointCloud


# ---------------------------------------------------------------------------- baseline

#: Bytes of the pairwise vote of one chunk of points (see :func:`knn_labels`).
_VOTE_BYTES = 200_000_000

def knn_labels(points: np.ndarray, synthetic: PointCloud, k: int, max_distance: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Majority vote of the ``k`` nearest synthetic points within ``max_distance``.

    Returns (class_id int16, confidence = winning vote share, distance to the nearest
    synthetic point; NaN beyond the gate). Ties go to the nearest neighbour's class.
    """
    if "class_id" not in synthetic.dims:
        raise InputError("the synthetic cloud has no class_id dimension")
    classes = np.asarray(synthetic.dims["class_id"], dtype=np.int64)
    n = len(points)
    label = np.full(n, UNKNOWN, np.int16)
    conf = np.zeros(n, np.float32)
    dist_out = np.full(n, np.nan, np.float32)
    if len(synthetic) == 0 or n == 0:
        return label, conf, dist_out
    origin = synthetic.xyz.min(axis=0)
    tree = cKDTree(synthetic.xyz - origin)
    k = min(k, len(synthetic))
    # the vote compares every pair of a row's k neighbours: k² bytes a row, so the
    # chunk shrinks as k grows, down to one row
    chunk = max(1, min(2_000_000, _VOTE_BYTES // (k * k)))
    check_memory(float(min(chunk, n)) * k * (k + 64), f"k-NN transfer with k = {k}")
    for start in range(0, n, chunk):
        stop = min(n, start + chunk)
        dist, idx = tree.query(points[start:stop] - origin, k=k, distance_upper_bound=max_distance,
                               workers=-1)
        dist = dist.reshape(stop - start, k)
        idx = idx.reshape(stop - start, k)
        valid = np.isfinite(dist)
        any_valid = valid[:, 0]
        cls = np.where(valid, classes[np.minimum(idx, len(classes) - 1)], UNMAPPED)
        # vote: for each neighbour, how many of the k share its class (first = nearest wins ties)
        votes = (cls[:, :, None] == cls[:, None, :]).sum(axis=2) * valid
        best = np.argmax(votes, axis=1)
        rows = np.arange(stop - start)
        winner = cls[rows, best]
        share = votes[rows, best] / np.maximum(valid.sum(axis=1), 1)
        label[start:stop] = np.where(any_valid, winner, UNKNOWN)
        conf[start:stop] = np.where(any_valid, share, 0.0)
        dist_out[start:stop] = np.where(any_valid, dist[:, 0], np.nan)
    return label, conf, dist_out
