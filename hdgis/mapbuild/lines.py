"""Linear elements (lane lines, curbs) as polylines through a cluster's points.

The points are thinned to one per cell and joined by a minimum spanning forest of the
neighbours within a few cells. Each tree is cut into paths: its longest path first, then
the longest path of each remaining branch, as long as a branch is longer than a line is
wide (shorter side branches are the steps across the line's width, or strays). So one
cluster of connected marks (a dashed line running into a solid one, a stop line meeting
edge lines, a kerb rounding a corner) gives every line in it, not its longest only.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix, diags
from scipy.sparse.csgraph import connected_components, dijkstra, minimum_spanning_tree
from scipy.spatial import cKDTree

__all__ = ["polyline", "polylines"]


def _cell_means(xyz: np.ndarray, cell: float) -> np.ndarray:
    keys = np.floor(xyz[:, :2] / cell).astype(np.int64)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, inverse.ravel(), xyz)
    return sums / counts[:, None]


def _farthest(graph, alive: np.ndarray, comp: np.ndarray, starts: np.ndarray):
    """Per component, the node farthest along the forest from its start; distances, predecessors."""
    dist, pred, _ = dijkstra(graph, directed=False, indices=starts, min_only=True, return_predecessors=True)
    d = np.where(alive & np.isfinite(dist), dist, -1.0)
    order = np.lexsort((d, comp))
    last = np.flatnonzero(np.append(comp[order][1:] != comp[order][:-1], True))
    return order[last], d, pred


def _trace(pred: np.ndarray, end: int) -> list[int]:
    path = [end]
    while pred[path[-1]] >= 0:
        path.append(int(pred[path[-1]]))
    return path[::-1]


def _tree_paths(forest: csr_matrix, first: float, branch: float) -> list[list[int]]:
    """Node paths covering the forest: each tree's longest (at least ``first`` long), then
    the longest of what is left, branch by branch (at least ``branch`` long), each joined
    to the node of an earlier path that it hangs from."""
    sym = (forest + forest.T).tocsr()
    n = sym.shape[0]
    alive = np.ones(n, bool)
    paths: list[list[int]] = []
    minimum = first
    while alive.any():
        live = diags(alive.astype(float)) @ sym @ diags(alive.astype(float))
        _, comp = connected_components(live, directed=False)
        comp = np.where(alive, comp, -1)
        roots = np.unique(comp[alive], return_index=True)[1]
        starts = np.flatnonzero(alive)[roots]
        far, _, _ = _farthest(live, alive, comp, starts)
        ends, d, pred = _farthest(live, alive, comp, far)
        taken = False
        for end in ends[comp[ends] >= 0]:
            if d[end] < minimum:
                continue
            path = _trace(pred, int(end))
            for tip in (0, -1):  # hang the branch on the earlier path it grew from
                hang = [j for j in sym.indices[sym.indptr[path[tip]]:sym.indptr[path[tip] + 1]] if not alive[j]]
                if hang:
                    path = [int(hang[0])] + path if tip == 0 else path + [int(hang[0])]
            paths.append(path)
            alive[[p for p in path if alive[p]]] = False
            taken = True
        if not taken:
            break
        minimum = branch
    return paths


def _smooth(pts: np.ndarray, cell: float) -> np.ndarray:
    import shapely

    # the path steps between cells across the line's width: a running mean over 5 cells
    # takes the steps out; the ends padded by point reflection, so that they stay put
    if len(pts) >= 5:
        padded = np.vstack([2 * pts[0] - pts[2:0:-1], pts, 2 * pts[-1] - pts[-2:-4:-1]])
        pts = np.stack([np.convolve(padded[:, k], np.ones(5) / 5, mode="valid") for k in range(3)], axis=1)
    line = shapely.simplify(shapely.LineString(pts), cell / 4)
    return shapely.get_coordinates(line, include_z=True)


def polylines(xyz: np.ndarray, cell: float = 0.25, branch: float | None = None) -> list[np.ndarray]:
    """Vertices (n, 3) of each line through the points: every tree of their spanning forest,
    cut into its longest path and the branches longer than ``branch`` m (4 cells unless given).

    >>> x = np.linspace(0, 10, 200)
    >>> main = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    >>> side = np.column_stack([np.full(80, 5.0), np.linspace(0.1, 4, 80), np.zeros(80)])
    >>> dash = main[:40] + [0, 6, 0]
    >>> [round(float(np.linalg.norm(l[-1, :2] - l[0, :2])), 1) for l in polylines(np.vstack([main, side, dash]))]
    [9.9, 1.8, 3.9]
    """
    xyz = np.asarray(xyz, dtype=float)
    if len(xyz) < 2:
        return []
    nodes = _cell_means(xyz, cell)
    if len(nodes) < 2:
        return []
    tree = cKDTree(nodes[:, :2])
    pairs = tree.sparse_distance_matrix(tree, 3 * cell, output_type="coo_matrix")
    forest = minimum_spanning_tree(csr_matrix(pairs))
    paths = _tree_paths(forest, cell / 2, 4 * cell if branch is None else branch)
    return [_smooth(nodes[p], cell) for p in paths if len(p) >= 2]


def polyline(xyz: np.ndarray, cell: float = 0.25) -> np.ndarray:
    """Vertices (n, 3) of the longest path through the points' spanning tree; (0, 3) if none.

    >>> x = np.linspace(0, 10, 200)
    >>> line = polyline(np.column_stack([x, 0.05 * np.sin(x * 7), np.zeros_like(x)]))
    >>> bool(abs(line[0, 0] - line[-1, 0]) > 9.5), bool(np.abs(line[:, 1]).max() < 0.06)
    (True, True)
    """
    lines = polylines(xyz, cell, branch=np.inf)
    if not lines:
        return np.empty((0, 3))
    return max(lines, key=lambda l: float(np.linalg.norm(np.diff(l[:, :2], axis=0), axis=1).sum()))
