"""``hdgis rasterize``: a labelled cloud as Cloud-Optimised GeoTIFFs (class, heights, intensity, count)."""

from __future__ import annotations

from pathlib import Path

import click

from hdgis.cli._options import classes_option, FiniteRange, overwrite_option


@click.command()
@click.argument("cloud_path", metavar="CLOUD", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Class raster, .tif; the other rasters are written beside it as OUT.dsm.tif, "
                   "OUT.dtm.tif, OUT.intensity.tif, OUT.count.tif, with the QGIS style OUT.qml.")
@click.option("--cell", type=FiniteRange(0, min_open=True), default=0.5, show_default=True,
              help="Cell size (m, the cloud's CRS units).")
@classes_option(help="Class catalog TOML for codes, colours and ground classes (default: the shipped one).")
@overwrite_option()
def rasterize(cloud_path: Path, output: Path, cell: float, classes: Path | None, overwrite: bool) -> None:
    """Grid CLOUD (.las/.laz) into COG rasters in its CRS.

    OUT.tif holds each cell's majority class (ASPRS code) with the catalog's colour
    table; OUT.dsm.tif height min/max/mean; OUT.dtm.tif the mean height of ground-class
    points; OUT.intensity.tif mean intensity; OUT.count.tif points per cell. Empty
    cells are nodata.

    \b
    Example:
      hdgis rasterize labelled.laz -o labelled.tif --cell 0.25
    """
    from hdgis._atomic import check_outputs
    from hdgis.catalog import load_catalog
    from hdgis.lasio import read_cloud
    from hdgis.rasterize import grid_cloud, output_paths, write_rasters

    check_outputs(output_paths(output).values(), overwrite, inputs=[cloud_path, classes])
    catalog = load_catalog(classes)
    grids = grid_cloud(read_cloud(cloud_path), cell=cell, catalog=catalog)
    written = write_rasters(grids, output, catalog, overwrite=overwrite)
    rows, cols = grids.shape
    click.echo(f"wrote {rows:,} x {cols:,} cells of {cell:g} m: {', '.join(str(p) for p in written.values())}")
