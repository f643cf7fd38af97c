"""Instances of one class: DBSCAN clusters of its points in the horizontal plane."""

from __future__ import annotations

import numpy as np

__all__ = ["clusters", "voxel_thin"]


def voxel_thin(xyz: np.ndarray, size: float) -> np.ndarray:
    """Indices of one point per ``size`` voxel (the first met): bounds DBSCAN's cost on dense
    classes (facades) without changing their extent.

    >>> voxel_thin(np.array([[0.0, 0, 0], [0.01, 0, 0], [1, 0, 0]]), 0.1).tolist()
    [0, 2]
    """
    if not len(xyz):
        return np.zeros(0, np.int64)
    keys = np.floor((xyz - xyz.min(axis=0)) / size).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return np.sort(first)


def clusters(xy: np.ndarray, eps: float, min_points: int) -> np.ndarray:
    """Cluster label per point (-1: noise), clusters numbered 0.. in order of first point.

    >>> clusters(np.array([[0, 0], [0.1, 0], [5, 5], [5.1, 5], [20, 20]]), 0.5, 2).tolist()
    [0, 0, 1, 1, -1]
    """
    if len(xy) == 0:
        return np.zeros(0, np.int64)
    from sklearn.cluster import DBSCAN

    labels = DBSCAN(eps=eps, min_samples=min_points).fit_predict(np.asarray(xy, dtype=float)[:, :2])
    return labels.astype(np.int64)
