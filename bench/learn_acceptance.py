"""Issue 13's acceptance experiment: learn from `hdgis annotate` labels, test on a held-out map.

Scans are simulated and auto-labelled once and cached under build/learn/ (gitignored).
Training maps: sample_data/town.xodr, FourWaySignal, KA-Suedtangente, esmini's
multi_intersections and parking_demo as they are, five maps furnished by
tools/furnish_map.py (Town03, multi_intersections, fabriksgatan, FourWaySignal and
crest-curve with randomised fences, walls, poles, lamps, signs, lights, trees, bushes and
buildings beside their lanes) and four furnished densely with its extended variety
(delineators, direction boards, small buildings). Held-out map: MarcelBruckner
(Muenchen), never furnished. Models train on `class_id` (the transferred labels, never
`truth`) and are tested against `truth` on the held-out map:

* 9-class figures: points whose truth is one of the 9 thesis9 classes; a prediction of
  0 (other) on them counts as wrong; macro-F1 and mIoU over the classes present.
* thesis-protocol figures: the same points, the prediction the best of the nine classes
  (the thesis' Table 5.6 ignored the unused classes).
* all-points figures: every point, 10 classes (other included).

    OMP_NUM_THREADS=1 .venv/bin/python bench/learn_acceptance.py --epochs 8 --minutes 16 [--ship]
        [--train context,context_truth,geopointnet | none]

(one torch thread: on two cores shared with other work, two threads spin on each other and
an epoch took 243-477 s instead of 70 s). ``--ship`` writes the context model as the
package's default model; ``--train`` names the networks to train, the others are read
back from their checkpoints in build/learn and scored again.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

from hdgis.catalog import load_catalog
from hdgis.evaluate import evaluate
from hdgis.lasio import read_cloud
from hdgis.learn.data import Block, class_names, cloud_blocks, model_labels, n_classes, split_blocks
from hdgis.learn.checkpoint import load_checkpoint, save_checkpoint
from hdgis.learn.config import resolve_config
from hdgis.learn.train import forward_blocks, train

REPO = Path(__file__).resolve().parents[1]
XODR = REPO.parent / "shared" / "data" / "xodr"
CACHE = REPO / "build" / "learn"
HDGIS = [sys.executable, "-m", "hdgis.cli.main"]
MAPS = {
    "town": REPO / "sample_data" / "town.xodr",
    "fourway": XODR / "commonroad-scenario-designer__FourWaySignal.xodr",
    "ka": XODR / "commonroad-scenario-designer__KA-Suedtangente-atlatec.xodr",
    "multi": XODR / "esmini__multi_intersections.xodr",
    "parking": XODR / "esmini__parking_demo.xodr",
    "marcel": XODR / "MarcelBruckner-OpenDRIVE__test_map_opendrive_1_6.xodr",
}
#: Maps furnished by tools/furnish_map.py (name: source map, furnishing seed, its options);
#: their drives use simulate seed 10 + furnishing seed. MarcelBruckner is never furnished.
#: The g_ maps are denser (3-10 m gaps) and of the extended variety (delineators, direction
#: boards on two posts, small buildings).
DENSE = ["--variety", "extended", "--spacing", "3", "10"]
FURNISHED = {
    "f_Town03": (XODR / "opendrive-test-files__Town03.xodr", 1, []),
    "f_multi_intersections": (XODR / "esmini__multi_intersections.xodr", 2, []),
    "f_fabriksgatan": (XODR / "esmini__fabriksgatan.xodr", 3, []),
    "f_FourWaySignal": (XODR / "commonroad-scenario-designer__FourWaySignal.xodr", 4, []),
    "f_crest-curve": (XODR / "esmini__crest-curve.xodr", 5, []),
    "g_Testfeld": (XODR / "hd-map-asset-example__Testfeld_Niedersachsen_ALKS_xodr_sample_offset.xodr", 6, DENSE),
    "g_Issue189": (XODR / "Scenic__Issue189.xodr", 7, DENSE),
    "g_straight500": (XODR / "esmini__straight_500_superelevation_elevation_curve.xodr", 8, DENSE),
    "g_Town03": (XODR / "opendrive-test-files__Town03.xodr", 9, DENSE),
}
TRAIN, TEST = ("town", "fourway", "ka", "multi", "parking", *FURNISHED), "marcel"
#: The other scanner of the robustness test: fewer beams, more noise, 8-bit intensity.
ROBUST = ["--beams", "24", "--noise", "0.04", "--intensity-bits", "8", "--seed", "7"]


def scan(name: str, extra: list[str] = (), tag: str = "", annotate: bool = True) -> Path:
    """Simulate (and auto-label) a 400 m drive through map ``name``, cached."""
    raw = CACHE / f"{name}{tag}.laz"
    labelled = CACHE / f"{name}{tag}.ann.laz"
    source = MAPS.get(name)
    if name in FURNISHED:
        original, seed, options = FURNISHED[name]
        source = CACHE / "maps" / f"{name}.xodr"
        extra = [*extra, "--seed", str(10 + seed)]
        if not source.exists():
            subprocess.run([sys.executable, str(REPO / "tools" / "furnish_map.py"), str(original),
                            "-o", str(source), "--seed", str(seed), *options], check=True)
    if not raw.exists():
        subprocess.run([*HDGIS, "simulate", str(source), "-o", str(raw), "--max-length", "400",
                        *extra, "--overwrite"], check=True)
    if annotate and not labelled.exists():
        subprocess.run([*HDGIS, "annotate", str(source), str(raw), "-o", str(labelled),
                        "--no-progress", "--overwrite"], check=True)
    return labelled if annotate else raw


def relabel(blocks: list[Block], labels_of: dict[int, np.ndarray]) -> list[Block]:
    """The same blocks with voxel labels recounted from other point labels (majority of core points)."""
    out = []
    for b in blocks:
        y = labels_of[id(b)][b.points]
        m = len(b.features)
        votes = np.bincount(b.pyramid.point_voxel[b.core] * 10 + y[b.core], minlength=m * 10).reshape(m, 10)
        labels = np.where(votes.sum(axis=1) > 0, votes.argmax(axis=1), -100)
        out.append(Block(b.origin, b.pyramid, b.features, labels, b.points, b.core))
    return out


def geometric(blocks: list[Block]) -> list[Block]:
    """GeoPointNet's input, xyz + normals, of the same voxels."""
    return [Block(b.origin, b.pyramid, np.c_[b.pyramid.levels[0].xyz, b.pyramid.levels[0].normals],
                  b.labels, b.points, b.core) for b in blocks]


