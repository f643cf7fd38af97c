"""Per-point input features for the learners, all vectorised (numpy + scipy cKDTree).

A block of points is described on a pyramid of voxel grids (``scales``, e.g. 0.1, 0.4 and
1.6 m): level 0 keeps one point (the centroid) per fine voxel, each coarser level is the
voxel grid of the level below. Every level has its k nearest neighbours (one cKDTree
query) and eigen-features of those neighbourhoods; a level-0 point reads the coarser
levels' features through its parent chain. The context model uses the pyramid itself,
the per-point models only the features.

>>> rng = np.random.default_rng(0)
>>> xyz = np.c_[rng.uniform(0, 10, (2000, 2)), np.zeros(2000)]   # a flat floor
>>> p = build_pyramid(xyz, scales=(0.5, 2.0), k=8)
>>> len(p.levels), len(p.levels[1].xyz)
(2, 25)
>>> bool(p.levels[0].eigen["planarity"].mean() > 0.5), bool(p.levels[0].eigen["verticality"].max() < 1e-6)
(True, True)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from hdgis.errors import InputError
from hdgis.voxel import voxel_keys

#: Eigen-features of a neighbourhood, one column per scale.
EIGEN_FEATURES = ("linearity", "planarity", "scattering", "verticality")
#: Every feature name a configuration may list, and how many columns it adds
#: (``None``: one per scale).
FEATURES: dict[str, int | None] = {
    "xyz": 3, "intensity": 1, "return_number": 1, "number_of_returns": 1, "scan_angle": 1,
    "normals": 3, "height": 1, "top": 1, **{name: None for name in EIGEN_FEATURES},
}
#: Echoes per ground (2 m) or top (0.5 m) cell that the height features ignore at the
#: extreme: at least this many voxels, or those holding this share of the cell's echoes
#: (an isolated echo is a voxel of its own, so voxels over-count outliers). Real scans hold
#: multipath echoes under the road and dust above it, and one of them set the plain minimum
#: of a whole window (0.05 % of the held-out scan's points placed 0.5-5 m under it took the
#: shipped model's 9-class accuracy from 0.76 to 0.60).
OUTLIERS = (2, 0.02)
#: The LAS dimension each point attribute feature reads.
_DIMENSIONS = {"intensity": "intensity", "return_number": "return_number",
               "number_of_returns": "number_of_returns", "scan_angle": "scan_angle"}


@dataclass
class Level:
    """One voxel level: centroids relative to the block origin and their neighbourhoods."""

    xyz: np.ndarray                 # (M, 3) float32, metres from the block origin
    neighbours: np.ndarray          # (M, k) int64 indices into this level
    parent: np.ndarray              # (M,) index of the voxel of the next level (or zeros)
    eigen: dict[str, np.ndarray] = field(default_factory=dict)
    normals: np.ndarray | None = None


@dataclass
class Pyramid:
    """A block as a voxel pyramid; ``point_voxel`` maps each input point to its level-0 voxel."""

    levels: list[Level]
    point_voxel: np.ndarray


def voxelize(xyz: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Centroids of the occupied ``size`` voxels and each point's voxel index.

    The centroid (not the first point) keeps the result independent of point order.

    >>> c, inv = voxelize(np.array([[0.1, 0, 0], [0.3, 0, 0], [1.5, 0, 0]]), 1.0)
    >>> c[:, 0].round(2).tolist(), inv.tolist()
    ([0.2, 1.5], [0, 0, 1])
    """
    if not len(xyz):
        return np.zeros((0, 3)), np.zeros(0, np.int64)
    # voxels ordered lexicographically, as the shipped models were trained with
    _, inverse = np.unique(voxel_keys(np.floor(xyz / size).astype(np.int64)), return_inverse=True)
    inverse = inverse.reshape(-1)
    count = np.bincount(inverse).astype(np.float64)
    centroids = np.stack([np.bincount(inverse, xyz[:, i]) / count for i in range(3)], axis=1)
    return centroids, inverse


