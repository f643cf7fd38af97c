"""Options that several subcommands share, defined once.

The same thing gets the same option name, type and help in every command
(``hdgis synth``, ``simulate``, ``render``, ...); a command passes ``dest``
only where its function names the parameter differently, and ``help`` only
where the general text would say less than its own.
"""

from __future__ import annotations

import importlib
import logging
import math
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

Decorator = Callable[[Any], Any]

_CLASSES_HELP = "Class catalog TOML (default: the shipped one)."
_VERBOSITY = "hdgis.verbosity"  # key of the -v/-q counts in the root context's meta


def overwrite_option(help: str = "Replace existing outputs.") -> Decorator:
    """``--overwrite``: replace outputs that exist (without it they are refused, before any work)."""
    return click.option("--overwrite", is_flag=True, help=help)


def progress_option() -> Decorator:
    """``--progress/--no-progress``: progress bars on stderr (on by default), as ``progress``."""
    return click.option("--progress/--no-progress", default=True, show_default=True,
                        help="Progress bars on stderr.")


def output_option(help: str, required: bool = True) -> Decorator:
    """``-o/--output FILE``, as ``output``."""
    return click.option("-o", "--output", required=required,
                        type=click.Path(dir_okay=False, path_type=Path), help=help)


def assume_crs_option(what: str = "the scan or the map") -> Decorator:
    """``--assume-crs CRS``: the CRS of an input that has none."""
    return click.option("--assume-crs", help=f"CRS of {what} when it has none (EPSG code, WKT, PROJ).")


def icp_method_option() -> Decorator:
    """``--method``: the ICP variant of the registration (register, annotate)."""
    from hdgis.register.config import METHODS

    return click.option("--method", type=click.Choice(list(METHODS)), default="point_to_plane",
                        show_default=True, help="ICP variant.")


def min_fitness_option() -> Decorator:
    """``--min-fitness``: the registration's acceptance gate (register, annotate)."""
    return click.option("--min-fitness", type=limited("hdgis.register.config", "min_fitness"), default=0.15,
                        show_default=True, help="Refuse a registration whose fitness is lower.")


def config_option() -> Decorator:
    """``--config FILE.toml``: the command's settings from a file (see :mod:`hdgis.cli._config`)."""
    from hdgis.cli._config import read_config

    return click.option("--config", "config", type=click.Path(dir_okay=False, path_type=Path),
                        is_eager=True, expose_value=False, callback=read_config, metavar="FILE.toml",
                        help="Settings from the [COMMAND] table of a TOML file, such as the "
                             "<output>.config.toml every run writes; the command line wins.")


def verbosity_options() -> Decorator:
    """``-v/--verbose`` and ``-q/--quiet`` (repeatable), before or after the subcommand.

    The counts add up over the command line (``hdgis -v synth ... -v`` is ``-vv``):
    the default shows warnings, ``-v`` the INFO log (what each stage did, the resolved
    configuration, the time and memory of the run), ``-vv`` DEBUG and the traceback of
    an internal error; ``-q`` hides hdgis' warnings too.
    """
    def decorate(function: Any) -> Any:
        function = click.option("-q", "--quiet", count=True, expose_value=False, callback=_count,
                                help="Less log output (repeatable).")(function)
        return click.option("-v", "--verbose", count=True, expose_value=False, callback=_count,
                            help="More log output (repeatable).")(function)
    return decorate


def _count(ctx: click.Context, param: click.Parameter, value: int) -> int:
    counts = ctx.find_root().meta.setdefault(_VERBOSITY, {"verbose": 0, "quiet": 0})
    counts[param.name] += value
    configure_logging(counts["verbose"], counts["quiet"])
    return value


class _StderrHandler(logging.Handler):
    """``hdgis: message`` on the sys.stderr of the moment (a CliRunner swaps it per run)."""

    def emit(self, record: logging.LogRecord) -> None:
        click.echo(f"hdgis: {record.getMessage()}", err=True)


def verbosity(ctx: click.Context | None = None) -> int:
    """``-v`` count minus ``-q`` count given so far on the command line."""
    ctx = ctx or click.get_current_context(silent=True)
    counts = ctx.find_root().meta.get(_VERBOSITY, {}) if ctx is not None else {}
    return counts.get("verbose", 0) - counts.get("quiet", 0)


