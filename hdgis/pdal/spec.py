"""The PDAL pipeline document: its JSON, PDAL's rules for stages, command-line overrides.

A pipeline is what ``pdal pipeline`` reads: a JSON array of stages, or an
object ``{"pipeline": [...]}``. A stage is an object with ``type`` (or just a
``filename``, whose extension gives the type) and options, or a bare filename
string. Stages without ``inputs`` take the previous stage; consecutive readers
all feed the next filter, as in PDAL. What comes out (:func:`normalise`,
:func:`apply_overrides`) is what both engines run; :mod:`hdgis.pdal.pipeline` checks
the stages' options against the native executor and runs them.

>>> [(s["type"], s["tag"], s["inputs"]) for s in normalise(["in.las", "out.laz"])]
[('readers.las', 'readers_las1', []), ('writers.las', 'writers_las1', ['readers_las1'])]
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hdgis.errors import PipelineError

__all__ = ["STRUCTURAL", "MAX_DEPTH", "MAX_STAGES", "load_spec", "json_depth", "normalise",
           "parse_override_args", "apply_overrides"]

#: The keys of a stage that are not options (no override may set them).
STRUCTURAL = {"type", "tag", "inputs"}
_READER_SUFFIXES = {".las": "readers.las", ".laz": "readers.las"}
_WRITER_SUFFIXES = {".las": "writers.las", ".laz": "writers.las"}
_KNOWN_PREFIXES = ("readers.", "filters.", "writers.")


def load_spec(spec_or_path: str | Path | list | dict) -> tuple[list, str]:
    """The list of raw stages, and a name for messages, from a path, JSON text or object."""
    name = "pipeline"
    spec: Any = spec_or_path
    if isinstance(spec_or_path, Path) or (isinstance(spec_or_path, str)
                                          and not spec_or_path.lstrip().startswith(("[", "{"))):
        path = Path(spec_or_path)
        name = str(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise PipelineError(f"{path}: no such pipeline file") from None
        except (OSError, UnicodeDecodeError) as error:
            raise PipelineError(f"{path}: cannot read: {error}") from None
        spec = _loads(text, name)
    elif isinstance(spec_or_path, str):
        spec = _loads(spec_or_path, name)
    if isinstance(spec, dict):
        if "pipeline" not in spec:
            raise PipelineError(f"{name}: a pipeline object needs a 'pipeline' array")
        spec = spec["pipeline"]
    if not isinstance(spec, list) or not spec:
        raise PipelineError(f"{name}: a pipeline is a non-empty JSON array of stages")
    if len(spec) > MAX_STAGES:
        raise PipelineError(f"{name}: {len(spec):,} stages; a pipeline may have at most {MAX_STAGES:,}")
    return spec, name


#: Deepest nesting of arrays and objects a pipeline may have (PDAL's need 4: a
#: pipeline, a stage, an option's list, a list in it); deeper JSON is refused
#: before it is parsed, as the parser recurses once per level.
MAX_DEPTH = 64
#: Most stages in one pipeline: each keeps its view of the points, so memory grows
#: with the count; real pipelines have a handful.
MAX_STAGES = 1000
_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')


def json_depth(text: str) -> int:
    """How deep arrays and objects nest in JSON ``text`` (brackets in strings not counted).

    >>> json_depth('[{"type": "filters.range", "limits": "Z[0:1]"}]')
    2
    """
    brackets = np.frombuffer(_JSON_STRING.sub('""', text).encode("utf-8", "replace"), np.uint8)
    step = np.isin(brackets, (ord("["), ord("{"))).astype(np.int64) \
        - np.isin(brackets, (ord("]"), ord("}")))
    return int(np.cumsum(step).max(initial=0))


def _loads(text: str, name: str) -> Any:
    depth = json_depth(text)
    if depth > MAX_DEPTH:
        raise PipelineError(f"{name}: JSON nested {depth} deep; a pipeline nests at most {MAX_DEPTH} deep")
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise PipelineError(f"{name}:{error.lineno}:{error.colno}: invalid JSON: {error.msg}") from None


def _infer_type(filename: str, reader: bool, where: str) -> str:
    lowered = filename.lower()
    if lowered.endswith(".copc.laz"):
        raise PipelineError(f"{where}: {filename} would be readers/writers.copc, which the native "
                            "executor lacks; give \"type\": \"readers.las\" to read it as LAZ")
    table = _READER_SUFFIXES if reader else _WRITER_SUFFIXES
    suffix = Path(lowered).suffix
    if suffix not in table:
        raise PipelineError(f"{where}: cannot infer a {'reader' if reader else 'writer'} for "
                            f"{filename!r}; the native executor knows {', '.join(sorted(table))}")
    return table[suffix]


def normalise(raw_stages: list, name: str = "pipeline") -> list[dict]:
    """Raw stages -> dicts with explicit ``type``, ``tag`` and ``inputs`` (PDAL's rules)."""
    stages: list[dict] = []
    last = len(raw_stages) - 1
    counters: dict[str, int] = {}
    tags: set[str] = set()
    pending: list[str] = []  # outputs feeding the next stage without explicit inputs
    for i, raw in enumerate(raw_stages):
        where = f"{name}: stage {i + 1}"
        if isinstance(raw, str):
            raw = {"filename": raw}
        if not isinstance(raw, dict):
            raise PipelineError(f"{where}: a stage is an object or a filename string, got {json.dumps(raw)}")
        stage = dict(raw)
        if "type" not in stage:
            if "filename" not in stage:
                raise PipelineError(f"{where}: has neither 'type' nor 'filename'")
            # PDAL: a typeless last stage (of several) is a writer, any other a reader.
            stage["type"] = _infer_type(str(stage["filename"]), not (i == last and i > 0), where)
        stage_type = stage["type"]
        if not isinstance(stage_type, str) or not stage_type.startswith(_KNOWN_PREFIXES):
            raise PipelineError(f"{where}: 'type' must name a PDAL stage such as readers.las, got "
                                f"{json.dumps(stage_type)}")
        tag = stage.get("tag")
        if tag is None:
            counters[stage_type] = counters.get(stage_type, 0) + 1
            tag = f"{stage_type.replace('.', '_')}{counters[stage_type]}"
        if not isinstance(tag, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", tag):
            raise PipelineError(f"{where}: tag {json.dumps(tag)} must be letters, digits and '_'")
        if tag in tags:
            raise PipelineError(f"{where}: tag {tag!r} is used twice")
        tags.add(tag)
        stage["tag"] = tag
        is_reader = stage_type.startswith("readers.")
        if "inputs" in stage:
            inputs = stage["inputs"]
            if isinstance(inputs, str):
                inputs = [inputs]
            if not isinstance(inputs, list) or not all(isinstance(t, str) for t in inputs):
                raise PipelineError(f"{where}: 'inputs' must be a tag or a list of tags")
            if is_reader and inputs:
                raise PipelineError(f"{where}: a reader ({stage_type}) takes no inputs")
            for t in inputs:
                if t not in tags or t == tag:
                    raise PipelineError(f"{where}: input {t!r} is not the tag of an earlier stage")
            stage["inputs"] = list(inputs)
        else:
            stage["inputs"] = [] if is_reader else list(pending)
        if not is_reader and not stage["inputs"]:
            raise PipelineError(f"{where}: {stage_type} has no input (no reader before it)")
        pending = pending + [tag] if is_reader else [tag]
        stages.append(stage)
    return stages


# --- overrides --------------------------------------------------------------------

def parse_override_args(args: Iterable[str]) -> dict[str, str]:
    """``["--readers.las.filename=a.las", "--filters.icp.max_dist", "2"]`` -> dict."""
    items = list(args)
    out: dict[str, str] = {}
    i = 0
    while i < len(items):
        item = items[i]
        if not item.startswith("--"):
            raise PipelineError(f"unexpected argument {item!r}; stage options look like "
                                "--readers.las.filename=FILE")
        key, sep, value = item[2:].partition("=")
        if not sep:
            if i + 1 >= len(items):
                raise PipelineError(f"option {item} needs a value")
            value = items[i + 1]
            i += 1
        if key.count(".") < 1:
            raise PipelineError(f"option --{key}: expected --STAGE.OPTION=VALUE "
                                "(STAGE a type such as readers.las, or stage.TAG, or a tag)")
        out[key] = value
        i += 1
    return out


def apply_overrides(stages: list[dict], overrides: Mapping[str, Any] | Iterable[str] | None) -> list[dict]:
    """Set options from the command line: ``readers.las.filename`` (every stage of
    that type), ``stage.TAG.option`` (PDAL's form for a tag) or ``TAG.option``."""
    if not overrides:
        return stages
    if not isinstance(overrides, Mapping):
        overrides = parse_override_args(overrides)
    stages = [dict(s) for s in stages]

    def by_tag_last(item: tuple[str, Any]) -> int:
        # A tag names one stage, a type possibly several: the specific one wins.
        parts = item[0].lstrip("-").split(".")
        return 0 if f"{parts[0]}." in _KNOWN_PREFIXES and parts[0] != "stage" else 1

    for key, value in sorted(overrides.items(), key=by_tag_last):
        key = key.lstrip("-")
        parts = key.split(".")
        if parts[0] == "stage" and len(parts) >= 3:
            targets = [s for s in stages if s["tag"] == parts[1]]
            option, what = ".".join(parts[2:]), f"tag {parts[1]!r}"
        elif f"{parts[0]}." in _KNOWN_PREFIXES and len(parts) >= 3:
            stage_type = f"{parts[0]}.{parts[1]}"
            targets = [s for s in stages if s["type"] == stage_type]
            option, what = ".".join(parts[2:]), f"type {stage_type}"
        else:
            targets = [s for s in stages if s["tag"] == parts[0]]
            option, what = ".".join(parts[1:]), f"tag {parts[0]!r}"
        if not targets or not option:
            raise PipelineError(f"override --{key}: no stage with {what} in the pipeline "
                                f"(tags: {', '.join(s['tag'] for s in stages)})")
        if option in STRUCTURAL:
            raise PipelineError(f"override --{key}: cannot override {option!r}")
        for stage in targets:
            stage[option] = value
    return stages
