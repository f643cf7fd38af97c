"""Lane width checks: overlaps (negative width) and zero width where a lane link needs width."""

from __future__ import annotations

import numpy as np

from hdgis.qa.findings import CHECKS, Finding, Tolerances
from hdgis.qa.geometry import RoadEvaluator
from hdgis.xodr.road import RoadGeometry

__all__ = ["width_findings"]

#: Samples per lane section: widths are cubic in s, so 65 samples bound the minimum
#: within a few mm for sections up to hundreds of metres (the ends are exact).
_SAMPLES = 65


def width_findings(ev: RoadEvaluator, tol: Tolerances) -> list[Finding]:
    out = []
    for rid, road in ev.roads.items():
        for i, sec in enumerate(road.sections):
            end = road.sections[i + 1].s0 if i + 1 < len(road.sections) else road.length
            if not end > sec.s0:
                continue
            s = np.linspace(sec.s0, end, _SAMPLES)
            for lane in sec.lanes.values():
                if lane.id == 0:
                    continue
                inner = RoadGeometry.inner_lane(sec, lane)
                width = (lane.outer_border(s) - inner.outer_border(s)) * np.sign(lane.id)
                worst = int(np.argmin(width))
                where = dict(road=rid, lane=str(lane.id))
                if width[worst] < -tol.position:
                    out.append(_at(ev, "lane.overlap", f"road {rid} lane {lane.id}: width {width[worst]:.4f} m at "
                                   f"s={s[worst]:.3f}: its outer border crosses the inner one", s[worst],
                                   (inner.outer_border(s[worst:worst + 1])[0] + lane.outer_border(s[worst:worst + 1])[0]) / 2,
                                   value=float(-width[worst]), tolerance=tol.position, **where))
                for k, attr, name in ((0, "predecessor", "start"), (-1, "successor", "end")):
                    if abs(width[k]) <= tol.position and getattr(lane, attr) != 0:
                        out.append(_at(ev, "lane.width.zero", f"road {rid} lane {lane.id}: zero width at the "
                                       f"laneSection {name} (s={s[k]:.3f}) but a {attr} (lane "
                                       f"{getattr(lane, attr)})", s[k], float(lane.outer_border(np.array([s[k]]))[0]),
                                       value=float(abs(width[k])), tolerance=tol.position, **where))
    return out


def _at(ev: RoadEvaluator, check: str, message: str, s: float, t: float, **kw) -> Finding:
    x, y = ev.xy(kw["road"], np.array([s]), np.array([t]))[0]
    return Finding(check, CHECKS[check][0], message, s=float(s), x=float(x), y=float(y), **kw)
