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
