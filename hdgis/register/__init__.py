"""Rigid registration of the synthetic (map) cloud onto a scan.

Backend: **small_gicp** (koide3/small_gicp). It is installed with hdgis, multithreaded,
has point-to-point ICP, point-to-plane ICP and GICP behind one call, and on the thesis'
inputs it is several times faster than Open3D's ICP (``bench/annotate_bench.py`` prints the
ratio when Open3D is importable). Open3D is only used by that benchmark, as a comparison.

What this module adds around the backend, and why:

- **Centring.** Both clouds are shifted by one common origin before anything else: UTM
  coordinates (10^5-10^6 m) lose millimetres in the float32 arithmetic of voxel grids and
  KD-trees, and small_gicp's voxel keys are 21-bit (a 0.1 m grid must stay within
  +-100 km of the origin).
- **A coarse-to-fine schedule** (:data:`DEFAULT_SCHEDULE`): a map placed metres off the
  scan is first pulled in with coarse voxels and a wide correspondence gate, then refined
  with finer voxels and tighter gates. The shrinking gate acts as a trimmed estimator:
  clutter the map lacks (cars, people) and map parts the scan lacks (occluded back faces)
  fall out of the correspondence set.
- **Reliable classes only.** When the source carries ``class_id``, trees and vegetation are
  left out of the registration (:attr:`RegistrationConfig.exclude_classes`): the map models
  them as boxes or cylinders, the scan sees bigger, hollow crowns. Ground and façades carry
  the alignment.
- **Normal-space sampling** of the source in the coarse stages: the ground no longer
  outweighs the few façade, pole and sign points, and the coarse stages converge in a
  few iterations instead of sliding along the street.
- **Road marks** (when the scan has ``intensity``): geometry cannot see marks, yet on a
  straight street their dashes fix the along-street position that objects (each off
  the map by its own error) fix poorly. After ICP, the scan's bright ground points are
  fitted to the map's mark points in 2D (x, y, heading); the fit is kept only when it
  concentrates the bright points on the marks. On a simulated survey of a real map
  (hdgis.simulate, objects off the map by up to 0.2 m and turned by ~0.3 deg) this
  halved the horizontal error (0.20 -> 0.09 m RMS); ICP alone, started at the true
  transform, converges to the same 0.2 m-off optimum, so the limit there is the map's
  agreement with reality, not convergence.
- **Figures as Open3D defines them**, recomputed with a float64 KD-tree after the last
  stage: ``fitness`` = inlier correspondences / source points, ``inlier_rmse`` = RMS of the
  inliers' point-to-point distances, both at the final maximum correspondence distance.
  Open3D's ``inlier_rmse`` mixes sensor noise with the sampling spacing of the two clouds
  (a nearest *point* is rarely the foot of the perpendicular), so we also report
  ``plane_rmse``: the point-to-plane residual of scan points against the synthetic
  surface (normals from a KD-tree of radius ``normal_radius`` / ``max_nn``, Table 4.1),
  on planar map classes only, trimmed at 3 robust (MAD) sigmas so that clutter standing
  on mapped ground does not count as noise. On a correctly registered scan it equals the
  sensor noise.

A registration that did not converge, whose fitness is below ``min_fitness``, or whose
clouds do not overlap raises :class:`hdgis.errors.RegistrationError` with the figures.

>>> import numpy as np
>>> g = np.stack(np.meshgrid(np.arange(0, 20, 0.2), np.arange(0, 20, 0.2)), -1).reshape(-1, 2)
>>> floor = np.column_stack([g, np.zeros(len(g))])
>>> wall_x = np.column_stack([np.zeros(len(g)), g])           # plane x = 0
>>> wall_y = np.column_stack([g[:, 0], np.zeros(len(g)), g[:, 1]])  # plane y = 0
>>> scene = np.vstack([floor, wall_x, wall_y])
>>> shifted = scene + [0.3, -0.2, 0.1]
>>> import pyproj; from hdgis.lasio import PointCloud
>>> utm = pyproj.CRS.from_epsg(25832)
>>> result = register(PointCloud(shifted, crs=utm), PointCloud(scene, crs=utm),
...                   RegistrationConfig(schedule=(Stage(0.5, 1.0), Stage(0.2, 0.3))))
>>> np.round(result.transform[:3, 3], 1).tolist()
[-0.3, 0.2, -0.1]
"""

from __future__ import annotations

import json
import math
import os
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyproj
from scipy.spatial import cKDTree

from hdgis._atomic import atomic_output
from hdgis.errors import HdgisWarning, InputError, RegistrationError
from hdgis.lasio import PointCloud

