"""hdgis mapbuild / mapdiff on a small synthetic labelled cloud (fast, exact truth)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SAMPLE_DATA
from hdgis.catalog import load_catalog
from hdgis.lasio import PointCloud
from hdgis.mapbuild import build_elements, read_elements, write_elements
from hdgis.mapbuild.diff import compare
from hdgis.mapbuild.reference import Elements, from_built, sample_lines

CAT = load_catalog()
ID = {c.name: c.id for c in CAT.classes}
RNG = np.random.default_rng(7)
POLES = [(5.0, 4.0), (25.0, 4.0), (45.0, -4.0)]
LAMPS = [(15.0, -4.5)]
TREES = [(35.0, 6.0)]
BUILDING = (10.0, 8.0, 30.0, 16.0)  # x0, y0, x1, y1: its south and west facades are scanned
GROUND_Z = 50.0


def _cylinder(x, y, r, z0, z1, n):
    a = RNG.uniform(0, 2 * np.pi, n)
    return np.column_stack([x + r * np.cos(a), y + r * np.sin(a), RNG.uniform(z0, z1, n)])


def _cloud() -> PointCloud:
    parts = []

    def add(xyz, name):
        parts.append((np.asarray(xyz, float), ID[name]))

    g = np.column_stack([RNG.uniform(-5, 55, 40000), RNG.uniform(-8, 8, 40000)])
    add(np.column_stack([g, np.full(len(g), GROUND_Z)]), "driving")
    for x, y in POLES:
        add(_cylinder(x, y, 0.08, GROUND_Z, GROUND_Z + 4.0, 300), "pole")
    for x, y in LAMPS:  # a post and a head on a 1.5 m arm, the arm not scanned
        add(_cylinder(x, y, 0.1, GROUND_Z, GROUND_Z + 7.0, 400), "streetLamp")
        add(_cylinder(x + 1.5, y, 0.2, GROUND_Z + 6.6, GROUND_Z + 7.0, 60), "streetLamp")
    for x, y in TREES:
        add(_cylinder(x, y, 0.2, GROUND_Z, GROUND_Z + 3.0, 300), "tree")
        crown = RNG.normal(size=(2000, 3))
        crown = crown / np.linalg.norm(crown, axis=1, keepdims=True) * 2.5
        add(crown + [x, y, GROUND_Z + 5.0], "tree")
    x0, y0, x1, y1 = BUILDING
    s = RNG.uniform(0, 1, 6000)
    z = RNG.uniform(GROUND_Z, GROUND_Z + 9.0, 6000)
    south = np.column_stack([x0 + s[:3000] * (x1 - x0), np.full(3000, y0), z[:3000]])
    west = np.column_stack([np.full(3000, x0), y0 + s[3000:] * (y1 - y0), z[3000:]])
    back = np.column_stack([np.full(300, x1), y0 + RNG.uniform(0, 1, 300) * (y1 - y0), RNG.uniform(GROUND_Z + 6, GROUND_Z + 9, 300)])
    add(np.vstack([south, west, back]), "building")
    # a lane line of 3 m dashes every 12 m at y = 0, scan lines 0.3 m apart along x
    xs = np.concatenate([np.arange(d, d + 3.0, 0.3) for d in range(0, 48, 12)])
    line = np.column_stack([np.repeat(xs, 6), np.tile(np.linspace(-0.06, 0.06, 6), len(xs))])
    add(np.column_stack([line, np.full(len(line), GROUND_Z + 0.002)]), "roadmark")
    curb = np.column_stack([np.repeat(np.arange(0, 50, 0.3), 4), np.tile(np.linspace(-7.1, -6.9, 4), 167)])
    add(np.column_stack([curb, np.full(len(curb), GROUND_Z + 0.1)]), "curb")
    xyz = np.vstack([p for p, _ in parts])
    labels = np.concatenate([np.full(len(p), c, np.int16) for p, c in parts])
    return PointCloud(xyz, {"class_id": labels})


@pytest.fixture(scope="module")
def layers():
    return build_elements(_cloud(), CAT)


def test_point_elements_positions_heights(layers):
    obj = layers["RoadObject"]
    poles = obj[obj.Type == "pole"].sort_values("X")
    assert len(poles) == 3
    assert np.hypot(poles.X - [p[0] for p in POLES], poles.Y - [p[1] for p in POLES]).max() < 0.02
    assert poles.Radius.to_numpy() == pytest.approx(0.08, abs=0.01)
    assert poles.Height.to_numpy() == pytest.approx(4.0, abs=0.05)
    assert poles.Z.to_numpy() == pytest.approx(GROUND_Z, abs=0.01)
    lamp = obj[obj.Type == "streetLamp"]
    assert len(lamp) == 1, "the detached head joins its post"
    assert (lamp.X.iloc[0], lamp.Y.iloc[0]) == pytest.approx(LAMPS[0], abs=0.03)  # the post, not the arm
    tree = obj[obj.Type == "tree"]
    assert len(tree) == 1 and (tree.X.iloc[0], tree.Y.iloc[0]) == pytest.approx(TREES[0], abs=0.05)
    assert tree.Height.iloc[0] == pytest.approx(7.5, abs=0.1) and tree.Crown.iloc[0] == pytest.approx(2.5, abs=0.3)


def test_building_footprint(layers):
    import shapely

    obj = layers["RoadObject"]
    build = obj[obj.Type == "building"]
    assert len(build) == 1
    truth = shapely.box(*BUILDING)
    got = shapely.force_2d(build.geometry.iloc[0])
    assert got.intersection(truth).area / got.union(truth).area > 0.97
    assert build.Height.iloc[0] == pytest.approx(9.0, abs=0.05)


def test_lines_marks_and_curbs(layers):
    borders = layers["LaneBorder"]
    lines = borders[borders.Type == "laneLine"]
    assert len(lines) == 4  # one per dash
    assert lines.Length.to_numpy() == pytest.approx(2.7, abs=0.15)
    coords = np.vstack([np.asarray(g.coords) for g in lines.geometry])
    assert np.abs(coords[:, 1]).max() < 0.06
    curbs = borders[borders.Type == "curb"]
    assert len(curbs) == 1 and curbs.Length.iloc[0] == pytest.approx(49.7, abs=0.3)
    marks = layers["RoadMark"]
    assert (marks.Type == "line").sum() == 4


def test_written_gpkg_has_styles_and_reads_back(layers, tmp_path):
    import sqlite3

    out = write_elements(layers, tmp_path / "e.gpkg")
    back = read_elements(out)
    assert {k: len(v) for k, v in back.items()} == {k: len(v) for k, v in layers.items()}
    with sqlite3.connect(out) as con:
        styled = {r[0] for r in con.execute("SELECT f_table_name FROM layer_styles")}
    assert {"RoadObject", "RoadMark", "LaneBorder", "RoadSignal"} <= styled


def test_every_feature_mapbuild_writes_is_valid_and_of_its_layers_type(tmp_path):
    """shapely's is_valid and GDAL's ST_IsValid on every feature of every layer, none empty;
    a building seen as one exactly straight wall (no plan area) too."""
    import pyogrio
    import shapely
    from click.testing import CliRunner

    from hdgis.cli.main import cli
    from hdgis.lasio import write_cloud

    cloud = _cloud()
    s = RNG.uniform(0, 1, 2000)
    wall = np.column_stack([80 + 20 * s, np.full(2000, 12.0), GROUND_Z + 9 * RNG.uniform(0, 1, 2000)])
    laz = tmp_path / "labelled.laz"
    write_cloud(laz, PointCloud(np.vstack([cloud.xyz, wall]), {"class_id": np.concatenate(
        [cloud.dims["class_id"], np.full(len(wall), ID["building"], np.int16)])}))
    out = tmp_path / "e.gpkg"
    res = CliRunner().invoke(cli, ["mapbuild", str(laz), "-o", str(out)])
    assert res.exit_code == 0, res.output
    kinds = {"RoadObject": 6, "RoadMark": 6, "LaneBorder": 1, "RoadSignal": 0}  # shapely type ids
    for name, kind in kinds.items():
        geoms = np.asarray(pyogrio.read_dataframe(out, layer=name).geometry.values)
        gdal = pyogrio.read_dataframe(out, sql=f'SELECT count(*) AS n FROM "{name}" '
                                      "WHERE ST_IsValid(geom) IS NOT 1")["n"].iloc[0]
        assert name == "RoadSignal" or len(geoms), name
        assert shapely.is_valid(geoms).all() and not shapely.is_empty(geoms).any() and gdal == 0, name
        assert (shapely.get_type_id(geoms) == kind).all() and shapely.has_z(geoms).all(), name
    objects = pyogrio.read_dataframe(out, layer="RoadObject")
    wall_footprint = objects[objects.Type == "building"].geometry.area.min()
    assert 0 < wall_footprint < 20 * 0.011  # the straight wall: a strip 2 x 5 mm wide


def _as_map(built: Elements) -> Elements:
    """The built elements as a 'map' to edit: copies of the arrays."""
    return Elements({k: v.copy() for k, v in built.points.items()}, list(built.areas), dict(built.lines))


def test_change_detection(layers, tmp_path):
    built = from_built(write_elements(layers, tmp_path / "e.gpkg"), CAT)
    same = compare(built, _as_map(built), CAT)
    assert same.changes == [] and same.line_changes == []
    assert same.classes["pole-like"]["f1"] == 1.0 and same.lines["laneLine"]["recall@0.5"] == 1.0
    edited = _as_map(built)
    p = edited.points
    poles = np.flatnonzero(p["class_id"] == ID["pole"])
    p["x"][poles[0]] += 1.5  # moved 1.5 m in the map: the scan shows it elsewhere
    p["y"][poles[1]] += 0.6  # moved 0.6 m
    keep = np.ones(len(p["x"]), bool)
    keep[poles[2]] = False  # removed from the map: the scan shows a new pole
    edited.points = {k: v[keep] for k, v in p.items()}
    xy, own, ids = edited.lines["laneLine"]
    edited.lines["laneLine"] = (xy + [0, 1.0, 0] * (own == 0)[:, None], own, ids)  # dash 0 repainted 1 m over
    diff = compare(built, edited, CAT)
    got = sorted((c["kind"], c["cls"]) for c in diff.changes)
    assert got == [("extra", "pole"), ("moved", "pole"), ("moved", "pole")]
    moved = sorted(c["distance"] for c in diff.changes if c["kind"] == "moved")
    assert moved == pytest.approx([0.6, 1.5], abs=1e-6)
    assert sorted(c["kind"] for c in diff.line_changes) == ["extra", "missing"]


def test_sample_lines_polygon_outline():
    import shapely

    xy, own, ids = sample_lines([shapely.box(0, 0, 1, 1)], ["sq"])
    assert ids == ["sq"] and len(xy) == 17 and set(own.tolist()) == {0}


def test_cli_mapbuild_mapdiff(layers, tmp_path):
    from click.testing import CliRunner

    from hdgis.cli.main import cli
    from hdgis.lasio import write_cloud

    laz = tmp_path / "labelled.laz"
    write_cloud(laz, _cloud())
    out = tmp_path / "e.gpkg"
    runner = CliRunner()
    res = runner.invoke(cli, ["mapbuild", str(laz), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "RoadObject: 6 (building 1, pole 3, streetLamp 1, tree 1)" in res.output
    res = runner.invoke(cli, ["mapbuild", str(laz), "-o", str(out), "--dim", "truth", "--overwrite"])
    assert res.exit_code == 2 and "no dimension 'truth'" in res.output
    # against the sample town (elsewhere): every element of both is a change
    diff, html = tmp_path / "d.gpkg", tmp_path / "d.html"
    res = runner.invoke(cli, ["mapdiff", str(out), str(SAMPLE_DATA / "town.xodr"), "-o", str(diff), "--html", str(html)])
    assert res.exit_code == 0, res.output
    import pyogrio

    frame = pyogrio.read_dataframe(diff, layer="MapDiff")
    assert (frame.Change == "extra").sum() == 6 + 4 + 1  # objects, lane-line dashes, the curb
    assert "Point-like elements" in html.read_text()
    out_xodr = tmp_path / "plus.xodr"
    res = runner.invoke(cli, ["mapdiff", str(out), str(SAMPLE_DATA / "town.xodr"), "--write-xodr", str(out_xodr)])
    assert res.exit_code == 0 and "0 of 5 unmapped" in res.output  # the synthetic ones, far from the town:
    assert out_xodr.read_bytes() == (SAMPLE_DATA / "town.xodr").read_bytes()  # none written


def test_write_xodr_round_trip(tmp_path):
    import shapely

    from hdgis.mapbuild.writeback import Addition, write_xodr
    from hdgis.qa import check_map
    from hdgis.xodr import read_xodr

    town = SAMPLE_DATA / "town.xodr"
    adds = [Addition("pole", 603990.0, 5791995.0, 70.0, 4.0, 0.08),
            Addition("tree", 603930.0, 5792013.0, 70.2, 9.0, 0.3),
            Addition("trafficLight", 604010.0, 5792010.0, 72.0, 0.9)]
    out = tmp_path / "town_plus.xodr"
    edits, written = write_xodr(town, out, adds)
    assert written == adds
    raw, new = town.read_bytes(), out.read_bytes()
    # only insertions (the town's roads all have <objects>/<signals>): without them, the original
    pieces, shift = [], 0
    for at, text in edits:
        assert new[at + shift:at + shift + len(text)] == text
        pieces.append((at + shift, len(text)))
        shift += len(text)
    stripped = new
    for at, n in reversed(pieces):
        stripped = stripped[:at] + stripped[at + n:]
    assert stripped == raw and len(new) == len(raw) + shift
    layers = read_xodr(out, layers=["RoadObject", "RoadSignal"], dissolve_tin=True)
    objs = layers["RoadObject"][layers["RoadObject"].ObjectID.str.startswith("hdgis_")]
    got = sorted((g.centroid.x, g.centroid.y) for g in objs.geometry)
    assert np.allclose(got, sorted([(a.x, a.y) for a in adds[:2]]), atol=0.05)
    sig = layers["RoadSignal"][layers["RoadSignal"].SignalID.str.startswith("hdgis_")]
    p = sig.geometry.iloc[0]
    assert (p.x, p.y, p.z) == pytest.approx((604010.0, 5792010.0, 72.0), abs=0.05)
    assert check_map(out).findings == []
    assert CAT.classify("RoadSignal", sig["Type"].values, sig["Name"].values, sig["Dynamic"].values).tolist() \
        == [ID["trafficLight"]]
    assert shapely.force_2d(objs.geometry.iloc[0]).area > 0


def test_polyline_of_isolated_cells_is_empty():
    from hdgis.mapbuild.lines import polyline

    assert polyline(np.array([[0.0, 0, 0], [5.0, 0, 0], [10.0, 0, 0]])).shape == (0, 3)


def test_lines_of_joined_and_sparse_marks():
    """A stop line crossing the end of a solid line is one cluster and two lines that cover
    both (not the longest path only); 1 m dashes of 5 echoes each on sparse ground are lines;
    5 stray mark points on dense ground are not."""
    import shapely

    rng = np.random.default_rng(3)
    sparse = np.column_stack([rng.uniform(-2, 32, 10200), rng.uniform(-6, 6, 10200)])  # 25 points per m2
    dense = rng.uniform(0, 4, (6400, 2)) + [26.0, 2.0]  # 400 points per m2 around the strays
    ground = np.vstack([sparse, dense])
    solid = np.column_stack([rng.uniform(0, 20, 1000), rng.uniform(-0.06, 0.06, 1000)])
    stop = np.column_stack([rng.uniform(20, 20.5, 400), rng.uniform(-3.3, 3.3, 400)])
    dashes = np.vstack([np.column_stack([np.linspace(a, a + 1, 5), np.full(5, 8.0)]) for a in (2, 6, 10, 14)])
    strays = np.column_stack([np.linspace(27, 28, 5), np.full(5, 4.0)])
    marks = np.vstack([solid, stop, dashes, strays])
    xy = np.vstack([ground, marks])
    labels = np.concatenate([np.full(len(ground), ID["driving"]), np.full(len(marks), ID["roadmark"])]).astype(np.int16)
    borders = build_elements(PointCloud(np.column_stack([xy, np.zeros(len(xy))]), {"class_id": labels}), CAT)["LaneBorder"]
    lines = borders[borders.Type == "laneLine"].geometry.values
    joined = [g for g in lines if g.bounds[1] < 7]
    assert len(joined) == 2
    gap = shapely.distance(shapely.points(np.vstack([solid, stop])), shapely.union_all(joined))
    assert gap.max() < 0.4  # every point of both within 0.4 m of a line (0.25 m: half the stop line)
    dash = sorted((round(g.bounds[0], 1), round(g.length, 1)) for g in lines if g.bounds[1] > 7)
    assert [d[0] for d in dash] == pytest.approx([2, 6, 10, 14], abs=0.15)  # no stray line at x 27
    assert [d[1] for d in dash] == pytest.approx([1.0] * 4, abs=0.15)


def test_low_clusters_beside_a_trunk_are_not_trees():
    """A bush (0.3-0.9 m) and a hanging branch (1.2-1.6 m) beside a trunk, all labelled tree:
    one tree, at the trunk; the scan's trunks say how much of the band a trunk fills."""
    from hdgis.mapbuild.ground import GroundModel
    from hdgis.mapbuild.points import tree_elements

    g = np.column_stack([RNG.uniform(-10, 30, (20000, 2)), np.zeros(20000)])
    trunks = [_cylinder(x, 0.0, 0.2, 0.0, 3.0, 600) for x in (0.0, 10.0, 20.0)]
    rng = np.random.default_rng(3)  # the module's RNG draws unchanged: later tests' clouds stay the same
    crowns = [rng.normal(size=(1500, 3)) for _ in range(3)]
    crowns = [c / np.linalg.norm(c, axis=1, keepdims=True) * 2.5 + [x, 0.0, 5.0] for c, x in zip(crowns, (0, 10, 20))]
    bush = np.column_stack([RNG.uniform(1.0, 2.4, 300), RNG.uniform(-0.3, 0.3, 300), RNG.uniform(0.3, 0.9, 300)])
    branch = np.column_stack([RNG.uniform(11.2, 11.4, 200), RNG.uniform(-0.4, 0.4, 200), RNG.uniform(1.2, 1.6, 200)])
    lone_bush = bush + [25.0, 0.0, 0.0]  # no crown above it: no tree either
    trees = tree_elements(np.vstack(trunks + crowns + [bush, branch, lone_bush]), ID["tree"], GroundModel(g))
    assert np.sort(trees["x"]) == pytest.approx([0.0, 10.0, 20.0], abs=0.05)


