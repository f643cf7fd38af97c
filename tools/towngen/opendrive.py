"""Writing the scene as OpenDRIVE 1.6 XML (deterministic: same scene, same bytes)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from lxml import etree

from towngen.dimensions import GEO_REFERENCE, ORIGIN_E, ORIGIN_N
from towngen.geometry import Arc, Cubic, Line, Spiral
from towngen.road import Lane, Mark, Road


def number(value: float) -> str:
    """An attribute value: 12 significant digits, shortest round-trip form."""
    value = float(format(float(value), ".12g"))
    return repr(0.0 if value == 0.0 else value)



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
