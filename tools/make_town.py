#!/usr/bin/env python3
"""Generate hdgis' sample scene ``sample_data/town.xodr`` (ASAM OpenDRIVE 1.6).

The scene is invented (so it can be redistributed under the project's MIT
licence): a few hundred metres of urban streets around one signalised 4-way
junction, placed in ETRS89 / UTM zone 32N near Braunschweig. Every number that
must agree with another one -- where a road ends and the next begins, the
heading there, lateral positions of lanes that objects stand beside -- is
computed here, never typed in, and the script refuses to write a scene whose
reference lines are discontinuous or whose objects stand on a driving lane.

The output is deterministic: the same script writes the same bytes.

Usage::

    .venv/bin/python tools/make_town.py                       # -> sample_data/town.xodr
    .venv/bin/python tools/make_town.py -o /tmp/t.xodr --plot build/town.png
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from lxml import etree

REPO = Path(__file__).resolve().parents[1]
DEFAULT_OUTPUT = REPO / "sample_data" / "town.xodr"

# ---- Where and how big ---------------------------------------------------------
#: UTM 32N coordinates of the junction centre (a Braunschweig-like spot).
ORIGIN_E, ORIGIN_N = 604_000.0, 5_792_000.0
#: ETRS89 / UTM zone 32N as a PROJ string (the form OpenDRIVE 1.6 mandates).
GEO_REFERENCE = "+proj=utm +zone=32 +ellps=GRS80 +towgs84=0,0,0,0,0,0,0 +units=m +no_defs"
#: Elevation of the junction plateau (m above sea level, like Braunschweig).
Z_JUNCTION = 70.0
#: Half the side of the square junction area: the arms start/end this far from the centre.
JUNCTION_HALF = 12.0

W_DRIVING = 3.25   # lane width of every driving lane
W_CURB = 0.15      # curb stone
W_SIDEWALK = 2.5
W_BIKE = 1.85
W_PARKING = 2.3
W_STRIP = 3.0      # tree strip between curb and sidewalk (Lindenallee)
W_BORDER = 1.0     # hard strip outside the sidewalk on the outer side of the curve
H_CURB = 0.12      # height of curb, sidewalk and strips above the carriageway
DASH_WIDTH = 0.12  # German "Schmalstrich"
BOLD_WIDTH = 0.25  # German "Breitstrich" (bike lane boundary)


def number(value: float) -> str:
    """An attribute value: 12 significant digits, shortest round-trip form."""
    value = float(format(float(value), ".12g"))
    return repr(0.0 if value == 0.0 else value)


# =============================================================================
# Plan view: the reference-line primitives of OpenDRIVE
# =============================================================================
# Each primitive gives, for distances ds from its start, the position (u, v) and
# heading change in its own start frame; Road turns that into map coordinates.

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


# =============================================================================
# Cubic records (elevation, superelevation, laneOffset, lane width)
# =============================================================================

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
    return [Cubic(s0, *_smooth(s1 - s0, v0, v1)), Cubic(s1, v1)]


def _smooth(length: float, v0: float, v1: float) -> tuple[float, float, float, float]:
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


# =============================================================================
# Lanes and roads
# =============================================================================

@dataclass(frozen=True)
class MarkLine:
    length: float
    space: float
    t_offset: float = 0.0
    s_offset: float = 0.0
    width: float = DASH_WIDTH
    rule: str | None = None


@dataclass(frozen=True)
class Mark:
    s_offset: float
    type: str
    width: float | None = DASH_WIDTH
    weight: str = "standard"
    color: str = "standard"
    lines: tuple[MarkLine, ...] = ()           # <type><line>: a repeated pattern
    type_name: str | None = None
    explicit: tuple[tuple[float, float], ...] = ()  # (sOffset, length) of each explicit line
    lane_change: str | None = None


def dashed(s_offset: float, name: str, length: float, space: float, width: float = DASH_WIDTH,
           lane_change: str | None = None) -> Mark:
    return Mark(s_offset, "broken", width, lines=(MarkLine(length, space, width=width),),
                type_name=name, lane_change=lane_change)


def solid(s_offset: float, width: float = DASH_WIDTH, weight: str = "standard") -> Mark:
    return Mark(s_offset, "solid", width, weight=weight, lane_change="none")


@dataclass
class Lane:
    id: int
    type: str
    widths: list[Cubic]                      # sOffset relative to the section start
    marks: list[Mark] = field(default_factory=list)
    height: float | None = None              # raised by this much (inner = outer)
    predecessor: int | None = None
    successor: int | None = None


@dataclass
class Section:
    s: float
    lanes: list[Lane]                        # left and right lanes, any order
    center_marks: list[Mark] = field(default_factory=list)

    def side(self, sign: int) -> list[Lane]:
        return sorted((lane for lane in self.lanes if lane.id * sign > 0), key=lambda ln: abs(ln.id))

    def lane(self, lane_id: int) -> Lane:
        return next(lane for lane in self.lanes if lane.id == lane_id)


@dataclass
class RoadLink:
    element_type: str            # "road" or "junction"
    element_id: str
    contact: str | None = None   # "start" / "end" for roads


@dataclass
class Road:
    id: str
    name: str
    start: tuple[float, float, float]
    geometry: list[Primitive]
    sections: list[Section]
    junction: str = "-1"
    predecessor: RoadLink | None = None
    successor: RoadLink | None = None
    speed_kmh: int | None = 50
    elevation: list[Cubic] = field(default_factory=lambda: [Cubic(0.0, Z_JUNCTION)])
    superelevation: list[Cubic] = field(default_factory=list)
    lane_offset: list[Cubic] = field(default_factory=list)
    objects: list[dict] = field(default_factory=list)
    signals: list[dict] = field(default_factory=list)

    @property
    def length(self) -> float:
        return sum(p.length for p in self.geometry)

    def geometry_starts(self) -> list[tuple[float, float, float, float]]:
        """(s, x, y, hdg) of every primitive, local coordinates."""
        poses = pose_after(self.geometry, self.start)
        s = np.concatenate([[0.0], np.cumsum([p.length for p in self.geometry])])
        return [(float(s[i]), *poses[i]) for i in range(len(self.geometry))]

    def pose(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reference-line x, y, heading at s (local coordinates)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        starts = self.geometry_starts()
        s0 = np.array([g[0] for g in starts])
        index = np.clip(np.searchsorted(s0, s, side="right") - 1, 0, len(starts) - 1)
        x, y, h = np.empty_like(s), np.empty_like(s), np.empty_like(s)
        for i, prim in enumerate(self.geometry):
            sel = index == i
            if not sel.any():
                continue
            _, gx, gy, gh = starts[i]
            u, v, dh = prim.local(s[sel] - s0[i])
            x[sel] = gx + u * math.cos(gh) - v * math.sin(gh)
            y[sel] = gy + u * math.sin(gh) + v * math.cos(gh)
            h[sel] = gh + dh
        return x, y, h

    def point(self, s: np.ndarray, t: np.ndarray) -> np.ndarray:
        """(N, 2) local map coordinates of road coordinates (s, t)."""
        x, y, h = self.pose(s)
        t = np.broadcast_to(np.asarray(t, dtype=float), x.shape)
        return np.stack([x - t * np.sin(h), y + t * np.cos(h)], axis=-1)

    def section_at(self, s: float) -> Section:
        return [sec for sec in self.sections if sec.s <= s + 1e-9][-1]

    def section_end(self, section: Section) -> float:
        later = [sec.s for sec in self.sections if sec.s > section.s]
        return later[0] if later else self.length

    def border(self, s: np.ndarray, lane_id: int, section: Section | None = None) -> np.ndarray:
        """t of the outer border of ``lane_id`` at s (lane 0: the lane offset)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        t = evaluate(self.lane_offset, s)
        if lane_id == 0:
            return t
        section = section or self.section_at(float(s[0]))
        sign = 1 if lane_id > 0 else -1
        for lane in section.side(sign):
            if abs(lane.id) > abs(lane_id):
                break
            t = t + sign * evaluate(lane.widths, s, section.s)
        return t

    def lane_span(self, s: float, lane_id: int) -> tuple[float, float]:
        """(inner, outer) t of a lane at s."""
        inner = lane_id - (1 if lane_id > 0 else -1)
        return float(self.border(s, inner)[0]), float(self.border(s, lane_id)[0])

    def curb_side_t(self, s: float, sign: int, lane_type: str = "sidewalk", into: float = 0.5) -> float:
        """t ``into`` metres inside the first lane of ``lane_type`` on one side, from its inner edge."""
        lane = next(ln for ln in self.section_at(s).side(sign) if ln.type == lane_type)
        inner, _ = self.lane_span(s, lane.id)
        return inner + sign * into

    def outer_t(self, s: float, sign: int) -> float:
        """t of the outermost lane border on one side."""
        lanes = self.section_at(s).side(sign)
        return float(self.border(s, lanes[-1].id)[0])

    def z(self, s: np.ndarray) -> np.ndarray:
        return evaluate(self.elevation, s)

    def contact_pose(self, contact: str) -> tuple[float, float, float]:
        x, y, h = self.pose(0.0 if contact == "start" else self.length)
        return float(x[0]), float(y[0]), float(h[0])


