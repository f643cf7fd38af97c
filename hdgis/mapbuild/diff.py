"""Compare built elements with a map's: matches, misses, extras, moves; errors and scores.

Point-like elements are matched one-to-one within a class (Hungarian assignment on the
horizontal distance): within ``radius`` (1 m) they are the detections scored by F1;
within ``move_radius`` an unmatched pair is a moved element, as is a match farther apart
than ``moved`` (estimated from the matches themselves unless given). Buildings are matched
by footprint IoU. Linear elements are scored as the online-mapping literature does:
precision and recall of their samples within 0.5 / 1.0 / 1.5 m, and the Chamfer distance;
recall over the samples the scan saw the ground at where that is known (``Elements.seen``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

from hdgis.mapbuild.reference import Elements

__all__ = ["MapDiff", "compare", "THRESHOLDS"]

#: Distances (m) at which linear elements are scored.
THRESHOLDS = (0.5, 1.0, 1.5)
#: Matches a class needs for its own "moved" threshold.
MIN_MATCHES = 10
#: Groups reported besides the classes: the issue's "pole-like" elements.
GROUPS = {"pole-like": ("pole", "streetLamp", "trafficSign", "trafficLight")}


@dataclass
class MapDiff:
    """The comparison: per-class scores and the list of differences."""

    classes: dict[str, dict] = field(default_factory=dict)  # name -> tp, fp, fn, f1, errors
    areas: dict[str, dict] = field(default_factory=dict)
    lines: dict[str, dict] = field(default_factory=dict)
    changes: list[dict] = field(default_factory=list)  # kind, class, map_id, built_id, x, y, distance
    line_changes: list[dict] = field(default_factory=list)
    moved_threshold: dict[str, float] = field(default_factory=dict)

    def summary(self) -> str:
        out = ["class            map  built   TP   FP   FN     F1  pos.err(m) h.err(m)"]
        for name, c in self.classes.items():
            out.append(f"{name:<14} {c['map']:>5} {c['built']:>6} {c['tp']:>4} {c['fp']:>4} {c['fn']:>4} "
                       f"{c['f1']:>6.3f}  {c['position_error']:>9.3f} {c['height_error']:>8.3f}")
        for name, a in self.areas.items():
            out.append(f"{name}: map {a['map']} built {a['built']} matched {a['matched']}  mean IoU "
                       f"{a['mean_iou']:.3f}  area IoU {a['area_iou']:.3f}")
        for name, l in self.lines.items():
            pr = "  ".join(f"P/R@{t:g} {l[f'precision@{t:g}']:.3f}/{l[f'recall@{t:g}']:.3f}" for t in THRESHOLDS)
            out.append(f"{name}: {pr}  chamfer {l['chamfer']:.3f} m  (recall on the {100 * l['seen']:.0f} % of "
                       f"samples the scan saw; on all R@0.5 {l['recall_all@0.5']:.3f})")
        kinds = {k: sum(c["kind"] == k for c in self.changes) for k in ("missing", "extra", "moved")}
        out.append("changes: " + ", ".join(f"{k} {v}" for k, v in kinds.items()) + " (moved: farther than "
                   + ", ".join(f"{k} {v:.2f} m" for k, v in self.moved_threshold.items()) + ")")
        return "\n".join(out)


def _assign(a: np.ndarray, b: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One-to-one pairs (i, j, distance) of points closer than ``radius``, total distance minimal."""
    if not len(a) or not len(b):
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0)
    d = np.hypot(a[:, None, 0] - b[None, :, 0], a[:, None, 1] - b[None, :, 1])
    cost = np.where(d <= radius, d, 1e6)
    i, j = linear_sum_assignment(cost)
    ok = d[i, j] <= radius
    return i[ok], j[ok], d[i, j][ok]


