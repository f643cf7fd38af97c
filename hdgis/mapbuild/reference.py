"""The elements of a map (.xodr, or xodr2gpkg's .gpkg) in the form :mod:`hdgis.mapbuild.diff` compares.

:class:`Elements` holds point-like elements (class, position, ground height, height),
areas (buildings: footprint, height) and linear elements (lane lines, curbs) as sample
points along them, each sample knowing its feature. Built elements (``mapbuild``'s
GeoPackage) and map elements become the same structure, so that one matcher serves both.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Elements", "from_built", "from_map", "sample_lines", "covered", "seen_lines", "transformed",
           "POINT_CLASSES", "AREA_CLASSES"]

POINT_CLASSES = ("pole", "streetLamp", "trafficSign", "trafficLight", "tree")
AREA_CLASSES = ("building",)
#: Spacing (m) of the samples along linear elements.
STEP = 0.25
#: Map elements of one class whose plan footprints come closer than this (m) are one
#: structure (a mast's two signal heads, a sign and its twin facing the other way, a mast and
#: the arm it carries): one element where its lowest part stands, as a scan shows one post.
ONE_POST = 0.3
#: A signal lower than this (m) and ten times wider lies on the road: a marking coded as a
#: signal (a stop line, a crosswalk: esmini's ``SgRM...``), not a pole-like element.
FLAT = 0.1


@dataclass
class Elements:
    """Elements of one source, by kind."""

    points: dict[str, np.ndarray] = field(default_factory=dict)  # id, class_id, x, y, z, height
    areas: list[tuple[str, int, object, float]] = field(default_factory=list)  # id, class, polygon, height
    lines: dict[str, tuple[np.ndarray, np.ndarray, list[str]]] = field(default_factory=dict)
    # kind -> (samples (n, 2), feature index per sample, feature ids)
    crs: object = None
    seen: dict[str, np.ndarray] = field(default_factory=dict)  # kind -> samples the scan saw (lines)


def sample_lines(geoms, ids: list[str]) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Points (x, y, z) every :data:`STEP` m along lines or polygon outlines, with their feature index.

    >>> import shapely
    >>> xyz, owner, _ = sample_lines([shapely.LineString([(0, 0, 5), (1, 0, 5)])], ["a"])
    >>> xyz.shape, owner.tolist(), float(xyz[0, 2])
    ((5, 3), [0, 0, 0, 0, 0], 5.0)
    """
    import shapely

    geoms = np.asarray(geoms, dtype=object)
    if not len(geoms):
        return np.empty((0, 3)), np.zeros(0, np.int64), list(ids)
    rings = shapely.boundary(geoms)
    rings = np.where(shapely.get_type_id(geoms) >= 3, rings, geoms)  # polygons: their outline
    dense = shapely.segmentize(rings, STEP)
    xyz, owner = shapely.get_coordinates(dense, include_z=True, return_index=True)
    # heights kept (0 where the geometry has none): a registration's tilt moves x, y with z
    xyz[:, 2] = np.nan_to_num(xyz[:, 2])
    return xyz, owner.astype(np.int64), list(ids)


def _point_table(rows: list[tuple]) -> dict[str, np.ndarray]:
    cols = list(zip(*rows)) if rows else [[] for _ in range(6)]
    return {"id": np.array(cols[0], dtype=object), "class_id": np.array(cols[1], dtype=np.int64),
            "x": np.array(cols[2], dtype=float), "y": np.array(cols[3], dtype=float),
            "z": np.array(cols[4], dtype=float), "height": np.array(cols[5], dtype=float)}


def from_built(path: str | Path, catalog) -> Elements:
    """Elements of a ``hdgis mapbuild`` GeoPackage."""
    from hdgis.mapbuild import read_elements

    layers = read_elements(path)
    names = {c.id: c.name for c in catalog.classes}
    rows = []
    areas = []
    for layer in ("RoadObject", "RoadSignal"):
        f = layers[layer]
        for rec, geom in zip(f.itertuples(), f.geometry):
            if names.get(rec.ClassID) in AREA_CLASSES:
                areas.append((str(rec.ObjectID), int(rec.ClassID), geom, float(rec.Height)))
            elif names.get(rec.ClassID) in POINT_CLASSES:
                rows.append((str(getattr(rec, "ObjectID", None) or rec.SignalID), int(rec.ClassID), rec.X, rec.Y,
                             rec.Z, rec.Height))
    borders = layers["LaneBorder"]
    lines = {}
    for kind in ("laneLine", "curb"):
        sel = borders[borders["Type"] == kind]
        lines[kind] = sample_lines(sel.geometry.values, [str(i) for i in sel["ID"]])
    return Elements(_point_table(rows), areas, lines, crs=layers["RoadObject"].crs)


