"""Running a pipeline through real PDAL: the Python binding, else the ``pdal`` command.

Both receive the pipeline after hdgis has resolved implicit types, tags,
inputs and command-line overrides, so what PDAL runs is exactly what the
native executor would have run.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pyproj

from hdgis.errors import PipelineError
from hdgis.lasio import PointCloud
from hdgis.pdal.dims import PDAL_TO_LASPY
from hdgis.pdal.pipeline import PipelineResult


def _import_pdal():
    """The ``pdal`` Python binding, or None (a separate function so tests can mock it)."""
    try:
        import pdal  # noqa: PLC0415 - optional dependency
    except Exception:  # ImportError, or a binding whose libpdal is missing
        return None
    return pdal if hasattr(pdal, "Pipeline") else None


def _pdal_command() -> str | None:
    return shutil.which("pdal")


def pdal_engine() -> str | None:
    """Which real PDAL is available: "pdal-python", "pdal-cli" or None."""
    if _import_pdal() is not None:
        return "pdal-python"
    if _pdal_command() is not None:
        return "pdal-cli"
    return None


def array_to_cloud(array: np.ndarray, crs: pyproj.CRS | None = None) -> PointCloud:
    """A PDAL structured array (fields X, Y, Z, Classification, ...) as a PointCloud."""
    names = array.dtype.names or ()
    missing = {"X", "Y", "Z"} - set(names)
    if missing:
        raise PipelineError(f"PDAL returned points without {', '.join(sorted(missing))}")
    xyz = np.column_stack([array["X"], array["Y"], array["Z"]]).astype(np.float64)
    dims = {PDAL_TO_LASPY.get(n, n): np.asarray(array[n]).copy() for n in names if n not in ("X", "Y", "Z")}
    return PointCloud(xyz, dims, crs)


def for_pdal(stages: list[dict]) -> list[dict]:
    """Resolved stages as PDAL JSON: readers carry no (empty) ``inputs`` key."""
    return [{k: v for k, v in s.items() if not (k == "inputs" and not v)} for s in stages]


def run_pdal_python(stages: list[dict]) -> PipelineResult:
    """Execute through ``pdal.Pipeline(json).execute()``."""
    pdal = _import_pdal()
    if pdal is None:
        raise PipelineError("engine 'pdal': the pdal Python binding is not importable")
    text = json.dumps({"pipeline": for_pdal(stages)})
    try:
        pipeline = pdal.Pipeline(text)
        pipeline.execute()
    except Exception as error:  # PDAL raises RuntimeError with its own message
        raise PipelineError(f"PDAL: {error}") from None
    metadata: Any = getattr(pipeline, "metadata", {}) or {}
    if isinstance(metadata, str):
        metadata = json.loads(metadata)
    metadata = metadata.get("metadata", metadata.get("stages", metadata))
    crs = None
    wkt = getattr(pipeline, "srswkt2", "") or ""
    if wkt:
        try:
            crs = pyproj.CRS.from_wkt(wkt)
        except pyproj.exceptions.CRSError:
            crs = None
    views = [array_to_cloud(a, crs) for a in getattr(pipeline, "arrays", [])]
    return PipelineResult(views, dict(metadata), "pdal-python", _by_tag(stages, metadata), stages)


def run_pdal_cli(stages: list[dict], timeout: float | None = None) -> PipelineResult:
    """Execute through ``pdal pipeline FILE --metadata META``; views are read back
    from the terminal writers' files (the command keeps none in memory)."""
    from hdgis.pdal.las import read_las

    command = _pdal_command()
    if command is None:
        raise PipelineError("engine 'pdal': no pdal command on PATH")
    with tempfile.TemporaryDirectory(prefix="hdgis-pdal-") as tmp:
        spec, meta = Path(tmp) / "pipeline.json", Path(tmp) / "metadata.json"
        spec.write_text(json.dumps({"pipeline": for_pdal(stages)}, indent=1), encoding="utf-8")
        try:
            done = subprocess.run([command, "pipeline", str(spec), "--metadata", str(meta)],
                                  capture_output=True, text=True, timeout=timeout, check=False)
        except (OSError, subprocess.TimeoutExpired) as error:
            raise PipelineError(f"pdal pipeline: {error}") from None
        if done.returncode != 0:
            message = (done.stderr or done.stdout).strip().splitlines()
            raise PipelineError(f"pdal pipeline failed (exit {done.returncode}): "
                                f"{message[-1] if message else 'no message'}")
        metadata = json.loads(meta.read_text(encoding="utf-8")) if meta.exists() else {}
    metadata = metadata.get("stages", metadata)
    consumed = {t for s in stages for t in s.get("inputs", [])}
    views = []
    for stage in stages:
        if stage["tag"] not in consumed and stage["type"] == "writers.las":
            filename = stage["filename"]
            if "#" not in filename and Path(filename).exists():
                views.append(read_las(filename)[0].cloud)
    return PipelineResult(views, dict(metadata), "pdal-cli", _by_tag(stages, metadata), stages)


def _by_tag(stages: list[dict], metadata: dict) -> dict[str, dict]:
    """Map tags to metadata nodes: PDAL keys nodes by type, listing repeats in order."""
    seen: dict[str, int] = {}
    out: dict[str, dict] = {}
    for stage in stages:
        node = metadata.get(stage["type"])
        i = seen.get(stage["type"], 0)
        seen[stage["type"]] = i + 1
        if isinstance(node, list):
            node = node[i] if i < len(node) else None
        if isinstance(node, dict):
            out[stage["tag"]] = node
    return out
