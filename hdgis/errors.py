"""One hierarchy for every failure a user can cause.

The CLI turns any :class:`HdgisError` into a one-line message on stderr and the
error's ``exit_code``; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

from pathlib import Path


class HdgisError(Exception):
    """Base of all user-facing errors. ``exit_code`` is what the CLI exits with."""

    exit_code = 1


class InputError(HdgisError):
    """An input file or value is unusable (missing, malformed, out of range)."""

    exit_code = 2


class LocatedInputError(InputError):
    """An input error at a known place in a text file: ``FILE:LINE:COLUMN: message``."""

    def __init__(self, message: str, path: str | Path | None = None,
                 line: int | None = None, column: int | None = None) -> None:
        self.path = None if path is None else str(path)
        self.line = line
        self.column = column
        self.message = message
        super().__init__(self._format())

    def _format(self) -> str:
        where = [p for p in (self.path, self.line, self.column) if p is not None]
        prefix = ":".join(str(p) for p in where)
        return f"{prefix}: {self.message}" if prefix else self.message


class XodrError(LocatedInputError):
    """An OpenDRIVE file that cannot be read: bad XML, wrong root, invalid element."""


class OutputError(HdgisError):
    """An output cannot be written (exists without overwrite, not writable)."""

    exit_code = 1


class OutputIsInputError(OutputError):
    """An output that is one of the command's inputs (or another of its outputs): refused."""

    exit_code = 2


class PipelineError(InputError):
    """A PDAL pipeline that names an unknown stage or option, or lacks an input."""


class RegistrationError(HdgisError):
    """A registration that did not converge or is too poor to transfer labels from."""

    exit_code = 3


class MissingExtraError(HdgisError):
    """A command needs an optional extra that is not installed (``pip install 'hdgis[EXTRA]'``)."""

    exit_code = 1


class HdgisWarning(UserWarning):
    """Base of all warnings hdgis emits about questionable input."""


class XodrWarning(HdgisWarning):
    """Something in an OpenDRIVE file was ignored or repaired."""


def refuse_special_file(path: str | Path) -> None:
    """Refuse a FIFO, socket or device given as an input file: reading one blocks or never ends.

    A missing file or a directory passes: each reader reports those in its own words.

    >>> refuse_special_file("/dev/null")
    Traceback (most recent call last):
    ...
    hdgis.errors.InputError: /dev/null: not a regular file (a FIFO, socket or device)
    """
    import stat

    try:
        mode = Path(path).stat().st_mode
    except OSError:
        return
    if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        raise InputError(f"{path}: not a regular file (a FIFO, socket or device)")
