"""Label a scan with a trained model: no map needed.

The scan is read in chunks (laspy's ``chunk_iterator``) keeping only what the features
need (float32 coordinates and the named LAS dimensions: about 14 bytes a point), cut into
the tiles of :mod:`hdgis.learn.data` (each point in exactly one tile's core, each block
with its margin of context), predicted tile by tile, and written out in a second chunked
pass that copies every source dimension and adds the labels. Only one block at a time
goes through the features and the network, so a 50-million-point scan needs well under
4 GB.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import laspy
import numpy as np
import torch

from hdgis._atomic import atomic_output, check_output
from hdgis.catalog import Catalog, load_catalog
from hdgis.errors import InputError
from hdgis.lasio import EXTRA_DIM_DESCRIPTIONS, PointCloud, las_errors
from hdgis.learn.checkpoint import check_classes, load_checkpoint, model_class_ids, restore_model
from hdgis.learn.data import make_block, tiles
from hdgis.learn.features import _DIMENSIONS, FEATURES
from hdgis.learn.train import forward_blocks, pick_device

#: The model that ``hdgis predict`` uses when none is given.
DEFAULT_MODEL = "context.pt"


def default_model() -> Path:
    """Path of the pretrained context model shipped in ``hdgis/data/models``."""
    return Path(str(resources.files("hdgis.data").joinpath("models", DEFAULT_MODEL)))


@dataclass
class Prediction:
    """Per point: model class, catalog class id and softmax confidence of the winner."""

    model_class: np.ndarray   # (N,) int16
    class_id: np.ndarray      # (N,) int16
    confidence: np.ndarray    # (N,) float32
    blocks: np.ndarray        # (N,) int32: how many tiles predicted each point (always 1)


class Predictor:
    """A loaded checkpoint, checked against the catalog, ready to label arrays of points."""

    def __init__(self, model: str | Path | None = None, catalog: Catalog | None = None,
                 device: str = "auto", tile: float | None = None) -> None:
        self.path = Path(model) if model is not None else default_model()
        self.checkpoint = load_checkpoint(self.path)
        self.catalog = catalog or load_catalog()
        check_classes(self.checkpoint, self.catalog, str(self.path))
        self.class_ids = model_class_ids(self.checkpoint, self.catalog)
        self.config = self.checkpoint["config"]
        self.device = pick_device(device)
        self.model = restore_model(self.checkpoint).to(self.device)
        self.features = list(self.checkpoint["features"])
        unknown = [f for f in self.features if f not in FEATURES]
        if unknown:
            raise InputError(f"{self.path}: model reads features this version cannot compute: "
                             f"{', '.join(unknown)} (have: {', '.join(FEATURES)})")
        self.dimensions = sorted({_DIMENSIONS[f] for f in self.features if f in _DIMENSIONS})
        train_config = self.config.get("train", {})
        self.other = (self.catalog.remap(self.config["data"]["remap"]).default
                      if train_config.get("ignore_other") else None)
        # Tiles to predict: the training tile's features are local (neighbourhoods of a few
        # metres), so a larger tile changes only where blocks meet, and it halves the share
        # of margin points computed twice (1.44 -> 1.21 of the scan at 30 -> 60 m, 3 m margin)
        trained = float(self.config["data"]["tile"])
        self.tile = 2.0 * trained if tile is None else float(tile)
        if not (self.tile >= self.config["data"]["margin"] and np.isfinite(self.tile)):
            raise InputError(f"tile {tile}: expected a finite size of at least the margin "
                             f"({self.config['data']['margin']} m)")

    def check_dimensions(self, have: set[str] | list[str], source: str) -> None:
        """A one-line InputError when the scan lacks a dimension the model reads."""
        missing = [d for d in self.dimensions if d not in have]
        if missing:
            raise InputError(f"{source}: lacks {', '.join(missing)}, which model {self.path} reads "
                             f"(its features: {', '.join(self.features)})")

    def predict(self, xyz: np.ndarray, dims: dict[str, np.ndarray],
                progress: Callable[[int], None] | None = None, workers: int | None = None) -> Prediction:
        """Labels for points ``xyz`` (any float dtype) with per-point ``dims``.

        Tiles go through features and network on ``workers`` threads (default: one per CPU,
        at most 4); numpy, scipy and torch release the GIL in their heavy parts, so two
        threads use both cores of a 2-core machine. At most two tiles per worker are in
        flight, so memory stays bounded whatever the scan's size.
        """
        d = self.config["data"]
        n = len(xyz)
        workers = max(1, min(4, os.cpu_count() or 1)) if workers is None else max(1, int(workers))
        model_class = np.zeros(n, np.int16)
        confidence = np.zeros(n, np.float32)
        blocks = np.zeros(n, np.int32)

        def label_tile(core_idx: np.ndarray, block_idx: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            core = np.isin(block_idx, core_idx, assume_unique=True)
            block = make_block(xyz, dims, block_idx, core, self.features, d["scales"], d["k"])
            with torch.no_grad():  # grad mode is per thread
                logits, _ = forward_blocks(self.model, self.checkpoint["model"], [block], self.device)
                if self.other is not None:  # a model of the nine classes only never says other
                    logits[:, self.other] = -torch.inf
                conf, best = torch.softmax(logits.float(), dim=1).max(dim=1)
            voxel = block.pyramid.point_voxel[core]
            return core_idx, best.cpu().numpy()[voxel], conf.cpu().numpy()[voxel]

        def collect(future: Future) -> None:
            core_idx, best, conf = future.result()
            model_class[core_idx], confidence[core_idx] = best, conf
            blocks[core_idx] += 1
            if progress is not None:
                progress(len(core_idx))

        pending: deque[Future] = deque()
        with ThreadPoolExecutor(max_workers=workers) as pool:
            for core_idx, block_idx in tiles(xyz[:, :2], self.tile, d["margin"]):
                pending.append(pool.submit(label_tile, core_idx, block_idx))
                if len(pending) >= 2 * workers:
                    collect(pending.popleft())
            while pending:
                collect(pending.popleft())
        return Prediction(model_class, self.class_ids[model_class].astype(np.int16), confidence, blocks)

    def predict_cloud(self, cloud: PointCloud) -> Prediction:
        self.check_dimensions(set(cloud.dims), "cloud")
        return self.predict(cloud.xyz, cloud.dims)


def predict_file(source: str | Path, output: str | Path, predictor: Predictor, overwrite: bool = False,
                 chunk: int = 2_000_000, progress: bool = True) -> Prediction:
    """Label the scan ``source`` and write it to ``output`` with ``class_id``, ``confidence``
    and the ASPRS code of the class in Classification (point format 6 or above)."""
    from tqdm import tqdm

    source, output = Path(source), Path(output)
    check_output(output, overwrite)
    with las_errors(source), laspy.open(source) as reader:
        header = reader.header
        names = set(header.point_format.dimension_names)
        predictor.check_dimensions(names, str(source))
        n = header.point_count
        origin = np.asarray(header.mins, np.float64)
        xyz = np.empty((n, 3), np.float32)
        dims: dict[str, np.ndarray] = {}
        start = 0
        for points in reader.chunk_iterator(chunk):
            m = len(points)
            xyz[start:start + m] = np.column_stack([np.asarray(points.x) - origin[0],
                                                    np.asarray(points.y) - origin[1],
                                                    np.asarray(points.z) - origin[2]])
            for d in predictor.dimensions:
                values = np.asarray(points[d])  # bit fields have no dtype of their own in the header
                if d not in dims:
                    dims[d] = np.empty(n, values.dtype)
                dims[d][start:start + m] = values
            start += m
    with tqdm(total=n, desc="predict", unit="pt", unit_scale=True, disable=not progress, leave=False) as bar:
        prediction = predictor.predict(xyz, dims, bar.update)
    del xyz, dims
    _write(source, output, prediction, predictor.catalog, overwrite, chunk)
    return prediction


def _write(source: Path, output: Path, prediction: Prediction, catalog: Catalog,
           overwrite: bool, chunk: int) -> None:
    """Copy ``source`` chunk by chunk into ``output`` with the predicted labels added."""
    asprs = catalog.asprs(prediction.class_id).astype(np.uint8)
    with las_errors(source), laspy.open(source) as reader:
        src = reader.header
        fmt = src.point_format.id if src.point_format.id >= 6 else 6
        header = laspy.LasHeader(point_format=fmt, version="1.4")
        header.offsets, header.scales = src.offsets, src.scales
        for vlr in src.vlrs:
            if not isinstance(vlr, laspy.vlrs.known.ExtraBytesVlr):
                header.vlrs.append(vlr)
        extra = list(src.point_format.extra_dimension_names)
        for name in extra:
            header.add_extra_dim(laspy.ExtraBytesParams(name=name, type=src.point_format.dtype()[name]))
        for name, dtype in (("class_id", np.int16), ("confidence", np.float32)):
            if name not in extra:
                header.add_extra_dim(laspy.ExtraBytesParams(
                    name=name, type=dtype, description=EXTRA_DIM_DESCRIPTIONS[name][:31]))
        wanted = set(header.point_format.dimension_names)
        common = [d for d in src.point_format.dimension_names if d in wanted]
        with atomic_output(output, overwrite) as tmp, \
                laspy.open(tmp, mode="w", header=header, do_compress=output.suffix.lower() == ".laz") as writer:
            start = 0
            for points in reader.chunk_iterator(chunk):
                m = len(points)
                record = laspy.ScaleAwarePointRecord.zeros(m, header=header)
                for name in common:
                    record[name] = np.asarray(points[name])
                sl = slice(start, start + m)
                record["classification"] = asprs[sl]
                record["class_id"] = prediction.class_id[sl]
                record["confidence"] = prediction.confidence[sl]
                writer.write_points(record)
                start += m
