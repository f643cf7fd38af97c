"""The algorithms behind the native stages, on plain arrays (no pipeline, no options).

:mod:`hdgis.pdal.stages` wires them to PDAL's stage names, options and metadata; here
they follow PDAL 2.10's semantics (see that module's docstring) and can be called
directly:

>>> import numpy as np
>>> xyz = np.random.default_rng(0).normal(size=(200, 3))
>>> moved = apply_matrix(xyz, np.array([[1, 0, 0, 0.3], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
>>> np.round(icp(moved, xyz).composed[:3, 3], 6).tolist()
[0.3, 0.0, 0.0]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from hdgis._budget import check_memory
from hdgis.errors import RegistrationError
from hdgis.voxel import voxel_keys


def voxel_groups(xyz: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(voxel index (N,3) of each point, group of each point, lower corner), PDAL-style.

    Voxels count from the view's minimum corner, truncating; groups are
    numbered in (Y, X, Z) voxel order, the order PDAL's std::map of
    (row, column, depth) visits them.
    """
    corner = xyz.min(axis=0)
    index = np.trunc((xyz - corner) / cell).astype(np.int64)
    _, group = np.unique(voxel_keys(index[:, [1, 0, 2]]), return_inverse=True)
    return index, group.ravel(), corner


def first_per_group(group: np.ndarray, score: np.ndarray) -> np.ndarray:
    """Per group, the point with the lowest score (lowest index on ties), group order."""
    order = np.lexsort((score, group))  # stable: equal scores keep index order
    first = np.ones(len(order), bool)
    first[1:] = group[order][1:] != group[order][:-1]
    return order[first]


