"""Which road-mark points are paint: brighter than the road around them, by the road's own spread.

Labels transferred from a map put its marks onto the scan wherever the map has them, also
where the site's line is worn off or was removed; paint is what the scan's intensity shows
brighter than the bare road. The road's intensity is measured per cell (it falls with
range and varies with the surface), and what counts as brighter comes from the road
points themselves: their own intensity over their cell's median, at its 99th percentile.
"""

from __future__ import annotations

import numpy as np

__all__ = ["painted", "CELL", "ROAD_CLASSES"]

#: Cell (m) over which the bare road's median intensity is taken.
CELL = 2.0
#: Classes of bare road surface, the background paint is brighter than.
ROAD_CLASSES = ("driving", "parking", "shoulder", "biking", "otherLane", "restricted", "bidirectional")


def _cell_median(keys: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct cell keys (rows) and the median value of each."""
    import pandas as pd

    frame = pd.DataFrame({"a": keys[:, 0], "b": keys[:, 1], "v": values})
    med = frame.groupby(["a", "b"], sort=True)["v"].median()
    return np.array(med.index.tolist(), dtype=np.int64).reshape(-1, 2), med.to_numpy(dtype=float)


def painted(mark_xy: np.ndarray, mark_intensity: np.ndarray, road_xy: np.ndarray,
            road_intensity: np.ndarray, cell: float = CELL) -> np.ndarray:
    """Per mark point: True where it is brighter than the road of its cell by more than the
    road's points are (all True when the road gives no intensity to compare with).

    >>> rng = np.random.default_rng(0)
    >>> road = rng.uniform(0, 10, (4000, 2)); road_i = rng.normal(100, 5, 4000)
    >>> marks = rng.uniform(0, 10, (200, 2)); mark_i = np.where(np.arange(200) < 100, 400.0, 101.0)
    >>> p = painted(marks, mark_i, road, road_i)
    >>> bool(p[:100].all()), bool(p[100:].any())
    (True, False)
    """
    mark_i = np.asarray(mark_intensity, dtype=float)
    road_i = np.asarray(road_intensity, dtype=float)
    if not len(mark_i) or len(road_i) < 100 or np.ptp(road_i) <= 0:
        return np.ones(len(mark_i), bool)
    road_keys = np.floor(np.asarray(road_xy, dtype=float)[:, :2] / cell).astype(np.int64)
    cells, med = _cell_median(road_keys, road_i)
    fallback = float(np.median(road_i))

    def base(keys: np.ndarray) -> np.ndarray:
        # the cells are sorted rows: a structured view makes them searchable as one key
        view = np.ascontiguousarray(cells).view([("a", np.int64), ("b", np.int64)]).ravel()
        want = np.ascontiguousarray(keys).view([("a", np.int64), ("b", np.int64)]).ravel()
        at = np.clip(np.searchsorted(view, want), 0, len(view) - 1)
        found = view[at] == want
        return np.where(found & (med[at] > 0), med[at], fallback)

    own = road_i / np.maximum(base(road_keys), 1e-9)
    limit = float(np.quantile(own, 0.99))
    mark_keys = np.floor(np.asarray(mark_xy, dtype=float)[:, :2] / cell).astype(np.int64)
    return mark_i / np.maximum(base(mark_keys), 1e-9) > limit
