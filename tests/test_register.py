"""Registration: recovery of a known transform, Open3D's figures, refusals, CRS handling."""

from __future__ import annotations

import warnings
from functools import lru_cache

import numpy as np
import pyproj
import pytest
from scipy.spatial import cKDTree

from conftest import SHARED
from hdgis.annotate.scene import rigid_transform, sample_synthetic, simulate_scan, street_scene
from hdgis.catalog import load_catalog
from hdgis.errors import HdgisWarning, InputError, OutputError, RegistrationError
from hdgis.lasio import PointCloud
from hdgis.register import (RegistrationConfig, alignment_figures, Stage, apply_transform, composed, harmonise_crs,
                            per_class_rmse, read_transform, register, rotation_angle_deg,
                            voxel_decimate, write_transform)

FAST = (Stage(1.0, 3.0, 30), Stage(0.5, 1.0, 30), Stage(0.25, 0.3, 30), Stage(0.15, 0.1, 60))


@lru_cache(maxsize=1)
def _scene():
    scene = street_scene(length=50.0, seed=3)
    synthetic = sample_synthetic(scene, density=40, seed=1)
    truth = rigid_transform(1.0, (1.4, -1.1, 0.25), centre=scene.origin + [25, 0, 0])
    scan = simulate_scan(scene, density=120, noise=0.02, transform=truth, seed=2)
    return scene, synthetic, scan, truth


@lru_cache(maxsize=1)
def _registered():
    scene, synthetic, scan, truth = _scene()
    return register(synthetic, scan, RegistrationConfig(schedule=FAST))


def _max_error(scene, estimate, truth) -> float:
    """Largest displacement error (m) over the corners of the scene's volume."""
    corners = scene.origin + np.array([[x, y, z] for x in (0, 50) for y in (-18, 20) for z in (0, 15)])
    error = np.linalg.inv(truth) @ estimate
    return float(np.abs(apply_transform(corners, error) - corners).max())


def test_recovers_a_metre_and_degree_misregistration_with_noise_and_clutter():
    scene, synthetic, scan, truth = _scene()
    result = _registered()
    assert result.converged
    assert _max_error(scene, result.transform, truth) < 0.02  # 2 cm anywhere in the scene
    assert rotation_angle_deg(np.linalg.inv(truth) @ result.transform) < 0.01
    # the honest noise measure: point-to-plane residual of the scan on the map's planes
    assert 0.015 < result.plane_rmse < 1.2 * 0.02
    # Open3D's inlier RMSE mixes in the sampling spacing: larger, but below the gate
    assert result.plane_rmse < result.inlier_rmse < 0.1
    # small_gicp's stages, the road-mark search, then the robust refinement as the final stage
    assert len(result.stages) == len(FAST) + 1
    assert result.stages[-2]["kind"].startswith("road-mark search")
    assert result.stages[-1]["kind"].startswith("robust refinement")
    assert result.stages[-1]["max_distance"] == FAST[-1].max_distance
    # most synthetic points in the scan's footprint are inliers (0.80 here; the rest are
    # roofs and back faces inside scanned cubes), far more than over the whole map
    assert result.overlap_fitness > 0.7 and result.overlap_fitness > 1.5 * result.fitness
    assert result.composed.split()[3] == f"{result.transform[0, 3]:.17g}"


def test_per_class_rmse_table():
    scene, synthetic, scan, truth = _scene()
    result = _registered()
    rows = per_class_rmse(result, synthetic.dims["class_id"], {8: "building", 11: "driving"})
    by_class = {r["class"]: r for r in rows}
    assert by_class[11]["name"] == "driving"
    assert by_class[11]["fitness"] > 0.8 and by_class[11]["rmse"] < 0.08
    assert by_class[8]["fitness"] < 0.6  # roofs and back faces are never scanned
    assert sum(r["points"] for r in rows) == len(result.source_index)