def urban_lanes(sign: int, start_id: int = 1, sidewalk: float = W_SIDEWALK) -> list[Lane]:
    """Curb then sidewalk (both raised), numbered outward from ``start_id`` on one side."""
    return [Lane(sign * start_id, "curb", [Cubic(0.0, W_CURB)], height=H_CURB),
            Lane(sign * (start_id + 1), "sidewalk", [Cubic(0.0, sidewalk)], height=H_CURB)]


def standard_side(sign: int, edge: Mark | None = None) -> list[Lane]:
    """The cross-section every arm has at the junction: driving, curb, sidewalk."""
    driving = Lane(sign, "driving", [Cubic(0.0, W_DRIVING)], [edge] if edge else [])
    return [driving, *urban_lanes(sign, 2)]


def link_lanes(section: Section, mapping: dict[int, int], attr: str) -> None:
    for lane in section.lanes:
        if lane.id in mapping:
            setattr(lane, attr, mapping[lane.id])


def chain_sections(road: Road, maps: Sequence[dict[int, int]]) -> None:
    """Set lane successor/predecessor between consecutive sections from id maps."""
    for before, after, mapping in zip(road.sections, road.sections[1:], maps):
        link_lanes(before, mapping, "successor")
        link_lanes(after, {v: k for k, v in mapping.items()}, "predecessor")


# =============================================================================
# Objects and signals (as attribute dicts, written as they are)
# =============================================================================

_ids = {"object": 1000, "signal": 2000}


def next_id(kind: str) -> str:
    _ids[kind] += 1
    return str(_ids[kind])


def cylinder(road: Road, s: float, t: float, type_: str, name: str, radius: float, height: float,
             **extra) -> dict:
    obj = {"attrs": dict(id=next_id("object"), name=name, type=type_, s=s, t=t, zOffset=0.0,
                         orientation="none", radius=radius, height=height, hdg=0.0, pitch=0.0,
                         roll=0.0, dynamic="no")}
    obj["attrs"].update(extra)
    road.objects.append(obj)
    return obj


def box(road: Road, s: float, t: float, type_: str, name: str, length: float, width: float,
        height: float, hdg: float = 0.0) -> dict:
    obj = {"attrs": dict(id=next_id("object"), name=name, type=type_, s=s, t=t, zOffset=0.0,
                         orientation="none", length=length, width=width, height=height, hdg=hdg,
                         pitch=0.0, roll=0.0, dynamic="no")}
    road.objects.append(obj)
    return obj


def outline_local(road: Road, s: float, t: float, type_: str, name: str, corners: Sequence[tuple[float, float]],
                  height: float, hdg: float = 0.0, fill: str | None = None, **children) -> dict:
    """An object whose shape is an outline of cornerLocal (u, v) points around (s, t)."""
    attrs = dict(id=next_id("object"), name=name, type=type_, s=s, t=t, zOffset=0.0,
                 orientation="none", height=height, hdg=hdg, pitch=0.0, roll=0.0, dynamic="no")
    obj = {"attrs": attrs, "outline": ("local", [(u, v, 0.0, height) for u, v in corners], fill)}
    obj.update(children)
    road.objects.append(obj)
    return obj


def world_outline(road: Road, s: float, t: float, type_: str, name: str,
                  polygon: Sequence[tuple[float, float]], height: float) -> dict:
    """An outline designed in local map coordinates, written as cornerLocal around (s, t)."""
    x, y, h = (float(a[0]) for a in road.pose(s))
    ox, oy = road.point(s, t)[0]
    c, sn = math.cos(h), math.sin(h)
    corners = [((px - ox) * c + (py - oy) * sn, -(px - ox) * sn + (py - oy) * c) for px, py in polygon]
    return outline_local(road, s, t, type_, name, corners, height)


def building(road: Road, s0: float, s1: float, sign: int, setback: float, depth: float,
             height: float, name: str = "building") -> dict:
    """A rectangular building whose front runs from s0 to s1, ``setback`` behind the road's outer edge."""
    t0 = road.outer_t(s0, sign) + sign * setback
    t1 = road.outer_t(s1, sign) + sign * setback
    front = road.point(np.array([s0, s1]), np.array([t0, t1]))
    along = front[1] - front[0]
    along /= np.linalg.norm(along)
    outward = sign * np.array([-along[1], along[0]])
    polygon = [front[0], front[1], front[1] + depth * outward, front[0] + depth * outward]
    if sign < 0:
        polygon = polygon[::-1]  # counter-clockwise either way
    return world_outline(road, s0, t0, "building", name, [tuple(p) for p in polygon], height)


