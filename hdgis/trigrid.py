"""Triangles bucketed in square plan-view cells: which triangles may cover a point.

One grid serves the synthetic sampler's overlay and volume tests
(:class:`hdgis.synth.overlay.TriangleIndex`) and the label transfer's ground
(:class:`hdgis.transfer.index.MapIndex`); each applies its own exact test to the
candidate pairs.

>>> tri = np.array([[[0, 0], [2, 0], [0, 2]], [[3, 3], [4, 3], [3, 4]]], float)
>>> grid = TriangleGrid(tri.min(axis=1), tri.max(axis=1), 1.0)
>>> point, which = grid.pairs(np.array([0.5, 3.5, 9.0]), np.array([0.5, 3.5, 9.0]))
>>> point.tolist(), which.tolist()
([0, 1], [0, 1])
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: (triangle, cell) pairs enumerated per chunk while the grid is built.
_CHUNK = 1 << 22


class TriangleGrid:
    """Per occupied cell, the triangles whose plan bounding box covers it (CSR, by cell key).

    ``lo`` and ``hi`` are the (n, 2) corners of the triangles' plan bounding boxes in
    the grid's frame (its origin at or below every ``lo``); cell ``(ix, iy)`` spans
    ``[ix, ix + 1) * cell`` by ``[iy, iy + 1) * cell`` and has key ``ix * y_cells + iy``.
    ``keep(tri, cx, cy)``, if given, drops (triangle, cell) pairs that the box covers
    but the triangle does not (a cheaper query for more build time).
    """

    def __init__(self, lo: np.ndarray, hi: np.ndarray, cell: float,
                 keep: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None) -> None:
        self.cell = cell
        c0 = np.maximum(np.floor(lo / cell).astype(np.int64), 0)
        c1 = np.floor(hi / cell).astype(np.int64)
        self.x_cells, self.y_cells = int(c1[:, 0].max()) + 1, int(c1[:, 1].max()) + 1
        ny = c1[:, 1] - c0[:, 1] + 1
        per_tri = (c1[:, 0] - c0[:, 0] + 1) * ny
        bounds = np.concatenate([[0], np.cumsum(per_tri)])
        cuts = np.unique(np.concatenate([np.searchsorted(bounds, np.arange(0, bounds[-1], _CHUNK), "right") - 1,
                                         [len(lo)]]))
        all_keys, all_tris = [], []
        for t0, t1 in zip(cuts[:-1], cuts[1:]):
            counts = per_tri[t0:t1]
            tri = np.repeat(np.arange(t0, t1), counts)
            k = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
            cx = c0[tri, 0] + k // ny[tri]
            cy = c0[tri, 1] + k % ny[tri]
            if keep is not None:
                kept = keep(tri, cx, cy)
                tri, cx, cy = tri[kept], cx[kept], cy[kept]
            all_keys.append(cx * self.y_cells + cy)
            all_tris.append(tri)
        keys = np.concatenate(all_keys)
        order = np.argsort(keys, kind="stable")  # triangles ascending within a cell
        #: the occupied cells' keys (ascending), where each one's triangles start, how many
        self.keys, self.first, self.count = np.unique(keys[order], return_index=True, return_counts=True)
        self.members = np.concatenate(all_tris)[order]

    def cell_keys(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The points inside the grid (indices) and their cells' keys; NaN and far points are out."""
        with np.errstate(invalid="ignore"):  # NaN and huge coordinates fail the range tests below
            ix = np.floor(x / self.cell).astype(np.int64)
            iy = np.floor(y / self.cell).astype(np.int64)
        inside = np.flatnonzero((ix >= 0) & (ix < self.x_cells) & (iy >= 0) & (iy < self.y_cells))
        return inside, ix[inside] * self.y_cells + iy[inside]

    def slots(self, points: np.ndarray, key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Of ``points`` with cell keys ``key``: those in an occupied cell, and that cell's slot."""
        slot = np.clip(np.searchsorted(self.keys, key), 0, len(self.keys) - 1)
        found = self.keys[slot] == key
        return points[found], slot[found]

    def expand(self, points: np.ndarray, slot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(point, triangle) for every triangle of each point's cell ``slot``: points in the
        order given, triangles ascending within a point."""
        n = self.count[slot]
        point = np.repeat(points, n)
        within = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
        return point, self.members[np.repeat(self.first[slot], n) + within]

    def pairs(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Candidate (point, triangle) pairs of points (``x``, ``y``, grid frame), by ascending point."""
        return self.expand(*self.slots(*self.cell_keys(x, y)))
