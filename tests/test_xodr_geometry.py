"""Analytic checks of the native OpenDRIVE geometry engine (no shared data needed)."""

from __future__ import annotations

import math
import time
import warnings

import numpy as np
import pytest
from scipy.integrate import quad

from hdgis.errors import XodrError, XodrWarning
from hdgis.xodr import parse_xodr, read_xodr
from hdgis.xodr._poly import CubicSpline
from hdgis.xodr.road import RoadGeometry, now
from hdgis.xodr.samples import lane_xml, single_road


def _road(doc: str, eps: float = 0.1, compat: bool = False) -> RoadGeometry:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)
        odr = parse_xodr(doc.encode())
    return RoadGeometry(odr.roads[0], eps, compat)


def _layers(tmp_path, doc: str, **options):
    path = tmp_path / "map.xodr"
    path.write_text(doc)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)
        return read_xodr(path, engine="native", **options)


@pytest.mark.parametrize("radius", [20.0, 250.0, 3000.0])
def test_arc_polyline_stays_within_epsilon_of_the_circle(radius):
    eps = 0.01
    length = 0.8 * math.pi * radius
    geo = _road(single_road(geometry=f'<arc curvature="{1 / radius}"/>', length=length), eps)
    pts = geo.reference_line()[:, :2]
    centre = np.array([0.0, radius])  # hdg 0 from the origin, turning left
    on_circle = np.abs(np.linalg.norm(pts - centre, axis=1) - radius)
    assert on_circle.max() < 1e-9
    mids = 0.5 * (pts[1:] + pts[:-1])
    sagitta = radius - np.linalg.norm(mids - centre, axis=1)
    assert sagitta.max() <= eps + 1e-12
    # and not wastefully dense: the worst chord uses at least half the tolerance
    assert sagitta.max() > 0.5 * eps


def test_compat_arc_uses_libopendrive_fixed_angular_step():
    radius = 100.0
    geo = _road(single_road(geometry=f'<arc curvature="{1 / radius}"/>', length=50.0), 0.1, compat=True)
    steps = np.diff(geo.ref_samples(0.0, 50.0))
    assert np.allclose(steps[:-1], 0.01 * radius)


@pytest.mark.parametrize("k0,k1", [(0.0, 0.02), (0.01, -0.03), (-0.05, -0.01)])
def test_clothoid_end_point_matches_fresnel_integrals(k0, k1):
    length, hdg = 120.0, 0.3
    geo = _road(single_road(geometry=f'<spiral curvStart="{k0}" curvEnd="{k1}"/>', length=length,
                            x=10.0, y=-5.0, hdg=hdg))
    c_dot = (k1 - k0) / length
    heading = lambda s: hdg + k0 * s + 0.5 * c_dot * s * s  # noqa: E731
    x_end = 10.0 + quad(lambda s: math.cos(heading(s)), 0, length, epsabs=1e-12, epsrel=1e-12)[0]
    y_end = -5.0 + quad(lambda s: math.sin(heading(s)), 0, length, epsabs=1e-12, epsrel=1e-12)[0]
    end = geo.ref_xy(np.array([length]))[0]
    assert abs(end[0] - x_end) < 1e-6 and abs(end[1] - y_end) < 1e-6
    tangent = geo.ref_tangent(np.array([length]))[0]
    assert np.allclose(tangent, [math.cos(heading(length)), math.sin(heading(length))], atol=1e-9)


def test_spiral_with_equal_curvatures_is_an_arc():
    geo = _road(single_road(geometry='<spiral curvStart="0.01" curvEnd="0.01"/>', length=100.0))
    end = geo.ref_xy(np.array([100.0]))[0]
    assert np.allclose(end, [100 * math.sin(1.0), 100 * (1 - math.cos(1.0))], atol=1e-9)


