"""``hdgis pipeline``: run, validate and list PDAL JSON pipelines.

A thin layer over :mod:`hdgis.pdal`; stage options are overridden the way
``pdal pipeline`` takes them (``--readers.las.filename=scan.las``,
``--stage.fixed.filename=...``, ``--filters.icp.max_dist=2``).
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from hdgis.cli._options import overwrite_option

_OVERRIDES_HELP = ("Stage options as PDAL takes them: --TYPE.OPTION=VALUE (every stage of that type), "
                   "--stage.TAG.OPTION=VALUE or --TAG.OPTION=VALUE.")
_PASS_THROUGH = {"ignore_unknown_options": True, "allow_extra_args": True}


@click.group("pipeline")
def pipeline() -> None:
    """Run PDAL JSON pipelines (real PDAL when installed, else hdgis' native executor)."""


def _spec(pipeline_file: Path):
    """The pipeline to load: the file, or for ``-`` the JSON read from standard input."""
    import sys

    from hdgis.cli._stdio import is_stdio
    from hdgis.errors import PipelineError

    if not is_stdio(pipeline_file):
        return pipeline_file
    text = sys.stdin.read()
    if not text.lstrip().startswith(("[", "{")):
        raise PipelineError("<stdin>: expected a JSON pipeline (an array of stages or {\"pipeline\": [...]})")
    return text


@pipeline.command("run", context_settings=_PASS_THROUGH, epilog=_OVERRIDES_HELP)
@click.argument("pipeline_file", type=click.Path(dir_okay=False, allow_dash=True, path_type=Path))
@click.option("--engine", type=click.Choice(["auto", "pdal", "native"]), default="auto",
              show_default=True, help="Who runs it: PDAL if installed (auto), PDAL, or hdgis.")
@click.option("--metadata", "metadata_path", type=click.Path(dir_okay=False, allow_dash=True, path_type=Path),
              help="Write PDAL-style metadata ({\"stages\": ...}) to this JSON file (- : standard output).")
@overwrite_option()
@click.argument("overrides", nargs=-1, type=click.UNPROCESSED)
def run(pipeline_file: Path, engine: str, metadata_path: Path | None, overwrite: bool,
        overrides: tuple[str, ...]) -> None:
    """Run PIPELINE_FILE (- : read it from standard input) through PDAL, or the native
    executor without it.

    \b
    Example:
      hdgis pipeline run pipelines/decimate.json \\
          --readers.las.filename=scan.las --writers.las.filename=scan_0.2m.las
      cat p.json | hdgis pipeline run - --metadata - | jq .stages
    """
    from hdgis._atomic import check_outputs
    from hdgis.cli._stdio import files, is_stdio, write_text
    from hdgis.pdal import parse_override_args, resolve_pipeline, run_pipeline
    from hdgis.pdal.pipeline import stage_files

    parsed = parse_override_args(overrides)
    spec = _spec(pipeline_file)
    err = is_stdio(metadata_path)
    if metadata_path is not None:  # refuse before the (possibly long) run, not after
        readers, writers = stage_files(resolve_pipeline(spec, parsed))
        check_outputs(files([metadata_path]), overwrite, inputs=files([pipeline_file, *readers, *writers]))
    result = run_pipeline(spec, parsed, engine, overwrite=overwrite)
    points = sum(len(v) for v in result.views)
    click.echo(f"{pipeline_file}: {len(result.views)} view(s), {points} point(s) [{result.engine}]", err=err)
    icp = result.metadata.get("filters.icp")
    if isinstance(icp, dict) and "composed" in icp:
        click.echo(f"filters.icp: converged {str(icp.get('converged')).lower()}, "
                   f"fitness {float(icp.get('fitness', float('nan'))):.6g}", err=err)
        click.echo("composed:\n" + icp["composed"], err=err)
    if metadata_path is not None:
        write_text(metadata_path, json.dumps(result.to_pdal_metadata(), indent=2, default=str) + "\n",
                   overwrite)


@pipeline.command("validate", context_settings=_PASS_THROUGH, epilog=_OVERRIDES_HELP)
@click.argument("pipeline_file", type=click.Path(dir_okay=False, allow_dash=True, path_type=Path))
@overwrite_option(help="Don't count existing outputs as errors.")
@click.argument("overrides", nargs=-1, type=click.UNPROCESSED)
def validate(pipeline_file: Path, overwrite: bool, overrides: tuple[str, ...]) -> None:
    """Check PIPELINE_FILE for the native executor without running it."""
    from hdgis.pdal import parse_override_args, validate_pipeline
    from hdgis.pdal.pipeline import native_only_options

    stages = validate_pipeline(_spec(pipeline_file), parse_override_args(overrides), overwrite=overwrite)
    for i, stage in enumerate(stages, 1):
        inputs = f" <- {', '.join(stage['inputs'])}" if stage["inputs"] else ""
        click.echo(f"{i:2d}. {stage['tag']}: {stage['type']}{inputs}")
    hdgis_only = native_only_options(stages)
    if hdgis_only:
        click.echo(f"note: {', '.join(hdgis_only)} are hdgis-only; real PDAL would refuse them")
    click.echo(f"{pipeline_file}: valid ({len(stages)} stages)")


@pipeline.command("stages")
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
def stages(as_json: bool) -> None:
    """List the stages and options the native executor runs."""
    from hdgis.pdal import NATIVE_STAGES

    if as_json:
        click.echo(json.dumps({name: {"kind": s.kind, "description": s.description,
                                      "options": {k: {"default": _show(o.default), "required": o.required,
                                                      "doc": o.doc, "hdgis_only": o.native_only}
                                                  for k, o in s.options.items()}}
                               for name, s in NATIVE_STAGES.items()}, indent=2))
        return
    for name, stage in NATIVE_STAGES.items():
        click.echo(f"{name}  ({stage.kind}) {stage.description}")
        for key, opt in stage.options.items():
            default = "required" if opt.required else f"default {_show(opt.default)}"
            flag = " [hdgis only]" if opt.native_only else ""
            click.echo(f"    {key}: {opt.doc} ({default}){flag}")


def _show(value) -> str:
    if value is None:
        return "none"
    if isinstance(value, (set, list)) and not value:
        return "none"
    if isinstance(value, bool):
        return str(value).lower()
    return str(value)
