"""The whole annotation chain: map + scan -> labelled scan (+ a report).

``annotate(map_path, scan, config)`` runs, in order:

1. **map**: the map's layers (:func:`hdgis.mapio.read_layers`; OpenDRIVE converted on the fly);
2. **synthesize**: the labelled synthetic cloud (:func:`hdgis.synth.sample`), cropped to the
   scan's extent plus ``crop_margin``;
3. **decimate**: the scan thinned to ``decimate_voxel`` for the registration (one real
   point per voxel), its intensity calibrated (:func:`hdgis.transfer.calibrate_intensity`);
4. **register**: the synthetic cloud aligned onto the scan (:func:`hdgis.register.register`);
5. **transfer**: every scan point labelled from the map (:func:`hdgis.transfer.transfer_labels`);
6. **evaluate** (when the scan has a ``truth`` dimension): one global confusion matrix.

:func:`write_report` writes the figures as JSON, a confusion-matrix PNG, the per-class RMSE
heatmap (thesis Figure 5.19), before/after renders of the alignment, a render of the
labelled scan, and an ``index.html`` that shows them.
"""

from __future__ import annotations

import sys
import time
import tracemalloc
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hdgis.catalog import UNKNOWN, Catalog, load_catalog
from hdgis.errors import InputError, RegistrationError
from hdgis.lasio import PointCloud, read_cloud
from hdgis.register import RegistrationConfig, RegistrationResult, map_in_scan_crs, per_class_rmse, register
from hdgis.transfer import (IntensityFit, TransferConfig, calibrate_intensity, scan_channel, transfer_labels,
                            with_transform)
from hdgis.voxel import voxel_decimate

__all__ = ["REPORT_FILES", "AnnotateConfig", "AnnotationResult", "annotate", "write_report"]


@dataclass(frozen=True)
class AnnotateConfig:
    """Settings of :func:`annotate`; each stage keeps its own config object.

    Parameters
    ----------
    synth : hdgis.synth.SynthConfig, optional
        Synthetic cloud settings (the sampler's defaults when None).
    registration : RegistrationConfig
    transfer : TransferConfig
    decimate_voxel : float
        Voxel (m) the scan is thinned to before registration (the finest stage's voxel).
    crop_margin : float
        The synthetic cloud is cropped to the scan's extent plus this margin (m), which
        must exceed the misregistration.
    epsilon : float
        OpenDRIVE linear-approximation tolerance (m).
    catalog : path, optional
        Class catalog TOML.
    assume_crs : CRS-like, optional
        The CRS of the scan or the map when it has none (EPSG code, WKT, PROJ). A map in
        another CRS than the scan is reprojected to the scan's, with a notice: the
        transform, the labels and the report are in the scan's CRS.
    progress : bool
        tqdm progress bars on stderr.
    """

    synth: object | None = None
    registration: RegistrationConfig = field(default_factory=RegistrationConfig)
    transfer: TransferConfig = field(default_factory=TransferConfig)
    decimate_voxel: float = 0.1
    crop_margin: float = 20.0
    epsilon: float = 0.1
    catalog: str | None = None
    assume_crs: str | None = None
    progress: bool = True


@dataclass
class AnnotationResult:
    """Everything :func:`annotate` produced.

    ``timings`` are wall seconds per stage; ``peak_memory_mb`` holds the peak traced
    allocation per stage only while :mod:`tracemalloc` is tracing (the benchmark starts it).
    """

    labelled: PointCloud
    synthetic: PointCloud
    registration: RegistrationResult
    layers: dict
    timings: dict[str, float]
    peak_memory_mb: dict[str, float]
    evaluation: object | None = None
    per_class: list[dict] = field(default_factory=list)
    catalog: Catalog | None = None
    provenance: dict = field(default_factory=dict)
    intensity: IntensityFit | None = None  # the transfer's intensity calibration, if any

    def figures(self) -> dict:
        """The report's numbers as one JSON-ready dict."""
        cat = self.catalog or load_catalog()
        ids, counts = np.unique(self.labelled.dims["class_id"], return_counts=True)
        return {
            "scan_points": len(self.labelled),
            "synthetic_points": len(self.synthetic),
            "registration": self.registration.as_dict(),
            "per_class_rmse": self.per_class,
            "labels": [{"class": int(i), "name": cat.by_id[int(i)].name if int(i) in cat.by_id else str(i),
                        "points": int(c), "fraction": float(c / len(self.labelled))}
                       for i, c in zip(ids, counts)],
            "evaluation": None if self.evaluation is None else self.evaluation.as_dict(),
            "intensity_calibration": None if self.intensity is None else self.intensity.as_dict(),
            "timings_s": self.timings,
            "peak_memory_mb": self.peak_memory_mb,
            "provenance": self.provenance,
        }


