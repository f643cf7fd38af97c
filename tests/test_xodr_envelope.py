"""Lane and RoadMark geometry never leaves its lane's envelope.

The invariant, checked here independently of the engine's own check: every vertex of a
Lane or RoadMark feature, written in the road frame at the point of the reference line
nearest to it (``s``, lateral ``t``, height ``h``), lies

* across the road between its lane's borders at that s (for a mark: the lane's outer
  border, widened by the mark's half width and offset), plus :data:`TOL`;
* in height within the lane heights of that side of the road (0 included), plus the
  level correction a superelevated road needs (``|tan θ|`` times the lateral extent),
  plus :data:`TOL`;
* in its cross-section: no offset along the road beyond :data:`TOL`.

A survey-style street (paramPoly3, lane sections of 0.1-0.3 m, widths starting at exactly 0,
level lanes with different inner and outer heights, curbs) once put curb vertices 1e10 m
off the map; the property test draws many such lane-section sequences.

CI runs the property test derandomized with :data:`CI_EXAMPLES` examples (a few seconds).
For an exploratory run, set ``HDGIS_FUZZ_EXAMPLES`` (and optionally ``HDGIS_FUZZ_SEED``)::

    HDGIS_FUZZ_EXAMPLES=2000 .venv/bin/python -m pytest -q tests/test_xodr_envelope.py -k property -s

which draws fresh random maps and prints how many it generated.
"""

from __future__ import annotations

import math
import os
import warnings

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, Phase, given, note, seed, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from hdgis.errors import XodrWarning
from hdgis.xodr import parse_xodr, read_xodr
from hdgis.xodr.model import OpenDriveMap
from hdgis.xodr.road import RoadGeometry
from hdgis.xodr.samples import sectioned_road, survey_street

#: Slack (m) of the invariant: far above rounding, far below any real defect.
TOL = 2e-3
#: Reference-line grid (m) the vertices are projected on (refined by their along-road offset).
GRID = 0.01
CI_EXAMPLES = 12
EXAMPLES = int(os.environ.get("HDGIS_FUZZ_EXAMPLES", "0") or 0)
SEED = int(os.environ.get("HDGIS_FUZZ_SEED", "0") or 0)


def _read(path, compat: str | None):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", XodrWarning)
        layers = read_xodr(path, engine="native", compat=compat, epsilon=0.1, mesh="inline")
    repairs = [str(w.message) for w in caught if "envelope" in str(w.message)]
    return layers, repairs


def _parse(path) -> OpenDriveMap:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)
        return parse_xodr(path)


def _plan(odr: OpenDriveMap, compat: bool):
    """Per road, in the engine's feature order: (section, lane, reach) of each Lane and RoadMark."""
    lanes, marks = [], []
    for road in odr.roads:
        geo = RoadGeometry(road, 0.1, compat)
        for index, sec in enumerate(road.sections):
            for lane in sec.lanes.values():
                if lane.id != 0:
                    lanes.append((road, index, lane, None))
                for piece in geo.mark_pieces(index, lane):
                    marks.append((road, index, lane, piece.width * 0.5 + abs(piece.t)))
    return lanes, marks


def envelope_violations(odr: OpenDriveMap, layers: dict, compat: bool = False) -> list[str]:
    """Every Lane / RoadMark feature with a vertex outside its envelope (see the module doc)."""
    lanes, marks = _plan(odr, compat)
    problems: list[str] = []
    features = []  # (layer, road, section index, lane, reach, vertices)
    for name, plan in (("Lane", lanes), ("RoadMark", marks)):
        frame = layers[name]
        assert len(frame) == len(plan), f"{name}: {len(frame)} features, {len(plan)} planned"
        for geom, (road, index, lane, reach) in zip(frame.geometry.values, plan):
            pts = shapely.get_coordinates(geom, include_z=True)
            if not np.isfinite(pts).all():
                problems.append(f"{name} road {road.id} lane {lane.id}: non-finite vertex")
            elif len(pts):
                features.append((name, road, index, lane, reach, pts))
    for road in odr.roads:
        mine = [f for f in features if f[1] is road]
        if not mine:
            continue
        geo = RoadGeometry(road, 0.1, compat)
        pts = np.concatenate([f[5] for f in mine])
        local = _road_frame_coordinates(geo, pts)
        bounds = np.cumsum([0] + [len(f[5]) for f in mine])
        for (name, _, index, lane, reach, _), k0, k1 in zip(mine, bounds[:-1], bounds[1:]):
            problem = _check_feature(geo, index, lane, reach, pts[k0:k1], local[:, k0:k1], compat)
            if problem:
                problems.append(f"{name} road {road.id} section {index} lane {lane.id}: {problem}")
    return problems


