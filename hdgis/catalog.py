"""The class catalog: map features -> semantic classes, colours and LAS codes.

One TOML file (``hdgis/data/classes.toml`` by default, ``--classes FILE`` to
override) is the single source of truth used by the sampler, the simulator, the
label transfer, the QGIS styles, the renders and the reports.

>>> catalog = load_catalog()
>>> catalog.classify("Lane", ["driving", "parking"]).tolist()
[11, 1]
>>> catalog.by_name["tree"].asprs
5
"""

from __future__ import annotations

import fnmatch
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from hdgis.errors import InputError, refuse_special_file
from hdgis.layers import MESH_LAYERS

#: Class id returned for features that no rule of the catalog matches.
UNMAPPED = -999
#: Class id of features a rule marks ``surface = true``: part of the surface they lie
#: on (an oil stain, a patch of new asphalt), not sampled, so what is below keeps its class.
SURFACE = -998
#: The class id of points that no map element explains.
UNKNOWN = -1
#: The ids a class may have: class_id, truth and prediction are stored as int16, and the
#: catalog's lookup tables are sized by the span of its ids.
CLASS_ID_RANGE = (-32768, 32767)

#: The layers a [[rule]] can name: the triangulated ones, whose features become points.
_LAYERS = MESH_LAYERS


@dataclass(frozen=True)
class SemanticClass:
    """One class: project id, name, ASPRS LAS code and display colour."""

    id: int
    name: str
    asprs: int
    color: str  # "#rrggbb"

    @property
    def rgb(self) -> tuple[int, int, int]:
        return tuple(int(self.color[i:i + 2], 16) for i in (1, 3, 5))  # type: ignore[return-value]


@dataclass(frozen=True)
class Rule:
    layer: str
    class_id: int
    types: tuple[str, ...] | None = None  # lower-cased shell patterns; None = any
    names: tuple[str, ...] | None = None
    dynamic: bool | None = None
    painted: bool = True  # False: a mark that is no paint (a kerb): its echo is not bright

    def matches(self, type_: str, name: str, dynamic: bool) -> bool:
        if self.dynamic is not None and bool(dynamic) != self.dynamic:
            return False
        return _match(self.types, type_) and _match(self.names, name)


@dataclass(frozen=True)
class Remap:
    """A named, versioned mapping of project class ids to a model's class ids."""

    name: str
    version: int
    default: int
    by_class: dict[str, int]
    lut_offset: int = field(default=1, repr=False)
    lut: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64), repr=False)

    def __call__(self, class_ids: np.ndarray) -> np.ndarray:
        """Model ids for an array of project class ids."""
        ids = np.asarray(class_ids, dtype=np.int64) + self.lut_offset
        out = np.full(ids.shape, self.default, dtype=np.int64)
        ok = (ids >= 0) & (ids < self.lut.size)
        out[ok] = self.lut[ids[ok]]
        return out

    def as_dict(self) -> dict:
        return {"name": self.name, "version": self.version, "default": self.default,
                "classes": dict(self.by_class)}


