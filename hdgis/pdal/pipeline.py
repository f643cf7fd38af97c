"""PDAL JSON pipelines: parsing, command-line overrides, validation, native execution.

A pipeline is what ``pdal pipeline`` reads: a JSON array of stages, or an
object ``{"pipeline": [...]}``. A stage is an object with ``type`` (or just a
``filename``, whose extension gives the type) and options, or a bare filename
string. Stages without ``inputs`` take the previous stage; consecutive readers
all feed the next filter, as in PDAL.
"""

from __future__ import annotations

import copy
import json
import logging
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hdgis.errors import PipelineError
from hdgis.lasio import PointCloud
from hdgis.pdal.las import View
from hdgis.pdal.options import Opt, parse_option
from hdgis.pdal.stagedef import COMMON_OPTIONS, Context, Stage
from hdgis.pdal.stages import NATIVE_STAGES

log = logging.getLogger(__name__)

_STRUCTURAL = {"type", "tag", "inputs"}
_READER_SUFFIXES = {".las": "readers.las", ".laz": "readers.las"}
_WRITER_SUFFIXES = {".las": "writers.las", ".laz": "writers.las"}
_KNOWN_PREFIXES = ("readers.", "filters.", "writers.")


@dataclass
class PipelineResult:
    """What a pipeline run produced.

    ``views``: the point views of the terminal stages (what PDAL's Python
    binding calls ``arrays``), as :class:`~hdgis.lasio.PointCloud`.
    ``metadata``: per stage type, the stage's metadata node (a list when several
    stages share a type), with PDAL's keys. ``tags``: stage tag -> metadata node.
    ``engine``: "native", "pdal-python" or "pdal-cli".
    """

    views: list[PointCloud]
    metadata: dict[str, Any]
    engine: str
    tags: dict[str, dict] = field(default_factory=dict)
    pipeline: list[dict] = field(default_factory=list)

    def stage(self, tag_or_type: str) -> dict:
        """The metadata node of the stage with this tag (or the only stage of this type)."""
        if tag_or_type in self.tags:
            return self.tags[tag_or_type]
        node = self.metadata.get(tag_or_type)
        if isinstance(node, dict):
            return node
        if isinstance(node, list):
            raise KeyError(f"{len(node)} stages of type {tag_or_type}; ask by tag")
        raise KeyError(tag_or_type)

    def to_pdal_metadata(self) -> dict:
        """The document ``pdal pipeline --metadata`` writes: ``{"stages": {...}}``."""
        return {"stages": self.metadata}


# --- loading ----------------------------------------------------------------------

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
        if option in _STRUCTURAL:
            raise PipelineError(f"override --{key}: cannot override {option!r}")
        for stage in targets:
            stage[option] = value
    return stages


# --- validation -------------------------------------------------------------------

def native_only_options(stages: list[dict]) -> list[str]:
    """``type.option`` for every hdgis-only option used (real PDAL would refuse them)."""
    found = []
    for s in stages:
        definition = NATIVE_STAGES.get(s["type"])
        if definition:
            found += [f"{s['type']}.{k}" for k in s
                      if k in definition.options and definition.options[k].native_only]
    return found


def build_stages(stages: list[dict], name: str = "pipeline") -> list[Stage]:
    """Check every stage's type and options and parse their values (no file access)."""
    built: list[Stage] = []
    for i, raw in enumerate(stages):
        stage_type = raw["type"]
        label = f"{name}: stage {i + 1} ({stage_type}, tag {raw['tag']!r})"
        definition = NATIVE_STAGES.get(stage_type)
        if definition is None:
            raise PipelineError(f"{label}: stage {stage_type!r} is not supported by the native "
                                f"executor (it runs: {', '.join(sorted(NATIVE_STAGES))}); "
                                "install PDAL to run it")
        schema: dict[str, Opt] = {**definition.options, **COMMON_OPTIONS}
        options: dict[str, Any] = {}
        for key, value in raw.items():
            if key in _STRUCTURAL:
                continue
            if key not in schema:
                raise PipelineError(f"{label}: unknown option {key!r} for {stage_type} "
                                    f"(it takes: {', '.join(sorted(definition.options)) or 'no options'})")
            options[key] = parse_option(label, key, schema[key], value)
        for key, opt in definition.options.items():
            if key not in options:
                if opt.required:
                    raise PipelineError(f"{label}: option {key!r} is required")
                options[key] = copy.copy(opt.default)
        built.append(Stage(i, stage_type, raw["tag"], list(raw["inputs"]), options, dict(raw)))
    return built


