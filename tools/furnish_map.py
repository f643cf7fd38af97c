#!/usr/bin/env python3
"""Add randomised street furniture beside the roads of an OpenDRIVE map (training data).

A map's own objects are few and of few shapes (the shared maps hold 6,641 barrier voxels
in total, nearly all 0.18 m guard rails), so a model trained on scans of them has never
seen a 1.5 m fence or a 3 m noise wall. This tool writes a copy of a map with fences,
walls, guard rails, noise barriers, poles, street lamps, signs on posts, traffic lights,
trees, bushes, obstacles and buildings placed along every road outside its outermost
lanes, each with dimensions drawn from ranges typical of European streets. Everything
else in the file is kept as it was. The same map and seed give the same bytes.

Usage::

    .venv/bin/python tools/furnish_map.py sample_data/town.xodr -o build/town_f1.xodr --seed 1
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from lxml import etree

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hdgis.xodr.model import Road, parse_xodr  # noqa: E402

#: kind -> (relative frequency, gap beyond the outermost lane border in m (low, high)).
KINDS: dict[str, tuple[float, tuple[float, float]]] = {
    "fence": (3, (0.5, 3.0)), "wall": (1.5, (0.5, 3.0)), "guardRail": (2, (0.3, 1.5)),
    "soundBarrier": (1, (1.0, 4.0)), "pole": (2, (0.5, 2.5)), "streetLamp": (2, (0.5, 2.0)),
    "sign": (2, (0.5, 2.5)), "trafficLight": (1, (0.4, 1.5)), "tree": (3, (1.5, 6.0)),
    "bush": (1.5, (1.0, 4.0)), "obstacle": (1, (0.5, 3.0)), "building": (1.5, (4.0, 10.0)),
}
#: ``--variety extended`` adds these kinds (the basic set's draws, and so its maps, stay as
#: they were): roadside delineator posts (about 1 m), large direction boards on two posts
#: and small buildings (kiosks, sheds, booths), shapes a basic map never shows.
EXTENDED: dict[str, tuple[float, tuple[float, float]]] = {
    "delineator": (2, (0.3, 1.5)), "board": (1, (1.0, 3.0)), "smallBuilding": (1, (1.0, 5.0)),
}
#: continuous barriers: (name, width range, height range, length range) in m.
BARRIERS = {"fence": ((0.04, 0.15), (0.8, 2.2), (8, 40)), "wall": ((0.15, 0.45), (0.8, 3.0), (5, 30)),
            "guardRail": ((0.08, 0.35), (0.3, 0.9), (10, 50)),
            "soundBarrier": ((0.15, 0.4), (2.5, 4.5), (15, 60))}


def _fmt(value: float) -> str:
    return format(float(value), ".6g")


def _border(road: Road, s: float, side: int) -> float | None:
    """t of the outermost lane border on ``side`` (+1 left, -1 right) at ``s``; None: no lane."""
    sections = [sec for sec in road.sections if sec.s0 <= s + 1e-9] or road.sections[:1]
    if not sections:
        return None
    lanes = [i for i in sections[-1].lanes if i * side > 0]
    if not lanes:
        return None
    outer = max(lanes, key=abs)
    return float(sections[-1].lanes[outer].outer_border(np.array([s]))[0])


def _child(road_el, tag: str, after: Sequence[str]):
    """``road_el``'s <tag>, created in schema order (after the last of ``after`` present)."""
    found = road_el.find(tag)
    if found is not None:
        return found
    element = etree.Element(tag)
    anchor = None
    for name in after:
        hits = road_el.findall(name)
        if hits:
            anchor = hits[-1]
    if anchor is None:
        road_el.insert(0, element)
    else:
        anchor.addnext(element)
    return element


