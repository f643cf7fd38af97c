"""Feature-by-feature comparison of two sets of XODR layers (ours vs GDAL's reference).

:func:`feature_hausdorff` gives, for two equally long geometry arrays, the symmetric
Hausdorff distance between the vertex sets of each pair of features, in 3-D and in
one vectorised pass: every vertex gets its feature index as a fourth coordinate,
scaled far beyond the map's extent, so that a single k-d tree query only ever finds
neighbours within the same feature. :func:`compare_layer` adds counts and attributes.
Used by the parity tests and by ``bench/xodr_parity.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from scipy.spatial import cKDTree

__all__ = ["LayerParity", "compare_layer", "feature_hausdorff"]


@dataclass
class LayerParity:
    layer: str
    n_ours: int
    n_ref: int
    attributes_equal: bool
    distances: np.ndarray  # per feature (inf where one side is empty and the other is not)
    tol: float = 0.05

    @property
    def max_hausdorff(self) -> float:
        return float(self.distances.max()) if len(self.distances) else 0.0

    @property
    def over(self) -> np.ndarray:
        return np.nonzero(self.distances > self.tol)[0]

    def row(self) -> str:
        worst = int(np.argmax(self.distances)) if len(self.distances) else -1
        return (f"{self.layer:13s} {self.n_ours:6d} {self.n_ref:6d} "
                f"{'yes' if self.attributes_equal else 'NO':>5s} {self.max_hausdorff:10.4f} "
                f"{worst:6d} {len(self.over):5d}")


def _vertices(geoms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    coords, index = shapely.get_coordinates(geoms, include_z=True, return_index=True)
    finite = np.isfinite(coords).all(axis=1)
    return coords[finite], index[finite]


def feature_hausdorff(ours: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Symmetric 3-D Hausdorff distance of the vertex sets of ``ours[i]`` and ``ref[i]``."""
    n = len(ours)
    if n != len(ref):
        raise ValueError("feature_hausdorff needs two arrays of the same length")
    a, ia = _vertices(np.asarray(ours, dtype=object))
    b, ib = _vertices(np.asarray(ref, dtype=object))
    out = np.zeros(n)
    if not len(a) and not len(b):
        return out
    lo = np.min([a.min(0) if len(a) else b.min(0), b.min(0) if len(b) else a.min(0)], axis=0)
    hi = np.max([a.max(0) if len(a) else b.max(0), b.max(0) if len(b) else a.max(0)], axis=0)
    big = 10.0 * float(np.max(hi - lo)) + 1e3
    centre = 0.5 * (lo + hi)
    a4 = np.column_stack([a - centre, ia * big])
    b4 = np.column_stack([b - centre, ib * big])
    count_a = np.bincount(ia, minlength=n)
    count_b = np.bincount(ib, minlength=n)
    for src, dst, idx in ((a4, b4, ia), (b4, a4, ib)):
        if len(src) and len(dst):
            d, _ = cKDTree(dst).query(src)
            np.maximum.at(out, idx, d)
    one_sided = (count_a == 0) != (count_b == 0)
    out[one_sided] = np.inf
    return out


def compare_layer(ours, ref, layer: str, tol: float = 0.05) -> LayerParity:
    """Counts, attribute equality and per-feature Hausdorff distances of one layer."""
    n1, n2 = len(ours), len(ref)
    fields = [c for c in ref.columns if c != "geometry"]
    attrs = n1 == n2 and all(
        (ours[c].astype(str).values == ref[c].astype(str).values).all() for c in fields)
    m = min(n1, n2)
    dist = feature_hausdorff(ours.geometry.values[:m], ref.geometry.values[:m]) if m else np.zeros(0)
    return LayerParity(layer, n1, n2, bool(attrs), dist, tol)