def compare(built: Elements, ref: Elements, catalog, *, radius: float = 1.0, move_radius: float = 3.5,
            moved: float | None = None) -> MapDiff:
    names = {c.id: c.name for c in catalog.classes}
    out = MapDiff()
    pairs = {}
    for cid in sorted(set(ref.points["class_id"]) | set(built.points["class_id"])):
        rm, bm = ref.points["class_id"] == cid, built.points["class_id"] == cid
        rxy = np.column_stack([ref.points["x"][rm], ref.points["y"][rm]])
        bxy = np.column_stack([built.points["x"][bm], built.points["y"][bm]])
        i, j, d = _assign(rxy, bxy, radius)
        # heights compared at the top (ground + height): a map's signal has no ground of its own
        top_r = ref.points["z"][rm] + ref.points["height"][rm]
        top_b = built.points["z"][bm] + built.points["height"][bm]
        dh = np.abs(top_r[i] - top_b[j])
        out.classes[names.get(int(cid), str(cid))] = _score(int(rm.sum()), int(bm.sum()), d, dh)
        pairs[int(cid)] = (np.flatnonzero(rm), np.flatnonzero(bm), rxy, bxy, i, j, d)
    for group, members in GROUPS.items():
        parts = [out.classes[m] for m in members if m in out.classes]
        if parts:
            out.classes[group] = _pooled(parts)
    pooled = np.concatenate([p[6] for p in pairs.values()]) if pairs else np.zeros(0)
    for cid, (ridx, bidx, rxy, bxy, i, j, d) in pairs.items():
        # a move is a displacement beyond what matching the same element costs: 3x the median
        # matched distance (of the class where it has MIN_MATCHES matches, else of all
        # classes: a few moves must not set their own threshold), at least 0.25 m
        base = d if len(d) >= MIN_MATCHES else pooled
        limit = moved if moved is not None else max(0.25, 3 * float(np.median(base)) if len(base) else 0.25)
        out.moved_threshold[names.get(cid, str(cid))] = limit
        out.changes += _changes(names.get(cid, str(cid)), ref, built, ridx, bidx, rxy, bxy, move_radius, limit)
    out.areas = _areas(built, ref, names, out.changes)
    for kind in sorted(set(ref.lines) & set(built.lines)):
        out.lines[kind], changes = _lines(built.lines[kind], ref.lines[kind], kind, ref.seen.get(kind))
        out.line_changes += changes
    return out


def _score(n_map: int, n_built: int, d: np.ndarray, dh: np.ndarray) -> dict:
    tp = len(d)
    fp, fn = n_built - tp, n_map - tp
    f1 = 2 * tp / (2 * tp + fp + fn) if (2 * tp + fp + fn) else float("nan")
    return {"map": n_map, "built": n_built, "tp": tp, "fp": fp, "fn": fn, "f1": f1,
            "position_error": float(np.mean(d)) if tp else float("nan"),
            "height_error": float(np.mean(dh)) if tp else float("nan"), "_d": d, "_dh": dh}


def _pooled(parts: list[dict]) -> dict:
    d = np.concatenate([p["_d"] for p in parts])
    dh = np.concatenate([p["_dh"] for p in parts])
    return _score(sum(p["map"] for p in parts), sum(p["built"] for p in parts), d, dh)


def _changes(name, ref, built, ridx, bidx, rxy, bxy, move_radius, moved) -> list[dict]:
    i, j, d = _assign(rxy, bxy, move_radius)
    out = []
    for a, b, dist in zip(i, j, d):
        if dist > moved:
            out.append(dict(kind="moved", cls=name, map_id=str(ref.points["id"][ridx[a]]),
                            built_id=str(built.points["id"][bidx[b]]), x=bxy[b, 0], y=bxy[b, 1], distance=dist,
                            from_x=rxy[a, 0], from_y=rxy[a, 1]))
    for a in np.setdiff1d(np.arange(len(rxy)), i):
        out.append(dict(kind="missing", cls=name, map_id=str(ref.points["id"][ridx[a]]), built_id="",
                        x=rxy[a, 0], y=rxy[a, 1], distance=np.nan, from_x=rxy[a, 0], from_y=rxy[a, 1]))
    for b in np.setdiff1d(np.arange(len(bxy)), j):
        out.append(dict(kind="extra", cls=name, map_id="", built_id=str(built.points["id"][bidx[b]]),
                        x=bxy[b, 0], y=bxy[b, 1], distance=np.nan, from_x=np.nan, from_y=np.nan))
    return out