def test_parampoly3_arclength_and_normalized_describe_the_same_curve():
    length = 40.0
    # a gentle S: u(p) = p, v(p) = 0.002 p^2 - 0.00004 p^3 (p in metres)
    arc = ('<paramPoly3 aU="0" bU="1" cU="0" dU="0" aV="0" bV="0" cV="0.002" dV="-0.00004" '
           'pRange="arcLength"/>')
    norm = (f'<paramPoly3 aU="0" bU="{length}" cU="0" dU="0" aV="0" bV="0" cV="{0.002 * length**2}" '
            f'dV="{-0.00004 * length**3}" pRange="normalized"/>')
    s = np.linspace(0, length, 17)
    a = _road(single_road(geometry=arc, length=length)).ref_xy(s)
    b = _road(single_road(geometry=norm, length=length)).ref_xy(s)
    assert np.allclose(a, b, atol=1e-9)
    assert np.allclose(a[:, 0], s)  # u = p: x is the parameter
    assert np.allclose(a[:, 1], 0.002 * s**2 - 0.00004 * s**3)


def test_poly3_reference_line_follows_the_cubic():
    doc = single_road(geometry='<poly3 a="0" b="0" c="0.001" d="0"/>', length=60.0)
    geo = _road(doc)
    pts = geo.reference_line()
    assert np.allclose(pts[:, 1], 0.001 * pts[:, 0] ** 2, atol=1e-6)
    end_len = np.sum(np.linalg.norm(np.diff(pts[:, :2], axis=0), axis=1))
    assert end_len == pytest.approx(60.0, abs=0.01)


@pytest.mark.parametrize("compat", [False, True])
def test_constant_width_lane_borders_are_exactly_width_apart(compat):
    doc = single_road(geometry='<arc curvature="0.01"/>', length=150.0,
                      left=[lane_xml(2, 2.5), lane_xml(1, 3.25)], right=[lane_xml(-1, 3.5)])
    geo = _road(doc, compat=compat)
    sec = geo.road.sections[0]
    s = geo.border_samples(sec.lanes[2], 0.0, 150.0)
    outer2 = geo.surface(sec, s, sec.lanes[2].outer_border(s))
    outer1 = geo.surface(sec, s, sec.lanes[1].outer_border(s))
    centre = geo.surface(sec, s, sec.lanes[0].outer_border(s))
    right = geo.surface(sec, s, sec.lanes[-1].outer_border(s))
    assert np.allclose(np.linalg.norm(outer2 - outer1, axis=1), 2.5, atol=1e-9)
    assert np.allclose(np.linalg.norm(outer1 - centre, axis=1), 3.25, atol=1e-9)
    assert np.allclose(np.linalg.norm(right - centre, axis=1), 3.5, atol=1e-9)


def test_lane_offset_shifts_every_border():
    doc = single_road(geometry="<line/>", length=50.0, lane_offset='<laneOffset s="0" a="1.5" b="0" c="0" d="0"/>')
    geo = _road(doc)
    sec = geo.road.sections[0]
    assert sec.lanes[0].outer_border(np.array([10.0]))[0] == pytest.approx(1.5)
    assert sec.lanes[-1].outer_border(np.array([10.0]))[0] == pytest.approx(-2.0)


def test_elevation_and_superelevation_are_applied():
    theta = 0.05
    doc = single_road(geometry="<line/>", length=100.0,
                      elevation='<elevation s="0" a="2" b="0.03" c="0" d="0"/>',
                      lateral=f'<superelevation s="0" a="{theta}" b="0" c="0" d="0"/>')
    geo = _road(doc, eps=0.05)
    ref = geo.reference_line()
    assert np.allclose(ref[:, 2], 2 + 0.03 * ref[:, 0])
    sec = geo.road.sections[0]
    s = np.array([0.0, 40.0, 100.0])
    left = geo.surface(sec, s, sec.lanes[1].outer_border(s))
    centre = geo.surface(sec, s, np.zeros(3))
    rise = left[:, 2] - centre[:, 2]
    # 3.5 m across a road banked by theta (slope 3 % only tilts e_t by a second-order amount)
    assert np.allclose(rise, 3.5 * math.sin(theta), rtol=1e-3)


def test_lane_height_lifts_the_sidewalk():
    kerb = lane_xml(-2, 2.0, lane_type="sidewalk", extra='<height sOffset="0" inner="0.15" outer="0.15"/>')
    doc = single_road(geometry="<line/>", length=30.0, right=[lane_xml(-1), kerb])
    geo = _road(doc)
    sec = geo.road.sections[0]
    mesh = now(geo, geo.lane_mesh(0, sec.lanes[-2]))
    assert np.allclose(mesh[..., 2], 0.15)


