"""Label transfer: map classes onto the points of a (registered) scan.

Two methods (:attr:`TransferConfig.method`):

``"knn"``
    The thesis' baseline: a k-nearest-neighbour vote among the synthetic cloud's points
    within ``max_distance``; farther points stay unknown (-1). Copying the class of nearby
    synthetic points fails on real scans (../shared/specs/transfer.md): marks and lanes are
    coplanar so the vote flips at every mark edge, tree crowns are bigger than the map's
    solids, thin poles have few map points, and clutter on mapped ground gets the ground's
    class.

``"map"`` (default when the map layers are given)
    Asks each kind of map element the question that fits it:

    1. **Ground** (Lane, RoadMark and flat RoadObjects such as parking spaces and
       crosswalks): a 2D overlay of their triangles, marks on top of flat objects on top of
       lanes, applied only to points whose height above the mapped ground surface (the
       containing triangle's plane) is within ``ground_tolerance``. Clutter standing on
       mapped ground is above it and is not labelled ground. When the scan has
       ``intensity``, ground points within ``mark_edge_band`` of a mark's edge are then
       decided by their own echo (paint is bright): the overlay alone cannot be sharper
       than the points' horizontal error.
    2. **Solids** (buildings, barriers, obstacles...) and **vegetation** (trees, bushes):
       containment in the object's footprint buffered by ``object_buffer`` (vegetation:
       ``vegetation_buffer``) up to its height (vegetation: plus ``vegetation_top_margin``),
       for points above the ground. A tree's buffer grows with its height (maps often hold
       only the trunk) and, beyond the trunk, starts at its crown base. A point claimed by several objects goes to the nearest
       footprint.
    3. **Thin vertical objects** (poles, street lamps, signs, traffic lights): the scan
       points above ground within ``thin_gate`` of the object's footprint are clustered
       (``thin_cluster_eps``); a cluster is the object when it hugs the footprint (median
       distance <= ``thin_buffer``) or when it is pole-shaped (covers ``thin_min_cover`` of
       the object's height and is no wider than the object plus ``thin_gate``). Points of
       other clusters keep their class only within ``thin_core`` of the footprint.
    4. Everything else (unmapped clutter, unmapped ground) stays unknown (-1).

Output dims: ``class_id`` (int16, catalog id), ``confidence`` (float32, 0..1),
``distance`` (float32, m: to the labelling element; |height| above the ground for ground
classes; NaN where unknown) and ``classification`` (uint8, the catalog's ASPRS code).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import geopandas as gpd
import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from hdgis.catalog import UNKNOWN, UNMAPPED, Catalog, load_catalog
from hdgis.errors import InputError
from hdgis.lasio import PointCloud

__all__ = ["TransferConfig", "transfer_labels", "knn_labels", "MapIndex"]

#: Ground overlay priorities: a mark beats a flat object (parking space, crosswalk),
#: which beats the lane under it.
PRIORITY_MARK, PRIORITY_FLAT, PRIORITY_LANE = 3, 2, 1


@dataclass(frozen=True)
class TransferConfig:
    """Settings of :func:`transfer_labels`.

    Parameters
    ----------
    method : {"map", "knn"}
        ``"map"`` needs the layers; ``"knn"`` only the synthetic cloud.
    transform : 4x4, optional
        Synthetic (map) -> scan transform from :func:`hdgis.register.register`; the scan is
        mapped back into the map frame with its inverse. None = already registered.
    k, max_distance : int, float
        k-NN vote size and gate (m) of the ``"knn"`` method.
    ground_tolerance : float
        |Height above the mapped ground surface| (m) of points labelled with a ground class.
    object_buffer : float
        Footprint buffer (m) of solid objects (buildings, barriers, obstacles).
    vegetation_buffer, vegetation_top_margin : float
        Footprint buffer and height margin (m) of trees and vegetation: real crowns are
        bigger than the map's boxes and cylinders. Bushes and hedges overhang their mapped
        footprint by decimetres, not metres: a wider buffer claims the unmapped bushes and
        clutter beside them (1.5 m gave vegetation IoU 0.61 on the sample town, 0.5 m 0.81);
        trees reach further through ``crown_ratio``.
    thin_gate, thin_buffer, thin_core, thin_cluster_eps, thin_min_cover : float
        Gates of the instance-level decision for thin vertical objects (see module doc).
    tree_classes, crown_ratio, crown_base
        Trees: the footprint buffer is at least ``crown_ratio`` x the tree's height (maps
        often model a tree as its trunk), and beyond ``object_buffer`` of the trunk only
        points above ``crown_base`` x its height count (the crown, not what stands under it).
    vegetation_classes, thin_classes : tuple of int
        Catalog ids treated as vegetation / thin vertical objects (RoadSignal features are
        always thin).
    signal_penalty : float
        Added (m) to a signal's footprint distance when objects compete for a point: a
        sign plate's footprint contains the post it hangs on (0: off; 0.1 helped a
        synthetic street, not the simulated survey).
    signal_bottom_margin : float
        A signal's plate or head hangs on a post: scan points more than this (m) below the
        signal's lowest point are the post. They go to a mapped pole (or other object)
        that reaches them; only where the map has none do they stay the signal's (a
        traffic light's mast).
    flat_height : float
        RoadObjects whose mesh is at most this tall (m) are ground (parking spaces...).
    mark_intensity, mark_edge_band, mark_background_cell
        Road-mark edges decided by the scan's intensity (when it has one): a ground point
        within ``mark_edge_band`` (m, 2D) of the other side of a mark's edge is a mark
        when it is bright, else the lane under it. The overlay alone cannot be sharper
        than the points' horizontal error (range noise at grazing incidence plus the
        registration's), which on 0.12 m wide lines costs a third of their IoU; paint
        reflects several times more than asphalt, so the point's own echo says which
        surface it hit. Brightness is relative to the median intensity of the ground in
        a ``mark_background_cell`` (m) grid cell (intensity falls with range and
        incidence), thresholded halfway (geometrically) between the marks' and the
        lanes' typical ratios away from the edges.
    grid_cell : float
        Cell size (m) of the 2D index of map triangles and scan points.
    chunk_size : int
        Points per chunk of the ground overlay (bounds memory on large scans).
    """

    method: str = "map"
    transform: tuple[tuple[float, ...], ...] | None = None
    k: int = 5
    max_distance: float = 0.3
    ground_tolerance: float = 0.12
    object_buffer: float = 0.45
    vegetation_buffer: float = 0.5
    vegetation_top_margin: float = 1.5
    thin_gate: float = 0.5
    thin_buffer: float = 0.25
    thin_core: float = 0.1
    thin_cluster_eps: float = 0.15
    thin_min_cover: float = 0.8
    vegetation_classes: tuple[int, ...] = (3, 4)
    tree_classes: tuple[int, ...] = (4,)
    crown_ratio: float = 0.5
    crown_base: float = 0.25
    thin_classes: tuple[int, ...] = (5, 7, 9, 10)
    signal_penalty: float = 0.0
    signal_bottom_margin: float = 0.05
    flat_height: float = 0.05
    mark_intensity: bool = True
    mark_edge_band: float = 0.2
    mark_background_cell: float = 1.0
    grid_cell: float = 2.0
    chunk_size: int = 1_000_000

    def __post_init__(self) -> None:
        if self.method not in ("map", "knn"):
            raise InputError(f"transfer method {self.method!r}: expected 'map' or 'knn'")
        if self.k < 1:
            raise InputError(f"k = {self.k}: must be >= 1")
        for name in ("max_distance", "ground_tolerance", "grid_cell", "thin_gate", "thin_cluster_eps"):
            if not getattr(self, name) > 0:
                raise InputError(f"{name} = {getattr(self, name)}: must be > 0")
        if self.transform is not None:
            m = np.asarray(self.transform, dtype=np.float64)
            if m.shape != (4, 4) or not np.all(np.isfinite(m)):
                raise InputError("transfer transform must be a finite 4x4 matrix")
            object.__setattr__(self, "transform", tuple(map(tuple, m.tolist())))


# ---------------------------------------------------------------------------- baseline

def knn_labels(points: np.ndarray, synthetic: PointCloud, k: int, max_distance: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Majority vote of the ``k`` nearest synthetic points within ``max_distance``.

    Returns (class_id int16, confidence = winning vote share, distance to the nearest
    synthetic point; NaN beyond the gate). Ties go to the nearest neighbour's class.
    """
    if "class_id" not in synthetic.dims:
        raise InputError("the synthetic cloud has no class_id dimension")
    classes = np.asarray(synthetic.dims["class_id"], dtype=np.int64)
    n = len(points)
    label = np.full(n, UNKNOWN, np.int16)
    conf = np.zeros(n, np.float32)
    dist_out = np.full(n, np.nan, np.float32)
    if len(synthetic) == 0 or n == 0:
        return label, conf, dist_out
    origin = synthetic.xyz.min(axis=0)
    tree = cKDTree(synthetic.xyz - origin)
    k = min(k, len(synthetic))
    for start in range(0, n, 2_000_000):
        stop = min(n, start + 2_000_000)
        dist, idx = tree.query(points[start:stop] - origin, k=k, distance_upper_bound=max_distance,
                               workers=-1)
        dist = dist.reshape(stop - start, k)
        idx = idx.reshape(stop - start, k)
        valid = np.isfinite(dist)
        any_valid = valid[:, 0]
        cls = np.where(valid, classes[np.minimum(idx, len(classes) - 1)], UNMAPPED)
        # vote: for each neighbour, how many of the k share its class (first = nearest wins ties)
        votes = (cls[:, :, None] == cls[:, None, :]).sum(axis=2) * valid
        best = np.argmax(votes, axis=1)
        rows = np.arange(stop - start)
        winner = cls[rows, best]
        share = votes[rows, best] / np.maximum(valid.sum(axis=1), 1)
        label[start:stop] = np.where(any_valid, winner, UNKNOWN)
        conf[start:stop] = np.where(any_valid, share, 0.0)
        dist_out[start:stop] = np.where(any_valid, dist[:, 0], np.nan)
    return label, conf, dist_out