def umeyama(source: np.ndarray, target: np.ndarray, with_scale: bool = False) -> np.ndarray:
    """The similarity (4, 4) that maps ``source`` onto ``target`` in least squares.

    Umeyama (1991), as Eigen::umeyama computes it (reflection-corrected SVD).
    """
    mean_s, mean_t = source.mean(axis=0), target.mean(axis=0)
    s, t = source - mean_s, target - mean_t
    sigma = t.T @ s / len(source)
    u, singular, vt = np.linalg.svd(sigma)
    d = np.ones(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        d[2] = -1
    rotation = (u * d) @ vt
    scale = 1.0
    if with_scale:
        variance = (s ** 2).sum() / len(source)
        scale = float(singular @ d / variance)
    out = np.eye(4)
    out[:3, :3] = scale * rotation
    out[:3, 3] = mean_t - scale * rotation @ mean_s
    return out


@dataclass(frozen=True)
class IcpResult:
    """filters.icp's outcome: transforms in PDAL's conventions."""

    transform: np.ndarray   # in the frame demeaned by the fixed centroid
    composed: np.ndarray    # in the input coordinates
    centroid: np.ndarray
    converged: bool
    fitness: float          # mean NN distance of the moved cloud (m), PDAL 2.10's "fitness"
    iterations: int


class NearestCache:
    """Exact nearest neighbours of a cloud that moves a little between queries.

    ICP asks for the nearest fixed point of every moving point once per
    iteration, while the points move by millimetres. Each point keeps the ``k``
    nearest fixed points of the position it was last looked up at (``d1`` the
    nearest distance, ``dk`` the k-th). After a move by ``delta`` no other fixed
    point can be nearer than a candidate while ``d1 + 2 delta < dk`` (triangle
    inequality), so only the points that moved farther are looked up in the tree
    again; the rest choose among their candidates. The answer is the tree's
    (same neighbour, same distance up to the last bit; exact ties aside).

    >>> rng = np.random.default_rng(1)
    >>> fixed, moving = rng.uniform(size=(500, 3)), rng.uniform(size=(200, 3))
    >>> cache, tree = NearestCache(fixed), cKDTree(fixed)
    >>> d, i = cache.query(moving + 0.001)
    >>> bool(np.array_equal(i, tree.query(moving + 0.001)[1]))
    True
    """

    #: Candidates kept per point: more lets points move farther before a new lookup.
    K = 16
    _MARGIN = 1e-9  # m: rounding allowance in the inequality

    def __init__(self, fixed: np.ndarray, tree: cKDTree | None = None) -> None:
        self.fixed = np.ascontiguousarray(fixed, float)
        self.tree = tree if tree is not None else cKDTree(self.fixed)
        self.k = min(self.K, len(self.fixed))
        self.anchor: np.ndarray | None = None  # (N, 3) where each point was last looked up
        # per point: the candidates' indices and their x, y, z (N, k each, contiguous)
        self.candidates = self.xyz = self.slack = None

    def _moved(self, points: np.ndarray, rows: np.ndarray | slice = slice(None)) -> np.ndarray:
        return np.sqrt(((points[rows] - self.anchor[rows]) ** 2).sum(axis=1))

    def _lookup(self, points: np.ndarray, rows: np.ndarray | slice) -> None:
        distance, index = self.tree.query(points[rows], k=self.k, workers=-1)
        distance, index = distance.reshape(len(distance), -1), index.reshape(len(index), -1)
        self.anchor[rows] = points[rows]
        self.candidates[rows] = index
        for axis in range(3):
            self.xyz[axis][rows] = self.fixed[index, axis]
        # with every fixed point a candidate no other can be nearer
        far = distance[:, -1] if self.k < len(self.fixed) else np.inf
        self.slack[rows] = (far - distance[:, 0] - self._MARGIN) / 2.0

    def query(self, points: np.ndarray, ahead: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Distance to and index of the nearest fixed point of each of ``points`` (N, 3).

        ``ahead`` (N, 3), optional, is where the points are expected to go next:
        points looked up again are anchored there when that still covers where
        they are now, so that they stay valid for longer. It affects only how
        often the tree is asked, never the answer.
        """
        n = len(points)
        if self.anchor is None or len(self.anchor) != n:
            self.anchor = np.empty((n, 3))
            self.candidates = np.empty((n, self.k), np.intp)
            self.xyz = np.empty((3, n, self.k))
            self.slack = np.empty(n)
            self._lookup(points, slice(None))
        else:
            stale = np.flatnonzero(self._moved(points) >= self.slack)
            if len(stale) and ahead is not None:
                # no farther ahead than half the old reach, so the new one likely covers both
                go = ahead[stale]
                length = np.sqrt((go ** 2).sum(axis=1))
                go *= (np.minimum(length, 0.5 * self.slack[stale]) / np.maximum(length, 1e-300))[:, None]
                target = points.copy()
                target[stale] += go
                self._lookup(target, stale)
                stale = stale[self._moved(points, stale) >= self.slack[stale]]
            if len(stale):
                self._lookup(points, stale)
        # squared distances to the candidates, summed over x, y, z in the tree's order
        squared = np.subtract(self.xyz[0], points[:, :1])
        np.square(squared, out=squared)
        for axis in (1, 2):
            part = np.subtract(self.xyz[axis], points[:, axis:axis + 1])
            squared += np.square(part, out=part)
        best = squared.argmin(axis=1)
        rows = np.arange(n)
        return np.sqrt(squared[rows, best]), self.candidates[rows, best]


def _ahead(current: np.ndarray, previous: np.ndarray | None, steps: list[float]) -> np.ndarray | None:
    """Where ICP is expected to carry the points after this iteration, from its last two steps.

    ICP's steps shrink about geometrically (ratio r), so what remains of the
    last step's motion is about r / (1 - r) times it; half of that is where
    a lookup serves the longest. Only a hint for :class:`NearestCache`.
    """
    if previous is None or len(steps) < 2 or steps[-2] <= 0:
        return None
    ratio = min(steps[-1] / steps[-2], 0.95)
    return (current - previous) * (0.5 * ratio / (1.0 - ratio))


def icp(fixed: np.ndarray, moving: np.ndarray, *, max_iter: int = 100, rt: float = 0.99999,
        tt: float = 9e-8, mse_abs: float = 1e-12, max_similar: int = 0,
        max_dist: float | None = None, init: np.ndarray | None = None,
        scale: bool = False) -> IcpResult:
    """PDAL 2.10's filters.icp on two (N, 3) arrays; see the module docstring."""
    centroid = fixed.mean(axis=0)
    fixed_c, moving_c = fixed - centroid, moving - centroid
    nearest_of = NearestCache(fixed_c)
    final = np.eye(4) if init is None else init.copy()
    previous_mse, similar, converged, iteration = 0.0, 0, False, 0
    previous, steps = None, []
    for iteration in range(max_iter):
        current = moving_c @ final[:3, :3].T + final[:3, 3]
        distance, nearest = nearest_of.query(current, _ahead(current, previous, steps))
        previous = current
        keep = distance <= max_dist if max_dist is not None else np.ones(len(current), bool)
        if not keep.any():
            raise RegistrationError(f"filters.icp: no moving point lies within max_dist "
                                    f"{max_dist} of the fixed cloud (iteration {iteration + 1})")
        mse = float(distance[keep].mean())
        step = umeyama(current[keep], fixed_c[nearest[keep]], scale)
        final = final @ step
        steps.append(float(np.linalg.norm(step[:3, 3])))
        cos_angle = 0.5 * (np.trace(step[:3, :3]) - 1)
        translation_sqr = float(step[:3, 3] @ step[:3, 3])
        is_similar = False
        if abs(mse - previous_mse) < mse_abs:
            if similar >= max_similar:
                converged = True
                break
            is_similar = True
        if cos_angle >= rt and translation_sqr <= tt:
            if similar >= max_similar:
                converged = True
                break
            is_similar = True
        similar = similar + 1 if is_similar else 0
        previous_mse = mse
    moved_c = moving_c @ final[:3, :3].T + final[:3, 3]
    fitness = float(nearest_of.query(moved_c)[0].mean())
    pre, post = np.eye(4), np.eye(4)
    pre[:3, 3], post[:3, 3] = -centroid, centroid
    return IcpResult(final, post @ final @ pre, centroid, converged, fitness, iteration + 1)


def format_matrix(matrix: np.ndarray) -> str:
    """Eigen's FullPrecision metadata format: rows on lines, columns by spaces."""
    matrix = np.atleast_2d(matrix)
    return "\n".join(" ".join(f"{v:.15g}" for v in row) for row in matrix)


def parse_matrix(text: str) -> np.ndarray:
    """Inverse of :func:`format_matrix` (reads PDAL's ``composed``/``transform``)."""
    rows = [[float(v) for v in line.split()] for line in text.strip().splitlines()]
    return np.array(rows)


def majority_vote(labels: np.ndarray, valid: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Row-wise most frequent value (smallest on ties) and its count, vectorised.

    >>> v, c = majority_vote(np.array([[2, 1, 2], [3, 1, 1], [5, 4, 6]]))
    >>> v.tolist(), c.tolist()
    ([2, 1, 4], [2, 2, 1])
    """
    labels = np.asarray(labels, np.int64)
    if valid is None:
        valid = np.ones(labels.shape, bool)
    sentinel = np.iinfo(np.int64).max
    work = np.where(valid, labels, sentinel)
    order = np.sort(work, axis=1)
    counts = (order[:, :, None] == order[:, None, :]).sum(axis=2)
    counts[order == sentinel] = 0
    best = counts.argmax(axis=1)  # sorted ascending: the first maximum is the smallest value
    rows = np.arange(len(labels))
    return order[rows, best], counts[rows, best]


def apply_matrix(xyz: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """Apply a 4x4 homography to (N, 3) points (dividing by w when it is not 1)."""
    homogeneous = np.column_stack([xyz, np.ones(len(xyz))]) @ matrix.T
    w = homogeneous[:, 3:4]
    return homogeneous[:, :3] if np.all(w == 1) else homogeneous[:, :3] / w


def normals(xyz: np.ndarray, knn: int = 8, viewpoint: np.ndarray | None = None,
            always_up: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """PDAL's filters.normal: (N, 3) normals and curvature λ0/Σλ of the knn neighbourhood."""
    k = min(knn, len(xyz))
    # distances, indices, the neighbourhood and its centred copy: 64 bytes per neighbour
    check_memory(64.0 * len(xyz) * k, f"filters.normal: knn {knn} over {len(xyz):,} points")
    _, nearest = cKDTree(xyz).query(xyz, k=k)
    neighbourhood = xyz[nearest.reshape(len(xyz), k)]
    centred = neighbourhood - neighbourhood.mean(axis=1, keepdims=True)
    covariance = np.einsum("nki,nkj->nij", centred, centred) / max(k - 1, 1)
    eigenvalues, eigenvectors = np.linalg.eigh(covariance)
    normal = eigenvectors[:, :, 0]
    if viewpoint is not None:
        flip = ((viewpoint - xyz) * normal).sum(axis=1) < 0
        normal[flip] *= -1
    elif always_up:
        normal[normal[:, 2] < 0] *= -1
    total = eigenvalues.sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        curvature = np.where(total != 0, np.abs(eigenvalues[:, 0] / total), 0.0)
    return normal, curvature
