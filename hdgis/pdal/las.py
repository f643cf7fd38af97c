"""readers.las / writers.las with PDAL's options, defaults and metadata keys.

The reader keeps every dimension laspy finds (point-format dims and extra
bytes) and remembers the header so that ``writers.las`` can ``forward`` it.
The writer follows PDAL's rules: scale 0.01 and offset 0 unless told (or
forwarded), ``auto`` for either, LAS 1.4 point format 7 by default, and
dimensions outside the point format dropped unless ``extra_dims`` names them
(or is ``all``). Files are written atomically through :mod:`hdgis._atomic`.
"""

from __future__ import annotations

import base64
import datetime as _dt
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import laspy
import numpy as np
import pyproj

from hdgis import __version__
from hdgis._budget import check_memory
from hdgis.crs import with_epsg
from hdgis.errors import InputError, PipelineError
from hdgis.lasio import (PointCloud, check_coordinates, check_fits, header_crs, las_errors,
                         write_las_data)
from hdgis.pdal.dims import PDAL_TYPES, pdal_name, resolve

#: Header fields ``forward`` can name, and its group names.
HEADER_FIELDS = ("major_version", "minor_version", "dataformat_id", "filesource_id",
                 "global_encoding", "project_id", "system_id", "software_id",
                 "creation_doy", "creation_year")
SCALE_FIELDS = ("scale_x", "scale_y", "scale_z")
OFFSET_FIELDS = ("offset_x", "offset_y", "offset_z")
FORWARD_GROUPS = {"header": HEADER_FIELDS, "scale": SCALE_FIELDS, "offset": OFFSET_FIELDS,
                  "all": HEADER_FIELDS + SCALE_FIELDS + OFFSET_FIELDS + ("vlr",),
                  "vlr": ("vlr",)}
FORWARD_NAMES = set(HEADER_FIELDS + SCALE_FIELDS + OFFSET_FIELDS) | set(FORWARD_GROUPS)

#: VLRs PDAL rebuilds itself and therefore never forwards.
_NOT_FORWARDED_USERS = {"LASF_Projection", "liblas", "laszip encoded"}


@dataclass
class View:
    """A PDAL point view: the points, plus the LAS headers they were read from."""

    cloud: PointCloud
    headers: list[dict] = field(default_factory=list)


def read_las(path: str | Path, *, start: int = 0, count: int | None = None,
             srs: pyproj.CRS | None = None, default_srs: pyproj.CRS | None = None,
             nosrs: bool = False) -> tuple[View, dict]:
    """Read a LAS/LAZ file as a :class:`View` and PDAL's ``readers.las`` metadata."""
    path = Path(path)
    with las_errors(path) as needed:
        check_memory(needed, f"readers.las {path}: reading its points")
        las = laspy.read(path)
    header = las.header
    stop = len(las.points) if count is None else min(len(las.points), start + count)
    window = slice(start, stop)
    xyz = np.column_stack([np.asarray(las.x)[window], np.asarray(las.y)[window],
                           np.asarray(las.z)[window]])
    dims = {name: np.array(las[name])[window] for name in las.point_format.dimension_names
            if name not in ("X", "Y", "Z", "scan_angle", "scan_angle_rank")}
    dims["scan_angle"] = scan_angle_degrees(las)[window]
    file_crs = None if nosrs else header_crs(header)
    crs = srs if srs is not None else (file_crs if file_crs is not None else default_srs)
    info = _header_info(header)
    wkt = crs.to_wkt() if crs is not None else ""
    metadata = {key: info[key] for key in info if key != "vlrs"}
    metadata.update({
        "count": int(len(xyz)), "copc": False,
        "compressed": path.suffix.lower() == ".laz",
        "dataoffset": int(header.offset_to_point_data),
        "global_encoding_base64": base64.b64encode(
            int(header.global_encoding.value).to_bytes(2, "little")).decode("ascii"),
        "point_length": int(header.point_format.size),
        "header_size": 375 if header.version.minor >= 4 else 227,
        "spatialreference": wkt, "comp_spatialreference": wkt,
        "srs": srs_metadata(crs),
    })
    if len(xyz):
        # as PDAL prints them: 15 significant digits (12.043, not 12.043000000000001)
        lo, hi = xyz.min(axis=0), xyz.max(axis=0)
        metadata.update({f"{end}{axis}": float(f"{value:.15g}")
                         for end, values in (("min", lo), ("max", hi))
                         for axis, value in zip("xyz", values)})
    return View(PointCloud(xyz, dims, crs), [info]), metadata


