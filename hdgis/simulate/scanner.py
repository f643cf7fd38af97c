"""A rotating multi-beam LiDAR on a moving vehicle, cast against the world with Embree.

Every firing has its own time and therefore its own vehicle pose (the car moves
during a revolution, as a real one does). Per return: range noise along the
beam, encoder jitter, detection that fails for dark surfaces at long range and
grazing incidence, intensity from reflectivity, incidence and range, beams that
pass through glass, second returns behind foliage, mixed pixels floating off
silhouettes, and a slowly varying trajectory error per pass. Rays are cast in
batches of a few hundred thousand.
"""

from __future__ import annotations

import multiprocessing
from dataclasses import dataclass

import numpy as np

from hdgis.simulate import shapes
from hdgis.simulate.config import SimulationConfig
from hdgis.simulate.trajectory import Pass
from hdgis.simulate.world import MATERIAL_ID, POROUS, REFLECTIVITY, World

_BATCH_RAYS = 400_000
_GPS_START = 302_400.0  # s of GPS week: Monday noon, where the survey begins
_PASS_GAP = 30.0  # s between two passes
_GLASS_TRANSMISSION = 0.7  # share of beams that pass through a window pane
_MIN_ECHO_SEPARATION = 0.8  # m: closer echoes merge into one
_MIXED_MIN_GAP = 0.5  # m: range jump between neighbouring firings that makes an edge


@dataclass
class Returns:
    """Recorded echoes in local world coordinates (before any misregistration)."""

    xyz: np.ndarray
    class_id: np.ndarray
    intensity: np.ndarray
    gps_time: np.ndarray
    scan_angle: np.ndarray  # degrees, relative to the vehicle's heading, [-180, 180)
    beam: np.ndarray
    return_number: np.ndarray
    number_of_returns: np.ndarray
    pass_id: np.ndarray
    range: np.ndarray
    triangle: np.ndarray  # index of the world triangle each echo came from (-1: mixed pixel)
    rays: int  # beams cast, recasts included

    def __len__(self) -> int:
        return len(self.xyz)


class _Drift:
    """The pass's trajectory error: a few slow sinusoids per axis, m (time in s)."""

    def __init__(self, rng: np.random.Generator, amplitude: float) -> None:
        self.period = rng.uniform(20.0, 120.0, (3, 3))
        self.phase = rng.uniform(0, 2 * np.pi, (3, 3))
        self.amplitude = amplitude / np.sqrt(1.5) * np.array([1.0, 1.0, 0.5])

    def __call__(self, t: np.ndarray) -> np.ndarray:
        arg = 2 * np.pi * t[:, None, None] / self.period + self.phase
        return np.sin(arg).sum(axis=2) * self.amplitude / np.sqrt(3)


def beam_elevations(config: SimulationConfig) -> np.ndarray:
    """Nominal elevation of each channel, degrees, lowest first."""
    return np.linspace(config.fov[0], config.fov[1], config.beams)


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
    drift: list[_Drift]
    start_azimuth: list[float]
    t_start: list[float]
    heading: list[np.ndarray]
    pitch: list[np.ndarray]


_SETUP: _Setup | None = None  # set while a pool of forked workers scans


