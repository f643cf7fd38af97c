"""Unmapped clutter (class -1): parked cars, pedestrians, bushes, street furniture."""

from __future__ import annotations

import numpy as np
import shapely

from hdgis.catalog import UNKNOWN
from hdgis.simulate import shapes
from hdgis.simulate.builder import BuilderBase
from hdgis.simulate.materials import PART_ID, RAISED_LANES, classify
from hdgis.simulate.soup import obb
from hdgis.simulate.trajectory import Pass


class ClutterBuilder(BuilderBase):
    """Builds the clutter where it would be: beside lanes, on sidewalks and verges."""

    def build_clutter(self, passes: list[Pass]) -> None:
        density = self.config.clutter_density
        if density <= 0:
            return
        rng = self.clutter_rng
        street = sum(p.length for p in passes) / 2.0
        self._cars(rng, density)
        self._pedestrians(rng, density, street)
        spots = self._off_road_points(rng, int(200 * density * max(street, 10) / 10))
        for kind, per_100m in (("bush", 4.0), ("furniture", 3.0)):
            n = rng.poisson(per_100m * density * street / 100)
            pts = spots[kind]
            if not len(pts) or n == 0:
                continue
            for p in pts[rng.choice(len(pts), size=min(n, len(pts)), replace=False)]:
                if kind == "bush":
                    w = rng.uniform(0.8, 2.5)
                    self._hedge(p[:2], p[2], rng.uniform(0.6, 1.8), w * rng.uniform(1, 2), w,
                                rng.uniform(0, np.pi), UNKNOWN, part="bush")
                else:
                    self._furniture(rng, p, rng.uniform(0, 2 * np.pi))

    def _off_road_points(self, rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
        """Candidate spots on the terrain beside the road: bushes farther, furniture nearer."""
        out = {"bush": np.zeros((0, 3)), "furniture": np.zeros((0, 3))}
        lane_tree = getattr(self, "lane_tree", None)
        if lane_tree is None or n <= 0:
            return out
        _, j = self.track_fine.query(self.track_xy[rng.integers(0, len(self.track_xy), n)])
        base = self.track_xy[j]
        angle = rng.uniform(0, 2 * np.pi, n)
        dist = rng.uniform(3.0, 25.0, n)
        xy = base + dist[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
        d_road, _ = lane_tree.query(xy)
        d_track, _ = self.track_fine.query(xy)
        z = self._ground_z(xy, np.nan)
        ok = np.isfinite(z) & (d_track > 3.0)
        out["bush"] = np.column_stack([xy, z])[ok & (d_road > 2.0) & (d_road < 12.0)]
        out["furniture"] = np.column_stack([xy, z])[ok & (d_road > 0.8) & (d_road < 3.5)]
        return out

    def _lane_lines(self, class_name: str, kerbside: bool = False) -> list[tuple[np.ndarray, float, np.ndarray]]:
        """(centreline (n, 2) local, width, outward unit vectors (n, 2)) of the lanes of one class.

        ``kerbside``: only the outermost lane of its side, and only where a sidewalk
        or curb lies beyond it (streets, not motorways).
        """
        lane, border = self.layers.get("Lane"), self.layers.get("LaneBorder")
        if lane is None or border is None or not len(lane):
            return []
        cls = classify(self.catalog, "Lane", lane)
        want = self._id(class_name, -2)
        lk = lane.groupby(["RoadID", "LaneID"]).cumcount().to_numpy()
        if kerbside:
            ids = lane["LaneID"].astype(int).to_numpy()
            side_key = [(str(r), int(k), int(np.sign(i))) for r, k, i in zip(lane["RoadID"], lk, ids)]
            types = lane["Type"].fillna("").astype(str).str.lower().to_numpy()
            outermost: dict[tuple, int] = {}
            walk: dict[tuple, int] = {}
            for j, key in enumerate(side_key):
                if cls[j] == want and abs(ids[j]) > outermost.get(key, 0):
                    outermost[key] = abs(ids[j])
                if types[j] in RAISED_LANES:
                    walk[key] = max(walk.get(key, 0), abs(ids[j]))
            chosen = [j for j, key in enumerate(side_key) if cls[j] == want and abs(ids[j]) == outermost[key]
                      and walk.get(key, 0) > abs(ids[j])]
        else:
            chosen = np.flatnonzero(cls == want)
        bk = border.groupby(["RoadID", "ID"]).cumcount().to_numpy()
        lookup = {(str(r), int(i), int(k)): g for r, i, k, g in
                  zip(border["RoadID"], border["ID"], bk, border.geometry.values)}
        out = []
        for i in chosen:
            r, lid, k = str(lane["RoadID"].iloc[i]), int(lane["LaneID"].iloc[i]), int(lk[i])
            outer, inner = lookup.get((r, lid, k)), lookup.get((r, lid - int(np.sign(lid)), k))
            if outer is None or inner is None or outer.is_empty or inner.is_empty:
                continue
            xy = shapely.get_coordinates(outer)
            if len(xy) < 2 or not np.isfinite(xy).all():
                continue
            on_inner = shapely.get_coordinates(shapely.line_interpolate_point(
                inner, shapely.line_locate_point(inner, shapely.points(xy))))
            if on_inner.shape != xy.shape:
                continue
            across = xy - on_inner
            span = np.linalg.norm(across, axis=1)
            width = float(np.median(span))
            outward = across / np.maximum(span, 1e-9)[:, None]
            out.append(((xy + on_inner) / 2 - self.origin[:2], width, outward))
        return out

    def _cars(self, rng: np.random.Generator, density: float) -> None:
        slots = []  # (x, y, heading, occupancy probability)
        for line, width, _ in self._lane_lines("parking"):
            perpendicular = width >= 4.5
            step = 2.6 if perpendicular else 6.0
            slots += self._along(line, step, np.pi / 2 if perpendicular else 0.0, 0.65, rng)
        for t in self.flat_parking:
            centre, length, width, heading = obb(t.reshape(-1, 3)[:, :2])
            rows, cols = int(width // 5.0), int(length // 2.6)
            if rows >= 1 and cols >= 1:
                u = np.array([np.cos(heading), np.sin(heading)])
                v = np.array([-u[1], u[0]])
                for r in range(rows):
                    for c in range(cols):
                        p = centre + u * (c - (cols - 1) / 2) * 2.6 + v * (r - (rows - 1) / 2) * 5.0
                        slots.append((p[0], p[1], heading + np.pi / 2, 0.65))
            elif length >= 4.5 and width >= 2.0:
                slots.append((centre[0], centre[1], heading, 0.65))
        for line, width, outward in self._lane_lines("driving", kerbside=True):
            if width >= 2.8:  # kerbside parking where the lane is not driven (checked below)
                kerb = line + outward * (width / 2 - 1.0)
                slots += self._along(kerb, 6.5, 0.0, 0.25, rng)
        if not slots:
            return
        slots = np.array(slots)
        d_track, _ = self.track_fine.query(slots[:, :2])
        slots = slots[d_track >= 2.5]  # centre to centre: at least ~0.7 m between the two cars
        if not len(slots):
            return
        take = rng.random(len(slots)) < np.clip(slots[:, 3] * density, 0, 0.95)
        placed: list[np.ndarray] = []
        for x, y, heading, _ in slots[take]:
            u = np.array([np.cos(heading), np.sin(heading)])
            circles = np.array([[x, y] + u * 1.2, [x, y] - u * 1.2])
            if placed and (np.linalg.norm(np.array(placed)[:, None] - circles[None], axis=2) < 1.9).any():
                continue
            placed += list(circles)
            self._car(rng, np.array([x, y]), heading)

    def _along(self, line: np.ndarray, step: float, turn: float, occupancy: float,
               rng: np.random.Generator) -> list[tuple]:
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))]
        if s[-1] < step:
            return []
        at = np.arange(step / 2, s[-1] - step / 2 + 1e-9, step) + rng.uniform(-0.3, 0.3)
        x, y = np.interp(at, s, line[:, 0]), np.interp(at, s, line[:, 1])
        d = np.column_stack([np.interp(at + 0.5, s, line[:, 0]) - np.interp(at - 0.5, s, line[:, 0]),
                             np.interp(at + 0.5, s, line[:, 1]) - np.interp(at - 0.5, s, line[:, 1])])
        heading = np.arctan2(d[:, 1], d[:, 0]) + turn + rng.normal(0, 0.03, len(at))
        return [(a, b, h, occupancy) for a, b, h in zip(x, y, heading)]

    def _car(self, rng: np.random.Generator, xy: np.ndarray, heading: float) -> None:
        kind = rng.choice(4, p=[0.3, 0.4, 0.2, 0.1])
        length, width, height = [(4.0, 1.75, 1.45), (4.6, 1.8, 1.45), (4.7, 1.9, 1.7), (5.2, 2.0, 2.1)][kind]
        length, width, height = (v * rng.uniform(0.95, 1.05) for v in (length, width, height))
        u = np.array([np.cos(heading), np.sin(heading)])
        v = np.array([-u[1], u[0]])
        probe = np.array([xy + u * a * length / 2 + v * b * width / 2 for a in (-1, 0, 1) for b in (-1, 1)])
        ground = float(np.nanmax(np.r_[self._ground_z(probe, np.nan), -1e9]))
        if ground < -1e8:
            return
        paint = ["car_dark", "car_mid", "car_light"][rng.integers(0, 3)]
        clearance = 0.25
        if kind == 3:  # van: one tall body
            body = shapes.superellipsoid([xy[0], xy[1], ground + clearance + (height - clearance) / 2],
                                         [length / 2, width / 2, (height - clearance) / 2], heading, 0.2, 2, rng, 0.01)
            self.out.add(body, UNKNOWN, paint, "car")
        else:
            lower_h = 0.55 * (height - clearance)
            body = shapes.superellipsoid([xy[0], xy[1], ground + clearance + lower_h / 2],
                                         [length / 2, width / 2, lower_h / 2], heading, 0.2, 2, rng, 0.01)
            cabin_h = height - clearance - lower_h
            cc = xy - u * 0.05 * length
            cabin = shapes.superellipsoid([cc[0], cc[1], ground + clearance + lower_h + cabin_h / 2 - 0.05],
                                          [0.3 * length, 0.46 * width, cabin_h / 2 + 0.05], heading, 0.35, 2)
            self.out.add(body, UNKNOWN, paint, "car")
            self.out.add(cabin, UNKNOWN, "glass", "car")
        for a in (-1, 1):
            for b in (-1, 1):
                wc = xy + u * a * 0.32 * length + v * b * (width / 2 - 0.12)
                w0 = np.r_[wc - v * 0.11, ground + 0.32]
                w1 = np.r_[wc + v * 0.11, ground + 0.32]
                self.out.add(shapes.cylinder(w0, w1, 0.32, 10), UNKNOWN, "rubber", "car")

    def _pedestrians(self, rng: np.random.Generator, density: float, street: float) -> None:
        sidewalk = self._id("sidewalk", -2)
        spots = []
        for tri, cls, part in zip(self.out.tri, self.out.cls, self.out.part):
            mask = (cls == sidewalk) & (part == PART_ID["lane"])
            if mask.any():
                t = tri[mask]
                area = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
                n = rng.poisson(density * area.sum() / 120.0)
                if n:
                    k = rng.choice(len(t), size=n, p=area / area.sum())
                    w = rng.dirichlet([1, 1, 1], n)
                    spots.append((t[k] * w[:, :, None]).sum(axis=1))
        if not spots:  # no sidewalks: people walk on the verge
            pts = self._off_road_points(rng, int(40 * density * max(street, 10) / 10))["furniture"]
            n = min(len(pts), rng.poisson(density * street / 60.0))
            if n:
                spots.append(pts[rng.choice(len(pts), n, replace=False)])
        if not spots:
            return
        spots = np.concatenate(spots)
        d_track, _ = self.track_fine.query(spots[:, :2])
        for p in spots[d_track > 2.0]:
            self._person(rng, p)

    def _person(self, rng: np.random.Generator, p: np.ndarray) -> None:
        s = rng.uniform(0.85, 1.08)  # 1.5-1.9 m tall
        yaw = rng.uniform(0, 2 * np.pi)
        u = np.array([np.cos(yaw), np.sin(yaw), 0])
        v = np.array([-u[1], u[0], 0])
        x, y, z = p
        base = np.array([x, y, z])
        cloth = "cloth"
        stride = rng.uniform(-0.2, 0.2)
        for side in (-1, 1):
            hip = base + v * side * 0.1 * s + [0, 0, 0.85 * s]
            foot = base + v * side * 0.1 * s + u * side * stride * s
            self.out.add(shapes.cylinder(foot, hip, 0.07 * s, 6), UNKNOWN, cloth, "pedestrian")
        torso = shapes.superellipsoid(base + [0, 0, 1.17 * s], [0.13 * s, 0.2 * s, 0.32 * s], yaw, 0.5, 1)
        self.out.add(torso, UNKNOWN, cloth, "pedestrian")
        head = shapes.superellipsoid(base + [0, 0, 1.62 * s], [0.1 * s, 0.09 * s, 0.12 * s], yaw, 1.0, 1)
        self.out.add(head, UNKNOWN, "generic", "pedestrian")
        for side in (-1, 1):
            shoulder = base + v * side * 0.22 * s + [0, 0, 1.42 * s]
            hand = base + v * side * 0.26 * s - u * side * stride * s + [0, 0, 0.8 * s]
            self.out.add(shapes.cylinder(shoulder, hand, 0.045 * s, 5), UNKNOWN, cloth, "pedestrian")

    def _furniture(self, rng: np.random.Generator, p: np.ndarray, yaw: float) -> None:
        kind = rng.choice(["bench", "bin", "bollard"], p=[0.3, 0.3, 0.4])
        x, y, z = p
        if kind == "bench":
            u = np.array([np.cos(yaw), np.sin(yaw)])
            v = np.array([-u[1], u[0]])
            seat = shapes.box([x, y, z + 0.45], (1.8, 0.45, 0.06), yaw)
            back_c = np.array([x, y]) - v * 0.22
            back = shapes.box([back_c[0], back_c[1], z + 0.75], (1.8, 0.05, 0.4), yaw)
            self.out.add(np.concatenate([seat, back]), UNKNOWN, "wood", "furniture")
            for a in (-0.8, 0.8):
                leg = np.array([x, y]) + u * a
                self.out.add(shapes.box([leg[0], leg[1], z + 0.22], (0.06, 0.45, 0.46), yaw), UNKNOWN, "metal",
                             "furniture")
        elif kind == "bin":
            self.out.add(shapes.superellipsoid([x, y, z + 0.45], [0.28, 0.28, 0.45], yaw, 0.3, 2), UNKNOWN,
                         "dark", "furniture")
        else:
            for k in range(int(rng.integers(1, 4))):
                q = np.array([x, y]) + k * 1.5 * np.array([np.cos(yaw), np.sin(yaw)])
                self.out.add(shapes.cylinder([q[0], q[1], z - 0.1], [q[0], q[1], z + 0.9], 0.08, 8), UNKNOWN,
                             "metal", "furniture")