__all__ = [
    "Stage", "DEFAULT_SCHEDULE", "RegistrationConfig", "RegistrationResult", "register",
    "per_class_rmse", "format_class_table", "alignment_figures", "rotation_angle_deg", "voxel_decimate", "apply_transform", "harmonise_crs",
    "write_transform", "read_transform", "composed",
]

METHODS = {"point_to_plane": "PLANE_ICP", "point_to_point": "ICP", "gicp": "GICP"}


@dataclass(frozen=True)
class Stage:
    """One step of the coarse-to-fine schedule.

    Parameters
    ----------
    voxel : float
        Decimation voxel (m) of both clouds in this stage.
    max_distance : float
        Maximum correspondence distance (m).
    max_iterations : int
        Iteration cap of this stage.
    """

    voxel: float
    max_distance: float
    max_iterations: int = 30


#: Pulls in misregistrations of a few metres / degrees, ends at 0.1 m voxels.
#: The last (fine) stage's 0.1 m gate is 5 sigma of a 2 cm sensor: it trims clutter the
#: map lacks (cars, people), which would otherwise bias the along-street direction.
DEFAULT_SCHEDULE: tuple[Stage, ...] = (
    Stage(1.0, 3.0, 30),
    Stage(0.5, 1.0, 30),
    Stage(0.2, 0.3, 30),
    Stage(0.1, 0.2, 30),
    Stage(0.1, 0.1, 60),
)


@dataclass(frozen=True)
class RegistrationConfig:
    """Settings of :func:`register` (defaults after the thesis' Table 4.1, plus a schedule).

    Parameters
    ----------
    method : {"point_to_plane", "point_to_point", "gicp"}
        ICP variant ("transformation type" of Table 4.1).
    schedule : tuple of Stage
        Coarse-to-fine stages; the last one is the "fine" stage whose gate defines
        fitness and inlier RMSE.
    max_distance, max_iterations : float, int, optional
        Override the last stage's gate and iteration cap (the CLI's ``--max-distance``).
    init : 4x4 array-like, optional
        Initial guess of the source-to-target transform (identity by default, as in the thesis).
    normal_radius, normal_max_nn : float, int
        KD-tree neighbourhood for normals (Table 4.1: 0.2 m, 30). small_gicp estimates the
        target normals from the ``normal_max_nn`` nearest voxels of each stage; the radius
        bounds the neighbourhood of the synthetic normals behind ``plane_rmse``.
    min_fitness : float
        Below this final fitness the registration is refused. The map holds surfaces no
        mobile scanner sees (roofs, back faces, far sides of blocks), so a correct
        registration has a fitness well below 1 (0.34 on :func:`hdgis.annotate.scene.street_scene`).
    exclude_classes : tuple of int
        Source ``class_id`` values kept out of the registration (unknown, vegetation, tree).
    rotation_epsilon_deg, translation_epsilon : float
        Convergence thresholds of each ICP stage (the aim is 0.01 deg / 2 cm).
    planar_classes : tuple of int
        Map classes whose surfaces are planar enough for ``plane_rmse`` (roadmark,
        parking, lanes, building, barrier).
    normal_space_bins : int
        Azimuth bins of the normal-space sampling of the source in the coarse stages (0 =
        off): keeps the ground from outweighing the vertical structures that fix the
        along-street position, so the coarse stages converge in fewer iterations; the
        final stage uses every point (its precision).
    object_cap : int
        Equal say per map object (0 = off): when the source carries ``layer_id`` and
        ``feature_id``, each RoadObject / RoadSignal feature keeps at most this many points
        per stage (a random subset). Every object is off the real world by its own error;
        unbalanced, one long wall or barrier outweighs dozens of poles and signs and its
        error becomes the registration's, while balanced objects' errors average out.
        Ground (lanes, marks) is left whole: it carries height, roll and pitch.
    mark_refinement, mark_classes, mark_min_overlap, mark_max_shift
        After ICP, refine x, y and heading on the road marks when the target has an
        ``intensity`` dimension (see :func:`_refine_on_marks`): kept only if at least
        ``mark_min_overlap`` of the bright ground points then lie on marks and the shift
        is below ``mark_max_shift`` m.
    mark_min_gain : float
        The refined fit must raise the share of bright points on marks by at least this
        (0: it must not lower it). After ICP the scan is already on the marks'
        plateau (0.78 of the bright points on marks on a survey 9.6 cm off): requiring a
        further gain of 0.01 rejected a fit that took the error to 6.4 cm.
    num_threads : int
        Backend threads; 0 = all cores.
    """

    method: str = "point_to_plane"
    schedule: tuple[Stage, ...] = DEFAULT_SCHEDULE
    max_distance: float | None = None
    max_iterations: int | None = None
    init: tuple[tuple[float, ...], ...] | None = None
    normal_radius: float = 0.2
    normal_max_nn: int = 30
    min_fitness: float = 0.15
    exclude_classes: tuple[int, ...] = (-1, 3, 4)
    rotation_epsilon_deg: float = 1e-4
    translation_epsilon: float = 1e-4
    planar_classes: tuple[int, ...] = (0, 1, 6, 8, 11, 12, 13, 14, 15, 16, 18, 19, 20, 21, 22)
    normal_space_bins: int = 8
    object_cap: int = 0
    mark_refinement: bool = True
    mark_classes: tuple[int, ...] = (0,)
    mark_min_overlap: float = 0.5
    mark_max_shift: float = 1.0
    mark_min_gain: float = 0.0
    num_threads: int = 0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise InputError(f"registration method {self.method!r}: expected one of {', '.join(METHODS)}")
        if not self.schedule:
            raise InputError("registration schedule is empty")
        for stage in self.schedule:
            if stage.voxel <= 0 or stage.max_distance <= 0 or stage.max_iterations < 1:
                raise InputError(f"registration stage {stage}: voxel, max_distance and "
                                 "max_iterations must be positive")
        if self.max_distance is not None and self.max_distance <= 0:
            raise InputError(f"max correspondence distance {self.max_distance}: must be > 0")
        if self.init is not None:
            init = np.asarray(self.init, dtype=np.float64)
            if init.shape != (4, 4) or not np.all(np.isfinite(init)):
                raise InputError("initial transform must be a finite 4x4 matrix")
            object.__setattr__(self, "init", tuple(map(tuple, init.tolist())))
        object.__setattr__(self, "schedule", tuple(self.schedule))
        object.__setattr__(self, "exclude_classes", tuple(int(c) for c in self.exclude_classes))

    @property
    def stages(self) -> tuple[Stage, ...]:
        """The schedule with the overrides applied to its last stage."""
        last = self.schedule[-1]
        last = Stage(last.voxel, self.max_distance or last.max_distance,
                     self.max_iterations or last.max_iterations)
        return (*self.schedule[:-1], last)

    @property
    def final_max_distance(self) -> float:
        return self.stages[-1].max_distance


