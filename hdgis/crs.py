"""The one place user-given coordinate reference systems are parsed."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any

from hdgis.errors import InputError

if TYPE_CHECKING:
    import pyproj


#: PROJ parameters that make PROJ open a file or a URL: ``+init=`` reads an init file,
#: a grid parameter naming a URL (``@http://...``) would fetch it when the CRS is used.
_INIT = re.compile(r"(?:^|\s)\+init\s*=", re.IGNORECASE)
_REMOTE_GRID = re.compile(r"(?:nadgrids|geoidgrids|grids|file)\s*=\s*[^\s]*(?:https?|ftp|file)://",
                          re.IGNORECASE)


def refuse_unsafe(text: str, what: str = "CRS") -> None:
    """Refuse a CRS text that would make PROJ read an init file or fetch a remote grid.

    >>> refuse_unsafe("+proj=utm +zone=32 +ellps=GRS80")
    >>> try:
    ...     refuse_unsafe("+proj=longlat +nadgrids=@http://example.com/g.tif", "<geoReference>")
    ... except InputError as error:
    ...     print(str(error)[:45])
    <geoReference> '+proj=longlat +nadgrids=@http
    """
    if _INIT.search(text) or _REMOTE_GRID.search(text):
        raise InputError(f"{what} {text[:80]!r}: names a remote grid or an init file, which hdgis "
                         "does not let PROJ open; give an EPSG code, WKT or a PROJ string without them")


def parse_crs(value: Any, what: str = "CRS") -> pyproj.CRS:
    """``value`` as a pyproj CRS: an EPSG code (``"EPSG:25832"``, ``"epsg:25832"``,
    ``25832``), WKT, a PROJ string or a CRS already.

    Raises :class:`~hdgis.errors.InputError` naming ``what`` (an option, a file) and
    what PROJ said.

    >>> parse_crs("epsg:25832").to_epsg()
    25832
    """
    import pyproj  # lazily: its import alone costs ~0.1 s of every command's start

    if isinstance(value, pyproj.CRS):
        return value
    text = str(value).strip()
    refuse_unsafe(text, what)
    if text.lower().startswith("epsg:"):
        text = text.upper()
    try:
        return pyproj.CRS.from_user_input(int(text) if text.isdigit() else text)
    except pyproj.exceptions.CRSError as error:
        raise InputError(f"{what} {str(value)[:80]!r} is not a CRS that PROJ understands "
                         f"(try EPSG:25832, WKT or a PROJ string): {error}") from None


def with_epsg(crs: pyproj.CRS) -> pyproj.CRS:
    """``crs`` as its EPSG definition when PROJ identifies one, else unchanged.

    An OpenDRIVE ``<geoReference>`` is a PROJ string: ``+proj=utm +zone=32
    +ellps=GRS80 +towgs84=0,0,0,0,0,0,0`` parses to a bound CRS named "unknown",
    which LAS readers show without a code. When the CRS (or, for a bound CRS
    whose transformation to its hub is the null one, its source CRS) matches an
    EPSG entry at PROJ's default confidence (70 %), the EPSG one is used, so files
    say "EPSG:25832"; a shifted false origin matches nothing and stays as it is.

    >>> with_epsg(parse_crs("+proj=utm +zone=32 +ellps=GRS80 +towgs84=0,0,0,0,0,0,0 +units=m")).to_epsg()
    25832
    >>> print(with_epsg(parse_crs("+proj=tmerc +lon_0=9 +k=0.9996 +x_0=-115000 +datum=WGS84")).to_epsg())
    None
    """
    import pyproj

    code = crs.to_epsg()
    if code is None and crs.is_bound and _null_transformation(crs):
        code = crs.source_crs.to_epsg()
    return pyproj.CRS.from_epsg(code) if code is not None else crs


def _null_transformation(crs: pyproj.CRS) -> bool:
    """Whether a bound CRS's transformation moves nothing (``+towgs84=0,...,0``).

    A grid transformation (``+nadgrids=@null``) has a file name for a parameter: not
    a null Helmert one, so the CRS is kept as it is.

    >>> _null_transformation(parse_crs("+proj=tmerc +lon_0=8.4 +nadgrids=@null +wktext +units=m"))
    False
    """
    operation = crs.coordinate_operation
    params = operation.params if operation is not None else []
    return bool(params) and all(isinstance(p.value, (int, float)) and p.value == 0 for p in params)


def same_crs(a: pyproj.CRS, b: pyproj.CRS) -> bool:
    """Whether two CRSs are one, also when one is written by its EPSG code (:func:`with_epsg`).

    A scan written by hdgis says EPSG:25832 where its map's ``<geoReference>`` parses to a
    bound CRS; the coordinates are the same and must not be reprojected.

    >>> bound = parse_crs("+proj=utm +zone=32 +ellps=GRS80 +towgs84=0,0,0,0,0,0,0 +units=m")
    >>> same_crs(bound, parse_crs("EPSG:25832")), same_crs(bound, parse_crs("EPSG:25833"))
    (True, False)
    """
    return a.equals(b, ignore_axis_order=True) or with_epsg(a).equals(with_epsg(b), ignore_axis_order=True)
