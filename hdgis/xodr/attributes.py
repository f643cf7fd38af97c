"""Typed, sane attributes of OpenDRIVE elements, and the warnings of one file.

What :mod:`hdgis.xodr.model` reads every attribute with: a number that does not parse, is
infinite or beyond :data:`MAX_ABS` never reaches the geometry (it reads as NaN or the
default, and the parser says where); :class:`Reporter` locates each warning at its
element's source line.

>>> from lxml import etree
>>> el = etree.fromstring('<width sOffset="1e99" a="2.5" level="true" id="-1"/>')
>>> number(el, "a"), number(el, "sOffset"), optional(el, "b"), integer(el, "id"), flag(el, "level")
(2.5, nan, None, -1, True)
"""

from __future__ import annotations

import math
import warnings

from hdgis.errors import XodrWarning

__all__ = ["MAX_ABS", "sane_float", "number", "optional", "integer", "flag", "Reporter"]

#: Coordinates, lengths and coefficients beyond this (metres) are refused as corrupt.
MAX_ABS = 1e9


def sane_float(text: str) -> float | None:
    """``text`` as a float; None when unparsable, infinite or beyond :data:`MAX_ABS`."""
    try:
        f = float(text)
    except ValueError:
        return None
    return f if math.isfinite(f) and abs(f) <= MAX_ABS else None


def number(el, name: str, default: float = math.nan) -> float:
    """The attribute as a float; ``default`` when absent, NaN when not a sane number."""
    v = el.get(name)
    if v is None:
        return default
    f = sane_float(v)
    return math.nan if f is None else f


def optional(el, name: str) -> float | None:
    """The attribute as a float; None when absent or not a sane number."""
    v = el.get(name)
    return None if v is None else sane_float(v)


def integer(el, name: str, default: int = 0) -> int:
    """The attribute as an int (``"2.0"`` reads as 2); ``default`` when absent or out of int32."""
    v = el.get(name)
    if v is None:
        return default
    try:
        f = float(v)
    except ValueError:
        return default
    if not math.isfinite(f) or abs(f) > 2**31 - 1:
        return default
    return int(f)


def flag(el, name: str) -> bool:
    """The attribute as OpenDRIVE's t_bool (``true``; ``1``/``yes`` are accepted too)."""
    return (el.get(name) or "").strip().lower() in ("true", "1", "yes")


class Reporter:
    """Warnings for one file: one per unknown element kind, located ones otherwise."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.unknown: set[str] = set()

    def warn(self, message: str, el=None) -> None:
        line = getattr(el, "sourceline", None)
        where = f"{self.path}:{line}" if line else self.path
        warnings.warn(f"{where}: {message}", XodrWarning, stacklevel=4)

    def unknown_child(self, el, known: set[str]) -> None:
        for child in el:
            tag = child.tag if isinstance(child.tag, str) else None
            if tag is None or tag in known or tag.startswith("{") or tag in ("userData", "include",
                                                                             "dataQuality"):
                continue
            key = f"{el.tag}/{tag}"
            if key not in self.unknown:
                self.unknown.add(key)
                self.warn(f"unknown element <{tag}> in <{el.tag}> ignored (reported once)", child)
