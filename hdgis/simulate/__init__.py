"""Simulated mobile-mapping LiDAR scans of an HD map, with known truth.

>>> from hdgis.simulate import SimulationConfig
>>> SimulationConfig().beams, SimulationConfig().misregistration
(32, (1.5, 1.0))

``simulate(map, config)`` builds the map made real (:mod:`.world`), drives a
spinning multi-beam scanner along the driving lanes (:mod:`.trajectory`,
:mod:`.scanner`, Embree ray casting; intensity after :mod:`.intensity`) and displaces the scan by a known rigid
georeferencing error (:mod:`.georef`).
"""

from __future__ import annotations

from hdgis.simulate.config import SimulationConfig
from hdgis.simulate.core import Simulation, run_simulation, simulate, write_scan
from hdgis.simulate.georef import read_transform, transform_path
from hdgis.simulate.intensity import INTENSITY_MODELS, IntensityModel, intensity_model

__all__ = ["SimulationConfig", "Simulation", "simulate", "run_simulation", "write_scan",
           "read_transform", "transform_path", "IntensityModel", "INTENSITY_MODELS", "intensity_model"]
