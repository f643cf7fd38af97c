"""Label transfer: marks over lanes, clutter stays unknown, trees by containment, poles by instance."""

from __future__ import annotations

from functools import lru_cache

import geopandas as gpd
import numpy as np
import pytest
import shapely

from hdgis.annotate.scene import rigid_transform, sample_synthetic, simulate_scan, street_scene
from hdgis.catalog import load_catalog
from hdgis.errors import InputError
from hdgis.evaluate import evaluate
from hdgis.lasio import PointCloud
from hdgis.register import apply_transform
from hdgis.transfer import TransferConfig, knn_labels, transfer_labels


def _square(x0, y0, x1, y1, z=0.0):
    """A rectangle as two triangles (the layer contract: MultiPolygon Z of triangles)."""
    a, b, c, d = (x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)
    return shapely.MultiPolygon([shapely.Polygon([a, b, c]), shapely.Polygon([a, c, d])])


def _tiny_map():
    lanes = gpd.GeoDataFrame({"LaneID": [-1], "RoadID": ["1"], "Type": ["driving"]},
                             geometry=[_square(0, 0, 10, 4)])
    marks = gpd.GeoDataFrame({"RoadID": ["1"], "LaneID": [0], "Type": ["solid"]},
                             geometry=[_square(0, 1.94, 10, 2.06)])
    return {"Lane": lanes, "RoadMark": marks}


def test_marks_win_over_lanes_and_clutter_on_the_lane_stays_unknown():
    rng = np.random.default_rng(0)
    xy = rng.uniform([0.1, 0.1], [9.9, 3.9], size=(4000, 2))
    ground = np.column_stack([xy, rng.normal(0, 0.01, len(xy))])
    car = np.column_stack([rng.uniform(3, 5, 500), rng.uniform(0.5, 2.5, 500), rng.uniform(0.3, 1.5, 500)])
    scan = PointCloud(np.vstack([ground, car]))
    out = transfer_labels(scan, None, _tiny_map())
    label = out.dims["class_id"]
    on_mark = np.abs(ground[:, 1] - 2.0) < 0.06
    assert np.all(label[:len(ground)][on_mark] == 0)        # roadmark on top of the lane
    assert np.all(label[:len(ground)][~on_mark] == 11)      # driving lane elsewhere
    assert np.all(label[len(ground):] == -1)                # clutter above the lane: unknown
    assert out.dims["classification"][0] in (11, 64)        # catalog ASPRS codes
    assert out.dims["confidence"].dtype == np.float32 and out.dims["distance"].dtype == np.float32
    assert np.all(np.isnan(out.dims["distance"][len(ground):]))


def test_knn_baseline_votes_within_its_gate():
    synthetic = PointCloud(np.array([[0.0, 0, 0], [0.1, 0, 0], [0.2, 0, 0], [5, 5, 5]]),
                           {"class_id": np.array([8, 8, 4, 11], np.int16)})
    points = np.array([[0.1, 0.01, 0], [5, 5, 5.05], [20, 20, 20]])
    label, conf, dist = knn_labels(points, synthetic, k=3, max_distance=0.3)
    assert label.tolist() == [8, 11, -1]
    assert conf[0] == pytest.approx(2 / 3) and conf[1] == pytest.approx(1.0)
    assert dist[1] == pytest.approx(0.05) and np.isnan(dist[2])


def test_config_is_validated():
    with pytest.raises(InputError):
        TransferConfig(method="nearest")
    with pytest.raises(InputError):
        TransferConfig(max_distance=0)
    with pytest.raises(InputError, match="needs the synthetic"):
        transfer_labels(PointCloud(np.zeros((1, 3))), None, None)


@lru_cache(maxsize=1)
def _street():
    scene = street_scene(length=60.0, seed=5)
    synthetic = sample_synthetic(scene, density=50, seed=1)
    scan = simulate_scan(scene, density=150, noise=0.02, seed=2)
    return scene, synthetic, scan


