"""``hdgis train``: train a point classifier from a TOML configuration."""

from __future__ import annotations

from pathlib import Path

import click

from hdgis.cli._options import output_option, progress_option


@click.command()
@click.argument("config_path", metavar="CONFIG.toml", type=click.Path(dir_okay=False, path_type=Path))
@output_option("Checkpoint to write (default: [train] output of the config).", required=False)
@click.option("--epochs", type=click.IntRange(1), help="Override [train] epochs.")
@click.option("--device", help="cpu, cuda, cuda:1 ... (default: [train] device, auto = CUDA if present).")
@progress_option()
def train(config_path: Path, output: Path | None, epochs: int | None, device: str | None,
          progress: bool) -> None:
    """Train the model that CONFIG.toml describes; write the checkpoint and, beside it,
    the resolved configuration (CHECKPOINT.toml).

    Paths in the configuration are relative to the current folder.

    \b
    Example:
      hdgis train hdgis/data/models/context.toml -o build/context.pt
    """
    from hdgis._extras import require_extra

    require_extra("learn", "train")
    from hdgis.learn.config import load_config
    from hdgis.learn.train import train as run

    config = load_config(config_path)
    if output is not None:
        config["train"]["output"] = str(output)
    if epochs is not None:
        config["train"]["epochs"] = epochs
    if device is not None:
        config["train"]["device"] = device
    checkpoint = run(config, progress=progress)
    best = max(checkpoint["history"], key=lambda h: h["macro_f1"]) if checkpoint["history"] else None
    if best:
        click.echo(f"{config['train']['output']}: {checkpoint['model']}, best epoch {best['epoch']}: "
                   f"val OA {best['oa']:.4f}, macro-F1 {best['macro_f1']:.4f}, mIoU {best['miou']:.4f}")