@dataclass
class RegistrationResult:
    """Outcome of :func:`register`.

    ``transform`` maps source (synthetic/map) coordinates onto the target (scan).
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
        return (f"fitness {self.fitness:.4f}  inlier RMSE {self.inlier_rmse:.4f} m  "
                f"point-to-plane RMSE {self.plane_rmse:.4f} m  (max distance {self.max_distance:g} m, "
                f"{self.iterations} iterations, converged: {'yes' if self.converged else 'no'})\n"
                f"translation {t[0]:+.4f} {t[1]:+.4f} {t[2]:+.4f} m, rotation {self.rotation_deg:.4f} deg")


# ---------------------------------------------------------------------------- helpers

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


def apply_transform(xyz: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``xyz`` (N, 3) float64 mapped by the 4x4 ``matrix``."""
    m = np.asarray(matrix, dtype=np.float64)
    return np.asarray(xyz, dtype=np.float64) @ m[:3, :3].T + m[:3, 3]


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
    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) == 0:
        return np.zeros(0, np.int64)
    origin = xyz.min(axis=0) if origin is None else np.asarray(origin, dtype=np.float64)
    cells = np.floor((xyz - origin) / voxel).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    if np.prod(span.astype(np.float64)) < 2.0 ** 62:
        key = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]
        _, first = np.unique(key, return_index=True)
    else:  # astronomically large extents: fall back to row-unique
        _, first = np.unique(cells, axis=0, return_index=True)
    return np.sort(first)


