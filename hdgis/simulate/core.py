"""simulate(): map -> realistic world -> trajectory -> scan -> misregistered point cloud."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import geopandas as gpd
import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.spatial import cKDTree

from hdgis._budget import check_memory
from hdgis.catalog import UNKNOWN, Catalog, load_catalog
from hdgis.errors import InputError
from hdgis.lasio import PointCloud, write_cloud
from hdgis.mapio import read_layers
from hdgis.simulate import georef
from hdgis.simulate.config import SimulationConfig
from hdgis.simulate.materials import PAINTED_CLASSES
from hdgis.simulate.scanner import scan
from hdgis.simulate.scene import World
from hdgis.simulate.survey import Returns, frame_order
from hdgis.simulate.survey import trajectory_drift as scanner_drift
from hdgis.simulate.trajectory import Pass, build_passes
from hdgis.simulate.world import WorldBuilder
from hdgis.voxel import voxel_decimate

log = logging.getLogger("hdgis.simulate")


@dataclass
class Simulation:
    """Everything a simulation produced; :func:`simulate` returns its first two fields."""

    cloud: PointCloud
    transform: np.ndarray  # 4x4, points_scan = transform @ points_true
    transform_info: dict
    world: World
    passes: list[Pass]  # local coordinates (world.origin)
    returns: Returns
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def rays(self) -> int:
        return self.returns.rays


def _crs(layers: dict[str, gpd.GeoDataFrame]):
    for gdf in layers.values():
        if gdf is not None and gdf.crs is not None:
            return gdf.crs
    return None


def run_simulation(map_path_or_layers: str | Path | dict[str, gpd.GeoDataFrame],
                   config: SimulationConfig | None = None, catalog: Catalog | None = None) -> Simulation:
    """Simulate a survey of the map and keep every intermediate product."""
    config = config or SimulationConfig()
    catalog = catalog or load_catalog()
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    layers = (read_layers(map_path_or_layers) if isinstance(map_path_or_layers, (str, Path))
              else dict(map_path_or_layers))
    try:
        passes = build_passes(layers, catalog, config.lanes, config.trajectory_spacing,
                              config.min_pass_length, config.max_length)
    except InputError as error:
        if isinstance(map_path_or_layers, (str, Path)):
            raise InputError(f"{map_path_or_layers}: {error}") from None
        raise
    check_scan_budget(sum(p.length for p in passes), config,
                      f"{map_path_or_layers}: " if isinstance(map_path_or_layers, (str, Path)) else "")
    timings["trajectory"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    builder = WorldBuilder(layers, passes, config, catalog, config.seed)
    origin = builder.origin
    builder.build_ground()
    local = [Pass(p.xyz - origin, p.s) for p in passes]
    for p in local:  # the vehicle rides on the real road, not on the mapped one
        z = builder.ground(p.xyz[:, :2])
        z = np.where(np.isfinite(z), z, p.xyz[:, 2])
        p.xyz[:, 2] = gaussian_filter1d(z, 1.0 / max(config.trajectory_spacing, 1e-3), mode="nearest") \
            if len(z) > 4 else z
    builder.build_objects()
    builder.build_signals()
    builder.build_clutter(local)
    world = builder.out.world(origin)
    if not len(world):
        where = f"{map_path_or_layers}: " if isinstance(map_path_or_layers, (str, Path)) else ""
        raise InputError(f"{where}nothing to scan: no Lane, RoadMark, RoadObject or RoadSignal triangles "
                         "near the trajectory")
    timings["world"] = time.perf_counter() - t0
    log.info("world: %d triangles, %d passes, %.0f m driven", len(world), len(local),
             sum(p.length for p in local))
    t0 = time.perf_counter()
    world.scene()
    timings["scene"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    returns = scan(world, local, config)
    timings["scan"] = time.perf_counter() - t0
    pivot = np.round(np.concatenate([p.xyz for p in local]).mean(axis=0) + origin, 2)
    metres, degrees = config.misregistration
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, 0x6E0]))
    if metres > 0 or degrees > 0:
        info = georef.random_misregistration(metres, degrees, pivot, rng)
    else:
        info = georef.describe(np.eye(4), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), pivot)
    applied = np.asarray(info["matrix"])
    # The true positions are returns.xyz + origin; the offset is added on the way.
    xyz = georef.apply(applied, returns.xyz, origin) if metres > 0 or degrees > 0 else returns.xyz + origin
    drift = _rigid_part_of_drift(returns, local, builder, world, config, catalog)
    info = _known_error(applied @ drift, pivot, info, drift, config)
    matrix = np.asarray(info["matrix"])
    dims = {
        "intensity": returns.intensity,
        "return_number": returns.return_number,
        "number_of_returns": returns.number_of_returns,
        "classification": catalog.asprs(returns.class_id).astype(np.uint8),
        "user_data": returns.beam,
        "scan_angle": np.round(returns.scan_angle / 0.006).astype(np.int16),
        "point_source_id": (returns.pass_id + 1).astype(np.uint16),
        "gps_time": returns.gps_time,
        "truth": returns.class_id.astype(np.int16),
    }
    if config.point_order == "frame":
        order = frame_order(returns, config.rotation_rate)
        returns, xyz, dims = returns.take(order), xyz[order], {k: v[order] for k, v in dims.items()}
    cloud = PointCloud(xyz, dims, _crs(layers))
    return Simulation(cloud, matrix, info, world, local, returns, timings)


#: Bytes a firing costs until the scan is written (up to two echoes in the
#: returns, the cloud and laspy's record copy, the batch temporaries).
BYTES_PER_RAY = 200
#: Bytes of the world per metre of street at clutter density 1 (candidate spots,
#: cars, people, bushes, furniture as triangles), a generous upper estimate.
CLUTTER_BYTES_PER_METRE = 40_000


def check_scan_budget(driven: float, config: SimulationConfig, where: str = "") -> None:
    """Refuse, before any world is built, a scan whose firings or clutter would not fit in memory.

    >>> check_scan_budget(100.0, SimulationConfig())
    """
    columns = max(round(360.0 / config.horizontal_resolution), 1)
    rays = driven / config.speed * config.rotation_rate * columns * config.beams
    check_memory(rays * BYTES_PER_RAY,
                 f"{where}scanning {rays:.3g} firings ({driven:.0f} m driven at speed {config.speed:g} m/s, "
                 f"rate {config.rotation_rate:g} Hz, h-res {config.horizontal_resolution:g} deg, "
                 f"{config.beams} beams)")
    check_memory(config.clutter_density * max(driven, 10.0) * CLUTTER_BYTES_PER_METRE,
                 f"{where}clutter {config.clutter_density:g} over {driven:.0f} m driven")


#: Points (spatially thinned) over which the rigid part of the drifts is fitted.
_DRIFT_FIT_POINTS = 50_000
_DRIFT_FIT_VOXEL = 0.25  # m: one point per voxel weighs surfaces by area, not by scan density
#: Classes the map draws as symbols (a tree as a box): their echoes show nothing of the drift.
_SYMBOLIC_CLASSES = ("tree", "vegetation")
#: A sample of the paint's outline is seen where a paint echo lies this close (m).
_PAINT_SEEN = 0.15


def _rigid_part_of_drift(returns: Returns, passes: list[Pass], builder: WorldBuilder, world: World,
                         config: SimulationConfig, catalog: Catalog) -> np.ndarray:
    """The rigid motion hidden in the survey's slow errors, 4x4 in map coordinates.

    The trajectory drift moves every echo of a pass; the road-height drift lifts the
    ground and what stands on it (not the buildings, set on the map's heights). What a
    registration to the map can see of that is what the scanned mapped surfaces (but
    trees and vegetation, which the map draws as symbols) show:
    each echo's displacement along its surface's normal, and the paint's across its
    outline (:func:`georef.observed_rigid_part`). That motion cannot be told apart from the
    georeferencing error, so it belongs to the known error: over a few hundred metres,
    centimetres and hundredths of a degree.
    """
    # The mapped surfaces the map models as they are: not the crowns and hedges it draws
    # as boxes and cylinders, which no registration to the map can match to centimetres.
    symbolic = [catalog.by_name[n].id for n in _SYMBOLIC_CLASSES if n in catalog.by_name]
    mapped = np.flatnonzero((returns.class_id >= 0) & ~np.isin(returns.class_id, symbolic))
    mapped = mapped[:: max(1, len(mapped) // _DRIFT_FIT_POINTS)]
    xyz = returns.xyz[mapped]
    grid = np.floor(xyz.min(axis=0) / _DRIFT_FIT_VOXEL) * _DRIFT_FIT_VOXEL  # voxels on whole multiples
    pick = mapped[voxel_decimate(xyz, _DRIFT_FIT_VOXEL, grid)]
    xyz = returns.xyz[pick]
    cls = returns.class_id[pick]
    displacement = scanner_drift(passes, config, returns.pass_id[pick], returns.gps_time[pick])
    building = catalog.by_name.get("building")
    lifted = cls != (building.id if building is not None else UNKNOWN)
    displacement[lifted, 2] += builder.drift(xyz[lifted, :2])
    # observations as (points, displacements, directions, weights): the surfaces', then the paint's
    observations = [(xyz, displacement, world.normals()[returns.triangle[pick]], np.ones(len(pick)))]
    outline = _paint_outline_observations(returns, passes, builder, config, catalog)
    if outline is not None:
        observations.append(outline)
    local = georef.observed_rigid_part(*(np.concatenate(column) for column in zip(*observations)))
    to_map = np.eye(4)
    to_map[:3, 3] = builder.origin
    return to_map @ local @ np.linalg.inv(to_map)


def _paint_outline_observations(returns: Returns, passes: list[Pass], builder: WorldBuilder,
                                config: SimulationConfig, catalog: Catalog):
    """What the road paint shows in plan view: (points, displacements, directions, weights) or None.

    Paint is told from asphalt by its brightness, so it shows a displacement across its
    outline only: a line's sides pin the across-line position, a dash's ends the
    along-line one; a slide along a solid line shows nothing. The outline is sampled
    every few centimetres; a sample counts where the scan has paint within
    ``_PAINT_SEEN`` of it (not under a parked car, not out of range), with the
    displacement of the nearest paint echo, weighing its share of outline length
    against the voxel side of the surfaces' echoes.
    """
    outline, normal, length = builder.paint_outline()
    painted = [catalog.by_name[n].id for n in PAINTED_CLASSES if n in catalog.by_name]
    paint = np.flatnonzero(np.isin(returns.class_id, painted))
    if not len(outline) or not len(paint):
        return None
    distance, nearest = cKDTree(returns.xyz[paint, :2]).query(outline, distance_upper_bound=_PAINT_SEEN,
                                                                workers=-1)
    seen = np.isfinite(distance)
    if not seen.any():
        return None
    echo = paint[nearest[seen]]
    points = np.column_stack([outline[seen], returns.xyz[echo, 2]])
    shift = scanner_drift(passes, config, returns.pass_id[echo], returns.gps_time[echo])
    direction = np.column_stack([normal[seen], np.zeros(int(seen.sum()))])
    return points, shift, direction, length[seen] / _DRIFT_FIT_VOXEL


def _known_error(matrix: np.ndarray, pivot: np.ndarray, drawn: dict, drift: np.ndarray,
                 config: SimulationConfig) -> dict:
    """The sidecar: the scan's whole rigid error (``matrix``), the drawn misregistration and the drift part."""
    info = georef.describe(matrix, *georef.decompose(matrix, pivot), pivot)
    metres, degrees = config.misregistration
    info["misregistration"] = {"metres": metres, "degrees": degrees,
                               **{k: drawn[k] for k in ("translation", "rotation_deg", "matrix")}}
    drift_shift, drift_angles = georef.decompose(drift, pivot)
    info["drift"] = {"translation": drift_shift.tolist(),
                     "rotation_deg": dict(zip(("roll", "pitch", "yaw"), drift_angles)),
                     "note": "the rigid part of the trajectory and road-height drift that the mapped surfaces show "
                             "(along their normals; the paint across its outline); matrix = misregistration.matrix @ drift"}
    info["seed"] = config.seed
    return info


def simulate(map_path_or_layers: str | Path | dict[str, gpd.GeoDataFrame],
             config: SimulationConfig | None = None,
             catalog: Catalog | None = None) -> tuple[PointCloud, np.ndarray]:
    """Simulate a mobile-mapping LiDAR survey of a map.

    Parameters
    ----------
    map_path_or_layers
        An ``.xodr`` or GeoPackage path, or the layers as :func:`hdgis.mapio.read_layers` returns them.
    config
        :class:`SimulationConfig` (defaults when omitted).
    catalog
        Class catalog for the true classes (the shipped one when omitted).

    Returns
    -------
    cloud : PointCloud
        The scan, in the map's CRS, displaced by the georeferencing error. Dims:
        ``intensity``, ``return_number``, ``number_of_returns``, ``classification``
        (ASPRS code of the true class), ``user_data`` (laser channel, 0 = lowest),
        ``scan_angle`` (LAS units of 0.006 deg: beam azimuth relative to the
        vehicle's heading), ``point_source_id`` (pass, from 1), ``gps_time``
        (GPS week seconds) and ``truth`` (the true hdgis class id, -1 for clutter
        and terrain).
    transform : (4, 4) ndarray
        ``points_scan = transform @ points_true``: the drawn misregistration composed with
        the rigid part of the trajectory and road-height drift (see ``transform_info``).
    """
    sim = run_simulation(map_path_or_layers, config, catalog)
    return sim.cloud, sim.transform


def write_scan(path: str | Path, sim: Simulation, catalog: Catalog | None = None,
               overwrite: bool = False) -> tuple[Path, Path]:
    """Write the scan (LAS/LAZ) and its ``.transform.json`` beside it, both atomically."""
    from hdgis._atomic import check_output

    catalog = catalog or load_catalog()
    path = Path(path)
    sidecar = georef.transform_path(path)
    check_output(path, overwrite)
    check_output(sidecar, overwrite)
    write_cloud(path, sim.cloud, overwrite=overwrite, class_table=catalog.lookup_table())
    georef.write_transform(sidecar, sim.transform_info, overwrite=True)
    return path, sidecar
