"""What is in a map or point-cloud file, as a plain dict (``hdgis info``).

:func:`describe` reads only what it needs: a GeoPackage's layer metadata, an
OpenDRIVE file's XML tree (not its geometry, unless ``layers=True``), a LAS/LAZ
header plus the classification dimension. The result is JSON-serialisable.
"""

from __future__ import annotations

from collections import Counter
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from hdgis.errors import InputError

__all__ = ["describe"]

#: Names of the ASPRS standard classes (LAS 1.4 R15, table 17), for codes no catalog names.
ASPRS_NAMES = {
    0: "never classified", 1: "unassigned", 2: "ground", 3: "low vegetation",
    4: "medium vegetation", 5: "high vegetation", 6: "building", 7: "low point",
    8: "reserved", 9: "water", 10: "rail", 11: "road surface", 12: "reserved",
    13: "wire guard", 14: "wire conductor", 15: "transmission tower",
    16: "wire connector", 17: "bridge deck", 18: "high noise", 19: "overhead structure",
    20: "ignored ground", 21: "snow", 22: "temporal exclusion",
}


def describe(path: str | Path, *, layers: bool = False, **xodr_options) -> dict[str, Any]:
    """A summary of a ``.gpkg``, ``.xodr`` or ``.las``/``.laz`` file.

    Parameters
    ----------
    path
        The file; its kind is chosen by suffix.
    layers
        For OpenDRIVE: also convert the map and count the features per layer
        (costs a full conversion).
    **xodr_options
        Passed to :func:`hdgis.xodr.read_xodr` when ``layers`` is set.

    Returns
    -------
    dict
        ``{"path", "format", ...}``; see :func:`describe_gpkg`,
        :func:`describe_xodr` and :func:`describe_las` for the keys.
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        raise InputError(f"{path}: is a directory")
    suffix = path.suffix.lower()
    if suffix == ".gpkg":
        return describe_gpkg(path)
    if suffix == ".xodr":
        return describe_xodr(path, layers=layers, **xodr_options)
    if suffix in (".las", ".laz"):
        return describe_las(path)
    raise InputError(f"{path}: unknown kind of file {suffix or '(no suffix)'!r}; "
                     "expected .gpkg, .xodr, .las or .laz")


def _crs_summary(crs) -> dict[str, Any] | None:
    if crs is None:
        return None
    import pyproj

    crs = pyproj.CRS.from_user_input(crs)
    epsg = crs.to_epsg(min_confidence=70)
    with warnings.catch_warnings():  # to_proj4 warns that PROJ strings lose information
        warnings.simplefilter("ignore", UserWarning)
        proj = crs.to_proj4()
    return {"name": crs.name, "epsg": epsg, "authority": f"EPSG:{epsg}" if epsg else None,
            "utm_zone": crs.utm_zone, "proj": proj, "wkt": crs.to_wkt()}


def _bounds(values) -> list[float] | None:
    if values is None:
        return None
    values = [float(v) for v in values]
    return None if not all(np.isfinite(values)) else values


def describe_gpkg(path: Path) -> dict[str, Any]:
    """Layers of a GeoPackage: geometry type, feature count, CRS, bounds (xmin, ymin, xmax, ymax)."""
    import pyogrio

    try:
        listed = pyogrio.list_layers(path)
    except Exception as error:  # pyogrio's DataSourceError family
        raise InputError(f"{path}: not a readable GeoPackage: {error}") from None
    out_layers, tables = [], []
    for name, geometry_type in listed:
        if geometry_type is None:  # attribute tables such as QGIS' layer_styles
            tables.append(str(name))
            continue
        info = pyogrio.read_info(path, layer=name, force_total_bounds=True)
        out_layers.append({
            "name": str(name),
            "geometry_type": None if geometry_type is None else str(geometry_type),
            "features": int(info["features"]),
            "fields": {str(f): str(t) for f, t in zip(info["fields"], info["dtypes"])},
            "crs": _crs_summary(info["crs"]),
            "bounds": _bounds(info.get("total_bounds")),
        })
    return {"path": str(path), "format": "GeoPackage", "layers": out_layers, "tables": tables}


def describe_xodr(path: Path, *, layers: bool = False, **xodr_options) -> dict[str, Any]:
    """Header, element counts, geoReference (and, with ``layers``, per-layer feature counts)."""
    from hdgis.xodr.xml import load_xml

    root = load_xml(path)
    header = root.find("header")
    header_attrs = dict(header.attrib) if header is not None else {}
    geo = header.find("geoReference") if header is not None else None
    geo_text = (geo.text or "").strip() if geo is not None else None
    offset = header.find("offset") if header is not None else None
    roads = root.findall("road")
    counts = {
        "roads": len(roads),
        "junctions": len(root.findall("junction")),
        "objects": sum(len(r.findall("objects/object")) for r in roads),
        "signals": sum(len(r.findall("signals/signal")) for r in roads),
        "lane_sections": sum(len(r.findall("lanes/laneSection")) for r in roads),
    }
    length = 0.0
    for road in roads:
        try:
            length += float(road.get("length", "nan"))
        except ValueError:
            pass
    geometry_kinds = Counter(child.tag for road in roads
                             for geometry in road.iterfind("planView/geometry")
                             for child in geometry)
    out: dict[str, Any] = {
        "path": str(path), "format": "OpenDRIVE",
        "header": header_attrs,
        "revision": f"{header_attrs.get('revMajor', '?')}.{header_attrs.get('revMinor', '?')}",
        "geo_reference": geo_text or None,
        "crs": _xodr_crs(geo_text, path),
        "offset": dict(offset.attrib) if offset is not None else None,
        "counts": counts,
        "total_road_length_m": round(length, 3),
        "planview_geometry": dict(sorted(geometry_kinds.items())),
    }
    if layers:
        from hdgis.xodr import read_xodr

        frames = read_xodr(path, **xodr_options)
        out["layers"] = [{"name": name, "features": int(len(frame)),
                          "geometry_type": _geometry_type(frame)} for name, frame in frames.items()]
    return out


def _xodr_crs(text: str | None, path: Path) -> dict[str, Any] | None:
    if not text:
        return None
    import pyproj

    from hdgis.crs import refuse_unsafe

    refuse_unsafe(text, f"{path}: <geoReference>")
    try:
        return _crs_summary(pyproj.CRS.from_user_input(text))
    except pyproj.exceptions.CRSError as error:
        return {"error": f"not a CRS PROJ understands: {error}"}


def _geometry_type(frame) -> str | None:
    kinds = sorted(set(frame.geometry.geom_type.dropna())) if len(frame) else []
    has_z = bool(frame.geometry.has_z.any()) if len(frame) else False
    return " / ".join(f"{k} Z" if has_z else k for k in kinds) or None


def describe_las(path: Path) -> dict[str, Any]:
    """Point count, dimensions, CRS, bounds and the classification histogram with class names."""
    import laspy

    from hdgis.lasio import header_crs, las_errors

    with las_errors(path), laspy.open(path) as reader:
        header = reader.header
        crs = header_crs(header)
        names = _lookup_names(header)
        classification: Counter = Counter()
        class_ids: Counter = Counter()
        extra = set(header.point_format.extra_dimension_names)
        for chunk in reader.chunk_iterator(2_000_000):
            values, counts = np.unique(np.asarray(chunk.classification), return_counts=True)
            classification.update(dict(zip(values.tolist(), counts.tolist())))
            if "class_id" in extra:
                values, counts = np.unique(np.asarray(chunk["class_id"]), return_counts=True)
                class_ids.update(dict(zip(values.tolist(), counts.tolist())))
    from hdgis.catalog import load_catalog

    catalog = load_catalog()
    catalog_asprs = catalog.lookup_table()
    out: dict[str, Any] = {
        "path": str(path), "format": "LAZ" if path.suffix.lower() == ".laz" else "LAS",
        "version": str(header.version),
        "point_format": int(header.point_format.id),
        "points": int(header.point_count),
        "dimensions": list(header.point_format.dimension_names),
        "extra_dimensions": sorted(extra),
        "crs": _crs_summary(crs),
        "bounds": {"min": [float(v) for v in header.mins], "max": [float(v) for v in header.maxs]},
        "scales": [float(v) for v in header.scales],
        "offsets": [float(v) for v in header.offsets],
        "classification": [
            {"code": int(code), "name": names.get(code) or catalog_asprs.get(code)
             or ASPRS_NAMES.get(code, "user-defined"), "points": int(n)}
            for code, n in sorted(classification.items())],
    }
    if class_ids:
        out["class_id"] = [
            {"id": int(i), "name": catalog.by_id[i].name if i in catalog.by_id else "(not in catalog)",
             "points": int(n)} for i, n in sorted(class_ids.items())]
    return out


def _lookup_names(header) -> dict[int, str]:
    """Class names from the file's own classification lookup VLR, if it has one."""
    import laspy

    for vlr in header.vlrs:
        if isinstance(vlr, laspy.vlrs.known.ClassificationLookupVlr):
            try:
                return {int(code): str(name) for code, name in vlr.lookups.items()}
            except AttributeError:
                return {}
    return {}
