"""The ``gaussian`` sampling method's kernel (dense near triangle edges), vectorised.

The method itself is defined in :mod:`hdgis.synth.surface` with the other two; it lives
apart because its kernel is tuned (cache-sized blocks, generator streams advanced instead
of drawn whole, per-edge tables) and needs its own room to be read, while drawing the
same points, bit for bit, as the plain definition (``tests/test_synth_kernels.py``).

>>> tris = np.array([[[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]])
>>> points, index = gaussian_chunk(tris, np.array([50]), 0, 1, np.random.default_rng(0), 0.1)
>>> points.shape, bool((points[:, :2].sum(axis=1) <= 1 + 1e-12).all() and (points >= 0).all())
((50, 3), True)
"""

from __future__ import annotations

import numpy as np

__all__ = ["gaussian_chunk"]

#: Points computed at once inside a chunk: the temporaries stay near the CPU
#: cache, and few enough numpy calls per point that the sampling threads seldom
#: queue for the GIL (2**16 measured 10-15% faster on 2 threads than 2**15,
#: as fast on one).
_BLOCK = 1 << 16


def gaussian_chunk(tris: np.ndarray, counts: np.ndarray, lo: int, hi: int, rng: np.random.Generator,
                   sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """``counts[i]`` points on triangle ``i`` for ``i`` in ``[lo, hi)``, dense near its edges:
    ``(points (N, 3), triangle index (N,))``, the method of :mod:`hdgis.synth.surface`'s
    ``gaussian``.
    """
    t = tris[lo:hi]
    c = counts[lo:hi]
    n = int(c.sum())
    # Frames of the three edges of every triangle: edge k runs from vertex k
    # to vertex k+1, its apex is vertex k+2.
    edges = np.roll(t, -1, axis=1) - t
    length = np.linalg.norm(edges, axis=2)
    eu = edges / length[:, :, None]
    w = np.roll(t, -2, axis=1) - t
    cu = np.einsum("mkj,mkj->mk", w, eu)
    vvec = w - cu[:, :, None] * eu
    height = np.linalg.norm(vvec, axis=2)
    ev = vvec / height[:, :, None]
    cumulative = np.cumsum(length, axis=1)
    # Where the apex does not project beyond an end of the base, that end's side
    # does not bound the depth: a floor of +inf (else -inf) for np.fmax, per edge.
    floors = [np.where(a.ravel() > 0, -np.inf, np.inf) for a in (cu, length - cu)]
    # Per-edge tables (3 per triangle), gathered per point with np.take.
    tables = [np.ascontiguousarray(a) for a in (
        cumulative[:, 0], cumulative[:, 1], cumulative[:, 2], length.ravel(), cu.ravel(), height.ravel(),
        *floors, *t.reshape(-1, 3).T, *eu.reshape(-1, 3).T, *ev.reshape(-1, 3).T)]
    # The draws are n uniforms (edge pick), n uniforms (position along the edge)
    # and n normals (distance), in this order. They are drawn block by block into
    # buffers that stay in the CPU cache: two copies of the generator, advanced
    # to the first and second stream, serve the uniforms (one 64-bit step each),
    # and ``rng`` itself, advanced past them, the normals; so ``rng`` ends where
    # drawing the three arrays whole would leave it, and the points are the same.
    streams = _uniform_streams(rng, n, 2)
    if streams is None:
        draws = (rng.random(n), rng.random(n), rng.standard_normal(n))
    else:
        buffers = [np.empty(min(n, _BLOCK)) for _ in range(3)]
    triangle = np.repeat(np.arange(hi - lo), c)
    points = np.empty((n, 3))
    # Block by block: the dozen temporaries of a block stay in the CPU cache.
    for b0 in range(0, n, _BLOCK):
        b1 = min(b0 + _BLOCK, n)
        if streams is None:
            pick, u, delta = (a[b0:b1] for a in draws)
        else:
            pick, u, delta = (a[:b1 - b0] for a in buffers)
            streams[0].random(out=pick)
            streams[1].random(out=u)
            rng.standard_normal(out=delta)
        _gaussian_block(tables, triangle[b0:b1], pick, u, delta, sigma, points[b0:b1])
    triangle += lo  # the layer's triangle numbers (the blocks are done with the local ones)
    return points, triangle


def _uniform_streams(rng: np.random.Generator, n: int, count: int) -> list[np.random.Generator] | None:
    """``count`` generators drawing what ``rng.random(n)`` would, ``count`` times in a row.

    Each is a copy of ``rng`` advanced to its stream (a float64 uniform is one
    64-bit step of the bit generator); ``rng`` is advanced past all of them.
    None where the bit generator cannot be advanced (draw the arrays whole then).
    """
    bit = rng.bit_generator
    if not hasattr(bit, "advance"):
        return None
    streams = []
    for _ in range(count):
        copy = type(bit)(0)
        copy.state = bit.state
        streams.append(np.random.Generator(copy))
        bit.advance(n)
    return streams


def _gaussian_block(tables, triangle, pick, u, delta, sigma, out):
    """Points of one block of :func:`gaussian_chunk` into ``out`` (``pick``, ``u``, ``delta`` consumed).

    Every operation is the plain definition's, in the same order (the points
    are bit for bit those of the definition); what changed is only how: the
    indices are valid by construction (``mode="clip"`` skips numpy's bounds
    checks), per-edge floors replace two selections, and the ``fmod`` of the
    fold runs on the few draws deeper than twice the triangle's depth.
    """
    first, second, perimeter, length, cu, height, left_floor, right_floor = tables[:8]
    corner, base, normal = tables[8:11], tables[11:14], tables[14:17]
    term = np.empty(len(triangle))

    def gather(table, index, out=None):
        return np.take(table, index, out=out, mode="clip")

    pick *= gather(perimeter, triangle, term)
    flat = triangle * 3
    flat += pick > gather(first, triangle, term)
    flat += pick > gather(second, triangle, term)
    base_len, cu_k, height_k = (gather(a, flat) for a in (length, cu, height))
    u *= base_len
    depth = _inward_depth(u, base_len, cu_k, height_k, gather(left_floor, flat, term),
                          gather(right_floor, flat, pick))
    np.abs(delta, out=delta)
    delta *= sigma
    # Fold the distance into [0, depth]: a triangle wave of period 2 * depth.
    # fmod(x, p) is x itself for 0 <= x < p: only the other draws need it (and
    # where there is no room, p <= 0 or NaN, the distance is 0).
    period = np.multiply(depth, 2.0, out=cu_k)
    deep = np.flatnonzero(~(delta < period))
    if len(deep):
        p, d = period[deep], delta[deep]
        room = p > 0
        d = np.fmod(d, np.where(room, p, 1.0), out=d)
        d[~room] = 0.0
        delta[deep] = d
    r = delta
    fold = np.flatnonzero(r > depth)
    if len(fold):
        r[fold] = period[fold] - r[fold]
    v = r
    column = period  # free again: the buffer of each coordinate before its last sum
    for j in range(3):
        gather(corner[j], flat, column)
        column += np.multiply(u, gather(base[j], flat, term), out=term)
        np.add(column, np.multiply(v, gather(normal[j], flat, term), out=term), out=out[:, j])


def _inward_depth(u, base_len, cu, height, left_floor, right_floor):
    """How far the triangle reaches perpendicular to its base at abscissa ``u``.

    The base runs from (0, 0) to (L, 0) and the apex is (cu, H); the vertical
    through (u, 0) leaves the triangle through side A-apex (if cu > 0) or
    side B-apex (if cu < L), whichever comes first. ``left_floor`` and
    ``right_floor`` are -inf where that side bounds the depth, else +inf
    (``np.fmax`` then keeps the side's reach, or makes it unbounded).
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        left = np.multiply(height, u)
        left /= cu
        right = np.subtract(base_len, u)
        right *= height
        span = np.subtract(base_len, cu)
        right /= span
    np.fmax(left, left_floor, out=left)
    np.fmax(right, right_floor, out=right)
    np.minimum(left, right, out=left)
    return np.clip(left, 0.0, height, out=left)
