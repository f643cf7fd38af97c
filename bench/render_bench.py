"""Benchmark of ``hdgis render``: points per second into a two-view PNG.

    .venv/bin/python bench/render_bench.py                 # 20 M points, by class and by intensity
    .venv/bin/python bench/render_bench.py --points 50e6

The README says tens of millions of points render in seconds; this prints the
figure behind it. The cloud is a 500 m x 500 m x 20 m block of uniform random
points with 18 classes and a 16-bit intensity (the worst case for the z-buffer:
no two points share a pixel's order), generated before the clock starts.
"""

from __future__ import annotations

import argparse
import resource
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402

from hdgis.lasio import PointCloud  # noqa: E402
from hdgis.render import render_cloud  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=float, default=20e6)
    parser.add_argument("--width", type=int, default=1200, help="pixels per view")
    args = parser.parse_args(argv)
    n = int(args.points)
    rng = np.random.default_rng(0)
    xyz = np.column_stack([rng.uniform(0, 500, n), rng.uniform(0, 500, n), rng.uniform(0, 20, n)])
    cloud = PointCloud(xyz, {"class_id": rng.integers(-1, 17, n).astype(np.int16),
                             "intensity": rng.integers(0, 65535, n).astype(np.uint16)})
    print(f"render {n:,} points, top and oblique views, {args.width} px each")
    with tempfile.TemporaryDirectory() as folder:
        for colour in ("class", "intensity"):
            started = time.perf_counter()
            render_cloud(cloud, Path(folder) / f"{colour}.png", color_by=colour, width=args.width)
            seconds = time.perf_counter() - started
            print(f"  by {colour:<9} {seconds:6.2f} s -> {n / seconds / 1e6:5.2f} M points/s")
    print(f"  max RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 20:.2f} GB "
          f"(the cloud itself {xyz.nbytes / 2 ** 30:.2f} GB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
