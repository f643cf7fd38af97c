"""Road marks: the scan's paint (bright ground points), an exhaustive 2D search of it on the
map's marks (the pipeline's step after ICP), and the older trimmed 2D ICP refinement
(:func:`_refine_on_marks`, a library function the pipeline no longer calls)."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from hdgis._matrix import apply_transform
from hdgis.catalog import Catalog, load_catalog, with_class_ids
from hdgis.register.config import RegistrationConfig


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
                     intensity: np.ndarray, transform_c: np.ndarray, config: RegistrationConfig,
                     catalog: Catalog | None = None) -> tuple[np.ndarray | None, dict]:
    """Refine x, y and heading by fitting the scan's bright ground points to the map's marks.

    Geometry cannot see road marks (they are coplanar with the lane), yet on a straight
    road their dashes are what fixes the along-street position, which façades, poles and
    barriers (each off the map by its own error) fix poorly. Paint is bright: the scan's
    ground points near the map's ground are thresholded at the intensity quantile that
    matches the map's share of mark area there, and a trimmed 2D ICP (x, y, heading)
    moves those bright points onto the synthetic mark points. The refinement is kept
    only when it concentrates the bright points on the marks (``mark_min_overlap``) and
    stays small (``mark_max_shift``). ``catalog`` gives the ids of the config's classes
    (the shipped one when omitted).
    """
    config = with_class_ids(config, catalog or load_catalog())
    info: dict = {"applied": False}
    marks = np.isin(classes, config.mark_classes)
    ground = np.isin(classes, config.planar_classes) & ~np.isin(classes, config.standing_classes)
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


def _bright_ground(target: np.ndarray, intensity: np.ndarray, mark_share: float) -> np.ndarray:
    """Mask of the scan points that are probably paint: at ground level (within 0.15 m of
    the lowest scan point of their 1 m column, so car bodies and signs are out) and
    brighter than the ``1 - mark_share`` quantile of the ground and than 3 x its median
    (paint returns about five times what asphalt does).
    """
    from hdgis.register.geometry import _lowest_layer

    ground = _lowest_layer(target, cell=1.0, tolerance=0.15)
    if ground.sum() < 1000:
        return np.zeros(len(target), bool)
    level = intensity[ground]
    threshold = max(float(np.quantile(level, 1.0 - min(max(mark_share, 0.002), 0.2))),
                    3.0 * float(np.median(level)))
    if threshold <= 0:  # no contrast on the ground (a scan without intensity, all zeros): no paint
        return np.zeros(len(target), bool)
    return ground & (intensity >= threshold)


def _search_on_marks(bright: np.ndarray, mark_xy: np.ndarray, transform_c: np.ndarray,
                     radius: float, yaw_deg: float, cell: float = 0.25,
                     max_points: int = 1500) -> tuple[np.ndarray | None, dict]:
    """Exhaustive 2D search (x, y, heading) of the scan's paint on the map's marks.

    ICP needs a start within its gate, and on a flat map geometry barely constrains
    x, y and heading (ICP started at the true transform slid 2 m on esmini's parking
    demo). This search does not: the bright scan points (``bright``, scan frame) are
    taken into the map frame with ``transform_c``, turned about their centroid in
    steps that move the farthest of them by one ``cell`` over +-``yaw_deg``, shifted
    over +-``radius`` m on a ``cell`` grid, and each candidate is scored by the mean
    of exp(-(d / 1.5 cell)^2), d the distance to the nearest mark (a distance
    transform of the rasterised marks). Returns the corrected transform (or None when
    the best candidate is the start) and the scores.
    """
    from scipy.ndimage import distance_transform_edt

    info: dict = {}
    rng = np.random.default_rng(0)
    q = apply_transform(bright, np.linalg.inv(transform_c))[:, :2]
    if len(q) > max_points:
        q = q[rng.choice(len(q), max_points, replace=False)]
    centre = q.mean(axis=0)
    spread = np.linalg.norm(q - centre, axis=1)
    reach = float(np.quantile(spread, 0.95))
    pad = radius + 2.0 + float(spread.max()) * math.radians(yaw_deg)  # room for every candidate
    lo = np.minimum(q.min(axis=0), mark_xy.min(axis=0)) - pad
    hi = np.maximum(q.max(axis=0), mark_xy.max(axis=0)) + pad
    shape = np.ceil((hi - lo) / cell).astype(np.int64) + 1
    if np.prod(shape) > 3e7:  # very large scenes: a coarser grid
        cell *= math.sqrt(np.prod(shape) / 3e7)
        shape = np.ceil((hi - lo) / cell).astype(np.int64) + 1
    occupied = np.zeros(shape, bool)
    cells = np.floor((mark_xy - lo) / cell).astype(np.int64)
    occupied[cells[:, 0], cells[:, 1]] = True
    distance = distance_transform_edt(~occupied) * cell
    score_image = np.exp(-(distance / (1.5 * cell)) ** 2).astype(np.float32).ravel()
    del distance, occupied
    steps = int(math.ceil(radius / cell))
    offsets = np.arange(-steps, steps + 1)
    shift_flat = (offsets[:, None] * shape[1] + offsets[None, :]).ravel()
    yaw_step = math.degrees(cell / max(reach, 1.0))
    yaws = np.arange(-math.floor(yaw_deg / yaw_step), math.floor(yaw_deg / yaw_step) + 1) * yaw_step
    best = (-1.0, 0.0, 0)
    start = 0.0
    for yaw in yaws:
        c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
        turned = (q - centre) @ np.array([[c, s], [-s, c]]) + centre
        ij = np.floor((turned - lo) / cell).astype(np.int64)
        flat = ij[:, 0] * shape[1] + ij[:, 1]
        scores = score_image[flat[None, :] + shift_flat[:, None]].mean(axis=1)
        k = int(np.argmax(scores))
        if scores[k] > best[0]:
            best = (float(scores[k]), float(yaw), k)
        if yaw == 0.0:
            start = float(scores[len(shift_flat) // 2])
    score, yaw, k = best
    dx, dy = offsets[k // len(offsets)] * cell, offsets[k % len(offsets)] * cell
    info.update({"search_start_score": start, "search_best_score": score,
                 "search_shift_m": float(math.hypot(dx, dy)), "search_heading_deg": yaw,
                 "search_candidates": int(len(yaws) * len(shift_flat))})
    if score <= start:
        return None, info
    c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    rot = np.array([[c, -s], [s, c]])
    correction = np.eye(4)
    correction[:2, :2] = rot
    correction[:2, 3] = centre - rot @ centre + [dx, dy]
    return transform_c @ np.linalg.inv(correction), info


#: How many standard errors above chance the bright ground points' neighbours must be
#: bright for the scan's intensity to count as showing paint.
_PAINT_SIGNIFICANCE = 5.0


def _paint_contrast(target: np.ndarray, paint: np.ndarray, neighbours: int = 8,
                    max_points: int = 5000) -> tuple[bool, dict]:
    """Whether the scan's bright ground points (``paint``) lie together, as paint does.

    Paint is lines and blocks: the ground neighbours of a paint point are mostly paint.
    Where the intensity carries no paint contrast (random values, or the scan's own
    values unrelated to what each beam hit, as an uncalibrated channel gives), the
    brightest ground points are scattered at random and their neighbours are bright at
    the bright share p of the ground, by chance. Among the ``neighbours`` nearest
    ground points of (a sample of) the bright ones the bright fraction f is compared
    with p: paint when f exceeds p by ``_PAINT_SIGNIFICANCE`` binomial standard errors.

    >>> rng = np.random.default_rng(1)
    >>> ground = np.column_stack([rng.uniform(0, 40, 20000), rng.uniform(0, 20, 20000), np.zeros(20000)])
    >>> _paint_contrast(ground, ground[:, 1] < 0.3)[0]      # a 30 cm line
    True
    >>> _paint_contrast(ground, rng.random(20000) < 0.015)[0]  # as many points, at random
    False
    """
    from hdgis.register.geometry import _lowest_layer

    ground = _lowest_layer(target, cell=1.0, tolerance=0.15) | paint
    xy = target[ground, :2]
    bright = paint[ground]
    share = float(bright.mean()) if len(bright) else 0.0
    info = {"bright_share": round(share, 5)}
    if bright.sum() < 2 or share >= 1.0:
        return False, info
    at = np.flatnonzero(bright)
    if len(at) > max_points:
        at = np.random.default_rng(0).choice(at, max_points, replace=False)
    _, idx = cKDTree(xy).query(xy[at], k=neighbours + 1, workers=-1)
    agree = float(bright[idx[:, 1:]].mean())
    spread = math.sqrt(share * (1.0 - share) / idx[:, 1:].size)
    info.update({"bright_neighbours": round(agree, 4), "significance": round((agree - share) / spread, 1)})
    return agree - share > _PAINT_SIGNIFICANCE * spread, info
