"""``hdgis transfer``: label a scan from the map and its synthetic cloud."""

from __future__ import annotations

from pathlib import Path

import click

from hdgis.cli._options import (assume_crs_option, classes_option, config_option, epsilon_option, limited,
                                output_option, overwrite_option)

#: Where the ranges of the settings live (imported when an option is parsed, not for --help).
LIMITS = "hdgis.transfer.config"


@click.command()
@click.argument("synthetic", metavar="SYNTH", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("scan", metavar="SCAN", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--map", "map_path", type=click.Path(dir_okay=False, path_type=Path),
              help="The map (.xodr or .gpkg): enables the map-aware transfer; without it, k-NN.")
@output_option("Labelled scan, .las or .laz.")
@click.option("--transform", "transform_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Transform JSON from `hdgis register` (synthetic -> scan).")
@click.option("--method", type=click.Choice(["map", "knn"]), help="Force a method "
              "[default: map with --map, else knn].")
@click.option("--max-distance", type=limited(LIMITS, "max_distance"), default=0.3, show_default=True,
              help="k-NN: beyond this distance (m) a point stays unknown.")
@click.option("--k", type=limited(LIMITS, "k", int), default=5, show_default=True,
              help="k-NN: neighbours that vote.")
@click.option("--ground-tolerance", type=limited(LIMITS, "ground_tolerance"), default=0.12, show_default=True,
              help="Map: |height above mapped ground| (m) of ground-class points.")
@assume_crs_option()
@classes_option()
@epsilon_option()
@overwrite_option()
@config_option()
def transfer(synthetic: Path, scan: Path, map_path: Path | None, output: Path,
             transform_path: Path | None, method: str | None, max_distance: float, k: int,
             ground_tolerance: float, assume_crs: str | None, classes: Path | None, epsilon: float,
             overwrite: bool) -> None:
    """Label the points of SCAN from the map (and SYNTH, its synthetic cloud).

    The clouds come in register's order: SYNTH (moving) first, SCAN (fixed) second;
    the old order SCAN SYNTH is refused (SYNTH is the one with feature_id).

    Adds class_id, confidence and distance, and sets Classification to the catalog's
    ASPRS codes. Points no map element explains (cars, people, unmapped ground)
    stay unknown (-1). A map in another CRS than the scan is reprojected to the
    scan's, as `hdgis register` does (the transform is in the scan's CRS).

    \b
    Example:
      hdgis transfer town_synth.laz scan.laz --map town.xodr --transform T.json -o labelled.laz
    """
    import numpy as np

    from hdgis._atomic import check_outputs
    from hdgis.catalog import load_catalog
    from hdgis.cli._stdio import check_moving_fixed
    from hdgis.cli._config import config_input, resolved_config_path, write_resolved_config
    from hdgis.lasio import read_cloud, write_cloud
    from hdgis.mapio import read_layers
    from hdgis.register import map_in_scan_crs, read_transform
    from hdgis.transfer import TransferConfig, transfer_labels

    resolved = resolved_config_path(output)
    check_outputs([output, resolved], overwrite,
                  inputs=[scan, synthetic, map_path, transform_path, classes, config_input()])
    catalog = load_catalog(classes)
    transform = None if transform_path is None else read_transform(transform_path)
    method = method or ("map" if map_path is not None else "knn")
    if method == "map" and map_path is None:
        raise click.UsageError("--method map needs --map")
    config = TransferConfig(method=method, transform=transform, k=k, max_distance=max_distance,
                            ground_tolerance=ground_tolerance)
    cloud = read_cloud(scan)
    synth = read_cloud(synthetic)
    check_moving_fixed(synthetic, synth, scan, cloud, "transfer")
    layers = read_layers(map_path, epsilon=epsilon) if method == "map" else None
    synth, cloud, layers = map_in_scan_crs(synth, cloud, layers, assume_crs)
    labelled = transfer_labels(cloud, synth, layers, config, catalog)
    write_cloud(output, labelled, overwrite=overwrite, class_table=catalog.lookup_table())
    write_resolved_config(resolved, overwrite)
    ids, counts = np.unique(labelled.dims["class_id"], return_counts=True)
    for cls, count in zip(ids, counts):
        name = catalog.by_id[int(cls)].name if int(cls) in catalog.by_id else str(cls)
        click.echo(f"{int(cls):>4}  {name:<14} {count:>10,}  {count / len(labelled):7.2%}")
    click.echo(f"wrote {len(labelled):,} points to {output} ({method} transfer)")
