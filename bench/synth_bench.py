"""Benchmarks of the synthetic-cloud stage; each part is a function, main runs them.

    .venv/bin/python bench/synth_bench.py                 # synth points/s
    .venv/bin/python bench/synth_bench.py --c2c MAP.gpkg  # + thesis Table 5.1 on MAP

``bench_synth`` times :func:`hdgis.synth.sample` (sampling, overlay removal and
labelling; the map already read) for each sampling method, after one warm-up
run: the first run of a process pays for page-faulting its output buffers,
which on the small shared VMs this project runs on costs as much as the work.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402

from hdgis.errors import HdgisWarning  # noqa: E402
from hdgis.layers import read_layers, triangles  # noqa: E402
from hdgis.synth import SAMPLING_METHODS, SynthConfig, c2c_table, format_c2c_table, sample  # noqa: E402
from hdgis.synth import surface  # noqa: E402

SHARED = REPO.parent / "shared"
CANDIDATE_MAPS = (REPO / "sample_data" / "town.xodr",
                  SHARED / "reference" / "xodr" / "opendrive-test-files__Town03.gpkg",
                  SHARED / "reference" / "xodr" / "esmini__parking_demo.gpkg")


def default_map() -> Path:
    for path in CANDIDATE_MAPS:
        if path.exists():
            return path
    raise SystemExit("no map to benchmark: pass one with --map")


def bench_synth(map_path: Path, density: float = 100.0, repeat: int = 3,
                methods: tuple[str, ...] = SAMPLING_METHODS) -> dict[str, float]:
    """Points per second of the whole sampler, and of the bare triangle kernel, per method."""
    t0 = time.perf_counter()
    layers = read_layers(map_path, layers=SynthConfig().layers)
    print(f"map {map_path.name}: read in {time.perf_counter() - t0:.2f} s")
    tris, _ = triangles(layers["Lane"])
    ok, area = surface.valid_mask(tris)
    lanes = (tris[ok], area[ok])
    figures = {}
    for method in methods:
        config = SynthConfig(sampling=method, density=density)
        times, n = [], 0
        for i in range(repeat + 1):
            t0 = time.perf_counter()
            n = len(sample(layers, config).cloud)
            times.append(time.perf_counter() - t0)
        best, cold = min(times[1:]), times[0]
        k_times, k_n = [], 0
        for i in range(repeat + 1):
            t0 = time.perf_counter()
            for points, _ in surface.iter_samples(*lanes, method, density, np.random.default_rng(i)):
                k_n += len(points) if i else 0
            k_times.append(time.perf_counter() - t0)
        kernel = k_n / repeat / (sum(k_times[1:]) / repeat) if repeat else 0.0
        figures[method] = n / best
        print(f"synth {method:<8} density {density:g}/m2: {n:,} points, best {best:.2f} s "
              f"(cold {cold:.2f} s) -> {n / best / 1e6:.1f} M points/s whole sampler; "
              f"lane-triangle kernel alone {kernel / 1e6:.1f} M points/s")
    return figures


def bench_c2c(map_path: Path, density: float = 100.0, seed: int = 0) -> None:
    """Thesis Table 5.1: C2C distances between the three methods' clouds of one map."""
    layers = read_layers(map_path, layers=SynthConfig().layers)
    t0 = time.perf_counter()
    table = c2c_table(layers, density=density, seed=seed)
    print(f"C2C on {map_path.name}, density {density:g}/m2, seed {seed} "
          f"({time.perf_counter() - t0:.1f} s)")
    print(format_c2c_table(table))


