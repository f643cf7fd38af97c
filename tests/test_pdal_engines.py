"""Engine dispatch: real PDAL (Python binding, then the pdal command) vs native.

Neither PDAL exists here, so both are mocked; the mocks check what hdgis hands
to PDAL (resolved JSON with overrides) and how PDAL's answers are read back.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from hdgis.errors import OutputError, PipelineError
from hdgis.lasio import PointCloud, write_cloud
from hdgis.pdal import engines, run_pipeline


@pytest.fixture
def small_las(tmp_path: Path) -> Path:
    xyz = np.random.default_rng(0).uniform(0, 10, (100, 3))
    return write_cloud(tmp_path / "small.las", PointCloud(xyz, {"classification": np.full(100, 2, np.uint8)}))


class FakePipeline:
    """Stands in for pdal.Pipeline: records the JSON, returns one structured array."""

    seen: list[dict] = []

    def __init__(self, text: str) -> None:
        FakePipeline.seen.append(json.loads(text))
        self.arrays: list[np.ndarray] = []
        self.metadata = {"metadata": {"filters.icp": {"composed": "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1"}}}
        self.srswkt2 = ""

    def execute(self) -> int:
        array = np.zeros(3, dtype=[("X", "f8"), ("Y", "f8"), ("Z", "f8"), ("Classification", "u1"),
                                   ("NormalX", "f8")])
        array["X"] = [1, 2, 3]
        array["Classification"] = [2, 6, 11]
        self.arrays = [array]
        return 3


class FakePdalModule:
    Pipeline = FakePipeline


def test_auto_uses_the_python_binding_with_overrides_resolved(monkeypatch, small_las):
    FakePipeline.seen.clear()
    monkeypatch.setattr(engines, "_import_pdal", lambda: FakePdalModule)
    monkeypatch.setattr(engines, "_pdal_command", lambda: None)
    result = run_pipeline(["in.las", {"type": "filters.decimation"}], {"readers.las.filename": str(small_las)})
    assert result.engine == "pdal-python"
    sent = FakePipeline.seen[-1]["pipeline"]
    assert sent[0] == {"filename": str(small_las), "type": "readers.las", "tag": "readers_las1"}
    assert sent[1]["inputs"] == ["readers_las1"]
    cloud = result.views[0]
    assert cloud.dims["classification"].tolist() == [2, 6, 11] and "NormalX" in cloud.dims
    assert cloud.xyz[:, 0].tolist() == [1, 2, 3]
    assert result.stage("filters.icp")["composed"].startswith("1 0 0 0")


def test_cli_engine_when_only_the_command_exists(monkeypatch, tmp_path, small_las):
    monkeypatch.setattr(engines, "_import_pdal", lambda: None)
    monkeypatch.setattr(engines, "_pdal_command", lambda: "/usr/bin/pdal")
    out = tmp_path / "out.las"
    calls = []

    def fake_run(argv, **kwargs):
        calls.append(argv)
        spec = json.loads(Path(argv[2]).read_text())
        assert argv[:2] == ["/usr/bin/pdal", "pipeline"] and argv[3] == "--metadata"
        write_cloud(spec["pipeline"][-1]["filename"], PointCloud(np.zeros((4, 3))))
        Path(argv[4]).write_text(json.dumps({"stages": {"writers.las": {"filename": [str(out)]}}}))
        return subprocess.CompletedProcess(argv, 0, "", "")

    monkeypatch.setattr(engines.subprocess, "run", fake_run)
    result = run_pipeline([str(small_las), str(out)])
    assert result.engine == "pdal-cli" and len(calls) == 1
    assert len(result.views) == 1 and len(result.views[0]) == 4
    assert result.metadata["writers.las"]["filename"] == [str(out)]

    def failing(argv, **kwargs):
        return subprocess.CompletedProcess(argv, 1, "", "PDAL: filters.icp: bad thing\n")

    monkeypatch.setattr(engines.subprocess, "run", failing)
    with pytest.raises(PipelineError, match="pdal pipeline failed .*bad thing"):
        run_pipeline([str(small_las), str(tmp_path / "other.las")])


def test_forced_engines_and_hdgis_only_options(monkeypatch, small_las, tmp_path):
    monkeypatch.setattr(engines, "_import_pdal", lambda: None)
    monkeypatch.setattr(engines, "_pdal_command", lambda: None)
    with pytest.raises(PipelineError, match="PDAL is not installed"):
        run_pipeline([str(small_las)], engine="pdal")
    assert run_pipeline([str(small_las)]).engine == "native"
    with pytest.raises(PipelineError, match="engine must be one of"):
        run_pipeline([str(small_las)], engine="gdal")
    # With PDAL present, a pipeline using an hdgis-only option still runs natively under auto...
    FakePipeline.seen.clear()
    monkeypatch.setattr(engines, "_import_pdal", lambda: FakePdalModule)
    spec = [str(small_las), {"type": "filters.neighborclassifier", "k": 1, "hdgis_max_distance": 1}]
    assert run_pipeline(spec).engine == "native" and not FakePipeline.seen
    # ...and is refused when PDAL is forced.
    with pytest.raises(PipelineError, match="hdgis_max_distance exist only in hdgis"):
        run_pipeline(spec, engine="pdal")
    assert run_pipeline([str(small_las)], engine="native").engine == "native"


def test_pdal_path_still_refuses_to_destroy_outputs(monkeypatch, small_las, tmp_path):
    monkeypatch.setattr(engines, "_import_pdal", lambda: FakePdalModule)
    out = tmp_path / "exists.las"
    out.write_bytes(b"keep")
    with pytest.raises(OutputError, match="exists"):
        run_pipeline([str(small_las), str(out)])
    assert out.read_bytes() == b"keep"


def test_pdal_error_is_a_pipeline_error(monkeypatch, small_las):
    class Broken(FakePipeline):
        def execute(self) -> int:
            raise RuntimeError("Unable to open stream for 'x.las'")

    class Module:
        Pipeline = Broken

    monkeypatch.setattr(engines, "_import_pdal", lambda: Module)
    with pytest.raises(PipelineError, match="PDAL: Unable to open stream"):
        run_pipeline([str(small_las)])


@pytest.mark.skipif(engines.pdal_engine() is None, reason="real PDAL is not installed")
def test_real_pdal_and_native_agree(tmp_path, small_las):  # pragma: no cover - needs PDAL
    spec = [str(small_las), {"type": "filters.voxelcenternearestneighbor", "cell": 2.0},
            {"type": "filters.assign", "value": "Classification = 6 WHERE Z > 5"}]
    real, native = run_pipeline(spec, engine="pdal"), run_pipeline(spec, engine="native")
    assert real.engine.startswith("pdal") and native.engine == "native"
    if real.views:
        np.testing.assert_allclose(real.views[0].xyz, native.views[0].xyz)
        np.testing.assert_array_equal(real.views[0].dims["classification"], native.views[0].dims["classification"])
