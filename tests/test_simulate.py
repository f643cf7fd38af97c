"""The LiDAR scan simulator: realism properties, known misregistration, LAS output, CLI."""

from __future__ import annotations

import json

import geopandas as gpd
import numpy as np
import pandas as pd
import pytest
import shapely
from click.testing import CliRunner

from conftest import REFERENCE_XODR
from hdgis.cli.main import cli
from hdgis.errors import OutputError
from hdgis.lasio import read_cloud, write_cloud
from hdgis.simulate import SimulationConfig, georef, read_transform, run_simulation, simulate, transform_path, write_scan
from hdgis.simulate.materials import CLUTTER_PARTS, MATERIAL_ID, PART_ID, PARTS
from hdgis.simulate.survey import trajectory_drift

E0, N0 = 604_000.0, 5_792_000.0  # projected coordinates: float64 precision matters
LENGTH = 120.0
CRS = "EPSG:25832"


def _strip(x0: float, x1: float, y0: float, y1: float, z: float = 0.0, step: float = 4.0):
    """A lane surface as a MultiPolygon Z of triangles (the reference GPKGs' encoding)."""
    xs = np.arange(x0, x1 + 1e-9, step)
    tris = []
    for a, b in zip(xs[:-1], xs[1:]):
        p = [(a, y0, z), (b, y0, z), (b, y1, z), (a, y1, z)]
        tris += [shapely.Polygon([p[0], p[1], p[2]]), shapely.Polygon([p[0], p[2], p[3]])]
    return shapely.MultiPolygon(tris)