def harmonise_crs(source: PointCloud, target: PointCloud,
                  assume_crs: str | pyproj.CRS | None = None,
                  names: tuple[str, str] = ("source", "target")) -> tuple[PointCloud, PointCloud]:
    """Bring both clouds into the target's CRS.

    A cloud without a CRS takes ``assume_crs``; a CRS mismatch is reprojected (with a
    warning); one cloud with a CRS and one without, and no ``assume_crs``, is refused.
    """
    assumed = None if assume_crs is None else _parse_crs(assume_crs)
    s_crs = source.crs or assumed
    t_crs = target.crs or assumed
    if (s_crs is None) != (t_crs is None):
        missing = names[0] if s_crs is None else names[1]
        raise InputError(f"{missing} has no CRS and the other cloud has one; "
                         "pass --assume-crs (assume_crs=) to say which CRS it is in")
    if s_crs is None:
        warnings.warn(f"neither {names[0]} nor {names[1]} has a CRS: assuming one coordinate frame",
                      HdgisWarning, stacklevel=2)
        return source, target
    source = PointCloud(source.xyz, source.dims, s_crs)
    target = PointCloud(target.xyz, target.dims, t_crs)
    if not s_crs.equals(t_crs, ignore_axis_order=True):
        warnings.warn(f"{names[0]} is in {s_crs.name}, {names[1]} in {t_crs.name}: "
                      f"reprojecting {names[0]} to {t_crs.name}", HdgisWarning, stacklevel=2)
        transformer = pyproj.Transformer.from_crs(s_crs, t_crs, always_xy=True)
        x, y, z = transformer.transform(source.xyz[:, 0], source.xyz[:, 1], source.xyz[:, 2])
        source = PointCloud(np.column_stack([x, y, z]), source.dims, t_crs)
        if not np.all(np.isfinite(source.xyz)):
            raise InputError(f"{names[0]}: reprojection to {t_crs.name} gave non-finite coordinates")
    return source, target


def _parse_crs(value: str | pyproj.CRS) -> pyproj.CRS:
    try:
        return pyproj.CRS.from_user_input(value)
    except pyproj.exceptions.CRSError as error:
        raise InputError(f"CRS {value!r} is not understood: {error}") from None


def _bbox_text(xyz: np.ndarray) -> str:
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


# ---------------------------------------------------------------------------- register