def furnish(root, opendrive, rng: np.random.Generator, spacing: tuple[float, float] = (5.0, 18.0),
            variety: str = "basic") -> int:
    """Add furniture to every non-junction road of ``root``; returns how many elements."""
    by_id = {r.get("id"): r for r in root.iter("road")}
    kinds = {**KINDS, **(EXTENDED if variety == "extended" else {})}
    names = list(kinds)
    weights = np.array([kinds[k][0] for k in names], float)
    weights /= weights.sum()
    added = 0
    for road in opendrive.roads:
        if road.junction not in ("", "-1") or road.length < 8.0 or road.id not in by_id:
            continue
        road_el = by_id[road.id]
        objects = _child(road_el, "objects", ["link", "type", "planView", "elevationProfile",
                                               "lateralProfile", "lanes"])
        signals = _child(road_el, "signals", ["link", "type", "planView", "elevationProfile",
                                               "lateralProfile", "lanes", "objects"])
        for side in (-1, 1):
            s = float(rng.uniform(1.0, spacing[1]))
            while s < road.length - 1.0:
                kind = names[int(rng.choice(len(names), p=weights))]
                border = _border(road, s, side)
                if border is None:
                    break
                gap = float(rng.uniform(*kinds[kind][1]))
                t = border + side * gap
                length = _place(objects, signals, kind, road, s, t, side, rng, f"furn{added}")
                added += 1
                s += length + float(rng.uniform(*spacing))
    return added