def test_fitness_and_rmse_follow_open3d_definitions():
    # 4 source points; the nearest targets lie 0, 0.03, 0.04 m away; the 4th has none within 0.1 m
    source = np.array([[0.0, 0, 0], [10, 0, 0], [0, 10, 0], [30, 30, 30]])
    target = np.array([[0.0, 0, 0], [10, 0.03, 0], [0, 10, 0.04], [50, 50, 50]])
    fitness, rmse, dist = alignment_figures(source, target, np.eye(4), 0.1)
    assert fitness == pytest.approx(3 / 4)  # inliers / SOURCE points
    assert rmse == pytest.approx(np.sqrt((0.0 + 0.03 ** 2 + 0.04 ** 2) / 3))
    assert np.isinf(dist[3])
    # the transform is applied to the source first
    shift = np.eye(4)
    shift[:3, 3] = [0, 0, 0.05]
    fitness, rmse, _ = alignment_figures(source, target, shift, 0.1)
    assert fitness == pytest.approx(3 / 4)
    assert rmse == pytest.approx(np.sqrt((0.05 ** 2 + 0.03 ** 2 + 0.05 ** 2 + 0.01 ** 2) / 3))


def test_register_reports_the_figures_of_its_final_stage():
    scene, synthetic, scan, truth = _scene()
    result = _registered()
    final = FAST[-1]
    keep = ~np.isin(synthetic.dims["class_id"], load_catalog().class_ids(RegistrationConfig().exclude_classes))
    src = synthetic.xyz[keep]
    origin = np.round((scan.xyz.min(axis=0) + scan.xyz.max(axis=0)) / 2.0)
    s = src[voxel_decimate(src - origin, final.voxel)]
    t = scan.xyz[voxel_decimate(scan.xyz - origin, final.voxel)]
    fitness, rmse, _ = alignment_figures(s, t, result.transform, final.max_distance)
    assert result.fitness == pytest.approx(fitness, abs=1e-6)
    assert result.inlier_rmse == pytest.approx(rmse, rel=1e-4)
    assert result.max_distance == final.max_distance


def test_no_overlap_is_refused_with_the_figures():
    scene, synthetic, scan, _ = _scene()
    far = PointCloud(scan.xyz + [5000.0, 0, 0], scan.dims, scan.crs)
    with pytest.raises(RegistrationError, match="do not overlap"):
        register(synthetic, far, RegistrationConfig(schedule=FAST))


def test_low_fitness_and_non_convergence_are_refused():
    scene, synthetic, scan, _ = _scene()
    with pytest.raises(RegistrationError, match=r"footprint 0\.\d+ is below the minimum 0\.99"):
        register(synthetic, scan, RegistrationConfig(schedule=FAST, min_fitness=0.99))
    with pytest.raises(RegistrationError, match="did not converge"):
        register(synthetic, scan, RegistrationConfig(schedule=(Stage(1.0, 3.0, 1),)))


def test_config_validation():
    with pytest.raises(InputError, match="method"):
        RegistrationConfig(method="ndt")
    with pytest.raises(InputError, match="4x4"):
        RegistrationConfig(init=np.eye(3))
    with pytest.raises(InputError, match="must be > 0"):
        RegistrationConfig(max_distance=-1.0)
    config = RegistrationConfig(max_distance=0.25, max_iterations=7)
    assert config.stages[-1].max_distance == 0.25 and config.stages[-1].max_iterations == 7


