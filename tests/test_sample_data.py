"""The sample scene sample_data/town.xodr: valid, self-consistent OpenDRIVE 1.6 with
every element the demo, the tests and the LiDAR simulator rely on.

The reference-line geometry is evaluated here independently of the generator
(closed-form arcs, Fresnel-integral clothoids), so that a mistake in one is not
silently repeated by the other.
"""

from __future__ import annotations

import importlib.util
import math
import sys
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pyproj
import pytest
from lxml import etree
from scipy.special import fresnel

REPO = Path(__file__).resolve().parents[1]
TOWN = REPO / "sample_data" / "town.xodr"
GENERATOR = REPO / "tools" / "make_town.py"
MM = 1e-3

# ASAM OpenDRIVE 1.6 enumerations the scene draws from
LANE_TYPES_16 = {"shoulder", "border", "driving", "stop", "none", "restricted", "parking", "median",
                 "biking", "sidewalk", "curb", "exit", "entry", "onRamp", "offRamp", "connectingRamp",
                 "bidirectional", "special1", "special2", "special3", "roadWorks", "tram", "rail", "bus",
                 "taxi", "HOV", "mwyEntry", "mwyExit"}
ROADMARK_TYPES_16 = {"none", "solid", "broken", "solid solid", "solid broken", "broken solid",
                     "broken broken", "botts dots", "grass", "curb", "custom", "edge"}
OBJECT_TYPES_16 = {"none", "obstacle", "car", "pole", "tree", "vegetation", "barrier", "building",
                   "parkingSpace", "patch", "railing", "trafficIsland", "crosswalk", "streetLamp", "gantry",
                   "soundBarrier", "van", "bus", "trailer", "bike", "motorbike", "tram", "train",
                   "pedestrian", "wind", "roadMark"}
FILL_TYPES_16 = {"grass", "concrete", "cobble", "asphalt", "pavement", "gravel", "soil"}

# the order of child elements the 1.6 schema prescribes (sequences)
ORDER = {
    "OpenDRIVE": ["header", "road", "controller", "junction"],
    "header": ["geoReference", "offset"],
    "road": ["link", "type", "planView", "elevationProfile", "lateralProfile", "lanes", "objects", "signals"],
    "lanes": ["laneOffset", "laneSection"],
    "laneSection": ["left", "center", "right"],
    "lane": ["link", "width", "border", "roadMark", "material", "speed", "access", "height", "rule"],
    "roadMark": ["sway", "type", "explicit"],
    "object": ["repeat", "outline", "outlines", "material", "validity", "parkingSpace", "markings", "borders"],
    "junction": ["connection", "priority", "controller"],
}


@pytest.fixture(scope="module")
def root() -> etree._Element:
    # a strict parse: no recovery from XML errors
    return etree.parse(str(TOWN), etree.XMLParser(recover=False)).getroot()


@pytest.fixture(scope="module")
def roads(root) -> dict[str, etree._Element]:
    return {r.get("id"): r for r in root.findall("road")}


def _f(el: etree._Element, name: str) -> float:
    return float(el.get(name))


# ---- independent reference-line evaluation ----------------------------------

