"""Which class, and so which colour, each feature of a styled map layer gets: the
categories and the QGIS classification expression of a layer, from the class catalog.

Lane, RoadMark and RoadObject are categorised on ``lower("Type")`` (the catalog
matches types case-insensitively): one category per literal type that the
catalog's rules for the layer name, plus the standard OpenDRIVE spellings of that
layer's types, each in the colour of the class the catalog gives it, and a
catch-all "other" category in the colour of the layer's fallback class. RoadSignal
types are mostly numeric sign codes, so its categories are classes instead: the
layer's rules become one QGIS ``CASE`` expression (``dynamic``, type and name
patterns included) that yields the class name.

Kept apart from :mod:`hdgis.xodr.styles` (which writes these as QML and stores them in a
GeoPackage): this half is catalog logic only, no XML and no files.

>>> from hdgis.catalog import load_catalog
>>> catalog = load_catalog()
>>> lane = layer_categories("Lane", catalog)
>>> (lane[0].value, lane[0].class_name, lane[0].color)
('driving', 'driving', '#505050')
>>> lane[-1].value, lane[-1].label  # the catch-all
('', 'other')
"""

from __future__ import annotations

import fnmatch
import re
from dataclasses import dataclass

from hdgis.catalog import SURFACE, UNKNOWN, UNMAPPED, Catalog, Rule, load_catalog
from hdgis.errors import InputError

__all__ = ["LAYER_GEOMETRY", "Category", "layer_categories", "classification_expression"]

_FALLBACK_COLOR = "#9e9e9e"  # when the catalog has no "unknown" class
_SURFACE_COLOR = "#5f5f5f"  # a catalog `surface = true` rule: asphalt grey

# The standard spellings of each layer's OpenDRIVE types (ASAM OpenDRIVE 1.4-1.8
# enumerations e_laneType, e_roadMarkType, e_objectType), so the legend lists
# every type a map can hold even where the catalog only names it by a wildcard.
_OPENDRIVE_TYPES: dict[str, tuple[str, ...]] = {
    "Lane": ("shoulder", "border", "driving", "stop", "none", "restricted", "parking",
             "median", "biking", "sidewalk", "curb", "exit", "entry", "onRamp", "offRamp",
             "connectingRamp", "bidirectional", "special1", "special2", "special3",
             "roadWorks", "tram", "rail", "bus", "taxi", "HOV", "mwyEntry", "mwyExit",
             "walking", "slipLane"),
    "RoadMark": ("solid", "broken", "solid solid", "solid broken", "broken solid",
                 "broken broken", "botts dots", "grass", "curb", "custom", "edge", "none"),
    "RoadObject": ("none", "obstacle", "car", "pole", "tree", "vegetation", "barrier",
                   "building", "parkingSpace", "patch", "railing", "trafficIsland",
                   "crosswalk", "streetLamp", "gantry", "soundBarrier", "wind", "roadMark",
                   "roadSurface", "van", "bus", "trailer", "bike", "motorbike", "tram",
                   "train", "pedestrian"),
}
#: The symbol kind each styled layer is drawn with (fill: a categorised mesh layer).
LAYER_GEOMETRY = {"ReferenceLine": "line", "LaneBorder": "line", "Lane": "fill",
                  "RoadMark": "fill", "RoadObject": "fill", "RoadSignal": "fill"}
_WILDCARD = re.compile(r"[*?\[]")


@dataclass(frozen=True)
class Category:
    """One category of a categorised layer style.

    ``value`` is what the classification expression yields (``""``: every other
    value); ``class_name``/``color`` are the catalog class the features get.
    """

    value: str
    label: str
    class_name: str
    color: str


#: Layers whose catalog rules look at more than Type (signal codes, Dynamic, object
#: Name: a "pole" named "streetLamp" is a lamp), so they are categorised by class.
_BY_CLASS = ("RoadObject", "RoadSignal")


def _rules(layer: str, catalog: Catalog) -> list[Rule]:
    return [rule for rule in catalog.rules if rule.layer == layer]


def _class_of(catalog: Catalog, class_id: int) -> tuple[str, str]:
    if class_id == SURFACE:  # decals and patches: drawn as the road they lie on
        return "surface", _SURFACE_COLOR
    if class_id == UNMAPPED:
        class_id = UNKNOWN
    cls = catalog.by_id.get(class_id)
    return (cls.name, cls.color) if cls else ("unknown", _FALLBACK_COLOR)