def _box(x0, x1, y0, y1, z0, z1):
    v = np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)])
    faces = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
             [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    return shapely.MultiPolygon([shapely.Polygon(v[f]) for f in faces])


def street_layers(building: bool = True) -> dict[str, gpd.GeoDataFrame]:
    """A straight 120 m street along +x: driving lanes +-1, a parking lane and sidewalk on the
    right (south), a sidewalk on the left, and a house behind the right sidewalk."""
    # lane id -> (inner y, outer y, type); lane 0 border is the reference line y = 0.
    lanes = {-1: (0.0, -3.5, "driving"), -2: (-3.5, -5.8, "parking"), -3: (-5.8, -8.3, "sidewalk"),
             1: (0.0, 3.5, "driving"), 2: (3.5, 6.0, "sidewalk")}
    xs = np.linspace(0, LENGTH, 61)

    def line(y):
        return shapely.LineString([(E0 + x, N0 + y, 0.0) for x in xs])

    border = [{"ID": 0, "RoadID": "1", "Type": "none", "Predecessor": 0, "Successor": 0, "geometry": line(0.0)}]
    lane_rows = []
    for lid, (yi, yo, typ) in lanes.items():
        border.append({"ID": lid, "RoadID": "1", "Type": typ, "Predecessor": 0, "Successor": 0, "geometry": line(yo)})
        lo, hi = sorted((yi, yo))
        lane_rows.append({"LaneID": lid, "RoadID": "1", "Type": typ, "Predecessor": 0, "Successor": 0,
                          "geometry": shapely.affinity.translate(_strip(0, LENGTH, lo, hi), E0, N0)})
    objects = []
    if building:
        objects.append({"ObjectID": "7", "RoadID": "1", "Type": "building", "Name": "house",
                        "geometry": shapely.affinity.translate(_box(10, 110, -16.0, -9.0, 0.0, 9.0), E0, N0)})
    ref = [{"ID": "1", "Length": LENGTH, "Junction": "-1", "geometry": line(0.0)}]
    make = lambda rows, cols: gpd.GeoDataFrame(rows, columns=cols + ["geometry"], geometry="geometry", crs=CRS)  # noqa: E731
    return {
        "ReferenceLine": make(ref, ["ID", "Length", "Junction"]),
        "LaneBorder": make(border, ["ID", "RoadID", "Type", "Predecessor", "Successor"]),
        "Lane": make(lane_rows, ["LaneID", "RoadID", "Type", "Predecessor", "Successor"]),
        "RoadObject": make(objects, ["ObjectID", "RoadID", "Type", "Name"]),
    }


BASE = SimulationConfig(lanes="right", misregistration=(0.0, 0.0), seed=3, terrain_margin=30.0,
                        horizontal_resolution=1.0)


@pytest.fixture(scope="module")
def street():
    return street_layers()


@pytest.fixture(scope="module")
def with_cars(street):
    return run_simulation(street, BASE)


@pytest.fixture(scope="module")
def without_cars(street):
    return run_simulation(street, BASE.replace(clutter_density=0.0))


def _parts(sim) -> np.ndarray:
    """What each echo hit (255 for mixed pixels, which hit nothing)."""
    tri = sim.returns.triangle
    return np.where(tri >= 0, sim.world.part[np.maximum(tri, 0)], 255)


def test_trajectory_follows_the_right_driving_lane(with_cars):
    (drive,) = with_cars.passes
    y = drive.xyz[:, 1] + with_cars.world.origin[1] - N0
    assert np.all(np.abs(y[10:-10] + 1.75) < 0.05)
    assert drive.length == pytest.approx(LENGTH, abs=1.0)


def test_density_falls_with_range(without_cars):
    sim = without_cars
    xyz = sim.returns.xyz + sim.world.origin
    ground = np.isin(_parts(sim), [PART_ID["lane"], PART_ID["terrain"]])
    inside = (xyz[:, 0] > E0 + 20) & (xyz[:, 0] < E0 + 100)
    offset = np.abs(xyz[:, 1] - (N0 - 1.75))
    sel = ground & inside & (xyz[:, 1] > N0 - 1.75)  # the open side, away from the house
    density = [np.count_nonzero(sel & (offset >= a) & (offset < b)) / (80.0 * (b - a))
               for a, b in ((4, 8), (10, 15), (18, 25))]
    assert density[0] > 1.5 * density[1] > 0
    assert density[1] > 1.5 * density[2] > 0


def test_parked_cars_cast_shadows_on_the_facade(with_cars, without_cars):
    world = with_cars.world
    cars = world.triangles[world.part == PART_ID["car"]] + world.origin
    cars = cars[cars[..., 1].mean(axis=1) < N0]  # the parking lane, between the road and the house
    assert len(cars), "the parking lane should hold parked cars"
    x = np.sort(cars[..., 0].mean(axis=1))
    centres = np.array([g.mean() for g in np.split(x, np.flatnonzero(np.diff(x) > 1.0) + 1)])

    def facade_behind_cars(sim):
        xyz = sim.returns.xyz + sim.world.origin
        # The lower façade, seen square-on (beam azimuth within 15 deg of the vehicle's right).
        front = ((sim.returns.class_id == 8) & (xyz[:, 1] > N0 - 9.6) & (xyz[:, 2] > 0.3) & (xyz[:, 2] < 0.9)
                 & (np.abs(sim.returns.scan_angle + 90) < 15))
        near = np.abs(xyz[front, 0][:, None] - centres[None, :]).min(axis=1) < 1.0
        return int(near.sum())

    seen_with, seen_without = facade_behind_cars(with_cars), facade_behind_cars(without_cars)
    assert seen_without > 500
    # Beams through the windows still reach it: shadows, not blackouts.
    assert seen_with < 0.5 * seen_without


def test_clutter_is_unknown_and_mapped_things_are_not(with_cars):
    parts = _parts(with_cars)
    truth = with_cars.cloud.dims["truth"]
    clutter = np.isin(parts, [PART_ID[p] for p in CLUTTER_PARTS])
    assert clutter.sum() > 1000
    assert np.all(truth[clutter] == -1)
    mapped = np.isin(parts, [PART_ID[p] for p in ("lane", "building", "curb")])
    assert np.all(truth[mapped] >= 0)
    assert set(np.unique(truth[parts == PART_ID["lane"]])) <= {11, 1, 12}
    # Classification holds the ASPRS code of the truth: 11 road surface, 6 building, 1 unassigned.
    cls = with_cars.cloud.dims["classification"]
    assert np.all(cls[truth == 11] == 11) and np.all(cls[truth == 8] == 6) and np.all(cls[truth == -1] == 1)


def test_curb_step_between_road_and_sidewalk(without_cars):
    sim = without_cars
    xyz = sim.returns.xyz + sim.world.origin
    truth = sim.returns.class_id
    mid = (xyz[:, 0] > E0 + 30) & (xyz[:, 0] < E0 + 90)
    sidewalk_z = np.median(xyz[mid & (truth == 12) & (xyz[:, 1] < N0 - 6.0), 2])
    parking_z = np.median(xyz[mid & (truth == 1), 2])
    assert sidewalk_z - parking_z == pytest.approx(0.12, abs=0.03)
    assert np.count_nonzero(_parts(sim) == PART_ID["curb"]) > 50


def test_noise_sigma_on_a_flat_road(street):
    config = BASE.replace(clutter_density=0.0, roughness=0.0, ground_drift=0.0, drift=0.0, angular_noise=0.0,
                          range_noise=0.02, max_length=60.0, terrain_margin=5.0)
    sim = run_simulation(street, config)
    r = sim.returns
    road = (r.class_id == 11) & (r.range < 20)
    z = r.xyz[road, 2]  # local frame: the road is the plane z = 0, the sensor 2 m above it
    dz = (z - config.sensor_height) / r.range[road]
    along_beam = z / dz
    assert road.sum() > 5000
    assert np.std(along_beam) == pytest.approx(0.02, rel=0.08)
    assert abs(np.mean(along_beam)) < 0.002


def test_misregistration_is_known_and_invertible(street, tmp_path):
    # Without drift the known error is the drawn misregistration alone.
    config = BASE.replace(misregistration=(1.5, 1.0), clutter_density=0.0, max_length=60.0, drift=0.0,
                          ground_drift=0.0, range_noise=0.005, angular_noise=0.0)
    sim = run_simulation(street, config)
    laz, sidecar = write_scan(tmp_path / "scan.laz", sim)
    assert sidecar == tmp_path / "scan.transform.json" == transform_path(laz)
    info = json.loads(sidecar.read_text())
    matrix = read_transform(sidecar)
    np.testing.assert_allclose(matrix @ np.asarray(info["inverse"]), np.eye(4), atol=1e-8)
    np.testing.assert_allclose(matrix, info["misregistration"]["matrix"], atol=1e-12)
    assert np.linalg.norm(info["misregistration"]["translation"]) == pytest.approx(1.5)
    assert abs(info["misregistration"]["rotation_deg"]["yaw"]) == pytest.approx(1.0)
    assert np.linalg.norm(info["translation"]) == pytest.approx(1.5)
    assert abs(info["rotation_deg"]["yaw"]) == pytest.approx(1.0)
    scan = read_cloud(laz)
    homogeneous = np.c_[scan.xyz, np.ones(len(scan))]
    restored = (homogeneous @ np.asarray(info["inverse"]).T)[:, :3]
    truth_xyz = sim.returns.xyz + sim.world.origin
    assert np.abs(scan.xyz - truth_xyz).max() > 1.0  # the error is really applied
    assert np.abs(restored - truth_xyz).max() < 0.002  # and undone (1 mm LAS quantisation)
    # Restored points lie on the surfaces they were measured on (within the range noise).
    on_surface = sim.returns.triangle >= 0
    restored = restored[on_surface]
    tri = sim.world.triangles[sim.returns.triangle[on_surface]] + sim.world.origin
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    distance = np.abs(np.einsum("ij,ij->i", restored - tri[:, 0], normal))
    assert np.median(distance) < 0.005 and np.quantile(distance, 0.99) < 0.03
    # The simulate() API returns the same matrix.
    _, again = simulate(street, config)
    np.testing.assert_allclose(again, matrix)


def test_observed_rigid_part_sees_what_the_surfaces_show():
    rng = np.random.default_rng(4)
    n = 3000
    road = np.column_stack([rng.uniform(-50, 50, (n, 2)), rng.normal(0, 0.02, n)])
    wall_x = np.column_stack([np.full(n, 55.0), rng.uniform(-50, 50, n), rng.uniform(0, 8, n)])
    wall_y = np.column_stack([rng.uniform(-50, 50, n), np.full(n, 55.0), rng.uniform(0, 8, n)])
    points = np.vstack([road, wall_x, wall_y]) + [604_000, 5_792_000, 70]
    normals = np.repeat(np.eye(3)[[2, 0, 1]], n, axis=0)
    motion = georef.rigid((0.03, -0.02, 0.01), 0.01, -0.02, 0.03, points.mean(axis=0))
    moved = points @ motion[:3, :3].T + motion[:3, 3]
    fitted = georef.observed_rigid_part(points, moved - points + rng.normal(0, 0.01, points.shape), normals)
    probe = np.c_[points, np.ones(len(points))]
    assert np.abs(probe @ (fitted - motion).T).max() < 0.002  # a motion every surface shows, under noise
    np.testing.assert_allclose(georef.decompose(fitted, points.mean(axis=0))[1], (0.01, -0.02, 0.03), atol=2e-3)
    # A lift of the road is a tilt; sliding along the road is shown by nothing there
    q = road - road.mean(axis=0)
    lift = np.zeros((n, 3))
    lift[:, 2] = 0.02 + 3e-4 * q[:, 0] - 5e-4 * q[:, 1]
    lift[:, 0] = 0.05
    alone = georef.observed_rigid_part(road, lift, normals[:n])
    shifted = np.c_[road, np.ones(n)] @ alone.T - np.c_[road, np.ones(n)]
    assert np.abs(shifted[:, 2] - lift[:, 2]).max() < 0.002 and np.abs(shifted[:, 0]).max() < 0.002
    # nor by a solid line's sides, which only show it across the line ...
    line = np.column_stack([np.linspace(-50, 50, 400), np.full(400, 1.0), np.zeros(400)])
    across = np.tile([0.0, 1.0, 0.0], (400, 1))
    sides = georef.observed_rigid_part(np.vstack([road, line]), np.vstack([lift, lift[:400]]),
                                       np.vstack([normals[:n], across]))
    assert abs((np.c_[road, np.ones(n)] @ sides.T)[:, 0] - road[:, 0]).max() < 0.002
    # ... but a dash's ends do
    ends = np.column_stack([np.arange(-48.0, 50, 9), np.full(11, 1.0), np.zeros(11)])
    dashes = georef.observed_rigid_part(np.vstack([road, line, ends]), np.vstack([lift, lift[:411]]),
                                        np.vstack([normals[:n], across, np.tile([1.0, 0, 0], (11, 1))]))
    assert abs((np.c_[road, np.ones(n)] @ dashes.T)[:, 0] - road[:, 0] - 0.05).max() < 0.002


def test_paint_outline_is_each_marks_rim():
    from hdgis.simulate.soup import outline_samples

    # two 3 m x 0.12 m dashes, two triangles each, and a stop line overlapping the second
    def rect(x0, x1, y0, y1):
        p = np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]], float)
        return np.stack([p[[0, 1, 2]], p[[0, 2, 3]]])

    tri = np.concatenate([rect(0, 3, 0, 0.12), rect(9, 12, 0, 0.12), rect(11, 11.5, -2, 2)])
    feature = np.array([0, 0, 1, 1, 2, 2])
    points, normal, length = outline_samples(tri, feature, step=0.05)
    assert length.sum() == pytest.approx(2 * 2 * (3 + 0.12) + 2 * (0.5 + 4))  # the diagonals are inside
    assert np.all(length <= 0.05 + 1e-12)
    np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 1.0)
    ends = np.isclose(np.abs(normal[:, 0]), 1.0)  # the rims across x: the dashes' ends, the stop line's sides
    assert length[ends].sum() == pytest.approx(4 * 0.12 + 2 * 4)
    on_dash_ends = ends & (np.abs(points[:, 1] - 0.06) < 0.07) & ~((points[:, 0] > 10.9) & (points[:, 0] < 11.6))
    np.testing.assert_allclose(np.sort(np.unique(np.round(points[on_dash_ends, 0], 6))), [0, 3, 9, 12])


