"""The survey's timeline: the echoes it records, when each pass runs, its trajectory error.

:func:`hdgis.simulate.scanner.scan` fires the beams; this module says when (GPS time of
each pass), with what drift, and how its echoes are laid out afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from hdgis.simulate.config import SimulationConfig
from hdgis.simulate.trajectory import Pass

_GPS_START = 302_400.0  # s of GPS week: Monday noon, where the survey begins
_PASS_GAP = 30.0  # s between two passes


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

    def take(self, index: np.ndarray) -> Returns:
        """These echoes in the order (or the subset) ``index`` gives."""
        arrays = {f.name: getattr(self, f.name)[index] for f in fields(self) if f.name != "rays"}
        return Returns(**arrays, rays=self.rays)


def frame_order(returns: Returns, rotation_rate: float) -> np.ndarray:
    """The permutation that lays the echoes out frame by frame, ring by ring.

    A frame is one revolution's worth of firings (1 / ``rotation_rate`` s) of one
    pass; within it the echoes of channel 0 come first, in firing order, then those
    of channel 1, and so on: the layout of a sensor driver's organised frames. Points
    that follow each other are then neighbours along a scan line, which LAZ's
    predictive coder stores in about 20 % fewer bytes than the firing order, where
    consecutive echoes come from channels metres apart.
    """
    frame = np.floor((returns.gps_time - returns.gps_time.min()) * rotation_rate).astype(np.int64)
    return np.lexsort((returns.gps_time, returns.beam, frame, returns.pass_id))


class Drift:
    """The pass's trajectory error: a few slow sinusoids per axis, m (time in s)."""

    def __init__(self, rng: np.random.Generator, amplitude: float) -> None:
        self.period = rng.uniform(20.0, 120.0, (3, 3))
        self.phase = rng.uniform(0, 2 * np.pi, (3, 3))
        self.amplitude = amplitude / np.sqrt(1.5) * np.array([1.0, 1.0, 0.5])

    def __call__(self, t: np.ndarray) -> np.ndarray:
        arg = 2 * np.pi * t[:, None, None] / self.period + self.phase
        return np.sin(arg).sum(axis=2) * self.amplitude / np.sqrt(3)


def pass_generator(seed: int, pass_index: int) -> np.random.Generator:
    """The pass's own draws: its trajectory error first, then its start azimuth."""
    return np.random.default_rng(np.random.SeedSequence([seed, 0x5CA2, pass_index]))


def pass_start_times(passes: list[Pass], config: SimulationConfig) -> list[float]:
    """GPS time at which each pass begins (passes follow each other with a pause)."""
    starts, t = [], _GPS_START
    for trajectory in passes:
        starts.append(t)
        t += trajectory.length / config.speed + _PASS_GAP
    return starts


def trajectory_drift(passes: list[Pass], config: SimulationConfig, pass_id: np.ndarray,
                     gps_time: np.ndarray) -> np.ndarray:
    """The trajectory error :func:`~hdgis.simulate.scanner.scan` added to echoes of the given passes and times, (N, 3) m."""
    out = np.zeros((len(gps_time), 3))
    starts = pass_start_times(passes, config)
    for k in np.unique(pass_id):
        here = pass_id == k
        out[here] = Drift(pass_generator(config.seed, int(k)), config.drift)(gps_time[here] - starts[k])
    return out


def beam_elevations(config: SimulationConfig) -> np.ndarray:
    """Nominal elevation of each channel, degrees, lowest first."""
    return np.linspace(config.fov[0], config.fov[1], config.beams)
