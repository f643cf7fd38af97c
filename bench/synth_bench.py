"""Benchmarks of the synthetic-cloud and scan-simulator stages, against the goals of issue 3.

    .venv/bin/python bench/synth_bench.py                 # synth points/s + simulate rays/s
    .venv/bin/python bench/synth_bench.py --no-synth --sensor-resolution 0.1
    .venv/bin/python bench/synth_bench.py --c2c MAP.gpkg  # + thesis Table 5.1 on MAP

Goals (issue 3): synth >= 10 M points/s on 2 cores, simulate >= 2 M rays/s.

``bench_synth`` times :func:`hdgis.synth.sample` (sampling, overlay removal,
volume filling and labelling; the map already read) for each sampling method,
best of ``repeat`` runs after one warm-up run: the first run of a process pays
for page-faulting its output buffers, which on the small shared VMs this
project runs on costs as much as the work. ``bench_simulate`` times the scan
stage and the whole simulation the same way, with the default scanner (every 2
degrees) and, in ``bench_simulate_sensor``, with a survey-grade one (every 0.2 degrees).

Every figure is printed with the load average of the moment: the machines are
shared, and only figures measured back to back under similar load compare.
"Per CPU second" figures (single-threaded work divided by the process' CPU
time) depend far less on the load than wall-clock ones.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
import tracemalloc
import warnings
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402

from hdgis.errors import HdgisWarning  # noqa: E402
from hdgis.layers import triangles  # noqa: E402
from hdgis.mapio import read_layers  # noqa: E402
from hdgis.synth import SAMPLING_METHODS, SynthConfig, c2c_table, format_c2c_table, sample  # noqa: E402
from hdgis.synth import surface  # noqa: E402

SHARED = REPO.parent / "shared"
CANDIDATE_MAPS = (REPO / "sample_data" / "town.xodr",
                  SHARED / "reference" / "xodr" / "opendrive-test-files__Town03.gpkg",
                  SHARED / "reference" / "xodr" / "esmini__parking_demo.gpkg")
#: Goals of issue 3.
SYNTH_GOAL = 10e6   # points/s on 2 cores
RAYS_GOAL = 2e6     # rays/s
END_TO_END_GOAL = 2.5e6  # rays/s of the whole simulation (issue 17)


def default_map() -> Path:
    for path in CANDIDATE_MAPS:
        if path.exists():
            return path
    raise SystemExit("no map to benchmark: pass one with --map")


def _load() -> str:
    return "load {:.1f}/{:.1f}/{:.1f}".format(*os.getloadavg())


def _goal(value: float, goal: float, unit: str) -> str:
    mark = "MET" if value >= goal else "short"
    return f"{value / 1e6:6.2f} M {unit}/s  (goal >= {goal / 1e6:g} M: {mark})"


def _parallel_speedup(threads: int = 2) -> float:
    """Speed-up of ``threads`` threads over one on a trivially parallel numpy loop, now.

    On a shared machine this says how many of its cores this process gets at
    the moment: a thread figure means little when it is near 1.
    """
    from concurrent.futures import ThreadPoolExecutor

    data = np.random.default_rng(0).random(1 << 20)

    def work(_):
        x = data.copy()
        for _ in range(10):
            np.sqrt(x, out=x)
            x *= 1.0001

    def run(n):
        t0 = time.perf_counter()
        with ThreadPoolExecutor(n) as pool:
            list(pool.map(work, range(4 * threads)))
        return time.perf_counter() - t0

    run(threads)
    return min(run(1) for _ in range(2)) / min(run(threads) for _ in range(2))


def _max_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _timed(run, repeat: int) -> tuple[float, float, float, object]:
    """(best wall s, its CPU s, cold wall s, last result) of ``run()`` after a warm-up."""
    t0 = time.perf_counter()
    result = run()
    cold = time.perf_counter() - t0
    best, best_cpu = np.inf, np.inf
    for _ in range(max(repeat, 1)):
        c0, t0 = time.process_time(), time.perf_counter()
        result = run()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        if wall < best:
            best, best_cpu = wall, cpu
    return best, best_cpu, cold, result


def _traced_peak_mib(run) -> float:
    """Peak of numpy + Python allocations during ``run()`` (Embree's own memory not included)."""
    tracemalloc.start()
    try:
        run()
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def bench_synth(map_path: Path, density: float = 100.0, repeat: int = 3,
                methods: tuple[str, ...] = SAMPLING_METHODS, workers: int | None = None) -> dict[str, float]:
    """Points per second of the whole sampler (threads and one thread) and of the bare lane kernel."""
    t0 = time.perf_counter()
    layers = read_layers(map_path, layers=SynthConfig().layers)
    print(f"map {map_path.name}: read in {time.perf_counter() - t0:.2f} s")
    tris, _ = triangles(layers["Lane"])
    ok, area = surface.valid_mask(tris)
    lanes = (tris[ok], area[ok])
    figures = {}
    for method in methods:
        config = SynthConfig(sampling=method, density=density)
        best, _, cold, result = _timed(lambda: sample(layers, config, workers=workers), repeat)
        n = len(result.cloud)
        one, one_cpu, _, _ = _timed(lambda: sample(layers, config, workers=1), repeat)

        def kernel():
            count = 0
            for points, _ in surface.iter_samples(*lanes, method, density, np.random.default_rng(0)):
                count += len(points)
            return count

        k_best, _, _, k_n = _timed(kernel, repeat)
        peak = _traced_peak_mib(lambda: sample(layers, config, workers=workers))
        figures[method] = n / best
        print(f"synth {method:<8} {n:,} points at {density:g}/m2 [{_load()}, 2-thread speed-up now "
              f"{_parallel_speedup():.2f}x]")
        print(f"  whole sampler, {surface_threads(workers)} threads: best {best:.3f} s (cold {cold:.2f} s) "
              f"-> {_goal(n / best, SYNTH_GOAL, 'points')}")
        print(f"  whole sampler, 1 thread:  best {one:.3f} s -> {n / one / 1e6:6.2f} M points/s wall, "
              f"{n / one_cpu / 1e6:6.2f} M points per CPU second")
        print(f"  lane-triangle kernel alone (1 thread): {k_n / k_best / 1e6:6.2f} M points/s; "
              f"peak traced memory of one run {peak:.0f} MiB")
    print(f"synth peak memory so far: {_max_rss_mib():.0f} MiB (process max RSS)")
    return figures


def surface_threads(workers: int | None) -> int:
    from hdgis._parallel import thread_count

    return thread_count(workers)


def bench_c2c(map_path: Path, density: float = 100.0, seed: int = 0) -> None:
    """Thesis Table 5.1: C2C distances between the three methods' clouds of one map."""
    layers = read_layers(map_path, layers=SynthConfig().layers)
    t0 = time.perf_counter()
    table = c2c_table(layers, density=density, seed=seed)
    print(f"C2C on {map_path.name}, density {density:g}/m2, seed {seed} "
          f"({time.perf_counter() - t0:.1f} s)")
    print(format_c2c_table(table))


def bench_simulate(map_path: Path | None = None, max_length: float | None = 300.0, repeat: int = 2,
                   threads: int | None = None) -> dict[str, float]:
    """Rays per second of the LiDAR simulator (``hdgis simulate``) and its peak memory.

    Times the whole simulation and, separately, the world building, the Embree
    scene build and the scan (ray casting and everything per return), best of
    ``repeat`` runs after a warm-up, driving at most ``max_length`` metres (None: all) of
    the map; then the scan stage alone with ``threads`` threads (default: the
    CPUs available) and with one thread, and bare Embree on as many random
    beams, for reference.
    """
    from hdgis._parallel import thread_count
    from hdgis.simulate import SimulationConfig, run_simulation
    from hdgis.simulate.scanner import scan

    map_path = map_path or default_map()
    layers = read_layers(map_path)
    config = SimulationConfig(max_length=max_length)
    best_total, total_cpu, cold, sim = _timed(lambda: run_simulation(layers, config), repeat)
    stages = {key: sim.timings[key] for key in ("world", "scene", "scan")}
    for _ in range(repeat):
        timings = run_simulation(layers, config).timings
        stages = {key: min(value, timings[key]) for key, value in stages.items()}
    rays, points = sim.rays, len(sim.cloud)
    n_threads = thread_count(threads)
    load_scan = _load()
    scan_best, _, _, _ = _timed(lambda: scan(sim.world, sim.passes, config, threads=n_threads), repeat)
    scan_one, scan_one_cpu, _, _ = _timed(lambda: scan(sim.world, sim.passes, config, threads=1), repeat)
    # Bare Embree: the same number of beams from the trajectory, in batches like the scanner's.
    rng = np.random.default_rng(0)
    scene = sim.world.scene()
    track = np.concatenate([p.xyz for p in sim.passes]).astype(np.float32)
    n = min(rays, 4_000_000)
    origin = track[rng.integers(0, len(track), n)] + np.float32([0, 0, config.sensor_height])
    az, el = rng.uniform(0, 2 * np.pi, n), np.radians(rng.uniform(*config.fov, n))
    direction = np.column_stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]).astype(np.float32)
    dist = np.full(n, config.max_range, np.float32)
    c0, t0 = time.process_time(), time.perf_counter()
    for i in range(0, n, 400_000):
        scene.run(origin[i:i + 400_000], direction[i:i + 400_000], dists=dist[i:i + 400_000], output=1)
    embree, embree_cpu = n / (time.perf_counter() - t0), n / (time.process_time() - c0)
    peak_traced = _traced_peak_mib(lambda: run_simulation(layers, config))
    peak = _max_rss_mib()
    driven = sum(p.length for p in sim.passes)
    print(f"simulate {map_path.name}: {driven:.0f} m driven in {len(sim.passes)} pass(es), "
          f"{len(sim.world):,} triangles, {rays:,} beams -> {points:,} points [{_load()}, 2-thread speed-up now "
          f"{_parallel_speedup():.2f}x]")
    print(f"  scan stage, {n_threads} threads: best {scan_best:.3f} s -> {_goal(rays / scan_best, RAYS_GOAL, 'rays')} "
          f"[{load_scan}]")
    print(f"  scan stage, 1 thread:  best {scan_one:.3f} s -> {rays / scan_one / 1e6:6.2f} M rays/s wall, "
          f"{rays / scan_one_cpu / 1e6:6.2f} M rays per CPU second")
    print(f"  end to end (world + scene + scan + georef): best {best_total:.3f} s (cold {cold:.2f} s) "
          f"-> {_goal(rays / best_total, END_TO_END_GOAL, 'rays')}; {total_cpu:.3f} CPU s "
          f"-> {rays / total_cpu / 1e6:.2f} M rays per CPU second")
    print(f"  stages (best of {repeat}): world {stages['world']:.3f} s, Embree scene {stages['scene']:.3f} s, "
          f"scan {stages['scan']:.3f} s")
    print(f"  bare Embree, 1 thread, random beams: {embree / 1e6:.2f} M rays/s wall, "
          f"{embree_cpu / 1e6:.2f} M rays per CPU second")
    print(f"  peak memory: {peak:.0f} MiB process max RSS (synth included if it ran first); "
          f"{peak_traced:.0f} MiB traced numpy/Python peak of one simulation (Embree's BVH not included); "
          f"no goal set")
    return {"rays_per_s_scan": rays / scan_best, "rays_per_s_scan_1_thread": rays / scan_one,
            "rays_per_cpu_s_scan": rays / scan_one_cpu, "rays_per_s_total": rays / best_total,
            "embree_rays_per_s": embree, "peak_mib": peak, "peak_traced_mib": peak_traced}


