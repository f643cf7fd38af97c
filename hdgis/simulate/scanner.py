"""A rotating multi-beam LiDAR on a moving vehicle, cast against the world with Embree.

Every firing has its own time and therefore its own vehicle pose (the car moves
during a revolution, as a real one does). Per return: range noise along the
beam, encoder jitter, detection that fails for dark surfaces at long range and
grazing incidence, intensity from reflectivity, incidence and range, beams that
pass through glass, second returns behind foliage, mixed pixels floating off
silhouettes, and a slowly varying trajectory error per pass. Rays are cast in
batches of a few hundred thousand; batches run side by side in threads (Embree
and numpy's array loops release the GIL), and each batch seeds its own noise,
so the scan does not depend on how many threads or processes cast it. When each pass
runs, its trajectory error and the record of echoes are :mod:`hdgis.simulate.survey`'s.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from hdgis._parallel import thread_count
from hdgis.simulate.config import SimulationConfig
from hdgis.simulate.intensity import channel_gains, recorded_intensity, surface_reflectivity
from hdgis.simulate.materials import MATERIAL_ID, PART_ID, POROUS, REFLECTIVITY
from hdgis.simulate.scene import World
from hdgis.simulate.survey import Drift, Returns, beam_elevations, pass_generator, pass_start_times
from hdgis.simulate.trajectory import Pass

_BATCH_RAYS = 400_000
_MIN_CAST_PIECE = 50_000  # rays: smaller casts are not worth splitting over threads
_GLASS_TRANSMISSION = 0.7  # share of beams that pass through a window pane
_MIN_ECHO_SEPARATION = 0.8  # m: closer echoes merge into one
_MIXED_MIN_GAP = 0.5  # m: range jump between neighbouring firings that makes an edge


@dataclass
class _Setup:
    """What every batch of firings needs (shared with forked workers)."""

    world: World
    passes: list[Pass]
    config: SimulationConfig
    tri_normal: np.ndarray
    reflect: np.ndarray
    porous: np.ndarray
    glass: np.ndarray
    cos_el: np.ndarray
    sin_el: np.ndarray
    azimuth_offset: np.ndarray
    columns: int
    column_rate: float
    drift: list[Drift]
    start_azimuth: list[float]
    t_start: list[float]
    heading: list[np.ndarray]
    pitch: list[np.ndarray]
    casting: tuple[ThreadPoolExecutor, int] | None = None  # (pool, threads) splitting large casts
    channel_gain: np.ndarray | None = None  # per laser channel; None: all alike

    def __post_init__(self) -> None:
        self.normal_rows = np.ascontiguousarray(self.tri_normal.T)


_SETUP: _Setup | None = None  # set while a pool of forked workers scans


def scan(world: World, passes: list[Pass], config: SimulationConfig, workers: int | None = None, *,
         threads: int | None = None) -> Returns:
    """Drive every pass and record the echoes of every firing.

    Firings are cast in batches; each batch draws its noise from its own seed
    (seed, pass, first column), so the scan is the same whatever ``workers`` is
    (forked processes sharing the Embree scene; default ``config.workers``)
    and whatever ``threads`` is: in this process, ``threads`` threads (default:
    the CPUs available, at most 4) scan batches side by side and split each
    large cast, since Embree and numpy's array loops release the GIL.
    """
    seed = config.seed
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5CA2]))
    # Factory calibration of this sensor: small fixed errors of each channel.
    elevation = np.radians(beam_elevations(config) + rng.normal(0, 0.02, config.beams))
    azimuth_offset = np.radians(rng.normal(0, 0.05, config.beams))
    columns = max(int(round(360.0 / config.horizontal_resolution)), 1)
    column_rate = config.rotation_rate * columns  # firings per second per beam
    # The batch size is fixed (not tuned to ``workers``): batches seed their own noise.
    chunk_columns = max(1, _BATCH_RAYS // config.beams)
    drifts, starts, headings, pitches, tasks = [], [], [], [], []
    t_starts = pass_start_times(passes, config)
    for pass_index, trajectory in enumerate(passes):
        pass_rng = pass_generator(seed, pass_index)
        drifts.append(Drift(pass_rng, config.drift))
        starts.append(float(pass_rng.uniform(0, 2 * np.pi)))
        headings.append(trajectory.heading())
        pitches.append(trajectory.pitch())
        total_columns = int(trajectory.length / config.speed * column_rate)
        tasks += [(pass_index, c0, min(c0 + chunk_columns, total_columns))
                  for c0 in range(0, total_columns, chunk_columns)]
    model = config.intensity
    reflect = surface_reflectivity(REFLECTIVITY[world.material], world.material == MATERIAL_ID["paint"],
                                   world.part == PART_ID["unpainted_mark"], REFLECTIVITY[MATERIAL_ID["asphalt"]],
                                   REFLECTIVITY[MATERIAL_ID["concrete"]], model, seed,
                                   world.triangles[:, :, :2].mean(axis=1) if model.worn_fraction > 0 else None)
    setup = _Setup(world, passes, config, world.normals(),
                   reflect, POROUS[world.material], world.material == MATERIAL_ID["glass"],
                   np.cos(elevation).astype(np.float32), np.sin(elevation).astype(np.float32), azimuth_offset,
                   columns, column_rate, drifts, starts, t_starts, headings, pitches,
                   channel_gain=channel_gains(model, config.beams, seed) if model.channel_gain > 0 else None)
    workers = config.workers if workers is None else workers
    scene = world.scene()
    _cast(scene, np.zeros((1, 3)), np.array([[0.0, 0.0, -1.0]]), np.ones(1))  # commit the scene before any fork
    if workers > 1 and len(tasks) > 1 and "fork" in multiprocessing.get_all_start_methods():
        global _SETUP
        _SETUP = setup
        try:
            with multiprocessing.get_context("fork").Pool(min(workers, len(tasks))) as pool:
                parts = pool.map(_task, tasks, chunksize=1)
        finally:
            _SETUP = None
    else:
        threads = thread_count(threads)
        if threads > 1 and len(tasks) > 0:
            with ThreadPoolExecutor(threads) as pool, ThreadPoolExecutor(threads) as casting:
                setup.casting = (casting, threads)
                parts = list(pool.map(lambda task: _scan_batch(setup, *task), tasks))
        else:
            parts = [_scan_batch(setup, *task) for task in tasks]
    keys = ("xyz", "class_id", "intensity", "gps_time", "scan_angle", "beam", "rn", "nr", "pass", "range", "triangle")
    dtypes = (float, np.int16, np.uint16, float, np.float32, np.uint8, np.uint8, np.uint8, np.uint16, np.float32,
              np.int64)
    merged = {}
    for key, dtype in zip(keys, dtypes):
        arrays = [a for part, _ in parts for a in part[key]]
        merged[key] = np.concatenate(arrays) if arrays else np.zeros((0, 3) if key == "xyz" else (0,), dtype)
    return Returns(merged["xyz"], merged["class_id"], merged["intensity"], merged["gps_time"], merged["scan_angle"],
                   merged["beam"], merged["rn"], merged["nr"], merged["pass"], merged["range"], merged["triangle"],
                   int(sum(r for _, r in parts)))


def _task(task: tuple[int, int, int]):
    assert _SETUP is not None
    return _scan_batch(_SETUP, *task)


def _scan_batch(setup: _Setup, pass_index: int, c0: int, c1: int) -> tuple[dict[str, list[np.ndarray]], int]:
    """Echoes of the firings of columns c0..c1 of one pass.

    Only the casts and what decides a hit run over every beam; everything
    about an echo (its optics, detection, mixed pixel, position and
    attributes) is computed on the echoes alone, and written straight into
    the batch's arrays in time order.
    """
    config, world = setup.config, setup.world
    trajectory = setup.passes[pass_index]
    heading, pitch = setup.heading[pass_index], setup.pitch[pass_index]
    drift, t_start = setup.drift[pass_index], setup.t_start[pass_index]
    start_azimuth, azimuth_offset = setup.start_azimuth[pass_index], setup.azimuth_offset
    columns, column_rate = setup.columns, setup.column_rate
    cos_el, sin_el = setup.cos_el, setup.sin_el
    tri_normal, reflect, porous, glass = setup.tri_normal, setup.reflect, setup.porous, setup.glass
    normal_rows = setup.normal_rows
    beams = config.beams
    scene = world.scene()
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, 0x5CA2, pass_index, c0]))
    rays = 0
    col = np.arange(c0, c1)
    t = col / column_rate
    s = np.minimum(t * config.speed, trajectory.length)
    ground = np.column_stack([np.interp(s, trajectory.s, trajectory.xyz[:, i]) for i in range(3)])
    psi = np.interp(s, trajectory.s, heading)
    theta = np.interp(s, trajectory.s, pitch)
    forward = np.column_stack([np.cos(theta) * np.cos(psi), np.cos(theta) * np.sin(psi), np.sin(theta)])
    left = np.column_stack([-np.sin(psi), np.cos(psi), np.zeros_like(psi)])
    up = np.cross(forward, left)
    origin = ground + up * config.sensor_height
    az = (start_azimuth + 2 * np.pi * col / columns)[:, None] + azimuth_offset[None, :]
    n_rays = az.size
    jitter = np.float32(np.radians(config.angular_noise))
    normal = rng.standard_normal((3, n_rays), dtype=np.float32)
    draws = rng.random((7, n_rays), dtype=np.float32)
    detect_draw, split_draw, glass_draw, second_detect_draw, speckle_draw, mixed_draw, mixed_at = draws
    trig = np.cos(az)
    ca = trig.astype(np.float32).reshape(-1)
    sa = np.sin(az, out=trig).astype(np.float32).reshape(-1)
    del trig
    ce, se = np.tile(cos_el, len(col)), np.tile(sin_el, len(col))
    # The nominal beam in the vehicle frame: (ce ca, ce sa, se).
    nominal_x, nominal_y = ce * ca, ce * sa
    frame = np.stack([forward, left, up], axis=1).astype(np.float32)  # (C, 3 axes, 3)
    if jitter > 0:
        # Encoder jitter, to first order (a few hundredths of a degree).
        e_az, e_el = jitter * normal[0], jitter * normal[1]
        ja, je = e_az * ce, e_el * se
        true_x = nominal_x - ja * sa
        true_x -= je * ca
        true_y = nominal_y + ja * ca
        true_y -= je * sa
        true_z = se + e_el * ce
        del e_az, e_el, ja, je
        d_true = _to_world(true_x, true_y, true_z, frame)
        del true_x, true_y, true_z
    else:
        d_true = _to_world(nominal_x, nominal_y, se, frame)
    del ce, ca, sa
    o = np.repeat(origin.astype(np.float32), beams, axis=0)
    prim, dist = _cast(scene, o, d_true, np.full(n_rays, config.max_range), setup.casting)
    rays += n_rays
    # Window panes: most beams go through and echo from what lies behind.
    idx = np.flatnonzero((prim >= 0) & (glass_draw < _GLASS_TRANSMISSION))
    if len(world):
        idx = idx[glass[prim[idx]]]
    if len(idx):
        offset = dist[idx] + 0.02
        p2, d2 = _cast(scene, o[idx] + d_true[idx] * offset[:, None], d_true[idx],
                       config.max_range - offset, setup.casting)
        rays += len(idx)
        prim[idx] = p2
        dist[idx] = np.where(p2 >= 0, d2 + offset, np.inf)
    # Echoes in range, then detection: from here on, arrays run over echoes only.
    first = np.flatnonzero((prim >= 0) & (dist >= config.min_range) & (dist <= config.max_range))
    prim_f, dist_f = prim[first], dist[first]
    cos_f, rho_f = _optics(prim_f, d_true[first], normal_rows, reflect)
    power = rho_f * cos_f * (20.0 / np.maximum(dist_f, 1.0)) ** 2
    detected = detect_draw[first] < _detection(power, config.detection_falloff)
    first, prim_f, dist_f, cos_f, rho_f = (a[detected] for a in (first, prim_f, dist_f, cos_f, rho_f))
    hit = np.zeros(n_rays, bool)
    hit[first] = True
    # Mixed pixels: where the footprint straddles an edge (the channel's next firing
    # sees a surface much nearer or farther), the sensor may report a range in between,
    # a point on no surface at all (truth unknown, triangle -1).
    mixed_f = np.zeros(len(first), bool)
    if config.mixed_pixels > 0 and len(col) > 1:
        # The last column has no next firing in this batch: it is never mixed.
        cand = np.flatnonzero((mixed_draw[first] < config.mixed_pixels) & (first < n_rays - beams))
        nb = first[cand] + beams
        seen = hit[nb]
        cand, nb = cand[seen], nb[seen]
        gap = dist[nb] - dist_f[cand]
        edge = np.abs(gap) > _MIXED_MIN_GAP
        cand, nb, gap = cand[edge], nb[edge], gap[edge]
        if len(cand):
            # An edge, not an oblique wall: the neighbour's echo lies off this echo's surface.
            rays_c = first[cand]
            here = o[rays_c] + d_true[rays_c] * dist_f[cand, None].astype(np.float32)
            there = o[nb] + d_true[nb] * dist[nb, None].astype(np.float32)
            off_plane = np.abs(((there - here) * tri_normal[prim_f[cand]]).sum(axis=1))
            keep = ~(off_plane < _MIXED_MIN_GAP)
            cand, gap = cand[keep], gap[keep]
            mixed_f[cand] = True
            dist_f[cand] += gap * (0.15 + 0.7 * mixed_at[first[cand]])
    # Foliage: part of the footprint goes on and may echo a second time.
    from_first = np.flatnonzero(~mixed_f & (split_draw[first] < config.second_return_probability))
    if len(world):
        from_first = from_first[porous[prim_f[from_first]]]
    idx = first[from_first]
    n_second = 0
    if len(idx):
        offset = dist_f[from_first] + _MIN_ECHO_SEPARATION
        direction = d_true[idx]
        p2, d2 = _cast(scene, o[idx] + direction * offset[:, None], direction,
                       np.maximum(config.max_range - offset, 1e-3), setup.casting)
        rays += len(idx)
        sec_dist = d2 + offset
        ok = p2 >= 0
        c2, r2 = _optics(p2, direction, normal_rows, reflect)
        pw2 = 0.5 * r2 * c2 * (20.0 / np.maximum(sec_dist, 1.0)) ** 2
        ok &= second_detect_draw[idx] < _detection(pw2, config.detection_falloff)
        keep2 = np.flatnonzero(ok)
        sel2, prim2, dist2, from_first = idx[keep2], p2[keep2], sec_dist[keep2], from_first[keep2]
        cos2, rho2 = _optics(prim2, direction[keep2], normal_rows, reflect)
        n_second = len(sel2)
    # In time order within the batch: where each echo goes in the stable sort by
    # firing time of the first echoes followed by the second ones. Batches follow
    # each other in time, so the whole scan is ordered without a global sort.
    n_out = len(first) + n_second
    pos_f = slice(0, len(first))
    if n_second:
        times = t_start + t[np.concatenate([first, sel2]) // beams]
        where = np.empty(n_out, np.intp)
        where[np.argsort(times, kind="stable")] = np.arange(n_out)
        pos_f, pos_2 = where[:len(first)], where[len(first):]
    out = {"xyz": np.empty((n_out, 3)), "class_id": np.empty(n_out, np.int16),
           "intensity": np.empty(n_out, np.uint16), "gps_time": np.empty(n_out),
           "scan_angle": np.empty(n_out, np.float32), "beam": np.empty(n_out, np.uint8),
           "rn": np.empty(n_out, np.uint8), "nr": np.empty(n_out, np.uint8),
           "pass": np.full(n_out, pass_index, np.uint16), "range": np.empty(n_out, np.float32),
           "triangle": np.empty(n_out, np.int64)}
    # Per-column values as contiguous rows, gathered per echo by column.
    frame_rows = np.ascontiguousarray(frame.transpose(1, 2, 0))  # (3 axes, 3 world axes, C)
    drift_rows = np.ascontiguousarray(drift(t).astype(np.float32).T)
    origin_rows = np.ascontiguousarray(origin.T)
    flat_az = az.reshape(-1)
    class_of = world.class_id
    channel_gain = setup.channel_gain

    def record(pos, sel, prim_sel, dist_sel, cos_sel, rho_sel, rn, nr, gain):
        # ``pos``: a slice where the echoes keep their order (no second returns in the
        # batch), else each echo's place in time order.
        measured = (dist_sel + normal[2][sel] * config.range_noise).astype(np.float32)
        column = sel // beams
        beam = sel - column * beams
        # The nominal beam of these echoes, in the world frame, one world axis at a time;
        # offsets from the sensor in float32 (tens of metres: micrometres), positions in float64.
        x, y, z = nominal_x[sel], nominal_y[sel], sin_el[beam]
        # (Per-column gathers without bounds checks: ``column`` is in range by construction.)
        xyz = np.empty((3, len(sel)))
        term = np.empty(len(sel), np.float32)
        for j in range(3):
            offset = np.multiply(x, np.take(frame_rows[0, j], column, mode="clip"))
            offset += np.multiply(y, np.take(frame_rows[1, j], column, mode="clip", out=term), out=term)
            offset += np.multiply(z, np.take(frame_rows[2, j], column, mode="clip", out=term), out=term)
            offset *= measured
            offset += np.take(drift_rows[j], column, mode="clip", out=term)
            np.add(np.take(origin_rows[j], column, mode="clip", out=xyz[j]), offset, out=xyz[j])
        out["xyz"][pos] = xyz.T
        out["intensity"][pos] = recorded_intensity(
            rho_sel, cos_sel, dist_sel, speckle_draw[sel], gain if channel_gain is None else gain * channel_gain[beam],
            config.intensity, config.intensity_bits)
        out["class_id"][pos] = np.where(prim_sel >= 0, class_of[np.maximum(prim_sel, 0)], -1)
        out["gps_time"][pos] = t_start + t[column]
        out["scan_angle"][pos] = np.degrees((flat_az[sel] + np.pi) % (2 * np.pi) - np.pi)
        out["beam"][pos] = beam
        out["rn"][pos] = rn
        out["nr"][pos] = nr
        out["range"][pos] = measured
        out["triangle"][pos] = prim_sel

    has_second = np.zeros(len(first), bool)
    if n_second:
        has_second[from_first] = True
    record(pos_f, first, np.where(mixed_f, -1, prim_f), dist_f, cos_f, np.where(mixed_f, 0.5, 1.0) * rho_f,
           1, np.where(has_second, 2, 1), 1.0)
    if n_second:
        record(pos_2, sel2, prim2, dist2, cos2, rho2, 2, 2, 0.6)
    return {k: [v] for k, v in out.items()}, rays


def _to_world(x: np.ndarray, y: np.ndarray, z: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """``x forward + y left + z up`` per beam, (n, 3) float32.

    ``frame`` is (F, 3 axes, 3) float32, one frame per ``n // F`` consecutive
    beams (a column of firings), or one per beam. Computed one world axis at
    a time over whole columns: no broadcast over a length-3 inner axis.
    """
    per = len(x) // len(frame)
    out = np.empty((len(x), 3), np.float32)
    x, y, z = (a.reshape(len(frame), per) for a in (x, y, z))
    for j in range(3):
        axis = frame[:, :, j, None]  # (F, 3 axes, 1)
        value = x * axis[:, 0]
        value += y * axis[:, 1]
        value += z * axis[:, 2]
        out[:, j] = value.reshape(-1)
    return out


def _cast(scene, origins: np.ndarray, directions: np.ndarray, max_dist: np.ndarray,
          casting: tuple[ThreadPoolExecutor, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """First hit (triangle index or -1) and distance of each ray.

    With ``casting`` (a pool and its thread count), a large cast is split into
    one piece per thread (rays are independent: the result is the same).
    """
    if not len(origins):
        return np.zeros(0, np.int64), np.zeros(0)
    origins = np.ascontiguousarray(origins, np.float32)
    directions = np.ascontiguousarray(directions, np.float32)
    max_dist = np.ascontiguousarray(max_dist, np.float32)
    n = len(origins)
    pool, threads = casting if casting is not None else (None, 1)
    pieces = min(threads, n // _MIN_CAST_PIECE)
    if pieces <= 1:
        result = scene.run(origins, directions, dists=max_dist, output=1)
        return result["primID"].astype(np.int64), result["tfar"].astype(np.float64)
    prim, dist = np.empty(n, np.int64), np.empty(n)
    bounds = np.linspace(0, n, pieces + 1).astype(int)

    def piece(k: int) -> None:
        lo, hi = bounds[k], bounds[k + 1]
        result = scene.run(origins[lo:hi], directions[lo:hi], dists=max_dist[lo:hi], output=1)
        prim[lo:hi] = result["primID"]
        dist[lo:hi] = result["tfar"]

    for future in [pool.submit(piece, k) for k in range(pieces)]:
        future.result()
    return prim, dist


def _optics(prim: np.ndarray, direction: np.ndarray, normal_rows: np.ndarray,
            reflect: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|cos incidence| and reflectivity of each hit (zeros for misses).

    ``normal_rows`` is (3, triangles): one contiguous row per axis, so each
    gather reads a single float.
    """
    if not normal_rows.shape[1]:
        return np.zeros(len(prim)), np.zeros(len(prim))
    ok = prim >= 0
    all_hit = bool(ok.all())
    safe = prim if all_hit else np.where(ok, prim, 0)
    cos_inc = normal_rows[0][safe] * direction[:, 0]
    cos_inc += normal_rows[1][safe] * direction[:, 1]
    cos_inc += normal_rows[2][safe] * direction[:, 2]
    np.abs(cos_inc, out=cos_inc)
    rho = reflect[safe]
    if not all_hit:
        miss = ~ok
        cos_inc[miss] = 0.0
        rho[miss] = 0.0
    return cos_inc, rho


def _detection(power: np.ndarray, falloff: float) -> np.ndarray:
    """Probability that an echo of this relative power is detected."""
    if falloff <= 0:
        return np.ones_like(power)
    return 1.0 - np.exp(-power / falloff)
