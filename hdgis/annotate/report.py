"""The annotation report: figures.json, PNGs, the class raster and an index.html.

:func:`write_report` writes the figures as JSON, a confusion-matrix PNG, the per-class
RMSE heatmap (thesis Figure 5.19), before/after renders of the alignment, a render of
the labelled scan, the labels as a class raster (``labels.tif``, :mod:`hdgis.rasterize`)
and an ``index.html`` that shows them.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hdgis.catalog import UNKNOWN
from hdgis.errors import OutputError
from hdgis.lasio import PointCloud
from hdgis.register import apply_transform
from hdgis.render.figure import plain_text

if TYPE_CHECKING:
    from hdgis.annotate import AnnotationResult

#: Every file :func:`write_report` may write into its folder (the CLI refuses a report
#: folder where one of them would replace an input).
REPORT_FILES = ("figures.json", "confusion.png", "rmse_heatmap.png", "before.png", "after.png",
                "labelled.png", "labels_vs_truth.png", "labels.tif", "labels.qml", "index.html")
#: Cell (m) of the report's class raster.
RASTER_CELL = 0.5


def at_centre(transform: np.ndarray, centre: np.ndarray) -> dict:
    """A map -> scan transform as an analyst reads it: the shift and rotation at ``centre``.

    The absolute matrix of a UTM-sized scene carries a translation of kilometres (a
    1 degree yaw about the CRS origin); what matters is how far the map moves at the
    scan's centre, and how it turns.

    >>> yaw = np.radians(1.0); c = np.array([600000.0, 5790000.0, 40.0])
    >>> rz = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    >>> t = np.eye(4); t[:3, :3] = rz; t[:3, 3] = c + [0.3, -0.2, 0.05] - rz @ c
    >>> figures = at_centre(t, c)
    >>> [round(v, 6) for v in figures["shift_m"]], round(figures["yaw_deg"], 6)
    ([0.3, -0.2, 0.05], 1.0)
    """
    from hdgis.register import rotation_angle_deg

    transform = np.asarray(transform, np.float64)
    shift = (transform @ np.append(centre, 1.0))[:3] - centre  # how far the map moves there
    r = transform[:3, :3]
    return {"centre": [float(v) for v in centre], "shift_m": [float(v) for v in shift],
            "horizontal_shift_m": float(np.hypot(shift[0], shift[1])),
            "yaw_deg": float(np.degrees(np.arctan2(r[1, 0], r[0, 0]))),
            "pitch_deg": float(np.degrees(-np.arcsin(np.clip(r[2, 0], -1, 1)))),
            "roll_deg": float(np.degrees(np.arctan2(r[2, 1], r[2, 2]))),
            "rotation_deg": rotation_angle_deg(transform)}


def truth_error(estimate: np.ndarray, truth: np.ndarray, xyz: np.ndarray) -> dict:
    """How far the estimated map -> scan transform lands the map from where ``truth`` does.

    At the scan's centre and at the worst corner of its bounding box (m), and the
    angle (degrees) of the residual rotation.
    """
    from hdgis.register import rotation_angle_deg

    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    points = np.vstack([np.median(xyz, axis=0), corners])
    source = np.linalg.solve(estimate, np.column_stack([points, np.ones(len(points))]).T)
    error = (np.asarray(truth) @ source).T[:, :3] - points  # where truth puts them - where they landed
    return {"at_centre_m": [float(v) for v in error[0]],
            "at_centre_norm_m": float(np.linalg.norm(error[0])),
            "max_over_extent_m": float(np.linalg.norm(error, axis=1).max()),
            "rotation_deg": rotation_angle_deg(np.linalg.solve(truth, estimate))}


def gates(result: AnnotationResult) -> list[dict]:
    """The checks that decide whether the labels are written, with their figures."""
    from hdgis.register.icp import MIN_HORIZONTAL

    reg = result.registration
    minimum = (result.provenance.get("parameters", {}).get("registration", {}).get("min_fitness"))
    rows = [{"gate": "converged", "value": bool(reg.converged), "threshold": True,
             "passed": bool(reg.converged)},
            {"gate": "fitness within the scan's footprint (min_fitness)", "value": reg.overlap_fitness,
             "threshold": minimum, "passed": minimum is None or reg.overlap_fitness >= minimum,
             "points": reg.overlap_points}]
    refinement = reg.stages[-1] if reg.stages and reg.stages[-1].get("kind", "").startswith("robust") else None
    if refinement is not None:
        value = max(refinement["structure_inliers"], refinement["mark_pairs"])
        rows.append({"gate": "horizontal constraint (structure inliers or mark pairs)", "value": value,
                     "threshold": MIN_HORIZONTAL, "passed": value >= MIN_HORIZONTAL})
    return rows


def report_figures(result: AnnotationResult, truth_transform: np.ndarray | None = None) -> dict:
    """figures.json: :meth:`AnnotationResult.figures` plus the readable registration,
    the gates and, given the true transform, the registration's error against it."""
    figures = result.figures()
    centre = np.median(result.labelled.xyz, axis=0)
    figures["registration_at_centre"] = at_centre(result.registration.transform, centre)
    figures["gates"] = gates(result)
    if truth_transform is not None:
        figures["truth_error"] = truth_error(result.registration.transform, truth_transform,
                                             result.labelled.xyz)
    return figures


