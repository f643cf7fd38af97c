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
  them as boxes or cylinders, the scan sees bigger, hollow crowns. Of the flat classes
  painted on the road (marks, crosswalks, parking spaces) only the points at road level
  take part: some maps give parking spaces a height (esmini's are 4 m boxes), and their
  walls and lids, which no scanner sees, pulled the parking demo's map 1.6 m upwards.
- **Normal-space sampling** of the source in the coarse stages: the ground no longer
  outweighs the few façade, pole and sign points, and the coarse stages converge in a
  few iterations instead of sliding along the street.
- **A road-mark search** (when the scan has ``intensity``): geometry cannot see paint,
  and on a flat map (an open junction, a car park) it barely constrains x, y and
  heading; small_gicp's ICP ended 2.8 m / 2 deg off on esmini's parking demo, and slid
  2 m from a start at the true transform. After the ICP stages, the scan's bright
  ground points are scored against the map's marks over every shift within 4 m and
  heading within 2.5 deg (:func:`hdgis.register.refine._search_on_marks`, a distance
  transform of the rasterised marks); a clearly better candidate replaces the ICP result.
- **A robust final stage** (:mod:`hdgis.register.robust`): the schedule's last stage is a
  vectorised Geman-McClure IRLS point-to-plane fit on the *map's* normals (a road point
  then pulls on height, roll and pitch only, whatever clutter it meets), with the paint's
  plan-view residuals in the same normal equations. The kernel lets the objects that
  are off the map by their own error (façades, poles) count little.
- **Fitness within the scan's footprint.** Open3D's fitness divides by all synthetic
  points: a map much larger than the part surveyed scores low however well it is
  registered (0.07-0.09 on esmini's junction grid). ``min_fitness`` is checked on the
  synthetic points inside 1 m cubes that hold scan points (``overlap_fitness``); Open3D's
  figure is still reported as ``fitness``.
- **Refusing what cannot be registered**: besides no overlap, no convergence and low
  fitness, a map that gives the final stage fewer than 100 vertical-structure inliers
  and fewer than 100 road-mark pairs is refused: the ground fixes height, roll and
  pitch, but x, y and heading would be guesses.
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

A registration that did not converge, whose fitness is below ``min_fitness``, that is
not constrained horizontally, or whose clouds do not overlap raises
:class:`hdgis.errors.RegistrationError` with the figures (once the final figures exist,
the error carries the whole :class:`RegistrationResult` as ``error.result``, stage log
included, for diagnosis).

>>> import numpy as np
>>> g = np.stack(np.meshgrid(np.arange(0, 20, 0.2), np.arange(0, 20, 0.2)), -1).reshape(-1, 2)
>>> floor = np.column_stack([g, np.zeros(len(g))])
>>> wall_x = np.column_stack([np.zeros(len(g)), g])           # plane x = 0
>>> wall_y = np.column_stack([g[:, 0], np.zeros(len(g)), g[:, 1]])  # plane y = 0
>>> scene = np.vstack([floor, wall_x, wall_y])
>>> shifted = scene + [0.3, -0.2, 0.1]
>>> import pyproj; from hdgis.lasio import PointCloud
>>> from hdgis.register import RegistrationConfig, Stage, register
>>> utm = pyproj.CRS.from_epsg(25832)
>>> result = register(PointCloud(shifted, crs=utm), PointCloud(scene, crs=utm),
...                   RegistrationConfig(schedule=(Stage(0.5, 1.0), Stage(0.2, 0.3))))
>>> np.round(result.transform[:3, 3], 1).tolist()
[-0.3, 0.2, -0.1]
"""

from __future__ import annotations

from hdgis._lazy import lazy_exports

#: Public names and the module each lives in: imported on first use, so that
#: ``hdgis register --help`` does not pay for scipy, small_gicp and matplotlib.
_EXPORTS = {name: f"hdgis.register.{module}" for module, names in {
    "config": ("Stage", "DEFAULT_SCHEDULE", "METHODS", "RegistrationConfig"),
    "crs": ("harmonise_crs", "map_in_scan_crs"),
    "figures": ("RegistrationResult", "alignment_figures", "composed", "format_class_table", "per_class_rmse",
                "read_transform", "rotation_angle_deg", "write_transform"),
    "geometry": ("_bbox_text",),
    "icp": ("register", "_cap_per_object"),
    "refine": ("_refine_on_marks",),
}.items() for name in names}
_EXPORTS["voxel_decimate"] = "hdgis.voxel"  # shared with simulate and the PDAL stages
_EXPORTS["apply_transform"] = "hdgis._matrix"  # shared with simulate

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)


__all__ = [
    "Stage", "DEFAULT_SCHEDULE", "RegistrationConfig", "RegistrationResult", "register",
    "per_class_rmse", "format_class_table", "alignment_figures", "rotation_angle_deg", "voxel_decimate", "apply_transform", "harmonise_crs", "map_in_scan_crs",
    "write_transform", "read_transform", "composed",
]
