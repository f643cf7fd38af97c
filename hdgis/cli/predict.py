"""``hdgis predict``: label a scan with a trained model (no map needed)."""

from __future__ import annotations

from pathlib import Path

import click

from hdgis.cli._options import classes_option, output_option, overwrite_option, progress_option


@click.command()
@click.argument("scan", metavar="SCAN", type=click.Path(dir_okay=False, path_type=Path))
@output_option("Labelled scan to write, .las or .laz.")
@click.option("--model", type=click.Path(dir_okay=False, path_type=Path),
              help="Checkpoint of `hdgis train` (default: the shipped context model).")
@click.option("--device", default="auto", show_default=True, help="cpu, cuda, ... (auto: CUDA if present).")
@click.option("--chunk", type=click.IntRange(1000), default=2_000_000, show_default=True,
              help="Points read per chunk.")
@click.option("--tile", type=click.FloatRange(1.0, 10_000.0), default=None,
              help="Side of the tiles predicted one by one, m (default: twice the model's training tile).")
@classes_option()
@progress_option()
@overwrite_option()
def predict(scan: Path, output: Path, model: Path | None, device: str, chunk: int, tile: float | None,
            classes: Path | None, progress: bool, overwrite: bool) -> None:
    """Label SCAN with a model: writes class_id (catalog ids), confidence (softmax) and the
    class's ASPRS code in Classification. Score it with `hdgis evaluate`.

    \b
    Example:
      hdgis predict scan.laz -o predicted.laz
      hdgis evaluate predicted.laz --truth truth --remap thesis9
    """
    from hdgis._atomic import check_output
    from hdgis._extras import require_extra
    from hdgis.catalog import load_catalog

    require_extra("learn", "predict")
    from hdgis.learn.predict import Predictor, predict_file

    check_output(output, overwrite)
    predictor = Predictor(model, load_catalog(classes), device, tile)
    result = predict_file(scan, output, predictor, overwrite=overwrite, chunk=chunk,
                          progress=progress)
    click.echo(f"{output}: {len(result.class_id):,} points labelled by {predictor.path.name}")
