"""Calibrated intensity: the ground's range, incidence and channel dependence divided out.

A mobile-mapping scanner's intensity falls with range and incidence and differs from
laser channel to laser channel, so asphalt near the car can be brighter than paint 30 m
away. :func:`calibrate_intensity` estimates, per scan and from its own ground points,

    log I = g(d) + c(channel) + m(class) + noise

by backfitted medians (robust to paint, dropouts and saturated echoes): ``g`` a
profile over the horizontal distance ``d`` from the sensor in 1 m bins (range and
incidence together: on the road both are functions of ``d``), ``c`` each channel's
gain, ``m`` each ground class's reflectivity (asphalt, concrete, grass: kept, not
divided out). The sensor's track comes from the scan itself: within each short time
window every channel's ground echoes lie on a ring around the sensor, and the centre
of an algebraic circle fit to each ring is where the sensor was. Without ``gps_time``
only the channel gains are fitted.

>>> rng = np.random.default_rng(0)
>>> t = np.repeat(np.arange(200) * 0.01, 400)                   # the sensor drives along x at 10 m/s
>>> channel = rng.integers(0, 7, len(t))                        # channel k's ring: radius 4..36 m
>>> d = np.array([4, 6, 10, 15, 21, 29, 36])[channel]
>>> a = rng.uniform(0, 2 * np.pi, len(t))
>>> xyz = np.column_stack([10 * t + d * np.cos(a), d * np.sin(a), np.zeros(len(t))])
>>> raw = 1000 * np.exp(-d / 40) * np.exp(rng.normal(0, 0.2, len(t)))
>>> calibrated, fit = calibrate_intensity(xyz, raw, gps_time=t, channel=channel)
>>> fit.track, bool(38 < fit.decay_length < 42), bool(np.std(np.log(calibrated)) < 0.22)
('estimated', True, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hdgis.transfer.relief import terrain_floor

#: Fewest ground echoes for a ring, a profile bin or a channel to count.
_MIN_RING, _MIN_BIN, _MIN_CHANNEL = 30, 30, 200


@dataclass
class IntensityFit:
    """What :func:`calibrate_intensity` estimated (``as_dict`` for the report).

    ``profile`` is log intensity per ``bin_width`` bin of horizontal distance from the
    sensor, relative to the median (NaN: too few echoes); ``decay_length`` the range over
    which the profile falls by e, fitted over the bins from ``fit_range`` (m); NaN when the
    track is unknown or the profile does not fall.
    """

    track: str  # "estimated" or "none"
    ground_points: int
    bin_width: float
    profile: np.ndarray
    bin_points: np.ndarray
    fit_range: tuple[float, float]
    decay_length: float
    channels: np.ndarray
    channel_gain: np.ndarray
    class_gain: dict[int, float]
    spread: float  # robust sigma of the ground's calibrated log intensity (per class)

    def summary(self) -> str:
        """One line for the console."""
        decay = "not estimated" if not np.isfinite(self.decay_length) else f"{self.decay_length:.1f} m"
        gains = f"{self.channel_gain.min():.2f}..{self.channel_gain.max():.2f}" if len(self.channel_gain) else "-"
        return (f"intensity calibration: {self.ground_points:,} ground points, sensor track {self.track}, "
                f"ground intensity falls by e every {decay} (range and incidence), channel gains {gains}, "
                f"residual log spread {self.spread:.3f}")

    def as_dict(self) -> dict:
        ok = np.isfinite(self.profile)
        return {"track": self.track, "ground_points": self.ground_points,
                "decay_length_m": None if not np.isfinite(self.decay_length) else round(self.decay_length, 2),
                "fit_range_m": list(self.fit_range),
                "profile": {"bin_width_m": self.bin_width,
                            "distance_m": ((np.flatnonzero(ok) + 0.5) * self.bin_width).round(2).tolist(),
                            "log_gain": self.profile[ok].round(4).tolist(),
                            "points": self.bin_points[ok].tolist()},
                "channel_gain": {int(c): round(float(g), 4) for c, g in zip(self.channels, self.channel_gain)},
                "class_gain": {int(c): round(g, 4) for c, g in self.class_gain.items()},
                "log_spread": round(self.spread, 4)}


def calibrate_intensity(xyz: np.ndarray, intensity: np.ndarray, ground: np.ndarray | None = None,
                        gps_time: np.ndarray | None = None, channel: np.ndarray | None = None,
                        ground_class: np.ndarray | None = None, *, bin_width: float = 1.0,
                        max_distance: float = 100.0, window: float = 0.1,
                        iterations: int = 4) -> tuple[np.ndarray, IntensityFit]:
    """Intensity with the ground's distance and channel dependence divided out (float32,
    scaled so that the ground's median is unchanged), and the fit.

    ``ground``: the points to fit on (bool mask; None: the points within 0.15 m of the
    lowest in their 1 m cell); ``ground_class``: their class (a reflectivity term of its
    own; None: one class). ``gps_time`` (s) gives the track; ``channel`` (laser channel,
    e.g. LAS ``user_data``) the per-channel gains. ``window``: the track's time step, s
    (about one revolution of a spinning head).
    """
    xyz = np.asarray(xyz, float)
    raw = np.asarray(intensity, np.float64)
    n = len(raw)
    if ground is None:
        ground = xyz[:, 2] - terrain_floor(xyz[:, 0], xyz[:, 1], xyz[:, 2], 1.0) < 0.15 if n else np.zeros(0, bool)
    use = np.flatnonzero(np.asarray(ground, bool) & (raw > 0))
    y = np.log(raw[use])
    level = float(np.median(y)) if len(use) else 0.0
    # distance bins (one bin when the track is unknown)
    distance = None
    if gps_time is not None and len(use):
        distance = _track_distance(xyz, np.asarray(gps_time, float), channel, use, window)
    track = "none" if distance is None else "estimated"
    n_bins = max(1, int(np.ceil(max_distance / bin_width)))
    bins = np.zeros(n, np.int64) if distance is None else \
        np.minimum((distance / bin_width).astype(np.int64), n_bins - 1)
    chan_ids, chan = np.unique(np.zeros(n, np.int64) if channel is None else np.asarray(channel), return_inverse=True)
    cls_ids, cls = np.unique(np.zeros(len(use), np.int64) if ground_class is None else
                             np.asarray(ground_class)[use], return_inverse=True)
    g = np.zeros(n_bins)
    c = np.zeros(len(chan_ids))
    m = np.zeros(len(cls_ids))
    b_use, ch_use = bins[use], chan[use]
    for _ in range(iterations):
        g, g_n = _medians(y - c[ch_use] - m[cls], b_use, n_bins, _MIN_BIN)
        g = _fill(g)
        c, c_n = _medians(y - g[b_use] - m[cls], ch_use, len(chan_ids), _MIN_CHANNEL)
        c = np.nan_to_num(c - np.nanmedian(c) if np.isfinite(c).any() else c)
        m, _ = _medians(y - g[b_use] - c[ch_use], cls, len(cls_ids), 1)
        m = np.nan_to_num(m)
    # the profile relative to the ground's median level; the classes' offsets kept apart
    shift = float(np.median(m[cls])) if len(use) else 0.0
    profile = np.where(g_n >= _MIN_BIN, g + shift - level, np.nan) if len(use) else np.full(n_bins, np.nan)
    # On flat ground a channel sees the road at one distance: its gain and the profile
    # there are one number. What the additive fit leaves per (channel, bin) cell is that
    # cell's own (a tilted head, a sloped road), so the calibration divides it out too.
    residual = y - g[b_use] - c[ch_use] - m[cls]
    cell = ch_use * n_bins + b_use
    _, cell_id = np.unique(cell, return_inverse=True)
    cell_fix, _ = _medians(residual, cell_id, int(cell_id.max()) + 1 if len(cell_id) else 0, _MIN_BIN)
    cell_fix = np.nan_to_num(cell_fix)
    residual = residual - cell_fix[cell_id]
    correction = np.zeros(n)
    keys = chan * n_bins + bins
    known, where = np.unique(cell, return_index=True)
    pos = np.minimum(np.searchsorted(known, keys), max(len(known) - 1, 0))
    if len(known):
        hit = known[pos] == keys
        correction[hit] = cell_fix[cell_id[where[pos[hit]]]]
    spread = float(1.4826 * np.median(np.abs(residual))) if len(use) else float("nan")
    fit_range = (8.0, 40.0)
    decay = _decay_length(profile, g_n, bin_width, fit_range) if track == "estimated" else float("nan")
    calibrated = raw * np.exp(level - shift - g[bins] - c[chan] - correction)
    fit = IntensityFit(track, len(use), bin_width, profile, g_n, fit_range, decay, chan_ids,
                       np.exp(c), {int(k): float(np.exp(v - shift)) for k, v in zip(cls_ids, m)}, spread)
    return calibrated.astype(np.float32), fit


def _medians(values: np.ndarray, groups: np.ndarray, n_groups: int, least: int) -> tuple[np.ndarray, np.ndarray]:
    """Median of ``values`` per group 0..n_groups-1 (NaN for groups under ``least``
    values) and the counts."""
    counts = np.bincount(groups, minlength=n_groups)
    out = np.full(n_groups, np.nan)
    if not len(values):
        return out, counts
    order = np.lexsort((values, groups))
    v = values[order]
    start = np.r_[0, np.cumsum(counts)[:-1]]
    ok = counts >= max(least, 1)
    lo = start[ok] + (counts[ok] - 1) // 2
    hi = start[ok] + counts[ok] // 2
    out[ok] = (v[lo] + v[hi]) / 2
    return out, counts


def _fill(profile: np.ndarray) -> np.ndarray:
    """NaN bins take the nearest valid bin's value (the ends held flat)."""
    ok = np.isfinite(profile)
    if not ok.any():
        return np.zeros_like(profile)
    idx = np.arange(len(profile))
    return np.interp(idx, idx[ok], profile[ok])


