"""Write outputs atomically: a temporary file beside the target, renamed on success.

A failed run therefore never leaves a half-written file, and never destroys the
file the user already had.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from hdgis.errors import OutputError


def check_output(path: str | Path, overwrite: bool) -> Path:
    """Refuse an output that exists (unless ``overwrite``) or whose folder is not writable."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise OutputError(f"{path}: exists; pass --overwrite to replace it")
    if path.is_dir():
        raise OutputError(f"{path}: is a directory")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"{path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise OutputError(f"{path}: folder {parent} is not writable")
    return path


@contextmanager
def atomic_output(path: str | Path, overwrite: bool = False) -> Iterator[Path]:
    """Yield a temporary path to write to; move it onto ``path`` if the block succeeds.

    The temporary name keeps the target's suffix so that format detection by
    extension (GDAL, laspy) works on it.
    """
    path = check_output(path, overwrite)
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix or ".tmp",
                                        dir=path.parent if str(path.parent) else ".")
    except OSError as error:
        raise OutputError(f"{path}: cannot write here: {error.strerror}") from None
    os.close(fd)
    tmp = Path(tmp_name)
    tmp.unlink()  # writers such as GDAL refuse to open an existing empty file
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        for leftover in (tmp, Path(str(tmp) + "-journal"), Path(str(tmp) + "-wal"),
                         Path(str(tmp) + "-shm")):
            if leftover.exists():
                leftover.unlink()
