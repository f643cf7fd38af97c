"""Road-surface geometry: reference line, lane borders, lane, mark, object and signal meshes.

All evaluation is vectorised over arrays of ``s`` (and ``t``). The road frame at
``s`` follows libOpenDRIVE: ``e_s`` is the 3-D tangent (planView tangent plus the
elevation slope), ``e_t`` the horizontal normal rotated by the superelevation about
``e_s``, ``e_h = e_s × e_t``; a point ``(s, t, h)`` is ``p0(s) + t·e_t + h·e_h``.
On the road surface ``h`` carries lane height (linear from inner to outer border),
the ``level`` correction and, outside ``compat`` mode, the lateral ``<shape>``.

Meshes are returned as triangle arrays ``(M, 3, 3)`` (float64).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from hdgis.errors import XodrWarning
from hdgis.xodr._frame import offset_in_frame
from hdgis.xodr._mesh import ENVELOPE_TOL, Envelope, strip_triangles
from hdgis.xodr._poly import CubicSpline
from hdgis.xodr.elements import Lane, LaneSection, Road
from hdgis.xodr.heights import SurfaceHeights
from hdgis.xodr.marks import RoadMarks
from hdgis.xodr.placement import Placements

__all__ = ["RoadGeometry", "now"]

def _normalize(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


class RoadGeometry(SurfaceHeights, RoadMarks, Placements):
    """Evaluates one road; ``compat`` reproduces libOpenDRIVE 0.6 (GDAL) sampling and quirks.

    Its surface heights (:class:`~hdgis.xodr.heights.SurfaceHeights`), road marks
    (:class:`~hdgis.xodr.marks.RoadMarks`) and signal and object placements
    (:class:`~hdgis.xodr.placement.Placements`) are in modules of their own.
    """

    def __init__(self, road: Road, eps: float, compat: bool) -> None:
        self.road = road
        self.eps = eps
        self.compat = compat
        self._ref_cache: dict[tuple[float, float], np.ndarray] = {}
        self._geom_samples: dict[int, np.ndarray] = {}
        # widest lateral extent of the road: default sampling keeps every lane border (not just
        # the reference line) within the chord tolerance
        self._t_max = 0.0
        if not compat:
            for sec in road.sections:
                probe = np.linspace(sec.s0, road.length, 9)
                for lane in sec.lanes.values():
                    if len(lane.outer_border):
                        vals = np.abs(lane.outer_border(probe))
                        self._t_max = max(self._t_max, float(np.nanmax(vals)) if len(vals) else 0.0)
            self._t_max = min(self._t_max, 1e4)
        self._req: list[tuple[int, np.ndarray, np.ndarray]] = []
        self._place_req: list[tuple] = []
        self._spline_cache: dict[tuple[int, float, float], np.ndarray] = {}
        self._sec_end = []
        for i, sec in enumerate(road.sections):
            if i + 1 < len(road.sections):
                self._sec_end.append(float(np.nextafter(road.sections[i + 1].s0, -np.inf)))
            else:
                self._sec_end.append(road.length)

    # -- reference line ------------------------------------------------------------------------
    def _geom_index(self, s: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.road.geom_s0, s, side="right") - 1, 0,
                       max(len(self.road.geometries) - 1, 0))

    def _per_geometry(self, s: np.ndarray, evaluate) -> np.ndarray:
        """(..., 2) values of ``evaluate(geometry, s_part)`` over the planView pieces of ``s``."""
        s = np.asarray(s, dtype=float)
        out = np.zeros(s.shape + (2,))
        if not self.road.geometries:
            return out
        idx = self._geom_index(s)
        for i in np.unique(idx):  # a loop over geometry pieces, vectorised over s within each
            m = idx == i
            out[m] = evaluate(self.road.geometries[i], s[m])
        return out

    def ref_xy(self, s: np.ndarray) -> np.ndarray:
        return self._per_geometry(
            s, lambda g, part: g.xy(part, self.compat) if g.kind == "paramPoly3" else g.xy(part))

    def ref_tangent(self, s: np.ndarray) -> np.ndarray:
        return self._per_geometry(s, lambda g, part: g.tangent(part, self.compat))

    def sample_spline(self, spline: CubicSpline, s0: float, s1: float, eps: float | None = None) -> np.ndarray:
        eps = self.eps if eps is None else eps
        key = (id(spline), s0, s1, eps)
        hit = self._spline_cache.get(key)
        if hit is None:
            hit = spline.sample_s(eps, s0, s1)
            self._spline_cache[key] = hit
        return hit

    def ref_samples(self, s_start: float, s_end: float) -> np.ndarray:
        """libOpenDRIVE's ``RefLine::approximate_linear`` (geometry and elevation samples)."""
        key = (s_start, s_end)
        hit = self._ref_cache.get(key)
        if hit is not None:
            return hit
        road = self.road
        if s_start == s_end or not road.geometries:
            out = np.empty(0)
        else:
            i_end = int(np.searchsorted(road.geom_s0, s_end, side="left"))
            i_start = max(int(np.searchsorted(road.geom_s0, s_start, side="right")) - 1, 0)
            vals = [np.array([s_start])]
            for i in range(i_start, i_end):
                sv = self._geom_samples.get(i)
                if sv is None:
                    sv = self._geom_samples[i] = road.geometries[i].sample(self.eps, self.compat,
                                                                           self._t_max)
                sv = sv[(sv > s_start) & (sv < s_end)]
                vals.append(sv)
                if i + 1 != i_end:  # drop the piece's end: the next piece starts there
                    # libOpenDRIVE pops the last value pushed, whatever it was
                    j = len(vals) - 1
                    while j >= 0 and not len(vals[j]):
                        j -= 1
                    if j >= 0:
                        vals[j] = vals[j][:-1]
            elev = self.sample_spline(road.elevation, s_start, s_end)
            vals.append(elev[(elev > s_start) & (elev < s_end)])
            vals.append(np.array([s_end]))
            out = np.unique(np.concatenate(vals))
        self._ref_cache[key] = out
        return out

    def frame(self, s: np.ndarray):
        """p0 (n, 3), e_s, e_t, e_h (n, 3) at s."""
        s = np.asarray(s, dtype=float)
        xy = self.ref_xy(s)
        z = self.road.elevation(s)
        tan = self.ref_tangent(s)
        d = np.column_stack([tan, self.road.elevation.grad(s)])
        e_s = _normalize(d)
        e0, e1, e2 = e_s[:, 0], e_s[:, 1], e_s[:, 2]
        e_t_base = np.column_stack([-e1, e0, np.zeros(len(s))])
        e_h_base = np.column_stack([-e2 * e0, -e2 * e1, e0 * e0 + e1 * e1])  # e_s x e_t_base
        if len(self.road.superelevation):
            theta = self.road.superelevation(s)[:, None]
            e_t = _normalize(np.cos(theta) * e_t_base + np.sin(theta) * e_h_base)
        else:
            e_t = _normalize(e_t_base)
        t0, t1, t2 = e_t[:, 0], e_t[:, 1], e_t[:, 2]
        e_h = _normalize(np.column_stack([e1 * t2 - e2 * t1, e2 * t0 - e0 * t2, e0 * t1 - e1 * t0]))
        p0 = np.column_stack([xy, z])
        return p0, e_s, e_t, e_h

    def xyz(self, s, t, h) -> np.ndarray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        return offset_in_frame(self.frame(s), t, h)

    def reference_line(self) -> np.ndarray:
        s = self.ref_samples(0.0, self.road.length)
        if not len(s):
            return np.empty((0, 3))
        p0, *_ = self.frame(s)
        return p0

    # -- lanes ---------------------------------------------------------------------------------
    def section_end(self, index: int) -> float:
        return self._sec_end[index]

    def surface(self, sec: LaneSection, s: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Points (n, 3) on the road surface at (s, t) of lane section ``sec`` (evaluated now)."""
        index = self.road.sections.index(sec)
        handle = self.request(index, s, t)
        return self.resolve()[handle]

    # Surface points are requested per feature and evaluated in one vectorised pass per
    # road (:meth:`resolve`): the per-call overhead of numpy dominates otherwise.
    def request(self, index: int, s: np.ndarray, t: np.ndarray,
                envelope: "Envelope | None" = None) -> int:
        """Queue surface points (s, t) of section ``index``; returns a handle for :meth:`resolve`.

        With an ``envelope``, :meth:`resolve` checks every point against it (see
        :meth:`_enforce_envelope`); without one, only the height range is checked.
        """
        self._req.append((index, np.asarray(s, dtype=float), np.asarray(t, dtype=float), envelope))
        return len(self._req) - 1

    def resolve(self) -> list[np.ndarray]:
        """Evaluate every queued request; the list is indexed by handle. Clears the queue.

        In compat mode, like libOpenDRIVE, each s is evaluated in the lane section that
        contains it (a lane-height key past the section's end lands in the next one).
        """
        reqs, self._req = self._req, []
        if not reqs:
            return []
        sizes = np.array([len(r[1]) for r in reqs])
        s = np.clip(np.concatenate([r[1] for r in reqs]), 0.0, self.road.length)
        t = np.concatenate([r[2] for r in reqs])
        which = np.repeat(np.array([r[0] for r in reqs]), sizes)
        if self.compat and len(self.road.sections) > 1:
            s0s = np.array([x.s0 for x in self.road.sections])
            which = np.clip(np.searchsorted(s0s, s, side="right") - 1, 0, len(s0s) - 1)
        h, h_lo, h_hi = np.zeros(len(s)), np.zeros(len(s)), np.zeros(len(s))
        for k in np.unique(which):
            m = which == k
            h[m], h_lo[m], h_hi[m] = self._surface_h(self.road.sections[k], s[m], t[m])
        shape = self._shape_h(s, t)
        h += shape
        h_lo += shape
        h_hi += shape
        if not len(s):
            return [np.empty((0, 3)) for _ in reqs]
        frame = self.frame(s)
        pts = offset_in_frame(frame, t, h)
        pts = self._enforce_envelope(reqs, sizes, frame, pts, t, h_lo, h_hi)
        return np.split(pts, np.cumsum(sizes)[:-1])

    def _enforce_envelope(self, reqs: list, sizes: np.ndarray, frame: tuple, pts: np.ndarray,
                          t: np.ndarray, h_lo: np.ndarray, h_hi: np.ndarray) -> np.ndarray:
        """Move every point that left its envelope back onto it, with one warning per feature.

        The envelope of a point at ``s`` is a rectangle in the road's cross-section plane
        there: laterally (along ``e_t``) between its lane's borders, widened by a mark's half
        width and offset; in height (along ``e_h``) the range of the lane's inner and outer
        heights, its level correction and lateral shape. The road frame is orthonormal, so
        the point's coordinates in it are three dot products; what lies farther than
        :data:`ENVELOPE_TOL` outside is clamped onto the rectangle, and a point that is not
        finite at all is left NaN (its triangles are dropped).
        """
        p0, e_s, e_t, e_h = frame
        t_lo = np.concatenate([r[3].t_lo if r[3] is not None else r[2] for r in reqs])
        t_hi = np.concatenate([r[3].t_hi if r[3] is not None else r[2] for r in reqs])
        d = pts - p0
        along = np.einsum("ij,ij->i", d, e_s)
        lateral = np.einsum("ij,ij->i", d, e_t)
        height = np.einsum("ij,ij->i", d, e_h)
        with np.errstate(invalid="ignore"):
            excess = np.maximum.reduce([np.abs(along), t_lo - lateral, lateral - t_hi,
                                        h_lo - height, height - h_hi])
        bad = ~(excess <= ENVELOPE_TOL)  # NaN counts as outside
        if not bad.any():
            return pts
        pts = pts.copy()
        lat = np.clip(np.nan_to_num(lateral[bad], nan=0.0), t_lo[bad], t_hi[bad])
        hgt = np.clip(np.nan_to_num(height[bad], nan=0.0), h_lo[bad], h_hi[bad])
        pts[bad] = offset_in_frame((p0[bad], None, e_t[bad], e_h[bad]), lat, hgt)
        starts = np.cumsum(sizes) - sizes
        for (index, _, _, env), k0, n in zip(reqs, starts.tolist(), sizes.tolist()):
            part = bad[k0:k0 + n]
            if not part.any():
                continue
            fixed = np.isfinite(pts[k0:k0 + n][part]).all(axis=1)
            off = excess[k0:k0 + n][part]
            finite = np.isfinite(off)
            size = f"up to {off[finite].max():.3g} m" if finite.any() else "at no finite distance"
            if not finite.all():
                size += f", {int((~finite).sum())} of them not finite"
            sec = self.road.sections[index]
            what = env.describe() if env is not None else "road surface"
            line = f" (line {self.road.sourceline})" if self.road.sourceline else ""
            warnings.warn(f"road {self.road.id}{line}: lane section s={sec.s0:g}, {what}: "
                          f"{int(part.sum())} vertices outside the lane's envelope ({size}): "
                          f"{int(fixed.sum())} moved onto it, {int((~fixed).sum())} dropped",
                          XodrWarning, stacklevel=2)
        return pts

    def _lane_height_keys(self, lane: Lane) -> np.ndarray:
        return np.array([hh[0] for hh in lane.heights], dtype=float)

    def _superelev_samples(self, lane: Lane, s0: float, s1: float) -> np.ndarray:
        if not len(self.road.superelevation):
            return np.empty(0)
        key = ("max", id(lane.outer_border), s0, s1)
        t_max = self._spline_cache.get(key)
        if t_max is None:
            t_max = self._spline_cache[key] = lane.outer_border.get_max(s0, s1)
        with np.errstate(divide="ignore"):
            tol = math.atan(self.eps / abs(t_max)) if t_max != 0 else math.pi / 2
        return self.sample_spline(self.road.superelevation, s0, s1, tol)

    def border_samples(self, lane: Lane, s0: float, s1: float) -> np.ndarray:
        parts = [self.ref_samples(s0, s1), self.sample_spline(lane.outer_border, s0, s1),
                 self._lane_height_keys(lane), self._superelev_samples(lane, s0, s1)]
        s = _unique(np.concatenate(parts))
        if not self.compat:  # lane height keys of other places never leave the piece
            s = s[(s >= s0) & (s <= s1)]
        return s

    def lane_border(self, index: int, lane: Lane):
        """Outer border of ``lane`` in section ``index``: a finisher giving a (n, 3) polyline.

        Call the returned function with :meth:`resolve`'s result (see :func:`now`).
        """
        sec = self.road.sections[index]
        s0, s1 = sec.s0, self.section_end(index)
        s = self.border_samples(lane, s0, s1)
        if not len(s):
            return lambda pts: np.empty((0, 3))
        border = lane.outer_border(s)
        handle = self.request(index, s, border, Envelope(border, border, lane.id, "LaneBorder"))
        return lambda pts: pts[handle]

    def lane_mesh(self, index: int, lane: Lane):
        """Triangle strip between the lane's inner and outer border: a finisher giving (M, 3, 3)."""
        sec = self.road.sections[index]
        s0, s1 = sec.s0, self.section_end(index)
        inner = self.inner_lane(sec, lane)
        parts = [self.ref_samples(s0, s1), self.sample_spline(lane.outer_border, s0, s1),
                 self.sample_spline(inner.outer_border, s0, s1),
                 self.sample_spline(self.road.lane_offset, s0, s1),
                 self._lane_height_keys(lane), self._superelev_samples(lane, s0, s1)]
        s = _unique(np.concatenate(parts))
        if not self.compat:
            s = s[(s >= s0) & (s <= s1)]
        s = _thin(s, self.eps)
        if len(s) < 2:
            return lambda pts: np.empty((0, 3, 3))
        t_out = lane.outer_border(s)
        # libOpenDRIVE 0.6 puts the inner vertex exactly on the neighbour's border (so it
        # takes the neighbour's lane height); we nudge it into the lane, as newer versions do
        t_inner = inner.outer_border(s)
        t_in = t_inner if self.compat else np.nextafter(t_inner, t_out)
        lo, hi = np.minimum(t_out, t_inner), np.maximum(t_out, t_inner)
        envelope = Envelope(np.concatenate([lo, lo]), np.concatenate([hi, hi]), lane.id, "Lane")
        handle = self.request(index, np.concatenate([s, s]), np.concatenate([t_out, t_in]), envelope)
        n, flip = len(s), lane.id < 0
        return lambda pts: strip_triangles(pts[handle][:n], pts[handle][n:], flip=flip)


def now(geo: "RoadGeometry", finisher):
    """Evaluate one deferred feature immediately (convenience for tests and notebooks)."""
    return finisher(geo.resolve())


def _unique(values: np.ndarray) -> np.ndarray:
    """Sorted unique finite values (a NaN never enters libOpenDRIVE's std::set)."""
    # np.unique's own steps (flatten, sort, drop repeats) without its per-call overhead
    values = np.sort(values, axis=None)
    keep = ~np.isnan(values)
    keep[1:] &= values[1:] != values[:-1]
    return values[keep]


def _thin(s: np.ndarray, eps: float) -> np.ndarray:
    """Drop samples closer than eps to the kept predecessor (the last sample always stays)."""
    if len(s) < 3:
        return s
    keep = [0]
    last = s[0]
    n = len(s)
    # mostly well-spaced samples: do the cheap vectorised test first
    gaps = np.diff(s)
    if np.all(gaps[:-1] > eps):
        return s
    for i in range(1, n - 1):
        if s[i] - last <= eps:
            continue
        keep.append(i)
        last = s[i]
    keep.append(n - 1)
    return s[keep]