def geometry_end(geom: etree._Element) -> tuple[float, float, float]:
    """End pose (x, y, hdg) of one planView geometry."""
    x, y, h, length = (_f(geom, k) for k in ("x", "y", "hdg", "length"))
    shape = geom[0]
    if shape.tag == "line":
        return x + length * math.cos(h), y + length * math.sin(h), h
    if shape.tag == "arc":
        k = _f(shape, "curvature")
        return (x + (math.sin(h + k * length) - math.sin(h)) / k,
                y - (math.cos(h + k * length) - math.cos(h)) / k, h + k * length)
    if shape.tag == "spiral":
        k0, k1 = _f(shape, "curvStart"), _f(shape, "curvEnd")
        c = (k1 - k0) / length
        # heading h + k0 s + c s²/2 = h0' + (c/2) σ² with σ = s + k0/c: a standard clothoid
        h0 = h - k0**2 / (2 * c)
        scale = math.sqrt(math.pi / abs(c))
        z0, z1 = (k0 / c) / scale, (length + k0 / c) / scale
        (s0, c0), (s1, c1) = fresnel(z0), fresnel(z1)
        dz = scale * complex(c1 - c0, math.copysign(1.0, c) * (s1 - s0)) * complex(math.cos(h0), math.sin(h0))
        return x + dz.real, y + dz.imag, h + k0 * length + 0.5 * c * length**2
    if shape.tag == "paramPoly3":
        p = 1.0 if shape.get("pRange") == "normalized" else length
        cu = [_f(shape, k) for k in ("aU", "bU", "cU", "dU")]
        cv = [_f(shape, k) for k in ("aV", "bV", "cV", "dV")]
        u = cu[0] + cu[1] * p + cu[2] * p**2 + cu[3] * p**3
        v = cv[0] + cv[1] * p + cv[2] * p**2 + cv[3] * p**3
        du = cu[1] + 2 * cu[2] * p + 3 * cu[3] * p**2
        dv = cv[1] + 2 * cv[2] * p + 3 * cv[3] * p**2
        return (x + u * math.cos(h) - v * math.sin(h), y + u * math.sin(h) + v * math.cos(h),
                h + math.atan2(dv, du))
    raise AssertionError(f"unexpected geometry {shape.tag}")


def cubic_at(records: list[etree._Element], s: float, key: str = "s", origin: float = 0.0) -> float:
    """Value of a list of a+b·ds+c·ds²+d·ds³ records at s."""
    valid = [r for r in records if origin + _f(r, key) <= s + 1e-9]
    if not valid:
        return 0.0
    r = valid[-1]
    ds = s - origin - _f(r, key)
    return _f(r, "a") + _f(r, "b") * ds + _f(r, "c") * ds**2 + _f(r, "d") * ds**3


def contact_pose(road: etree._Element, contact: str) -> tuple[float, float, float]:
    geoms = road.findall("planView/geometry")
    if contact == "start":
        g = geoms[0]
        return _f(g, "x"), _f(g, "y"), _f(g, "hdg")
    return geometry_end(geoms[-1])


def contact_section(road: etree._Element, contact: str) -> etree._Element:
    sections = road.findall("lanes/laneSection")
    return sections[0] if contact == "start" else sections[-1]


def lane_border_point(road: etree._Element, contact: str, lane_id: int) -> np.ndarray:
    """Map position of a lane's outer border at the road's start or end."""
    s = 0.0 if contact == "start" else _f(road, "length")
    section = contact_section(road, contact)
    t = cubic_at(road.findall("lanes/laneOffset"), s)
    sign = 1 if lane_id > 0 else -1
    for k in range(1, abs(lane_id) + 1):
        lane = section.find(f"*/lane[@id='{sign * k}']")
        t += sign * cubic_at(lane.findall("width"), s, "sOffset", _f(section, "s"))
    x, y, h = contact_pose(road, contact)
    return np.array([x - t * math.sin(h), y + t * math.cos(h)])


def lane_ids(section: etree._Element) -> set[int]:
    return {int(lane.get("id")) for lane in section.findall("*/lane")}


# ---- structure ----------------------------------------------------------------

def test_header_is_opendrive_1_6_in_utm32(root):
    header = root.find("header")
    assert (header.get("revMajor"), header.get("revMinor")) == ("1", "6")
    assert header.get("name") == "hdgis sample town"
    assert header.find("offset") is None  # coordinates are directly in UTM
    crs = pyproj.CRS(header.findtext("geoReference").strip())
    assert crs.is_projected and crs.utm_zone == "32N" and crs.ellipsoid.name == "GRS 1980"
    xy = np.array([(_f(g, "x"), _f(g, "y")) for g in root.iter("geometry")])
    assert np.all((603_500 < xy[:, 0]) & (xy[:, 0] < 604_500)), "eastings not near 604 000"
    assert np.all((5_791_500 < xy[:, 1]) & (xy[:, 1] < 5_792_500)), "northings not near 5 792 000"
    assert _f(header, "west") < xy[:, 0].min() and xy[:, 0].max() < _f(header, "east")
    assert _f(header, "south") < xy[:, 1].min() and xy[:, 1].max() < _f(header, "north")
    assert TOWN.stat().st_size < 200_000


