"""The issue's mapbuild / mapdiff figures: element F1, building IoU, line P/R, change detection.

Inputs are labelled scans made first (each command prints its own figures too):

    hdgis annotate sample_data/town.xodr sample_data/town_scan.laz -o build/town_labelled.laz \\
        --transform build/town_annotate_transform.json
    hdgis predict sample_data/town_scan.laz -o build/town_predicted.laz      # the shipped model
    # per shared map NAME (commonroad-scenario-designer__FourWaySignal, esmini__multi_intersections,
    # MarcelBruckner-OpenDRIVE__test_map_opendrive_1_6):
    hdgis simulate ../shared/data/xodr/NAME.xodr -o build/sim/NAME.laz --max-length 600 --beams 16
    hdgis annotate ../shared/data/xodr/NAME.xodr build/sim/NAME.laz -o build/sim/NAME.labelled.laz \\
        --transform build/sim/NAME.annotate.json
    hdgis predict build/sim/NAME.laz -o build/sim/NAME.predicted.laz

then ``PYTHONPATH=$PWD .venv/bin/python bench/mapbuild_acceptance.py [NAME ...]`` (names: only
the cases whose name contains one). Each scan is scored three times: from the transferred
labels (class_id, with annotate's estimated registration), from the shipped model's
predictions (class_id of predict, placed with annotate's registration) and from the
simulator's truth labels (truth, with the simulated misregistration). Map elements the scan
never came near (no point within 2 m) are left out (``mapdiff --coverage``).
Change detection: the sample town's map edited on purpose (objects removed, added, moved
by 0.5-3 m, a lane line repainted) against the elements built from its unchanged scan;
what the scan's truth labels show the site lacks (objects the simulator removed, lines
without paint) is a difference, not a false alarm.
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
from hdgis.mapbuild.reference import covered, from_built, from_map, seen_lines, transformed  # noqa: E402

CAT = load_catalog()
BUILD = REPO / "build"
SHARED = REPO.parent / "shared" / "data" / "xodr"
TOWN = REPO / "sample_data" / "town.xodr"


def built_elements(labelled: Path, dim: str, transform: Path, work: Path):
    """The elements built from ``labelled``'s ``dim`` labels in the map's frame, and the
    cloud's points there (for coverage)."""
    cloud = read_cloud(labelled)
    out = write_elements(build_elements(cloud, CAT, dim=dim), work / f"{labelled.stem}.{dim}.gpkg", overwrite=True)
    to_map = np.linalg.inv(read_transform(transform))
    xyz = cloud.xyz @ to_map[:3, :3].T + to_map[:3, 3]
    return transformed(from_built(out, CAT), to_map), xyz


def map_elements(xodr: Path, xyz: np.ndarray):
    """The map's elements that the scan came near, its lines' samples marked seen or not."""
    return seen_lines(covered(from_map(xodr, CAT), xyz[:, :2]), xyz)


def row(name: str, diff) -> str:
    c, a, l = diff.classes, diff.areas.get("building"), diff.lines

    def f1(k):
        return f"{c[k]['f1']:.3f} ({c[k]['tp']}/{c[k]['map']})" if k in c else "-"

    def pr(k):
        if k not in l or not l[k]["map"]:
            return "-"
        return f"{l[k]['precision@0.5']:.3f}/{l[k]['recall@0.5']:.3f} ({l[k]['recall_all@0.5']:.3f})"

    iou = f"{a['mean_iou']:.3f} ({a['matched']}/{a['map']})" if a and a["map"] else "-"
    return f"| {name} | {f1('pole-like')} | {f1('tree')} | {iou} | {pr('laneLine')} | {pr('curb')} |"


