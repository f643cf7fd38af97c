"""Map objects as the scan sees them: each off by its own offset and drawn at its own size.

Without paint, only the map's objects (signs, lights, poles, gantries) fix the position
along a street, and each is wrong in two ways the rigid fit must not take for its own:

- **Size.** A map draws a traffic light or sign as a box of nominal depth; the real one
  is a few centimetres deeper or thinner. Seen from both sides (a survey drives past
  it), every face's residual then has the same sign along its *outward* normal. With a
  robust kernel narrower than that offset, the true pose is an unstable equilibrium:
  the face that comes nearer gains weight, the other loses it, and the fit slides until
  one face matches. Measured on MarcelBruckner's survey with objects placed exactly
  (``map_error`` 0): the lights 3.5 cm smaller per face than the scan, one sign 6.9 cm
  thicker, and the fit ended 4.5 cm along the street from a start at the true pose.
  :func:`profile_dilation` gives every object a free dilation (a common offset along
  its outward normals) and removes it from the normal equations (Schur complement):
  an object seen from both sides still fixes its position, one seen from one side only
  gives no position along that side's normal beyond what its size allows.
- **Placement.** Each object is off by its own few centimetres. A kernel on the raw
  residuals is then mode-seeking across objects: the biggest object that agrees with
  the current pose keeps its weight, the others, a few kernel widths away, lose it, and
  the fit follows that one object's error. :func:`within_object` measures each point
  about its own object's fit (offset and dilation), so the kernel rejects clutter, not
  objects; how much each object counts is left to the random-effects shrinkage
  (:mod:`hdgis.register.shrinkage`).
"""

from __future__ import annotations

import numpy as np


#: Largest plan-view RMS radius (m) of an object given a dilation: a compact body (a
#: sign, light, pole, cabinet) has an outside, seen away from its centroid; along a
#: long wall or barrier the centroid lies beside the wall, the sign flips along it and
#: the "dilation" would take the heading the wall fixes.
COMPACT_RADIUS = 1.0


def outward_sign(points: np.ndarray, normals: np.ndarray, key: np.ndarray) -> np.ndarray:
    """+1 / -1 where a point's (unoriented) normal points away from / towards its
    object's plan-view centroid; 0 for key -1 (not an object) and for objects wider than
    :data:`COMPACT_RADIUS` (RMS plan radius).

    >>> pts = np.array([[1.0, 0, 0], [-1.0, 0, 0], [5.0, 5, 0]])
    >>> nrm = np.array([[1.0, 0, 0], [1.0, 0, 0], [0, 0, 1.0]])
    >>> outward_sign(pts, nrm, np.array([0, 0, -1])).tolist()
    [1.0, -1.0, 0.0]
    """
    obj = key >= 0
    out = np.zeros(len(key))
    if not obj.any():
        return out
    _, group = np.unique(key[obj], return_inverse=True)
    count = np.bincount(group)
    centre = np.stack([np.bincount(group, points[obj, i]) / count for i in range(2)], -1)
    offset = points[obj, :2] - centre[group]
    radius = np.sqrt(np.bincount(group, (offset ** 2).sum(axis=1)) / count)
    out[obj] = np.where(radius[group] <= COMPACT_RADIUS, np.sign(np.einsum("ij,ij->i", normals[obj, :2], offset)), 0.0)
    return out


def _design(normal: np.ndarray, sign: np.ndarray) -> np.ndarray:
    """Each point's regressors on its object's (offset x, offset y, dilation)."""
    return np.column_stack([normal[:, 0], normal[:, 1], sign])


def within_object(residual: np.ndarray, normal: np.ndarray, sign: np.ndarray, group: np.ndarray,
                  weight: np.ndarray) -> np.ndarray:
    """Point-to-plane residuals less their object's weighted least-squares fit of a plan
    offset and a dilation (``group``: object index 0..K-1 of each point, -1 for points
    of no object, which keep their residual).

    A box 3 cm smaller than the scan's and 2 cm off in x: nothing is left.

    >>> n = np.repeat([[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0]], 5, axis=0)
    >>> s = np.ones(len(n))                                      # all faces outward
    >>> r = n[:, 0] * 0.02 - 0.03 * s
    >>> bool(np.abs(within_object(r, n, s, np.zeros(len(n), int), np.ones(len(n)))).max() < 1e-6)
    True
    """
    out = residual.copy()
    obj = group >= 0
    if not obj.any():
        return out
    g, r, w = group[obj], residual[obj], weight[obj]
    x = _design(normal[obj], sign[obj])
    k = int(g.max()) + 1
    xtx = np.zeros((k, 3, 3))
    xty = np.zeros((k, 3))
    for a in range(3):
        xty[:, a] = np.bincount(g, w * x[:, a] * r, k)
        for b in range(3):
            xtx[:, a, b] = np.bincount(g, w * x[:, a] * x[:, b], k)
    # an object that observes one direction only leaves the others at zero, not undefined
    ridge = 1e-6 * (np.trace(xtx, axis1=1, axis2=2) + 1e-12)[:, None, None] * np.eye(3)
    solution = np.linalg.solve(xtx + ridge, xty[..., None])[..., 0]
    out[obj] = r - np.einsum("ij,ij->i", x, solution[g])
    return out


def profile_dilation(h: np.ndarray, g: np.ndarray, jac: np.ndarray, weight: np.ndarray,
                     residual: np.ndarray, sign: np.ndarray, group: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The normal equations ``(h, g)`` with each object's dilation solved for and
    eliminated (Schur complement of the per-object dilation, one unknown per object).

    A floor (z) and two opposite faces of one box facing x, both 3 cm out: the plain
    system moves the fit in x, the profiled one does not.

    >>> p = np.array([[1.0, 0, 0], [-1.0, 0, 0]] * 50 + [[0, 0, 0]] * 100)
    >>> n = np.array([[1.0, 0, 0], [-1.0, 0, 0]] * 50 + [[0, 0, 1.0]] * 100)
    >>> jac = np.hstack([np.cross(p, n), n])
    >>> r = np.r_[[-0.03] * 100, [0.0] * 100] + np.r_[[0.0, 0.02] * 50, [0.0] * 100]
    >>> s = np.r_[[1.0] * 100, [0.0] * 100]
    >>> grp = np.r_[[0] * 100, [-1] * 100]
    >>> w = np.ones(200)
    >>> h, g = (jac * w[:, None]).T @ jac, (jac * w[:, None]).T @ r
    >>> h2, g2 = profile_dilation(h, g, jac, w, r, s, grp)
    >>> x = -np.linalg.lstsq(h2, g2, rcond=None)[0]
    >>> round(float(x[3]), 4)   # the faces' mean offset (0.01 m), not the dilation's pull
    0.01
    """
    obj = (group >= 0) & (sign != 0)
    if not obj.any():
        return h, g
    k = int(group[obj].max()) + 1
    grp, ws = group[obj], (weight * sign)[obj]
    a = np.stack([np.bincount(grp, ws * jac[obj, i], k) for i in range(jac.shape[1])], -1)
    b = np.bincount(grp, ws * residual[obj], k)
    c = np.bincount(grp, (weight * sign * sign)[obj], k) + 1e-12
    return h - np.einsum("ki,kj->ij", a / c[:, None], a), g - (a * (b / c)[:, None]).sum(axis=0)