def test_a_line_is_gone_only_where_the_scan_saw_the_ground():
    """A mapped line the built elements lack is missing where the scan's ground is dense
    enough to show it, and no change where the scan saw no ground there."""
    import shapely

    from hdgis.mapbuild.reference import _point_table, seen_lines

    lines = [shapely.LineString([(0, 0), (8, 0)]), shapely.LineString([(0, 5), (8, 5)])]
    ref = Elements(_point_table([]), [], {"laneLine": sample_lines(lines, ["seen", "unseen"])})
    built = Elements(ref.points, [], {"laneLine": sample_lines([shapely.LineString([(0, -9), (8, -9)])], ["b"])})
    ground = np.column_stack([RNG.uniform(-1, 9, 8000), RNG.uniform(-10, 2, 8000), np.zeros(8000)])
    ref = seen_lines(ref, ground)  # ~67 ground points per m2 around y = 0, none around y = 5
    assert ref.seen["laneLine"][ref.lines["laneLine"][1] == 0].all() and not ref.seen["laneLine"][ref.lines["laneLine"][1] == 1].any()
    changes = compare(built, ref, CAT).line_changes
    assert sorted((c["kind"], c["map_id"] or c["built_id"]) for c in changes) == [("extra", "b"), ("missing", "seen")]
    sparse = ground[RNG.random(len(ground)) < 0.2]  # ~13 per m2: under 3 echoes on a 0.1 m2 mark
    assert [c["kind"] for c in compare(built, seen_lines(ref, sparse), CAT).line_changes] == ["extra"]