def from_map(path: str | Path, catalog, epsilon: float = 0.1) -> Elements:
    """Elements of an OpenDRIVE map or of its xodr2gpkg GeoPackage."""
    from hdgis.mapio import read_layers

    wanted = ["Lane", "RoadMark", "RoadObject", "RoadSignal"]
    options = {"epsilon": epsilon} if Path(path).suffix.lower() == ".xodr" else {}
    layers = read_layers(path, wanted, **options)
    return _map_elements(layers, catalog)


def _map_elements(layers: dict, catalog) -> Elements:
    import shapely

    from hdgis.mapbuild.footprints import LINE_ASPECT
    from hdgis.mapbuild.footprints import elongation

    names = {c.id: c.name for c in catalog.classes}
    rows, areas, plans = [], [], []
    objects = layers["RoadObject"]
    classes = catalog.classify("RoadObject", objects["Type"].astype(str).values, objects["Name"].astype(str).values)
    for oid, cid, geom in zip(objects["ObjectID"].astype(str), classes, objects.geometry.values):
        name = names.get(int(cid))
        if name in POINT_CLASSES:
            for k, (*part, plan) in enumerate(_instances(geom)):
                rows.append((f"{oid}#{k}" if k else oid, int(cid), *part))
                plans.append(plan)
        elif name in AREA_CLASSES and geom is not None:
            z = shapely.get_coordinates(geom, include_z=True)[:, 2]
            areas.append((oid, int(cid), _footprint(geom), float(z.max() - z.min())))
    signals = layers["RoadSignal"]
    sclasses = catalog.classify("RoadSignal", signals["Type"].astype(str).values, signals["Name"].astype(str).values,
                                dynamic=signals["Dynamic"].values)
    for sid, cid, geom in zip(signals["SignalID"].astype(str), sclasses, signals.geometry.values):
        if names.get(int(cid)) in POINT_CLASSES and geom is not None and not geom.is_empty:
            xyz = shapely.get_coordinates(geom, include_z=True)
            tall, wide = float(np.ptp(xyz[:, 2])), float(np.ptp(xyz[:, :2], axis=0).max())
            if tall < FLAT and wide >= 10 * tall and wide > 0:
                continue
            rows.append((sid, int(cid), float(xyz[:, 0].mean()), float(xyz[:, 1].mean()), float(xyz[:, 2].min()), tall))
            plans.append(shapely.multipoints(xyz[:, :2]).convex_hull)
    marks = layers["RoadMark"]
    outlines = _dissolved(marks.geometry.values)
    elongated = np.array([elongation(o) >= LINE_ASPECT for o in outlines], dtype=bool)
    ids = [f"{r}/{l}/{i}" for i, (r, l) in enumerate(zip(marks["RoadID"], marks["LaneID"]))]
    lines = {"laneLine": sample_lines(outlines[elongated], [i for i, e in zip(ids, elongated) if e])}
    lanes = layers["Lane"]
    curb = lanes[lanes["Type"].astype(str) == "curb"]
    lines["curb"] = sample_lines(_dissolved(curb.geometry.values),
                                 [f"{r}/{l}" for r, l in zip(curb["RoadID"], curb["LaneID"])])
    return Elements(_one_per_post(_point_table(rows), plans), areas, lines, crs=objects.crs)


