"""The final estimator: robust point-to-plane on the map's normals, joined with the road marks.

Why not one more small_gicp stage:

- **Map normals.** The residual of a synthetic point is measured along *its own*
  (noise-free) normal. A road point then pulls only on height, roll and pitch, whatever
  scan point it meets (a curb the map lacks, a parked car's flank, a bush): on a flat
  map the scan-side normals of such clutter pushed small_gicp's point-to-plane ICP 2 m
  sideways from the true transform.
- **A robust kernel** (Geman-McClure, iteratively reweighted least squares, scale a
  third of the gate): each map object is off the real world by its own error (a façade
  0.2 m out); a plain least squares fit averages those errors in, the kernel gives the
  disagreeing object little weight and lets the agreeing ones decide. The ground gets a
  wider kernel (``_GROUND_SCALE``): its departures from the map are long waves, which a
  rigid fit should average, not select.
- **Objects count as their placement allows** (``object_balance``): each map object is
  off the real world by its own error, so its weight is shrunk by the objects' spread
  estimated from the scan (:mod:`hdgis.register.shrinkage`): a gantry's or long wall's
  own placement error does not become the fit's, nor do a few dozen objects outweigh
  the road marks.
- **Without paint, each object about its own fit** (:mod:`hdgis.register.objectfit`):
  the kernel weighs an object's points about that object's own offset and dilation
  (so it rejects clutter, not objects drawn a few centimetres off or at the wrong
  size), and each compact object's dilation is eliminated from the normal equations
  (a light drawn smaller than it is no longer slides the fit along the street).
- **Road marks in the same solve.** The scan's bright ground points (paint) are
  matched in plan view to the map's mark points; their x, y residuals enter the normal
  equations beside the geometry's. Marks are surveyed with the lanes; they fix x, y and
  heading where façades and poles fix them poorly (a straight street) or not at all
  (an open junction or car park). The mark group's total weight is
  ``mark_weight`` x that of the vertical structures (at least one per pair). The marks
  are re-paired ten times per outer iteration against the geometry's quadratic model,
  so their slow, ICP-like sliding along the lines costs no extra KD-tree queries of the
  (large) geometric sample.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from hdgis.register.degeneracy import object_jackknife, plan_view
from hdgis.register.objectfit import outward_sign, profile_dilation, within_object
from hdgis.register.shrinkage import shrink_objects


#: Least kernel scale (m) of ground points. The real road departs from the mapped one
#: by a few centimetres over long waves: a tight kernel keeps the agreeing stretches
#: and tilts the fit towards them (0.017 deg on the KA survey), a wide one averages the
#: waves out (0.0055 deg); clutter on the road still lies beyond the gate.
_GROUND_SCALE = 0.1
#: Radius (m) of the mark samples averaged into the local mark centroid.
_MARK_RADIUS = 0.3
#: Mark samples paired with each paint point by the kernel pairing (the nearest, within
#: three kernel widths).
_MARK_NEIGHBOURS = 16
#: Least radius (m) of the sample densities that weight the kernel pairing's pairs.
_DENSITY_RADIUS = 0.3
#: Mark re-associations per outer iteration.
_MARK_INNER = 10
#: Iteration cap of the levels before the last.
_WARMUP_ITERATIONS = 5
#: Correspondence gate (m) of object points in a fit without paint, at every level: an
#: object is off by its own placement and size error (centimetres, up to a decimetre),
#: which :mod:`hdgis.register.objectfit` models; a tighter gate would cut its farther
#: faces off and bring back the pull towards the nearer ones.
_OBJECT_GATE = 0.25


def _geman_mcclure(residual: np.ndarray, scale: float) -> np.ndarray:
    """IRLS weights of the Geman-McClure kernel: 1 / (1 + (r / scale)^2)^2."""
    return 1.0 / (1.0 + (residual / scale) ** 2) ** 2


def _exp_se3(xi: np.ndarray) -> np.ndarray:
    """4x4 rigid transform of the twist ``xi`` = (rotation vector, translation)."""
    omega, t = xi[:3], xi[3:]
    angle = float(np.linalg.norm(omega))
    k = np.array([[0, -omega[2], omega[1]], [omega[2], 0, -omega[0]], [-omega[1], omega[0], 0]])
    if angle < 1e-12:
        r = np.eye(3) + k
    else:
        r = np.eye(3) + math.sin(angle) / angle * k + (1 - math.cos(angle)) / angle ** 2 * (k @ k)
    out = np.eye(4)
    out[:3, :3] = r
    out[:3, 3] = t
    return out


def _robust_levels(final_gate: float) -> tuple[tuple[float, float, float, float], ...]:
    """(geometry gate, geometry kernel scale, mark gate, mark kernel scale) per level, m.

    The gates shrink from 0.5 m (what the road-mark search leaves) to ``final_gate``;
    the kernel scale is a third of the gate, and the mark gate never drops below 0.15 m
    (the marks' sampling and the scan's paint edges are a few centimetres ragged).

    >>> [level[0] for level in _robust_levels(0.1)]
    [0.5, 0.25, 0.15, 0.1]
    """
    gates = [g for g in (0.5, 0.25, 0.15) if g > final_gate] + [final_gate]
    return tuple((g, g / 3.0, max(g, 0.15), max(g, 0.15) / 3.0) for g in gates)


def _balanced_sample(normals: np.ndarray, budget: int, seed: int = 0) -> np.ndarray:
    """Rows kept for the refinement: at most ``budget`` / 2 ground points (near-vertical
    normals) and the rest structures, chosen at random (seeded), sorted.

    The ground fixes height, roll and pitch with a few thousand points; without the
    split, a street of asphalt would leave the façades and poles a few per cent of the
    sample.
    """
    rng = np.random.default_rng(seed)
    ground = np.flatnonzero(np.abs(normals[:, 2]) > 0.9)
    structure = np.flatnonzero(np.abs(normals[:, 2]) <= 0.9)
    half = budget // 2
    if len(ground) > half and len(structure) < half:
        half = budget - len(structure)
    if len(ground) > half:
        ground = rng.choice(ground, half, replace=False)
    if len(structure) > budget - len(ground):
        structure = rng.choice(structure, budget - len(ground), replace=False)
    return np.sort(np.concatenate([ground, structure]))


def _robust_refine(source: np.ndarray, normals: np.ndarray, target: np.ndarray, target_tree: cKDTree,
                   transform_c: np.ndarray, bright: np.ndarray | None = None,
                   mark_xyz: np.ndarray | None = None, mark_weight: float = 1.0,
                   mark_pairing: str = "centroid", levels=None, max_iterations: int = 10,
                   translation_epsilon: float = 1e-4, rotation_epsilon_deg: float = 1e-4,
                   object_key: np.ndarray | None = None) -> tuple[np.ndarray, dict]:
    """Refine ``transform_c`` (source -> target) by robust point-to-plane IRLS plus marks.

    Parameters
    ----------
    source, normals : (N, 3) arrays
        Synthetic points and their unit normals (map frame).
    target, target_tree
        Scan points and their KD-tree.
    bright : (B, 3) array, optional
        Scan points on paint (scan frame).
    mark_xyz : (M, 3) array, optional
        Map mark points (map frame).
    mark_pairing : {"centroid", "kernel"}
        Paint-to-mark residuals: :func:`_mark_system` or :func:`_mark_system_kernel`.
    object_key : (N,) int array, optional
        Map object of each source point (-1: ground, not an object); with it, no object
        counts for more than the objects' spread allows
        (:func:`hdgis.register.shrinkage.shrink_objects`).

    Returns the transform and a log entry (iterations, convergence, inliers per group).
    """
    transform = np.asarray(transform_c, dtype=np.float64).copy()
    levels = levels or _robust_levels(0.1)
    ground = np.abs(normals[:, 2]) > 0.9
    use_marks = bright is not None and mark_xyz is not None and len(bright) >= 50 and len(mark_xyz) >= 50
    mark_tree = cKDTree(mark_xyz[:, :2]) if use_marks else None
    if use_marks and mark_pairing == "kernel":
        # the marks are fixed in the map frame and the paint in the scan frame: once
        spacing = _mark_spacing(mark_xyz, mark_tree)
        densities = _sample_densities(bright, mark_xyz, mark_tree, spacing)

        def marks_at(current, gate, scale, structure_weight):
            return _mark_system_kernel(bright, mark_xyz, mark_tree, current, gate, scale, mark_weight,
                                       structure_weight, spacing, densities)
    else:
        def marks_at(current, gate, scale, structure_weight):
            return _mark_system(bright, mark_xyz, mark_tree, current, gate, scale, mark_weight,
                                structure_weight)
    info: dict = {"kind": "robust refinement (IRLS point-to-plane + road marks)",
                  "source_points": int(len(source)), "ground_points": int(ground.sum()),
                  "structure_points": int((~ground).sum()),
                  "bright_points": int(len(bright)) if use_marks else 0,
                  "balanced_objects": int(len(np.unique(object_key[object_key >= 0])))
                  if object_key is not None else 0}
    # Without paint the objects alone fix x, y and heading: each is measured about its
    # own offset and size (hdgis.register.objectfit), not against the others'.
    own_fit = object_key is not None and not use_marks
    if own_fit:
        outward = outward_sign(source, normals, object_key)
        object_index = np.unique(object_key, return_inverse=True)[1] - int((object_key < 0).any())
        is_object = object_key >= 0
        info["object_fit"] = "offset and dilation per object"
    iterations = 0
    converged = False
    spread: dict = {}
    object_spread = None
    jac = None  # the last iteration's rows: the objects' jackknife below
    for number, (gate, scale, mark_gate, mark_scale) in enumerate(levels, 1):
        converged = False
        # the wide gates only bring the fit near: a few iterations each
        cap = max_iterations if number == len(levels) else min(max_iterations, _WARMUP_ITERATIONS)
        for _ in range(cap):
            iterations += 1
            rot, shift = transform[:3, :3], transform[:3, 3]
            moved = source @ rot.T + shift
            normal = normals @ rot.T
            reach = max(gate, _OBJECT_GATE) if own_fit else gate
            dist, idx = target_tree.query(moved, k=1, distance_upper_bound=reach, workers=-1)
            inside = dist <= gate
            if own_fit:
                inside |= is_object & np.isfinite(dist)
            hit = np.flatnonzero(inside)
            if len(hit) < 6:
                break
            p, n = moved[hit], normal[hit]
            residual = np.einsum("ij,ij->i", p - target[idx[hit]], n)
            is_ground = ground[hit]
            kernel_scale = np.where(is_ground, max(scale, _GROUND_SCALE), scale)
            measured = residual
            if own_fit:
                # one plain least-squares fit per object: an iterated robust one made the
                # weights chase the pose, and the final stage oscillated (MarcelBruckner)
                group = object_index[hit]
                measured = within_object(residual, n, outward[hit], group, np.ones(len(hit)))
            weight = _geman_mcclure(measured, kernel_scale)
            if object_key is not None:
                # tau measured at the widest gate, where no object's offset is cut off
                weight, spread = shrink_objects(weight, residual, n, object_key[hit],
                                                None if number == 1 else object_spread,
                                                keep_total=not use_marks)
            jac = np.hstack([np.cross(p, n), n])
            # the ground and the structures each keep their natural (per-point) weight
            h = (jac * weight[:, None]).T @ jac
            g = (jac * weight[:, None]).T @ residual
            if own_fit:
                h, g = profile_dilation(h, g, jac, weight, residual, outward[hit], group)
            structure_weight = float(weight[~is_ground].sum())
            # Marks: re-associated in an inner loop against the geometry's quadratic
            # model (g + H xi). Geometry barely changes its pairs under a centimetre
            # of sliding, the marks do, and ICP on marks alone moves slowly along the
            # lines: the inner loop takes those steps for the price of 2,000 queries.
            total = np.zeros(6)
            current = transform
            mark_pairs = 0
            for _inner in range(_MARK_INNER if use_marks else 1):
                h_all, g_all = h.copy(), g + h @ total
                if use_marks:
                    pairs = marks_at(current, mark_gate, mark_scale, structure_weight)
                    if pairs is not None:
                        h_all += pairs[0]
                        g_all += pairs[1]
                        mark_pairs = pairs[2]
                damping = 1e-9 * np.trace(h_all) / 6.0
                delta = -np.linalg.solve(h_all + damping * np.eye(6), g_all)
                total += delta
                current = _exp_se3(delta) @ current
                if np.linalg.norm(delta[3:]) < 0.1 * translation_epsilon and \
                        math.degrees(np.linalg.norm(delta[:3])) < 0.1 * rotation_epsilon_deg:
                    break
            xi = total
            transform = current
            if np.linalg.norm(xi[3:]) < translation_epsilon and \
                    math.degrees(np.linalg.norm(xi[:3])) < rotation_epsilon_deg:
                converged = True
                break
        if number == 1:
            object_spread = spread.get("object_spread_m")
        info[f"gate_{gate:g}"] = {"inliers": int(len(hit)), "mark_pairs": mark_pairs, **spread,
                                  "structure_inliers": int((~is_ground).sum()),
                                  "structure_weight": round(structure_weight, 1)}
    cov = object_jackknife(jac, weight, residual, object_key[hit]) \
        if object_key is not None and jac is not None and len(jac) == len(hit) else None
    if cov is not None:
        # what the geometry alone pins (the marks' pairs not counted), objects' errors included
        u = plan_view(cov)
        info["geometry_weak_xy"] = [round(float(v), 4) for v in u["weak_xy"]]
        info.update({f"geometry_{k}": round(u[k], 5) for k in ("weak_sd_m", "strong_sd_m", "heading_sd_deg")})
    info.update({"iterations": iterations, "converged": converged, "inliers": int(len(hit)),
                 "structure_inliers": int((~is_ground).sum()), "mark_pairs": mark_pairs,
                 "inlier_fraction": float(len(hit)) / max(len(source), 1)})
    return transform, info


def _plan_view_system(m: np.ndarray, r2: np.ndarray, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted normal equations (H, g) of plan-view residuals ``r2`` at the map points
    ``m`` (scan frame). Paint constrains x, y and heading only: roll and pitch are the
    ground's (paint's lever arm on them is its height above the frame's origin, a few
    metres, so it would only trade its own plan-view residuals for a tilt)."""
    zero = np.zeros(len(m))
    jx = np.column_stack([zero, zero, -m[:, 1], np.ones(len(m)), zero, zero])
    jy = np.column_stack([zero, zero, m[:, 0], zero, np.ones(len(m)), zero])
    h = (jx * weight[:, None]).T @ jx + (jy * weight[:, None]).T @ jy
    g = (jx * weight[:, None]).T @ r2[:, 0] + (jy * weight[:, None]).T @ r2[:, 1]
    return h, g


