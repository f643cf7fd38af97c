"""``-`` for standard input/output, and the one order of moving and fixed clouds.

Where a format streams (JSON, CSV), ``-`` names standard output, as in GDAL and
PDAL; what the command would print for people then goes to stderr, so that
``hdgis evaluate x.laz --truth truth --json - | jq .miou`` reads clean JSON.
LAS/LAZ and GeoPackage outputs are written atomically beside their final name
and so take no ``-``.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from pathlib import Path

import click

from hdgis.errors import InputError

STDIO = "-"


def is_stdio(path: str | Path | None) -> bool:
    """Whether ``path`` is ``-`` (standard input or output).

    >>> is_stdio(Path("-")), is_stdio("scores.json"), is_stdio(None)
    (True, False, False)
    """
    return path is not None and str(path) == STDIO


def files(paths: Iterable[str | Path | None]) -> list[str | Path | None]:
    """``paths`` without ``-``: what :func:`hdgis._atomic.check_outputs` checks."""
    return [p for p in paths if not is_stdio(p)]


def one_stdout(options: dict[str, str | Path | None]) -> bool:
    """Refuse two options writing to standard output; whether one does."""
    named = [name for name, path in options.items() if is_stdio(path)]
    if len(named) > 1:
        raise click.UsageError(f"{' and '.join(named)} cannot both write to standard output (-)")
    return bool(named)


def write_text(path: str | Path, text: str, overwrite: bool) -> None:
    """``text`` to the file ``path`` (atomically) or, for ``-``, to standard output."""
    from hdgis._atomic import atomic_output

    if is_stdio(path):
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    with atomic_output(path, overwrite) as tmp:
        tmp.write_text(text, encoding="utf-8")


def check_moving_fixed(moving_path: Path, moving, fixed_path: Path, fixed, command: str) -> None:
    """Refuse the clouds given as SCAN SYNTH (the old order of ``hdgis transfer``).

    Every command takes the moving (synthetic, map) cloud first and the fixed scan
    second. The synthetic cloud is recognisable: ``hdgis synth`` gives each point its
    source feature (``feature_id``), which no scan has; swapping silently would
    hide which order a script meant, so a swapped pair is refused.
    """
    if "feature_id" in fixed.dims and "feature_id" not in moving.dims:
        raise InputError(f"{command} takes SYNTH SCAN (the moving synthetic cloud first, the scan "
                         f"second): {fixed_path} has feature_id, so it is the synthetic cloud, and "
                         f"{moving_path} the scan; swap them")
