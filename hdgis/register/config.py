"""Settings of the registration stage: ICP variants, the coarse-to-fine schedule, the config."""

from __future__ import annotations

import math
from dataclasses import dataclass

from hdgis.errors import InputError


METHODS = {"point_to_plane": "PLANE_ICP", "point_to_point": "ICP", "gicp": "GICP"}


@dataclass(frozen=True)
class Stage:
    """One step of the coarse-to-fine schedule.

    Parameters
    ----------
    voxel : float
        Decimation voxel (m) of both clouds in this stage.
    max_distance : float
        Maximum correspondence distance (m).
    max_iterations : int
        Iteration cap of this stage.
    """

    voxel: float
    max_distance: float
    max_iterations: int = 30


#: Pulls in misregistrations of a few metres / degrees, ends at 0.1 m voxels.
#: The last (fine) stage's 0.1 m gate is 5 sigma of a 2 cm sensor: it trims clutter the
#: map lacks (cars, people), which would otherwise bias the along-street direction.
DEFAULT_SCHEDULE: tuple[Stage, ...] = (
    Stage(1.0, 3.0, 30),
    Stage(0.5, 1.0, 30),
    Stage(0.2, 0.3, 30),
    Stage(0.1, 0.2, 30),
    Stage(0.1, 0.1, 60),
)


#: Range of the settings the CLI offers: (lowest, lowest excluded, highest or None),
#: checked by the config and offered by the CLI's option types (``hdgis.cli._options.limited``).
LIMITS: dict[str, tuple[float, bool, float | None]] = {
    "max_distance": (0, True, None), "max_iterations": (1, False, None), "min_fitness": (0, False, 1),
}