def test_known_error_holds_the_tilt_of_the_road_height_drift(street):
    # Road-height drift alone: under the known error the scanned road has no tilt left
    # against the map's (flat, z = 0) road; under the drawn misregistration alone it has.
    config = BASE.replace(misregistration=(1.5, 1.0), clutter_density=0.0, max_length=100.0, drift=0.0,
                          ground_drift=0.08, roughness=0.0, range_noise=0.005)
    sim = run_simulation(street, config)
    road = sim.cloud.dims["truth"] == 11
    homogeneous = np.c_[sim.cloud.xyz[road], np.ones(int(road.sum()))]

    def plane(matrix):
        true = homogeneous @ np.linalg.inv(matrix).T
        design = np.c_[np.ones(len(true)), true[:, 0] - true[:, 0].mean(), true[:, 1] - true[:, 1].mean()]
        return np.linalg.lstsq(design, true[:, 2], rcond=None)[0]

    known = plane(sim.transform)
    drawn = plane(np.asarray(sim.transform_info["misregistration"]["matrix"]))
    assert np.degrees(np.abs(drawn[1:])).max() > 0.01  # the drift tilts this road measurably
    assert np.degrees(np.abs(known[1:])).max() < 0.1 * np.degrees(np.abs(drawn[1:])).max()
    assert abs(known[0]) < 0.005  # (the house's level faces are not lifted: they share the fit)


