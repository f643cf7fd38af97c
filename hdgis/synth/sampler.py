"""Map layers -> labelled synthetic point cloud (thesis section 4.2).

Every triangle of the sampled mesh layers gets points by the configured
method (:mod:`hdgis.synth.surface`); the objects of the volumetric classes are
filled as well (:mod:`hdgis.synth.volume`); lane points under road marks,
crosswalks and parking spaces are removed (:mod:`hdgis.synth.overlay`), so
that a mark's points all carry the mark's class. Each point carries:

``classification``
    the ASPRS LAS code of its class (``Catalog.asprs``), uint8;
``class_id``
    the project class id of the catalog, int16;
``feature_id``
    the row of its source feature in its layer, int32 (-1: none);
``layer_id``
    the source layer, uint8, as its index in GDAL's dataset layer order
    (:data:`hdgis.layers.LAYER_ORDER`: 2 RoadMark, 3 RoadObject, 4 Lane,
    5 RoadSignal), so ``(layer_id, feature_id)`` names the feature;
``synthetic``, ``return_number``, ``number_of_returns``
    1, 1 and 1: LAS' flag for points not measured by a scanner, each its only return.
"""

from __future__ import annotations

import warnings
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import geopandas as gpd
import numpy as np
import pandas as pd

from hdgis._budget import check_memory
from hdgis._parallel import thread_count
from hdgis.catalog import SURFACE, UNMAPPED, Catalog, load_catalog
from hdgis.errors import HdgisWarning, InputError
from hdgis.lasio import PointCloud
from hdgis.layers import LAYER_ORDER, triangles
from hdgis.mapio import read_layers
from hdgis.synth import overlay, surface, volume
from hdgis.synth.config import SynthConfig
from hdgis.synth.summary import LayerStats, SynthSummary, class_stats

#: Internal class of features left out on purpose (never written): unpainted marks and
#: the catalog's surface treatments alike.
_SKIPPED = SURFACE
#: Layer code of the ``layer_id`` dimension: index in GDAL's layer order.
LAYER_CODES = {name: i for i, name in enumerate(LAYER_ORDER)}


@dataclass
class SynthResult:
    """The cloud and its summary."""

    cloud: PointCloud
    summary: SynthSummary


