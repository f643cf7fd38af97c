"""The whole annotation chain: map + scan -> labelled scan (+ a report).

``annotate(map_path, scan, config)`` runs, in order:

1. **map**: the map's layers (:func:`hdgis.layers.read_layers`; OpenDRIVE converted on the fly);
2. **synthesize**: the labelled synthetic cloud (:func:`hdgis.synth.sample`), cropped to the
   scan's extent plus ``crop_margin``;
3. **decimate**: the scan thinned to ``decimate_voxel`` for the registration (one real
   point per voxel), its intensity calibrated (:func:`hdgis.transfer.calibrate_intensity`);
4. **register**: the synthetic cloud aligned onto the scan (:func:`hdgis.register.register`);
5. **transfer**: every scan point labelled from the map (:func:`hdgis.transfer.transfer_labels`);
6. **evaluate** (when the scan has a ``truth`` dimension): one global confusion matrix.

:func:`write_report` writes the figures as JSON, a confusion-matrix PNG, the per-class RMSE
heatmap (thesis Figure 5.19), before/after renders of the alignment, a render of the
labelled scan, and an ``index.html`` that shows them.
"""

from __future__ import annotations

import html
import json
import sys
import time
import tracemalloc
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hdgis.catalog import UNKNOWN, Catalog, load_catalog
from hdgis.errors import InputError, OutputError, RegistrationError
from hdgis.lasio import PointCloud, read_cloud
from hdgis.render.figure import plain_text
from hdgis.register import (RegistrationConfig, RegistrationResult, apply_transform, map_in_scan_crs,
                            per_class_rmse, register, voxel_decimate)
from hdgis.transfer import (IntensityFit, TransferConfig, calibrate_intensity, scan_channel, transfer_labels,
                            with_transform)

__all__ = ["AnnotateConfig", "AnnotationResult", "annotate", "write_report"]


@dataclass(frozen=True)
class AnnotateConfig:
    """Settings of :func:`annotate`; each stage keeps its own config object.

    Parameters
    ----------
    synth : hdgis.synth.SynthConfig, optional
        Synthetic cloud settings (the sampler's defaults when None).
    registration : RegistrationConfig
    transfer : TransferConfig
    decimate_voxel : float
        Voxel (m) the scan is thinned to before registration (the finest stage's voxel).
    crop_margin : float
        The synthetic cloud is cropped to the scan's extent plus this margin (m), which
        must exceed the misregistration.
    epsilon : float
        OpenDRIVE linear-approximation tolerance (m).
    catalog : path, optional
        Class catalog TOML.
    assume_crs : CRS-like, optional
        The CRS of the scan or the map when it has none (EPSG code, WKT, PROJ). A map in
        another CRS than the scan is reprojected to the scan's, with a notice: the
        transform, the labels and the report are in the scan's CRS.
    progress : bool
        tqdm progress bars on stderr.
    """

    synth: object | None = None
    registration: RegistrationConfig = field(default_factory=RegistrationConfig)
    transfer: TransferConfig = field(default_factory=TransferConfig)
    decimate_voxel: float = 0.1
    crop_margin: float = 20.0
    epsilon: float = 0.1
    catalog: str | None = None
    assume_crs: str | None = None
    progress: bool = True


