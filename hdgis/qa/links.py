"""Link consistency, and the :class:`~hdgis.qa.topology.Contact` list the continuity checks walk.

Checked: links and connections that name missing roads, junctions or lanes; road and lane
links that the linked element does not return (``link.one_way``). A link into a junction
is returned by the junction's connecting road, so it is not one-way.
"""

from __future__ import annotations

import math

import numpy as np

from hdgis.qa.findings import CHECKS, Finding
from hdgis.qa.geometry import RoadEvaluator
from hdgis.qa.topology import Contact, Topology

__all__ = ["link_findings"]


def _f(check: str, message: str, ev: RoadEvaluator | None = None, road: str | None = None,
       end: str | None = None, **kw) -> Finding:
    x = y = math.nan
    s = kw.pop("s", math.nan)
    if ev is not None and road in ev.roads and end is not None:
        s = ev.end_s(road, end)
        x, y = ev.xy(road, np.array([s]), np.zeros(1))[0]
    return Finding(check, CHECKS[check][0], message, road=road, s=s, x=float(x), y=float(y), **kw)


def _lane_link(lane, end: str) -> int:
    return lane.predecessor if end == "start" else lane.successor


def link_findings(topo: Topology, ev: RoadEvaluator) -> tuple[list[Finding], list[Contact]]:
    """Findings of the link checks and every contact between roads and lane sections."""
    out: list[Finding] = []
    contacts: dict[frozenset, Contact] = {}
    for link in topo.links:
        a, b = link.road, link.element_id
        if link.element_type == "junction":
            if b not in topo.junction_ids:
                out.append(_f("link.missing_road", f"road {a} {link.end}: links to junction {b}, which does not "
                              f"exist (line {link.line})", ev, a, link.end))
            continue
        if link.element_type != "road":
            continue
        if b not in topo.road_ids:
            out.append(_f("link.missing_road", f"road {a} {link.end}: links to road {b}, which does not exist "
                          f"(line {link.line})", ev, a, link.end))
            continue
        if link.contact is None:
            continue  # schema.value already
        back = topo.link_at(b, link.contact)
        returned = back is not None and (
            (back.element_type == "road" and back.element_id == a and back.contact == link.end)
            or (back.element_type == "junction" and back.element_id == topo.junction_of.get(a)))
        if not returned:
            out.append(_f("link.one_way", f"road {a} {link.end} links to road {b} {link.contact}, whose link "
                          f"there does not return to road {a} {link.end} (line {link.line})", ev, a, link.end))
        if a not in ev.roads or b not in ev.roads:
            continue
        lanes = _road_lane_pairs(ev, a, link.end, b, link.contact,
                                 back is not None and back.element_type == "road", out)
        _add(contacts, Contact(a, link.end, b, link.contact, lanes, "link"))
    for conn in topo.connections:
        where = f"junction {conn.junction} connection {conn.id}"
        missing = [r for r in (conn.incoming, conn.connecting) if r not in topo.road_ids]
        for r in missing:
            out.append(Finding("link.missing_road", "error", f"{where} (line {conn.line}): road {r} does not exist",
                               road=r))
        if missing or conn.contact is None or conn.incoming not in ev.roads or conn.connecting not in ev.roads:
            continue
        end = _incoming_end(topo, ev, conn)
        sec_i, sec_c = ev.section(conn.incoming, end), ev.section(conn.connecting, conn.contact)
        pairs = []
        for lf, lt in conn.lane_links:
            bad = [(r, lane) for r, lane, sec in ((conn.incoming, lf, sec_i), (conn.connecting, lt, sec_c))
                   if sec is None or lane not in sec.lanes]
            for r, lane in bad:
                out.append(Finding("link.missing_lane", "error", f"{where}: laneLink names lane {lane} of road {r}, "
                                   "which has no such lane there", road=r, lane=str(lane)))
            if not bad:
                pairs.append((lf, lt))
        _add(contacts, Contact(conn.incoming, end, conn.connecting, conn.contact, tuple(pairs), where))
    for rid in ev.roads:
        out += _section_links(ev, rid, contacts)
    return out, list(contacts.values())


