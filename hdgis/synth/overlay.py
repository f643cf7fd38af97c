"""Which points lie on a set of (nearly horizontal) triangles, in plan view.

Road marks, crosswalks and parking spaces are coplanar with the lane under
them, so the lane's points inside them must go. The test is vectorised with a
spatial hash: every overlay triangle is entered into the grid cells it
overlaps (bounding-box cells culled by the separating-axis test), each point
looks up its cell (a bitmap, then a binary search) and is tested, exactly, only against the
few triangles of that cell. Points far from every overlay cost one lookup.
"""

from __future__ import annotations

import numpy as np

from hdgis.trigrid import TriangleGrid

#: Triangles with less plan-view area (m²) are vertical: they cover nothing.
MIN_PLAN_AREA = 1e-10
#: Grids of up to this many cells get a bitmap prefilter (a 64 MB bitmap at most).
_DENSE_CELLS = 1 << 26
#: Grids of up to this many cells also get a dense table of each cell's slot (32 MB at most),
#: which replaces the binary search of the cell keys.
_SLOT_CELLS = 1 << 23
#: Points queried per block: the temporaries of a block stay in the CPU cache (2x faster than 2**19).
_POINTS = 1 << 16


def points_on_triangles(points: np.ndarray, tris: np.ndarray, z_tolerance: float,
                        cell: float = 0.25) -> np.ndarray:
    """Boolean mask of the ``points`` lying on any of ``tris``.

    A point lies on a triangle when it is inside it in plan view (edges
    included) and within ``z_tolerance`` metres of the triangle's plane,
    measured vertically.

    >>> tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], float)
    >>> points_on_triangles(np.array([[0.2, 0.2, 0.0], [0.8, 0.8, 0.0], [0.2, 0.2, 1.0]]), tri, 0.05).tolist()
    [True, False, False]
    """
    return TriangleIndex(tris, cell).covers(points, z_tolerance)


