"""How well the geometry alone pins x, y and heading, estimated from the scan.

A street without road marks is a corridor: façades, poles and kerbs fix the
across-street position, and along the street only the few surfaces that face along it
do (the ends of buildings, poles, a junction's corners), each off the map by its own
error. The fit's Hessian does not see that: its points' noise is a few centimetres
and there are thousands of them, so s^2 H^-1 promises millimetres (0.27 cm on the
sample town, which the geometry-only fit misses by 6.5 cm). What limits the fit is
how far each object is off the map, and the scan shows that by how much the solution
moves when an object is left out: :func:`object_jackknife` leaves each map object out
in turn (one linearised solve each) and takes the spread of the solutions, the
delete-one jackknife over objects. The long axis of its plan-view ellipse is the
direction the scan constrains least, and its length the standard error there.
"""

from __future__ import annotations

import math

import numpy as np


def object_jackknife(jac: np.ndarray, weight: np.ndarray, residual: np.ndarray,
                     key: np.ndarray) -> np.ndarray | None:
    """6x6 delete-one-object jackknife covariance of the weighted point-to-plane fit
    (rows of ``jac`` over (rotation vector, translation); ``key`` the map object of each
    row, -1 for the ground, which is never left out). None with fewer than 3 objects.

    >>> rng = np.random.default_rng(0)
    >>> n = np.repeat(np.eye(3), [4000, 400, 4000], axis=0)   # walls facing x, few facing y, a floor
    >>> p = rng.uniform(-20, 20, (len(n), 3))
    >>> key = np.where(n[:, 2] > 0, -1, rng.integers(0, 10, len(n)))
    >>> offset = rng.normal(0, 0.1, (10, 3))                    # each object 10 cm off
    >>> r = np.where(key >= 0, np.einsum("ij,ij->i", n, offset[key]), 0) + rng.normal(0, 0.01, len(n))
    >>> cov = object_jackknife(np.hstack([np.cross(p, n), n]), np.ones(len(n)), r, key)
    >>> bool(np.sqrt(cov[3, 3]) > 0.01), bool(np.sqrt(cov[5, 5]) < 0.001)   # x from 10 objects; z from the floor
    (True, True)
    """
    obj = key >= 0
    ids, group = np.unique(key[obj], return_inverse=True)
    if len(ids) < 3:
        return None
    wj = jac * weight[:, None]
    h = wj.T @ jac
    g = wj.T @ residual
    outer = (wj[obj][:, :, None] * jac[obj][:, None, :]).reshape(-1, 36)
    h_k = np.stack([np.bincount(group, outer[:, i], len(ids)) for i in range(36)], -1).reshape(-1, 6, 6)
    g_k = np.stack([np.bincount(group, wj[obj][:, i] * residual[obj], len(ids)) for i in range(6)], -1)
    damping = 1e-9 * np.trace(h) / 6.0 * np.eye(6)
    solutions = np.linalg.solve(h[None] - h_k + damping, -(g[None] - g_k)[..., None])[..., 0]
    spread = solutions - solutions.mean(axis=0)
    return (len(ids) - 1) / len(ids) * spread.T @ spread


def plan_view(cov: np.ndarray) -> dict:
    """The weakest plan-view direction of a 6x6 (rotation vector, translation)
    covariance: ``weak_xy`` (unit vector), ``weak_sd_m`` and ``strong_sd_m`` (standard
    errors along and across it at the frame's origin), ``heading_sd_deg``.

    >>> u = plan_view(np.diag([0, 0, 1e-8, 4e-4, 1e-6, 0]))
    >>> np.abs(u["weak_xy"]).round(3).tolist(), round(u["weak_sd_m"], 4), round(u["strong_sd_m"], 4)
    ([1.0, 0.0], 0.02, 0.001)
    """
    values, vectors = np.linalg.eigh(cov[3:5, 3:5])
    values = np.maximum(values, 0.0)
    return {"weak_xy": vectors[:, 1], "weak_sd_m": math.sqrt(values[1]), "strong_sd_m": math.sqrt(values[0]),
            "heading_sd_deg": math.degrees(math.sqrt(max(float(cov[2, 2]), 0.0)))}
