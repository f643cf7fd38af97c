"""The synthetic-cloud settings: one frozen dataclass with documented defaults."""

from __future__ import annotations

import math
from dataclasses import dataclass

from hdgis.errors import InputError
from hdgis.layers import MESH_LAYERS

#: The sampling methods of the thesis (section 4.2, Table 5.1).
SAMPLING_METHODS = ("uniform", "random", "gaussian")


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
        if not (isinstance(self.density, (int, float)) and math.isfinite(self.density)
                and self.density > 0):
            raise InputError(f"density must be a number of points per m² > 0, got {self.density!r}")
        if not (math.isfinite(self.volume_density) and self.volume_density >= 0):
            raise InputError(f"volume density must be points per m³ >= 0, got {self.volume_density!r}")
        if not (math.isfinite(self.gaussian_sigma) and self.gaussian_sigma > 0):
            raise InputError(f"gaussian sigma must be > 0 m, got {self.gaussian_sigma!r}")
        if not (math.isfinite(self.overlay_tolerance) and self.overlay_tolerance >= 0):
            raise InputError(f"overlay tolerance must be >= 0 m, got {self.overlay_tolerance!r}")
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
