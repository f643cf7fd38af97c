"""The vehicle's path: driving-lane centrelines chained into smooth passes.

A lane's centreline is the midpoint between its outer border (LaneBorder with
the lane's id) and its inner border (the LaneBorder one lane nearer the centre,
lane 0 being the reference line with its offset), matched per lane section by
order of appearance. Lanes of negative id are driven along the road, positive
ones against it (right-hand traffic). Pieces whose ends meet (< 1.5 m, heading
change < 35 deg) are chained, going straight where a junction offers a choice;
each chain is one pass of the vehicle (``point_source_id``).
"""

from __future__ import annotations

from dataclasses import dataclass

import geopandas as gpd
import numpy as np
import shapely
from scipy.ndimage import gaussian_filter1d
from scipy.spatial import cKDTree

from hdgis._budget import check_memory
from hdgis.catalog import Catalog
from hdgis.errors import InputError

_JOIN_DISTANCE = 1.5  # m: lane pieces whose ends are this close are consecutive
_JOIN_ANGLE = np.radians(35.0)


@dataclass
class Pass:
    """One drive: poses sampled every ``spacing`` metres of arc length."""

    xyz: np.ndarray  # (n, 3) ground point under the vehicle (z filled in later)
    s: np.ndarray  # (n,) arc length, m

    @property
    def length(self) -> float:
        return float(self.s[-1]) if len(self.s) else 0.0

    def heading(self) -> np.ndarray:
        d = np.gradient(self.xyz[:, :2], self.s, axis=0)
        return np.unwrap(np.arctan2(d[:, 1], d[:, 0]))

    def pitch(self) -> np.ndarray:
        return np.arctan(np.gradient(self.xyz[:, 2], self.s))


def lane_centrelines(layers: dict[str, gpd.GeoDataFrame], catalog: Catalog,
                     lanes: str = "outer") -> list[np.ndarray]:
    """Centrelines (n, 3) of the driving lanes to drive, each in driving direction."""
    if "LaneBorder" not in layers or "Lane" not in layers or not len(layers["Lane"]):
        raise InputError("the map has no Lane/LaneBorder layers: cannot derive a trajectory")
    lane = layers["Lane"]
    border = layers["LaneBorder"]
    driving_id = catalog.by_name["driving"].id if "driving" in catalog.by_name else 11
    cls = catalog.classify("Lane", lane["Type"].fillna("").astype(str).to_numpy())
    lane_road = lane["RoadID"].astype(str).to_numpy()
    lane_id = lane["LaneID"].astype(int).to_numpy()
    lane_k = lane.groupby(["RoadID", "LaneID"]).cumcount().to_numpy()
    b_road = border["RoadID"].astype(str).to_numpy()
    b_id = border["ID"].astype(int).to_numpy()
    b_k = border.groupby(["RoadID", "ID"]).cumcount().to_numpy()
    lookup = {(r, i, k): g for r, i, k, g in zip(b_road, b_id, b_k, border.geometry.values)}

    chosen = np.flatnonzero(cls == driving_id)
    if lanes == "right":
        chosen = chosen[lane_id[chosen] < 0]
    if lanes in ("outer", "right"):
        # The outermost driving lane of each side of each lane section.
        best: dict[tuple, int] = {}
        for i in chosen:
            key = (lane_road[i], lane_k[i], np.sign(lane_id[i]))
            if key not in best or abs(lane_id[i]) > abs(lane_id[best[key]]):
                best[key] = i
        chosen = np.array(sorted(best.values()), dtype=int)
    lines = []
    for i in chosen:
        r, lid, k = lane_road[i], lane_id[i], lane_k[i]
        outer = lookup.get((r, lid, k))
        inner = lookup.get((r, lid - int(np.sign(lid)), k))
        if outer is None or inner is None or outer.is_empty or inner.is_empty:
            continue
        coords = shapely.get_coordinates(outer, include_z=True)
        if len(coords) < 2 or not np.isfinite(coords).all():
            continue
        on_inner = shapely.line_interpolate_point(inner, shapely.line_locate_point(inner, shapely.points(coords)))
        inner_xyz = shapely.get_coordinates(on_inner, include_z=True)
        if inner_xyz.shape != coords.shape:
            inner_xyz = np.column_stack([inner_xyz[:, :2], coords[:, 2]]) if len(inner_xyz) == len(coords) else coords
        centre = (coords + inner_xyz) / 2
        keep = np.r_[True, np.linalg.norm(np.diff(centre[:, :2], axis=0), axis=1) > 1e-6]
        centre = centre[keep]
        if len(centre) < 2:
            continue
        lines.append(centre if lid < 0 else centre[::-1])
    return lines


def _heading_at(line: np.ndarray, end: bool) -> float:
    """Heading over the first/last ~3 m of a polyline."""
    seg = np.linalg.norm(np.diff(line[:, :2], axis=0), axis=1)
    if end:
        cum = np.cumsum(seg[::-1])
        j = len(line) - 2 - min(int(np.searchsorted(cum, 3.0)), len(seg) - 1)
        d = line[-1, :2] - line[j, :2]
    else:
        j = min(int(np.searchsorted(np.cumsum(seg), 3.0)) + 1, len(line) - 1)
        d = line[j, :2] - line[0, :2]
    return float(np.arctan2(d[1], d[0]))


def _angle(a: float, b: float) -> float:
    return abs((a - b + np.pi) % (2 * np.pi) - np.pi)


