"""``hdgis mapbuild``: HD-map elements from a labelled point cloud, as a GeoPackage."""

from __future__ import annotations

from pathlib import Path

import click

from hdgis.cli._options import classes_option, overwrite_option


@click.command()
@click.argument("labelled", metavar="LABELLED.laz", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, path_type=Path),
              metavar="ELEMENTS.gpkg", help="GeoPackage to write.")
@click.option("--dim", default="class_id", show_default=True,
              help="Dimension holding the class ids (class_id of annotate/predict, or truth).")
@click.option("--min-points", type=click.IntRange(2), default=8, show_default=True,
              help="Fewest points an element is built from.")
@classes_option()
@overwrite_option("Replace an existing output.")
def mapbuild(labelled: Path, output: Path, dim: str, min_points: int, classes: Path | None, overwrite: bool) -> None:
    """Build poles, lamps, signs, lights, trees, buildings, road marks, lane lines and curbs
    from the labelled points of LABELLED (layers and fields of xodr2gpkg, the cloud's CRS).

    \b
    Examples:
      hdgis annotate map.xodr scan.laz -o labelled.laz
      hdgis mapbuild labelled.laz -o elements.gpkg
    """
    from hdgis._atomic import check_outputs
    from hdgis._extras import require_extra
    from hdgis.catalog import load_catalog
    from hdgis.lasio import read_cloud
    from hdgis.mapbuild import build_elements, write_elements

    require_extra("mapbuild", "mapbuild")
    check_outputs([output], overwrite, inputs=[labelled, classes])
    catalog = load_catalog(classes)
    layers = build_elements(read_cloud(labelled), catalog, dim=dim, min_points=min_points)
    write_elements(layers, output, overwrite=overwrite, inputs=[labelled])
    for name, frame in layers.items():
        counts = frame["Type"].value_counts().to_dict() if len(frame) else {}
        click.echo(f"{name}: {len(frame)} ({', '.join(f'{k} {v}' for k, v in sorted(counts.items())) or 'none'})")
    click.echo(f"wrote {output}")
