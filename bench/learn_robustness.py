"""How the shipped model holds up when the scan differs from the training scans' way.

The held-out scan of bench/learn_acceptance.py (MarcelBruckner, cached in build/learn/) is
changed the way scans made by other means differ, and predicted again without the map;
each line prints the 9-class (strict) accuracy and macro-F1 against ``truth`` on the
scan's original points:

* return counts written as 0 (simulators and converters) or all 1 (single-echo sensors);
* no intensity (all 0), 8-bit intensity, intensity 4x brighter and clipped at 65535;
* isolated echoes under the road (multipath) or above it (dust), 0.05 % and 0.5 % of the
  points, 0.5-5 m under or 2-20 m over a random point of the scan;
* 30 % and 10 % of the points (a sparser scanner), 3 cm more range noise.

    OMP_NUM_THREADS=1 .venv/bin/python bench/learn_robustness.py [--model MODEL.pt]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from hdgis.catalog import load_catalog
from hdgis.evaluate import evaluate
from hdgis.lasio import read_cloud
from hdgis.learn.predict import Predictor, default_model

REPO = Path(__file__).resolve().parents[1]
SCAN = REPO / "build" / "learn" / "marcel.laz"

#: (xyz, dims, index of the original points) -> the changed scan.
Change = Callable[[np.ndarray, dict, np.random.Generator], tuple[np.ndarray, dict, np.ndarray]]


def same(xyz, dims, rng):
    return xyz, dims, np.arange(len(xyz))


def with_dim(name: str, values: Callable[[np.ndarray], np.ndarray]) -> Change:
    def change(xyz, dims, rng):
        return xyz, {**dims, name: values(dims[name]).astype(dims[name].dtype)}, np.arange(len(xyz))
    return change


def echoes(share: float, low: float, high: float) -> Change:
    """Extra isolated echoes near random points of the scan, ``low``..``high`` m in z."""
    def change(xyz, dims, rng):
        n = len(xyz)
        pick = rng.choice(n, int(share * n), replace=False)
        extra = xyz[pick] + np.c_[rng.normal(0, 0.3, (len(pick), 2)), rng.uniform(low, high, len(pick))]
        return (np.concatenate([xyz, extra]), {k: np.concatenate([v, v[pick]]) for k, v in dims.items()},
                np.arange(n))
    return change


def subsample(keep: float) -> Change:
    def change(xyz, dims, rng):
        idx = np.sort(rng.permutation(len(xyz))[:int(keep * len(xyz))])
        return xyz[idx], {k: v[idx] for k, v in dims.items()}, idx
    return change


def noise(sigma: float) -> Change:
    def change(xyz, dims, rng):
        return xyz + rng.normal(0, sigma, xyz.shape), dims, np.arange(len(xyz))
    return change


CHANGES: dict[str, Change] = {
    "as scanned": same,
    "number_of_returns all 0": with_dim("number_of_returns", np.zeros_like),
    "number_of_returns all 1": with_dim("number_of_returns", np.ones_like),
    "intensity all 0": with_dim("intensity", np.zeros_like),
    "intensity 8-bit": with_dim("intensity", lambda v: v // 256),
    "intensity x4, clipped": with_dim("intensity", lambda v: np.minimum(v.astype(np.int64) * 4, 65535)),
    "0.05 % echoes 0.5-5 m under": echoes(0.0005, -5.0, -0.5),
    "0.05 % echoes 2-20 m over": echoes(0.0005, 2.0, 20.0),
    "0.5 % echoes 0.5-5 m under": echoes(0.005, -5.0, -0.5),
    "30 % of the points": subsample(0.3),
    "10 % of the points": subsample(0.1),
    "+3 cm noise": noise(0.03),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=default_model())
    args = parser.parse_args()
    catalog = load_catalog()
    remap = catalog.remap("thesis9")
    cloud = read_cloud(SCAN)
    predictor = Predictor(args.model, catalog)
    dims = {name: cloud.dims[name] for name in predictor.dimensions}
    truth = remap(cloud.dims["truth"])
    print(f"{args.model.name} on {SCAN.name} ({len(cloud):,} points), torch {torch.get_num_threads()} thread(s)")
    for name, change in CHANGES.items():
        t = time.perf_counter()
        xyz, changed, original = change(cloud.xyz, dims, np.random.default_rng(0))
        pred = predictor.predict(xyz, changed).model_class
        # the echoes added are scored nowhere; a subsample is scored on the points it kept
        score = evaluate(truth[original], pred[:len(original)], ignore=[0], score_labels=range(1, 10))
        print(f"{name:<30} OA9 {score.accuracy:.4f}  macro-F1 {score.macro['f1']:.4f}  "
              f"({time.perf_counter() - t:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
