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
    flat = _plan_unions(polys, tris, owner, normal[plan, 2] > 0, n)
    bounds = np.searchsorted(owner, np.arange(n + 1))  # owner is non-decreasing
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


def _plan_unions(polys: np.ndarray, tris: np.ndarray, owner: np.ndarray, up: np.ndarray, n: int) -> np.ndarray:
    """Per feature, the plan union of its triangles (None where it has none).

    A closed solid's upward faces cover its plan once, and so do its downward ones, but the
    two sets overlap each other; an open surface (a lane) is one set. So each orientation is
    unioned on its own as a coverage (edge matching, 5-10x faster than an overlay, all
    features in one call), and where that fails (repeated segments overlapping, faces
    folding over) each connected piece of it; only the pieces that still overlap themselves,
    and then the two orientations' results, go through the overlay. The union is the same
    as that of all of a feature's triangles at once.
    """
    import shapely

    group = 2 * owner + ~up  # a feature's upward faces, then its downward ones
    members, starts = _groups(group)
    merged = _coverages(polys[members], starts)
    for k in np.flatnonzero(merged == None).tolist():  # noqa: E711 (elementwise)
        merged[k] = _overlaid(polys[members[starts[k]:starts[k + 1]]], tris[members[starts[k]:starts[k + 1]]])
    which = group[members[starts[:-1]]]
    side = [np.full(n, None, dtype=object) for _ in range(2)]
    for s in (0, 1):
        side[s][which[which % 2 == s] // 2] = merged[which % 2 == s]
    flat = np.where(side[0] != None, side[0], side[1])  # noqa: E711
    both = np.flatnonzero((side[0] != None) & (side[1] != None))  # noqa: E711
    # a prism's top and bottom give the same outline: no overlay needed for it
    same = shapely.equals_exact(shapely.normalize(side[0][both]), shapely.normalize(side[1][both]), 0)
    both = both[~same]
    flat[both] = shapely.union(side[0][both], side[1][both])
    return flat


def _groups(label: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices sorted by ``label`` (stable) and the start of each label's run (plus the end)."""
    members = np.argsort(label, kind="stable")
    sorted_label = label[members]
    if not len(label):
        return members, np.zeros(1, dtype=np.intp)
    return members, np.flatnonzero(np.r_[True, sorted_label[1:] != sorted_label[:-1], True])


def _coverages(polys: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Coverage union of each run ``polys[starts[k]:starts[k + 1]]``; None where the run
    overlaps itself (not a coverage)."""
    import shapely

    index = np.repeat(np.arange(len(starts) - 1), np.diff(starts))
    return _cover_runs(shapely.multipolygons(polys, indices=index))


def _cover_runs(runs: np.ndarray) -> np.ndarray:
    """:func:`_coverages` of MultiPolygons: all in one call; where GEOS stops at an
    overlapping run, the halves again (a few calls find the few such runs, where one call
    per run would cost more in call overhead than the unions themselves)."""
    import shapely
    from shapely.errors import GEOSException

    try:
        merged = shapely.coverage_union_all(runs[:, None], axis=1)
    except GEOSException:  # some run overlaps itself
        if len(runs) == 1:
            return np.array([None], dtype=object)
        half = len(runs) // 2
        return np.concatenate([_cover_runs(runs[:half]), _cover_runs(runs[half:])])
    merged[~shapely.is_valid(merged)] = None
    return merged


def _overlaid(polys: np.ndarray, tris: np.ndarray):
    """The union of overlapping triangles: coverage unions of their connected pieces where
    those tile, the overlay for the rest."""
    import shapely

    members, starts = _groups(_pieces(tris))
    merged = _coverages(polys[members], starts)
    for k in np.flatnonzero(merged == None).tolist():  # noqa: E711
        merged[k] = shapely.union_all(polys[members[starts[k]:starts[k + 1]]])
    return shapely.union_all(merged)


def _pieces(tris: np.ndarray) -> np.ndarray:
    """Connected-piece label per triangle (K, 3, 3): triangles sharing a vertex are one piece.

    Label propagation with pointer jumping (a few passes; no scipy import for it).

    >>> t = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[5, 5, 0], [6, 5, 0], [5, 6, 0]],
    ...               [[1, 0, 0], [1, 1, 0], [0, 1, 0]]], float)
    >>> _pieces(t).tolist()
    [0, 1, 0]
    """
    flat = np.ascontiguousarray(tris.reshape(-1, 3))
    _, vertex = np.unique(flat.view(np.dtype((np.void, flat.dtype.itemsize * 3))), return_inverse=True)
    vertex = vertex.reshape(-1, 3)
    label = np.arange(int(vertex.max()) + 1)
    while True:
        lowest = label[vertex].min(axis=1)  # per triangle, the lowest label of its vertices
        new = label.copy()
        np.minimum.at(new, vertex, lowest[:, None])
        new = new[new]  # jump: a label's own label is in the same piece and no larger
        if np.array_equal(new, label):
            break
        label = new
    return np.unique(label[vertex[:, 0]], return_inverse=True)[1].reshape(-1)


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
    # candidates by envelope (grown by the tolerance), then the exact plan distance in numpy:
    # 3x faster than GEOS' per-pair dwithin, the same pairs
    lo, hi = tris[:, :, :2].min(axis=1) - _ON_TRIANGLE, tris[:, :, :2].max(axis=1) + _ON_TRIANGLE
    tree = shapely.STRtree(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
    point_i, tri_i = tree.query(shapely.points(xy))
    same = owner[tri_i] == feature[point_i]
    point_i, tri_i = point_i[same], tri_i[same]
    near = _plan_distance2(xy[point_i], tris[tri_i, :, :2]) <= _ON_TRIANGLE ** 2
    point_i, tri_i = point_i[near], tri_i[near]
    z = _barycentric_z(xy[point_i], tris[tri_i])
    lowest = np.full(len(xy), np.inf)
    np.minimum.at(lowest, point_i, z)
    missing = ~np.isfinite(lowest)
    if missing.any():  # not expected (vertices come from the triangles' edges): nearest vertex
        lowest[missing] = _nearest_vertex_z(xy[missing], feature[missing], tris, owner)
    return shapely.set_coordinates(shapely.force_3d(multi), np.column_stack([xy, lowest]))


def _plan_distance2(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Squared plan distance of points ``p`` (K, 2) to triangles ``t`` (K, 3, 2); 0 inside."""
    edges = [(t[:, i], t[:, (i + 1) % 3]) for i in range(3)]
    side = np.stack([(b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[:, 0] - a[:, 0])
                     for a, b in edges])
    inside = (side >= 0).all(axis=0) | (side <= 0).all(axis=0)
    d2 = np.full(len(p), np.inf)
    for a, b in edges:
        w = b - a
        s = np.clip(((p - a) * w).sum(axis=1) / np.maximum((w * w).sum(axis=1), 1e-300), 0, 1)
        d2 = np.minimum(d2, ((a + s[:, None] * w - p) ** 2).sum(axis=1))
    return np.where(inside, 0.0, d2)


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