def test_known_error_holds_the_rigid_part_of_the_trajectory_drift(street):
    # Trajectory drift alone (no road-height drift): every echo's displacement is known.
    config = BASE.replace(misregistration=(1.5, 1.0), clutter_density=0.0, max_length=80.0, drift=0.1,
                          ground_drift=0.0)
    sim = run_simulation(street, config)
    info = sim.transform_info
    drift = np.linalg.inv(np.asarray(info["misregistration"]["matrix"])) @ sim.transform
    mapped = sim.returns.class_id >= 0
    local = sim.returns.xyz[mapped]
    normals = sim.world.normals()[sim.returns.triangle[mapped]]
    displacement = trajectory_drift(sim.passes, config, sim.returns.pass_id[mapped], sim.returns.gps_time[mapped])
    probe = np.c_[local, np.ones(len(local))]
    raw = georef.observed_rigid_part(local, displacement, normals)
    assert np.abs(probe @ (raw - np.eye(4)).T).max() > 0.01  # the drift shows a rigid part worth centimetres
    # What the drift part explains is gone: what the surfaces show of the rest is small
    world = local + sim.world.origin
    explained = world @ drift[:3, :3].T + drift[:3, 3] - world
    rest = georef.observed_rigid_part(local, displacement - explained, normals)
    # (not exactly none: the fit weighs surfaces by area, this check weighs echoes alike)
    assert np.abs(probe @ (rest - np.eye(4)).T).max() < 0.15 * np.abs(probe @ (raw - np.eye(4)).T).max()
    assert np.linalg.norm(info["drift"]["translation"]) > 0.01


