"""Points on triangles: the three sampling methods, vectorised over triangles.

Every function takes triangles as an ``(M, 3, 3)`` float64 array and returns
``(points (N, 3), triangle index (N,))``; no Python loop runs over triangles
or points. Work is chunked so that memory stays bounded (a few hundred MB at
most) whatever the map size.

The methods (``density`` d points/m², triangle areas A_i, total A):

uniform
    A square lattice of spacing ``h = 1/sqrt(d)`` laid in each triangle's own
    plane, its first axis along the triangle's longest edge, with a random
    phase (one per triangle, uniform in the unit cell). The lattice nodes that
    fall in the triangle are its points: spacing is even inside each triangle
    (no clumps) and the expected count of a triangle is exactly ``d * A_i``.
    The count is then made exact, chunk by chunk of triangles (about
    :data:`CHUNK` points each): a chunk keeps ``round(d * A[:hi]) -
    round(d * A[:lo])`` points (cumulative areas), dropping surplus nodes at
    random or adding i.i.d. points; so the layer gets exactly ``round(d * A)``.
    The correction touches a fraction of a per cent of the points on a real
    map, a handful on a small test mesh.
random
    ``round(d * A)`` i.i.d. points, uniform over the area: the triangle of each
    point is drawn with probability ``A_i / A`` (a multinomial split of the
    count), its position with the square-root trick on barycentric
    coordinates, ``P = A + sqrt(r1) (B - A) + sqrt(r1) r2 (C - B)``.
gaussian
    The thesis' "normal sampling", dense near edges and corners. The triangle
    of each point is drawn as for ``random``; then one of its edges with
    probability proportional to the edge's length, a position uniform along
    that edge, and a distance ``|N(0, sigma)|`` inward, perpendicular to the
    edge in the triangle's plane. A distance that would leave the triangle is
    folded back into it (reflected off the opposite side, as often as needed),
    so every point stays on its triangle and the count rule holds. Corners get
    the contributions of two edges, so they are densest; with ``sigma`` much
    larger than the triangle the distribution tends to uniform. (Its tuned kernel is
    :mod:`hdgis.synth.gaussian`.)
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from functools import partial

import numpy as np

from hdgis._budget import check_memory
from hdgis.synth.gaussian import gaussian_chunk

#: Triangles of less area (m²) are degenerate and never sampled.
MIN_AREA = 1e-9
#: The methods, as in :data:`hdgis.synth.config.SAMPLING_METHODS`.
SAMPLING = ("uniform", "random", "gaussian")
#: Points generated per chunk.
CHUNK = 1 << 19


def areas(tris: np.ndarray) -> np.ndarray:
    """Area of each triangle (NaN where a vertex is not finite)."""
    cross = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    return 0.5 * np.sqrt(np.einsum("ij,ij->i", cross, cross))


def valid_mask(tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(ok, area)``: triangles with finite vertices and area >= :data:`MIN_AREA`."""
    area = areas(tris)
    ok = np.isfinite(area) & (area >= MIN_AREA)
    return ok, np.where(ok, area, 0.0)


