"""Write detected elements that a map lacks into a copy of its .xodr, everything else kept.

Each addition becomes an ``<object>`` (pole, streetLamp, tree) or a ``<signal>``
(trafficSign, trafficLight) of the road whose reference line is nearest, in road
coordinates (s, t, zOffset, heading 0, radius / height). The file is edited as text:
new elements are spliced into the road's ``<objects>`` / ``<signals>`` (created where
absent, at the place the schema wants them), so every other byte stays as it was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from hdgis.errors import InputError
from hdgis.xodr.model import OpenDriveMap
from hdgis.xodr.road import RoadGeometry

__all__ = ["Addition", "additions_from", "road_coordinates", "write_xodr"]

_OBJECT_TYPES = {"pole": "pole", "streetLamp": "streetLamp", "tree": "tree"}
_SIGNALS = ("trafficSign", "trafficLight")


@dataclass(frozen=True)
class Addition:
    """One element to add, in the map's coordinates (header ``<offset>`` applied)."""

    cls: str
    x: float
    y: float
    z: float  # ground (objects) or bottom (signals) height
    height: float
    radius: float = math.nan


def additions_from(diff, elements: str | Path, to_map: np.ndarray) -> list[Addition]:
    """The extra point-like elements of a :class:`~hdgis.mapbuild.diff.MapDiff`, with their
    measures from the built GeoPackage, moved into the map's frame by ``to_map``."""
    from hdgis.mapbuild import read_elements

    layers = read_elements(elements)
    rows = {}
    for layer, key in (("RoadObject", "ObjectID"), ("RoadSignal", "SignalID")):
        for rec in layers[layer].itertuples():
            rows[str(getattr(rec, key))] = rec
    out = []
    for c in diff.changes:
        rec = rows.get(c["built_id"])
        if c["kind"] != "extra" or rec is None or c["cls"] not in (*_OBJECT_TYPES, *_SIGNALS):
            continue
        bottom = float(getattr(rec, "ZOffset", 0.0) or 0.0)
        p = to_map[:3, :3] @ [rec.X, rec.Y, rec.Z + bottom] + to_map[:3, 3]
        out.append(Addition(c["cls"], float(p[0]), float(p[1]), float(p[2]), float(rec.Height) - bottom,
                            float(getattr(rec, "Radius", math.nan))))
    return out


def _to_local(odr: OpenDriveMap, xy: np.ndarray) -> np.ndarray:
    """Map coordinates -> planView coordinates (undo the header ``<offset>``)."""
    if not odr.offset or all(v == 0 for v in odr.offset):
        return xy
    ox, oy, _, hdg = odr.offset
    c, s = math.cos(hdg), math.sin(hdg)
    d = xy - [ox, oy]
    return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])


def road_coordinates(odr: OpenDriveMap, xyz: np.ndarray, step: float = 0.5):
    """(road ids, s, t, road surface z at (s, t)) of map points, on the nearest reference line.

    The nearest sample (every ``step`` m) is refined by Newton steps along the tangent,
    exact to well below a millimetre on lines and arcs.
    """
    roads = [r for r in odr.roads if r.geometries and r.length > 0]
    if not roads:
        raise InputError(f"{odr.path}: no road to place elements on")
    geos = [RoadGeometry(r, 0.1, False) for r in roads]
    samples, owner, svals = [], [], []
    for k, (road, geo) in enumerate(zip(roads, geos)):
        s = np.append(np.arange(0.0, road.length, step), road.length)
        samples.append(geo.ref_xy(s))
        owner.append(np.full(len(s), k))
        svals.append(s)
    local = _to_local(odr, np.asarray(xyz, dtype=float)[:, :2])
    _, idx = cKDTree(np.vstack(samples)).query(local)
    which, s_all = np.concatenate(owner)[idx], np.concatenate(svals)[idx]
    ids, s_out, t_out, z_out = [], np.zeros(len(local)), np.zeros(len(local)), np.zeros(len(local))
    for n, (k, s) in enumerate(zip(which, s_all)):
        geo, road = geos[k], roads[k]
        for _ in range(4):
            tan = geo.ref_tangent(np.array([s]))[0]
            tan = tan / np.linalg.norm(tan)
            s = float(np.clip(s + np.dot(local[n] - geo.ref_xy(np.array([s]))[0], tan), 0.0, road.length))
        tan = geo.ref_tangent(np.array([s]))[0]
        tan = tan / np.linalg.norm(tan)
        t = float(np.dot(local[n] - geo.ref_xy(np.array([s]))[0], [-tan[1], tan[0]]))
        ids.append(road.id)
        s_out[n], t_out[n] = s, t
        z_out[n] = geo.xyz(np.array([s]), t, 0.0)[0, 2] + (odr.offset[2] if odr.offset else 0.0)
    return ids, s_out, t_out, z_out


def _fmt(v: float) -> str:
    return f"{v:.4f}".rstrip("0").rstrip(".") if math.isfinite(v) else "0"


