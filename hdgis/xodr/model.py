"""The parsed OpenDRIVE model: roads, lane sections, lanes, marks, objects, signals.

:func:`parse_xodr` reads a file (or bytes) into an :class:`OpenDriveMap` (the element
classes are in :mod:`hdgis.xodr.elements`, importable from here too). It keeps
what the six layers need, in libOpenDRIVE's order (roads, objects and signals by
id string, lane sections by s, lanes by id), with each element's source line for
messages. Problems inside a well-formed file never raise a traceback: an invalid
geometry drops the road with an :class:`~hdgis.errors.XodrWarning` naming road,
element and line; unknown elements are reported once per element name. Attributes are
read through :mod:`hdgis.xodr.attributes` (typed, with corrupt numbers refused).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hdgis.xodr._poly import CubicSpline
from hdgis.xodr.attributes import Reporter, flag, integer, number, optional
from hdgis.xodr.elements import (Lane, LaneSection, ObjectCorner, ObjectRepeat, OpenDriveMap, Road, RoadMarkGroup,
                                 RoadMarkLine, RoadObject, RoadSignal, ShapeRecord)
from hdgis.xodr.planview import Arc, Geometry, Line, ParamPoly3, Poly3, Spiral
from hdgis.xodr.xml import load_xml

__all__ = ["OpenDriveMap", "Road", "LaneSection", "Lane", "RoadMarkGroup", "RoadMarkLine",
           "RoadObject", "ObjectRepeat", "ObjectCorner", "RoadSignal", "parse_xodr", "load_root"]


# -- XML ---------------------------------------------------------------------------------------

def load_root(source: str | Path | bytes):
    """The ``<OpenDRIVE>`` root element; refuses bad XML and foreign roots with file:line:column."""
    return load_xml(bytes(source) if isinstance(source, bytearray) else source)


#: The children each element may hold; any other is reported once (:meth:`Reporter.unknown_child`).
_KNOWN = {
    "OpenDRIVE": {"header", "road", "controller", "junction", "junctionGroup", "station"},
    "road": {"link", "type", "planView", "elevationProfile", "lateralProfile", "lanes", "objects",
             "signals", "surface", "railroad"},
    "planView": {"geometry"},
    "geometry": {"line", "arc", "spiral", "poly3", "paramPoly3"},
    "lateralProfile": {"superelevation", "crossfall", "shape"},
    "lanes": {"laneOffset", "laneSection"},
    "laneSection": {"left", "center", "right"},
    "lane": {"link", "width", "border", "roadMark", "material", "visibility", "speed", "access",
             "height", "rule"},
}


# -- parser ------------------------------------------------------------------------------------

def _spline(records) -> CubicSpline:
    return CubicSpline.from_records(records)


def _parse_geometry(g, road_id: str, rep: Reporter, road_length: float = math.inf) -> Geometry | None:
    s, x, y, hdg, length = (number(g, k) for k in ("s", "x", "y", "hdg", "length"))
    try:
        raw_length = float(g.get("length", "nan"))
    except ValueError:
        raw_length = math.nan
    if math.isnan(length) and raw_length > 0 and not math.isnan(s) and s <= road_length:
        # a finite start but an absurd length (1e300, inf): only the road's extent is used
        length = max(road_length - s, 0.0)
        rep.warn(f"road {road_id}: <geometry> length {g.get('length')} beyond any road; "
                 f"clamped to the road's end ({length:g} m)", g)
    kids = [c for c in g if isinstance(c.tag, str)]
    what = f"road {road_id}: <geometry>"
    if not kids:
        rep.warn(f"{what} has no geometry element; road dropped", g)
        return None
    kind = kids[0]
    if any(math.isnan(v) for v in (s, x, y, hdg, length)) or length < 0 or s < 0:
        rep.warn(f"{what} has invalid s/x/y/hdg/length "
                 f"(s={g.get('s')}, length={g.get('length')}); road dropped", g)
        return None
    line = g.sourceline
    if kind.tag == "line":
        return Line(s, x, y, hdg, length, line)
    if kind.tag == "arc":
        k = number(kind, "curvature")
        if math.isnan(k):
            rep.warn(f"{what} <arc> without a valid curvature; road dropped", kind)
            return None
        return Arc(s, x, y, hdg, length, line, curvature=k) if k != 0 else Line(s, x, y, hdg, length, line)
    if kind.tag == "spiral":
        k0, k1 = number(kind, "curvStart"), number(kind, "curvEnd")
        if math.isnan(k0) or math.isnan(k1):
            rep.warn(f"{what} <spiral> without valid curvStart/curvEnd; road dropped", kind)
            return None
        if abs(k0) < 1e-6 and abs(k1) < 1e-6:
            return Line(s, x, y, hdg, length, line)
        if abs(k1 - k0) < 1e-6 or length == 0:
            return Arc(s, x, y, hdg, length, line, curvature=k0)
        return Spiral(s, x, y, hdg, length, line, curv_start=k0, curv_end=k1)
    if kind.tag == "poly3":
        a, b, c, d = (number(kind, k) for k in "abcd")
        if any(math.isnan(v) for v in (a, b, c, d)):
            rep.warn(f"{what} <poly3> with invalid coefficients; road dropped", kind)
            return None
        return Poly3(s, x, y, hdg, length, line, a=a, b=b, c=c, d=d)
    if kind.tag == "paramPoly3":
        cu = tuple(number(kind, k + "U") for k in "abcd")
        cv = tuple(number(kind, k + "V") for k in "abcd")
        if any(math.isnan(v) for v in cu + cv):
            rep.warn(f"{what} <paramPoly3> with invalid coefficients; road dropped", kind)
            return None
        prange = (kind.get("pRange") or g.get("pRange") or "normalized").strip().lower()
        if length == 0:
            return Line(s, x, y, hdg, length, line)
        return ParamPoly3(s, x, y, hdg, length, line, coef_u=cu, coef_v=cv,
                          normalized=prange != "arclength")
    rep.warn(f"{what} has unknown geometry <{kind.tag}>; road dropped", kind)
    return None


def _cubic_records(nodes, road_id: str, rep: Reporter, what: str, s_key: str = "s", base: float = 0.0):
    out = []
    for n in nodes:
        s0 = number(n, s_key)
        vals = [number(n, k, 0.0) for k in "abcd"]
        if math.isnan(s0) or s0 < 0 or any(math.isnan(v) for v in vals):
            rep.warn(f"road {road_id}: <{what}> with invalid s/a/b/c/d ignored", n)
            continue
        out.append((base + s0, *vals))
    return out


def _parse_lanes(road_el, road_id: str, lane_offset: CubicSpline, rep: Reporter) -> list[LaneSection]:
    sections: dict[float, LaneSection] = {}
    lanes_el = road_el.find("lanes")
    if lanes_el is None:
        return []
    rep.unknown_child(lanes_el, _KNOWN["lanes"])
    for ls_el in lanes_el.iterfind("laneSection"):
        s0 = number(ls_el, "s")
        if math.isnan(s0) or s0 < 0:
            rep.warn(f"road {road_id}: <laneSection> with invalid s ignored", ls_el)
            continue
        if s0 in sections:
            continue
        rep.unknown_child(ls_el, _KNOWN["laneSection"])
        lanes: dict[int, Lane] = {}
        for lane_el in ls_el.iter("lane"):
            lane_id = integer(lane_el, "id", 0)
            if lane_id in lanes:
                continue
            rep.unknown_child(lane_el, _KNOWN["lane"])
            link = lane_el.find("link")
            pred = succ = 0
            if link is not None:
                p, q = link.find("predecessor"), link.find("successor")
                pred = integer(p, "id", 0) if p is not None else 0
                succ = integer(q, "id", 0) if q is not None else 0
            widths = _cubic_records(lane_el.iterfind("width"), road_id, rep, "width", "sOffset", s0)
            if not widths and lane_el.find("border") is not None:
                # <border> gives the outer border itself; kept as a width relative to the
                # inner border would need the inner lanes: approximated below (see _borders)
                pass
            width = _spline(widths)
            if lane_id == 0:
                width = CubicSpline.empty() if not len(width) else CubicSpline(width.knots, 0 * width.coef)
            borders = _cubic_records(lane_el.iterfind("border"), road_id, rep, "border", "sOffset", s0)
            heights = []
            for h in lane_el.iterfind("height"):
                so, inner, outer = number(h, "sOffset"), number(h, "inner", 0.0), number(h, "outer", 0.0)
                if math.isnan(so) or so < 0 or math.isnan(inner) or math.isnan(outer):
                    continue
                if not any(k == s0 + so for k, _, _ in heights):
                    heights.append((s0 + so, inner, outer))
            heights.sort()
            marks = []
            for rm in lane_el.iterfind("roadMark"):
                so = number(rm, "sOffset", 0.0)
                if math.isnan(so):
                    continue
                lines = None
                type_el = rm.find("type")
                if type_el is not None:
                    lines = []
                    for ln in type_el.iterfind("line"):
                        lines.append(RoadMarkLine(number(ln, "sOffset", 0.0), number(ln, "tOffset", 0.0),
                                                  number(ln, "length", 0.0), optional(ln, "width"),
                                                  optional(ln, "space"), ln.get("rule")))
                explicit = None
                ex_el = rm.find("explicit")
                if ex_el is not None:
                    explicit = [RoadMarkLine(number(ln, "sOffset", 0.0), number(ln, "tOffset", 0.0),
                                             number(ln, "length", 0.0), optional(ln, "width"), None,
                                             ln.get("rule")) for ln in ex_el.iterfind("line")]
                # a negative sOffset (seen in surveyed maps) starts the mark at the section start
                marks.append(RoadMarkGroup(s0 + max(so, 0.0), rm.get("type") or "", rm.get("color") or "",
                                           optional(rm, "width"), rm.get("weight"), lines,
                                           explicit=explicit, sourceline=rm.sourceline, s_raw=s0 + so,
                                           type_name=(type_el.get("name") or "") if type_el is not None else ""))
            lane = Lane(lane_id, lane_el.get("type") or "", flag(lane_el, "level"), pred, succ, width,
                        heights, marks, sourceline=lane_el.sourceline)
            lane._border_records = borders  # type: ignore[attr-defined]
            lanes[lane_id] = lane
        if 0 not in lanes:
            rep.warn(f"road {road_id}: <laneSection s={ls_el.get('s')}> has no centre lane 0; "
                     "one was added", ls_el)
            lanes[0] = Lane(0, "none", False, 0, 0, CubicSpline.empty(), [], [])
        lanes = dict(sorted(lanes.items()))
        _borders(lanes, lane_offset)
        sections[s0] = LaneSection(s0, lanes, ls_el.sourceline)
    return [sections[k] for k in sorted(sections)]


def _borders(lanes: dict[int, Lane], lane_offset: CubicSpline) -> None:
    """Outer border of every lane: cumulated widths from lane 0 outwards, plus the lane offset."""
    ids = sorted(lanes)
    for side in (1, -1):
        prev = None
        for lane_id in (i for i in (ids if side > 0 else ids[::-1]) if i * side > 0):
            lane = lanes[lane_id]
            records = getattr(lane, "_border_records", [])
            if not len(lane.width) and records:
                # <border>: the lane's outer border as a lateral distance outwards from the
                # centre lane (files write positive values on the right side too)
                border = _spline(records)
                lane.outer_border = border if side > 0 else border.negate()
                prev = lane.outer_border
                continue
            width = lane.width if side > 0 else lane.width.negate()
            lane.outer_border = width if prev is None else prev.add(width)
            prev = lane.outer_border
    for lane in lanes.values():
        lane.outer_border = lane.outer_border.add(lane_offset)


def _check_crossing_borders(sections: list[LaneSection], road_length: float, road_id: str,
                            rep: Reporter) -> None:
    """Warn where a lane's width goes negative: its outer border crosses its inner one."""
    for i, sec in enumerate(sections):
        end = sections[i + 1].s0 if i + 1 < len(sections) else road_length
        if not end > sec.s0:
            continue
        s = np.linspace(sec.s0, end, 65)
        for lane in sec.lanes.values():
            if lane.id == 0:
                continue
            inner = sec.lanes.get(lane.id - 1 if lane.id > 0 else lane.id + 1, sec.lanes[0])
            width = (lane.outer_border(s) - inner.outer_border(s)) * (1 if lane.id > 0 else -1)
            worst = int(np.argmin(width))
            if width[worst] < -1e-6:
                rep.warn(f"road {road_id}: lane {lane.id} <width> of the laneSection at s={sec.s0:g} "
                         f"becomes negative ({width[worst]:.3f} m at s={s[worst]:.2f}): its outer border "
                         "crosses the inner one", lane)


