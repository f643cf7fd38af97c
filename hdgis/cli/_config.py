"""``--config FILE.toml`` in, ``<output>.config.toml`` out: a command's settings as a file.

A configuration file holds one table per command, named after it (``[synth]``,
``[register]``, ...), whose keys are the command's parameters: its options and
arguments under their Python names (``density``, ``max_distance``, ``map_path``), as the
resolved file a run writes lists them. Values from the file replace the defaults; what
the command line gives wins over the file. Paths are relative to the current folder,
as on the command line.

Every run of such a command writes its resolved configuration, every parameter with the
value it ran with (defaults included; ``--overwrite`` and ``--progress`` left out:
they are how to run, not what), beside its main output as ``<output stem>.config.toml``:
``labelled.laz`` -> ``labelled.config.toml``. It is an output like the others: refused
when it exists without ``--overwrite``, and written atomically. Repeating a run from it
(``hdgis synth --config town_synth.config.toml -o again.laz``) gives the same output.
"""

from __future__ import annotations

import logging
import tomllib
from pathlib import Path
from typing import Any

import click

log = logging.getLogger("hdgis.cli")
#: Parameters that say how to run, not what: not written to the resolved file.
NOT_SETTINGS = ("overwrite", "progress")
_META = "hdgis.config"  # key of the --config path in the context's meta


def read_config(ctx: click.Context, param: click.Parameter, value: Path | None) -> Path | None:
    """``--config``'s callback: the file's ``[COMMAND]`` table becomes the defaults of the
    command's parameters (``ctx.default_map``), checked against their names."""
    from hdgis.errors import InputError, refuse_special_file

    if value is None:
        return None
    command = ctx.command.name
    if not value.is_file():
        raise InputError(f"{value}: no such configuration file")
    refuse_special_file(value)
    try:
        data = tomllib.loads(value.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise InputError(f"{value}: not a TOML file: {error}") from None
    table = data.get(command)
    if not isinstance(table, dict):
        raise InputError(f"{value}: has no [{command}] table (it has: {', '.join(data) or 'nothing'})")
    known = settings_of(ctx.command)
    unknown = sorted(set(table) - set(known))
    if unknown:
        raise InputError(f"{value}: [{command}] {', '.join(unknown)}: not settings of `hdgis {command}` "
                         f"(they are: {', '.join(known)})")
    ctx.default_map = {**(ctx.default_map or {}), **table}
    ctx.meta[_META] = value
    return value


def settings_of(command: click.Command) -> list[str]:
    """The names a configuration file may set for ``command``."""
    return [p.name for p in command.params if p.expose_value and p.name not in (*NOT_SETTINGS, "config")]


def config_input() -> Path | None:
    """The ``--config`` file of the running command (an input: no output may replace it)."""
    return click.get_current_context().meta.get(_META)


def resolved_config_path(output: str | Path) -> Path:
    """Where a run whose main output is ``output`` writes its resolved configuration.

    >>> resolved_config_path("out/labelled.laz").as_posix(), resolved_config_path("T.json").name
    ('out/labelled.config.toml', 'T.config.toml')
    """
    output = Path(output)
    return output.with_name(f"{output.stem}.config.toml")


def resolved_config(ctx: click.Context | None = None) -> dict[str, Any]:
    """The running command's parameters as the values it ran with, TOML-ready."""
    ctx = ctx or click.get_current_context()
    values = {}
    for name in settings_of(ctx.command):
        value = ctx.params.get(name)
        if value is None:  # TOML has no null: an absent key is the default again
            continue
        if isinstance(value, Path):
            value = str(value)
        elif isinstance(value, (tuple, list)):
            value = [str(v) if isinstance(v, Path) else v for v in value]
        values[name] = value
    return values


def write_resolved_config(path: str | Path, overwrite: bool) -> Path:
    """Write the running command's resolved configuration to ``path`` (atomically)."""
    from hdgis import __version__
    from hdgis._atomic import atomic_output
    from hdgis._toml import dump_toml

    ctx = click.get_current_context()
    name = ctx.command.name
    text = dump_toml({name: resolved_config(ctx)},
                     f"hdgis {__version__}: the configuration `hdgis {name}` ran with.\n"
                     f"Repeat the run: hdgis {name} --config {Path(path).name} [-o OTHER_OUTPUT]")
    with atomic_output(path, overwrite) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")
    log.info("wrote %s (the configuration of this run)", path)
    return Path(path)
