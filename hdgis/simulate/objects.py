"""The map's objects made real: trees, hedges, poles and lamps, buildings, signs."""

from __future__ import annotations

import numpy as np
import shapely
from scipy.spatial import cKDTree

from hdgis.catalog import SURFACE
from hdgis.layers import is_draped_surface, level_faces
from hdgis.simulate import shapes
from hdgis.simulate.builder import BuilderBase
from hdgis.simulate.materials import FLAT_CLASSES, MATERIAL_ID, PAINT_LIFT, PAINTED_CLASSES, classify
from hdgis.simulate.soup import connected_pieces, obb


class ObjectBuilder(BuilderBase):
    """Builds the mapped objects and signals, moved by up to ``map_error``."""

    def build_objects(self) -> None:
        objects = self._layer("RoadObject")
        self.pole_xy = np.zeros((0, 2))
        self.flat_parking: list[np.ndarray] = []
        if objects is None:
            return
        tri, row, gdf = objects
        cls_feature = classify(self.catalog, "RoadObject", gdf)
        types = gdf["Type"].fillna("").astype(str).str.lower().to_numpy() if "Type" in gdf else \
            np.full(len(gdf), "", object)
        comp = connected_pieces(tri, row)
        order = np.argsort(comp, kind="stable")
        bounds = np.flatnonzero(np.r_[True, np.diff(comp[order]) != 0, True])
        poles = []
        for lo, hi in zip(bounds[:-1], bounds[1:]):
            sel = order[lo:hi]
            t = tri[sel]
            feature = row[sel[0]]
            cid = int(cls_feature[feature])
            if cid == SURFACE:  # a decal or patch: the surface below, already built, is what the beams see
                continue
            name = self.class_name.get(cid, "unknown")
            pts = t.reshape(-1, 3)
            zmin, zmax = pts[:, 2].min(), pts[:, 2].max()
            if name in FLAT_CLASSES or zmax - zmin < 0.05:
                self._flat_object(t, cid, name, zmin)
                continue
            if is_draped_surface(t):  # a decal or painted area on a slope: all of it
                self._flat_object(t, cid, name, zmin, sheet=True)
                continue
            if name != "building" and self.rng.random() < self.config.removed_objects:
                continue
            centre, length, width, heading = obb(pts[:, :2])
            if name == "tree":
                self._tree(centre, zmin, zmax - zmin, width / 2, length / 2, cid)
            elif name == "vegetation":
                self._hedge(centre, zmin, zmax - zmin, length, width, heading, cid)
            elif name == "building":
                self._building(t, zmin, zmax, cid)
            elif name in ("pole", "streetLamp") and length < 1.0:
                xy = self._pole(centre, zmin, zmax - zmin, max(length, width) / 2, cid,
                                lamp=name == "streetLamp", triangular=types[feature] == "guidepost")
                poles.append(xy)
            else:
                self._rigid_copy(t, cid, "metal" if name in ("barrier", "gantry") else "generic")
        self.pole_xy = np.array(poles).reshape(-1, 2)

    def _flat_object(self, t: np.ndarray, cid: int, name: str, zmin: float, sheet: bool = False) -> None:
        t = level_faces(t, None if sheet else zmin + 0.05)
        if not len(t):
            return
        if name == "parking":
            self.flat_parking.append(t)
        # Paint only where the map says paint: an untyped decal or patch (RoadRunner's oil
        # stains, say) is surface treatment, not a bright road mark, and lies under the paint.
        painted = name in PAINTED_CLASSES
        if painted:
            self._add_paint(t, np.zeros(len(t), np.int64))
        t = shapes.subdivide(t, 1.0)
        xy = t[..., :2].reshape(-1, 2)
        t[..., 2] = (self._ground_z(xy, zmin) + (1.0 if painted else 0.6) * PAINT_LIFT).reshape(-1, 3)
        self.out.add(t, cid, "paint" if painted else "asphalt", "flat_object")

    def _rigid_copy(self, t: np.ndarray, cid: int, material: str) -> None:
        shift, yaw = self._offset(0.5)
        centre = t.reshape(-1, 3).mean(axis=0)
        rot = shapes.rotation_z(yaw)
        moved = (t - centre) @ rot.T + centre
        moved[..., :2] += shift
        self.out.add(moved, cid, material, "object")

    def _tree(self, centre: np.ndarray, zbase: float, height: float, half_w: float, half_l: float,
              cid: int) -> None:
        rng = self.rng
        shift, _ = self._offset(1.0)
        c = centre + shift
        ground = float(self._ground_z(c[None], zbase)[0])
        h = height * rng.uniform(0.9, 1.15)
        trunk_r = float(np.clip(0.03 * h, 0.08, 0.35) * rng.uniform(0.8, 1.2))
        crown_r = max(1.3 * max(half_w, half_l), 0.3 * h * rng.uniform(0.8, 1.2), 0.8)
        crown_base = h * rng.uniform(0.3, 0.45)
        rv = max((h - crown_base) / 2, 0.6)
        cz = ground + crown_base + rv
        nblob = int(rng.integers(3, 8))
        blob_c = np.array([c[0], c[1], cz]) + rng.normal(0, 1, (nblob, 3)) * [0.35 * crown_r, 0.35 * crown_r, 0.3 * rv]
        blob_r = rng.uniform(0.45, 0.75, (nblob, 3)) * [crown_r, crown_r, rv]
        area = 4 * np.pi * crown_r * (crown_r + rv) / 2
        count = int(60 * area)
        self.out.add(shapes.leaves(rng, blob_c, blob_r, count, size=rng.uniform(0.2, 0.3)), cid, "leaves", "tree")
        top = [c[0], c[1], ground + crown_base + 0.8 * rv]
        self.out.add(shapes.cylinder([c[0], c[1], ground - 0.3], top, trunk_r, 8), cid, "bark", "tree")
        for bc in blob_c[: int(rng.integers(2, 5))]:
            start = [c[0], c[1], ground + crown_base + rng.uniform(0, 0.5) * rv]
            self.out.add(shapes.cylinder(start, bc, trunk_r * 0.4, 5, caps=False), cid, "bark", "tree")

    def _hedge(self, centre: np.ndarray, zbase: float, height: float, length: float, width: float,
               heading: float, cid: int, part: str = "vegetation") -> None:
        rng = self.rng if part == "vegetation" else self.clutter_rng
        shift, dyaw = self._offset(0.5) if part == "vegetation" else (np.zeros(2), 0.0)
        c = centre + shift
        ground = float(self._ground_z(c[None], zbase)[0])
        nblob = max(1, int(np.ceil(length / 1.5)))
        u = np.array([np.cos(heading + dyaw), np.sin(heading + dyaw)])
        along = np.linspace(-length / 2 + min(length, width) / 2, length / 2 - min(length, width) / 2, nblob)
        centres = np.column_stack([c + along[:, None] * u, np.full(nblob, ground + height / 2)])
        centres += rng.normal(0, 1, centres.shape) * [0.1 * width, 0.1 * width, 0.1 * height]
        rad_h = max(width / 2, length / (2 * nblob)) * 1.15
        radii = np.column_stack([rng.uniform(0.85, 1.15, nblob) * rad_h, rng.uniform(0.85, 1.15, nblob) * rad_h,
                                 rng.uniform(0.9, 1.15, nblob) * height / 2])
        area = nblob * 4 * np.pi * rad_h * (rad_h + height / 2) / 2
        self.out.add(shapes.leaves(rng, centres, radii, int(110 * area), size=0.2, shell=4.0), cid, "leaves", part)

    def _pole(self, centre: np.ndarray, zbase: float, height: float, radius: float, cid: int,
              lamp: bool, triangular: bool) -> np.ndarray:
        rng = self.rng
        shift, _ = self._offset(0.6)
        c = centre + shift
        ground = float(self._ground_z(c[None], zbase)[0])
        tilt = np.radians(rng.uniform(0, 1.0))
        tilt_dir = rng.uniform(0, 2 * np.pi)
        top = np.array([c[0] + height * np.sin(tilt) * np.cos(tilt_dir),
                        c[1] + height * np.sin(tilt) * np.sin(tilt_dir), ground + height])
        r = float(np.clip(radius, 0.04, 0.25))
        self.out.add(shapes.cylinder([c[0], c[1], ground - 0.3], top, r, 3 if triangular else 8), cid,
                     "generic" if triangular else "metal", "pole")
        if lamp:
            _, j = self.track_fine.query(c)
            to_road = self.track_xy[j] - c
            to_road /= max(np.linalg.norm(to_road), 1e-6)
            arm_len = rng.uniform(1.0, 2.0)
            arm_end = top + np.r_[to_road * arm_len, 0.1]
            self.out.add(shapes.cylinder(top - [0, 0, 0.2], arm_end, 0.04, 6), cid, "metal", "pole")
            head = shapes.superellipsoid(arm_end - [0, 0, 0.1], [0.35, 0.15, 0.08],
                                         yaw=float(np.arctan2(to_road[1], to_road[0])), exponent=0.4,
                                         subdivisions=1)
            self.out.add(head, cid, "metal", "pole")
        return c

    def _building(self, t: np.ndarray, zmin: float, zmax: float, cid: int) -> None:
        rng = self.rng
        flat = t[:, :, :2]
        e1, e2 = flat[:, 1] - flat[:, 0], flat[:, 2] - flat[:, 0]
        area2 = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        polys = shapely.polygons(flat[area2 > 1e-6])
        footprint = shapely.union_all(shapely.make_valid(polys)) if len(polys) else None
        if footprint is None or footprint.is_empty or footprint.area < 1.0:
            footprint = shapely.multipoints(t.reshape(-1, 3)[:, :2]).convex_hull
        if footprint.geom_type == "MultiPolygon":
            footprint = max(footprint.geoms, key=lambda g: g.area)
        if footprint.geom_type != "Polygon" or footprint.area < 1.0:
            return
        footprint = shapely.Polygon(footprint.exterior).simplify(0.05)
        footprint = shapely.geometry.polygon.orient(footprint, 1.0)
        shift, yaw = self._offset(1.0)
        footprint = shapely.affinity.rotate(footprint, np.degrees(yaw), origin="centroid")
        footprint = shapely.affinity.translate(footprint, *shift)
        floor_h = rng.uniform(2.8, 3.4)
        spacing = rng.uniform(2.2, 3.2)
        win_w, win_h = rng.uniform(1.0, 1.5), rng.uniform(1.2, 1.6)
        recess = rng.uniform(0.1, 0.2)
        ring = np.asarray(footprint.exterior.coords)[:, :2]
        base = zmin - 0.5
        for a, b in zip(ring[:-1], ring[1:]):
            self._facade(a, b, base, zmin, zmax, floor_h, spacing, win_w, win_h, recess, cid)
        import mapbox_earcut

        roof_xy = ring[:-1]
        idx = mapbox_earcut.triangulate_float64(roof_xy, np.array([len(roof_xy)], np.uint32)).reshape(-1, 3)
        roof = np.column_stack([roof_xy, np.full(len(roof_xy), zmax)])[idx]
        self.out.add(roof, cid, "dark", "building")
        # A ground floor: beams through the windows end inside the building, not on the terrain.
        floor = np.column_stack([roof_xy, np.full(len(roof_xy), zmin + 0.05)])[idx[:, ::-1]]
        self.out.add(floor, cid, "generic", "building")

    def _facade(self, a, b, base, zmin, zmax, floor_h, spacing, win_w, win_h, recess, cid) -> None:
        length = float(np.linalg.norm(b - a))
        if length < 1e-3:
            return
        u = (b - a) / length
        normal = np.array([u[1], -u[0]])  # outward for a counter-clockwise ring
        floors = int((zmax - zmin) // floor_h)
        columns = int((length - 1.0) // spacing) if length > 2.5 else 0
        # Breakpoints along the wall (u) and up it (v); window cells lie between pairs.
        if floors >= 1 and columns >= 1:
            margin = (length - columns * spacing) / 2
            starts = margin + spacing * np.arange(columns) + (spacing - win_w) / 2
            us = np.concatenate([[0.0], np.column_stack([starts, starts + win_w]).ravel(), [length]])
            sills = zmin + floor_h * np.arange(floors) + 0.9
            tops = np.minimum(sills + win_h, zmin + floor_h * (np.arange(floors) + 1) - 0.3)
            vs = np.concatenate([[base], np.column_stack([sills, tops]).ravel(), [zmax]])
        else:
            us, vs = np.array([0.0, length]), np.array([base, zmax])
        nu, nv = len(us) - 1, len(vs) - 1
        iu, iv = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
        window = (iu % 2 == 1) & (iv % 2 == 1)
        if window.any():
            # Ground-floor windows become doors or shop fronts now and then: keep some solid.
            solid = self.rng.random(window.shape) < 0.15
            window &= ~solid

        def corner(uu, vv, depth):
            xy = a + np.multiply.outer(uu, u) - np.multiply.outer(depth, normal)
            return np.concatenate([xy, np.asarray(vv)[..., None]], axis=-1)

        u0, u1, v0, v1 = us[iu], us[iu + 1], vs[iv], vs[iv + 1]
        depth = np.where(window, recess, 0.0)
        # The four corners of every cell in one call (the same values as four calls).
        p00, p10, p11, p01 = corner(np.stack([u0, u1, u1, u0]), np.stack([v0, v0, v1, v1]),
                                    np.broadcast_to(depth, (4,) + depth.shape))
        quads_w = np.concatenate([np.stack([p00, p10, p11], -2)[~window], np.stack([p00, p11, p01], -2)[~window]])
        self.out.add(quads_w, cid, "facade", "building")
        if window.any():
            glass = np.concatenate([np.stack([p00, p10, p11], -2)[window], np.stack([p00, p11, p01], -2)[window]])
            self.out.add(glass, cid, "glass", "building")
            w0 = np.zeros(window.sum())
            wu0, wu1, wv0, wv1 = u0[window], u1[window], v0[window], v1[window]
            sides = (((wu0, wv0), (wu1, wv0)), ((wu1, wv0), (wu1, wv1)),
                     ((wu1, wv1), (wu0, wv1)), ((wu0, wv1), (wu0, wv0)))
            # Per side: its two ends on the wall and at the back of the recess, all in one call.
            ends = [end for side in sides for end in side]
            flush = corner(np.stack([uu for uu, _ in ends]), np.stack([vv for _, vv in ends]),
                           np.broadcast_to(w0, (len(ends),) + w0.shape))
            back = corner(np.stack([uu for uu, _ in ends]), np.stack([vv for _, vv in ends]),
                          np.broadcast_to(w0 + recess, (len(ends),) + w0.shape))
            reveals = []
            for s in range(len(sides)):
                o1, o2, i1, i2 = flush[2 * s], flush[2 * s + 1], back[2 * s], back[2 * s + 1]
                reveals += [np.stack([o1, i1, i2], 1), np.stack([o1, i2, o2], 1)]
            self.out.add(np.concatenate(reveals), cid, "facade", "building")

    def build_signals(self) -> None:
        signals = self._layer("RoadSignal")
        if signals is None:
            return
        tri, row, gdf = signals
        cls = classify(self.catalog, "RoadSignal", gdf)
        light_id = self._id("trafficLight", -2)
        pole_tree = cKDTree(self.pole_xy) if len(self.pole_xy) else None
        for feature in np.unique(row):
            if self.rng.random() < self.config.removed_objects:
                continue
            pts = tri[row == feature].reshape(-1, 3)
            zmin, zmax = pts[:, 2].min(), pts[:, 2].max()
            centre, length, width, heading = obb(pts[:, :2])
            height = zmax - zmin
            if height < 0.05 or length < 0.05:
                continue  # not a physical plate (e.g. a stop line encoded as a signal)
            cid = int(cls[feature])
            shift, dyaw = self._offset(0.5)
            c = centre + shift
            heading += dyaw
            light = cid == light_id
            size = (max(length, 0.3), 0.3, max(height, 0.8)) if light else (length, 0.025, height)
            zc = (zmin + zmax) / 2
            plate = shapes.box([c[0], c[1], zc], size, heading)
            if light:
                self.out.add(plate, cid, "dark", "sign")
            else:
                _, j = self.track_fine.query(c)
                to_road = self.track_xy[j] - c
                facing = shapes.normals(plate)[:, :2] @ to_road > 0
                mat = np.where(facing, MATERIAL_ID["retro"], MATERIAL_ID["metal"]).astype(np.uint8)
                self.out.add(plate, cid, mat, "sign")
            has_pole = pole_tree is not None and np.isfinite(pole_tree.query(c, distance_upper_bound=0.8)[0])
            ground = float(self._ground_z(c[None], zmin - 2.0)[0])
            if not has_pole and zmin - ground > 0.3:
                n = np.array([-np.sin(heading), np.cos(heading)])
                back = c - n * (size[1] / 2 + 0.04) if not light else c
                top = zmin + 0.8 * height
                self.out.add(shapes.cylinder([back[0], back[1], ground - 0.2], [back[0], back[1], top], 0.035, 6),
                             cid, "metal", "sign")
