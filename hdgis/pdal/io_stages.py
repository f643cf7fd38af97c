"""The native readers.las and writers.las."""

from __future__ import annotations

from typing import Any

from hdgis._atomic import check_output
from hdgis.errors import PipelineError
from hdgis.pdal.las import View, parse_extra_dims, parse_forward, read_las, write_las
from hdgis.pdal.options import (Opt, OptionValueError, as_bool, as_count, as_int, as_offset, as_scale, as_srs,
                                as_str)
from hdgis.pdal.stagedef import Context, Stage, StageDef, readable_las, require_file


# --- readers.las ------------------------------------------------------------------

def _read_las_run(stage: Stage, views: list[View], ctx: Context) -> tuple[list[View], dict]:
    o = stage.options
    srs = o.get("override_srs") or o.get("spatialreference")
    view, metadata = read_las(o["filename"], start=o["start"], count=o.get("count"),
                              srs=srs, default_srs=o.get("default_srs"), nosrs=o["nosrs"])
    return [view], metadata


def _read_las_check(stage: Stage, ctx: Context) -> None:
    require_file(stage, "filename")
    readable_las(stage, "filename")


READERS_LAS = StageDef("readers.las", "reader", "Read LAS/LAZ (laspy + lazrs).", {
    "filename": Opt(as_str, required=True, doc="LAS/LAZ file to read"),
    "spatialreference": Opt(as_srs, doc="SRS to assign (deprecated PDAL name of override_srs)"),
    "override_srs": Opt(as_srs, doc="SRS to assign, replacing the file's"),
    "default_srs": Opt(as_srs, doc="SRS to assign when the file has none"),
    "nosrs": Opt(as_bool, False, doc="don't read the file's SRS"),
    "start": Opt(as_count, 0, doc="index of the first point to read"),
    "count": Opt(as_count, doc="maximum number of points to read"),
}, _read_las_run, _read_las_check)


# --- writers.las ------------------------------------------------------------------

def _write_las_run(stage: Stage, views: list[View], ctx: Context) -> tuple[list[View], dict]:
    o = dict(stage.options)
    filename = o.pop("filename")
    if "#" in filename and len(views) > 1:
        names = [filename.replace("#", str(i + 1), 1) for i in range(len(views))]
        groups = [[v] for v in views]
    else:
        names, groups = [filename.replace("#", "1", 1)], [views]
    for name, group in zip(names, groups):
        write_las(name, group, o, ctx.overwrite, ctx.forward_headers)
    return views, {"filename": names}


def _write_las_check(stage: Stage, ctx: Context) -> None:
    filename = stage.options["filename"]
    check_output(filename.replace("#", "1", 1), ctx.overwrite)
    fmt, minor = stage.options.get("dataformat_id"), stage.options.get("minor_version")
    if fmt is not None and fmt >= 6 and minor is not None and minor < 4:
        raise PipelineError(f"{stage.label}: dataformat_id {fmt} needs minor_version 4")


def _format_id(value: Any) -> int:
    number = as_int(value)
    if number not in (0, 1, 2, 3, 6, 7, 8):
        raise OptionValueError(f"point format {number} is not supported (0-3, 6-8)")
    return number


def _minor(value: Any) -> int:
    number = as_int(value)
    if number not in (1, 2, 3, 4):
        raise OptionValueError(f"minor_version must be 1-4, got {value!r}")
    return number


WRITERS_LAS = StageDef("writers.las", "writer", "Write LAS/LAZ (atomically).", {
    "filename": Opt(as_str, required=True, doc="output file; '#' is replaced by the view number"),
    "forward": Opt(parse_forward, set(), doc="header fields to keep from the source LAS: "
                   "'all', 'header', 'scale', 'offset', 'vlr' or field names"),
    "minor_version": Opt(_minor, doc="LAS 1.x minor version [4]"),
    "dataformat_id": Opt(_format_id, doc="point format [7 for LAS 1.4, else 3]"),
    "extra_dims": Opt(parse_extra_dims, doc="'all' or 'Name=type, ...': dims beyond the point format"),
    "scale_x": Opt(as_scale, doc="X scale, or 'auto' [0.01]"),
    "scale_y": Opt(as_scale, doc="Y scale, or 'auto' [0.01]"),
    "scale_z": Opt(as_scale, doc="Z scale, or 'auto' [0.01]"),
    "offset_x": Opt(as_offset, doc="X offset, or 'auto' (minimum) [0]"),
    "offset_y": Opt(as_offset, doc="Y offset, or 'auto' (minimum) [0]"),
    "offset_z": Opt(as_offset, doc="Z offset, or 'auto' (minimum) [0]"),
    "a_srs": Opt(as_srs, doc="SRS to write, replacing the points' SRS"),
    "compression": Opt(as_str, doc="'true' (or lazperf/laszip) writes LAZ; also by .laz suffix"),
    "software_id": Opt(as_str, doc="generating software [hdgis VERSION]"),
    "system_id": Opt(as_str, doc="system identifier [hdgis]"),
    "filesource_id": Opt(as_count, doc="file source id [0]"),
    "global_encoding": Opt(as_count, doc="global encoding bits [0]"),
    "project_id": Opt(as_str, doc="project GUID"),
    "creation_doy": Opt(as_count, doc="creation day of year [today]"),
    "creation_year": Opt(as_count, doc="creation year [today]"),
}, _write_las_run, _write_las_check)
