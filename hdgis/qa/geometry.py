"""Where roads and lane borders are at a road's ends: positions, headings, lateral offsets.

Evaluated on the xodr engine's :class:`~hdgis.xodr.road.RoadGeometry` (the planView
pieces and the lanes' cumulated border splines), in the horizontal plane: the checks are
about horizontal gaps and kinks, as ASAM's checker's are.
"""

from __future__ import annotations

import math

import numpy as np

from hdgis.xodr.model import LaneSection, Road
from hdgis.xodr.road import RoadGeometry

__all__ = ["RoadEvaluator", "angle_between"]

#: Step (m) of the one-sided difference that gives a lane border's heading; with the
#: second-order formula the error is about kappa * H**2, far below 0.001 rad.
_H = 1e-3


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unsigned angle (rad) between headings ``a`` and ``b``, in [0, pi].

    >>> float(angle_between(np.array(0.1), np.array(2 * np.pi - 0.1)).round(6))
    0.2
    """
    return np.abs((np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi)


class RoadEvaluator:
    """Positions and headings on the roads of one map (geometry objects made once per road)."""

    def __init__(self, roads: dict[str, Road]) -> None:
        self.roads = roads
        self._geo: dict[str, RoadGeometry] = {}

    def geo(self, road_id: str) -> RoadGeometry:
        geo = self._geo.get(road_id)
        if geo is None:
            geo = self._geo[road_id] = RoadGeometry(self.roads[road_id], 0.1, False)
        return geo

    def end_s(self, road_id: str, end: str) -> float:
        return 0.0 if end == "start" else self.roads[road_id].length

    def section(self, road_id: str, end: str) -> LaneSection | None:
        sections = self.roads[road_id].sections
        if not sections:
            return None
        return sections[0] if end == "start" else sections[-1]

    def xy(self, road_id: str, s: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Horizontal position of (s, t): reference point plus t along the left normal."""
        geo = self.geo(road_id)
        s = np.atleast_1d(np.asarray(s, dtype=float))
        tan = geo.ref_tangent(s)
        tan = tan / np.linalg.norm(tan, axis=1, keepdims=True)
        return geo.ref_xy(s) + np.asarray(t, dtype=float)[..., None] * np.column_stack([-tan[:, 1], tan[:, 0]])

    def ref_heading(self, road_id: str, s: float) -> float:
        tan = self.geo(road_id).ref_tangent(np.array([s]))[0]
        return math.atan2(tan[1], tan[0])

    def border_t(self, section: LaneSection, lane_id: int, s: float) -> tuple[float, float]:
        """Lateral offsets (inner, outer) of a lane's borders at ``s``, evaluated in ``section``."""
        lane = section.lanes[lane_id]
        inner = RoadGeometry.inner_lane(section, lane)
        at = np.array([s])
        return float(inner.outer_border(at)[0]), float(lane.outer_border(at)[0])

    def border_heading(self, road_id: str, section: LaneSection, lane_id: int, s: float,
                       which: int, backwards: bool) -> float:
        """Heading of a lane border (``which`` 0 inner, 1 outer) at ``s``, from samples on
        the side of ``s`` inside the road, pointing along increasing s."""
        road = self.roads[road_id]
        h = min(_H, road.length / 4) or _H
        sign = -1.0 if backwards else 1.0
        ss = np.array([s, s + sign * h, s + 2 * sign * h])
        lane = section.lanes[lane_id]
        spline = (RoadGeometry.inner_lane(section, lane) if which == 0 else lane).outer_border
        p = self.xy(road_id, ss, spline(ss))
        d = sign * (-3 * p[0] + 4 * p[1] - p[2]) / (2 * h)
        return math.atan2(d[1], d[0])
