"""pyproject.toml's dependencies are what hdgis/ imports; a missing extra is one line.

Every third-party module imported anywhere in hdgis/ (module level or inside functions)
must come from a runtime dependency or an extra, and every runtime dependency must be
imported somewhere in hdgis/ (a dependency nothing imports, as fiona was, is refused).
"""

from __future__ import annotations

import ast
import importlib.util
import re
import sys
import tomllib
from pathlib import Path

import pytest
from click.testing import CliRunner

from hdgis._extras import EXTRAS

REPO = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]
#: Import name -> distribution name, where they differ.
DISTRIBUTION = {"small_gicp": "small-gicp", "mapbox_earcut": "mapbox-earcut", "sklearn": "scikit-learn",
                "lazrs": "laspy", "osgeo": "gdal"}
#: Imported only when present, each behind its own check (GDAL's XODR driver, real PDAL):
#: neither is installable from PyPI as a plain wheel, and hdgis runs without both.
OPTIONAL_RUNTIME = {"gdal", "pdal"}


def _requirement_name(requirement: str) -> str:
    return re.split(r"[\[<>=~! ;]", requirement, maxsplit=1)[0].lower()


def imported_distributions() -> set[str]:
    found = set()
    for path in (REPO / "hdgis").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top not in sys.stdlib_module_names and top != "hdgis":
                    found.add(DISTRIBUTION.get(top, top).lower())
    return found


def test_runtime_dependencies_are_what_the_library_imports() -> None:
    runtime = {_requirement_name(r) for r in PYPROJECT["dependencies"]}
    extras = {_requirement_name(r) for name, reqs in PYPROJECT["optional-dependencies"].items()
              if name not in ("dev", "all") for r in reqs}
    imported = imported_distributions()
    assert runtime - imported == set(), "runtime dependencies hdgis never imports"
    assert imported - runtime - extras - OPTIONAL_RUNTIME == set(), "imported but declared nowhere"
    assert {"embreex", "small-gicp", "torch"} <= extras and not {"embreex", "small-gicp", "torch"} & runtime
    assert "fiona" not in runtime


def test_the_extras_module_names_the_extras_of_pyproject() -> None:
    declared = PYPROJECT["optional-dependencies"]
    for extra, modules in EXTRAS.items():
        assert {DISTRIBUTION.get(m, m) for m in modules} <= {_requirement_name(r) for r in declared[extra]}
    assert set(declared["all"][0].split("[")[1].rstrip("]").split(",")) == set(EXTRAS)


@pytest.mark.parametrize("command, extra", [
    (["simulate", "MAP.xodr", "-o", "scan.laz"], "simulate"),
    (["register", "a.laz", "b.laz", "-o", "T.json"], "register"),
    (["annotate", "MAP.xodr", "scan.laz", "-o", "out.laz"], "register"),
    (["train", "config.toml"], "learn"),
    (["predict", "scan.laz", "-o", "out.laz"], "learn"),
    (["mapbuild", "labelled.laz", "-o", "elements.gpkg"], "mapbuild"),
])
def test_a_missing_extra_is_one_line_before_any_work(command, extra, monkeypatch, tmp_path) -> None:
    real = importlib.util.find_spec
    missing = set(EXTRAS[extra])
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name in missing else real(name, *a))
    monkeypatch.chdir(tmp_path)  # the inputs do not exist: the extra is checked first
    result = CliRunner().invoke(__import__("hdgis.cli.main", fromlist=["cli"]).cli, command)
    assert result.exit_code == 1, result.output
    assert result.stderr.splitlines() == [
        f"hdgis: error: hdgis {command[0]} needs the optional extra {extra!r} "
        f"({', '.join(sorted(missing))} is not installed): pip install 'hdgis[{extra}]'"]
