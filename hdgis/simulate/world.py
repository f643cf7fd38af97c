"""The map made real: a triangle world with the true class of every triangle.

The simulator never scans the map itself. Roads get roughness and a slow
height drift, sidewalks a curb step, a terrain skirt surrounds the roads,
trees become trunks with irregular, partly transparent crowns larger than the
map's solid, façades move by up to ``map_error`` and get recessed windows,
poles lean and carry lamp heads, signs become plates on posts, and unmapped
clutter (parked cars, pedestrians, bushes, street furniture, class -1) appears
where it would be. Everything is built in local coordinates (map minus
``origin``) so that Embree's float32 keeps sub-millimetre precision.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import geopandas as gpd
import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from hdgis.catalog import SURFACE, UNKNOWN, UNMAPPED, Catalog
from hdgis.layers import is_draped_surface, is_filler_lane, level_faces
from hdgis.layers import triangles as layer_triangles
from hdgis.simulate import shapes
from hdgis.simulate.config import SimulationConfig
from hdgis.simulate.trajectory import Pass

# name -> (reflectivity 0..~1.2, porous: a beam may pass and return again behind it)
MATERIALS: dict[str, tuple[float, bool]] = {
    "asphalt": (0.12, False),
    "paint": (0.65, False),
    "concrete": (0.28, False),
    "grass": (0.35, False),
    "leaves": (0.45, True),
    "bark": (0.25, False),
    "facade": (0.32, False),
    "glass": (0.04, False),
    "metal": (0.45, False),
    "dark": (0.08, False),
    "retro": (1.2, False),
    "generic": (0.3, False),
    "car_dark": (0.06, False),
    "car_mid": (0.25, False),
    "car_light": (0.6, False),
    "rubber": (0.04, False),
    "cloth": (0.22, False),
    "wood": (0.3, False),
}
MATERIAL_ID = {name: i for i, name in enumerate(MATERIALS)}
REFLECTIVITY = np.array([v[0] for v in MATERIALS.values()], np.float32)
POROUS = np.array([v[1] for v in MATERIALS.values()], bool)

#: What each triangle was built as (for diagnostics and tests; not written to LAS).
PARTS = ("lane", "roadmark", "curb", "terrain", "flat_object", "object", "tree", "vegetation",
         "building", "pole", "sign", "car", "pedestrian", "bush", "furniture", "unpainted_mark")
PART_ID = {name: i for i, name in enumerate(PARTS)}
CLUTTER_PARTS = ("car", "pedestrian", "bush", "furniture")

_RAISED_LANES = {"sidewalk", "walking", "curb"}
_LANE_MATERIAL = {"sidewalk": "concrete", "walking": "concrete", "curb": "concrete", "border": "concrete",
                  "median": "grass", "restricted": "asphalt"}
_FLAT_CLASSES = {"roadmark", "crosswalk", "parking"}
#: Classes the world paints (bright, a few millimetres proud of the surface).
PAINTED_CLASSES = ("roadmark", "crosswalk")
_PAINT_LIFT = 0.005  # m: road paint is a few millimetres proud of the asphalt
_FILLER_SINK = 0.003  # m: how far a filler lane lies under a real lane it overlaps


@dataclass
class World:
    """Triangles (local coordinates) and, per triangle, class, material and part."""

    triangles: np.ndarray
    class_id: np.ndarray
    material: np.ndarray
    part: np.ndarray
    origin: np.ndarray
    _scene: object = field(default=None, repr=False)
    _normals: np.ndarray | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return len(self.triangles)

    def scene(self):
        """The Embree scene of the whole world (built once)."""
        if self._scene is None:
            scene = embree_scene(self.triangles)
            # Embree builds the BVH on the first cast: build it now.
            scene.run(np.zeros((1, 3), np.float32), np.array([[0.0, 0.0, -1.0]], np.float32), output=1)
            self._scene = scene
        return self._scene

    def normals(self) -> np.ndarray:
        """Unit normals of the triangles, float32 (computed once)."""
        if self._normals is None:
            self._normals = shapes.normals(self.triangles, np.float32)
        return self._normals

    def select(self, mask: np.ndarray) -> World:
        return World(self.triangles[mask], self.class_id[mask], self.material[mask], self.part[mask],
                     self.origin)


def embree_scene(tri: np.ndarray):
    """An Embree scene of the triangle soup ``tri`` (M, 3, 3): one geometry, triangle i is primitive i."""
    from embreex import mesh_construction, rtcore_scene

    scene = rtcore_scene.EmbreeScene()
    if len(tri):
        mesh_construction.TriangleMesh(scene, np.ascontiguousarray(tri, dtype=np.float32))
    return scene


class _Parts:
    """Accumulates triangles with their attributes."""

    def __init__(self) -> None:
        self.tri: list[np.ndarray] = []
        self.cls: list[np.ndarray] = []
        self.mat: list[np.ndarray] = []
        self.part: list[np.ndarray] = []

    def add(self, tri: np.ndarray, class_id, material, part: str | np.ndarray) -> None:
        tri = np.asarray(tri, float).reshape(-1, 3, 3)
        if not len(tri):
            return
        n = len(tri)
        self.tri.append(tri)
        self.cls.append(np.broadcast_to(np.asarray(class_id, np.int16), (n,)).copy())
        mat = np.asarray([MATERIAL_ID[material]] if isinstance(material, str) else material, np.uint8)
        self.mat.append(np.broadcast_to(mat, (n,)).copy())
        self.part.append(np.full(n, PART_ID[part], np.uint8) if isinstance(part, str)
                         else np.asarray(part, np.uint8).copy())

    def world(self, origin: np.ndarray) -> World:
        if not self.tri:
            return World(np.zeros((0, 3, 3)), np.zeros(0, np.int16), np.zeros(0, np.uint8),
                         np.zeros(0, np.uint8), origin)
        return World(np.concatenate(self.tri), np.concatenate(self.cls), np.concatenate(self.mat),
                     np.concatenate(self.part), origin)


class SurfaceNoise:
    """A smooth random height field: sum of plane waves (deterministic per generator).

    Being a function of (x, y) only, vertices shared by neighbouring triangles
    move together and the displaced road stays watertight.
    """

    def __init__(self, rng: np.random.Generator, amplitude: float, wavelengths: tuple[float, float],
                 waves: int = 12) -> None:
        self.k = 2 * np.pi / rng.uniform(*wavelengths, waves)
        self.direction = rng.uniform(0, 2 * np.pi, waves)
        self.phase = rng.uniform(0, 2 * np.pi, waves)
        # RMS of a sum of sines of amplitude a is a * sqrt(waves / 2).
        self.amplitude = amplitude / np.sqrt(waves / 2.0)

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, float).reshape(-1, 2)
        if self.amplitude == 0:
            return np.zeros(len(xy))
        # Wave number and direction folded into one 2x(waves) matrix: one product, one sine.
        kx = (self.k * np.cos(self.direction)).astype(np.float32)
        ky = (self.k * np.sin(self.direction)).astype(np.float32)
        xy32 = xy.astype(np.float32)
        arg = xy32[:, :1] * kx + xy32[:, 1:2] * ky + self.phase.astype(np.float32)
        return self.amplitude * np.sin(arg, out=arg).sum(axis=1, dtype=np.float64)


class GroundProbe:
    """Height of the highest ground surface under (x, y), by vertical rays.

    Several triangle sets may be given (each its own Embree scene, so that a scene
    built once for the roads serves again once the terrain is added).
    """

    def __init__(self, *parts: np.ndarray | GroundProbe) -> None:
        self.scenes = []
        self.top = -np.inf
        for part in parts:
            if isinstance(part, GroundProbe):
                self.scenes += part.scenes
                self.top = max(self.top, part.top)
            elif len(part):
                self.scenes.append(embree_scene(part))
                self.top = max(self.top, float(part[..., 2].max()) + 50.0)

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, float).reshape(-1, 2)
        z = np.full(len(xy), np.nan)
        if not self.scenes or not len(xy):
            return z
        origin = np.column_stack([xy, np.full(len(xy), self.top)]).astype(np.float32)
        direction = np.tile(np.array([0, 0, -1], np.float32), (len(xy), 1))
        for scene in self.scenes:
            hit = scene.run(origin, direction, output=1)
            zi = self.top - hit["tfar"].astype(float)
            zi[hit["primID"] < 0] = np.nan
            z = np.fmax(z, zi)
        return z


def _classify(catalog: Catalog, layer: str, gdf: gpd.GeoDataFrame) -> np.ndarray:
    def col(name: str) -> np.ndarray | None:
        return gdf[name].fillna("").astype(str).to_numpy() if name in gdf else None

    types = col("Type")
    types = np.full(len(gdf), "", object) if types is None else types
    dynamic = gdf["Dynamic"].fillna(0).astype(bool).to_numpy() if "Dynamic" in gdf else None
    ids = catalog.classify(layer, types, col("Name"), dynamic)
    return np.where(ids == UNMAPPED, UNKNOWN, ids).astype(np.int16)


def _painted(catalog: Catalog, gdf: gpd.GeoDataFrame) -> np.ndarray:
    """Per mark feature: False where the catalog says it is no paint (a kerb)."""
    types = gdf["Type"].fillna("").astype(str).to_numpy() if "Type" in gdf else np.full(len(gdf), "")
    return catalog.painted("RoadMark", types)


def _components(tri: np.ndarray, feature: np.ndarray) -> np.ndarray:
    """Connected pieces of a triangle soup (shared vertices), never across features."""
    if not len(tri):
        return np.zeros(0, np.int64)
    keys = np.column_stack([np.repeat(feature, 3), np.round(tri.reshape(-1, 3), 3)])
    _, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1, 3)
    n = int(inverse.max()) + 1
    rows = np.concatenate([inverse[:, 0], inverse[:, 1]])
    cols = np.concatenate([inverse[:, 1], inverse[:, 2]])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    return label[inverse[:, 0]]


def _obb(points_xy: np.ndarray) -> tuple[np.ndarray, float, float, float]:
    """Centre, length, width and heading of the minimum rotated rectangle of 2D points."""
    hull = shapely.minimum_rotated_rectangle(shapely.multipoints(points_xy))
    if hull.geom_type != "Polygon":
        centre = points_xy.mean(axis=0)
        span = points_xy.max(axis=0) - points_xy.min(axis=0)
        return centre, float(max(span.max(), 0.05)), float(max(span.min(), 0.05)), 0.0
    c = np.asarray(hull.exterior.coords)[:4]
    e1, e2 = c[1] - c[0], c[2] - c[1]
    l1, l2 = np.linalg.norm(e1), np.linalg.norm(e2)
    major = e1 if l1 >= l2 else e2
    return c.mean(axis=0), float(max(l1, l2)), float(min(l1, l2)), float(np.arctan2(major[1], major[0]))


def _boundary_edges(tri: np.ndarray, feature: np.ndarray | None = None) -> np.ndarray:
    """Edges (K, 2, 3) used by exactly one triangle of the soup (of its ``feature``, if given)."""
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    key = np.round(edges, 3).reshape(-1, 6)
    a, b = key[:, :3], key[:, 3:]
    a_first = (a[:, 0] < b[:, 0]) | ((a[:, 0] == b[:, 0]) & (a[:, 1] <= b[:, 1]))
    first = np.where(a_first[:, None],
                     np.column_stack([a, b]), np.column_stack([b, a]))
    if feature is not None:
        first = np.column_stack([np.tile(feature, 3), first])
    _, inverse, counts = np.unique(first, axis=0, return_inverse=True, return_counts=True)
    return edges[counts[inverse.reshape(-1)] == 1]


def outline_samples(tri: np.ndarray, feature: np.ndarray, step: float = 0.05
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points along the outline of each feature's triangles, every ``step`` m or less.

    Returns the points' plan positions (K, 2), the unit plan normals of the outline
    there (K, 2; the sign is arbitrary) and the length of outline each stands for (K,).
    A feature's outline is the edges of its triangles that no other of its triangles shares.
    """
    if not len(tri):
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    edges = _boundary_edges(tri, feature)[..., :2]
    a, b = edges[:, 0], edges[:, 1]
    length = np.linalg.norm(b - a, axis=1)
    keep = length > 1e-6
    a, b, length = a[keep], b[keep], length[keep]
    pieces = np.maximum(np.ceil(length / step), 1).astype(np.int64)
    edge = np.repeat(np.arange(len(a)), pieces)
    first = np.cumsum(pieces) - pieces
    fraction = (np.arange(len(edge)) - first[edge] + 0.5) / pieces[edge]
    points = a[edge] + (b - a)[edge] * fraction[:, None]
    along = (b - a) / length[:, None]
    normal = np.column_stack([-along[:, 1], along[:, 0]])[edge]
    return points, normal, (length / pieces)[edge]


