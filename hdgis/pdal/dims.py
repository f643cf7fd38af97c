"""PDAL dimension names <-> the laspy names :class:`hdgis.lasio.PointCloud` uses.

Pipelines speak PDAL (``Classification``, ``GpsTime``, ``NormalX``); hdgis'
clouds keep laspy's names for the LAS dimensions (``classification``,
``gps_time``) so that the rest of hdgis reads them unchanged. Dimensions that
LAS does not define (``NormalX``, ``class_id``) keep their own name on both
sides. PDAL looks names up case-insensitively; so do we.
"""

from __future__ import annotations

import numpy as np

#: PDAL name -> laspy name, for every dimension a LAS point format can hold.
PDAL_TO_LASPY: dict[str, str] = {
    "Intensity": "intensity",
    "ReturnNumber": "return_number",
    "NumberOfReturns": "number_of_returns",
    "ScanDirectionFlag": "scan_direction_flag",
    "EdgeOfFlightLine": "edge_of_flight_line",
    "Classification": "classification",
    "Synthetic": "synthetic",
    "KeyPoint": "key_point",
    "Withheld": "withheld",
    "Overlap": "overlap",
    # Point formats 6-10 store the scan angle as a 0.006-degree integer
    # ("scan_angle" in laspy), formats 0-5 as whole degrees ("scan_angle_rank").
    # As PDAL, readers.las holds both as float degrees under "scan_angle" and
    # writers.las stores them back in the format's own unit (hdgis.pdal.las).
    "ScanAngleRank": "scan_angle",
    "UserData": "user_data",
    "PointSourceId": "point_source_id",
    "GpsTime": "gps_time",
    "ScanChannel": "scanner_channel",
    "Red": "red",
    "Green": "green",
    "Blue": "blue",
    "Infrared": "nir",
}
LASPY_TO_PDAL: dict[str, str] = {v: k for k, v in PDAL_TO_LASPY.items()}
LASPY_TO_PDAL["scan_angle_rank"] = "ScanAngleRank"

_COORDS = {"x": "X", "y": "Y", "z": "Z"}

#: PDAL type names accepted in ``extra_dims`` (and their numpy dtypes).
PDAL_TYPES: dict[str, np.dtype] = {
    name: np.dtype(dtype) for name, dtype in {
        "int8": "i1", "int8_t": "i1", "uint8": "u1", "uint8_t": "u1",
        "int16": "i2", "int16_t": "i2", "uint16": "u2", "uint16_t": "u2",
        "int32": "i4", "int32_t": "i4", "uint32": "u4", "uint32_t": "u4",
        "int64": "i8", "int64_t": "i8", "uint64": "u8", "uint64_t": "u8",
        "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
    }.items()
}


def pdal_name(laspy_name: str) -> str:
    """The PDAL name of a cloud dimension (``classification`` -> ``Classification``)."""
    return LASPY_TO_PDAL.get(laspy_name, _COORDS.get(laspy_name, laspy_name))


def resolve(name: str, existing: list[str] | tuple[str, ...] | set[str] | dict) -> str:
    """The cloud's key for a PDAL dimension name (case-insensitive).

    Returns ``"X"``/``"Y"``/``"Z"`` for coordinates, the laspy name for LAS
    dimensions, an existing extra dimension whose name matches ignoring case,
    or ``name`` unchanged (a dimension still to be created).

    >>> resolve("classification", [])
    'classification'
    >>> resolve("GPSTIME", [])
    'gps_time'
    >>> resolve("class_ID", ["class_id"])
    'class_id'
    """
    lowered = name.lower()
    if lowered in ("x", "y", "z"):
        return lowered.upper()
    for pdal, laspy_name in PDAL_TO_LASPY.items():
        if pdal.lower() == lowered or laspy_name == lowered:
            if laspy_name == "scan_angle" and "scan_angle_rank" in existing:
                return "scan_angle_rank"
            return laspy_name
    for key in existing:
        if key.lower() == lowered:
            return key
    return name