def test_crs_mismatch_is_reprojected_and_missing_crs_refused():
    utm32 = pyproj.CRS.from_epsg(25832)
    utm33 = pyproj.CRS.from_epsg(25833)
    xyz = np.array([[500000.0, 5800000.0, 50.0], [500100.0, 5800100.0, 51.0]])
    target = PointCloud(xyz, {}, utm32)
    to33 = pyproj.Transformer.from_crs(utm32, utm33, always_xy=True)
    x, y = to33.transform(xyz[:, 0], xyz[:, 1])
    source = PointCloud(np.column_stack([x, y, xyz[:, 2]]), {}, utm33)
    with pytest.warns(HdgisWarning, match="reprojecting"):
        moved, _ = harmonise_crs(source, target)
    np.testing.assert_allclose(moved.xyz, xyz, atol=1e-3)
    with pytest.raises(InputError, match="no CRS"):
        harmonise_crs(PointCloud(xyz), target)
    same, _ = harmonise_crs(PointCloud(xyz), target, assume_crs="EPSG:25832")
    assert same.crs.equals(utm32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        harmonise_crs(PointCloud(xyz, {}, utm32), target)  # same CRS: silent
        # a map's <geoReference> as PROJ parses it, beside a scan hdgis wrote as EPSG:25832
        bound = pyproj.CRS("+proj=utm +zone=32 +ellps=GRS80 +towgs84=0,0,0,0,0,0,0 +units=m +no_defs")
        as_is, _ = harmonise_crs(PointCloud(xyz, {}, bound), target)
    np.testing.assert_array_equal(as_is.xyz, xyz)
    assert as_is.crs.equals(utm32)


def test_voxel_decimate_keeps_one_real_point_per_voxel():
    xyz = np.array([[0.05, 0.05, 0.05], [0.06, 0.01, 0.02], [0.25, 0.0, 0.0], [500000.01, 0, 0]])
    keep = voxel_decimate(xyz, 0.1, origin=np.zeros(3))
    assert keep.tolist() == [0, 2, 3]


def test_transform_files_round_trip(tmp_path):
    matrix = rigid_transform(12.0, (1.0, 2.0, 3.0))
    path = write_transform(tmp_path / "t.json", matrix)
    np.testing.assert_allclose(read_transform(path), matrix)
    assert composed(matrix).count(" ") == 15
    (tmp_path / "pdal.json").write_text('{"composed": "%s"}' % composed(matrix))
    np.testing.assert_allclose(read_transform(tmp_path / "pdal.json"), matrix)
    (tmp_path / "bad.json").write_text('{"transform": [1, 2]}')
    with pytest.raises(InputError, match="no 4x4 transform"):
        read_transform(tmp_path / "bad.json")
    with pytest.raises(OutputError, match="exists"):
        write_transform(path, matrix)


def test_one_transform_reader_reads_explicit_keys_only(tmp_path):
    """register's and simulate's readers are one function; ``inverse`` is never the forward one."""
    import json

    from hdgis.simulate import read_transform as read_sidecar

    assert read_sidecar is read_transform
    matrix = rigid_transform(12.0, (1.0, 2.0, 3.0))
    inverse = np.linalg.inv(matrix)
    only_inverse = tmp_path / "inverse.json"
    only_inverse.write_text(json.dumps({"inverse": inverse.tolist(), "note": "scan -> true"}))
    with pytest.raises(InputError, match="holds only 'inverse', not the forward transform"):
        read_transform(only_inverse)
    # a sidecar: the forward ``matrix`` beside its ``inverse`` and a nested drawn part
    sidecar = tmp_path / "scan.transform.json"
    drawn = rigid_transform(1.0, (0.5, 0.0, 0.0))
    sidecar.write_text(json.dumps({"inverse": inverse.tolist(), "matrix": matrix.tolist(),
                                   "misregistration": {"matrix": drawn.tolist()}}))
    np.testing.assert_array_equal(read_transform(sidecar), matrix)
    np.testing.assert_array_equal(read_transform(sidecar, key="misregistration.matrix"), drawn)
    with pytest.raises(InputError, match="has no 'drift.matrix'"):
        read_transform(sidecar, key="drift.matrix")
    # a ``matrix`` that its ``inverse`` contradicts is refused, not trusted
    sidecar.write_text(json.dumps({"matrix": matrix.tolist(), "inverse": matrix.tolist()}))
    with pytest.raises(InputError, match="not inverses of each other"):
        read_transform(sidecar)
    # no key of the forward transform: refused, even if some other value is a 4x4
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"initial_guess": matrix.tolist()}))
    with pytest.raises(InputError, match="holds no 4x4 transform"):
        read_transform(other)


def test_figures_match_open3d_when_it_is_installed():
    o3d = pytest.importorskip("open3d")
    rng = np.random.default_rng(4)
    target = rng.uniform(0, 5, (3000, 3))
    source = target[:2000] + rng.normal(0, 0.03, (2000, 3))
    source = np.vstack([source, rng.uniform(20, 25, (500, 3))])  # no partner within the gate
    transform = rigid_transform(0.5, (0.01, -0.02, 0.0))
    ours = alignment_figures(source, target, transform, 0.08)[:2]
    theirs = o3d.pipelines.registration.evaluate_registration(
        o3d.geometry.PointCloud(o3d.utility.Vector3dVector(source)),
        o3d.geometry.PointCloud(o3d.utility.Vector3dVector(target)), 0.08, transform)
    assert ours[0] == pytest.approx(theirs.fitness, abs=1e-12)
    assert ours[1] == pytest.approx(theirs.inlier_rmse, rel=1e-9)