def _one_per_post(p: dict[str, np.ndarray], plans: list) -> dict[str, np.ndarray]:
    """The point table with each class's elements whose plan footprints ``plans`` come
    within :data:`ONE_POST` of each other joined: where the lowest of them stands, from the
    lowest ground to the highest top, ids joined by '+'.

    >>> import shapely
    >>> t = _point_table([("mast", 1, 0.0, 0.0, 0.0, 9.7), ("arm", 1, 2.0, 0.0, 5.0, 1.3), ("c", 2, 0.0, 0.0, 3.0, 0.8)])
    >>> plans = [shapely.Point(0, 0).buffer(0.1), shapely.box(0.1, -0.05, 4.0, 0.05), shapely.Point(0, 0)]
    >>> j = _one_per_post(t, plans)
    >>> j["id"].tolist(), j["x"].tolist(), np.round(j["height"], 6).tolist()
    (['mast+arm', 'c'], [0.0, 0.0], [9.7, 0.8])
    """
    import shapely
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(p["x"])
    if n < 2:
        return p
    plans = np.asarray(plans, dtype=object)
    i, j = shapely.STRtree(plans).query(plans, predicate="dwithin", distance=ONE_POST)
    same = (p["class_id"][i] == p["class_id"][j]) & (i != j)
    _, post = connected_components(coo_matrix((np.ones(same.sum()), (i[same], j[same])), shape=(n, n)),
                                   directed=False)
    by_foot = np.lexsort((p["z"], post))  # per structure, its lowest element first
    foot = by_foot[np.flatnonzero(np.r_[True, post[by_foot][1:] != post[by_foot][:-1]])]
    order = foot[np.argsort([np.flatnonzero(post == post[f])[0] for f in foot])]  # in the order first met
    high = np.full(post.max() + 1, -np.inf)
    np.maximum.at(high, post, p["z"] + p["height"])
    ids = np.array(["+".join(p["id"][post == post[f]]) for f in order], dtype=object)
    return {"id": ids, "class_id": p["class_id"][order], "x": p["x"][order], "y": p["y"][order],
            "z": p["z"][order], "height": high[post[order]] - p["z"][order]}


def _dissolved(geoms) -> np.ndarray:
    """One 2-D outline per mesh feature (its triangles merged)."""
    import shapely

    out = []
    for g in geoms:
        if g is None or g.is_empty:
            out.append(shapely.Polygon())
            continue
        tris = shapely.get_parts(shapely.force_2d(g))
        out.append(shapely.union_all(shapely.buffer(tris[shapely.area(tris) > 1e-9], 1e-4, quad_segs=1)))
    return np.array(out, dtype=object)


def _footprint(geom):
    return _dissolved([geom])[0]


def _instances(geom) -> list[tuple]:
    """(x, y, ground z, height, plan footprint) of each connected part of a mesh (a repeated
    object has many): x, y from the part's lower 40 %, as the builder measures a post rather
    than its arm."""
    import shapely

    if geom is None or geom.is_empty:
        return []
    tris = shapely.get_parts(geom)
    xyz = shapely.get_coordinates(tris, include_z=True).reshape(len(tris), -1, 3)[:, :3]
    flat = shapely.force_2d(tris)
    merged = shapely.get_parts(shapely.union_all(shapely.buffer(flat, 0.05, quad_segs=1)))
    tree = shapely.STRtree(merged)
    owner = tree.query(shapely.centroid(flat), predicate="within")
    part = np.full(len(tris), -1)
    part[owner[0]] = owner[1]
    out = []
    for k in range(len(merged)):
        p = xyz[part == k].reshape(-1, 3)
        if not len(p):
            continue
        g, top = float(p[:, 2].min()), float(p[:, 2].max())
        low = p[p[:, 2] <= g + max(0.4 * (top - g), 0.5)]
        lo, hi = low[:, :2].min(axis=0), low[:, :2].max(axis=0)
        out.append((float((lo[0] + hi[0]) / 2), float((lo[1] + hi[1]) / 2), g, top - g, merged[k]))
    return out