def bench_simulate(map_path: Path | None = None, max_length: float = 300.0, repeat: int = 2) -> dict[str, float]:
    """Rays per second of the LiDAR simulator (``hdgis simulate``) and its peak memory.

    Times the world building, the Embree scene build and the scan (ray casting
    and everything per return) separately, best of ``repeat`` runs after a
    warm-up, driving at most ``max_length`` metres of the map; also times bare
    Embree on the same rays' worth of random beams, for reference.
    """
    import resource

    from hdgis.simulate import SimulationConfig, run_simulation
    from hdgis.simulate.scanner import scan

    map_path = map_path or default_map()
    layers = read_layers(map_path)
    config = SimulationConfig(max_length=max_length)
    t0 = time.perf_counter()
    sim = run_simulation(layers, config)
    cold = time.perf_counter() - t0
    best = {"world": np.inf, "scene": np.inf, "scan": np.inf, "total": np.inf}
    for _ in range(repeat):
        t0 = time.perf_counter()
        sim = run_simulation(layers, config)
        best["total"] = min(best["total"], time.perf_counter() - t0)
        for key in ("world", "scene", "scan"):
            best[key] = min(best[key], sim.timings[key])
    rays, points = sim.rays, len(sim.cloud)
    cpu0 = time.process_time()
    t0 = time.perf_counter()
    scan(sim.world, sim.passes, config)
    scan_wall, scan_cpu = time.perf_counter() - t0, time.process_time() - cpu0
    t0 = time.perf_counter()
    scan(sim.world, sim.passes, config, workers=2)
    scan_2 = time.perf_counter() - t0
    # Bare Embree: the same number of beams from the trajectory, in batches like the scanner's.
    rng = np.random.default_rng(0)
    scene = sim.world.scene()
    track = np.concatenate([p.xyz for p in sim.passes]).astype(np.float32)
    n = min(rays, 4_000_000)
    origin = track[rng.integers(0, len(track), n)] + np.float32([0, 0, config.sensor_height])
    az, el = rng.uniform(0, 2 * np.pi, n), np.radians(rng.uniform(*config.fov, n))
    direction = np.column_stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]).astype(np.float32)
    dist = np.full(n, config.max_range, np.float32)
    t0 = time.perf_counter()
    for i in range(0, n, 400_000):
        scene.run(origin[i:i + 400_000], direction[i:i + 400_000], dists=dist[i:i + 400_000], output=1)
    embree = n / (time.perf_counter() - t0)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    driven = sum(p.length for p in sim.passes)
    print(f"simulate {map_path.name}: {driven:.0f} m driven in {len(sim.passes)} pass(es), "
          f"{len(sim.world):,} triangles, {rays:,} beams -> {points:,} points")
    print(f"simulate best of {repeat}: total {best['total']:.2f} s (cold {cold:.2f} s); world {best['world']:.2f} s, "
          f"Embree scene {best['scene']:.2f} s, scan {best['scan']:.2f} s -> "
          f"{rays / best['scan'] / 1e6:.2f} M rays/s scan, {rays / best['total'] / 1e6:.2f} M rays/s end to end")
    print(f"simulate scan alone: {rays / scan_wall / 1e6:.2f} M rays/s wall, {rays / scan_cpu / 1e6:.2f} M rays/s "
          f"per CPU second (single-threaded), {rays / scan_2 / 1e6:.2f} M rays/s wall with 2 worker processes; "
          f"bare Embree {embree / 1e6:.2f} M rays/s; "
          f"peak memory {peak:.0f} MiB (process max RSS)")
    return {"rays_per_s_scan": rays / best["scan"], "rays_per_s_total": rays / best["total"],
            "rays_per_s_scan_2_workers": rays / scan_2,
            "embree_rays_per_s": embree, "peak_mib": peak}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", type=Path, default=None, help="map for the synth timing")
    parser.add_argument("--density", type=float, default=100.0)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--c2c", type=Path, default=None, metavar="MAP",
                        help="also print the C2C table (thesis Table 5.1) for MAP")
    parser.add_argument("--no-synth", action="store_true", help="skip the synth timing")
    parser.add_argument("--no-simulate", action="store_true", help="skip the LiDAR simulator timing")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore", HdgisWarning)
    print(f"cpus available: {len(os.sched_getaffinity(0))}, load average {os.getloadavg()[0]:.1f}")
    if not args.no_synth:
        bench_synth(args.map or default_map(), args.density, args.repeat)
    if args.c2c:
        bench_c2c(args.c2c, args.density)
    if not args.no_simulate:
        bench_simulate(args.map)


if __name__ == "__main__":
    main()