def test_labels_without_ground_classes_take_the_lowest_echoes_as_ground():
    """A model's labels (no road classes: the ground is unknown) still give trees, and pole
    heights above the real ground."""
    cloud = _cloud()
    labels = cloud.dims["class_id"].copy()
    labels[np.isin(labels, [ID["driving"], ID["roadmark"], ID["curb"]])] = ID["unknown"]
    obj = build_elements(PointCloud(cloud.xyz, {"class_id": labels}), CAT)["RoadObject"]
    poles = obj[obj.Type == "pole"]
    assert len(poles) == 3 and poles.Height.to_numpy() == pytest.approx(4.0, abs=0.05)
    assert poles.Z.to_numpy() == pytest.approx(GROUND_Z, abs=0.05)  # a post's foot is among the lowest echoes
    assert (obj.Type == "tree").sum() == 1


def test_mark_polygon_grows_a_dense_crosswalk_in_bounded_steps():
    """FourWaySignal's crosswalk (10,000 cells) hung in one buffer of all its points. The
    doubling growth meets few neighbours per part at every step (one buffer of the points
    at the full gap would meet some 800 within twice the gap), and the polygon is the one
    the full buffer gives."""
    import shapely

    from hdgis.mapbuild.footprints import grow, mark_polygon

    # a 4 x 10 m crosswalk of 0.5 m stripes seen by scan lines 0.2 m apart, 0.01 m along them
    along = np.arange(0, 10, 0.01)
    stripes = np.concatenate([np.arange(s, s + 0.5, 0.2) for s in np.arange(0, 4, 1.0)])
    xy = np.column_stack([np.tile(along, len(stripes)), np.repeat(stripes, len(along))])
    stages: list = []
    grow(xy, 0.5, 0.5 / 8, stages)
    assert [s for _, s in stages] == [0.0625, 0.0625, 0.125, 0.25]
    for geom, step in stages:
        parts = shapely.get_parts(geom)
        near = shapely.STRtree(parts).query(parts, predicate="dwithin", distance=2 * step)
        assert near.shape[1] / len(parts) < 15, (step, near.shape[1] / len(parts))
    assert shapely.get_num_coordinates(stages[0][0]) <= len(np.unique(np.floor(xy / 0.0625), axis=0))
    poly = mark_polygon(xy, 0.5)
    assert poly.is_valid and poly.geom_type == "Polygon"  # the stripes, 0.1 m wider each side
    assert np.allclose(poly.bounds, (-0.1, -0.1, 10.04, 3.5), atol=0.03), poly.bounds
    corner = xy[(xy[:, 0] < 1) & (xy[:, 1] < 1.5)]  # the one buffer where it is affordable
    kept = corner[np.unique(np.floor(corner / 0.0625), axis=0, return_index=True)[1]]
    once = shapely.buffer(shapely.multipoints(kept), 0.5)
    grown = grow(corner, 0.5, 0.0625)
    assert grown.intersection(once).area / grown.union(once).area > 0.995