def test_children_follow_the_schema_order(root):
    for el in root.iter(*ORDER):
        order = ORDER[el.tag]
        tags = [child.tag for child in el if isinstance(child.tag, str) and child.tag != "userData"]
        assert set(tags) <= set(order), f"{el.tag} line {el.sourceline}: unexpected {set(tags) - set(order)}"
        ranks = [order.index(t) for t in tags]
        assert ranks == sorted(ranks), f"{el.tag} line {el.sourceline}: children out of order {tags}"


def test_ids_are_unique_and_lanes_numbered(root, roads):
    assert len(roads) == len(root.findall("road"))
    for kind in ("object", "signal", "junction", "controller"):
        ids = [el.get("id") for el in root.iter(kind) if el.getparent().tag != "junction"]
        assert len(ids) == len(set(ids)), f"duplicate {kind} ids"
    for section in root.iter("laneSection"):
        left = [int(ln.get("id")) for ln in section.findall("left/lane")]
        right = [int(ln.get("id")) for ln in section.findall("right/lane")]
        assert left == list(range(len(left), 0, -1)), f"left lanes {left}"
        assert right == list(range(-1, -len(right) - 1, -1)), f"right lanes {right}"
        assert [int(ln.get("id")) for ln in section.findall("center/lane")] == [0]


def test_values_come_from_the_1_6_enumerations(root):
    assert {ln.get("type") for ln in root.iter("lane")} <= LANE_TYPES_16
    assert {m.get("type") for m in root.iter("roadMark")} <= ROADMARK_TYPES_16
    assert {o.get("type") for o in root.iter("object")} <= OBJECT_TYPES_16
    assert {o.get("fillType") for o in root.iter("outline")} - {None} <= FILL_TYPES_16
    assert {s.get("country") for s in root.iter("signal")} == {"DE"}
    assert {s.get("orientation") for s in root.iter("signal")} <= {"+", "-", "none"}


# ---- geometry -------------------------------------------------------------------

def test_reference_lines_are_continuous_within_each_road(roads):
    for rid, road in roads.items():
        geoms = road.findall("planView/geometry")
        s = 0.0
        for g, nxt in zip(geoms, geoms[1:] + [None]):
            assert abs(_f(g, "s") - s) < 1e-6, f"road {rid}: geometry s {g.get('s')} != {s}"
            s += _f(g, "length")
            if nxt is not None:
                x, y, h = geometry_end(g)
                assert math.hypot(x - _f(nxt, "x"), y - _f(nxt, "y")) < MM, f"road {rid}: gap at s={s}"
                assert abs(math.sin(h - _f(nxt, "hdg"))) < 1e-6, f"road {rid}: kink at s={s}"
        assert abs(s - _f(road, "length")) < 1e-6, f"road {rid}: length != sum of geometries"


