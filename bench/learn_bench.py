"""Training time per epoch, inference throughput and peak memory of `hdgis predict`.

Uses the scans bench/learn_acceptance.py caches in build/learn/ (run that first) and the
shipped model. Peak memory is measured on the held-out scan and on a copy tiled side by
side ``--copies`` times (default 4); the
per-point slope between the two gives the 50 M estimate, printed as an extrapolation;
``--copies 46`` (50.7 M points, about 10 minutes on two cores) measures it instead.
Where CUDA is present the throughput is printed for both devices. Beside each wall-clock
throughput the bench prints points per CPU-second of this process: on a shared machine the
wall-clock figure measures the other work too, the CPU figure does not (two cores give at
most twice it).

    nice .venv/bin/python bench/learn_bench.py
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

from hdgis.catalog import load_catalog
from hdgis.lasio import PointCloud, read_cloud, write_cloud
from hdgis.learn.data import cloud_blocks, model_labels, split_blocks
from hdgis.learn.predict import Predictor, default_model
from hdgis.learn.config import resolve_config
from hdgis.learn.train import train

REPO = Path(__file__).resolve().parents[1]
CACHE = REPO / "build" / "learn"


def peak_rss_of(cmd: list[str]) -> tuple[float, float]:
    """(peak resident MB, seconds) of a child process."""
    t = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(after, before) / 1024, time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=4)
    parser.add_argument("--model", type=Path, default=default_model())
    parser.add_argument("--no-train", action="store_true", help="Skip the training-time figure.")
    args = parser.parse_args()
    train_scan, test_scan = CACHE / "town.ann.laz", CACHE / "marcel.laz"
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, "
          f"CUDA {'yes: ' + torch.cuda.get_device_name() if torch.cuda.is_available() else 'no'}")

    catalog = load_catalog()
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
    if not args.no_train:
        train_bench(train_scan, catalog, devices)
    inference_bench(test_scan, args, catalog, devices)


def train_bench(train_scan: Path, catalog, devices: list[str]) -> None:
    """Features once, then two epochs per device."""
    remap = catalog.remap("thesis9")
    config = resolve_config({"train": {"epochs": 2, "patience": 9, "output": str(CACHE / "bench.pt")}})
    d = config["data"]
    cloud = read_cloud(train_scan)
    t = time.perf_counter()
    blocks = cloud_blocks(cloud, d["features"], d["scales"], d["k"], d["tile"], d["margin"],
                          model_labels(cloud, "class_id", remap, catalog))
    prep = time.perf_counter() - t
    voxels = sum(len(b.features) for b in blocks)
    print(f"training data: {train_scan.name}, {len(cloud):,} points -> {voxels:,} voxels in "
          f"{len(blocks)} blocks; features {prep:.1f} s ({len(cloud) / prep:,.0f} points/s)")
    for device in devices:
        config["train"]["device"] = device
        ck = train(config, progress=False, blocks=split_blocks(blocks, 0.2, 0))
        per_epoch = [h["seconds"] for h in ck["history"]]
        print(f"training on {device}: {np.mean(per_epoch):.1f} s per epoch "
              f"(train + validation, {0.8 * voxels:,.0f} voxels a epoch)")



def inference_bench(test_scan: Path, args, catalog, devices: list[str]) -> None:
    """Throughput in memory (features included, no file I/O), then peak memory of the command."""
    test = read_cloud(test_scan)
    for device in devices:
        predictor = Predictor(args.model, catalog, device)
        t, cpu = time.perf_counter(), time.process_time()
        predictor.predict_cloud(test)
        s, cpu = time.perf_counter() - t, time.process_time() - cpu
        print(f"inference on {device}: {len(test):,} points in {s:.1f} s = {len(test) / s:,.0f} points/s "
              f"(features, blocks and network; {predictor.tile:g} m tiles; load {os.getloadavg()[0]:.1f}; "
              f"{len(test) / cpu:,.0f} points per CPU-second)")
    # what the thread pool and the larger tiles give, back to back on the same machine state
    trained_tile = float(predictor.config["data"]["tile"])
    for tile, workers in ((trained_tile, 1), (trained_tile, None), (2 * trained_tile, 1), (2 * trained_tile, None)):
        predictor.tile = tile
        t, cpu = time.perf_counter(), time.process_time()
        predictor.predict(test.xyz, test.dims, workers=workers)
        s, cpu = time.perf_counter() - t, time.process_time() - cpu
        print(f"  {tile:g} m tiles, {workers or 'default'} workers: {len(test) / s:,.0f} points/s "
              f"(load {os.getloadavg()[0]:.1f}; {len(test) / cpu:,.0f} points per CPU-second)")

    # peak memory of the streamed command on two sizes
    big = CACHE / f"marcel_x{args.copies}.laz"
    if not big.exists():
        span = test.xyz[:, 0].max() - test.xyz[:, 0].min() + 50.0
        xyz = np.concatenate([test.xyz + [i * span, 0, 0] for i in range(args.copies)])
        dims = {k: np.tile(v, args.copies) for k, v in test.dims.items()}
        write_cloud(big, PointCloud(xyz, dims, test.crs), overwrite=True)
    hdgis = [sys.executable, "-m", "hdgis.cli.main", "predict", "--no-progress", "--overwrite",
             "--model", str(args.model)]
    sizes, peaks = [], []
    for path in (test_scan, big):
        n = len(read_cloud(path)) if path != test_scan else len(test)
        mb, s = peak_rss_of([*hdgis, str(path), "-o", str(CACHE / "bench_pred.laz")])
        sizes.append(n)
        peaks.append(mb)
        print(f"hdgis predict {path.name}: {n:,} points, {s:.1f} s end to end "
              f"({n / s:,.0f} points/s with LAZ read+write), peak RSS {mb:,.0f} MB")
    if sizes[1] >= 50_000_000:
        print(f"peak memory on {sizes[1]:,} points: {peaks[1]:,.0f} MB (measured)")
    else:
        slope = (peaks[1] - peaks[0]) / (sizes[1] - sizes[0])
        print(f"peak memory slope {slope * 1e6:,.1f} MB per million points -> 50 M points: "
              f"{peaks[0] + slope * (50e6 - sizes[0]):,.0f} MB (extrapolated, not measured; --copies 46 measures it)")


if __name__ == "__main__":
    main()
