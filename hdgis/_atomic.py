"""Write outputs atomically, to names no one else can take over, never onto an input.

Every output goes through :func:`atomic_output`: the writer writes into a private
folder (mode 0700, created beside the target and held open by a file
descriptor), and the finished file is renamed onto the target only on success.
So a failed or interrupted run never leaves a half-written file, never destroys
the file the user already had, and a user who can write in the output folder
cannot redirect the write with a symlink: the only name created in the shared
folder is the private folder itself (``mkdir``, which fails on any existing
name), and everything after that goes through the descriptor, not the name.

A run killed outright (SIGKILL) leaves its private folder behind, named
``.hdgis-tmp-<pid>-<random>``; the next run writing into that folder removes
those whose process is gone. SIGTERM and Ctrl-C inside a write remove it at once.
"""

from __future__ import annotations

import errno
import os
import re
import signal
import stat
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from hdgis.errors import InputError, OutputError, OutputIsInputError

if TYPE_CHECKING:  # secrets, shutil and sqlite3 are imported where used: `hdgis CMD --help`
    import sqlite3  # imports this module and should not pay for them

#: How a temporary folder of hdgis is named: ``.hdgis-tmp-<pid>-<random>``.
TEMP_PREFIX = ".hdgis-tmp-"
_TEMP_NAME = re.compile(re.escape(TEMP_PREFIX) + r"(\d+)-[0-9a-f]{16}")
# sqlite result codes that mean the disk, not the SQL, failed
_SQLITE_IO = {8, 10, 13, 14}  # READONLY, IOERR, FULL, CANTOPEN

#: Signals received while an interrupt handler of :func:`handle_interrupts` was installed.
_received: list[int] = []


def _same_file(a: Path, b: Path) -> bool:
    """Same file by resolved path, or by device and inode (symlinks, hard links)."""
    if a.resolve() == b.resolve():
        return True
    try:
        sa, sb = a.stat(), b.stat()
    except OSError:  # one of them does not exist (yet): no inode to share
        return False
    return (sa.st_dev, sa.st_ino) == (sb.st_dev, sb.st_ino)


def check_output(path: str | Path, overwrite: bool,
                 inputs: Iterable[str | Path | None] = ()) -> Path:
    """Refuse an output that is one of ``inputs``, exists (unless ``overwrite``) or cannot be made.

    An output that resolves to an input (same path, or same file through a
    symlink or a hard link) is refused even with ``overwrite``, with
    :class:`~hdgis.errors.OutputIsInputError` (exit status 2).

    >>> check_output("/tmp/scan.png", True, inputs=["/tmp/../tmp/scan.png"])
    Traceback (most recent call last):
    hdgis.errors.OutputIsInputError: /tmp/scan.png: is the input /tmp/../tmp/scan.png; write the output to another file
    """
    path = Path(path)
    check_not_input([path], inputs)
    refuse_copc(path)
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


def refuse_copc(path: str | Path) -> None:
    """Refuse a ``.copc.laz`` output: laspy and lazrs read COPC but cannot write it.

    Writing plain LAZ under that name would pass for COPC until a viewer fails on it.

    >>> refuse_copc("scan.copc.laz")
    Traceback (most recent call last):
    hdgis.errors.InputError: scan.copc.laz: hdgis cannot write COPC (laspy and lazrs only read it); write scan.laz and convert it with `pdal translate scan.laz scan.copc.laz` or untwine
    """
    name = Path(path).name
    if name.lower().endswith(".copc.laz"):
        plain = Path(path).with_name(name[:-len(".copc.laz")] + ".laz")
        raise InputError(f"{path}: hdgis cannot write COPC (laspy and lazrs only read it); write "
                         f"{plain} and convert it with `pdal translate {plain} {path}` or untwine")


def check_not_input(outputs: Iterable[str | Path | None],
                    inputs: Iterable[str | Path | None] = ()) -> None:
    """Refuse an output that is one of ``inputs`` or another of ``outputs`` (exit status 2).

    >>> check_not_input(["/tmp/a.json", "/tmp/../tmp/a.json"])
    Traceback (most recent call last):
    hdgis.errors.OutputIsInputError: /tmp/../tmp/a.json: is also the output /tmp/a.json; give each output its own file
    """
    inputs = [Path(i) for i in inputs if i is not None]
    seen: list[Path] = []
    for output in outputs:
        if output is None:
            continue
        output = Path(output)
        for given in inputs:
            if _same_file(output, given):
                raise OutputIsInputError(f"{output}: is the input {given}; "
                                         "write the output to another file")
        for other in seen:
            if _same_file(output, other):
                raise OutputIsInputError(f"{output}: is also the output {other}; "
                                         "give each output its own file")
        seen.append(output)


def check_outputs(outputs: Iterable[str | Path | None], overwrite: bool,
                  inputs: Iterable[str | Path | None] = ()) -> None:
    """:func:`check_not_input`, then :func:`check_output` for each output: what every command
    calls before its work, so that a refusal costs nothing."""
    outputs = [o for o in outputs if o is not None]
    check_not_input(outputs, inputs)
    for output in outputs:
        check_output(output, overwrite)


def output_error(path: str | Path, error: OSError | sqlite3.Error) -> OutputError:
    """An :class:`OutputError` naming ``path`` and what the system said (disk full, ...)."""
    reason = error.strerror if isinstance(error, OSError) and error.strerror else str(error)
    return OutputError(f"{path}: cannot write: {reason}")


def _process_gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # alive, another user's
        return False
    return False