def signal(road: Road, s: float, t: float, *, type_: str, subtype: str = "-1", name: str,
           orientation: str, z_offset: float, width: float, height: float, dynamic: bool = False,
           value: float | None = None, unit: str | None = None, lanes: tuple[int, int] | None = None,
           pole: bool = True) -> dict:
    attrs = dict(id=next_id("signal"), name=name, s=s, t=t, zOffset=z_offset, hOffset=0.0,
                 pitch=0.0, roll=0.0, orientation=orientation, dynamic="yes" if dynamic else "no",
                 country="DE", countryRevision="2017", type=type_, subtype=subtype)
    if value is not None:
        attrs.update(value=value, unit=unit)
    attrs.update(height=height, width=width)
    sig = {"attrs": attrs, "validity": lanes}
    road.signals.append(sig)
    if pole:  # the post it is mounted on: a plain pole up to the top of the sign
        cylinder(road, s, t, "pole", "trafficLightPole" if dynamic else "signPost",
                 0.06 if dynamic else 0.04, round(z_offset + height, 3))
    return sig


# =============================================================================
# The scene
# =============================================================================

def centre_leitlinie(s_offset: float) -> Mark:
    """German urban centre line: 3 m dashes, 6 m gaps."""
    return dashed(s_offset, "Leitlinie", 3.0, 6.0)


def build_scene() -> tuple[list[Road], list[dict], list[dict]]:
    """All roads, the junction and the signal controllers, in local coordinates."""
    J = JUNCTION_HALF
    _ids.update(object=1000, signal=2000)  # ids restart with every build: same scene, same ids
    roads: list[Road] = []

    # --- Road 1: Hauptstraße West (arrives at the junction from the west) ------
    geom1 = [Line(30.0), s_bend(40.0, 4.0), Line(45.0)]
    r1 = Road("1", "Hauptstraße West", placed(geom1, end=(-J, 0.0, 0.0)), geom1, [], speed_kmh=50)
    len1 = r1.length
    r1.sections = [Section(0.0, [*standard_side(1, solid(0.0)), *standard_side(-1, solid(0.0))],
                           [centre_leitlinie(0.0), solid(len1 - 20.0)])]
    r1.successor = RoadLink("junction", "100")
    r1.elevation = hermite([(0.0, 71.4, -0.014), (len1, Z_JUNCTION, 0.0)])
    roads.append(r1)

    # --- Road 2: Hauptstraße Ost (leaves the junction eastwards, curves north) ---
    geom2 = [Line(25.0), Spiral(20.0, 0.0, 0.02), Arc(35.0, 0.02), Spiral(20.0, 0.02, 0.0), Line(20.0)]
    r2 = Road("2", "Hauptstraße Ost", (J, 0.0, 0.0), geom2, [], speed_kmh=50)
    bike_widths = [Cubic(0.0, *_smooth(10.0, 0.0, W_BIKE)), Cubic(10.0, W_BIKE)]
    sec2a = Section(0.0, [*standard_side(1, solid(0.0)), *standard_side(-1, solid(0.0))], [solid(0.0)])
    # a solid <line> is one piece as long as the mark's range (space 0 means "no gap" to
    # some readers and "a single piece of `length`" to libOpenDRIVE: both agree on this)
    double = Mark(0.0, "solid broken", 0.30,
                  lines=(MarkLine(88.0, 0.0, 0.09, rule="no passing"), MarkLine(3.0, 6.0, -0.09, rule="caution")),
                  type_name="Fahrstreifenbegrenzung mit Leitlinie", lane_change="increase")
    sec2b = Section(12.0, [
        *standard_side(1, solid(0.0)),
        Lane(-1, "driving", [Cubic(0.0, W_DRIVING)], [solid(0.0, BOLD_WIDTH, "bold")]),
        Lane(-2, "biking", bike_widths, [Mark(0.0, "curb", 0.15)]),
        *urban_lanes(-1, 3),
        Lane(-5, "border", [Cubic(0.0, W_BORDER)], height=H_CURB),
    ], [double, centre_leitlinie(88.0)])
    r2.sections = [sec2a, sec2b]
    chain_sections(r2, [{1: 1, 2: 2, 3: 3, -1: -1, -2: -3, -3: -4}])
    r2.predecessor = RoadLink("junction", "100")
    r2.elevation = hermite([(0.0, Z_JUNCTION, 0.0), (60.0, 70.45, 0.012), (r2.length, 71.1, 0.01)])
    # superelevation: the left curve falls towards its inside (negative = falls to the left)
    r2.superelevation = [Cubic(0.0, 0.0), *ramp(25.0, 45.0, 0.0, -0.03), *ramp(80.0, 100.0, -0.03, 0.0)]
    roads.append(r2)

    # --- Road 3: Lindenallee Nord (leaves the junction northwards, tree row) ----
    geom3 = [Line(25.0), bend(50.0, 0.12), Line(35.0)]
    r3 = Road("3", "Lindenallee Nord", (0.0, J, math.pi / 2), geom3, [], speed_kmh=30)
    strip_widths = [Cubic(0.0, *_smooth(10.0, 0.0, W_STRIP)), Cubic(10.0, W_STRIP)]
    r3.sections = [
        Section(0.0, [*standard_side(1), *standard_side(-1)], [solid(0.0)]),
        Section(12.0, [Lane(1, "driving", [Cubic(0.0, W_DRIVING)]),
                       Lane(2, "curb", [Cubic(0.0, W_CURB)], height=H_CURB),
                       Lane(3, "border", strip_widths, height=H_CURB),
                       Lane(4, "sidewalk", [Cubic(0.0, W_SIDEWALK)], height=H_CURB),
                       *standard_side(-1)], [centre_leitlinie(0.0)]),
    ]
    chain_sections(r3, [{1: 1, 2: 2, 3: 4, -1: -1, -2: -2, -3: -3}])
    r3.predecessor = RoadLink("junction", "100")
    r3.elevation = hermite([(0.0, Z_JUNCTION, 0.0), (r3.length, 71.3, 0.015)])
    roads.append(r3)

    # --- Road 4: Lindenallee Süd (arrives from the south, parking strip) --------
    geom4 = [Line(100.0)]
    r4 = Road("4", "Lindenallee Süd", placed(geom4, end=(0.0, -J, math.pi / 2)), geom4, [], speed_kmh=30)
    parking_widths = [Cubic(0.0, W_PARKING), Cubic(66.0, *_smooth(14.0, W_PARKING, 0.0))]
    surveyed_dashes = ((0.6, 3.05), (9.55, 2.95), (18.5, 3.1), (27.6, 2.9), (36.5, 3.0),
                       (45.45, 3.05), (54.6, 2.95), (63.5, 3.0))
    r4.sections = [
        Section(0.0, [*standard_side(1),
                      Lane(-1, "driving", [Cubic(0.0, W_DRIVING)],
                           [dashed(0.0, "Parkstreifenbegrenzung", 1.0, 1.0)]),
                      Lane(-2, "parking", parking_widths),
                      *urban_lanes(-1, 3)],
                [Mark(0.0, "broken", DASH_WIDTH, explicit=surveyed_dashes), solid(70.0)]),
        Section(80.0, [*standard_side(1), *standard_side(-1)], [solid(0.0)]),
    ]
    chain_sections(r4, [{1: 1, 2: 2, 3: 3, -1: -1, -3: -2, -4: -3}])
    # the reference line is the street axis; the lanes sit 1.15 m left of it while the
    # parking strip widens the right side, then come back to the axis at the junction
    r4.lane_offset = [Cubic(0.0, W_PARKING / 2), *ramp(60.0, 80.0, W_PARKING / 2, 0.0)]
    r4.successor = RoadLink("junction", "100")
    r4.elevation = hermite([(0.0, 69.3, 0.008), (r4.length, Z_JUNCTION, 0.0)])
    roads.append(r4)

    # --- Junction 100: six connecting roads -----------------------------------
    # Each is two-way: a corner arc carries the right turn on its right lane and the
    # opposite left turn on its left lane, plus the corner's curb and sidewalk.
    def arc() -> list[Primitive]:  # a right turn of radius J
        return [Arc(math.pi / 2 * J, -1.0 / J)]

    def straight_lanes() -> list[Lane]:
        return [Lane(1, "driving", [Cubic(0.0, W_DRIVING)]), Lane(-1, "driving", [Cubic(0.0, W_DRIVING)])]

    def corner_lanes() -> list[Lane]:
        return [*straight_lanes(), *urban_lanes(-1, 2)]
    connectors = [
        # id, name, start pose, geometry, lanes, (pred road, contact), (succ road, contact)
        ("101", "Hauptstraße W-O", (-J, 0.0, 0.0), [Line(2 * J)], straight_lanes(), ("1", "end"), ("2", "start")),
        ("102", "Lindenallee S-N", (0.0, -J, math.pi / 2), [Line(2 * J)], straight_lanes(), ("4", "end"), ("3", "start")),
        ("103", "Ecke Südwest", (-J, 0.0, 0.0), arc(), corner_lanes(), ("1", "end"), ("4", "end")),
        ("104", "Ecke Südost", (0.0, -J, math.pi / 2), arc(), corner_lanes(), ("4", "end"), ("2", "start")),
        ("105", "Ecke Nordost", (J, 0.0, math.pi), arc(), corner_lanes(), ("2", "start"), ("3", "start")),
        ("106", "Ecke Nordwest", (0.0, J, -math.pi / 2), arc(), corner_lanes(), ("3", "start"), ("1", "end")),
    ]
    by_id = {r.id: r for r in roads}
    connections: list[dict] = []
    for cid, name, start, geom, lanes, (pred, pcontact), (succ, scontact) in connectors:
        road = Road(cid, name, start, geom, [Section(0.0, lanes)], junction="100", speed_kmh=None,
                    predecessor=RoadLink("road", pred, pcontact), successor=RoadLink("road", succ, scontact))
        pred_sign = heading_sign(road.contact_pose("start"), by_id[pred].contact_pose(pcontact))
        succ_sign = heading_sign(road.contact_pose("end"), by_id[succ].contact_pose(scontact))
        for lane in lanes:
            lane.predecessor = pred_sign * lane.id
            lane.successor = succ_sign * lane.id
        roads.append(road)
        # traffic enters the connector from `pred` at its start on the right (negative) lanes
        # and from `succ` at its end on the left (positive) ones; sidewalks join at both ends
        for incoming, contact, sign, entering in ((pred, "start", pred_sign, lambda ln: ln.id < 0),
                                                  (succ, "end", succ_sign, lambda ln: ln.id > 0)):
            links = [(sign * ln.id, ln.id) for ln in lanes if entering(ln) or ln.type != "driving"]
            connections.append(dict(id=str(len(connections)), incomingRoad=incoming, connectingRoad=cid,
                                    contactPoint=contact, links=links))

    populate(by_id, {r.id: r for r in roads})
    controllers = [dict(id="1", name="LSA Hauptstraße/Lindenallee", sequence="0",
                        signals=[s["attrs"]["id"] for r in roads for s in r.signals
                                 if s["attrs"]["dynamic"] == "yes"])]
    return roads, connections, controllers


