"""A programmatic street scene: a map, its synthetic cloud, and a simulated scan of "reality".

Used by the tests and ``bench/annotate_bench.py`` so that registration, label transfer and
evaluation can be exercised without any file on disk and independently of the OpenDRIVE
engine, the sampler and the simulator. The map is a set of layers in the contract of
:mod:`hdgis.layers` (MultiPolygon Z of triangles); "reality" differs from the map the way
real scans do (transfer.md): tree crowns bigger than the map's cylinders, hedges bigger
than their boxes, façades optionally off the map, parked cars and pedestrians on mapped
ground, unmapped ground strips, only surfaces facing the scanner seen, sensor noise.

>>> scene = street_scene(length=30.0)
>>> sorted(scene.layers)
['Lane', 'RoadMark', 'RoadObject', 'RoadSignal']
>>> synthetic = sample_synthetic(scene, density=20, seed=1)
>>> sorted(synthetic.dims)
['class_id', 'classification', 'feature_id']
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import geopandas as gpd
import numpy as np
import pyproj
import shapely

from hdgis.catalog import UNKNOWN, load_catalog
from hdgis.lasio import PointCloud

__all__ = ["Scene", "street_scene", "sample_synthetic", "simulate_scan", "rigid_transform",
           "sample_triangles"]

CRS = pyproj.CRS.from_epsg(25832)


@dataclass
class Scene:
    """Map layers (map frame) and the meshes of "reality" with their true classes."""

    layers: dict[str, gpd.GeoDataFrame]
    world_triangles: np.ndarray  # (M, 3, 3)
    world_truth: np.ndarray  # (M,) class id, -1 for clutter / unmapped ground
    origin: np.ndarray
    trajectory_y: float = -1.75
    scanner_height: float = 2.2
    crs: pyproj.CRS | None = field(default=CRS)

    def ground_z(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return _ground_z(x, y, self.origin)


def _ground_z(x, y, origin):
    return origin[2] + 0.004 * (np.asarray(x) - origin[0]) + 0.003 * (np.asarray(y) - origin[1])


# ---------------------------------------------------------------------------- meshes

def _quad(a, b, c, d) -> np.ndarray:
    """Two triangles a-b-c, a-c-d (counter-clockwise seen from the front)."""
    return np.array([[a, b, c], [a, c, d]], dtype=np.float64)


def _box(cx, cy, z0, lx, ly, h, yaw=0.0) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    corners = np.array([[-lx / 2, -ly / 2], [lx / 2, -ly / 2], [lx / 2, ly / 2], [-lx / 2, ly / 2]])
    xy = corners @ np.array([[c, s], [-s, c]]) + [cx, cy]
    lo = [np.array([*p, z0]) for p in xy]
    hi = [np.array([*p, z0 + h]) for p in xy]
    tris = [_quad(hi[0], hi[1], hi[2], hi[3]), _quad(lo[0], lo[3], lo[2], lo[1])]
    for i in range(4):
        j = (i + 1) % 4
        tris.append(_quad(lo[i], lo[j], hi[j], hi[i]))
    return np.concatenate(tris)


def _cylinder(cx, cy, z0, r, h, n=12) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, n + 1)[:-1]
    ring = np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])
    tris = []
    for i in range(n):
        j = (i + 1) % n
        p0, p1 = ring[i], ring[j]
        tris.append(_quad([*p0, z0], [*p1, z0], [*p1, z0 + h], [*p0, z0 + h]))
        tris.append(np.array([[[cx, cy, z0 + h], [*p0, z0 + h], [*p1, z0 + h]]]))
        tris.append(np.array([[[cx, cy, z0], [*p1, z0], [*p0, z0]]]))
    return np.concatenate(tris)


def _sphere(cx, cy, cz, r, n=12) -> np.ndarray:
    lat = np.linspace(-np.pi / 2, np.pi / 2, n // 2 + 1)
    lon = np.linspace(0, 2 * np.pi, n + 1)
    pts = np.stack([
        cx + r * np.cos(lat)[:, None] * np.cos(lon)[None, :],
        cy + r * np.cos(lat)[:, None] * np.sin(lon)[None, :],
        cz + r * np.sin(lat)[:, None] * np.ones_like(lon)[None, :]], axis=-1)
    tris = []
    for i in range(len(lat) - 1):
        for j in range(n):
            tris.append(_quad(pts[i, j], pts[i, j + 1], pts[i + 1, j + 1], pts[i + 1, j]))
    tris = np.concatenate(tris)
    area = np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
    return tris[area > 1e-9]


def _strip(x0, x1, y0, y1, origin, step=5.0, lift=0.0) -> np.ndarray:
    """A flat ground rectangle on the sloped ground, in sections of ``step`` m."""
    xs = np.append(np.arange(x0, x1, step), x1)
    tris = []
    for a, b in zip(xs[:-1], xs[1:]):
        corners = np.array([[a, y0], [b, y0], [b, y1], [a, y1]]) + origin[:2]
        z = _ground_z(corners[:, 0], corners[:, 1], origin) + lift
        p = np.column_stack([corners, z])
        tris.append(_quad(p[0], p[1], p[2], p[3]))
    return np.concatenate(tris)


def _multipolygon(tris: np.ndarray) -> shapely.MultiPolygon:
    return shapely.MultiPolygon([shapely.Polygon(t) for t in tris])


def _on_ground(tris: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Shift object meshes (built at z = 0 in local x/y) onto the map: world x/y, ground z."""
    out = tris.copy()
    cx, cy = out[..., 0].mean(), out[..., 1].mean()
    base = _ground_z(cx + origin[0], cy + origin[1], origin)
    out[..., 0] += origin[0]
    out[..., 1] += origin[1]
    out[..., 2] += base
    return out


