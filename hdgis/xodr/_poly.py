"""Piecewise cubic profiles and Bézier flattening, as OpenDRIVE needs them.

A :class:`CubicSpline` is a sequence of cubic polynomials, each valid from its knot
to the next one (elevation, superelevation, lane offset, lane width, lane border).
Polynomials are stored in *absolute* form (``a + b·s + c·s² + d·s³`` of the road's
``s``), which is what libOpenDRIVE does; adding two splines is then a plain sum of
coefficients on the union of their knots.

:func:`flatten_cubic_bezier` is libOpenDRIVE's linearisation of a cubic (split into
segments whose cubic term stays below ``eps``, each approximated by two quadratic
Béziers, sampled at a step that bounds the chord error of a quadratic). It is used
for ``--compat gdal`` sampling and, being chord-tolerance based, for the default
sampling of cubic profiles too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["CubicSpline", "flatten_cubic_bezier", "bezier_control_points", "poly_sample_s",
           "TooManySamples", "MAX_SAMPLES"]

#: Samples one piece of geometry may need before the input counts as corrupt.
MAX_SAMPLES = 2_000_000


class TooManySamples(ValueError):
    """A geometry or profile would need more than :data:`MAX_SAMPLES` samples."""


#: A lane-width, offset or height profile may need this many vertices per metre of road,
#: or :data:`PROFILE_MIN_SAMPLES` on a short one, before the input counts as corrupt.
#: (The public maps need at most one per metre: 527 over 522 m.)
PROFILE_SAMPLES_PER_M = 100
PROFILE_MIN_SAMPLES = 10_000


def _profile_vertices(p0: float, p1: float, p2: float, p3: float, eps: float) -> float:
    """About how many vertices linearise a cubic (Bézier control values) within ``eps``:
    ``sqrt(max|f''| / (8 eps))``, f'' of a cubic being largest at an end."""
    curvature = 6.0 * max(abs(p0 - 2 * p1 + p2), abs(p1 - 2 * p2 + p3))
    return math.sqrt(curvature / (8.0 * eps)) if math.isfinite(curvature) else math.inf


def _check_profile(needed: float, span: float, eps: float, peak: float) -> None:
    """Refuse a cubic profile over ``span`` m that would need ``needed`` vertices: no road has one.

    A width that falls to -3e11 m over a 400 m road would need 1.5 million vertices and
    minutes of geometry downstream: refused here, before any is computed.
    """
    if not (eps > 0 and math.isfinite(eps)):
        return
    budget = max(PROFILE_MIN_SAMPLES, PROFILE_SAMPLES_PER_M * abs(span))
    if not needed <= budget:
        raise TooManySamples(f"a cubic profile over {span:.6g} m would need {needed:.3g} vertices within "
                             f"{eps:g} m (more than {budget:.3g}): its values reach {peak:.3g} m, "
                             "out of any realistic range")


def _check_count(n: float, what: str) -> None:
    if not n <= MAX_SAMPLES:
        raise TooManySamples(f"{what} would need {n:.3g} samples (more than {MAX_SAMPLES}): "
                             "coefficients or curvature out of any realistic range")


def bezier_control_points(coef: np.ndarray) -> np.ndarray:
    """Control points (4, D) of the cubic Bézier equal to ``a + b p + c p² + d p³`` on [0, 1]."""
    a, b, c, d = (np.asarray(v, dtype=float) for v in coef)
    p0 = a
    p1 = b / 3.0 + a
    p2 = c / 3.0 + 2.0 * p1 - p0
    p3 = d + 3.0 * p2 - 3.0 * p1 + p0
    return np.stack([p0, p1, p2, p3])


def _bezier_coefficients(ctrl: np.ndarray) -> np.ndarray:
    pa, pb, pc, pd = ctrl
    return np.stack([pa, 3 * pb - 3 * pa, 3 * pc - 6 * pb + 3 * pa, pd - 3 * pc + 3 * pb - pa])


def _subcurves(ctrl: np.ndarray, t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """Control points (n, 4, D) of the sub-curves [t0, t1] of one cubic Bézier (blossoming)."""

    def blossom(u1, u2, u3):
        c = ctrl[None, :, :]
        u1, u2, u3 = (u[:, None] for u in (u1, u2, u3))
        l01 = (1 - u1) * c[:, 0] + u1 * c[:, 1]
        l12 = (1 - u1) * c[:, 1] + u1 * c[:, 2]
        l23 = (1 - u1) * c[:, 2] + u1 * c[:, 3]
        m0 = (1 - u2) * l01 + u2 * l12
        m1 = (1 - u2) * l12 + u2 * l23
        return (1 - u3) * m0 + u3 * m1

    return np.stack([blossom(t0, t0, t0), blossom(t0, t0, t1), blossom(t0, t1, t1),
                     blossom(t1, t1, t1)], axis=1)


def _quad_params(q0: np.ndarray, q1: np.ndarray, q2: np.ndarray, eps: float) -> list[np.ndarray]:
    """Per quadratic Bézier, its parameters 0, h, 2h, ... < 1 (h bounds the chord error by eps)."""
    curv = np.linalg.norm(q0 - 2 * q1 + q2, axis=-1)
    with np.errstate(divide="ignore"):
        step = np.minimum(np.sqrt(4 * eps / curv), 1.0)
    _check_count(float(np.sum(1.0 / step)), "a paramPoly3")
    counts = np.ceil(1.0 / step - 1e-12).astype(int)
    counts = np.maximum(counts, 1)
    return step, counts


def _flatten_1d(c0: float, c1: float, c2: float, c3: float, eps: float) -> np.ndarray:
    """Scalar fast path of :func:`flatten_cubic_bezier` for 1-D profiles (the common case)."""
    return np.array(_flatten_1d_list(c0, c1, c2, c3, eps))


def _flatten_1d_list(c0: float, c1: float, c2: float, c3: float, eps: float) -> list[float]:
    """:func:`_flatten_1d` as a sorted list of unique floats.

    Profiles have a handful of samples: plain Python floats avoid numpy's per-call
    overhead (np.unique on 5 values costs more than computing them).
    """
    cubic = abs(c3 - 3 * c2 + 3 * c1 - c0)
    seg = (0.5 * eps / (cubic / 54.0)) ** (1.0 / 3.0) if cubic > 0 else math.inf
    if seg > 0:
        _check_count(1.0 / seg, "a cubic profile")
    bounds = []
    t = 0.0
    while t < 1.0:
        bounds.append([t, min(t + seg, 1.0)])
        t += seg
    if 1.0 - bounds[-1][1] < 1e-6:
        bounds[-1][1] = 1.0
    else:
        bounds.append([bounds[-1][1], 1.0])
    half_eps = 0.5 * eps
    out = [0.0]

    for t0, t1 in bounds:
        # the blossoms (t0,t0,t0), (t0,t0,t1), (t0,t1,t1), (t1,t1,t1) of the cubic: the
        # control points of its piece [t0, t1]; inlined, sharing the de Casteljau levels they
        # have in common (the same operations, in the same order, as one blossom per point)
        a0, a1 = 1 - t0, 1 - t1
        l01, l12, l23 = a0 * c0 + t0 * c1, a0 * c1 + t0 * c2, a0 * c2 + t0 * c3
        m0, m1 = a0 * l01 + t0 * l12, a0 * l12 + t0 * l23
        s0 = a0 * m0 + t0 * m1
        s1 = a1 * m0 + t1 * m1
        n0, n1 = a1 * l01 + t1 * l12, a1 * l12 + t1 * l23
        s2 = a1 * n0 + t1 * n1
        k01, k12, k23 = a1 * c0 + t1 * c1, a1 * c1 + t1 * c2, a1 * c2 + t1 * c3
        s3 = a1 * (a1 * k01 + t1 * k12) + t1 * (a1 * k12 + t1 * k23)
        qb0 = 0.25 * s0 + 0.75 * s1
        qb1 = 0.25 * s3 + 0.75 * s2
        qm = 0.5 * qb0 + 0.5 * qb1
        half = (t1 - t0) * 0.5
        for base, (q0, q1, q2) in ((t0, (s0, qb0, qm)), (t0 + half, (qm, qb1, s3))):
            curv = abs(q0 - 2 * q1 + q2)
            step = min(math.sqrt(4 * half_eps / curv), 1.0) if curv > 0 else 1.0
            if step > 0:
                _check_count(1.0 / step * len(bounds), "a cubic profile")
            p = 0.0
            while p < 1.0:
                out.append(base + p * half)
                p += step
    out.append(1.0)
    # sorted unique, NaNs collapsed into one at the end: exactly what np.unique returned
    unique = set(out)
    values = sorted(v for v in unique if v == v)
    if len(values) != len(unique):
        values.append(math.nan)
    return values


def flatten_cubic_bezier(ctrl: np.ndarray, eps: float) -> np.ndarray:
    """Sorted unique parameters in [0, 1] that linearise the Bézier ``ctrl`` (4, D) within ``eps``."""
    ctrl = np.asarray(ctrl, dtype=float)
    if ctrl.ndim == 1 or ctrl.shape[1] == 1:
        c = ctrl.reshape(4)
        return _flatten_1d(float(c[0]), float(c[1]), float(c[2]), float(c[3]), eps)
    coef = _bezier_coefficients(ctrl)
    cubic = float(np.linalg.norm(coef[3]))
    with np.errstate(divide="ignore"):
        seg = (0.5 * eps / ((1.0 / 54.0) * cubic)) ** (1.0 / 3.0) if cubic > 0 else np.inf
    if np.isfinite(seg) and seg > 0:
        _check_count(1.0 / seg, "a paramPoly3")
    if not np.isfinite(seg) or seg >= 1.0:
        starts = np.array([0.0])
    else:
        starts = np.arange(0.0, 1.0, seg)
    ends = np.minimum(starts + seg, 1.0)
    if 1.0 - ends[-1] < 1e-6:
        ends[-1] = 1.0
    else:
        starts = np.append(starts, ends[-1])
        ends = np.append(ends, 1.0)
    sub = _subcurves(ctrl, starts, ends)
    qb0 = 0.25 * sub[:, 0] + 0.75 * sub[:, 1]
    qb1 = 0.25 * sub[:, 3] + 0.75 * sub[:, 2]
    qm = 0.5 * qb0 + 0.5 * qb1
    half = 0.5 * (ends - starts)
    out = [np.zeros(1)]
    for base, (q0, q1, q2) in ((starts, (sub[:, 0], qb0, qm)), (starts + half, (qm, qb1, sub[:, 3]))):
        step, counts = _quad_params(q0, q1, q2, 0.5 * eps)
        seg_index = np.repeat(np.arange(len(starts)), counts)
        k = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        p = k * step[seg_index]
        keep = p < 1.0
        out.append(base[seg_index][keep] + p[keep] * half[seg_index][keep])
    out.append(np.ones(1))
    return np.unique(np.concatenate(out))


def poly_sample_s(a: float, b: float, c: float, d: float, s_start: float, s_end: float,
                  eps: float) -> np.ndarray:
    """libOpenDRIVE's linearisation of one absolute-form cubic on [s_start, s_end]."""
    return np.array(_poly_sample_list(a, b, c, d, s_start, s_end, eps), dtype=float)