def test_offset_applied_by_default_and_not_in_compat(tmp_path):
    doc = single_road(geometry="<line/>", length=10.0,
                      header_extra='<offset x="500000.0" y="5400000.0" z="10" hdg="0.5"/>')
    default = _layers(tmp_path, doc)["ReferenceLine"].geometry.iloc[0]
    compat = _layers(tmp_path, doc, compat="gdal")["ReferenceLine"].geometry.iloc[0]
    a = np.array(default.coords)
    b = np.array(compat.coords)
    assert np.allclose(b[0], [0, 0, 0]) and np.allclose(b[-1], [10, 0, 0])
    assert np.allclose(a[0], [500000.0, 5400000.0, 10.0])
    assert np.allclose(a[-1], [500000.0 + 10 * math.cos(0.5), 5400000.0 + 10 * math.sin(0.5), 10.0])
    explicit = _layers(tmp_path, doc, compat="gdal", apply_offset=True)["ReferenceLine"].geometry.iloc[0]
    assert np.allclose(np.array(explicit.coords), a)


def test_broken_mark_without_line_is_dashed_by_default_and_solid_in_compat(tmp_path):
    doc = single_road(geometry="<line/>", length=60.0)  # centre lane: broken, no <line>
    default = _layers(tmp_path, doc)["RoadMark"]
    compat = _layers(tmp_path, doc, compat="gdal")["RoadMark"]
    assert (default.Type == "broken").sum() == 5  # 3 m dash / 9 m gap over 60 m
    assert (compat.Type == "broken").sum() == 1
    dash = default[default.Type == "broken"].geometry.iloc[0]
    assert dash.bounds[2] - dash.bounds[0] == pytest.approx(3.0)


def test_mark_width_precedence(tmp_path):
    mark = ('<roadMark sOffset="0" type="solid" weight="bold"><type name="solid">'
            '<line length="20" space="0" tOffset="0" sOffset="0" width="0.3"/></type></roadMark>')
    doc = single_road(geometry="<line/>", length=20.0, left=[lane_xml(1, mark=mark)],
                      right=[lane_xml(-1, mark='<roadMark sOffset="0" type="solid" weight="bold"/>')])
    marks = _layers(tmp_path, doc)["RoadMark"]
    widths = {lane: g.bounds[3] - g.bounds[1] for lane, g in zip(marks.LaneID, marks.geometry)}
    assert widths[1] == pytest.approx(0.3)  # <line width> wins
    assert widths[-1] == pytest.approx(0.25)  # bold without width
    assert widths[0] == pytest.approx(0.12)  # group width attribute


def test_cubic_spline_sum_matches_pointwise_sum():
    a = CubicSpline.from_records([(0.0, 1.0, 0.1, 0.0, 0.0), (10.0, 2.0, 0.0, 0.01, 0.0)])
    b = CubicSpline.from_records([(5.0, 0.5, 0.0, 0.0, 0.001)])
    s = np.linspace(5.0, 20.0, 31)
    assert np.allclose(a.add(b)(s), a(s) + b(s))


def test_bad_geometry_drops_the_road_with_a_located_warning(tmp_path):
    doc = single_road(geometry="<line/>", length=10.0).replace('length="10.0">', 'length="-3">', 1)
    path = tmp_path / "bad.xodr"
    path.write_text(doc)
    with pytest.warns(XodrWarning, match=r"bad\.xodr:\d+: road 1: <geometry> has invalid"):
        layers = read_xodr(path, engine="native")
    assert len(layers["ReferenceLine"]) == 0


def test_unknown_elements_warn_once_per_kind(tmp_path):
    doc = single_road(geometry="<line/>", length=10.0,
                      road_extra="<gizmo/><gizmo/><gizmo/><widget/>")
    path = tmp_path / "unknown.xodr"
    path.write_text(doc)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        read_xodr(path, engine="native")
    texts = [str(w.message) for w in caught if issubclass(w.category, XodrWarning)]
    assert sum("<gizmo>" in t for t in texts) == 1
    assert sum("<widget>" in t for t in texts) == 1


