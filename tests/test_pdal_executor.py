"""hdgis.pdal's native executor: validation, overrides and each stage's semantics."""

from __future__ import annotations

import json
from pathlib import Path

import geopandas as gpd
import laspy
import numpy as np
import pyproj
import pytest
import shapely

from hdgis.errors import PipelineError
from hdgis.lasio import PointCloud, write_cloud
from hdgis.pdal import parse_matrix, run_pipeline, validate_pipeline
from hdgis.pdal.algorithms import NearestCache, icp, majority_vote, normals, umeyama
from hdgis.pdal.expr import parse_assignment, parse_expression, parse_range

UTM32 = pyproj.CRS.from_epsg(25832)


def _rotation_z(degrees: float) -> np.ndarray:
    a = np.radians(degrees)
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])


def _scene(n: int = 3000, seed: int = 0) -> np.ndarray:
    """A small street-like scene around UTM-sized coordinates: ground, two walls, a pole."""
    rng = np.random.default_rng(seed)
    ground = np.column_stack([rng.uniform(0, 30, n), rng.uniform(0, 20, n), rng.normal(0, 0.01, n)])
    wall1 = np.column_stack([rng.uniform(0, 30, n // 2), np.full(n // 2, 20.0), rng.uniform(0, 8, n // 2)])
    wall2 = np.column_stack([np.full(n // 2, 0.0), rng.uniform(0, 20, n // 2), rng.uniform(0, 6, n // 2)])
    t = rng.uniform(0, 2 * np.pi, n // 4)
    pole = np.column_stack([15 + 0.15 * np.cos(t), 10 + 0.15 * np.sin(t), rng.uniform(0, 5, n // 4)])
    return np.vstack([ground, wall1, wall2, pole]) + [600000.0, 5790000.0, 40.0]


def _write(path: Path, xyz: np.ndarray, crs=UTM32, **dims) -> Path:
    cloud = PointCloud(xyz, {k: np.asarray(v) for k, v in dims.items()}, crs)
    return write_cloud(path, cloud)


@pytest.fixture
def scene_las(tmp_path: Path) -> Path:
    xyz = _scene()
    classes = np.where(xyz[:, 2] < 40.1, 11, 6).astype(np.uint8)
    return _write(tmp_path / "scene.las", xyz, classification=classes,
                  intensity=np.arange(len(xyz)) % 1000, class_id=np.arange(len(xyz), dtype=np.int32) % 7)


def _pipeline(tmp_path: Path, stages: list) -> Path:
    path = tmp_path / "p.json"
    path.write_text(json.dumps(stages))
    return path


# --- validation before any work -------------------------------------------------

def test_unknown_stage_is_refused_by_name_before_any_output(tmp_path, scene_las):
    out = tmp_path / "out.las"
    spec = [str(scene_las), {"type": "filters.smrf"}, {"type": "writers.las", "filename": str(out)}]
    with pytest.raises(PipelineError, match=r"filters\.smrf.*not supported"):
        run_pipeline(spec, engine="native")
    assert not out.exists()


def test_unknown_option_is_refused_by_name(tmp_path, scene_las):
    out = tmp_path / "out.las"
    spec = [str(scene_las), {"type": "filters.voxelcenternearestneighbor", "cell": 1, "radius": 2},
            str(out)]
    with pytest.raises(PipelineError, match=r"unknown option 'radius' for filters\.voxelcenternearestneighbor"):
        run_pipeline(spec, engine="native")
    assert not out.exists()


def test_missing_input_file_is_refused_before_anything_runs(tmp_path, scene_las):
    first, second = tmp_path / "first.las", tmp_path / "second.las"
    spec = [str(scene_las), {"type": "writers.las", "filename": str(first)},
            {"type": "filters.neighborclassifier", "candidate": str(tmp_path / "nope.las"), "k": 1},
            {"type": "writers.las", "filename": str(second)}]
    with pytest.raises(PipelineError, match=r"candidate .*nope\.las: no such file"):
        run_pipeline(spec, engine="native")
    assert not first.exists() and not second.exists()
    with pytest.raises(PipelineError, match=r"missing\.las: no such file"):
        run_pipeline([str(tmp_path / "missing.las"), str(first)], engine="native")
    text = tmp_path / "notlas.las"
    text.write_text("hello")
    with pytest.raises(PipelineError, match=r"candidate .*notlas\.las: not a readable LAS"):
        run_pipeline(spec[:2] + [{"type": "filters.neighborclassifier", "candidate": str(text), "k": 1}], engine="native")
    assert not first.exists()


def test_bad_option_values_and_structure(tmp_path, scene_las):
    out = str(tmp_path / "o.las")
    cases = [
        ([str(scene_las), {"type": "filters.decimation", "step": "two"}, out], r"'step': expected an integer"),
        ([str(scene_las), {"type": "filters.transformation", "matrix": "1 0 0"}, out], r"16 values"),
        ([str(scene_las), {"type": "filters.assign", "value": "Classification == 2"}, out], r"Dimension = expression"),
        ([str(scene_las), {"type": "filters.normal", "refine": True}, out], r"'refine'.*only False"),
        ([str(scene_las), {"type": "writers.las", "filename": out, "extra_dims": "a=complex"}], r"extra_dims"),
        ([str(scene_las), {"type": "filters.icp", "inputs": ["nosuchtag"]}, out], r"'nosuchtag' is not the tag"),
        ([{"type": "readers.las", "filename": str(scene_las), "inputs": ["x"]}, out], r"reader .* takes no inputs"),
        ([str(scene_las), "out.txt"], r"cannot infer a writer"),
        ([str(scene_las), {"type": "writers.las"}], r"'filename' is required"),
        ([str(scene_las), {"type": "filters.neighborclassifier"}, out], r"'k' is required"),
        ([str(scene_las), {"type": "filters.reprojection", "out_srs": "EPSG:999999"}, out], r"out_srs"),
    ]
    for spec, message in cases:
        with pytest.raises(PipelineError, match=message):
            run_pipeline(spec, engine="native")
    assert not Path(out).exists()


def test_existing_output_needs_overwrite(tmp_path, scene_las):
    out = tmp_path / "o.las"
    out.write_bytes(b"precious")
    with pytest.raises(PipelineError, match="exists"):
        run_pipeline([str(scene_las), str(out)], engine="native")
    assert out.read_bytes() == b"precious"
    run_pipeline([str(scene_las), str(out)], engine="native", overwrite=True)
    assert len(laspy.read(out).points) == len(_scene())


def test_invalid_json_names_file_and_line(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('[\n  {"type": "readers.las",, }\n]')
    with pytest.raises(PipelineError, match=r"bad\.json:2:\d+: invalid JSON"):
        validate_pipeline(path)


# --- graph, implicit types, overrides ----------------------------------------------

def test_implicit_types_tags_and_inputs(tmp_path, scene_las):
    stages = validate_pipeline([str(scene_las), {"type": "filters.decimation", "step": 10},
                                {"filename": str(tmp_path / "o.laz")}])
    assert [s["type"] for s in stages] == ["readers.las", "filters.decimation", "writers.las"]
    assert stages[1]["inputs"] == ["readers_las1"] and stages[2]["inputs"] == ["filters_decimation1"]
    # Consecutive readers all feed the next filter.
    stages = validate_pipeline({"pipeline": [str(scene_las), str(scene_las), {"type": "filters.merge"}]})
    assert stages[2]["inputs"] == ["readers_las1", "readers_las2"]


def test_overrides_by_type_by_tag_and_from_argv(tmp_path, scene_las):
    spec = [{"type": "readers.las", "filename": "placeholder.las", "tag": "a"},
            {"type": "filters.decimation", "step": 1},
            {"type": "writers.las", "filename": "placeholder_out.las"}]
    out = tmp_path / "d.las"
    result = run_pipeline(spec, ["--readers.las.filename=" + str(scene_las),
                                 "--filters.decimation.step", "100",
                                 f"--writers.las.filename={out}"], engine="native")
    assert len(result.views[0]) == len(laspy.read(out).points) == -(-len(_scene()) // 100)
    # A tag override beats a type override whatever their order.
    result = run_pipeline(spec, {"stage.a.filename": str(scene_las), "readers.las.filename": "nope.las",
                                 "filters.decimation.step": "1000",
                                 "writers.las.filename": str(tmp_path / "e.las")}, engine="native")
    assert len(result.views[0]) == -(-len(_scene()) // 1000)
    with pytest.raises(PipelineError, match="no stage with tag 'zzz'"):
        run_pipeline(spec, {"zzz.filename": "x"}, engine="native")
    with pytest.raises(PipelineError, match="no stage with type filters.icp"):
        run_pipeline(spec, {"filters.icp.max_dist": "2"}, engine="native")


# --- writers.las --------------------------------------------------------------------

def test_writer_extra_dims_round_trip_and_defaults(tmp_path, scene_las):
    all_dims, listed, none = tmp_path / "all.las", tmp_path / "listed.las", tmp_path / "none.las"
    spec = [str(scene_las),
            {"type": "filters.assign", "value": ["confidence = Z / 100", "Classification = 2 WHERE Z < 40.05"]},
            {"type": "writers.las", "filename": str(all_dims), "extra_dims": "all", "tag": "w1"},
            {"type": "writers.las", "filename": str(listed), "extra_dims": "class_id=uint8, Confidence=float",
             "inputs": ["w1"], "tag": "w2"},
            {"type": "writers.las", "filename": str(none), "inputs": ["w2"]}]
    run_pipeline(spec, engine="native")
    source = laspy.read(scene_las)
    a, b, c = laspy.read(all_dims), laspy.read(listed), laspy.read(none)
    assert set(a.point_format.extra_dimension_names) == {"class_id", "confidence"}
    assert a["class_id"].dtype == np.int32 and a["confidence"].dtype == np.float64
    np.testing.assert_array_equal(a["class_id"], source["class_id"])
    np.testing.assert_allclose(a["confidence"], np.asarray(source.z) / 100, atol=1e-9)
    assert b["class_id"].dtype == np.uint8 and b["confidence"].dtype == np.float32
    assert list(c.point_format.extra_dimension_names) == []  # PDAL drops them by default
    # PDAL defaults: LAS 1.4, point format 7, scale 0.01, offset 0.
    assert (c.header.version.minor, c.header.point_format.id) == (4, 7)
    np.testing.assert_allclose(c.header.scales, 0.01)
    np.testing.assert_allclose(c.header.offsets, 0)
    assert c.header.parse_crs() == UTM32
    low = np.asarray(source.z) < 40.05
    assert np.all(np.asarray(a.classification)[low] == 2) and np.all(np.asarray(a.classification)[~low] != 2)


def test_writer_forward_scale_offset_auto_and_a_srs(tmp_path, scene_las):
    fwd, auto = tmp_path / "fwd.las", tmp_path / "auto.laz"
    run_pipeline([str(scene_las), {"type": "writers.las", "filename": str(fwd), "forward": "all"}], engine="native")
    source = laspy.read(scene_las)
    f = laspy.read(fwd)
    np.testing.assert_array_equal(f.header.scales, source.header.scales)
    np.testing.assert_array_equal(f.header.offsets, source.header.offsets)
    assert f.header.point_format.id == source.header.point_format.id == 6
    np.testing.assert_array_equal(np.asarray(f.X), np.asarray(source.X))  # lossless
    run_pipeline([str(scene_las), {"type": "writers.las", "filename": str(auto), "offset_x": "auto",
                                   "offset_y": "auto", "offset_z": "auto", "scale_x": "auto",
                                   "scale_y": 0.0001, "a_srs": "EPSG:4647"}], engine="native")
    z = laspy.read(auto)
    np.testing.assert_allclose(z.header.offsets, np.min(np.column_stack([source.x, source.y, source.z]), axis=0))
    assert z.header.scales[0] < 1e-7 and z.header.scales[1] == 0.0001
    assert z.header.parse_crs() == pyproj.CRS.from_epsg(4647)
    np.testing.assert_allclose(np.asarray(z.x), np.asarray(source.x), atol=1e-6)


# --- filters ------------------------------------------------------------------------

def test_expressions_and_ranges():
    get = {"Z": np.array([1.0, 2.0, 3.0]), "Classification": np.array([2, 5, 2])}.__getitem__
    e = parse_expression("(Classification == 2 && Z > 1.5) || !(Z < 2.5)")
    assert e.evaluate(get, 3).tolist() == [False, False, True]
    assert parse_expression("-Z * 2 + 10 / 4").evaluate(get, 3).tolist() == [0.5, -1.5, -3.5]
    a = parse_assignment("Intensity = Z * 100 where Classification != 5")
    assert a.dimension == "Intensity" and a.condition.evaluate(get, 3).tolist() == [True, False, True]
    assert parse_range("Classification![2:2]").passes(np.array([1, 2, 3])).tolist() == [True, False, True]
    assert parse_range("Z[:2)").passes(np.array([1.0, 2.0])).tolist() == [True, False]
    for bad in ("Z >", "Z == = 2", "Z $ 1", "(Z"):
        with pytest.raises(PipelineError):
            parse_expression(bad)


def test_assign_sequential_values_old_forms_and_unknown_dimension(tmp_path, scene_las):
    spec = [str(scene_las), {"type": "filters.assign", "value": ["X = 1", "X = 2 WHERE X > 10", "Intensity = Intensity + 1"]}]
    cloud = run_pipeline(spec, engine="native").views[0]
    source = laspy.read(scene_las)
    assert np.all(cloud.xyz[:, 0] == 1)  # the second statement sees the first's result
    np.testing.assert_array_equal(cloud.dims["intensity"], np.asarray(source.intensity) + 1)
    old = [str(scene_las), {"type": "filters.assign", "assignment": ["Classification[11:11]=3", "Classification[3:3]=4"],
                            "condition": "Z[40.1:]"}]
    cloud = run_pipeline(old, engine="native").views[0]
    classes, z = np.asarray(source.classification), np.asarray(source.z)
    # Ranges test the values as they were when the filter began; the condition gates all.
    expected = np.where((classes == 11) & (z >= 40.1), 3, classes)
    np.testing.assert_array_equal(cloud.dims["classification"], expected)
    with pytest.raises(PipelineError, match="dimension 'HeightAboveGround' does not exist"):
        run_pipeline([str(scene_las), {"type": "filters.assign", "value": "Classification = 1 WHERE HeightAboveGround < 2"}],
                     engine="native")


def test_merge_concatenates_and_fills_missing_dims(tmp_path, scene_las):
    other = _write(tmp_path / "other.las", _scene(500, seed=3))
    result = run_pipeline([str(scene_las), str(other), {"type": "filters.merge"}], engine="native")
    merged = result.views[0]
    assert len(result.views) == 1 and len(merged) == len(_scene()) + len(_scene(500, seed=3))
    assert np.all(merged.dims["class_id"][len(_scene()):] == 0)
    # Without merge the two views stay apart (PDAL: one view per reader).
    assert [len(v) for v in run_pipeline([str(scene_las), str(other), {"type": "filters.decimation"}],
                                         engine="native").views] == [len(_scene()), len(_scene(500, seed=3))]


def test_reprojection(tmp_path, scene_las):
    result = run_pipeline([str(scene_las), {"type": "filters.reprojection", "out_srs": "EPSG:4326"}], engine="native")
    cloud = result.views[0]
    lon, lat = pyproj.Transformer.from_crs(UTM32, "EPSG:4326", always_xy=True).transform(600000.0, 5790000.0)
    assert cloud.crs == pyproj.CRS.from_epsg(4326)
    assert abs(cloud.xyz[:, 0].min() - lon) < 1e-3 and abs(cloud.xyz[:, 1].min() - lat) < 1e-3
    nocrs = _write(tmp_path / "nocrs.las", _scene(200), crs=None)
    with pytest.raises(PipelineError, match="no SRS; set in_srs"):
        run_pipeline([str(nocrs), {"type": "filters.reprojection", "out_srs": "EPSG:4326"}], engine="native")
    ok = run_pipeline([str(nocrs), {"type": "filters.reprojection", "in_srs": "EPSG:25832", "out_srs": "EPSG:4326"}],
                      engine="native")
    assert abs(ok.views[0].xyz[:, 1].min() - lat) < 1e-3


def test_overlay_on_polygon_geopackage(tmp_path, scene_las):
    gpkg = tmp_path / "zones.gpkg"
    x0, y0 = 600000.0, 5790000.0
    frame = gpd.GeoDataFrame({"name": ["west", "east", "inner"], "cls": [2, 9, 17]},
                             geometry=[shapely.box(x0, y0, x0 + 15, y0 + 20), shapely.box(x0 + 15, y0, x0 + 30, y0 + 20),
                                       shapely.box(x0 + 20, y0 + 5, x0 + 25, y0 + 10)], crs=UTM32)
    frame.to_file(gpkg, layer="zones", driver="GPKG")
    spec = [str(scene_las), {"type": "filters.assign", "value": "Classification = 0"},
            {"type": "filters.overlay", "dimension": "Classification", "datasource": str(gpkg),
             "layer": "zones", "column": "cls"}]
    cloud = run_pipeline(spec, engine="native").views[0]
    x, y = cloud.xyz[:, 0] - x0, cloud.xyz[:, 1] - y0
    classes = cloud.dims["classification"]
    inner = (x > 20) & (x < 25) & (y > 5) & (y < 10)
    assert np.all(classes[inner] == 17)  # the later feature wins
    assert np.all(classes[(x > 0.01) & (x < 14.99) & (y > 0.01) & (y < 19.99)] == 2)
    assert np.all(classes[(x > 15.01) & (x < 29.99) & (y > 0.01) & (y < 19.99) & ~inner & (np.abs(x - 20) > 0.01)
                          & (np.abs(x - 25) > 0.01)] == 9)
    query = [str(scene_las), {"type": "filters.assign", "value": "Classification = 0"},
             {"type": "filters.overlay", "dimension": "Classification", "datasource": str(gpkg),
              "query": "SELECT cls, geom FROM zones WHERE name = 'east'", "column": "cls"}]
    classes = run_pipeline(query, engine="native").views[0].dims["classification"]
    assert set(np.unique(classes)) == {0, 9}
    with pytest.raises(PipelineError, match=r"column 'nope' is not in"):
        validate_pipeline([str(scene_las), {"type": "filters.overlay", "dimension": "Classification",
                                            "datasource": str(gpkg), "column": "nope"}])


def test_decimation_and_voxel_filters(tmp_path, scene_las):
    xyz = laspy.read(scene_las)
    n = len(xyz.points)
    decimated = run_pipeline([str(scene_las), {"type": "filters.decimation", "step": 7, "offset": 3, "limit": 500}],
                             engine="native").views[0]
    np.testing.assert_array_equal(decimated.dims["intensity"], np.asarray(xyz.intensity)[3:500:7])
    for stage in ("filters.voxelcenternearestneighbor", "filters.voxelcentroidnearestneighbor"):
        out = run_pipeline([str(scene_las), {"type": stage, "cell": 1.0}], engine="native").views[0]
        points = np.column_stack([xyz.x, xyz.y, xyz.z])
        voxels = np.unique(np.trunc((points - points.min(0)) / 1.0), axis=0)
        assert len(out) == len(voxels) < n
        kept = np.unique(np.trunc((out.xyz - points.min(0)) / 1.0), axis=0)
        assert len(kept) == len(voxels)  # one real point from each voxel
    center = run_pipeline([str(scene_las), {"type": "filters.voxeldownsize", "cell": 2.0}], engine="native").views[0]
    first = run_pipeline([str(scene_las), {"type": "filters.voxeldownsize", "cell": 2.0, "mode": "first"}],
                         engine="native").views[0]
    assert len(center) == len(first) < n
    origin = np.array([xyz.x[0], xyz.y[0], xyz.z[0]]) - 1.0
    np.testing.assert_allclose((center.xyz - origin) / 2.0 % 1.0, 0.5, atol=1e-6)


def test_transformation_and_invert(tmp_path, scene_las):
    matrix = "0 -1 0 1  1 0 0 2  0 0 1 3  0 0 0 1"
    source = laspy.read(scene_las)
    moved = run_pipeline([str(scene_las), {"type": "filters.transformation", "matrix": matrix}], engine="native").views[0]
    np.testing.assert_allclose(moved.xyz[:, 0], -np.asarray(source.y) + 1)
    np.testing.assert_allclose(moved.xyz[:, 1], np.asarray(source.x) + 2)
    back = run_pipeline([str(scene_las), {"type": "filters.transformation", "matrix": matrix},
                         {"type": "filters.transformation", "matrix": matrix, "invert": "true"}], engine="native").views[0]
    np.testing.assert_allclose(back.xyz, np.column_stack([source.x, source.y, source.z]), atol=1e-6)


def test_normals_on_a_plane_and_viewpoint():
    rng = np.random.default_rng(1)
    plane = np.column_stack([rng.uniform(0, 10, 500), rng.uniform(0, 10, 500), np.zeros(500)])
    normal, curvature = normals(plane, knn=8)
    np.testing.assert_allclose(normal[:, 2], 1.0, atol=1e-9)
    assert curvature.max() < 1e-12
    down, _ = normals(plane, knn=8, viewpoint=np.array([5.0, 5.0, -10.0]))
    np.testing.assert_allclose(down[:, 2], -1.0, atol=1e-9)


def test_normal_stage_writes_pdal_dimensions(tmp_path, scene_las):
    out = tmp_path / "n.las"
    cloud = run_pipeline([str(scene_las), {"type": "filters.normal", "knn": 10, "viewpoint": "POINT Z (600015 5790010 100)"},
                          {"type": "writers.las", "filename": str(out), "extra_dims": "all"}], engine="native").views[0]
    assert {"NormalX", "NormalY", "NormalZ", "Curvature"} <= set(cloud.dims)
    las = laspy.read(out)
    assert {"NormalX", "NormalY", "NormalZ", "Curvature"} <= set(las.point_format.extra_dimension_names)
    ground = cloud.xyz[:, 2] < 40.03
    assert np.median(cloud.dims["NormalZ"][ground]) > 0.99


def test_umeyama_and_icp_recover_a_known_motion():
    rng = np.random.default_rng(2)
    source = rng.normal(size=(200, 3))
    truth = np.eye(4)
    truth[:3, :3], truth[:3, 3] = _rotation_z(5), [0.3, -0.2, 0.1]
    target = source @ truth[:3, :3].T + truth[:3, 3]
    np.testing.assert_allclose(umeyama(source, target), truth, atol=1e-12)
    scaled = umeyama(source, 2 * target, with_scale=True)
    np.testing.assert_allclose(scaled[:3, :3], 2 * truth[:3, :3], atol=1e-12)
    fixed = _scene(4000, seed=5) - [600000.0, 5790000.0, 40.0]
    moving = (fixed - truth[:3, 3]) @ truth[:3, :3]  # truth maps moving onto fixed
    result = icp(fixed, moving, max_dist=2.0)
    assert result.converged and result.fitness < 0.01
    moved = moving @ result.composed[:3, :3].T + result.composed[:3, 3]
    assert np.abs(moved - fixed).max() < 0.02
    # init: PDAL 2.10 reads the 16 numbers column-major, in the frame demeaned by the
    # fixed centroid. Starting from the answer, ICP stops at once, still at the answer.
    centroid = fixed.mean(axis=0)
    pre, post = np.eye(4), np.eye(4)
    pre[:3, 3], post[:3, 3] = -centroid, centroid
    demeaned_truth = pre @ truth @ post  # maps demeaned moving onto demeaned fixed
    from hdgis.pdal.geometry_stages import _icp_init
    init = _icp_init(" ".join(f"{v:.17g}" for v in demeaned_truth.T.ravel()))
    started = icp(fixed, moving, max_dist=2.0, init=init)
    assert started.iterations <= 2
    np.testing.assert_allclose(started.composed, truth, atol=1e-6)


def test_nearest_cache_answers_exactly_what_the_tree_answers_as_points_move():
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(7)
    fixed = _scene(3000, seed=3) - [600000.0, 5790000.0, 40.0]
    tree = cKDTree(fixed)
    cache = NearestCache(fixed)
    points = fixed[rng.choice(len(fixed), 800)] + rng.normal(scale=0.3, size=(800, 3))
    points[:50] += 40.0  # far from everything: nearly equal candidates, little slack
    for size in (0.0, 1e-4, 0.003, 0.02, 0.2, 1e-6, 2.0, 0.01):  # ICP-like creeps and jumps
        step = rng.normal(scale=size, size=3)
        ahead = np.tile(step, (len(points), 1)) * 3.0
        points = points + step
        distance, index = cache.query(points, ahead)
        want_distance, want_index = tree.query(points)
        np.testing.assert_array_equal(index, want_index)
        np.testing.assert_array_equal(distance, want_distance)  # to the last bit


def test_icp_stage_metadata_and_view_count(tmp_path, scene_las):
    moved_in = tmp_path / "moving.las"
    source = laspy.read(scene_las)
    xyz = np.column_stack([source.x, source.y, source.z])
    shifted = xyz + [0.2, -0.1, 0.05]
    _write(moved_in, shifted, classification=np.asarray(source.classification))
    result = run_pipeline([{"type": "readers.las", "filename": str(scene_las), "tag": "fixed"},
                           {"type": "readers.las", "filename": str(moved_in), "tag": "moving"},
                           {"type": "filters.icp", "inputs": ["fixed", "moving"], "max_dist": 1}], engine="native")
    node = result.stage("filters.icp")
    assert set(node) == {"transform", "composed", "centroid", "converged", "fitness"}
    composed = parse_matrix(node["composed"])
    np.testing.assert_allclose(composed[:3, 3], [-0.2, 0.1, -0.05], atol=5e-3)
    np.testing.assert_allclose(parse_matrix(node["centroid"]).ravel(), xyz.mean(0), atol=1e-6)
    assert len(result.views) == 1 and np.abs(result.views[0].xyz - xyz).max() < 0.02
    with pytest.raises(PipelineError, match="two point view inputs"):
        run_pipeline([str(scene_las), {"type": "filters.icp"}], engine="native")


def test_majority_vote_ties_go_to_the_smallest_value():
    value, count = majority_vote(np.array([[5, 3, 5, 3], [7, 7, 7, 1], [9, 8, 7, 6]]))
    assert value.tolist() == [3, 7, 6] and count.tolist() == [2, 3, 1]


def test_neighborclassifier_candidate_domain_and_hdgis_cutoff(tmp_path):
    rng = np.random.default_rng(4)
    candidates = np.column_stack([rng.uniform(0, 10, 2000), rng.uniform(0, 10, 2000), np.zeros(2000)])
    labels = np.where(candidates[:, 0] < 5, 2, 6).astype(np.uint8)
    cand = _write(tmp_path / "cand.las", candidates, classification=labels)
    targets = np.vstack([np.column_stack([rng.uniform(0.5, 4.5, 300), rng.uniform(0, 10, 300), np.zeros(300)]),
                         np.column_stack([rng.uniform(5.5, 9.5, 300), rng.uniform(0, 10, 300), np.zeros(300)]),
                         [[5.0, 5.0, 30.0]]])  # far above everything: PDAL still labels it
    start = np.r_[np.zeros(300), np.ones(300), [0]].astype(np.uint8)
    scan = _write(tmp_path / "scan.las", targets, classification=start)
    spec = [str(scan), {"type": "filters.neighborclassifier", "candidate": str(cand), "k": 5}]
    joined = run_pipeline(spec, engine="native").views[0].dims["classification"]
    assert np.all(joined[:300] == 2) and np.all(joined[300:600] == 6) and joined[600] in (2, 6)
    only_zero = run_pipeline([str(scan), {"type": "filters.neighborclassifier", "candidate": str(cand), "k": 5,
                                          "domain": "Classification[0:0]"}], engine="native").views[0]
    assert np.all(only_zero.dims["classification"][300:600] == 1)  # outside the domain: untouched
    cut = run_pipeline([str(scan), {"type": "filters.neighborclassifier", "candidate": str(cand), "k": 5,
                                    "hdgis_max_distance": 1.0}], engine="auto").views[0]
    assert cut.dims["classification"][600] == 0 and np.all(cut.dims["classification"][:300] == 2)


# --- dimensions as PDAL converts them -------------------------------------------------

def test_scan_angle_rank_is_in_degrees_as_pdal_reads_it(tmp_path):
    """Point format 6 stores 0.006-degree steps; PDAL's ScanAngleRank is degrees."""
    xyz = _scene(300)
    raw = np.linspace(-30000, 30000, len(xyz)).round().astype(np.int16)  # -180..180 degrees
    source = _write(tmp_path / "angles.las", xyz, scan_angle=raw)
    out = tmp_path / "steep.las"
    pipeline = _pipeline(tmp_path, [str(source), {"type": "filters.assign",
                                                  "value": "UserData = 7 WHERE ScanAngleRank > 90"},
                                    str(out)])
    result = run_pipeline(pipeline, engine="native")
    steep = raw * 0.006 > 90
    marked = result.views[0].dims["user_data"] == 7
    assert int(marked.sum()) == int(steep.sum()) == 169  # in raw units 336 of 675 would pass
    assert int((raw > 90).sum()) == 336
    np.testing.assert_array_equal(marked, steep)
    np.testing.assert_allclose(result.views[0].dims["scan_angle"], raw * 0.006, atol=1e-4)
    # written back in the format's own 0.006-degree unit, exactly
    np.testing.assert_array_equal(np.asarray(laspy.read(out).scan_angle), raw)
    # to point format 3 (whole degrees in scan_angle_rank), rounded and clamped to int8
    legacy = tmp_path / "legacy.las"
    run_pipeline(_pipeline(tmp_path, [str(source), {"type": "writers.las", "filename": str(legacy),
                                                    "minor_version": 2, "dataformat_id": 3}]),
                 engine="native")
    np.testing.assert_array_equal(np.asarray(laspy.read(legacy).scan_angle_rank),
                                  np.clip(np.round(raw * 0.006), -128, 127))


def test_reader_srs_metadata_has_pdals_keys_with_a_crs(scene_las):
    from hdgis.pdal.las import read_las, srs_metadata

    _, metadata = read_las(scene_las)
    srs = metadata["srs"]
    assert set(srs) == set(srs_metadata(None)) and set(srs["units"]) == {"horizontal", "vertical"}
    assert srs["units"] == {"horizontal": "metre", "vertical": ""} and srs["vertical"] == ""
    assert srs["json"]["id"] == {"authority": "EPSG", "code": 25832} and not srs["isgeographic"]
    assert "+proj=utm" in srs["proj4"] and srs["wkt"] == metadata["spatialreference"]