def point_predictions(blocks: list[Block], n: int, voxel_pred) -> np.ndarray:
    """Per point of the cloud: the prediction of its voxel in the block whose core holds it."""
    out = np.full(n, -1, np.int64)
    for b in blocks:
        out[b.points[b.core]] = voxel_pred(b)[b.pyramid.point_voxel[b.core]]
    assert (out >= 0).all()
    return out


def network(checkpoint: dict):
    """Voxel scores (logits) of a block, from a checkpoint."""
    from hdgis.learn.checkpoint import restore_model
    model = restore_model(checkpoint)
    model.eval()
    name = checkpoint["model"]

    def run(b: Block) -> np.ndarray:
        with torch.no_grad():
            logits, _ = forward_blocks(model, name, [b], torch.device("cpu"))
        return logits.numpy()
    return run


NAMES = class_names(load_catalog().remap("thesis9"))


def scores(truth9: np.ndarray, pred9: np.ndarray, thesis9: np.ndarray, classes: int) -> dict:
    """The figures of one model on one test scan.

    ``pred9``: the argmax over all classes, other included (a nine-class point called other
    is wrong). ``thesis9``: the argmax over the nine only, the protocol of the thesis'
    Table 5.6, whose model ignored the unused classes in training and scoring.
    """
    nine = evaluate(truth9, pred9, ignore=[0], score_labels=range(1, classes))
    every = evaluate(truth9, pred9, score_labels=range(classes))
    thesis = evaluate(truth9, thesis9, ignore=[0], score_labels=range(1, classes))
    return {"oa9": nine.accuracy, "f1_9": nine.macro["f1"], "miou9": nine.miou,
            "oa_all": every.accuracy, "f1_all": every.macro["f1"], "miou_all": every.miou,
            "oa9_thesis": thesis.accuracy, "f1_9_thesis": thesis.macro["f1"], "miou9_thesis": thesis.miou,
            "per_class_f1": {NAMES[int(c.name)]: round(c.f1, 4) for c in nine.classes if c.support},
            "per_class_f1_thesis": {NAMES[int(c.name)]: round(c.f1, 4) for c in thesis.classes if c.support}}


