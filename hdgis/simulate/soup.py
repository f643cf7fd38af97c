"""Triangle soups taken apart: connected pieces, outlines, oriented boxes."""

from __future__ import annotations

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


def connected_pieces(tri: np.ndarray, feature: np.ndarray) -> np.ndarray:
    """Connected pieces of a triangle soup (shared vertices), never across features."""
    if not len(tri):
        return np.zeros(0, np.int64)
    keys = np.column_stack([np.repeat(feature, 3), np.round(tri.reshape(-1, 3), 3)])
    _, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1, 3)
    n = int(inverse.max()) + 1
    rows = np.concatenate([inverse[:, 0], inverse[:, 1]])
    cols = np.concatenate([inverse[:, 1], inverse[:, 2]])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    return label[inverse[:, 0]]


def obb(points_xy: np.ndarray) -> tuple[np.ndarray, float, float, float]:
    """Centre, length, width and heading of the minimum rotated rectangle of 2D points."""
    hull = shapely.minimum_rotated_rectangle(shapely.multipoints(points_xy))
    if hull.geom_type != "Polygon":
        centre = points_xy.mean(axis=0)
        span = points_xy.max(axis=0) - points_xy.min(axis=0)
        return centre, float(max(span.max(), 0.05)), float(max(span.min(), 0.05)), 0.0
    c = np.asarray(hull.exterior.coords)[:4]
    e1, e2 = c[1] - c[0], c[2] - c[1]
    l1, l2 = np.linalg.norm(e1), np.linalg.norm(e2)
    major = e1 if l1 >= l2 else e2
    return c.mean(axis=0), float(max(l1, l2)), float(min(l1, l2)), float(np.arctan2(major[1], major[0]))


def boundary_edges(tri: np.ndarray, feature: np.ndarray | None = None) -> np.ndarray:
    """Edges (K, 2, 3) used by exactly one triangle of the soup (of its ``feature``, if given)."""
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    key = np.round(edges, 3).reshape(-1, 6)
    a, b = key[:, :3], key[:, 3:]
    a_first = (a[:, 0] < b[:, 0]) | ((a[:, 0] == b[:, 0]) & (a[:, 1] <= b[:, 1]))
    first = np.where(a_first[:, None],
                     np.column_stack([a, b]), np.column_stack([b, a]))
    if feature is not None:
        first = np.column_stack([np.tile(feature, 3), first])
    _, inverse, counts = np.unique(first, axis=0, return_inverse=True, return_counts=True)
    return edges[counts[inverse.reshape(-1)] == 1]


def outline_samples(tri: np.ndarray, feature: np.ndarray, step: float = 0.05
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points along the outline of each feature's triangles, every ``step`` m or less.

    Returns the points' plan positions (K, 2), the unit plan normals of the outline
    there (K, 2; the sign is arbitrary) and the length of outline each stands for (K,).
    A feature's outline is the edges of its triangles that no other of its triangles shares.
    """
    if not len(tri):
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    edges = boundary_edges(tri, feature)[..., :2]
    a, b = edges[:, 0], edges[:, 1]
    length = np.linalg.norm(b - a, axis=1)
    keep = length > 1e-6
    a, b, length = a[keep], b[keep], length[keep]
    pieces = np.maximum(np.ceil(length / step), 1).astype(np.int64)
    edge = np.repeat(np.arange(len(a)), pieces)
    first = np.cumsum(pieces) - pieces
    fraction = (np.arange(len(edge)) - first[edge] + 0.5) / pieces[edge]
    points = a[edge] + (b - a)[edge] * fraction[:, None]
    along = (b - a) / length[:, None]
    normal = np.column_stack([-along[:, 1], along[:, 0]])[edge]
    return points, normal, (length / pieces)[edge]