def register(source: PointCloud, target: PointCloud,
             config: RegistrationConfig | None = None,
             assume_crs: str | pyproj.CRS | None = None,
             progress=None) -> RegistrationResult:
    """Find the rigid transform mapping ``source`` (synthetic/map cloud) onto ``target`` (scan).

    Parameters
    ----------
    source, target : PointCloud
        The source may carry ``class_id`` (classes in ``config.exclude_classes`` are kept out).
    config : RegistrationConfig
    assume_crs : CRS-like, optional
        The CRS of a cloud that has none (see :func:`harmonise_crs`).
    progress : callable, optional
        Called with each stage's log entry (the CLI's progress bar).

    Raises
    ------
    RegistrationError
        No overlap, no convergence, or fitness below ``config.min_fitness``.
    """
    import small_gicp

    config = config or RegistrationConfig()
    if len(source) < 3 or len(target) < 3:
        raise RegistrationError(f"registration needs points in both clouds "
                                f"(source {len(source)}, target {len(target)})")
    source, target = harmonise_crs(source, target, assume_crs)
    threads = config.num_threads or os.cpu_count() or 1
    init = np.eye(4) if config.init is None else np.asarray(config.init, dtype=np.float64)

    use = np.arange(len(source))
    if "class_id" in source.dims and config.exclude_classes:
        keep = ~np.isin(source.dims["class_id"], config.exclude_classes)
        if keep.sum() >= 3:
            use = np.flatnonzero(keep)

    # One origin for both clouds, on whole metres: float32 internals keep millimetres.
    origin = np.round((target.xyz.min(axis=0) + target.xyz.max(axis=0)) / 2.0)
    to_centre, from_centre = _translation(-origin), _translation(origin)
    src = source.xyz[use] - origin
    tgt = target.xyz - origin
    transform_c = to_centre @ init @ from_centre  # centred frame

    moved = apply_transform(src, transform_c)
    lo = np.maximum(moved.min(axis=0), tgt.min(axis=0))
    hi = np.minimum(moved.max(axis=0), tgt.max(axis=0))
    gate0 = config.stages[0].max_distance
    if np.any(lo[:2] > hi[:2] + gate0):
        raise RegistrationError(
            "the clouds do not overlap: source (after the initial transform) covers "
            f"{_bbox_text(moved + origin)}, target covers {_bbox_text(tgt + origin)}")

    object_key = None
    if config.object_cap > 0 and {"layer_id", "feature_id"} <= set(source.dims):
        layer = np.asarray(source.dims["layer_id"], dtype=np.int64)[use]
        feature = np.asarray(source.dims["feature_id"], dtype=np.int64)[use]
        # RoadObject (3) and RoadSignal (5) features; everything else is one "ground" key (-1)
        object_key = np.where(np.isin(layer, _OBJECT_LAYERS) & (feature >= 0),
                              layer * (1 << 32) + feature, -1)

    log: list[dict] = []
    total_iterations = 0
    converged = False
    for number, stage in enumerate(config.stages, 1):
        started = time.perf_counter()
        s_idx = voxel_decimate(src, stage.voxel)
        t_idx = voxel_decimate(tgt, stage.voxel)
        # Trim source points with no target within twice the gate: they cannot become
        # inliers in this stage, and small_gicp's unbounded nearest-neighbour search is
        # slowest exactly for them (far-away map parts the scan never saw).
        near, _ = cKDTree(tgt[t_idx]).query(apply_transform(src[s_idx], transform_c), k=1,
                                            distance_upper_bound=2.0 * stage.max_distance,
                                            workers=-1)
        s_idx = s_idx[np.isfinite(near)]
        if len(s_idx) < 3:
            raise RegistrationError(
                f"stage {number}: no source point lies within {2 * stage.max_distance:g} m of the "
                f"target: the clouds do not overlap (source {_bbox_text(moved + origin)}, "
                f"target {_bbox_text(tgt + origin)})")
        if object_key is not None and config.object_cap > 0:
            s_idx = s_idx[_cap_per_object(object_key[s_idx], config.object_cap)]
        if config.normal_space_bins and number < len(config.stages):
            s_idx = s_idx[_normal_space_sample(src[s_idx], config.normal_space_bins,
                                               config.normal_max_nn, threads)]
        s_pc = small_gicp.PointCloud(src[s_idx])
        t_pc = small_gicp.PointCloud(tgt[t_idx])
        t_tree = small_gicp.KdTree(t_pc, num_threads=threads)
        if config.method == "point_to_plane":
            small_gicp.estimate_normals(t_pc, t_tree, num_neighbors=config.normal_max_nn,
                                        num_threads=threads)
        elif config.method == "gicp":
            s_tree = small_gicp.KdTree(s_pc, num_threads=threads)
            small_gicp.estimate_covariances(s_pc, s_tree, num_neighbors=min(20, config.normal_max_nn),
                                            num_threads=threads)
            small_gicp.estimate_covariances(t_pc, t_tree, num_neighbors=min(20, config.normal_max_nn),
                                            num_threads=threads)
        out = small_gicp.align(t_pc, s_pc, t_tree, init_T_target_source=transform_c,
                               registration_type=METHODS[config.method],
                               max_correspondence_distance=stage.max_distance,
                               num_threads=threads, max_iterations=stage.max_iterations,
                               rotation_epsilon=math.radians(config.rotation_epsilon_deg),
                               translation_epsilon=config.translation_epsilon)
        if out.num_inliers == 0:
            raise RegistrationError(
                f"stage {number}: no source point lies within {stage.max_distance:g} m of the "
                f"target: the clouds do not overlap (source {_bbox_text(moved + origin)}, "
                f"target {_bbox_text(tgt + origin)})")
        step = np.linalg.inv(transform_c) @ np.asarray(out.T_target_source)
        transform_c = np.asarray(out.T_target_source, dtype=np.float64)
        total_iterations += int(out.iterations)
        converged = bool(out.converged)
        entry = {"stage": number, "voxel": stage.voxel, "max_distance": stage.max_distance,
                 "source_points": int(len(s_idx)), "target_points": int(len(t_idx)),
                 "iterations": int(out.iterations), "converged": converged,
                 "inliers": int(out.num_inliers),
                 "inlier_fraction": float(out.num_inliers) / len(s_idx),
                 "step_translation_m": float(np.linalg.norm(step[:3, 3])),
                 "step_rotation_deg": rotation_angle_deg(step),
                 "seconds": round(time.perf_counter() - started, 3)}
        log.append(entry)
        if progress is not None:
            progress(entry)

    if config.mark_refinement and "intensity" in target.dims and "class_id" in source.dims:
        started = time.perf_counter()
        refined = _refine_on_marks(source.xyz - origin, np.asarray(source.dims["class_id"]), tgt,
                                   np.asarray(target.dims["intensity"], dtype=np.float64),
                                   transform_c, config)
        entry = {"stage": len(log) + 1, "kind": "road marks (2D, intensity)", **refined[1],
                 "seconds": round(time.perf_counter() - started, 3)}
        if refined[0] is not None:
            transform_c = refined[0]
        log.append(entry)

    final = config.stages[-1]
    # Open3D's figures at the final gate, on the final stage's clouds, in float64.
    s_idx = voxel_decimate(src, final.voxel)
    t_idx = voxel_decimate(tgt, final.voxel)
    src_f = apply_transform(src[s_idx], transform_c)
    tgt_f = tgt[t_idx]
    t_tree = cKDTree(tgt_f)
    fitness, inlier_rmse, _ = alignment_figures(src_f, tgt_f, np.eye(4), final.max_distance, t_tree)

    plane_rmse = _plane_rmse(source, use, s_idx, src_f, tgt_f, final.max_distance, config)

    # Distances of every source point (all classes) decimated at the final voxel.
    all_idx = voxel_decimate(source.xyz - origin, final.voxel)
    all_moved = apply_transform(source.xyz[all_idx] - origin, transform_c)
    all_dist, _ = t_tree.query(all_moved, k=1, distance_upper_bound=final.max_distance, workers=-1)

    transform = from_centre @ transform_c @ to_centre
    result = RegistrationResult(
        transform=transform, fitness=fitness, inlier_rmse=inlier_rmse, plane_rmse=plane_rmse,
        converged=converged, iterations=total_iterations, max_distance=final.max_distance,
        method=config.method, stages=log, source_points=int(len(s_idx)),
        target_points=int(len(t_idx)), source_index=all_idx,
        source_distances=all_dist.astype(np.float32), crs=target.crs)
    figures = (f"fitness {fitness:.4f}, inlier RMSE {inlier_rmse:.4f} m at max distance "
               f"{final.max_distance:g} m, {total_iterations} iterations")
    if not converged:
        raise RegistrationError(f"registration did not converge within {final.max_iterations} "
                                f"iterations of its final stage ({figures}); labels not written")
    if not fitness >= config.min_fitness:
        raise RegistrationError(f"registration fitness {fitness:.4f} is below the minimum "
                                f"{config.min_fitness:g} ({figures}); labels not written")
    return result


