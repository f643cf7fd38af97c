"""Registration and label acceptance: simulate, annotate and score scenes against their known truth.

For each scene the scan is simulated once (seeded; cached under ``--cache``), then
``hdgis.annotate.annotate`` runs on it and the script prints:

- registration, against two truths: the sidecar's composite "known error" (``matrix``: the
  drawn misregistration composed with the rigid part of the drift that the mapped surfaces
  show) and the drawn misregistration alone (``misregistration.matrix``), which the
  registration's own observation model had no part in. Each: translation error (mean over
  the scan's points of |T_est p - T_true p|, and at the scene centre) and rotation error
  (angle of R_est^T R_true); then fitness, inlier RMSE, point-to-plane RMSE;
- labels vs the ``truth`` dimension: overall accuracy over all points (unknown included),
  mIoU over the *mapped* classes (every catalog class except unknown that has truth or
  predicted points in the scene; the classes are listed), recall of unknown on
  the truth-unknown points (unmapped clutter and terrain), per-class IoU;
- wall time of annotate;
- with ``--oracle``: the same label scores with the *true* transform, which separates
  what the transfer gets wrong from what the registration gets wrong.

Goals. Every scene, against the composite error: translation <= 0.02 m, rotation <= 0.01 deg.
Drift-free scenes (``perfect`` and the ``*-nodrift`` variant of each shared map: no
trajectory or road-height drift, so the drawn misregistration is the whole error), against
the drawn misregistration alone: translation <= 0.02 m, rotation <= 0.01 deg and
point-to-plane RMSE <= 1.2 x the 0.02 m range noise (this replaces issue 4's inlier-RMSE
goal, which measures the clouds' spacing). Labels: OA >= 0.97, mIoU >= 0.90, unknown recall
on clutter >= 0.90. The exit status is 1 when a drift-free scene misses its gate.

    python bench/annotate_acceptance.py                 # all scenes
    python bench/annotate_acceptance.py --scenes perfect marcel-nodrift --oracle
    python bench/annotate_acceptance.py --drift-free    # the drift-free scenes only
    python bench/annotate_acceptance.py --scenes town marcel --intensity-variant zero random shuffled

Scans without paint contrast (``--intensity-variant``, issue 14): each scene's intensity
rewritten as zero, uniform noise or its own values shuffled among the points; the
registration must then rely on geometry: <= 2 cm and <= 0.01 deg where the map has
vertical structure, and a refusal ("not constrained horizontally") where it has none.

    python bench/annotate_acceptance.py --scenes parking parking+all   # effects off and on

Scanner intensity (issue 14): every scene but ``perfect`` and the drift-free ones has a
variant per intensity effect, ``SCENE+EFFECT``, simulated with that effect alone
(``range``: 40 m range decay, ``speckle``: 20 % echo-to-echo, ``worn``: 20 % of the
paint worn, ``gain``: +-30 % per-channel gains, ``curb``: curb marks not painted) or
all together (``all``: the simulator's ``realistic`` intensity model, which adds
incidence fall-off and saturation); the sample town's variants re-simulate its
committed scan's settings. The summary then gives each variant's OA change against
its scene with the effects off; the goal is no loss of more than 1 point.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data" / "xodr"
NOISE = 0.02


@dataclass(frozen=True)
class Scene:
    name: str
    map_path: Path
    scan_path: Path | None = None  # a committed scan (the sample town); else simulated
    settings: tuple = ()  # SimulationConfig overrides

    @property
    def drift_free(self) -> bool:
        """No trajectory or road-height drift: the drawn misregistration is the whole error."""
        given = dict(self.settings)
        return self.scan_path is None and given.get("drift") == 0.0 and given.get("ground_drift") == 0.0


def _survey(max_length: float = 400.0) -> tuple:
    """The simulated drive of the shared maps: 16 beams, one direction, ``max_length`` m."""
    return (("beams", 16), ("lanes", "right"), ("max_length", max_length))


#: The settings that take the drift out of a survey (the map's object offsets stay).
NO_DRIFT = (("drift", 0.0), ("ground_drift", 0.0))

_SCENES = {
    "town": Scene("town", ROOT / "sample_data" / "town.xodr", ROOT / "sample_data" / "town_scan.laz"),
    "marcel": Scene("marcel", SHARED / "MarcelBruckner-OpenDRIVE__test_map_opendrive_1_6.xodr", settings=_survey()),
    "ka": Scene("ka", SHARED / "commonroad-scenario-designer__KA-Suedtangente-atlatec.xodr", settings=_survey(300.0)),
    "multi": Scene("multi", SHARED / "esmini__multi_intersections.xodr", settings=_survey()),
    "parking": Scene("parking", SHARED / "esmini__parking_demo.xodr", settings=_survey()),
    "fourway": Scene("fourway", SHARED / "commonroad-scenario-designer__FourWaySignal.xodr", settings=_survey()),
    "town03": Scene("town03", SHARED / "opendrive-test-files__Town03.xodr", settings=_survey()),
    # The sample town's survey with a perfect map and a perfect trajectory (no road-height
    # or trajectory drift, no object offsets, no roughness): the floor set by the sensor.
    "perfect": Scene("perfect", ROOT / "sample_data" / "town.xodr",
                     settings=(("lanes", "right"), ("beams", 16), ("ground_drift", 0.0), ("drift", 0.0),
                               ("map_error", 0.0), ("roughness", 0.0))),
}
# A drift-free variant of each shared map's survey (the sample town's is ``perfect``),
# judged against the drawn misregistration alone.
SCENES = dict(_SCENES)
for _scene in _SCENES.values():
    if _scene.scan_path is None and _scene.name != "perfect":
        SCENES[f"{_scene.name}-nodrift"] = Scene(f"{_scene.name}-nodrift", _scene.map_path,
                                                 settings=_scene.settings + NO_DRIFT)

#: The settings the sample town's committed scan was made with (README, ``hdgis simulate``).
TOWN_SURVEY = (("lanes", "right"), ("beams", 16), ("intensity_bits", 8), ("point_order", "frame"))
#: Intensity effects (issue 14), each alone, and all together (the realistic model).
EFFECTS = {"range": {"range_decay": 40.0}, "speckle": {"speckle": 0.2}, "worn": {"worn_fraction": 0.2},
           "gain": {"channel_gain": 0.3}, "curb": {"unpainted_marks": True}, "all": None}


def _with_effect(scene: Scene, effect: str) -> Scene:
    from hdgis.simulate import intensity_model

    changes = EFFECTS[effect]
    model = intensity_model("realistic") if changes is None else intensity_model("basic", **changes)
    settings = TOWN_SURVEY if scene.scan_path is not None else scene.settings
    return Scene(f"{scene.name}+{effect}", scene.map_path, settings=settings + (("intensity", model),))


for _scene in _SCENES.values():
    if _scene.name != "perfect":
        for _effect in EFFECTS:
            SCENES[f"{_scene.name}+{_effect}"] = _with_effect(_scene, _effect)


def load_scene(scene: Scene, cache: Path):
    """(scan PointCloud, composite known error, drawn misregistration alone): 4x4 transforms
    ``points_scan = T @ points_true``."""
    from hdgis.lasio import read_cloud
    from hdgis.register import read_transform
    from hdgis.simulate import SimulationConfig, run_simulation, transform_path, write_scan

    path = scene.scan_path or cache / f"{scene.name}_scan.laz"
    if not path.exists():
        started = time.perf_counter()
        sim = run_simulation(scene.map_path, SimulationConfig(seed=0, **dict(scene.settings)))
        path.parent.mkdir(parents=True, exist_ok=True)
        write_scan(path, sim, overwrite=True)
        print(f"[{scene.name}] simulated {len(sim.cloud):,} points in "
              f"{time.perf_counter() - started:.1f} s -> {path}", file=sys.stderr)
    sidecar = transform_path(path)
    return read_cloud(path), read_transform(sidecar), read_transform(sidecar, key="misregistration.matrix")


def registration_errors(estimate: np.ndarray, truth: np.ndarray, scan_xyz: np.ndarray) -> dict:
    """Errors of the estimated map->scan transform against the true one."""
    from hdgis.register import apply_transform, rotation_angle_deg

    true_pts = apply_transform(scan_xyz, np.linalg.inv(truth))
    diff = apply_transform(true_pts, estimate) - scan_xyz
    centre = (true_pts.min(axis=0) + true_pts.max(axis=0)) / 2
    at_centre = apply_transform(centre[None], estimate)[0] - apply_transform(centre[None], truth)[0]
    return {"mean_3d": float(np.linalg.norm(diff, axis=1).mean()),
            "mean_xy": float(np.linalg.norm(diff[:, :2], axis=1).mean()),
            "mean_z": float(np.abs(diff[:, 2]).mean()),
            "centre": at_centre.tolist(),
            "rotation_deg": rotation_angle_deg(estimate[:3, :3].T @ truth[:3, :3])}


def unpainted_marks(layers: dict, catalog, xyz_map: np.ndarray) -> np.ndarray:
    """Mask of the points (map frame) inside a road mark the catalog says is no paint
    (``painted = false``: kerb and grass marks)."""
    import shapely

    marks = layers.get("RoadMark")
    inside = np.zeros(len(xyz_map), bool)
    if marks is None or not len(marks):
        return inside
    types = marks["Type"].fillna("").astype(str).to_numpy() if "Type" in marks else np.full(len(marks), "")
    kerb = marks.geometry.values[~catalog.painted("RoadMark", types)]
    if len(kerb):
        inside[:] = shapely.contains_xy(shapely.union_all(kerb), xyz_map[:, 0], xyz_map[:, 1])
    return inside


def either_class_truth(truth: np.ndarray, pred: np.ndarray, kerb_mark: np.ndarray, mark_id: int) -> np.ndarray:
    """The truth with the points where two map classes hold scored as either.

    Inside a kerb mark's polygon the map has two features: the mark (class roadmark, as
    the catalog and issue 14 define a ``curb`` mark) and the lane it lies on (a raised
    curb lane or sidewalk, where hdgis' simulator's beams hit the kerb top and its truth
    says so). A ground point there predicted roadmark counts as right."""
    from hdgis.catalog import UNKNOWN

    out = truth.copy()
    out[kerb_mark & (pred == mark_id) & (truth != UNKNOWN)] = mark_id
    return out


def label_scores(truth: np.ndarray, pred: np.ndarray, names: dict[int, str]) -> dict:
    from hdgis.catalog import UNKNOWN
    from hdgis.evaluate import evaluate

    present = sorted(int(c) for c in np.union1d(np.unique(truth), np.unique(pred)) if c != UNKNOWN)
    ev = evaluate(truth, pred, names, score_labels=present)
    clutter = truth == UNKNOWN
    return {"oa": ev.accuracy, "miou": ev.miou, "mapped_classes": [names.get(c, str(c)) for c in present],
            "unknown_recall": float((pred[clutter] == UNKNOWN).mean()) if clutter.any() else float("nan"),
            "classes": {c.name: (c.iou, c.precision, c.recall, c.support) for c in ev.classes}}


# ---------------------------------------------------------------- scans without paint contrast
#: Rewrites of the scan's intensity that leave it no paint contrast (issue 14, item 4):
#: "zero" (a scanner that records none), "random" (uniform 16-bit noise), "shuffled" (the
#: scan's own values permuted among its points: the same histogram, bright tail included,
#: but unrelated to what each beam hit, as an uncalibrated or mis-assigned channel).
INTENSITY_VARIANTS = ("zero", "random", "shuffled")


def without_paint_contrast(scan, variant: str, seed: int = 0):
    """``scan`` with its intensity dimension rewritten as ``variant`` (of :data:`INTENSITY_VARIANTS`)."""
    from hdgis.lasio import PointCloud

    rng = np.random.default_rng(seed)
    level = np.asarray(scan.dims["intensity"])
    rewritten = {"zero": lambda: np.zeros_like(level),
                 "random": lambda: rng.integers(0, 65536, len(level)).astype(level.dtype),
                 "shuffled": lambda: rng.permutation(level)}[variant]()
    return PointCloud(scan.xyz, {**scan.dims, "intensity": rewritten}, scan.crs)


def register_only(map_path: Path, scan):
    """annotate's registration alone (its map, synthetic cloud, crop and decimation, then
    :func:`hdgis.register.register`), without the label transfer: the registration figures
    in a fraction of the time. Returns an object with ``registration`` as annotate's."""
    from types import SimpleNamespace

    from hdgis.annotate import AnnotateConfig
    from hdgis.catalog import load_catalog
    from hdgis.lasio import PointCloud
    from hdgis.mapio import read_layers
    from hdgis.register import map_in_scan_crs, register, voxel_decimate
    from hdgis.register.geometry import within_footprint
    from hdgis.synth import SynthConfig, sample

    config, catalog = AnnotateConfig(progress=False), load_catalog()
    layers = read_layers(map_path, epsilon=config.epsilon)
    synthetic, scan, _ = map_in_scan_crs(sample(layers, SynthConfig(), catalog).cloud, scan, layers, None)
    synthetic = synthetic.subset(within_footprint(synthetic.xyz, scan.xyz, config.crop_margin))
    keep = voxel_decimate(scan.xyz, config.decimate_voxel)
    decimated = PointCloud(scan.xyz[keep], {"intensity": scan.dims["intensity"][keep]}, scan.crs)
    return SimpleNamespace(registration=register(synthetic, decimated, config.registration, catalog=catalog),
                           intensity=None)