def sample(layers: dict[str, gpd.GeoDataFrame], config: SynthConfig | None = None,
           catalog: Catalog | str | Path | None = None, *, workers: int | None = None) -> SynthResult:
    """Sample the mesh layers into a labelled cloud, with a summary of what was done.

    Layers of ``config.layers`` absent from ``layers`` are skipped silently
    (a map without signals is normal). Features that no catalog rule maps, and
    degenerate triangles, are skipped with one :class:`HdgisWarning` per layer
    naming them and the count of triangles skipped. ``workers`` threads
    sample the chunks (default: the CPUs available, at most 4); the cloud does
    not depend on it.
    """
    config = config or SynthConfig()
    catalog = catalog if isinstance(catalog, Catalog) else load_catalog(catalog)
    volumetric_ids = _class_ids(catalog, config.volumetric_classes, "volumetric class")
    overlay_ids = _class_ids(catalog, config.overlay_classes, "overlay class")
    crs = next((g.crs for g in layers.values() if getattr(g, "crs", None) is not None), None)

    # Pass 1: triangles, classes and counts of every layer (cheap, per triangle).
    stats: dict[str, LayerStats] = {}
    plans: list[_LayerPlan] = []
    overlay_tris: list[np.ndarray] = []
    class_area: dict[int, float] = {}
    class_volume: dict[int, float] = {}
    fills: list[tuple] = []  # volumetric bodies to fill, per layer
    for name in config.layers:
        if name not in layers:
            continue
        gdf = layers[name]
        st = stats[name] = LayerStats(name, features=len(gdf))
        tris, row = triangles(gdf)
        st.triangles = len(tris)
        feature_class = _classify(catalog, name, gdf)
        tri_class = feature_class[row] if len(row) else np.zeros(0, np.int64)
        if name == "RoadMark" and config.skip_mark_types:
            unpainted = np.isin(np.char.lower(_column(gdf, "Type").astype(str)),
                                [t.lower() for t in config.skip_mark_types])
            feature_class = np.where(unpainted, _SKIPPED, feature_class)
            tri_class = feature_class[row] if len(row) else tri_class
        st.skipped = int((tri_class == _SKIPPED).sum())
        mapped = (tri_class != UNMAPPED) & (tri_class != _SKIPPED)
        st.unmapped = int((tri_class == UNMAPPED).sum())
        if st.unmapped:
            types = _column(gdf, "Type")[feature_class == UNMAPPED]
            st.unmapped_types = pd.Series(types).value_counts().to_dict()
            listed = ", ".join(f"{t or '(empty)'} ({n})" for t, n in st.unmapped_types.items())
            warnings.warn(f"layer {name}: {int((feature_class == UNMAPPED).sum())} features match no "
                          f"rule of the class catalog {catalog.source} (types: {listed}); "
                          f"{st.unmapped} triangles skipped", HdgisWarning, stacklevel=2)
        ok, area = surface.valid_mask(tris)
        st.degenerate = int((mapped & ~ok).sum())
        if st.degenerate:
            warnings.warn(f"layer {name}: {st.degenerate} degenerate triangles (zero area or "
                          f"non-finite vertices) skipped", HdgisWarning, stacklevel=2)
        usable = mapped & ok
        is_volumetric = usable & np.isin(tri_class, volumetric_ids)
        chosen = np.flatnonzero(usable & (~is_volumetric | config.volume_surface))
        st.area = float(area[chosen].sum())
        _add(class_area, tri_class[chosen], area[chosen])
        plans.append(_LayerPlan(name, tris[chosen], area[chosen], tri_class[chosen], row[chosen],
                                round(min(config.density * st.area, 2.0**62))))  # capped: inf must not overflow int
        if name != "Lane":
            overlay_tris.append(tris[usable & np.isin(tri_class, overlay_ids)])
        if config.volume_density > 0 and is_volumetric.any():
            fills.append((name, tris, row, tri_class, is_volumetric))

    # Pass 2: stream the points chunk by chunk into preallocated arrays. One
    # pool of ``workers`` threads does all the work, so no more threads than
    # workers compete for the cores and the GIL (a volume thread of its own
    # beside the sampling threads made gaussian no faster on 2 threads than on
    # one): first the overlay index and the volumes (trimesh welding, ray
    # parity; their points come last, their draws are from generators of their
    # own), then every layer's chunks, in order (no pipeline bubble between
    # layers). The overlay test, the labels and the class counts of a chunk are
    # computed in its worker (the Lane chunks wait there for the index while
    # the other workers sample); this thread only copies the chunks into place.
    workers = thread_count(workers)

    def fill_volumes() -> list[tuple[list[dict[str, np.ndarray]], float, int]]:
        return [_fill(tris, row, tri_class, is_volumetric, config,
                      np.random.default_rng([config.seed, 100 + LAYER_CODES[name]]), name, class_volume, catalog)
                for name, tris, row, tri_class, is_volumetric in fills]

    def overlay_index() -> overlay.TriangleIndex | None:
        flat = np.concatenate(overlay_tris) if overlay_tris else np.zeros((0, 3, 3))
        return overlay.TriangleIndex(flat) if len(flat) else None

    capacity = sum(p.total for p in plans) + sum(_volume_bound(job, config.volume_density) for job in fills)
    _check_capacity(capacity, plans, config)
    pool = ThreadPoolExecutor(workers) if workers > 1 else None
    try:
        index = pool.submit(overlay_index) if pool else overlay_index()
        filling = pool.submit(fill_volumes) if pool and fills else None
        out = _Output(capacity)
        class_points: dict[int, int] = {}
        jobs, job_layer = [], []
        for plan in plans:
            rng = np.random.default_rng([config.seed, LAYER_CODES[plan.layer]])
            label = partial(_label, tri_class=plan.tri_class.astype(np.int16),
                            tri_asprs=catalog.asprs(plan.tri_class).astype(np.uint8),
                            tri_row=plan.row.astype(np.int32),
                            index=index if plan.layer == "Lane" else None,
                            tolerance=config.overlay_tolerance)
            for job in surface.chunk_jobs(plan.tris, plan.area, config.sampling, config.density, rng,
                                          config.gaussian_sigma):
                jobs.append(partial(_then_label, job, label))
                job_layer.append(plan.layer)
        for layer, (points, class_id, classification, feature, removed, counts) in zip(
                job_layer, surface.run_in_order(jobs, workers, pool)):
            out.append(points, class_id, classification, feature, LAYER_CODES[layer])
            st = stats[layer]
            st.overlay_removed += removed
            st.points += len(points)
            for key, count in counts:
                class_points[key] = class_points.get(key, 0) + count
        filled = filling.result() if filling else fill_volumes()
    finally:
        if pool:
            pool.shutdown(cancel_futures=True)
    for (name, *_), (parts, volume_total, open_count) in zip(fills, filled):
        st = stats[name]
        st.volume, st.open_volumes = volume_total, open_count
        if open_count:
            warnings.warn(f"layer {name}: {open_count} bodies of volumetric objects are not closed "
                          f"meshes; only their surfaces are sampled", HdgisWarning, stacklevel=2)
        for part in parts:
            out.append(part["xyz"], part["class_id"], part["classification"],
                       part["feature_id"], part["layer_id"])
            st.points += len(part["xyz"])
            if len(part["xyz"]):
                cid = int(part["class_id"][0])  # one class per body
                class_points[cid] = class_points.get(cid, 0) + len(part["xyz"])
    cloud = out.cloud(crs)
    return SynthResult(cloud, SynthSummary(stats, class_stats(class_points, catalog, class_area, class_volume)))