def knn(xyz: np.ndarray, k: int) -> np.ndarray:
    """(M, k) indices of each point's k nearest points (itself first; repeats when M < k)."""
    if len(xyz) == 0:
        return np.zeros((0, k), np.int64)
    _, idx = cKDTree(xyz).query(xyz, k=min(k, len(xyz)), workers=-1)
    idx = np.asarray(idx, dtype=np.int64).reshape(len(xyz), -1)
    if idx.shape[1] < k:  # a tiny block: repeat the farthest neighbour
        idx = np.concatenate([idx, np.repeat(idx[:, -1:], k - idx.shape[1], axis=1)], axis=1)
    return idx


def eigen_features(xyz: np.ndarray, neighbours: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Linearity, planarity, scattering, verticality and the (upward) normal of each neighbourhood.

    >>> xyz = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    >>> eigen, normal = eigen_features(xyz, np.tile(np.arange(4), (4, 1)))
    >>> round(float(eigen["planarity"][0]), 3), normal[0].round(3).tolist()
    (1.0, [0.0, 0.0, 1.0])
    """
    nb = xyz.astype(np.float32)[neighbours]                  # (M, k, 3)
    centred = nb - nb.mean(axis=1, keepdims=True)
    cov = np.matmul(centred.transpose(0, 2, 1), centred).astype(np.float64) / neighbours.shape[1]
    l1, l2, l3, normal = _eigen3(cov)
    l1, l2, l3 = (np.maximum(v, 0.0) for v in (l1, l2, l3))
    flat = l1 <= 1e-12
    safe = np.where(flat, 1.0, l1)
    normal = normal * np.where(normal[:, 2:3] < 0, -1.0, 1.0)  # orient up: the sign is arbitrary
    eigen = {
        "linearity": np.where(flat, 0.0, (l1 - l2) / safe),
        "planarity": np.where(flat, 0.0, (l2 - l3) / safe),
        "scattering": np.where(flat, 0.0, l3 / safe),
        "verticality": 1.0 - np.abs(normal[:, 2]),
    }
    return {k: v.astype(np.float32) for k, v in eigen.items()}, normal.astype(np.float32)


def _eigen3(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Eigenvalues (descending) of symmetric 3 x 3 matrices and the unit eigenvector of the
    smallest, in closed form (Smith 1961): ten times faster than a batched LAPACK eigh."""
    q = np.trace(a, axis1=1, axis2=2) / 3.0
    off = a[:, 0, 1] ** 2 + a[:, 0, 2] ** 2 + a[:, 1, 2] ** 2
    d = a - q[:, None, None] * np.eye(3)
    p = np.sqrt((d[:, 0, 0] ** 2 + d[:, 1, 1] ** 2 + d[:, 2, 2] ** 2 + 2.0 * off) / 6.0)
    ps = np.where(p > 0, p, 1.0)
    r = np.clip(np.linalg.det(d / ps[:, None, None]) / 2.0, -1.0, 1.0)
    phi = np.arccos(r) / 3.0
    e1 = q + 2.0 * p * np.cos(phi)
    e3 = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    e2 = 3.0 * q - e1 - e3
    # the null vector of (A - e3 I): the longest cross product of two of its rows
    m = a - e3[:, None, None] * np.eye(3)
    crosses = np.stack([np.cross(m[:, 0], m[:, 1]), np.cross(m[:, 0], m[:, 2]),
                        np.cross(m[:, 1], m[:, 2])], axis=1)            # (M, 3, 3)
    norms = np.linalg.norm(crosses, axis=2)
    best = np.argmax(norms, axis=1)
    vector = crosses[np.arange(len(a)), best]
    length = norms[np.arange(len(a)), best]
    degenerate = length < 1e-20  # isotropic or a line: any normal will do; take z
    vector = np.where(degenerate[:, None], np.array([0.0, 0.0, 1.0]),
                      vector / np.where(degenerate, 1.0, length)[:, None])
    return e1, e2, e3, vector


def build_pyramid(xyz: np.ndarray, scales: Sequence[float] = (0.1, 0.4, 1.6), k: int = 16) -> Pyramid:
    """The voxel pyramid of a block (``xyz`` relative to the block origin)."""
    if not scales or any(s <= 0 for s in scales) or list(scales) != sorted(scales):
        raise InputError(f"scales: expected increasing positive voxel sizes, got {list(scales)}")
    levels: list[Level] = []
    points, point_voxel = voxelize(np.asarray(xyz, np.float64), scales[0])
    for i, _ in enumerate(scales):
        neighbours = knn(points, k)
        eigen, normals = eigen_features(points, neighbours)
        if i + 1 < len(scales):
            coarser, parent = voxelize(points, scales[i + 1])
        else:
            coarser, parent = None, np.zeros(len(points), np.int64)
        levels.append(Level(points.astype(np.float32), neighbours, parent, eigen, normals))
        if coarser is not None:
            points = coarser
    return Pyramid(levels, point_voxel)


def _window(xy: np.ndarray, z: np.ndarray, cell: float, reduce: np.ufunc, fill: float,
            skip: int = 0, share: float = 0.0, weight: np.ndarray | None = None) -> np.ndarray:
    """Per point: ``reduce`` (np.minimum or np.maximum) of ``z`` over the 3 x 3 cells around it.

    ``skip`` > 0 takes in each cell the extreme after the ``skip`` most extreme points (or
    after those that hold ``share`` of the cell's ``weight``, e.g. the echoes of voxel
    centroids, where they are more), so that as many isolated outliers per cell (multipath echoes under the road, dust or birds
    above it) do not set the ground or the top of a whole window; a point whose window holds
    no cell of more than ``skip`` points falls back to the plain extreme.
    """
    ij = np.floor(xy / cell).astype(np.int64)
    ij -= ij.min(axis=0)
    shape = tuple(ij.max(axis=0) + 3)  # one empty cell of padding each side
    cells = (ij[:, 0] + 1, ij[:, 1] + 1)

    def windowed(grid: np.ndarray) -> np.ndarray:
        window = np.full_like(grid, fill)
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):  # nine shifted views, not a loop over points
                reduce(window, np.roll(np.roll(grid, di, axis=0), dj, axis=1), out=window)
        return window[cells]

    grid = np.full(shape, fill)
    reduce.at(grid, cells, z)
    plain = windowed(grid)
    if skip <= 0:
        return plain
    key = np.ravel_multi_index(cells, shape)
    order = np.lexsort((z if reduce is np.minimum else -z, key))  # by cell, extreme first
    sorted_key = key[order]
    starts = np.flatnonzero(np.r_[True, sorted_key[1:] != sorted_key[:-1]])
    counts = np.diff(np.r_[starts, len(order)])
    w = np.ones(len(z)) if weight is None else np.asarray(weight, np.float64)
    w_sorted = w[order]
    # per cell, how many of its most extreme entries hold at most ``share`` of its weight
    cum = np.cumsum(w_sorted)
    before = np.repeat(cum[starts] - w_sorted[starts], counts)
    total = np.repeat(np.add.reduceat(w_sorted, starts), counts)
    within = np.add.reduceat((cum - before <= share * total).astype(np.int64), starts)
    rank = np.maximum(skip, within)
    keep = counts > rank
    pick = order[starts[keep] + rank[keep]]
    robust = np.full(shape, fill)
    robust.flat[key[pick]] = z[pick]
    robust = windowed(robust)
    return np.where(np.isfinite(robust), robust, plain)


