"""``hdgis info``: summarise a GeoPackage, OpenDRIVE or LAS/LAZ file (like ``rio info``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

from hdgis.cli._options import epsilon_option

EPILOG = """\b
Examples:
  hdgis info map.gpkg
  hdgis info Town03.xodr --layers
  hdgis info scan.laz --json | jq .classification
"""


@click.command(epilog=EPILOG)
@click.argument("path", metavar="FILE", type=click.Path(path_type=Path))
@click.option("--layers", is_flag=True,
              help="OpenDRIVE only: convert the map and count the features of each layer.")
@epsilon_option(help="OpenDRIVE with --layers: sampling tolerance in metres.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def info(path: Path, layers: bool, epsilon: float, as_json: bool) -> None:
    """Summarise FILE (.gpkg, .xodr, .las, .laz).

    GeoPackage: layers, geometry types, feature counts, CRS, bounds.
    OpenDRIVE: header, counts of roads/junctions/objects/signals, geoReference.
    LAS/LAZ: point count, dimensions, CRS, bounds, classification histogram.
    """
    from hdgis.info import describe

    options = {"epsilon": epsilon} if layers else {}
    summary = describe(path, layers=layers, **options)
    if as_json:
        click.echo(json.dumps(summary, indent=2, default=str))
    else:
        click.echo("\n".join(format_summary(summary)))


def _crs_text(crs: dict[str, Any] | None) -> str:
    if not crs:
        return "none"
    if "error" in crs:
        return crs["error"]
    if crs.get("authority"):
        return f"{crs['authority']} ({crs['name']})"
    if crs["name"] != "unknown":
        return crs["name"]
    # A CRS built from a PROJ string has no name: say what it is instead.
    zone = f"UTM {crs['utm_zone']}: " if crs.get("utm_zone") else ""
    return f"{zone}{crs['proj'].replace(' +type=crs', '')}"


def _fmt_bounds(bounds) -> str:
    return "empty" if not bounds else " ".join(f"{v:.3f}" for v in bounds)


def format_summary(summary: dict[str, Any]) -> list[str]:
    """Human-readable lines of a :func:`hdgis.info.describe` result."""
    lines = [f"{summary['path']}: {summary['format']}"]
    kind = summary["format"]
    if kind == "GeoPackage":
        layers = summary["layers"]
        width = max((len(layer["name"]) for layer in layers), default=0)
        gwidth = max((len(layer["geometry_type"] or "-") for layer in layers), default=0)
        crs_texts = {_crs_text(layer["crs"]) for layer in layers}
        shared_crs = len(crs_texts) == 1
        if shared_crs:  # the usual case: say it once, not per layer
            lines.append(f"  CRS: {crs_texts.pop()}")
        for layer in layers:
            crs = "" if shared_crs else f"  CRS {_crs_text(layer['crs'])}"
            lines.append(f"  {layer['name']:<{width}}  {layer['geometry_type'] or '-':<{gwidth}}  "
                         f"{layer['features']:>8d} features{crs}  "
                         f"bounds {_fmt_bounds(layer['bounds'])}")
        if summary.get("tables"):
            lines.append(f"  tables without geometry: {', '.join(summary['tables'])}")
    elif kind == "OpenDRIVE":
        header = summary["header"]
        lines.append(f"  revision {summary['revision']}"
                     + (f", name {header['name']!r}" if header.get("name") else "")
                     + (f", vendor {header['vendor']!r}" if header.get("vendor") else "")
                     + (f", date {header['date']}" if header.get("date") else ""))
        counts = summary["counts"]
        lines.append("  " + ", ".join(f"{n} {what.replace('_', ' ')}" for what, n in counts.items())
                     + f"; {summary['total_road_length_m']:.1f} m of road")
        if summary["planview_geometry"]:
            lines.append("  planView: " + ", ".join(f"{n} {k}" for k, n in
                                                     summary["planview_geometry"].items()))
        lines.append(f"  geoReference: {summary['geo_reference'] or 'none'}")
        lines.append(f"  CRS: {_crs_text(summary['crs'])}")
        if summary["offset"]:
            lines.append("  offset: " + ", ".join(f"{k}={v}" for k, v in summary["offset"].items()))
        for layer in summary.get("layers", []):
            lines.append(f"  layer {layer['name']:<13} {layer['geometry_type'] or '-':<18} "
                         f"{layer['features']:>8d} features")
    else:
        lines.append(f"  LAS {summary['version']}, point format {summary['point_format']}, "
                     f"{summary['points']} points")
        lines.append(f"  dimensions: {', '.join(summary['dimensions'])}")
        lines.append(f"  CRS: {_crs_text(summary['crs'])}")
        lo, hi = summary["bounds"]["min"], summary["bounds"]["max"]
        lines.append("  bounds: " + "  ".join(f"{a:.3f}..{b:.3f}" for a, b in zip(lo, hi)))
        lines.append("  classification:")
        for row in summary["classification"]:
            lines.append(f"    {row['code']:>3d} {row['name']:<20} {row['points']:>10d}")
        if "class_id" in summary:
            lines.append("  class_id (hdgis catalog):")
            for row in summary["class_id"]:
                lines.append(f"    {row['id']:>4d} {row['name']:<20} {row['points']:>10d}")
    return lines