def test_road_marks_fix_the_along_street_position():
    from hdgis.register import _refine_on_marks

    scene, synthetic, scan, truth = _scene()
    origin = np.round((scan.xyz.min(axis=0) + scan.xyz.max(axis=0)) / 2.0)
    shift = np.eye(4)
    shift[:3, 3] = origin
    truth_c = np.linalg.inv(shift) @ truth @ shift
    slid = rigid_transform(0.05, (0.2, 0.05, 0.0)) @ truth_c  # 20 cm along the street: ICP's weak axis
    refined, info = _refine_on_marks(synthetic.xyz - origin, synthetic.dims["class_id"],
                                     scan.xyz - origin, scan.dims["intensity"].astype(float),
                                     slid, RegistrationConfig())
    assert info["applied"], info
    assert info["overlap_after"] > info["overlap_before"] + 0.05
    corners = np.array([[x, y, 0.0] for x in (-25, 25) for y in (-18, 20)])
    error = np.linalg.inv(truth_c) @ refined
    assert np.abs(apply_transform(corners, error) - corners)[:, :2].max() < 0.03
    dark = scan.dims["intensity"].astype(float) * 0 + 500  # no bright paint: nothing to fit
    assert _refine_on_marks(synthetic.xyz - origin, synthetic.dims["class_id"], scan.xyz - origin,
                            dark, slid, RegistrationConfig())[0] is None


@pytest.mark.shared
@pytest.mark.skipif(not (SHARED / "reference/pdal/scene_moving.las").exists(), reason="needs ../shared")
def test_recovers_the_pdal_reference_transform():
    """PDAL's filters.icp reached 5.7 mm / 0.0054 deg on these files in 34 s."""
    import json

    from hdgis.lasio import read_cloud

    folder = SHARED / "reference/pdal"
    moving = read_cloud(folder / "scene_moving.las")
    fixed = read_cloud(folder / "scene_fixed.las")
    truth = np.array(json.loads((folder / "truth_transform.json").read_text())["moving_from_candidates"])
    with pytest.warns(HdgisWarning, match="neither"):  # the reference files carry no CRS
        result = register(moving, fixed, RegistrationConfig())
    error = result.transform @ truth  # the registration undoes the displacement
    points = read_cloud(folder / "scene_candidates.las").xyz
    assert np.abs(apply_transform(points, error) - points).max() < 0.002
    assert rotation_angle_deg(error) < 0.001
    assert 0.015 < result.plane_rmse < 0.024  # the scene's 2 cm noise


def test_object_cap_gives_each_map_object_an_equal_say():
    from hdgis.register import _cap_per_object

    key = np.r_[np.full(50, -1), np.full(400, 3 << 32), np.full(7, (3 << 32) + 1), np.full(90, 5 << 32)]
    kept = _cap_per_object(key, 60)
    values, counts = np.unique(key[kept], return_counts=True)
    assert dict(zip(values.tolist(), counts.tolist())) == {-1: 50, 3 << 32: 60, (3 << 32) + 1: 7, 5 << 32: 60}
    assert np.array_equal(kept, _cap_per_object(key, 60))  # seeded: the same rows every run

    scene, synthetic, scan, truth = _scene()
    cls = np.asarray(synthetic.dims["class_id"])
    solid = ~np.isin(cls, (0, 1, 11, 12, 19, 20, 21, 22))
    # one "object" per class and 10 m of street (the street scene carries no feature ids)
    feature = cls * 100 + np.floor((synthetic.xyz[:, 0] - synthetic.xyz[:, 0].min()) / 10)
    dims = {**synthetic.dims, "layer_id": np.where(solid, 3, 4).astype(np.uint8),
            "feature_id": feature.astype(np.int32)}
    capped = register(PointCloud(synthetic.xyz, dims, synthetic.crs), scan,
                      RegistrationConfig(schedule=FAST, object_cap=100))
    plain = _registered()
    last_icp = len(FAST) - 2  # the last small_gicp stage (the final one is the refinement)
    assert capped.stages[last_icp]["source_points"] < plain.stages[last_icp]["source_points"]
    assert _max_error(scene, capped.transform, truth) < 0.02


