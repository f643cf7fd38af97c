"""Nearness to a point set (the trajectory, the lanes), fast for large queries."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


#: Queries of at least this many points run on the CPUs available (same answers, less wait).
PARALLEL_QUERY = 20_000


def parallel_query(tree: cKDTree, points: np.ndarray, **options):
    """``tree.query(points, **options)``, in parallel threads for large queries."""
    if len(points) >= PARALLEL_QUERY:
        from hdgis._parallel import thread_count

        options["workers"] = thread_count()
    return tree.query(points, **options)


def within_radius(tree: cKDTree, points: np.ndarray, radius: float) -> np.ndarray:
    """``np.isfinite(tree.query(points, distance_upper_bound=radius)[0])``, mostly without the tree.

    A raster of cells of side ``s`` marks the cells holding a tree point; its
    distance transform D (cell centre to the nearest marked centre) bounds the
    distance from a query point to the nearest tree point within
    ``D s +- s sqrt(2)``. Points clear of ``radius`` by that bound (and a
    margin far above rounding) are decided by it; the others, a thin band, by
    the tree itself, so the answer is the tree's.
    """
    from scipy.ndimage import distance_transform_edt

    points = np.asarray(points, float)
    data = tree.data
    if len(points) < PARALLEL_QUERY or not len(data) or not np.isfinite(points).all():
        d, _ = parallel_query(tree, points, distance_upper_bound=radius)
        return np.isfinite(d)
    lo = np.minimum(data.min(axis=0), points.min(axis=0))
    hi = np.maximum(data.max(axis=0), points.max(axis=0))
    side = max(radius / 8.0, float(np.max(hi - lo)) / 1024.0, 1e-3)
    shape = tuple(int(v) + 1 for v in np.floor((hi - lo) / side))
    occupied = np.zeros(shape, bool)
    cell = np.floor((data - lo) / side).astype(np.int64)
    occupied[cell[:, 0], cell[:, 1]] = True
    gap = distance_transform_edt(~occupied) * side  # centre to the nearest occupied centre
    cell = np.floor((points - lo) / side).astype(np.int64)
    np.clip(cell, 0, np.array(shape) - 1, out=cell)
    at = gap[cell[:, 0], cell[:, 1]]
    slack = side * np.sqrt(2.0) + 1e-6 * (1.0 + radius + float(np.max(np.abs(hi - lo))))
    inside = at + slack < radius
    unsure = np.flatnonzero(~inside & ~(at - slack > radius))
    if len(unsure):
        d, _ = parallel_query(tree, points[unsure], distance_upper_bound=radius)
        inside[unsure] = np.isfinite(d)
    return inside
