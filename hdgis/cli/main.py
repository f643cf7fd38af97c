"""Entry point of the ``hdgis`` command.

Subcommands live one per module in :mod:`hdgis.cli` and are imported only when
invoked, so ``hdgis --help`` stays fast and a broken optional dependency of one
stage does not break the others.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import signal
import sys
import threading
import time
import warnings

import click

from hdgis import __version__
from hdgis.cli._options import verbosity, verbosity_options
from hdgis.errors import HdgisError, HdgisWarning

log = logging.getLogger("hdgis.cli")

# name -> (module, attribute, one-line help). The help is repeated here so that
# `hdgis --help` lists every command without importing any of them.
SUBCOMMANDS: dict[str, tuple[str, str, str]] = {
    "xodr2gpkg": ("hdgis.cli.xodr", "xodr2gpkg", "Convert OpenDRIVE to the six GDAL-XODR layers in GeoPackage."),
    "info": ("hdgis.cli.info", "info", "Summarise a GeoPackage, OpenDRIVE or LAS/LAZ file."),
    "synth": ("hdgis.cli.synth", "synth", "Sample a labelled synthetic point cloud from the map."),
    "simulate": ("hdgis.cli.simulate", "simulate", "Simulate a mobile-mapping LiDAR scan of the map."),
    "render": ("hdgis.cli.render", "render", "Render a point cloud to PNG by class or intensity."),
    "rasterize": ("hdgis.cli.rasterize", "rasterize", "Grid a labelled cloud into COG rasters (class, DSM, DTM, ...)."),
    "pipeline": ("hdgis.cli.pipeline", "pipeline", "Run PDAL JSON pipelines (PDAL or the native executor)."),
    "register": ("hdgis.cli.register", "register", "Register the synthetic cloud to a scan with ICP."),
    "transfer": ("hdgis.cli.transfer", "transfer", "Transfer labels from the synthetic cloud to the scan."),
    "annotate": ("hdgis.cli.annotate", "annotate", "The whole chain: map + scan -> labelled scan and report."),
    "evaluate": ("hdgis.cli.evaluate", "evaluate", "Score labels against a truth dimension or file."),
    "train": ("hdgis.cli.train", "train", "Train a point classifier on labelled scans (TOML config)."),
    "predict": ("hdgis.cli.predict", "predict", "Label a scan with a trained model (no map needed)."),
    "qa": ("hdgis.cli.qa", "qa", "Check a map for gaps, overlaps, kinks, broken links and schema errors."),
    "mapbuild": ("hdgis.cli.mapbuild", "mapbuild", "Build HD-map elements (GeoPackage) from a labelled cloud."),
    "mapdiff": ("hdgis.cli.mapdiff", "mapdiff", "Compare built elements with a map: missing, extra, moved."),
}


class LazyGroup(click.Group):
    """A click group whose subcommands are imported on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return [name for name, (module, _, _) in SUBCOMMANDS.items() if _module_exists(module)]

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in SUBCOMMANDS or not _module_exists(SUBCOMMANDS[name][0]):
            return None
        module, attribute, _ = SUBCOMMANDS[name]
        return with_verbosity(getattr(importlib.import_module(module), attribute))

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        rows = [(name, SUBCOMMANDS[name][2]) for name in self.list_commands(ctx)]
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def invoke(self, ctx: click.Context):  # noqa: D401 - click API
        from hdgis._atomic import received_signal

        started = time.perf_counter()
        try:
            result = super().invoke(ctx)
            log.info("%s: done in %.2f s, peak memory %.0f MiB", ctx.invoked_subcommand,
                     time.perf_counter() - started, _peak_rss_mib())
            return result
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM: temporaries are gone, old outputs kept
            _interrupted(received_signal() or signal.SIGINT)
        except HdgisError as error:
            if received_signal() is not None:  # a reader (lazrs) made the interrupt an error
                _interrupted(received_signal())
            click.echo(f"hdgis: error: {error}", err=True)
            sys.exit(error.exit_code)
        except (click.exceptions.ClickException, click.exceptions.Exit, click.exceptions.Abort):
            raise  # usage errors, --help, Ctrl-C: click reports them
        except Exception as error:  # noqa: BLE001 - anything else is a bug in hdgis, not bad input
            if verbosity(ctx) > 0:
                import traceback

                traceback.print_exc()
            click.echo(internal_error_message(error), err=True)
            sys.exit(INTERNAL_ERROR_EXIT)


#: Exit status of a bug (an exception that is not an :class:`HdgisError`); bad input exits 2.
INTERNAL_ERROR_EXIT = 1
#: Where users report internal errors.
BUG_REPORTS = "the hdgis issue tracker"


def internal_error_message(error: BaseException) -> str:
    """The one line a user sees for a bug in hdgis (the traceback comes with ``-v``).

    >>> internal_error_message(ValueError("zero-size array"))
    'hdgis: internal error: ValueError: zero-size array (please report it at the hdgis issue tracker; rerun with -v for the traceback)'
    """
    text = " ".join(str(error).split())
    if len(text) > 200:
        text = text[:197] + "..."
    return (f"hdgis: internal error: {type(error).__name__}: {text} "
            f"(please report it at {BUG_REPORTS}; rerun with -v for the traceback)")


def _interrupted(signum: int) -> None:
    click.echo("hdgis: interrupted" if signum == signal.SIGINT else "hdgis: terminated", err=True)
    sys.exit(128 + signum)


def with_verbosity(command: click.Command) -> click.Command:
    """``command`` (and the commands of a group, like ``pipeline``'s) taking ``-v``/``-q``
    after the subcommand too: the options are added once, from :mod:`hdgis.cli._options`."""
    if not any(param.name == "verbose" for param in command.params):
        holder = verbosity_options()(lambda: None)
        command.params.extend(reversed(holder.__click_params__))  # click stacks them bottom-up
    for sub in getattr(command, "commands", {}).values():
        with_verbosity(sub)
    return command


def _peak_rss_mib() -> float:
    import resource

    scale = 1 / 1024 if sys.platform != "darwin" else 1 / 1024 ** 2  # Linux: KiB, macOS: bytes
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale


def _module_exists(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    if issubclass(category, HdgisWarning):
        click.echo(f"hdgis: warning: {message}", err=True)
    else:
        _default_showwarning(message, category, filename, lineno, file, line)


_default_showwarning = warnings.showwarning


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="hdgis")
@verbosity_options()
def cli() -> None:
    """hdgis: annotate LiDAR point clouds from HD maps (OpenDRIVE), and back.

    -v and -q may also follow the subcommand (hdgis synth MAP -o OUT -v).
    """
    from hdgis._atomic import handle_interrupts

    if threading.current_thread() is threading.main_thread():
        click.get_current_context().call_on_close(handle_interrupts())
    warnings.showwarning = _show_warning


if __name__ == "__main__":  # pragma: no cover
    cli()
