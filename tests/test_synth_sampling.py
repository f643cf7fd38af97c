"""The sampler: counts, evenness, on-triangle, marks over lanes, volumes, determinism."""

from __future__ import annotations

import warnings

import geopandas as gpd
import numpy as np
import pytest
import shapely
from scipy.spatial import cKDTree

from hdgis.catalog import load_catalog, parse_catalog
from hdgis.errors import HdgisWarning, InputError
from hdgis.layers import triangles
from hdgis.synth import LAYER_CODES, SAMPLING_METHODS, SynthConfig, sample, sample_layers, surface
from synth_helpers import CRS, box, small_map, strip, tin, tri_area

RNG = np.random.default_rng(12345)


def _random_triangles(n: int = 300) -> np.ndarray:
    """Triangles of all shapes and orientations, slivers included, in 3D."""
    a = RNG.uniform(-50, 50, (n, 3))
    tris = a[:, None, :] + RNG.normal(0, 2.0, (n, 3, 3))
    tris[: n // 10, 2] = tris[: n // 10, 0] + 0.02 * (tris[: n // 10, 1] - tris[: n // 10, 0]) \
        + RNG.normal(0, 0.05, (n // 10, 3))  # slivers
    return tris


@pytest.mark.parametrize("method", SAMPLING_METHODS)
def test_count_is_density_times_area(method):
    tris = _random_triangles()
    ok, area = surface.valid_mask(tris)
    points, index = surface.sample_triangles(tris[ok], area[ok], method, 40.0, np.random.default_rng(0))
    expected = 40.0 * area[ok].sum()
    assert abs(len(points) - expected) <= 0.01 * expected
    assert len(points) == round(expected)  # the rule is exact, not only within 1 %


@pytest.mark.parametrize("method", SAMPLING_METHODS)
def test_every_point_is_on_its_triangle(method):
    tris = _random_triangles() + np.array([500_000.0, 5_700_000.0, 40.0])  # UTM-sized
    ok, area = surface.valid_mask(tris)
    tris, area = tris[ok], area[ok]
    points, index = surface.sample_triangles(tris, area, method, 30.0, np.random.default_rng(1))
    assert surface.point_triangle_distance(points, tris[index]).max() < 1e-6


def _nn_cv(points: np.ndarray) -> float:
    distance, _ = cKDTree(points).query(points, k=2)
    return float(distance[:, 1].std() / distance[:, 1].mean())


def test_uniform_is_even_and_random_is_not():
    layers = {"Lane": gpd.GeoDataFrame({"Type": ["driving"]},
                                       geometry=[tin(strip(0, 60, 0, 3.5, step=1.5, slope=0.02))])}
    cv = {m: _nn_cv(sample_layers(layers, SynthConfig(sampling=m, density=50.0)).xyz)
          for m in ("uniform", "random")}
    assert cv["uniform"] < 0.5 * cv["random"], cv


def test_gaussian_is_denser_near_edges():
    tri = np.array([[[0, 0, 0], [10, 0, 0], [0, 10, 0]]], float)
    area = surface.areas(tri)
    near = {}
    for method in ("random", "gaussian"):
        p, _ = surface.sample_triangles(tri, area, method, 50.0, np.random.default_rng(2), sigma=0.3)
        edge_distance = np.minimum(np.minimum(p[:, 0], p[:, 1]), (10 - p[:, 0] - p[:, 1]) / np.sqrt(2))
        near[method] = float((edge_distance < 0.5).mean())
    assert near["gaussian"] > 2 * near["random"], near


def test_layer_counts_and_labels_of_a_small_map():
    layers = small_map()
    config = SynthConfig(density=30.0, volume_density=0.0)
    result = sample(layers, config)
    cloud, summary = result.cloud, result.summary
    catalog = load_catalog()
    for name in ("RoadMark", "RoadObject", "RoadSignal"):
        tris, _ = triangles(layers[name])
        count = int((cloud.dims["layer_id"] == LAYER_CODES[name]).sum())
        assert abs(count - 30.0 * tri_area(tris)) <= max(1, 0.01 * 30.0 * tri_area(tris))
    # Lanes: density x area, less the points removed under the mark.
    lane_tris, _ = triangles(layers["Lane"])
    lane = int((cloud.dims["layer_id"] == LAYER_CODES["Lane"]).sum())
    assert lane + summary.layers["Lane"].overlay_removed == round(30.0 * tri_area(lane_tris))
    assert summary.layers["Lane"].overlay_removed > 0
    names = {catalog.by_id[i].name for i in np.unique(cloud.dims["class_id"]).tolist()}
    assert names == {"driving", "sidewalk", "roadmark", "tree", "trafficSign"}
    np.testing.assert_array_equal(cloud.dims["classification"], catalog.asprs(cloud.dims["class_id"]))
    assert cloud.dims["class_id"].dtype == np.int16 and cloud.dims["feature_id"].dtype == np.int32
    assert cloud.crs is not None and cloud.crs.to_epsg() == 25832


def test_road_marks_win_over_lanes():
    layers = small_map()
    cloud = sample_layers(layers, SynthConfig(density=200.0, volume_density=0.0,
                                              layers=("Lane", "RoadMark")))
    mark_area = shapely.union_all(shapely.get_parts(layers["RoadMark"].geometry.values))
    inside = shapely.contains_xy(shapely.buffer(mark_area, -1e-6), cloud.xyz[:, 0], cloud.xyz[:, 1])
    roadmark = load_catalog().by_name["roadmark"].id
    assert inside.sum() > 100
    assert (cloud.dims["class_id"][inside] == roadmark).all()
    lane = cloud.dims["layer_id"] == LAYER_CODES["Lane"]
    assert not (lane & inside).any()


def test_overlay_keeps_a_lane_under_a_bridge():
    low = tin(strip(0, 10, 0, 3, step=1.0))
    high_mark = tin(strip(0, 10, 1, 2, z=6.0, step=1.0))
    layers = {"Lane": gpd.GeoDataFrame({"Type": ["driving"]}, geometry=[low]),
              "RoadMark": gpd.GeoDataFrame({"Type": ["solid"]}, geometry=[high_mark])}
    result = sample(layers, SynthConfig(density=20.0))
    assert result.summary.layers["Lane"].overlay_removed == 0
    assert result.summary.layers["Lane"].points == 600


def test_same_seed_same_cloud_other_seed_other_cloud():
    layers = small_map()
    for method in SAMPLING_METHODS:
        a = sample_layers(layers, SynthConfig(sampling=method, density=20.0, seed=3))
        b = sample_layers(layers, SynthConfig(sampling=method, density=20.0, seed=3))
        c = sample_layers(layers, SynthConfig(sampling=method, density=20.0, seed=4))
        np.testing.assert_array_equal(a.xyz, b.xyz)
        for name in a.dims:
            np.testing.assert_array_equal(a.dims[name], b.dims[name])
        assert len(a) != len(c) or not np.array_equal(a.xyz, c.xyz)


@pytest.mark.parametrize("method", SAMPLING_METHODS)
def test_volumetric_objects_are_filled_at_the_volume_density(method):
    tree = gpd.GeoDataFrame({"Type": ["tree"], "Name": [""]}, geometry=[tin(box(0, 0, 0, 2, 3, 4))])
    config = SynthConfig(sampling=method, density=10.0, volume_density=50.0, volume_surface=False)
    result = sample({"RoadObject": tree}, config)
    xyz = result.cloud.xyz
    assert len(xyz) == 50 * 24
    assert result.summary.layers["RoadObject"].volume == pytest.approx(24.0)
    assert (xyz.min(axis=0) >= -1e-9).all() and (xyz.max(axis=0) <= [2, 3, 4]).all()
    # Spread through the whole volume, not only near the surface.
    assert np.abs(xyz - [1, 1.5, 2]).max(axis=1).min() < 0.5
    # With its surface too: area x density more.
    both = sample({"RoadObject": tree}, SynthConfig(sampling=method, density=10.0, volume_density=50.0))
    assert len(both.cloud) == 50 * 24 + round(10.0 * 52.0)


def test_open_volumetric_mesh_keeps_its_surface_and_warns():
    open_box = box(0, 0, 0, 2, 2, 2)[:-2]  # one face missing
    tree = gpd.GeoDataFrame({"Type": ["tree"]}, geometry=[tin(open_box)])
    with pytest.warns(HdgisWarning, match="not closed"):
        result = sample({"RoadObject": tree}, SynthConfig(density=10.0))
    assert result.summary.layers["RoadObject"].open_volumes == 1
    assert len(result.cloud) == round(10.0 * tri_area(open_box))


def test_features_missing_from_the_catalog_warn_and_are_counted():
    toml = """
[[class]]
id = 11
name = "driving"
asprs = 11
color = "#505050"
[[rule]]
layer = "Lane"
type = "driving"
class = "driving"
"""
    catalog = parse_catalog(toml, "mini.toml")
    layers = small_map()
    with pytest.warns(HdgisWarning) as record:
        result = sample(layers, SynthConfig(density=10.0, volumetric_classes=(), overlay_classes=()),
                        catalog)
    messages = [str(w.message) for w in record]
    sign_tris = len(triangles(layers["RoadSignal"])[0])
    assert any("RoadSignal" in m and f"{sign_tris} triangles skipped" in m and "206" in m
               for m in messages), messages
    assert any("Lane" in m and "sidewalk" in m for m in messages), messages
    assert result.summary.layers["RoadSignal"].unmapped == sign_tris
    assert set(np.unique(result.cloud.dims["class_id"]).tolist()) == {11}


def test_unknown_class_names_in_the_config_are_input_errors():
    with pytest.raises(InputError, match="shrub"):
        sample(small_map(), SynthConfig(volumetric_classes=("shrub",)))


def test_degenerate_triangles_are_skipped_and_counted():
    good = strip(0, 4, 0, 2, step=1.0)
    flat = np.array([[[0, 0, 0], [1, 1, 0], [2, 2, 0]]], float)  # collinear: zero area
    nan = np.array([[[0, 0, 0], [1, 0, np.nan], [0, 1, 0]]], float)
    geoms = [tin(good), tin(flat), shapely.MultiPolygon([shapely.Polygon(nan[0])])]
    lanes = gpd.GeoDataFrame({"Type": ["driving"] * 3}, geometry=geoms)
    with pytest.warns(HdgisWarning, match="2 degenerate triangles"):
        result = sample({"Lane": lanes}, SynthConfig(density=25.0))
    assert result.summary.layers["Lane"].degenerate == 2
    assert len(result.cloud) == 200
    assert np.isfinite(result.cloud.xyz).all()
    assert "2 degenerate triangles skipped" in result.summary.table()


@pytest.mark.parametrize("density", [0, -1.0, float("nan")])
def test_density_must_be_positive(density):
    with pytest.raises(InputError, match="density"):
        SynthConfig(density=density)


def test_bad_config_values_are_input_errors():
    with pytest.raises(InputError, match="sampling"):
        SynthConfig(sampling="poisson")
    with pytest.raises(InputError, match="ReferenceLine"):
        SynthConfig(layers=("ReferenceLine",))
    with pytest.raises(InputError, match="sigma"):
        SynthConfig(gaussian_sigma=0.0)


def test_empty_and_absent_layers_give_an_empty_cloud():
    empty = gpd.GeoDataFrame({"Type": []}, geometry=gpd.GeoSeries([], crs=CRS))
    cloud = sample_layers({"Lane": empty})
    assert len(cloud) == 0 and set(cloud.dims) == {"classification", "class_id", "feature_id", "layer_id",
                                                     "synthetic", "return_number", "number_of_returns"}
    assert len(sample_layers({})) == 0


def test_no_python_warnings_on_a_clean_map():
    layers = small_map()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = sample(layers, SynthConfig(density=10.0))
    # a clean map is sampled, not silently skipped: no warning AND points on it
    assert len(result.cloud) > 0


@pytest.mark.parametrize("method", SAMPLING_METHODS)
def test_threads_do_not_change_the_cloud(method, monkeypatch):
    monkeypatch.setattr(surface, "CHUNK", 500)  # many chunks even on a small map
    layers = small_map()
    config = SynthConfig(sampling=method, density=40.0, seed=5)
    one = sample(layers, config, workers=1)
    for workers in (2, 3):
        many = sample(layers, config, workers=workers)
        np.testing.assert_array_equal(one.cloud.xyz, many.cloud.xyz)
        for name, values in one.cloud.dims.items():
            assert many.cloud.dims[name].dtype == values.dtype
            np.testing.assert_array_equal(values, many.cloud.dims[name])
        assert many.summary == one.summary


@pytest.mark.parametrize("workers", [1, 2])
def test_summary_counts_are_those_of_the_cloud(workers, monkeypatch):
    # The counts are summed chunk by chunk in the workers: they must be the cloud's own.
    monkeypatch.setattr(surface, "CHUNK", 500)
    result = sample(small_map(), SynthConfig(sampling="gaussian", density=40.0), workers=workers)
    cloud, summary = result.cloud, result.summary
    ids, counts = np.unique(cloud.dims["class_id"], return_counts=True)
    assert {c.class_id: c.points for c in summary.classes if c.points} == dict(zip(ids.tolist(), counts.tolist()))
    for name, st in summary.layers.items():
        assert st.points == int((cloud.dims["layer_id"] == LAYER_CODES[name]).sum())
    assert summary.points == len(cloud) and summary.layers["Lane"].overlay_removed > 0


def test_unpainted_marks_are_left_out():
    layers = small_map()
    marks = layers["RoadMark"].assign(Type=["none"])
    result = sample({"Lane": layers["Lane"], "RoadMark": marks}, SynthConfig(density=50.0))
    catalog = load_catalog()
    names = {catalog.by_id[i].name for i in np.unique(result.cloud.dims["class_id"]).tolist()}
    assert names == {"driving", "sidewalk"}
    assert result.summary.layers["RoadMark"].skipped == len(triangles(marks)[0])
    assert result.summary.layers["RoadMark"].unmapped == 0
    # The lane under the unpainted mark keeps all its points.
    assert result.summary.layers["Lane"].overlay_removed == 0
    assert result.summary.layers["Lane"].points == round(50.0 * tri_area(triangles(layers["Lane"])[0]))


def test_a_decal_is_left_out_and_the_lanes_below_keep_their_points():
    layers = small_map()
    oil = gpd.GeoDataFrame({"ObjectID": ["5"], "RoadID": ["1"], "Type": ["-1"], "Name": ["OilPath01"]},
                           geometry=[tin(strip(5, 15, -2.0, 2.0, z=0.002, step=2.0, slope=0.01))], crs=CRS)
    with warnings.catch_warnings():
        warnings.simplefilter("error", HdgisWarning)  # a surface rule is no unmapped feature
        result = sample({"Lane": layers["Lane"], "RoadObject": oil}, SynthConfig(density=50.0))
    st = result.summary.layers["RoadObject"]
    assert st.skipped == len(triangles(oil)[0]) and st.unmapped == 0 and st.points == 0
    catalog = load_catalog()
    names = {catalog.by_id[i].name for i in np.unique(result.cloud.dims["class_id"]).tolist()}
    assert names == {"driving", "sidewalk"}
    assert result.summary.layers["Lane"].points == round(50.0 * tri_area(triangles(layers["Lane"])[0]))


def test_a_tree_too_small_for_one_interior_point():
    tiny = gpd.GeoDataFrame({"Type": ["tree"]}, geometry=[tin(box(0, 0, 0, 0.1, 0.1, 0.1))])
    result = sample({"RoadObject": tiny}, SynthConfig(density=100.0, volume_density=50.0))
    assert len(result.cloud) == round(100.0 * 0.06)  # its surface only: 0.001 m³ x 50 rounds to 0