def _umeyama_2d(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """3x3 rigid 2D transform minimising sum |R p + t - q|^2."""
    pc, qc = p.mean(axis=0), q.mean(axis=0)
    u, _, vt = np.linalg.svd((p - pc).T @ (q - qc))
    r = vt.T @ u.T
    if np.linalg.det(r) < 0:
        vt[-1] *= -1
        r = vt.T @ u.T
    m = np.eye(3)
    m[:2, :2] = r
    m[:2, 2] = qc - r @ pc
    return m


def _refine_on_marks(source: np.ndarray, classes: np.ndarray, target: np.ndarray,
                     intensity: np.ndarray, transform_c: np.ndarray, config: RegistrationConfig
                     ) -> tuple[np.ndarray | None, dict]:
    """Refine x, y and heading by fitting the scan's bright ground points to the map's marks.

    Geometry cannot see road marks (they are coplanar with the lane), yet on a straight
    road their dashes are what fixes the along-street position, which façades, poles and
    barriers (each off the map by its own error) fix poorly. Paint is bright: the scan's
    ground points near the map's ground are thresholded at the intensity quantile that
    matches the map's share of mark area there, and a trimmed 2D ICP (x, y, heading)
    moves those bright points onto the synthetic mark points. The refinement is kept
    only when it concentrates the bright points on the marks (``mark_min_overlap``) and
    stays small (``mark_max_shift``).
    """
    info: dict = {"applied": False}
    marks = np.isin(classes, config.mark_classes)
    ground = np.isin(classes, config.planar_classes) & ~np.isin(classes, (6, 8))
    if marks.sum() < 50 or ground.sum() < 100:
        info["reason"] = "the map has no road marks here"
        return None, info
    ground_src, ground_is_mark = source[ground], marks[ground]
    q = apply_transform(target, np.linalg.inv(transform_c))
    dist, idx = cKDTree(ground_src).query(q, k=1, distance_upper_bound=0.3, workers=-1)
    near = np.isfinite(dist)
    near[near] = np.abs(q[near, 2] - ground_src[idx[near], 2]) < 0.1
    share = float(ground_is_mark[idx[near]].mean()) if near.any() else 0.0
    if share < 0.002 or near.sum() < 1000:
        info["reason"] = "too few scan points on mapped marks"
        return None, info
    threshold = np.quantile(intensity[near], 1.0 - share)
    bright = q[near][intensity[near] >= threshold][:, :2]
    if len(bright) < 50 or threshold <= np.median(intensity[near]):
        info["reason"] = "marks are not brighter than the road"
        return None, info
    mark_tree = cKDTree(source[marks][:, :2])
    mark_xy = source[marks][:, :2]
    # "on a mark" = within the marks' sampling spacing of a mark point (at least 8 cm)
    spacing = float(np.median(mark_tree.query(mark_xy[:: max(1, len(mark_xy) // 5000)], k=2)[0][:, 1]))
    on_gate = max(0.08, 2.0 * spacing)

    def overlap(points: np.ndarray) -> float:
        return float(np.isfinite(mark_tree.query(points, k=1, distance_upper_bound=on_gate,
                                                 workers=-1)[0]).mean())

    before = overlap(bright)
    correction = np.eye(3)
    for gate in (0.5, 0.3, 0.2, 0.12):
        for _ in range(15):
            moved = bright @ correction[:2, :2].T + correction[:2, 2]
            d, j = mark_tree.query(moved, k=1, distance_upper_bound=gate, workers=-1)
            ok = np.flatnonzero(np.isfinite(d))
            if len(ok) < 30:
                break
            ok = ok[d[ok] <= np.quantile(d[ok], 0.8)]  # trimmed: the 80 % closest pairs
            step = _umeyama_2d(moved[ok], mark_xy[j[ok]])
            correction = step @ correction
            if np.linalg.norm(step[:2, 2]) < 1e-5 and abs(math.atan2(step[1, 0], step[0, 0])) < 1e-7:
                break
    after = overlap(bright @ correction[:2, :2].T + correction[:2, 2])
    shift = float(np.linalg.norm(correction[:2, 2] + correction[:2, :2] @ bright.mean(axis=0)
                                 - bright.mean(axis=0)))
    angle = float(np.degrees(math.atan2(correction[1, 0], correction[0, 0])))
    info.update({"bright_points": int(len(bright)), "mark_share": share,
                 "overlap_before": before, "overlap_after": after,
                 "shift_m": shift, "heading_deg": angle})
    if after < config.mark_min_overlap or after < before + config.mark_min_gain \
            or shift > config.mark_max_shift \
            or abs(angle) > 0.5:
        info["reason"] = "no consistent fit of the bright points on the marks"
        return None, info
    c4 = np.eye(4)
    c4[:2, :2] = correction[:2, :2]
    c4[:2, 3] = correction[:2, 2]
    info["applied"] = True
    return transform_c @ np.linalg.inv(c4), info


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


#: ``layer_id`` codes (:data:`hdgis.layers.LAYER_ORDER`) of RoadObject and RoadSignal.
_OBJECT_LAYERS = (3, 5)


def _cap_per_object(key: np.ndarray, cap: int) -> np.ndarray:
    """Rows kept when each object key (>= 0) keeps at most ``cap`` rows, chosen at random
    (seeded); rows of key -1 (ground) are all kept.

    >>> _cap_per_object(np.array([-1, -1, 5, 5, 5, 7]), 2).tolist()
    [0, 1, 2, 3, 5]
    """
    rng = np.random.default_rng(0)
    order = rng.permutation(len(key))
    shuffled = key[order]
    by_key = np.argsort(shuffled, kind="stable")
    sorted_keys = shuffled[by_key]
    starts = np.searchsorted(sorted_keys, sorted_keys, side="left")
    rank = np.empty(len(key), np.int64)
    rank[order[by_key]] = np.arange(len(key)) - starts
    return np.flatnonzero((key < 0) | (rank < cap))


def _normal_space_sample(points: np.ndarray, bins: int, k: int, threads: int) -> np.ndarray:
    """Rows of ``points`` kept by normal-space sampling (Rusinkiewicz & Levoy 2001).

    Road scenes are mostly ground: left as they are, the ground's residuals (and the
    map's small height errors) outweigh the few façade, pole and sign points that fix
    the along-street position, and ICP slides along the street. Normals are binned
    (one bin for near-horizontal surfaces, ``bins`` azimuth bins for the rest, sign
    ignored); crowded bins are thinned at random to the size of the median bin, but
    never below a quarter of the points overall.
    """
    import small_gicp

    if len(points) < 100:
        return np.arange(len(points))
    pc = small_gicp.PointCloud(points)
    small_gicp.estimate_normals(pc, num_neighbors=min(k, 20), num_threads=threads)
    normal = pc.normals()[:, :3]
    horizontal = np.abs(normal[:, 2]) > 0.9
    azimuth = np.mod(np.arctan2(normal[:, 1], normal[:, 0]), np.pi)
    which = np.where(horizontal, bins, np.minimum((azimuth / np.pi * bins).astype(np.int64), bins - 1))
    counts = np.bincount(which, minlength=bins + 1)
    cap = max(int(np.median(counts[counts > 0])), len(points) // (4 * (bins + 1)), 1)
    rng = np.random.default_rng(0)
    order = rng.permutation(len(points))
    rank = np.empty(len(points), np.int64)
    # rank of each point within its bin, in random order
    sorted_bins = which[order]
    by_bin = np.argsort(sorted_bins, kind="stable")
    starts = np.searchsorted(sorted_bins[by_bin], np.arange(bins + 1))
    position = np.arange(len(points)) - starts[sorted_bins[by_bin]]
    rank[order[by_bin]] = position
    return np.flatnonzero(rank < cap)


#: Scan points sampled for ``plane_rmse``.
_PLANE_SAMPLE = 100_000


def _plane_rmse(source: PointCloud, use: np.ndarray, s_idx: np.ndarray, src_f: np.ndarray,
                tgt_f: np.ndarray, gate: float, config: RegistrationConfig) -> float:
    """Point-to-plane residual RMS of scan points against planar synthetic surfaces."""
    planar = np.ones(len(s_idx), bool)
    if "class_id" in source.dims:
        planar = np.isin(source.dims["class_id"][use[s_idx]], config.planar_classes)
    if planar.sum() < 10:
        planar[:] = True
    ref = src_f[planar]
    # A statistic: a fixed random sample of the scan points estimates it to a fraction of
    # a per cent, and normals are needed only at the synthetic points they meet (the full
    # clouds took ~10 s of the ~40 s final stage on a 1 M point scan).
    rng = np.random.default_rng(0)
    sample = tgt_f if len(tgt_f) <= _PLANE_SAMPLE else tgt_f[rng.choice(len(tgt_f), _PLANE_SAMPLE,
                                                                         replace=False)]
    ref_tree = cKDTree(ref)
    dist, idx = ref_tree.query(sample, k=1, distance_upper_bound=gate, workers=-1)
    hit = np.isfinite(dist)
    if not hit.any():
        return float("nan")
    met, which = np.unique(idx[hit], return_inverse=True)
    normals, planarity = _estimate_normals(ref, config.normal_radius, config.normal_max_nn,
                                           at=met, tree=ref_tree)
    good = planarity[which] > 0.9
    if good.sum() < 10:
        return float("nan")
    residual = np.einsum("ij,ij->i", sample[hit][good] - ref[met[which[good]]],
                         normals[which[good]])
    # Trim at 3 robust sigmas (MAD): clutter standing on mapped ground (a car's side
    # within the gate of the road under it) is not sensor noise. For Gaussian noise the
    # trim lowers the RMS by about 1.5 %.
    sigma = 1.4826 * np.median(np.abs(residual))
    kept = residual[np.abs(residual) <= 3.0 * sigma] if sigma > 0 else residual
    return float(np.sqrt(np.mean(kept ** 2)))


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

def write_transform(path: str | Path, result: RegistrationResult | np.ndarray,
                    overwrite: bool = False, extra: dict | None = None) -> Path:
    """Write a transform (and the registration figures) as JSON, atomically."""
    doc = result.as_dict() if isinstance(result, RegistrationResult) else {
        "transform": np.asarray(result, dtype=float).tolist(), "composed": composed(result)}
    if extra:
        doc.update(extra)
    path = Path(path)
    with atomic_output(path, overwrite) as tmp:
        tmp.write_text(json.dumps(doc, indent=1, default=_json_default) + "\n", "utf-8")
    return path


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def read_transform(path: str | Path) -> np.ndarray:
    """A 4x4 transform from JSON: ``{"transform": [[..]]}``, ``{"composed": "16 numbers"}``,
    a bare 4x4 list, or a flat list / string of 16 numbers (row-major)."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text("utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (OSError, json.JSONDecodeError) as error:
        raise InputError(f"{path}: not a readable JSON transform: {error}") from None
    candidates = [doc]
    if isinstance(doc, dict):
        candidates = [doc.get(k) for k in ("transform", "matrix", "composed") if k in doc]
        candidates += [v for k, v in doc.items() if k not in ("transform", "matrix", "composed")]
    for value in candidates:
        try:
            if isinstance(value, str):
                value = [float(v) for v in value.replace(",", " ").split()]
            matrix = np.asarray(value, dtype=np.float64).reshape(4, 4)
        except (TypeError, ValueError):
            continue
        if np.all(np.isfinite(matrix)) and np.allclose(matrix[3], [0, 0, 0, 1]):
            return matrix
    raise InputError(f"{path}: holds no 4x4 transform (expected 'transform': [[4x4]] "
                     "or 'composed': '16 numbers')")