def _areas(built: Elements, ref: Elements, names: dict, changes: list) -> dict:
    import shapely

    out = {}
    for cid in sorted({a[1] for a in ref.areas} | {a[1] for a in built.areas}):
        rp = np.array([a[2] for a in ref.areas if a[1] == cid], dtype=object)
        bp = np.array([a[2] for a in built.areas if a[1] == cid], dtype=object)
        if len(rp) and len(bp):
            inter = shapely.area(shapely.intersection(rp[:, None], bp[None, :]))
            union = shapely.area(shapely.union(rp[:, None], bp[None, :]))
            iou = np.where(union > 0, inter / np.maximum(union, 1e-12), 0.0)
            i, j = linear_sum_assignment(-iou)
            ok = iou[i, j] > 0.1
            i, j = i[ok], j[ok]
            mean_iou = float(iou[i, j].mean()) if len(i) else 0.0
        else:
            i = j = np.zeros(0, int)
            mean_iou = float("nan")
        ru = shapely.union_all(rp) if len(rp) else shapely.Polygon()
        bu = shapely.union_all(bp) if len(bp) else shapely.Polygon()
        total = ru.union(bu).area
        name = names.get(int(cid), str(cid))
        out[name] = {"map": len(rp), "built": len(bp), "matched": len(i), "mean_iou": mean_iou,
                     "area_iou": ru.intersection(bu).area / total if total else float("nan")}
        for a in np.setdiff1d(np.arange(len(rp)), i):
            c = rp[a].centroid
            changes.append(dict(kind="missing", cls=name, map_id=[x[0] for x in ref.areas if x[1] == cid][a],
                                built_id="", x=c.x, y=c.y, distance=np.nan, from_x=c.x, from_y=c.y))
        for b in np.setdiff1d(np.arange(len(bp)), j):
            c = bp[b].centroid
            changes.append(dict(kind="extra", cls=name, map_id="", built_id=[x[0] for x in built.areas if x[1] == cid][b],
                                x=c.x, y=c.y, distance=np.nan, from_x=np.nan, from_y=np.nan))
    return out


def _lines(built: tuple, ref: tuple, kind: str, seen: np.ndarray | None = None) -> tuple[dict, list]:
    bxy, bown, bids = built
    rxy, rown, rids = ref
    bxy, rxy = bxy[:, :2], rxy[:, :2]  # scored in the plane
    out: dict = {"map": len(rids), "built": len(bids)}
    if not len(bxy) or not len(rxy):
        for t in THRESHOLDS:
            out[f"precision@{t:g}"] = out[f"recall@{t:g}"] = out[f"recall_all@{t:g}"] = float("nan")
        out["chamfer"] = out["seen"] = float("nan")
        return out, []
    d_br, _ = cKDTree(rxy).query(bxy)
    d_rb, _ = cKDTree(bxy).query(rxy)
    # recall over the samples the scan saw the ground at (``seen``): a mapped line beyond
    # the scanner's reach or under a parked car is not one the scan can show (as points the
    # scan never came near are left out); ``recall_all`` counts every sample
    seen = np.ones(len(rxy), bool) if seen is None else np.asarray(seen, bool)
    out["seen"] = float(seen.mean())
    for t in THRESHOLDS:
        out[f"precision@{t:g}"] = float(np.mean(d_br <= t))
        out[f"recall@{t:g}"] = float(np.mean(d_rb[seen] <= t)) if seen.any() else float("nan")
        out[f"recall_all@{t:g}"] = float(np.mean(d_rb <= t))
    out["chamfer"] = float((d_br.mean() + d_rb.mean()) / 2)
    changes = []
    # a map line whose samples are mostly not found (repainted, worn off) and a built line
    # that the map lacks (new paint): at the first threshold. A map line is judged on the
    # samples the scan saw (``seen``, :func:`~hdgis.mapbuild.reference.seen_lines`) and only
    # if it saw most of it: where the scan shows no ground, a line is neither found nor gone
    t = THRESHOLDS[0]
    for own, d, ids, xy, label, use in ((rown, d_rb, rids, rxy, "missing", seen),
                                        (bown, d_br, bids, bxy, "extra", np.ones(len(bxy), bool))):
        found = np.bincount(own[use], weights=(d[use] <= t).astype(float), minlength=len(ids))
        total = np.bincount(own[use], minlength=len(ids))
        judged = (total > 0) & (total >= 0.5 * np.bincount(own, minlength=len(ids)))
        for k in np.flatnonzero(judged & (found < 0.5 * np.maximum(total, 1))):
            c = xy[own == k].mean(axis=0)
            changes.append(dict(kind=label, cls=kind, map_id=ids[k] if label == "missing" else "",
                                built_id=ids[k] if label == "extra" else "", x=c[0], y=c[1],
                                distance=float(np.median(d[own == k])), from_x=np.nan, from_y=np.nan))
    return out, changes
