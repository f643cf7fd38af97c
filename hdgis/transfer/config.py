"""Settings of the label transfer stage."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from hdgis._matrix import frozen_matrix4
from hdgis.errors import InputError


#: Range of each numeric setting: (lowest, lowest excluded, highest or None), checked by
#: the config and offered by the CLI's option types (``hdgis.cli._options.limited``).
LIMITS: dict[str, tuple[float, bool, float | None]] = {
    "k": (1, False, None), "ground_window": (0, False, None),
    **dict.fromkeys(("max_distance", "ground_tolerance", "grid_cell", "ground_cell", "thin_gate",
                     "thin_cluster_eps", "step_band", "foot_radius", "relief_cell", "terrain_cell"),
                    (0, True, None)),
}


@dataclass(frozen=True)
class TransferConfig:
    """Settings of :func:`transfer_labels`.

    Parameters
    ----------
    method : {"map", "knn"}
        ``"map"`` needs the layers; ``"knn"`` only the synthetic cloud.
    transform : 4x4, optional
        Synthetic (map) -> scan transform from :func:`hdgis.register.register`; the scan is
        mapped back into the map frame with its inverse. None = already registered.
    k, max_distance : int, float
        k-NN vote size and gate (m) of the ``"knn"`` method.
    ground_tolerance : float
        |Height above the mapped ground surface| (m) of points labelled with a ground class.
    ground_window : float
        The scan's ground is found within this height (m) of the map's, per square of
        twice ``relief_cell``, and the tolerance applies from there: a map whose road is centimetres to
        decimetres off keeps its ground labelled. Not over kerbs and sidewalks (the kerb
        rules judge those against the map). 0 measures everything from the map.
    object_buffer : float
        Footprint buffer (m) of solid objects (buildings, barriers, obstacles).
    vegetation_buffer, vegetation_top_margin : float
        Footprint buffer and height margin (m) of trees and vegetation: real crowns are
        bigger than the map's boxes and cylinders. Bushes and hedges overhang their mapped
        footprint by decimetres, not metres: a wider buffer claims the unmapped bushes and
        clutter beside them (1.5 m gave vegetation IoU 0.61 on the sample town, 0.5 m 0.81);
        trees reach further through ``crown_ratio``.
    thin_gate, thin_buffer, thin_core, thin_cluster_eps, thin_min_cover : float
        Gates of the instance-level decision for thin vertical objects (see module doc).
    tree_classes, crown_ratio, crown_base
        Trees: the footprint buffer is at least ``crown_ratio`` x the tree's height (maps
        often model a tree as its trunk), and beyond ``object_buffer`` of the trunk only
        points above ``crown_base`` x its height count (the crown, not what stands under it).
    vegetation_classes, thin_classes : tuple of str
        Classes treated as vegetation / thin vertical objects (RoadSignal features are
        always thin). Every ``*_classes`` option names classes of the catalog the transfer
        is given (an int is taken as a class id); :func:`hdgis.catalog.with_class_ids`
        resolves them.
    signal_penalty : float
        Added (m) to a signal's footprint distance when objects compete for a point: a
        sign plate's footprint contains the post it hangs on (0: off; 0.1 helped a
        synthetic street, not the simulated survey).
    signal_bottom_margin : float
        A signal's plate or head hangs on a post: scan points more than this (m) below the
        signal's lowest point are the post. They go to a mapped pole (or other object)
        that reaches them; only where the map has none do they stay the signal's (a
        traffic light's mast).
    flat_height, flat_classes
        RoadObjects whose mesh is at most ``flat_height`` tall (m), or is one sheet draped
        over the road (:func:`hdgis.layers.is_draped_surface`), are ground (parking spaces,
        painted areas); so are objects of ``flat_classes`` (road mark, parking, crosswalk)
        that a map gives a body: their bottom faces.
    painted_classes
        Flat objects that are paint (road mark, crosswalk): where one overlaps another
        flat object (a decal, a parking space), the paint on top wins.
    mark_intensity, mark_edge_band, mark_background_cell
        Road-mark edges decided by the scan's intensity (when it has one): a ground point
        within ``mark_edge_band`` (m, 2D) of the other side of a mark's edge is a mark
        when it is bright, else the lane under it. The overlay alone cannot be sharper
        than the points' horizontal error (range noise at grazing incidence plus the
        registration's), which on 0.12 m wide lines costs a third of their IoU; paint
        reflects several times more than asphalt, so the point's own echo says which
        surface it hit. Brightness is relative to the median intensity of the ground in
        a ``mark_background_cell`` (m) grid cell, thresholded halfway (geometrically)
        between that road level and the paint around the point (the upper quartile of
        its nearest mark points), and only where that threshold lies above the 98th
        percentile of the road's own brightness: worn paint and kerb marks
        (``painted = false`` in the catalog) keep the map's geometry.
    intensity_calibration : bool
        Before the edges are decided, divide out the ground's dependence of intensity on
        the distance from the sensor (its track estimated from ``gps_time``) and on the
        laser channel (``user_data``), fitted on the scan's own ground
        (:func:`hdgis.transfer.intensity.calibrate_intensity`).
    raised_classes : tuple of str
        Ground classes that stand a kerb above the road (curb, sidewalk). Their step's
        face belongs to them; see :mod:`hdgis.transfer.relief`.
    raised_margin : float
        Raised lanes may stand this much (m) higher than the map puts them (maps drawn
        level with the road; a kerb is 10-15 cm): the ground tolerance above them grows by it.
    step_min, step_depth, step_band : float
        A ground point more than ``step_min`` (m; about twice the range noise) above the
        local ground, at most ``step_depth`` above it and within ``step_band`` (m, 2D) of a
        raised lane's points is on the step's face; below a raised lane's surface, points
        down to ``step_depth`` are its face too.
    foot_height, foot_radius : float
        A ground point more than ``step_min`` above the local ground with scan points
        between ``foot_height`` and 1 m above the ground within about ``foot_radius`` (m,
        2D) is the bottom of what stands there (a car, a barrier, a wall), not ground.
    relief_cell : float
        Cell (m) over which the local ground height is averaged per class: the map's own
        height error must not look like a step.
    terrain_cell, terrain_window : float
        Off the mapped ground, the lowest scan point in its ``terrain_cell`` (m) square is
        the terrain, and a standing object's height is taken from it where it lies within
        ``terrain_window`` (m) of the object's mapped base (grass undulates around a tree's
        base; a roof seen alone is far above it).
    grid_cell : float
        Cell size (m) of the 2D index of the scan points that objects claim.
    ground_cell : float
        Cell size (m) of the 2D index of the ground triangles (smaller cells: fewer
        candidate triangles per point, more cells per triangle; 0.5 m halved the overlay's
        time against 2 m on the sample town).
    chunk_size : int
        Points per chunk of the ground overlay (bounds memory on large scans).
    """

    method: str = "map"
    transform: tuple[tuple[float, ...], ...] | None = None
    k: int = 5
    max_distance: float = 0.3
    ground_tolerance: float = 0.12
    ground_window: float = 0.3
    object_buffer: float = 0.45
    vegetation_buffer: float = 0.5
    vegetation_top_margin: float = 1.5
    thin_gate: float = 0.5
    thin_buffer: float = 0.25
    thin_core: float = 0.1
    thin_cluster_eps: float = 0.15
    thin_min_cover: float = 0.8
    vegetation_classes: tuple[str | int, ...] = ("vegetation", "tree")
    tree_classes: tuple[str | int, ...] = ("tree",)
    crown_ratio: float = 0.5
    crown_base: float = 0.25
    thin_classes: tuple[str | int, ...] = ("streetLamp", "trafficSign", "pole", "trafficLight")
    signal_penalty: float = 0.0
    signal_bottom_margin: float = 0.05
    flat_height: float = 0.05
    flat_classes: tuple[str | int, ...] = ("roadmark", "parking", "crosswalk")
    painted_classes: tuple[str | int, ...] = ("roadmark", "crosswalk")
    mark_intensity: bool = True
    mark_edge_band: float = 0.2
    mark_background_cell: float = 1.0
    intensity_calibration: bool = True
    raised_classes: tuple[str | int, ...] = ("curb", "sidewalk")
    raised_margin: float = 0.15
    step_min: float = 0.04
    step_depth: float = 0.3
    step_band: float = 0.15
    foot_height: float = 0.25
    foot_radius: float = 0.1
    relief_cell: float = 4.0
    terrain_cell: float = 0.5
    terrain_window: float = 0.5
    grid_cell: float = 2.0
    ground_cell: float = 0.5
    chunk_size: int = 1_000_000

    def __post_init__(self) -> None:
        if self.method not in ("map", "knn"):
            raise InputError(f"transfer method {self.method!r}: expected 'map' or 'knn'")
        for name, (low, strict, _) in LIMITS.items():
            value = getattr(self, name)
            if not (value > low if strict else value >= low) or (isinstance(value, float)
                                                                 and not math.isfinite(value)):
                raise InputError(f"{name} = {value}: must be {'>' if strict else '>='} {low}")
        if self.transform is not None:
            object.__setattr__(self, "transform", frozen_matrix4(self.transform, "transfer transform"))


def with_transform(config: TransferConfig, transform: np.ndarray | None) -> TransferConfig:
    """``config`` with its transform replaced."""
    return replace(config, transform=transform)  # __post_init__ checks and freezes it
