"""The OpenDRIVE elements hdgis keeps: roads, lane sections, lanes, marks, objects, signals.

Plain data, as :func:`hdgis.xodr.model.parse_xodr` fills it in (libOpenDRIVE's order:
roads, objects and signals by id string, lane sections by s, lanes by id), each with
its source line for messages.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hdgis.xodr._poly import CubicSpline
from hdgis.xodr.planview import Geometry


@dataclass
class RoadMarkLine:
    s_offset: float
    t_offset: float
    length: float
    width: float | None
    space: float | None
    rule: str | None = None


@dataclass
class RoadMarkGroup:
    s_offset: float
    type: str
    color: str
    width: float | None
    weight: str | None
    lines: list[RoadMarkLine] | None  # None: no <type>; [] a <type> without <line>
    type_name: str = ''
    s_raw: float = 0.0  # s0 + sOffset as written (the dash phase outside compat mode)
    explicit: list[RoadMarkLine] | None = None
    sourceline: int | None = None


@dataclass
class Lane:
    id: int
    type: str
    level: bool
    predecessor: int
    successor: int
    width: CubicSpline
    heights: list[tuple[float, float, float]]  # absolute s, inner, outer
    marks: list[RoadMarkGroup]
    outer_border: CubicSpline = field(default_factory=CubicSpline.empty)
    sourceline: int | None = None


@dataclass
class LaneSection:
    s0: float
    lanes: dict[int, Lane]  # ascending lane id
    sourceline: int | None = None


@dataclass
class ObjectRepeat:
    s0: float
    length: float
    distance: float
    t_start: float
    t_end: float
    width_start: float | None
    width_end: float | None
    height_start: float
    height_end: float
    z_start: float
    z_end: float


@dataclass
class ObjectCorner:
    kind: str  # "local" (u, v, z) or "road" (s, t, dz)
    a: float
    b: float
    z: float
    height: float


@dataclass
class RoadObject:
    id: str
    road_id: str
    s0: float
    t0: float
    z0: float
    length: float | None
    width: float | None
    radius: float | None
    height: float | None
    hdg: float
    pitch: float
    roll: float
    type: str
    name: str
    orientation: str
    repeats: list[ObjectRepeat]
    outlines: list[list[ObjectCorner]]
    sourceline: int | None = None


@dataclass
class RoadSignal:
    id: str
    road_id: str
    s0: float
    t0: float
    z_offset: float
    dynamic: bool
    type: str
    subtype: str
    orientation: str
    height: float
    width: float
    h_offset: float
    pitch: float
    roll: float
    name: str
    sourceline: int | None = None


@dataclass
class ShapeRecord:
    s: float
    t: float
    a: float
    b: float
    c: float
    d: float


@dataclass
class Road:
    id: str
    length: float
    junction: str
    name: str
    geometries: list[Geometry]
    elevation: CubicSpline
    superelevation: CubicSpline
    lane_offset: CubicSpline
    shapes: list[ShapeRecord]
    sections: list[LaneSection]
    objects: list[RoadObject]
    signals: list[RoadSignal]
    sourceline: int | None = None

    def __post_init__(self) -> None:
        self.geom_s0 = np.array([g.s for g in self.geometries], dtype=float)


@dataclass
class OpenDriveMap:
    """A parsed OpenDRIVE file."""

    path: str
    roads: list[Road]
    proj: str | None
    offset: tuple[float, float, float, float] | None
    rev: tuple[int, int] = (1, 4)
