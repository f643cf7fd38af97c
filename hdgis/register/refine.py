"""Road-mark refinement: x, y and heading fitted from the scan's bright ground points."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from hdgis.register.config import RegistrationConfig
from hdgis.register.geometry import apply_transform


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
