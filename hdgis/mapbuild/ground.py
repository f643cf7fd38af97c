"""Ground height under any position, from the cloud's own surface points."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["GroundModel", "SURFACE_CLASSES"]

#: Classes whose points lie on the ground surface (roads, walkways, marks, verges).
SURFACE_CLASSES = ("driving", "parking", "sidewalk", "shoulder", "biking", "median", "crosswalk",
                   "roadmark", "border", "curb", "otherLane", "restricted", "bidirectional")


class GroundModel:
    """Median height of the ``k`` nearest surface points (horizontally) of a position.

    >>> xyz = np.array([[0, 0, 1.0], [1, 0, 1.2], [0, 1, 1.1], [9, 9, 5.0]])
    >>> float(GroundModel(xyz, k=3).height(np.array([[0.2, 0.2]]))[0])
    1.1
    """

    def __init__(self, surface_xyz: np.ndarray, k: int = 16) -> None:
        self.z = np.asarray(surface_xyz[:, 2], dtype=float)
        self.tree = cKDTree(surface_xyz[:, :2]) if len(surface_xyz) else None
        self.k = max(1, min(k, len(surface_xyz)))

    def height(self, xy: np.ndarray) -> np.ndarray:
        if self.tree is None or not len(xy):
            return np.full(len(xy), np.nan)
        _, idx = self.tree.query(np.asarray(xy, dtype=float)[:, :2], k=self.k)
        return np.median(self.z[np.asarray(idx).reshape(len(xy), -1)], axis=1)

    def density(self, xy: np.ndarray, radius: float = 1.0) -> np.ndarray:
        """Surface points per m² within ``radius`` of each position (the scan's local density)."""
        if self.tree is None or not len(xy):
            return np.zeros(len(xy))
        n = self.tree.query_ball_point(np.asarray(xy, dtype=float)[:, :2], radius, return_length=True)
        return np.asarray(n, dtype=float) / (np.pi * radius ** 2)