class TriangleIndex:
    """A plan-view spatial hash of triangles, built once, queried chunk by chunk."""

    def __init__(self, tris: np.ndarray, cell: float = 0.25) -> None:
        self.cell = float(cell)
        tris = np.asarray(tris, dtype=np.float64).reshape(-1, 3, 3)
        self.empty = True
        if len(tris) == 0:
            return
        finite = np.isfinite(tris).all(axis=(1, 2))
        t = tris[finite].copy()
        if len(t) == 0:
            return
        self.origin = t[:, :, :2].reshape(-1, 2).min(axis=0)
        t[:, :, :2] -= self.origin
        # Orient counter-clockwise in plan view; drop vertical triangles.
        signed = 0.5 * ((t[:, 1, 0] - t[:, 0, 0]) * (t[:, 2, 1] - t[:, 0, 1])
                        - (t[:, 2, 0] - t[:, 0, 0]) * (t[:, 1, 1] - t[:, 0, 1]))
        keep = np.abs(signed) > MIN_PLAN_AREA
        t, signed = t[keep], signed[keep]
        if len(t) == 0:
            return
        flip = signed < 0
        t[flip] = t[flip][:, [0, 2, 1]]
        # Edge functions a x + b y + d >= 0 inside, normalised to unit (a, b).
        p, q = t[:, :, :2], np.roll(t[:, :, :2], -1, axis=1)
        a = -(q[:, :, 1] - p[:, :, 1])
        b = q[:, :, 0] - p[:, :, 0]
        norm = np.hypot(a, b)
        a, b = a / norm, b / norm
        d = -(a * p[:, :, 0] + b * p[:, :, 1])
        # Plane z = z0 + gx (x - x0) + gy (y - y0) through the first vertex.
        normal = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        gx, gy = -normal[:, 0] / normal[:, 2], -normal[:, 1] / normal[:, 2]
        # Coefficients as rows (14, n): each gather below reads one contiguous row.
        self.coef = np.stack([a[:, 0], b[:, 0], d[:, 0], a[:, 1], b[:, 1], d[:, 1],
                              a[:, 2], b[:, 2], d[:, 2], t[:, 0, 0], t[:, 0, 1],
                              t[:, 0, 2], gx, gy])
        self.grid = grid = TriangleGrid(t[:, :, :2].min(axis=1), t[:, :, :2].max(axis=1), self.cell,
                                        keep=_touching(a, b, d, self.cell))
        self.x_cells, self.y_cells = grid.x_cells, grid.y_cells
        self.occupied = None
        if self.x_cells * self.y_cells <= _DENSE_CELLS:
            # A bitmap of the occupied cells rules out most points with one gather;
            # it has a frame of empty cells (see _occupied_cells).
            occupied = np.zeros((self.x_cells + 2, self.y_cells + 2), bool)
            occupied[1 + grid.keys // self.y_cells, 1 + grid.keys % self.y_cells] = True
            self.occupied = occupied.reshape(-1)
        self.slot_of = None
        if self.occupied is not None and len(self.occupied) <= _SLOT_CELLS:
            slot_of = np.full(len(self.occupied), -1, np.int32)
            slot_of[(1 + grid.keys // self.y_cells) * (self.y_cells + 2) + 1 + grid.keys % self.y_cells] = \
                np.arange(len(grid.keys), dtype=np.int32)
            self.slot_of = slot_of
        self.empty = False

    def covers(self, points: np.ndarray, z_tolerance: float) -> np.ndarray:
        """Boolean mask: the point lies on a triangle (plan view, within ``z_tolerance``)."""
        hit = np.zeros(len(points), bool)
        if self.empty:
            return hit
        for lo in range(0, len(points), _POINTS):
            hit[lo:lo + _POINTS] = self._covers(points[lo:lo + _POINTS], z_tolerance)
        return hit

    def crossings_above(self, points: np.ndarray) -> np.ndarray:
        """How many triangles a vertical ray up from each point crosses.

        Odd means inside a closed mesh (ray parity); vertical faces, which a
        vertical ray cannot cross, are not in the index anyway.
        """
        count = np.zeros(len(points), np.int64)
        if self.empty:
            return count
        for lo in range(0, len(points), _POINTS):
            chunk = points[lo:lo + _POINTS]
            pt, tri, px, py = self._pairs(chunk, strict=True)
            z = self._plane_z(tri, px, py)
            count[lo:lo + _POINTS] = np.bincount(pt[z > chunk[pt, 2]], minlength=len(chunk))
        return count

    def crossings_above_levels(self, xy: np.ndarray, levels: np.ndarray) -> np.ndarray:
        """:meth:`crossings_above` of every point ``(x, y, level)``, as a (len(xy), len(levels)) array.

        ``levels`` must be ascending. A vertical line's crossings depend on its
        plan position only: they are found once per ``xy`` and counted against
        every level, so a lattice of ``n`` levels costs one test, not ``n``.
        """
        levels = np.asarray(levels, dtype=np.float64)
        count = np.zeros((len(xy), len(levels)), np.int64)
        if self.empty or not len(levels):
            return count
        step = max(1, _POINTS // (len(levels) + 1))
        for lo in range(0, len(xy), step):
            chunk = np.zeros((len(xy[lo:lo + step]), 3))
            chunk[:, :2] = xy[lo:lo + step]
            pt, tri, px, py = self._pairs(chunk, strict=True)
            z = self._plane_z(tri, px, py)
            # A crossing at z is above the levels below it: levels[:below].
            below = np.searchsorted(levels, z, side="left")
            below[np.isnan(z)] = 0
            hist = np.bincount(pt * (len(levels) + 1) + below,
                               minlength=len(chunk) * (len(levels) + 1)).reshape(len(chunk), -1)
            # Crossings above level k: those with below > k.
            count[lo:lo + step] = np.cumsum(hist[:, :0:-1], axis=1)[:, ::-1]
        return count

    def _covers(self, points: np.ndarray, z_tolerance: float) -> np.ndarray:
        hit = np.zeros(len(points), bool)
        pt, tri, px, py = self._pairs(points, strict=False)
        z = self._plane_z(tri, px, py)
        hit[pt[np.abs(np.take(points[:, 2], pt, mode="clip") - z) <= z_tolerance]] = True
        return hit

    def _row(self, row: int, tri: np.ndarray) -> np.ndarray:
        """Coefficient ``row`` of triangles ``tri`` (valid by construction: no bounds checks)."""
        return np.take(self.coef[row], tri, mode="clip")

    def _plane_z(self, tri: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """Height of the plane of each triangle ``tri`` at (px, py)."""
        row = self._row
        return row(11, tri) + row(12, tri) * (px - row(9, tri)) + row(13, tri) * (py - row(10, tri))

    def _occupied_cells(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Points whose cell holds a triangle, that cell's key, and its slot if the slot table exists.

        Cell coordinates are clamped to a one-cell frame around the grid (a
        point outside, or not finite, falls in the frame, which is empty), so
        one gather in the framed bitmap replaces four range tests per point.
        """
        fx = np.floor(np.divide(x, self.cell), out=np.empty(len(x)))
        fy = np.floor(np.divide(y, self.cell), out=np.empty(len(y)))
        for f, top in ((fx, self.x_cells), (fy, self.y_cells)):
            np.clip(f, -1, top, out=f)
            f[np.isnan(f)] = -1
        ix, iy = fx.astype(np.int64), fy.astype(np.int64)
        key = ix + 1
        key *= self.y_cells + 2
        key += iy
        key += 1
        if self.slot_of is not None:
            slot = np.take(self.slot_of, key, mode="clip")
            candidates = np.flatnonzero(slot >= 0)
            return candidates, None, slot[candidates]
        candidates = np.flatnonzero(np.take(self.occupied, key, mode="clip"))
        return candidates, ix[candidates] * self.y_cells + iy[candidates], None

    def _pairs(self, points: np.ndarray, strict: bool):
        """(point, triangle) pairs whose plan-view test passes, with the point's x, y.

        ``strict`` leaves out points exactly on an edge (ray parity must not
        count a shared edge twice); otherwise edges are in, within 1e-9 m.
        """
        x = points[:, 0] - self.origin[0]
        y = points[:, 1] - self.origin[1]
        grid = self.grid
        if self.occupied is not None:
            candidates, cell_key, slot = self._occupied_cells(x, y)
            if slot is None:
                candidates, slot = grid.slots(candidates, cell_key)
        else:  # range tests, then a binary search
            candidates, slot = grid.slots(*grid.cell_keys(x, y))
        pt, tri = grid.expand(candidates, slot)
        px, py = np.take(x, pt, mode="clip"), np.take(y, pt, mode="clip")
        # One edge at a time on the surviving pairs: most fail the first or second.
        row = self._row
        for k in range(3):
            edge = row(3 * k, tri) * px
            edge += row(3 * k + 1, tri) * py
            edge += row(3 * k + 2, tri)
            keep = edge > 0 if strict else edge >= -1e-9
            pt, tri, px, py = pt[keep], tri[keep], px[keep], py[keep]
        return pt, tri, px, py


def _touching(a: np.ndarray, b: np.ndarray, d: np.ndarray, cell: float):
    """A :class:`~hdgis.trigrid.TriangleGrid` ``keep``: the separating-axis test of
    (triangle, cell) pairs on the unit edge functions ``a x + b y + d`` of the triangles."""
    half = 0.5 * cell

    def keep(tri: np.ndarray, cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
        # The cell is outside an edge if even its most inward corner is.
        mx, my = (cx + 0.5) * cell, (cy + 0.5) * cell
        overlaps = np.ones(len(tri), bool)
        for e in range(3):
            reach = half * (np.abs(a[tri, e]) + np.abs(b[tri, e]))
            overlaps &= a[tri, e] * mx + b[tri, e] * my + d[tri, e] + reach >= 0
        return overlaps

    return keep