#: LAS point formats 6-10 store the scan angle in steps of 0.006 degrees (LAS 1.4 R15).
SCAN_ANGLE_STEP = 0.006


def scan_angle_degrees(las: laspy.LasData) -> np.ndarray:
    """ScanAngleRank as PDAL reads it: float degrees, whatever the point format stores.

    Formats 6-10 keep a 0.006-degree int16 (``scan_angle``), formats 0-5 whole
    degrees (``scan_angle_rank``); ``WHERE ScanAngleRank > 90`` means degrees in both.
    """
    if "scan_angle" in las.point_format.dimension_names:
        return (np.asarray(las["scan_angle"], np.float64) * SCAN_ANGLE_STEP).astype(np.float32)
    return np.asarray(las["scan_angle_rank"], np.float32)


def write_scan_angle(las: laspy.LasData, degrees: np.ndarray) -> None:
    """Store ScanAngleRank degrees in the point format's own field and unit, rounded and clamped."""
    if "scan_angle" in las.point_format.dimension_names:
        las["scan_angle"] = pdal_cast(np.asarray(degrees, np.float64) / SCAN_ANGLE_STEP, np.int16)
    else:
        las["scan_angle_rank"] = pdal_cast(np.asarray(degrees, np.float64), np.int8)


def srs_metadata(crs: pyproj.CRS | None) -> dict:
    """The ``srs`` node of PDAL's reader metadata, with PDAL's keys (empty without a CRS)."""
    if crs is None:
        return {"compoundwkt": "", "horizontal": "", "isgeocentric": False, "isgeographic": False,
                "json": {}, "prettycompoundwkt": "", "prettywkt": "", "proj4": "",
                "units": {"horizontal": "unknown", "vertical": ""}, "vertical": "", "wkt": ""}
    parts = crs.sub_crs_list or [crs]
    horizontal = next((c for c in parts if not c.is_vertical), parts[0])
    vertical = next((c for c in parts if c.is_vertical), None)

    def unit(c: pyproj.CRS | None) -> str:
        return c.axis_info[0].unit_name if c is not None and c.axis_info else ""

    return {"compoundwkt": crs.to_wkt(), "horizontal": horizontal.to_wkt(),
            "isgeocentric": bool(crs.is_geocentric), "isgeographic": bool(crs.is_geographic),
            "json": crs.to_json_dict(), "prettycompoundwkt": crs.to_wkt(pretty=True),
            "prettywkt": horizontal.to_wkt(pretty=True), "proj4": _proj4(crs),
            "units": {"horizontal": unit(horizontal), "vertical": unit(vertical)},
            "vertical": vertical.to_wkt() if vertical is not None else "", "wkt": crs.to_wkt()}


def _proj4(crs: pyproj.CRS | None) -> str:
    if crs is None:
        return ""
    with warnings.catch_warnings():  # PROJ strings are lossy; PDAL reports one anyway
        warnings.simplefilter("ignore")
        return crs.to_proj4() or ""


def header_info(path: str | Path) -> dict:
    """The forwardable header fields of a LAS file, reading only its header."""
    with las_errors(path), laspy.open(path) as reader:
        return _header_info(reader.header)


def _header_info(header) -> dict:
    date = header.creation_date
    return {
        "major_version": int(header.version.major), "minor_version": int(header.version.minor),
        "dataformat_id": int(header.point_format.id), "filesource_id": int(header.file_source_id),
        "global_encoding": int(header.global_encoding.value),
        "project_id": str(header.uuid), "system_id": header.system_identifier.rstrip("\0"),
        "software_id": header.generating_software.rstrip("\0"),
        "creation_doy": int(date.timetuple().tm_yday) if date else 0,
        "creation_year": int(date.year) if date else 0,
        "scale_x": float(header.scales[0]), "scale_y": float(header.scales[1]),
        "scale_z": float(header.scales[2]),
        "offset_x": float(header.offsets[0]), "offset_y": float(header.offsets[1]),
        "offset_z": float(header.offsets[2]),
        "vlrs": [v for v in header.vlrs if _forwardable(v)],
    }


def _forwardable(vlr) -> bool:
    user = getattr(vlr, "user_id", "")
    if user in _NOT_FORWARDED_USERS:
        return False
    if user == "LASF_Spec" and getattr(vlr, "record_id", 0) not in (0, 3):
        return False
    return True