# ---------------------------------------------------------------- a flat map: an open car park

def _in_marks(xy: np.ndarray, rects: np.ndarray) -> np.ndarray:
    """Points inside any axis-aligned rectangle (x0, y0, x1, y1)."""
    inside = np.zeros(len(xy), bool)
    for x0, y0, x1, y1 in rects:
        inside |= (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)
    return inside


@lru_cache(maxsize=1)
def _flat_scene():
    """A car park with no structure: asphalt, paint, 4 m tall parking-space boxes (as
    esmini's maps give them) that exist only in the map, parked cars only in the scan."""
    rng = np.random.default_rng(5)
    origin = np.array([600000.0, 5800000.0, 50.0])
    dashes = [(x, -0.075, x + 3.0, 0.075) for x in np.arange(2.0, 98.0, 9.0)]
    edges = [(0.0, y - 0.075, 100.0, y + 0.075) for y in (-7.0, 7.0)]
    stripes = [(60.0 + i, -6.0, 60.5 + i, -2.0) for i in range(0, 8, 1)]
    bays = [(x, 7.2, x + 0.12, 12.2) for x in np.arange(10.0, 40.0, 2.5)]
    stop = [(25.0, -7.0, 25.3, 0.0)]
    rects = np.array(dashes + edges + stripes + bays + stop)
    cls_of = np.r_[np.zeros(len(dashes) + len(edges), int), np.full(len(stripes), 16), np.zeros(len(bays) + 1, int)]

    def ground(n: int) -> np.ndarray:
        xy = rng.uniform([0, -12], [100, 14], (n, 2))
        return np.column_stack([xy, 0.002 * xy[:, 0]])  # a 0.2 % slope

    # map: lane samples (none under paint, as the synthesiser does), paint samples, boxes
    lane = ground(120_000)
    lane = lane[~_in_marks(lane[:, :2], rects)]
    paint_parts = []
    for (x0, y0, x1, y1), c in zip(rects, cls_of):
        n = max(20, int((x1 - x0) * (y1 - y0) * 400))
        xy = rng.uniform([x0, y0], [x1, y1], (n, 2))
        paint_parts.append((np.column_stack([xy, 0.002 * xy[:, 0]]), c))
    paint = np.vstack([p for p, _ in paint_parts])
    paint_cls = np.concatenate([np.full(len(p), c) for p, c in paint_parts])
    boxes = []
    for x in np.arange(10.0, 40.0, 2.5):  # 2.5 x 5 m spaces, 4 m high: walls and lid
        u = rng.uniform(0, 1, (1500, 2))
        face = rng.integers(0, 5, 1500)
        p = np.where(face[:, None] == 0, np.column_stack([x + 2.5 * u[:, 0], 7.2 + 5 * u[:, 1], np.full(1500, 4.0)]),
             np.where(face[:, None] == 1, np.column_stack([np.full(1500, x), 7.2 + 5 * u[:, 0], 4 * u[:, 1]]),
             np.where(face[:, None] == 2, np.column_stack([np.full(1500, x + 2.5), 7.2 + 5 * u[:, 0], 4 * u[:, 1]]),
             np.where(face[:, None] == 3, np.column_stack([x + 2.5 * u[:, 0], np.full(1500, 7.2), 4 * u[:, 1]]),
                      np.column_stack([x + 2.5 * u[:, 0], np.full(1500, 12.2), 4 * u[:, 1]])))))
        p[:, 2] += 0.002 * p[:, 0]
        boxes.append(p)
    boxes = np.vstack(boxes)
    synth_xyz = np.vstack([lane, paint, boxes]) + origin
    synth_cls = np.r_[np.full(len(lane), 11), paint_cls, np.full(len(boxes), 1)].astype(np.int16)
    utm = pyproj.CRS.from_epsg(25832)
    synthetic = PointCloud(synth_xyz, {"class_id": synth_cls}, utm)

    # scan: denser ground, bright paint, cars (unmapped), 2 cm noise, misregistered
    real = ground(400_000)
    on_paint = _in_marks(real[:, :2], rects)
    cars = []
    for x in (11.0, 16.0, 23.5, 31.0):
        u = rng.uniform(0, 1, (3000, 3))
        cars.append(np.column_stack([x + 0.2 + 2.0 * u[:, 0], 7.8 + 4.2 * u[:, 1], 0.3 + 1.2 * u[:, 2]]))
    cars = np.vstack(cars)
    xyz = np.vstack([real, cars])
    xyz += rng.normal(0, 0.02, xyz.shape)
    intensity = np.r_[np.where(on_paint, 12000.0, 2200.0), np.full(len(cars), 9000.0)]
    intensity = np.clip(rng.normal(intensity, 500.0), 0, 65535).astype(np.uint16)
    truth = rigid_transform(1.5, (1.8, -1.2, 0.2), centre=origin + [50, 0, 0])
    scan = PointCloud(apply_transform(xyz + origin, truth), {"intensity": intensity}, utm)
    return origin, synthetic, scan, truth