def _fallback_class(layer: str, catalog: Catalog) -> tuple[str, str]:
    """The class of a type that no literal of the layer's rules names."""
    never_a_type = "\u2400hdgis: no such type"  # matches only catch-all patterns ("*")
    return _class_of(catalog, int(catalog.classify(layer, [never_a_type])[0]))


def layer_categories(layer: str, catalog: Catalog | None = None) -> list[Category]:
    """The categories of a categorised layer, the catch-all last.

    For Lane, RoadMark and RoadObject the values are lower-cased types: the literal
    (wildcard-free) types of the layer's rules in rule order, then the standard
    OpenDRIVE types not named yet; each gets the class :meth:`Catalog.classify`
    gives it (name empty, not dynamic). For RoadObject and RoadSignal the values are the names of
    the classes its rules map to (see :func:`classification_expression`).
    """
    catalog = catalog or load_catalog()
    if layer not in LAYER_GEOMETRY or LAYER_GEOMETRY[layer] != "fill":
        raise InputError(f"layer {layer!r} is not categorised; categorised layers are "
                         "Lane, RoadMark, RoadObject, RoadSignal")
    other_name, other_color = _fallback_class(layer, catalog)
    categories: list[Category] = []
    if layer in _BY_CLASS:
        seen: set[str] = set()
        for rule in _rules(layer, catalog):
            name, color = _class_of(catalog, rule.class_id)
            if name not in seen:
                seen.add(name)
                categories.append(Category(name, name, name, color))
    else:
        literals = [t for rule in _rules(layer, catalog) for t in (rule.types or ())
                    if not _WILDCARD.search(t)]
        spelled = {t.lower(): t for t in _OPENDRIVE_TYPES.get(layer, ())}
        values = list(dict.fromkeys(literals + list(spelled)))
        ids = catalog.classify(layer, values) if values else []
        for value, class_id in zip(values, ids, strict=True):
            name, color = _class_of(catalog, int(class_id))
            categories.append(Category(value, spelled.get(value, value), name, color))
    categories.append(Category("", "other", other_name, other_color))
    return categories


def _quote(text: str) -> str:
    """A QGIS expression string literal."""
    return "'" + text.replace("\\", "\\\\").replace("'", "''") + "'"


def _regex(pattern: str) -> str:
    """A shell pattern (fnmatch) as an anchored regular expression."""
    regex = fnmatch.translate(pattern)  # (?s:...)\Z, or \z from Python 3.14 on
    return regex.replace("(?s:", "^(?:", 1).replace(r"\Z", "$").replace(r"\z", "$")


def _field_matches(field: str, patterns: tuple[str, ...]) -> str:
    parts = [f"regexp_match(lower({field}), {_quote(_regex(p))})" if _WILDCARD.search(p)
             else f"lower({field}) = {_quote(p)}" for p in patterns]
    return parts[0] if len(parts) == 1 else "(" + " OR ".join(parts) + ")"


def classification_expression(layer: str, catalog: Catalog | None = None) -> str:
    """The QGIS expression a layer's categorised renderer classifies on.

    RoadObject and RoadSignal: the layer's rules, first match wins, as a ``CASE`` yielding the
    class name (names and types matched case-insensitively, like the catalog).

    >>> print(classification_expression("Lane"))
    lower("Type")
    """
    catalog = catalog or load_catalog()
    if layer not in _BY_CLASS:
        return 'lower("Type")'
    whens, default = [], None
    for rule in _rules(layer, catalog):
        conditions = []
        if rule.dynamic is not None:
            conditions.append('coalesce("Dynamic", false)' if rule.dynamic
                              else 'NOT coalesce("Dynamic", false)')
        if rule.types is not None and "*" not in rule.types:
            conditions.append(_field_matches('"Type"', rule.types))
        if rule.names is not None and "*" not in rule.names:
            conditions.append(_field_matches("coalesce(\"Name\", '')", rule.names))
        name = _quote(_class_of(catalog, rule.class_id)[0])
        if not conditions:  # matches everything: no later rule can match
            default = name
            break
        whens.append(f"WHEN {' AND '.join(conditions)} THEN {name}")
    if not whens:
        return default or "''"
    return "CASE " + " ".join(whens) + (f" ELSE {default}" if default else "") + " END"