def validate(spec_or_path: str | Path | list | dict, overrides: Any = None, *,
             overwrite: bool = False) -> list[Stage]:
    """Check a whole pipeline for the native executor, touching no output.

    Refuses (with :class:`~hdgis.errors.PipelineError` naming the stage) an
    unknown stage or option, a bad option value, a missing input file, an
    output that exists (unless ``overwrite``) or whose folder is missing.
    """
    raw, name = load_spec(spec_or_path)
    resolved = apply_overrides(normalise(raw, name), overrides)
    check_files(resolved, name)
    return validate_stages(resolved, name, overwrite=overwrite)


def stage_files(resolved: list[dict]) -> tuple[list[str], list[str]]:
    """The files that the readers read and the writers write (a ``#`` name as its first file)."""
    def files(kind: str) -> list[str]:
        return [str(s["filename"]) for s in resolved
                if str(s.get("type", "")).startswith(kind) and isinstance(s.get("filename"), str)]
    return files("readers."), [f.replace("#", "1", 1) for f in files("writers.")]


def check_files(resolved: list[dict], name: str = "pipeline") -> None:
    """Refuse a writer whose file is a reader's, another writer's or the pipeline file itself.

    Raises :class:`~hdgis.errors.OutputIsInputError` (exit status 2), even with overwrite.
    """
    from hdgis._atomic import check_not_input

    readers, writers = stage_files(resolved)
    spec = [name] if name != "pipeline" else []  # load_spec names a pipeline read from a file by it
    check_not_input(writers, [*readers, *spec])


def validate_stages(resolved: list[dict], name: str = "pipeline", *, overwrite: bool = False) -> list[Stage]:
    """:func:`validate` for stages already resolved by :func:`normalise`/:func:`apply_overrides`."""
    stages = build_stages(resolved, name)
    ctx = Context(overwrite=overwrite, upstream_outputs=_upstream_outputs(stages))
    for stage in stages:
        definition = NATIVE_STAGES[stage.type]
        if definition.check is not None:
            try:
                definition.check(stage, ctx)
            except PipelineError as error:
                message = str(error)
                raise PipelineError(message if message.startswith(name) else f"{name}: {message}") from None
            except Exception as error:  # an OutputError from check_output, say
                if hasattr(error, "exit_code"):
                    raise PipelineError(f"{name}: {stage.label}: {error}") from None
                raise
    return stages


def _upstream_outputs(stages: list[Stage]) -> dict[str, set[str]]:
    """Per stage, the files written by writers among its (transitive) inputs.

    Both PDAL and the native executor run a stage's inputs before it, so such
    a file exists by the time the stage reads it (annotate.json relies on it).
    """
    by_tag = {s.tag: s for s in stages}
    made: dict[str, set[str]] = {}
    for stage in stages:
        files: set[str] = set()
        for tag in stage.inputs:
            files |= made[tag]
            upstream = by_tag[tag]
            if upstream.type.startswith("writers.") and "filename" in upstream.options:
                files.add(str(Path(upstream.options["filename"]).resolve()))
        made[stage.tag] = files
    return made


# --- execution --------------------------------------------------------------------

def run_native(stages: list[Stage], *, overwrite: bool = False) -> PipelineResult:
    """Run validated stages; outputs of stages nobody consumes are the result."""
    from hdgis.pdal.las import header_info

    headers = [header_info(s.options["filename"]) for s in stages if s.type == "readers.las"]
    ctx = Context(overwrite=overwrite, forward_headers=headers)
    outputs: dict[str, list[View]] = {}
    nodes: list[tuple[Stage, dict]] = []
    consumed = {t for s in stages for t in s.inputs}
    for stage in stages:
        views = [v for tag in stage.inputs for v in outputs[tag]]
        log.info("%s: %d input view(s)", stage.label, len(views))
        produced, metadata = NATIVE_STAGES[stage.type].run(stage, views, ctx)
        outputs[stage.tag] = produced
        nodes.append((stage, metadata))
    metadata: dict[str, Any] = {}
    for stage, node in nodes:
        if stage.type in metadata:
            if not isinstance(metadata[stage.type], list):
                metadata[stage.type] = [metadata[stage.type]]
            metadata[stage.type].append(node)
        else:
            metadata[stage.type] = node
    terminal = [v.cloud for s in stages if s.tag not in consumed for v in outputs[s.tag]]
    return PipelineResult(terminal, metadata, "native", {s.tag: n for s, n in nodes},
                          [s.raw for s in stages])