# ---------------------------------------------------------------------------- map index

class _Grid2D:
    """Points bucketed in square cells for bounding-box queries (sorted keys, no trees)."""

    def __init__(self, xy: np.ndarray, cell: float) -> None:
        self.cell = cell
        self.origin = xy.min(axis=0) if len(xy) else np.zeros(2)
        c = np.floor((xy - self.origin) / cell).astype(np.int64)
        self.ny = int(c[:, 1].max()) + 1 if len(xy) else 1
        self.nx = int(c[:, 0].max()) + 1 if len(xy) else 1
        key = c[:, 0] * self.ny + c[:, 1]
        self.order = np.argsort(key, kind="stable")
        self.keys = key[self.order]

    def query_bbox(self, xmin: float, ymin: float, xmax: float, ymax: float) -> np.ndarray:
        cx0, cy0 = np.floor((np.array([xmin, ymin]) - self.origin) / self.cell).astype(int)
        cx1, cy1 = np.floor((np.array([xmax, ymax]) - self.origin) / self.cell).astype(int)
        cx0, cx1 = max(cx0, 0), min(cx1, self.nx - 1)
        cy0, cy1 = max(cy0, 0), min(cy1, self.ny - 1)
        if cx0 > cx1 or cy0 > cy1:
            return np.zeros(0, np.int64)
        columns = np.arange(cx0, cx1 + 1) * self.ny
        lo = np.searchsorted(self.keys, columns + cy0, side="left")
        hi = np.searchsorted(self.keys, columns + cy1, side="right")
        parts = [self.order[a:b] for a, b in zip(lo, hi) if b > a]
        return np.concatenate(parts) if parts else np.zeros(0, np.int64)