def test_map_signals_on_one_post_are_one_element_and_marks_coded_as_signals_none(shared_dir):
    """esmini's multi_intersections puts two light heads on each mast (same s, t) and codes
    stop lines and crosswalks as 0.01-0.03 m high signals (``SgRM...``): a scan shows one
    post per mast and no post at a mark, so the map's pole-like elements are the masts."""
    from scipy.spatial import cKDTree

    from hdgis.mapbuild.reference import from_map

    p = from_map(shared_dir / "data/xodr/esmini__multi_intersections.xodr", CAT).points
    assert (p["height"] > 0.5).all(), p["height"].min()  # no flat "signal" left
    assert "15440+15455" in set(p["id"]) and not ({"15439", "15442"} & set(p["id"]))  # a mast; two marks
    for cid in np.unique(p["class_id"]):
        xy = np.column_stack([p["x"], p["y"]])[p["class_id"] == cid]
        assert not cKDTree(xy).query_pairs(0.3)  # no two elements of a class on one post


def test_line_recall_counts_the_samples_the_scan_saw():
    from hdgis.mapbuild.diff import _lines

    x = np.arange(0, 10, 0.25)
    ref = (np.column_stack([x, np.zeros_like(x)]), np.zeros(len(x), np.int64), ["a"])
    built = (np.column_stack([x[x < 5], np.zeros((x < 5).sum())]), np.zeros((x < 5).sum(), np.int64), ["b"])
    seen = x < 6  # the scan saw the ground up to 6 m: 5-6 m is paint it missed, beyond not its to show
    out, _ = _lines(built, ref, "laneLine", seen)
    assert out["recall@0.5"] == pytest.approx(22 / 24) and out["recall_all@0.5"] == pytest.approx(22 / 40)
    assert out["precision@0.5"] == 1.0 and out["seen"] == pytest.approx(24 / 40)