@dataclass(frozen=True)
class RegistrationConfig:
    """Settings of :func:`register` (defaults after the thesis' Table 4.1, plus a schedule).

    Parameters
    ----------
    method : {"point_to_plane", "point_to_point", "gicp"}
        ICP variant ("transformation type" of Table 4.1).
    schedule : tuple of Stage
        Coarse-to-fine stages; the last one is the "fine" stage whose gate defines
        fitness and inlier RMSE.
    max_distance, max_iterations : float, int, optional
        Override the last stage's gate and iteration cap (the CLI's ``--max-distance``).
    init : 4x4 array-like, optional
        Initial guess of the source-to-target transform (identity by default, as in the thesis).
    normal_radius, normal_max_nn : float, int
        KD-tree neighbourhood for normals (Table 4.1: 0.2 m, 30). small_gicp estimates the
        target normals from the ``normal_max_nn`` nearest voxels of each stage; the radius
        bounds the neighbourhood of the synthetic normals behind ``plane_rmse``.
    min_fitness : float
        Below this fitness *within the scan's footprint* the registration is refused:
        inliers at the final gate over the synthetic points that lie in ``overlap_voxel``
        cubes holding scan points. Open3D's fitness (inliers over all synthetic points,
        reported as ``fitness``) falls with every street of the map the survey did not
        drive (0.07 on esmini's junction grid, correctly registered), so it cannot
        tell a failure from a small survey of a large map.
    overlap_voxel : float
        Cube size (m) of the scan's footprint for ``min_fitness``.
    exclude_classes : tuple of str
        Classes kept out of the registration (unknown, vegetation, tree). Every
        ``*_classes`` option names classes of the catalog :func:`register` is given (an
        int is taken as a class id); :func:`hdgis.catalog.with_class_ids` resolves them.
    flat_classes : tuple of str
        Map classes painted on the road (roadmark, parking, crosswalk): only their points
        at road level take part (see :func:`hdgis.register.geometry._lowest_layer`); maps
        that give parking spaces a height would otherwise add walls and lids no scanner sees.
    rotation_epsilon_deg, translation_epsilon : float
        Convergence thresholds of each ICP stage (the aim is 0.01 deg / 2 cm).
    planar_classes : tuple of str
        Map classes whose surfaces are planar enough for ``plane_rmse`` (roadmark,
        parking, lanes, building, barrier).
    standing_classes : tuple of str
        The planar classes that stand up (barrier, building): not ground.
    normal_space_bins : int
        Azimuth bins of the normal-space sampling of the source in the coarse stages (0 =
        off): keeps the ground from outweighing the vertical structures that fix the
        along-street position, so the coarse stages converge in fewer iterations; the
        final stage uses every point (its precision).
    object_cap : int
        Equal say per map object (0 = off): when the source carries ``layer_id`` and
        ``feature_id``, each RoadObject / RoadSignal feature keeps at most this many points
        per stage (a random subset). Every object is off the real world by its own error;
        unbalanced, one long wall or barrier outweighs dozens of poles and signs and its
        error becomes the registration's, while balanced objects' errors average out.
        Ground (lanes, marks) is left whole: it carries height, roll and pitch.
    object_balance : bool
        In the robust final stage, scale down each RoadObject / RoadSignal feature whose
        total weight exceeds the median feature's to that median (needs ``layer_id`` and
        ``feature_id`` on the source, as ``hdgis synth`` writes them). Where the along-road
        position comes from a few big objects and a few dozen poles and signs, each placed
        off the map by its own error (MarcelBruckner's 500 m road), one gantry's error
        then no longer becomes the registration's.
    mark_refinement, mark_classes
        Use the road marks (map classes ``mark_classes``: roadmark, crosswalk) when the
        target has an ``intensity`` dimension: the scan's paint (bright points at ground
        level) enters the road-mark search and the robust refinement.
    mark_min_overlap, mark_max_shift, mark_min_gain
        Acceptance of the older 2D mark ICP :func:`hdgis.register.refine._refine_on_marks`
        (kept as a library function; the pipeline uses the search and the refinement).
    mark_search_radius, mark_search_yaw_deg, mark_search_margin
        The road-mark search after the ICP stages (:func:`hdgis.register.refine._search_on_marks`):
        every x, y shift within ``mark_search_radius`` m and heading within
        +-``mark_search_yaw_deg`` of the ICP result (and of the initial guess, when ICP
        moved away from it) is scored by how well the scan's paint lies on the map's
        marks (0..1); the best candidate replaces the ICP result when its score beats
        the ICP result's by ``mark_search_margin``. On a flat
        map (an open junction, a car park) ICP's x, y and heading are unreliable: it
        ended 2.8 m and 2 deg off on esmini's parking demo, 4.4 m and 1.2 deg on its
        junction grid, where the search brought both within 0.2 m.
    robust_refinement : bool
        Run the schedule's last stage as the robust refinement
        (:func:`hdgis.register.robust._robust_refine`): Geman-McClure IRLS
        point-to-plane on the synthetic cloud's normals, the road marks in the same
        solve, gates from 0.5 m down to the stage's ``max_distance``, its voxel and
        iteration cap. False runs every stage with small_gicp.
    robust_max_points : int
        Synthetic points of the refinement (half ground, half structures, at random).
    mark_weight : float
        Total weight of the road-mark pairs relative to the vertical structures'
        (façades, poles, signs; each off the map by its own error) in the refinement;
        never less than one per pair.
    mark_pairing : {"centroid", "kernel"}
        Paint-to-mark residuals of the refinement: "centroid" pairs each paint point
        with the centroid of the mark samples near it
        (:func:`hdgis.register.robust._mark_system`); "kernel" pairs it with every
        sample near it, weighted by a Gaussian over the two samplings' local densities
        (:func:`hdgis.register.robust._mark_system_kernel`, unbiased when paint and
        marks sample the same area). The default: against "centroid" it gave 2.64 vs
        3.08 cm on the sample town, 6.75 vs 7.36 on MarcelBruckner, 1.92 vs 1.99 on KA,
        3.00 vs 3.38 on multi_intersections and 19 vs 21 mm on the bench street, but 1.91
        vs 1.29 cm on the parking_demo car park.
    robust_translation_epsilon, robust_rotation_epsilon_deg : float
        Convergence thresholds of the refinement's last gate.
    num_threads : int
        Backend threads; 0 = all cores.
    """

    method: str = "point_to_plane"
    schedule: tuple[Stage, ...] = DEFAULT_SCHEDULE
    max_distance: float | None = None
    max_iterations: int | None = None
    init: tuple[tuple[float, ...], ...] | None = None
    normal_radius: float = 0.2
    normal_max_nn: int = 30
    min_fitness: float = 0.15
    overlap_voxel: float = 1.0
    exclude_classes: tuple[str | int, ...] = ("unknown", "vegetation", "tree")
    flat_classes: tuple[str | int, ...] = ("roadmark", "parking", "crosswalk")
    rotation_epsilon_deg: float = 1e-4
    translation_epsilon: float = 1e-4
    planar_classes: tuple[str | int, ...] = ("roadmark", "parking", "barrier", "building", "driving", "sidewalk",
                                             "shoulder", "biking", "restricted", "crosswalk", "median",
                                             "otherLane", "bidirectional", "border", "curb")
    standing_classes: tuple[str | int, ...] = ("barrier", "building")
    normal_space_bins: int = 8
    object_cap: int = 0
    object_balance: bool = True
    mark_refinement: bool = True
    mark_classes: tuple[str | int, ...] = ("roadmark", "crosswalk")
    mark_search_radius: float = 4.0
    mark_search_yaw_deg: float = 2.5
    mark_search_margin: float = 0.05
    robust_refinement: bool = True
    robust_max_points: int = 50_000
    mark_weight: float = 1.0
    mark_pairing: str = "kernel"
    robust_translation_epsilon: float = 3e-4
    robust_rotation_epsilon_deg: float = 3e-4
    mark_min_overlap: float = 0.5
    mark_max_shift: float = 1.0
    mark_min_gain: float = 0.0
    num_threads: int = 0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise InputError(f"registration method {self.method!r}: expected one of {', '.join(METHODS)}")
        if self.mark_pairing not in ("centroid", "kernel"):
            raise InputError(f"mark pairing {self.mark_pairing!r}: expected 'centroid' or 'kernel'")
        if not self.schedule:
            raise InputError("registration schedule is empty")
        for stage in self.schedule:
            if stage.voxel <= 0 or stage.max_distance <= 0 or stage.max_iterations < 1:
                raise InputError(f"registration stage {stage}: voxel, max_distance and "
                                 "max_iterations must be positive")
        for name, (low, strict, high) in LIMITS.items():
            value = getattr(self, name)
            if value is None:
                continue
            if not (value > low if strict else value >= low) or (high is not None and not value <= high) \
                    or (isinstance(value, float) and not math.isfinite(value)):
                raise InputError(f"registration setting {name} = {value}: must be "
                                 f"{'>' if strict else '>='} {low}{'' if high is None else f' and <= {high}'}")
        if self.init is not None:
            from hdgis._matrix import frozen_matrix4  # numpy: not for `hdgis register --help`

            object.__setattr__(self, "init", frozen_matrix4(self.init, "initial transform"))
        object.__setattr__(self, "schedule", tuple(self.schedule))
        for name in ("exclude_classes", "flat_classes", "planar_classes", "standing_classes", "mark_classes"):
            object.__setattr__(self, name, tuple(getattr(self, name)))

    @property
    def stages(self) -> tuple[Stage, ...]:
        """The schedule with the overrides applied to its last stage."""
        last = self.schedule[-1]
        last = Stage(last.voxel, self.max_distance or last.max_distance,
                     self.max_iterations or last.max_iterations)
        return (*self.schedule[:-1], last)

    @property
    def final_max_distance(self) -> float:
        return self.stages[-1].max_distance