@dataclass
class _Feature:
    class_id: int
    footprint: shapely.Geometry
    zmin: float
    zmax: float
    kind: str  # "solid" | "vegetation" | "thin"
    standing: bool = True  # stands on the ground (objects), or hangs (signals)


class MapIndex:
    """The map's layers prepared for labelling: ground triangles and object footprints.

    Coordinates are shifted by ``origin`` (float64 throughout; the shift keeps the
    barycentric arithmetic well conditioned at UTM magnitudes).
    """

    def __init__(self, layers: dict[str, gpd.GeoDataFrame], catalog: Catalog,
                 config: TransferConfig, origin: np.ndarray) -> None:
        from hdgis.layers import triangles

        self.origin = np.asarray(origin, dtype=np.float64)
        self.config = config
        ground_tris, ground_cls, ground_pri = [], [], []
        self.features: list[_Feature] = []
        for name in ("RoadMark", "Lane", "RoadObject", "RoadSignal"):
            df = layers.get(name)
            if df is None or len(df) == 0:
                continue
            cls = _classify(catalog, name, df)
            tri, row = triangles(df)
            tri = tri - self.origin
            if name in ("RoadMark", "Lane"):
                ok = cls[row] != UNMAPPED
                ground_tris.append(tri[ok])
                ground_cls.append(cls[row[ok]])
                ground_pri.append(np.full(ok.sum(), PRIORITY_MARK if name == "RoadMark" else PRIORITY_LANE))
                continue
            # Objects and signals: one entry per feature.
            order = np.argsort(row, kind="stable")
            tri, row = tri[order], row[order]
            bounds = np.searchsorted(row, np.arange(len(df) + 1))
            for f in range(len(df)):
                if cls[f] == UNMAPPED or bounds[f + 1] == bounds[f]:
                    continue
                t = tri[bounds[f]:bounds[f + 1]]
                zmin, zmax = float(t[..., 2].min()), float(t[..., 2].max())
                if name == "RoadObject" and zmax - zmin <= config.flat_height:
                    ground_tris.append(t)
                    ground_cls.append(np.full(len(t), cls[f]))
                    ground_pri.append(np.full(len(t), PRIORITY_FLAT))
                    continue
                footprint = _footprint(t)
                if footprint is None:
                    continue
                if name == "RoadSignal" or cls[f] in config.thin_classes:
                    kind = "thin"
                elif cls[f] in config.vegetation_classes:
                    kind = "vegetation"
                else:
                    kind = "solid"
                self.features.append(_Feature(int(cls[f]), footprint, zmin, zmax, kind,
                                              standing=name == "RoadObject"))
        if ground_tris:
            tri = np.concatenate(ground_tris)
            cls = np.concatenate(ground_cls)
            pri = np.concatenate(ground_pri)
        else:
            tri, cls, pri = np.zeros((0, 3, 3)), np.zeros(0, np.int64), np.zeros(0, np.int64)
        self._prepare_ground(tri, cls, pri)

    # ---- ground triangles: 2D barycentric tests through a cell index
    def _prepare_ground(self, tri: np.ndarray, cls: np.ndarray, pri: np.ndarray) -> None:
        e1 = tri[:, 1, :2] - tri[:, 0, :2]
        e2 = tri[:, 2, :2] - tri[:, 0, :2]
        det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        ok = np.abs(det) > 1e-10  # vertical faces have no 2D area
        tri, cls, pri, e1, e2, det = tri[ok], cls[ok], pri[ok], e1[ok], e2[ok], det[ok]
        self.g_v0 = tri[:, 0, :]
        self.g_inv = np.stack([np.stack([e2[:, 1], -e2[:, 0]], -1),
                               np.stack([-e1[:, 1], e1[:, 0]], -1)], 1) / det[:, None, None]
        self.g_dz = np.stack([tri[:, 1, 2] - tri[:, 0, 2], tri[:, 2, 2] - tri[:, 0, 2]], -1)
        self.g_cls = cls.astype(np.int16)
        self.g_pri = pri.astype(np.int8)
        cell = self.config.grid_cell
        if len(tri) == 0:
            self.g_keys = np.zeros(0, np.int64)
            return
        lo = tri[:, :, :2].min(axis=1)
        hi = tri[:, :, :2].max(axis=1)
        self.g_origin = lo.min(axis=0)
        c0 = np.floor((lo - self.g_origin) / cell).astype(np.int64)
        c1 = np.floor((hi - self.g_origin) / cell).astype(np.int64)
        self.g_ny = int(c1[:, 1].max()) + 1
        self.g_nx = int(c1[:, 0].max()) + 1
        nx, ny = c1[:, 0] - c0[:, 0] + 1, c1[:, 1] - c0[:, 1] + 1
        count = nx * ny
        tri_id = np.repeat(np.arange(len(tri)), count)
        within = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        cx = c0[tri_id, 0] + within // ny[tri_id]
        cy = c0[tri_id, 1] + within % ny[tri_id]
        key = cx * self.g_ny + cy
        order = np.argsort(key, kind="stable")
        self.g_keys = key[order]
        self.g_tri = tri_id[order]

    def ground(self, xyz: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per point: ground class (-1 where not on mapped ground), height above the mapped
        ground (NaN where no ground triangle lies under it) and that height's absolute value
        for the chosen ground class."""
        n = len(xyz)
        label = np.full(n, UNKNOWN, np.int16)
        height = np.full(n, np.nan)
        if n == 0 or len(self.g_keys) == 0:
            return label, height, np.full(n, np.nan)
        cell = self.config.grid_cell
        c = np.floor((xyz[:, :2] - self.g_origin) / cell).astype(np.int64)
        inside_grid = (c[:, 0] >= 0) & (c[:, 0] < self.g_nx) & (c[:, 1] >= 0) & (c[:, 1] < self.g_ny)
        key = np.where(inside_grid, c[:, 0] * self.g_ny + c[:, 1], -1)
        lo = np.searchsorted(self.g_keys, key, side="left")
        hi = np.searchsorted(self.g_keys, key, side="right")
        count = np.where(inside_grid, hi - lo, 0)
        point = np.repeat(np.arange(n), count)
        within = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        tri = self.g_tri[lo[point] + within]
        d = xyz[point, :2] - self.g_v0[tri, :2]
        uv = np.einsum("nij,nj->ni", self.g_inv[tri], d)
        eps = 1e-9
        inside = (uv[:, 0] >= -eps) & (uv[:, 1] >= -eps) & (uv.sum(axis=1) <= 1 + eps)
        point, tri, uv = point[inside], tri[inside], uv[inside]
        h = xyz[point, 2] - (self.g_v0[tri, 2] + np.einsum("ni,ni->n", uv, self.g_dz[tri]))
        absh = np.abs(h)
        # height above ground: the containing triangle nearest in z
        order = np.lexsort((absh, point))
        first = np.ones(len(order), bool)
        first[1:] = point[order][1:] != point[order][:-1]
        nearest = order[first]
        height[point[nearest]] = h[nearest]
        # ground class: highest priority among triangles within tolerance, then nearest in z
        on = absh <= tolerance
        point, tri, absh = point[on], tri[on], absh[on]
        order = np.lexsort((absh, -self.g_pri[tri], point))
        first = np.ones(len(order), bool)
        first[1:] = point[order][1:] != point[order][:-1]
        best = order[first]
        label[point[best]] = self.g_cls[tri[best]]
        out_h = np.full(n, np.nan)
        out_h[point[best]] = absh[best]
        return label, height, out_h


def _classify(catalog: Catalog, layer: str, df: gpd.GeoDataFrame) -> np.ndarray:
    types = df["Type"].astype(str).to_numpy() if "Type" in df else np.full(len(df), "")
    names = df["Name"].fillna("").astype(str).to_numpy() if "Name" in df else None
    dynamic = None
    if "Dynamic" in df:
        raw = df["Dynamic"]
        dynamic = raw.map(lambda v: str(v).strip().lower() in ("1", "true", "yes")).to_numpy()
    return catalog.classify(layer, types, names, dynamic)


def _footprint(tri: np.ndarray) -> shapely.Geometry | None:
    """2D footprint of a mesh: the union of its triangles' projections (vertical faces
    vanish); a thin vertical plate (a sign) falls back to its vertices' hull."""
    e1 = tri[:, 1, :2] - tri[:, 0, :2]
    e2 = tri[:, 2, :2] - tri[:, 0, :2]
    area = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) / 2
    flat = tri[area > 1e-6]
    if len(flat):
        polys = shapely.polygons(flat[:, :, :2])
        shape = shapely.union_all(shapely.make_valid(polys))
    else:
        shape = shapely.MultiPoint(tri.reshape(-1, 3)[:, :2]).convex_hull
    if shape.is_empty:
        return None
    if shape.area < 1e-6:  # a line (vertical plate seen from above): give it a width
        shape = shape.buffer(0.02)
    shapely.prepare(shape)
    return shape