def test_a_far_trunk_seen_by_few_scan_lines_is_its_crowns_tree():
    """A trunk 30 m off is crossed by two scan lines in the trunk band: it fills 2 of the
    slices that the near trunks fill all of, yet it is the only trunk under its crown."""
    from hdgis.mapbuild.ground import GroundModel
    from hdgis.mapbuild.points import tree_elements

    rng = np.random.default_rng(5)

    def trunk(x, z0, z1, n, r=0.2):
        a = rng.uniform(0, 2 * np.pi, n)
        return np.column_stack([x + r * np.cos(a), r * np.sin(a), rng.uniform(z0, z1, n)])

    g = np.column_stack([rng.uniform(-10, 40, (20000, 2)), np.zeros(20000)])
    near = [trunk(x, 0.0, 3.0, 600) for x in (0.0, 10.0)]
    far = np.vstack([trunk(30.0, z, z + 0.02, 6, 0.1) for z in (0.6, 1.3)])  # a young tree
    crowns = [rng.normal(size=(800, 3)) for _ in range(3)]
    crowns = [c / np.linalg.norm(c, axis=1, keepdims=True) * 2.5 + [x, 0.0, 5.0] for c, x in zip(crowns, (0, 10, 30))]
    trees = tree_elements(np.vstack(near + [far] + crowns), ID["tree"], GroundModel(g))
    assert np.sort(trees["x"]) == pytest.approx([0.0, 10.0, 30.0], abs=0.1), trees["x"]


