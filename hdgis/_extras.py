"""The optional extras of pyproject.toml, and the one-line refusal when one is missing.

``pip install hdgis`` gives what xodr2gpkg, info, synth, render, transfer, evaluate and
pipeline need; the native stacks of single stages are extras. A command that needs one
calls :func:`require_extra` before any work, which looks the modules up without
importing them (``--help`` and the check stay fast).
"""

from __future__ import annotations

import importlib.util

from hdgis.errors import MissingExtraError

#: extra -> the modules it provides that hdgis imports.
EXTRAS: dict[str, tuple[str, ...]] = {
    "simulate": ("embreex",),
    "register": ("small_gicp",),
    "learn": ("torch",),
    "mapbuild": ("sklearn",),
}


def require_extra(extra: str, command: str) -> None:
    """Refuse to run ``hdgis COMMAND`` when a module of ``extra`` is not installed.

    >>> require_extra("simulate", "simulate") if importlib.util.find_spec("embreex") else None
    >>> EXTRAS["nope"] = ("no_such_module_here",)
    >>> require_extra("nope", "demo")
    Traceback (most recent call last):
    hdgis.errors.MissingExtraError: hdgis demo needs the optional extra 'nope' (no_such_module_here is not installed): pip install 'hdgis[nope]'
    >>> del EXTRAS["nope"]
    """
    missing = [module for module in EXTRAS[extra] if importlib.util.find_spec(module) is None]
    if missing:
        raise MissingExtraError(f"hdgis {command} needs the optional extra {extra!r} "
                                f"({', '.join(missing)} is not installed): pip install 'hdgis[{extra}]'")
