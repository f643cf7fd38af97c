"""Point-like elements: poles, street lamps, traffic signs and lights, tree trunks.

Each is a cluster of its class's points; its position is the centre of a circle fitted to
the lower part of the cluster (the post or trunk, not a lamp's arm or a crown), its height
the top above the ground around it.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from hdgis.mapbuild.ground import GroundModel
from hdgis.mapbuild.instances import clusters, groups, voxel_thin

__all__ = ["PointElements", "point_elements", "tree_elements", "fit_circle", "groups"]

#: Points of a cluster kept as its "lower part" (fraction of its height above the ground).
_LOWER = 0.4
#: Height band (m above ground) where trunks are looked for: below most crowns, above
#: kerbs and low vegetation.
TRUNK_BAND = (0.3, 1.6)


class PointElements(dict):
    """Column arrays: class_id, x, y, z (ground), height, radius, crown, points."""


def fit_circle(xy: np.ndarray) -> tuple[float, float, float]:
    """Least-squares circle (centre x, y, radius) through ``xy`` (algebraic fit, Kasa).

    >>> t = np.linspace(0, np.pi, 20)
    >>> [round(v, 6) for v in fit_circle(np.column_stack([3 + 0.2 * np.cos(t), 1 + 0.2 * np.sin(t)]))]
    [3.0, 1.0, 0.2]
    """
    a = np.column_stack([2 * xy, np.ones(len(xy))])
    b = (xy ** 2).sum(axis=1)
    (cx, cy, c), *_ = np.linalg.lstsq(a, b, rcond=None)
    return float(cx), float(cy), float(np.sqrt(max(c + cx * cx + cy * cy, 0.0)))


def _spacing(xyz: np.ndarray) -> float:
    """Median distance between a point and its nearest neighbour (the scan's local spacing)."""
    if len(xyz) < 2:
        return 0.1
    d, _ = cKDTree(xyz).query(xyz, k=2)
    return float(np.median(d[:, 1]))


def _centre(xy: np.ndarray) -> tuple[float, float, float]:
    """Circle fit where it is sane (within the points' spread), else the median and spread."""
    med = np.median(xy, axis=0)
    spread = float(np.median(np.linalg.norm(xy - med, axis=1)))
    if len(xy) >= 6:
        cx, cy, r = fit_circle(xy)
        if r <= 2 * spread + 0.05 and np.hypot(cx - med[0], cy - med[1]) <= 2 * spread + 0.05:
            return cx, cy, r
    return float(med[0]), float(med[1]), spread


def _eps(xyz: np.ndarray) -> float:
    """DBSCAN radius from the data: several point spacings, within 0.3..1.0 m."""
    return float(np.clip(4 * _spacing(xyz), 0.3, 1.0))


def point_elements(xyz: np.ndarray, class_id: int, ground: GroundModel, min_points: int = 8,
                   grounded: bool = False) -> PointElements:
    """Instances of a pole-like class (pole, lamp, sign, light) from its points.

    ``grounded``: the class stands on the ground (poles, lamps): a cluster that does not
    reach down to it is the head of a neighbouring one, cut off where its arm is sparse.
    """
    keep = voxel_thin(xyz, 0.03)
    xyz = xyz[keep]
    labels = clusters(xyz[:, :2], _eps(xyz), min_points)
    if grounded:
        labels = _attach_heads(xyz, labels, ground)
    rows = []
    for idx in groups(labels):
        p = xyz[idx]
        g = float(ground.height(np.median(p[:, :2], axis=0)[None])[0])
        g = min(g, float(p[:, 2].min())) if np.isfinite(g) else float(p[:, 2].min())
        height = float(p[:, 2].max() - g)
        low = p[p[:, 2] <= g + max(_LOWER * height, 0.5)]
        cx, cy, r = _centre((low if len(low) >= 3 else p)[:, :2])
        rows.append((class_id, cx, cy, g, height, r, np.nan, len(idx), float(p[:, 2].min() - g)))
    return _columns(rows)


#: A grounded cluster reaches within this height (m) of the ground; a head joins the
#: nearest grounded cluster within HEAD_REACH (m) horizontally.
GROUND_REACH, HEAD_REACH = 1.0, 3.0


def _attach_heads(xyz: np.ndarray, labels: np.ndarray, ground: GroundModel) -> np.ndarray:
    parts = groups(labels)
    if len(parts) < 2:
        return labels
    centres = np.array([np.median(xyz[idx, :2], axis=0) for idx in parts])
    bottom = np.array([xyz[idx, 2].min() for idx in parts]) - ground.height(centres)
    grounded = ~(bottom > GROUND_REACH)
    if grounded.all() or not grounded.any():
        return labels
    base = np.flatnonzero(grounded)
    dist, near = cKDTree(centres[base]).query(centres[~grounded], distance_upper_bound=HEAD_REACH)
    out = labels.copy()
    for head, d, k in zip(np.flatnonzero(~grounded), dist, near):
        out[parts[head]] = labels[parts[base[k]][0]] if np.isfinite(d) else -1
    return out


def tree_elements(xyz: np.ndarray, class_id: int, ground: GroundModel, min_points: int = 8) -> PointElements:
    """Trees from their trunks (points in :data:`TRUNK_BAND`), crowns assigned to the nearest trunk."""
    xyz = xyz[voxel_thin(xyz, 0.03)]
    hag = xyz[:, 2] - ground.height(xyz[:, :2])
    band = (hag >= TRUNK_BAND[0]) & (hag <= TRUNK_BAND[1])
    trunk = xyz[band]
    candidates = groups(clusters(trunk[:, :2], _eps(trunk), min_points))
    parts = _columns_through(candidates, hag[band])
    parts += _lone(candidates, parts, trunk, xyz, hag)
    found = [(*_centre(trunk[idx, :2]), len(idx)) for idx in parts]
    if not found:
        return _columns([])
    centres = np.array([(cx, cy) for cx, cy, _, _ in found])
    dist, owner = cKDTree(centres).query(xyz[:, :2], distance_upper_bound=8.0)
    rows = []
    for k, (cx, cy, r, n) in enumerate(found):
        mine = owner == k
        g = float(ground.height(centres[k:k + 1])[0])
        height = float(np.nanmax(hag[mine])) if mine.any() else TRUNK_BAND[1]
        crown = mine & (hag > TRUNK_BAND[1] + 0.5)
        crown_r = float(np.percentile(dist[crown], 90)) if crown.sum() >= 3 else np.nan
        rows.append((class_id, cx, cy, g, height, r, crown_r, int(mine.sum()), 0.0))
    return _columns(rows)


#: Height slices (m) of the trunk band in which a trunk's occupancy is counted.
_SLICE = 0.1


def _columns_through(parts: list[np.ndarray], hag: np.ndarray) -> list[np.ndarray]:
    """The clusters that stand through the trunk band as trunks do: occupying at least 2/3
    of the 0.1 m height slices that the median cluster of this scan occupies. A low bush or
    a hanging branch fills a few slices; the scan's own trunks say how many a trunk fills
    (fewer in a sparse scan). The rest are not trees: their points go with the crowns.

    >>> hag = np.concatenate([np.linspace(0.3, 1.6, 40), np.linspace(0.3, 1.6, 40), np.linspace(1.2, 1.6, 20)])
    >>> [len(p) for p in _columns_through([np.arange(40), np.arange(40, 80), np.arange(80, 100)], hag)]
    [40, 40]
    """
    if not parts:
        return parts
    n_slices = int(np.ceil((TRUNK_BAND[1] - TRUNK_BAND[0]) / _SLICE))
    filled = np.array([len(np.unique(np.clip(((hag[idx] - TRUNK_BAND[0]) / _SLICE).astype(int), 0, n_slices - 1)))
                       for idx in parts])
    return [idx for idx, f in zip(parts, filled) if f >= 2 / 3 * np.median(filled)]


def _lone(candidates: list[np.ndarray], trunks: list[np.ndarray], trunk: np.ndarray, xyz: np.ndarray,
          hag: np.ndarray) -> list[np.ndarray]:
    """The candidates :func:`_columns_through` left out that are a tree of their own: the
    tree points joined to them in the plane reach up into a crown and down to no kept
    trunk. A bush or branch beside a trunk is under that tree's crown (a lone bush has no
    crown); a trunk far from the scanner, seen by one or two scan lines, fills few slices
    but is its crown's only one."""
    kept = {id(p) for p in trunks}
    rest = [p for p in candidates if id(p) not in kept]
    if not rest:
        return []
    thin = voxel_thin(xyz, 0.2)  # the crowns' connectivity, not their detail
    plan = np.vstack([xyz[thin, :2], trunk[:, :2]])
    tree_of = clusters(plan, _eps(xyz[thin]), 1)
    crowned = set(np.unique(tree_of[:len(thin)][hag[thin] > TRUNK_BAND[1] + 0.5]).tolist())
    tree_of = tree_of[len(thin):]  # each band point's whole tree
    held = {int(t) for p in trunks for t in np.unique(tree_of[p])}
    out = []
    for p in rest:
        mine = set(np.unique(tree_of[p]).tolist())
        if mine & crowned and not mine & held:
            out.append(p)
    return out


_NAMES = ("class_id", "x", "y", "z", "height", "radius", "crown", "points", "bottom")


def _columns(rows: list[tuple]) -> PointElements:
    arr = np.array(rows, dtype=float).reshape(-1, len(_NAMES))
    out = PointElements({name: arr[:, i] for i, name in enumerate(_NAMES)})
    out["class_id"] = out["class_id"].astype(np.int64)
    out["points"] = out["points"].astype(np.int64)
    return out
