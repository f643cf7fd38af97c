"""``hdgis xodr2gpkg``: OpenDRIVE -> GeoPackage with GDAL's six XODR layers.

A thin layer over :func:`hdgis.xodr.convert`: it validates the options, calls
the library and prints one line per written layer.
"""

from __future__ import annotations

import math
from pathlib import Path

import click

from hdgis.cli._options import overwrite_option
from hdgis.layers import LAYER_ORDER

EPILOG = """\b
Examples:
  hdgis xodr2gpkg Town03.xodr Town03.gpkg
  hdgis xodr2gpkg map.xodr -o map.gpkg --epsilon 0.05 --layers Lane,RoadMark
  hdgis xodr2gpkg map.xodr -o gdal_like.gpkg --compat gdal --overwrite
"""


def _epsilon(ctx: click.Context, param: click.Parameter, value: float) -> float:
    if not (math.isfinite(value) and value > 0):
        raise click.BadParameter(f"must be a finite number of metres > 0, got {value}")
    return value


def _layers(ctx: click.Context, param: click.Parameter, value: str | None) -> list[str] | None:
    if value is None:
        return None
    names = [name.strip() for name in value.split(",") if name.strip()]
    if not names:
        raise click.BadParameter(f"no layer named; choose from {','.join(LAYER_ORDER)}")
    by_lower = {name.lower(): name for name in LAYER_ORDER}
    unknown = [name for name in names if name.lower() not in by_lower]
    if unknown:
        raise click.BadParameter(f"unknown layer(s) {', '.join(unknown)}; "
                                 f"choose from {','.join(LAYER_ORDER)}")
    chosen = {by_lower[name.lower()] for name in names}
    return [name for name in LAYER_ORDER if name in chosen]  # the dataset's order, no repeats


def _crs(ctx: click.Context, param: click.Parameter, value: str | None):
    if value is None:
        return None
    from hdgis.crs import parse_crs
    from hdgis.errors import InputError

    try:
        return parse_crs(value, "")
    except InputError as error:
        raise click.BadParameter(str(error).lstrip()) from None


@click.command(epilog=EPILOG)
@click.argument("map_path", metavar="MAP.xodr", type=click.Path(path_type=Path))
@click.argument("output_arg", metavar="[OUT.gpkg]", required=False, type=click.Path(path_type=Path))
@click.option("-o", "--output", type=click.Path(path_type=Path), metavar="OUT.gpkg",
              help="GeoPackage to write (or give it as the second argument).")
@click.option("--epsilon", type=float, default=0.1, show_default=True, callback=_epsilon,
              help="Linear-approximation tolerance in metres (> 0): how far the sampled "
                   "lines may deviate from the true curves. GDAL's driver defaults to 1.0, "
                   "which samples spirals only every 10 m; 0.1 keeps lane edges within "
                   "10 cm, the scale of a road mark.")
@click.option("--dissolve-tin", is_flag=True,
              help="One Polygon Z per Lane/RoadMark feature and a Point Z per RoadSignal "
                   "(GDAL's DISSOLVE_TIN); RoadObject stays a mesh.")
@click.option("--layers", "layers", callback=_layers, metavar="NAME[,NAME...]",
              help=f"Only these layers (default all): {','.join(LAYER_ORDER)}.")
@click.option("--crs", callback=_crs, metavar="CRS",
              help="CRS of the map, overriding <geoReference> (EPSG:nnnn, PROJ string, WKT).")
@click.option("--compat", type=click.Choice(["gdal"]), default=None,
              help="Reproduce GDAL's known deviations (ignore <offset>, solid broken marks, "
                   "GDAL's sampling, duplicate signal ids dropped) for parity checks.")
@click.option("--apply-offset/--no-apply-offset", "apply_offset", default=None,
              help="Apply the header <offset> (OpenDRIVE >= 1.6). Default: applied, "
                   "except with --compat gdal.")