#: Bytes a sampled point costs until it is written: the output arrays, the
#: PointCloud and laspy's record copy, and the sampling temporaries of a chunk.
BYTES_PER_POINT = 120


def _check_capacity(capacity: int, plans: list[_LayerPlan], config: SynthConfig) -> None:
    """Refuse, before sampling, a cloud that would not fit in memory, naming its cause."""
    largest = max((p for p in plans if len(p.area)), key=lambda p: p.area.max(), default=None)
    where = ""
    if largest is not None:
        i = int(np.argmax(largest.area))
        where = (f"; largest triangle: layer {largest.layer} feature {int(largest.row[i])}, "
                 f"{largest.area[i]:.3g} m²")
    check_memory(float(capacity) * BYTES_PER_POINT,
                 f"sampling {capacity:.3g} points (density {config.density:g} /m², volume density "
                 f"{config.volume_density:g} /m³{where})")


@dataclass
class _LayerPlan:
    layer: str
    tris: np.ndarray
    area: np.ndarray
    tri_class: np.ndarray
    row: np.ndarray
    total: int


class _Output:
    """Preallocated point arrays filled chunk by chunk (one copy of each point, ever)."""

    def __init__(self, capacity: int) -> None:
        self.xyz = np.empty((capacity, 3))
        self.class_id = np.empty(capacity, np.int16)
        self.classification = np.empty(capacity, np.uint8)
        self.feature_id = np.empty(capacity, np.int32)
        self.layer_id = np.empty(capacity, np.uint8)
        self.size = 0

    def append(self, points: np.ndarray, class_id: np.ndarray, classification: np.ndarray,
               feature: np.ndarray, code: int | np.ndarray) -> None:
        lo, hi = self.size, self.size + len(points)
        if hi > len(self.class_id):
            self._grow(hi)
        self.xyz[lo:hi] = points
        self.class_id[lo:hi] = class_id
        self.classification[lo:hi] = classification
        self.feature_id[lo:hi] = feature
        self.layer_id[lo:hi] = code
        self.size = hi

    def _grow(self, needed: int) -> None:
        # Only when the volumes hold more points than their bound (overlapping bodies).
        capacity = max(needed, 2 * len(self.class_id))
        for name in ("xyz", "class_id", "classification", "feature_id", "layer_id"):
            old = getattr(self, name)
            new = np.empty((capacity,) + old.shape[1:], old.dtype)
            new[:self.size] = old[:self.size]
            setattr(self, name, new)

    def cloud(self, crs) -> PointCloud:
        n = self.size
        ones = np.ones(n, np.uint8)  # LAS: synthetic (not scanned), the first of one return
        dims = {"classification": self.classification[:n], "class_id": self.class_id[:n],
                "feature_id": self.feature_id[:n], "layer_id": self.layer_id[:n],
                "synthetic": ones, "return_number": ones, "number_of_returns": ones}
        return PointCloud(self.xyz[:n], dims, crs)


def sample_layers(layers: dict[str, gpd.GeoDataFrame], config: SynthConfig | None = None,
                  catalog: Catalog | str | Path | None = None) -> PointCloud:
    """The labelled synthetic cloud of ``layers`` (see :func:`sample` for the summary)."""
    return sample(layers, config, catalog).cloud


def synthesize(map_path: str | Path, config: SynthConfig | None = None,
               catalog: Catalog | str | Path | None = None, **xodr_options) -> PointCloud:
    """The labelled synthetic cloud of a map file (``.xodr`` or ``.gpkg``).

    ``xodr_options`` (``epsilon``, ...) go to :func:`hdgis.mapio.read_layers`
    for OpenDRIVE input.
    """
    config = config or SynthConfig()
    return sample(read_layers(map_path, layers=config.layers, **xodr_options), config, catalog).cloud


# ---- helpers ------------------------------------------------------------------

def _class_ids(catalog: Catalog, names: tuple[str, ...], what: str) -> np.ndarray:
    unknown = [n for n in names if n not in catalog.by_name]
    if unknown:
        raise InputError(f"{what} {', '.join(map(repr, unknown))} is not in the class catalog "
                         f"{catalog.source}")
    return np.array([catalog.by_name[n].id for n in names], np.int64)


def _column(gdf: gpd.GeoDataFrame, name: str) -> np.ndarray:
    if name not in gdf.columns:
        return np.full(len(gdf), "", object)
    return gdf[name].fillna("").astype(str).to_numpy(object)