def height_above_ground(xyz: np.ndarray, cell: float = 2.0, skip: int = 0, share: float = 0.0,
                        weight: np.ndarray | None = None) -> np.ndarray:
    """Height of each point above the lowest point within about 1.5 cells (a 3 x 3 cell
    window); ``skip``, ``share``, ``weight``: the lowest points per cell ignored (outliers,
    see :func:`_window`).

    >>> xyz = np.array([[0.5, 0.5, 0.0], [0.6, 0.5, 0.0], [0.7, 0.5, 0.01], [0.8, 0.5, -3.0], [0.5, 0.6, 1.0]])
    >>> [height_above_ground(xyz, skip=s).astype(float).round(2).tolist() for s in (0, 1)]
    [[3.0, 3.0, 3.01, 0.0, 4.0], [0.0, 0.0, 0.01, -3.0, 1.0]]
    """
    if len(xyz) == 0:
        return np.zeros(0, np.float32)
    return (xyz[:, 2] - _window(xyz[:, :2], xyz[:, 2], cell, np.minimum, np.inf, skip, share, weight)).astype(np.float32)


def column_top(xyz: np.ndarray, cell: float = 0.5, ground_cell: float = 2.0, skip: int = 0,
               share: float = 0.0, weight: np.ndarray | None = None) -> np.ndarray:
    """Height above the local ground of the highest point within about 0.75 m of each point.

    It tells a 1 m fence from the foot of a 15 m façade, or a bollard from a lamp post,
    where the point's own height (both near the ground) cannot. ``skip``, ``share``,
    ``weight``: outliers per cell ignored at both ends (see :func:`_window`).

    >>> xyz = np.array([[0.1, 0.1, 0.0], [0.2, 0.1, 0.5], [0.2, 0.2, 9.0], [5.0, 5.0, 1.0], [5.1, 5.0, 0.0]])
    >>> column_top(xyz).tolist()
    [9.0, 9.0, 9.0, 1.0, 1.0]
    """
    if len(xyz) == 0:
        return np.zeros(0, np.float32)
    ground = _window(xyz[:, :2], xyz[:, 2], ground_cell, np.minimum, np.inf, skip, share, weight)
    top = _window(xyz[:, :2], xyz[:, 2], cell, np.maximum, -np.inf, skip, share, weight)
    return (top - ground).astype(np.float32)


