"""Ground relief: kerb steps and the feet of things standing on the ground.

The 2D overlay decides ground classes by the triangle a point falls in and its height
above that triangle's plane. Two kinds of points break that rule on real scans:

- **Steps.** A kerb's vertical face stands on the lane boundary; with centimetres of
  horizontal noise half of its points fall in the road's polygon, a few centimetres above
  the road, and the other half in the kerb's polygon, below its top. Maps drawn level with
  the road put the whole kerb too low. Points of a step belong to the raised lane.
- **Feet.** The bottom of a car, a pedestrian, a barrier or a wall lies within the ground
  tolerance of the surface it stands on. A ground point a little above the local ground
  with something standing right above it is the bottom of that thing, not the ground.

Heights are measured against the *local* ground: the mean height of the ground points on
the same side of the kerb in a ``relief_cell`` square, so that the map's own height error (drift of
centimetres over tens of metres) does not look like a step. Everything here works on
hashed grid cells (sorted integer keys), not per-point Python.
"""

from __future__ import annotations

import numpy as np

from hdgis.catalog import UNKNOWN
from hdgis.transfer.config import TransferConfig


def local_height(xy: np.ndarray, height: np.ndarray, label: np.ndarray, raised: np.ndarray,
                 cell: float, tolerance: float) -> np.ndarray:
    """``height`` minus the mean height, in the same cell, of the ground points on the same
    side of the kerb (raised lanes, or lanes and marks together; NaN where ``height`` is).

    Not per class: where a narrow class (an edge line) runs along a kerb, the kerb face's
    points outnumber the paint's in its polygon and would lift its mean."""
    out = height.copy()
    labelled = np.flatnonzero(label != UNKNOWN)
    h = height[labelled]
    ground = np.isfinite(h) & (np.abs(h) <= tolerance)
    if not ground.any():
        return out
    side = np.isin(label[labelled], raised).astype(np.int16)
    inverse, bins = _cell_class_bins(xy[labelled], side, cell)
    sums = np.bincount(inverse[ground], weights=h[ground], minlength=bins)
    counts = np.bincount(inverse[ground], minlength=bins)
    offset = np.where(counts > 0, sums / np.maximum(counts, 1), 0.0)
    out[labelled] = h - offset[inverse]
    return out


def ground_offset(xy: np.ndarray, height: np.ndarray, where: np.ndarray, cell: float, window: float,
                  tolerance: float, min_points: int = 5, quantile: float = 0.2) -> np.ndarray:
    """Per point of ``where`` (a mask), how far the scan's ground lies above the map's in
    its ``cell`` square, from those points alone; 0 elsewhere and where unknown.

    The map's height error (a road surveyed, or modelled, centimetres to decimetres off)
    must not push the ground out of the tolerance. Of the heights within ``window`` of the
    map, the ground is the lowest dense layer: the estimate is the mean of those within
    half the tolerance of their ``quantile``, so that what stands low on the ground (a
    guard rail's posts, a car's sills) does not lift it. Offsets within half the tolerance
    are left at 0: the map's own surface serves there."""
    out = np.zeros(len(height))
    finite = np.flatnonzero(np.isfinite(height) & where)
    if len(finite) == 0:
        return out
    inverse, bins = _cell_class_bins(xy[finite], np.zeros(len(finite), np.int16), cell)
    h = height[finite]
    near = np.abs(h) <= window
    hn, bn = h[near], inverse[near]
    # the quantile from a histogram of centimetre steps per bin: one bincount, no sort
    step = 0.01
    levels = int(np.ceil(2 * window / step)) + 1
    level = np.minimum(((hn + window) / step).astype(np.int64), levels - 1)
    histogram = np.bincount(bn * levels + level, minlength=bins * levels).reshape(bins, levels)
    cumulative = np.cumsum(histogram, axis=1)
    rank = np.ceil(quantile * cumulative[:, -1:])
    low = (np.argmax(cumulative >= np.maximum(rank, 1), axis=1) + 0.5) * step - window
    band = np.abs(hn - low[bn]) <= 0.5 * tolerance
    n = np.bincount(bn[band], minlength=bins)
    mean = np.bincount(bn[band], weights=hn[band], minlength=bins) / np.maximum(n, 1)
    mean[(n < min_points) | (np.abs(mean) <= 0.5 * tolerance)] = 0.0
    out[finite] = mean[inverse]  # every point of the cell, beyond the window too
    return out