def _classify(catalog: Catalog, layer: str, gdf: gpd.GeoDataFrame) -> np.ndarray:
    names = _column(gdf, "Name") if "Name" in gdf.columns else None
    dynamic = None
    if "Dynamic" in gdf.columns:
        raw = gdf["Dynamic"]
        if raw.dtype == object:
            dynamic = raw.fillna("").astype(str).str.lower().isin(["1", "yes", "true"]).to_numpy()
        else:
            dynamic = pd.to_numeric(raw, errors="coerce").fillna(0).to_numpy() != 0
    return catalog.classify(layer, _column(gdf, "Type"), names, dynamic)


def _dims(points: np.ndarray, class_id: np.ndarray, feature: np.ndarray, layer: str) -> dict:
    return {"xyz": points, "class_id": class_id.astype(np.int16),
            "feature_id": feature.astype(np.int32),
            "layer_id": np.full(len(points), LAYER_CODES[layer], np.uint8)}


def _add(table: dict[int, float], keys: np.ndarray, values: np.ndarray) -> None:
    if len(keys) == 0:
        return
    unique, inverse = np.unique(keys, return_inverse=True)
    for key, total in zip(unique.tolist(), np.bincount(inverse, weights=values).tolist()):
        table[key] = table.get(key, 0.0) + total


def _label(points: np.ndarray, which: np.ndarray, tri_class: np.ndarray, tri_asprs: np.ndarray,
           tri_row: np.ndarray, index: overlay.TriangleIndex | Future | None, tolerance: float):
    """(points, class_id, classification, feature_id, removed, class counts) of a chunk.

    With an ``index`` of overlays (or the future of one), the points lying on
    them are removed first. The class counts are ``(class id, points)`` pairs.
    """
    if isinstance(index, Future):
        index = index.result()
    removed = 0
    if index is not None:
        covered = index.covers(points, tolerance)
        removed = int(np.count_nonzero(covered))
        if removed:
            keep = np.logical_not(covered, out=covered)
            points, which = points[keep], which[keep]
    # ``which`` indexes the layer's triangles by construction: no bounds checks.
    labels = tuple(np.take(table, which, mode="clip") for table in (tri_class, tri_asprs, tri_row))
    # Points per class, here in the worker: per triangle, then summed per class.
    per_triangle = np.bincount(which, minlength=len(tri_class))
    present = np.flatnonzero(per_triangle)
    classes, inverse = np.unique(tri_class[present], return_inverse=True)
    totals = np.bincount(inverse, weights=per_triangle[present], minlength=len(classes))
    counts = list(zip(classes.tolist(), totals.astype(np.int64).tolist()))
    return (points, *labels, removed, counts)


def _then_label(job, label):
    return label(*job())


def _volume_bound(job: tuple, density: float) -> int:
    """At least the points :func:`_fill` makes of ``job``, unless its bodies overlap.

    Each feature's bounding box at ``density``, plus one per triangle for the
    rounding of each body's count (a body has four triangles at least).
    """
    _, tris, row, _, is_volumetric = job
    chosen = np.flatnonzero(is_volumetric)
    order = chosen[np.argsort(row[chosen], kind="stable")]
    features, starts = np.unique(row[order], return_index=True)
    low = np.minimum.reduceat(tris[order].min(axis=1), starts, axis=0)
    high = np.maximum.reduceat(tris[order].max(axis=1), starts, axis=0)
    per_body = np.minimum(np.ceil(density * np.prod(high - low, axis=1)), 2.0**62)  # inf-safe
    return int(min(per_body.sum(), 2.0**62)) + len(chosen)


def _fill(tris, row, tri_class, is_volumetric, config, rng, layer, class_volume, catalog):
    """Fill each closed volumetric feature; returns (parts, volume, open count).

    Emits no warning: it may run in a thread of its own; the caller warns.
    """
    chosen = np.flatnonzero(is_volumetric)
    order = chosen[np.argsort(row[chosen], kind="stable")]
    features, starts = np.unique(row[order], return_index=True)
    bounds = np.append(starts, len(order))
    parts, total, open_count = [], 0.0, 0
    for feature, lo, hi in zip(features.tolist(), bounds[:-1], bounds[1:]):
        bodies, n_open = volume.closed_bodies(tris[order[lo:hi]])
        open_count += n_open
        cls = int(tri_class[order[lo]])
        for body in bodies:
            vol = volume.mesh_volume(body, rng)
            points = volume.fill(body, vol, config.volume_density, config.sampling, rng)
            part = _dims(points, np.full(len(points), cls), np.full(len(points), feature), layer)
            part["classification"] = catalog.asprs(part["class_id"])
            parts.append(part)
            class_volume[cls] = class_volume.get(cls, 0.0) + vol
            total += vol
    return parts, total, open_count
