"""The scanner's threads and split casts do not change the scan."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from hdgis.simulate import SimulationConfig, run_simulation
from hdgis.simulate import scanner

from test_simulate import street_layers


@pytest.fixture(scope="module")
def sim():
    config = SimulationConfig(beams=16, horizontal_resolution=1.0, clutter_density=0.5, seed=3)
    return run_simulation(street_layers(), config), config


def test_threads_give_the_same_scan(sim, monkeypatch):
    simulation, config = sim
    monkeypatch.setattr(scanner, "_MIN_CAST_PIECE", 1000)  # split even this small scan's casts
    monkeypatch.setattr(scanner, "_BATCH_RAYS", 20_000)  # several batches side by side
    one = scanner.scan(simulation.world, simulation.passes, config, threads=1)
    three = scanner.scan(simulation.world, simulation.passes, config, threads=3)
    assert one.rays == three.rays and len(one) > 1000
    for name in ("xyz", "class_id", "intensity", "gps_time", "scan_angle", "beam", "return_number",
                 "number_of_returns", "pass_id", "range", "triangle"):
        np.testing.assert_array_equal(getattr(one, name), getattr(three, name), err_msg=name)


def test_returns_are_in_time_order_with_second_returns_after_first(sim):
    returns = sim[0].returns
    assert (np.diff(returns.gps_time) >= 0).all()
    assert (returns.return_number == 2).any()
    # Within a firing time, first returns come before second ones.
    same = np.diff(returns.gps_time) == 0
    assert not ((returns.return_number[:-1] == 2) & (returns.return_number[1:] == 1) & same).any()


def test_split_cast_is_the_plain_cast(sim, monkeypatch):
    world = sim[0].world
    scene = world.scene()
    rng = np.random.default_rng(0)
    n = 5000
    origins = np.float32(world.triangles.reshape(-1, 3).mean(axis=0) + [0, 0, 2]) + rng.normal(0, 1, (n, 3))
    directions = rng.normal(0, 1, (n, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    far = np.full(n, 80.0)
    plain = scanner._cast(scene, origins, directions, far)
    monkeypatch.setattr(scanner, "_MIN_CAST_PIECE", 700)
    with ThreadPoolExecutor(3) as pool:
        split = scanner._cast(scene, origins, directions, far, (pool, 3))
    assert (plain[0] >= 0).sum() > 100
    np.testing.assert_array_equal(plain[0], split[0])
    np.testing.assert_array_equal(plain[1], split[1])


def test_world_fast_paths_are_their_plain_definitions():
    from hdgis.simulate import georef, shapes

    rng = np.random.default_rng(6)
    tri = rng.normal(0, 30, (500, 1, 3)) + rng.normal(0, 4, (500, 3, 3))
    tri[:3] = 0.0  # degenerate: normal (0, 0, 1)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n[length[:, 0] < 1e-12], length[length[:, 0] < 1e-12] = (0.0, 0.0, 1.0), 1.0
    np.testing.assert_array_equal(shapes.normals(tri), n / length)
    np.testing.assert_array_equal(shapes.normals(tri, np.float32), (n / length).astype(np.float32))
    # Subdividing only the new halves is splitting the whole list every round.
    extra = rng.integers(0, 9, len(tri))
    plain, plain_extra = tri, extra
    for _ in range(12):
        edges = np.stack([plain[:, 1] - plain[:, 0], plain[:, 2] - plain[:, 1], plain[:, 0] - plain[:, 2]], 1)
        lengths = np.linalg.norm(edges, axis=2)
        longest = lengths.argmax(axis=1)
        split = lengths[np.arange(len(plain)), longest] > 2.0
        if not split.any():
            break
        idx = (longest[split][:, None] + np.arange(3)) % 3
        t = np.take_along_axis(plain[split], idx[:, :, None], axis=1)
        m = (t[:, 0] + t[:, 1]) / 2
        plain = np.concatenate([plain[~split], np.stack([t[:, 0], m, t[:, 2]], 1), np.stack([m, t[:, 1], t[:, 2]], 1)])
        plain_extra = np.concatenate([plain_extra[~split], plain_extra[split], plain_extra[split]])
    fast, fast_extra = shapes.subdivide(tri, 2.0, extra)
    np.testing.assert_array_equal(fast, plain)
    np.testing.assert_array_equal(fast_extra, plain_extra)
    # A cylinder's frame from np.cross.
    p0, p1 = np.array([1.0, 2.0, 0.5]), np.array([1.3, 1.9, 4.0])
    w = (p1 - p0) / np.linalg.norm(p1 - p0)
    u = np.cross(w, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    angles = np.linspace(0, 2 * np.pi, 7, endpoint=False)
    ring = 0.2 * (np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v)
    side = shapes.cylinder(p0, p1, 0.2, 7, caps=False)
    np.testing.assert_array_equal(side[:7, 0], p0 + ring)
    np.testing.assert_array_equal(side[7:, 2], p1 + ring)
    # Leaves: unit directions, radial positions, centred corners, from the same draws.
    centres, radii = rng.normal(0, 3, (4, 3)), rng.uniform(0.5, 2, (4, 3))
    leaves = shapes.leaves(np.random.default_rng(1), centres, radii, 3000, size=0.3, shell=5.0)
    draw = np.random.default_rng(1)
    volume = np.prod(radii, axis=1)
    blob = draw.choice(4, size=3000, p=volume / volume.sum())
    direction = draw.normal(size=(3000, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    anchor = centres[blob] + direction * (draw.random(3000) ** (1 / 5.0))[:, None] * radii[blob]
    corners = draw.normal(0, 0.15, (3000, 3, 3))
    np.testing.assert_array_equal(leaves, anchor[:, None, :] + (corners - corners.mean(axis=1, keepdims=True)))
    # The georeferencing error, with the local origin added on the way.
    matrix = np.eye(4)
    matrix[:3, :3] += rng.normal(0, 0.01, (3, 3))
    matrix[:3, 3] = (1.5, -0.4, 0.1)
    local, origin = rng.normal(0, 50, (1000, 3)), np.array([604000.0, 5792000.0, 70.0])
    xyz = local + origin
    expected = np.column_stack([xyz[:, 0] * matrix[i, 0] + xyz[:, 1] * matrix[i, 1] + xyz[:, 2] * matrix[i, 2]
                                + matrix[i, 3] for i in range(3)])
    np.testing.assert_array_equal(georef.apply(matrix, xyz), expected)
    np.testing.assert_array_equal(georef.apply(matrix, local, origin), expected)


def test_raster_prefilter_is_the_tree_query():
    from scipy.spatial import cKDTree

    from hdgis.simulate.proximity import within_radius as _within

    rng = np.random.default_rng(8)
    data = np.cumsum(rng.normal(0, 2, (3000, 2)), axis=0)
    tree = cKDTree(data)
    for radius in (3.0, 41.0):
        points = rng.uniform(data.min(axis=0) - 50, data.max(axis=0) + 50, (40000, 2))
        angle = rng.uniform(0, 2 * np.pi, 5000)  # right at the radius of a tree point
        points[:5000] = data[rng.integers(0, len(data), 5000)] + radius * np.column_stack([np.cos(angle),
                                                                                        np.sin(angle)])
        expected = np.isfinite(tree.query(points, distance_upper_bound=radius)[0])
        assert 0 < expected.sum() < len(points)
        np.testing.assert_array_equal(_within(tree, points, radius), expected)