def heading_sign(a: tuple[float, float, float], b: tuple[float, float, float]) -> int:
    """+1 when two poses at a contact point head the same way, -1 when opposite."""
    return 1 if math.cos(a[2] - b[2]) > 0 else -1


def populate(arms: dict[str, Road], every: dict[str, Road]) -> None:
    """Objects and signals along the streets."""
    r1, r2, r3, r4 = arms["1"], arms["2"], arms["3"], arms["4"]
    len1 = r1.length

    def lamp(road: Road, s: float, sign: int) -> None:  # 7 m lamp post near the curb
        cylinder(road, s, road.curb_side_t(s, sign, into=0.45), "pole", "streetLamp", 0.1, 7.0)

    # ---- Road 1: crosswalk, stop line, traffic light, lamps, buildings, gardens
    cross = r1.border(len1 - 4.0, 2)[0]  # back of the curb
    outline_local(r1, len1 - 4.0, 0.0, "crosswalk", "zebraCrossing",
                  [(-1.5, -cross), (1.5, -cross), (1.5, cross), (-1.5, cross)], 0.0)
    outline_local(r1, len1 - 6.75, 0.0, "roadMark", "stopLine",
                  [(-0.25, -W_DRIVING), (0.25, -W_DRIVING), (0.25, 0.0), (-0.25, 0.0)], 0.0)
    signal(r1, len1 - 7.0, r1.curb_side_t(len1 - 7.0, -1), type_="1000001", name="trafficLight",
           orientation="+", z_offset=2.4, width=0.35, height=0.95, dynamic=True, lanes=(-1, -1))
    signal(r1, len1 - 3.0, r1.curb_side_t(len1 - 3.0, -1), type_="350", subtype="10", name="Fußgängerüberweg",
           orientation="+", z_offset=2.0, width=0.6, height=0.6, lanes=(-1, -1))
    signal(r1, len1 - 30.0, r1.curb_side_t(len1 - 30.0, -1), type_="306", name="Vorfahrtstraße",
           orientation="+", z_offset=2.0, width=0.6, height=0.6, lanes=(-1, -1))
    for s in (8.0, 38.0, 68.0, 98.0):
        lamp(r1, s, -1)
    for s in (23.0, 53.0, 83.0):
        lamp(r1, s, 1)
    building(r1, 2.0, 24.0, -1, 2.0, 12.0, 14.0)
    building(r1, 50.0, 66.0, 1, 1.5, 11.0, 17.0)
    building(r1, 26.0, 44.0, 1, 1.5, 12.0, 12.5)
    building(r1, 2.0, 22.0, 1, 1.5, 10.0, 11.0)
    # the corner house of the south-west block, an L-shape designed in map coordinates
    world_outline(r1, len1 - 20.0, r1.outer_t(len1 - 20.0, -1) - 2.0, "building", "cornerHouse",
                  [(-31.0, -8.0), (-9.0, -8.0), (-9.0, -26.0), (-19.0, -26.0), (-19.0, -18.0), (-31.0, -18.0)],
                  16.0)
    world_outline(r1, len1 - 20.0, r1.outer_t(len1 - 20.0, 1) + 2.0, "building", "cornerHouse",
                  [(-31.0, 8.0), (-31.0, 19.0), (-17.0, 19.0), (-17.0, 8.0)], 19.5)
    for s in (34.0, 46.0):
        cylinder(r1, s, r1.outer_t(s, -1) - 4.0, "tree", "tree", 2.6, 10.5)
    cylinder(r1, 30.0, r1.outer_t(30.0, -1) - 1.5, "vegetation", "bush", 0.8, 1.4)
    cylinder(r1, 40.0, r1.outer_t(40.0, -1) - 1.5, "vegetation", "bush", 0.9, 1.6)

    # ---- Road 2: bollards, traffic light, signs, guard rail, lamps, buildings
    t_bollard = r2.curb_side_t(14.0, 1, into=0.3)
    bollards = cylinder(r2, 14.0, t_bollard, "obstacle", "bollard", 0.1, 0.9)
    bollards["repeat"] = [dict(s=14.0, length=12.0, distance=1.5, tStart=t_bollard, tEnd=t_bollard,
                               heightStart=0.9, heightEnd=0.9, zOffsetStart=0.0, zOffsetEnd=0.0,
                               radiusStart=0.1, radiusEnd=0.1)]
    outline_local(r2, 3.25, 0.0, "roadMark", "stopLine",
                  [(-0.25, 0.0), (0.25, 0.0), (0.25, W_DRIVING), (-0.25, W_DRIVING)], 0.0)
    signal(r2, 3.5, r2.curb_side_t(3.5, 1), type_="1000001", name="trafficLight", orientation="-",
           z_offset=2.4, width=0.35, height=0.95, dynamic=True, lanes=(1, 1))
    signal(r2, 30.0, r2.curb_side_t(30.0, 1), type_="306", name="Vorfahrtstraße", orientation="-",
           z_offset=2.0, width=0.6, height=0.6, lanes=(1, 1))
    signal(r2, 34.0, r2.curb_side_t(34.0, -1), type_="274", subtype="55", name="Höchstgeschwindigkeit 50",
           orientation="+", z_offset=2.0, width=0.6, height=0.6, value=50, unit="km/h", lanes=(-1, -1))
    t_rail = r2.outer_t(50.0, -1) + W_BORDER / 2
    rail = {"attrs": dict(id=next_id("object"), name="guardRail", type="barrier", s=40.0, t=t_rail,
                          zOffset=0.0, orientation="none", height=0.9, hdg=0.0,
                          pitch=0.0, roll=0.0, dynamic="no"),
            "repeat": [dict(s=40.0, length=65.0, distance=0.0, tStart=t_rail, tEnd=t_rail,
                            heightStart=0.9, heightEnd=0.9, zOffsetStart=0.0, zOffsetEnd=0.0,
                            widthStart=0.2, widthEnd=0.2)]}
    r2.objects.append(rail)
    for s in (20.0, 48.0, 76.0, 104.0):
        lamp(r2, s, -1)
    cylinder(r2, 62.0, r2.curb_side_t(62.0, 1, into=0.45), "streetLamp", "streetLamp", 0.12, 6.5)
    for s in (34.0, 90.0):
        lamp(r2, s, 1)
    building(r2, 3.0, 27.0, 1, 2.0, 12.0, 18.0)
    building(r2, 45.0, 60.0, 1, 2.5, 10.0, 13.0)
    building(r2, 72.0, 88.0, 1, 2.5, 11.0, 15.5)
    building(r2, 24.0, 42.0, -1, 2.0, 12.0, 12.0)
    cylinder(r2, 8.0, r2.outer_t(8.0, -1) - 4.5, "tree", "tree", 2.5, 9.5)
    for s in (14.0, 17.0):
        cylinder(r2, s, r2.outer_t(s, -1) - 1.5, "vegetation", "bush", 0.8, 1.3)
    cylinder(r2, 35.0, r2.outer_t(35.0, 1) + 4.0, "tree", "tree", 3.0, 11.0)
    box(r2, 110.0, r2.outer_t(110.0, 1) + 1.2, "vegetation", "planter", 1.2, 1.2, 0.9)

    # ---- Road 3: tree row (repeat), yield and speed signs, lamps, buildings
    t_trees = float(r3.border(30.0, 2)[0]) + W_STRIP / 2
    trees = cylinder(r3, 26.0, t_trees, "tree", "linden", 1.4, 9.0)
    trees["repeat"] = [dict(s=26.0, length=81.0, distance=9.0, tStart=t_trees, tEnd=t_trees,
                            heightStart=9.0, heightEnd=9.0, zOffsetStart=0.0, zOffsetEnd=0.0,
                            radiusStart=1.4, radiusEnd=1.4)]
    outline_local(r3, 3.25, 0.0, "roadMark", "stopLine",
                  [(-0.25, 0.0), (0.25, 0.0), (0.25, W_DRIVING), (-0.25, W_DRIVING)], 0.0)
    signal(r3, 3.5, r3.curb_side_t(3.5, 1), type_="1000001", name="trafficLight", orientation="-",
           z_offset=2.4, width=0.35, height=0.95, dynamic=True, lanes=(1, 1))
    signal(r3, 9.0, r3.curb_side_t(9.0, 1), type_="205", name="Vorfahrt gewähren", orientation="-",
           z_offset=2.0, width=0.9, height=0.8, lanes=(1, 1))
    signal(r3, 20.0, r3.curb_side_t(20.0, -1), type_="274", subtype="53", name="Höchstgeschwindigkeit 30",
           orientation="+", z_offset=2.0, width=0.6, height=0.6, value=30, unit="km/h", lanes=(-1, -1))
    for s in (30.0, 55.0, 80.0, 105.0):
        lamp(r3, s, -1)
    building(r3, 22.0, 42.0, -1, 2.0, 12.0, 15.0)
    building(r3, 48.0, 64.0, -1, 2.0, 11.0, 12.0)
    building(r3, 28.0, 46.0, 1, 2.0, 11.0, 14.5)
    building(r3, 56.0, 72.0, 1, 2.0, 11.0, 10.0)
    building(r3, 84.0, 104.0, 1, 2.0, 12.0, 16.0)
    cylinder(r3, 90.0, r3.outer_t(90.0, -1) - 3.0, "tree", "tree", 2.4, 8.0)
    for s in (68.0, 72.0):
        cylinder(r3, s, r3.outer_t(s, -1) - 1.3, "vegetation", "bush", 0.8, 1.2)

    # ---- Road 4: parking spaces, cornerRoad building, stop sign, hedge, column
    t_park = float(np.mean(r4.lane_span(30.0, -2)))
    for i in range(10):
        s_mid = 4.5 + 5.5 * i + 2.75
        space = outline_local(r4, s_mid, t_park, "parkingSpace", "parkingSpace",
                              [(-2.75, -1.15), (2.75, -1.15), (2.75, 1.15), (-2.75, 1.15)], 0.0,
                              fill="asphalt")
        space["parkingSpace"] = dict(access="all", restrictions="Parkschein 8-18 h")
    outline_local(r4, 97.0, 0.0, "roadMark", "stopLine",
                  [(-0.25, -W_DRIVING), (0.25, -W_DRIVING), (0.25, 0.0), (-0.25, 0.0)], 0.0)
    signal(r4, 97.0, r4.curb_side_t(97.0, -1), type_="1000001", name="trafficLight", orientation="+",
           z_offset=2.4, width=0.35, height=0.95, dynamic=True, lanes=(-1, -1))
    signal(r4, 90.0, r4.curb_side_t(90.0, -1), type_="206", name="Halt. Vorfahrt gewähren",
           orientation="+", z_offset=2.0, width=0.8, height=0.8, lanes=(-1, -1))
    # a house given by cornerRoad (s, t) corners: 2 m behind the sidewalk, 24 m x 12 m
    t_front = r4.outer_t(20.0, 1) + 2.0
    corners = [(20.0, t_front), (44.0, t_front), (44.0, t_front + 12.0), (20.0, t_front + 12.0)]
    r4.objects.append({"attrs": dict(id=next_id("object"), name="building", type="building", s=20.0, t=t_front,
                                     zOffset=0.0, orientation="none", height=14.0, hdg=0.0, pitch=0.0,
                                     roll=0.0, dynamic="no"),
                       "outline": ("road", [(s, t, 0.0, 14.0) for s, t in corners], None)})
    building(r4, 48.0, 70.0, 1, 2.0, 11.0, 11.5)
    building(r4, 6.0, 30.0, -1, 2.0, 12.0, 13.0)
    building(r4, 34.0, 58.0, -1, 2.0, 12.0, 17.5)
    hedge_t = r4.outer_t(2.0, 1) + 0.8
    outline_local(r4, 2.0, hedge_t, "vegetation", "hedge",
                  [(0.0, -0.4), (15.0, -0.4), (15.0, 0.4), (0.0, 0.4)], 1.4, fill="grass")
    cylinder(r4, 75.0, r4.outer_t(75.0, -1) - 1.2, "obstacle", "advertisingColumn", 0.6, 3.6)
    for s in (15.0, 45.0, 75.0):
        lamp(r4, s, 1)
    for s in (5.0, 62.0):
        lamp(r4, s, -1)
    cylinder(r4, 75.0, r4.outer_t(75.0, 1) + 3.5, "tree", "tree", 2.8, 12.0)

    # ---- Corner sidewalks of the junction: one lamp each
    for cid in ("103", "104", "105", "106"):
        road = every[cid]
        lamp(road, road.length / 2, -1)