# ---------------------------------------------------------------------------- the scene

def street_scene(length: float = 100.0, origin: tuple[float, float, float] = (500_000.0, 5_800_000.0, 50.0),
                 facade_offset: float = 0.0, seed: int = 0) -> Scene:
    """A straight urban street ``length`` m long in UTM-sized coordinates (EPSG:25832).

    Map: two driving lanes, a parking lane with bay marks, two sidewalks, centre and edge
    marks, buildings both sides (with gaps, so the along-street direction is constrained),
    trees, a hedge, a wall, street lamps, a sign pole with its sign and a traffic light.
    Reality adds crowns bigger than the map's tree cylinders, a bigger hedge, parked
    cars, a car on the road, pedestrians, unmapped grass strips, and moves façades by
    ``facade_offset`` m away from the street.
    """
    rng = np.random.default_rng(seed)
    o = np.asarray(origin, dtype=np.float64)
    L = float(length)
    lanes: list[tuple] = []  # (triangles, lane id, type)
    lanes.append((_strip(0, L, -3.5, 0.0, o), -1, "driving"))
    lanes.append((_strip(0, L, 0.0, 3.5, o), 1, "driving"))
    lanes.append((_strip(0, L, 3.5, 6.0, o), 2, "parking"))
    lanes.append((_strip(0, L, 6.0, 9.0, o), 3, "sidewalk"))
    lanes.append((_strip(0, L, -6.5, -3.5, o), -2, "sidewalk"))

    marks: list[tuple] = []  # (triangles, lane id, type)
    w = 0.12
    for x in np.arange(0.0, L - 3.0 + 1e-9, 9.0):
        marks.append((_strip(x, x + 3.0, -w / 2, w / 2, o), 0, "broken"))
    marks.append((_strip(0, L, -3.5 - w / 2, -3.5 + w / 2, o), -1, "solid"))
    marks.append((_strip(0, L, 3.5 - w / 2, 3.5 + w / 2, o), 1, "solid"))
    for x in np.arange(6.0, L - 1.0, 6.0):  # parking bay dividers across the parking lane
        marks.append((_strip(x - w / 2, x + w / 2, 3.5, 6.0, o, step=1.0), 2, "solid"))

    objects: list[tuple] = []  # (map triangles, world triangles, type, name, true class)
    blocks_north = [(x, min(x + 20.0, L - 1.0)) for x in np.arange(2.0, L - 6.0, 25.0)]
    blocks_south = [(x, min(x + 25.0, L - 1.0)) for x in np.arange(5.0, L - 6.0, 30.0)]
    for i, (a, b) in enumerate(blocks_north):
        h = 12.0 + 3.0 * (i % 2)
        m = _on_ground(_box((a + b) / 2, 15.0, 0.0, b - a, 10.0, h), o)
        wld = _on_ground(_box((a + b) / 2, 15.0 + facade_offset, 0.0, b - a, 10.0, h), o)
        objects.append((m, wld, "building", "", 8))
    for a, b in blocks_south:
        m = _on_ground(_box((a + b) / 2, -13.0, 0.0, b - a, 10.0, 10.0), o)
        wld = _on_ground(_box((a + b) / 2, -13.0 - facade_offset, 0.0, b - a, 10.0, 10.0), o)
        objects.append((m, wld, "building", "", 8))
    for x in np.arange(12.0, L - 5.0, 30.0):
        m = _on_ground(_cylinder(x, -5.3, 0.0, 1.5, 8.0), o)
        trunk = _on_ground(_cylinder(x, -5.3, 0.0, 0.2, 3.2, n=8), o)
        crown = _sphere(x + o[0] + 0.3, -5.3 + o[1], 0.0, 2.6)
        crown[..., 2] += _ground_z(x + o[0], -5.3 + o[1], o) + 5.5
        objects.append((m, np.concatenate([trunk, crown]), "tree", "", 4))
    if L > 40:
        a, b = 0.6 * L, 0.6 * L + 10.0
        m = _on_ground(_box((a + b) / 2, -7.3, 0.0, b - a, 0.8, 1.2), o)
        wld = _on_ground(_box((a + b) / 2, -7.3, 0.0, b - a + 0.4, 1.2, 1.5), o)
        objects.append((m, wld, "vegetation", "hedge", 3))
    wall = _on_ground(_box(min(15.0, L / 4), 9.5, 0.0, min(30.0, L / 2), 0.2, 1.0), o)
    objects.append((wall, wall, "barrier", "wall", 6))
    for x in np.arange(10.0, L - 2.0, 25.0):
        lamp = _on_ground(_cylinder(x, 8.5, 0.0, 0.1, 6.0, n=8), o)
        objects.append((lamp, lamp, "pole", "streetLamp", 5))
    sign_x, light_x = 0.5 * L, 0.3 * L
    pole = _on_ground(_cylinder(sign_x, -4.0, 0.0, 0.05, 2.6, n=8), o)
    objects.append((pole, pole, "pole", "", 9))
    light_pole = _on_ground(_cylinder(light_x, -4.0, 0.0, 0.07, 3.9, n=8), o)
    objects.append((light_pole, light_pole, "pole", "", 9))

    signals: list[tuple] = []  # (triangles, type, dynamic, class)
    sign = _on_ground(_box(sign_x, -3.88, 1.9, 0.6, 0.05, 0.6), o)
    signals.append((sign, "206", 0, 7))
    light = _on_ground(_box(light_x, -3.85, 3.0, 0.3, 0.2, 0.9), o)
    signals.append((light, "1000001", 1, 10))

    # Reality only: clutter and unmapped ground (truth unknown).
    clutter = []
    for x in np.arange(9.0, L - 4.0, 12.0):
        clutter.append(_on_ground(_box(x, 4.75, 0.0, 4.5, 1.8, 1.5), o))  # parked cars
    clutter.append(_on_ground(_box(0.45 * L, -1.8, 0.0, 4.5, 1.8, 1.5), o))  # a car on the road
    for x in rng.uniform(3.0, L - 3.0, size=max(2, int(L / 12))):
        y = rng.choice([7.5, -5.0 + rng.uniform(-1.0, 1.0)])
        clutter.append(_on_ground(_cylinder(x, y, 0.0, 0.25, 1.8, n=8), o))  # pedestrians
    unmapped = [_strip(0, L, 9.0, 10.0, o), _strip(0, L, -8.0, -6.5, o)]

    catalog = load_catalog()
    lane_df = gpd.GeoDataFrame({
        "LaneID": [lid for _, lid, _ in lanes], "RoadID": ["1"] * len(lanes),
        "Type": [t for _, _, t in lanes], "Predecessor": [0] * len(lanes), "Successor": [0] * len(lanes)},
        geometry=[_multipolygon(t) for t, _, _ in lanes], crs=CRS)
    mark_df = gpd.GeoDataFrame({
        "RoadID": ["1"] * len(marks), "LaneID": [lid for _, lid, _ in marks],
        "Type": [t for _, _, t in marks]}, geometry=[_multipolygon(t) for t, _, _ in marks], crs=CRS)
    obj_df = gpd.GeoDataFrame({
        "ObjectID": [str(100 + i) for i in range(len(objects))], "RoadID": ["1"] * len(objects),
        "Type": [ob[2] for ob in objects], "Name": [ob[3] for ob in objects]},
        geometry=[_multipolygon(ob[0]) for ob in objects], crs=CRS)
    sig_df = gpd.GeoDataFrame({
        "SignalID": [str(900 + i) for i in range(len(signals))], "RoadID": ["1"] * len(signals),
        "Type": [s[1] for s in signals], "SubType": ["-1"] * len(signals),
        "HOffset": [0.0] * len(signals), "Pitch": [0.0] * len(signals), "Roll": [0.0] * len(signals),
        "Orientation": ["+"] * len(signals), "Name": [""] * len(signals),
        "Dynamic": [s[2] for s in signals]},
        geometry=[_multipolygon(s[0]) for s in signals], crs=CRS)
    layers = {"RoadMark": mark_df, "RoadObject": obj_df, "Lane": lane_df, "RoadSignal": sig_df}
    # The catalog must agree with the truth we planted.
    assert catalog.classify("RoadObject", obj_df["Type"], obj_df["Name"]).tolist() == [ob[4] for ob in objects]

    world, truth = [], []
    lane_cls = catalog.classify("Lane", lane_df["Type"])
    for (t, _, _), cls in zip(lanes, lane_cls):
        world.append(t)
        truth.append(np.full(len(t), cls))
    for t, _, _ in marks:  # lifted a hair so that a ray hits the mark, not the lane under it
        lifted = t.copy()
        lifted[..., 2] += 0.002
        world.append(lifted)
        truth.append(np.full(len(t), 0))
    for _, wld, _, _, cls in objects:
        world.append(wld)
        truth.append(np.full(len(wld), cls))
    for t, _, _, cls in signals:
        world.append(t)
        truth.append(np.full(len(t), cls))
    for t in clutter + unmapped:
        world.append(t)
        truth.append(np.full(len(t), UNKNOWN))
    return Scene(layers, np.concatenate(world), np.concatenate(truth).astype(np.int16), o)


