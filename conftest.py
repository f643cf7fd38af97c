"""Repository-wide pytest set-up: doctests of hdgis/ that need an optional package.

``--doctest-modules`` imports every module of hdgis/. A package built on an optional
extra (``hdgis.learn`` on torch, ``pip install hdgis[learn]``) is not collected where
that extra is absent; the run's header names each one and why, so nothing is left out
silently.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

#: hdgis sub-packages that import an optional package, and that package.
OPTIONAL = {"hdgis/learn": "torch"}

ROOT = Path(__file__).resolve().parent
_MISSING = {folder: module for folder, module in OPTIONAL.items() if importlib.util.find_spec(module) is None}


def pytest_ignore_collect(collection_path: Path, config) -> bool | None:
    for folder in _MISSING:
        if collection_path == ROOT / folder or (ROOT / folder) in collection_path.parents:
            return True
    return None


def pytest_terminal_summary(terminalreporter) -> None:
    for folder, module in _MISSING.items():
        terminalreporter.write_line(f"doctests of {folder}/ not collected: {module} is not installed")