#: Queries of at least this many points run on the CPUs available (same answers, less wait).
_PARALLEL_QUERY = 20_000


def _query(tree: cKDTree, points: np.ndarray, **options):
    """``tree.query(points, **options)``, in parallel threads for large queries."""
    if len(points) >= _PARALLEL_QUERY:
        from hdgis._parallel import thread_count

        options["workers"] = thread_count()
    return tree.query(points, **options)


def _within(tree: cKDTree, points: np.ndarray, radius: float) -> np.ndarray:
    """``np.isfinite(tree.query(points, distance_upper_bound=radius)[0])``, mostly without the tree.

    A raster of cells of side ``s`` marks the cells holding a tree point; its
    distance transform D (cell centre to the nearest marked centre) bounds the
    distance from a query point to the nearest tree point within
    ``D s +- s sqrt(2)``. Points clear of ``radius`` by that bound (and a
    margin far above rounding) are decided by it; the others, a thin band, by
    the tree itself, so the answer is the tree's.
    """
    from scipy.ndimage import distance_transform_edt

    points = np.asarray(points, float)
    data = tree.data
    if len(points) < _PARALLEL_QUERY or not len(data) or not np.isfinite(points).all():
        d, _ = _query(tree, points, distance_upper_bound=radius)
        return np.isfinite(d)
    lo = np.minimum(data.min(axis=0), points.min(axis=0))
    hi = np.maximum(data.max(axis=0), points.max(axis=0))
    side = max(radius / 8.0, float(np.max(hi - lo)) / 1024.0, 1e-3)
    shape = tuple(int(v) + 1 for v in np.floor((hi - lo) / side))
    occupied = np.zeros(shape, bool)
    cell = np.floor((data - lo) / side).astype(np.int64)
    occupied[cell[:, 0], cell[:, 1]] = True
    gap = distance_transform_edt(~occupied) * side  # centre to the nearest occupied centre
    cell = np.floor((points - lo) / side).astype(np.int64)
    np.clip(cell, 0, np.array(shape) - 1, out=cell)
    at = gap[cell[:, 0], cell[:, 1]]
    slack = side * np.sqrt(2.0) + 1e-6 * (1.0 + radius + float(np.max(np.abs(hi - lo))))
    inside = at + slack < radius
    unsure = np.flatnonzero(~inside & ~(at - slack > radius))
    if len(unsure):
        d, _ = _query(tree, points[unsure], distance_upper_bound=radius)
        inside[unsure] = np.isfinite(d)
    return inside