def feature_columns(features: Sequence[str], scales: Sequence[float]) -> list[str]:
    """The name of every column that ``features`` produce, e.g. ``linearity@0.4``."""
    columns: list[str] = []
    for name in features:
        if name not in FEATURES:
            raise InputError(f"features: unknown feature {name!r} (have: {', '.join(FEATURES)})")
        width = FEATURES[name]
        if width is None:
            columns += [f"{name}@{s:g}" for s in scales]
        elif width == 1:
            columns.append(name)
        else:
            columns += [f"{name}.{axis}" for axis in "xyz"[:width]]
    return columns


def voxel_features(pyramid: Pyramid, dims: dict[str, np.ndarray], features: Sequence[str]) -> np.ndarray:
    """(M, C) float32 features of the level-0 voxels; point attributes are voxel means.

    ``dims`` holds per-input-point arrays (LAS dimension names). Intensity is divided by the
    block's median so that a scanner with another intensity scale reads the same.
    """
    levels = pyramid.levels
    base = levels[0]
    inverse = pyramid.point_voxel
    count = np.bincount(inverse, minlength=len(base.xyz)).astype(np.float64)

    def mean(values: np.ndarray) -> np.ndarray:
        return (np.bincount(inverse, np.asarray(values, np.float64), len(base.xyz)) / count).astype(np.float32)

    # chains of parents: the level-l voxel of each level-0 voxel
    chain = [np.arange(len(base.xyz))]
    for level in levels[:-1]:
        chain.append(level.parent[chain[-1]])
    out: list[np.ndarray] = []
    for name in features:
        if name == "xyz":
            out.append(base.xyz)
        elif name == "normals":
            out.append(base.normals)
        elif name == "height":
            out.append(height_above_ground(base.xyz, skip=OUTLIERS[0], share=OUTLIERS[1], weight=count)[:, None])
        elif name == "top":
            out.append(column_top(base.xyz, skip=OUTLIERS[0], share=OUTLIERS[1], weight=count)[:, None])
        elif name in EIGEN_FEATURES:
            out.append(np.stack([lv.eigen[name][c] for lv, c in zip(levels, chain)], axis=1))
        else:
            dim = _DIMENSIONS[name]
            if dim not in dims:
                raise InputError(f"feature {name!r} needs the LAS dimension {dim!r}, which the cloud lacks")
            raw = dims[dim]
            if name in ("return_number", "number_of_returns"):
                # every echo is at least return 1 of 1: files that write 0 (some simulators
                # and converters) must read as 1, not as an input the model never saw
                raw = np.maximum(raw, 1)
            values = mean(raw)
            if name == "intensity":
                values = np.log(np.maximum(values, 1.0) / max(float(np.median(values)), 1.0))
            elif name == "scan_angle":
                values = values * np.float32(0.006 / 90.0)  # LAS 1.4 units of 0.006 degree -> ~[-1, 1]
            out.append(values[:, None].astype(np.float32))
    return np.concatenate(out, axis=1) if out else np.zeros((len(base.xyz), 0), np.float32)
