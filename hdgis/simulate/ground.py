"""The ground of the world: lanes with roughness and drift, paint, curb steps, terrain."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from hdgis.catalog import UNKNOWN
from hdgis.layers import is_filler_lane
from hdgis.simulate import shapes
from hdgis.simulate.builder import BuilderBase
from hdgis.simulate.materials import (FILLER_SINK, LANE_MATERIAL, MATERIAL_ID, PAINT_LIFT, PAINTED_CLASSES,
                                      PART_ID, RAISED_LANES, classify, painted_marks)
from hdgis.simulate.proximity import parallel_query, within_radius
from hdgis.simulate.scene import GroundProbe
from hdgis.simulate.soup import boundary_edges


class GroundBuilder(BuilderBase):
    """Builds the ground (call :meth:`build_ground` first: the other parts stand on it)."""

    def build_ground(self) -> None:
        lanes = self._layer("Lane")
        ground_tri = []
        if lanes is not None:
            tri, row, gdf = lanes
            cls = classify(self.catalog, "Lane", gdf)[row]
            types = gdf["Type"].fillna("").astype(str).str.lower().to_numpy()[row]
            raised = np.isin(types, list(RAISED_LANES))
            tri = self._raise_sidewalks(tri, row, raised)
            curb_faces, curb_cls = self._curb_faces(tri, row, raised, cls)
            mat = np.array([MATERIAL_ID[LANE_MATERIAL.get(t, "asphalt")] for t in types], np.uint8) \
                if len(types) else np.zeros(0, np.uint8)
            if len(tri):
                self.lane_vertices = np.unique(np.round(tri.reshape(-1, 3), 3), axis=0)
                self.lane_tree = cKDTree(self.lane_vertices[:, :2])
            # A filler lane (type "none") laid over real lanes in a junction is the same
            # asphalt; a hair lower, so the beams see the lane with a purpose, not a coin flip.
            tri = tri - (is_filler_lane(types) * FILLER_SINK)[:, None, None] * [0, 0, 1]
            tri, cls, mat = shapes.subdivide(tri, 1.5, cls, mat)
            tri[..., 2] += self._surface(tri[..., :2].reshape(-1, 2)).reshape(-1, 3)
            self.out.add(tri, cls, mat, "lane")
            ground_tri.append(tri)
            if len(curb_faces):
                curb_faces[..., 2] += self._surface(curb_faces[..., :2].reshape(-1, 2)).reshape(-1, 3)
                self.out.add(curb_faces, curb_cls, "concrete", "curb")
        lane_tri = np.concatenate(ground_tri) if ground_tri else np.zeros((0, 3, 3))
        marks = self._layer("RoadMark")
        if marks is not None:
            tri, row, gdf = marks
            cls = classify(self.catalog, "RoadMark", gdf)[row]
            painted = np.isin(cls, [self._id(n, -2) for n in PAINTED_CLASSES])
            self._add_paint(tri[painted], row[painted])
            # kerb and grass marks (catalog: painted = false) are told apart for the intensity model
            part = np.where(painted_marks(self.catalog, gdf)[row], PART_ID["roadmark"], PART_ID["unpainted_mark"])
            tri, cls, part = shapes.subdivide(tri, 1.5, cls, part)
            tri[..., 2] += self._surface(tri[..., :2].reshape(-1, 2)).reshape(-1, 3) + PAINT_LIFT
            self.out.add(tri, cls, "paint", part)
        self.lane_tri = lane_tri
        road = GroundProbe(lane_tri)
        terrain = self._terrain(lane_tri, road)
        self.out.add(terrain, UNKNOWN, "grass", "terrain")
        self.ground = GroundProbe(road, terrain)

    def _raise_sidewalks(self, tri: np.ndarray, row: np.ndarray, raised: np.ndarray) -> np.ndarray:
        """Lift sidewalks that the map draws level with the road by ``curb_height``."""
        if not raised.any() or raised.all() or self.config.curb_height <= 0:
            return tri
        low = tri[~raised].reshape(-1, 3)
        tree = cKDTree(low[:, :2])
        tri = tri.copy()
        for feature in np.unique(row[raised]):
            sel = raised & (row == feature)
            pts = tri[sel].reshape(-1, 3)
            d, j = tree.query(pts[:, :2], distance_upper_bound=15.0)
            ok = np.isfinite(d)
            if not ok.any():
                continue
            step = np.median(pts[ok, 2] - low[j[ok], 2])
            if step < self.config.curb_height / 2:
                tri[sel, :, 2] += self.config.curb_height - max(step, 0.0)
        return tri

    def _curb_faces(self, tri: np.ndarray, row: np.ndarray, raised: np.ndarray,
                    cls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vertical faces down from the free edges of raised lanes: the curb step."""
        faces, classes = [], []
        depth = self.config.curb_height + 0.08
        for feature in np.unique(row[raised]):
            sel = raised & (row == feature)
            edges = boundary_edges(tri[sel])
            if not len(edges):
                continue
            a, b = edges[:, 0], edges[:, 1]
            a2, b2 = a - [0, 0, depth], b - [0, 0, depth]
            faces.append(np.concatenate([np.stack([a, b, b2], 1), np.stack([a, b2, a2], 1)]))
            # The step belongs to the raised lane (a curb lane's own class where the map has one).
            classes.append(np.full(2 * len(edges), cls[sel][0], np.int16))
        if not faces:
            return np.zeros((0, 3, 3)), np.zeros(0, np.int16)
        return np.concatenate(faces), np.concatenate(classes)

    def _terrain(self, lane_tri: np.ndarray, road: GroundProbe) -> np.ndarray:
        """A grid of ground around the roads, below the road surface where they overlap."""
        cfg = self.config
        if self.lane_tree is None or cfg.terrain_margin <= 0:
            return np.zeros((0, 3, 3))
        lane_v = self.lane_vertices
        lane_v = lane_v + np.c_[np.zeros((len(lane_v), 2)), self._surface(lane_v[:, :2])]
        lo = lane_v[:, :2].min(axis=0) - cfg.terrain_margin
        hi = lane_v[:, :2].max(axis=0) + cfg.terrain_margin
        lo = np.maximum(lo, self.track_xy.min(axis=0) - self.reach)
        hi = np.minimum(hi, self.track_xy.max(axis=0) + self.reach)
        area = float(np.prod(np.maximum(hi - lo, 1.0)))
        cell = max(1.0, np.sqrt(area / 1.5e6))
        nx, ny = int(np.ceil((hi[0] - lo[0]) / cell)) + 1, int(np.ceil((hi[1] - lo[1]) / cell)) + 1
        gx, gy = np.meshgrid(lo[0] + cell * np.arange(nx), lo[1] + cell * np.arange(ny), indexing="ij")
        grid = np.column_stack([gx.ravel(), gy.ravel()])
        lane_tree = self.lane_tree
        near_road = within_radius(lane_tree, grid, cfg.terrain_margin + cell)
        within = np.flatnonzero(near_road)  # the trajectory test only where the road test passed
        near_road[within] = self._near(grid[within])
        z = np.full(len(grid), np.nan)
        road_z = np.full(len(grid), np.nan)
        idx = np.flatnonzero(near_road)
        road_z[idx] = road(grid[idx])
        on_road = np.isfinite(road_z)
        off = idx[~on_road[idx]]
        if len(off):
            z[off] = self._off_road_height(grid[off], lane_v)
        on = idx[on_road[idx]]
        z[on] = road_z[on] - 0.05
        z = z.reshape(nx, ny)
        road_flag = on_road.reshape(nx, ny)
        v = np.dstack([gx, gy, z])
        a, b, c, d = v[:-1, :-1], v[1:, :-1], v[1:, 1:], v[:-1, 1:]
        corners_ok = np.isfinite(z[:-1, :-1]) & np.isfinite(z[1:, :-1]) & np.isfinite(z[1:, 1:]) & np.isfinite(z[:-1, 1:])
        all_road = road_flag[:-1, :-1] & road_flag[1:, :-1] & road_flag[1:, 1:] & road_flag[:-1, 1:]
        keep = corners_ok & ~all_road
        t1 = np.stack([a[keep], b[keep], c[keep]], 1)
        t2 = np.stack([a[keep], c[keep], d[keep]], 1)
        return np.concatenate([t1, t2])

    def _off_road_height(self, xy: np.ndarray, lane_v: np.ndarray) -> np.ndarray:
        """Terrain height beside the road: the nearby road heights, undulating away from it."""
        k = min(8, len(lane_v))
        d, j = parallel_query(self.lane_tree, xy, k=k)
        d, j = d.reshape(len(xy), k), j.reshape(len(xy), k)
        w = 1.0 / np.maximum(d, 0.3) ** 2
        zi = (w * lane_v[j, 2]).sum(axis=1) / w.sum(axis=1)
        fade = np.clip((d[:, 0] - 1.0) / 10.0, 0.0, 1.0)
        return zi - 0.02 + self.undulation(xy) * fade + self.drift(xy) + 3 * self.roughness(xy)
