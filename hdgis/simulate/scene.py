"""The world's triangles with their attributes, and the Embree scenes rays are cast into."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hdgis.simulate import shapes
from hdgis.simulate.materials import MATERIAL_ID, PART_ID


@dataclass
class World:
    """Triangles (local coordinates) and, per triangle, class, material and part."""

    triangles: np.ndarray
    class_id: np.ndarray
    material: np.ndarray
    part: np.ndarray
    origin: np.ndarray
    _scene: object = field(default=None, repr=False)
    _normals: np.ndarray | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return len(self.triangles)

    def scene(self):
        """The Embree scene of the whole world (built once)."""
        if self._scene is None:
            scene = embree_scene(self.triangles)
            # Embree builds the BVH on the first cast: build it now.
            scene.run(np.zeros((1, 3), np.float32), np.array([[0.0, 0.0, -1.0]], np.float32), output=1)
            self._scene = scene
        return self._scene

    def normals(self) -> np.ndarray:
        """Unit normals of the triangles, float32 (computed once)."""
        if self._normals is None:
            self._normals = shapes.normals(self.triangles, np.float32)
        return self._normals

    def select(self, mask: np.ndarray) -> World:
        return World(self.triangles[mask], self.class_id[mask], self.material[mask], self.part[mask],
                     self.origin)


def embree_scene(tri: np.ndarray):
    """An Embree scene of the triangle soup ``tri`` (M, 3, 3): one geometry, triangle i is primitive i."""
    from hdgis.simulate.embree import triangle_scene

    return triangle_scene(tri)


class Parts:
    """Accumulates triangles with their attributes."""

    def __init__(self) -> None:
        self.tri: list[np.ndarray] = []
        self.cls: list[np.ndarray] = []
        self.mat: list[np.ndarray] = []
        self.part: list[np.ndarray] = []

    def add(self, tri: np.ndarray, class_id, material, part: str | np.ndarray) -> None:
        tri = np.asarray(tri, float).reshape(-1, 3, 3)
        if not len(tri):
            return
        n = len(tri)
        self.tri.append(tri)
        self.cls.append(np.broadcast_to(np.asarray(class_id, np.int16), (n,)).copy())
        mat = np.asarray([MATERIAL_ID[material]] if isinstance(material, str) else material, np.uint8)
        self.mat.append(np.broadcast_to(mat, (n,)).copy())
        self.part.append(np.full(n, PART_ID[part], np.uint8) if isinstance(part, str)
                         else np.asarray(part, np.uint8).copy())

    def world(self, origin: np.ndarray) -> World:
        if not self.tri:
            return World(np.zeros((0, 3, 3)), np.zeros(0, np.int16), np.zeros(0, np.uint8),
                         np.zeros(0, np.uint8), origin)
        return World(np.concatenate(self.tri), np.concatenate(self.cls), np.concatenate(self.mat),
                     np.concatenate(self.part), origin)


class GroundProbe:
    """Height of the highest ground surface under (x, y), by vertical rays.

    Several triangle sets may be given (each its own Embree scene, so that a scene
    built once for the roads serves again once the terrain is added).
    """

    def __init__(self, *parts: np.ndarray | GroundProbe) -> None:
        self.scenes = []
        self.top = -np.inf
        for part in parts:
            if isinstance(part, GroundProbe):
                self.scenes += part.scenes
                self.top = max(self.top, part.top)
            elif len(part):
                self.scenes.append(embree_scene(part))
                self.top = max(self.top, float(part[..., 2].max()) + 50.0)

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, float).reshape(-1, 2)
        z = np.full(len(xy), np.nan)
        if not self.scenes or not len(xy):
            return z
        origin = np.column_stack([xy, np.full(len(xy), self.top)]).astype(np.float32)
        direction = np.tile(np.array([0, 0, -1], np.float32), (len(xy), 1))
        for scene in self.scenes:
            hit = scene.run(origin, direction, output=1)
            zi = self.top - hit["tfar"].astype(float)
            zi[hit["primID"] < 0] = np.nan
            z = np.fmax(z, zi)
        return z
