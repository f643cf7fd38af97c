"""Valid plan-view footprints of triangle meshes: what a mesh feature is in a GIS layer.

A mesh feature written as a MultiPolygon Z of edge-sharing triangles is invalid under OGC
Simple Features (the polygons of a MultiPolygon may touch only at points), so QGIS
Processing refuses it by default. :func:`footprints` dissolves each feature's triangles
into one valid MultiPolygon Z: the union of their plan-view projections, each outline
vertex carrying the height of the lowest triangle of the feature under it (a lane's or a
mark's surface; an object's or a sign's base). The triangles themselves travel unchanged
in companion layers (see :func:`hdgis.xodr.convert`).

>>> import numpy as np, shapely
>>> sq = np.array([[[0, 0, 1], [1, 0, 1], [1, 1, 2]], [[0, 0, 1], [1, 1, 2], [0, 1, 2]]], float)
>>> g = footprints(sq, np.array([0, 0]), 1)[0]
>>> bool(shapely.is_valid(g)), g.geom_type, round(g.area, 9), sorted(set(shapely.get_coordinates(g, include_z=True)[:, 2].tolist()))
(True, 'MultiPolygon', 1.0, [1.0, 2.0])
"""

from __future__ import annotations

import numpy as np

__all__ = ["footprints", "MIN_FOOTPRINT"]

#: Half-width (m) of the footprint given to a feature whose triangles cover no plan area
#: (a signal of zero width and height): its vertices' plan hull grown by this much, so the
#: element keeps its position in a valid polygon far below the 0.1 m sampling tolerance.
MIN_FOOTPRINT = 0.005
#: A face nearer vertical than this (|n_z| / |n|) adds no plan area, only slivers to union.
_VERTICAL = 1e-6
#: Distance (m) within which an outline vertex is taken to lie on a triangle (noding error).
_ON_TRIANGLE = 1e-6


def footprints(tris: np.ndarray, owner: np.ndarray, n: int, degenerate: np.ndarray | None = None,
               degenerate_owner: np.ndarray | None = None, anchors: np.ndarray | None = None) -> np.ndarray:
    """One valid MultiPolygon Z per feature from its triangles (M, 3, 3) and ``owner`` (M,).

    ``degenerate`` (K, 3) / ``degenerate_owner`` (K,): vertices of the faces dropped for lack
    of area; a feature with no area left gets its :data:`MIN_FOOTPRINT` polygon from them,
    one with no vertex at all the polygon around its ``anchors`` row (n, 3), the element's own
    position (an object whose outline has two corners). Only a feature with none of these
    (or a non-finite anchor) stays empty: it has no position.
    """
    import shapely

    out = np.full(n, shapely.from_wkt("MULTIPOLYGON Z EMPTY"), dtype=object)
    normal = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    plan = np.abs(normal[:, 2]) > _VERTICAL * np.linalg.norm(normal, axis=1)
    tris, owner = tris[plan], owner[plan]
    polys = shapely.polygons(tris[:, :, :2])
    bounds = np.searchsorted(owner, np.arange(n + 1))  # owner is non-decreasing
    flat = np.empty(n, dtype=object)
    for i in np.flatnonzero(np.diff(bounds)).tolist():  # a loop over features, not points
        flat[i] = _union(polys[bounds[i]:bounds[i + 1]])
    have = np.flatnonzero(np.diff(bounds))
    if len(have):
        out[have] = _with_heights(flat[have], have, tris, owner)
    if degenerate is not None and len(degenerate):
        lost = np.setdiff1d(np.unique(degenerate_owner), have)
        for i in lost.tolist():
            out[i] = _minimal(degenerate[degenerate_owner == i])
    if anchors is not None:
        left = np.flatnonzero(shapely.is_empty(out) & np.isfinite(anchors).all(axis=1))
        for i in left.tolist():
            out[i] = _minimal(anchors[i:i + 1])
    return out


def _union(polys: np.ndarray):
    """The triangles' union: as a coverage when they form one (5-10x faster), else overlaid."""
    import shapely
    from shapely.errors import GEOSException

    try:
        merged = shapely.coverage_union_all(polys)
        if shapely.is_valid(merged):
            return merged
    except GEOSException:  # overlapping or not noded: not a coverage
        pass
    return shapely.union_all(polys)


def _as_multi(geoms: np.ndarray) -> np.ndarray:
    import shapely

    parts, index = shapely.get_parts(geoms, return_index=True)
    keep = shapely.get_type_id(parts) == 3  # polygons only (a union of polygons has no others)
    multi = np.full(len(geoms), shapely.from_wkt("MULTIPOLYGON EMPTY"), dtype=object)
    present = np.unique(index[keep])
    if len(present):
        compact = np.searchsorted(present, index[keep])
        multi[present] = shapely.multipolygons(parts[keep], indices=compact)
    return multi


def _with_heights(flat: np.ndarray, features: np.ndarray, tris: np.ndarray, owner: np.ndarray) -> np.ndarray:
    """``flat`` footprints with z: the lowest of the feature's triangles under each vertex."""
    import shapely

    multi = _as_multi(flat)
    xy, which = shapely.get_coordinates(multi, return_index=True)
    feature = features[which]
    tree = shapely.STRtree(shapely.polygons(tris[:, :, :2]))
    point_i, tri_i = tree.query(shapely.points(xy), predicate="dwithin", distance=_ON_TRIANGLE)
    same = owner[tri_i] == feature[point_i]
    point_i, tri_i = point_i[same], tri_i[same]
    z = _barycentric_z(xy[point_i], tris[tri_i])
    lowest = np.full(len(xy), np.inf)
    np.minimum.at(lowest, point_i, z)
    missing = ~np.isfinite(lowest)
    if missing.any():  # not expected (vertices come from the triangles' edges): nearest vertex
        lowest[missing] = _nearest_vertex_z(xy[missing], feature[missing], tris, owner)
    return shapely.set_coordinates(shapely.force_3d(multi), np.column_stack([xy, lowest]))


def _barycentric_z(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Height at plan points ``p`` (K, 2) on triangles ``t`` (K, 3, 3), clamped to the triangle."""
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    v0, v1, v2 = b[:, :2] - a[:, :2], c[:, :2] - a[:, :2], p - a[:, :2]
    den = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
    u = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / den
    v = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / den
    u, v = np.clip(u, 0, 1), np.clip(v, 0, 1)
    scale = np.maximum(u + v, 1)  # points a noding error outside: back onto the nearest edge
    u, v = u / scale, v / scale
    return a[:, 2] + u * (b[:, 2] - a[:, 2]) + v * (c[:, 2] - a[:, 2])


def _nearest_vertex_z(xy: np.ndarray, feature: np.ndarray, tris: np.ndarray, owner: np.ndarray) -> np.ndarray:
    out = np.empty(len(xy))
    verts, vowner = tris.reshape(-1, 3), np.repeat(owner, 3)
    for k, (p, f) in enumerate(zip(xy, feature.tolist())):
        own = verts[vowner == f]
        out[k] = own[np.argmin(((own[:, :2] - p) ** 2).sum(axis=1)), 2]
    return out


def _minimal(verts: np.ndarray):
    """A :data:`MIN_FOOTPRINT` polygon around degenerate vertices, at their mean height."""
    import shapely

    hull = shapely.convex_hull(shapely.multipoints(verts[:, :2]))
    grown = shapely.buffer(hull, MIN_FOOTPRINT, quad_segs=1, join_style="mitre")
    return shapely.multipolygons([shapely.force_3d(grown, verts[:, 2].mean())])