def no_paint_gate(row: dict) -> bool | None:
    """A variant without paint contrast: <= 2 cm and <= 0.01 deg against the known error
    (drift-free scenes: the drawn misregistration alone); None for the scans as simulated.
    A map without vertical structure cannot be registered without paint: its refusal
    ("not constrained horizontally") passes, any other failure does not."""
    if not row.get("intensity_variant"):
        return None
    if "failed" in row:
        return "not constrained horizontally" in row["failed"]
    err = row["drawn"] if row.get("drift_free") else row
    return err["mean_3d"] <= 0.02 and err["rotation_deg"] <= 0.01


def run_scene(scene: Scene, cache: Path, oracle: bool, intensity_variant: str | None = None,
              registration_only: bool = False) -> dict:
    from hdgis.annotate import AnnotateConfig, annotate
    from hdgis.catalog import load_catalog
    from hdgis.transfer import TransferConfig, transfer_labels, with_transform

    from hdgis.errors import RegistrationError
    from hdgis.register import apply_transform

    scan, truth_t, drawn_t = load_scene(scene, cache)
    label = scene.name
    if intensity_variant:
        scan = without_paint_contrast(scan, intensity_variant)
        label = f"{scene.name}/{intensity_variant}"
    started = time.perf_counter()
    try:
        result = register_only(scene.map_path, scan) if registration_only else \
            annotate(scene.map_path, scan, AnnotateConfig(progress=False))
    except RegistrationError as error:
        return {"scene": label, "points": len(scan), "failed": str(error), "drift_free": scene.drift_free,
                "intensity_variant": intensity_variant, "wall_s": time.perf_counter() - started}
    wall = time.perf_counter() - started
    catalog = load_catalog()
    names = {c.id: c.name for c in catalog.classes}
    reg = result.registration
    row = {"scene": label, "intensity_variant": intensity_variant,
           "points": len(scan), "wall_s": wall, "timings": getattr(result, "timings", {}),
           "transform": reg.transform.tolist(), "true_transform": truth_t.tolist(),
           "drawn_transform": drawn_t.tolist(), "drift_free": scene.drift_free,
           "stages": reg.stages,
           "fitness": reg.fitness, "inlier_rmse": reg.inlier_rmse, "plane_rmse": reg.plane_rmse,
           **registration_errors(reg.transform, truth_t, scan.xyz),
           "drawn": registration_errors(reg.transform, drawn_t, scan.xyz),
           "intensity": None if result.intensity is None else result.intensity.summary()}
    if registration_only:
        return row
    truth, mark_id = np.asarray(scan.dims["truth"]), catalog.by_name["roadmark"].id
    kerb_mark = unpainted_marks(result.layers, catalog, apply_transform(scan.xyz, np.linalg.inv(truth_t)))
    predictions = {"labels": result.labelled.dims["class_id"]}
    if oracle:
        predictions["oracle"] = transfer_labels(scan, None, result.layers, with_transform(TransferConfig(), truth_t),
                                                catalog).dims["class_id"]
    for key, pred in predictions.items():
        row[key] = label_scores(truth, pred, names)
        if kerb_mark.any():
            row[f"{key}_either"] = label_scores(either_class_truth(truth, pred, kerb_mark, mark_id), pred, names)
    row["kerb_mark_points"] = int(kerb_mark.sum())
    return row


