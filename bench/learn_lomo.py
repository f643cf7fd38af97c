"""Leave one map out: how much the choice of the held-out map decides the learning figures.

Issue 13's goals are scored on one held-out map (MarcelBruckner). This bench holds out each
of bench/learn_acceptance.py's fourteen training maps in turn, trains on the automatic
labels of the other thirteen and scores the held-out map against ``truth`` (strict
9-class protocol, as the acceptance bench), then MarcelBruckner with all fourteen. The
model is the classic baseline of that bench (multi-scale eigen-features + gradient
boosting, 200,000 training voxels), which trains in about a minute, so that the fifteen
folds fit in a CPU budget where fifteen network trainings do not; it shows the spread that
the held-out map alone puts on a figure.

Per fold: strict OA, macro-F1 over the classes the held-out map has, and macro-F1 over
those of its classes with at least ``--min-points`` truth points (default 5,000), with the
per-class F1 and point counts.

    nice .venv/bin/python bench/learn_lomo.py        # the cached scans of learn_acceptance
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import learn_acceptance as acceptance  # noqa: E402  (the training maps and their cached scans)

from hdgis.catalog import load_catalog  # noqa: E402
from hdgis.evaluate import evaluate  # noqa: E402
from hdgis.lasio import read_cloud  # noqa: E402
from hdgis.learn.data import Block, cloud_blocks, model_labels, n_classes  # noqa: E402
from hdgis.learn.config import resolve_config  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--min-points", type=int, default=5000)
    args = parser.parse_args()
    catalog = load_catalog()
    remap = catalog.remap("thesis9")
    classes = n_classes(remap)
    names = acceptance.NAMES
    d = resolve_config({})["data"]
    t0 = time.perf_counter()
    maps: dict[str, tuple[list[Block], np.ndarray, int]] = {}
    for name in (*acceptance.TRAIN, acceptance.TEST):
        held_out = name == acceptance.TEST
        cloud = read_cloud(acceptance.scan(name, annotate=not held_out))
        auto = None if held_out else model_labels(cloud, "class_id", remap, catalog)
        blocks = cloud_blocks(cloud, d["features"], d["scales"], d["k"], d["tile"], d["margin"], auto)
        maps[name] = (blocks, remap(cloud.dims["truth"]), len(cloud))
    print(f"blocks of {len(maps)} maps in {time.perf_counter() - t0:.0f} s", flush=True)

    rows = []
    for held in maps:
        train = [b for name, (blocks, _, _) in maps.items() if name not in (held, acceptance.TEST) for b in blocks]
        t = time.perf_counter()
        run = acceptance.boosting_scores(acceptance.fit_boosting(train), classes)
        blocks, truth, n = maps[held]
        pred = acceptance.point_predictions(blocks, n, lambda b: run(b).argmax(axis=1))
        score = evaluate(truth, pred, ignore=[0], score_labels=range(1, classes))
        present = [c for c in score.classes if c.support]
        big = [c for c in present if c.support >= args.min_points]
        f1_big = float(np.mean([c.f1 for c in big])) if big else float("nan")
        rows.append((held, score.accuracy, score.macro["f1"], f1_big))
        detail = ", ".join(f"{names[int(c.name)]} {c.f1:.2f} ({c.support:,})" for c in present)
        print(f"{held:<22} OA9 {score.accuracy:.4f}  macro-F1 {score.macro['f1']:.4f}  "
              f"macro-F1 (classes >= {args.min_points:,} points) {f1_big:.4f}  "
              f"[{time.perf_counter() - t:.0f} s]  {detail}", flush=True)
    oa, f1, f1_big = (np.array([r[i] for r in rows]) for i in (1, 2, 3))
    print(f"over {len(rows)} held-out maps: OA9 {np.nanmin(oa):.3f}..{np.nanmax(oa):.3f} "
          f"(median {np.nanmedian(oa):.3f}), macro-F1 {np.nanmin(f1):.3f}..{np.nanmax(f1):.3f} "
          f"(median {np.nanmedian(f1):.3f}), macro-F1 of the larger classes "
          f"{np.nanmin(f1_big):.3f}..{np.nanmax(f1_big):.3f} (median {np.nanmedian(f1_big):.3f})")


if __name__ == "__main__":
    main()
