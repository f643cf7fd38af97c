"""Continuity checks: planView pieces, reference lines and lane borders where roads meet.

A contact whose reference lines do not meet is reported once (``road.link.gap`` or
``road.link.kink``) and its lanes are not checked: every border would repeat the
reference line's defect.
"""

from __future__ import annotations

import math

import numpy as np

from hdgis.qa.findings import CHECKS, Finding, Tolerances
from hdgis.qa.geometry import RoadEvaluator, angle_between
from hdgis.qa.topology import Contact

__all__ = ["planview_findings", "contact_findings"]


def _finding(check: str, message: str, xy, **kw) -> Finding:
    return Finding(check, CHECKS[check][0], message, x=float(xy[0]), y=float(xy[1]), **kw)


def planview_findings(ev: RoadEvaluator, tol: Tolerances) -> list[Finding]:
    """Consecutive ``<geometry>`` pieces that do not meet, and lengths that do not add up."""
    out = []
    for rid, road in ev.roads.items():
        geoms = road.geometries
        for g0, g1 in zip(geoms[:-1], geoms[1:]):
            end = g0.s + g0.length
            p = g0.xy(np.array([end]))[0]
            tan = g0.tangent(np.array([end]))[0]
            gap = math.hypot(p[0] - g1.x, p[1] - g1.y)
            kink = float(angle_between(math.atan2(tan[1], tan[0]), g1.hdg))
            where = dict(road=rid, s=g1.s)
            if gap > tol.position:
                out.append(_finding("road.planview.gap", f"<geometry> at s={g1.s:g} (line {g1.sourceline}) "
                                    f"starts {gap:.4f} m from where the previous one ends", p,
                                    value=gap, tolerance=tol.position, **where))
            if kink > tol.heading:
                out.append(_finding("road.planview.kink", f"<geometry> at s={g1.s:g} (line {g1.sourceline}) "
                                    f"turns {kink:.5f} rad from the previous one's end heading", p,
                                    value=kink, tolerance=tol.heading, **where))
        if geoms:
            total = geoms[-1].s + geoms[-1].length
            if abs(total - road.length) > tol.position:
                p = ev.xy(rid, np.array([min(total, road.length)]), np.zeros(1))[0]
                out.append(_finding("road.length", f"length {road.length:g} but the planView ends at "
                                    f"s={total:g}", p, road=rid, s=road.length,
                                    value=abs(total - road.length), tolerance=tol.position))
    return out


def _centre(ev: RoadEvaluator, road: str, end: str) -> tuple[np.ndarray, float]:
    """The centre line (reference line + laneOffset, lane 0's border) at ``end``: point and
    heading along increasing s."""
    s = ev.end_s(road, end)
    sec = ev.section(road, end)
    if sec is None:
        return ev.xy(road, np.array([s]), np.zeros(1))[0], ev.ref_heading(road, s)
    t = sec.lanes[0].outer_border(np.array([s]))
    return ev.xy(road, np.array([s]), t)[0], ev.border_heading(road, sec, 0, s, 1, end == "end")


def contact_findings(ev: RoadEvaluator, contacts: list[Contact], tol: Tolerances) -> list[Finding]:
    """Centre-line and lane-border gaps and kinks at every contact.

    The road-level check compares the centre lines (lane 0's borders), not the bare
    reference lines: a junction's connecting road may run its reference line down the
    middle of a lane and shift its lanes back with a laneOffset. It applies where the
    innermost lanes are linked (or no lane is): a road joining only outer lanes (a turn
    lane) has no centre line to continue, and only its lanes are checked.
    """
    out = []
    for c in contacts:
        if c.source == "laneSection":
            out += _lane_findings(ev, c, c.s_a, c.s_a, tol, sections=_boundary_sections(ev, c))
            continue
        sa, sb = ev.end_s(c.a, c.a_end), ev.end_s(c.b, c.b_end)
        if c.lanes and not any(abs(la) == 1 and abs(lb) == 1 for la, lb in c.lanes):
            out += _lane_findings(ev, c, sa, sb, tol)
            continue
        pa, ha = _centre(ev, c.a, c.a_end)
        pb, hb = _centre(ev, c.b, c.b_end)
        gap = float(np.hypot(*(pa - pb)))
        # headings along increasing s: a road left at its start or entered at its end runs
        # against the direction of travel through the contact
        kink = float(angle_between(ha + (math.pi if c.a_end == "start" else 0.0),
                                   hb + (math.pi if c.b_end == "end" else 0.0)))
        what = f"road {c.a} {c.a_end} / road {c.b} {c.b_end} ({c.source})"
        bad = False
        if gap > tol.position:
            out.append(_finding("road.link.gap", f"{what}: centre lines {gap:.4f} m apart", pa,
                                road=c.a, s=sa, value=gap, tolerance=tol.position))
            bad = True
        if kink > tol.heading:
            out.append(_finding("road.link.kink", f"{what}: centre lines meet at {kink:.5f} rad", pa,
                                road=c.a, s=sa, value=kink, tolerance=tol.heading))
            bad = True
        if not bad:
            out += _lane_findings(ev, c, sa, sb, tol)
    return out


def _boundary_sections(ev: RoadEvaluator, c: Contact):
    sections = ev.roads[c.a].sections
    i = next(k for k, sec in enumerate(sections) if sec.s0 == c.s_a)
    return sections[i - 1], sections[i]


def _lane_findings(ev: RoadEvaluator, c: Contact, sa: float, sb: float, tol: Tolerances,
                   sections=None) -> list[Finding]:
    sec_a, sec_b = sections or (ev.section(c.a, c.a_end), ev.section(c.b, c.b_end))
    if sec_a is None or sec_b is None:
        return []
    # which way s runs into each road from the contact, for the border headings
    a_back = c.source == "laneSection" or c.a_end == "end"  # sample into the road from the contact
    b_back = c.source != "laneSection" and c.b_end == "end"
    out = []
    for la, lb in c.lanes:
        if la not in sec_a.lanes or lb not in sec_b.lanes:
            continue  # reported by the link checks
        ta, tb = ev.border_t(sec_a, la, sa), ev.border_t(sec_b, lb, sb)
        pa = ev.xy(c.a, np.full(2, sa), np.array(ta))
        pb = ev.xy(c.b, np.full(2, sb), np.array(tb))
        dist = np.hypot(*(pa - pb).T)
        where = f"road {c.a} lane {la} / road {c.b} lane {lb} ({c.source} at s={sa:.3f})"
        if dist.max() > tol.position:
            k = int(np.argmax(dist))
            out.append(_finding("lane.link.gap", f"{where}: {('inner', 'outer')[k]} borders {dist[k]:.4f} m apart",
                                pa[k], road=c.a, lane=str(la), s=sa, value=float(dist[k]),
                                tolerance=tol.position))
            continue
        # headings along increasing s; a road left at its start or entered at its end runs
        # against the direction of travel through the contact
        turn_a = math.pi if c.source != "laneSection" and c.a_end == "start" else 0.0
        turn_b = math.pi if b_back else 0.0
        for which in (0, 1):
            ha = ev.border_heading(c.a, sec_a, la, sa, which, a_back) + turn_a
            hb = ev.border_heading(c.b, sec_b, lb, sb, which, b_back) + turn_b
            kink = float(angle_between(ha, hb))
            if kink > tol.heading:
                out.append(_finding("lane.link.kink", f"{where}: {('inner', 'outer')[which]} borders meet at "
                                    f"{kink:.5f} rad", pa[which], road=c.a, lane=str(la), s=sa, value=kink,
                                    tolerance=tol.heading))
                break
    return out