def transformed(el: Elements, matrix: np.ndarray) -> Elements:
    """``el`` moved by the 4x4 rigid ``matrix`` (points, footprints and line samples)."""
    import shapely

    m = np.asarray(matrix, dtype=float)
    p = el.points
    xyz = np.column_stack([p["x"], p["y"], p["z"]]) @ m[:3, :3].T + m[:3, 3]
    points = {**p, "x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2]}

    def move(c: np.ndarray) -> np.ndarray:  # the full 3-D motion: a tilt moves x, y with z
        return c @ m[:3, :3].T + m[:3, 3]

    areas = [(i, c, shapely.force_2d(shapely.transform(g, move, include_z=True)), h) for i, c, g, h in el.areas]
    lines = {k: (move(s) if len(s) else s, o, ids) for k, (s, o, ids) in el.lines.items()}
    return Elements(points, areas, lines, el.crs, el.seen)


def covered(el: Elements, xy: np.ndarray, reach: float = 2.0, cell: float = 1.0) -> Elements:
    """The part of ``el`` that a cloud covering ``xy`` can show: elements with a cloud
    point within about ``reach`` m (cells of ``cell`` m). A map is often larger than a scan
    of it; elements it never came near are neither found nor missing."""
    from scipy.ndimage import binary_dilation

    if not len(xy):
        return Elements({k: v[:0] for k, v in el.points.items()}, [], {}, el.crs)
    lo = xy.min(axis=0) - reach - cell
    keys = np.floor((xy - lo) / cell).astype(np.int64)
    grid = np.zeros(keys.max(axis=0) + int(np.ceil(reach / cell)) + 2, bool)
    grid[keys[:, 0], keys[:, 1]] = True
    r = int(np.ceil(reach / cell))
    yy, xx = np.mgrid[-r:r + 1, -r:r + 1]
    grid = binary_dilation(grid, structure=(xx ** 2 + yy ** 2) <= r * r)

    def inside(pts: np.ndarray) -> np.ndarray:
        k = np.floor((np.asarray(pts, dtype=float).reshape(-1, 2) - lo) / cell).astype(np.int64)
        ok = (k >= 0).all(axis=1) & (k < grid.shape).all(axis=1)
        out = np.zeros(len(k), bool)
        out[ok] = grid[k[ok, 0], k[ok, 1]]
        return out

    p = el.points
    keep = inside(np.column_stack([p["x"], p["y"]]))
    areas = [a for a in el.areas if inside(sample_lines([a[2]], [a[0]])[0][:, :2]).any()]
    lines, seen = {}, {}
    for kind, (s, own, ids) in el.lines.items():
        m = inside(s[:, :2]) if len(s) else np.zeros(0, bool)
        lines[kind] = (s[m], own[m], ids)
        if kind in el.seen:
            seen[kind] = el.seen[kind][m]
    return Elements({k: v[keep] for k, v in p.items()}, areas, lines, el.crs, seen)


def seen_lines(el: Elements, xyz: np.ndarray, radius: float = 0.5) -> Elements:
    """``el`` with, per linear kind, the samples where the scan ``xyz`` (in the map's frame)
    saw the ground closely enough to show a mark: its ground echoes there (within 0.15 m
    of the lowest point around) would put :data:`~hdgis.mapbuild.instances.FEWEST` echoes
    on the smallest mark (:data:`~hdgis.mapbuild.layers.MARK_AREA`), as ``mapbuild`` needs.
    A line under a parked car or beyond the scanner's reach is neither found nor gone.

    >>> import shapely
    >>> g = np.random.default_rng(0).uniform(0, 10, (20000, 2))  # 200 points per m2, for x < 5 only
    >>> cloud = np.column_stack([g[g[:, 0] < 5], np.zeros((g[:, 0] < 5).sum())])
    >>> el = Elements(lines={"laneLine": sample_lines([shapely.LineString([(1, 5), (9, 5)])], ["a"])})
    >>> s = seen_lines(el, cloud).seen["laneLine"]
    >>> int(s.sum()), len(s)
    (18, 33)
    """
    from dataclasses import replace

    from scipy.spatial import cKDTree

    from hdgis.learn.features import height_above_ground
    from hdgis.mapbuild.instances import FEWEST
    from hdgis.mapbuild.layers import MARK_AREA

    xyz = np.asarray(xyz, dtype=float)
    ground = xyz[height_above_ground(xyz, 1.0) < 0.15] if len(xyz) else xyz
    tree = cKDTree(ground[:, :2]) if len(ground) else None
    seen = {}
    for kind, (s, _, _) in el.lines.items():
        if tree is None or not len(s):
            seen[kind] = np.zeros(len(s), bool)
            continue
        n = np.asarray(tree.query_ball_point(s[:, :2], radius, return_length=True), dtype=float)
        seen[kind] = n / (np.pi * radius ** 2) * MARK_AREA >= FEWEST
    return replace(el, seen=seen)