def _add(contacts: dict, c: Contact) -> None:
    """Merge contacts met twice (A's link to B, B's back to A, a junction connection)."""
    key = frozenset({(c.a, c.a_end), (c.b, c.b_end)})
    old = contacts.get(key)
    if old is None:
        contacts[key] = c
        return
    flipped = (old.a, old.a_end) != (c.a, c.a_end)
    pairs = {(lb, la) if flipped else (la, lb) for la, lb in c.lanes}
    contacts[key] = Contact(old.a, old.a_end, old.b, old.b_end, tuple(sorted(set(old.lanes) | pairs)),
                            old.source if old.source == "link" else c.source)


def _road_lane_pairs(ev: RoadEvaluator, a: str, a_end: str, b: str, b_end: str, check_back: bool,
                     out: list[Finding]) -> tuple[tuple[int, int], ...]:
    sec_a, sec_b = ev.section(a, a_end), ev.section(b, b_end)
    if sec_a is None or sec_b is None:
        return ()
    pairs = []
    for lane in sec_a.lanes.values():
        target = _lane_link(lane, a_end)
        if lane.id == 0 or target == 0:
            continue
        if target not in sec_b.lanes:
            out.append(_f("link.missing_lane", f"road {a} lane {lane.id} links to lane {target} of road {b} "
                          f"{b_end}, which has no such lane (line {lane.sourceline})", ev, a, a_end, lane=str(lane.id)))
            continue
        pairs.append((lane.id, target))
        if check_back and _lane_link(sec_b.lanes[target], b_end) != lane.id:
            back_id = _lane_link(sec_b.lanes[target], b_end)
            back_text = f"links back to lane {back_id}" if back_id else "has no link back"
            out.append(_f("link.one_way", f"road {a} lane {lane.id} links to road {b} lane {target}, which "
                          f"{back_text} (line {lane.sourceline})", ev, a, a_end, lane=str(lane.id)))
    return tuple(pairs)


def _incoming_end(topo: Topology, ev: RoadEvaluator, conn) -> str:
    """The end of the incoming road that meets the junction: the one linked to it, else the nearer."""
    ends = [e for e in ("start", "end") if (link := topo.link_at(conn.incoming, e)) is not None
            and ((link.element_type == "junction" and link.element_id == conn.junction)
                 or (link.element_type == "road" and link.element_id == conn.connecting))]
    if len(ends) == 1:
        return ends[0]
    target = ev.xy(conn.connecting, np.array([ev.end_s(conn.connecting, conn.contact)]), np.zeros(1))[0]
    dist = {e: float(np.hypot(*(ev.xy(conn.incoming, np.array([ev.end_s(conn.incoming, e)]), np.zeros(1))[0]
                                - target))) for e in ("start", "end")}
    return min(dist, key=dist.get)


def _section_links(ev: RoadEvaluator, rid: str, contacts: dict) -> list[Finding]:
    """Lane links across the lane-section boundaries of one road, both ways."""
    out = []
    sections = ev.roads[rid].sections
    for prev, nxt in zip(sections[:-1], sections[1:]):
        pairs = set()
        for here, there, attr, back in ((prev, nxt, "successor", "predecessor"), (nxt, prev, "predecessor", "successor")):
            for lane in here.lanes.values():
                target = getattr(lane, attr)
                if lane.id == 0 or target == 0:
                    continue
                x, y = ev.xy(rid, np.array([nxt.s0]), np.zeros(1))[0]
                loc = dict(lane=str(lane.id), s=nxt.s0, x=float(x), y=float(y))
                if target not in there.lanes:
                    out.append(Finding("link.missing_lane", "error", f"road {rid} lane {lane.id} (laneSection "
                                       f"s={here.s0:g}) has {attr} {target}, which the adjacent laneSection lacks",
                                       road=rid, **loc))
                    continue
                pairs.add((lane.id, target) if here is prev else (target, lane.id))
                if getattr(there.lanes[target], back) != lane.id:
                    out.append(Finding("link.one_way", "error", f"road {rid} lane {lane.id} (laneSection s={here.s0:g}) "
                                       f"has {attr} {target}, whose {back} is {getattr(there.lanes[target], back)}",
                                       road=rid, **loc))
        contacts[("section", rid, nxt.s0)] = Contact(rid, "s", rid, "s", tuple(sorted(pairs)), "laneSection",
                                                      s_a=nxt.s0)
    return out