def _mark_system(bright: np.ndarray, mark_xyz: np.ndarray, mark_tree: cKDTree, transform: np.ndarray,
                 gate: float, scale: float, mark_weight: float, structure_weight: float):
    """Normal equations (H, g, pairs) of the paint's plan-view residuals at ``transform``.

    Each paint point (scan frame) is paired with the centroid of the map's mark samples
    within ``_MARK_RADIUS`` of it (in the map frame): across a line that is the line's
    axis, so the residual is the paint's offset from the axis; at a dash's end it pulls
    the paint inside the dash. (Pairing with the raw nearest sample only sees the
    samples' spacing, and converges a millimetre an iteration. Keeping only the
    across-line part, which is immune to paint hidden by parked cars, lost the dash
    ends: 1.1-1.6 cm worse on four of the five simulated surveys.) The group's total
    weight is at least one per pair and ``mark_weight`` x ``structure_weight``.
    None when fewer than 30 pairs.
    """
    inv = np.linalg.inv(transform)
    b_map = bright @ inv[:3, :3].T + inv[:3, 3]
    d2, j2 = mark_tree.query(b_map[:, :2], k=16, distance_upper_bound=gate, workers=-1)
    ok = np.flatnonzero(np.isfinite(d2[:, 0]))
    if len(ok) < 30:
        return None
    near = np.isfinite(d2[ok]) & (d2[ok] <= _MARK_RADIUS)
    near[:, 0] = True
    rows = np.where(near, j2[ok], 0)
    centroid = (mark_xyz[rows] * near[..., None]).sum(axis=1) / near.sum(axis=1)[:, None]
    m = centroid @ transform[:3, :3].T + transform[:3, 3]
    r2 = (m - bright[ok])[:, :2]
    w2 = _geman_mcclure(np.linalg.norm(r2, axis=1), scale)
    natural = float(w2.sum())
    w2 = w2 * max(natural, mark_weight * structure_weight) / max(natural, 1e-12)
    return (*_plan_view_system(m, r2, w2), len(ok))


