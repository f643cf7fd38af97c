"""Links between roads, lanes and junctions, read from the ``<link>`` and ``<junction>`` elements.

The geometric model (:mod:`hdgis.xodr.model`) keeps what the layers need, which leaves out
road links and junctions; this module reads them from the same parsed XML tree and turns
every place where two roads meet into a :class:`Contact`: road A's end, road B's end and
the lane pairs linked there. Road links, junction connections and lane-section boundaries
all become contacts, so the continuity checks have one thing to walk over.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["RoadLink", "Connection", "Topology", "Contact", "read_topology"]


@dataclass(frozen=True)
class RoadLink:
    """One ``<predecessor>``/``<successor>`` of a road: at ``end`` of ``road``, to an element."""

    road: str
    end: str  # "start" (predecessor) or "end" (successor)
    element_type: str  # "road" or "junction"
    element_id: str
    contact: str | None  # the linked road's end, for element_type "road"
    line: int | None


@dataclass(frozen=True)
class Connection:
    """One ``<connection>`` of a junction."""

    junction: str
    id: str
    incoming: str
    connecting: str
    contact: str | None  # the connecting road's end
    lane_links: tuple[tuple[int, int], ...]  # (incoming lane, connecting lane)
    line: int | None


@dataclass
class Topology:
    road_ids: set[str]
    junction_of: dict[str, str]  # road id -> junction id ("-1" outside junctions)
    junction_ids: set[str]
    links: list[RoadLink]
    connections: list[Connection]
    problems: list[tuple[str, str, int | None]] = field(default_factory=list)  # (check, message, line)

    def link_at(self, road: str, end: str) -> RoadLink | None:
        return self._by_end.get((road, end))

    def __post_init__(self) -> None:
        self._by_end = {(link.road, link.end): link for link in self.links}


@dataclass(frozen=True)
class Contact:
    """Road ``a`` at ``a_end`` meets road ``b`` at ``b_end``; ``lanes`` the linked lane pairs."""

    a: str
    a_end: str
    b: str
    b_end: str
    lanes: tuple[tuple[int, int], ...]
    source: str  # "link", "junction <id> connection <id>", "laneSection"
    s_a: float | None = None  # for lane-section boundaries: the s of the boundary


_ENDS = {"predecessor": "start", "successor": "end"}


def read_topology(root) -> Topology:
    """The links and junctions of an ``<OpenDRIVE>`` element tree."""
    links, problems = [], []
    road_ids, junction_of = set(), {}
    for road in root.iterfind("road"):
        rid = road.get("id") or ""
        if rid in road_ids:
            continue  # the reader reports duplicates
        road_ids.add(rid)
        junction_of[rid] = (road.get("junction") or "-1").strip()
        link = road.find("link")
        if link is None:
            continue
        for tag, end in _ENDS.items():
            el = link.find(tag)
            if el is None:
                continue
            etype = (el.get("elementType") or "road").strip()
            eid = el.get("elementId")
            if eid is None:
                problems.append(("schema.value", f"road {rid}: <{tag}> without elementId", el.sourceline))
                continue
            contact = el.get("contactPoint")
            if etype == "road" and contact not in ("start", "end"):
                problems.append(("schema.value", f"road {rid}: <{tag}> to road {eid} has contactPoint "
                                 f"{contact!r}, expected 'start' or 'end'", el.sourceline))
                contact = None
            links.append(RoadLink(rid, end, etype, eid.strip(), contact, el.sourceline))
    connections, junction_ids = [], set()
    for junction in root.iterfind("junction"):
        jid = (junction.get("id") or "").strip()
        junction_ids.add(jid)
        for conn in junction.iterfind("connection"):
            pairs = []
            for ll in conn.iterfind("laneLink"):
                try:
                    pairs.append((int(ll.get("from")), int(ll.get("to"))))
                except (TypeError, ValueError):
                    problems.append(("schema.value", f"junction {jid} connection {conn.get('id')}: <laneLink> "
                                     f"from={ll.get('from')!r} to={ll.get('to')!r} are not lane ids",
                                     ll.sourceline))
            incoming, connecting = conn.get("incomingRoad"), conn.get("connectingRoad")
            contact = conn.get("contactPoint")
            if incoming is None or connecting is None or contact not in ("start", "end"):
                problems.append(("schema.value", f"junction {jid} connection {conn.get('id')}: needs "
                                 "incomingRoad, connectingRoad and contactPoint start|end", conn.sourceline))
                if incoming is None or connecting is None:
                    continue
                contact = None
            connections.append(Connection(jid, conn.get("id") or "", incoming.strip(), connecting.strip(),
                                          contact, tuple(pairs), conn.sourceline))
    return Topology(road_ids, junction_of, junction_ids, links, connections, problems)
