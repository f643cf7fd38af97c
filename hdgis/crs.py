"""The one place user-given coordinate reference systems are parsed."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from hdgis.errors import InputError

if TYPE_CHECKING:
    import pyproj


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
    if text.lower().startswith("epsg:"):
        text = text.upper()
    try:
        return pyproj.CRS.from_user_input(int(text) if text.isdigit() else text)
    except pyproj.exceptions.CRSError as error:
        raise InputError(f"{what} {str(value)[:80]!r} is not a CRS that PROJ understands "
                         f"(try EPSG:25832, WKT or a PROJ string): {error}") from None
