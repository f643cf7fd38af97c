"""The issue's mapbuild / mapdiff figures: element F1, building IoU, line P/R, change detection.

Inputs are labelled scans made first (each command prints its own figures too):

    hdgis annotate sample_data/town.xodr sample_data/town_scan.laz -o build/town_labelled.laz \\
        --transform build/town_annotate_transform.json
    # per shared map NAME (FourWaySignal, MarcelBruckner, Testfeld, multi_intersections tried):
    hdgis simulate ../shared/data/xodr/NAME.xodr -o build/sim/NAME.laz --max-length 600
    hdgis annotate ../shared/data/xodr/NAME.xodr build/sim/NAME.laz -o build/sim/NAME.labelled.laz \\
        --transform build/sim/NAME.annotate.json

then ``PYTHONPATH=$PWD .venv/bin/python bench/mapbuild_acceptance.py [NAME ...]`` (names: only
the cases whose name contains one). Each scan is scored
twice: from the transferred labels (class_id, with annotate's estimated registration) and
from the simulator's truth labels (truth, with the simulated misregistration). Map elements
the scan never came near (no point within 2 m) are left out (``mapdiff --coverage``).
Change detection: the sample town's map edited on purpose (objects removed, added, moved
by 0.5-3 m, a lane line repainted) against the elements built from its unchanged scan.
"""

from __future__ import annotations

import copy
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hdgis._matrix import read_transform  # noqa: E402
from hdgis.catalog import load_catalog  # noqa: E402
from hdgis.errors import HdgisWarning  # noqa: E402
from hdgis.lasio import read_cloud  # noqa: E402
from hdgis.mapbuild import build_elements, write_elements  # noqa: E402
from hdgis.mapbuild.diff import compare  # noqa: E402
from hdgis.mapbuild.reference import covered, from_built, from_map, transformed  # noqa: E402

CAT = load_catalog()
BUILD = REPO / "build"
SHARED = REPO.parent / "shared" / "data" / "xodr"
TOWN = REPO / "sample_data" / "town.xodr"


def built_elements(labelled: Path, dim: str, transform: Path, work: Path):
    cloud = read_cloud(labelled)
    out = write_elements(build_elements(cloud, CAT, dim=dim), work / f"{labelled.stem}.{dim}.gpkg", overwrite=True)
    to_map = np.linalg.inv(read_transform(transform))
    xy = cloud.xyz[:, :2] @ to_map[:2, :2].T + to_map[:2, 3]
    return transformed(from_built(out, CAT), to_map), xy


def row(name: str, diff) -> str:
    c, a, l = diff.classes, diff.areas.get("building"), diff.lines

    def f1(k):
        return f"{c[k]['f1']:.3f} ({c[k]['tp']}/{c[k]['map']})" if k in c else "-"

    def pr(k):
        return f"{l[k]['precision@0.5']:.3f}/{l[k]['recall@0.5']:.3f}" if k in l and l[k]["map"] else "-"

    iou = f"{a['mean_iou']:.3f} ({a['matched']}/{a['map']})" if a and a["map"] else "-"
    return f"| {name} | {f1('pole-like')} | {f1('tree')} | {iou} | {pr('laneLine')} | {pr('curb')} |"


