"""The scene itself: every road, lane, object and signal of the town, as data and
a few loops over it."""

from __future__ import annotations

import math

import numpy as np

from towngen.dimensions import (BOLD_WIDTH, DASH_WIDTH, H_CURB, JUNCTION_HALF, W_BIKE, W_BORDER, W_CURB, W_DRIVING,
                                W_PARKING, W_SIDEWALK, W_STRIP, Z_JUNCTION)
from towngen.geometry import Arc, Cubic, Line, Primitive, Spiral, bend, hermite, placed, ramp, s_bend, smooth
from towngen.road import (Lane, Mark, MarkLine, Road, RoadLink, Section, box, building, chain_sections, cylinder,
                          cylinder_row, dashed, next_id, outline_local, reset_ids, signal, solid, standard_side,
                          urban_lanes, world_outline)


def centre_leitlinie(s_offset: float) -> Mark:
    """German urban centre line: 3 m dashes, 6 m gaps."""
    return dashed(s_offset, "Leitlinie", 3.0, 6.0)


def build_scene() -> tuple[list[Road], list[dict], list[dict]]:
    """All roads, the junction and the signal controllers, in local coordinates."""
    J = JUNCTION_HALF
    reset_ids()  # ids restart with every build: same scene, same ids
    roads: list[Road] = []

    # --- Road 1: Hauptstraße West (arrives at the junction from the west) ------
    geom1 = [Line(30.0), s_bend(40.0, 4.0), Line(45.0)]
    r1 = Road("1", "Hauptstraße West", placed(geom1, end=(-J, 0.0, 0.0)), geom1, [], speed_kmh=50)
    len1 = r1.length
    r1.sections = [Section(0.0, [*standard_side(1, solid(0.0)), *standard_side(-1, solid(0.0))],
                           [centre_leitlinie(0.0), solid(len1 - 20.0)])]
    r1.successor = RoadLink("junction", "100")
    r1.elevation = hermite([(0.0, 71.4, -0.014), (len1, Z_JUNCTION, 0.0)])
    roads.append(r1)

    # --- Road 2: Hauptstraße Ost (leaves the junction eastwards, curves north) ---
    geom2 = [Line(25.0), Spiral(20.0, 0.0, 0.02), Arc(35.0, 0.02), Spiral(20.0, 0.02, 0.0), Line(20.0)]
    r2 = Road("2", "Hauptstraße Ost", (J, 0.0, 0.0), geom2, [], speed_kmh=50)
    bike_widths = [Cubic(0.0, *smooth(10.0, 0.0, W_BIKE)), Cubic(10.0, W_BIKE)]
    sec2a = Section(0.0, [*standard_side(1, solid(0.0)), *standard_side(-1, solid(0.0))], [solid(0.0)])
    # a solid <line> is one piece as long as the mark's range (space 0 means "no gap" to
    # some readers and "a single piece of `length`" to libOpenDRIVE: both agree on this)
    double = Mark(0.0, "solid broken", 0.30,
                  lines=(MarkLine(88.0, 0.0, 0.09, rule="no passing"), MarkLine(3.0, 6.0, -0.09, rule="caution")),
                  type_name="Fahrstreifenbegrenzung mit Leitlinie", lane_change="increase")
    sec2b = Section(12.0, [
        *standard_side(1, solid(0.0)),
        Lane(-1, "driving", [Cubic(0.0, W_DRIVING)], [solid(0.0, BOLD_WIDTH, "bold")]),
        Lane(-2, "biking", bike_widths, [Mark(0.0, "curb", 0.15)]),
        *urban_lanes(-1, 3),
        Lane(-5, "border", [Cubic(0.0, W_BORDER)], height=H_CURB),
    ], [double, centre_leitlinie(88.0)])
    r2.sections = [sec2a, sec2b]
    chain_sections(r2, [{1: 1, 2: 2, 3: 3, -1: -1, -2: -3, -3: -4}])
    r2.predecessor = RoadLink("junction", "100")
    r2.elevation = hermite([(0.0, Z_JUNCTION, 0.0), (60.0, 70.45, 0.012), (r2.length, 71.1, 0.01)])
    # superelevation: the left curve falls towards its inside (negative = falls to the left)
    r2.superelevation = [Cubic(0.0, 0.0), *ramp(25.0, 45.0, 0.0, -0.03), *ramp(80.0, 100.0, -0.03, 0.0)]
    roads.append(r2)

    # --- Road 3: Lindenallee Nord (leaves the junction northwards, tree row) ----
    geom3 = [Line(25.0), bend(50.0, 0.12), Line(35.0)]
    r3 = Road("3", "Lindenallee Nord", (0.0, J, math.pi / 2), geom3, [], speed_kmh=30)
    strip_widths = [Cubic(0.0, *smooth(10.0, 0.0, W_STRIP)), Cubic(10.0, W_STRIP)]
    r3.sections = [
        Section(0.0, [*standard_side(1), *standard_side(-1)], [solid(0.0)]),
        Section(12.0, [Lane(1, "driving", [Cubic(0.0, W_DRIVING)]),
                       Lane(2, "curb", [Cubic(0.0, W_CURB)], height=H_CURB),
                       Lane(3, "border", strip_widths, height=H_CURB),
                       Lane(4, "sidewalk", [Cubic(0.0, W_SIDEWALK)], height=H_CURB),
                       *standard_side(-1)], [centre_leitlinie(0.0)]),
    ]
    chain_sections(r3, [{1: 1, 2: 2, 3: 4, -1: -1, -2: -2, -3: -3}])
    r3.predecessor = RoadLink("junction", "100")
    r3.elevation = hermite([(0.0, Z_JUNCTION, 0.0), (r3.length, 71.3, 0.015)])
    roads.append(r3)

    # --- Road 4: Lindenallee Süd (arrives from the south, parking strip) --------
    geom4 = [Line(100.0)]
    r4 = Road("4", "Lindenallee Süd", placed(geom4, end=(0.0, -J, math.pi / 2)), geom4, [], speed_kmh=30)
    parking_widths = [Cubic(0.0, W_PARKING), Cubic(66.0, *smooth(14.0, W_PARKING, 0.0))]
    surveyed_dashes = ((0.6, 3.05), (9.55, 2.95), (18.5, 3.1), (27.6, 2.9), (36.5, 3.0),
                       (45.45, 3.05), (54.6, 2.95), (63.5, 3.0))
    r4.sections = [
        Section(0.0, [*standard_side(1),
                      Lane(-1, "driving", [Cubic(0.0, W_DRIVING)],
                           [dashed(0.0, "Parkstreifenbegrenzung", 1.0, 1.0)]),
                      Lane(-2, "parking", parking_widths),
                      *urban_lanes(-1, 3)],
                [Mark(0.0, "broken", DASH_WIDTH, explicit=surveyed_dashes), solid(70.0)]),
        Section(80.0, [*standard_side(1), *standard_side(-1)], [solid(0.0)]),
    ]
    chain_sections(r4, [{1: 1, 2: 2, 3: 3, -1: -1, -3: -2, -4: -3}])
    # the reference line is the street axis; the lanes sit 1.15 m left of it while the
    # parking strip widens the right side, then come back to the axis at the junction
    r4.lane_offset = [Cubic(0.0, W_PARKING / 2), *ramp(60.0, 80.0, W_PARKING / 2, 0.0)]
    r4.successor = RoadLink("junction", "100")
    r4.elevation = hermite([(0.0, 69.3, 0.008), (r4.length, Z_JUNCTION, 0.0)])
    roads.append(r4)

    # --- Junction 100: six connecting roads -----------------------------------
    # Each is two-way: a corner arc carries the right turn on its right lane and the
    # opposite left turn on its left lane, plus the corner's curb and sidewalk.
    def arc() -> list[Primitive]:  # a right turn of radius J
        return [Arc(math.pi / 2 * J, -1.0 / J)]

    def straight_lanes() -> list[Lane]:
        return [Lane(1, "driving", [Cubic(0.0, W_DRIVING)]), Lane(-1, "driving", [Cubic(0.0, W_DRIVING)])]

    def corner_lanes() -> list[Lane]:
        return [*straight_lanes(), *urban_lanes(-1, 2)]
    connectors = [
        # id, name, start pose, geometry, lanes, (pred road, contact), (succ road, contact)
        ("101", "Hauptstraße W-O", (-J, 0.0, 0.0), [Line(2 * J)], straight_lanes(), ("1", "end"), ("2", "start")),
        ("102", "Lindenallee S-N", (0.0, -J, math.pi / 2), [Line(2 * J)], straight_lanes(), ("4", "end"), ("3", "start")),
        ("103", "Ecke Südwest", (-J, 0.0, 0.0), arc(), corner_lanes(), ("1", "end"), ("4", "end")),
        ("104", "Ecke Südost", (0.0, -J, math.pi / 2), arc(), corner_lanes(), ("4", "end"), ("2", "start")),
        ("105", "Ecke Nordost", (J, 0.0, math.pi), arc(), corner_lanes(), ("2", "start"), ("3", "start")),
        ("106", "Ecke Nordwest", (0.0, J, -math.pi / 2), arc(), corner_lanes(), ("3", "start"), ("1", "end")),
    ]
    by_id = {r.id: r for r in roads}
    connections: list[dict] = []
    for cid, name, start, geom, lanes, (pred, pcontact), (succ, scontact) in connectors:
        road = Road(cid, name, start, geom, [Section(0.0, lanes)], junction="100", speed_kmh=None,
                    predecessor=RoadLink("road", pred, pcontact), successor=RoadLink("road", succ, scontact))
        pred_sign = heading_sign(road.contact_pose("start"), by_id[pred].contact_pose(pcontact))
        succ_sign = heading_sign(road.contact_pose("end"), by_id[succ].contact_pose(scontact))
        for lane in lanes:
            lane.predecessor = pred_sign * lane.id
            lane.successor = succ_sign * lane.id
        roads.append(road)
        # traffic enters the connector from `pred` at its start on the right (negative) lanes
        # and from `succ` at its end on the left (positive) ones; sidewalks join at both ends
        for incoming, contact, sign, entering in ((pred, "start", pred_sign, lambda ln: ln.id < 0),
                                                  (succ, "end", succ_sign, lambda ln: ln.id > 0)):
            links = [(sign * ln.id, ln.id) for ln in lanes if entering(ln) or ln.type != "driving"]
            connections.append(dict(id=str(len(connections)), incomingRoad=incoming, connectingRoad=cid,
                                    contactPoint=contact, links=links))

    populate(by_id, {r.id: r for r in roads})
    controllers = [dict(id="1", name="LSA Hauptstraße/Lindenallee", sequence="0",
                        signals=[s["attrs"]["id"] for r in roads for s in r.signals
                                 if s["attrs"]["dynamic"] == "yes"])]
    return roads, connections, controllers


