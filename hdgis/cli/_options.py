"""Options that several subcommands share, defined once.

The same thing gets the same option name, type and help in every command
(``hdgis synth``, ``simulate``, ``render``, ...); a command passes ``dest``
only where its function names the parameter differently.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

_CLASSES_HELP = "Class catalog TOML (default: the shipped one)."


def classes_option(dest: str = "classes", help: str = _CLASSES_HELP) -> Callable[[Any], Any]:
    """``--classes PATH``: the class catalog to use instead of the shipped one."""
    return click.option("--classes", dest, type=click.Path(dir_okay=False, path_type=Path), help=help)


def epsilon_option() -> Callable[[Any], Any]:
    """``--epsilon M``: the OpenDRIVE sampling tolerance for commands that also take a GeoPackage."""
    return click.option("--epsilon", type=float, default=0.1, show_default=True,
                        help="OpenDRIVE input: linear-approximation tolerance (m).")
