"""``hdgis annotate``: map + scan -> labelled scan and a report, in one command."""

from __future__ import annotations

from pathlib import Path

import click

from hdgis.cli._options import (assume_crs_option, classes_option, config_option, epsilon_option, icp_method_option,
                                limited, min_fitness_option, output_option, overwrite_option, progress_option)
from hdgis.register.config import LIMITS as REGISTER_LIMITS
from hdgis.synth.config import LIMITS as SYNTH_LIMITS


@click.command()
@click.argument("map_path", metavar="MAP", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("scan", metavar="SCAN", type=click.Path(dir_okay=False, path_type=Path))
@output_option("Labelled scan, .las or .laz.")
@click.option("--report", "report_dir", type=click.Path(file_okay=False, path_type=Path),
              help="Folder for the report (figures.json, PNGs, index.html).")
@click.option("--transform", "transform_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Also write the registration as a transform JSON.")
@click.option("--truth-transform", "truth_path", type=click.Path(dir_okay=False, path_type=Path),
              help="The true map -> scan transform (JSON, e.g. a simulated scan's .transform.json): "
                   "the report gives the registration's error against it.")
@icp_method_option()
@click.option("--max-distance", type=limited(REGISTER_LIMITS, "max_distance"),
              help="Final ICP correspondence distance (m).  [default: 0.1]")
@min_fitness_option()
@click.option("--transfer", "transfer_method", type=click.Choice(["map", "knn"]), default="map",
              show_default=True, help="Label transfer method.")
@click.option("--density", type=limited(SYNTH_LIMITS, "density"), default=100.0, show_default=True,
              help="Synthetic cloud: surface points per m².")
@assume_crs_option()
@classes_option()
@epsilon_option()
@progress_option()
@overwrite_option()
@config_option()
def annotate(map_path: Path, scan: Path, output: Path, report_dir: Path | None,
             transform_path: Path | None, truth_path: Path | None, method: str, max_distance: float | None,
             min_fitness: float, transfer_method: str, density: float, assume_crs: str | None,
             classes: Path | None, epsilon: float, progress: bool, overwrite: bool) -> None:
    """Label SCAN from MAP (.xodr or .gpkg): layers -> synthetic cloud -> decimate ->
    register -> transfer, with a progress bar per stage.

    A map in another CRS than the scan is reprojected to the scan's (with a notice):
    the labels, the transform and the report are in the scan's CRS. Nothing is
    written when the registration fails (exit status 3).

    \b
    Example:
      hdgis annotate town.xodr scan.laz -o labelled.laz --report report/
    """
    from hdgis._atomic import check_not_input, check_outputs
    from hdgis._extras import require_extra
    from hdgis.annotate import REPORT_FILES, AnnotateConfig, annotate as run, write_report
    from hdgis.catalog import load_catalog
    from hdgis.cli._config import config_input, resolved_config_path, write_resolved_config
    from hdgis.errors import OutputError
    from hdgis.lasio import write_cloud
    from hdgis.register import RegistrationConfig, read_transform, write_transform
    from hdgis.synth import SynthConfig
    from hdgis.transfer import TransferConfig

    require_extra("register", "annotate")
    inputs = [map_path, scan, classes, truth_path, config_input()]
    resolved = resolved_config_path(output)
    check_outputs([output, transform_path, resolved], overwrite, inputs)
    if truth_path is not None and report_dir is None:
        raise click.UsageError("--truth-transform is reported in --report FOLDER; give one")
    truth = None if truth_path is None else read_transform(truth_path)
    if report_dir is not None:
        check_not_input([output, transform_path, resolved, *(report_dir / name for name in REPORT_FILES)], inputs)
    if report_dir is not None and report_dir.exists() and (
            not report_dir.is_dir() or (any(report_dir.iterdir()) and not overwrite)):
        raise OutputError(f"{report_dir}: exists and is not an empty folder; pass --overwrite")
    catalog = load_catalog(classes)
    config = AnnotateConfig(
        synth=SynthConfig(density=density),
        registration=RegistrationConfig(method=method, max_distance=max_distance, min_fitness=min_fitness),
        transfer=TransferConfig(method=transfer_method),
        epsilon=epsilon, catalog=None if classes is None else str(classes), assume_crs=assume_crs,
        progress=progress)
    result = run(map_path, scan, config)
    click.echo(result.registration.summary())
    if result.intensity is not None:
        click.echo(result.intensity.summary())
    write_cloud(output, result.labelled, overwrite=overwrite, class_table=catalog.lookup_table())
    click.echo(f"wrote {len(result.labelled):,} labelled points to {output}")
    write_resolved_config(resolved, overwrite)
    if transform_path is not None:
        write_transform(transform_path, result.registration, overwrite)
        click.echo(f"wrote {transform_path}")
    if result.evaluation is not None:
        click.echo(f"against the scan's truth: overall accuracy {result.evaluation.accuracy:.4f}, "
                   f"mIoU {result.evaluation.miou:.4f}")
    if report_dir is not None:
        index = write_report(result, report_dir, overwrite=True, truth_transform=truth)
        click.echo(f"wrote the report to {index}")