class Catalog:
    """Classes, mapping rules and remappings, as read from one TOML file."""

    def __init__(self, classes: Sequence[SemanticClass], rules: Sequence[Rule],
                 remaps: dict[str, Remap], source: str) -> None:
        self.classes = list(classes)
        self.rules = list(rules)
        self.remaps = dict(remaps)
        self.source = source
        self.by_id = {c.id: c for c in self.classes}
        self.by_name = {c.name: c for c in self.classes}
        self._min_id = min(self.by_id)
        span = max(self.by_id) - self._min_id + 1
        self._asprs = np.ones(span, np.uint8)
        self._rgb = np.full((span, 3), 158, np.uint8)
        for c in self.classes:
            self._asprs[c.id - self._min_id] = c.asprs
            self._rgb[c.id - self._min_id] = c.rgb
        # ASPRS code -> class id, the first class with that code winning (as in lookup_table)
        self._class_of_asprs = np.full(256, UNKNOWN, np.int64)
        for c in reversed(self.classes):
            self._class_of_asprs[c.asprs] = c.id

    def classify(self, layer: str, types: Sequence[str] | np.ndarray,
                 names: Sequence[str] | np.ndarray | None = None,
                 dynamic: Sequence[bool] | np.ndarray | None = None) -> np.ndarray:
        """Class id per feature of ``layer`` (``UNMAPPED`` where no rule matches).

        Rules are evaluated once per distinct (type, name, dynamic) triple, so a
        layer of a million features with a dozen types costs a dozen matches.
        """
        rule = self._rule_index(layer, types, names, dynamic)
        lut = np.array([r.class_id for r in self.rules] + [UNMAPPED], np.int64)
        return lut[rule]

    def painted(self, layer: str, types: Sequence[str] | np.ndarray,
                names: Sequence[str] | np.ndarray | None = None,
                dynamic: Sequence[bool] | np.ndarray | None = None) -> np.ndarray:
        """Per feature of ``layer``: False where its rule says ``painted = false`` (a mark
        that is a kerb or a grass strip, not paint: the scan's intensity shows nothing of it).

        >>> load_catalog().painted("RoadMark", ["solid", "curb", "broken"]).tolist()
        [True, False, True]
        """
        rule = self._rule_index(layer, types, names, dynamic)
        return np.array([r.painted for r in self.rules] + [True], bool)[rule]

    def _rule_index(self, layer: str, types, names, dynamic) -> np.ndarray:
        """Index in ``self.rules`` of the first rule each feature matches (``len(rules)``: none)."""
        types = np.asarray(types, dtype=object).astype(str)
        n = len(types)
        names = np.full(n, "", object) if names is None else np.asarray(names, dtype=object)
        dynamic = np.zeros(n, bool) if dynamic is None else np.asarray(dynamic, dtype=bool)
        names = np.where(names == None, "", names).astype(str)  # noqa: E711 - elementwise
        keys = np.char.add(np.char.add(np.char.lower(types), "\x1f"),
                           np.char.add(np.char.lower(names), np.where(dynamic, "\x1fd", "\x1fs")))
        unique, inverse = np.unique(keys, return_inverse=True)
        rules = [(i, r) for i, r in enumerate(self.rules) if r.layer == layer]
        lut = np.empty(len(unique), np.int64)
        for i, key in enumerate(unique):
            type_, name, dyn = key.split("\x1f")
            lut[i] = next((j for j, r in rules if r.matches(type_, name, dyn == "d")), len(self.rules))
        return lut[inverse.reshape(-1)] if n else np.zeros(0, np.int64)

    def asprs(self, class_ids: np.ndarray) -> np.ndarray:
        """ASPRS LAS classification code per class id (1, unassigned, for unknown ids)."""
        return self._lookup(self._asprs, class_ids, 1)

    def class_of_asprs(self, codes: np.ndarray) -> np.ndarray:
        """Class id per ASPRS code (the first class with that code; ``UNKNOWN`` for none).

        Reads class ids back from a file's Classification alone (one written
        without ``class_id``); the inverse of :meth:`asprs` where codes are unique.
        """
        return self._class_of_asprs[np.clip(np.asarray(codes, dtype=np.int64), 0, 255)]

    def rgb(self, class_ids: np.ndarray) -> np.ndarray:
        """(N, 3) uint8 colour per class id."""
        return self._lookup(self._rgb, class_ids, 158)

    def remap(self, name: str) -> Remap:
        try:
            return self.remaps[name]
        except KeyError:
            raise InputError(f"{self.source}: no remapping named {name!r} "
                             f"(have: {', '.join(sorted(self.remaps)) or 'none'})") from None

    def class_ids(self, classes: Sequence[str | int]) -> tuple[int, ...]:
        """This catalog's ids of ``classes``, named (an int is taken as an id already).

        A name this catalog lacks names nothing in it and is left out: a copy of the
        catalog without crosswalks simply has none to treat as paint.

        >>> load_catalog().class_ids(["roadmark", "crosswalk", "no such class"])
        (0, 16)
        """
        return tuple(c if isinstance(c, int) else self.by_name[c].id
                     for c in classes if isinstance(c, int) or c in self.by_name)

    def lookup_table(self) -> dict[int, str]:
        """ASPRS code -> description, for the LAS classification lookup VLR."""
        table: dict[int, str] = {}
        for c in self.classes:
            table.setdefault(c.asprs, c.name)
        return table

    def _lookup(self, table: np.ndarray, class_ids: np.ndarray, fill) -> np.ndarray:
        # One gather from the table with a ``fill`` row appended for ids it lacks
        # (a masked assignment is six times slower on tens of millions of points).
        idx = np.asarray(class_ids, dtype=np.int64) - self._min_id
        padded = np.concatenate([table, np.full((1,) + table.shape[1:], fill, table.dtype)])
        return np.take(padded, np.where((idx >= 0) & (idx < len(table)), idx, len(table)), axis=0)


def _match(patterns: tuple[str, ...] | None, value: str) -> bool:
    return patterns is None or any(fnmatch.fnmatchcase(value, p) for p in patterns)


def _patterns(value, where: str) -> tuple[str, ...] | None:
    if value is None:
        return None
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise InputError(f"{where}: expected a string or a list of strings, got {value!r}")
    return tuple(v.lower() for v in value)