def raise_kerbs(label: np.ndarray, height: np.ndarray, raised_under: np.ndarray,
                raised: np.ndarray, config: TransferConfig) -> None:
    """Points over a raised lane (kerb, sidewalk; ``raised_under`` its class) take that
    lane's class (in place) when they are

    - unlabelled, within ``raised_margin`` above the ground tolerance (a kerb the map draws
      too low) or below its surface down to ``step_depth`` (the step's face seen from its
      top);
    - labelled with a lower class (the road mark at the kerb's foot, whose polygon reaches
      under the kerb) but more than ``step_min`` above that surface: the paint there is
      hidden under the kerb, what was hit is the kerb."""
    tol = config.ground_tolerance
    over = np.isfinite(height) & (raised_under != UNKNOWN)
    free = over & (label == UNKNOWN)
    up = free & (height > tol) & (height <= tol + config.raised_margin)
    down = free & (height < -tol) & (height >= -config.step_depth)
    lower = over & (label != UNKNOWN) & ~np.isin(label, raised) & (height > config.step_min)
    hit = up | down | lower
    label[hit] = raised_under[hit]


def release_feet(xy: np.ndarray, label: np.ndarray, hloc: np.ndarray,
                 config: TransferConfig) -> np.ndarray:
    """Points over mapped ground more than ``step_min`` (and less than ``foot_height``)
    above the local ground with a point between ``foot_height`` and 1 m above the ground
    within about ``foot_radius`` (2D): the bottom of something standing there. Returns
    their mask (the caller unlabels them and keeps them off the kerbs)."""
    cell = config.foot_radius
    standing = np.isfinite(hloc) & (hloc > config.foot_height) & (hloc < 1.0)
    cand = np.isfinite(hloc) & (hloc > config.step_min) & (hloc <= config.foot_height)
    out = np.zeros(len(label), bool)
    if not standing.any() or not cand.any():
        return out
    idx = np.flatnonzero(cand)
    out[idx] = near_cells(xy[idx], xy[standing], cell)
    return out


def step_faces(xy: np.ndarray, label: np.ndarray, hloc: np.ndarray, raised: np.ndarray,
               config: TransferConfig, feet: np.ndarray) -> None:
    """Points of a lower ground class, or unlabelled, more than ``step_min`` and at most
    ``step_depth`` above the local ground and within about ``step_band`` (2D) of a raised
    lane's points: the step's face, which belongs to the raised lane (in place). ``feet``
    (:func:`release_feet`) are left alone."""
    is_raised = np.isin(label, raised)
    cand = ~is_raised & ~feet & np.isfinite(hloc) & (hloc > config.step_min) & (hloc <= config.step_depth)
    if not is_raised.any() or not cand.any():
        return
    cell = config.step_band
    rkey = _cell_key(xy[is_raised], cell)
    order = np.argsort(rkey, kind="stable")
    rkey, rcls = rkey[order], label[is_raised][order]
    idx = np.flatnonzero(cand)
    found, where = _ring_lookup(_cell_pairs(xy[idx], cell), rkey)
    label[idx[found]] = rcls[where[found]]


def terrain_floor(x: np.ndarray, y: np.ndarray, z: np.ndarray, cell: float) -> np.ndarray:
    """Per point, the lowest ``z`` among the points of its ``cell`` square: the terrain where
    the map has no ground (grass undulates by decimetres around the base the map gives a
    tree or a barrier). One cell, not its neighbours too: on a 15 % slope a 1.5 m window
    puts the floor 10 cm too low."""
    if len(z) == 0:
        return np.zeros(0)
    cx, cy = _cells(x, cell), _cells(y, cell)
    cx -= cx.min()
    cy -= cy.min()
    cx *= int(cy.max()) + 1
    cx += cy
    del cy
    order = np.argsort(cx, kind="stable")
    skey = cx[order]
    del cx
    starts = np.flatnonzero(np.r_[True, skey[1:] != skey[:-1]])
    cell_min = np.minimum.reduceat(z[order], starts)
    floor = np.empty(len(z))
    floor[order] = np.repeat(cell_min, np.diff(np.r_[starts, len(skey)]))
    return floor


# ---------------------------------------------------------------------------- cell hashing

_RING = [(0, 0)] + [(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx, dy) != (0, 0)]
_SPAN = np.int64(1 << 26)
#: Largest dense occupancy grid (cells, one byte each) before hashing takes over.
_MAX_DENSE_CELLS = 1 << 28  # cells per axis: 6,700 km at 0.1 m