def gone_on_site(ref, scan: Path, transform: Path) -> tuple[set[str], set[str]]:
    """What the map has and the site, by the scan's truth labels, has not (mapdiff should
    call them missing): point elements with no truth point of their class within 1 m (the
    objects the simulator left out, ``removed_objects``, 3 % by default), and mapped lines
    with no truth road-mark point within 0.3 m on most of their samples that the scan saw."""
    from scipy.spatial import cKDTree

    cloud = read_cloud(scan)
    to_map = np.linalg.inv(read_transform(transform))
    xyz = cloud.xyz @ to_map[:3, :3].T + to_map[:3, 3]
    truth = np.asarray(cloud.dims["truth"])
    p, out = ref.points, set()
    for cid in np.unique(p["class_id"]):
        m = p["class_id"] == cid
        pts = xyz[truth == cid, :2]
        near = cKDTree(pts).query(np.column_stack([p["x"][m], p["y"][m]]))[0] if len(pts) else np.full(m.sum(), np.inf)
        out |= set(p["id"][m][near > 1.0].tolist())
    s, own, ids = ref.lines["laneLine"]
    seen = ref.seen["laneLine"]
    paint = cKDTree(xyz[truth == CAT.by_name["roadmark"].id, :2]).query(s[:, :2])[0] <= 0.3
    shown = np.bincount(own[seen], weights=paint[seen].astype(float), minlength=len(ids))
    total = np.bincount(own[seen], minlength=len(ids))
    return out, {ids[k] for k in np.flatnonzero((total > 0) & (shown < 0.5 * total))}


def change_detection(built, xyz, work: Path) -> str:
    """Edit the town on purpose; score mapdiff's changes against the edits."""
    from lxml import etree
    from scipy.spatial import cKDTree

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
        # a new object 6 m on (not in the scan), 6 m back where on would pass the road's end
        # (the reader drops an object beyond its road: no edit at all)
        length = float(next(r for r in o.iterancestors("road")).get("length"))
        s_new = float(o.get("s")) + 6.0
        twin.set("s", f"{s_new if s_new <= length else s_new - 12.0:.3f}")
        o.addnext(twin)
        edits["added"].append(twin.get("id"))
    # a lane line repainted: the first broken mark becomes none (the scan still shows it)
    mark = next(m for m in tree.iter("roadMark") if m.get("type") == "broken")
    mark.set("type", "none")
    path = work / "town_edited.xodr"
    tree.write(str(path))
    ref = map_elements(path, xyz)
    unedited = map_elements(TOWN, xyz)
    original = dict(zip(unedited.points["id"], zip(unedited.points["x"], unedited.points["y"])))
    gone, gone_lines = gone_on_site(unedited, REPO / "sample_data/town_scan.laz",
                                    REPO / "sample_data/town_scan.transform.json")
    # the repainted line: samples of the unedited map's lines that the edited map lacks
    s0, s1 = unedited.lines["laneLine"][0][:, :2], ref.lines["laneLine"][0][:, :2]
    repainted = s0[cKDTree(s1).query(s0)[0] > 0.05]
    diff = compare(built, ref, CAT)
    reported = diff.changes
    missed = []  # the edits not found, for the printout
    for oid in edits["removed"]:  # the map lacks it, the scan shows it: extra where it was
        x, y = original[oid]
        if not any(c["kind"] == "extra" and np.hypot(c["x"] - x, c["y"] - y) < 1.0 for c in reported):
            missed.append(f"removed {oid}")
    for oid, dist in edits["moved"]:
        if not any(c["kind"] == "moved" and c["map_id"] == oid for c in reported):
            missed.append(f"moved {oid} by {dist} m")
    for oid in edits["added"] + sorted(gone):  # the map has it, the site not
        if not any(c["kind"] == "missing" and c["map_id"] == oid for c in reported):
            missed.append(f"missing {oid}")

    def at_repaint(c):
        return len(repainted) and np.hypot(*(repainted - [c["x"], c["y"]]).T).min() < 3.0

    line_hit = any(c["kind"] == "extra" and at_repaint(c) for c in diff.line_changes)
    # the edited map's line ids differ (the repainted mark's dashes are gone): by position
    xy1, own1, ids1 = ref.lines["laneLine"]
    xy0, own0, ids0 = unedited.lines["laneLine"]
    was = own0[cKDTree(xy0[:, :2]).query(xy1[:, :2])[1]]
    rename = {ids1[a]: ids0[b] for a, b in zip(own1, was)}
    lines_gone = {c["map_id"] for c in diff.line_changes if c["kind"] == "missing"
                  and rename.get(c["map_id"]) in gone_lines}
    # the edits and the objects gone on site are scored; lines gone on site are reported
    # apart (a difference the scan shows is no false alarm, nor an edit made on purpose)
    changed = len(edits["removed"]) + len(edits["moved"]) + len(edits["added"]) + len(gone) + 1
    hit = changed - 1 - len(missed)
    tpr = (hit + line_hit) / changed
    touched = set(edits["added"]) | {i for i, _ in edits["moved"]} | gone
    near_removed = [original[i] for i in edits["removed"]]
    false = [c for c in reported if c.get("map_id") not in touched and not (
        c["kind"] == "extra" and any(np.hypot(c["x"] - x, c["y"] - y) < 1.0 for x, y in near_removed))]
    false += [c for c in diff.line_changes if not (c["kind"] == "extra" and at_repaint(c))
              and c["map_id"] not in lines_gone]
    n_lines = sum(len(np.unique(own)) for _, own, _ in ref.lines.values())  # mapped lines the scan came near
    unchanged = len(ref.points["x"]) + len(ref.areas) - len(touched & set(ref.points["id"])) + n_lines \
        - len(gone_lines)
    fa = len(false) / max(unchanged, 1)
    same = compare(built, unedited, CAT)
    lines = [f"edits: {len(edits['removed'])} removed, {len(edits['moved'])} moved by "
             f"{', '.join(str(d) for _, d in edits['moved'])} m, {len(edits['added'])} added, 1 lane line repainted;"
             f" gone on site (the scan's truth shows none): objects {', '.join(sorted(gone)) or 'none'},"
             f" lines {', '.join(sorted(gone_lines)) or 'none'}",
             f"found {hit + line_hit}/{changed} (repainted lane line: {'yes' if line_hit else 'no'}), "
             f"false alarms {len(false)} of {unchanged} unchanged elements (points, buildings, lines) "
             f"({100 * fa:.1f} %), balanced accuracy {(tpr + 1 - fa) / 2:.3f}",
             f"unedited map: {len(same.changes)} point/area changes ({len(gone)} gone on site), "
             f"{len(same.line_changes)} line changes reported",
             f"lines gone on site reported missing: {len(lines_gone)} of {len(gone_lines)}",
             f"not found: {', '.join(missed + ([] if line_hit else ['the repainted line'])) or 'none'}"]
    for c in false:
        lines.append(f"  false: {c['kind']} {c['cls']} map={c['map_id']} built={c['built_id']} d={c['distance']}")
    return "\n".join(lines)