def _decay_length(profile: np.ndarray, counts: np.ndarray, width: float, span: tuple[float, float]) -> float:
    """e-folding length (m) of the profile over ``span``: a count-weighted line fit."""
    centre = (np.arange(len(profile)) + 0.5) * width
    ok = np.isfinite(profile) & (centre >= span[0]) & (centre <= span[1])
    if ok.sum() < 5:
        return float("nan")
    slope = np.polyfit(centre[ok], profile[ok], 1, w=np.sqrt(counts[ok]))[0]
    return float(-1.0 / slope) if slope < 0 else float("nan")


def sensor_track(xyz: np.ndarray, gps_time: np.ndarray, channel: np.ndarray | None,
                 ground: np.ndarray, window: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """(times, xy): where the sensor was, per ``window`` s, from the ground echoes ``ground``
    (indices). Each (window, channel) ring of ground echoes gets an algebraic (Kasa) circle
    fit; rings with too few echoes or too short an arc are dropped; the window's position
    is the median of its rings' centres. Empty arrays when no ring fits.
    """
    t = gps_time[ground]
    xy = xyz[ground, :2]
    origin = xy.mean(axis=0)
    xy = xy - origin
    win = np.floor((t - t.min()) / window).astype(np.int64)
    ch = np.zeros(len(t), np.int64) if channel is None else np.unique(np.asarray(channel)[ground],
                                                                       return_inverse=True)[1]
    n_ch = int(ch.max()) + 1 if len(ch) else 1
    _, group = np.unique(win * n_ch + ch, return_inverse=True)
    n_g = int(group.max()) + 1 if len(group) else 0
    count = np.bincount(group, minlength=n_g).astype(float)

    def mean(v):
        return np.bincount(group, v, n_g) / np.maximum(count, 1)

    # centred on each ring's mean: the normal equations stay well conditioned
    mx, my = mean(xy[:, 0]), mean(xy[:, 1])
    x, y = xy[:, 0] - mx[group], xy[:, 1] - my[group]
    z = x * x + y * y
    sxx, syy, sxy = mean(x * x), mean(y * y), mean(x * y)
    sxz, syz, sz = mean(x * z), mean(y * z), mean(z)
    # x^2 + y^2 + D x + E y + F = 0 in the centred frame (sum x = sum y = 0 there)
    det = sxx * syy - sxy * sxy
    ok = (count >= _MIN_RING) & (det > 1e-12)
    safe = np.where(ok, det, 1.0)
    cx = -0.5 * -(syy * sxz - sxy * syz) / safe
    cy = -0.5 * -(sxx * syz - sxy * sxz) / safe
    radius2 = cx * cx + cy * cy + sz
    # a ring, not a short arc: its spread across is a good part of its radius (1/2 for a full circle)
    lam_min = (sxx + syy) / 2 - np.sqrt(((sxx - syy) / 2) ** 2 + sxy ** 2)
    ok &= (radius2 > 1.0) & (radius2 < 80.0 ** 2) & (lam_min > 0.05 * radius2)
    g_win = np.bincount(group, win, n_g) / np.maximum(count, 1)
    g_t = np.bincount(group, t, n_g) / np.maximum(count, 1)
    if not ok.any():
        return np.zeros(0), np.zeros((0, 2))
    w_ok, order = np.unique(g_win[ok].astype(np.int64), return_inverse=True)
    centre_x, _ = _medians((cx + mx)[ok], order, len(w_ok), 1)
    centre_y, _ = _medians((cy + my)[ok], order, len(w_ok), 1)
    times, _ = _medians(g_t[ok], order, len(w_ok), 1)
    return times, np.column_stack([centre_x, centre_y]) + origin


def _track_distance(xyz: np.ndarray, gps_time: np.ndarray, channel: np.ndarray | None,
                    use: np.ndarray, window: float) -> np.ndarray | None:
    """Horizontal distance of every point from the sensor's estimated track (None: no track)."""
    times, track = sensor_track(xyz, gps_time, channel, use, window)
    if len(times) < 3:
        return None
    order = np.argsort(times)
    times, track = times[order], track[order]
    sx = np.interp(gps_time, times, track[:, 0])
    sy = np.interp(gps_time, times, track[:, 1])
    return np.hypot(xyz[:, 0] - sx, xyz[:, 1] - sy)