def _pack(cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
    return (cx + _SPAN // 2) * _SPAN + (cy + _SPAN // 2)


def _cells(values: np.ndarray, cell: float) -> np.ndarray:
    """floor(values / cell) as int64, one column at a time (no (N, 2) float temporaries:
    these run over every point of 50 M point scans)."""
    out = np.empty(len(values), np.int64)
    scratch = values / cell
    np.floor(scratch, out=scratch)
    out[:] = scratch
    return out


def _cell_pairs(xy: np.ndarray, cell: float) -> np.ndarray:
    """(N, 2) int64 cell indices of ``xy``."""
    return np.column_stack([_cells(xy[:, 0], cell), _cells(xy[:, 1], cell)])


def _cell_key(xy: np.ndarray, cell: float) -> np.ndarray:
    c = _cell_pairs(xy, cell)
    return _pack(c[:, 0], c[:, 1])


def _ring_lookup(cells: np.ndarray, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each of ``cells`` (N, 2), whether its own cell or, failing that, one of its 8
    neighbours is among the sorted packed ``keys``, and the position in ``keys`` of the
    first match (the first of equal keys)."""
    found = np.zeros(len(cells), bool)
    where = np.zeros(len(cells), np.int64)
    for dx, dy in _RING:  # the own cell first, then its neighbours
        todo = np.flatnonzero(~found)
        if not len(todo):
            break
        key = _pack(cells[todo, 0] + dx, cells[todo, 1] + dy)
        pos = np.minimum(np.searchsorted(keys, key), len(keys) - 1)
        hit = keys[pos] == key
        found[todo[hit]] = True
        where[todo[hit]] = pos[hit]
    return found, where


def _cell_class_bins(xy: np.ndarray, label: np.ndarray, cell: float) -> tuple[np.ndarray, int]:
    """A bin index per point for its (cell, class) and the number of bins: dense when the
    grid is small enough (a bincount, no sort of every point), else through np.unique."""
    c = _cell_pairs(xy, cell)
    c -= c.min(axis=0)
    # class ids are small integers (catalog ids, -1 upwards): a lookup table, not a sort
    shifted = label.astype(np.int64) - int(label.min())
    present = np.flatnonzero(np.bincount(shifted))
    lookup = np.zeros(int(shifted.max()) + 1, np.int64)
    lookup[present] = np.arange(len(present))
    ny = int(c[:, 1].max()) + 1
    nx = int(c[:, 0].max()) + 1
    bins = nx * ny * len(present)
    key = (c[:, 0] * ny + c[:, 1]) * len(present) + lookup[shifted]
    if bins <= 1 << 24:
        return key, bins
    uniq, inverse = np.unique(key, return_inverse=True)
    return inverse.reshape(-1), len(uniq)


def near_cells(query_xy: np.ndarray, occupied_xy: np.ndarray, cell: float) -> np.ndarray:
    """Whether the ``cell`` square of each query point, or one of its 8 neighbours, holds
    one of ``occupied_xy``: a dense occupancy grid dilated by one cell where the extent
    allows (one lookup per point), hashed cell keys otherwise."""
    out = np.zeros(len(query_xy), bool)
    if len(query_xy) == 0 or len(occupied_xy) == 0:
        return out
    # cells aligned on multiples of ``cell`` (the same squares whatever the extent)
    low = np.floor(np.minimum(query_xy.min(axis=0), occupied_xy.min(axis=0)) / cell).astype(np.int64)
    cq = _cell_pairs(query_xy, cell) - low + 1
    co = _cell_pairs(occupied_xy, cell) - low + 1
    shape = np.maximum(cq.max(axis=0), co.max(axis=0)) + 2
    if float(shape[0]) * float(shape[1]) <= _MAX_DENSE_CELLS:
        grid = np.zeros(tuple(shape), bool)
        grid[co[:, 0], co[:, 1]] = True
        dilated = grid.copy()
        for dx, dy in _RING[1:]:
            dilated[1:-1, 1:-1] |= grid[1 + dx:shape[0] - 1 + dx, 1 + dy:shape[1] - 1 + dy]
        return dilated[cq[:, 0], cq[:, 1]]
    found, _ = _ring_lookup(cq, np.unique(_pack(co[:, 0], co[:, 1])))
    return found
