"""``hdgis annotate``: map + scan -> labelled scan and a report, in one command."""

from __future__ import annotations

from pathlib import Path

import click

from hdgis.cli._options import classes_option, epsilon_option, limited
from hdgis.register import METHODS
from hdgis.register.config import LIMITS as REGISTER_LIMITS
from hdgis.synth.config import LIMITS as SYNTH_LIMITS


@click.command()
@click.argument("map_path", metavar="MAP", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("scan", metavar="SCAN", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Labelled scan, .las or .laz.")
@click.option("--report", "report_dir", type=click.Path(file_okay=False, path_type=Path),
              help="Folder for the report (figures.json, PNGs, index.html).")
@click.option("--transform", "transform_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Also write the registration as a transform JSON.")
@click.option("--method", type=click.Choice(list(METHODS)), default="point_to_plane", show_default=True,
              help="ICP variant.")
@click.option("--max-distance", type=limited(REGISTER_LIMITS, "max_distance"),
              help="Final ICP correspondence distance (m).  [default: 0.1]")
@click.option("--min-fitness", type=limited(REGISTER_LIMITS, "min_fitness"), default=0.15, show_default=True,
              help="Refuse a registration whose fitness is lower.")
@click.option("--transfer", "transfer_method", type=click.Choice(["map", "knn"]), default="map",
              show_default=True, help="Label transfer method.")
@click.option("--density", type=limited(SYNTH_LIMITS, "density"), default=100.0, show_default=True,
              help="Synthetic cloud: surface points per m².")
@click.option("--assume-crs", help="CRS of the scan or the map when it has none (EPSG code, WKT, PROJ).")
@classes_option()
@epsilon_option()
@click.option("--no-progress", is_flag=True, help="No progress bars on stderr.")
@click.option("--overwrite", is_flag=True, help="Replace existing outputs.")
def annotate(map_path: Path, scan: Path, output: Path, report_dir: Path | None,
             transform_path: Path | None, method: str, max_distance: float | None,
             min_fitness: float, transfer_method: str, density: float, assume_crs: str | None,
             classes: Path | None, epsilon: float, no_progress: bool, overwrite: bool) -> None:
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
    from hdgis.annotate import REPORT_FILES, AnnotateConfig, annotate as run, write_report
    from hdgis.catalog import load_catalog
    from hdgis.errors import OutputError
    from hdgis.lasio import write_cloud
    from hdgis.register import RegistrationConfig, write_transform
    from hdgis.synth import SynthConfig
    from hdgis.transfer import TransferConfig

    inputs = [map_path, scan, classes]
    check_outputs([output, transform_path], overwrite, inputs)
    if report_dir is not None:
        check_not_input([output, transform_path, *(report_dir / name for name in REPORT_FILES)], inputs)
    if report_dir is not None and report_dir.exists() and (
            not report_dir.is_dir() or (any(report_dir.iterdir()) and not overwrite)):
        raise OutputError(f"{report_dir}: exists and is not an empty folder; pass --overwrite")
    catalog = load_catalog(classes)
    config = AnnotateConfig(
        synth=SynthConfig(density=density),
        registration=RegistrationConfig(method=method, max_distance=max_distance, min_fitness=min_fitness),
        transfer=TransferConfig(method=transfer_method),
        epsilon=epsilon, catalog=None if classes is None else str(classes), assume_crs=assume_crs,
        progress=not no_progress)
    result = run(map_path, scan, config)
    click.echo(result.registration.summary())
    if result.intensity is not None:
        click.echo(result.intensity.summary())
    write_cloud(output, result.labelled, overwrite=overwrite, class_table=catalog.lookup_table())
    click.echo(f"wrote {len(result.labelled):,} labelled points to {output}")
    if transform_path is not None:
        write_transform(transform_path, result.registration, overwrite)
        click.echo(f"wrote {transform_path}")
    if result.evaluation is not None:
        click.echo(f"against the scan's truth: overall accuracy {result.evaluation.accuracy:.4f}, "
                   f"mIoU {result.evaluation.miou:.4f}")
    if report_dir is not None:
        index = write_report(result, report_dir, overwrite=True)
        click.echo(f"wrote the report to {index}")
