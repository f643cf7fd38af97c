"""PDAL JSON pipelines: validation and native execution of stages resolved by
:mod:`hdgis.pdal.spec` (the pipeline document: JSON, PDAL's stage rules, overrides).
"""

from __future__ import annotations

import copy
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hdgis.errors import PipelineError
from hdgis.lasio import PointCloud
from hdgis.pdal.las import View
from hdgis.pdal.options import Opt, parse_option
from hdgis.pdal.spec import STRUCTURAL, apply_overrides, load_spec, normalise
from hdgis.pdal.stagedef import COMMON_OPTIONS, Context, Stage
from hdgis.pdal.stages import NATIVE_STAGES

log = logging.getLogger(__name__)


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
            if key in STRUCTURAL:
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
