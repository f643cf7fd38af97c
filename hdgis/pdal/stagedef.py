"""What every native stage is made of: the parsed stage, the run context, the definition,
and helpers the stage modules share."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hdgis.errors import PipelineError
from hdgis.lasio import PointCloud
from hdgis.pdal.dims import pdal_name, resolve
from hdgis.pdal.las import View, pdal_cast
from hdgis.pdal.options import Opt


@dataclass
class Stage:
    """One stage of a parsed pipeline: type, tag, inputs and parsed options."""

    index: int
    type: str
    tag: str
    inputs: list[str]
    options: dict[str, Any]
    raw: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return f"stage {self.index + 1} ({self.type}, tag {self.tag!r})"


@dataclass
class Context:
    """What a running pipeline shares.

    ``forward_headers``: the header of every readers.las file in the pipeline,
    which ``writers.las forward`` draws on (PDAL shares them table-wide).
    """

    overwrite: bool = False
    forward_headers: list[dict] | None = None
    #: stage tag -> files that writers upstream of it will have written when it runs
    upstream_outputs: dict[str, set[str]] = field(default_factory=dict)


Runner = Callable[[Stage, list[View], Context], tuple[list[View], dict]]


@dataclass(frozen=True)
class StageDef:
    """A native stage: kind (reader/filter/writer), options, checks and runner."""

    name: str
    kind: str
    description: str
    options: dict[str, Opt]
    run: Runner
    check: Callable[[Stage, Context], None] | None = None


def require_file(stage: Stage, option: str, ctx: Context | None = None) -> None:
    """The file an option names exists, or a writer upstream of the stage makes it."""
    value = stage.options.get(option)
    if not value or Path(value).is_file():
        return
    made = ctx.upstream_outputs.get(stage.tag, set()) if ctx is not None else set()
    if str(Path(value).resolve()) in made:
        return
    raise PipelineError(f"{stage.label}: {option} {value}: no such file")


def per_view(function: Callable[[Stage, PointCloud], PointCloud]) -> Runner:
    """A filter PDAL applies to each input view independently."""
    def run(stage: Stage, views: list[View], ctx: Context) -> tuple[list[View], dict]:
        return [View(function(stage, v.cloud), v.headers) for v in views], {}
    return run


def dim_getter(cloud: PointCloud, where: str) -> Callable[[str], np.ndarray]:
    def get(name: str) -> np.ndarray:
        key = resolve(name, cloud.dims)
        if key in ("X", "Y", "Z"):
            return cloud.xyz[:, "XYZ".index(key)]
        if key not in cloud.dims:
            raise PipelineError(f"{where}: dimension {name!r} does not exist "
                                f"(the points have X, Y, Z, {', '.join(map(pdal_name, cloud.dims))})")
        return cloud.dims[key]
    return get


def set_dim(cloud: PointCloud, name: str, values: np.ndarray, mask: np.ndarray | None = None) -> None:
    """Write values into a dimension (created as double if new, as PDAL >= 2.7)."""
    key = resolve(name, cloud.dims)
    values = np.broadcast_to(np.asarray(values, dtype=np.float64), (len(cloud),))
    if key in ("X", "Y", "Z"):
        target = cloud.xyz[:, "XYZ".index(key)]
    else:
        if key not in cloud.dims:
            cloud.dims[key] = np.zeros(len(cloud), np.float64)
        target = cloud.dims[key]
    mask = np.ones(len(cloud), bool) if mask is None else np.asarray(mask, bool)
    if target.dtype.kind in "iu":
        target[mask] = pdal_cast(values[mask], target.dtype)
    elif target.dtype.kind == "b":
        target[mask] = np.round(values[mask]).astype(bool)
    else:
        target[mask] = values[mask]


def readable_las(stage: Stage, option: str) -> None:
    """Refuse a file that is not LAS/LAZ now rather than halfway through the run."""
    from hdgis.errors import InputError
    from hdgis.pdal.las import header_info

    value = stage.options.get(option)
    if value and Path(value).is_file():
        try:
            header_info(value)
        except InputError as error:
            raise PipelineError(f"{stage.label}: {option} {error}") from None


#: Options PDAL accepts on every stage; the native executor ignores them.
COMMON_OPTIONS = {"user_data": Opt(lambda v: v, doc="free-form, ignored")}