@dataclass
class AnnotationResult:
    """Everything :func:`annotate` produced.

    ``timings`` are wall seconds per stage; ``peak_memory_mb`` holds the peak traced
    allocation per stage only while :mod:`tracemalloc` is tracing (the benchmark starts it).
    """

    labelled: PointCloud
    synthetic: PointCloud
    registration: RegistrationResult
    layers: dict
    timings: dict[str, float]
    peak_memory_mb: dict[str, float]
    evaluation: object | None = None
    per_class: list[dict] = field(default_factory=list)
    catalog: Catalog | None = None
    intensity: IntensityFit | None = None  # the transfer's intensity calibration, if any

    def figures(self) -> dict:
        """The report's numbers as one JSON-ready dict."""
        cat = self.catalog or load_catalog()
        ids, counts = np.unique(self.labelled.dims["class_id"], return_counts=True)
        return {
            "scan_points": len(self.labelled),
            "synthetic_points": len(self.synthetic),
            "registration": self.registration.as_dict(),
            "per_class_rmse": self.per_class,
            "labels": [{"class": int(i), "name": cat.by_id[int(i)].name if int(i) in cat.by_id else str(i),
                        "points": int(c), "fraction": float(c / len(self.labelled))}
                       for i, c in zip(ids, counts)],
            "evaluation": None if self.evaluation is None else self.evaluation.as_dict(),
            "intensity_calibration": None if self.intensity is None else self.intensity.as_dict(),
            "timings_s": self.timings,
            "peak_memory_mb": self.peak_memory_mb,
        }