def fit_boosting(blocks: list[Block], seed: int = 0):
    """The classic baseline: gradient boosting on 200,000 labelled voxels of ``blocks``,
    drawn at random, classes weighted by their inverse frequency."""
    from sklearn.ensemble import HistGradientBoostingClassifier
    X = np.concatenate([b.features[b.labels >= 0] for b in blocks])
    y = np.concatenate([b.labels[b.labels >= 0] for b in blocks])
    keep = np.random.default_rng(seed).permutation(len(y))[:200_000]
    return HistGradientBoostingClassifier(max_iter=60, class_weight="balanced",
                                          random_state=seed).fit(X[keep], y[keep])


def boosting_scores(gb, classes: int):
    """Voxel class probabilities of a fitted scikit-learn classifier, one column per class."""
    def run(b: Block) -> np.ndarray:
        out = np.zeros((len(b.features), classes))
        out[:, gb.classes_] = gb.predict_proba(b.features)
        return out
    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=4.0, help="Training budget per network.")
    parser.add_argument("--epochs", type=int, default=30)
    parser.add_argument("--json", type=Path, default=CACHE / "acceptance.json")
    parser.add_argument("--train", default="context,context_truth,geopointnet",
                        help="Networks to train (comma-separated; 'none'); the others are read from the "
                             "checkpoints an earlier run left in build/learn and only scored.")
    parser.add_argument("--ship", action="store_true",
                        help="Also write the context model (auto labels) as hdgis/data/models/context.pt.")
    args = parser.parse_args()
    CACHE.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(0)
    catalog = load_catalog()
    remap = catalog.remap("thesis9")
    classes = n_classes(remap)
    # the training files as `hdgis train` reads them: `hdgis train` of the shipped model's
    # resolved config (hdgis/data/models/context.toml) repeats this run's split and training
    files = [str((CACHE / f"{name}.ann.laz").relative_to(REPO)) for name in TRAIN]
    config = resolve_config({"data": {"train": files},
                             "train": {"epochs": args.epochs, "max_minutes": args.minutes,
                                       "output": str(CACHE / "acc_context.pt")}})
    d = config["data"]

    t0 = time.perf_counter()
    blocks, auto_of, truth_of = [], {}, {}
    for name in TRAIN:
        cloud = read_cloud(scan(name))
        auto = model_labels(cloud, "class_id", remap, catalog)
        truth = model_labels(cloud, "truth", remap, catalog)
        for b in cloud_blocks(cloud, d["features"], d["scales"], d["k"], d["tile"], d["margin"], auto):
            auto_of[id(b)], truth_of[id(b)] = auto, truth
            blocks.append(b)
    train_auto, val_auto = split_blocks(blocks, d["val_fraction"], 0)
    print(f"training blocks: {len(train_auto)} train / {len(val_auto)} validation tiles of "
          f"{', '.join(TRAIN)} ({time.perf_counter() - t0:.0f} s)", flush=True)

    tests = {}
    for tag, extra in (("", []), ("_robust", ROBUST)):
        cloud = read_cloud(scan(TEST, extra, tag, annotate=False))
        tb = cloud_blocks(cloud, d["features"], d["scales"], d["k"], d["tile"], d["margin"])
        tests[tag] = (len(cloud), remap(cloud.dims["truth"]), tb)

    results: dict[str, dict] = {}

    def report(label: str, run, geo: bool = False) -> None:
        for tag, (n, truth9, tb) in tests.items():
            blocks_ = geometric(tb) if geo else tb
            logits = {id(b): run(b) for b in blocks_}
            pred = point_predictions(blocks_, n, lambda b: logits[id(b)].argmax(axis=1))
            nine = point_predictions(blocks_, n, lambda b: 1 + logits[id(b)][:, 1:].argmax(axis=1))
            results[label + tag] = scores(truth9, pred, nine, classes)
            r = results[label + tag]
            print(f"{label + tag:<24} OA9 {r['oa9']:.4f}  F1-9 {r['f1_9']:.4f}  mIoU9 {r['miou9']:.4f}  "
                  f"OA-all {r['oa_all']:.4f}  F1-all {r['f1_all']:.4f}  | thesis protocol: "
                  f"OA9 {r['oa9_thesis']:.4f}  F1-9 {r['f1_9_thesis']:.4f}", flush=True)

    retrain = set(args.train.split(",")) - {"none"}

    def fit(label: str, cfg: dict, train_blocks, val_blocks) -> dict:
        """Train, or (not in --train) read the checkpoint an earlier run wrote."""
        if label not in retrain:
            return load_checkpoint(cfg["train"]["output"])
        t = time.perf_counter()
        ck = train(cfg, progress=False, blocks=(train_blocks, val_blocks))
        timings[label] = time.perf_counter() - t
        return ck

    timings = {}
    # 1. the context model on the automatic labels
    ck = fit("context", config, train_auto, val_auto)
    report("context (auto labels)", network(ck))
    if args.ship and "context" in retrain:
        shipped = REPO / "hdgis" / "data" / "models" / "context.pt"
        ck["config"]["train"]["output"] = str(shipped.relative_to(REPO))
        save_checkpoint(ck, shipped, overwrite=True)
        toml = shipped.with_suffix(".toml")  # say how to reproduce it from the repository root
        toml.write_text(toml.read_text().replace(
            f"# Reproduce it: hdgis train {toml}",
            "# Reproduce it: bench/learn_acceptance.py makes the training files and this model;\n"
            "# with those files in place, `hdgis train hdgis/data/models/context.toml` trains the same configuration"))
        print(f"wrote {shipped.relative_to(REPO)} and its resolved config beside it", flush=True)
    # 2. the same on truth
    truth_blocks = relabel(blocks, truth_of)
    train_truth, val_truth = split_blocks(truth_blocks, d["val_fraction"], 0)
    config_t = resolve_config({"data": {"label": "truth"},
                               "train": {"epochs": args.epochs, "max_minutes": args.minutes,
                                         "output": str(CACHE / "acc_context_truth.pt")}})
    ck_t = fit("context_truth", config_t, train_truth, val_truth)
    report("context (truth labels)", network(ck_t))
    # 3. GeoPointNet, the thesis' baseline: xyz + normals, Algorithm 1 batches, focal + CE, and
    # as in the thesis' Table 5.6 the unused classes (other) ignored in training: it is scored
    # by the thesis protocol only (its "other" column is never trained)
    config_g = resolve_config({"data": {"features": ["xyz", "normals"]}, "model": {"name": "geopointnet"},
                               "train": {"epochs": args.epochs, "max_minutes": args.minutes / 2,
                                         "batch": 8, "lr": 0.001, "ignore_other": True,
                                         "output": str(CACHE / "acc_geo.pt")}})
    ck_g = fit("geopointnet", config_g, geometric(train_auto), geometric(val_auto))
    report("GeoPointNet", network(ck_g), geo=True)
    # 4. the classic baseline: the same multi-scale features, gradient boosting
    t = time.perf_counter()
    gb = fit_boosting(train_auto)
    timings["boosting"] = time.perf_counter() - t
    report("eigen-features + boosting", boosting_scores(gb, classes))

    base = results["context (auto labels)"]
    print()
    print(f"auto / truth mIoU (9 classes): {base['miou9'] / results['context (truth labels)']['miou9']:.3f}")
    print(f"robustness: OA9 {base['oa9']:.4f} -> {results['context (auto labels)_robust']['oa9']:.4f} "
          f"({100 * (base['oa9'] - results['context (auto labels)_robust']['oa9']):+.2f} points lost)")
    print("training seconds:", {k: round(v) for k, v in timings.items()})
    if retrain != {"context", "context_truth", "geopointnet"} and args.json.exists():
        # keep the training times of the runs that trained the others
        timings = {**json.loads(args.json.read_text()).get("timings", {}), **timings}
    args.json.write_text(json.dumps({"results": results, "timings": timings}, indent=1))


if __name__ == "__main__":
    main()
