"""Instances of one class: DBSCAN clusters of its points in the horizontal plane."""

from __future__ import annotations

import numpy as np

# one voxel decimation for every stage: bounds DBSCAN's cost on dense classes (facades)
# without changing their extent
from hdgis.voxel import voxel_decimate as voxel_thin

__all__ = ["clusters", "groups", "voxel_thin", "sparse_clusters", "FEWEST"]

#: Fewest points of any element, however sparse the scan.
FEWEST = 3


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


def groups(labels: np.ndarray) -> list[np.ndarray]:
    """Indices of each label >= 0, in label order.

    >>> [g.tolist() for g in groups(np.array([1, -1, 0, 1]))]
    [[2], [0, 3]]
    """
    order = np.argsort(labels, kind="stable")
    sorted_labels = labels[order]
    starts = np.searchsorted(sorted_labels, np.arange(sorted_labels.max() + 1 if len(labels) else 0))
    ends = np.append(starts[1:], len(order))
    return [order[a:b] for a, b in zip(starts, ends) if b > a and sorted_labels[a] >= 0]


def sparse_clusters(xyz: np.ndarray, eps: float, min_points: int, ground, area: float) -> list[np.ndarray]:
    """Indices of each cluster of a class of ground marks (DBSCAN at ``eps``) that holds
    ``min_points`` points, or, where the scan is sparse, half the points that the ground's
    own density there puts on ``area`` m² (the smallest element; at least :data:`FEWEST`):
    a far dash gets a few echoes only, and the scan says how few.

    >>> from hdgis.mapbuild.ground import GroundModel
    >>> g = np.random.default_rng(0).uniform(0, 40, (8000, 2))  # 5 points per m2
    >>> ground = GroundModel(np.column_stack([g, np.zeros(len(g))]))
    >>> dash = np.column_stack([np.linspace(10, 11, 4), np.full(4, 10.0), np.zeros(4)])
    >>> [len(i) for i in sparse_clusters(dash, 1.0, 8, ground, 0.1)], sparse_clusters(dash, 1.0, 8, None, 0.1)
    ([4], [])
    """
    parts = groups(clusters(xyz[:, :2], eps, min(FEWEST, min_points)))
    if ground is None or not parts:
        return [idx for idx in parts if len(idx) >= min_points]
    centres = np.array([np.median(xyz[idx, :2], axis=0) for idx in parts])
    need = np.clip(np.ceil(0.5 * ground.density(centres) * area), FEWEST, min_points)
    return [idx for idx, k in zip(parts, need) if len(idx) >= k]
