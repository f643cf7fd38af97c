"""mapdiff's outputs: a GeoPackage layer of differences for QGIS and an HTML report."""

from __future__ import annotations

import html
from pathlib import Path

from hdgis.mapbuild.diff import THRESHOLDS, MapDiff

__all__ = ["write_diff_gpkg", "diff_html", "DIFF_LAYER"]

DIFF_LAYER = "MapDiff"


def write_diff_gpkg(diff: MapDiff, output: str | Path, crs, overwrite: bool = False) -> Path:
    """Every change as a point (where the element is now; a missing one where the map has it)."""
    import geopandas as gpd
    import pandas as pd
    import pyogrio

    from hdgis._atomic import atomic_output
    from hdgis.xodr import _fsync

    rows = diff.changes + diff.line_changes
    frame = pd.DataFrame([{"Change": r["kind"], "Class": r["cls"], "MapID": r["map_id"], "BuiltID": r["built_id"],
                           "Distance": r["distance"], "FromX": r["from_x"], "FromY": r["from_y"]} for r in rows],
                         columns=["Change", "Class", "MapID", "BuiltID", "Distance", "FromX", "FromY"])
    geoms = gpd.points_from_xy([r["x"] for r in rows], [r["y"] for r in rows], crs=crs)
    with atomic_output(output, overwrite) as tmp:
        pyogrio.write_dataframe(gpd.GeoDataFrame(frame, geometry=geoms, crs=crs), tmp, layer=DIFF_LAYER,
                                driver="GPKG", geometry_type="Point")
        _fsync(tmp)
    return Path(output)


def diff_html(diff: MapDiff, built: str, ref: str) -> str:
    esc = html.escape

    def table(head: list[str], rows: list[list]) -> str:
        cells = "".join("<tr>" + "".join(f"<td>{esc(_fmt(v))}</td>" for v in r) + "</tr>" for r in rows)
        return "<table><tr>" + "".join(f"<th>{esc(h)}</th>" for h in head) + f"</tr>{cells}</table>"

    classes = table(["class", "map", "built", "TP", "FP", "FN", "F1", "position error (m)", "top height error (m)"],
                    [[k, c["map"], c["built"], c["tp"], c["fp"], c["fn"], c["f1"], c["position_error"],
                      c["height_error"]] for k, c in diff.classes.items()])
    areas = table(["class", "map", "built", "matched", "mean IoU", "area IoU"],
                  [[k, a["map"], a["built"], a["matched"], a["mean_iou"], a["area_iou"]] for k, a in diff.areas.items()])
    lines = table(["element"] + [f"P/R @ {t:g} m" for t in THRESHOLDS] + ["Chamfer (m)"],
                  [[k] + [f"{v[f'precision@{t:g}']:.3f} / {v[f'recall@{t:g}']:.3f}" for t in THRESHOLDS]
                   + [v["chamfer"]] for k, v in diff.lines.items()])
    changes = table(["change", "class", "map id", "built id", "x", "y", "distance (m)"],
                    [[r["kind"], r["cls"], r["map_id"], r["built_id"], r["x"], r["y"], r["distance"]]
                     for r in diff.changes + diff.line_changes])
    return ("<!doctype html><meta charset='utf-8'><title>hdgis mapdiff</title>"
            "<style>table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px}</style>"
            f"<h1>hdgis mapdiff</h1><p>built: {esc(built)}<br>map: {esc(ref)}</p>"
            f"<h2>Point-like elements</h2>{classes}<h2>Areas</h2>{areas}<h2>Linear elements</h2>{lines}"
            f"<h2>Changes</h2>{changes}")


def _fmt(v) -> str:
    if isinstance(v, float):
        return "" if v != v else f"{v:.3f}"
    return str(v)