def main() -> None:
    warnings.simplefilter("ignore", HdgisWarning)
    warnings.simplefilter("ignore", UserWarning)
    work = Path(tempfile.mkdtemp())
    reg = BUILD / "town_annotate_transform.json"
    cases = [("town, transferred", TOWN, BUILD / "town_labelled.laz", "class_id", reg),
             ("town, predicted", TOWN, BUILD / "town_predicted.laz", "class_id", reg),
             ("town, truth", TOWN, REPO / "sample_data/town_scan.laz", "truth", REPO / "sample_data/town_scan.transform.json")]
    for scan in sorted((BUILD / "sim").glob("*.labelled.laz")):
        name = scan.name.removesuffix(".labelled.laz")
        reg = scan.with_name(f"{name}.annotate.json")  # predicted labels: placed with annotate's registration
        cases.append((f"{name}, transferred", SHARED / f"{name}.xodr", scan, "class_id", reg))
        cases.append((f"{name}, predicted", SHARED / f"{name}.xodr", scan.with_name(f"{name}.predicted.laz"), "class_id", reg))
        cases.append((f"{name}, truth", SHARED / f"{name}.xodr", scan.with_name(f"{name}.laz"), "truth",
                      scan.with_name(f"{name}.transform.json")))
    print("(line recall over the mapped lines' samples where the scan saw the ground; in brackets over all samples)\n")
    print("| scan, labels | pole-like F1 (TP/map) | trees F1 | building IoU (matched/map) | lane lines P/R @0.5 m "
          "| curbs correctness/completeness @0.5 m |")
    print("|---|---|---|---|---|---|")
    only = sys.argv[1:]  # optional: score only the cases whose name contains one of these
    cases = [c for c in cases if not only or any(o in c[0] for o in only)]
    for name, xodr, labelled, dim, transform in cases:
        if not labelled.exists() or not transform.exists():
            print(f"| {name} | (missing {labelled.name} or {transform.name}) |")
            continue
        built, xyz = built_elements(labelled, dim, transform, work)
        print(row(name, compare(built, map_elements(xodr, xyz), CAT)), flush=True)
        if name == "town, transferred":
            print("\nchange detection (town, transferred labels):")
            print(change_detection(built, xyz, work) + "\n", flush=True)


if __name__ == "__main__":
    main()