# =============================================================================
# Checks before writing
# =============================================================================

def lane_polygons(road: Road, step: float = 0.25) -> list[tuple[int, str, object]]:
    """(lane id, type, shapely polygon) of every lane of every section."""
    from shapely.geometry import Polygon

    out = []
    for section in road.sections:
        s0, s1 = section.s, road.section_end(section)
        s = np.linspace(s0, s1, max(2, int(math.ceil((s1 - s0) / step)) + 1))
        for lane in section.lanes:
            inner_id = lane.id - (1 if lane.id > 0 else -1)
            inner = road.point(s, road.border(s, inner_id, section))
            outer = road.point(s, road.border(s, lane.id, section))
            poly = Polygon(np.concatenate([inner, outer[::-1]])).buffer(0)
            if poly.area > 1e-6:
                out.append((lane.id, lane.type, poly))
    return out


def object_footprint(road: Road, obj: dict):
    """The object's ground footprint (shapely), as a reader would build it."""
    from shapely.geometry import Point, Polygon, box as shapely_box
    from shapely import affinity, unary_union

    a = obj["attrs"]
    parts = []
    if "outline" in obj:
        kind, corners, _ = obj["outline"]
        if kind == "road":
            pts = road.point(np.array([c[0] for c in corners]), np.array([c[1] for c in corners]))
        else:
            x, y, h = (float(v[0]) for v in road.pose(a["s"]))
            origin = road.point(a["s"], a["t"])[0]
            hh = h + a["hdg"]
            uv = np.array([(c[0], c[1]) for c in corners])
            pts = origin + uv @ np.array([[math.cos(hh), math.sin(hh)], [-math.sin(hh), math.cos(hh)]])
        parts.append(Polygon(pts).buffer(0))
    for rep in obj.get("repeat", []):
        if rep["distance"] > 0:
            n = int(math.floor(rep["length"] / rep["distance"] + 1e-9)) + 1
            s = rep["s"] + rep["distance"] * np.arange(n)
            t = np.interp(s, [rep["s"], rep["s"] + rep["length"]], [rep["tStart"], rep["tEnd"]])
            parts += [Point(p).buffer(a.get("radius", 0.05)) for p in road.point(s, t)]
        else:
            s = np.linspace(rep["s"], rep["s"] + rep["length"], 200)
            t = np.interp(s, [rep["s"], rep["s"] + rep["length"]], [rep["tStart"], rep["tEnd"]])
            half = 0.5 * rep["widthStart"]
            ring = np.concatenate([road.point(s, t + half), road.point(s, t - half)[::-1]])
            parts.append(Polygon(ring).buffer(0))
    if not parts:
        p = road.point(a["s"], a["t"])[0]
        if "radius" in a:
            parts.append(Point(p).buffer(a["radius"]))
        else:
            h = float(road.pose(a["s"])[2][0]) + a["hdg"]
            rect = shapely_box(-a["length"] / 2, -a["width"] / 2, a["length"] / 2, a["width"] / 2)
            parts.append(affinity.translate(affinity.rotate(rect, h, use_radians=True, origin=(0, 0)), *p))
    return unary_union(parts)