def test_road_links_resolve_and_meet(root, roads):
    junctions = {j.get("id"): j for j in root.findall("junction")}
    checked = 0
    for rid, road in roads.items():
        if road.get("junction") != "-1":
            assert road.get("junction") in junctions
        for end, tag in (("start", "predecessor"), ("end", "successor")):
            link = road.find(f"link/{tag}")
            if link is None:
                continue
            if link.get("elementType") == "junction":
                junction = junctions[link.get("elementId")]
                assert junction.find(f"connection[@incomingRoad='{rid}']") is not None
                continue
            other, contact = roads[link.get("elementId")], link.get("contactPoint")
            (x0, y0, h0), (x1, y1, h1) = contact_pose(road, end), contact_pose(other, contact)
            assert math.hypot(x0 - x1, y0 - y1) < MM, f"road {rid} {end} -> {other.get('id')}"
            # end meets start: same heading; end meets end or start meets start: opposite
            same = (end == "end") == (contact == "start")
            assert math.cos(h0 - h1) == pytest.approx(1.0 if same else -1.0, abs=1e-9)
            z0 = cubic_at(road.findall("elevationProfile/elevation"), 0.0 if end == "start" else _f(road, "length"))
            z1 = cubic_at(other.findall("elevationProfile/elevation"),
                          0.0 if contact == "start" else _f(other, "length"))
            assert abs(z0 - z1) < MM, f"road {rid} {end}: elevation step {z0 - z1:.4f} m"
            checked += 1
    assert checked == 12  # six connecting roads, two ends each


def test_lane_links_resolve_and_lanes_meet(roads):
    for rid, road in roads.items():
        sections = road.findall("lanes/laneSection")
        for i, section in enumerate(sections):
            for lane in section.findall("*/lane"):
                lid = int(lane.get("id"))
                for tag, step, end in (("predecessor", -1, "start"), ("successor", 1, "end")):
                    ref = lane.find(f"link/{tag}")
                    if ref is None:
                        continue
                    target = int(ref.get("id"))
                    if 0 <= i + step < len(sections):  # inside the road: the neighbouring section
                        neighbour = sections[i + step]
                        assert target in lane_ids(neighbour), f"road {rid} lane {lid} {tag} {target}"
                        back = "successor" if tag == "predecessor" else "predecessor"
                        assert neighbour.find(f"*/lane[@id='{target}']/link/{back}").get("id") == str(lid)
                        continue
                    link = road.find(f"link/{tag}")
                    assert link is not None and link.get("elementType") == "road", \
                        f"road {rid} lane {lid}: {tag} lane without a {tag} road"
                    other, contact = roads[link.get("elementId")], link.get("contactPoint")
                    assert target in lane_ids(contact_section(other, contact))
                    gap = lane_border_point(road, end, lid) - lane_border_point(other, contact, target)
                    assert np.hypot(*gap) < MM, f"road {rid} lane {lid} does not meet road {other.get('id')}"


def test_junction_connections_reference_existing_roads_and_lanes(root, roads):
    junction = root.find("junction")
    connections = junction.findall("connection")
    assert len(connections) == 12
    connecting = {c.get("connectingRoad") for c in connections}
    assert connecting == {rid for rid, r in roads.items() if r.get("junction") == junction.get("id")}
    incoming_roads = {c.get("incomingRoad") for c in connections}
    assert len(incoming_roads) == 4, "a 4-way junction"
    for con in connections:
        incoming, conn_road = roads[con.get("incomingRoad")], roads[con.get("connectingRoad")]
        contact = con.get("contactPoint")
        tag = "predecessor" if contact == "start" else "successor"
        link = conn_road.find(f"link/{tag}")
        assert link.get("elementId") == incoming.get("id")
        inc_contact = link.get("contactPoint")
        assert incoming.find(f"link/{'predecessor' if inc_contact == 'start' else 'successor'}"
                             ).get("elementId") == junction.get("id")
        links = con.findall("laneLink")
        assert links, f"connection {con.get('id')} has no lane links"
        for ll in links:
            frm, to = int(ll.get("from")), int(ll.get("to"))
            assert frm in lane_ids(contact_section(incoming, inc_contact))
            lane = contact_section(conn_road, contact).find(f"*/lane[@id='{to}']")
            assert lane is not None and int(lane.find(f"link/{tag}").get("id")) == frm


# ---- content --------------------------------------------------------------------

