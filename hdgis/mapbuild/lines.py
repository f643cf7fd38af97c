"""Linear elements (lane lines, curbs) as polylines through a cluster's points.

The points are thinned to one per cell, joined by a minimum spanning tree of the
neighbours within a few cells, and the tree's longest path is the line: it follows a
curved line as well as a straight one, and ignores the strays beside it.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra, minimum_spanning_tree
from scipy.spatial import cKDTree

__all__ = ["polyline"]


def _cell_means(xyz: np.ndarray, cell: float) -> np.ndarray:
    keys = np.floor(xyz[:, :2] / cell).astype(np.int64)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, inverse.ravel(), xyz)
    return sums / counts[:, None]


def polyline(xyz: np.ndarray, cell: float = 0.25) -> np.ndarray:
    """Vertices (n, 3) of the longest path through the points' spanning tree; (0, 3) if none.

    >>> x = np.linspace(0, 10, 200)
    >>> line = polyline(np.column_stack([x, 0.05 * np.sin(x * 7), np.zeros_like(x)]))
    >>> bool(abs(line[0, 0] - line[-1, 0]) > 9.5), bool(np.abs(line[:, 1]).max() < 0.06)
    (True, True)
    """
    if len(xyz) < 2:
        return np.empty((0, 3))
    nodes = _cell_means(np.asarray(xyz, dtype=float), cell)
    if len(nodes) < 2:
        return np.empty((0, 3))
    pairs = cKDTree(nodes[:, :2]).sparse_distance_matrix(cKDTree(nodes[:, :2]), 3 * cell, output_type="coo_matrix")
    graph = minimum_spanning_tree(csr_matrix(pairs))
    n, comp = connected_components(graph, directed=False)
    biggest = np.bincount(comp).argmax()
    start = int(np.flatnonzero(comp == biggest)[0])
    d0 = dijkstra(graph, directed=False, indices=start)
    far = int(np.nanargmax(np.where(np.isfinite(d0), d0, -1)))
    d1, pred = dijkstra(graph, directed=False, indices=far, return_predecessors=True)
    end = int(np.nanargmax(np.where(np.isfinite(d1), d1, -1)))
    path = [end]
    while path[-1] != far:
        path.append(int(pred[path[-1]]))
    import shapely

    # the path steps between cells across the line's width: a running mean over 5 cells
    # (edges repeated, so the ends stay put along the line) takes the steps out
    pts = nodes[path[::-1]]
    if len(pts) < 2:  # the points fill one cell, or no two cells are neighbours
        return np.empty((0, 3))
    if len(pts) >= 5:
        padded = np.vstack([pts[:1].repeat(2, axis=0), pts, pts[-1:].repeat(2, axis=0)])
        pts = np.stack([np.convolve(padded[:, k], np.ones(5) / 5, mode="valid") for k in range(3)], axis=1)
    line = shapely.simplify(shapely.LineString(pts), cell / 4)
    return shapely.get_coordinates(line, include_z=True)
