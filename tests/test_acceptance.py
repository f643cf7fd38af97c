"""Registration judged against an error it had no part in defining, on a drift-free scan.

The sidecar's composite "known error" adds to the drawn misregistration the rigid part of
the simulated drift, fitted along surface normals and paint outlines: the registration's
own observation model. On a scan simulated without drift the drawn misregistration is the
whole error, so the registration is gated on it alone (bench/annotate_acceptance.py does
the same on the whole sample town and on a drift-free variant of each shared map).
"""

from __future__ import annotations

import numpy as np
import pytest

from hdgis.annotate import AnnotateConfig, annotate
from hdgis.register import apply_transform, rotation_angle_deg
from hdgis.simulate import SimulationConfig, run_simulation

from conftest import SAMPLE_DATA

#: A short drive through the sample town with a perfect map and trajectory: no trajectory
#: or road-height drift, no object offsets, no roughness; the default misregistration.
DRIFT_FREE = SimulationConfig(seed=0, lanes="right", beams=16, max_length=120.0, drift=0.0, ground_drift=0.0,
                              map_error=0.0, roughness=0.0)


@pytest.mark.slow
def test_drift_free_scan_registers_to_the_drawn_misregistration():
    town = SAMPLE_DATA / "town.xodr"
    sim = run_simulation(town, DRIFT_FREE)
    drawn = np.asarray(sim.transform_info["misregistration"]["matrix"])
    # no drift: the composite known error is the drawn misregistration, nothing fitted
    np.testing.assert_allclose(sim.transform, drawn, rtol=0, atol=1e-12)
    assert np.linalg.norm(drawn[:3, 3] - np.asarray(sim.transform_info["pivot"])
                          + drawn[:3, :3] @ np.asarray(sim.transform_info["pivot"])) > 1.0  # metres to recover

    reg = annotate(town, sim.cloud, AnnotateConfig(progress=False)).registration
    scan = sim.cloud.xyz
    true_points = apply_transform(scan, np.linalg.inv(drawn))
    error = np.linalg.norm(apply_transform(true_points, reg.transform) - scan, axis=1).mean()
    rotation = rotation_angle_deg(reg.transform[:3, :3].T @ drawn[:3, :3])
    assert error <= 0.02, f"mean error {error * 100:.2f} cm against the drawn misregistration"
    assert rotation <= 0.01, f"rotation error {rotation:.4f} deg"
    assert reg.plane_rmse <= 1.2 * DRIFT_FREE.range_noise, f"point-to-plane RMSE {reg.plane_rmse:.4f} m"
