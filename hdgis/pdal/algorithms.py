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
    nearest distance, ``dk`` the k-th): after a move by ``delta`` no other fixed
    point can be nearer than a candidate while ``d1 + 2 delta < dk`` (triangle
    inequality), so only the points that moved farther are looked up in the tree
    again. Among the candidates, the best one where the point was last ranked
    them (distance ``e1``, the runner-up ``e2``) stays the best while the point
    has moved less than ``(e2 - e1) / 2`` from there: most points need one
    distance per query, not ``k``. The answer is the tree's (same neighbour, same
    distance up to the last bit; exact ties aside).

    >>> rng = np.random.default_rng(1)
    >>> fixed, moving = rng.uniform(size=(500, 3)), rng.uniform(size=(200, 3))
    >>> cache, tree = NearestCache(fixed), cKDTree(fixed)
    >>> d, i = cache.query(moving + 0.001)
    >>> bool(np.array_equal(i, tree.query(moving + 0.001)[1]))
    True
    """

    #: Candidates kept per point: more lets points move farther before a new lookup.
    K = 12
    _MARGIN = 1e-9  # m: rounding allowance in the inequalities
    _THREADED_LOOKUP = 20_000  # points: fewer are looked up in this thread (threads cost more)

    def __init__(self, fixed: np.ndarray, tree: cKDTree | None = None) -> None:
        self.fixed = np.ascontiguousarray(fixed, float)
        self._columns = [np.ascontiguousarray(self.fixed[:, axis]) for axis in range(3)]
        self.tree = tree if tree is not None else cKDTree(self.fixed)
        self.k = min(self.K, len(self.fixed))
        self.anchor: np.ndarray | None = None  # (N, 3) where each point was last looked up
        # per point: the candidates' indices and their x, y, z (N, k each, contiguous),
        # with the reach of the lookup (slack); the best candidate (index, x, y, z) where
        # the point last ranked them (ranked_at) and how far it may go from there (lead)
        self.candidates = self.xyz = self.slack = None
        self.best = self.best_xyz = self.ranked_at = self.lead = None
        self._visit: np.ndarray | None = None  # each point's place in the order of lookups

    @staticmethod
    def _distance(points: np.ndarray, anchor: np.ndarray, rows: np.ndarray | slice = slice(None)) -> np.ndarray:
        return np.sqrt(((points[rows] - anchor[rows]) ** 2).sum(axis=1))

    def _lookup(self, points: np.ndarray, rows: np.ndarray | slice) -> None:
        query = points[rows]
        # The tree is walked about twice as fast for points that follow each other in
        # space (its nodes stay in cache): ask in the order of the points' first positions.
        order = np.argsort(self._visit[rows], kind="stable")
        workers = -1 if len(query) >= self._THREADED_LOOKUP else 1
        distance, index = np.empty((len(query), self.k)), np.empty((len(query), self.k), np.intp)
        found = self.tree.query(query[order], k=self.k, workers=workers)
        distance[order], index[order] = (a.reshape(len(query), -1) for a in found)
        self.anchor[rows] = query
        self.ranked_at[rows] = query
        self.candidates[rows] = index
        self.best[rows] = index[:, 0]
        for axis in range(3):
            coordinate = self._columns[axis][index]
            self.xyz[axis][rows] = coordinate
            self.best_xyz[axis][rows] = coordinate[:, 0]
        # with every fixed point a candidate no other can be nearer
        far = distance[:, -1] if self.k < len(self.fixed) else np.inf
        self.slack[rows] = (far - distance[:, 0] - self._MARGIN) / 2.0
        second = distance[:, 1] if self.k > 1 else np.inf
        self.lead[rows] = (second - distance[:, 0] - self._MARGIN) / 2.0

    def _rank(self, points: np.ndarray, rows: np.ndarray) -> None:
        """Choose again among the candidates of ``rows``, at ``points``."""
        squared = _squared_distance(self.xyz[:, rows], points[rows])
        best = squared.argmin(axis=1)
        self.best[rows] = self.candidates[rows, best]
        for axis in range(3):
            self.best_xyz[axis][rows] = self.xyz[axis][rows, best]
        self.ranked_at[rows] = points[rows]
        if self.k > 1:
            two = np.sqrt(np.partition(squared, 1, axis=1)[:, :2])
            self.lead[rows] = (two[:, 1] - two[:, 0] - self._MARGIN) / 2.0
        else:
            self.lead[rows] = np.inf

    def query(self, points: np.ndarray, ahead: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Distance to and index of the nearest fixed point of each of ``points`` (N, 3).

        ``ahead`` (N, 3), optional, is where the points are expected to go next:
        points looked up again are anchored there when that still covers where
        they are now, so that they stay valid for longer. It affects only how
        often the tree is asked, never the answer.
        """
        n = len(points)
        if self.anchor is None or len(self.anchor) != n:
            self.anchor, self.ranked_at = np.empty((n, 3)), np.empty((n, 3))
            self.candidates = np.empty((n, self.k), np.intp)
            self.xyz, self.best_xyz = np.empty((3, n, self.k)), np.empty((3, n))
            self.best = np.empty(n, np.intp)
            self.slack, self.lead = np.empty(n), np.empty(n)
            self._visit = np.empty(n, np.intp)
            self._visit[_spatial_order(points)] = np.arange(n)
            self._lookup(points, slice(None))
        else:
            stale = np.flatnonzero(self._distance(points, self.anchor) >= self.slack)
            if len(stale) and ahead is not None:
                # no farther ahead than half the old reach, so the new one likely covers both
                go = ahead[stale]
                length = np.sqrt((go ** 2).sum(axis=1))
                go *= (np.minimum(length, 0.5 * self.slack[stale]) / np.maximum(length, 1e-300))[:, None]
                target = points.copy()
                target[stale] += go
                self._lookup(target, stale)
                stale = stale[self._distance(points, self.anchor, stale) >= self.slack[stale]]
            if len(stale):
                self._lookup(points, stale)
        rank = np.flatnonzero(self._distance(points, self.ranked_at) >= self.lead)
        if len(rank):
            self._rank(points, rank)
        # squared distances to the best candidates, summed over x, y, z in the tree's order
        return np.sqrt(_squared_distance(self.best_xyz, points)), self.best.copy()


def _spatial_order(points: np.ndarray, cell: float = 2.0) -> np.ndarray:
    """An order of ``points`` that visits them strip by strip (``cell`` wide in x, by cell in y)."""
    low = points[:, :2].min(axis=0) if len(points) else np.zeros(2)
    cells = np.floor((points[:, :2] - low) / cell)
    return np.lexsort((cells[:, 1], cells[:, 0]))


def _squared_distance(candidates: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``candidates`` (3, N[, k]) minus ``points`` (N, 3), squared and summed as x, y, z."""
    shape = (-1,) + (1,) * (candidates.ndim - 2)
    squared = np.subtract(candidates[0], points[:, 0].reshape(shape))
    np.square(squared, out=squared)
    for axis in (1, 2):
        part = np.subtract(candidates[axis], points[:, axis].reshape(shape))
        squared += np.square(part, out=part)
    return squared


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
        keep = distance <= max_dist if max_dist is not None else None
        if keep is not None and not keep.any():
            raise RegistrationError(f"filters.icp: no moving point lies within max_dist "
                                    f"{max_dist} of the fixed cloud (iteration {iteration + 1})")
        if keep is not None and not keep.all():
            distance, current_kept, nearest = distance[keep], current[keep], nearest[keep]
        else:  # every point counts: no copies
            current_kept = current
        mse = float(distance.mean())
        step = umeyama(current_kept, fixed_c[nearest], scale)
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