class _Stages:
    """Times each stage and shows a tqdm bar for it on stderr."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.timings: dict[str, float] = {}
        self.memory: dict[str, float] = {}

    @contextmanager
    def stage(self, name: str, total: int = 1):
        from tqdm import tqdm

        bar = tqdm(total=total, desc=f"{name:<10}", file=sys.stderr, disable=not self.enabled,
                   leave=True, bar_format="{desc} {bar} {n_fmt}/{total_fmt} [{elapsed}]")
        started = time.perf_counter()
        tracing = tracemalloc.is_tracing()
        if tracing:
            tracemalloc.reset_peak()
        try:
            yield bar
        finally:
            self.timings[name] = round(time.perf_counter() - started, 3)
            if tracing:
                self.memory[name] = round(tracemalloc.get_traced_memory()[1] / 2 ** 20, 1)
            bar.n = total
            bar.refresh()
            bar.close()


def annotate(map_path: str | Path | dict, scan: PointCloud | str | Path,
             config: AnnotateConfig | None = None) -> AnnotationResult:
    """Label ``scan`` from the map at ``map_path`` (``.xodr``/``.gpkg``, or the layers dict).

    Raises :class:`hdgis.errors.RegistrationError` (and labels nothing) when the map cannot be
    registered to the scan.
    """
    from hdgis.layers import read_layers
    from hdgis.synth import SynthConfig, sample

    config = config or AnnotateConfig()
    catalog = load_catalog(config.catalog)
    stages = _Stages(config.progress)
    if not isinstance(scan, PointCloud):
        scan = read_cloud(scan)
    if len(scan) == 0:
        raise InputError("the scan has no points")
    with stages.stage("map"):
        layers = map_path if isinstance(map_path, dict) else read_layers(map_path, epsilon=config.epsilon)
    with stages.stage("synthesize"):
        result = sample(layers, config.synth or SynthConfig(), catalog)
        if len(result.cloud) == 0:
            where = "the map" if isinstance(map_path, dict) else str(map_path)
            raise InputError(f"{where}: no map element yields synthetic points (no Lane, RoadMark, "
                             "RoadObject or RoadSignal surface): nothing to register the scan to")
        synthetic, scan, layers = map_in_scan_crs(result.cloud, scan, layers, config.assume_crs)
        from hdgis.register.geometry import _bbox_text, within_footprint

        inside = within_footprint(synthetic.xyz, scan.xyz, config.crop_margin)
        if not inside.any():

            raise RegistrationError(
                f"the map and the scan do not overlap: no map element lies within "
                f"{config.crop_margin:g} m of the scan (scan covers {_bbox_text(scan.xyz)}, "
                f"the synthetic cloud {_bbox_text(synthetic.xyz)})")
        synthetic = synthetic.subset(inside)
    with stages.stage("decimate"):
        keep = voxel_decimate(scan.xyz, config.decimate_voxel)
        dims = {}
        if "intensity" in scan.dims:
            # the registration finds paint as the ground's brightest share: calibrated, so
            # that asphalt near the sensor is not brighter than paint far away
            intensity = scan.dims["intensity"]
            if config.transfer.intensity_calibration:
                intensity, _ = calibrate_intensity(scan.xyz, intensity, None, scan.dims.get("gps_time"),
                                                   scan_channel(scan))
            dims["intensity"] = intensity[keep]
        decimated = PointCloud(scan.xyz[keep], dims, scan.crs)
    reg_stages = len(config.registration.stages)
    with stages.stage("register", total=reg_stages) as bar:
        registration = register(synthetic, decimated, config.registration,
                                progress=lambda entry: bar.update(1), catalog=catalog)
        rows = per_class_rmse(registration, synthetic.dims["class_id"],
                              {c.id: c.name for c in catalog.classes})
    details: dict = {}
    with stages.stage("transfer"):
        labelled = transfer_labels(scan, synthetic, layers,
                                   with_transform(config.transfer, registration.transform), catalog, details)
    evaluation = None
    if "truth" in scan.dims:
        from hdgis.evaluate import evaluate

        with stages.stage("evaluate"):
            mapped = [c.id for c in catalog.classes if c.id != UNKNOWN]
            evaluation = evaluate(scan.dims["truth"], labelled.dims["class_id"],
                                  {c.id: c.name for c in catalog.classes}, score_labels=mapped)
    return AnnotationResult(labelled, synthetic, registration, layers, stages.timings,
                            stages.memory, evaluation, rows, catalog, details.get("intensity"))


# ---------------------------------------------------------------------------- report

#: Every file :func:`write_report` may write into its folder (the CLI refuses a report
#: folder where one of them would replace an input).
REPORT_FILES = ("figures.json", "confusion.png", "rmse_heatmap.png", "before.png", "after.png",
                "labelled.png", "labels_vs_truth.png", "index.html")


def write_report(result: AnnotationResult, folder: str | Path, overwrite: bool = False,
                 init: np.ndarray | None = None) -> Path:
    """Write the report folder: figures.json, PNGs and index.html (atomically per file)."""
    from hdgis._atomic import atomic_output, output_error

    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder}: exists and is not a folder")
    if folder.exists() and any(folder.iterdir()) and not overwrite:
        raise OutputError(f"{folder}: exists and is not empty; pass --overwrite to replace its report")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:  # read-only file system, /proc, no permission
        raise output_error(folder, error) from None
    figures = result.figures()
    written: dict[str, str] = {}
    with atomic_output(folder / "figures.json", True) as tmp:
        tmp.write_text(json.dumps(figures, indent=1, default=_json) + "\n", "utf-8")
    written["figures"] = "figures.json"
    if result.evaluation is not None:
        written["confusion"] = _confusion_png(result, folder / "confusion.png").name
    if result.per_class:
        written["rmse"] = _rmse_heatmap(result.per_class, folder / "rmse_heatmap.png").name
    written.update(_renders(result, folder, init))
    with atomic_output(folder / "index.html", True) as tmp:
        tmp.write_text(_html(figures, written), "utf-8")
    return folder / "index.html"


def _json(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def _figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path: Path) -> Path:
    from hdgis._atomic import atomic_output

    with atomic_output(path, True) as tmp:
        fig.savefig(tmp, bbox_inches="tight")
    return path


def _confusion_png(result: AnnotationResult, path: Path) -> Path:
    ev = result.evaluation
    cm = ev.confusion.astype(np.float64)
    rows = cm / np.maximum(cm.sum(axis=1, keepdims=True), 1)
    n = len(ev.labels)
    fig = _figure(1.2 + 0.45 * n, 1.0 + 0.45 * n)
    ax = fig.add_subplot(1, 1, 1)
    image = ax.imshow(rows, cmap="Blues", vmin=0, vmax=1)
    names = [plain_text(f"{i} {m}") for i, m in zip(ev.labels, ev.names)]
    ax.set_xticks(range(n), names, rotation=90)
    ax.set_yticks(range(n), names)
    for i in range(n):
        for j in range(n):
            if cm[i, j]:
                ax.text(j, i, f"{rows[i, j]:.2f}", ha="center", va="center", fontsize=6,
                        color="white" if rows[i, j] > 0.5 else "black")
    ax.set_xlabel("predicted")
    ax.set_ylabel("truth")
    ax.set_title(f"row-normalised confusion (OA {ev.accuracy:.3f}, mIoU {ev.miou:.3f})")
    fig.colorbar(image, ax=ax, fraction=0.04)
    return _save(fig, path)


def _rmse_heatmap(rows: list[dict], path: Path, scenes: list[str] | None = None) -> Path:
    """Per-class RMSE heatmap (thesis Figure 5.19): classes down, scenes across."""
    values = np.array([[r["rmse"]] for r in rows])
    labels = [plain_text(f"{r['class']} ({r['name']})") for r in rows]
    scenes = [plain_text(s) for s in scenes or ["this scan"]]
    fig = _figure(2.5 + 1.2 * len(scenes), 1.0 + 0.35 * len(rows))
    ax = fig.add_subplot(1, 1, 1)
    masked = np.ma.masked_invalid(values)
    image = ax.imshow(masked, cmap="YlOrRd", aspect="auto")
    ax.set_yticks(range(len(rows)), labels)
    ax.set_xticks(range(len(scenes)), scenes)
    for i, v in enumerate(values[:, 0]):
        ax.text(0, i, "-" if not np.isfinite(v) else f"{v:.4f}", ha="center", va="center", fontsize=7)
    ax.set_title("per-class inlier RMSE (m)")
    fig.colorbar(image, ax=ax, fraction=0.08)
    return _save(fig, path)


def _window(xyz: np.ndarray, centre: np.ndarray, half: float) -> np.ndarray:
    return np.all(np.abs(xyz[:, :2] - centre[:2]) <= half, axis=1)


def _renders(result: AnnotationResult, folder: Path, init: np.ndarray | None) -> dict[str, str]:
    """Before/after alignment close-ups and the labelled scan."""
    try:
        from hdgis.render import render_cloud, render_side_by_side
    except ImportError:  # pragma: no cover - render is part of hdgis
        return {}
    out: dict[str, str] = {}
    scan, synth = result.labelled, result.synthetic
    centre = np.median(scan.xyz, axis=0)
    half = 15.0
    before_xyz = synth.xyz if init is None else apply_transform(synth.xyz, init)
    after_xyz = apply_transform(synth.xyz, result.registration.transform)
    s_win = _window(scan.xyz, centre, half)
    s_idx = np.flatnonzero(s_win)[:: max(1, int(s_win.sum() // 400_000))]
    for name, xyz in (("before", before_xyz), ("after", after_xyz)):
        w = np.flatnonzero(_window(xyz, centre, half))
        both = np.vstack([scan.xyz[s_idx], xyz[w]])
        cls = np.concatenate([np.full(len(s_idx), UNKNOWN, np.int16),
                              synth.dims["class_id"][w].astype(np.int16)])
        cloud = PointCloud(both, {"class_id": cls})
        render_cloud(cloud, folder / f"{name}.png", views=("top", "oblique"), width=700,
                     catalog=result.catalog, overwrite=True,
                     title=f"{name} registration: scan (grey) and synthetic cloud (by class), "
                           f"{2 * half:g} m window")
        out[name] = f"{name}.png"
    step = max(1, len(scan) // 3_000_000)
    sub = PointCloud(scan.xyz[::step], {"class_id": scan.dims["class_id"][::step]})
    render_cloud(sub, folder / "labelled.png", width=900, catalog=result.catalog, overwrite=True,
                 title="labelled scan (class_id)")
    out["labelled"] = "labelled.png"
    if "truth" in scan.dims:
        truth = PointCloud(scan.xyz[::step], {"class_id": scan.dims["truth"][::step]})
        render_side_by_side([sub, truth], ["transferred labels", "truth"], folder / "labels_vs_truth.png",
                            view="top", width=700, catalog=result.catalog, overwrite=True)
        out["truth"] = "labels_vs_truth.png"
    return out


def _html(figures: dict, written: dict[str, str]) -> str:
    reg = figures["registration"]
    esc = html.escape
    parts = ["<!doctype html><html><head><meta charset='utf-8'><title>hdgis annotation report</title>",
             "<style>body{font-family:sans-serif;margin:2em;max-width:1200px}"
             "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}"
             "img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}</style></head><body>",
             "<h1>hdgis annotation report</h1>",
             f"<p>{figures['scan_points']:,} scan points, {figures['synthetic_points']:,} synthetic points.</p>",
             "<h2>Registration</h2><table>"]
    for key in ("method", "fitness", "inlier_rmse", "plane_rmse", "max_distance", "iterations",
                "converged", "rotation_deg"):
        value = reg[key]
        parts.append(f"<tr><th>{esc(key)}</th><td>{value:.6g}</td></tr>" if isinstance(value, float)
                     else f"<tr><th>{esc(key)}</th><td>{esc(str(value))}</td></tr>")
    parts.append(f"<tr><th>transform</th><td><code>{esc(reg['composed'])}</code></td></tr></table>")
    for key, caption in (("before", "Before registration"), ("after", "After registration")):
        if key in written:
            parts.append(f"<h3>{caption}</h3><img src='{written[key]}'>")
    if "rmse" in written:
        parts.append(f"<h2>Per-class RMSE</h2><img src='{written['rmse']}'>")
    parts.append("<h2>Labels</h2><table><tr><th>class</th><th>name</th><th>points</th><th>share</th></tr>")
    for row in figures["labels"]:
        parts.append(f"<tr><td>{row['class']}</td><td>{esc(row['name'])}</td><td>{row['points']:,}</td>"
                     f"<td>{row['fraction']:.2%}</td></tr>")
    parts.append("</table>")
    if "labelled" in written:
        parts.append(f"<img src='{written['labelled']}'>")
    if "truth" in written:
        parts.append(f"<img src='{written['truth']}'>")
    ev = figures.get("evaluation")
    if ev:
        parts.append(f"<h2>Evaluation</h2><p>overall accuracy {ev['accuracy']:.4f}, mIoU {ev['miou']:.4f} "
                     "(mapped classes)</p><table><tr><th>id</th><th>class</th><th>precision</th>"
                     "<th>recall</th><th>F1</th><th>IoU</th><th>support</th></tr>")
        for c in ev["classes"]:
            parts.append(f"<tr><td>{c['id']}</td><td>{esc(c['name'])}</td><td>{c['precision']:.4f}</td>"
                         f"<td>{c['recall']:.4f}</td><td>{c['f1']:.4f}</td><td>{c['iou']:.4f}</td>"
                         f"<td>{c['support']:,}</td></tr>")
        parts.append("</table>")
        if "confusion" in written:
            parts.append(f"<img src='{written['confusion']}'>")
    fit = figures.get("intensity_calibration")
    if fit:
        decay = "not estimated" if fit["decay_length_m"] is None else f"{fit['decay_length_m']:.1f} m"
        gains = list(fit["channel_gain"].values())
        parts.append(f"<h2>Intensity calibration</h2><p>{fit['ground_points']:,} ground points; sensor track "
                     f"{esc(fit['track'])}; ground intensity falls by e every {esc(decay)} of distance "
                     f"(range and incidence); channel gains {min(gains):.3f}..{max(gains):.3f}; "
                     f"residual log spread {fit['log_spread']:.3f}.</p>")
    parts.append("<h2>Timings</h2><table>")
    for name, seconds in figures["timings_s"].items():
        parts.append(f"<tr><th>{esc(name)}</th><td>{seconds:.2f} s</td></tr>")
    parts.append("</table><p>Numbers: <a href='figures.json'>figures.json</a></p></body></html>\n")
    return "\n".join(parts)
