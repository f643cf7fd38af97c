"""Option schemas: how each PDAL option's JSON (or command-line) value is parsed.

Every native stage declares its options as :class:`Opt` objects; parsing them
all is what lets the executor refuse a bad pipeline before doing any work.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyproj
import shapely

from hdgis.errors import InputError, PipelineError


class OptionValueError(ValueError):
    """Raised by a parser; the executor adds the stage and option to the message."""


@dataclass(frozen=True)
class Opt:
    """One option: its parser, default, whether it is required, and what it does."""

    parse: Callable[[Any], Any]
    default: Any = None
    required: bool = False
    doc: str = ""
    #: hdgis-only option that real PDAL refuses; never used in the shipped pipelines.
    native_only: bool = False


def as_float(value: Any) -> float:
    if isinstance(value, bool):
        raise OptionValueError(f"expected a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise OptionValueError(f"expected a number, got {value!r}") from None


def as_positive_float(value: Any) -> float:
    number = as_float(value)
    if not number > 0:
        raise OptionValueError(f"must be > 0, got {value!r}")
    return number


def as_int(value: Any) -> int:
    if isinstance(value, bool):
        raise OptionValueError(f"expected an integer, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise OptionValueError(f"expected an integer, got {value!r}") from None
    if not number.is_integer():
        raise OptionValueError(f"expected an integer, got {value!r}")
    if not -2.0**63 <= number < 2.0**63:  # PDAL's options are 64-bit; numpy indexes are too
        raise OptionValueError(f"must fit in 64 bits, got {value!r}")
    return int(number)


def as_count(value: Any) -> int:
    number = as_int(value)
    if number < 0:
        raise OptionValueError(f"must be >= 0, got {value!r}")
    return number


def as_positive_int(value: Any) -> int:
    number = as_int(value)
    if number < 1:
        raise OptionValueError(f"must be >= 1, got {value!r}")
    return number


def as_bool(value: Any) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)) and value in (0, 1):
        return bool(value)
    text = str(value).strip().lower()
    if text in ("true", "1", "yes", "on"):
        return True
    if text in ("false", "0", "no", "off"):
        return False
    raise OptionValueError(f"expected true or false, got {value!r}")


def as_str(value: Any) -> str:
    if isinstance(value, (dict, list)):
        raise OptionValueError(f"expected a string, got {json.dumps(value)}")
    return str(value)


def as_str_list(value: Any) -> list[str]:
    """A string or a list of strings (PDAL options that may be given repeatedly)."""
    if isinstance(value, list):
        return [as_str(v) for v in value]
    return [as_str(value)]


def as_float_or_auto(value: Any) -> float | str:
    if isinstance(value, str) and value.strip().lower() == "auto":
        return "auto"
    return as_float(value)


def as_scale(value: Any) -> float | str:
    """A LAS scale: a finite number > 0, or ``auto``."""
    number = as_float_or_auto(value)
    if number != "auto" and not (math.isfinite(number) and number > 0):
        raise OptionValueError(f"must be a finite number > 0 or 'auto', got {value!r}")
    return number


def as_offset(value: Any) -> float | str:
    """A LAS offset: a finite number, or ``auto``."""
    number = as_float_or_auto(value)
    if number != "auto" and not math.isfinite(number):
        raise OptionValueError(f"must be a finite number or 'auto', got {value!r}")
    return number


def as_matrix(value: Any) -> np.ndarray:
    """16 numbers, whitespace-separated (or a JSON list), row-major -> (4, 4)."""
    items = value if isinstance(value, list) else str(value).split()
    try:
        numbers = [float(v) for v in items]
    except (TypeError, ValueError):
        raise OptionValueError(f"expected 16 numbers, got {value!r}") from None
    if len(numbers) != 16:
        raise OptionValueError(f"expected exactly 16 values, got {len(numbers)}")
    if not all(math.isfinite(v) for v in numbers):  # a NaN would write every X as -21474836.48
        raise OptionValueError(f"every value must be finite, got {value!r}")
    return np.array(numbers, dtype=np.float64).reshape(4, 4)


def as_srs(value: Any) -> pyproj.CRS:
    from hdgis.crs import parse_crs

    try:
        return parse_crs(as_str(value), "spatial reference")
    except InputError as error:
        raise OptionValueError(str(error)) from None


def as_point(value: Any) -> np.ndarray:
    """A 3D point as WKT (``POINT Z (x y z)``), GeoJSON, or three numbers."""
    text = json.dumps(value) if isinstance(value, dict) else str(value)
    geometry = None
    try:
        if text.lstrip().startswith("{"):
            geometry = shapely.from_geojson(text)
        elif re.match(r"^\s*POINT", text, re.IGNORECASE):
            geometry = shapely.from_wkt(text)
    except shapely.errors.GEOSException:
        raise OptionValueError(f"not a point: {value!r}") from None
    if geometry is not None:
        coords = shapely.get_coordinates(geometry, include_z=True)
        if geometry.geom_type != "Point" or len(coords) != 1:
            raise OptionValueError(f"expected a single point, got {value!r}")
        point = coords[0]
        return np.nan_to_num(point, nan=0.0)
    parts = re.split(r"[\s,]+", text.strip())
    if len(parts) == 3:
        return np.array([as_float(p) for p in parts])
    raise OptionValueError(f"expected a point as WKT or GeoJSON, got {value!r}")


def choice(*allowed: str) -> Callable[[Any], str]:
    def parse(value: Any) -> str:
        text = as_str(value).strip().lower()
        if text not in allowed:
            raise OptionValueError(f"expected one of {', '.join(allowed)}, got {value!r}")
        return text
    return parse


def only(expected: Any, why: str) -> Callable[[Any], Any]:
    """An option the native executor supports at a single value only."""
    def parse(value: Any) -> Any:
        parsed = as_bool(value) if isinstance(expected, bool) else value
        if parsed != expected:
            raise OptionValueError(f"the native executor supports only {expected!r} ({why})")
        return parsed
    return parse


def parse_option(stage_label: str, name: str, opt: Opt, value: Any) -> Any:
    """Parse one option value, turning any failure into a :class:`PipelineError`."""
    try:
        return opt.parse(value)
    except OptionValueError as error:
        raise PipelineError(f"{stage_label}: option {name!r}: {error}") from None
    except PipelineError as error:
        raise PipelineError(f"{stage_label}: option {name!r}: {error}") from None
