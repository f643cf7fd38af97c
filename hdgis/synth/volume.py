"""Points inside closed object meshes (trees, vegetation) at a volume density.

A feature's triangles are welded into a trimesh mesh and split into its
connected bodies (one RoadObject feature may hold many: a row of trees is one
object with repeats). A closed (watertight) body is filled with ``round(volume_density * volume)`` points:

- ``uniform``: the nodes of a cubic lattice of spacing ``volume_density**(-1/3)``
  with a random phase that fall inside the mesh; the count is then made exact
  as for surfaces (surplus dropped at random, deficit filled i.i.d.);
- ``random`` and ``gaussian``: i.i.d. uniform points in the volume (rejection
  from the bounding box). The edge concentration of ``gaussian`` applies to
  surfaces only: a volume has no edges to favour.

The inside test is a vectorised ray-parity count: a vertical ray up from the
point crosses the closed surface an odd number of times when the point is
inside (:meth:`hdgis.synth.overlay.TriangleIndex.crossings_above`; for the
``uniform`` lattice one ray per (x, y) column serves all the nodes above each
other, :meth:`~hdgis.synth.overlay.TriangleIndex.crossings_above_levels`); trimesh
only welds the triangles, splits the bodies and checks that they are closed.
A body that is not closed has no inside: it keeps its surface points only and
is counted (see :class:`hdgis.synth.SynthSummary`).
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from hdgis.synth.overlay import TriangleIndex

#: Candidates tested per batch of the rejection sampler.
_BATCH = 1 << 18


class Body:
    """A closed body: its triangles, bounding box, volume and inside test."""

    def __init__(self, mesh: trimesh.Trimesh) -> None:
        self.tris = mesh.vertices[mesh.faces]
        self.bounds = mesh.bounds
        extent = float(np.max(self.bounds[1, :2] - self.bounds[0, :2]))
        self.index = TriangleIndex(self.tris, cell=max(extent / 16.0, 0.05))
        self.volume = abs(float(mesh.volume)) if mesh.is_winding_consistent else None

    def contains(self, points: np.ndarray) -> np.ndarray:
        return self.index.crossings_above(points) % 2 == 1

    def contains_lattice(self, axes: list[np.ndarray]) -> np.ndarray:
        """:meth:`contains` of the lattice ``meshgrid(*axes, indexing="ij")``, flattened.

        One vertical ray per (x, y) column serves all its nodes (``axes[2]`` ascending).
        """
        xs, ys, zs = axes
        cx, cy = np.meshgrid(xs, ys, indexing="ij")
        columns = np.column_stack([cx.ravel(), cy.ravel()])
        return (self.index.crossings_above_levels(columns, zs) % 2 == 1).reshape(-1)


def closed_bodies(tris: np.ndarray) -> tuple[list[Body], int]:
    """The closed bodies among ``tris`` (welded, split by connectivity) and the open count.

    One feature may hold several bodies (a row of trees); each is judged, and
    filled, on its own, so one open crown does not empty its neighbours.
    """
    mesh = trimesh.Trimesh(tris.reshape(-1, 3), np.arange(len(tris) * 3).reshape(-1, 3),
                           process=True, validate=False)
    if len(mesh.faces) == 0:
        return [], 0
    adjacency = mesh.face_adjacency
    n = len(mesh.faces)
    graph = coo_matrix((np.ones(len(adjacency)), (adjacency[:, 0], adjacency[:, 1])), shape=(n, n))
    n_bodies, label = connected_components(graph, directed=False)
    closed, n_open = [], 0
    order = np.argsort(label, kind="stable")
    bounds = np.searchsorted(label[order], np.arange(n_bodies + 1))
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        body = trimesh.Trimesh(mesh.vertices, mesh.faces[order[lo:hi]], process=False, validate=False)
        body.remove_unreferenced_vertices()
        if hi - lo >= 4 and body.is_watertight:
            closed.append(Body(body))
        else:
            n_open += 1
    return closed, n_open


def mesh_volume(body: Body, rng: np.random.Generator) -> float:
    """Enclosed volume (m³): exact when the winding is consistent, else Monte Carlo."""
    if body.volume is not None:
        return body.volume
    low, high = body.bounds
    probe = rng.uniform(low, high, (_BATCH, 3))
    return float(np.prod(high - low)) * float(body.contains(probe).mean())


def fill(mesh: Body, volume: float, density: float, method: str,
         rng: np.random.Generator) -> np.ndarray:
    """``round(density * volume)`` points inside ``mesh``."""
    total = int(round(density * volume))
    if total == 0:
        return np.zeros((0, 3))
    if method == "uniform":
        h = density ** (-1.0 / 3.0)
        low, high = mesh.bounds
        start = low + rng.random(3) * h
        axes = [np.arange(s, e, h) for s, e in zip(start, high)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        inside = grid[mesh.contains_lattice(axes)]
        if len(inside) > total:
            return np.delete(inside, rng.choice(len(inside), len(inside) - total, replace=False), axis=0)
        if len(inside) < total:
            return np.concatenate([inside, _iid(mesh, total - len(inside), rng)])
        return inside
    return _iid(mesh, total, rng)


def _iid(mesh: Body, total: int, rng: np.random.Generator) -> np.ndarray:
    """``total`` i.i.d. points inside ``mesh``: rejection from its bounding box."""
    low, high = mesh.bounds
    volume = mesh.volume if mesh.volume is not None else float(np.prod(high - low)) * 0.5
    fraction = max(volume / max(float(np.prod(high - low)), 1e-12), 0.01)
    found, have = [], 0
    for _ in range(1000):
        want = int(min(_BATCH, 1.2 * (total - have) / min(fraction, 1.0) + 64))
        probe = rng.uniform(low, high, (want, 3))
        inside = probe[mesh.contains(probe)]
        found.append(inside)
        have += len(inside)
        if have >= total:
            break
    return np.concatenate(found)[:total]
