"""The map's layers prepared for labelling: ground triangles, object footprints, a 2D grid."""

from __future__ import annotations

from dataclasses import dataclass, field

import geopandas as gpd
import numpy as np
import shapely

from hdgis.catalog import SURFACE, UNKNOWN, UNMAPPED, Catalog, with_class_ids
from hdgis.transfer.config import TransferConfig
from hdgis.trigrid import TriangleGrid


#: Ground overlay priorities: a mark beats a painted object (crosswalk), which beats
#: another flat object (parking space, decal), which beats the lane under it, which beats
#: a filler lane (type "none") laid over it in a junction.
PRIORITY_MARK, PRIORITY_PAINT, PRIORITY_FLAT, PRIORITY_LANE, PRIORITY_FILLER = 4, 3, 2, 1, 0
#: Most (triangle, cell) entries the ground index holds before its cells grow.
_MAX_CELL_ENTRIES = 20_000_000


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
        order = np.argsort(key, kind="stable")
        self.keys = key[order]
        # 32-bit indices where they fit: this index spans every free point of the scan
        self.order = order.astype(np.int32) if len(xy) < 2 ** 31 else order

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
    buffers: dict = field(default_factory=dict)  # footprint buffers by reach (objects._buffered)
    segments: np.ndarray | None = None  # boundary segments (x0, y0, x1, y1), objects._distance_outside