def sample_triangles(tris: np.ndarray, area: np.ndarray, method: str, density: float,
                     rng: np.random.Generator, sigma: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """``round(density * area.sum())`` points on ``tris`` by ``method`` (all valid triangles)."""
    return _concat(iter_samples(tris, area, method, density, rng, sigma))


def iter_samples(tris: np.ndarray, area: np.ndarray, method: str, density: float,
                 rng: np.random.Generator, sigma: float = 0.5, chunk: int | None = None,
                 workers: int = 1, post: Callable | None = None) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """:func:`sample_triangles` in chunks of about ``chunk`` points (bounded memory).

    The chunks of a layer add up to exactly ``round(density * area.sum())``
    points; for ``uniform`` each chunk of triangles gets its share
    ``round(d * A[:hi]) - round(d * A[:lo])`` of the running total. Each chunk
    draws from its own generator, seeded from ``rng`` and the chunk's number,
    so the result does not depend on ``workers`` (threads: numpy releases the
    GIL in its array loops). ``post(points, index)`` runs in the worker too
    and may filter the chunk; chunks are yielded in order.
    """
    jobs = chunk_jobs(tris, area, method, density, rng, sigma, chunk)
    if post is not None:
        jobs = [partial(_then, job, post) for job in jobs]
    yield from run_in_order(jobs, workers)


def chunk_jobs(tris: np.ndarray, area: np.ndarray, method: str, density: float,
               rng: np.random.Generator, sigma: float = 0.5,
               chunk: int | None = None) -> list[Callable[[], tuple[np.ndarray, np.ndarray]]]:
    """The chunks of :func:`iter_samples` as independent jobs, each returning ``(points, index)``.

    All draws from ``rng`` happen here, so the jobs may run in any thread and
    order: jobs of several layers can share one pool (:func:`run_in_order`).
    """
    chunk = chunk or CHUNK
    total = int(round(density * float(area.sum())))
    if len(tris) == 0 or total == 0:
        return []
    if method not in SAMPLING:
        raise ValueError(f"unknown sampling method {method!r}")
    if method == "uniform":
        cumulative = np.concatenate([[0.0], np.cumsum(area)])
        counts = None
        bounds = list(_chunks(area * density, chunk))
    else:
        counts = rng.multinomial(total, area / area.sum())
        bounds = list(_chunks(counts, chunk))
    seeds = rng.integers(0, 2**63, len(bounds))

    def run(job: int) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = bounds[job]
        local = np.random.default_rng(int(seeds[job]))
        if method == "uniform":
            target = int(round(density * cumulative[hi])) - int(round(density * cumulative[lo]))
            return _uniform(tris[lo:hi], area[lo:hi], density, target, local, lo)
        if method == "random":
            return _random_chunk(tris, counts, lo, hi, local)
        return gaussian_chunk(tris, counts, lo, hi, local, sigma)

    return [partial(run, job) for job in range(len(bounds))]


def run_in_order(jobs: list[Callable[[], object]], workers: int = 1,
                 pool: ThreadPoolExecutor | None = None) -> Iterator:
    """The results of ``jobs``, in order, computed by ``workers`` threads.

    At most two jobs per worker are in flight (or done and waiting to be
    consumed), so memory stays bounded whatever the number of jobs. ``pool``,
    if given, runs them (it may hold other tasks too: one pool for all the
    work keeps the threads to the cores); else a pool of ``workers`` threads.
    """
    if pool is None and (workers <= 1 or len(jobs) <= 1):
        for job in jobs:
            yield job()
        return
    own = pool is None
    pool = pool or ThreadPoolExecutor(max_workers=workers)
    pending = deque()
    try:
        for job in jobs:
            pending.append(pool.submit(job))
            if len(pending) >= 2 * workers:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()
    finally:
        for future in pending:
            future.cancel()
        if own:
            pool.shutdown()


def _then(job: Callable, post: Callable):
    return post(*job())


# ---- random -------------------------------------------------------------------

def random_points(tris: np.ndarray, counts: np.ndarray,
                  rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``counts[i]`` i.i.d. uniform points on triangle ``i``."""
    return _concat(_random_chunk(tris, counts, lo, hi, rng) for lo, hi in _chunks(counts))


def _random_chunk(tris, counts, lo, hi, rng, sigma=None):
    c = counts[lo:hi]
    t = tris[lo:hi]
    n = int(c.sum())
    s = np.sqrt(rng.random(n, dtype=np.float32))
    r2 = rng.random(n, dtype=np.float32) * s
    # P = A + s (B - A) + r2 (C - B), one coordinate at a time: 1-D repeats
    # and in-place products keep the temporaries to two columns.
    e1, e2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 1]
    points = np.empty((n, 3))
    for j in range(3):
        column = np.repeat(t[:, 0, j], c)
        term = np.repeat(e1[:, j], c)
        column += np.multiply(s, term, out=term)
        term = np.repeat(e2[:, j], c)
        column += np.multiply(r2, term, out=term)
        points[:, j] = column
    return points, np.repeat(np.arange(lo, hi), c)


# ---- uniform ------------------------------------------------------------------

#: Bytes a lattice node costs in :func:`_uniform`: its point, index and temporaries.
_BYTES_PER_NODE = 64


def _uniform(tris, area, density, total, rng, offset=0):
    """Lattice points of ``tris``, corrected to exactly ``total`` (indices from ``offset``)."""
    h = 1.0 / np.sqrt(density)
    p0, eu, ev, base_len, cu, height = _longest_edge_frames(tris)
    phase = rng.random((len(tris), 2))
    # Lattice rows v_j = (j + phase_v) h < H, one row record per (triangle, j).
    n_rows = np.maximum(np.ceil(height / h - phase[:, 1]), 0).astype(np.int64)
    row_tri = np.repeat(np.arange(len(tris)), n_rows)
    first_row = np.cumsum(n_rows) - n_rows
    j = np.arange(len(row_tri)) - np.repeat(first_row, n_rows)
    v = (j + phase[row_tri, 1]) * h
    L, c, H, pu = base_len[row_tri], cu[row_tri], height[row_tri], phase[row_tri, 0]
    # The row's span inside the triangle, [v c / H, L - v (L - c) / H], in lattice steps.
    i_lo = np.ceil(v * c / H / h - pu)
    i_hi = np.floor((L - v * (L - c) / H) / h - pu)
    per_row = np.maximum(i_hi - i_lo + 1, 0).astype(np.int64)
    origin = p0[row_tri] + ((i_lo + pu) * h)[:, None] * eu[row_tri] + v[:, None] * ev[row_tri]
    step = h * eu[row_tri]
    # Node k of a row is origin + k step, one coordinate at a time (1-D
    # repeats and in-place products: two temporary columns, no (n, 3) ones).
    n = int(per_row.sum())
    # exact in expectation only: a row across a sliver triangle kilometres long holds far
    # more nodes than its area asks for (the map that made 1.1e14 of them had vertices
    # 10^10 m off), so its size is checked before it is allocated
    check_memory(n * _BYTES_PER_NODE, f"a uniform lattice of {n:.3g} nodes (for {total:,} points) on "
                 f"triangles up to {float(base_len.max()):.3g} m long")
    points = np.empty((n, 3))
    index = np.repeat(row_tri + offset, per_row)
    k = np.arange(n, dtype=np.float64)
    k -= np.repeat((np.cumsum(per_row) - per_row).astype(np.float64), per_row)
    for j in range(3):
        column = np.repeat(step[:, j], per_row)
        column *= k
        column += np.repeat(origin[:, j], per_row)
        points[:, j] = column
    surplus = len(index) - total
    if surplus > 0:  # the lattice's count is exact in expectation only
        points, index = _drop(points, index, rng.choice(len(index), surplus, replace=False))
    elif surplus < 0 and area.sum() > 0:
        extra = rng.multinomial(-surplus, area / area.sum())
        more, more_index = random_points(tris, extra, rng)
        points, index = np.concatenate([points, more]), np.concatenate([index, more_index + offset])
    return points, index


def _drop(points: np.ndarray, index: np.ndarray, drop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Remove the rows ``drop`` by moving surviving tail rows into their slots (O(len(drop)))."""
    n, k = len(index), len(drop)
    tail = np.arange(n - k, n)
    holes = drop[drop < n - k]
    movers = tail[~np.isin(tail, drop)]
    points[holes] = points[movers]
    index[holes] = index[movers]
    return points[: n - k], index[: n - k]


def _longest_edge_frames(tris):
    """Per triangle: origin, unit base axis, unit in-plane normal axis, L, cu, H.

    The base is the longest edge, so the apex projects inside it (0 <= cu <= L).
    """
    edges = np.roll(tris, -1, axis=1) - tris
    length = np.linalg.norm(edges, axis=2)
    k = np.argmax(length, axis=1)
    rows = np.arange(len(tris))
    p0 = tris[rows, k]
    apex = tris[rows, (k + 2) % 3]
    base_len = length[rows, k]
    eu = edges[rows, k] / base_len[:, None]
    w = apex - p0
    cu = np.einsum("ij,ij->i", w, eu)
    vvec = w - cu[:, None] * eu
    height = np.linalg.norm(vvec, axis=1)
    ev = vvec / height[:, None]
    return p0, eu, ev, base_len, np.clip(cu, 0.0, base_len), height


# ---- helpers ------------------------------------------------------------------

def _chunks(counts: np.ndarray, size: int = CHUNK) -> Iterator[tuple[int, int]]:
    """Triangle ranges ``[lo, hi)`` whose counts sum to about ``size`` (at least one triangle)."""
    if len(counts) == 0:
        return
    cumulative = np.cumsum(counts)
    cuts = np.searchsorted(cumulative, np.arange(size, int(cumulative[-1]), size), "left") + 1
    bounds = np.unique(np.clip(np.concatenate([[0], cuts, [len(counts)]]), 0, len(counts)))
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        yield int(lo), int(hi)


def _concat(parts) -> tuple[np.ndarray, np.ndarray]:
    parts = list(parts)
    if not parts:
        return np.zeros((0, 3)), np.zeros(0, np.int64)
    return (np.concatenate([p for p, _ in parts]), np.concatenate([i for _, i in parts]))


def point_triangle_distance(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Distance of each point to its own triangle (row-wise), for checks and tests."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    plane = np.abs(np.einsum("ij,ij->i", points - a, normal))
    # Outside in-plane: distance to the nearest edge instead.
    projected = points - np.einsum("ij,ij->i", points - a, normal)[:, None] * normal
    inside = np.ones(len(points), bool)
    for p, q in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(q - p, projected - p), normal) >= -1e-12
    edge = np.min([_segment_distance(points, p, q) for p, q in ((a, b), (b, c), (c, a))], axis=0)
    return np.where(inside, plane, edge)


def _segment_distance(points, p, q):
    d = q - p
    t = np.clip(np.einsum("ij,ij->i", points - p, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    return np.linalg.norm(points - (p + t[:, None] * d), axis=1)
