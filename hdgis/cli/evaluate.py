"""``hdgis evaluate``: score labels against truth (one global confusion matrix)."""

from __future__ import annotations

from pathlib import Path

import click

from hdgis.cli._options import NumberList, classes_option, overwrite_option


@click.command()
@click.argument("labelled", metavar="LABELLED", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--truth", required=True, help="Truth: a dimension of LABELLED (e.g. truth) or a "
              "LAS/LAZ file with the same points (its class_id, else truth, else Classification).")
@click.option("--pred", default="class_id", show_default=True, help="Dimension with the predictions.")
@classes_option()
@click.option("--remap", help="Score in a model's class set, e.g. thesis9 (its id 0 is ignored).")
@click.option("--ignore", type=NumberList(int), default="",
              help="Comma-separated truth ids left out (after --remap).")
@click.option("--json", "json_path", type=click.Path(dir_okay=False, allow_dash=True, path_type=Path),
              help="Write the report as JSON (- : standard output, the table then on stderr).")
@click.option("--csv", "csv_path", type=click.Path(dir_okay=False, allow_dash=True, path_type=Path),
              help="Write the per-class table as CSV (- : standard output).")
@overwrite_option()
def evaluate(labelled: Path, truth: str, pred: str, classes: Path | None, remap: str | None,
             ignore: tuple[int, ...], json_path: Path | None, csv_path: Path | None, overwrite: bool) -> None:
    """Score the labels of LABELLED against a truth dimension or file.

    Prints per-class precision, recall, F1, IoU and support, overall accuracy, macro
    and weighted averages and mIoU over the mapped classes (unknown is not averaged),
    as the thesis' Table 5.6.

    \b
    Examples:
      hdgis evaluate labelled.laz --truth truth
      hdgis evaluate labelled.laz --truth truth --remap thesis9 --json scores.json
      hdgis evaluate labelled.laz --truth truth --json - | jq .miou
    """
    from hdgis._atomic import check_outputs
    from hdgis.catalog import UNKNOWN, load_catalog
    from hdgis.cli._stdio import files, is_stdio, one_stdout, write_text
    from hdgis.errors import InputError
    from hdgis.evaluate import evaluate as run
    from hdgis.lasio import read_cloud

    truth_file = Path(truth) if Path(truth).suffix.lower() in (".las", ".laz") else None
    to_stdout = one_stdout({"--json": json_path, "--csv": csv_path})
    check_outputs(files([json_path, csv_path]), overwrite, inputs=[labelled, truth_file, classes])
    catalog = load_catalog(classes)
    cloud = read_cloud(labelled)
    if pred not in cloud.dims:
        raise InputError(f"{labelled}: has no dimension {pred!r} (has: {', '.join(sorted(cloud.dims))})")
    if truth in cloud.dims:
        truth_values = cloud.dims[truth]
    elif Path(truth).suffix.lower() in (".las", ".laz"):
        other = read_cloud(truth)
        if len(other) != len(cloud):
            raise InputError(f"{truth}: has {len(other):,} points, {labelled} has {len(cloud):,}; "
                             "the truth file must hold the same points")
        dim = next((d for d in ("class_id", "truth", "classification") if d in other.dims), None)
        if dim is None:
            raise InputError(f"{truth}: has no class_id, truth or classification dimension")
        truth_values = other.dims[dim]
        if dim == "classification":  # ASPRS codes, not class ids: translate through the catalog
            truth_values = catalog.class_of_asprs(truth_values)
    else:
        raise InputError(f"--truth {truth!r}: neither a dimension of {labelled} "
                         f"({', '.join(sorted(cloud.dims))}) nor a .las/.laz file")
    predicted = cloud.dims[pred]
    ignored = list(ignore)
    if remap:
        mapping = catalog.remap(remap)
        truth_values, predicted = mapping(truth_values), mapping(predicted)
        ignored = ignored or [mapping.default]
        inverse = {v: k for k, v in mapping.by_class.items()}
        names = {v: inverse.get(v, "ignored") for v in range(0, max(mapping.by_class.values()) + 1)}
        score = sorted(set(mapping.by_class.values()))
    else:
        names = {c.id: c.name for c in catalog.classes}
        score = [c.id for c in catalog.classes if c.id != UNKNOWN]
    report = run(truth_values, predicted, names, ignore=ignored, score_labels=score)
    click.echo(report.table(), err=to_stdout)
    for path, text in ((json_path, report.json_text), (csv_path, report.csv_text)):
        if path is not None:
            write_text(path, text(), overwrite)
            if not is_stdio(path):
                click.echo(f"wrote {path}", err=to_stdout)
