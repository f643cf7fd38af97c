"""Options that several subcommands share, defined once.

The same thing gets the same option name, type and help in every command
(``hdgis synth``, ``simulate``, ``render``, ...); a command passes ``dest``
only where its function names the parameter differently.
"""

from __future__ import annotations

import importlib
import math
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
    return click.option("--epsilon", type=FiniteRange(0, min_open=True), default=0.1, show_default=True,
                        help="OpenDRIVE input: linear-approximation tolerance (m).")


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
        if isinstance(value, tuple):
            return value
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
