"""The small_gicp coarse-to-fine registration core and its sampling helpers."""

from __future__ import annotations

import math
import os
import time

import numpy as np
import pyproj
from scipy.spatial import cKDTree

from hdgis._matrix import apply_transform
from hdgis.catalog import Catalog, load_catalog, with_class_ids
from hdgis.errors import RegistrationError
from hdgis.layers import LAYER_ORDER
from hdgis.lasio import PointCloud
from hdgis.register.config import METHODS, RegistrationConfig
from hdgis.register.crs import harmonise_crs
from hdgis.register.figures import RegistrationResult, alignment_figures, rotation_angle_deg
from hdgis.register.geometry import _bbox_text, _estimate_normals, _lowest_layer, _translation
from hdgis.register.refine import _bright_ground, _paint_contrast, _search_on_marks
from hdgis.register.robust import _balanced_sample, _robust_levels, _robust_refine
from hdgis.voxel import voxel_decimate


def register(source: PointCloud, target: PointCloud,
             config: RegistrationConfig | None = None,
             assume_crs: str | pyproj.CRS | None = None,
             progress=None, catalog: Catalog | None = None) -> RegistrationResult:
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
    catalog : Catalog, optional
        Resolves the config's class names to the source's ``class_id`` values (the
        shipped catalog when omitted).

    Raises
    ------
    RegistrationError
        No overlap, no convergence, or fitness below ``config.min_fitness``.
    """
    import small_gicp

    config = with_class_ids(config or RegistrationConfig(), catalog or load_catalog())
    if len(source) < 3 or len(target) < 3:
        raise RegistrationError(f"registration needs points in both clouds "
                                f"(source {len(source)}, target {len(target)})")
    source, target = harmonise_crs(source, target, assume_crs)
    threads = config.num_threads or os.cpu_count() or 1
    init = np.eye(4) if config.init is None else np.asarray(config.init, dtype=np.float64)

    use = np.arange(len(source))
    if "class_id" in source.dims:
        classes = np.asarray(source.dims["class_id"])
        keep = ~np.isin(classes, config.exclude_classes)
        flat = np.flatnonzero(np.isin(classes, config.flat_classes))
        keep[flat[~_lowest_layer(source.xyz[flat])]] = False
        if keep.sum() >= 3:
            use = np.flatnonzero(keep)

    # One origin for both clouds, on whole metres: float32 internals keep millimetres.
    origin = np.round((target.xyz.min(axis=0) + target.xyz.max(axis=0)) / 2.0)
    to_centre, from_centre = _translation(-origin), _translation(origin)
    src = source.xyz[use] - origin
    tgt = target.xyz - origin
    transform_c = to_centre @ init @ from_centre  # centred frame
    initial_c = transform_c.copy()

    moved = apply_transform(src, transform_c)
    lo = np.maximum(moved.min(axis=0), tgt.min(axis=0))
    hi = np.minimum(moved.max(axis=0), tgt.max(axis=0))
    gate0 = config.stages[0].max_distance
    if np.any(lo[:2] > hi[:2] + gate0):
        raise RegistrationError(
            "the clouds do not overlap: source (after the initial transform) covers "
            f"{_bbox_text(moved + origin)}, target covers {_bbox_text(tgt + origin)}")

    object_key = None
    if (config.object_cap > 0 or config.object_balance) and {"layer_id", "feature_id"} <= set(source.dims):
        layer = np.asarray(source.dims["layer_id"], dtype=np.int64)[use]
        feature = np.asarray(source.dims["feature_id"], dtype=np.int64)[use]
        # RoadObject (3) and RoadSignal (5) features; everything else is one "ground" key (-1)
        object_key = np.where(np.isin(layer, _OBJECT_LAYERS) & (feature >= 0),
                              layer * (1 << 32) + feature, -1)

    log: list[dict] = []
    total_iterations = 0
    converged = False
    icp_stages = config.stages[:-1] if config.robust_refinement else config.stages
    for number, stage in enumerate(icp_stages, 1):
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

    bright = mark_xyz = None
    if config.mark_refinement and "intensity" in target.dims and "class_id" in source.dims:
        started = time.perf_counter()
        used_classes = np.asarray(source.dims["class_id"])[use]
        is_mark = np.isin(used_classes, config.mark_classes)
        # between two schedule stages: numbered after the one before it
        entry = {"stage": f"{len(log)}+", "kind": "road-mark search (2D, intensity)", "applied": False}
        if is_mark.sum() >= 50:
            ground_classes = np.isin(used_classes, config.planar_classes) & ~np.isin(used_classes,
                                                                                    config.standing_classes)
            share = float(is_mark.sum() / max(ground_classes.sum(), 1))
            paint = _bright_ground(tgt, np.asarray(target.dims["intensity"], dtype=np.float64), share)
            contrast, found = _paint_contrast(tgt, paint) if paint.sum() >= 50 else (False, {})
            entry.update(found)
            if paint.sum() >= 50 and not contrast:
                entry["reason"] = ("the scan's brightest ground points lie at random, not together as paint "
                                   "does: its intensity shows no paint; x, y and heading from geometry alone")
            elif paint.sum() >= 50:
                bright, mark_xyz = tgt[paint], src[is_mark]
                # around the ICP result and around the initial guess: on a flat map ICP
                # can leave the start farther off than it found it
                searched, found = _search_on_marks(bright, mark_xyz[:, :2], transform_c,
                                                   config.mark_search_radius, config.mark_search_yaw_deg)
                entry.update(found)
                if rotation_angle_deg(np.linalg.inv(initial_c) @ transform_c) > 0.1 or \
                        np.linalg.norm(initial_c[:3, 3] - transform_c[:3, 3]) > 0.1:
                    again, other = _search_on_marks(bright, mark_xyz[:, :2], initial_c,
                                                    config.mark_search_radius, config.mark_search_yaw_deg)
                    entry["search_from_initial_score"] = other["search_best_score"]
                    if other["search_best_score"] > found["search_best_score"]:
                        searched = again if again is not None else initial_c
                        entry.update({k: v for k, v in other.items() if k != "search_start_score"})
                        entry["search_around"] = "initial guess"
                if searched is not None and entry["search_best_score"] >= \
                        entry["search_start_score"] + config.mark_search_margin:
                    transform_c = searched
                    entry["applied"] = True
            else:
                entry["reason"] = "no paint-bright ground points in the scan"
        else:
            entry["reason"] = "the map has no road marks here"
        entry["seconds"] = round(time.perf_counter() - started, 3)
        log.append(entry)  # not a schedule stage: no progress step

    if config.robust_refinement:
        # The final stage: robust point-to-plane on the map's normals, with the marks.
        started = time.perf_counter()
        final = config.stages[-1]
        r_idx = voxel_decimate(src, final.voxel)
        rt_idx = voxel_decimate(tgt, final.voxel)
        r_tgt = tgt[rt_idx]
        r_tree = cKDTree(r_tgt)
        reach = max(final.max_distance, max(level[0] for level in _robust_levels(final.max_distance)))
        near, _ = r_tree.query(apply_transform(src[r_idx], transform_c), k=1,
                               distance_upper_bound=2.0 * reach, workers=-1)
        r_idx = r_idx[np.isfinite(near)]
        if len(r_idx) < 6:
            raise RegistrationError(
                f"final stage: no source point lies within {2 * reach:g} m of the target: the "
                f"clouds do not overlap (source {_bbox_text(moved + origin)}, target {_bbox_text(tgt + origin)})")
        r_pc = small_gicp.PointCloud(src[r_idx])
        small_gicp.estimate_normals(r_pc, num_neighbors=min(20, config.normal_max_nn), num_threads=threads)
        r_normals = np.asarray(r_pc.normals()[:, :3])
        pick = _balanced_sample(r_normals, config.robust_max_points)
        transform_c, entry = _robust_refine(
            src[r_idx][pick], r_normals[pick], r_tgt, r_tree, transform_c, bright, mark_xyz,
            mark_weight=config.mark_weight, mark_pairing=config.mark_pairing,
            levels=_robust_levels(final.max_distance),
            max_iterations=final.max_iterations, translation_epsilon=config.robust_translation_epsilon,
            rotation_epsilon_deg=config.robust_rotation_epsilon_deg,
            object_key=object_key[r_idx][pick] if object_key is not None and config.object_balance else None)
        converged = entry["converged"]
        total_iterations += entry["iterations"]
        # it takes the place of the schedule's final stage: that stage's number
        entry = {"stage": len(config.stages), **entry, "voxel": final.voxel, "max_distance": final.max_distance,
                 "target_points": int(len(rt_idx)), "seconds": round(time.perf_counter() - started, 3)}
        log.append(entry)
        if progress is not None:
            progress(entry)

    final = config.stages[-1]
    # Open3D's figures at the final gate, on the final stage's clouds, in float64.
    s_idx = voxel_decimate(src, final.voxel)
    t_idx = voxel_decimate(tgt, final.voxel)
    src_f = apply_transform(src[s_idx], transform_c)
    tgt_f = tgt[t_idx]
    t_tree = cKDTree(tgt_f)
    fitness, inlier_rmse, s_dist = alignment_figures(src_f, tgt_f, np.eye(4), final.max_distance, t_tree)
    inside = _in_footprint(src_f, tgt_f, config.overlap_voxel)
    overlap_fitness = float(np.isfinite(s_dist[inside]).mean()) if inside.any() else 0.0

    plane_rmse = _plane_rmse(source, use, s_idx, src_f, tgt_f, final.max_distance, config)

    # Distances of every source point (all classes) decimated at the final voxel.
    all_idx = voxel_decimate(source.xyz - origin, final.voxel)
    all_moved = apply_transform(source.xyz[all_idx] - origin, transform_c)
    all_dist, _ = t_tree.query(all_moved, k=1, distance_upper_bound=final.max_distance, workers=-1)

    transform = from_centre @ transform_c @ to_centre
    result = RegistrationResult(
        transform=transform, fitness=fitness, inlier_rmse=inlier_rmse, plane_rmse=plane_rmse,
        overlap_fitness=overlap_fitness, overlap_points=int(inside.sum()),
        converged=converged, iterations=total_iterations, max_distance=final.max_distance,
        method=config.method, stages=log, source_points=int(len(s_idx)),
        target_points=int(len(t_idx)), source_index=all_idx,
        source_distances=all_dist.astype(np.float32), crs=target.crs)
    figures = (f"fitness {fitness:.4f} (within the scan's footprint {overlap_fitness:.4f}), "
               f"inlier RMSE {inlier_rmse:.4f} m at max distance {final.max_distance:g} m, "
               f"{total_iterations} iterations")
    error = None
    refinement = log[-1] if log and log[-1].get("kind", "").startswith("robust") else None
    if refinement is not None and refinement["structure_inliers"] < MIN_HORIZONTAL \
            and refinement["mark_pairs"] < MIN_HORIZONTAL:
        error = RegistrationError(
            f"registration is not constrained horizontally: the scan meets only "
            f"{refinement['structure_inliers']} points of vertical map structure and "
            f"{refinement['mark_pairs']} of road marks (intensity), fewer than {MIN_HORIZONTAL} "
            f"each; the ground fixes height, roll and pitch, but x, y and heading are guesses "
            f"({figures}); labels not written")
    elif not converged:
        error = RegistrationError(f"registration did not converge within {final.max_iterations} "
                                  f"iterations of its final stage ({figures}); labels not written")
    elif not overlap_fitness >= config.min_fitness:
        error = RegistrationError(f"registration fitness within the scan's footprint "
                                  f"{overlap_fitness:.4f} is below the minimum {config.min_fitness:g} "
                                  f"({figures}); labels not written")
    if error is not None:
        error.result = result  # the figures and stage log, for diagnosis
        raise error
    return result


def _in_footprint(source: np.ndarray, target: np.ndarray, voxel: float) -> np.ndarray:
    """Mask of the ``source`` points whose ``voxel`` (m) cube holds a ``target`` point.

    Open3D's fitness divides by *all* source points: a map much larger than the
    scanned streets (esmini's junction grid: 600 x 400 m of lanes, a 400 m drive) has a
    low fitness however well it is registered. Counting only the map points inside
    space the scan occupies measures the agreement where there is something to agree on.

    >>> _in_footprint(np.array([[0.2, 0.2, 0.2], [5.0, 0, 0]]), np.array([[0.9, 0.1, 0.5]]), 1.0).tolist()
    [True, False]
    """
    lo = np.minimum(source.min(axis=0), target.min(axis=0))
    def keys(points: np.ndarray) -> np.ndarray:
        cells = np.floor((points - lo) / voxel).astype(np.int64)
        return (cells[:, 0] * (1 << 21) + cells[:, 1]) * (1 << 21) + cells[:, 2]
    occupied = np.unique(keys(target))
    k = keys(source)
    at = np.minimum(np.searchsorted(occupied, k), len(occupied) - 1)
    return occupied[at] == k


#: Fewest vertical-structure inliers or road-mark pairs that pin x, y and heading (a gate
#: of the run, which the annotation report shows).
MIN_HORIZONTAL = 100


#: ``layer_id`` codes (:data:`hdgis.layers.LAYER_ORDER`) of RoadObject and RoadSignal.
_OBJECT_LAYERS = tuple(LAYER_ORDER.index(name) for name in ("RoadObject", "RoadSignal"))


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