def test_map_transfer_meets_the_goals_on_a_street_and_beats_knn():
    scene, synthetic, scan = _street()
    truth = scan.dims["truth"]
    mapped = sorted(set(np.unique(truth).tolist()) - {-1})
    out = transfer_labels(scan, synthetic, scene.layers)
    report = evaluate(truth, out.dims["class_id"], score_labels=mapped)
    assert report.accuracy >= 0.97
    assert report.miou >= 0.85  # roadmark IoU is bounded by 2 cm noise across 12 cm marks
    clutter = truth == -1
    assert (out.dims["class_id"][clutter] == -1).mean() >= 0.9
    by_id = {c.id: c for c in report.classes}
    assert by_id[4].iou > 0.95          # crowns bigger than the map's cylinder
    assert by_id[5].iou > 0.9           # street lamps (instance decision)
    assert by_id[0].iou > 0.9           # mark edges by intensity (0.77 by the overlay alone)
    baseline = transfer_labels(scan, synthetic, None)
    knn = evaluate(truth, baseline.dims["class_id"], score_labels=mapped)
    assert knn.miou < report.miou - 0.1
    assert {c.id: c for c in knn.classes}[4].iou < 0.5  # the plain join misses the crowns


def test_transform_maps_a_displaced_scan_back_to_the_map():
    scene, synthetic, scan = _street()
    moved = rigid_transform(1.0, (1.5, -1.0, 0.2), centre=scene.origin)
    displaced = PointCloud(apply_transform(scan.xyz, moved), scan.dims, scan.crs)
    direct = transfer_labels(scan, synthetic, scene.layers).dims["class_id"]
    via = transfer_labels(displaced, synthetic, scene.layers, TransferConfig(transform=moved))
    assert (via.dims["class_id"] == direct).mean() > 0.999
    np.testing.assert_array_equal(via.xyz, displaced.xyz)  # coordinates stay the scan's


def _mark_scan(shift: float, intensity: bool, n: int = 20000):
    """Ground points over _tiny_map's 0.12 m mark, seen 5 cm off the map (a registration
    error): bright where they really hit the paint, intensity falling with x (range)."""
    rng = np.random.default_rng(1)
    xy = rng.uniform([0.1, 1.0], [9.9, 3.0], size=(n, 2))
    on_paint = np.abs(xy[:, 1] - 2.0) <= 0.06
    level = 1000.0 / (1.0 + xy[:, 0] / 5.0)  # range falloff: no global threshold works
    value = np.where(on_paint, 5.0 * level, level) * rng.uniform(0.8, 1.2, n)
    xyz = np.column_stack([xy[:, 0], xy[:, 1] + shift, rng.normal(0, 0.01, n)])
    dims = {"intensity": value.astype(np.uint16)} if intensity else {}
    return PointCloud(xyz, dims), on_paint


def test_mark_edges_follow_the_paint_by_intensity():
    truth_shift = 0.05
    for use_intensity, min_iou, max_iou in ((False, 0.0, 0.45), (True, 0.9, 1.0)):
        scan, on_paint = _mark_scan(truth_shift, use_intensity)
        label = transfer_labels(scan, None, _tiny_map()).dims["class_id"]
        mark = label == 0
        iou = (mark & on_paint).sum() / (mark | on_paint).sum()
        assert min_iou <= iou <= max_iou, (use_intensity, iou)
        assert set(np.unique(label)) <= {0, 11}  # dark edge points go back to the lane
    # switched off in the config: the plain overlay again
    scan, on_paint = _mark_scan(truth_shift, True)
    off = transfer_labels(scan, None, _tiny_map(), TransferConfig(mark_intensity=False))
    mark = off.dims["class_id"] == 0
    assert (mark & on_paint).sum() / (mark | on_paint).sum() < 0.45


def test_mark_edges_keep_the_overlay_where_paint_is_not_brighter():
    scan, on_paint = _mark_scan(0.0, True)
    flat = PointCloud(scan.xyz, {"intensity": np.full(len(scan), 900, np.uint16)})
    a = transfer_labels(flat, None, _tiny_map()).dims["class_id"]
    b = transfer_labels(flat, None, _tiny_map(), TransferConfig(mark_intensity=False)).dims["class_id"]
    assert np.array_equal(a, b)