def test_a_flat_map_is_registered_on_its_road_marks():
    origin, synthetic, scan, truth = _flat_scene()
    result = register(synthetic, scan, RegistrationConfig(schedule=FAST))
    corners = origin + np.array([[x, y, 0.0] for x in (0, 100) for y in (-12, 14)])
    error = np.linalg.inv(truth) @ result.transform
    assert np.abs(apply_transform(corners, error) - corners).max() < 0.02
    assert rotation_angle_deg(error) < 0.01
    search = next(s for s in result.stages if s.get("kind", "").startswith("road-mark search"))
    assert search["search_best_score"] > search["search_start_score"]
    # the boxes' walls and lids (no scanner sees them) stay out: the height is right
    assert np.abs(apply_transform(corners, error) - corners)[:, 2].max() < 0.01


def test_a_flat_map_without_paint_in_the_scan_is_refused():
    origin, synthetic, scan, truth = _flat_scene()
    dark = PointCloud(scan.xyz, {"intensity": np.full(len(scan), 2000, np.uint16)}, scan.crs)
    with pytest.raises(RegistrationError, match="not constrained horizontally") as caught:
        register(synthetic, dark, RegistrationConfig(schedule=FAST))
    assert caught.value.result.stages[-1]["mark_pairs"] == 0  # the figures travel with the error


def test_fitness_is_checked_within_the_scan_footprint():
    """A survey of one street of a large map: Open3D's fitness is low by construction."""
    scene, synthetic, scan, truth = _scene()
    result = _registered()
    # the same map with a second, unscanned copy of the street 500 m away
    far = PointCloud(np.vstack([synthetic.xyz, synthetic.xyz + [500.0, 0, 0]]),
                     {k: np.r_[v, v] for k, v in synthetic.dims.items()}, synthetic.crs)
    bigger = register(far, scan, RegistrationConfig(schedule=FAST, min_fitness=0.6))
    assert bigger.fitness < 0.6 * result.fitness + 0.01  # halved: every far point is an outlier
    assert bigger.overlap_fitness == pytest.approx(result.overlap_fitness, abs=0.02)



def _marks_only_fit(bright: np.ndarray, marks: np.ndarray, start: np.ndarray) -> np.ndarray:
    """x, y and heading of the paint on the marks alone (Gauss-Newton on the kernel pairing)."""
    from scipy.spatial import cKDTree

    from hdgis.register.robust import _exp_se3, _mark_system_kernel

    tree = cKDTree(marks[:, :2])
    transform = start.copy()
    for _ in range(100):
        h, g, _pairs = _mark_system_kernel(bright, marks, tree, transform, 0.15, 0.05, 0.0, 0.0)
        h = h + np.diag([1.0, 1.0, 0.0, 0.0, 0.0, 1.0])  # roll, pitch, height: the ground's
        step = -np.linalg.solve(h, g)
        transform = _exp_se3(step) @ transform
        if np.linalg.norm(step) < 1e-9:
            break
    return transform


