"""``hdgis render``: a PNG of a point cloud, bird's-eye and oblique views side by side."""

from __future__ import annotations

from pathlib import Path

import click

from hdgis.cli._options import classes_option, output_option, overwrite_option


@click.command()
@click.argument("cloud_path", metavar="CLOUD", type=click.Path(dir_okay=False, path_type=Path))
@output_option("Output PNG.")
@click.option("--by", "color_by", default="class", show_default=True,
              help="class, intensity, truth, prediction, classification, z or any dimension name.")
@click.option("--views", default="top,oblique", show_default=True,
              help="Comma-separated views: top, oblique.")
@click.option("--width", type=click.IntRange(64, 8000), default=1200, show_default=True,
              help="Width of each view in pixels.")
@click.option("--point-size", type=click.IntRange(1, 8), default=None,
              help="Splat size in pixels (default: from the point density).")
@classes_option(help="Class catalog TOML for the colours (default: the shipped one).")
@click.option("--title", default=None, help="Figure title (default: point count and colouring).")
@overwrite_option()
def render(cloud_path: Path, output: Path, color_by: str, views: str, width: int,
           point_size: int | None, classes: Path | None, title: str | None, overwrite: bool) -> None:
    """Render CLOUD (.las/.laz) to a PNG coloured by class or intensity.

    \b
    Example:
      hdgis render town_synth.laz -o town.png --by class
    """
    from hdgis._atomic import check_outputs
    from hdgis.catalog import load_catalog
    from hdgis.lasio import read_cloud
    from hdgis.render import render_cloud

    check_outputs([output], overwrite, inputs=[cloud_path, classes])
    catalog = load_catalog(classes)
    cloud = read_cloud(cloud_path)
    names = tuple(v.strip() for v in views.split(",") if v.strip())
    render_cloud(cloud, output, color_by=color_by, views=names, width=width, catalog=catalog,
                 title=title, overwrite=overwrite, point_size=point_size)
    click.echo(f"wrote {output}")