def verdict(ok: bool) -> str:
    return "ok" if ok else "FAIL"


def drift_free_gate(row: dict) -> bool | None:
    """A drift-free scene's gate against the drawn misregistration alone (None: not drift-free)."""
    if not row.get("drift_free"):
        return None
    if "failed" in row:
        return False
    drawn = row["drawn"]
    return (drawn["mean_3d"] <= 0.02 and drawn["rotation_deg"] <= 0.01
            and row["plane_rmse"] <= 1.2 * NOISE)


def print_row(row: dict) -> None:
    if "failed" in row:
        print(f"\n== {row['scene']}: {row['points']:,} points: FAILED after {row['wall_s']:.1f} s: {row['failed']}")
        if no_paint_gate(row) is not None:
            print(f"  no-paint gate (a flat map may refuse): [{verdict(no_paint_gate(row))}]")
        return
    c = row["centre"]
    print(f"\n== {row['scene']}: {row['points']:,} points, {'annotate' if 'labels' in row else 'register'} "
          f"{row['wall_s']:.1f} s "
          f"({', '.join(f'{k} {v:.1f}' for k, v in row['timings'].items())})")
    print(f"registration vs the known error: mean error {row['mean_3d'] * 100:.2f} cm (xy {row['mean_xy'] * 100:.2f}, "
          f"z {row['mean_z'] * 100:.2f}) [{verdict(row['mean_3d'] <= 0.02)}]; at centre "
          f"{c[0] * 100:+.2f} {c[1] * 100:+.2f} {c[2] * 100:+.2f} cm; rotation {row['rotation_deg']:.4f} deg "
          f"[{verdict(row['rotation_deg'] <= 0.01)}]")
    d, dc = row["drawn"], row["drawn"]["centre"]
    print(f"registration vs the drawn misregistration alone: mean error {d['mean_3d'] * 100:.2f} cm "
          f"(xy {d['mean_xy'] * 100:.2f}, z {d['mean_z'] * 100:.2f}); at centre "
          f"{dc[0] * 100:+.2f} {dc[1] * 100:+.2f} {dc[2] * 100:+.2f} cm; rotation {d['rotation_deg']:.4f} deg")
    print(f"  fitness {row['fitness']:.3f}, inlier RMSE {row['inlier_rmse']:.4f} m, "
          f"point-to-plane RMSE {row['plane_rmse']:.4f} m (1.2 x noise = {1.2 * NOISE:.3f} m)")
    weak = next((s for s in row["stages"] if "geometry_weak_xy" in s), None)
    if weak is not None:
        w = np.asarray(weak["geometry_weak_xy"])
        print(f"  geometry alone (jackknife over the map's objects): weakest along ({w[0]:+.3f}, {w[1]:+.3f}), "
              f"standard error {weak['geometry_weak_sd_m'] * 100:.2f} cm (across {weak['geometry_strong_sd_m'] * 100:.2f},"
              f" heading {weak['geometry_heading_sd_deg']:.4f} deg); error at centre along it "
              f"{float(np.dot(c[:2], w)) * 100:+.2f} cm, across {float(np.cross(w, c[:2])) * 100:+.2f} cm")
    paint_gate = no_paint_gate(row)
    if paint_gate is not None:
        print(f"  no-paint gate (<= 2 cm, <= 0.01 deg): [{verdict(paint_gate)}]")
    if row.get("intensity"):
        print("  " + row["intensity"])
    gate = drift_free_gate(row)
    if gate is not None:
        print(f"  drift-free gate (drawn error <= 2 cm, <= 0.01 deg, point-to-plane RMSE <= 1.2 x noise): "
              f"[{verdict(gate)}]")
    print("  stages: " + "; ".join(f"{s.get('kind', s['stage'])} {s['seconds']:.1f} s"
                                   for s in row["stages"]))
    for s in row["stages"]:
        if "applied" in s:
            print("  " + s["kind"] + ": " + ", ".join(
                f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in s.items()
                if k not in ("stage", "kind", "seconds")))
    for key, title in (("labels", "labels"), ("labels_either", "labels, kerb marks either class"),
                       ("oracle", "labels with the true transform"),
                       ("oracle_either", "labels with the true transform, kerb marks either class")):
        if key not in row:
            continue
        lab = row[key]
        print(f"{title}: OA {lab['oa']:.4f} [{verdict(lab['oa'] >= 0.97)}], mIoU {lab['miou']:.4f} "
              f"[{verdict(lab['miou'] >= 0.90)}], unknown recall on clutter {lab['unknown_recall']:.4f} "
              f"[{verdict(lab['unknown_recall'] >= 0.90)}]")
        print("  mIoU over: " + ", ".join(lab["mapped_classes"]))
        print("  IoU (precision/recall, support): " + "; ".join(
            f"{n} {v[0]:.3f} ({v[1]:.2f}/{v[2]:.2f}, {v[3]:,})" for n, v in lab["classes"].items()))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    parser.add_argument("--cache", type=Path, default=ROOT / "build" / "acceptance",
                        help="folder of the simulated scans (made once)")
    parser.add_argument("--oracle", action="store_true",
                        help="also score the transfer with the true transform")
    parser.add_argument("--drift-free", action="store_true",
                        help="run the drift-free scenes only (perfect and the *-nodrift variants)")
    parser.add_argument("--json", type=Path, help="write the rows as JSON")
    parser.add_argument("--intensity-variant", nargs="+", choices=INTENSITY_VARIANTS, default=[],
                        help="run each scene with its intensity rewritten to carry no paint contrast "
                             "(instead of as simulated), gated at <= 2 cm, <= 0.01 deg")
    parser.add_argument("--registration-only", action="store_true",
                        help="register only (annotate's inputs, no label transfer): the registration figures")
    args = parser.parse_args(argv)
    rows = []
    names = [n for n in args.scenes if SCENES[n].drift_free] if args.drift_free else args.scenes
    for name in names:
        scene = SCENES[name]
        if not scene.map_path.exists():
            print(f"[{name}] skipped: {scene.map_path} not found", file=sys.stderr)
            continue
        for variant in args.intensity_variant or [None]:
            row = run_scene(scene, args.cache, args.oracle, variant, args.registration_only)
            print_row(row)
            sys.stdout.flush()
            rows.append(row)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1, default=float) + "\n")
    by_name = {r["scene"]: r for r in rows if "labels" in r}
    deltas = {name: by_name[name]["labels"]["oa"] - by_name[name.split("+")[0]]["labels"]["oa"]
              for name in by_name if "+" in name and name.split("+")[0] in by_name}
    print("\n                  known error       drawn alone")
    print("scene             err cm  rot deg   err cm  rot deg  p2plRMSE  gate  OA      mIoU    unk rec  "
          "mark IoU  either    dOA vs off  wall s")
    for r in rows:
        gate = drift_free_gate(r)
        gate = no_paint_gate(r) if gate is None else gate and no_paint_gate(r) is not False
        mark = "-" if gate is None else verdict(gate)
        if "failed" in r:
            print(f"{r['scene']:<17} registration failed{'':>34}{mark:<4}")
            continue
        nan = float("nan")
        lab, d = r.get("labels", {"oa": nan, "miou": nan, "unknown_recall": nan, "classes": {}}), r["drawn"]
        road_mark = lab["classes"].get("roadmark", (nan,))[0]
        either = r.get("labels_either", lab)["classes"].get("roadmark", (nan,))[0]
        delta = deltas.get(r["scene"])
        change = "" if delta is None else f"{delta * 100:+.2f} [{verdict(delta >= -0.01)}]"
        print(f"{r['scene']:<17} {r['mean_3d'] * 100:6.2f}  {r['rotation_deg']:7.4f}   {d['mean_3d'] * 100:6.2f}  "
              f"{d['rotation_deg']:7.4f}  {r['plane_rmse']:.4f}    {mark:<4}  "
              f"{lab['oa']:.4f}  {lab['miou']:.4f}  {lab['unknown_recall']:.4f}  {road_mark:8.4f}  {either:8.4f}  "
              f"{change:<11} {r['wall_s']:6.1f}")
    return 1 if any(drift_free_gate(r) is False or no_paint_gate(r) is False for r in rows) else 0


if __name__ == "__main__":
    raise SystemExit(main())
