"""planView geometries: position, tangent and linear sampling, vectorised over s.

Every geometry evaluates arrays of the road's ``s`` at once. Sampling comes in two
flavours:

* default (``compat=False``): every geometry is sampled so that the chord error of
  the polyline stays below ``eps`` (arcs from the radius, spirals and poly3 from the
  largest curvature on the piece, paramPoly3 by Bézier flattening);
* ``compat=True``: libOpenDRIVE 0.6's own sampling, which GDAL's XODR driver uses —
  arcs every 0.01 rad whatever ``eps`` says, spirals every ``10·eps`` metres,
  paramPoly3 by Bézier flattening at ``eps``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hdgis.xodr._poly import MAX_SAMPLES, TooManySamples, bezier_control_points, flatten_cubic_bezier

__all__ = ["Geometry", "Line", "Arc", "Spiral", "Poly3", "ParamPoly3"]


def _chord_step(curvature: float, eps: float, length: float) -> float:
    """Arc-length step whose chord deviates at most ``eps`` from a circle of that curvature."""
    curvature = abs(curvature)
    if curvature < 1e-12:
        return length if length > 0 else 1.0
    radius = 1.0 / curvature
    if eps >= radius:
        return radius  # a full radian: the tolerance is coarser than the curve itself
    return 2.0 * math.acos(1.0 - eps / radius) * radius


def _steps(s0: float, length: float, step: float) -> np.ndarray:
    """s0, s0+step, ... (< s0+length), then s0+length; like libOpenDRIVE's accumulation loops."""
    end = s0 + length
    if not step > 0 or not np.isfinite(step) or length <= 0:
        return np.array([s0, end]) if length > 0 else np.array([s0])
    n = math.ceil(length / step) + 1
    if n > MAX_SAMPLES:
        raise TooManySamples(f"a {length:g} m geometry sampled every {step:.3g} m would need {n:.3g} "
                             f"samples (more than {MAX_SAMPLES})")
    vals = np.cumsum(np.concatenate([[s0], np.full(n, step)]))
    vals = vals[vals < end]
    return np.unique(np.append(vals, end))