class _Stages:
    """Times each stage and shows a tqdm bar for it on stderr."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.timings: dict[str, float] = {}
        self.memory: dict[str, float] = {}

    @contextmanager
    def stage(self, name: str, total: int = 1):
        from tqdm import tqdm

        bar = tqdm(total=total, desc=f"{name:<10}", file=sys.stderr, disable=not self.enabled,
                   leave=True, bar_format="{desc} {bar} {n_fmt}/{total_fmt} [{elapsed}]")
        started = time.perf_counter()
        tracing = tracemalloc.is_tracing()
        if tracing:
            tracemalloc.reset_peak()
        try:
            yield bar
        finally:
            self.timings[name] = round(time.perf_counter() - started, 3)
            if tracing:
                self.memory[name] = round(tracemalloc.get_traced_memory()[1] / 2 ** 20, 1)
            bar.n = total
            bar.refresh()
            bar.close()


def annotate(map_path: str | Path | dict, scan: PointCloud | str | Path,
             config: AnnotateConfig | None = None) -> AnnotationResult:
    """Label ``scan`` from the map at ``map_path`` (``.xodr``/``.gpkg``, or the layers dict).

    Raises :class:`hdgis.errors.RegistrationError` (and labels nothing) when the map cannot be
    registered to the scan.
    """
    from hdgis.mapio import read_layers
    from hdgis.synth import SynthConfig, sample

    config = config or AnnotateConfig()
    catalog = load_catalog(config.catalog)
    stages = _Stages(config.progress)
    scan_source = "cloud given in memory" if isinstance(scan, PointCloud) else scan
    if not isinstance(scan, PointCloud):
        scan = read_cloud(scan)
    if len(scan) == 0:
        raise InputError("the scan has no points")
    with stages.stage("map"):
        layers = map_path if isinstance(map_path, dict) else read_layers(map_path, epsilon=config.epsilon)
    with stages.stage("synthesize"):
        result = sample(layers, config.synth or SynthConfig(), catalog)
        if len(result.cloud) == 0:
            where = "the map" if isinstance(map_path, dict) else str(map_path)
            raise InputError(f"{where}: no map element yields synthetic points (no Lane, RoadMark, "
                             "RoadObject or RoadSignal surface): nothing to register the scan to")
        synthetic, scan, layers = map_in_scan_crs(result.cloud, scan, layers, config.assume_crs)
        from hdgis.register.geometry import _bbox_text, within_footprint

        inside = within_footprint(synthetic.xyz, scan.xyz, config.crop_margin)
        if not inside.any():

            raise RegistrationError(
                f"the map and the scan do not overlap: no map element lies within "
                f"{config.crop_margin:g} m of the scan (scan covers {_bbox_text(scan.xyz)}, "
                f"the synthetic cloud {_bbox_text(synthetic.xyz)})")
        synthetic = synthetic.subset(inside)
    with stages.stage("decimate"):
        keep = voxel_decimate(scan.xyz, config.decimate_voxel)
        dims = {}
        if "intensity" in scan.dims:
            # the registration finds paint as the ground's brightest share: calibrated, so
            # that asphalt near the sensor is not brighter than paint far away
            intensity = scan.dims["intensity"]
            if config.transfer.intensity_calibration:
                intensity, _ = calibrate_intensity(scan.xyz, intensity, None, scan.dims.get("gps_time"),
                                                   scan_channel(scan))
            dims["intensity"] = intensity[keep]
        decimated = PointCloud(scan.xyz[keep], dims, scan.crs)
    reg_stages = len(config.registration.stages)
    with stages.stage("register", total=reg_stages) as bar:
        registration = register(synthetic, decimated, config.registration,
                                progress=lambda entry: bar.update(1), catalog=catalog)
        rows = per_class_rmse(registration, synthetic.dims["class_id"],
                              {c.id: c.name for c in catalog.classes})
    details: dict = {}
    with stages.stage("transfer"):
        labelled = transfer_labels(scan, synthetic, layers,
                                   with_transform(config.transfer, registration.transform), catalog, details)
    evaluation = None
    if "truth" in scan.dims:
        from hdgis.evaluate import evaluate

        with stages.stage("evaluate"):
            mapped = [c.id for c in catalog.classes if c.id != UNKNOWN]
            evaluation = evaluate(scan.dims["truth"], labelled.dims["class_id"],
                                  {c.id: c.name for c in catalog.classes}, score_labels=mapped)
    return AnnotationResult(labelled, synthetic, registration, layers, stages.timings,
                            stages.memory, evaluation, rows, catalog,
                            _provenance(map_path, scan_source, scan, config, catalog), details.get("intensity"))


def _provenance(map_path, scan_source, scan: PointCloud, config: AnnotateConfig, catalog: Catalog) -> dict:
    """What produced the labels: inputs, every parameter, the CRS, the hdgis version."""
    import dataclasses
    import datetime
    import platform

    from hdgis import __version__
    from hdgis.crs import with_epsg

    def plain(value):
        if dataclasses.is_dataclass(value):
            return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        if isinstance(value, dict):
            return {str(k): plain(v) for k, v in value.items()}
        return value if isinstance(value, (str, int, float, bool, type(None))) else str(value)

    crs = None if scan.crs is None else with_epsg(scan.crs)
    return {
        "hdgis_version": __version__, "python": platform.python_version(),
        "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "inputs": {"map": "layers given in memory" if isinstance(map_path, dict) else str(map_path),
                   "scan": str(scan_source), "scan_points": len(scan), "catalog": catalog.source},
        "crs": None if crs is None else {"name": crs.name, "epsg": crs.to_epsg()},
        "parameters": plain(config),
    }


from hdgis.annotate.report import REPORT_FILES, write_report  # noqa: E402 - after AnnotationResult
