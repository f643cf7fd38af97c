"""``hdgis mapdiff``: built elements against a map: matched, missing, extra, moved."""

from __future__ import annotations

from pathlib import Path

import click

from hdgis.cli._options import classes_option, FiniteRange, overwrite_option


@click.command()
@click.argument("elements", metavar="ELEMENTS.gpkg", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("map_path", metavar="MAP.xodr|MAP.gpkg", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), metavar="DIFF.gpkg",
              help="Write the differences as a GeoPackage point layer MapDiff.")
@click.option("--html", "html_path", type=click.Path(dir_okay=False, path_type=Path), help="Write an HTML report.")
@click.option("--transform", "transform_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Registration map -> cloud (annotate/register --transform): the elements are brought "
                   "into the map's frame by its inverse.")
@click.option("--coverage", "coverage_path", type=click.Path(dir_okay=False, path_type=Path),
              metavar="CLOUD.laz", help="Compare only where this cloud (the scan the elements come from) "
              "has points within 2 m: map elements it never came near are left out, and a mapped line "
              "is judged gone only where the cloud saw the ground densely enough to show it.")
@click.option("--radius", type=FiniteRange(0, min_open=True), default=1.0, show_default=True,
              help="Largest distance (m) of a detection from its map element.")
@click.option("--move-radius", type=FiniteRange(0, min_open=True), default=3.5, show_default=True,
              help="Largest displacement (m) reported as a move rather than missing + extra.")
@click.option("--write-xodr", "xodr_out", type=click.Path(dir_okay=False, path_type=Path), metavar="OUT.xodr",
              help="Write a copy of MAP.xodr with the extra (detected, unmapped) poles, lamps, trees, signs "
                   "and lights added as <object>/<signal> in road coordinates; all else byte for byte.")
@classes_option()
@overwrite_option()
def mapdiff(elements: Path, map_path: Path, output: Path | None, html_path: Path | None,
            transform_path: Path | None, coverage_path: Path | None, radius: float, move_radius: float,
            xodr_out: Path | None, classes: Path | None, overwrite: bool) -> None:
    """Compare ELEMENTS (hdgis mapbuild) with MAP: F1 per class within --radius, position and
    height errors, building IoU, lane-line and curb precision/recall at 0.5/1.0/1.5 m and
    Chamfer distance; missing, extra and moved elements.

    \b
    Examples:
      hdgis mapdiff elements.gpkg map.xodr --transform reg.json -o diff.gpkg --html diff.html
    """
    import numpy as np

    from hdgis._atomic import atomic_output, check_outputs
    from hdgis._matrix import read_transform
    from hdgis.catalog import load_catalog
    from hdgis.mapbuild.diff import compare
    from hdgis.mapbuild.reference import covered, from_built, from_map, seen_lines, transformed
    from hdgis.mapbuild.report import diff_html, write_diff_gpkg

    from hdgis.errors import InputError

    if xodr_out is not None and map_path.suffix.lower() != ".xodr":
        raise InputError(f"--write-xodr needs an OpenDRIVE map, got {map_path}")
    check_outputs([output, html_path, xodr_out], overwrite,
                  inputs=[elements, map_path, transform_path, coverage_path, classes])
    catalog = load_catalog(classes)
    built = from_built(elements, catalog)
    to_map = np.eye(4) if transform_path is None else np.linalg.inv(read_transform(transform_path))
    built = transformed(built, to_map)
    ref = from_map(map_path, catalog)
    if coverage_path is not None:
        from hdgis.lasio import read_cloud

        xyz = read_cloud(coverage_path).xyz @ to_map[:3, :3].T + to_map[:3, 3]
        ref = seen_lines(covered(ref, xyz[:, :2]), xyz)
    diff = compare(built, ref, catalog, radius=radius, move_radius=move_radius)
    click.echo(diff.summary())
    if output is not None:
        write_diff_gpkg(diff, output, ref.crs, overwrite)
        click.echo(f"wrote {output}")
    if html_path is not None:
        with atomic_output(html_path, overwrite) as tmp:
            tmp.write_text(diff_html(diff, str(elements), str(map_path)), encoding="utf-8")
        click.echo(f"wrote {html_path}")
    if xodr_out is not None:
        from hdgis.mapbuild.writeback import additions_from, write_xodr

        additions = additions_from(diff, elements, to_map)
        _, written = write_xodr(map_path, xodr_out, additions, overwrite=overwrite)
        click.echo(f"wrote {xodr_out} ({len(written)} of {len(additions)} unmapped element(s) added)")