def parse_extra_dims(value: str | list | tuple) -> str | dict[str, np.dtype]:
    """``"all"`` or ``{name: dtype}`` from PDAL's ``"Name=type, ..."`` (or a list)."""
    items = value if isinstance(value, (list, tuple)) else str(value).split(",")
    items = [str(item).strip() for item in items if str(item).strip()]
    if len(items) == 1 and items[0].lower() == "all":
        return "all"
    result: dict[str, np.dtype] = {}
    for item in items:
        name, sep, type_name = item.partition("=")
        if not sep or type_name.strip().lower() not in PDAL_TYPES:
            raise PipelineError(f"writers.las: extra_dims entry {item!r} is not 'Name=type' "
                                f"with type one of {', '.join(sorted(set(PDAL_TYPES)))}")
        result[name.strip()] = PDAL_TYPES[type_name.strip().lower()]
    return result


def parse_forward(value: str | list | tuple) -> set[str]:
    """The header fields ``forward`` names, groups expanded."""
    items = value if isinstance(value, (list, tuple)) else str(value).split(",")
    fields: set[str] = set()
    for item in (str(i).strip().lower() for i in items):
        if not item:
            continue
        if item not in FORWARD_NAMES:
            raise PipelineError(f"writers.las: cannot forward {item!r}; expected one of "
                                f"{', '.join(sorted(FORWARD_NAMES))}")
        fields.update(FORWARD_GROUPS.get(item, (item,)))
    return fields


def _forwarded(headers: list[dict], fields: set[str]) -> dict:
    """Header values every source agrees on (PDAL drops disagreeing ones)."""
    out: dict = {}
    for name in fields - {"vlr"}:
        values = {repr(h.get(name)) for h in headers}
        if headers and len(values) == 1:
            out[name] = headers[0][name]
    if "vlr" in fields:
        out["vlrs"] = [v for h in headers for v in h.get("vlrs", [])]
    return out