def test_unknown_geometry_element_is_named(tmp_path):
    path = tmp_path / "geom.xodr"
    path.write_text(single_road(geometry="<clothoid2/>", length=10.0))
    with pytest.warns(XodrWarning, match=r"unknown geometry <clothoid2>"):
        read_xodr(path, engine="native")


def test_no_georeference_warns_and_gives_no_crs(tmp_path):
    path = tmp_path / "local.xodr"
    path.write_text(single_road(geometry="<line/>", length=10.0, geo_reference=None))
    with pytest.warns(XodrWarning, match="no <geoReference>"):
        layers = read_xodr(path, engine="native")
    assert layers["Lane"].crs is None
    layers = read_xodr(path, engine="native", crs="EPSG:25832")
    assert layers["Lane"].crs.to_epsg() == 25832


def test_broken_xml_is_refused_with_its_location(tmp_path):
    path = tmp_path / "broken.xodr"
    path.write_text(single_road(geometry="<line/>", length=10.0)[:400])
    with pytest.raises(XodrError, match=r"broken\.xodr:\d+"):
        read_xodr(path, engine="native")


def test_corrupt_numbers_give_an_xodr_error_not_a_traceback(tmp_path):
    doc = single_road(geometry='<arc curvature="1e8"/>', length=1e8)
    path = tmp_path / "huge.xodr"
    path.write_text(doc)
    with pytest.raises(XodrError, match="road '1'"):
        read_xodr(path, engine="native")


@pytest.mark.parametrize("coefficients", ['c="0" d="-5e3"', 'c="-1e6" d="0"'])
def test_a_lane_width_out_of_any_range_is_refused_at_once(tmp_path, coefficients):
    # a width falling to -3e11 m over 400 m: linearised within 0.1 m it would need 1.5
    # million vertices and minutes of geometry; a fuzzing run found it (20 s, a "hang")
    width = f'<width sOffset="0" a="3.2" b="0" {coefficients}/>'
    bad = lane_xml(-1, 3.2).replace('<width sOffset="0" a="3.2" b="0" c="0" d="0"/>', width)
    path = tmp_path / "wide.xodr"
    path.write_text(single_road(geometry="<line/>", length=400.0, right=[bad]))
    started = time.perf_counter()
    with pytest.raises(XodrError, match=r"road '1'.*cubic profile over 400 m would need 1\.\d+e\+06 vertices"), \
            pytest.warns(XodrWarning, match="becomes negative"):
        read_xodr(path, engine="native")
    assert time.perf_counter() - started < 5.0
    # a real width profile, as steep as the public maps' (a 0 -> 3.2 m taper over 30 m), reads
    taper = lane_xml(-1, 0.0).replace('a="0.0" b="0" c="0" d="0"', 'a="0" b="0" c="0.010667" d="-0.000237"')
    path.write_text(single_road(geometry="<line/>", length=30.0, right=[taper]))
    assert -1 in set(_layers(tmp_path, path.read_text())["Lane"]["LaneID"])


def test_default_sampling_keeps_outer_lane_borders_within_epsilon_too():
    radius, eps = 25.0, 0.02
    doc = single_road(geometry=f'<arc curvature="{1 / radius}"/>', length=60.0,
                      left=[lane_xml(2, 5.0), lane_xml(1, 3.0)], right=[lane_xml(-1, 3.0), lane_xml(-2, 8.0)])
    geo = _road(doc, eps)
    sec = geo.road.sections[0]
    centre = np.array([0.0, radius])
    for lane_id, r_true in ((2, radius - 8.0), (-2, radius + 11.0)):
        pts = now(geo, geo.lane_border(0, sec.lanes[lane_id]))[:, :2]
        assert np.allclose(np.linalg.norm(pts - centre, axis=1), r_true, atol=1e-9)
        mids = 0.5 * (pts[1:] + pts[:-1])
        assert (r_true - np.linalg.norm(mids - centre, axis=1)).max() <= eps + 1e-12