def _road_frame_coordinates(geo: RoadGeometry, pts: np.ndarray) -> np.ndarray:
    """(s, along, t, h) of each vertex (4, n): the reference-line point whose cross-section
    plane holds it, its offset from that plane, and its coordinates in that plane."""
    road = geo.road
    grid = np.append(np.arange(0.0, road.length, GRID), road.length)
    _, k = cKDTree(geo.frame(grid)[0]).query(pts)
    s = grid[k]
    for _ in range(8):  # steps onto the cross-section plane through the vertex, near the grid's
        p0, e_s, e_t, e_h = geo.frame(s)
        step = np.clip(np.einsum("ij,ij->i", pts - p0, e_s), -GRID, GRID)
        s = np.clip(s + step, 0.0, road.length)
    p0, e_s, e_t, e_h = geo.frame(s)
    d = pts - p0
    return np.stack([s] + [np.einsum("ij,ij->i", d, e) for e in (e_s, e_t, e_h)])


def _check_feature(geo: RoadGeometry, index: int, lane, reach, pts, local, compat: bool) -> str:
    road = geo.road
    sec = road.sections[index]
    s, along, t, h = local
    inner = geo.inner_lane(sec, lane).outer_border(s)
    outer = lane.outer_border(s)
    if reach is None:  # a lane: between its borders
        t_lo, t_hi = np.minimum(inner, outer), np.maximum(inner, outer)
    else:  # a mark: along the lane's outer border
        t_lo, t_hi = outer - reach, outer + reach
    # heights: those of every lane of the section the vertex's lateral range touches (a narrow
    # lane's mark reaches into its neighbours, even across the centre), 0 included; past the
    # outermost lane, that lane's. A point on the border of a lane of zero width there (-5e-13
    # m after rounding) may be that lane's, as in libOpenDRIVE: its heights count too.
    borders = {ln.id: ln.outer_border(s) for ln in sec.lanes.values()}
    spans = {}
    for ln in sec.lanes.values():
        if ln.id == 0:
            continue
        a, b = borders[ln.id], borders[geo.inner_lane(sec, ln).id]
        outermost = ln.id == max(sec.lanes) or ln.id == min(sec.lanes)
        lo_end = np.minimum(a, b) if not (outermost and ln.id < 0) else -np.inf
        hi_end = np.maximum(a, b) if not (outermost and ln.id > 0) else np.inf
        spans[ln.id] = (lo_end, hi_end, np.abs(a - b) < 1e-6, a)
    touched = {i: (t_hi >= lo - TOL) & (t_lo <= hi + TOL) for i, (lo, hi, _, _) in spans.items()}
    reach_lo = np.min([np.where(touched[i], lo, np.inf) for i, (lo, *_) in spans.items()] or [t_lo], axis=0)
    reach_hi = np.max([np.where(touched[i], hi, -np.inf) for i, (_, hi, *_) in spans.items()] or [t_hi], axis=0)
    h_min, h_max = np.zeros(len(s)), np.zeros(len(s))
    for ln in sec.lanes.values():
        if ln.id == 0 or not ln.heights:
            continue
        _, _, zero_width, border = spans[ln.id]
        touch = touched[ln.id] | (zero_width & (border >= reach_lo - TOL) & (border <= reach_hi + TOL))
        # compat mode evaluates a point in the lane section holding its s: any lane, say
        touch = touch | compat
        values = [v for _, i, o in ln.heights for v in (i, o)]
        h_min = np.where(touch, np.minimum(h_min, min(values)), h_min)
        h_max = np.where(touch, np.maximum(h_max, max(values)), h_max)
    # a level lane's correction tan(θ)·(t - its inner border): bounded by the road's extent
    extent = np.max(np.abs(np.stack(list(borders.values()))), axis=0) + (reach or 0.0)
    level = np.abs(np.tan(road.superelevation(s))) * 2 * extent \
        if any(ln.level for ln in sec.lanes.values()) else 0.0
    widen = (reach or 0.0) if compat else 0.0  # compat extrapolates heights at slopes <= 1
    h_lo, h_hi = h_min - level - widen, h_max + level + widen
    excess = np.maximum.reduce([np.abs(along), t_lo - t, t - t_hi, h_lo - h, h - h_hi])
    worst = int(np.argmax(excess))
    if excess[worst] > TOL:
        return (f"vertex {pts[worst].round(3).tolist()} at s={s[worst]:.4f} is {excess[worst]:.3g} m "
                f"outside (t={t[worst]:.4f} in [{t_lo[worst]:.4f}, {t_hi[worst]:.4f}], h={h[worst]:.4f} "
                f"in [{np.min(h_lo):.4f}, {np.max(h_hi):.4f}], along {along[worst]:.2g})")
    return ""