def write_las(path: str | Path, views: list[View], options: dict, overwrite: bool,
              headers: list[dict] | None = None) -> dict:
    """Write ``views`` (merged into one file) following ``writers.las`` options.

    ``headers`` are the LAS headers ``forward`` draws on; PDAL shares them
    across the whole pipeline (every readers.las), the default here is the
    headers the views were read from.
    """
    path = Path(path)
    cloud = merge_clouds([v.cloud for v in views])
    if headers is None:
        headers = [h for view in views for h in view.headers]
    forwarded = _forwarded(headers, options.get("forward", set()))

    def pick(name, default):
        value = options.get(name)
        return value if value is not None else forwarded.get(name, default)

    minor = int(pick("minor_version", 4))
    fmt = pick("dataformat_id", None)
    if fmt is None:
        fmt = 7 if minor >= 4 else 3
    fmt = int(fmt)
    if fmt >= 6 and minor < 4:
        raise PipelineError(f"writers.las {path}: point format {fmt} needs minor_version 4")
    header = laspy.LasHeader(point_format=fmt, version=f"1.{minor}")
    standard = set(header.point_format.dimension_names)
    extra = options.get("extra_dims")
    extra_types: dict[str, np.dtype] = {}
    if extra == "all":
        extra_types = {n: v.dtype for n, v in cloud.dims.items() if n not in standard}
    elif extra:
        for name, dtype in extra.items():
            key = resolve(name, cloud.dims)
            if key not in cloud.dims:
                raise PipelineError(f"writers.las {path}: extra_dims names {name!r}, which the "
                                    f"points do not have (they have {', '.join(map(pdal_name, cloud.dims))})")
            if key not in standard:
                extra_types[key] = dtype
    for name, dtype in extra_types.items():
        if dtype == np.bool_:
            dtype = np.dtype("u1")
        header.add_extra_dim(laspy.ExtraBytesParams(name=name, type=dtype))
    scales, offsets = [], []
    lo = cloud.xyz.min(axis=0) if len(cloud) else np.zeros(3)
    hi = cloud.xyz.max(axis=0) if len(cloud) else np.zeros(3)
    for axis, letter in enumerate("xyz"):
        offset = pick(f"offset_{letter}", 0.0)
        offset = float(lo[axis]) if offset == "auto" else float(offset)
        scale = pick(f"scale_{letter}", 0.01)
        if scale == "auto":
            span = max(abs(hi[axis] - offset), abs(lo[axis] - offset))
            scale = span / 2147483647.0 if span > 0 else 1.0
        scales.append(float(scale))
        offsets.append(offset)
    header.scales = np.array(scales)
    header.offsets = np.array(offsets)
    try:
        check_coordinates(path, cloud.xyz, scales, offsets)
    except InputError as error:
        raise PipelineError(f"writers.las {error} (scale_*/offset_* or 'auto')") from None
    header.file_source_id = int(pick("filesource_id", 0))
    header.global_encoding.value = int(pick("global_encoding", 0))
    if minor >= 4:  # PDAL writes LAS 1.4's CRS as WKT and says so, forwarded encoding or not
        header.global_encoding.wkt = True
    header.system_identifier = str(pick("system_id", "hdgis"))[:32]
    header.generating_software = str(pick("software_id", f"hdgis {__version__}"))[:32]
    project_id = pick("project_id", None)
    if project_id:
        import uuid
        header.uuid = uuid.UUID(str(project_id))
    year, doy = pick("creation_year", None), pick("creation_doy", None)
    if year and doy:
        header.creation_date = _dt.date(int(year), 1, 1) + _dt.timedelta(days=int(doy) - 1)
    else:
        header.creation_date = _dt.date.today()
    crs = options.get("a_srs") or cloud.crs
    if crs is not None:
        header.add_crs(with_epsg(crs), keep_compatibility=minor < 4)
    for vlr in forwarded.get("vlrs", []):
        header.vlrs.append(vlr)
    las = laspy.LasData(header)
    las.x, las.y, las.z = cloud.xyz[:, 0], cloud.xyz[:, 1], cloud.xyz[:, 2]
    for name, values in cloud.dims.items():
        if name == "scan_angle":  # degrees, as PDAL holds ScanAngleRank
            write_scan_angle(las, values)
        elif name in standard:
            try:
                las[name] = pdal_cast(values, las[name].dtype)
            except OverflowError as error:
                raise PipelineError(f"writers.las {path}: {pdal_name(name)} does not fit point format "
                                    f"{fmt} ({error}); write LAS 1.4 with dataformat_id 6-8") from None
        elif name in extra_types:
            dtype = extra_types[name] if extra_types[name] != np.bool_ else np.dtype("u1")
            try:
                check_fits(path, pdal_name(name), values, dtype)
            except InputError as error:
                raise PipelineError(f"writers.las {error}") from None
            las[name] = values.astype(dtype)
    compress = path.suffix.lower() == ".laz" or options.get("compression") in (True, "true", "lazperf", "laszip")
    write_las_data(path, las, overwrite, compress)
    return {"filename": [str(path)]}


def pdal_cast(values: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """Cast to a LAS field's type, rounding and clamping like PDAL's numeric cast.

    Shared by ``writers.las`` and the filters that assign dimensions, so that a
    value too large for its field is clamped the same way wherever it is written.

    >>> pdal_cast(np.array([-3.0, 2.5, 300.0]), np.uint8).tolist()
    [0, 2, 255]
    """
    dtype = np.dtype(dtype)
    if dtype.kind in "iu" and values.dtype.kind == "f":
        info = np.iinfo(dtype)
        return np.clip(np.round(values), info.min, info.max).astype(dtype)
    if dtype.kind in "iu" and values.dtype.kind in "iu":
        info = np.iinfo(dtype)
        return np.clip(values, info.min, info.max).astype(dtype)
    return values.astype(dtype)


def merge_clouds(clouds: list[PointCloud]) -> PointCloud:
    """Concatenate clouds; a dimension missing from some gets zeros there (as PDAL)."""
    if len(clouds) == 1:
        return clouds[0]
    names: dict[str, np.dtype] = {}
    for cloud in clouds:
        for name, values in cloud.dims.items():
            names[name] = np.promote_types(names[name], values.dtype) if name in names else values.dtype
    xyz = np.vstack([c.xyz for c in clouds]) if clouds else np.zeros((0, 3))
    dims = {name: np.concatenate([c.dims[name].astype(dtype) if name in c.dims
                                  else np.zeros(len(c), dtype) for c in clouds])
            for name, dtype in names.items()}
    crs = next((c.crs for c in clouds if c.crs is not None), None)
    return PointCloud(xyz, dims, crs)