@dataclass
class Geometry:
    """One ``<geometry>`` record: start ``s``, start point, heading and length."""

    s: float
    x: float
    y: float
    hdg: float
    length: float
    sourceline: int | None = field(default=None, compare=False)

    kind = "geometry"

    def xy(self, s: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def tangent(self, s: np.ndarray, compat: bool = False) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def sample(self, eps: float, compat: bool, t_max: float = 0.0) -> np.ndarray:  # pragma: no cover
        """s values linearising the piece; outside compat mode the chord error stays below eps
        on every offset curve up to ``t_max`` metres from the reference line too."""
        raise NotImplementedError


@dataclass
class Line(Geometry):
    kind = "line"

    def xy(self, s):
        ds = np.asarray(s, dtype=float) - self.s
        return np.stack([self.x + math.cos(self.hdg) * ds, self.y + math.sin(self.hdg) * ds], axis=-1)

    def tangent(self, s, compat=False):
        s = np.asarray(s, dtype=float)
        return np.broadcast_to(np.array([math.cos(self.hdg), math.sin(self.hdg)]), s.shape + (2,)).copy()

    def sample(self, eps, compat, t_max=0.0):
        return np.array([self.s, self.s + self.length])


def _offset_eps(eps: float, curvature: float, t_max: float) -> float:
    """Tolerance on the reference line so that curves offset by up to t_max stay within eps."""
    return eps / (1.0 + abs(curvature) * t_max)


@dataclass
class Arc(Geometry):
    curvature: float = 0.0
    kind = "arc"

    def xy(self, s):
        ds = np.asarray(s, dtype=float) - self.s
        k = self.curvature
        if k == 0:
            return Line.xy(self, s)
        ang = self.hdg + ds * k - math.pi / 2
        r = 1.0 / k
        return np.stack([r * (np.cos(ang) - math.sin(self.hdg)) + self.x,
                         r * (np.sin(ang) + math.cos(self.hdg)) + self.y], axis=-1)

    def tangent(self, s, compat=False):
        h = self.hdg + (np.asarray(s, dtype=float) - self.s) * self.curvature
        return np.stack([np.cos(h), np.sin(h)], axis=-1)

    def sample(self, eps, compat, t_max=0.0):
        if self.curvature == 0:
            return np.array([self.s, self.s + self.length])
        if compat:
            step = 0.01 / abs(self.curvature)
        else:
            step = _chord_step(self.curvature, _offset_eps(eps, self.curvature, t_max), self.length)
        return _steps(self.s, self.length, step)


#: |x| up to which :func:`fresnel` sums its power series (absolute error below 1e-13 there);
#: road spirals stay far below it (x² = 2·heading change / π: |x| = 2 is a full turn).
_SERIES_LIMIT = 2.0
_SERIES_TERMS = 48  # z^k / k! < 1e-19 for z = π/2 · 2² and k = 48


def fresnel(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fresnel integrals S(x), C(x) (normalised: ∫ sin/cos(π t²/2) dt from 0 to x).

    The Maclaurin series in z = π x²/2 for |x| <= 2, where its cancellation costs at
    most e^z ≈ 535 ulp; scipy.special.fresnel beyond (imported only then: scipy.special
    takes ~0.3 s to import, more than converting most maps).

    >>> s, c = fresnel(np.array([0.0, 1.0]))
    >>> bool(abs(c[1] - 0.7798934003768228) < 1e-14 and abs(s[1] - 0.4382591473903548) < 1e-14)
    True
    """
    x = np.asarray(x, dtype=float)
    shape = x.shape
    x = x.reshape(-1)
    small = np.abs(x) <= _SERIES_LIMIT
    xs = np.where(small, x, 0.0)
    z = 0.5 * math.pi * xs * xs
    term = np.ones_like(xs)  # z^k / k!
    c_sum = np.zeros_like(xs)
    s_sum = np.zeros_like(xs)
    z_max = float(z.max()) if z.size else 0.0
    for k in range(_SERIES_TERMS):
        sign = 1.0 if k % 4 < 2 else -1.0
        if k % 2 == 0:
            c_sum += sign * term / (2 * k + 1)
        else:
            s_sum += sign * term / (2 * k + 1)
        term = term * z / (k + 1)
        # past k > z the terms shrink monotonically: stop once the largest is negligible
        # (road spirals have z < 0.2: 8 terms instead of 48)
        if k > z_max and k % 4 == 3 and float(term.max(initial=0.0)) < 1e-18:
            break
    s_val, c_val = xs * s_sum, xs * c_sum
    if not small.all():
        from scipy.special import fresnel as scipy_fresnel

        big_s, big_c = scipy_fresnel(x[~small])
        s_val[~small], c_val[~small] = big_s, big_c
    return s_val.reshape(shape), c_val.reshape(shape)


def _odr_spiral(s: np.ndarray, c_dot: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clothoid of curvature ``c_dot·s`` from the origin heading +x: x, y, heading."""
    a = math.sqrt(math.pi / abs(c_dot))
    fs, fc = fresnel(s / a)
    x = a * fc
    y = a * fs * (1.0 if c_dot > 0 else -1.0)
    return x, y, s * s * c_dot * 0.5


@dataclass
class Spiral(Geometry):
    curv_start: float = 0.0
    curv_end: float = 0.0
    kind = "spiral"

    def __post_init__(self) -> None:
        self.c_dot = (self.curv_end - self.curv_start) / self.length if self.length > 0 else 0.0
        if self.c_dot != 0:
            self.s_origin = self.curv_start / self.c_dot
            x0, y0, h0 = _odr_spiral(np.array(self.s_origin), self.c_dot)
            self.x_origin, self.y_origin, self.hdg_origin = float(x0), float(y0), float(h0)

    def xy(self, s):
        s = np.asarray(s, dtype=float)
        xs, ys, _ = _odr_spiral(s - self.s + self.s_origin, self.c_dot)
        rot = self.hdg - self.hdg_origin
        dx, dy = xs - self.x_origin, ys - self.y_origin
        return np.stack([math.cos(rot) * dx - math.sin(rot) * dy + self.x,
                         math.sin(rot) * dx + math.cos(rot) * dy + self.y], axis=-1)

    def tangent(self, s, compat=False):
        s = np.asarray(s, dtype=float)
        u = s - self.s + self.s_origin
        h = u * u * self.c_dot * 0.5 + self.hdg - self.hdg_origin
        return np.stack([np.cos(h), np.sin(h)], axis=-1)

    def sample(self, eps, compat, t_max=0.0):
        if compat:
            step = 10.0 * eps
        else:
            k = max(abs(self.curv_start), abs(self.curv_end))
            step = _chord_step(k, _offset_eps(eps, k, t_max), self.length)
        return _steps(self.s, self.length, step)


def _cubic(coef: np.ndarray, p: np.ndarray) -> np.ndarray:
    a, b, c, d = coef
    return a + p * (b + p * (c + p * d))


def _cubic_grad(coef: np.ndarray, p: np.ndarray) -> np.ndarray:
    _, b, c, d = coef
    return b + p * (2 * c + 3 * d * p)


@dataclass
class Poly3(Geometry):
    """Deprecated cubic ``v(u)`` in the local u/v frame; ``s`` is mapped to ``u`` by arc length."""

    a: float = 0.0
    b: float = 0.0
    c: float = 0.0
    d: float = 0.0
    kind = "poly3"

    def __post_init__(self) -> None:
        coef = np.array([self.a, self.b, self.c, self.d])
        self._coef = coef
        # u_max: the local abscissa whose arc length equals the record's length
        u = np.linspace(0.0, max(self.length, 1e-9) * 1.5, 3001)
        ds = np.sqrt(1.0 + _cubic_grad(coef, u) ** 2)
        arclen = np.concatenate([[0.0], np.cumsum(0.5 * (ds[1:] + ds[:-1]) * np.diff(u))])
        self._u_of_len = (arclen, u)

    def _u(self, s):
        arclen, u = self._u_of_len
        return np.interp(np.asarray(s, dtype=float) - self.s, arclen, u)

    def xy(self, s):
        u = self._u(s)
        v = _cubic(self._coef, u)
        ch, sh = math.cos(self.hdg), math.sin(self.hdg)
        return np.stack([self.x + ch * u - sh * v, self.y + sh * u + ch * v], axis=-1)

    def tangent(self, s, compat=False):
        u = self._u(s)
        dv = _cubic_grad(self._coef, u)
        h = self.hdg + np.arctan(dv)
        return np.stack([np.cos(h), np.sin(h)], axis=-1)

    def sample(self, eps, compat, t_max=0.0):
        u = np.linspace(0, self._u(self.s + self.length), 201)
        dv = _cubic_grad(self._coef, u)
        d2v = 2 * self.c + 6 * self.d * u
        kmax = float(np.max(np.abs(d2v) / (1 + dv * dv) ** 1.5))
        return _steps(self.s, self.length, _chord_step(kmax, _offset_eps(eps, kmax, t_max), self.length))


@dataclass
class ParamPoly3(Geometry):
    """Parametric cubic u(p), v(p); ``normalized`` p in [0, 1] or ``arcLength`` p in metres."""

    coef_u: tuple = (0.0, 0.0, 0.0, 0.0)
    coef_v: tuple = (0.0, 0.0, 0.0, 0.0)
    normalized: bool = True
    kind = "paramPoly3"

    def __post_init__(self) -> None:
        cu = np.array(self.coef_u, dtype=float)
        cv = np.array(self.coef_v, dtype=float)
        if not self.normalized:  # rescale to p in [0, 1]
            scale = np.array([1.0, self.length, self.length ** 2, self.length ** 3])
            cu, cv = cu * scale, cv * scale
        self._cu, self._cv = cu, cv
        self._ctrl = bezier_control_points(np.stack([cu, cv], axis=1))
        self._arclen_table = None

    def _table(self):
        """libOpenDRIVE's arc length -> p table (chords of a 1 cm flattening, plus length -> 1)."""
        if self._arclen_table is None:
            p = flatten_cubic_bezier(self._ctrl, 1e-2)
            pts = np.stack([_cubic(self._cu, p), _cubic(self._cv, p)], axis=1)
            arclen = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
            table = dict(zip(arclen.tolist(), p.tolist()))
            table[self.length] = 1.0
            keys = np.array(sorted(table))
            self._arclen_table = (keys, np.array([table[k] for k in keys]))
        return self._arclen_table

    def _p(self, s, compat):
        ds = np.asarray(s, dtype=float) - self.s
        if compat:
            keys, ps = self._table()
            return np.interp(np.clip(ds, 0.0, self.length), keys, ps)
        return ds / self.length if self.length > 0 else np.zeros_like(ds)

    def _uv_to_xy(self, u, v):
        ch, sh = math.cos(self.hdg), math.sin(self.hdg)
        return np.stack([ch * u - sh * v, sh * u + ch * v], axis=-1)

    def xy(self, s, compat=False):
        p = self._p(s, compat)
        xy = self._uv_to_xy(_cubic(self._cu, p), _cubic(self._cv, p))
        xy[..., 0] += self.x
        xy[..., 1] += self.y
        return xy

    def tangent(self, s, compat=False):
        """Unit tangent; in compat mode libOpenDRIVE's dB/dp, whose length is ~ the record's length."""
        p = self._p(s, compat)
        d = self._uv_to_xy(_cubic_grad(self._cu, p), _cubic_grad(self._cv, p))
        if compat:
            return d
        n = np.linalg.norm(d, axis=-1, keepdims=True)
        return d / np.where(n > 0, n, 1.0)

    def sample(self, eps, compat, t_max=0.0):
        if not compat and t_max > 0:
            p = np.linspace(0.0, 1.0, 65)
            du, dv = _cubic_grad(self._cu, p), _cubic_grad(self._cv, p)
            d2u = 2 * self._cu[2] + 6 * self._cu[3] * p
            d2v = 2 * self._cv[2] + 6 * self._cv[3] * p
            speed = np.maximum(np.hypot(du, dv), 1e-12)
            kmax = float(np.max(np.abs(du * d2v - dv * d2u) / speed ** 3))
            eps = _offset_eps(eps, kmax, t_max)
        return flatten_cubic_bezier(self._ctrl, eps) * self.length + self.s