# ---------------------------------------------------------------------------- sampling

def sample_triangles(tris: np.ndarray, density: float, rng: np.random.Generator
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Uniform random points on triangles at ``density`` points per m²: (xyz, triangle index)."""
    area = 0.5 * np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
    expected = area * density
    count = np.floor(expected).astype(np.int64)
    count += rng.random(len(tris)) < (expected - count)
    which = np.repeat(np.arange(len(tris)), count)
    u, v = rng.random(len(which)), rng.random(len(which))
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tris[which]
    xyz = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    return xyz, which


def sample_synthetic(scene: Scene, density: float = 100.0, seed: int = 0) -> PointCloud:
    """The map's synthetic cloud: every map triangle sampled at ``density`` points/m².

    Dims: ``class_id`` (int16, catalog), ``feature_id`` (int32, layer offset + row),
    ``classification`` (ASPRS).
    """
    from hdgis.layers import triangles

    rng = np.random.default_rng(seed)
    catalog = load_catalog()
    xyz, cls, fid = [], [], []
    for offset, name in enumerate(("RoadMark", "RoadObject", "Lane", "RoadSignal")):
        df = scene.layers[name]
        tri, row = triangles(df)
        types = df["Type"].astype(str).to_numpy()
        names = df["Name"].astype(str).to_numpy() if "Name" in df else None
        dynamic = df["Dynamic"].to_numpy().astype(bool) if "Dynamic" in df else None
        feature_cls = catalog.classify(name, types, names, dynamic)
        pts, which = sample_triangles(tri, density, rng)
        xyz.append(pts)
        cls.append(feature_cls[row[which]])
        fid.append(offset * 1_000_000 + row[which])
    class_id = np.concatenate(cls).astype(np.int16)
    return PointCloud(np.concatenate(xyz), {
        "class_id": class_id, "feature_id": np.concatenate(fid).astype(np.int32),
        "classification": catalog.asprs(class_id).astype(np.uint8)}, scene.crs)


def rigid_transform(yaw_deg: float = 0.0, translation=(0.0, 0.0, 0.0), pitch_deg: float = 0.0,
                    roll_deg: float = 0.0, centre=(0.0, 0.0, 0.0)) -> np.ndarray:
    """A 4x4 rotation about ``centre`` (yaw about z, pitch about y, roll about x), then a shift."""
    a, b, c = np.radians([yaw_deg, pitch_deg, roll_deg])
    rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    rx = np.array([[1, 0, 0], [0, math.cos(c), -math.sin(c)], [0, math.sin(c), math.cos(c)]])
    r = rz @ ry @ rx
    centre = np.asarray(centre, dtype=np.float64)
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = centre - r @ centre + np.asarray(translation, dtype=np.float64)
    return m


def simulate_scan(scene: Scene, density: float = 400.0, noise: float = 0.02,
                  transform: np.ndarray | None = None, seed: int = 0) -> PointCloud:
    """A mobile-mapping-like scan of reality: surfaces facing the trajectory, Gaussian noise.

    ``transform`` (map frame -> scan frame) displaces the scan, as a misregistered map
    would appear. Dims: ``truth`` (int16 class id), ``intensity`` (uint16).
    """
    rng = np.random.default_rng(seed)
    tris = scene.world_triangles
    normal = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    centroid = tris.mean(axis=1)
    scanner = np.column_stack([centroid[:, 0], np.full(len(tris), scene.origin[1] + scene.trajectory_y),
                               scene.ground_z(centroid[:, 0], scene.origin[1] + scene.trajectory_y)
                               + scene.scanner_height])
    facing = np.einsum("ij,ij->i", normal, scanner - centroid) > 0
    xyz, which = sample_triangles(tris[facing], density, rng)
    truth = scene.world_truth[facing][which].astype(np.int16)
    # A ray hits the mark, not the lane surface under it: drop lane points under marks.
    marks = shapely.union_all(scene.layers["RoadMark"].geometry.values)
    under = (truth != 0) & (truth != UNKNOWN) & (xyz[:, 2] < scene.ground_z(xyz[:, 0], xyz[:, 1]) + 0.01)
    under[under] = shapely.contains_xy(marks, xyz[under, 0], xyz[under, 1])
    xyz, truth = xyz[~under], truth[~under]
    xyz += rng.normal(0.0, noise, size=xyz.shape)
    if transform is not None:
        from hdgis.register import apply_transform

        xyz = apply_transform(xyz, transform)
    # paint is bright, everything else darker (intensity lets registration see the marks)
    level = np.where(truth == 0, 3000.0, 800.0)
    intensity = np.clip(rng.normal(level, 300.0), 0, 65535).astype(np.uint16)
    return PointCloud(xyz, {"truth": truth, "intensity": intensity}, scene.crs)