def _parse_objects(road_el, road_id: str, rep: Reporter) -> list[RoadObject]:
    out: dict[str, RoadObject] = {}
    objs = road_el.find("objects")
    if objs is None:
        return []
    for o in objs.iterfind("object"):
        oid = o.get("id") or ""
        if oid in out:
            rep.warn(f"road {road_id}: duplicate <object id={oid!r}> ignored", o)
            continue
        s0, t0 = number(o, "s"), number(o, "t", 0.0)
        if math.isnan(s0) or math.isnan(t0):
            rep.warn(f"road {road_id}: <object id={oid!r}> without valid s/t ignored", o)
            continue
        repeats = []
        obj_h, obj_z, obj_w = number(o, "height", 0.0), number(o, "zOffset", 0.0), optional(o, "width")
        for r in o.iterfind("repeat"):
            # absent repeat attributes fall back to the object's own values
            vals = dict(s=number(r, "s", s0), length=number(r, "length", 0.0), distance=number(r, "distance", 0.0),
                        t_start=number(r, "tStart", t0), t_end=number(r, "tEnd", t0),
                        height_start=number(r, "heightStart", obj_h), height_end=number(r, "heightEnd", obj_h),
                        z_start=number(r, "zOffsetStart", obj_z), z_end=number(r, "zOffsetEnd", obj_z))
            if any(math.isnan(v) for v in vals.values()):
                rep.warn(f"road {road_id}: <object id={oid!r}> <repeat> with invalid values ignored", r)
                continue
            w0, w1 = optional(r, "widthStart"), optional(r, "widthEnd")
            repeats.append(ObjectRepeat(vals["s"], vals["length"], vals["distance"], vals["t_start"],
                                        vals["t_end"], obj_w if w0 is None else w0,
                                        obj_w if w1 is None else w1,
                                        vals["height_start"], vals["height_end"], vals["z_start"],
                                        vals["z_end"]))
        outlines = []
        parent = o.find("outlines") if o.find("outlines") is not None else o
        for ol in parent.iterfind("outline"):
            corners = []
            for c in ol.iterfind("cornerLocal"):
                corners.append(ObjectCorner("local", number(c, "u", 0.0), number(c, "v", 0.0),
                                            number(c, "z", 0.0), number(c, "height", 0.0)))
            for c in ol.iterfind("cornerRoad"):
                corners.append(ObjectCorner("road", number(c, "s", 0.0), number(c, "t", 0.0),
                                            number(c, "dz", 0.0), number(c, "height", 0.0)))
            bad = [c for c in corners if not all(math.isfinite(v) for v in (c.a, c.b, c.z, c.height))]
            if bad:
                rep.warn(f"road {road_id}: <object id={oid!r}> <outline>: {len(bad)} corner(s) with "
                         "invalid coordinates ignored", ol)
                corners = [c for c in corners if c not in bad]
            outlines.append(corners)
        out[oid] = RoadObject(oid, road_id, s0, t0, number(o, "zOffset", 0.0), optional(o, "length"),
                              optional(o, "width"), optional(o, "radius"), optional(o, "height"),
                              number(o, "hdg", 0.0), number(o, "pitch", 0.0), number(o, "roll", 0.0),
                              o.get("type") or "", o.get("name") or "", o.get("orientation") or "",
                              repeats, outlines, o.sourceline)
    return [out[k] for k in sorted(out)]