def test_lane_lines_only_of_marks_the_intensity_shows_as_paint():
    """Transferred labels put a map's two lines on the scan; the site shows paint on one:
    the line on bare road (as dull as the asphalt) is not built, so mapdiff can call it gone."""
    rng = np.random.default_rng(11)
    road = np.column_stack([rng.uniform(0, 30, 30000), rng.uniform(-4, 4, 30000), np.zeros(30000)])
    x = np.arange(0, 30, 0.05)
    lines = [np.column_stack([np.repeat(x, 3), np.tile([y - 0.05, y, y + 0.05], len(x)), np.zeros(3 * len(x))])
             for y in (-2.0, 2.0)]
    xyz = np.vstack([road] + lines)
    labels = np.concatenate([np.full(len(road), ID["driving"]), np.full(2 * len(lines[0]), ID["roadmark"])])
    intensity = np.concatenate([rng.normal(1000, 60, len(road)), np.full(len(lines[0]), 4000.0),  # paint
                                rng.normal(1000, 60, len(lines[0]))]).clip(0).astype(np.uint16)  # worn off
    borders = build_elements(PointCloud(xyz, {"class_id": labels, "intensity": intensity}), CAT)["LaneBorder"]
    lanes = borders[borders.Type == "laneLine"]
    assert len(lanes) == 1 and lanes.geometry.iloc[0].length > 29
    assert np.abs(np.asarray(lanes.geometry.iloc[0].coords)[:, 1] + 2.0).max() < 0.05


def test_a_masts_arm_is_part_of_its_mast(shared_dir):
    """FourWaySignal's light masts (9.7 m) each carry a 1.3 m high arm, a pole object of its
    own starting 5 m up: the scan shows one post per mast, and the map's element stands
    where the mast does."""
    from hdgis.mapbuild.reference import from_map

    p = from_map(shared_dir / "data/xodr/commonroad-scenario-designer__FourWaySignal.xodr", CAT).points
    poles = p["class_id"] == ID["pole"]
    assert sorted(p["id"][poles]) == ["118+119", "120+121", "122+123", "124+125"]
    assert (p["height"][poles] > 9).all() and (np.abs(p["z"][poles]) < 0.5).all()
