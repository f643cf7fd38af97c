"""The native executor against real PDAL 2.10.2 outputs (../shared/reference/pdal).

The reference pipelines run unchanged; only filenames are overridden (inputs
from the reference folder, outputs to tmp), exactly as ``pdal pipeline`` takes
them on its command line.
"""

from __future__ import annotations

import json

import laspy
import numpy as np
import pytest

from hdgis.pdal import parse_matrix, run_pipeline
from hdgis.register import rotation_angle_deg

from conftest import REFERENCE_PDAL as REF

pytestmark = pytest.mark.skipif(not (REF / "icp.metadata.json").is_file(), reason=f"{REF} is absent")


def _xyz(las) -> np.ndarray:
    return np.column_stack([np.asarray(las.X), np.asarray(las.Y), np.asarray(las.Z)])


def test_decimate_gives_pdals_points_in_pdals_order(tmp_path):
    out = tmp_path / "decimated.las"
    result = run_pipeline(REF / "decimate.json", {"readers.las.filename": str(REF / "scene_fixed.las"),
                                                  "writers.las.filename": str(out)}, engine="native")
    ours, pdal = laspy.read(out), laspy.read(REF / "decimated.las")
    assert len(result.views[0]) == len(ours.points) == len(pdal.points) == 15714
    # forward: all keeps PDAL's scale/offset, so stored integers compare exactly.
    np.testing.assert_array_equal(ours.header.scales, pdal.header.scales)
    np.testing.assert_array_equal(ours.header.offsets, pdal.header.offsets)
    np.testing.assert_array_equal(_xyz(ours), _xyz(pdal))
    np.testing.assert_array_equal(np.asarray(ours.gps_time), np.asarray(pdal.gps_time))
    assert result.metadata["readers.las"]["count"] == 218630
    assert result.metadata["writers.las"] == {"filename": [str(out)]}


def test_icp_reproduces_pdals_transform_and_stopping(tmp_path):
    out = tmp_path / "moved.las"
    result = run_pipeline(REF / "icp.json", {"stage.fixed.filename": str(REF / "scene_fixed.las"),
                                             "stage.moving.filename": str(REF / "scene_moving.las"),
                                             "writers.las.filename": str(out)}, engine="native")
    ours = result.stage("filters.icp")
    pdal = json.loads((REF / "icp.metadata.json").read_text())["stages"]["filters.icp"]
    composed, reference = parse_matrix(ours["composed"]), parse_matrix(pdal["composed"])
    # The README's claim: the same matrix within 3e-8 m. Measured: rotation entries 5e-15
    # apart, the translation column (metres, at coordinates of ~6e6 m, where PDAL's
    # printed digits end) 2.8e-8 m, every moved point 1.9e-9 m.
    relative = composed[:3, :3].T @ reference[:3, :3]
    assert rotation_angle_deg(relative) < 1e-12
    assert np.abs(composed[:3, :3] - reference[:3, :3]).max() < 1e-13
    assert np.abs(composed[:3, 3] - reference[:3, 3]).max() < 3e-8
    moving = laspy.read(REF / "scene_moving.las")
    xyz = np.column_stack([moving.x, moving.y, moving.z])
    ours_moved = xyz @ composed[:3, :3].T + composed[:3, 3]
    pdal_moved = xyz @ reference[:3, :3].T + reference[:3, 3]
    assert np.abs(ours_moved - pdal_moved).max() < 3e-8
    np.testing.assert_allclose(parse_matrix(ours["centroid"]), parse_matrix(pdal["centroid"]), rtol=0, atol=1e-6)
    assert ours["converged"] is pdal["converged"] is True
    assert ours["fitness"] == pytest.approx(pdal["fitness"], rel=1e-6)  # a mean distance in m, as PDAL 2.10
    # PDAL stopped near, not at, the truth; so do we, the same way.
    truth = np.linalg.inv(np.array(json.loads((REF / "truth_transform.json").read_text())["moving_from_candidates"]))
    truth_moved = xyz @ truth[:3, :3].T + truth[:3, 3]
    assert 1e-4 < np.abs(ours_moved - truth_moved).max() < 0.05
    np.testing.assert_array_equal(_xyz(laspy.read(out)), _xyz(laspy.read(REF / "moved.las")))


def test_join_gives_pdals_labels_point_by_point(tmp_path):
    out = tmp_path / "joined.las"
    run_pipeline(REF / "join.json", {"readers.las.filename": str(REF / "scene_fixed.las"),
                                     "filters.neighborclassifier.candidate": str(REF / "scene_candidates.las"),
                                     "writers.las.filename": str(out)}, engine="native")
    ours, pdal = laspy.read(out), laspy.read(REF / "joined.las")
    np.testing.assert_array_equal(_xyz(ours), _xyz(pdal))
    ours_classes, pdal_classes = np.asarray(ours.classification), np.asarray(pdal.classification)
    assert set(np.unique(pdal_classes)) >= {5, 6, 11, 64, 65}
    np.testing.assert_array_equal(ours_classes, pdal_classes)


def test_reader_metadata_and_header_are_pdals(tmp_path):
    """Every readers.las key and value PDAL 2.10.2 wrote, srs.* included; the WKT bit PDAL sets."""
    out = tmp_path / "decimated.las"
    result = run_pipeline(REF / "decimate.json", {"readers.las.filename": str(REF / "scene_fixed.las"),
                                                  "writers.las.filename": str(out)}, engine="native")
    pdal = json.loads((REF / "decimate.metadata.json").read_text())["stages"]
    assert result.metadata["readers.las"] == pdal["readers.las"]
    assert set(result.metadata) == set(pdal)
    # PDAL sets LAS 1.4's WKT bit in what it writes, though it forwards the input's encoding 0
    assert laspy.read(out).header.global_encoding.value == laspy.read(REF / "decimated.las").header.global_encoding.value == 16
