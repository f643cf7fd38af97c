#!/usr/bin/env python3
"""Generate hdgis' sample scene ``sample_data/town.xodr`` (ASAM OpenDRIVE 1.6).

The scene is invented (so it can be redistributed under the project's MIT
licence): a few hundred metres of urban streets around one signalised 4-way
junction, placed in ETRS89 / UTM zone 32N near Braunschweig. Every number that
must agree with another one -- where a road ends and the next begins, the
heading there, lateral positions of lanes that objects stand beside -- is
computed here, never typed in, and the script refuses to write a scene whose
reference lines are discontinuous or whose objects stand on a driving lane.

The output is deterministic: the same script writes the same bytes.

The scene's parts live in the package ``tools/towngen/`` beside this script:
``dimensions`` (where and how big), ``geometry`` (reference-line primitives and
cubic profiles), ``road`` (lanes, sections, roads, object and signal helpers),
``scene`` (the town itself), ``check`` (the refusals above) and ``opendrive``
(the XML writer). This script draws, counts and writes.

Usage::

    .venv/bin/python tools/make_town.py                       # -> sample_data/town.xodr
    .venv/bin/python tools/make_town.py -o /tmp/t.xodr --plot build/town.png
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from lxml import etree

sys.path.insert(0, str(Path(__file__).resolve().parent))  # towngen/, when loaded from a file path too

from towngen.check import check_scene, lane_polygons, object_footprint  # noqa: E402
from towngen.dimensions import ORIGIN_E, ORIGIN_N  # noqa: E402
from towngen.opendrive import to_xml  # noqa: E402
from towngen.road import Road, cylinder  # noqa: E402,F401  (cylinder: for tests that break a scene)
from towngen.scene import build_scene  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
DEFAULT_OUTPUT = REPO / "sample_data" / "town.xodr"


# ---- Plan-view plot (for looking at the scene; not part of the output) -----------

LANE_COLOURS = {"driving": "#505050", "parking": "#7b68ee", "sidewalk": "#c8b496", "curb": "#dcdcdc",
                "border": "#aaaaaa", "biking": "#b45050"}
OBJECT_COLOURS = {"building": "#d62728", "tree": "#1b7a2e", "vegetation": "#8bc34a", "pole": "#e377c2",
                  "streetLamp": "#ffd700", "barrier": "#a0522d", "parkingSpace": "#9370db",
                  "crosswalk": "#f0f0b4", "roadMark": "#ffffff", "obstacle": "#ff7f0e"}


def plot(roads: Sequence[Road], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(14, 14))
    ax.set_facecolor("#e8f0e0")
    for road in roads:
        for _, typ, poly in lane_polygons(road, 0.5):
            for p in getattr(poly, "geoms", [poly]):
                ax.fill(*p.exterior.xy, color=LANE_COLOURS.get(typ, "#888888"), lw=0.2, ec="k")
        pts = road.point(np.linspace(0, road.length, 200), 0.0)
        ax.plot(pts[:, 0], pts[:, 1], "-", color="yellow" if road.junction == "-1" else "orange", lw=0.6)
        if road.junction == "-1":
            mid = road.point(road.length / 2, 0.0)[0]
            ax.annotate(f"road {road.id}", mid, color="blue", fontsize=9)
        for obj in road.objects:
            typ = obj["attrs"]["type"]
            if obj["attrs"].get("name") == "streetLamp":
                typ = "streetLamp"
            foot = object_footprint(road, obj)
            for p in getattr(foot, "geoms", [foot]):
                ax.fill(*p.exterior.xy, color=OBJECT_COLOURS.get(typ, "#000000"), alpha=0.85, lw=0.3, ec="k")
        for sig in road.signals:
            a = sig["attrs"]
            p = road.point(a["s"], a["t"])[0]
            ax.plot(*p, "^" if a["dynamic"] == "yes" else "s", color="#00ced1" if a["dynamic"] == "yes"
                    else "#1e90ff", ms=7, mec="k")
    ax.set_aspect("equal")
    ax.set_title(f"hdgis sample town (local metres around E {ORIGIN_E:.0f}, N {ORIGIN_N:.0f})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def inventory(xml: bytes) -> dict[str, int]:
    """Counts of the scene's elements, read back from the written XML."""
    root = etree.fromstring(xml)
    roads = root.findall("road")
    counts = {"roads": len(roads), "junction roads": sum(r.get("junction") != "-1" for r in roads),
              "junctions": len(root.findall("junction")),
              "connections": len(root.findall("junction/connection")),
              "lane sections": len(root.findall("road/lanes/laneSection")),
              "lanes (incl. centre)": len(root.findall("road/lanes/laneSection/*/lane")),
              "road marks": len(root.findall(".//roadMark")),
              "objects": len(root.findall(".//object")),
              "signals": len(root.findall(".//signal"))}
    for geo in ("line", "arc", "spiral", "paramPoly3"):
        counts[f"geometry {geo}"] = len(root.findall(f"road/planView/geometry/{geo}"))
    for lane in root.findall("road/lanes/laneSection/*/lane"):
        key = f"lane {lane.get('type')}"
        counts[key] = counts.get(key, 0) + 1
    for obj in root.findall(".//object"):
        key = f"object {obj.get('type')}" + (f"/{obj.get('name')}" if obj.get("type") == "pole" else "")
        counts[key] = counts.get(key, 0) + 1
    for sig in root.findall(".//signal"):
        key = f"signal {sig.get('type')}"
        counts[key] = counts.get(key, 0) + 1
    counts["total length m"] = round(sum(float(r.get("length")) for r in roads), 2)
    counts["street length m"] = round(sum(float(r.get("length")) for r in roads if r.get("junction") == "-1"), 2)
    return counts


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-o", "--output", type=Path, default=DEFAULT_OUTPUT, help="where to write (%(default)s)")
    parser.add_argument("--plot", type=Path, help="also draw a plan-view PNG here")
    parser.add_argument("--inventory", action="store_true", help="print element counts")
    args = parser.parse_args(argv)

    roads, connections, controllers = build_scene()
    problems = check_scene(roads, connections)
    if problems:
        print("make_town: the scene is inconsistent:\n  " + "\n  ".join(problems), file=sys.stderr)
        return 1
    xml = to_xml(roads, connections, controllers)
    sys.path.insert(0, str(REPO))
    from hdgis._atomic import atomic_output

    with atomic_output(args.output, overwrite=True) as tmp:
        tmp.write_bytes(xml)
    print(f"wrote {args.output} ({len(xml) / 1024:.1f} kB)")
    if args.inventory:
        for key, value in inventory(xml).items():
            print(f"  {key}: {value}")
    if args.plot:
        plot(roads, args.plot)
        print(f"plotted {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
