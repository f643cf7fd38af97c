"""The synthetic-cloud settings: one frozen dataclass with documented defaults."""

from __future__ import annotations

import math
from dataclasses import dataclass

from hdgis.errors import InputError
from hdgis.layers import MESH_LAYERS

#: The sampling methods of the thesis (section 4.2, Table 5.1).
SAMPLING_METHODS = ("uniform", "random", "gaussian")


#: Range of each numeric setting: (lowest, lowest excluded, what it is), checked by
#: the config and offered by the CLI's option types (``hdgis.cli._options.limited``).
LIMITS: dict[str, tuple[float, bool, str]] = {
    "density": (0, True, "density (points per m²)"),
    "volume_density": (0, False, "volume density (points per m³)"),
    "gaussian_sigma": (0, True, "gaussian sigma (m)"),
    "overlay_tolerance": (0, False, "overlay tolerance (m)"),
    "seed": (0, False, "seed"),
}


@dataclass(frozen=True)
class SynthConfig:
    """How a map's triangles become labelled points.

    Parameters
    ----------
    sampling
        ``"uniform"``, ``"random"`` or ``"gaussian"`` (the thesis' "normal
        sampling"); see :mod:`hdgis.synth.surface` for the exact definitions.
        Every method puts exactly ``round(density * area)`` points on each layer.
    density
        Surface points per square metre (> 0). 100 /m² is a 10 cm spacing.
    volume_density
        Points per cubic metre inside the closed meshes of the volumetric
        classes (> 0, or 0 to sample their surfaces only).
    seed
        Seed of every random draw: the same seed, map and settings give the
        same cloud, point for point.
    layers
        The mesh layers to sample (any of Lane, RoadMark, RoadObject, RoadSignal).
    gaussian_sigma
        Standard deviation (m) of the inward distance from a triangle's edge
        for ``sampling="gaussian"`` (> 0).
    volumetric_classes
        Catalog class names whose objects are filled (tree, vegetation: a crown
        returns points from inside, not only from its hull).
    volume_surface
        Sample the surface of volumetric objects too (at ``density``), as every
        other object. A scanner sees the hull of a crown as well as its inside.
    overlay_classes
        Catalog class names of flat features (marks, curbs, crosswalks, parking spaces)
        that *win over the lane surface they lie on*: a Lane point that falls
        inside such a triangle in plan view, within ``overlay_tolerance``
        vertically of it, is removed, so no point of a mark is labelled lane.
        Only triangles of the non-Lane layers act as overlays.
    overlay_tolerance
        Vertical distance (m) under which a lane point counts as lying on an
        overlay triangle (keeps a lane under a bridge that carries a mark).
    skip_mark_types
        RoadMark types (case-insensitive) that are not painted and are left
        out: OpenDRIVE's ``none`` still gets a mesh of the default width from
        libOpenDRIVE and GDAL (half of the mark area of CARLA's Town03), and
        sampling it would turn lane surface into road mark.
    """

    sampling: str = "uniform"
    density: float = 100.0
    volume_density: float = 50.0
    seed: int = 0
    layers: tuple[str, ...] = ("Lane", "RoadMark", "RoadObject", "RoadSignal")
    gaussian_sigma: float = 0.5
    volumetric_classes: tuple[str, ...] = ("tree", "vegetation")
    volume_surface: bool = True
    overlay_classes: tuple[str, ...] = ("roadmark", "curb", "crosswalk", "parking")
    overlay_tolerance: float = 0.05
    skip_mark_types: tuple[str, ...] = ("none",)

    def __post_init__(self) -> None:
        if self.sampling not in SAMPLING_METHODS:
            raise InputError(f"sampling {self.sampling!r} is not one of {', '.join(SAMPLING_METHODS)}")
        for name, (low, strict, what) in LIMITS.items():
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and not isinstance(value, bool)
                    and (value > low if strict else value >= low)
                    and (isinstance(value, int) or math.isfinite(value))):
                raise InputError(f"{what} must be {'>' if strict else '>='} {low}, got {value!r}")
        for name in ("layers", "volumetric_classes", "overlay_classes", "skip_mark_types"):
            value = getattr(self, name)
            if isinstance(value, str):
                object.__setattr__(self, name, (value,))
            else:
                object.__setattr__(self, name, tuple(value))
        bad = [layer for layer in self.layers if layer not in MESH_LAYERS]
        if bad:
            raise InputError(f"cannot sample layer(s) {', '.join(bad)}: "
                             f"mesh layers are {', '.join(MESH_LAYERS)}")

    @property
    def spacing(self) -> float:
        """The lattice spacing of uniform sampling, ``1 / sqrt(density)`` metres."""
        return 1.0 / math.sqrt(self.density)