def clean_leftovers(folder_fd: int) -> list[str]:
    """Remove hdgis temporary folders in ``folder_fd`` left by killed runs; their names.

    Only folders named as hdgis names them, owned by this user, whose process is
    gone. ``shutil.rmtree`` with ``dir_fd`` does not follow symlinks planted inside.
    """
    import shutil

    removed = []
    for name in os.listdir(folder_fd):
        match = _TEMP_NAME.fullmatch(name)
        if match is None or not _process_gone(int(match[1])):
            continue
        try:
            info = os.stat(name, dir_fd=folder_fd, follow_symlinks=False)
            if not stat.S_ISDIR(info.st_mode) or info.st_uid != os.geteuid():
                continue
            shutil.rmtree(name, dir_fd=folder_fd)
        except FileNotFoundError:  # another run cleaned it first
            continue
        removed.append(name)
    return removed


def _private_folder(folder_fd: int, path: Path, tries: int = 20) -> tuple[str, int]:
    """Make ``.hdgis-tmp-<pid>-<random>`` (0700) in ``folder_fd``; its name and a descriptor.

    Between mkdir and open, a user who can write the folder may swap the name
    (for a symlink, or a folder of their own): that is detected and a new name tried.
    """
    import secrets

    for _ in range(tries):
        name = f"{TEMP_PREFIX}{os.getpid()}-{secrets.token_hex(8)}"
        try:
            os.mkdir(name, 0o700, dir_fd=folder_fd)
        except FileExistsError:
            continue
        try:
            fd = os.open(name, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW, dir_fd=folder_fd)
        except OSError as error:
            if error.errno not in (errno.ENOTDIR, errno.ENOENT, errno.ELOOP):
                raise
            continue  # swapped for a symlink or removed
        info = os.fstat(fd)
        if info.st_uid == os.geteuid() and not stat.S_IMODE(info.st_mode) & 0o077:
            return name, fd
        os.close(fd)  # a folder someone else made under our name
    raise OutputError(f"{path}: another user keeps taking over hdgis' temporary folders in "
                      f"{path.parent}; not writing there")


def _fd_path(fd: int, fallback: Path) -> Path:
    """A path that reaches the folder behind ``fd`` without looking its name up again."""
    proc = Path(f"/proc/self/fd/{fd}")
    return proc if proc.is_dir() else fallback


def _remove_private(folder_fd: int, name: str, fd: int) -> None:
    import shutil

    for entry in os.listdir(fd):  # the writer's file and any sidecar (sqlite journals)
        if stat.S_ISDIR(os.stat(entry, dir_fd=fd, follow_symlinks=False).st_mode):
            shutil.rmtree(entry, dir_fd=fd)
        else:
            os.unlink(entry, dir_fd=fd)
    os.close(fd)
    try:
        os.rmdir(name, dir_fd=folder_fd)
    except (FileNotFoundError, NotADirectoryError):  # renamed away by someone else: leave it
        pass


def _on_signal(signum: int, frame) -> None:
    _received.append(signum)
    raise KeyboardInterrupt


def received_signal() -> int | None:
    """The SIGINT/SIGTERM that interrupted this run, if any (see :func:`handle_interrupts`)."""
    return _received[-1] if _received else None


def handle_interrupts() -> Callable[[], None]:
    """Make SIGINT and SIGTERM raise KeyboardInterrupt, remember which came; returns the undo.

    Called by the CLI: temporaries are then removed by the ``finally`` of
    :func:`atomic_output`, and the CLI can tell an interrupt from the error a
    native library (lazrs) makes of it. Only in the main thread.
    """
    _received.clear()
    previous = {signum: signal.signal(signum, _on_signal) for signum in (signal.SIGINT, signal.SIGTERM)}

    def restore() -> None:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    return restore


@contextmanager
def atomic_output(path: str | Path, overwrite: bool = False,
                  inputs: Iterable[str | Path | None] = ()) -> Iterator[Path]:
    """Yield a private temporary path to write to; move it onto ``path`` if the block succeeds.

    The temporary keeps the target's name, so format detection by extension
    (GDAL, laspy, matplotlib) works on it; it does not exist yet, as GDAL and
    sqlite want. An OSError of the writer (disk full, file size limit) or of the
    rename becomes an :class:`OutputError` naming ``path``.

    >>> import tempfile
    >>> target = Path(tempfile.mkdtemp()) / "out.txt"
    >>> with atomic_output(target) as tmp:
    ...     _ = tmp.write_text("done")
    >>> target.read_text(), sorted(p.name for p in target.parent.iterdir())
    ('done', ['out.txt'])
    """
    path = check_output(path, overwrite, inputs)
    parent = path.parent if str(path.parent) else Path(".")
    try:
        folder_fd = os.open(parent, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as error:
        raise output_error(path, error) from None
    try:
        clean_leftovers(folder_fd)
        try:
            name, fd = _private_folder(folder_fd, path)
        except OSError as error:
            raise output_error(path, error) from None
        try:
            tmp = _fd_path(fd, parent / name) / path.name
            try:
                yield tmp
                os.replace(path.name, path.name, src_dir_fd=fd, dst_dir_fd=folder_fd)
            except Exception as error:  # translated below, or raised unchanged
                if received_signal() is not None:
                    # lazrs turns a KeyboardInterrupt raised in its write callback into
                    # LazrsError('IoError'): report the interrupt, not the wrapper.
                    raise KeyboardInterrupt from None
                import sqlite3

                if isinstance(error, OSError) or (isinstance(error, sqlite3.Error) and (getattr(
                        error, "sqlite_errorcode", 0) & 0xFF) in _SQLITE_IO):  # extended codes
                    raise output_error(path, error) from None
                raise
        finally:
            _remove_private(folder_fd, name, fd)
    finally:
        os.close(folder_fd)
