"""Labelled blocks of a point cloud: tiles with a margin, features, labels in a model's class set.

A cloud is cut into square tiles (``tile`` metres); a block is a tile plus ``margin``
metres of its neighbours, so that points near a tile edge see their context. Each point
lies in the core of exactly one tile, which is the tile that predicts it. Splits are by
tile, never by random points (neighbouring points would leak between the sets).

>>> xy = np.array([[0.5, 0.5], [1.5, 0.5], [1.9, 1.9], [5.0, 5.0]])
>>> [(core.tolist(), block.tolist()) for core, block in tiles(xy, tile=2.0, margin=0.6)]
[([0, 1, 2], [0, 1, 2]), ([3], [3])]
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from hdgis.catalog import Catalog, Remap
from hdgis.errors import InputError
from hdgis.lasio import PointCloud
from hdgis.learn.features import Pyramid, build_pyramid, voxel_features

#: Label of points that no loss or score counts (padding, the margin of a block).
IGNORE = -100


@dataclass
class Block:
    """One tile with its margin: the voxel pyramid, voxel features and labels."""

    origin: np.ndarray          # (3,) float64, subtracted from the coordinates
    pyramid: Pyramid
    features: np.ndarray        # (M, C) float32, one row per level-0 voxel
    labels: np.ndarray          # (M,) int64 model class ids; IGNORE outside the core
    points: np.ndarray          # indices into the source cloud of the block's points
    core: np.ndarray            # (len(points),) bool: the point is in this tile's core


def model_labels(cloud: PointCloud, label: str, remap: Remap, catalog: Catalog,
                 source: str = "cloud") -> np.ndarray:
    """The model class id of every point, from the dimension ``label`` (class ids, or
    ASPRS codes when it is ``classification``) through ``remap``."""
    if label not in cloud.dims:
        raise InputError(f"{source}: has no dimension {label!r} to learn from "
                         f"(has: {', '.join(sorted(cloud.dims))})")
    values = cloud.dims[label]
    if label == "classification":
        values = catalog.class_of_asprs(values)
    return remap(values)


def n_classes(remap: Remap) -> int:
    """Number of model classes of a remapping: its ids run from 0 (``default``) up."""
    return max([remap.default, *remap.by_class.values()]) + 1


def class_names(remap: Remap, other: str = "other") -> list[str]:
    """Model id -> class name; the default id is named ``other``."""
    names = [other] * n_classes(remap)
    for name, i in remap.by_class.items():
        names[i] = name
    return names


def tiles(xy: np.ndarray, tile: float, margin: float) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """For each occupied tile: the indices of its core points and of its block (core + margin).

    One sort of the points by tile; each block is gathered from the 3 x 3 tiles around its
    own (``margin`` must not exceed ``tile``), so the loop runs over tiles, not points.
    """
    if margin > tile:
        raise InputError(f"margin {margin} m exceeds the tile size {tile} m")
    if len(xy) == 0:
        return
    ij = np.floor(xy / tile).astype(np.int64)  # int64: a key of two tile indices needs it
    lo = ij.min(axis=0)
    ij -= lo
    width = int(ij[:, 1].max()) + 3
    key = (ij[:, 0] + 1) * width + ij[:, 1] + 1
    del ij
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    unique, starts = np.unique(sorted_key, return_index=True)
    ends = np.append(starts[1:], len(order))
    span = dict(zip(unique.tolist(), zip(starts.tolist(), ends.tolist())))
    for k in unique.tolist():
        s, e = span[k]
        core = order[s:e]
        parts = [order[span[n][0]:span[n][1]]
                 for n in (k + di * width + dj for di in (-1, 0, 1) for dj in (-1, 0, 1)) if n in span]
        candidates = np.concatenate(parts)
        i, j = k // width - 1 + lo[0], k % width - 1 + lo[1]
        box_lo = np.array([i, j]) * tile - margin
        box_hi = box_lo + tile + 2 * margin
        c = xy[candidates]
        inside = np.all((c >= box_lo) & (c < box_hi), axis=1)
        yield np.sort(core), np.sort(candidates[inside])


def make_block(xyz: np.ndarray, dims: dict[str, np.ndarray], points: np.ndarray, core: np.ndarray,
               features: Sequence[str], scales: Sequence[float], k: int,
               labels: np.ndarray | None = None) -> Block:
    """The block made of ``points`` (indices into ``xyz`` and ``dims``), of which ``core``
    (a mask) is scored.

    Voxel labels are the majority of their core points' labels (``IGNORE`` for a voxel of
    margin points only).
    """
    xyz = np.asarray(xyz[points], np.float64)
    origin = np.floor(xyz.min(axis=0)) if len(xyz) else np.zeros(3)
    pyramid = build_pyramid(xyz - origin, scales, k)
    dims = {name: values[points] for name, values in dims.items()}
    feats = voxel_features(pyramid, dims, features)
    m = len(pyramid.levels[0].xyz)
    voxel_labels = np.full(m, IGNORE, np.int64)
    if labels is not None:
        y = labels[points]
        c = int(y.max(initial=0)) + 1
        votes = np.bincount(pyramid.point_voxel[core] * c + y[core], minlength=m * c).reshape(m, c)
        has = votes.sum(axis=1) > 0
        voxel_labels[has] = votes[has].argmax(axis=1)
    return Block(origin, pyramid, feats, voxel_labels, points, core)


def cloud_blocks(cloud: PointCloud, features: Sequence[str], scales: Sequence[float], k: int,
                 tile: float, margin: float, labels: np.ndarray | None = None) -> list[Block]:
    """Every block of ``cloud``; each point is in the core of exactly one of them."""
    out = []
    for core_idx, block_idx in tiles(cloud.xyz[:, :2], tile, margin):
        core = np.isin(block_idx, core_idx, assume_unique=True)
        out.append(make_block(cloud.xyz, cloud.dims, block_idx, core, features, scales, k, labels))
    return out


def split_blocks(blocks: Sequence[Block], fraction: float, seed: int) -> tuple[list[Block], list[Block]]:
    """Blocks (whole tiles) drawn at random for validation, the rest for training."""
    rng = np.random.default_rng(seed)
    n_val = int(round(fraction * len(blocks)))
    if 0 < fraction and len(blocks) > 1:
        n_val = min(max(n_val, 1), len(blocks) - 1)
    chosen = set(rng.permutation(len(blocks))[:n_val].tolist())
    return ([b for i, b in enumerate(blocks) if i not in chosen],
            [b for i, b in enumerate(blocks) if i in chosen])


def thesis_batch(blocks: Sequence[Block], n_points: int, columns: Sequence[int],
                 rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The thesis' Algorithm 1: downsample each block to ``n_points``, normalise by its mean
    and std, pad to the longest, and collate to ``[B, N_max, d]`` (labels padded IGNORE).

    >>> from hdgis.learn.features import build_pyramid
    >>> p = build_pyramid(np.random.default_rng(0).uniform(0, 5, (300, 3)), (0.5,), 4)
    >>> m = len(p.levels[0].xyz)
    >>> b = Block(np.zeros(3), p, p.levels[0].xyz, np.zeros(m, np.int64), np.arange(300), np.ones(300, bool))
    >>> x, y = thesis_batch([b], 64, [0, 1, 2], np.random.default_rng(0))
    >>> x.shape, y.shape, bool(abs(x[0, :, 0].mean()) < 1e-5)
    ((1, 64, 3), (1, 64), True)
    """
    xs, ys = [], []
    for b in blocks:
        keep = np.flatnonzero(b.labels != IGNORE)
        if len(keep) > n_points:
            keep = np.sort(rng.choice(keep, n_points, replace=False))
        x = b.features[keep][:, columns].astype(np.float32)
        x = (x - x.mean(axis=0)) / np.maximum(x.std(axis=0), 1e-6)
        xs.append(x)
        ys.append(b.labels[keep])
    n_max = max((len(x) for x in xs), default=0)
    X = np.zeros((len(xs), n_max, len(columns)), np.float32)
    Y = np.full((len(xs), n_max), IGNORE, np.int64)
    for i, (x, y) in enumerate(zip(xs, ys)):  # one copy per block
        X[i, :len(x)], Y[i, :len(y)] = x, y
    return X, Y