def _best_link(tree: cKDTree, at: np.ndarray, heading: float, headings: np.ndarray,
               used: np.ndarray) -> int | None:
    """The unused piece within the join distance of ``at`` whose heading (``headings``,
    indexed like the tree) turns least from ``heading``, if under the join angle;
    ties go to the lower index so that the chains are deterministic."""
    options = [j for j in tree.query_ball_point(at, _JOIN_DISTANCE)
               if not used[j] and _angle(headings[j], heading) < _JOIN_ANGLE]
    if not options:
        return None
    return min(options, key=lambda j: (_angle(headings[j], heading), j))


def chain(lines: list[np.ndarray]) -> list[np.ndarray]:
    """Join lane pieces end to start into continuous drives, longest first."""
    if not lines:
        return []
    lengths = np.array([np.linalg.norm(np.diff(l[:, :2], axis=0), axis=1).sum() for l in lines])
    starts = np.array([l[0, :2] for l in lines])
    ends = np.array([l[-1, :2] for l in lines])
    h_start = np.array([_heading_at(l, False) for l in lines])
    h_end = np.array([_heading_at(l, True) for l in lines])
    start_tree, end_tree = cKDTree(starts), cKDTree(ends)
    used = np.zeros(len(lines), bool)
    chains = []
    for seed in np.argsort(-lengths, kind="stable"):
        if used[seed]:
            continue
        used[seed] = True
        order = [seed]
        # forwards: a piece whose start meets the last piece's end ...
        while (nxt := _best_link(start_tree, ends[order[-1]], h_end[order[-1]], h_start, used)) is not None:
            used[nxt] = True
            order.append(nxt)
        # ... then backwards: a piece whose end meets the first piece's start
        while (prv := _best_link(end_tree, starts[order[0]], h_start[order[0]], h_end, used)) is not None:
            used[prv] = True
            order.insert(0, prv)
        pts = np.concatenate([lines[j] for j in order])
        keep = np.r_[True, np.linalg.norm(np.diff(pts[:, :2], axis=0), axis=1) > 1e-3]
        chains.append(pts[keep])
    return chains


def resample(line: np.ndarray, spacing: float, smoothing: float = 3.0) -> Pass:
    """Resample a polyline every ``spacing`` m and smooth it (Gaussian, ``smoothing`` m)."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(line[:, :2], axis=0), axis=1))]
    nodes = np.ceil(s[-1] / spacing)
    # ~8 float64 columns per node (stations, xyz, the smoothed copies, headings)
    check_memory(64.0 * nodes, f"spacing {spacing:g} m over a {s[-1]:.0f} m path ({nodes:.3g} poses)")
    n = max(int(nodes), 1) + 1
    si = np.linspace(0.0, s[-1], n)
    xyz = np.column_stack([np.interp(si, s, line[:, i]) for i in range(3)])
    sigma = smoothing / max(si[1] - si[0], 1e-9) if n > 1 else 0
    if n > 4 and sigma > 0:
        # Point-reflect the ends before smoothing: the path keeps its length and its
        # end points instead of curling up where a plain filter would pad.
        pad = min(int(4 * sigma), n - 1)
        head = 2 * xyz[0] - xyz[pad:0:-1]
        tail = 2 * xyz[-1] - xyz[-2:-pad - 2:-1]
        padded = np.concatenate([head, xyz, tail])
        xyz = gaussian_filter1d(padded, sigma, axis=0, mode="nearest")[pad:pad + n]
    s2 = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(xyz[:, :2], axis=0), axis=1))]
    return Pass(xyz, s2)


def reference_line_paths(layers: dict[str, gpd.GeoDataFrame], lanes: str,
                         offset: float = 1.75) -> list[np.ndarray]:
    """Fallback paths for maps without usable lanes: the reference lines, 1.75 m to the right
    (and, unless ``lanes == "right"``, 1.75 m to the left, driven the other way)."""
    ref = layers.get("ReferenceLine")
    if ref is None or not len(ref):
        return []
    out = []
    for geom in ref.geometry.values:
        for part in shapely.get_parts(geom):
            if part.is_empty or part.length < 1.0:
                continue
            xyz = shapely.get_coordinates(part, include_z=True)
            if not np.isfinite(xyz).all():
                continue
            d = np.gradient(xyz[:, :2], axis=0)
            d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
            right = np.column_stack([d[:, 1], -d[:, 0]])
            out.append(np.column_stack([xyz[:, :2] + offset * right, xyz[:, 2]]))
            if lanes != "right":
                out.append(np.column_stack([xyz[:, :2] - offset * right, xyz[:, 2]])[::-1])
    return out


def build_passes(layers: dict[str, gpd.GeoDataFrame], catalog: Catalog, lanes: str, spacing: float,
                 min_pass_length: float, max_length: float | None) -> list[Pass]:
    """The drives of the survey, longest first, truncated to ``max_length`` metres in all.

    Driving-lane centrelines where the map has Lane and LaneBorder layers; the
    reference lines otherwise.
    """
    try:
        lines = lane_centrelines(layers, catalog, lanes)
    except InputError:
        lines = []
    if not lines:
        lines = reference_line_paths(layers, lanes)
    chains = [resample(c, spacing) for c in chain(lines)]
    chains = [c for c in chains if c.length > 0]
    if not chains:
        raise InputError("the map has no driving lane with usable borders and no reference line: "
                         "cannot derive a trajectory")
    chains.sort(key=lambda c: -c.length)
    long_enough = [c for c in chains if c.length >= min_pass_length]
    chains = long_enough or chains[:1]
    if max_length is not None:
        out, total = [], 0.0
        for c in chains:
            if max_length - total < min(10.0, max_length / 2):
                break  # not worth another pass
            if total + c.length > max_length:
                keep = c.s <= max_length - total
                keep[: 2] = True
                c = Pass(c.xyz[keep], c.s[keep])
            out.append(c)
            total += c.length
        chains = out
    return chains
