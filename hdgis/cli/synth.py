"""``hdgis synth``: sample a labelled synthetic point cloud from the map."""

from __future__ import annotations

from pathlib import Path

import click

from hdgis.cli._options import (classes_option, config_option, epsilon_option, limited, output_option,
                                overwrite_option)
from hdgis.synth.config import LIMITS, SAMPLING_METHODS


@click.command()
@click.argument("map_path", metavar="MAP", type=click.Path(dir_okay=False, path_type=Path))
@output_option("Output cloud, .las or .laz.")
@click.option("--sampling", type=click.Choice(SAMPLING_METHODS), default="uniform", show_default=True,
              help="uniform: lattice; random: i.i.d.; gaussian: dense near triangle edges.")
@click.option("--density", type=limited(LIMITS, "density"), default=100.0, show_default=True,
              help="Surface points per m².")
@click.option("--volume-density", type=limited(LIMITS, "volume_density"), default=50.0, show_default=True,
              help="Points per m³ inside trees and vegetation (0: surfaces only).")
@click.option("--sigma", "gaussian_sigma", type=limited(LIMITS, "gaussian_sigma"), default=0.5,
              show_default=True,
              help="Gaussian sampling: standard deviation (m) of the distance from an edge.")
@click.option("--seed", type=limited(LIMITS, "seed", int), default=0, show_default=True,
              help="Random seed (same seed, same cloud).")
@click.option("--layers", default="Lane,RoadMark,RoadObject,RoadSignal", show_default=True,
              help="Comma-separated mesh layers to sample.")
@classes_option()
@epsilon_option()
@overwrite_option()
@config_option()
def synth(map_path: Path, output: Path, sampling: str, density: float, volume_density: float,
          gaussian_sigma: float, seed: int, layers: str, classes: Path | None, epsilon: float,
          overwrite: bool) -> None:
    """Sample a labelled synthetic point cloud from MAP (.xodr or .gpkg).

    Every triangle of the map's Lane, RoadMark, RoadObject and RoadSignal
    layers gets DENSITY points per m²; trees and vegetation are filled at
    VOLUME-DENSITY points per m³. Each point carries its class (ASPRS code in
    Classification, the catalog id in class_id) and its source feature
    (layer_id, feature_id).

    \b
    Example:
      hdgis synth town.xodr -o town_synth.laz --density 100 --seed 0
    """
    from hdgis._atomic import check_outputs
    from hdgis.catalog import load_catalog
    from hdgis.cli._config import config_input, resolved_config_path, write_resolved_config
    from hdgis.lasio import write_cloud
    from hdgis.mapio import read_layers
    from hdgis.synth import SynthConfig, sample

    config = SynthConfig(sampling=sampling, density=density, volume_density=volume_density,
                         seed=seed, gaussian_sigma=gaussian_sigma,
                         layers=tuple(name.strip() for name in layers.split(",") if name.strip()))
    resolved = resolved_config_path(output)
    check_outputs([output, resolved], overwrite, inputs=[map_path, classes, config_input()])  # before the work
    catalog = load_catalog(classes)
    result = sample(read_layers(map_path, layers=config.layers, epsilon=epsilon), config, catalog)
    write_cloud(output, result.cloud, overwrite=overwrite, class_table=catalog.lookup_table())
    click.echo(result.summary.table())
    click.echo(f"wrote {len(result.cloud):,} points to {output}")
    write_resolved_config(resolved, overwrite)