def _place(objects, signals, kind: str, road: Road, s: float, t: float, side: int,
           rng: np.random.Generator, ident: str) -> float:
    """Write one element at (s, t); returns the length of road it takes."""
    u = rng.uniform
    common = {"zOffset": "0", "orientation": "none", "hdg": "0", "pitch": "0", "roll": "0", "dynamic": "no"}
    if kind in BARRIERS:
        (w0, w1), (h0, h1), (l0, l1) = BARRIERS[kind]
        length = min(float(u(l0, l1)), road.length - s - 0.5)
        width, height = u(w0, w1), u(h0, h1)
        obj = etree.SubElement(objects, "object", {
            "id": ident, "name": kind, "type": "barrier", "s": _fmt(s), "t": _fmt(t),
            "validLength": _fmt(length), "width": _fmt(width), "height": _fmt(height), **common})
        end = min(s + length, road.length)
        t_end = (_border(road, end, side) or t) + (t - (_border(road, s, side) or t))
        etree.SubElement(obj, "repeat", {
            "s": _fmt(s), "length": _fmt(end - s), "distance": "0", "tStart": _fmt(t), "tEnd": _fmt(t_end),
            "widthStart": _fmt(width), "widthEnd": _fmt(width), "heightStart": _fmt(height),
            "heightEnd": _fmt(height), "zOffsetStart": "0", "zOffsetEnd": "0"})
        return length
    if kind in ("pole", "streetLamp"):
        radius = u(0.04, 0.12) if kind == "pole" else u(0.07, 0.16)
        height = u(2.0, 6.0) if kind == "pole" else u(4.5, 10.0)
        etree.SubElement(objects, "object", {"id": ident, "name": kind, "type": kind, "s": _fmt(s),
                                             "t": _fmt(t), "radius": _fmt(radius), "height": _fmt(height), **common})
        return 1.0
    if kind == "delineator":
        etree.SubElement(objects, "object", {"id": ident, "name": "permanentDelineator", "type": "pole",
                                             "s": _fmt(s), "t": _fmt(t), "radius": _fmt(u(0.04, 0.08)),
                                             "height": _fmt(u(0.8, 1.2)), **common})
        return 1.0
    if kind == "board":
        width, height, clear = u(1.5, 4.0), u(1.0, 3.0), u(0.5, 2.2)
        for k, offset in enumerate((-0.4, 0.4)):  # two posts under the board's ends
            etree.SubElement(objects, "object", {
                "id": f"{ident}p{k}", "name": "signPost", "type": "pole", "s": _fmt(s + offset * width),
                "t": _fmt(t), "radius": _fmt(u(0.04, 0.08)), "height": _fmt(clear + height), **common})
        etree.SubElement(signals, "signal", {
            "id": ident, "name": "directionBoard", "s": _fmt(s), "t": _fmt(t), "zOffset": _fmt(clear),
            "hOffset": "0", "pitch": "0", "roll": "0", "orientation": "+" if side < 0 else "-",
            "dynamic": "no", "country": "DE", "type": "-1", "subtype": "-1",
            "height": _fmt(height), "width": _fmt(width)})
        return width
    if kind == "smallBuilding":
        length, width, height = u(2.0, 8.0), u(2.0, 5.0), u(1.2, 4.0)
        length = min(length, road.length - s - 0.5)
        etree.SubElement(objects, "object", {"id": ident, "name": "booth", "type": "building",
                                             "s": _fmt(s + length / 2), "t": _fmt(t + side * width / 2),
                                             "length": _fmt(length), "width": _fmt(width),
                                             "height": _fmt(height), **common})
        return length
    if kind in ("sign", "trafficLight"):
        post = u(2.0, 3.2) if kind == "sign" else u(2.8, 4.0)
        etree.SubElement(objects, "object", {"id": ident + "p", "name": "signPost", "type": "pole", "s": _fmt(s),
                                             "t": _fmt(t), "radius": _fmt(u(0.03, 0.07)), "height": _fmt(post), **common})
        light = kind == "trafficLight"
        width = u(0.25, 0.4) if light else u(0.4, 1.2)
        height = u(0.7, 1.1) if light else u(0.4, 1.2)
        etree.SubElement(signals, "signal", {
            "id": ident, "name": kind, "s": _fmt(s), "t": _fmt(t), "zOffset": _fmt(post - 0.6 * height),
            "hOffset": "0", "pitch": "0", "roll": "0", "orientation": "+" if side < 0 else "-",
            "dynamic": "yes" if light else "no", "country": "DE", "type": "1000001" if light else
            str(rng.choice(["206", "274", "306", "350", "101", "205"])), "subtype": "-1",
            "height": _fmt(height), "width": _fmt(width)})
        return 1.0
    if kind == "tree":
        etree.SubElement(objects, "object", {"id": ident, "name": "tree", "type": "tree", "s": _fmt(s),
                                             "t": _fmt(t), "radius": _fmt(u(0.8, 3.5)), "height": _fmt(u(3.5, 16.0)),
                                             **common})
        return 2.0
    if kind in ("bush", "obstacle"):
        length, width = u(0.6, 4.0), u(0.4, 2.0)
        height = u(0.4, 2.0) if kind == "bush" else u(0.3, 1.5)
        etree.SubElement(objects, "object", {"id": ident, "name": kind, "type": "vegetation" if kind == "bush"
                                             else "obstacle", "s": _fmt(s), "t": _fmt(t), "length": _fmt(length),
                                             "width": _fmt(width), "height": _fmt(height), **common})
        return length
    # building: a box whose near face stands ``gap`` beyond the border
    length, width, height = u(8.0, 25.0), u(6.0, 14.0), u(5.0, 20.0)
    length = min(length, road.length - s - 0.5)
    etree.SubElement(objects, "object", {"id": ident, "name": "building", "type": "building",
                                         "s": _fmt(s + length / 2), "t": _fmt(t + side * width / 2),
                                         "length": _fmt(length), "width": _fmt(width), "height": _fmt(height),
                                         **common})
    return length


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("map", type=Path)
    parser.add_argument("-o", "--output", type=Path, required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--spacing", type=float, nargs=2, default=(5.0, 18.0), metavar=("MIN", "MAX"),
                        help="Gap between elements along a road side, m.")
    parser.add_argument("--variety", choices=("basic", "extended"), default="basic",
                        help="extended: also delineators, direction boards on two posts, small buildings.")
    args = parser.parse_args(argv)
    tree = etree.parse(str(args.map), etree.XMLParser(remove_blank_text=False, huge_tree=False))
    count = furnish(tree.getroot(), parse_xodr(args.map), np.random.default_rng(args.seed),
                    tuple(args.spacing), args.variety)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.output.with_name(args.output.name + ".tmp")
    tree.write(str(tmp), xml_declaration=True, encoding="UTF-8")
    tmp.replace(args.output)
    print(f"{args.output}: {count} elements added", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
