"""``hdgis qa``: check an OpenDRIVE map (or its GeoPackage) for defects; exit 1 on errors."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from hdgis.cli._options import FiniteRange, overwrite_option

#: Exit status when the map has errors (warnings alone exit 0), for map makers' CI.
ERRORS_FOUND = 1


@click.command()
@click.argument("map_path", metavar="MAP.xodr|MAP.gpkg", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), metavar="FINDINGS.gpkg",
              help="Write the findings as a GeoPackage point layer QaFinding.")
@click.option("--html", "html_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Write an HTML report.")
@click.option("--position-tol", type=FiniteRange(0, min_open=True), default=0.01, show_default=True,
              help="Largest gap (m) between borders or centre lines that should meet.")
@click.option("--heading-tol", type=FiniteRange(0, min_open=True), default=0.001, show_default=True,
              help="Largest kink (rad) where they meet.")
@click.option("--show", type=click.IntRange(0), default=50, show_default=True,
              help="How many findings to print.")
@overwrite_option()
def qa(map_path: Path, output: Path | None, html_path: Path | None, position_tol: float,
       heading_tol: float, show: int, overwrite: bool) -> None:
    """Check MAP for gaps, overlaps, kinks, broken links, zero-width lanes and schema errors.

    Prints the findings per check id; exits 1 when there is an error (warnings alone
    exit 0), 2 when MAP cannot be read.

    \b
    Examples:
      hdgis qa map.xodr
      hdgis qa map.xodr -o findings.gpkg --html findings.html
    """
    from hdgis._atomic import check_outputs
    from hdgis.qa import Tolerances, check_map, write_findings

    check_outputs([output, html_path], overwrite, inputs=[map_path])
    report = check_map(map_path, Tolerances(position_tol, heading_tol))
    click.echo(report.to_text(limit=show))
    if output is not None or html_path is not None:
        if output is None:
            from hdgis._atomic import atomic_output

            with atomic_output(html_path, overwrite) as tmp:
                tmp.write_text(report.to_html(), encoding="utf-8")
        else:
            write_findings(report, output, overwrite=overwrite, html=html_path)
        click.echo("wrote " + ", ".join(str(p) for p in (output, html_path) if p is not None))
    if report.errors:
        sys.exit(ERRORS_FOUND)
