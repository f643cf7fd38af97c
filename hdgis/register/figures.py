"""Registration figures: the result, fitness / RMSE, per-class tables, transform files."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyproj
from scipy.spatial import cKDTree

from hdgis._atomic import atomic_output
from hdgis._matrix import apply_transform
from hdgis._matrix import read_transform  # noqa: F401  (the one transform reader, re-exported)


@dataclass
class RegistrationResult:
    """Outcome of :func:`register`.

    ``transform`` maps source (synthetic/map) coordinates onto the target (scan).
    ``fitness`` is Open3D's (inliers / all source points of the final stage);
    ``overlap_fitness`` the same over the ``overlap_points`` source points inside the
    scan's footprint (1 m voxels holding scan points), which ``min_fitness`` checks.
    ``source_index`` are the rows of the source cloud used in the final stage and
    ``source_distances`` their point-to-point distances to the target after alignment
    (what :func:`per_class_rmse` aggregates).
    """

    transform: np.ndarray
    fitness: float
    inlier_rmse: float
    plane_rmse: float
    converged: bool
    iterations: int
    max_distance: float
    method: str
    stages: list[dict] = field(default_factory=list)
    overlap_fitness: float = float("nan")
    overlap_points: int = 0
    source_points: int = 0
    target_points: int = 0
    source_index: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64), repr=False)
    source_distances: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float32), repr=False)
    crs: pyproj.CRS | None = None

    @property
    def composed(self) -> str:
        """The transform in PDAL's ``filters.transformation`` form (row-major, 16 numbers)."""
        return composed(self.transform)

    @property
    def translation(self) -> np.ndarray:
        return self.transform[:3, 3].copy()

    @property
    def rotation_deg(self) -> float:
        """Angle of the rotation part, in degrees."""
        return rotation_angle_deg(self.transform)

    def as_dict(self) -> dict:
        return {
            "transform": self.transform.tolist(),
            "composed": self.composed,
            "direction": "source (synthetic/map) -> target (scan)",
            "method": self.method,
            "fitness": self.fitness,
            "overlap_fitness": self.overlap_fitness,
            "overlap_points": self.overlap_points,
            "inlier_rmse": self.inlier_rmse,
            "plane_rmse": self.plane_rmse,
            "max_distance": self.max_distance,
            "converged": self.converged,
            "iterations": self.iterations,
            "source_points": self.source_points,
            "target_points": self.target_points,
            "translation_m": self.translation.tolist(),
            "rotation_deg": self.rotation_deg,
            "stages": self.stages,
            "crs": None if self.crs is None else self.crs.to_wkt(),
        }

    def summary(self) -> str:
        t = self.translation
        return (f"fitness {self.fitness:.4f} (in the scan's footprint {self.overlap_fitness:.4f})  inlier RMSE {self.inlier_rmse:.4f} m  "
                f"point-to-plane RMSE {self.plane_rmse:.4f} m  (max distance {self.max_distance:g} m, "
                f"{self.iterations} iterations, converged: {'yes' if self.converged else 'no'})\n"
                f"translation {t[0]:+.4f} {t[1]:+.4f} {t[2]:+.4f} m, rotation {self.rotation_deg:.4f} deg")


def composed(matrix: np.ndarray) -> str:
    """Row-major 16 numbers, as PDAL's ``filters.transformation`` ``matrix`` option takes.

    >>> composed(np.eye(4))
    '1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1'
    """
    return " ".join(f"{v:.17g}" for v in np.asarray(matrix, dtype=np.float64).reshape(-1))


def rotation_angle_deg(matrix: np.ndarray) -> float:
    """Rotation angle of a rigid 4x4 (or 3x3) transform in degrees."""
    r = np.asarray(matrix)[:3, :3]
    cos = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    # arccos is ill-conditioned near 0: use the skew part for small angles
    skew = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2.0
    return float(np.degrees(math.atan2(np.linalg.norm(skew), cos)))


def alignment_figures(source: np.ndarray, target: np.ndarray, transform: np.ndarray,
                      max_distance: float, tree: cKDTree | None = None
                      ) -> tuple[float, float, np.ndarray]:
    """Open3D's ``fitness`` and ``inlier_rmse`` of ``source`` moved by ``transform`` onto
    ``target``: each source point's nearest target point is an inlier when it lies within
    ``max_distance``; fitness = inliers / source points, inlier RMSE = RMS of the inliers'
    distances. Also returns the per-point distances (inf for outliers).

    >>> f, rmse, _ = alignment_figures(np.array([[0., 0, 0], [1, 0, 0], [9, 9, 9]]),
    ...                                np.array([[0., 0, 0.03], [1, 0.04, 0]]), np.eye(4), 0.1)
    >>> round(f, 4), round(rmse, 4)
    (0.6667, 0.0354)
    """
    moved = apply_transform(source, transform)
    tree = tree or cKDTree(target)
    dist, _ = tree.query(moved, k=1, distance_upper_bound=max_distance, workers=-1)
    inlier = np.isfinite(dist)
    fitness = float(inlier.mean()) if len(dist) else 0.0
    rmse = float(np.sqrt(np.mean(dist[inlier] ** 2))) if inlier.any() else float("nan")
    return fitness, rmse, dist


def per_class_rmse(result: RegistrationResult, source_classes: np.ndarray,
                   names: dict[int, str] | None = None) -> list[dict]:
    """Per-class inlier RMSE of the aligned source (the thesis' Table 5.4).

    ``source_classes`` holds one class id per point of the source cloud given to
    :func:`register`. Rows: class, name, points, inliers, fitness, rmse (NaN where a class
    has no inlier).
    """
    classes = np.asarray(source_classes)[result.source_index]
    dist = result.source_distances.astype(np.float64)
    rows = []
    for cls in np.unique(classes):
        sel = classes == cls
        d = dist[sel]
        inl = np.isfinite(d)
        rows.append({
            "class": int(cls),
            "name": (names or {}).get(int(cls), str(int(cls))),
            "points": int(sel.sum()),
            "inliers": int(inl.sum()),
            "fitness": float(inl.mean()),
            "rmse": float(np.sqrt(np.mean(d[inl] ** 2))) if inl.any() else float("nan"),
        })
    return rows


def format_class_table(rows: list[dict]) -> str:
    """Table 5.4 as text."""
    lines = [f"{'class':>6}  {'name':<14} {'points':>9} {'fitness':>8} {'RMSE m':>8}"]
    for r in rows:
        lines.append(f"{r['class']:>6}  {r['name']:<14} {r['points']:>9} {r['fitness']:>8.4f} "
                     f"{r['rmse']:>8.4f}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------- transform files

def transform_json(result: RegistrationResult | np.ndarray, extra: dict | None = None) -> str:
    """A transform (and the registration figures) as the JSON :func:`write_transform` writes."""
    doc = result.as_dict() if isinstance(result, RegistrationResult) else {
        "transform": np.asarray(result, dtype=float).tolist(), "composed": composed(result)}
    if extra:
        doc.update(extra)
    return json.dumps(doc, indent=1, default=_json_default) + "\n"


def write_transform(path: str | Path, result: RegistrationResult | np.ndarray,
                    overwrite: bool = False, extra: dict | None = None) -> Path:
    """Write a transform (and the registration figures) as JSON, atomically."""
    path = Path(path)
    with atomic_output(path, overwrite) as tmp:
        tmp.write_text(transform_json(result, extra), "utf-8")
    return path


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