def _parse_signals(road_el, road_id: str, rep: Reporter, keep_duplicates: bool) -> list[RoadSignal]:
    sigs = road_el.find("signals")
    if sigs is None:
        return []
    out: dict[str, list[RoadSignal]] = {}
    for sg in sigs.iterfind("signal"):
        sid = sg.get("id") or ""
        if sid in out and not keep_duplicates:
            # GDAL's libOpenDRIVE keeps the first repeat as "<id>_dup" and drops the rest
            sid = sid + "_dup"
            if sid in out:
                continue
        s0 = number(sg, "s")
        if math.isnan(s0):
            rep.warn(f"road {road_id}: <signal id={sid!r}> without valid s ignored", sg)
            continue
        out.setdefault(sid, []).append(RoadSignal(
            sid, road_id, s0, number(sg, "t", 0.0), number(sg, "zOffset", 0.0), flag(sg, "dynamic"),
            sg.get("type") or "none", sg.get("subtype") or "none", sg.get("orientation") or "none",
            number(sg, "height", 0.0), number(sg, "width", 0.0), number(sg, "hOffset", 0.0),
            number(sg, "pitch", 0.0), number(sg, "roll", 0.0), sg.get("name") or "", sg.sourceline))
    return [sig for k in sorted(out) for sig in out[k]]