#: Objects that lie on the carriageway by design (flat markings).
ON_ROAD = {"crosswalk", "roadMark"}


def check_scene(roads: Sequence[Road], connections: Sequence[dict]) -> list[str]:
    """Problems that would make the scene wrong; empty when all is well."""
    problems = []
    by_id = {r.id: r for r in roads}
    # 1. continuity of reference lines (position and heading) at every road link
    for road in roads:
        for end, link in (("start", road.predecessor), ("end", road.successor)):
            if link is None or link.element_type != "road":
                continue
            a, b = road.contact_pose(end), by_id[link.element_id].contact_pose(link.contact)
            gap = math.hypot(a[0] - b[0], a[1] - b[1])
            turn = abs(math.sin(a[2] - b[2]))
            if gap > 1e-6 or turn > 1e-9:
                problems.append(f"road {road.id} {end} -> {link.element_id}: gap {gap:.3g} m, heading {turn:.3g}")
            for lane in road.section_at(0.0 if end == "start" else road.length).lanes:
                other = lane.predecessor if end == "start" else lane.successor
                other_road = by_id[link.element_id]
                sec = other_road.sections[0] if link.contact == "start" else other_road.sections[-1]
                if other is None or other not in {ln.id for ln in sec.lanes}:
                    problems.append(f"road {road.id} lane {lane.id}: bad link {other} to road {other_road.id}")
                    continue
                # the linked lanes must also meet laterally
                s_here = 0.0 if end == "start" else road.length
                s_there = 0.0 if link.contact == "start" else other_road.length
                ours = road.point(s_here, road.border(s_here, lane.id))[0]
                theirs = other_road.point(s_there, other_road.border(s_there, other, sec))[0]
                if np.hypot(*(ours - theirs)) > 1e-6:
                    problems.append(f"road {road.id} lane {lane.id}: border off by "
                                    f"{np.hypot(*(ours - theirs)):.3g} m from road {other_road.id}")
    # 2. junction lane links name lanes that exist at the ends that meet
    for con in connections:
        conn_road = by_id[con["connectingRoad"]]
        link = conn_road.predecessor if con["contactPoint"] == "start" else conn_road.successor
        incoming = by_id[con["incomingRoad"]]
        incoming_ids = {ln.id for ln in incoming.section_at(0.0 if link.contact == "start" else incoming.length).lanes}
        for frm, to in con["links"]:
            if frm not in incoming_ids or to not in {ln.id for ln in conn_road.sections[0].lanes}:
                problems.append(f"connection {con['id']}: lane link {frm} -> {to} names a missing lane")
    # 3. objects: none stands on a driving/biking/parking lane, no building touches any lane
    from shapely import STRtree

    lanes = [(r.id, lid, typ, poly) for r in roads for lid, typ, poly in lane_polygons(r)]
    tree = STRtree([p for *_, p in lanes])
    traffic = {"driving", "biking", "parking"}
    for road in roads:
        for obj in road.objects:
            a = obj["attrs"]
            if a["type"] in ON_ROAD:
                continue
            foot = object_footprint(road, obj)
            for i in tree.query(foot):
                rid, lid, typ, poly = lanes[i]
                area = foot.intersection(poly).area
                if area > 1e-4 and (typ in traffic or a["type"] == "building") and not (
                        a["type"] == "parkingSpace" and typ == "parking"):
                    problems.append(f"object {a['id']} ({a['type']}) overlaps road {rid} lane {lid} "
                                    f"({typ}) by {area:.3f} m²")
    # 4. solid objects do not overlap each other (a sign's post stands where its sign is)
    solids = [(a["id"], object_footprint(road, o)) for road in roads for o in road.objects
              if (a := o["attrs"])["type"] not in ON_ROAD | {"parkingSpace"}]
    solid_tree = STRtree([f for _, f in solids])
    for i, (ida, fa) in enumerate(solids):
        for j in solid_tree.query(fa):
            if j > i and fa.intersection(solids[j][1]).area > 1e-4:
                problems.append(f"objects {ida} and {solids[j][0]} overlap")
    return problems