# ---------------------------------------------------------------------------- transfer

def transfer_labels(scan: PointCloud, synthetic: PointCloud | None,
                    layers: dict[str, gpd.GeoDataFrame] | None,
                    config: TransferConfig | None = None,
                    catalog: Catalog | str | Path | None = None) -> PointCloud:
    """Label ``scan`` from the map: a copy of it with ``class_id``, ``confidence``,
    ``distance`` and ``classification`` set (see the module docstring).

    With ``layers`` None (or ``config.method == "knn"``) the k-NN baseline on the
    ``synthetic`` cloud is used.
    """
    config = config or TransferConfig()
    if not isinstance(catalog, Catalog):
        catalog = load_catalog(catalog)
    xyz = scan.xyz
    if config.transform is not None:
        from hdgis.register import apply_transform

        xyz = apply_transform(xyz, np.linalg.inv(np.asarray(config.transform)))
    method = "knn" if layers is None else config.method
    if method == "knn":
        if synthetic is None:
            raise InputError("the k-NN transfer needs the synthetic cloud")
        label, conf, dist = knn_labels(xyz, synthetic, config.k, config.max_distance)
    else:
        intensity = scan.dims.get("intensity") if config.mark_intensity else None
        label, conf, dist = map_labels(xyz, layers, config, catalog, intensity)
    dims = dict(scan.dims)
    dims["class_id"] = label.astype(np.int16)
    dims["confidence"] = conf.astype(np.float32)
    dims["distance"] = dist.astype(np.float32)
    dims["classification"] = catalog.asprs(label).astype(np.uint8)
    return PointCloud(scan.xyz, dims, scan.crs)


