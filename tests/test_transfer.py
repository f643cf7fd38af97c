"""Label transfer: marks over lanes, clutter stays unknown, trees by containment, poles by instance."""

from __future__ import annotations

from functools import lru_cache

import geopandas as gpd
import numpy as np
import pytest
import shapely

from hdgis.annotate.scene import rigid_transform, sample_synthetic, simulate_scan, street_scene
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
