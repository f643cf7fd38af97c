"""Rigid-transform and point-set helpers shared by the registration modules."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def apply_transform(xyz: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``xyz`` (N, 3) float64 mapped by the 4x4 ``matrix``."""
    m = np.asarray(matrix, dtype=np.float64)
    xyz = np.asarray(xyz, dtype=np.float64)
    # Column by column, in place: a (N, 3) @ (3, 3) matmul takes 2-3x longer on tall arrays,
    # and the label transfer maps every point of a 54 M point scan.
    out = np.empty(xyz.shape)
    for row in range(3):
        column = out[:, row]
        np.multiply(xyz[:, 0], m[row, 0], out=column)
        column += xyz[:, 1] * m[row, 1]
        column += xyz[:, 2] * m[row, 2]
        column += m[row, 3]
    return out


def _translation(offset: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = offset
    return t


def voxel_decimate(xyz: np.ndarray, voxel: float, origin: np.ndarray | None = None) -> np.ndarray:
    """Indices of one real point per occupied voxel (the first in input order).

    Keeping real points (rather than voxel centroids) keeps the sensor noise honest and
    lets every kept point carry its attributes (classes) along.

    >>> voxel_decimate(np.array([[0.1, 0, 0], [0.2, 0, 0], [1.5, 0, 0]]), 1.0).tolist()
    [0, 2]
    """
    import pandas as pd  # (a geopandas dependency) its hash table finds first occurrences

    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) == 0:
        return np.zeros(0, np.int64)
    origin = xyz.min(axis=0) if origin is None else np.asarray(origin, dtype=np.float64)
    # voxel indices one axis at a time: no (N, 3) float temporaries on 50 M point scans
    cells = []
    for axis in range(3):
        scaled = xyz[:, axis] - origin[axis]
        scaled /= voxel
        np.floor(scaled, out=scaled)
        index = scaled.astype(np.int64)
        del scaled
        index -= index.min()
        cells.append(index)
    span = [int(c.max()) + 1 for c in cells]
    if float(span[0]) * span[1] * span[2] < 2.0 ** 62:
        key = cells[0]
        key *= span[1]
        key += cells[1]
        key *= span[2]
        key += cells[2]
        # hashing, not sorting: the first point of each voxel, in input order
        return np.flatnonzero(~pd.Series(key, copy=False).duplicated().to_numpy())
    # astronomically large extents: fall back to row-unique
    _, first = np.unique(np.column_stack(cells), axis=0, return_index=True)
    return np.sort(first)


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
