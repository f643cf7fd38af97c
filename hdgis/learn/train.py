"""Training: a resolved configuration (:mod:`hdgis.learn.config`) in, a checkpoint
(:mod:`hdgis.learn.checkpoint`) and its resolved configuration out.

The loop is Lightning-style apart from the data (:mod:`hdgis.learn.data`) and the networks
(:mod:`hdgis.learn.models`): blocks are drawn class-balanced, jittered, collated into one
batch of voxel pyramids, and scored on whole validation tiles after every epoch; the best
epoch by validation macro-F1 is kept.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from time import perf_counter as _clock

import numpy as np
import torch

from hdgis.catalog import Catalog, Remap, load_catalog
from hdgis.errors import InputError
from hdgis.evaluate import evaluate
from hdgis.lasio import read_cloud
from hdgis.learn.checkpoint import FORMAT, save_checkpoint
from hdgis.learn.data import IGNORE, Block, class_names, cloud_blocks, model_labels, n_classes, split_blocks
from hdgis.learn.features import feature_columns
from hdgis.learn.models import ContextNet, build_model, focal_ce_loss

log = logging.getLogger(__name__)

def pick_device(name: str = "auto") -> torch.device:
    """``auto``: CUDA when a GPU is present, else the CPU."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(name)
    except RuntimeError:
        raise InputError(f"device {name!r}: expected auto, cpu, cuda or cuda:N") from None
    if device.type == "cuda" and (device.index or 0) >= torch.cuda.device_count():
        raise InputError(f"device {name!r}: this machine has {torch.cuda.device_count()} CUDA device(s)")
    if device.type not in ("cpu", "cuda"):
        raise InputError(f"device {name!r}: expected auto, cpu, cuda or cuda:N")
    return device


# ---- batches --------------------------------------------------------------------------------

def jitter_features(features: np.ndarray, columns: Sequence[str], rng: np.random.Generator) -> np.ndarray:
    """One block's features as another scanner and another street might give them.

    Heights (``height``, ``top``) are scaled by one factor in [0.8, 1.25] (the same kind of
    object is not equally tall on every street), the log intensity ratio is shifted by
    N(0, 0.3) or, one block in five, zeroed (another calibration, or none), and the shape
    features get N(0, 0.02) noise. The model then cannot lean on one training map's exact
    object heights or one scanner's reflectance scale.

    >>> f = np.ones((4, 3), np.float32)
    >>> out = jitter_features(f, ["height", "intensity", "planarity@0.2"], np.random.default_rng(0))
    >>> out.shape, bool(np.all(out[:, 0] == out[0, 0])), bool(0.8 <= out[0, 0] <= 1.25)
    ((4, 3), True, True)
    """
    out = features.copy()
    for i, name in enumerate(columns):
        if name in ("height", "top"):
            out[:, i] *= np.float32(np.exp(rng.uniform(np.log(0.8), np.log(1.25))))
        elif name == "intensity":
            out[:, i] = 0.0 if rng.random() < 0.2 else out[:, i] + np.float32(rng.normal(0.0, 0.3))
        elif "@" in name:
            out[:, i] += rng.normal(0.0, 0.02, len(out)).astype(np.float32)
    return out


def collate(blocks: Sequence[Block], device: torch.device, rotate: np.random.Generator | None = None,
            jitter: Sequence[str] | None = None) -> dict:
    """Concatenate blocks into one batch (indices offset per block); with ``rotate`` (a
    generator) each block turned about z, with ``jitter`` (the feature column names) its
    features jittered too (:func:`jitter_features`)."""
    n_levels = len(blocks[0].pyramid.levels)
    feats, labels = [], []
    xyz: list[list[np.ndarray]] = [[] for _ in range(n_levels)]
    nbr: list[list[np.ndarray]] = [[] for _ in range(n_levels)]
    parent: list[list[np.ndarray]] = [[] for _ in range(n_levels)]
    offsets = [0] * n_levels
    for b in blocks:
        feats.append(b.features if jitter is None or rotate is None else jitter_features(b.features, jitter, rotate))
        labels.append(b.labels)
        R = None
        if rotate is not None:
            a = rotate.uniform(0, 2 * math.pi)
            R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]], np.float32)
        for i, level in enumerate(b.pyramid.levels):
            xyz[i].append(level.xyz if R is None else level.xyz @ R.T)
            nbr[i].append(level.neighbours + offsets[i])
            nxt = offsets[i + 1] if i + 1 < n_levels else 0
            parent[i].append(level.parent + nxt)
        for i, level in enumerate(b.pyramid.levels):
            offsets[i] += len(level.xyz)

    def t(arrays, dtype):
        return torch.from_numpy(np.concatenate(arrays)).to(device=device, dtype=dtype)

    return {"features": t(feats, torch.float32), "labels": t(labels, torch.int64),
            "xyz": [t(a, torch.float32) for a in xyz], "neighbours": [t(a, torch.int64) for a in nbr],
            "parent": [t(a, torch.int64) for a in parent]}