# --------------------------------------------------------------------------- the survey street

@pytest.mark.parametrize("compat", [None, "gdal"])
def test_survey_street_stays_within_every_lane_envelope(tmp_path, compat):
    path = tmp_path / "survey.xodr"
    path.write_text(survey_street())
    layers, repairs = _read(path, compat)
    odr = _parse(path)
    assert envelope_violations(odr, layers, compat == "gdal") == []
    assert repairs == []  # the engine computes it right: its own check has nothing to repair
    # and nothing is lost: the curbs are there, on the map
    curbs = layers["RoadMark"][layers["RoadMark"]["Type"] == "curb"]
    assert len(curbs) == 2 * 9
    bounds = np.array(shapely.total_bounds(layers["RoadMark"].geometry.values))
    assert np.abs(bounds).max() < 2000.0


def test_an_engine_fault_is_repaired_onto_the_envelope_with_a_warning(tmp_path, monkeypatch):
    """Whatever the height computation does wrong, what is written stays on its lane."""
    path = tmp_path / "survey.xodr"
    path.write_text(survey_street())
    original = RoadGeometry._surface_h

    def faulty(self, sec, s, t):
        h, lo, hi = original(self, sec, s, t)
        if 1234.6 < sec.s0 < 1234.8:  # one lane section: the curbs 1e10 m up, the centre NaN
            h = np.where(t < -3.01, 1e10, h)
            h = np.where(np.abs(t) < 0.1, math.nan, h)
        return h, lo, hi

    monkeypatch.setattr(RoadGeometry, "_surface_h", faulty)
    layers, repairs = _read(path, None)
    assert repairs, "the faulty heights went unnoticed"
    assert any("road 1 (line 4): lane section s=1234.77, lane -2, RoadMark 'curb' s=1234.77..1234.87"
               in m for m in repairs), repairs[:3]
    assert ("road 1 (line 4): lane section s=1234.77, lane 0, RoadMark 'solid' s=1234.77..1234.87: "
            "4 vertices outside the lane's envelope (at no finite distance, 4 of them not finite): "
            "4 moved onto it, 0 dropped") in repairs
    assert all("s=1234.77" in m for m in repairs)
    assert envelope_violations(_parse(path), layers) == []
    # where the road frame itself is not finite, there is nothing to move: those are dropped
    frame = RoadGeometry.frame

    def broken_frame(self, s):
        p0, e_s, e_t, e_h = frame(self, s)
        p0 = np.where(((s >= 1234.767) & (s < 1234.8))[:, None], math.nan, p0)
        return p0, e_s, e_t, e_h

    monkeypatch.setattr(RoadGeometry, "frame", broken_frame)
    layers, repairs = _read(path, None)
    assert any(m.startswith("road 1 (line 4): lane section s=1234.77, lane -1, Lane:") and
               not m.endswith(" 0 dropped") for m in repairs), repairs
    coords = shapely.get_coordinates(layers["Lane"].geometry.values, include_z=True)
    assert np.isfinite(coords).all() and np.abs(coords).max() < 2000.0