def test_scene_has_every_element_as_designed(root):
    geometry = Counter(g[0].tag for g in root.iter("geometry"))
    assert {"line", "arc", "spiral", "paramPoly3"} <= set(geometry)
    assert {p.get("pRange") for p in root.iter("paramPoly3")} == {"arcLength", "normalized"}
    assert any(_f(e, "b") != 0 or _f(e, "c") != 0 for e in root.iter("elevation")), "flat map"
    assert any(_f(e, "a") != 0 or _f(e, "c") != 0 for e in root.iter("superelevation"))
    assert any(_f(e, "a") != 0 for e in root.iter("laneOffset"))

    lanes = list(root.iter("lane"))
    assert {"driving", "parking", "sidewalk", "curb", "border", "biking"} <= {ln.get("type") for ln in lanes}
    driving_ids = {int(ln.get("id")) for ln in lanes if ln.get("type") == "driving"}
    assert min(driving_ids) < 0 < max(driving_ids), "driving lanes in both directions"
    for curb in (ln for ln in lanes if ln.get("type") == "curb"):
        assert 0.05 < _f(curb.find("width"), "a") < 0.3 and _f(curb.find("height"), "outer") > 0.05
    assert any(_f(w, "b") != 0 or _f(w, "c") != 0 or _f(w, "d") != 0 for w in root.iter("width"))

    marks = list(root.iter("roadMark"))
    assert {"solid", "broken", "solid broken", "curb"} <= {m.get("type") for m in marks}
    assert any(m.get("type") == "broken" and m.find("type/line") is not None for m in marks)
    assert any(m.find("explicit/line") is not None for m in marks)
    double = next(m for m in marks if m.get("type") == "solid broken")
    assert len(double.findall("type/line")) == 2

    objects = list(root.iter("object"))
    types = Counter(o.get("type") for o in objects)
    assert {"building", "tree", "vegetation", "pole", "streetLamp", "barrier", "parkingSpace",
            "crosswalk", "obstacle", "roadMark"} <= set(types)
    names = Counter((o.get("type"), o.get("name")) for o in objects)
    assert names[("pole", "streetLamp")] >= 10 and names[("streetLamp", "streetLamp")] >= 1
    assert sum(n for (t, name), n in names.items() if t == "pole" and name != "streetLamp") >= 5
    buildings = [o for o in objects if o.get("type") == "building"]
    assert len(buildings) >= 10 and all(8 <= _f(b, "height") <= 20 for b in buildings)
    assert any(b.find("outlines/outline/cornerLocal") is not None for b in buildings)
    assert any(b.find("outlines/outline/cornerRoad") is not None for b in buildings)
    trees = [o for o in objects if o.get("type") == "tree"]
    assert all(_f(t, "radius") > 0 and 6 <= _f(t, "height") <= 12 for t in trees)
    assert any(_f(r, "distance") > 0 for t in trees for r in t.findall("repeat")), "a row of trees"
    assert any(o.get("type") == "barrier" and _f(o.find("repeat"), "distance") == 0 for o in objects)
    assert all(o.find("parkingSpace") is not None for o in objects if o.get("type") == "parkingSpace")
    assert all(o.find("outlines/outline") is not None for o in objects if o.get("type") == "crosswalk")
    vegetation = [o for o in objects if o.get("type") == "vegetation"]
    assert any(o.get("radius") for o in vegetation) and any(o.get("length") for o in vegetation)
    lamps = [o for o in objects if o.get("name") == "streetLamp"]
    assert all(6 <= _f(o, "height") <= 8 for o in lamps)

    signals = list(root.iter("signal"))
    assert {"206", "205", "274", "1000001"} <= {s.get("type") for s in signals}
    assert all(s.get("value") for s in signals if s.get("type") == "274")
    lights = [s for s in signals if s.get("type") == "1000001"]
    assert len(lights) == 4 and all(s.get("dynamic") == "yes" for s in lights)
    for s in signals:
        assert _f(s, "width") > 0 and _f(s, "height") > 0 and s.get("hOffset") is not None
    for s in (s for s in signals if s.get("dynamic") == "no"):
        assert 2.0 <= _f(s, "zOffset") <= 2.5
    controlled = {c.get("signalId") for c in root.iter("control")}
    assert controlled == {s.get("id") for s in lights}