def write_report(result: AnnotationResult, folder: str | Path, overwrite: bool = False,
                 init: np.ndarray | None = None, truth_transform: np.ndarray | None = None) -> Path:
    """Write the report folder: figures.json, PNGs, labels.tif and index.html (atomically per file).

    ``truth_transform``: the true map -> scan transform (a simulated scan's), to report
    the registration's error against it.
    """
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
    figures = report_figures(result, truth_transform)
    written: dict[str, str] = {}
    with atomic_output(folder / "figures.json", True) as tmp:
        tmp.write_text(json.dumps(figures, indent=1, default=_json) + "\n", "utf-8")
    written["figures"] = "figures.json"
    if result.evaluation is not None:
        written["confusion"] = _confusion_png(result, folder / "confusion.png").name
    if result.per_class:
        written["rmse"] = _rmse_heatmap(result.per_class, folder / "rmse_heatmap.png").name
    written.update(_renders(result, folder, init))
    written["raster"] = _class_raster(result, folder / "labels.tif").name
    with atomic_output(folder / "index.html", True) as tmp:
        tmp.write_text(_html(figures, written), "utf-8")
    return folder / "index.html"


def _class_raster(result: AnnotationResult, path: Path) -> Path:
    """The labels as a COG class raster with the catalog's palette (and its QGIS style)."""
    from hdgis.rasterize import grid_cloud, write_rasters

    labels = PointCloud(result.labelled.xyz, {"class_id": result.labelled.dims["class_id"]},
                        result.labelled.crs)
    grids = grid_cloud(labels, cell=RASTER_CELL, catalog=result.catalog)
    return write_rasters(grids, path, result.catalog, overwrite=True, products=())["class"]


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
    parts += _registration_html(figures)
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
    if "raster" in written:
        parts.append(f"<p>The labels as a raster: <a href='{written['raster']}'>{written['raster']}</a> "
                     f"(Cloud-Optimised GeoTIFF, majority ASPRS code per {RASTER_CELL:g} m cell, the "
                     "catalog's colours; QGIS opens it styled).</p>")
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
        parts += _confusion_counts_html(ev)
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
    parts.append("</table>")
    parts += _provenance_html(figures.get("provenance") or {})
    parts.append("<p>Numbers: <a href='figures.json'>figures.json</a></p></body></html>\n")
    return "\n".join(parts)


def _rows(pairs) -> list[str]:
    esc = html.escape
    return [f"<tr><th>{esc(str(k))}</th><td>{esc(v if isinstance(v, str) else json.dumps(v, default=str))}</td></tr>"
            for k, v in pairs]


def _registration_html(figures: dict) -> list[str]:
    at = figures["registration_at_centre"]
    dx, dy, dz = at["shift_m"]
    parts = ["<h3>At the scan's centre</h3><table>",
             *_rows([("centre", " ".join(f"{v:.3f}" for v in at["centre"])),
                     ("shift (x, y, z)", f"{dx:+.3f} {dy:+.3f} {dz:+.3f} m "
                                         f"({at['horizontal_shift_m']:.3f} m horizontally)"),
                     ("rotation", f"yaw {at['yaw_deg']:+.4f}, pitch {at['pitch_deg']:+.4f}, "
                                  f"roll {at['roll_deg']:+.4f} deg ({at['rotation_deg']:.4f} deg in all)")]),
             "</table><h3>Gates</h3><table><tr><th>gate</th><th>value</th><th>threshold</th><th>passed</th></tr>"]
    for gate in figures["gates"]:
        value = f"{gate['value']:.4f}" if isinstance(gate["value"], float) else str(gate["value"])
        parts.append(f"<tr><td>{html.escape(gate['gate'])}</td><td>{value}</td>"
                     f"<td>{html.escape(str(gate['threshold']))}</td><td>{'yes' if gate['passed'] else 'no'}</td></tr>")
    parts.append("</table>")
    error = figures.get("truth_error")
    if error:
        ex, ey, ez = error["at_centre_m"]
        parts += ["<h3>Error against the true transform</h3><table>",
                  *_rows([("at the centre", f"{ex:+.4f} {ey:+.4f} {ez:+.4f} m ({error['at_centre_norm_m']:.4f} m)"),
                          ("worst corner of the scan's extent", f"{error['max_over_extent_m']:.4f} m"),
                          ("rotation", f"{error['rotation_deg']:.5f} deg")]), "</table>"]
    return parts


def _confusion_counts_html(ev: dict) -> list[str]:
    """The confusion matrix in points: truth down, labels across."""
    esc = html.escape
    names = [f"{i} {n}" for i, n in zip(ev["labels"], ev["names"])]
    parts = ["<h3>Confusion matrix (points; rows truth, columns labels)</h3><table><tr><th></th>",
             *(f"<th>{esc(n)}</th>" for n in names), "</tr>"]
    for name, row in zip(names, ev["confusion"]):
        parts.append(f"<tr><th>{esc(name)}</th>" + "".join(f"<td>{v:,}</td>" for v in row) + "</tr>")
    parts.append("</table>")
    return parts


def _provenance_html(provenance: dict) -> list[str]:
    if not provenance:
        return []
    crs = provenance.get("crs") or {}
    inputs = provenance.get("inputs", {})
    return ["<h2>Provenance</h2><table>",
            *_rows([("hdgis", provenance.get("hdgis_version", "")), ("created (UTC)", provenance.get("created_utc", "")),
                    ("map", inputs.get("map", "")), ("scan", f"{inputs.get('scan', '')} ({inputs.get('scan_points', 0):,} points)"),
                    ("class catalog", inputs.get("catalog", "")),
                    ("CRS", f"{crs.get('name', 'none')} (EPSG:{crs.get('epsg')})" if crs else "none"),
                    ("parameters", provenance.get("parameters", {}))]),
            "</table>"]