def map_labels(xyz: np.ndarray, layers: dict[str, gpd.GeoDataFrame], config: TransferConfig,
               catalog: Catalog, intensity: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ``"map"`` method on points already in the map frame (``intensity``: the scan's,
    to sharpen road-mark edges; see :class:`TransferConfig`)."""
    n = len(xyz)
    label = np.full(n, UNKNOWN, np.int16)
    conf = np.zeros(n, np.float32)
    dist = np.full(n, np.nan, np.float32)
    if n == 0:
        return label, conf, dist
    origin = np.floor(xyz.min(axis=0))
    pts = xyz - origin
    index = MapIndex(layers, catalog, config, origin)
    tol = config.ground_tolerance

    # 1. ground overlay, chunked to bound the memory of the point-triangle pairs
    height = np.full(n, np.nan)
    for start in range(0, n, config.chunk_size):
        stop = min(n, start + config.chunk_size)
        g_label, g_height, g_abs = index.ground(pts[start:stop], tol)
        label[start:stop] = g_label
        height[start:stop] = g_height
        on = g_label != UNKNOWN
        conf[start:stop][on] = (1.0 - 0.5 * g_abs[on] / tol).astype(np.float32)
        dist[start:stop][on] = g_abs[on]
    ground = label != UNKNOWN
    if intensity is not None and len(index.g_cls):
        mark_classes = np.unique(index.g_cls[index.g_pri == PRIORITY_MARK])
        if len(mark_classes):
            _mark_edges_by_intensity(pts, label, np.asarray(intensity, dtype=np.float64),
                                     mark_classes, config)

    # 2./3. objects compete for the points above the ground
    free = np.flatnonzero(~ground)
    if len(free) and index.features:
        best_d = np.full(len(free), np.inf)
        best_cls = np.full(len(free), UNKNOWN, np.int16)
        best_conf = np.zeros(len(free), np.float32)
        best_dist = np.full(len(free), np.nan)
        grid = _Grid2D(pts[free, :2], config.grid_cell)
        fz = pts[free, 2]
        fh = height[free]
        for feature in index.features:
            _claim(feature, pts[free], fz, fh, grid, config, best_d, best_cls, best_conf, best_dist)
        hit = best_cls != UNKNOWN
        label[free[hit]] = best_cls[hit]
        conf[free[hit]] = best_conf[hit]
        dist[free[hit]] = best_dist[hit]
    return label, conf, dist


def _mark_edges_by_intensity(pts: np.ndarray, label: np.ndarray, intensity: np.ndarray,
                             mark_classes: np.ndarray, config: TransferConfig) -> None:
    """Relabel ground points at road-mark edges by their brightness (in place)."""
    ground = np.flatnonzero(label != UNKNOWN)
    is_mark = np.isin(label[ground], mark_classes)
    if is_mark.sum() < 20 or (~is_mark).sum() < 20:
        return
    # brightness relative to the local ground: the median intensity per grid cell
    xy = pts[ground, :2]
    cell = np.floor((xy - xy.min(axis=0)) / config.mark_background_cell).astype(np.int64)
    key = cell[:, 0] * (int(cell[:, 1].max()) + 1) + cell[:, 1]
    order = np.lexsort((intensity[ground], key))
    sorted_key = key[order]
    start = np.searchsorted(sorted_key, sorted_key, side="left")
    stop = np.searchsorted(sorted_key, sorted_key, side="right")
    median = np.empty(len(ground))
    median[order] = intensity[ground][order[(start + stop - 1) // 2]]
    ratio = intensity[ground] / np.maximum(median, 1e-9)
    # the edge band: points with a point of the other side within the band
    band = config.mark_edge_band
    mark_xy, lane_xy = xy[is_mark], xy[~is_mark]
    d_to_mark, _ = cKDTree(mark_xy).query(lane_xy, k=1, distance_upper_bound=band, workers=-1)
    lane_tree = cKDTree(lane_xy)
    d_to_lane, nearest_lane = lane_tree.query(mark_xy, k=1, distance_upper_bound=band, workers=-1)
    edge = np.zeros(len(ground), bool)
    edge[np.flatnonzero(~is_mark)[np.isfinite(d_to_mark)]] = True
    edge[np.flatnonzero(is_mark)[np.isfinite(d_to_lane)]] = True
    # Two populations near the marks (paint, road): Otsu's threshold on the log ratio.
    # Marks are often narrower than the band, so there may be no "deep" mark points.
    near = edge | is_mark
    if near.sum() < 40:
        return
    log_ratio = np.log(np.maximum(ratio[near], 1e-6))
    # dropouts and saturated echoes must not stretch the histogram Otsu bins
    log_ratio = np.clip(log_ratio, *np.percentile(log_ratio, [1, 99]))
    threshold, low, high = _otsu(log_ratio)
    if not high - low > np.log(1.5):  # paint not clearly brighter than the road here
        return
    bright = np.log(np.maximum(ratio, 1e-6)) >= threshold
    # dark mark-labelled edge points take the nearest lane point's class
    to_lane = edge & is_mark & ~bright
    if to_lane.any():
        _, j = lane_tree.query(xy[to_lane], k=1, workers=-1)
        label[ground[to_lane]] = label[ground[np.flatnonzero(~is_mark)[j]]]
    # bright lane-labelled edge points take the nearest mark point's class
    to_mark = edge & ~is_mark & bright
    if to_mark.any():
        _, j = cKDTree(mark_xy).query(xy[to_mark], k=1, workers=-1)
        label[ground[to_mark]] = label[ground[np.flatnonzero(is_mark)[j]]]


def _otsu(values: np.ndarray, bins: int = 256) -> tuple[float, float, float]:
    """Otsu's two-class threshold of ``values`` and the two classes' means.

    >>> t, lo, hi = _otsu(np.r_[np.zeros(50), np.ones(50)])
    >>> bool(0 < t <= 1), round(lo, 3), round(hi, 3)
    (True, 0.0, 1.0)
    """
    counts, edges = np.histogram(values, bins=bins)
    centres = (edges[:-1] + edges[1:]) / 2
    w0 = np.cumsum(counts)
    w1 = w0[-1] - w0
    m0 = np.cumsum(counts * centres) / np.maximum(w0, 1)
    m1 = ((counts * centres).sum() - np.cumsum(counts * centres)) / np.maximum(w1, 1)
    between = w0 * w1 * (m0 - m1) ** 2
    best = int(np.argmax(between))
    threshold = float(edges[best + 1])
    below = values < threshold
    if below.all() or not below.any():  # one population (constant values): no split
        mean = float(values.mean())
        return threshold, mean, mean
    return threshold, float(values[below].mean()), float(values[~below].mean())


def _claim(feature: _Feature, pts: np.ndarray, z: np.ndarray, height: np.ndarray,
           grid: _Grid2D, config: TransferConfig, best_d: np.ndarray, best_cls: np.ndarray,
           best_conf: np.ndarray, best_dist: np.ndarray) -> None:
    """Let one object claim the points it explains better than the objects before it."""
    if feature.kind == "thin":
        reach, top = config.thin_gate, feature.zmax + config.thin_buffer
        # A signal hangs on a post: what lies below its plate or head is that post. It is
        # the signal's only where no mapped pole claims it (see the score below).
        bottom = feature.zmin - config.thin_buffer if feature.standing else -np.inf
    elif feature.kind == "vegetation":
        tall = feature.zmax - feature.zmin
        reach, top = config.vegetation_buffer, feature.zmax + config.vegetation_top_margin
        if feature.class_id in config.tree_classes:
            # a map tree is often just its trunk: the crown reaches out with the height
            reach = max(reach, config.crown_ratio * tall)
            top = feature.zmax + max(config.vegetation_top_margin, 0.15 * tall)
        bottom = feature.zmin
    else:
        reach, top = config.object_buffer, feature.zmax + config.object_buffer
        bottom = feature.zmin
    xmin, ymin, xmax, ymax = feature.footprint.bounds
    cand = grid.query_bbox(xmin - reach, ymin - reach, xmax + reach, ymax + reach)
    if len(cand) == 0:
        return
    # above the ground: the mapped ground where known, else the base of an object that
    # stands on the ground (signals hang: no base)
    h = height[cand]
    base = feature.zmin if feature.standing else -np.inf
    above = np.where(np.isfinite(h), h, z[cand] - base) > config.ground_tolerance
    keep = above & (z[cand] >= bottom) & (z[cand] <= top)
    if not feature.standing:
        # a post below a signal stands on mapped ground: off it (terrain, unmapped
        # ground), nothing says how high above the ground a point is
        keep &= (z[cand] >= feature.zmin - config.signal_bottom_margin) | np.isfinite(h)
    cand = cand[keep]
    if len(cand) == 0:
        return
    x, y = pts[cand, 0], pts[cand, 1]
    d = np.zeros(len(cand))
    inside = shapely.contains_xy(feature.footprint, x, y)
    out = ~inside
    if out.any():
        d[out] = shapely.distance(feature.footprint, shapely.points(x[out], y[out]))
    near = d <= reach
    if feature.kind == "vegetation" and feature.class_id in config.tree_classes:
        # beyond the trunk only the crown counts: not the clutter and ground under it
        crown_base = feature.zmin + config.crown_base * (feature.zmax - feature.zmin)
        near &= (d <= config.object_buffer) | (pts[cand, 2] >= crown_base)
    cand, d = cand[near], d[near]
    if len(cand) == 0:
        return
    if feature.kind == "thin":
        accept = _thin_instances(pts[cand], d, feature, config)
        cand, d = cand[accept], d[accept]
        if len(cand) == 0:
            return
    # A sign's footprint holds its own post: where a pole is as close, the pole wins.
    score = d + (config.signal_penalty if not feature.standing else 0.0)
    if not feature.standing:
        # below the plate: any other object within its reach wins
        score = score + np.where(pts[cand, 2] < feature.zmin - config.signal_bottom_margin,
                                 config.thin_gate + config.object_buffer, 0.0)
    better = score < best_d[cand]
    cand, d, score = cand[better], d[better], score[better]
    best_d[cand] = score
    best_dist[cand] = d
    best_cls[cand] = feature.class_id
    best_conf[cand] = (1.0 - 0.5 * d / reach).astype(np.float32)


def _thin_instances(pts: np.ndarray, d: np.ndarray, feature: _Feature,
                    config: TransferConfig) -> np.ndarray:
    """Which candidate points belong to the thin object: decided per cluster."""
    n = len(pts)
    if n == 1:
        return d <= config.thin_core
    pairs = cKDTree(pts).query_pairs(config.thin_cluster_eps, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    count, comp = connected_components(graph, directed=False)
    accept = d <= config.thin_core
    height = max(feature.zmax - feature.zmin, 1e-3)
    fx0, fy0, fx1, fy1 = feature.footprint.bounds
    width = max(fx1 - fx0, fy1 - fy0)
    order = np.argsort(comp, kind="stable")
    bounds = np.searchsorted(comp[order], np.arange(count + 1))
    for c in range(count):
        members = order[bounds[c]:bounds[c + 1]]
        if len(members) < 3:
            continue
        hugs = np.median(d[members]) <= config.thin_buffer
        p = pts[members]
        cover = (p[:, 2].max() - p[:, 2].min()) / height
        span = max(np.ptp(p[:, 0]), np.ptp(p[:, 1]))
        shaped = cover >= config.thin_min_cover and span <= width + config.thin_gate
        if hugs or shaped:
            accept[members] = True
    return accept


def with_transform(config: TransferConfig, transform: np.ndarray | None) -> TransferConfig:
    """``config`` with its transform replaced."""
    return replace(config, transform=None if transform is None else tuple(map(tuple, np.asarray(transform).tolist())))