def _mark_spacing(mark_xyz: np.ndarray, mark_tree: cKDTree) -> float:
    """Median distance (m) between neighbouring mark samples (a sample of 5,000)."""
    step = max(1, len(mark_xyz) // 5000)
    return float(np.median(mark_tree.query(mark_xyz[::step, :2], k=2, workers=-1)[0][:, 1]))


def _sample_densities(bright: np.ndarray, mark_xyz: np.ndarray, mark_tree: cKDTree,
                      spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Plan-view neighbour counts of each paint point among the paint and of each mark
    sample among the marks, within ``_DENSITY_RADIUS`` (at least three spacings)."""
    radius = max(_DENSITY_RADIUS, 3.0 * spacing)
    paint = cKDTree(bright[:, :2]).query_ball_point(bright[:, :2], radius, return_length=True, workers=-1)
    marks = mark_tree.query_ball_point(mark_xyz[:, :2], radius, return_length=True, workers=-1)
    return np.maximum(paint, 1).astype(np.float64), np.maximum(marks, 1).astype(np.float64)


def _mark_system_kernel(bright: np.ndarray, mark_xyz: np.ndarray, mark_tree: cKDTree,
                        transform: np.ndarray, gate: float, scale: float, mark_weight: float,
                        structure_weight: float, spacing: float | None = None,
                        densities: tuple[np.ndarray, np.ndarray] | None = None):
    """Like :func:`_mark_system`, by kernel correlation of the paint and the marks.

    Every paint point (scan frame) within ``gate`` of a mark is paired with *each* map
    mark sample within three kernel widths (``scale``); a pair weighs a Gaussian of its
    plan-view length over the local densities of its two samples (``densities``), its
    residual is its offset. Two samples of the same painted area then pair
    symmetrically: the offsets sum to zero at the true transform whatever the shapes
    (lines, dash ends, blocks) and the two samplings' densities, and a shift is pulled
    back by the dash ends and line edges in proportion to it.

    The centroid residual breaks that symmetry by normalising each paint point's pull
    by its own neighbour count: paint that samples exactly the mapped marks drifts
    (0.6 mm, 0.003 deg on the test's sparse street). Measured with this pairing
    (issue of the final stage's bias): marcel 6.75 cm (centroid 7.36), town 2.64 (3.08),
    ka 1.92 (1.99), multi 3.00 (3.38), the bench street 19 mm (20), but parking 1.91
    (1.29): not the default. The group's total weight is set as in :func:`_mark_system`.
    None when fewer than 30 paint points pair.
    """
    if spacing is None:
        spacing = _mark_spacing(mark_xyz, mark_tree)
    if densities is None:
        densities = _sample_densities(bright, mark_xyz, mark_tree, spacing)
    paint_density, mark_density = densities
    width = scale
    reach = 3.0 * width
    inv = np.linalg.inv(transform)
    b_map = bright @ inv[:3, :3].T + inv[:3, 3]
    d2, j2 = mark_tree.query(b_map[:, :2], k=_MARK_NEIGHBOURS, distance_upper_bound=max(gate, reach),
                             workers=-1)
    ok = np.flatnonzero(d2[:, 0] <= gate)
    if len(ok) < 30:
        return None
    d2, j2 = d2[ok], j2[ok]
    near = np.isfinite(d2) & (d2 <= reach)
    pair_b, pair_k = np.nonzero(near)
    rows = j2[pair_b, pair_k]
    # each sample stands for its share of the painted area: a Gaussian of the pair's
    # length over the local densities of both samples (overlapping mark polygons sample
    # their overlap twice; the scan's paint thins out with range)
    weight = np.exp(-0.5 * (d2[pair_b, pair_k] / width) ** 2) / (mark_density[rows] * paint_density[ok][pair_b])
    m = mark_xyz[rows] @ transform[:3, :3].T + transform[:3, 3]
    r2 = (m - bright[ok][pair_b])[:, :2]
    # the group's weight, as one robust pair per paint point would have it
    natural = float(_geman_mcclure(d2[:, 0], scale).sum())
    weight *= max(natural, mark_weight * structure_weight) / max(float(weight.sum()), 1e-12)
    return (*_plan_view_system(m, r2, weight), len(ok))