# --------------------------------------------------------------------------- property test

def _width(draw, length: float) -> str:
    """A width record: zero-start, vanishing to 0 at the section end, tiny, or plain."""
    kind = draw(st.sampled_from(["zero-start", "vanishing", "tiny", "plain", "zero"]))
    if kind == "zero-start":  # from exactly 0 at the section start to 5 cm .. 3 m at its end
        return f'a="0" b="{draw(st.sampled_from([0.05, 0.3, 0.8, 3.0])) / length!r}" c="0" d="0"'
    if kind == "tiny":
        return f'a="{draw(st.sampled_from([1e-12, 1e-9, 1e-6]))}" b="0" c="0" d="0"'
    if kind == "zero":
        return 'a="0" b="0" c="0" d="0"'
    a = draw(st.sampled_from([0.1, 0.5, 1.5, 3.25]))
    return f'a="{a}" b="0" c="0" d="0"' if kind == "plain" else f'a="{a}" b="VANISH" c="0" d="0"'


@st.composite
def lane_sections(draw):
    """A road of lane sections as a survey exports them; returns the .xodr text."""
    n = draw(st.integers(2, 7))
    first = draw(st.sampled_from([0.2, 3.0, 40.0, 250.0]))  # a long start: s in the hundreds
    lengths = [first] + [draw(st.sampled_from([0.05, 0.1, 0.13, 0.2, 0.3, 1.0])) for _ in range(n - 1)]
    sections = []
    for i, length in enumerate(lengths):
        s0 = sum(lengths[:i])
        sides = []
        for sign in (1, -1):
            count = draw(st.integers(0 if sign > 0 else 1, 3))
            lanes = []
            for k in range(1, count + 1):
                width = _width(draw, length).replace("VANISH", "NEG")
                if "NEG" in width:  # linear from a down to exactly 0 at the section end
                    a = float(width.split('"')[1])
                    width = width.replace("NEG", repr(-a / length))
                level = draw(st.booleans())
                heights = ""
                for _ in range(draw(st.integers(0, 2))):  # height steps inside the section
                    so = draw(st.sampled_from([0.0, 0.5 * length, 0.9 * length]))
                    inner, outer = draw(st.sampled_from([0.0, 0.02, 0.15, 0.3])), \
                        draw(st.sampled_from([0.0, 0.05, 0.15, 0.25]))
                    heights += f'<height sOffset="{so!r}" inner="{inner}" outer="{outer}"/>'
                mark_type = draw(st.sampled_from(["curb", "solid", "broken", "solid solid", "none"]))
                mark_w = draw(st.sampled_from([0.12, 0.15, 0.3]))
                mark = f'<roadMark sOffset="0" type="{mark_type}" width="{mark_w}"/>'
                if draw(st.booleans()):  # a <line> with a lateral offset
                    t_off = draw(st.sampled_from([-0.1, 0.0, 0.2]))
                    mark = (f'<roadMark sOffset="0" type="broken" width="{mark_w}"><type name="x" width="{mark_w}">'
                            f'<line length="0.04" space="0.03" tOffset="{t_off}" sOffset="0" width="{mark_w}"/>'
                            '</type></roadMark>')
                lane_type = draw(st.sampled_from(["border", "sidewalk", "driving", "curb"]))
                lanes.append(f'<lane id="{sign * k}" type="{lane_type}" level="{str(level).lower()}"><link/>'
                             f'<width sOffset="0" {width}/>{mark}{heights}</lane>')
            sides.append(lanes[::-1] if sign > 0 else lanes)
        sections.append((s0, sides[0], sides[1]))
    length = sum(lengths)
    kind = draw(st.sampled_from(["line", "arc", "paramPoly3"]))
    # curvature up to 1/20 m, but a road never turns more than 1.5 rad (it would overlap
    # itself, and the vertices' s could not be found again) nor bends a paramPoly3 so much
    # that its curve is longer than the road
    k = draw(st.sampled_from([-0.05, 0.01, 0.04]))
    if kind == "line":
        geometry = "<line/>"
    elif kind == "arc":
        geometry = f'<arc curvature="{math.copysign(min(abs(k), 1.5 / length), k)!r}"/>'
    else:  # v = cV p², u = length·p: a curvature of about 2·cV/length²
        bend = math.copysign(min(abs(k), 0.3 / length), k) * length ** 2 / 2
        geometry = (f'<paramPoly3 aU="0" bU="{length!r}" cU="0" dU="0" aV="0" bV="0" cV="{bend!r}" '
                    f'dV="0" pRange="normalized"/>')
    theta = draw(st.sampled_from([0.0, 0.0, 0.03, -0.06, 0.12]))
    theta_b = draw(st.sampled_from([0.0, 0.001]))
    lateral = f'<superelevation s="0" a="{theta}" b="{theta_b}" c="0" d="0"/>' if theta else ""
    slope = draw(st.sampled_from([0.0, 0.02, -0.05]))
    return sectioned_road(geometry=geometry, length=length, sections=sections,
                          elevation=f'<elevation s="0" a="50" b="{slope}" c="0" d="0"/>', lateral=lateral,
                          x=draw(st.sampled_from([0.0, 600123.25])), y=draw(st.sampled_from([0.0, 5791888.5])),
                          hdg=draw(st.sampled_from([0.0, 2.4])))


