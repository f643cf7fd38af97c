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
    """Settings of :func:`register`: defaults after the thesis' Table 4.1, plus a coarse-to-fine
    ``schedule`` of :class:`Stage` whose last stage defines fitness and inlier RMSE.

    Every setting, with the measurements behind its default, is described in the README
    ("Registration settings"); ``LIMITS`` holds the ranges the numeric ones are checked
    against. ``*_classes`` settings name classes of the catalog :func:`register` is given.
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
