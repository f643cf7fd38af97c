"""Rigid-transform and point-set helpers shared by the registration modules."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def _translation(offset: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = offset
    return t


def within_footprint(xyz: np.ndarray, around: np.ndarray, margin: float) -> np.ndarray:
    """Which points of ``xyz`` lie within ``margin`` (m) of the plan bounding box of ``around``.

    How annotate and transfer tell that a map and a scan do not overlap at all.

    >>> within_footprint(np.array([[0.0, 0, 0], [50, 0, 0]]), np.array([[5.0, 5, 0], [9, 9, 0]]), 10).tolist()
    [True, False]
    """
    lo = around[:, :2].min(axis=0) - margin
    hi = around[:, :2].max(axis=0) + margin
    return np.all((xyz[:, :2] >= lo) & (xyz[:, :2] <= hi), axis=1)


def _bbox_text(xyz: np.ndarray) -> str:
    if len(xyz) == 0:
        return "no points"
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    return f"x {lo[0]:.2f}..{hi[0]:.2f}, y {lo[1]:.2f}..{hi[1]:.2f}, z {lo[2]:.2f}..{hi[2]:.2f}"


def _estimate_normals(points: np.ndarray, radius: float, max_nn: int,
                      workers: int = -1, at: np.ndarray | None = None,
                      tree: cKDTree | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Hybrid KD-tree normals (at most ``max_nn`` neighbours within ``radius``).

    Returns unit normals and a planarity score (1 - smallest/middle eigenvalue ratio)
    of the rows ``at`` of ``points`` (all rows by default); points with fewer than 3
    neighbours get a zero normal and planarity 0.
    """
    tree = tree or cKDTree(points)
    query = points if at is None else points[at]
    k = min(max_nn, len(points))
    dist, idx = tree.query(query, k=k, distance_upper_bound=radius, workers=workers)
    dist = dist.reshape(len(query), k)
    idx = idx.reshape(len(query), k)
    valid = np.isfinite(dist)
    count = valid.sum(axis=1)
    safe = np.where(valid, idx, 0)
    nb = points[safe]  # (N, k, 3)
    w = valid[..., None]
    mean = (nb * w).sum(axis=1) / np.maximum(count, 1)[:, None]
    d = (nb - mean[:, None, :]) * w
    cov = np.einsum("nki,nkj->nij", d, d) / np.maximum(count, 1)[:, None, None]
    evals, evecs = np.linalg.eigh(cov)
    normals = evecs[:, :, 0]
    planarity = 1.0 - evals[:, 0] / np.maximum(evals[:, 1], 1e-18)
    bad = count < 3
    normals[bad] = 0.0
    planarity[bad] = 0.0
    return normals, planarity


def _lowest_layer(xyz: np.ndarray, cell: float = 1.0, tolerance: float = 0.2) -> np.ndarray:
    """Mask of the points within ``tolerance`` (m) above the lowest point of their
    ``cell`` x ``cell`` plan-view column.

    Used on the map's flat features (marks, crosswalks, parking spaces): some maps give
    them a height (esmini's parking spaces are 4 m boxes), and the synthetic cloud then
    samples walls and a lid that no scanner sees; only their bottom lies on the road.
    The tolerance leaves a road of up to 20 % slope whole.

    >>> _lowest_layer(np.array([[0.2, 0.2, 0.0], [0.5, 0.5, 4.0], [0.7, 0.1, 0.05]])).tolist()
    [True, False, True]
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) == 0:
        return np.zeros(0, bool)
    cells = np.floor((xyz[:, :2] - xyz[:, :2].min(axis=0)) / cell).astype(np.int64)
    key = cells[:, 0] * (cells[:, 1].max() + 1) + cells[:, 1]
    _, group = np.unique(key, return_inverse=True)
    lowest = np.full(group.max() + 1, np.inf)
    np.minimum.at(lowest, group, xyz[:, 2])
    return xyz[:, 2] <= lowest[group] + tolerance
