"""Lanes, lane sections and roads, and the objects and signals placed along them
(as attribute dicts, written as they are)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from towngen.dimensions import DASH_WIDTH, H_CURB, W_CURB, W_DRIVING, W_SIDEWALK, Z_JUNCTION
from towngen.geometry import Cubic, Primitive, evaluate, pose_after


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



_ids = {"object": 1000, "signal": 2000}


def reset_ids() -> None:
    """Number objects and signals from the start again: the same scene gets the same ids."""
    _ids.update(object=1000, signal=2000)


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


def cylinder_row(road: Road, s: float, t: float, type_: str, name: str, radius: float, height: float,
                 length: float, distance: float) -> dict:
    """A cylinder repeated every ``distance`` m over ``length`` m at a constant t, size and height."""
    obj = cylinder(road, s, t, type_, name, radius, height)
    obj["repeat"] = [dict(s=s, length=length, distance=distance, tStart=t, tEnd=t,
                          heightStart=height, heightEnd=height, zOffsetStart=0.0, zOffsetEnd=0.0,
                          radiusStart=radius, radiusEnd=radius)]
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