# ---- the generator ----------------------------------------------------------------

@pytest.fixture(scope="module")
def generator():
    spec = importlib.util.spec_from_file_location("make_town", GENERATOR)
    module = importlib.util.module_from_spec(spec)
    sys.modules["make_town"] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop("make_town", None)


def test_generator_reproduces_the_committed_file(generator):
    roads, connections, controllers = generator.build_scene()
    assert generator.check_scene(roads, connections) == []
    assert generator.to_xml(roads, connections, controllers) == TOWN.read_bytes(), \
        "sample_data/town.xodr is stale: run tools/make_town.py"


def test_generator_check_refuses_a_broken_scene(generator):
    roads, connections, _ = generator.build_scene()
    by_id = {r.id: r for r in roads}
    generator.cylinder(by_id["1"], 40.0, -1.5, "tree", "tree", 1.0, 8.0)  # on the driving lane
    x, y, h = by_id["4"].start
    by_id["4"].start = (x + 0.01, y, h)                                  # 1 cm gap to the junction
    problems = "\n".join(generator.check_scene(roads, connections))
    assert "(tree) overlaps road 1 lane -1 (driving)" in problems
    assert "road 102 start -> 4" in problems


# ---- through hdgis' own OpenDRIVE engine --------------------------------------------

@pytest.fixture(scope="module")
def layers():
    from hdgis.xodr import read_xodr

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = read_xodr(TOWN)
    return result, caught


def test_engine_reads_the_town_without_warnings(layers):
    result, caught = layers
    assert [str(w.message) for w in caught] == []
    assert list(result) == ["ReferenceLine", "LaneBorder", "RoadMark", "RoadObject", "Lane", "RoadSignal",
                            *["RoadMarkTriangles", "RoadObjectTriangles", "LaneTriangles", "RoadSignalTriangles"]]
    assert all(len(gdf) > 0 for gdf in result.values())
    assert len(result["ReferenceLine"]) == 10
    assert result["Lane"].crs.utm_zone == "32N"
    assert {"driving", "parking", "sidewalk", "curb", "border", "biking"} <= set(result["Lane"]["Type"])
    assert {"solid", "broken", "solid broken", "curb"} <= set(result["RoadMark"]["Type"])
    assert {"building", "tree", "vegetation", "pole", "streetLamp", "barrier", "parkingSpace",
            "crosswalk", "obstacle"} <= set(result["RoadObject"]["Type"])
    signals = result["RoadSignal"]
    assert {"206", "205", "274", "1000001"} <= set(signals["Type"])
    assert set(signals.loc[signals["Type"] == "1000001", "Dynamic"]) == {1}
    # the explicit centre line of road 4 comes out as its eight surveyed dashes
    marks = result["RoadMark"]
    assert ((marks["RoadID"] == "4") & (marks["LaneID"] == 0) & (marks["Type"] == "broken")).sum() == 8


def test_engine_meshes_keep_objects_off_the_driving_lanes(layers):
    import shapely

    def footprint(mesh):  # plan view of a triangle mesh; vertical walls have no area
        triangles = shapely.force_2d(shapely.get_parts(mesh))
        return shapely.union_all(triangles[shapely.area(triangles) > 1e-9])

    result, _ = layers
    lanes = result["Lane"]
    driving = shapely.union_all([footprint(g) for g in lanes.geometry[lanes["Type"] == "driving"]])
    objects = result["RoadObject"]
    solid = objects[~objects["Type"].isin(["crosswalk", "roadMark", "parkingSpace"])]
    overlaps = {oid: area for oid, geom in zip(solid["ObjectID"], solid.geometry)
                if (area := shapely.intersection(footprint(geom), driving).area) > 1e-3}
    assert len(solid) > 50 and overlaps == {}
