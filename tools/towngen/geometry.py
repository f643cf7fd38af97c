"""Plan view and profiles: OpenDRIVE's reference-line primitives and cubic records.

Each primitive gives, for distances ds from its start, the position (u, v) and
heading change in its own start frame; :class:`towngen.road.Road` turns that into
map coordinates."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np


_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(24)


def _integrate(func: Callable[[np.ndarray], np.ndarray], upper: np.ndarray) -> np.ndarray:
    """∫_0^upper func for each upper bound (Gauss-Legendre, exact for smooth integrands)."""
    upper = np.asarray(upper, dtype=float)
    sigma = 0.5 * upper[..., None] * (_GL_NODES + 1.0)
    return 0.5 * upper * np.sum(_GL_WEIGHTS * func(sigma), axis=-1)


@dataclass(frozen=True)
class Line:
    length: float

    def local(self, ds: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return ds, np.zeros_like(ds), np.zeros_like(ds)


@dataclass(frozen=True)
class Arc:
    length: float
    curvature: float

    def local(self, ds: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        k = self.curvature
        return np.sin(k * ds) / k, (1.0 - np.cos(k * ds)) / k, k * ds


@dataclass(frozen=True)
class Spiral:
    """Clothoid: curvature changes linearly from ``curv_start`` to ``curv_end``."""

    length: float
    curv_start: float
    curv_end: float

    def _heading(self, sigma: np.ndarray) -> np.ndarray:
        rate = (self.curv_end - self.curv_start) / self.length
        return self.curv_start * sigma + 0.5 * rate * sigma**2

    def local(self, ds: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        u = _integrate(lambda x: np.cos(self._heading(x)), ds)
        v = _integrate(lambda x: np.sin(self._heading(x)), ds)
        return u, v, self._heading(ds)


@dataclass(frozen=True)
class ParamPoly3:
    """u(p), v(p) cubic in p; p = ds/length ('normalized') or p = ds ('arcLength')."""

    length: float
    u: tuple[float, float, float, float]
    v: tuple[float, float, float, float]
    p_range: str

    def _p(self, ds: np.ndarray) -> np.ndarray:
        return ds / self.length if self.p_range == "normalized" else ds

    def local(self, ds: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p = self._p(ds)
        (au, bu, cu, du), (av, bv, cv, dv) = self.u, self.v
        u = au + p * (bu + p * (cu + p * du))
        v = av + p * (bv + p * (cv + p * dv))
        heading = np.arctan2(bv + p * (2 * cv + 3 * dv * p), bu + p * (2 * cu + 3 * du * p))
        return u, v, heading


Primitive = Line | Arc | Spiral | ParamPoly3


def s_bend(run: float, offset: float) -> ParamPoly3:
    """A 'normalized' paramPoly3 moving sideways by ``offset`` over ``run``, straight at both ends."""
    u = (0.0, run, 0.0, 0.0)
    v = (0.0, 0.0, 3.0 * offset, -2.0 * offset)

    def speed(p: np.ndarray) -> np.ndarray:  # |d(u, v)/dp|
        return np.hypot(run, 6.0 * offset * p * (1.0 - p))

    length = float(_integrate(speed, np.array(1.0)))
    return ParamPoly3(length, u, v, "normalized")


def bend(length: float, turn: float) -> ParamPoly3:
    """An 'arcLength' paramPoly3 turning by ``turn`` rad with zero curvature at its end.

    v(p) = c p² + d p³ with v''(length) = 0 and v'(length) = tan(turn); u(p) is the
    cubic that keeps |(u', v')| closest to 1, so that p stays (almost) arc length.
    """
    d = -math.tan(turn) / (3.0 * length**2)
    c = -3.0 * d * length
    p = np.linspace(0.0, length, 201)
    dv = 2 * c * p + 3 * d * p**2
    du_target = np.sqrt(1.0 - dv**2) - 1.0          # u'(p) - 1 = 2 cu p + 3 du p²
    design = np.stack([2 * p, 3 * p**2], axis=1)
    (cu, du), *_ = np.linalg.lstsq(design, du_target, rcond=None)
    return ParamPoly3(length, (0.0, 1.0, float(cu), float(du)), (0.0, 0.0, c, d), "arcLength")


def pose_after(primitives: Sequence[Primitive], start: tuple[float, float, float]
               ) -> list[tuple[float, float, float]]:
    """The start pose of every primitive and the end pose of the last one."""
    poses = [start]
    for prim in primitives:
        x, y, h = poses[-1]
        u, v, dh = (float(a) for a in prim.local(np.array(prim.length)))
        poses.append((x + u * math.cos(h) - v * math.sin(h),
                      y + u * math.sin(h) + v * math.cos(h), h + dh))
    return poses


def placed(primitives: Sequence[Primitive], *, start: tuple[float, float, float] | None = None,
           end: tuple[float, float, float] | None = None) -> tuple[float, float, float]:
    """The start pose that makes the primitives begin at ``start`` or finish at ``end``."""
    if start is not None:
        return start
    assert end is not None
    _, _, dh_total = pose_after(primitives, (0.0, 0.0, 0.0))[-1]
    h0 = end[2] - dh_total
    xe, ye, _ = pose_after(primitives, (0.0, 0.0, h0))[-1]
    return end[0] - xe, end[1] - ye, h0


@dataclass(frozen=True)
class Cubic:
    """One record a + b ds + c ds² + d ds³ valid from ``s`` (or sOffset) on."""

    s: float
    a: float
    b: float = 0.0
    c: float = 0.0
    d: float = 0.0


def hermite(knots: Sequence[tuple[float, float, float]]) -> list[Cubic]:
    """Piecewise cubics through (s, value, slope) knots: value and slope are continuous."""
    out = []
    for (s0, z0, m0), (s1, z1, m1) in zip(knots, knots[1:]):
        h = s1 - s0
        delta = (z1 - z0) / h
        out.append(Cubic(s0, z0, m0, (3 * delta - 2 * m0 - m1) / h, (m0 + m1 - 2 * delta) / h**2))
    return out


def ramp(s0: float, s1: float, v0: float, v1: float) -> list[Cubic]:
    """A smooth (zero-slope at both ends) cubic transition from v0 to v1, then constant."""
    return [Cubic(s0, *smooth(s1 - s0, v0, v1)), Cubic(s1, v1)]


def smooth(length: float, v0: float, v1: float) -> tuple[float, float, float, float]:
    """(a, b, c, d) of the cubic from v0 to v1 over ``length`` with zero slope at both ends."""
    delta = v1 - v0
    return v0, 0.0, 3.0 * delta / length**2, -2.0 * delta / length**3


def evaluate(records: Sequence[Cubic], s: np.ndarray, origin: float = 0.0) -> np.ndarray:
    """Value of a record list at s (records start at origin + record.s)."""
    s = np.asarray(s, dtype=float)
    if not records:
        return np.zeros_like(s)
    starts = np.array([origin + r.s for r in records])
    index = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(records) - 1)
    coef = np.array([(r.a, r.b, r.c, r.d) for r in records])[index]
    ds = s - starts[index]
    return coef[..., 0] + ds * (coef[..., 1] + ds * (coef[..., 2] + ds * coef[..., 3]))