def test_kernel_mark_pairing_has_no_bias_and_pulls_back():
    # A sparsely sampled perfect map (about 80 samples / m², as a decimated synthetic
    # cloud has): lane lines along x, dashes, stop lines. Paint that samples exactly the
    # mapped marks must stay where it is (the kernel pairing is unbiased by construction;
    # the centroid pairing drifts 0.6 mm, 0.003 deg here), and come back from 5 cm along
    # the street, where only the dash ends and stop lines can tell.
    rng = np.random.default_rng(5)
    boxes = [(-30, 30, -3.56, -3.44), (-30, 30, 3.44, 3.56)]  # edge lines
    boxes += [(x0, x0 + 3.0, -0.06, 0.06) for x0 in range(-29, 28, 9)]  # dashes
    boxes += [(x0, x0 + 0.12, -3.4, -0.2) for x0 in (-24.0, -12.0, 6.0, 18.0)]  # stop lines
    parts = []
    for x0, x1, y0, y1 in boxes:
        n = rng.poisson(80.0 * (x1 - x0) * (y1 - y0))
        parts.append(np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n), np.zeros(n)]))
    marks = np.concatenate(parts)
    for shift in (0.0, 0.05):
        start = np.eye(4)
        start[0, 3] = shift
        fitted = _marks_only_fit(marks, marks, start)
        assert np.abs(fitted[:2, 3]).max() < 1e-4
        assert rotation_angle_deg(fitted) < 1e-4
    with pytest.raises(InputError, match="mark pairing"):
        RegistrationConfig(mark_pairing="nearest")


def test_one_big_object_off_the_map_does_not_pull_the_fit():
    from hdgis.register.robust import _robust_refine

    rng = np.random.default_rng(5)
    # ground: a 60 m x 20 m road; a 40 m wall facing x that the real world has 4 cm further
    # along x than the map; 20 poles (80 points each, all azimuths) where the map has them
    road = np.column_stack([rng.uniform(0, 60, 6000), rng.uniform(-10, 10, 6000), np.zeros(6000)])
    wall = np.column_stack([np.full(5000, 61.0), rng.uniform(-20, 20, 5000), rng.uniform(0, 8, 5000)])
    angle = rng.uniform(0, 2 * np.pi, (20, 80))
    centres = np.column_stack([rng.uniform(5, 55, 20), rng.choice([-9.0, 9.0], 20)])
    poles = np.column_stack([(centres[:, :1] + 0.1 * np.cos(angle)).ravel(),
                             (centres[:, 1:] + 0.1 * np.sin(angle)).ravel(), rng.uniform(0, 4, 1600)])
    source = np.vstack([road, wall, poles])
    normals = np.vstack([np.tile([0.0, 0, 1], (6000, 1)), np.tile([-1.0, 0, 0], (5000, 1)),
                         np.column_stack([np.cos(angle).ravel(), np.sin(angle).ravel(), np.zeros(1600)])])
    key = np.r_[np.full(6000, -1), np.zeros(5000), np.repeat(np.arange(1, 21), 80)].astype(np.int64)
    target = source + rng.normal(0, 0.01, source.shape)
    target[6000:11000, 0] += 0.04
    tree = cKDTree(target)
    errors = {}
    for balanced in (False, True):
        fit, _ = _robust_refine(source, normals, target, tree, np.eye(4),
                                object_key=key if balanced else None)
        errors[balanced] = abs(fit[0, 3])
    assert errors[False] > 0.02          # per point, the wall's 5,000 points decide
    assert errors[True] < 0.01           # one say each: the poles' agreement wins


def test_a_scan_without_intensity_contrast_has_no_paint():
    from hdgis.register.refine import _bright_ground

    rng = np.random.default_rng(6)
    ground = np.column_stack([rng.uniform(0, 40, 20000), rng.uniform(0, 20, 20000), rng.normal(0, 0.01, 20000)])
    assert not _bright_ground(ground, np.zeros(len(ground)), 0.05).any()  # every echo 0: no paint
    level = np.full(len(ground), 1000.0)
    level[ground[:, 1] < 0.15] = 6000.0  # a 15 cm line five times as bright: paint
    assert np.array_equal(_bright_ground(ground, level, 0.05), ground[:, 1] < 0.15)


def test_shuffled_intensity_is_no_paint_and_a_flat_map_is_refused():
    # The scan's own intensities permuted among its points (as an uncalibrated or
    # mis-assigned channel): the same bright tail, but scattered at random. Taken as
    # paint, those points were paired with the marks; now the scan is seen to show no
    # paint, and a map without vertical structure is refused rather than guessed.
    origin, synthetic, scan, truth = _flat_scene()
    level = np.random.default_rng(3).permutation(scan.dims["intensity"])
    shuffled = PointCloud(scan.xyz, {"intensity": level}, scan.crs)
    with pytest.raises(RegistrationError, match="not constrained horizontally") as caught:
        register(synthetic, shuffled, RegistrationConfig(schedule=FAST))
    search = next(s for s in caught.value.result.stages if s.get("kind", "").startswith("road-mark search"))
    assert "lie at random" in search["reason"] and abs(search["significance"]) < 5
    assert caught.value.result.stages[-1]["mark_pairs"] == 0