def test_las_round_trip_is_identical(with_cars, tmp_path):
    sim = with_cars
    laz, _ = write_scan(tmp_path / "scan.laz", sim)
    back = read_cloud(laz)
    assert len(back) == len(sim.cloud)
    assert np.abs(back.xyz - sim.cloud.xyz).max() <= 0.0005 + 1e-9
    for name, values in sim.cloud.dims.items():
        np.testing.assert_array_equal(back.dims[name], values, err_msg=name)
    assert back.dims["truth"].dtype == np.int16
    assert back.crs is not None and back.crs.to_epsg() == 25832
    with pytest.raises(OutputError, match="exists"):
        write_scan(laz, sim)


def test_scan_attributes_are_plausible(with_cars):
    d = with_cars.cloud.dims
    assert np.all(np.diff(d["gps_time"]) >= 0)
    assert d["gps_time"][-1] - d["gps_time"][0] == pytest.approx(LENGTH / BASE.speed, rel=0.05)
    assert set(np.unique(d["user_data"])) <= set(range(BASE.beams))
    assert np.all(np.abs(d["scan_angle"].astype(int)) <= 30000)
    assert set(np.unique(d["point_source_id"])) == {1}
    assert np.all(d["return_number"] <= d["number_of_returns"])
    # Road paint does not exist here; asphalt is darker than the façade.
    asphalt = np.median(d["intensity"][d["truth"] == 11])
    facade = np.median(d["intensity"][d["truth"] == 8])
    assert facade > asphalt > 0


