"""PDAL JSON pipelines, run by real PDAL when present, else by hdgis' own executor.

>>> from hdgis.pdal import run_pipeline                      # doctest: +SKIP
>>> result = run_pipeline("pipelines/icp.json", {
...     "stage.fixed.filename": "scan.las", "stage.moving.filename": "synthetic.las",
...     "writers.las.filename": "moved.las"})                 # doctest: +SKIP
>>> result.stage("filters.icp")["composed"]                   # doctest: +SKIP

``engine="auto"`` uses PDAL (Python binding, else the ``pdal`` command) when
it is installed and the pipeline uses no hdgis-only option, and the native
executor otherwise; ``"pdal"`` and ``"native"`` force one. The native executor
implements the stages in :data:`NATIVE_STAGES` with PDAL's option names,
defaults, semantics and metadata keys, and refuses anything else before any
work starts.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hdgis._atomic import check_output
from hdgis.errors import PipelineError
from hdgis.pdal import engines
from hdgis.pdal.algorithms import IcpResult, icp, parse_matrix
from hdgis.pdal.pipeline import (
    PipelineResult, check_files, native_only_options, run_native, validate, validate_stages,
)
from hdgis.pdal.spec import apply_overrides, load_spec, normalise, parse_override_args
from hdgis.pdal.stages import NATIVE_STAGES

log = logging.getLogger(__name__)

ENGINES = ("auto", "pdal", "native")


def resolve_pipeline(spec_or_path: str | Path | list | dict, overrides: Any = None) -> list[dict]:
    """The pipeline as PDAL will run it: explicit types, tags, inputs, overrides applied."""
    raw, name = load_spec(spec_or_path)
    return apply_overrides(normalise(raw, name), overrides)


def run_pipeline(spec_or_path: str | Path | list | dict, overrides: Any = None,
                 engine: str = "auto", *, overwrite: bool = False) -> PipelineResult:
    """Run a PDAL pipeline (a JSON file, JSON text, or the parsed list/dict).

    Parameters
    ----------
    spec_or_path
        The pipeline.
    overrides
        Stage options as on PDAL's command line: a mapping such as
        ``{"readers.las.filename": "in.las", "stage.fixed.filename": "a.las"}``
        or a list like ``["--filters.icp.max_dist=2"]``.
    engine
        ``"auto"``, ``"pdal"`` or ``"native"``.
    overwrite
        Replace existing output files (PDAL always does; hdgis refuses unless asked).

    Returns
    -------
    PipelineResult
        ``.views`` (terminal point views), ``.metadata`` (PDAL's keys),
        ``.engine`` (which one ran).
    """
    if engine not in ENGINES:
        raise PipelineError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    raw, name = load_spec(spec_or_path)
    stages = apply_overrides(normalise(raw, name), overrides)
    check_files(stages, name)
    hdgis_only = native_only_options(stages)
    real = engines.pdal_engine()
    if engine == "pdal":
        if real is None:
            raise PipelineError("engine 'pdal': PDAL is not installed (no 'import pdal', no pdal "
                                "command); use engine 'native' or 'auto'")
        if hdgis_only:
            raise PipelineError(f"engine 'pdal': {', '.join(hdgis_only)} exist only in hdgis' "
                                "native executor; real PDAL would refuse them")
    use_pdal = engine == "pdal" or (engine == "auto" and real is not None and not hdgis_only)
    if engine == "auto" and real is not None and hdgis_only:
        log.info("using the native executor: %s are hdgis-only options", ", ".join(hdgis_only))
    if use_pdal:
        for stage in stages:  # hdgis' rule holds for PDAL too: never destroy a user's file
            if stage["type"].startswith("writers.") and "filename" in stage:
                check_output(str(stage["filename"]).replace("#", "1"), overwrite)
        return engines.run_pdal_python(stages) if real == "pdal-python" else engines.run_pdal_cli(stages)
    return run_native(validate_stages(stages, name, overwrite=overwrite), overwrite=overwrite)


def validate_pipeline(spec_or_path: str | Path | list | dict, overrides: Any = None,
                      *, overwrite: bool = False) -> list[dict]:
    """Validate for the native executor; returns the resolved stages (raises PipelineError)."""
    return [s.raw for s in validate(spec_or_path, overrides, overwrite=overwrite)]


__all__ = ["run_pipeline", "validate_pipeline", "resolve_pipeline", "PipelineResult",
           "NATIVE_STAGES", "ENGINES", "parse_override_args", "icp", "IcpResult", "parse_matrix"]