_generated = {"maps": 0}


def _property_settings(test):
    if EXAMPLES:  # exploratory: fresh random maps every run unless HDGIS_FUZZ_SEED is set
        test = settings(max_examples=EXAMPLES, deadline=None, derandomize=False, database=None,
                        suppress_health_check=list(HealthCheck))(test)
        return seed(SEED)(test) if SEED else test
    # CI: the same maps every run, so a red run is the commit's doing; no shrinking (minutes
    # on a shared machine): the failing map is printed as drawn
    return settings(max_examples=CI_EXAMPLES, deadline=None, derandomize=True, database=None,
                    phases=(Phase.explicit, Phase.generate), suppress_health_check=list(HealthCheck))(test)


#: A map and the mode to convert it in. libOpenDRIVE 0.6 (compat) runs along a normalised
#: paramPoly3 at a speed that is not 1 (45 m of curve per metre of s near this one's end), so
#: the vertices' s cannot be found again by projection: those are checked in default mode.
maps = lane_sections().flatmap(lambda doc: st.tuples(
    st.just(doc), st.sampled_from([None] if "<paramPoly3" in doc else [None, "gdal"])))


@_property_settings
@given(case=maps)
def test_property_every_lane_and_mark_vertex_within_its_envelope(tmp_path_factory, case):
    doc, compat = case
    path = tmp_path_factory.mktemp("env") / "map.xodr"
    path.write_text(doc)
    note(doc)
    layers, repairs = _read(path, compat)
    _generated["maps"] += 1
    if EXAMPLES and _generated["maps"] % 50 == 0:  # progress of a long exploratory run
        print(f"{_generated['maps']} maps", flush=True)
    problems = envelope_violations(_parse(path), layers, compat == "gdal")
    assert problems == [], "\n".join(problems[:5])
    assert repairs == [], "\n".join(repairs[:5])


def teardown_module(module) -> None:
    if EXAMPLES:
        print(f"\n{_generated['maps']} generated maps checked "
              f"(HDGIS_FUZZ_EXAMPLES={EXAMPLES}, seed {SEED or 'random'})")
