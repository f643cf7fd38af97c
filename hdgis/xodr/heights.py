"""Heights on the road surface: lane height, the ``level`` correction and lateral shape.

:class:`SurfaceHeights` is a part of :class:`hdgis.xodr.road.RoadGeometry` (which
evaluates the frame and queues the points): given (s, t) in a lane section it says which
lane holds each point and how far above the road plane the surface lies there, with the
height range the lane's envelope allows. It uses the road (``road``) and ``compat``.
"""

from __future__ import annotations

import numpy as np

from hdgis.xodr.elements import Lane, LaneSection

__all__ = ["SurfaceHeights", "MAX_EXTRAPOLATED_SLOPE"]

#: In compat mode a lane's height is extrapolated past its border (as libOpenDRIVE does)
#: only where its cross slope |outer - inner| / width is at most this; elsewhere, and always
#: outside compat mode, a point past the border takes the border's height.
MAX_EXTRAPOLATED_SLOPE = 1.0


class SurfaceHeights:
    """The surface-height methods of :class:`~hdgis.xodr.road.RoadGeometry`."""

    @staticmethod
    def inner_lane(sec: LaneSection, lane: Lane) -> Lane:
        """The lane whose outer border is ``lane``'s inner one (the centre lane for +-1)."""
        inner_id = lane.id - 1 if lane.id > 0 else (lane.id + 1 if lane.id < 0 else 0)
        return sec.lanes.get(inner_id, sec.lanes[0])

    def _lane_at(self, sec: LaneSection, s: np.ndarray, t: np.ndarray) -> np.ndarray:
        """libOpenDRIVE's LaneSection::get_lane(s, t), vectorised: index into sorted lane ids."""
        ids = np.array(list(sec.lanes), dtype=int)
        borders = np.stack([lane.outer_border(s) for lane in sec.lanes.values()])  # (L, n)
        n = len(s)
        big = np.inf
        ge = borders >= t[None, :]
        key = np.where(ge, borders, big).min(axis=0)
        none = ~np.isfinite(key)
        key[none] = borders.max(axis=0)[none]
        rank = np.arange(len(ids))[:, None]

        def last_with(value):
            # lanes sharing a border value: libOpenDRIVE 0.6 keeps the first (lowest id); a
            # point beside a lane of zero width can be that lane's: its heights stay those of
            # a lane it touches, within the envelope
            hit = np.where(borders == value[None, :], rank, len(ids)).min(axis=0)
            return np.minimum(hit, len(ids) - 1)  # NaN borders match nothing

        pick = last_with(key)
        bmin = borders.min(axis=0)
        back = (ids[pick] <= 0) & (key != bmin) & (t != key)
        if back.any():
            below = np.where(borders < key[None, :], borders, -big).max(axis=0)
            pick = np.where(back, last_with(below), pick)
        zero = np.searchsorted(ids, 0)
        on_zero = borders[zero] == t
        pick[on_zero] = zero
        return pick if n else np.empty(0, dtype=int)

    def _shape_h(self, s: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Lateral ``<shape>``: polynomials in t at each s, linear in s between records."""
        shapes = self.road.shapes
        out = np.zeros(len(s))
        if not shapes or self.compat:
            return out
        s_list = sorted({rec.s for rec in shapes})

        def at(s_rec):
            recs = sorted((r for r in shapes if r.s == s_rec), key=lambda r: r.t)
            t_starts = np.array([r.t for r in recs])
            k = np.clip(np.searchsorted(t_starts, t, side="right") - 1, 0, len(recs) - 1)
            coef = np.array([[r.a, r.b, r.c, r.d] for r in recs])[k]
            dt = t - t_starts[k]
            return coef[:, 0] + dt * (coef[:, 1] + dt * (coef[:, 2] + dt * coef[:, 3]))

        values = np.stack([at(sr) for sr in s_list])  # (R, n)
        s_arr = np.array(s_list)
        j = np.searchsorted(s_arr, s, side="right") - 1
        lo = np.clip(j, 0, len(s_arr) - 1)
        hi = np.clip(j + 1, 0, len(s_arr) - 1)
        span = s_arr[hi] - s_arr[lo]
        w = np.where(span > 0, (s - s_arr[lo]) / np.where(span > 0, span, 1.0), 0.0)
        w = np.clip(w, 0.0, 1.0)
        cols = np.arange(len(s))
        return (1 - w) * values[lo, cols] + w * values[hi, cols]

    def _surface_h(self, sec: LaneSection, s: np.ndarray,
                   t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Height above the road plane (level lanes and lane height, inner -> outer) and its
        envelope: the lowest and highest height the lane at (s, t) may have there."""
        lanes = list(sec.lanes.values())
        h = np.zeros(len(s))
        lo, hi = np.zeros(len(s)), np.zeros(len(s))
        need_lane = any(lane.level or lane.heights for lane in lanes)
        if need_lane and len(s):
            pick = self._lane_at(sec, s, t)
            theta = self.road.superelevation(s)
            for k in np.unique(pick):
                lane = lanes[k]
                if not (lane.level or lane.heights):
                    continue
                m = pick == k
                t_inner = self.inner_lane(sec, lane).outer_border(s[m])
                # the level correction: a product, never a division (bounded by the lane's and
                # a mark's width); part of the envelope as it is, a function of t, not a range
                level = np.tan(theta[m]) * (t[m] - t_inner) if lane.level else np.zeros(int(m.sum()))
                h[m], lo[m], hi[m] = level, level, level
                if lane.heights:
                    keys = np.array([hh[0] for hh in lane.heights])
                    j = np.searchsorted(keys, s[m], side="right") - 1
                    ok = j >= 0
                    jj = np.clip(j, 0, None)
                    inner_k = np.array([hh[1] for hh in lane.heights])
                    outer_k = np.array([hh[2] for hh in lane.heights])
                    inner, outer = inner_k[jj], outer_k[jj]
                    bounds = [inner, outer]
                    if self.compat and len(keys) > 1:
                        # libOpenDRIVE 0.6 ramps heights linearly in s between records
                        nxt = np.clip(jj + 1, 0, len(keys) - 1)
                        span = keys[nxt] - keys[jj]
                        p = np.where(span > 0, (s[m] - keys[jj]) / np.where(span > 0, span, 1.0), 0.0)
                        p = np.clip(p, 0.0, 1.0)  # before the first record: over a vanishing span, huge
                        inner = inner + p * (inner_k[nxt] - inner)
                        outer = outer + p * (outer_k[nxt] - outer)
                        bounds += [inner_k[nxt], outer_k[nxt]]
                    t_outer = lane.outer_border(s[m])
                    diff = t_outer - t_inner
                    tn = np.where(diff != 0, (t[m] - t_inner) / np.where(diff != 0, diff, 1.0), 0.0)
                    # a point beyond the lane (a mark's outer half past the last lane) takes the
                    # nearest border's height: extrapolated over a width that vanishes (a lane
                    # starting at width 0 is ~1e-14 m wide there after rounding) it reached 1e12 m.
                    # libOpenDRIVE extrapolates (in compat mode a point of the next section can
                    # be evaluated here): compat does too, where the cross slope is a real one
                    widen = np.zeros(len(tn))
                    if self.compat:
                        rise = np.abs(outer - inner)
                        real = rise <= MAX_EXTRAPOLATED_SLOPE * np.abs(diff)
                        past = np.maximum(np.abs(tn - np.clip(tn, 0.0, 1.0)) * np.abs(diff), 0.0)
                        widen = np.where(real, MAX_EXTRAPOLATED_SLOPE * past, 0.0)
                        tn = np.where(real, tn, np.clip(tn, 0.0, 1.0))
                    else:
                        tn = np.clip(tn, 0.0, 1.0)
                    h[m] += np.where(ok, tn * (outer - inner) + inner, 0.0)
                    lo[m] += np.where(ok, np.minimum.reduce(bounds) - widen, 0.0)
                    hi[m] += np.where(ok, np.maximum.reduce(bounds) + widen, 0.0)
        return h, lo, hi
