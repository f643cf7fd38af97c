"""QA of a GeoPackage of the six map layers: the layers' schema, and empty or invalid geometries.

A GeoPackage has no links or lane splines, so the continuity checks need the .xodr.
"""

from __future__ import annotations

from pathlib import Path

from hdgis.errors import InputError
from hdgis.qa.findings import Finding, QaReport

__all__ = ["check_gpkg"]


def check_gpkg(path: str | Path) -> QaReport:
    import pyogrio
    import shapely

    from hdgis.xodr.build import FIELDS

    try:
        present = {name for name, _ in pyogrio.list_layers(path)}
    except pyogrio.errors.DataSourceError as error:
        raise InputError(f"{path}: not a GeoPackage ({error})") from None
    findings = []
    for layer, fields in FIELDS.items():
        if layer not in present:
            findings.append(Finding("schema.structure", "error", f"layer {layer} missing"))
            continue
        info = pyogrio.read_info(path, layer=layer)
        missing = [f for f in fields if f not in list(info["fields"])]
        if missing:
            findings.append(Finding("schema.structure", "error", f"layer {layer} lacks field(s) {', '.join(missing)}"))
        if not info["features"]:
            continue
        geoms = pyogrio.read_dataframe(path, layer=layer, columns=[]).geometry.values
        bad = ~shapely.is_valid(geoms) & ~shapely.is_empty(geoms) if layer in ("ReferenceLine", "LaneBorder") \
            else shapely.is_missing(geoms)
        if bad.any():
            findings.append(Finding("schema.value", "error", f"layer {layer}: {int(bad.sum())} missing or invalid "
                                    "geometries", value=float(bad.sum())))
    return QaReport(str(path), findings)