def heading_sign(a: tuple[float, float, float], b: tuple[float, float, float]) -> int:
    """+1 when two poses at a contact point head the same way, -1 when opposite."""
    return 1 if math.cos(a[2] - b[2]) > 0 else -1


def populate(arms: dict[str, Road], every: dict[str, Road]) -> None:
    """Objects and signals along the streets."""
    r1, r2, r3, r4 = arms["1"], arms["2"], arms["3"], arms["4"]
    len1 = r1.length

    def lamp(road: Road, s: float, sign: int) -> None:  # 7 m lamp post near the curb
        cylinder(road, s, road.curb_side_t(s, sign, into=0.45), "pole", "streetLamp", 0.1, 7.0)

    def stop(road: Road, s_line: float, s_light: float, side: int) -> None:
        """The stop line across the lane into the junction (on ``side``), its traffic light at the curb."""
        near, far = (0.0, W_DRIVING) if side > 0 else (-W_DRIVING, 0.0)
        outline_local(road, s_line, 0.0, "roadMark", "stopLine",
                      [(-0.25, near), (0.25, near), (0.25, far), (-0.25, far)], 0.0)
        signal(road, s_light, road.curb_side_t(s_light, side), type_="1000001", name="trafficLight",
               orientation="-" if side > 0 else "+", z_offset=2.4, width=0.35, height=0.95, dynamic=True,
               lanes=(side, side))

    # ---- Road 1: crosswalk, stop line, traffic light, lamps, buildings, gardens
    cross = r1.border(len1 - 4.0, 2)[0]  # back of the curb
    outline_local(r1, len1 - 4.0, 0.0, "crosswalk", "zebraCrossing",
                  [(-1.5, -cross), (1.5, -cross), (1.5, cross), (-1.5, cross)], 0.0)
    stop(r1, len1 - 6.75, len1 - 7.0, -1)
    signal(r1, len1 - 3.0, r1.curb_side_t(len1 - 3.0, -1), type_="350", subtype="10", name="Fußgängerüberweg",
           orientation="+", z_offset=2.0, width=0.6, height=0.6, lanes=(-1, -1))
    signal(r1, len1 - 30.0, r1.curb_side_t(len1 - 30.0, -1), type_="306", name="Vorfahrtstraße",
           orientation="+", z_offset=2.0, width=0.6, height=0.6, lanes=(-1, -1))
    for s in (8.0, 38.0, 68.0, 98.0):
        lamp(r1, s, -1)
    for s in (23.0, 53.0, 83.0):
        lamp(r1, s, 1)
    building(r1, 2.0, 24.0, -1, 2.0, 12.0, 14.0)
    building(r1, 50.0, 66.0, 1, 1.5, 11.0, 17.0)
    building(r1, 26.0, 44.0, 1, 1.5, 12.0, 12.5)
    building(r1, 2.0, 22.0, 1, 1.5, 10.0, 11.0)
    # the corner house of the south-west block, an L-shape designed in map coordinates
    world_outline(r1, len1 - 20.0, r1.outer_t(len1 - 20.0, -1) - 2.0, "building", "cornerHouse",
                  [(-31.0, -8.0), (-9.0, -8.0), (-9.0, -26.0), (-19.0, -26.0), (-19.0, -18.0), (-31.0, -18.0)],
                  16.0)
    world_outline(r1, len1 - 20.0, r1.outer_t(len1 - 20.0, 1) + 2.0, "building", "cornerHouse",
                  [(-31.0, 8.0), (-31.0, 19.0), (-17.0, 19.0), (-17.0, 8.0)], 19.5)
    for s in (34.0, 46.0):
        cylinder(r1, s, r1.outer_t(s, -1) - 4.0, "tree", "tree", 2.6, 10.5)
    cylinder(r1, 30.0, r1.outer_t(30.0, -1) - 1.5, "vegetation", "bush", 0.8, 1.4)
    cylinder(r1, 40.0, r1.outer_t(40.0, -1) - 1.5, "vegetation", "bush", 0.9, 1.6)

    # ---- Road 2: bollards, traffic light, signs, guard rail, lamps, buildings
    t_bollard = r2.curb_side_t(14.0, 1, into=0.3)
    cylinder_row(r2, 14.0, t_bollard, "obstacle", "bollard", 0.1, 0.9, length=12.0, distance=1.5)
    stop(r2, 3.25, 3.5, 1)
    signal(r2, 30.0, r2.curb_side_t(30.0, 1), type_="306", name="Vorfahrtstraße", orientation="-",
           z_offset=2.0, width=0.6, height=0.6, lanes=(1, 1))
    signal(r2, 34.0, r2.curb_side_t(34.0, -1), type_="274", subtype="55", name="Höchstgeschwindigkeit 50",
           orientation="+", z_offset=2.0, width=0.6, height=0.6, value=50, unit="km/h", lanes=(-1, -1))
    t_rail = r2.outer_t(50.0, -1) + W_BORDER / 2
    rail = {"attrs": dict(id=next_id("object"), name="guardRail", type="barrier", s=40.0, t=t_rail,
                          zOffset=0.0, orientation="none", height=0.9, hdg=0.0,
                          pitch=0.0, roll=0.0, dynamic="no"),
            "repeat": [dict(s=40.0, length=65.0, distance=0.0, tStart=t_rail, tEnd=t_rail,
                            heightStart=0.9, heightEnd=0.9, zOffsetStart=0.0, zOffsetEnd=0.0,
                            widthStart=0.2, widthEnd=0.2)]}
    r2.objects.append(rail)
    for s in (20.0, 48.0, 76.0, 104.0):
        lamp(r2, s, -1)
    cylinder(r2, 62.0, r2.curb_side_t(62.0, 1, into=0.45), "streetLamp", "streetLamp", 0.12, 6.5)
    for s in (34.0, 90.0):
        lamp(r2, s, 1)
    building(r2, 3.0, 27.0, 1, 2.0, 12.0, 18.0)
    building(r2, 45.0, 60.0, 1, 2.5, 10.0, 13.0)
    building(r2, 72.0, 88.0, 1, 2.5, 11.0, 15.5)
    building(r2, 24.0, 42.0, -1, 2.0, 12.0, 12.0)
    cylinder(r2, 8.0, r2.outer_t(8.0, -1) - 4.5, "tree", "tree", 2.5, 9.5)
    for s in (14.0, 17.0):
        cylinder(r2, s, r2.outer_t(s, -1) - 1.5, "vegetation", "bush", 0.8, 1.3)
    cylinder(r2, 35.0, r2.outer_t(35.0, 1) + 4.0, "tree", "tree", 3.0, 11.0)
    box(r2, 110.0, r2.outer_t(110.0, 1) + 1.2, "vegetation", "planter", 1.2, 1.2, 0.9)

    # ---- Road 3: tree row (repeat), yield and speed signs, lamps, buildings
    t_trees = float(r3.border(30.0, 2)[0]) + W_STRIP / 2
    cylinder_row(r3, 26.0, t_trees, "tree", "linden", 1.4, 9.0, length=81.0, distance=9.0)
    stop(r3, 3.25, 3.5, 1)
    signal(r3, 9.0, r3.curb_side_t(9.0, 1), type_="205", name="Vorfahrt gewähren", orientation="-",
           z_offset=2.0, width=0.9, height=0.8, lanes=(1, 1))
    signal(r3, 20.0, r3.curb_side_t(20.0, -1), type_="274", subtype="53", name="Höchstgeschwindigkeit 30",
           orientation="+", z_offset=2.0, width=0.6, height=0.6, value=30, unit="km/h", lanes=(-1, -1))
    for s in (30.0, 55.0, 80.0, 105.0):
        lamp(r3, s, -1)
    building(r3, 22.0, 42.0, -1, 2.0, 12.0, 15.0)
    building(r3, 48.0, 64.0, -1, 2.0, 11.0, 12.0)
    building(r3, 28.0, 46.0, 1, 2.0, 11.0, 14.5)
    building(r3, 56.0, 72.0, 1, 2.0, 11.0, 10.0)
    building(r3, 84.0, 104.0, 1, 2.0, 12.0, 16.0)
    cylinder(r3, 90.0, r3.outer_t(90.0, -1) - 3.0, "tree", "tree", 2.4, 8.0)
    for s in (68.0, 72.0):
        cylinder(r3, s, r3.outer_t(s, -1) - 1.3, "vegetation", "bush", 0.8, 1.2)

    # ---- Road 4: parking spaces, cornerRoad building, stop sign, hedge, column
    t_park = float(np.mean(r4.lane_span(30.0, -2)))
    for i in range(10):
        s_mid = 4.5 + 5.5 * i + 2.75
        space = outline_local(r4, s_mid, t_park, "parkingSpace", "parkingSpace",
                              [(-2.75, -1.15), (2.75, -1.15), (2.75, 1.15), (-2.75, 1.15)], 0.0,
                              fill="asphalt")
        space["parkingSpace"] = dict(access="all", restrictions="Parkschein 8-18 h")
    stop(r4, 97.0, 97.0, -1)
    signal(r4, 90.0, r4.curb_side_t(90.0, -1), type_="206", name="Halt. Vorfahrt gewähren",
           orientation="+", z_offset=2.0, width=0.8, height=0.8, lanes=(-1, -1))
    # a house given by cornerRoad (s, t) corners: 2 m behind the sidewalk, 24 m x 12 m
    t_front = r4.outer_t(20.0, 1) + 2.0
    corners = [(20.0, t_front), (44.0, t_front), (44.0, t_front + 12.0), (20.0, t_front + 12.0)]
    r4.objects.append({"attrs": dict(id=next_id("object"), name="building", type="building", s=20.0, t=t_front,
                                     zOffset=0.0, orientation="none", height=14.0, hdg=0.0, pitch=0.0,
                                     roll=0.0, dynamic="no"),
                       "outline": ("road", [(s, t, 0.0, 14.0) for s, t in corners], None)})
    building(r4, 48.0, 70.0, 1, 2.0, 11.0, 11.5)
    building(r4, 6.0, 30.0, -1, 2.0, 12.0, 13.0)
    building(r4, 34.0, 58.0, -1, 2.0, 12.0, 17.5)
    hedge_t = r4.outer_t(2.0, 1) + 0.8
    outline_local(r4, 2.0, hedge_t, "vegetation", "hedge",
                  [(0.0, -0.4), (15.0, -0.4), (15.0, 0.4), (0.0, 0.4)], 1.4, fill="grass")
    cylinder(r4, 75.0, r4.outer_t(75.0, -1) - 1.2, "obstacle", "advertisingColumn", 0.6, 3.6)
    for s in (15.0, 45.0, 75.0):
        lamp(r4, s, 1)
    for s in (5.0, 62.0):
        lamp(r4, s, -1)
    cylinder(r4, 75.0, r4.outer_t(75.0, 1) + 3.5, "tree", "tree", 2.8, 12.0)

    # ---- Corner sidewalks of the junction: one lamp each
    for cid in ("103", "104", "105", "106"):
        road = every[cid]
        lamp(road, road.length / 2, -1)