def _elements(additions: list[Addition], ids: list[str], s, t, z, taken: set[str]) -> dict[str, tuple[list, list]]:
    """Per road: (object lines, signal lines) of XML text."""
    out: dict[str, tuple[list, list]] = {}
    n = 0
    for a, rid, si, ti, zi in zip(additions, ids, s, t, z):
        while f"hdgis_{n}" in taken:
            n += 1
        eid = f"hdgis_{n}"
        taken.add(eid)
        objects, signals = out.setdefault(rid, ([], []))
        common = f'id="{eid}" s="{_fmt(si)}" t="{_fmt(ti)}" zOffset="{_fmt(a.z - zi)}"'
        if a.cls in _SIGNALS:
            dynamic = "yes" if a.cls == "trafficLight" else "no"
            signals.append(f'<signal {common} name="hdgis mapbuild {a.cls}" dynamic="{dynamic}" orientation="none" '
                           f'type="-1" subtype="-1" height="{_fmt(a.height)}" hOffset="0"/>')
        elif a.cls in _OBJECT_TYPES:
            radius = f' radius="{_fmt(a.radius)}"' if math.isfinite(a.radius) and a.radius > 0 else ""
            objects.append(f'<object {common} type="{_OBJECT_TYPES[a.cls]}" name="hdgis mapbuild {a.cls}" '
                           f'hdg="0" orientation="none" height="{_fmt(a.height)}"{radius}/>')
        else:
            raise InputError(f"cannot write a {a.cls!r} to OpenDRIVE (objects: {', '.join(_OBJECT_TYPES)}; "
                             f"signals: {', '.join(_SIGNALS)})")
    return out


def _indent(raw: bytes, at: int) -> bytes:
    line_start = raw.rfind(b"\n", 0, at) + 1
    head = raw[line_start:at]
    return head if not head.strip() else b""


def _splice(raw: bytes, start: int, end: int, tag: bytes, items: list[str],
            before: tuple[bytes, ...]) -> tuple[int, bytes, int]:
    """(at, text, resume): ``items`` into the road's ``<tag>`` within raw[start:end]; the
    bytes raw[at:resume] are replaced (only an empty ``<tag/>`` is: it becomes a full one)."""
    def block(ind: bytes) -> bytes:
        lines = b"".join(ind + b"    " + i.encode() + b"\n" for i in items)
        return b"<" + tag + b">\n" + lines + ind + b"</" + tag + b">"

    close = raw.rfind(b"</" + tag + b">", start, end)
    if close >= 0:
        ind = _indent(raw, close)
        return close, b"".join(b"    " + i.encode() + b"\n" + ind for i in items), close
    for empty_tag in (b"<" + tag + b"/>", b"<" + tag + b" />"):
        empty = raw.find(empty_tag, start, end)
        if empty >= 0:
            return empty, block(_indent(raw, empty)), empty + len(empty_tag)
    cuts = [p for p in (raw.find(b, start, end) for b in before) if p >= 0]
    at = min(cuts) if cuts else end
    ind = _indent(raw, at)
    return at, block(ind) + b"\n" + ind, at


#: Additions farther (m) from every reference line are not written: no road of the map is theirs.
MAX_T = 50.0


def write_xodr(source: str | Path, output: str | Path, additions: list[Addition], *, overwrite: bool = False):
    """Copy ``source`` to ``output`` with ``additions``; returns the (offset, bytes) spliced in
    and the additions written.

    Additions more than :data:`MAX_T` m from every reference line are left out with a
    warning.
    """
    import warnings

    from hdgis.errors import HdgisWarning

    from hdgis._atomic import atomic_output, check_output
    from hdgis.xodr.model import load_root, parse_xodr

    check_output(output, overwrite, inputs=[source])
    raw = Path(source).read_bytes()
    root = load_root(source)
    odr = parse_xodr(source)
    road_els = {el.get("id") or "": el for el in root.iterfind("road")}
    taken = {o.get("id") or "" for o in root.iter("object", "signal")}
    if additions:
        ids, s, t, z = road_coordinates(odr, np.array([[a.x, a.y, a.z] for a in additions]))
        near = np.abs(t) <= MAX_T
        if not near.all():
            warnings.warn(f"{int((~near).sum())} element(s) more than {MAX_T:g} m from every road of {source} "
                          "not written", HdgisWarning, stacklevel=2)
        additions = [a for a, k in zip(additions, near) if k]
        ids, s, t, z = [i for i, k in zip(ids, near) if k], s[near], t[near], z[near]
    else:
        ids, s, t, z = [], [], [], []
    line_starts = np.concatenate([[0], np.flatnonzero(np.frombuffer(raw, np.uint8) == 10) + 1])
    edits = []
    for rid, (objects, signals) in _elements(additions, ids, s, t, z, taken).items():
        start = int(line_starts[road_els[rid].sourceline - 1])
        end = raw.find(b"</road>", start)
        for tag, items, before in ((b"objects", objects, (b"<signals", b"<surface", b"<railroad")),
                                   (b"signals", signals, (b"<surface", b"<railroad"))):
            if items:
                edits.append(_splice(raw, start, end, tag, items, before))
    out, last = [], 0
    for at, text, resume in sorted(edits):
        out += [raw[last:at], text]
        last = resume
    out.append(raw[last:])
    with atomic_output(output, overwrite, [source]) as tmp:
        tmp.write_bytes(b"".join(out))
    return [(at, text) for at, text, _ in sorted(edits)], additions