class MapIndex:
    """The map's layers prepared for labelling: ground triangles and object footprints.

    Coordinates are shifted by ``origin`` (float64 throughout; the shift keeps the
    barycentric arithmetic well conditioned at UTM magnitudes).
    """

    def __init__(self, layers: dict[str, gpd.GeoDataFrame], catalog: Catalog,
                 config: TransferConfig, origin: np.ndarray) -> None:
        from hdgis.layers import is_draped_surface, is_filler_lane, level_faces, triangles

        self.origin = np.asarray(origin, dtype=np.float64)
        self.config = config = with_class_ids(config, catalog)
        ground_tris, ground_cls, ground_pri, ground_unpainted = [], [], [], []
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
                if name == "RoadMark":
                    ground_pri.append(np.full(ok.sum(), PRIORITY_MARK))
                    types = df["Type"].fillna("").astype(str).to_numpy() if "Type" in df else np.full(len(df), "")
                    ground_unpainted.append(~catalog.painted(name, types)[row[ok]])
                else:
                    ground_unpainted.append(np.zeros(ok.sum(), bool))
                    filler = is_filler_lane(df["Type"].fillna("").astype(str).to_numpy()) if "Type" in df \
                        else np.zeros(len(df), bool)
                    ground_pri.append(np.where(filler[row[ok]], PRIORITY_FILLER, PRIORITY_LANE))
                continue
            # Objects and signals: one entry per feature.
            order = np.argsort(row, kind="stable")
            tri, row = tri[order], row[order]
            bounds = np.searchsorted(row, np.arange(len(df) + 1))
            for f in range(len(df)):
                if cls[f] in (UNMAPPED, SURFACE) or bounds[f + 1] == bounds[f]:
                    continue
                t = tri[bounds[f]:bounds[f + 1]]
                zmin, zmax = float(t[..., 2].min()), float(t[..., 2].max())
                thin = zmax - zmin <= config.flat_height
                sheet = name == "RoadObject" and not thin and is_draped_surface(t)
                if name == "RoadObject" and (thin or sheet or cls[f] in config.flat_classes):
                    # a flat object (parking space, painted area, decal draped over a
                    # slope) is ground; a box given to one (esmini's 4 m parking spaces):
                    # its bottom is
                    if not (thin or sheet):
                        t = level_faces(t, zmin + config.flat_height)
                    ground_tris.append(t)
                    ground_cls.append(np.full(len(t), cls[f]))
                    painted = cls[f] in config.painted_classes
                    ground_pri.append(np.full(len(t), PRIORITY_PAINT if painted else PRIORITY_FLAT))
                    ground_unpainted.append(np.zeros(len(t), bool))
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
            unpainted = np.concatenate(ground_unpainted)
        else:
            tri, cls, pri = np.zeros((0, 3, 3)), np.zeros(0, np.int64), np.zeros(0, np.int64)
            unpainted = np.zeros(0, bool)
        self._prepare_ground(tri, cls, pri, unpainted)

    # ---- ground triangles: 2D barycentric tests through a cell index
    def _prepare_ground(self, tri: np.ndarray, cls: np.ndarray, pri: np.ndarray, unpainted: np.ndarray) -> None:
        e1 = tri[:, 1, :2] - tri[:, 0, :2]
        e2 = tri[:, 2, :2] - tri[:, 0, :2]
        det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        ok = np.abs(det) > 1e-10  # vertical faces have no 2D area
        tri, cls, pri, e1, e2, det = tri[ok], cls[ok], pri[ok], e1[ok], e2[ok], det[ok]
        self.g_unpainted = unpainted[ok]  # marks that are no paint (catalog: painted = false)
        self.g_v0 = tri[:, 0, :]
        self.g_inv = np.stack([np.stack([e2[:, 1], -e2[:, 0]], -1),
                               np.stack([-e1[:, 1], e1[:, 0]], -1)], 1) / det[:, None, None]
        self.g_dz = np.stack([tri[:, 1, 2] - tri[:, 0, 2], tri[:, 2, 2] - tri[:, 0, 2]], -1)
        self.g_cls = cls.astype(np.int16)
        self.g_pri = pri.astype(np.int8)
        cell = self.config.ground_cell
        self.g_grid: TriangleGrid | None = None
        if len(tri) == 0:
            return
        lo = tri[:, :, :2].min(axis=1)
        hi = tri[:, :, :2].max(axis=1)
        # big maps with big triangles: coarser cells rather than an index of 10^8 entries
        while (np.floor(hi / cell) - np.floor(lo / cell) + 1).prod(axis=1).sum() > _MAX_CELL_ENTRIES:
            cell *= 2
        self.g_origin = lo.min(axis=0)
        self.g_grid = TriangleGrid(lo - self.g_origin, hi - self.g_origin, cell)

    def ground(self, xyz: np.ndarray, tolerance: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per point: ground class (-1 where not on mapped ground), height above the mapped
        ground (NaN where no ground triangle lies under it), that height's absolute value
        for the chosen ground class, and the class of the raised lane (``raised_classes``:
        kerb, sidewalk) whose triangle lies under it, if any (-1 where none)."""
        n = len(xyz)
        label = np.full(n, UNKNOWN, np.int16)
        height = np.full(n, np.nan)
        under = np.full(n, UNKNOWN, np.int16)
        if n == 0 or self.g_grid is None:
            return label, height, np.full(n, np.nan), under
        point, tri, h = self._pairs(xyz)
        absh = np.abs(h)
        # height above ground: the containing triangle nearest in z
        nearest = _best_per_point(point, absh)
        height[point[nearest]] = h[nearest]
        raised = np.isin(self.g_cls[tri], self.config.raised_classes)
        under[point[raised]] = self.g_cls[tri[raised]]
        # ground class: highest priority among triangles within tolerance, then nearest in z
        on = absh <= tolerance
        point, tri, absh = point[on], tri[on], absh[on]
        best = _best_per_point(point, absh, -self.g_pri[tri])
        label[point[best]] = self.g_cls[tri[best]]
        out_h = np.full(n, np.nan)
        out_h[point[best]] = absh[best]
        return label, height, out_h, under

    def unpainted(self, xyz: np.ndarray, tolerance: float) -> np.ndarray:
        """Per point: whether the ground triangle :meth:`ground` labels it from is a mark
        that is no paint (a kerb mark; False where none is)."""
        out = np.zeros(len(xyz), bool)
        if len(xyz) == 0 or self.g_grid is None or not self.g_unpainted.any():
            return out
        point, tri, h = self._pairs(xyz)
        on = np.abs(h) <= tolerance
        point, tri, absh = point[on], tri[on], np.abs(h[on])
        best = _best_per_point(point, absh, -self.g_pri[tri])
        out[point[best]] = self.g_unpainted[tri[best]]
        return out

    def _pairs(self, xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(point, triangle, height above it) for every ground triangle containing a point in 2D,
        grouped by ascending point."""
        point, tri = self.g_grid.pairs(xyz[:, 0] - self.g_origin[0], xyz[:, 1] - self.g_origin[1])
        d = xyz[point, :2] - self.g_v0[tri, :2]
        uv = np.einsum("nij,nj->ni", self.g_inv[tri], d)
        eps = 1e-9
        inside = (uv[:, 0] >= -eps) & (uv[:, 1] >= -eps) & (uv.sum(axis=1) <= 1 + eps)
        point, tri, uv = point[inside], tri[inside], uv[inside]
        h = xyz[point, 2] - (self.g_v0[tri, 2] + np.einsum("ni,ni->n", uv, self.g_dz[tri]))
        return point, tri, h


def _best_per_point(point: np.ndarray, *keys: np.ndarray) -> np.ndarray:
    """Index of the best pair of each point among (point, candidate) pairs grouped by
    ascending ``point``: smallest last key first, then the one before (np.lexsort's order).

    Most points have one candidate; only the points with several are sorted (a lexsort
    of every pair was most of the ground overlay's time).
    """
    if len(point) == 0:
        return np.zeros(0, np.int64)
    starts = np.flatnonzero(np.r_[True, point[1:] != point[:-1]])
    sizes = np.diff(np.r_[starts, len(point)])
    best = starts.copy()
    several = np.flatnonzero(sizes > 1)
    if len(several):
        pairs = np.flatnonzero(np.repeat(sizes > 1, sizes))
        order = pairs[np.lexsort(tuple(k[pairs] for k in keys) + (point[pairs],))]
        first = np.r_[True, point[order][1:] != point[order][:-1]]
        best[several] = order[first]
    return best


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