def test_objects_are_weighted_by_their_spread_estimated_from_the_scan():
    # 40 poles, each off the map by its own error (10 cm per axis), seen with 1 cm noise,
    # and one 4,000-point wall: the spread is measured from the residuals, and no object
    # counts for more than sigma^2 / tau^2 points, so the wall's own error cannot decide.
    from hdgis.register.shrinkage import shrink_objects

    rng = np.random.default_rng(11)
    turn = rng.uniform(0, 2 * np.pi, (40, 60))
    normal = np.vstack([np.column_stack([np.cos(turn).ravel(), np.sin(turn).ravel(), np.zeros(2400)]),
                        np.tile([1.0, 0, 0], (4000, 1))])
    offsets = np.vstack([rng.normal(0, 0.1, (40, 2)), [[0.1, 0.0]]])
    key = np.r_[np.repeat(np.arange(40), 60), np.full(4000, 40)]
    residual = np.einsum("ij,ij->i", normal[:, :2], offsets[key]) + rng.normal(0, 0.01, len(key))
    weight, info = shrink_objects(np.ones(len(key)), residual, normal, key)
    assert 0.07 < info["object_spread_m"] < 0.14
    assert info["object_noise_m"] == pytest.approx(0.01, rel=0.2)
    cap = (info["object_noise_m"] / info["object_spread_m"]) ** 2
    totals = np.bincount(key, weights=weight)
    assert totals.max() <= cap * 1.01 and totals[40] < 0.1  # the wall: a fraction of a point
    ground = np.r_[key[:10], -1]  # points of no object keep their weight
    assert shrink_objects(np.ones(11), np.zeros(11), np.tile([1.0, 0, 0], (11, 1)), ground)[0][-1] == 1.0


def test_objects_drawn_smaller_than_they_are_do_not_slide_the_fit():
    # Without paint, four light-like boxes (0.3 m deep, seen from both sides) are the only
    # surfaces facing x; the real ones are 4 cm larger per face than the map draws them.
    # A kernel on the raw residuals made the true pose unstable: the fit slid until one
    # face of each box matched (about 4 cm). Each object's dilation is now its own.
    from hdgis.register.robust import _robust_refine

    rng = np.random.default_rng(8)
    road = np.column_stack([rng.uniform(0, 40, 6000), rng.uniform(-8, 8, 6000), np.zeros(6000)])
    walls = np.column_stack([rng.uniform(0, 40, 4000), np.repeat([-8.0, 8.0], 2000), rng.uniform(0, 3, 4000)])
    faces, face_normals, keys = [], [], []
    for k, cx in enumerate((8.0, 16.0, 24.0, 32.0)):
        for side in (-1.0, 1.0):  # the faces towards and away from the x axis' origin
            y, z = rng.uniform(-0.15, 0.15, 150), rng.uniform(4.0, 4.8, 150)
            faces.append(np.column_stack([np.full(150, cx + side * 0.15), y, z]))
            face_normals.append(np.tile([side, 0.0, 0.0], (150, 1)))
            keys.append(np.full(150, k + 1))
    box = np.concatenate(faces)
    source = np.vstack([road, walls, box])
    normals = np.vstack([np.tile([0.0, 0, 1], (6000, 1)), np.column_stack([np.zeros(4000), np.ones(4000), np.zeros(4000)]),
                         np.concatenate(face_normals)])
    key = np.r_[np.full(6000, -1), np.repeat([0, 5], 2000), np.concatenate(keys)].astype(np.int64)
    target = source + rng.normal(0, 0.01, source.shape)
    target[10000:] += np.concatenate(face_normals) * 0.04  # every face 4 cm out
    fit, info = _robust_refine(source, normals, target, cKDTree(target), np.eye(4), object_key=key)
    assert abs(fit[0, 3]) < 0.005 and rotation_angle_deg(fit) < 0.005
    assert info["object_fit"] == "offset and dilation per object"
