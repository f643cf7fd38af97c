"""Shared fixtures: where ../shared lives, and what its absence means.

Locally a test that needs ../shared is skipped when it is absent, with the reason. With
``CI=true`` (``.ci/run`` sets it) the run fails instead: a missing ../shared would
otherwise turn about a hundred tests into silent skips. ``HDGIS_SHARED`` points at
another copy (the tests of this rule point it at nothing). Permission refusals are
tested as ``nobody`` even when the run is root's (:func:`as_unprivileged`).
"""

from __future__ import annotations

import json
import os
import pwd
from collections.abc import Callable
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: ../shared beside the checkout (specs, reference outputs, public OpenDRIVE files).
SHARED = Path(os.environ.get("HDGIS_SHARED") or REPO.parent / "shared")
SHARED_XODR = SHARED / "data" / "xodr"
REFERENCE_XODR = SHARED / "reference" / "xodr"
REFERENCE_PDAL = SHARED / "reference" / "pdal"
SAMPLE_DATA = REPO / "sample_data"

#: In CI, what needs ../shared must run: its absence fails the run rather than skips.
IN_CI = os.environ.get("CI", "").strip().lower() in {"1", "true", "yes"}


def shared_xodr_files() -> list[Path]:
    """The public OpenDRIVE files of ../shared (empty when ../shared is absent)."""
    return sorted(SHARED_XODR.glob("*.xodr")) if SHARED_XODR.is_dir() else []


def pytest_sessionstart(session) -> None:
    missing = [p for p in (SHARED_XODR, REFERENCE_XODR, REFERENCE_PDAL) if not p.is_dir()]
    if IN_CI and missing:
        pytest.exit(f"CI=true but {', '.join(map(str, missing))} is absent: the tests that need "
                    f"../shared would be skipped (put the shared folder beside the checkout)", returncode=4)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """In CI a skip for want of ../shared is a failure (a part of it may be missing)."""
    outcome = yield
    report = outcome.get_result()
    if IN_CI and report.skipped and isinstance(report.longrepr, tuple):
        reason = str(report.longrepr[2])
        if str(SHARED) in reason or "../shared" in reason:
            report.outcome = "failed"
            report.longrepr = f"CI=true: skipped for want of ../shared: {reason}"


@pytest.fixture
def shared_dir() -> Path:
    if not SHARED.is_dir():
        pytest.skip(f"{SHARED} is absent")
    return SHARED


def as_unprivileged(function: Callable[[], dict]) -> dict:
    """``function()``'s result, computed as the user ``nobody``.

    Root may write anywhere, so a permission refusal cannot be seen as root (CI runs as
    root): there the function runs in a forked child that drops root first, and its
    result (JSON-able) comes back through a pipe. Any other user runs it directly. The
    child has only what the parent imported: run the code once before, as root.
    """
    if os.geteuid() != 0:
        return function()
    nobody = pwd.getpwnam("nobody")
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        code = 1
        try:
            os.close(read)
            os.setgroups([])
            os.setgid(nobody.pw_gid)
            os.setuid(nobody.pw_uid)
            payload, code = json.dumps(function()), 0
        except BaseException as error:  # noqa: BLE001 - whatever it is, the parent reports it
            payload = json.dumps({"child_error": f"{type(error).__name__}: {error}"})
        finally:
            with os.fdopen(write, "w") as pipe:
                pipe.write(payload)
            os._exit(code)
    os.close(write)
    with os.fdopen(read) as pipe:
        payload = pipe.read()
    os.waitpid(pid, 0)
    result = json.loads(payload)
    if "child_error" in result:
        pytest.fail(f"as nobody: {result['child_error']}")
    return result