def parse_catalog(text: str, source: str = "<catalog>") -> Catalog:
    """Build a :class:`Catalog` from TOML text, with errors naming the entry at fault."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{source}: not valid TOML: {error}") from None
    classes = []
    for i, entry in enumerate(doc.get("class", [])):
        where = f"{source}: [[class]] #{i + 1}"
        try:
            color = str(entry["color"])
            if len(color) != 7 or color[0] != "#":
                raise ValueError(f"colour {color!r} is not #rrggbb")
            int(color[1:], 16)
            asprs = int(entry["asprs"])
            if not 0 <= asprs <= 255:
                raise ValueError(f"asprs {asprs} is not in 0..255")
            class_id = int(entry["id"])
            if not CLASS_ID_RANGE[0] <= class_id <= CLASS_ID_RANGE[1]:  # 40000 would be stored as -25536
                raise ValueError(f"id {class_id} does not fit the int16 class_id dimension "
                                 f"({CLASS_ID_RANGE[0]}..{CLASS_ID_RANGE[1]})")
            classes.append(SemanticClass(class_id, str(entry["name"]), asprs, color.lower()))
        except KeyError as missing:
            raise InputError(f"{where}: missing key {missing}") from None
        except (TypeError, ValueError) as error:
            raise InputError(f"{where}: {error}") from None
    if not classes:
        raise InputError(f"{source}: defines no [[class]]")
    by_name = {c.name: c for c in classes}
    if len(by_name) != len(classes) or len({c.id for c in classes}) != len(classes):
        raise InputError(f"{source}: class names and ids must be unique")
    rules = []
    for i, entry in enumerate(doc.get("rule", [])):
        where = f"{source}: [[rule]] #{i + 1}"
        layer = entry.get("layer")
        if layer not in _LAYERS:
            raise InputError(f"{where}: layer {layer!r} is not one of {', '.join(_LAYERS)}")
        if entry.get("surface") is True:
            if "class" in entry:
                raise InputError(f"{where}: a surface rule takes no class (the surface below keeps its own)")
            if layer != "RoadObject":
                raise InputError(f"{where}: surface = true applies to RoadObject features, not {layer}")
            class_id = SURFACE
        elif entry.get("class") not in by_name:
            raise InputError(f"{where}: class {entry.get('class')!r} is not defined")
        else:
            class_id = by_name[entry["class"]].id
        dynamic = entry.get("dynamic")
        painted = entry.get("painted", True)
        if not isinstance(painted, bool):
            raise InputError(f"{where}: painted must be true or false, got {painted!r}")
        rules.append(Rule(layer, class_id, _patterns(entry.get("type"), where),
                          _patterns(entry.get("name"), where),
                          None if dynamic is None else bool(dynamic), painted))
    remaps = {}
    min_id = min(c.id for c in classes)
    for name, entry in doc.get("remap", {}).items():
        where = f"{source}: [remap.{name}]"
        mapping = entry.get("classes", {})
        unknown = sorted(set(mapping) - set(by_name))
        if unknown:
            raise InputError(f"{where}: unknown classes {', '.join(unknown)}")
        try:  # model ids size tables too (evaluate's per-class table): same bound
            default = _model_id(entry.get("default", 0))
            mapping = {k: _model_id(v) for k, v in mapping.items()}
            version = int(entry.get("version", 1))
        except (TypeError, ValueError) as error:
            raise InputError(f"{where}: {error}") from None
        lut = np.full(max(c.id for c in classes) - min_id + 1, default, np.int64)
        for cls, model_id in mapping.items():
            lut[by_name[cls].id - min_id] = model_id
        remaps[name] = Remap(name, version, default, mapping, -min_id, lut)
    return Catalog(classes, rules, remaps, source)


def _model_id(value) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"model id {value!r} is not an integer")
    if not CLASS_ID_RANGE[0] <= value <= CLASS_ID_RANGE[1]:
        raise ValueError(f"model id {value} is not in {CLASS_ID_RANGE[0]}..{CLASS_ID_RANGE[1]}")
    return value


@lru_cache(maxsize=8)
def _load_cached(path: str | None) -> Catalog:
    if path is None:
        text = resources.files("hdgis.data").joinpath("classes.toml").read_text("utf-8")
        return parse_catalog(text, "hdgis/data/classes.toml")
    refuse_special_file(path)
    try:
        text = Path(path).read_text("utf-8")
    except OSError as error:
        raise InputError(f"{path}: cannot read class catalog: {error.strerror}") from None
    except UnicodeDecodeError as error:
        raise InputError(f"{path}: not a UTF-8 TOML file (byte {error.start}: {error.reason})") from None
    return parse_catalog(text, path)


def load_catalog(path: str | Path | None = None) -> Catalog:
    """The shipped catalog, or the one in ``path``."""
    return _load_cached(None if path is None else str(path))


def with_class_ids(config, catalog: Catalog):
    """``config`` (a frozen dataclass) with each ``*_classes`` field's names as ``catalog``'s ids.

    Configurations name classes; ids are the catalog's business, so a renumbered
    ``--classes FILE`` changes nothing but the numbers. Idempotent (ids stay ids).
    """
    import dataclasses

    names = [f.name for f in dataclasses.fields(config) if f.name.endswith("_classes")]
    return dataclasses.replace(config, **{n: catalog.class_ids(getattr(config, n)) for n in names})
