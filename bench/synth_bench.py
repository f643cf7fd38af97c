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


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", type=Path, default=None, help="map for the synth timing")
    parser.add_argument("--density", type=float, default=100.0)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--c2c", type=Path, default=None, metavar="MAP",
                        help="also print the C2C table (thesis Table 5.1) for MAP")
    parser.add_argument("--no-synth", action="store_true", help="skip the synth timing")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore", HdgisWarning)
    print(f"cpus available: {len(os.sched_getaffinity(0))}, load average {os.getloadavg()[0]:.1f}")
    if not args.no_synth:
        bench_synth(args.map or default_map(), args.density, args.repeat)
    if args.c2c:
        bench_c2c(args.c2c, args.density)


if __name__ == "__main__":
    main()