def scan(world: World, passes: list[Pass], config: SimulationConfig, workers: int | None = None) -> Returns:
    """Drive every pass and record the echoes of every firing.

    Firings are cast in batches; each batch draws its noise from its own seed
    (seed, pass, first column), so the scan is the same whatever ``workers`` is
    (forked processes sharing the Embree scene; default ``config.workers``).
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
    drifts, starts, t_starts, headings, pitches, tasks = [], [], [], [], [], []
    t_start = _GPS_START
    for pass_index, trajectory in enumerate(passes):
        pass_rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5CA2, pass_index]))
        drifts.append(_Drift(pass_rng, config.drift))
        starts.append(float(pass_rng.uniform(0, 2 * np.pi)))
        t_starts.append(t_start)
        headings.append(trajectory.heading())
        pitches.append(trajectory.pitch())
        duration = trajectory.length / config.speed
        total_columns = int(duration * column_rate)
        tasks += [(pass_index, c0, min(c0 + chunk_columns, total_columns))
                  for c0 in range(0, total_columns, chunk_columns)]
        t_start += duration + _PASS_GAP
    setup = _Setup(world, passes, config, shapes.normals(world.triangles).astype(np.float32),
                   REFLECTIVITY[world.material], POROUS[world.material], world.material == MATERIAL_ID["glass"],
                   np.cos(elevation).astype(np.float32), np.sin(elevation).astype(np.float32), azimuth_offset,
                   columns, column_rate, drifts, starts, t_starts, headings, pitches)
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
    """Echoes of the firings of columns c0..c1 of one pass."""
    config, world = setup.config, setup.world
    trajectory = setup.passes[pass_index]
    heading, pitch = setup.heading[pass_index], setup.pitch[pass_index]
    drift, t_start = setup.drift[pass_index], setup.t_start[pass_index]
    start_azimuth, azimuth_offset = setup.start_azimuth[pass_index], setup.azimuth_offset
    columns, column_rate = setup.columns, setup.column_rate
    cos_el, sin_el = setup.cos_el, setup.sin_el
    tri_normal, reflect, porous, glass = setup.tri_normal, setup.reflect, setup.porous, setup.glass
    scene = world.scene()
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, 0x5CA2, pass_index, c0]))
    out: dict[str, list[np.ndarray]] = {k: [] for k in (
        "xyz", "class_id", "intensity", "gps_time", "scan_angle", "beam", "rn", "nr", "pass", "range",
        "triangle")}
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
    detect_draw, split_draw, glass_draw, second_detect_draw, mixed_draw, mixed_at = draws[[0, 1, 2, 3, 5, 6]]
    speckle = np.exp(0.15 * (draws[4] - 0.5) * 3.464)  # unit-variance uniform, cheap speckle
    range_error = normal[2] * config.range_noise
    ca, sa = np.cos(az).astype(np.float32).ravel(), np.sin(az).astype(np.float32).ravel()
    ce = np.tile(cos_el, len(col))
    se = np.tile(sin_el, len(col))
    # Nominal beam in the vehicle frame, and its derivatives for the encoder jitter
    # (first order: the jitter is a few hundredths of a degree).
    dn = np.stack([ce * ca, ce * sa, se], axis=1)
    frame = np.stack([forward, left, up], axis=1).astype(np.float32)  # (C, 3 axes, 3)
    shape = (len(col), config.beams, 3)

    def to_world(d: np.ndarray) -> np.ndarray:
        # Per column: d_x forward + d_y left + d_z up (explicit products beat a batched einsum).
        d = d.reshape(shape)
        return (d[:, :, 0:1] * frame[:, None, 0, :] + d[:, :, 1:2] * frame[:, None, 1, :]
                + d[:, :, 2:3] * frame[:, None, 2, :]).reshape(-1, 3)

    d_nominal = to_world(dn)
    if jitter > 0:
        e_az, e_el = jitter * normal[0], jitter * normal[1]
        dt = np.stack([ce * ca - e_az * ce * sa - e_el * se * ca, ce * sa + e_az * ce * ca - e_el * se * sa,
                       se + e_el * ce], axis=1)
        d_true = to_world(dt)
    else:
        d_true = d_nominal
    o = np.repeat(origin.astype(np.float32), config.beams, axis=0)
    prim, dist = _cast(scene, o, d_true, np.full(n_rays, config.max_range))
    rays += n_rays
    # Window panes: most beams go through and echo from what lies behind.
    through = (prim >= 0) & (glass_draw < _GLASS_TRANSMISSION)
    if len(world):
        through &= glass[np.maximum(prim, 0)]
    if through.any():
        idx = np.flatnonzero(through)
        offset = dist[idx] + 0.02
        p2, d2 = _cast(scene, o[idx] + d_true[idx] * offset[:, None], d_true[idx],
                       config.max_range - offset)
        rays += len(idx)
        prim[idx] = p2
        dist[idx] = np.where(p2 >= 0, d2 + offset, np.inf)
    hit = (prim >= 0) & (dist >= config.min_range) & (dist <= config.max_range)
    cos_inc, rho = _optics(prim, d_true, tri_normal, reflect)
    power = rho * cos_inc * (20.0 / np.maximum(dist, 1.0)) ** 2
    hit &= detect_draw < _detection(power, config.detection_falloff)
    # Mixed pixels: where the footprint straddles an edge (the channel's next firing
    # sees a surface much nearer or farther), the sensor may report a range in between,
    # a point on no surface at all (truth unknown, triangle -1).
    mixed = np.zeros(n_rays, bool)
    if config.mixed_pixels > 0 and len(col) > 1:
        grid = np.where(hit, dist, np.nan).reshape(len(col), config.beams)
        following = np.vstack([grid[1:], grid[-1:]]).reshape(-1)
        gap = following - dist
        mixed = hit & np.isfinite(following) & (np.abs(gap) > _MIXED_MIN_GAP) & (mixed_draw < config.mixed_pixels)
        if mixed.any():
            # An edge, not an oblique wall: the neighbour's echo lies off this echo's surface.
            cand = np.flatnonzero(mixed)
            nb = np.minimum(cand + config.beams, n_rays - 1)
            here = o[cand] + d_true[cand] * dist[cand, None].astype(np.float32)
            there = o[nb] + d_true[nb] * dist[nb, None].astype(np.float32)
            off_plane = np.abs(((there - here) * tri_normal[prim[cand]]).sum(axis=1))
            mixed[cand[off_plane < _MIXED_MIN_GAP]] = False
        if mixed.any():
            dist = dist.copy()
            dist[mixed] += gap[mixed] * (0.15 + 0.7 * mixed_at[mixed])
    # Foliage: part of the footprint goes on and may echo a second time.
    second = hit & ~mixed & (split_draw < config.second_return_probability)
    if len(world):
        second &= porous[np.maximum(prim, 0)]
    idx = np.flatnonzero(second)
    sec_prim = np.full(len(idx), -1)
    sec_dist = np.zeros(len(idx))
    if len(idx):
        offset = dist[idx] + _MIN_ECHO_SEPARATION
        p2, d2 = _cast(scene, o[idx] + d_true[idx] * offset[:, None], d_true[idx],
                       np.maximum(config.max_range - offset, 1e-3))
        rays += len(idx)
        sec_dist = d2 + offset
        ok = p2 >= 0
        c2, r2 = _optics(p2, d_true[idx], tri_normal, reflect)
        pw2 = 0.5 * r2 * c2 * (20.0 / np.maximum(sec_dist, 1.0)) ** 2
        ok &= second_detect_draw[idx] < _detection(pw2, config.detection_falloff)
        sec_prim = np.where(ok, p2, -1)
    has_second = np.zeros(n_rays, bool)
    has_second[idx[sec_prim >= 0]] = True
    az = az.reshape(-1)
    ground_drift = drift(t)

    class_of = world.class_id
    drift32 = ground_drift.astype(np.float32)
    scan_angle_deg = np.degrees((az + np.pi) % (2 * np.pi) - np.pi).astype(np.float32)

    def record(sel, prim_sel, dist_sel, cos_sel, rho_sel, rn, nr, gain):
        measured = (dist_sel + range_error[sel]).astype(np.float32)
        column = sel // config.beams
        # Offsets from the sensor in float32 (tens of metres: micrometres), positions in float64.
        xyz = origin[column] + (d_nominal[sel] * measured[:, None] + drift32[column])
        inten = rho_sel * (0.25 + 0.75 * cos_sel) * np.exp(dist_sel * (-1 / 250.0)) * speckle[sel] * (40000 * gain)
        out["xyz"].append(xyz)
        out["class_id"].append(np.where(prim_sel >= 0, class_of[np.maximum(prim_sel, 0)], -1).astype(np.int16))
        out["intensity"].append(np.minimum(inten, 65535).astype(np.uint16))
        out["gps_time"].append(t_start + t[column])
        out["scan_angle"].append(scan_angle_deg[sel])
        out["beam"].append((sel % config.beams).astype(np.uint8))
        out["rn"].append(np.full(len(prim_sel), rn, np.uint8))
        out["nr"].append(nr)
        out["pass"].append(np.full(len(prim_sel), pass_index, np.uint16))
        out["range"].append(measured)
        out["triangle"].append(prim_sel.astype(np.int64))

    first = np.flatnonzero(hit)
    record(first, np.where(mixed[first], -1, prim[first]), dist[first], cos_inc[first],
           np.where(mixed[first], 0.5, 1.0) * rho[first], 1, np.where(has_second[first], 2, 1).astype(np.uint8), 1.0)
    keep2 = sec_prim >= 0
    if keep2.any():
        sel = idx[keep2]
        c2, r2 = _optics(sec_prim[keep2], d_true[sel], tri_normal, reflect)
        record(sel, sec_prim[keep2], sec_dist[keep2], c2, r2, 2, np.full(len(sel), 2, np.uint8), 0.6)
    # In time order within the batch (second returns were appended after the first ones);
    # batches follow each other in time, so the whole scan is ordered without a global sort.
    merged = {k: np.concatenate(v) if len(v) > 1 else v[0] for k, v in out.items() if v}
    if merged:
        order = np.argsort(merged["gps_time"], kind="stable")
        out = {k: [v[order]] for k, v in merged.items()}
    return out, rays


def _cast(scene, origins: np.ndarray, directions: np.ndarray, max_dist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First hit (triangle index or -1) and distance of each ray."""
    if not len(origins):
        return np.zeros(0, np.int64), np.zeros(0)
    result = scene.run(np.ascontiguousarray(origins, np.float32), np.ascontiguousarray(directions, np.float32),
                       dists=np.ascontiguousarray(max_dist, np.float32), output=1)
    return result["primID"].astype(np.int64), result["tfar"].astype(np.float64)


def _optics(prim: np.ndarray, direction: np.ndarray, normal: np.ndarray,
            reflect: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|cos incidence| and reflectivity of each hit (zeros for misses)."""
    ok = prim >= 0
    safe = np.where(ok, prim, 0)
    if not len(normal):
        return np.zeros(len(prim)), np.zeros(len(prim))
    n = normal[safe]
    cos_inc = np.abs(n[:, 0] * direction[:, 0] + n[:, 1] * direction[:, 1] + n[:, 2] * direction[:, 2])
    return np.where(ok, cos_inc, 0.0), np.where(ok, reflect[safe], 0.0)


def _detection(power: np.ndarray, falloff: float) -> np.ndarray:
    """Probability that an echo of this relative power is detected."""
    if falloff <= 0:
        return np.ones_like(power)
    return 1.0 - np.exp(-power / falloff)