def _box(x0, y0, x1, y1, z0, z1):
    """Bottom and top faces of a box (what gives a mesh its footprint)."""
    bottom, top = _square(x0, y0, x1, y1, z0), _square(x0, y0, x1, y1, z1)
    return shapely.MultiPolygon(list(bottom.geoms) + list(top.geoms))


def test_the_post_under_a_sign_plate_is_the_pole():
    layers = _tiny_map()
    layers["RoadObject"] = gpd.GeoDataFrame({"Type": ["pole"], "Name": [""]},
                                            geometry=[_box(4.95, 3.45, 5.05, 3.55, 0.0, 2.6)])
    plate = shapely.MultiPolygon([shapely.Polygon([(5.06, 3.2, 2.0), (5.06, 3.8, 2.0), (5.06, 3.8, 2.6)]),
                                  shapely.Polygon([(5.06, 3.2, 2.0), (5.06, 3.8, 2.6), (5.06, 3.2, 2.6)])])
    layers["RoadSignal"] = gpd.GeoDataFrame({"Type": ["206"], "Name": [""], "Dynamic": ["no"]},
                                            geometry=[plate])
    rng = np.random.default_rng(2)
    z = rng.uniform(0.3, 1.95, 300)
    # the real post stands 0.1 m off the mapped one, right behind the plate
    post = np.column_stack([5.1 + rng.normal(0, 0.005, 300), 3.5 + rng.normal(0, 0.01, 300), z])
    face = np.column_stack([np.full(300, 5.07), rng.uniform(3.2, 3.8, 300), rng.uniform(2.05, 2.55, 300)])
    scan = PointCloud(np.vstack([post, face]))
    label = transfer_labels(scan, None, layers).dims["class_id"]
    assert (label[:300] == 9).mean() > 0.97   # the post below the plate: pole
    assert (label[300:] == 7).mean() > 0.95   # the plate: traffic sign
    # the pole's observed axis keeps the post's top even when the plate reaches 0.25 m down
    wide = transfer_labels(scan, None, layers, TransferConfig(signal_bottom_margin=0.25)).dims["class_id"]
    assert (wide[:300] == 9).mean() > 0.97
    # without a mapped pole the post carries the signal: it is the signal's (a mast)
    del layers["RoadObject"]
    alone = transfer_labels(scan, None, layers).dims["class_id"]
    assert (alone[:300] == 7).mean() > 0.95 and (alone[300:] == 7).mean() > 0.95


def _kerb_map(sidewalk_z: float):
    """A driving lane (y 0..4) beside a 0.3 m curb lane and a sidewalk (y 4.3..7)."""
    lanes = gpd.GeoDataFrame({"LaneID": [-1, -2, -3], "RoadID": ["1"] * 3,
                              "Type": ["driving", "curb", "sidewalk"]},
                             geometry=[_square(0, 0, 10, 4), _square(0, 4, 10, 4.3, sidewalk_z),
                                       _square(0, 4.3, 10, 7, sidewalk_z)])
    return {"Lane": lanes}


def _kerb_scan(rng, top: float, noise: float = 0.01):
    road = np.column_stack([rng.uniform(0.2, 9.8, 3000), rng.uniform(0.2, 3.9, 3000), np.zeros(3000)])
    face = np.column_stack([rng.uniform(0.2, 9.8, 600), np.full(600, 4.0), rng.uniform(0.05, top, 600)])
    kerb = np.column_stack([rng.uniform(0.2, 9.8, 3000), rng.uniform(4.02, 6.8, 3000), np.full(3000, top)])
    xyz = np.vstack([road, face, kerb])
    return xyz + rng.normal(0, noise, xyz.shape)