# =============================================================================
# Writing OpenDRIVE
# =============================================================================

def _sub(parent, tag: str, **attrs) -> etree._Element:
    el = etree.SubElement(parent, tag)
    for key, value in attrs.items():
        if value is None:
            continue
        key = key.rstrip("_")
        el.set(key, number(value) if isinstance(value, float) else str(value))
    return el


def _cubic(parent, tag: str, rec: Cubic, s_name: str = "s") -> None:
    _sub(parent, tag, **{s_name: rec.s, "a": rec.a, "b": rec.b, "c": rec.c, "d": rec.d})


def _marks(parent, marks: Sequence[Mark]) -> None:
    for m in marks:
        el = _sub(parent, "roadMark", sOffset=m.s_offset, type_=m.type, weight=m.weight, color=m.color,
                  material="standard", width=m.width, laneChange=m.lane_change)
        if m.lines:
            typ = _sub(el, "type", name=m.type_name or m.type, width=m.width)
            for ln in m.lines:
                _sub(typ, "line", length=ln.length, space=ln.space, tOffset=ln.t_offset,
                     sOffset=ln.s_offset, rule=ln.rule or "none", width=ln.width)
        if m.explicit:
            exp = _sub(el, "explicit")
            for s_off, length in m.explicit:
                _sub(exp, "line", length=length, tOffset=0.0, sOffset=s_off, rule="none", width=m.width)


def _lane(parent, lane: Lane) -> None:
    el = _sub(parent, "lane", id=lane.id, type_=lane.type, level="false")
    if lane.predecessor is not None or lane.successor is not None:
        link = _sub(el, "link")
        if lane.predecessor is not None:
            _sub(link, "predecessor", id=lane.predecessor)
        if lane.successor is not None:
            _sub(link, "successor", id=lane.successor)
    for w in lane.widths:
        _cubic(el, "width", w, "sOffset")
    _marks(el, lane.marks)
    if lane.height is not None:
        _sub(el, "height", sOffset=0.0, inner=lane.height, outer=lane.height)


def _world(x: float, y: float) -> tuple[float, float]:
    return ORIGIN_E + x, ORIGIN_N + y


def _road(parent, road: Road) -> None:
    el = _sub(parent, "road", name=road.name, length=road.length, id=road.id, junction=road.junction,
              rule="RHT")
    if road.predecessor or road.successor:
        link = _sub(el, "link")
        for tag, ln in (("predecessor", road.predecessor), ("successor", road.successor)):
            if ln is not None:
                _sub(link, tag, elementType=ln.element_type, elementId=ln.element_id, contactPoint=ln.contact)
    typ = _sub(el, "type", s=0.0, type_="town", country="DE")
    if road.speed_kmh is not None:
        _sub(typ, "speed", max=road.speed_kmh, unit="km/h")
    plan = _sub(el, "planView")
    for (s, x, y, h), prim in zip(road.geometry_starts(), road.geometry):
        wx, wy = _world(x, y)
        g = _sub(plan, "geometry", s=s, x=wx, y=wy, hdg=math.remainder(h, 2 * math.pi), length=prim.length)
        if isinstance(prim, Line):
            _sub(g, "line")
        elif isinstance(prim, Arc):
            _sub(g, "arc", curvature=prim.curvature)
        elif isinstance(prim, Spiral):
            _sub(g, "spiral", curvStart=prim.curv_start, curvEnd=prim.curv_end)
        else:
            (au, bu, cu, du), (av, bv, cv, dv) = prim.u, prim.v
            _sub(g, "paramPoly3", aU=au, bU=bu, cU=cu, dU=du, aV=av, bV=bv, cV=cv, dV=dv, pRange=prim.p_range)
    elev = _sub(el, "elevationProfile")
    for rec in road.elevation:
        _cubic(elev, "elevation", rec)
    if road.superelevation:
        lat = _sub(el, "lateralProfile")
        for rec in road.superelevation:
            _cubic(lat, "superelevation", rec)
    lanes = _sub(el, "lanes")
    for rec in road.lane_offset:
        _cubic(lanes, "laneOffset", rec)
    for section in road.sections:
        sec = _sub(lanes, "laneSection", s=section.s, singleSide="false")
        if section.side(1):
            left = _sub(sec, "left")
            for lane in reversed(section.side(1)):
                _lane(left, lane)
        center = _sub(_sub(sec, "center"), "lane", id=0, type_="none", level="false")
        _marks(center, section.center_marks)
        if section.side(-1):
            right = _sub(sec, "right")
            for lane in section.side(-1):
                _lane(right, lane)
    objects = _sub(el, "objects") if road.objects else None
    for obj in road.objects:
        o = _sub(objects, "object", **obj["attrs"])
        for rep in obj.get("repeat", []):
            _sub(o, "repeat", **rep)
        if "outline" in obj:
            kind, corners, fill = obj["outline"]
            outlines = _sub(o, "outlines")
            ol = _sub(outlines, "outline", id=0, fillType=fill, outer="true", closed="true",
                      laneType="driving" if obj["attrs"]["type"] == "crosswalk" else None)
            for i, c in enumerate(corners):
                if kind == "local":
                    _sub(ol, "cornerLocal", u=c[0], v=c[1], z=c[2], height=c[3], id=i)
                else:
                    _sub(ol, "cornerRoad", s=c[0], t=c[1], dz=c[2], height=c[3], id=i)
        if "parkingSpace" in obj:
            _sub(o, "parkingSpace", **obj["parkingSpace"])
    signals = _sub(el, "signals") if road.signals else None
    for sig in road.signals:
        s_el = _sub(signals, "signal", **sig["attrs"])
        if sig["validity"]:
            _sub(s_el, "validity", fromLane=sig["validity"][0], toLane=sig["validity"][1])