@click.option("--engine", type=click.Choice(["native", "gdal", "auto"]), default="native",
              show_default=True,
              help="native: hdgis' own engine; gdal: GDAL's XODR driver (needs a GDAL built "
                   "with libOpenDRIVE, and --compat gdal: it gives only GDAL's output); "
                   "auto: the same as native.")
@click.option("--mesh", type=click.Choice(["footprint", "inline"]), default=None,
              help="How Lane, RoadMark, RoadObject and RoadSignal travel. footprint (default): "
                   "each feature one valid MultiPolygon Z (its triangles' union in plan, z from "
                   "the mesh), the triangles in LaneTriangles etc. (MultiLineString Z of closed "
                   "rings, FeatureID = fid); inline (default with --compat gdal): GDAL's layout, "
                   "a MultiPolygon Z of triangles that OGC calls invalid.")
@click.option("--styles/--no-styles", default=True, show_default=True,
              help="Store QGIS layer styles (class colours) in the GeoPackage.")
@overwrite_option("Replace OUT.gpkg if it exists.")
def xodr2gpkg(map_path: Path, output_arg: Path | None, output: Path | None, epsilon: float,
              dissolve_tin: bool, layers: list[str] | None, crs, compat: str | None,
              apply_offset: bool | None, engine: str, mesh: str | None, styles: bool, overwrite: bool) -> None:
    """Convert MAP.xodr to a GeoPackage holding GDAL's XODR layers.

    The layers are ReferenceLine, LaneBorder, RoadMark, RoadObject, Lane and
    RoadSignal, with the fields of GDAL's XODR driver; mesh layers hold valid
    footprints, their triangles in four more layers (see --mesh). The output is
    written atomically: on any error nothing is left behind and an existing file is kept.
    """
    from hdgis._atomic import check_outputs

    if output is not None and output_arg is not None and output != output_arg:
        raise click.UsageError(f"two outputs given ({output_arg} and -o {output}); give one")
    target = output if output is not None else output_arg
    if target is None:
        raise click.UsageError("no output: give OUT.gpkg as second argument or with -o")
    if target.suffix.lower() != ".gpkg":
        raise click.BadParameter(f"{target}: the output must be a GeoPackage (.gpkg)",
                                 param_hint="OUT.gpkg")
    if engine == "gdal":
        from hdgis.xodr.gdal_engine import gdal_available

        if not gdal_available():
            raise click.BadParameter(
                "GDAL's XODR driver is not available here (osgeo.ogr is not importable or "
                "was built without libOpenDRIVE); use --engine native", param_hint="--engine")
    check_outputs([target], overwrite, inputs=[map_path])  # fail fast, before minutes of conversion

    import warnings

    from hdgis.xodr import convert

    # pyogrio repeats per layer what the engine already said once (no <geoReference>).
    warnings.filterwarnings("ignore", message="'crs' was not provided", category=UserWarning)
    written = convert(map_path, target, overwrite=overwrite, styles=styles, epsilon=epsilon,
                      layers=layers, dissolve_tin=dissolve_tin, compat=compat,
                      apply_offset=apply_offset, crs=crs, engine=engine, mesh=mesh)
    for line in summary_lines(written):
        click.echo(line)


def summary_lines(gpkg: str | Path) -> list[str]:
    """``LAYER  GEOMETRY  N features`` per map layer of a written GeoPackage.

    Read with sqlite3 alone (pyogrio's import would cost more than most conversions);
    the QGIS style table (``layer_styles``) has no geometry and is not listed.
    """
    from hdgis.xodr._gpkg import feature_tables

    rows = feature_tables(gpkg)
    width = max((len(r[0]) for r in rows), default=0)
    gwidth = max((len(r[1]) for r in rows), default=0)
    return [f"{name:<{width}}  {geometry:<{gwidth}}  {count:>7d} features"
            for name, geometry, count in rows]
