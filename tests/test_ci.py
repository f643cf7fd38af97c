"""CI must not pass by skipping: ../shared missing fails .ci/run and, with CI=true, the tests."""

from __future__ import annotations

import os
import re
import subprocess
import sys

from conftest import REPO


def _pytest(tmp_path, shared, ci: bool) -> subprocess.CompletedProcess:
    """tests/test_pdal_reference.py (it needs ../shared/reference/pdal) against ``shared``."""
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    env.update(HDGIS_SHARED=str(shared), PYTHONPATH=str(REPO), **({"CI": "true"} if ci else {}))
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-o", "addopts=",
                           "-rs", str(REPO / "tests" / "test_pdal_reference.py")],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)


def test_ci_run_stops_when_shared_is_missing(tmp_path):
    env = {**os.environ, "HDGIS_SHARED": str(tmp_path / "no-shared")}
    done = subprocess.run(["bash", str(REPO / ".ci" / "run")], env=env, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 1
    assert f"{tmp_path / 'no-shared'}/data/xodr is missing" in done.stderr


def test_without_ci_a_missing_shared_skips_with_its_reason(tmp_path):
    done = _pytest(tmp_path, tmp_path / "no-shared", ci=False)
    assert done.returncode == 0, done.stdout
    # every test of the file skipped (however many it has), none run, the reason given
    assert re.search(r"^\d+ skipped in ", done.stdout, re.M) and "passed" not in done.stdout
    assert "is absent" in done.stdout


def test_with_ci_a_missing_shared_fails_the_run(tmp_path):
    done = _pytest(tmp_path, tmp_path / "no-shared", ci=True)
    assert done.returncode == 4, done.stdout
    assert "CI=true but" in done.stdout + done.stderr


def test_with_ci_a_test_skipped_for_want_of_shared_fails(tmp_path):
    # the folders are there, the reference files are not: each test's skip becomes a failure
    shared = tmp_path / "partial"
    for need in ("data/xodr", "reference/xodr", "reference/pdal"):
        (shared / need).mkdir(parents=True)
    done = _pytest(tmp_path, shared, ci=True)
    assert done.returncode == 1, done.stdout
    # in setup, so errors: one per test of the file, however many it has
    assert re.search(r"^\d+ errors? in ", done.stdout, re.M) and "passed" not in done.stdout
    assert "skipped for want of ../shared" in done.stdout