def _poly_sample_list(a: float, b: float, c: float, d: float, s_start: float, s_end: float,
                      eps: float) -> list[float]:
    """:func:`poly_sample_s` as a sorted list of unique floats (no per-call numpy overhead)."""
    if s_start == s_end:
        return []
    if d == 0 and c == 0:
        return [s_start, s_end]
    if d == 0:
        step = math.sqrt(abs(eps / c)) if not math.isnan(eps) else math.nan
        if step > 0 and math.isfinite(step):
            _check_count((s_end - s_start) / step, "a cubic profile")
            _check_profile((s_end - s_start) / step, s_end - s_start, eps,
                           abs(c) * max(s_start * s_start, s_end * s_end))
        vals = np.arange(s_start, s_end, step).tolist() if step > 0 and math.isfinite(step) else [s_start]
        if not vals:
            vals = [s_start]
    else:
        s0, s1 = s_start, s_end
        d_p = -d * s0**3 + d * s1**3 - 3 * d * s0 * s1**2 + 3 * d * s0**2 * s1
        c_p = (3 * d * s0**3 + 3 * d * s0 * s1**2 - 6 * d * s0**2 * s1 + c * s0**2 + c * s1**2
               - 2 * c * s0 * s1)
        b_p = -3 * d * s0**3 + 3 * d * s0**2 * s1 - 2 * c * s0**2 + 2 * c * s0 * s1 - b * s0 + b * s1
        a_p = d * s0**3 + c * s0**2 + b * s0 + a
        p0 = a_p
        p1 = b_p / 3.0 + a_p
        p2 = c_p / 3.0 + 2.0 * p1 - p0
        p3 = d_p + 3.0 * p2 - 3.0 * p1 + p0
        span = s_end - s_start
        if eps > 0:
            _check_profile(_profile_vertices(p0, p1, p2, p3, eps), span, eps,
                           max(abs(p0), abs(p1), abs(p2), abs(p3)))
        vals = [s_start] + [p * span + s_start for p in _flatten_1d_list(p0, p1, p2, p3, eps)]
    if (s_end - vals[-1]) < 1e-9 and len(vals) != 1:
        vals[-1] = s_end
    else:
        vals.append(s_end)
    # a NaN never enters libOpenDRIVE's std::set<double> once it holds a value (v == v: not NaN)
    return sorted({float(v) for v in vals if v == v})


