"""The state a world is built in, and the helpers every part of the build uses.

:class:`hdgis.simulate.world.WorldBuilder` combines the parts: ground
(:mod:`~hdgis.simulate.ground`), mapped objects (:mod:`~hdgis.simulate.objects`) and
unmapped clutter (:mod:`~hdgis.simulate.clutter`), each a subclass of :class:`BuilderBase`.
"""

from __future__ import annotations

import geopandas as gpd
import numpy as np
from scipy.spatial import cKDTree

from hdgis.catalog import UNKNOWN, Catalog
from hdgis.layers import triangles as layer_triangles
from hdgis.simulate.config import SimulationConfig
from hdgis.simulate.proximity import within_radius
from hdgis.simulate.scene import GroundProbe, Parts
from hdgis.simulate.soup import outline_samples
from hdgis.simulate.trajectory import Pass


class SurfaceNoise:
    """A smooth random height field: sum of plane waves (deterministic per generator).

    Being a function of (x, y) only, vertices shared by neighbouring triangles
    move together and the displaced road stays watertight.
    """

    def __init__(self, rng: np.random.Generator, amplitude: float, wavelengths: tuple[float, float],
                 waves: int = 12) -> None:
        self.k = 2 * np.pi / rng.uniform(*wavelengths, waves)
        self.direction = rng.uniform(0, 2 * np.pi, waves)
        self.phase = rng.uniform(0, 2 * np.pi, waves)
        # RMS of a sum of sines of amplitude a is a * sqrt(waves / 2).
        self.amplitude = amplitude / np.sqrt(waves / 2.0)

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, float).reshape(-1, 2)
        if self.amplitude == 0:
            return np.zeros(len(xy))
        # Wave number and direction folded into one 2x(waves) matrix: one product, one sine.
        kx = (self.k * np.cos(self.direction)).astype(np.float32)
        ky = (self.k * np.sin(self.direction)).astype(np.float32)
        xy32 = xy.astype(np.float32)
        arg = xy32[:, :1] * kx + xy32[:, 1:2] * ky + self.phase.astype(np.float32)
        return self.amplitude * np.sin(arg, out=arg).sum(axis=1, dtype=np.float64)


class BuilderBase:
    """The map, the passes, the random streams and the triangles built so far."""

    def __init__(self, layers: dict[str, gpd.GeoDataFrame], passes: list[Pass], config: SimulationConfig,
                 catalog: Catalog, seed: int) -> None:
        self.layers = layers
        self.config = config
        self.catalog = catalog
        seeds = np.random.SeedSequence([seed, 0x5C4A])
        map_seed, clutter_seed, surface_seed = seeds.spawn(3)
        self.rng = np.random.default_rng(map_seed)
        self.clutter_rng = np.random.default_rng(clutter_seed)
        surface_rng = np.random.default_rng(surface_seed)
        # Wavelengths of metres, not centimetres: the lane and the paint on it are
        # triangulated differently, and a linear patch must follow the same surface
        # to well under the paint thickness (finer texture is left to the range noise).
        self.roughness = SurfaceNoise(surface_rng, config.roughness, (5.0, 20.0), waves=8)
        self.drift = SurfaceNoise(surface_rng, config.ground_drift, (40.0, 150.0), waves=4)
        self.undulation = SurfaceNoise(surface_rng, 0.25, (15.0, 60.0), waves=6)
        all_xy = np.concatenate([p.xyz[:, :2] for p in passes])
        self.origin = np.r_[np.floor(all_xy.mean(axis=0)), np.floor(np.concatenate([p.xyz[:, 2] for p in passes]).mean())]
        self.track_xy = all_xy - self.origin[:2]
        self.track_tree = cKDTree(self.track_xy[:: max(1, int(2.0 / max(config.trajectory_spacing, 1e-3)))])
        self.track_fine = cKDTree(self.track_xy)
        self.reach = config.max_range + 15.0
        self.out = Parts()
        self.class_name = {c.id: c.name for c in catalog.classes}
        self.ground: GroundProbe | None = None
        self.lane_tree: cKDTree | None = None
        self.lane_vertices = np.zeros((0, 3))
        self.lane_tri = np.zeros((0, 3, 3))
        # The painted map features as the map triangulates them (before the world's
        # subdivision, whose halvings leave T-junctions): their outline is what paint shows.
        self._paint_tri: list[np.ndarray] = []
        self._paint_feature: list[np.ndarray] = []
        self._paint_features = 0  # painted map features kept so far: the next one's number

    # -- helpers ---------------------------------------------------------------------------------
    def _add_paint(self, tri: np.ndarray, feature: np.ndarray) -> None:
        """Keep painted map triangles (local frame), one feature number per map feature."""
        if len(tri):
            distinct, local = np.unique(feature, return_inverse=True)
            self._paint_tri.append(np.asarray(tri, float))
            self._paint_feature.append(self._paint_features + local.astype(np.int64))
            self._paint_features += len(distinct)

    def paint_outline(self, step: float = 0.05) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:func:`outline_samples` of the map's paint, local frame."""
        if not self._paint_tri:
            return outline_samples(np.zeros((0, 3, 3)), np.zeros(0, np.int64), step)
        return outline_samples(np.concatenate(self._paint_tri), np.concatenate(self._paint_feature), step)

    def _id(self, name: str, fallback: int = UNKNOWN) -> int:
        c = self.catalog.by_name.get(name)
        return c.id if c is not None else fallback

    def _near(self, xy: np.ndarray, reach: float | None = None) -> np.ndarray:
        if not len(xy):
            return np.zeros(0, bool)
        return within_radius(self.track_tree, xy, self.reach if reach is None else reach)

    def _surface(self, xy: np.ndarray) -> np.ndarray:
        return self.roughness(xy) + self.drift(xy)

    def _layer(self, name: str) -> tuple[np.ndarray, np.ndarray, gpd.GeoDataFrame] | None:
        gdf = self.layers.get(name)
        if gdf is None or not len(gdf):
            return None
        tri, row = layer_triangles(gdf)
        tri = tri - self.origin
        finite = np.isfinite(tri).all(axis=(1, 2))
        tri, row = tri[finite], row[finite]
        keep = self._near(tri.mean(axis=1)[:, :2])
        return tri[keep], row[keep], gdf

    def _offset(self, scale: float = 1.0) -> tuple[np.ndarray, float]:
        """A random horizontal offset of at most map_error*scale and a small heading error."""
        r = self.config.map_error * scale * np.sqrt(self.rng.random())
        a = self.rng.uniform(0, 2 * np.pi)
        return np.array([r * np.cos(a), r * np.sin(a)]), float(np.radians(self.rng.normal(0, 0.3)))

    def _ground_z(self, xy: np.ndarray, fallback: float) -> np.ndarray:
        z = self.ground(xy) if self.ground is not None else np.full(len(np.atleast_2d(xy)), np.nan)
        return np.where(np.isfinite(z), z, fallback)
