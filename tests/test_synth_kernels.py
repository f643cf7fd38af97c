"""The fast paths of the sampler agree exactly with the plain definitions they replace."""

from __future__ import annotations

import geopandas as gpd
import numpy as np
import pytest

from hdgis.synth import SynthConfig, gaussian, sample, surface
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
    whole = gaussian.gaussian_chunk(tris, counts, 0, len(tris), np.random.default_rng(2), 0.4)
    index = TriangleIndex(tris[:40], cell=0.5)
    covered = index.covers(whole[0], 0.3)
    monkeypatch.setattr(gaussian, "_BLOCK", 777)
    monkeypatch.setattr(overlay, "_POINTS", 555)
    blocked = gaussian.gaussian_chunk(tris, counts, 0, len(tris), np.random.default_rng(2), 0.4)
    np.testing.assert_array_equal(whole[0], blocked[0])
    np.testing.assert_array_equal(whole[1], blocked[1])
    np.testing.assert_array_equal(covered, index.covers(whole[0], 0.3))
    assert covered.any()


def _gaussian_plain(tris, counts, rng, sigma):
    """The gaussian method as its definition reads: whole-array draws, no blocks, no shortcuts."""
    n = int(counts.sum())
    edges = np.roll(tris, -1, axis=1) - tris
    length = np.linalg.norm(edges, axis=2)
    eu = edges / length[:, :, None]
    w = np.roll(tris, -2, axis=1) - tris
    cu = np.einsum("mkj,mkj->mk", w, eu)
    vvec = w - cu[:, :, None] * eu
    height = np.linalg.norm(vvec, axis=2)
    ev = vvec / height[:, :, None]
    cumulative = np.cumsum(length, axis=1)
    pick, u, delta = rng.random(n), rng.random(n), rng.standard_normal(n)
    tri = np.repeat(np.arange(len(tris)), counts)
    pick = pick * cumulative[tri, 2]
    k = (pick > cumulative[tri, 0]).astype(int) + (pick > cumulative[tri, 1])
    base_len, c, h = length[tri, k], cu[tri, k], height[tri, k]
    u = u * base_len
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        left = np.where(c > 0, h * u / c, np.inf)
        right = np.where(base_len - c > 0, (base_len - u) * h / (base_len - c), np.inf)
    depth = np.clip(np.minimum(left, right), 0.0, h)
    delta = np.abs(delta) * sigma
    period = depth * 2.0
    no_room = ~(period > 0)
    r = np.fmod(delta, np.where(no_room, 1.0, period))
    r[no_room] = 0.0
    r = np.where(r > depth, period - r, r)
    points = tris[tri, k] + u[:, None] * eu[tri, k] + r[:, None] * ev[tri, k]
    return points, tri


@pytest.mark.parametrize("sigma", [0.05, 0.4, 50.0])
def test_gaussian_chunk_is_its_plain_definition(sigma, monkeypatch):
    # Random triangles, right triangles (an apex over an end of the base) and slivers,
    # in small cache blocks: the fast path's points are the definition's, bit for bit.
    rng = np.random.default_rng(11)
    right = np.array([[[0, 0, 0], [2, 0, 0], [0, 1, 0]], [[0, 0, 0], [10, 0, 0], [5, 0.01, 0]],
                      [[0, 0, 0], [3, 0, 0], [-1, 1, 0.5]]], float)
    tris = np.concatenate([_random_triangles(rng, 150), np.tile(right, (20, 1, 1))])
    ok, area = surface.valid_mask(tris)
    tris = tris[ok]
    counts = np.random.default_rng(3).multinomial(30000, area[ok] / area[ok].sum())
    monkeypatch.setattr(gaussian, "_BLOCK", 4096)
    fast_rng, plain_rng = np.random.default_rng(5), np.random.default_rng(5)
    fast = gaussian.gaussian_chunk(tris, counts, 0, len(tris), fast_rng, sigma)
    plain = _gaussian_plain(tris, counts, plain_rng, sigma)
    np.testing.assert_array_equal(fast[0], plain[0])
    np.testing.assert_array_equal(fast[1], plain[1])
    # The generator ends where the whole-array draws leave it.
    assert fast_rng.random() == plain_rng.random()
    # A bit generator that cannot be advanced takes the whole-array path: the same points.
    mt = gaussian.gaussian_chunk(tris, counts, 0, len(tris), np.random.Generator(np.random.MT19937(5)), sigma)
    np.testing.assert_array_equal(mt[0], _gaussian_plain(tris, counts, np.random.Generator(np.random.MT19937(5)),
                                                         sigma)[0])