def bench_simulate_sensor(map_path: Path | None = None, horizontal_resolution: float = 0.2,
                          max_length: float = 300.0, repeat: int = 1) -> dict[str, float]:
    """End-to-end rays per second with a survey-grade horizontal resolution.

    The default scanner fires every 2 degrees (light sample data); a real 32-beam
    mobile-mapping sensor at 10 Hz fires every 0.1-0.2 degrees, so the same drive casts
    ten times the rays while the world and the Embree scene, built once per drive, cost
    the same. Best of ``repeat`` runs after a warm-up.
    """
    from hdgis.simulate import SimulationConfig, run_simulation

    map_path = map_path or default_map()
    layers = read_layers(map_path)
    config = SimulationConfig(max_length=max_length, horizontal_resolution=horizontal_resolution)
    load = _load()
    best_total, total_cpu, cold, sim = _timed(lambda: run_simulation(layers, config), repeat)
    t = sim.timings
    print(f"simulate {map_path.name}, {config.beams} beams every {horizontal_resolution:g} deg at "
          f"{config.rotation_rate:g} Hz ({sim.rays / (sum(p.length for p in sim.passes) / config.speed) / 1e6:.2f} M "
          f"beams per second of driving): {sim.rays:,} beams -> {len(sim.cloud):,} points [{load}]")
    print(f"  end to end (world + scene + scan + georef): best {best_total:.3f} s (cold {cold:.2f} s) "
          f"-> {_goal(sim.rays / best_total, RAYS_GOAL, 'rays')}")
    print(f"  stages (last run): world {t['world']:.3f} s, Embree scene {t['scene']:.3f} s, scan {t['scan']:.3f} s; "
          f"peak memory {_max_rss_mib():.0f} MiB process max RSS")
    return {"rays_per_s_total": sim.rays / best_total, "rays": sim.rays}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", type=Path, default=None, help="map for the synth timing")
    parser.add_argument("--density", type=float, default=100.0)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--threads", type=int, default=None,
                        help="threads of the sampler and the scan (default: the CPUs available, at most 4)")
    parser.add_argument("--methods", default=",".join(SAMPLING_METHODS),
                        help="sampling methods to time, comma-separated")
    parser.add_argument("--c2c", type=Path, default=None, metavar="MAP",
                        help="also print the C2C table (thesis Table 5.1) for MAP")
    parser.add_argument("--no-synth", action="store_true", help="skip the synth timing")
    parser.add_argument("--no-simulate", action="store_true", help="skip the LiDAR simulator timing")
    parser.add_argument("--max-length", type=float, default=300.0, metavar="M",
                        help="metres driven by the simulator timing (0: the whole map, as `hdgis simulate` "
                             "drives it; default 300)")
    parser.add_argument("--sensor-resolution", type=float, default=0.2, metavar="DEG",
                        help="also time a drive with this horizontal resolution, a survey-grade sensor's "
                             "(0 to skip; default 0.2)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore", HdgisWarning)
    cpus = len(os.sched_getaffinity(0))
    print(f"cpus available: {cpus}, {_load()} (1/5/15 min), {min(cpus, 2)}-thread speed-up of a trivially "
          f"parallel numpy loop right now: {_parallel_speedup(min(cpus, 2)):.2f}x")
    print(f"goals: synth >= {SYNTH_GOAL / 1e6:g} M points/s on 2 cores, simulate >= {RAYS_GOAL / 1e6:g} M rays/s "
          f"(scan stage), >= {END_TO_END_GOAL / 1e6:g} M rays/s end to end")
    if not args.no_synth:
        methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
        bench_synth(args.map or default_map(), args.density, args.repeat, methods, args.threads)
    if args.c2c:
        bench_c2c(args.c2c, args.density)
    if not args.no_simulate:
        bench_simulate(args.map, args.max_length or None, repeat=args.repeat, threads=args.threads)
        if args.sensor_resolution > 0:
            bench_simulate_sensor(args.map, args.sensor_resolution, repeat=1)


if __name__ == "__main__":
    main()