def forward_blocks(model: torch.nn.Module, name: str, blocks: Sequence[Block], device: torch.device,
                   rotate: np.random.Generator | None = None,
                   jitter: Sequence[str] | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Level-0 logits and labels of a batch of blocks, for either model.

    GeoPointNet sees each block normalised by its own mean and std (the thesis'
    Algorithm 1, without the downsampling, so every voxel gets a prediction).
    """
    if name == "geopointnet":
        logits, labels = [], []
        for b in blocks:
            x = torch.from_numpy(b.features).to(device)
            x = (x - x.mean(dim=0)) / x.std(dim=0, unbiased=False).clamp_min(1e-6)
            logits.append(model(x[None])[0])
            labels.append(torch.from_numpy(b.labels).to(device))
        return torch.cat(logits), torch.cat(labels)
    batch = collate(blocks, device, rotate, jitter)
    return model(batch), batch["labels"]


# ---- training -------------------------------------------------------------------------------

@dataclass
class Dataset:
    blocks: list[Block]
    columns: list[str]
    remap: Remap
    catalog: Catalog


def load_blocks(paths: Sequence[str | Path], config: dict, catalog: Catalog, remap: Remap) -> list[Block]:
    """Every block of every file, labelled by the configured label dimension and remapping."""
    d = config["data"]
    blocks: list[Block] = []
    for path in paths:
        cloud = read_cloud(path)
        labels = model_labels(cloud, d["label"], remap, catalog, str(path))
        blocks += cloud_blocks(cloud, d["features"], d["scales"], d["k"], d["tile"], d["margin"], labels)
    return blocks


def class_weights(blocks: Sequence[Block], classes: int, kind: str = "sqrt") -> torch.Tensor:
    """Inverse (``inverse``) or inverse square-root (``sqrt``) class frequencies, normalised
    to mean 1 over the present classes: with ``inverse`` every class weighs the same in all."""
    counts = np.zeros(classes, np.float64)
    for b in blocks:
        y = b.labels[b.labels != IGNORE]
        counts += np.bincount(y, minlength=classes)[:classes]
    if kind not in ("inverse", "sqrt"):
        raise InputError(f"[train] weights = {kind!r}: expected 'inverse' or 'sqrt'")
    power = 1.0 if kind == "inverse" else 0.5
    w = np.where(counts > 0, np.maximum(counts, 1.0) ** -power, 0.0)
    w = w / w[counts > 0].mean() if (counts > 0).any() else np.ones(classes)
    return torch.tensor(w, dtype=torch.float32)


def block_sampler(blocks: Sequence[Block], classes: int, kind: str = "balanced"):
    """A function of a generator giving one epoch's block order.

    ``uniform``: every block once. ``balanced``: as many draws, with replacement, each block
    with probability proportional to the inverse-frequency weight of its voxels (half of
    it spread evenly), so that the few tiles holding rare objects come round often.
    """
    if kind not in ("balanced", "uniform"):
        raise InputError(f"[train] sampling = {kind!r}: expected 'balanced' or 'uniform'")
    if kind == "uniform" or len(blocks) < 2:
        return lambda rng: rng.permutation(len(blocks))
    inverse = class_weights(blocks, classes, "inverse").numpy().astype(np.float64)
    mass = np.array([inverse[b.labels[b.labels != IGNORE]].sum() for b in blocks])
    p = 0.5 * mass / max(mass.sum(), 1e-12) + 0.5 / len(blocks)
    return lambda rng: rng.choice(len(blocks), len(blocks), p=p / p.sum())


def without_other(labels: torch.Tensor, other: int) -> torch.Tensor:
    """``labels`` with the remap's default class (``other``) made IGNORE: the thesis trained
    and scored its nine classes only (Table 5.6, "excluding ignored index").

    >>> without_other(torch.tensor([0, 3, 0, IGNORE]), 0).tolist()
    [-100, 3, -100, -100]
    """
    return labels.masked_fill(labels == other, IGNORE)


def score(model: torch.nn.Module, name: str, blocks: Sequence[Block], device: torch.device,
          classes: int, other: int | None = None) -> dict[str, float]:
    """Voxel OA, and macro-F1 / mIoU over the model classes but 0, of ``blocks``; with
    ``other`` (a model that ignores that class) its voxels are not scored and it is never
    predicted."""
    model.eval()
    truth, pred = [], []
    with torch.no_grad():
        for b in blocks:
            logits, labels = forward_blocks(model, name, [b], device)
            if other is not None:
                labels = without_other(labels, other)
                logits[:, other] = -torch.inf
            truth.append(labels.cpu().numpy())
            pred.append(logits.argmax(dim=1).cpu().numpy())
    t, p = np.concatenate(truth), np.concatenate(pred)
    report = evaluate(t, p, ignore=[IGNORE], score_labels=range(1, classes))
    return {"oa": report.accuracy, "macro_f1": report.macro["f1"], "miou": report.miou}


def train(config: dict, progress: bool = True, blocks: tuple[list[Block], list[Block]] | None = None) -> dict:
    """Train the configured model; write the best checkpoint (by validation macro-F1) and
    the resolved config beside it; return the checkpoint dict.

    ``blocks`` (train, validation) skips reading the configured files (tests, benchmarks).
    """
    from tqdm import tqdm

    d, m, tr = config["data"], config["model"], config["train"]
    output = Path(tr["output"])
    catalog = load_catalog(Path(d["classes"]) if d["classes"] else None)
    remap = catalog.remap(d["remap"])
    classes = n_classes(remap)
    torch.manual_seed(tr["seed"])
    rng = np.random.default_rng(tr["seed"])
    device = pick_device(tr["device"])
    if blocks is None:
        if not d["train"]:
            raise InputError("[data] train: no training files")
        all_blocks = load_blocks(d["train"], config, catalog, remap)
        if d["val"]:
            train_blocks, val_blocks = all_blocks, load_blocks(d["val"], config, catalog, remap)
        else:
            train_blocks, val_blocks = split_blocks(all_blocks, d["val_fraction"], tr["seed"])
    else:
        train_blocks, val_blocks = blocks
    if not train_blocks:
        raise InputError(f"[data] train {d['train']}: no training tile holds labelled points")
    columns = feature_columns(d["features"], d["scales"])
    model = build_model(config, len(columns), classes).to(device)
    if isinstance(model, ContextNet):
        stacked = np.concatenate([b.features for b in train_blocks])
        model.mean.copy_(torch.from_numpy(stacked.mean(axis=0)))
        model.std.copy_(torch.from_numpy(np.maximum(stacked.std(axis=0), 1e-6)))
    weights = class_weights(train_blocks, classes, tr["weights"]).to(device)
    optimiser = torch.optim.AdamW(model.parameters(), lr=tr["lr"], weight_decay=tr["weight_decay"])
    steps_per_epoch = max(1, math.ceil(len(train_blocks) / tr["batch"]))
    # one cycle over the whole run (warm-up, then cosine decay to ~0): a constant high rate
    # at the end left the best checkpoint to chance between runs
    schedule = torch.optim.lr_scheduler.OneCycleLR(optimiser, max_lr=tr["lr"], pct_start=0.1,
                                                   total_steps=steps_per_epoch * tr["epochs"])
    draw = block_sampler(train_blocks, classes, tr["sampling"])
    best, best_state, stale, history = -1.0, None, 0, []
    planned = tr["epochs"]
    started = _clock()
    for epoch in range(tr["epochs"]):
        if epoch >= planned:
            break
        model.train()
        order = draw(rng)
        steps = range(0, steps_per_epoch * tr["batch"], tr["batch"])
        bar = tqdm(steps, desc=f"epoch {epoch + 1}/{tr['epochs']}", disable=not progress, leave=False)
        t0, losses = _clock(), []
        for s in bar:
            batch = [train_blocks[i] for i in order[s:s + tr["batch"]]]
            if m["name"] == "geopointnet":
                batch = [_thesis_sample(b, tr["n_points"], rng) for b in batch]
            logits, labels = forward_blocks(model, m["name"], batch, device, rotate=rng,
                                            jitter=columns if tr["augment"] else None)
            if tr["ignore_other"]:
                labels = without_other(labels, remap.default)
            loss = focal_ce_loss(logits, labels, weights, tr["gamma"], tr["alpha"])
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            schedule.step()
            losses.append(float(loss.detach()))
            bar.set_postfix(loss=f"{np.mean(losses):.4f}")
        val = score(model, m["name"], val_blocks or train_blocks, device, classes,
                    remap.default if tr["ignore_other"] else None)
        seconds = _clock() - t0
        history.append({"epoch": epoch + 1, "loss": float(np.mean(losses)) if losses else 0.0,
                        "seconds": seconds, "lr": optimiser.param_groups[0]["lr"], **val})
        if epoch == 0 and tr["max_minutes"]:
            planned = epochs_within(tr["epochs"], _clock() - started, 60 * tr["max_minutes"])
            if planned < tr["epochs"]:
                # anneal within the epochs that fit: a run cut off by the clock mid-schedule
                # ended at a high learning rate and kept a checkpoint of chance (make demo)
                log.info("time budget: %d of %d epochs fit; the learning rate anneals over those",
                         planned, tr["epochs"])
                schedule = _anneal(optimiser, steps_per_epoch * (planned - 1))
        line = (f"epoch {epoch + 1}: loss {history[-1]['loss']:.4f}, val OA {val['oa']:.4f}, "
                f"macro-F1 {val['macro_f1']:.4f}, mIoU {val['miou']:.4f} ({seconds:.1f} s)")
        if progress:
            tqdm.write(line)
        log.info(line)
        if val["macro_f1"] > best:
            best, stale = val["macro_f1"], 0
            best_state = {k: v.detach().cpu().clone() for k, v in model.state_dict().items()}
        else:
            stale += 1
            if stale >= tr["patience"]:
                break
        if tr["max_minutes"] and _clock() - started > 60 * tr["max_minutes"]:
            break
    checkpoint = {
        "format": FORMAT, "model": m["name"], "state_dict": best_state or model.state_dict(),
        "config": config, "features": list(d["features"]), "columns": columns,
        "classes": {"remap": remap.name, "version": remap.version, "names": class_names(remap)},
        "history": history,
    }
    save_checkpoint(checkpoint, output, overwrite=True)
    return checkpoint


def epochs_within(epochs: int, first_epoch_seconds: float, budget_seconds: float) -> int:
    """How many of ``epochs`` fit the time budget, judged by the first (done) epoch's time.

    >>> epochs_within(8, 70.0, 300.0), epochs_within(8, 30.0, 600.0), epochs_within(8, 400.0, 300.0)
    (4, 8, 1)
    """
    return max(1, min(epochs, int(budget_seconds // max(first_epoch_seconds, 1e-9))))


def _anneal(optimiser: torch.optim.Optimizer, steps: int) -> torch.optim.lr_scheduler.LambdaLR:
    """The rest of a one-cycle schedule from its peak: a cosine decay of the current rate
    over ``steps`` optimiser steps, to the full cycle's final rate (peak / 25 / 1e4)."""
    final = 1.0 / (25.0 * 1e4)

    def factor(step: int) -> float:
        return final + (1.0 - final) * 0.5 * (1.0 + math.cos(math.pi * min(step, steps) / max(steps, 1)))
    for group in optimiser.param_groups:  # LambdaLR scales the rate it finds at its start
        group["lr"] = group["initial_lr"] = group["max_lr"]
    return torch.optim.lr_scheduler.LambdaLR(optimiser, factor)


def _thesis_sample(b: Block, n_points: int, rng: np.random.Generator) -> Block:
    """Algorithm 1's downsampling: at most ``n_points`` labelled voxels of the block."""
    keep = np.flatnonzero(b.labels != IGNORE)
    if len(keep) > n_points:
        keep = np.sort(rng.choice(keep, n_points, replace=False))
    return Block(b.origin, b.pyramid, b.features[keep], b.labels[keep], b.points, b.core)