def parse_xodr(source: str | Path | bytes, *, keep_duplicate_signals: bool = True) -> OpenDriveMap:
    """Parse an OpenDRIVE file (path or bytes) into an :class:`OpenDriveMap`."""
    root = load_root(source)
    name = "<bytes>" if isinstance(source, (bytes, bytearray)) else str(source)
    rep = Reporter(name)
    rep.unknown_child(root, _KNOWN["OpenDRIVE"])
    header = root.find("header")
    proj = None
    offset = None
    rev = (1, 4)
    if header is not None:
        rev = (integer(header, "revMajor", 1), integer(header, "revMinor", 4))
        geo = header.find("geoReference")
        if geo is not None:
            text = "".join(geo.itertext()).strip()
            proj = text or None
        off = header.find("offset")
        if off is not None:
            offset = tuple(number(off, k, 0.0) for k in ("x", "y", "z", "hdg"))
    roads: dict[str, Road] = {}
    for road_el in root.iterfind("road"):
        road_id = road_el.get("id") or ""
        if road_id in roads:
            rep.warn(f"duplicate road id {road_id!r} ignored", road_el)
            continue
        length = number(road_el, "length")
        if math.isnan(length) or length < 0:
            rep.warn(f"road {road_id}: invalid length {road_el.get('length')!r}; road dropped", road_el)
            continue
        rep.unknown_child(road_el, _KNOWN["road"])
        pv = road_el.find("planView")
        geoms: dict[float, Geometry] = {}
        bad = False
        if pv is not None:
            rep.unknown_child(pv, _KNOWN["planView"])
            for g in pv.iterfind("geometry"):
                geom = _parse_geometry(g, road_id, rep, length)
                if geom is None:
                    bad = True
                    continue
                geoms[geom.s] = geom
        if bad:
            continue
        elevation = _spline(_cubic_records(road_el.iterfind("elevationProfile/elevation"), road_id, rep,
                                           "elevation"))
        lat = road_el.find("lateralProfile")
        superelev = CubicSpline.empty()
        shapes: list[ShapeRecord] = []
        if lat is not None:
            rep.unknown_child(lat, _KNOWN["lateralProfile"])
            superelev = _spline(_cubic_records(lat.iterfind("superelevation"), road_id, rep,
                                               "superelevation"))
            for sh in lat.iterfind("shape"):
                vals = [number(sh, k, 0.0) for k in ("s", "t", "a", "b", "c", "d")]
                if not any(math.isnan(v) for v in vals):
                    shapes.append(ShapeRecord(*vals))
        lane_offset = _spline(_cubic_records(road_el.iterfind("lanes/laneOffset"), road_id, rep,
                                             "laneOffset"))
        sections = _parse_lanes(road_el, road_id, lane_offset, rep)
        _check_crossing_borders(sections, length, road_id, rep)
        objects = _parse_objects(road_el, road_id, rep)
        signals = _parse_signals(road_el, road_id, rep, keep_duplicate_signals)
        roads[road_id] = Road(road_id, length, road_el.get("junction") or "", road_el.get("name") or "",
                              [geoms[k] for k in sorted(geoms)], elevation, superelev, lane_offset,
                              shapes, sections, objects, signals, road_el.sourceline)
    return OpenDriveMap(name, [roads[k] for k in sorted(roads)], proj, offset, rev)