def to_xml(roads: Sequence[Road], connections: Sequence[dict], controllers: Sequence[dict]) -> bytes:
    root = etree.Element("OpenDRIVE")
    pts = np.concatenate([r.point(np.linspace(0, r.length, 50), 0.0) for r in roads])
    (west, south), (east, north) = pts.min(axis=0) - 30.0, pts.max(axis=0) + 30.0
    west, south = _world(west, south)
    east, north = _world(east, north)
    header = _sub(root, "header", revMajor=1, revMinor=6, name="hdgis sample town", version="1.0",
                  date="2026-12-14T00:00:00", north=round(north, 1), south=round(south, 1),
                  east=round(east, 1), west=round(west, 1), vendor="hdgis")
    geo = etree.SubElement(header, "geoReference")
    geo.text = etree.CDATA(GEO_REFERENCE)
    for road in roads:
        _road(root, road)
    for ctl in controllers:
        c = _sub(root, "controller", id=ctl["id"], name=ctl["name"], sequence=ctl["sequence"])
        for sid in ctl["signals"]:
            _sub(c, "control", signalId=sid, type_="0")
    junction = _sub(root, "junction", id="100", name="Hauptstraße / Lindenallee", type_="default")
    for con in connections:
        c = _sub(junction, "connection", id=con["id"], incomingRoad=con["incomingRoad"],
                 connectingRoad=con["connectingRoad"], contactPoint=con["contactPoint"])
        for frm, to in con["links"]:
            _sub(c, "laneLink", **{"from": frm, "to": to})
    for ctl in controllers:
        _sub(junction, "controller", id=ctl["id"], type_="0", sequence=0)
    etree.indent(root, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + etree.tostring(root, encoding="UTF-8")


# =============================================================================
# Plan-view plot (for looking at the scene; not part of the output)
# =============================================================================

LANE_COLOURS = {"driving": "#505050", "parking": "#7b68ee", "sidewalk": "#c8b496", "curb": "#dcdcdc",
                "border": "#aaaaaa", "biking": "#b45050"}
OBJECT_COLOURS = {"building": "#d62728", "tree": "#1b7a2e", "vegetation": "#8bc34a", "pole": "#e377c2",
                  "streetLamp": "#ffd700", "barrier": "#a0522d", "parkingSpace": "#9370db",
                  "crosswalk": "#f0f0b4", "roadMark": "#ffffff", "obstacle": "#ff7f0e"}


def plot(roads: Sequence[Road], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(14, 14))
    ax.set_facecolor("#e8f0e0")
    for road in roads:
        for _, typ, poly in lane_polygons(road, 0.5):
            for p in getattr(poly, "geoms", [poly]):
                ax.fill(*p.exterior.xy, color=LANE_COLOURS.get(typ, "#888888"), lw=0.2, ec="k")
        pts = road.point(np.linspace(0, road.length, 200), 0.0)
        ax.plot(pts[:, 0], pts[:, 1], "-", color="yellow" if road.junction == "-1" else "orange", lw=0.6)
        if road.junction == "-1":
            mid = road.point(road.length / 2, 0.0)[0]
            ax.annotate(f"road {road.id}", mid, color="blue", fontsize=9)
        for obj in road.objects:
            typ = obj["attrs"]["type"]
            if obj["attrs"].get("name") == "streetLamp":
                typ = "streetLamp"
            foot = object_footprint(road, obj)
            for p in getattr(foot, "geoms", [foot]):
                ax.fill(*p.exterior.xy, color=OBJECT_COLOURS.get(typ, "#000000"), alpha=0.85, lw=0.3, ec="k")
        for sig in road.signals:
            a = sig["attrs"]
            p = road.point(a["s"], a["t"])[0]
            ax.plot(*p, "^" if a["dynamic"] == "yes" else "s", color="#00ced1" if a["dynamic"] == "yes"
                    else "#1e90ff", ms=7, mec="k")
    ax.set_aspect("equal")
    ax.set_title(f"hdgis sample town (local metres around E {ORIGIN_E:.0f}, N {ORIGIN_N:.0f})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def inventory(xml: bytes) -> dict[str, int]:
    """Counts of the scene's elements, read back from the written XML."""
    root = etree.fromstring(xml)
    roads = root.findall("road")
    counts = {"roads": len(roads), "junction roads": sum(r.get("junction") != "-1" for r in roads),
              "junctions": len(root.findall("junction")),
              "connections": len(root.findall("junction/connection")),
              "lane sections": len(root.findall("road/lanes/laneSection")),
              "lanes (incl. centre)": len(root.findall("road/lanes/laneSection/*/lane")),
              "road marks": len(root.findall(".//roadMark")),
              "objects": len(root.findall(".//object")),
              "signals": len(root.findall(".//signal"))}
    for geo in ("line", "arc", "spiral", "paramPoly3"):
        counts[f"geometry {geo}"] = len(root.findall(f"road/planView/geometry/{geo}"))
    for lane in root.findall("road/lanes/laneSection/*/lane"):
        key = f"lane {lane.get('type')}"
        counts[key] = counts.get(key, 0) + 1
    for obj in root.findall(".//object"):
        key = f"object {obj.get('type')}" + (f"/{obj.get('name')}" if obj.get("type") == "pole" else "")
        counts[key] = counts.get(key, 0) + 1
    for sig in root.findall(".//signal"):
        key = f"signal {sig.get('type')}"
        counts[key] = counts.get(key, 0) + 1
    counts["total length m"] = round(sum(float(r.get("length")) for r in roads), 2)
    counts["street length m"] = round(sum(float(r.get("length")) for r in roads if r.get("junction") == "-1"), 2)
    return counts


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-o", "--output", type=Path, default=DEFAULT_OUTPUT, help="where to write (%(default)s)")
    parser.add_argument("--plot", type=Path, help="also draw a plan-view PNG here")
    parser.add_argument("--inventory", action="store_true", help="print element counts")
    args = parser.parse_args(argv)

    roads, connections, controllers = build_scene()
    problems = check_scene(roads, connections)
    if problems:
        print("make_town: the scene is inconsistent:\n  " + "\n  ".join(problems), file=sys.stderr)
        return 1
    xml = to_xml(roads, connections, controllers)
    sys.path.insert(0, str(REPO))
    from hdgis._atomic import atomic_output

    with atomic_output(args.output, overwrite=True) as tmp:
        tmp.write_bytes(xml)
    print(f"wrote {args.output} ({len(xml) / 1024:.1f} kB)")
    if args.inventory:
        for key, value in inventory(xml).items():
            print(f"  {key}: {value}")
    if args.plot:
        plot(roads, args.plot)
        print(f"plotted {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