def change_detection(built, xy, work: Path) -> str:
    """Edit the town on purpose; score mapdiff's changes against the edits."""
    from lxml import etree

    tree = etree.parse(str(TOWN))
    objs = [o for o in tree.iter("object") if o.get("type") in ("pole", "streetLamp", "tree")
            and o.find("repeat") is None]
    rng = np.random.default_rng(16)
    pick = rng.choice(len(objs), 10, replace=False)
    removed = [objs[i] for i in pick[:3]]
    moved = list(zip([objs[i] for i in pick[3:7]], (0.5, 1.0, 2.0, 3.0)))
    added = [objs[i] for i in pick[7:9]]
    edits = {"removed": [], "moved": [], "added": []}
    for o in removed:
        edits["removed"].append(o.get("id"))
        o.getparent().remove(o)
    for o, dist in moved:  # along the road: displacement = ds on the town's straight roads
        o.set("s", f"{float(o.get('s')) + dist:.3f}")
        edits["moved"].append((o.get("id"), dist))
    for k, o in enumerate(added):
        twin = copy.deepcopy(o)
        twin.set("id", f"9{k}{o.get('id')}")
        twin.set("s", f"{float(o.get('s')) + 6.0:.3f}")  # a new object 6 m on: not in the scan
        o.addnext(twin)
        edits["added"].append(twin.get("id"))
    # a lane line repainted: the first broken mark becomes none (the scan still shows it)
    mark = next(m for m in tree.iter("roadMark") if m.get("type") == "broken")
    mark.set("type", "none")
    path = work / "town_edited.xodr"
    tree.write(str(path))
    ref = from_map(path, CAT)
    original = {i: (x, y) for i, x, y in zip(from_map(TOWN, CAT).points["id"], *(
        from_map(TOWN, CAT).points[k] for k in ("x", "y")))}
    diff = compare(built, covered(ref, xy), CAT)
    reported = diff.changes
    hit = 0
    for oid in edits["removed"]:  # the map lacks it, the scan shows it: extra where it was
        x, y = original[oid]
        hit += any(c["kind"] == "extra" and np.hypot(c["x"] - x, c["y"] - y) < 1.0 for c in reported)
    for oid, _ in edits["moved"]:
        hit += any(c["kind"] == "moved" and c["map_id"] == oid for c in reported)
    for oid in edits["added"]:
        hit += any(c["kind"] == "missing" and c["map_id"] == oid for c in reported)
    line_hit = any(c["kind"] == "extra" for c in diff.line_changes)
    changed = len(edits["removed"]) + len(edits["moved"]) + len(edits["added"]) + 1
    tpr = (hit + line_hit) / changed
    touched = set(edits["added"]) | {i for i, _ in edits["moved"]}
    near_removed = [original[i] for i in edits["removed"]]
    false = [c for c in reported if c.get("map_id") not in touched and not (
        c["kind"] == "extra" and any(np.hypot(c["x"] - x, c["y"] - y) < 1.0 for x, y in near_removed))]
    unchanged = len(ref.points["x"]) + len(ref.areas) - len(touched)
    fa = len(false) / max(unchanged, 1)
    same = compare(built, covered(from_map(TOWN, CAT), xy), CAT)
    lines = [f"edits: {len(edits['removed'])} removed, {len(edits['moved'])} moved by "
             f"{', '.join(str(d) for _, d in edits['moved'])} m, {len(edits['added'])} added, 1 lane line repainted",
             f"found {hit + line_hit}/{changed} (lane line: {'yes' if line_hit else 'no'}), "
             f"false alarms {len(false)} of {unchanged} unchanged elements ({100 * fa:.1f} %), "
             f"balanced accuracy {(tpr + 1 - fa) / 2:.3f}",
             f"unchanged map: {len(same.changes)} point/area changes, {len(same.line_changes)} line changes reported"
             f" on {len(same.classes) and sum(v['map'] for k, v in same.classes.items() if k != 'pole-like')} "
             f"point elements + {sum(v['map'] for v in same.areas.values())} buildings"]
    for c in false:
        lines.append(f"  false: {c['kind']} {c['cls']} map={c['map_id']} built={c['built_id']} d={c['distance']}")
    return "\n".join(lines)


def main() -> None:
    warnings.simplefilter("ignore", HdgisWarning)
    warnings.simplefilter("ignore", UserWarning)
    work = Path(tempfile.mkdtemp())
    cases = [("town, transferred", TOWN, BUILD / "town_labelled.laz", "class_id", BUILD / "town_annotate_transform.json"),
             ("town, truth", TOWN, REPO / "sample_data/town_scan.laz", "truth", REPO / "sample_data/town_scan.transform.json")]
    for scan in sorted((BUILD / "sim").glob("*.labelled.laz")):
        name = scan.name.removesuffix(".labelled.laz")
        cases.append((f"{name}, transferred", SHARED / f"{name}.xodr", scan, "class_id", scan.with_name(f"{name}.annotate.json")))
        cases.append((f"{name}, truth", SHARED / f"{name}.xodr", scan.with_name(f"{name}.laz"), "truth",
                      scan.with_name(f"{name}.transform.json")))
    print("| scan, labels | pole-like F1 (TP/map) | trees F1 | building IoU (matched/map) | lane lines P/R @0.5 m "
          "| curbs correctness/completeness @0.5 m |")
    print("|---|---|---|---|---|---|")
    only = sys.argv[1:]  # optional: score only the cases whose name contains one of these
    cases = [c for c in cases if not only or any(o in c[0] for o in only)]
    for name, xodr, labelled, dim, transform in cases:
        if not labelled.exists() or not transform.exists():
            print(f"| {name} | (missing {labelled.name} or {transform.name}) |")
            continue
        built, xy = built_elements(labelled, dim, transform, work)
        print(row(name, compare(built, covered(from_map(xodr, CAT), xy), CAT)), flush=True)
        if name == "town, transferred":
            print("\nchange detection (town, transferred labels):")
            print(change_detection(built, xy, work) + "\n", flush=True)


if __name__ == "__main__":
    main()