def test_same_seed_same_scan(street):
    config = BASE.replace(max_length=30.0, terrain_margin=5.0)
    a, _ = simulate(street, config)
    b, _ = simulate(street, config)
    c, _ = simulate(street, config.replace(seed=4))
    np.testing.assert_array_equal(a.xyz, b.xyz)
    np.testing.assert_array_equal(a.dims["truth"], b.dims["truth"])
    assert len(a) != len(c) or not np.array_equal(a.xyz, c.xyz)


def test_parallel_scan_is_the_same_scan(street):
    config = BASE.replace(max_length=60.0, terrain_margin=5.0, clutter_density=0.0)
    serial, _ = simulate(street, config)
    forked, _ = simulate(street, config.replace(workers=2))
    np.testing.assert_array_equal(serial.xyz, forked.xyz)
    np.testing.assert_array_equal(serial.dims["gps_time"], forked.dims["gps_time"])


def test_frame_order_lays_each_revolution_out_ring_by_ring(street, tmp_path):
    config = BASE.replace(max_length=60.0, terrain_margin=5.0)
    timed = run_simulation(street, config)
    framed = run_simulation(street, config.replace(point_order="frame"))
    a, b = timed.cloud, framed.cloud
    # the same points and the same known error, laid out differently
    np.testing.assert_array_equal(timed.transform, framed.transform)
    key_a = np.lexsort((a.dims["user_data"], a.dims["gps_time"]))
    key_b = np.lexsort((b.dims["user_data"], b.dims["gps_time"]))
    np.testing.assert_array_equal(a.xyz[key_a], b.xyz[key_b])
    np.testing.assert_array_equal(a.dims["truth"][key_a], b.dims["truth"][key_b])
    np.testing.assert_array_equal(framed.returns.gps_time, b.dims["gps_time"])  # returns follow the cloud
    np.testing.assert_array_equal(framed.returns.class_id, b.dims["truth"])
    # within a revolution, one channel's echoes after the other's, each in firing order
    t, ring = b.dims["gps_time"], b.dims["user_data"].astype(int)
    frame = np.floor((t - t.min()) * config.rotation_rate).astype(int)
    same_frame = np.diff(frame) == 0
    assert np.all(np.diff(ring)[same_frame] >= 0)
    same_ring = same_frame & (np.diff(ring) == 0)
    assert np.all(np.diff(t)[same_ring] >= 0)
    assert np.all(np.diff(frame) >= 0)
    # neighbours along a scan line: consecutive points are far closer than in firing order
    step_a = np.linalg.norm(np.diff(a.xyz, axis=0), axis=1)
    step_b = np.linalg.norm(np.diff(b.xyz, axis=0), axis=1)
    assert np.median(step_b) < 0.5 * np.median(step_a)
    write_cloud(tmp_path / "timed.laz", a)
    write_cloud(tmp_path / "framed.laz", b)
    assert (tmp_path / "framed.laz").stat().st_size < 0.9 * (tmp_path / "timed.laz").stat().st_size