@pytest.mark.parametrize("mapped_z, edge_line", [(0.12, False), (0.0, False), (0.0, True)])
def test_the_kerb_face_belongs_to_the_raised_lane(mapped_z, edge_line):
    """The step's face, half of it in the road's polygon, is the kerb's; a sidewalk that the
    map draws level with the road (mapped_z 0) is still the sidewalk 12 cm up, also where
    the edge line's polygon, centred on the kerb line, reaches under it."""
    rng = np.random.default_rng(5)
    xyz = _kerb_scan(rng, 0.12)
    layers = _kerb_map(mapped_z)
    if edge_line:
        layers["RoadMark"] = gpd.GeoDataFrame({"RoadID": ["1"], "LaneID": [-1], "Type": ["solid"]},
                                              geometry=[_square(0, 3.9, 10, 4.1)])
    label = transfer_labels(PointCloud(xyz), None, layers).dims["class_id"]
    road, face, kerb = label[:3000], label[3000:3600], label[3600:]
    assert np.isin(road, (11, 0)).mean() > 0.99
    assert np.isin(face[xyz[3000:3600, 2] > 0.06], (22, 12)).mean() > 0.9   # curb or sidewalk, not road
    assert np.isin(kerb, (22, 12)).mean() > 0.99
    plain = transfer_labels(PointCloud(xyz), None, layers,
                            TransferConfig(step_min=1.0, raised_margin=0.0)).dims["class_id"]
    assert np.isin(plain[3000:3600][xyz[3000:3600, 2] > 0.06], (22, 12)).mean() < 0.7  # without the relief rules


def test_the_feet_of_what_stands_on_the_ground_are_not_ground():
    rng = np.random.default_rng(6)
    ground = np.column_stack([rng.uniform(0.1, 9.9, 4000), rng.uniform(0.1, 3.9, 4000), rng.normal(0, 0.01, 4000)])
    # a box standing on the lane, its lowest points 5-12 cm above the road
    side = np.column_stack([np.full(800, 5.0), rng.uniform(1, 2, 800), rng.uniform(0.05, 1.2, 800)])
    xyz = np.vstack([ground, side])
    label = transfer_labels(PointCloud(xyz), None, _tiny_map()).dims["class_id"]
    assert (label[4000:] == -1).all()
    assert np.isin(label[:4000], (0, 11)).mean() > 0.99


def test_a_kerb_high_barrier_off_the_mapped_ground_is_labelled():
    layers = _tiny_map()
    layers["RoadObject"] = gpd.GeoDataFrame({"Type": ["barrier"], "Name": [""]},
                                            geometry=[_box(0, 5, 10, 5.2, 0.0, 0.2)])
    rng = np.random.default_rng(7)
    top = np.column_stack([rng.uniform(0, 10, 500), rng.uniform(5.02, 5.18, 500), np.full(500, 0.2)])
    face = np.column_stack([rng.uniform(0, 10, 500), np.full(500, 5.0), rng.uniform(0.0, 0.2, 500)])
    # unmapped grass behind it (beyond foot_radius), undulating 15 cm about the mapped base
    grass = np.column_stack([rng.uniform(0, 10, 1000), rng.uniform(5.35, 7, 1000), np.zeros(1000)])
    grass[:, 2] = 0.15 * np.sin(grass[:, 0]) + rng.normal(0, 0.01, 1000)
    scan = PointCloud(np.vstack([top, face, grass]))
    label = transfer_labels(scan, None, layers).dims["class_id"]
    assert (label[:500] == 6).all()
    assert (label[500:1000][face[:, 2] > 0.06] == 6).mean() > 0.95   # 6 cm up is not the terrain
    # the terrain's own floor, not the mapped base, says how high the grass stands
    claimed = (label[1000:] != -1).mean()
    base_only = (transfer_labels(scan, None, layers, TransferConfig(terrain_window=0.0))
                 .dims["class_id"][1000:] != -1).mean()
    assert claimed < 0.02 and claimed < base_only / 2, (claimed, base_only)


def test_paint_wins_over_a_decal_which_wins_over_the_lane():
    # A flat obstacle (a rubber mat) over the whole lane, a crosswalk painted on it.
    objects = gpd.GeoDataFrame({"RoadID": ["1", "1"], "Type": ["obstacle", "crosswalk"], "Name": ["RubberMat", "zebra"]},
                               geometry=[_square(0, 0, 10, 4, 0.002), _square(4, 0, 6, 4, 0.004)])
    layers = {"Lane": _tiny_map()["Lane"], "RoadObject": objects}
    rng = np.random.default_rng(1)
    xy = rng.uniform([0.1, 0.1], [9.9, 3.9], size=(3000, 2))
    scan = PointCloud(np.column_stack([xy, rng.normal(0, 0.01, len(xy))]))
    label = transfer_labels(scan, None, layers).dims["class_id"]
    on_crosswalk = (xy[:, 0] > 4.05) & (xy[:, 0] < 5.95)
    assert np.all(label[on_crosswalk] == 16)
    assert np.all(label[(xy[:, 0] < 3.95) | (xy[:, 0] > 6.05)] == 2)  # obstacle, the mat's class