def configure_logging(verbose: int, quiet: int) -> None:
    """hdgis' loggers at WARNING, INFO (``-v``) or DEBUG (``-vv``), written to stderr
    as ``hdgis: message``; hdgis' warnings hidden when ``-q`` outweighs ``-v``."""
    from hdgis.errors import HdgisWarning

    logger = logging.getLogger("hdgis")
    logger.setLevel(max(logging.DEBUG, logging.WARNING - 10 * (verbose - quiet)))
    if not any(isinstance(handler, _StderrHandler) for handler in logger.handlers):
        logger.addHandler(_StderrHandler())
    if quiet > verbose:
        warnings.simplefilter("ignore", HdgisWarning)


def classes_option(dest: str = "classes", help: str = _CLASSES_HELP) -> Decorator:
    """``--classes PATH``: the class catalog to use instead of the shipped one."""
    return click.option("--classes", dest, type=click.Path(dir_okay=False, path_type=Path), help=help)


def epsilon_option(help: str = "OpenDRIVE input: linear-approximation tolerance (m).") -> Decorator:
    """``--epsilon M``: the OpenDRIVE sampling tolerance (m, finite, > 0)."""
    return click.option("--epsilon", type=FiniteRange(0, min_open=True), default=0.1, show_default=True,
                        help=help)


def limited(limits: dict[str, tuple] | str, name: str, kind: type = float) -> click.ParamType:
    """A click range type for a config setting, from the config's own ``LIMITS``.

    The config keeps the one definition of each range; the CLI only refuses a value
    early, as a usage error naming the option. ``limits`` may be the name of the
    module that holds them, imported only when a value is converted (so that
    ``--help`` does not import a heavy package).

    >>> limited({"speed": (0, True, None)}, "speed").convert("2.5", None, None)
    2.5
    """
    if isinstance(limits, str):
        return _LazyLimited(limits, name, kind)
    low, strict, high = limits[name][:3]
    high = high if isinstance(high, (int, float)) else None  # a third item may be a description
    if kind is int:
        return click.IntRange(int(low) + (1 if strict else 0), None if high is None else int(high))
    return FiniteRange(low, high, min_open=strict)


class _LazyLimited(click.ParamType):
    """:func:`limited` for a module's ``LIMITS``, imported on first conversion."""

    def __init__(self, module: str, setting: str, kind: type) -> None:
        self.module, self.setting, self.kind = module, setting, kind
        self.name = "integer" if kind is int else "float"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        limits = importlib.import_module(self.module).LIMITS
        return limited(limits, self.setting, self.kind).convert(value, param, ctx)


class FiniteRange(click.FloatRange):
    """A FloatRange that also refuses inf and NaN (``--speed inf`` is no speed)."""

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> float:
        number = super().convert(value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return number


class NumberList(click.ParamType):
    """Comma-separated finite numbers, e.g. ``-25,15`` or ``0,3,7``.

    ``count`` fixes how many (None: any); ``zero_alone`` also accepts a lone ``0``
    (as ``--misregistration 0``), returned as ``count`` zeros.

    >>> NumberList(int).convert("0, 3,7", None, None)
    (0, 3, 7)
    >>> NumberList(float, 2, zero_alone=True).convert("0", None, None)
    (0.0, 0.0)
    """

    name = "numbers"

    def __init__(self, kind: type = float, count: int | None = None, zero_alone: bool = False) -> None:
        self.kind, self.count, self.zero_alone = kind, count, zero_alone

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> tuple:
        if isinstance(value, (tuple, list)):  # a default, or a list from a --config file
            value = ",".join(map(str, value))
        what = f"{self.count or 'comma-separated'} {'integers' if self.kind is int else 'numbers'}"
        items = [item.strip() for item in str(value).split(",") if item.strip()]
        try:
            numbers = tuple(self.kind(item) for item in items)
        except ValueError:
            self.fail(f"expected {what}, got {value!r}", param, ctx)
        if not all(math.isfinite(n) for n in numbers):
            self.fail(f"expected finite numbers, got {value!r}", param, ctx)
        if self.zero_alone and self.count and numbers == (0,):
            return (self.kind(0),) * self.count
        if self.count is not None and len(numbers) != self.count:
            self.fail(f"expected {what}, got {value!r}", param, ctx)
        return numbers