def test_bad_settings_are_refused():
    from hdgis.errors import InputError

    with pytest.raises(InputError, match="beams"):
        SimulationConfig(beams=0)
    with pytest.raises(InputError, match="fov"):
        SimulationConfig(fov=(10.0, -10.0))
    with pytest.raises(InputError, match="lanes"):
        SimulationConfig(lanes="left")
    with pytest.raises(InputError, match="intensity_bits"):
        SimulationConfig(intensity_bits=20)
    with pytest.raises(InputError, match="point_order"):
        SimulationConfig(point_order="ring")


def test_an_8_bit_intensity_has_256_levels_over_the_16_bit_range():
    coarse = run_simulation(street_layers(), BASE.replace(max_length=30.0, intensity_bits=8)).returns.intensity
    fine = run_simulation(street_layers(), BASE.replace(max_length=30.0)).returns.intensity
    assert np.all(coarse % 257 == 0) and len(np.unique(fine)) > 1000
    np.testing.assert_allclose(coarse.astype(float), fine.astype(float), atol=129)  # the same echoes, rounded


def test_cli_writes_scan_and_transform(tmp_path):
    gpkg = tmp_path / "street.gpkg"
    for name, gdf in street_layers().items():
        gdf.to_file(gpkg, layer=name, driver="GPKG")
    out = tmp_path / "scan.laz"
    runner = CliRunner()
    args = ["simulate", str(gpkg), "-o", str(out), "--max-length", "30", "--seed", "1",
            "--misregistration", "1.0,0.5", "--clutter", "0.5", "--lanes", "right"]
    result = runner.invoke(cli, args)
    assert result.exit_code == 0, result.output
    assert out.exists() and transform_path(out).exists()
    assert "points" in result.output
    info = json.loads(transform_path(out).read_text())
    assert np.linalg.norm(info["misregistration"]["translation"]) == pytest.approx(1.0)
    assert np.linalg.norm(info["translation"]) == pytest.approx(1.0, abs=0.05)  # with the drift part
    again = runner.invoke(cli, args)
    assert again.exit_code == 1 and "exists" in again.output
    bad = runner.invoke(cli, args + ["--overwrite", "--beams", "0"])
    assert bad.exit_code == 2 and "beams" in bad.output
    missing = runner.invoke(cli, ["simulate", str(tmp_path / "nope.gpkg"), "-o", str(tmp_path / "x.laz")])
    assert missing.exit_code == 2 and "no such file" in missing.output
    assert not (tmp_path / "x.laz").exists()


@pytest.mark.skipif(not (REFERENCE_XODR / "esmini__parking_demo.gpkg").exists(), reason="../shared absent")
def test_real_map_trees_are_larger_than_the_map_and_return_twice():
    from hdgis.layers import triangles
    from hdgis.mapio import read_layers

    path = REFERENCE_XODR / "esmini__parking_demo.gpkg"
    sim = run_simulation(path, SimulationConfig(max_length=80.0, misregistration=(0.0, 0.0), terrain_margin=10.0))
    r = sim.returns
    tree = r.class_id == 4
    assert tree.sum() > 1000
    assert np.any(r.number_of_returns[tree] == 2) and np.any((r.return_number == 2) & (r.number_of_returns == 2))
    objects = read_layers(path, ["RoadObject"])["RoadObject"]
    tri, row = triangles(objects[objects["Type"] == "tree"])
    map_xy = tri.reshape(-1, 3)[:, :2]
    # Points of real crowns lie outside the map's tree solids (farther than 0.5 m from them).
    from scipy.spatial import cKDTree

    d, _ = cKDTree(map_xy).query((r.xyz[tree] + sim.world.origin)[:, :2])
    assert np.quantile(d, 0.5) > 0.5
    assert PARTS[int(np.bincount(sim.world.part[r.triangle[tree]]).argmax())] == "tree"


