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
    u = _cross3(w, helper)
    u /= np.linalg.norm(u)
    v = _cross3(w, u)
    cos, sin, nxt = _ring(sections)
    ring = radius * (cos * u + sin * v)
    bottom, top = p0 + ring, p1 + ring
    side = np.concatenate([np.stack([bottom, bottom[nxt], top[nxt]], 1),
                           np.stack([bottom, top[nxt], top], 1)])
    if not caps:
        return side
    cap0 = np.stack([np.broadcast_to(p0, ring.shape), bottom[nxt], bottom], 1)
    cap1 = np.stack([np.broadcast_to(p1, ring.shape), top, top[nxt]], 1)
    return np.concatenate([side, cap0, cap1])


def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of two 3-vectors (the same products and differences, without its overhead)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


@lru_cache(maxsize=16)
def _ring(sections: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """cos and sin (as columns) of ``sections`` angles round the circle, and each one's successor."""
    angles = np.linspace(0, 2 * np.pi, sections, endpoint=False)
    cos, sin = np.cos(angles)[:, None], np.sin(angles)[:, None]
    nxt = np.roll(np.arange(sections), -1)
    for a in (cos, sin, nxt):
        a.flags.writeable = False
    return cos, sin, nxt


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
    # np.linalg.norm and np.mean written out (the same sums in the same order, less overhead).
    d = [direction[:, j] for j in range(3)]
    norm = d[0] * d[0]
    norm += d[1] * d[1]
    norm += d[2] * d[2]
    direction /= np.sqrt(norm, out=norm)[:, None]
    radial = rng.random(count) ** (1.0 / shell)
    direction *= radial[:, None]
    direction *= radii[blob]
    anchor = direction
    anchor += centers[blob]
    corners = rng.normal(0, size / 2, (count, 3, 3))
    mean = corners[:, 0] + corners[:, 1]
    mean += corners[:, 2]
    mean /= 3
    corners -= mean[:, None, :]
    corners += anchor[:, None, :]
    return corners


def normals(tri: np.ndarray, dtype=np.float64) -> np.ndarray:
    """Unit normals of triangles (zero-area triangles get (0, 0, 1)), as ``dtype``.

    ``np.cross`` and ``np.linalg.norm``, written out on contiguous coordinate
    columns (the same products and sums in the same order: the same bits,
    several times faster on a few hundred thousand triangles).
    """
    tri = np.asarray(tri, float)
    a = [tri[:, 1, j] - tri[:, 0, j] for j in range(3)]
    b = [tri[:, 2, j] - tri[:, 0, j] for j in range(3)]
    n = []
    for i, j in ((1, 2), (2, 0), (0, 1)):
        c = a[i] * b[j]
        c -= a[j] * b[i]
        n.append(c)
    length = n[0] * n[0]
    length += n[1] * n[1]
    length += n[2] * n[2]
    np.sqrt(length, out=length)
    bad = length < 1e-12
    if bad.any():
        for c, value in zip(n, (0.0, 0.0, 1.0)):
            c[bad] = value
        length[bad] = 1.0
    out = np.empty((len(tri), 3), dtype)
    for j in range(3):
        np.divide(n[j], length, out=n[j])
        out[:, j] = n[j]
    return out


def subdivide(tri: np.ndarray, max_edge: float, *extra: np.ndarray, max_rounds: int = 12):
    """Split triangles (at the midpoint of their longest edge) until no edge exceeds ``max_edge``.

    ``extra`` per-triangle arrays are repeated along with the triangles they belong to.
    Each round splits the triangles still too long and appends their halves
    after the others; a triangle short enough never splits again, so only the
    halves of the last round are tested in the next one (the order is the
    same as splitting the whole list every round).
    """
    extra = list(extra)
    done, done_extra = [], [[] for _ in extra]
    for _ in range(max_rounds):
        length = _edge_lengths(tri)
        longest = length.argmax(axis=1) if len(tri) else np.zeros(0, np.intp)
        split = length.max(axis=1, initial=-np.inf) > max_edge
        if not split.any():
            break
        keep = ~split
        done.append(tri[keep])
        for parts, e in zip(done_extra, extra):
            parts.append(e[keep])
        t = tri[split]
        k = longest[split]
        # Rotate each triangle so that its longest edge is (a, b).
        idx = (k[:, None] + np.arange(3)[None, :]) % 3
        t = np.take_along_axis(t, idx[:, :, None], axis=1)
        a, b, c = t[:, 0], t[:, 1], t[:, 2]
        m = (a + b) / 2
        tri = np.concatenate([np.stack([a, m, c], 1), np.stack([m, b, c], 1)])
        extra = [np.concatenate([e[split], e[split]]) for e in extra]
    if done:
        tri = np.concatenate(done + [tri])
        extra = [np.concatenate(parts + [e]) for parts, e in zip(done_extra, extra)]
    return (tri, *extra) if extra else tri


def _edge_lengths(tri: np.ndarray) -> np.ndarray:
    """(M, 3) lengths of the edges v0->v1, v1->v2, v2->v0: ``np.linalg.norm`` written out."""
    length = np.empty((len(tri), 3))
    for k in range(3):
        a, b = tri[:, k], tri[:, (k + 1) % 3]
        d = b[:, 0] - a[:, 0]
        s = d * d
        d = b[:, 1] - a[:, 1]
        s += d * d
        d = b[:, 2] - a[:, 2]
        s += d * d
        length[:, k] = np.sqrt(s, out=s)
    return length