def test_an_oil_stain_over_road_and_sidewalk_is_the_surface_below():
    # RoadRunner's untyped "OilPath" decal, draped over a road and a 15 cm raised sidewalk.
    lanes = gpd.GeoDataFrame({"LaneID": [-1, 1], "RoadID": ["1", "1"], "Type": ["driving", "sidewalk"]},
                             geometry=[_square(0, 0, 10, 4), _square(0, 4, 10, 7, 0.15)])
    oil = gpd.GeoDataFrame({"RoadID": ["1"], "Type": ["-1"], "Name": ["OilPath01"]},
                           geometry=[_square(2, 1, 8, 6, 0.002)])
    rng = np.random.default_rng(2)
    xy = rng.uniform([0.1, 0.1], [9.9, 6.9], size=(3000, 2))
    on_sidewalk = xy[:, 1] > 4.0
    scan = PointCloud(np.column_stack([xy, np.where(on_sidewalk, 0.15, 0.0) + rng.normal(0, 0.01, len(xy))]))
    label = transfer_labels(scan, None, {"Lane": lanes, "RoadObject": oil}).dims["class_id"]
    sidewalk = load_catalog().by_name["sidewalk"].id
    away = np.abs(xy[:, 1] - 4.0) > 0.1  # the kerb line itself is either
    assert np.all(label[away & ~on_sidewalk] == 11) and np.all(label[away & on_sidewalk] == sidewalk)


def test_a_filler_lane_over_a_driving_lane_loses_to_it():
    # Junction exports lay type "none" lanes over the real ones, at the same height.
    lanes = gpd.GeoDataFrame({"LaneID": [-2, -1], "RoadID": ["2", "1"], "Type": ["none", "driving"]},
                             geometry=[_square(5, 0, 15, 4), _square(0, 0, 10, 4)])
    rng = np.random.default_rng(4)
    xy = rng.uniform([0.1, 0.1], [14.9, 3.9], size=(3000, 2))
    scan = PointCloud(np.column_stack([xy, rng.normal(0, 0.01, len(xy))]))
    label = transfer_labels(scan, None, {"Lane": lanes}).dims["class_id"]
    other = load_catalog().by_name["otherLane"].id
    assert np.all(label[xy[:, 0] < 9.95] == 11)     # the overlap included
    assert np.all(label[xy[:, 0] > 10.05] == other)  # the filler alone is what is there


def test_a_road_off_its_mapped_height_keeps_its_labels():
    # The real road rises to 18 cm above the map (long-wave height error); a car stands on it.
    lanes = gpd.GeoDataFrame({"LaneID": [-1], "RoadID": ["1"], "Type": ["driving"]},
                             geometry=[_square(0, 0, 40, 4)])
    rng = np.random.default_rng(3)
    xy = rng.uniform([0.1, 0.1], [39.9, 3.9], size=(8000, 2))
    lift = 0.18 * xy[:, 0] / 40.0
    road = np.column_stack([xy, lift + rng.normal(0, 0.01, len(xy))])
    car = np.column_stack([rng.uniform(30, 34, 400), rng.uniform(1, 3, 400), np.zeros(400)])
    car[:, 2] = 0.135 + rng.uniform(0.3, 1.4, 400)
    scan = PointCloud(np.vstack([road, car]))
    label = transfer_labels(scan, None, {"Lane": lanes}).dims["class_id"]
    assert (label[:len(road)] == 11).mean() > 0.99
    assert (label[len(road):] == -1).all()
    from_map = transfer_labels(scan, None, {"Lane": lanes}, TransferConfig(ground_window=0.0)).dims["class_id"]
    assert (from_map[:len(road)][lift > 0.14] == 11).mean() < 0.05  # measured from the map, the far end is lost
