"""``hdgis pipeline run|validate|stages`` and the shipped pipelines/ files."""

from __future__ import annotations

import json
from pathlib import Path

import laspy
import numpy as np
import pytest
from click.testing import CliRunner

from hdgis.cli.main import cli
from hdgis.lasio import PointCloud, write_cloud
from hdgis.pdal import engines, validate_pipeline

REPO = Path(__file__).resolve().parents[1]
PIPELINES = REPO / "pipelines"


@pytest.fixture(autouse=True)
def no_real_pdal(monkeypatch):
    """These tests exercise the native executor even where PDAL happens to exist."""
    monkeypatch.setattr(engines, "_import_pdal", lambda: None)
    monkeypatch.setattr(engines, "_pdal_command", lambda: None)


def _street(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    ground = np.column_stack([rng.uniform(0, 40, n), rng.uniform(0, 12, n), rng.normal(0, 0.01, n)])
    facade = np.column_stack([rng.uniform(0, 40, n // 2), np.full(n // 2, 12.0), rng.uniform(0, 9, n // 2)])
    gable = np.column_stack([np.full(n // 3, 0.0), rng.uniform(0, 12, n // 3), rng.uniform(0, 7, n // 3)])
    poles = np.vstack([np.column_stack([x + 0.1 * np.cos(t), 6 + 0.1 * np.sin(t), rng.uniform(0, 5, len(t))])
                       for x in (10.0, 25.0) for t in [rng.uniform(0, 2 * np.pi, n // 20)]])
    return np.vstack([ground, facade, gable, poles]) + [500000.0, 5500000.0, 30.0]


@pytest.fixture
def scan_and_synthetic(tmp_path: Path) -> tuple[Path, Path]:
    scan = _street(6000, 0)
    synthetic = _street(2500, 1)
    labels = np.select([synthetic[:, 2] < 30.05, synthetic[:, 1] > 11.9, synthetic[:, 0] < 500000.1], [11, 6, 6], 64)
    a = np.radians(0.5)
    rotation = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    centre = synthetic.mean(0)
    moved = (synthetic - centre) @ rotation.T + centre + [0.25, -0.15, 0.05]
    write_cloud(tmp_path / "scan.las", PointCloud(scan, {"classification": np.zeros(len(scan), np.uint8)}))
    write_cloud(tmp_path / "synthetic.las", PointCloud(moved, {"classification": labels.astype(np.uint8),
                                                               "class_id": labels.astype(np.int16)}))
    return tmp_path / "scan.las", tmp_path / "synthetic.las"


def test_shipped_pipelines_are_plain_pdal(scan_and_synthetic, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("decimate", "icp", "join", "annotate"):
        spec = json.loads((PIPELINES / f"{name}.json").read_text())
        stages = spec["pipeline"]
        assert all(s["type"].startswith(("readers.", "filters.", "writers.")) for s in stages)
        assert not any(k.startswith("hdgis") for s in stages for k in s)
    (tmp_path / "scan_decimated.las").write_bytes((tmp_path / "scan.las").read_bytes())
    (tmp_path / "synthetic_registered.las").write_bytes((tmp_path / "synthetic.las").read_bytes())
    for name in ("decimate", "icp", "join"):
        assert validate_pipeline(PIPELINES / f"{name}.json", overwrite=True)
    assert "## annotate.json" in (PIPELINES / "README.md").read_text()


def test_cli_runs_the_chain_file_by_file(scan_and_synthetic, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    result = runner.invoke(cli, ["pipeline", "run", str(PIPELINES / "decimate.json"),
                                 "--readers.las.filename=scan.las"])
    assert result.exit_code == 0, result.output
    assert "[native]" in result.output and Path("scan_decimated.las").exists()
    result = runner.invoke(cli, ["pipeline", "run", str(PIPELINES / "icp.json"), "--metadata", "icp.json",
                                 "--stage.moving.filename", "synthetic.las"])
    assert result.exit_code == 0, result.output
    assert "converged true" in result.output
    metadata = json.loads(Path("icp.json").read_text())
    assert set(metadata["stages"]["filters.icp"]) == {"transform", "composed", "centroid", "converged", "fitness"}
    registered = laspy.read("synthetic_registered.las")
    assert "class_id" in registered.point_format.extra_dimension_names
    result = runner.invoke(cli, ["pipeline", "run", str(PIPELINES / "join.json")])
    assert result.exit_code == 0, result.output
    labelled = laspy.read("scan_labelled.las")
    classes = np.asarray(labelled.classification)
    ground = np.asarray(labelled.z) < 30.03
    assert (classes[ground] == 11).mean() > 0.97
    facade = (np.asarray(labelled.y) - 5500000.0 > 11.99) & (np.asarray(labelled.z) > 30.2)
    assert (classes[facade] == 6).mean() > 0.95
    # Running again refuses to replace the outputs...
    again = runner.invoke(cli, ["pipeline", "run", str(PIPELINES / "join.json")])
    assert again.exit_code == 2 and "exists; pass --overwrite" in again.output
    assert runner.invoke(cli, ["pipeline", "run", str(PIPELINES / "join.json"), "--overwrite"]).exit_code == 0


def test_annotate_pipeline_runs_as_one(scan_and_synthetic, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    check = runner.invoke(cli, ["pipeline", "validate", str(PIPELINES / "annotate.json")])
    assert check.exit_code == 0, check.output
    assert "joined: filters.neighborclassifier <- cleared" in check.output
    result = runner.invoke(cli, ["pipeline", "run", str(PIPELINES / "annotate.json"),
                                 "--stage.moving.filename=synthetic.las"])
    assert result.exit_code == 0, result.output
    labelled = laspy.read("scan_labelled.las")
    assert len(labelled.points) == len(laspy.read("scan.las").points)
    classes = np.asarray(labelled.classification)
    assert (classes[np.asarray(labelled.z) < 30.03] == 11).mean() > 0.97


def test_cli_errors_are_one_line_with_exit_code(tmp_path):
    runner = CliRunner()
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps([str(tmp_path / "in.las"), {"type": "filters.outlier"}]))
    result = runner.invoke(cli, ["pipeline", "run", str(bad)])
    assert result.exit_code == 2 and "hdgis: error:" in result.output and "filters.outlier" in result.output
    assert "Traceback" not in result.output
    result = runner.invoke(cli, ["pipeline", "run", str(tmp_path / "none.json")])
    assert result.exit_code == 2 and "no such pipeline file" in result.output
    result = runner.invoke(cli, ["pipeline", "run", str(bad), "stray"])
    assert result.exit_code == 2 and "unexpected argument 'stray'" in result.output


def test_cli_stages_lists_native_stages_and_options():
    result = CliRunner().invoke(cli, ["pipeline", "stages"])
    assert result.exit_code == 0
    for text in ("filters.icp", "max_dist", "filters.neighborclassifier", "hdgis_max_distance", "[hdgis only]",
                 "writers.las", "extra_dims"):
        assert text in result.output
    listing = json.loads(CliRunner().invoke(cli, ["pipeline", "stages", "--json"]).output)
    assert listing["filters.icp"]["options"]["rt"]["default"] == "0.99999"
    assert listing["filters.voxeldownsize"]["options"]["cell"]["default"] == "0.001"


def test_run_reads_the_pipeline_from_stdin_and_writes_metadata_to_stdout(tmp_path):
    """``-`` as PDAL's --stdin, and ``--metadata -``: stdout holds the metadata JSON alone."""
    source = write_cloud(tmp_path / "in.las", PointCloud(_street(300, 1)))
    out = tmp_path / "out.las"
    spec = json.dumps([str(source), {"type": "filters.decimation", "step": 2}, str(out)])
    result = CliRunner().invoke(cli, ["pipeline", "run", "-", "--metadata", "-"], input=spec)
    assert result.exit_code == 0, result.output
    metadata = json.loads(result.stdout)
    assert metadata["stages"]["readers.las"]["count"] == len(laspy.read(source).points)
    assert len(laspy.read(out).points) == (metadata["stages"]["readers.las"]["count"] + 1) // 2
    assert "view(s)" in result.stderr and not Path("-").exists()
    checked = CliRunner().invoke(cli, ["pipeline", "validate", "-", "--overwrite"], input=spec)
    assert checked.exit_code == 0 and "valid (3 stages)" in checked.output
    junk = CliRunner().invoke(cli, ["pipeline", "run", "-"], input="not json")
    assert junk.exit_code == 2 and "<stdin>: expected a JSON pipeline" in junk.output
