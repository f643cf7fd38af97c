"""How much each map object counts in the final stage: as much as its own misplacement allows.

Every built object of a map (a façade, pole, sign, gantry) is off the real world by its
own error, typically centimetres to decimetres; its points are off together. Counted
point by point, a 5,000-point wall then knows the registration 60 times better than an
80-point pole, and a few dozen objects outweigh the road marks, whose paint is surveyed
with the lanes. The structures' pull along a straight road (MarcelBruckner's, 36 objects)
left it 2.4 cm off where the same survey with objects placed exactly is 0.6 cm off.

So the objects are treated as what they are, a random-effects sample: object k's points
measure its position with noise sigma^2 / W_k (W_k its points' total weight), and the
object itself is off by an error of variance tau^2. Both are estimated from the scan at
each iteration: sigma^2 from the objects' residuals about their own offsets, tau^2 from
the spread of the objects' plan-view offsets less their noise. Object k's weights are
scaled by 1 / (1 + W_k tau^2 / sigma^2): a small object keeps its natural weight, a big
one counts at most sigma^2 / tau^2 points, whatever its size. Where the objects agree
(tau about 0), no object still counts for more than the median object.
"""

from __future__ import annotations

import numpy as np

#: Plan-view directions an object is said to observe: eigenvalues of its normals'
#: scatter at least this share of its largest (a façade observes one, a pole two).
_OBSERVED = 0.25


def shrink_objects(weight: np.ndarray, residual: np.ndarray, normal: np.ndarray,
                   key: np.ndarray, spread: float | None = None,
                   keep_total: bool = False) -> tuple[np.ndarray, dict]:
    """Weights of the objects' points (``key`` >= 0) shrunk by each object's error.

    ``residual`` and ``normal`` are the points' point-to-plane residuals and unit normals;
    key -1 (ground, not an object) keeps its weights. ``spread`` (tau, m) is used as
    given when given: a tight correspondence gate hides the objects that are off by
    more than it, so the final stage measures tau at its widest gate and keeps it.
    With ``keep_total`` the objects' total is kept at what the median cap alone gives:
    the spread then decides how the objects share their say, not how much they have
    against the ground (a fit without road marks, where the objects alone fix x, y
    and heading and the ground's slopes must not). Returns the weights and the
    estimates (``object_noise_m`` sigma, ``object_spread_m`` tau).

    A 40 m wall 4 cm off and 20 exactly placed poles: the wall then counts about as
    much as one pole, not 60 of them.

    >>> rng = np.random.default_rng(0)
    >>> wall = np.tile([1.0, 0, 0], (5000, 1))
    >>> turn = rng.uniform(0, 2 * np.pi, 1600)
    >>> poles = np.column_stack([np.cos(turn), np.sin(turn), np.zeros(1600)])
    >>> normal = np.vstack([wall, poles])
    >>> key = np.r_[np.zeros(5000), np.repeat(np.arange(1, 21), 80)].astype(int)
    >>> residual = rng.normal(0, 0.01, 6600) + np.r_[np.full(5000, 0.04), np.zeros(1600)]
    >>> w, info = shrink_objects(np.ones(6600), residual, normal, key)
    >>> bool(w[:5000].sum() < 2 * w[5000:5080].sum())
    True
    """
    obj = np.flatnonzero(key >= 0)
    info = {"object_noise_m": None, "object_spread_m": None}
    if len(obj) == 0:
        return weight, info
    ids, group = np.unique(key[obj], return_inverse=True)
    count = len(ids)
    w, r = weight[obj], residual[obj]
    nx, ny = normal[obj, 0], normal[obj, 1]

    def per_object(values):
        return np.bincount(group, weights=values, minlength=count)

    total = per_object(w)
    a = np.stack([np.stack([per_object(w * nx * nx), per_object(w * nx * ny)], -1),
                  np.stack([per_object(w * nx * ny), per_object(w * ny * ny)], -1)], -2)
    b = np.stack([per_object(w * nx * r), per_object(w * ny * r)], -1)
    values, vectors = np.linalg.eigh(a)  # ascending, per object
    observed = values >= _OBSERVED * values[:, 1:]
    safe = np.where(observed, values, 1.0)
    along = np.einsum("kij,ki->kj", vectors, b) / safe  # offset along each eigenvector
    offset = np.einsum("kij,kj->ki", vectors, np.where(observed, along, 0.0))
    within = r - (nx * offset[group, 0] + ny * offset[group, 1])
    own = per_object(w * within ** 2) / np.maximum(total, 1e-12)  # each object's noise
    sigma2 = float(np.sum(w * within ** 2) / max(float(w.sum()), 1e-12))
    components = along[observed]
    if len(components) < 3 or sigma2 <= 0:
        tau2 = 0.0  # too few objects to tell their spread
    elif spread is None:
        # the offsets' spread less their own noise; the median (of chi^2_1: 0.455 tau^2)
        # so that a few objects the real world lacks or moved far do not set it
        noise = np.broadcast_to(own[:, None], values.shape)[observed] / values[observed]
        tau2 = float(np.median(components ** 2 - noise)) / 0.455
    else:
        tau2 = spread ** 2
    info = {"object_noise_m": round(float(np.sqrt(sigma2)), 4),
            "object_spread_m": round(float(np.sqrt(max(tau2, 0.0))), 4)}
    # and, whatever the spread, no object outweighs the median object (one gantry's
    # error must not become the fit's even where the others agree)
    factor = np.minimum(1.0, np.median(total) / np.maximum(total, 1e-12))
    if tau2 > 0:
        capped = float(np.sum(total * factor))
        factor = np.minimum(factor, 1.0 / (1.0 + total * tau2 / sigma2))
        if keep_total:
            factor *= capped / max(float(np.sum(total * factor)), 1e-12)
    out = weight.copy()
    out[obj] = w * factor[group]
    return out, info
