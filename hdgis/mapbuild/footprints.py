"""Area elements: building footprints and road-mark polygons, from a cluster's points."""

from __future__ import annotations

import numpy as np

__all__ = ["footprint", "grow", "mark_polygon", "elongation", "spread_aspect"]

#: A mark at least this many times longer than wide is a line (its centre line is kept):
#: dashes, solid lines, stop lines; not arrows or symbols.
LINE_ASPECT = 4.0


def footprint(xy: np.ndarray):
    """A building's footprint: the minimum rotated rectangle of its points (a scan from the
    street sees facades, rarely the back: the rectangle closes what one or two walls show).

    >>> round(footprint(np.array([[0, 0], [10, 0], [10, 5], [0, 5], [5, 2]])).area, 6)
    50.0
    """
    import shapely

    return shapely.minimum_rotated_rectangle(shapely.multipoints(np.asarray(xy, dtype=float)))


def grow(xy: np.ndarray, radius: float, cell: float, stages: list | None = None):
    """The points' disks of ``radius`` united (their buffer), one point per ``cell`` kept,
    grown in doubling steps: first by ``cell``, then each step by at most the growth so far.

    One buffer of the points nodes every pair of overlapping disks: at ``radius`` = 8
    ``cell`` some 200 per point, hours for a crosswalk of 10,000 cells. Growing a union
    of disks by r more gives the disks of the summed radius (Minkowski sums add), and
    the parts a step meets are disjoint and each holds a disk of the growth so far, so a
    part has only as many neighbours within the step as fit around it: bounded work per
    unit of outline at every step. ``stages`` (a list) receives (geometry, step) of each.

    >>> import shapely
    >>> xy = np.array([[0.0, 0.0], [0.3, 0.0]])
    >>> stages = []
    >>> g = grow(xy, 0.5, 0.0625, stages)
    >>> [s for _, s in stages], round(g.area / shapely.buffer(shapely.multipoints(xy), 0.5).area, 2)
    ([0.0625, 0.0625, 0.125, 0.25], 1.0)
    """
    import shapely

    xy = np.asarray(xy, dtype=float)
    xy = xy[np.unique(np.floor(xy / cell).astype(np.int64), axis=0, return_index=True)[1]]
    geom, done = shapely.multipoints(xy), 0.0
    while done < radius - 1e-9:
        step = min(max(done, cell), radius - done)
        if stages is not None:
            stages.append((geom, step))
        geom = shapely.buffer(geom, step, quad_segs=8)
        done += step
    return geom


def mark_polygon(xy: np.ndarray, gap: float):
    """A road mark's area: its points grown by ``gap``, then shrunk by 0.8 ``gap``.

    Between two points ``gap`` apart the grown disks overlap by a waist of half-width
    0.87 ``gap``, so shrinking by 0.8 ``gap`` keeps the mark connected across the gaps
    between scan lines; it stays about 0.2 ``gap`` wider than the points on each side.

    >>> p = mark_polygon(np.array([[x, y] for x in np.arange(0, 3, 0.5) for y in (0, 0.05, 0.1)]), 0.5)
    >>> p.geom_type, round(p.bounds[2] - p.bounds[0], 1)
    ('Polygon', 2.7)
    """
    import shapely

    # one point per gap/8 cell: the disks of the rest add nothing wider than that
    grown = grow(xy, gap, gap / 8)
    return shapely.buffer(grown, -0.8 * gap, quad_segs=8).simplify(0.02)


def elongation(poly) -> float:
    """Length over width of a thin shape, from perimeter and area (curved lines too):
    for an L x W rectangle ``(L + W)**2 / (L W) - 2``, about L / W.

    >>> import shapely
    >>> round(elongation(shapely.box(0, 0, 10, 1)), 6)
    10.1
    """
    area = float(getattr(poly, "area", 0.0))
    if area <= 0:
        return 0.0
    return poly.length ** 2 / (4 * area) - 2


def spread_aspect(xy: np.ndarray) -> float:
    """Length over width of a straight cluster from its points' spread along and across its
    main axis (the square root of the covariance's eigenvalue ratio; about L / W for points
    filling an L x W rectangle). A short dash seen by a few echoes is a line by this, where
    its grown outline (:func:`mark_polygon`, 0.2 gap wider each side) is a blob.

    >>> xy = np.column_stack([np.repeat(np.linspace(0, 1, 6), 2), np.tile([0.0, 0.1], 6)])
    >>> round(spread_aspect(xy), 1)
    6.8
    """
    xy = np.asarray(xy, dtype=float)
    if len(xy) < 3:
        return 0.0
    small, large = np.linalg.eigvalsh(np.cov(xy.T))
    return float(np.sqrt(large / small)) if small > 0 else float("inf")