@dataclass
class CubicSpline:
    """Piecewise cubic in absolute form: ``knots`` (n,), ``coef`` (n, 4) as a, b, c, d."""

    knots: np.ndarray
    coef: np.ndarray

    @classmethod
    def empty(cls) -> "CubicSpline":
        return cls(np.empty(0), np.empty((0, 4)))

    @classmethod
    def from_records(cls, records: list[tuple[float, float, float, float, float]]) -> "CubicSpline":
        """From ``(s0, a, b, c, d)`` records in local form (``ds = s - s0``); a later equal s0 is ignored."""
        if not records:
            return cls.empty()
        by_s: dict[float, tuple] = {}
        for rec in records:
            by_s.setdefault(float(rec[0]), rec)  # std::map::emplace keeps the first
        knots = np.array(sorted(by_s))
        coef = np.empty((len(knots), 4))
        for i, s0 in enumerate(knots):
            _, a, b, c, d = by_s[s0]
            coef[i] = (a - b * s0 + c * s0 * s0 - d * s0 ** 3, b - 2 * c * s0 + 3 * d * s0 * s0,
                       c - 3 * d * s0, d)
        return cls(knots, coef)

    def __len__(self) -> int:
        return len(self.knots)

    def _index(self, s: np.ndarray) -> np.ndarray:
        # searchsorted(right) - 1 is at most len - 1: only the lower bound needs clipping
        # (np.maximum: np.clip's per-call overhead is several times larger)
        return np.maximum(np.searchsorted(self.knots, s, side="right") - 1, 0)

    def __call__(self, s, default: float = 0.0) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        if not len(self.knots):
            return np.full(s.shape, default)
        a, b, c, d = self.coef[self._index(s)].T
        return a + b * s + c * s * s + d * s * s * s

    def grad(self, s) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        if not len(self.knots):
            return np.zeros(s.shape)
        _, b, c, d = self.coef[self._index(s)].T
        return b + 2 * c * s + 3 * d * s * s

    def negate(self) -> "CubicSpline":
        return CubicSpline(self.knots.copy(), -self.coef)

    def add(self, other: "CubicSpline") -> "CubicSpline":
        """Sum on the union of knots; before a spline's first knot only the other counts."""
        if not len(other.knots):
            return self
        if not len(self.knots):
            return other
        knots = np.union1d(self.knots, other.knots)
        coef = np.zeros((len(knots), 4))
        for spline in (self, other):
            idx = np.searchsorted(spline.knots, knots, side="right") - 1
            valid = idx >= 0
            coef[valid] += spline.coef[idx[valid]]
        return CubicSpline(knots, coef)

    def get_max(self, s_start: float, s_end: float) -> float:
        """libOpenDRIVE's (approximate) maximum on [s_start, s_end]."""
        if s_start == s_end or not len(self.knots):
            return 0.0
        i0 = max(int(np.searchsorted(self.knots, s_start, side="right")) - 1, 0)
        i1 = int(np.searchsorted(self.knots, s_end, side="left"))
        vals = []
        for i in range(i0, i1):
            lo = max(self.knots[i], s_start)
            hi = s_end if i + 1 == i1 else min(self.knots[i + 1], s_end)
            a, b, c, d = self.coef[i]
            f = lambda x: a + b * x + c * x * x + d * x ** 3  # noqa: E731
            if d != 0:
                disc = c * c - 3 * b * d  # NaN when negative, as np.sqrt gave (max/min keep it)
                ext = ((math.sqrt(disc) if disc >= 0 else math.nan) - c) / (3 * d)
                vals.append(max(f(min(max(ext, lo), hi)), f(min(max(-ext, lo), hi))))
            elif c != 0:
                vals.append(f(min(max(-b / (2 * c), lo), hi)))
            else:
                vals.append(f(lo))
        return float(max(vals)) if vals else 0.0

    def sample_s(self, eps: float, s_start: float, s_end: float) -> np.ndarray:
        """libOpenDRIVE's ``approximate_linear``: s values that linearise the spline."""
        if s_start == s_end or not len(self.knots):
            return np.empty(0)
        i0 = max(int(np.searchsorted(self.knots, s_start, side="right")) - 1, 0)
        i1 = int(np.searchsorted(self.knots, s_end, side="left"))
        # pieces as Python lists, one array at the end: a profile piece has a handful of
        # samples, and per-piece numpy calls cost more than computing them
        knots = self.knots  # numpy scalars, as before: they overflow to inf, Python floats raise
        coef = self.coef.tolist()
        values: list[float] = []
        pieces = 0
        for i in range(i0, i1):
            lo = max(knots[i], s_start)
            hi = s_end if i + 1 == i1 else min(knots[i + 1], s_end)
            values.extend(_poly_sample_list(*coef[i], lo, hi, eps))
            pieces += 1
        if pieces > 1:  # sorted unique, as np.unique gave (no NaN: each piece drops them)
            values = sorted(set(values))
        return np.array(values, dtype=float)
