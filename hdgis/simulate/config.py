"""Settings of the scan simulator: one frozen dataclass with documented defaults."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

from hdgis.simulate.intensity import IntensityModel

#: Range of each numeric setting: (lowest, lowest excluded, highest or None), checked by
#: the config and offered by the CLI's option types (``hdgis.cli._options.limited``).
LIMITS: dict[str, tuple[float, bool, float | None]] = {
    **dict.fromkeys(("beams", "workers", "horizontal_resolution", "rotation_rate", "speed", "sensor_height",
                     "trajectory_spacing", "max_range", "max_length"), (0, True, None)),
    **dict.fromkeys(("min_range", "range_noise", "angular_noise", "drift", "detection_falloff",
                     "roughness", "ground_drift", "map_error", "curb_height",
                     "terrain_margin", "clutter_density", "min_pass_length", "seed"), (0, False, None)),
    **dict.fromkeys(("removed_objects", "second_return_probability", "mixed_pixels"), (0, False, 1)),
    "intensity_bits": (8, False, 16),
}

#: Largest georeferencing error the simulator draws: (metres, degrees). A GNSS/INS fix
#: off by more than 10 km is no misregistration, and 1e308 m would only be refused after
#: the whole scan, when its coordinates do not fit a LAS file.
MAX_MISREGISTRATION = (1e4, 180.0)


def describe_limit(name: str) -> str:
    """A setting's range in words, e.g. ``'> 0'`` or ``'in 0..1'``.

    >>> describe_limit("speed"), describe_limit("mixed_pixels")
    ('> 0', 'in 0..1')
    """
    low, strict, high = LIMITS[name]
    if high is not None:
        return f"in {low}..{high}"
    return f"{'>' if strict else '>='} {low}"


@dataclass(frozen=True)
class SimulationConfig:
    """Everything that shapes a simulated mobile-mapping scan.

    The defaults describe a 32-beam spinning LiDAR (vertical field of view
    -25..+15 deg, 2 deg azimuth step, 10 Hz: 57.6 k beams/s) on a car at 2 m,
    driving the outermost driving lane of each direction at 12 m/s: 4.8 k beams
    and 2.5-4 k points per metre driven (more in narrow streets), i.e. 1-2 million
    points, about 7 bytes each in LAZ, for a few hundred metres driven. Real
    sensors fire 5-10 times as often; raise the density with
    ``horizontal_resolution`` (e.g. 0.4) where file size does not matter. Every
    random choice derives from ``seed``.

    Attributes
    ----------
    beams : int
        Number of laser channels (rows).
    fov : (float, float)
        Lowest and highest beam elevation, degrees.
    horizontal_resolution : float
        Azimuth step between two firings of one beam, degrees.
    rotation_rate : float
        Revolutions per second (Hz).
    speed : float
        Vehicle speed, m/s.
    sensor_height : float
        Height of the optical centre above the road, m.
    trajectory_spacing : float
        Step at which the lane centrelines are resampled and smoothed into the
        vehicle trajectory, m (poses between two samples are interpolated per
        firing, so the vehicle moves during a revolution as a real one does).
    lanes : str
        Which driving lanes are driven: ``"outer"`` (the outermost driving lane of
        each direction of each road), ``"right"`` (only lanes of negative id, one
        direction), ``"all"`` (every driving lane).
    max_length : float or None
        Stop after this many metres driven in total (longest passes first).
    min_pass_length : float
        Chained lane pieces shorter than this (turning connectors) are not driven.
    max_range, min_range : float
        Returns farther / nearer than this are not recorded, m.
    range_noise : float
        Standard deviation of the range error along the beam, m.
    angular_noise : float
        Standard deviation of the beam direction error (encoder jitter,
        divergence), degrees.
    drift : float
        Amplitude of the slowly varying trajectory (GNSS/INS) error of each pass, m;
        passes over the same street disagree by about this much.
    detection_falloff : float
        Received-power scale below which returns become unlikely: dark surfaces at
        long range and grazing incidence drop out (larger = more dropouts).
    intensity : IntensityModel
        How reflectivity becomes recorded intensity: range and incidence fall-off,
        channel gains, speckle, worn paint, unpainted marks, saturation
        (:mod:`hdgis.simulate.intensity`; default the ``basic`` model).
    intensity_bits : int
        Resolution of the recorded intensity, 8..16 bits, scaled to LAS's 16-bit range
        (8: the calibrated reflectivity byte of Velodyne-class scanners).
    point_order : str
        Order of the points in the scan: ``"time"`` (firing order, both echoes of a
        beam together) or ``"frame"`` (each revolution ring by ring, each ring in
        firing order, as a sensor driver's organised frames; about 20 % smaller in
        LAZ). The points themselves are the same.
    mixed_pixels : float
        Chance that a beam on an edge (the channel's next firing echoes more than
        0.5 m off this echo's surface) reports a range between the two surfaces: the floating "mixed pixels" of
        real scans behind poles and silhouettes. Such points have truth -1.
    second_return_probability : float
        Chance that a beam whose first echo is foliage also records what lies
        behind it (return 2 of 2).
    roughness : float
        RMS of the small-scale height noise of road and ground surfaces, m.
    ground_drift : float
        Amplitude of the long-wavelength difference between the mapped road
        height and the real one, m.
    map_error : float
        Largest horizontal offset of built objects (façades, poles, trees, signs)
        from where the map puts them, m.
    removed_objects : float
        Fraction of mapped objects (poles, trees, obstacles, signs) that no longer
        exist on site.
    curb_height : float
        Step between a sidewalk and the road, m, added where the map has none.
    terrain_margin : float
        Width of the terrain skirt modelled around the roads, m.
    clutter_density : float
        Multiplier of the amount of unmapped clutter (parked cars, pedestrians,
        bushes, street furniture); 0 for none.
    misregistration : (float, float)
        Georeferencing error applied to the whole scan: translation length (m) and
        rotation (deg, mostly heading). ``(0, 0)`` for none.
    seed : int
        Seed of every random draw; the same seed gives the same scan.
    workers : int
        Processes casting rays (forked, sharing the scene); the scan does not
        depend on it. 1 keeps everything in this process.
    """

    beams: int = 32
    fov: tuple[float, float] = (-25.0, 15.0)
    horizontal_resolution: float = 2.0
    rotation_rate: float = 10.0
    speed: float = 12.0
    sensor_height: float = 2.0
    trajectory_spacing: float = 0.5
    lanes: str = "outer"
    max_length: float | None = None
    min_pass_length: float = 30.0
    max_range: float = 80.0
    min_range: float = 1.0
    range_noise: float = 0.02
    angular_noise: float = 0.01
    drift: float = 0.02
    detection_falloff: float = 0.01
    second_return_probability: float = 0.4
    mixed_pixels: float = 0.1
    intensity: IntensityModel = field(default_factory=IntensityModel)
    intensity_bits: int = 16
    point_order: str = "time"
    roughness: float = 0.005
    ground_drift: float = 0.03
    map_error: float = 0.2
    removed_objects: float = 0.03
    curb_height: float = 0.12
    terrain_margin: float = 40.0
    clutter_density: float = 1.0
    misregistration: tuple[float, float] = (1.5, 1.0)
    seed: int = 0
    workers: int = 1

    def __post_init__(self) -> None:
        from hdgis.errors import InputError

        for name, (low, strict, high) in LIMITS.items():
            value = getattr(self, name)
            if value is None and name == "max_length":
                continue
            if not (value > low if strict else value >= low) or (high is not None and not value <= high) \
                    or (isinstance(value, float) and not math.isfinite(value)):
                raise InputError(f"simulation setting {name} must be {describe_limit(name)}, got {value}")
        if not isinstance(self.intensity, IntensityModel):
            raise InputError(f"simulation setting intensity must be an IntensityModel, got {self.intensity!r}")
        if not isinstance(self.intensity_bits, int):
            raise InputError(f"simulation setting intensity_bits must be an integer in 8..16, got {self.intensity_bits}")
        low, high = self.fov
        if not -90 <= low < high <= 90:
            raise InputError(f"simulation setting fov must be two elevations -90 <= low < high <= 90, got {self.fov}")
        if self.point_order not in ("time", "frame"):
            raise InputError(f"simulation setting point_order must be time or frame, got {self.point_order!r}")
        if self.lanes not in ("outer", "right", "all"):
            raise InputError(f"simulation setting lanes must be outer, right or all, got {self.lanes!r}")
        if (len(self.misregistration) != 2
                or not all(0 <= v <= top for v, top in zip(self.misregistration, MAX_MISREGISTRATION))):
            raise InputError("simulation setting misregistration must be (metres in "
                             f"0..{MAX_MISREGISTRATION[0]:g}, degrees in 0..{MAX_MISREGISTRATION[1]:g}), "
                             f"got {self.misregistration}")

    def replace(self, **changes) -> SimulationConfig:
        """A copy with some settings changed."""
        return replace(self, **changes)

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name).as_dict() if f.name == "intensity" else getattr(self, f.name)
                for f in fields(self)}
