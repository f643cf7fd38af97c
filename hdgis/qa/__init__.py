"""Map QA: defects of an OpenDRIVE map, each with a check id, a tolerance and the features.

>>> from hdgis.qa import check_map, CHECKS
>>> report = check_map("sample_data/town.xodr")   # doctest: +SKIP
>>> report.errors, sorted(report.counts())        # doctest: +SKIP
(0, [])

Checks (ids in :data:`CHECKS`): planView pieces that do not meet; reference lines and
lane borders that do not meet (gap > 0.01 m) or meet at an angle (kink > 0.001 rad)
across road links, junction connections and lane sections; lanes that overlap their
neighbour (negative width) or have zero width where a link needs width; links to missing
roads, junctions or lanes and links not returned; structure and value ranges of the XML.
The reader's own warnings come as ``reader.warning``.

A GeoPackage input (``xodr2gpkg``'s layers) has no links: it is checked for its layers'
schema and for valid geometries only.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

from hdgis.errors import InputError, XodrWarning
from hdgis.qa.findings import CHECKS, FINDINGS_FIELDS, Finding, QaReport, Tolerances

__all__ = ["check_map", "check_xodr", "write_findings", "CHECKS", "Finding", "QaReport", "Tolerances"]

#: Reader warnings a QA check reports better itself (with its own id): left out.
_COVERED = ("becomes negative", "duplicate road id")


def check_map(path: str | Path, tolerances: Tolerances = Tolerances()) -> QaReport:
    """QA of an ``.xodr`` (all checks) or ``.gpkg`` (schema and geometry validity)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".gpkg":
        from hdgis.qa.gpkg import check_gpkg

        return check_gpkg(path)
    if suffix != ".xodr":
        raise InputError(f"{path}: expected an OpenDRIVE .xodr or a GeoPackage .gpkg")
    return check_xodr(path, tolerances)


def check_xodr(path: str | Path, tolerances: Tolerances = Tolerances()) -> QaReport:
    """Run every check on an OpenDRIVE file."""
    from hdgis.qa.continuity import contact_findings, planview_findings
    from hdgis.qa.geometry import RoadEvaluator
    from hdgis.qa.lanes import width_findings
    from hdgis.qa.links import link_findings
    from hdgis.qa.schema import schema_findings
    from hdgis.qa.topology import read_topology
    from hdgis.xodr.build import _offset_transform
    from hdgis.xodr.model import load_root, parse_xodr

    root = load_root(path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", XodrWarning)
        odr = parse_xodr(path)
    findings = [Finding("reader.warning", "warning", str(w.message)) for w in caught
                if issubclass(w.category, XodrWarning) and not any(k in str(w.message) for k in _COVERED)]
    topo = read_topology(root)
    findings += [Finding(check, CHECKS[check][0], f"{msg} (line {line})") for check, msg, line in topo.problems]
    findings += schema_findings(root)
    ev = RoadEvaluator({road.id: road for road in odr.roads})
    findings += planview_findings(ev, tolerances)
    links, contacts = link_findings(topo, ev)
    findings += links
    findings += contact_findings(ev, contacts, tolerances)
    findings += width_findings(ev, tolerances)
    findings = _georeferenced(findings, _offset_transform(odr.offset))
    stats = {"roads": len(odr.roads), "junctions": len(topo.junction_ids), "contacts": len(contacts),
             "lane_pairs": sum(len(c.lanes) for c in contacts)}
    return QaReport(str(path), findings, crs=_crs(odr), stats=stats)


def _georeferenced(findings: list[Finding], transform) -> list[Finding]:
    """Locations in the map's coordinates (header ``<offset>`` applied, as the layers have it)."""
    import dataclasses

    import numpy as np

    xyz = np.array([[f.x, f.y, 0.0] for f in findings]).reshape(-1, 3)
    xyz = transform(xyz)
    return [dataclasses.replace(f, x=float(p[0]), y=float(p[1])) for f, p in zip(findings, xyz)]


def _crs(odr):
    from hdgis.xodr.build import map_crs

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)  # "no <geoReference>" is reported by the reader
        try:
            return map_crs(odr)
        except InputError:
            return None


def write_findings(report: QaReport, output: str | Path, *, overwrite: bool = False,
                   html: str | Path | None = None) -> Path:
    """The findings as a GeoPackage layer ``QaFinding`` (points; unlocated ones without geometry),
    and optionally the HTML report, each written atomically."""
    import numpy as np
    import shapely

    from hdgis._atomic import atomic_output, check_outputs
    from hdgis.xodr import _gpkg, _gpkg_srs, _fsync

    check_outputs([output, html], overwrite, inputs=[report.path])
    geoms = np.array([shapely.Point(f.x, f.y, 0.0) if math.isfinite(f.x) else None for f in report.findings],
                     dtype=object)
    srs = _gpkg_srs(report.crs)
    blobs, bounds = _gpkg.shapely_blobs(geoms, srs.srs_id, "POINT")
    rows = [f.row() for f in report.findings]
    columns = {name: [r[name] for r in rows] for name in FINDINGS_FIELDS}
    with atomic_output(output, overwrite) as tmp:
        _gpkg.write_gpkg(tmp, [_gpkg.GpkgLayer("QaFinding", "POINT", FINDINGS_FIELDS, columns, blobs, bounds)], srs)
        _fsync(tmp)
    if html is not None:
        with atomic_output(html, overwrite) as tmp:
            tmp.write_text(report.to_html(), encoding="utf-8")
    return Path(output)