class WorldBuilder:
    """Builds a :class:`World` from the map layers around the given passes."""

    def __init__(self, layers: dict[str, gpd.GeoDataFrame], passes: list[Pass], config: SimulationConfig,
                 catalog: Catalog, seed: int) -> None:
        self.layers = layers
        self.config = config
        self.catalog = catalog
        seeds = np.random.SeedSequence([seed, 0x5C4A])
        map_seed, clutter_seed, surface_seed = seeds.spawn(3)
        self.rng = np.random.default_rng(map_seed)
        self.clutter_rng = np.random.default_rng(clutter_seed)
        surface_rng = np.random.default_rng(surface_seed)
        # Wavelengths of metres, not centimetres: the lane and the paint on it are
        # triangulated differently, and a linear patch must follow the same surface
        # to well under the paint thickness (finer texture is left to the range noise).
        self.roughness = SurfaceNoise(surface_rng, config.roughness, (5.0, 20.0), waves=8)
        self.drift = SurfaceNoise(surface_rng, config.ground_drift, (40.0, 150.0), waves=4)
        self.undulation = SurfaceNoise(surface_rng, 0.25, (15.0, 60.0), waves=6)
        all_xy = np.concatenate([p.xyz[:, :2] for p in passes])
        self.origin = np.r_[np.floor(all_xy.mean(axis=0)), np.floor(np.concatenate([p.xyz[:, 2] for p in passes]).mean())]
        self.track_xy = all_xy - self.origin[:2]
        self.track_tree = cKDTree(self.track_xy[:: max(1, int(2.0 / max(config.trajectory_spacing, 1e-3)))])
        self.track_fine = cKDTree(self.track_xy)
        self.reach = config.max_range + 15.0
        self.out = _Parts()
        self.class_name = {c.id: c.name for c in catalog.classes}
        self.ground: GroundProbe | None = None
        self.lane_tree: cKDTree | None = None
        self.lane_vertices = np.zeros((0, 3))
        self.lane_tri = np.zeros((0, 3, 3))
        # The painted map features as the map triangulates them (before the world's
        # subdivision, whose halvings leave T-junctions): their outline is what paint shows.
        self._paint_tri: list[np.ndarray] = []
        self._paint_feature: list[np.ndarray] = []
        self._paint_features = 0  # painted map features kept so far: the next one's number

    # -- helpers ---------------------------------------------------------------------------------
    def _add_paint(self, tri: np.ndarray, feature: np.ndarray) -> None:
        """Keep painted map triangles (local frame), one feature number per map feature."""
        if len(tri):
            distinct, local = np.unique(feature, return_inverse=True)
            self._paint_tri.append(np.asarray(tri, float))
            self._paint_feature.append(self._paint_features + local.astype(np.int64))
            self._paint_features += len(distinct)

    def paint_outline(self, step: float = 0.05) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:func:`outline_samples` of the map's paint, local frame."""
        if not self._paint_tri:
            return outline_samples(np.zeros((0, 3, 3)), np.zeros(0, np.int64), step)
        return outline_samples(np.concatenate(self._paint_tri), np.concatenate(self._paint_feature), step)

    def _id(self, name: str, fallback: int = UNKNOWN) -> int:
        c = self.catalog.by_name.get(name)
        return c.id if c is not None else fallback

    def _near(self, xy: np.ndarray, reach: float | None = None) -> np.ndarray:
        if not len(xy):
            return np.zeros(0, bool)
        return _within(self.track_tree, xy, self.reach if reach is None else reach)

    def _surface(self, xy: np.ndarray) -> np.ndarray:
        return self.roughness(xy) + self.drift(xy)

    def _layer(self, name: str) -> tuple[np.ndarray, np.ndarray, gpd.GeoDataFrame] | None:
        gdf = self.layers.get(name)
        if gdf is None or not len(gdf):
            return None
        tri, row = layer_triangles(gdf)
        tri = tri - self.origin
        finite = np.isfinite(tri).all(axis=(1, 2))
        tri, row = tri[finite], row[finite]
        keep = self._near(tri.mean(axis=1)[:, :2])
        return tri[keep], row[keep], gdf

    def _offset(self, scale: float = 1.0) -> tuple[np.ndarray, float]:
        """A random horizontal offset of at most map_error*scale and a small heading error."""
        r = self.config.map_error * scale * np.sqrt(self.rng.random())
        a = self.rng.uniform(0, 2 * np.pi)
        return np.array([r * np.cos(a), r * np.sin(a)]), float(np.radians(self.rng.normal(0, 0.3)))

    def _ground_z(self, xy: np.ndarray, fallback: float) -> np.ndarray:
        z = self.ground(xy) if self.ground is not None else np.full(len(np.atleast_2d(xy)), np.nan)
        return np.where(np.isfinite(z), z, fallback)

    # -- ground ----------------------------------------------------------------------------------
    def build_ground(self) -> None:
        lanes = self._layer("Lane")
        ground_tri = []
        if lanes is not None:
            tri, row, gdf = lanes
            cls = _classify(self.catalog, "Lane", gdf)[row]
            types = gdf["Type"].fillna("").astype(str).str.lower().to_numpy()[row]
            raised = np.isin(types, list(_RAISED_LANES))
            tri = self._raise_sidewalks(tri, row, raised)
            curb_faces, curb_cls = self._curb_faces(tri, row, raised, cls)
            mat = np.array([MATERIAL_ID[_LANE_MATERIAL.get(t, "asphalt")] for t in types], np.uint8) \
                if len(types) else np.zeros(0, np.uint8)
            if len(tri):
                self.lane_vertices = np.unique(np.round(tri.reshape(-1, 3), 3), axis=0)
                self.lane_tree = cKDTree(self.lane_vertices[:, :2])
            # A filler lane (type "none") laid over real lanes in a junction is the same
            # asphalt; a hair lower, so the beams see the lane with a purpose, not a coin flip.
            tri = tri - (is_filler_lane(types) * _FILLER_SINK)[:, None, None] * [0, 0, 1]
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
            cls = _classify(self.catalog, "RoadMark", gdf)[row]
            painted = np.isin(cls, [self._id(n, -2) for n in PAINTED_CLASSES])
            self._add_paint(tri[painted], row[painted])
            # kerb and grass marks (catalog: painted = false) are told apart for the intensity model
            part = np.where(_painted(self.catalog, gdf)[row], PART_ID["roadmark"], PART_ID["unpainted_mark"])
            tri, cls, part = shapes.subdivide(tri, 1.5, cls, part)
            tri[..., 2] += self._surface(tri[..., :2].reshape(-1, 2)).reshape(-1, 3) + _PAINT_LIFT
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
            edges = _boundary_edges(tri[sel])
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
        near_road = _within(lane_tree, grid, cfg.terrain_margin + cell)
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
        d, j = _query(self.lane_tree, xy, k=k)
        d, j = d.reshape(len(xy), k), j.reshape(len(xy), k)
        w = 1.0 / np.maximum(d, 0.3) ** 2
        zi = (w * lane_v[j, 2]).sum(axis=1) / w.sum(axis=1)
        fade = np.clip((d[:, 0] - 1.0) / 10.0, 0.0, 1.0)
        return zi - 0.02 + self.undulation(xy) * fade + self.drift(xy) + 3 * self.roughness(xy)

    # -- mapped objects --------------------------------------------------------------------------
    def build_objects(self) -> None:
        objects = self._layer("RoadObject")
        self.pole_xy = np.zeros((0, 2))
        self.flat_parking: list[np.ndarray] = []
        if objects is None:
            return
        tri, row, gdf = objects
        cls_feature = _classify(self.catalog, "RoadObject", gdf)
        types = gdf["Type"].fillna("").astype(str).str.lower().to_numpy() if "Type" in gdf else \
            np.full(len(gdf), "", object)
        comp = _components(tri, row)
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
            if name in _FLAT_CLASSES or zmax - zmin < 0.05:
                self._flat_object(t, cid, name, zmin)
                continue
            if is_draped_surface(t):  # a decal or painted area on a slope: all of it
                self._flat_object(t, cid, name, zmin, sheet=True)
                continue
            if name != "building" and self.rng.random() < self.config.removed_objects:
                continue
            centre, length, width, heading = _obb(pts[:, :2])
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
        t[..., 2] = (self._ground_z(xy, zmin) + (1.0 if painted else 0.6) * _PAINT_LIFT).reshape(-1, 3)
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
        cls = _classify(self.catalog, "RoadSignal", gdf)
        light_id = self._id("trafficLight", -2)
        pole_tree = cKDTree(self.pole_xy) if len(self.pole_xy) else None
        for feature in np.unique(row):
            if self.rng.random() < self.config.removed_objects:
                continue
            pts = tri[row == feature].reshape(-1, 3)
            zmin, zmax = pts[:, 2].min(), pts[:, 2].max()
            centre, length, width, heading = _obb(pts[:, :2])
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

    # -- unmapped clutter ------------------------------------------------------------------------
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
        cls = _classify(self.catalog, "Lane", lane)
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
                if types[j] in _RAISED_LANES:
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
            centre, length, width, heading = _obb(t.reshape(-1, 3)[:, :2])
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