def test_mixed_pixels_float_off_surfaces_and_are_unknown(with_cars):
    r = with_cars.returns
    mixed = r.triangle < 0
    assert 0 < mixed.mean() < 0.05
    assert np.all(r.class_id[mixed] == -1)
    none = run_simulation(street_layers(), BASE.replace(mixed_pixels=0.0, max_length=30.0, terrain_margin=5.0))
    assert np.all(none.returns.triangle >= 0)


def test_a_filler_lane_under_a_driving_lane_is_not_what_the_beams_see():
    layers = street_layers(building=False)
    filler = {"LaneID": -9, "RoadID": "2", "Type": "none", "Predecessor": 0, "Successor": 0,
              "geometry": shapely.affinity.translate(_strip(20, 60, -3.5, 3.5), E0, N0)}
    layers["Lane"] = pd.concat([layers["Lane"], gpd.GeoDataFrame([filler], crs=CRS)], ignore_index=True)
    sim = run_simulation(layers, BASE.replace(clutter_density=0.0, max_length=80.0))
    local = sim.returns.xyz + sim.world.origin - [E0, N0, 0.0]
    overlap = (local[:, 0] > 21) & (local[:, 0] < 59) & (np.abs(local[:, 1]) < 3.3)
    assert overlap.sum() > 1000 and (sim.returns.class_id[overlap] == 11).mean() > 0.99


def test_a_flat_object_is_not_paint_and_a_crosswalk_on_it_is_seen():
    # A flat obstacle sheet (a rubber mat) over the right driving lane, a crosswalk painted
    # across it; an oil stain (a catalog surface treatment) on the left lane.
    layers = street_layers(building=False)
    mat = shapely.affinity.translate(_strip(20, 60, -3.4, -0.1, 0.001), E0, N0)
    zebra = shapely.affinity.translate(_strip(30, 34, -3.4, -0.1, 0.002), E0, N0)
    oil = shapely.affinity.translate(_strip(20, 60, 0.1, 3.4, 0.001), E0, N0)
    layers["RoadObject"] = gpd.GeoDataFrame(
        {"ObjectID": ["1", "2", "3"], "RoadID": ["1"] * 3, "Type": ["obstacle", "crosswalk", "-1"],
         "Name": ["RubberMat", "zebra", "OilPath01"]}, geometry=[mat, zebra, oil], crs=CRS)
    sim = run_simulation(layers, BASE.replace(clutter_density=0.0, max_length=80.0))
    world = sim.world
    flat = world.part == PART_ID["flat_object"]
    obstacle, crosswalk = 2, 16
    assert (world.material[flat & (world.class_id == obstacle)] == MATERIAL_ID["asphalt"]).all()
    assert (world.material[flat & (world.class_id == crosswalk)] == MATERIAL_ID["paint"]).all()
    # Beams over the crosswalk hit the paint, not the mat under it.
    local = sim.returns.xyz + world.origin - [E0, N0, 0.0]
    inside = (local[:, 0] > 30.3) & (local[:, 0] < 33.7) & (local[:, 1] > -3.1) & (local[:, 1] < -0.4)
    assert inside.sum() > 100
    assert (sim.returns.class_id[inside] == crosswalk).mean() > 0.95
    # The oil stain is the lane it lies on: no part of the world, driving in the truth.
    stained = (local[:, 0] > 21) & (local[:, 0] < 59) & (local[:, 1] > 0.4) & (local[:, 1] < 3.1)
    assert stained.sum() > 100 and (sim.returns.class_id[stained] == 11).mean() > 0.95
    assert not (flat & (world.class_id < -1)).any()
