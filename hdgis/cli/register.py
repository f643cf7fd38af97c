"""``hdgis register``: align the synthetic (map) cloud onto a scan with ICP."""

from __future__ import annotations

from pathlib import Path

import click

from hdgis.cli._options import (assume_crs_option, classes_option, config_option, icp_method_option, limited,
                                min_fitness_option, output_option, overwrite_option)
from hdgis.register.config import LIMITS


@click.command()
@click.argument("synthetic", metavar="SYNTH", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("scan", metavar="SCAN", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, allow_dash=True, path_type=Path),
              help="Transform JSON (matrix, PDAL 'composed' string, figures); - : standard output, "
                   "the figures then on stderr.")
@click.option("--apply-to", type=click.Path(dir_okay=False, path_type=Path),
              help="Also write SYNTH moved onto SCAN to this .las/.laz.")
@icp_method_option()
@click.option("--max-distance", type=limited(LIMITS, "max_distance"),
              help="Final maximum correspondence distance (m); "
              "fitness and inlier RMSE are measured at it.  [default: 0.1]")
@click.option("--max-iterations", type=limited(LIMITS, "max_iterations", int),
              help="Iteration cap of the final stage.  [default: 60]")
@min_fitness_option()
@click.option("--init", "init_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Initial guess: a transform JSON (default identity).")
@assume_crs_option("a cloud")
@classes_option(help="Class catalog TOML (class names in the per-class table).")
@overwrite_option()
@config_option()
def register(synthetic: Path, scan: Path, output: Path, apply_to: Path | None, method: str,
             max_distance: float | None, max_iterations: int | None, min_fitness: float,
             init_path: Path | None, assume_crs: str | None, classes: Path | None,
             overwrite: bool) -> None:
    """Find the rigid transform that maps SYNTH (the map's cloud, moving) onto SCAN (fixed).

    Coarse-to-fine point-to-plane ICP (small_gicp), trees and vegetation left out.
    Prints fitness and inlier RMSE as Open3D defines them (at the final maximum
    distance), the point-to-plane RMSE, the transform and the per-class RMSE table.
    A registration that does not converge or fits too little exits with status 3
    and writes nothing.

    \b
    Example:
      hdgis register town_synth.laz scan.laz -o T.json --apply-to synth_on_scan.laz
      hdgis register town_synth.laz scan.laz -o - | jq .composed
    """
    from hdgis._atomic import check_outputs
    from hdgis._extras import require_extra
    from hdgis.catalog import load_catalog
    from hdgis.cli._stdio import check_moving_fixed, files, is_stdio, write_text
    from hdgis.cli._config import config_input, resolved_config_path, write_resolved_config
    from hdgis.lasio import PointCloud, read_cloud, write_cloud
    from hdgis.register import (RegistrationConfig, apply_transform, format_class_table,
                                per_class_rmse, read_transform, register as run)
    from hdgis.register.figures import transform_json

    require_extra("register", "register")
    err = is_stdio(output)  # the transform on stdout: what people read goes to stderr
    resolved = None if err else resolved_config_path(output)
    check_outputs(files([output, apply_to, resolved]), overwrite,
                  inputs=[synthetic, scan, init_path, classes, config_input()])
    init = None if init_path is None else read_transform(init_path)
    config = RegistrationConfig(method=method, max_distance=max_distance,
                                max_iterations=max_iterations, min_fitness=min_fitness, init=init)
    catalog = load_catalog(classes)
    source = read_cloud(synthetic)
    target = read_cloud(scan)
    check_moving_fixed(synthetic, source, scan, target, "register")
    result = run(source, target, config, assume_crs=assume_crs, catalog=catalog,
                 progress=lambda s: click.echo(
                     f"stage {s['stage']}: voxel {s['voxel']:g} m, max distance {s['max_distance']:g} m, "
                     f"{s['iterations']} iterations, {s['inlier_fraction']:.3f} inliers, "
                     f"{s['seconds']:.1f} s", err=True))
    click.echo(result.summary(), err=err)
    click.echo("transform (synthetic -> scan):", err=err)
    for row in result.transform:
        click.echo("  " + "  ".join(f"{v:16.6f}" for v in row), err=err)
    click.echo(f"composed: {result.composed}", err=err)
    rows = []
    if "class_id" in source.dims:
        rows = per_class_rmse(result, source.dims["class_id"], {c.id: c.name for c in catalog.classes})
        click.echo(format_class_table(rows), err=err)
    if apply_to is not None:  # before the transform: its JSON on stdout comes last, whole
        moved = PointCloud(apply_transform(source.xyz, result.transform), source.dims,
                           target.crs or source.crs)
        write_cloud(apply_to, moved, overwrite=overwrite, class_table=catalog.lookup_table())
        click.echo(f"wrote {apply_to}", err=err)
    write_text(output, transform_json(result, {"per_class": rows, "source": str(synthetic),
                                               "target": str(scan)}), overwrite)
    if not err:
        click.echo(f"wrote {output}")
    if resolved is not None:
        write_resolved_config(resolved, overwrite)
