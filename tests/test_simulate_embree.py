"""Scenes filled by numpy through Embree's C API cast exactly as embreex's own TriangleMesh."""

from __future__ import annotations

import numpy as np
from embreex import mesh_construction, rtcore_scene

from hdgis.simulate import embree


def _soup(n: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return (rng.random((n, 1, 3)) * 50 + rng.random((n, 3, 3))).astype(np.float32)


def _rays(n: int, seed: int = 2) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (rng.random((n, 3)) * 50).astype(np.float32), rng.standard_normal((n, 3)).astype(np.float32)


def test_the_fast_path_is_taken_and_casts_as_trianglemesh_bit_for_bit():
    assert embree._api() is not None  # the layout checks pass with the embreex installed
    tri = _soup(20_000)
    reference = rtcore_scene.EmbreeScene()
    mesh_construction.TriangleMesh(reference, tri)
    origins, directions = _rays(20_000)
    expected = reference.run(origins, directions, dists=np.full(len(origins), 30, np.float32), output=1)
    got = embree.triangle_scene(tri).run(origins, directions, dists=np.full(len(origins), 30, np.float32),
                                         output=1)
    assert (expected["primID"] >= 0).sum() > 1000  # enough hits to compare
    for key in ("primID", "geomID", "tfar", "u", "v", "Ng"):
        np.testing.assert_array_equal(got[key], expected[key], err_msg=key)


def test_without_the_checked_layout_scenes_come_from_trianglemesh(monkeypatch):
    monkeypatch.setattr(embree, "_api", lambda: None)
    tri = _soup(50)
    scene = embree.triangle_scene(tri)
    hit = scene.run(tri[:, :, :].mean(axis=1) + np.float32([0, 0, 5]), np.float32([[0, 0, -1]] * 50), output=1)
    assert (hit["primID"] >= 0).all()


def test_an_empty_soup_gives_a_scene_that_hits_nothing():
    hit = embree.triangle_scene(np.zeros((0, 3, 3))).run(np.float32([[0, 0, 1]]), np.float32([[0, 0, -1]]),
                                                         output=1)
    assert hit["primID"][0] == -1
