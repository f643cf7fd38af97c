"""Small triangle-soup primitives for the simulated world (all ``(M, 3, 3)`` float64).

Each function returns the triangles of one solid in local coordinates; the world
builder stacks them. Shapes are deliberately a little irregular where real
objects are (crowns, bushes, car bodies), never the map's ideal box.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

# Unit cube [-0.5, 0.5]^3 as 12 outward-facing triangles.
_CUBE_V = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
_CUBE_F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                    [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


def rotation_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def box(center, size, yaw: float = 0.0) -> np.ndarray:
    """An oriented box: ``size`` (length along heading, width, height), centred at ``center``."""
    v = _CUBE_V * np.asarray(size, float)
    return (v @ rotation_z(yaw).T + np.asarray(center, float))[_CUBE_F]


def cylinder(p0, p1, radius: float, sections: int = 8, caps: bool = True) -> np.ndarray:
    """A prism of ``sections`` sides around the segment p0 -> p1."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    axis = p1 - p0
    length = np.linalg.norm(axis)
    w = axis / length if length > 0 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(w, helper)
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    angles = np.linspace(0, 2 * np.pi, sections, endpoint=False)
    ring = radius * (np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v)
    bottom, top = p0 + ring, p1 + ring
    nxt = np.roll(np.arange(sections), -1)
    side = np.concatenate([np.stack([bottom, bottom[nxt], top[nxt]], 1),
                           np.stack([bottom, top[nxt], top], 1)])
    if not caps:
        return side
    cap0 = np.stack([np.broadcast_to(p0, ring.shape), bottom[nxt], bottom], 1)
    cap1 = np.stack([np.broadcast_to(p1, ring.shape), top, top[nxt]], 1)
    return np.concatenate([side, cap0, cap1])


@lru_cache(maxsize=4)
def _unit_sphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(sphere.vertices), np.asarray(sphere.faces)


def superellipsoid(center, radii, yaw: float = 0.0, exponent: float = 0.25,
                   subdivisions: int = 2, rng: np.random.Generator | None = None,
                   jitter: float = 0.0) -> np.ndarray:
    """A rounded box (``exponent`` -> 0) or ellipsoid (``exponent`` = 1).

    Vertices of an icosphere are pushed outwards as ``sign(v) |v|^exponent`` and
    normalised, which squares the sphere off while keeping rounded edges: the
    shape of car bodies, bins and benches.
    """
    v, f = _unit_sphere(subdivisions)
    shaped = np.sign(v) * np.abs(v) ** exponent
    shaped = shaped / np.abs(shaped).max(axis=0)
    if rng is not None and jitter > 0:
        shaped = shaped * (1 + rng.normal(0, jitter, (len(shaped), 1)))
    pts = shaped * np.asarray(radii, float)
    return (pts @ rotation_z(yaw).T + np.asarray(center, float))[f]


def leaves(rng: np.random.Generator, centers: np.ndarray, radii: np.ndarray, count: int,
           size: float = 0.25, shell: float = 6.0) -> np.ndarray:
    """``count`` small randomly oriented triangles filling a cluster of ellipsoids.

    Radial positions follow ``u ** (1 / shell)``: most leaves near the surface of
    each blob, a few inside, so beams partly penetrate the crown and sometimes
    return twice, as they do from real foliage.
    """
    centers = np.atleast_2d(centers)
    radii = np.atleast_2d(radii)
    volume = np.prod(radii, axis=1)
    blob = rng.choice(len(centers), size=count, p=volume / volume.sum())
    direction = rng.normal(size=(count, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    radial = rng.random(count) ** (1.0 / shell)
    anchor = centers[blob] + direction * radial[:, None] * radii[blob]
    corners = rng.normal(0, size / 2, (count, 3, 3))
    corners -= corners.mean(axis=1, keepdims=True)
    return anchor[:, None, :] + corners


def normals(tri: np.ndarray) -> np.ndarray:
    """Unit normals of triangles (zero-area triangles get (0, 0, 1))."""
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    bad = length[:, 0] < 1e-12
    n[bad] = (0.0, 0.0, 1.0)
    length[bad] = 1.0
    return n / length


def subdivide(tri: np.ndarray, max_edge: float, *extra: np.ndarray, max_rounds: int = 12):
    """Split triangles (at the midpoint of their longest edge) until no edge exceeds ``max_edge``.

    ``extra`` per-triangle arrays are repeated along with the triangles they belong to.
    """
    extra = list(extra)
    for _ in range(max_rounds):
        edges = np.stack([tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 1], tri[:, 0] - tri[:, 2]], 1)
        length = np.linalg.norm(edges, axis=2)
        longest = length.argmax(axis=1)
        split = length[np.arange(len(tri)), longest] > max_edge
        if not split.any():
            break
        t = tri[split]
        k = longest[split]
        # Rotate each triangle so that its longest edge is (a, b).
        idx = (k[:, None] + np.arange(3)[None, :]) % 3
        t = np.take_along_axis(t, idx[:, :, None], axis=1)
        a, b, c = t[:, 0], t[:, 1], t[:, 2]
        m = (a + b) / 2
        halves = np.concatenate([np.stack([a, m, c], 1), np.stack([m, b, c], 1)])
        tri = np.concatenate([tri[~split], halves])
        extra = [np.concatenate([e[~split], e[split], e[split]]) for e in extra]
    return (tri, *extra) if extra else tri
