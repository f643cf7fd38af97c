"""Checks before writing: continuous reference lines, objects off the driving lanes."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from towngen.road import Road


# Checks before writing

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
