"""The fast paths of the sampler agree exactly with the plain definitions they replace."""

from __future__ import annotations

import geopandas as gpd
import numpy as np
import pytest

from hdgis.synth import SynthConfig, sample, surface
from hdgis.synth.overlay import TriangleIndex
from hdgis.synth.volume import closed_bodies

from synth_helpers import box, strip, tin


def _random_triangles(rng: np.random.Generator, n: int, extent: float = 20.0) -> np.ndarray:
    centres = rng.uniform(0, extent, (n, 1, 3))
    return centres + rng.normal(0, 1.5, (n, 3, 3))


def test_random_points_are_the_square_root_formula():
    rng = np.random.default_rng(4)
    tris = _random_triangles(rng, 50)
    counts = rng.integers(0, 40, len(tris))
    points, index = surface._random_chunk(tris, counts, 0, len(tris), np.random.default_rng(9))
    # The definition, written plainly with the same draws.
    draw = np.random.default_rng(9)
    n = int(counts.sum())
    s = np.sqrt(draw.random(n, dtype=np.float32))
    r2 = draw.random(n, dtype=np.float32) * s
    t = tris[np.repeat(np.arange(len(tris)), counts)]
    expected = t[:, 0] + s[:, None] * (t[:, 1] - t[:, 0]) + r2[:, None] * (t[:, 2] - t[:, 1])
    np.testing.assert_array_equal(index, np.repeat(np.arange(len(tris)), counts))
    np.testing.assert_array_equal(points, expected)


@pytest.mark.parametrize("method", ["uniform", "random", "gaussian"])
def test_chunk_indices_point_at_their_own_triangles(method):
    rng = np.random.default_rng(5)
    tris = _random_triangles(rng, 300)
    ok, area = surface.valid_mask(tris)
    tris, area = tris[ok], area[ok]
    parts = list(surface.iter_samples(tris, area, method, 30.0, np.random.default_rng(1), chunk=400))
    assert len(parts) > 3
    points = np.concatenate([p for p, _ in parts])
    index = np.concatenate([i for _, i in parts])
    assert len(points) == round(30.0 * area.sum())
    assert surface.point_triangle_distance(points, tris[index]).max() < 1e-6


def test_bitmap_prefilter_matches_the_range_tests():
    rng = np.random.default_rng(6)
    tris = _random_triangles(rng, 80)
    tris[:, :, 2] = 0.01 * tris[:, :, 0]  # nearly flat, like marks
    points = np.column_stack([rng.uniform(-5, 30, 20000), rng.uniform(-5, 30, 20000), np.zeros(20000)])
    points[:, 2] = 0.01 * points[:, 0] + rng.normal(0, 0.03, len(points))
    points[:50] = np.nan  # not finite: covered by nothing
    points[50:60, 0] = 1e12  # far outside the grid
    fast = TriangleIndex(tris, cell=0.5)
    slow = TriangleIndex(tris, cell=0.5)
    slow.occupied = None  # the plain path: range tests, then a binary search
    assert fast.occupied is not None
    np.testing.assert_array_equal(fast.covers(points, 0.05), slow.covers(points, 0.05))
    assert fast.covers(points, 0.05).any() and not fast.covers(points[:60], 0.05).any()
    np.testing.assert_array_equal(fast.crossings_above(points), slow.crossings_above(points))


def test_crossings_of_a_lattice_are_those_of_its_nodes():
    rng = np.random.default_rng(7)
    body_tris = np.concatenate([box(0, 0, 0, 2, 3, 2), box(1, 1, 1, 2, 1, 3)])  # overlapping: counts 0..4
    index = TriangleIndex(body_tris, cell=0.3)
    xy = rng.uniform(-0.5, 3.5, (400, 2))
    xy[:10] = [[0.0, 0.0], [2.0, 3.0], [1.0, 1.0], [3.0, 2.0], [0.5, 0.0],
               [np.nan, 1.0], [1.0, 1.5], [2.0, 1.0], [1.5, 2.0], [0.0, 1.5]]  # edges, corners, NaN
    levels = np.arange(-0.25, 4.5, 0.25)
    grid = index.crossings_above_levels(xy, levels)
    nodes = np.column_stack([np.repeat(xy, len(levels), axis=0), np.tile(levels, len(xy))])
    np.testing.assert_array_equal(grid.reshape(-1), index.crossings_above(nodes))
    assert set(np.unique(grid).tolist()) >= {0, 1, 2}


def test_lattice_inside_test_matches_the_point_test():
    bodies, _ = closed_bodies(box(0, 0, 0, 2, 2, 3))
    body = bodies[0]
    axes = [np.arange(-0.3, 2.4, 0.2), np.arange(-0.1, 2.2, 0.3), np.arange(0.05, 3.2, 0.25)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    np.testing.assert_array_equal(body.contains_lattice(axes), body.contains(grid))
    empty = [axes[0], axes[1], np.zeros(0)]
    assert body.contains_lattice(empty).shape == (0,)


@pytest.mark.parametrize("workers", [1, 3])
def test_volumes_beyond_their_bound_still_fit(workers):
    # Two trees of one feature that overlap: their volumes add up to more than the
    # feature's bounding box, the bound the output is allocated for.
    crowns = np.concatenate([box(0, 0, 0, 2, 2, 2), box(0.01, 0, 0, 2, 2, 2)])
    trees = gpd.GeoDataFrame({"Type": ["tree"]}, geometry=[tin(crowns)])
    lanes = gpd.GeoDataFrame({"Type": ["driving"]}, geometry=[tin(strip(-10, 10, -10, -5))])
    config = SynthConfig(density=10.0, volume_density=100.0)
    result = sample({"Lane": lanes, "RoadObject": trees}, config, workers=workers)
    cloud = result.cloud
    volume_points = 2 * round(100.0 * 8.0)
    assert len(cloud) == round(10.0 * 100.0) + round(10.0 * 2 * 24.0) + volume_points
    assert result.summary.layers["RoadObject"].volume == pytest.approx(16.0)
    assert np.isfinite(cloud.xyz).all()
    # Lane points first, volume points last, each where it belongs.
    lane = cloud.dims["layer_id"] == cloud.dims["layer_id"][0]
    assert lane[:1000].all() and (cloud.xyz[:1000, 1] <= -5).all()
    inside = cloud.xyz[-volume_points:]
    assert (inside >= -1e-9).all() and (inside <= 2.01 + 1e-9).all()


def test_cache_blocks_do_not_change_the_points(monkeypatch):
    from hdgis.synth import overlay

    rng = np.random.default_rng(8)
    tris = _random_triangles(rng, 200)
    ok, area = surface.valid_mask(tris)
    tris, area = tris[ok], area[ok]
    counts = np.random.default_rng(1).multinomial(20000, area / area.sum())
    whole = surface._gaussian_chunk(tris, counts, 0, len(tris), np.random.default_rng(2), 0.4)
    index = TriangleIndex(tris[:40], cell=0.5)
    covered = index.covers(whole[0], 0.3)
    monkeypatch.setattr(surface, "_BLOCK", 777)
    monkeypatch.setattr(overlay, "_POINTS", 555)
    blocked = surface._gaussian_chunk(tris, counts, 0, len(tris), np.random.default_rng(2), 0.4)
    np.testing.assert_array_equal(whole[0], blocked[0])
    np.testing.assert_array_equal(whole[1], blocked[1])
    np.testing.assert_array_equal(covered, index.covers(whole[0], 0.3))
    assert covered.any()
