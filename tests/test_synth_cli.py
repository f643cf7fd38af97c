"""`hdgis synth`, the LAS it writes, and real map input."""

from __future__ import annotations

import os
from pathlib import Path

import laspy
import numpy as np
import pyogrio
import pytest
from click.testing import CliRunner

from hdgis.catalog import load_catalog
from hdgis.cli.main import cli
from hdgis.lasio import read_cloud, write_cloud
from hdgis.mapio import read_layers
from hdgis.synth import LAYER_CODES, SynthConfig, sample, synthesize
from synth_helpers import small_map

from conftest import REFERENCE_XODR, SAMPLE_DATA, as_unprivileged

PARKING = REFERENCE_XODR / "esmini__parking_demo.gpkg"


@pytest.fixture
def map_gpkg(tmp_path):
    path = tmp_path / "map.gpkg"
    for name, gdf in small_map().items():
        pyogrio.write_dataframe(gdf, path, layer=name)
    return path


def test_written_las_reads_back_identically(tmp_path):
    catalog = load_catalog()
    cloud = sample(small_map(), SynthConfig(density=20.0)).cloud
    cloud.xyz += [500_000.0, 5_700_000.0, 50.0]
    path = write_cloud(tmp_path / "s.laz", cloud, class_table=catalog.lookup_table())
    back = read_cloud(path)
    np.testing.assert_allclose(back.xyz, cloud.xyz, atol=0.0005 + 1e-9)  # 1 mm LAS scale
    for name in ("classification", "class_id", "feature_id", "layer_id"):
        assert back.dims[name].dtype == cloud.dims[name].dtype, name
        np.testing.assert_array_equal(back.dims[name], cloud.dims[name])
    assert back.crs == cloud.crs
    las = laspy.read(path)
    assert las.header.point_format.id == 6 and str(las.header.version) == "1.4"
    lookup = [v for v in las.header.vlrs if isinstance(v, laspy.vlrs.known.ClassificationLookupVlr)]
    assert lookup and lookup[0][11] == "driving"


def test_cli_writes_the_cloud_and_prints_the_summary(map_gpkg, tmp_path):
    out = tmp_path / "synth.laz"
    result = CliRunner().invoke(cli, ["synth", str(map_gpkg), "-o", str(out), "--density", "20",
                                      "--volume-density", "10", "--seed", "1"])
    assert result.exit_code == 0, result.output
    assert "roadmark" in result.output and "tree" in result.output and "total" in result.output
    cloud = read_cloud(out)
    expected = synthesize(map_gpkg, SynthConfig(density=20.0, volume_density=10.0, seed=1))
    assert len(cloud) == len(expected)
    np.testing.assert_array_equal(cloud.dims["class_id"], expected.dims["class_id"])
    assert f"{len(cloud):,} points" in result.output


def test_cli_refuses_density_zero_and_writes_nothing(map_gpkg, tmp_path):
    out = tmp_path / "synth.laz"
    result = CliRunner().invoke(cli, ["synth", str(map_gpkg), "-o", str(out), "--density", "0"])
    assert result.exit_code == 2
    assert "density" in result.output and "Traceback" not in result.output
    assert os.listdir(tmp_path) == ["map.gpkg"]


def test_cli_keeps_an_existing_output_without_overwrite(map_gpkg, tmp_path):
    out = tmp_path / "synth.laz"
    out.write_bytes(b"precious")
    result = CliRunner().invoke(cli, ["synth", str(map_gpkg), "-o", str(out), "--density", "5"])
    assert result.exit_code == 1 and "--overwrite" in result.output
    assert out.read_bytes() == b"precious"
    assert sorted(os.listdir(tmp_path)) == ["map.gpkg", "synth.laz"]
    result = CliRunner().invoke(cli, ["synth", str(map_gpkg), "-o", str(out), "--density", "5",
                                      "--overwrite"])
    assert result.exit_code == 0 and len(read_cloud(out)) > 0


def test_cli_missing_folder_leaves_nothing(map_gpkg, tmp_path):
    missing = tmp_path / "no" / "such" / "synth.laz"
    result = CliRunner().invoke(cli, ["synth", str(map_gpkg), "-o", str(missing)])
    assert result.exit_code == 1 and "does not exist" in result.output


@pytest.mark.permissions
def test_cli_unwritable_folder_leaves_nothing(map_gpkg, tmp_path):
    """As nobody (root may write anywhere): a folder it cannot write is refused, exit 1."""
    import shutil
    import tempfile

    # a folder nobody can reach, holding the map and a folder nobody may not write in
    # (pytest's tmp_path is root's alone)
    shared = Path(tempfile.mkdtemp(prefix="hdgis-permissions-"))
    try:
        shared.chmod(0o755)
        source = Path(shutil.copy(map_gpkg, shared / "map.gpkg"))
        source.chmod(0o644)
        locked = shared / "locked"
        locked.mkdir(mode=0o555)
        locked.chmod(0o555)
        args = ["synth", str(source), "-o", str(locked / "s.laz")]
        warm = CliRunner().invoke(cli, ["synth", str(source), "-o", str(tmp_path / "warm.laz")])
        assert warm.exit_code == 0, warm.output  # every module the command needs is loaded now

        def attempt() -> dict:
            result = CliRunner().invoke(cli, args)
            return {"writable": os.access(locked, os.W_OK), "exit_code": result.exit_code,
                    "output": result.output, "left": os.listdir(locked)}

        seen = as_unprivileged(attempt)
        assert seen["writable"] is False
        assert seen["exit_code"] == 1 and "not writable" in seen["output"], seen["output"]
        assert seen["left"] == []
    finally:
        shutil.rmtree(shared)


def test_cli_missing_map_is_an_input_error(tmp_path):
    result = CliRunner().invoke(cli, ["synth", str(tmp_path / "none.gpkg"), "-o", str(tmp_path / "s.laz")])
    assert result.exit_code == 2 and "no such file" in result.output
    assert os.listdir(tmp_path) == []


@pytest.mark.skipif(not PARKING.exists(), reason="reference GPKG absent")
@pytest.mark.filterwarnings("ignore::hdgis.errors.HdgisWarning")
def test_reference_gpkg_marks_win_and_counts_hold():
    import shapely

    layers = read_layers(PARKING)
    result = sample(layers, SynthConfig(density=10.0, volume_density=5.0))
    cloud, summary = result.cloud, result.summary
    catalog = load_catalog()
    assert summary.layers["Lane"].degenerate > 0  # the driver's slivers
    for name, st in summary.layers.items():
        expected = 10.0 * st.area + (5.0 * st.volume if st.volume else 0)
        got = st.points + st.overlay_removed
        assert abs(got - expected) <= 0.01 * expected + 2, name
    marks = shapely.union_all(shapely.get_parts(layers["RoadMark"].geometry.values))
    inside = shapely.contains_xy(shapely.buffer(marks, -1e-3), cloud.xyz[:, 0], cloud.xyz[:, 1])
    lane = cloud.dims["layer_id"] == LAYER_CODES["Lane"]
    assert inside.sum() > 0 and not (lane & inside).any()
    names = {catalog.by_id[i].name for i in np.unique(cloud.dims["class_id"]).tolist()}
    assert {"driving", "roadmark", "tree", "parking", "crosswalk"} <= names


@pytest.mark.skipif(not (SAMPLE_DATA / "town.xodr").exists(), reason="sample_data/town.xodr absent")
@pytest.mark.filterwarnings("ignore::hdgis.errors.HdgisWarning")
def test_sample_town_from_opendrive():
    cloud = synthesize(SAMPLE_DATA / "town.xodr", SynthConfig(density=2.0, volume_density=1.0))
    names = {load_catalog().by_id[i].name for i in np.unique(cloud.dims["class_id"]).tolist()}
    assert {"driving", "roadmark", "tree", "building"} <= names


def test_synth_output_follows_las_conventions(map_gpkg, tmp_path):
    """Synthetic flag, single returns, the WKT bit LAS 1.4 requires, names in the lookup VLR."""
    out = tmp_path / "synth.laz"
    result = CliRunner().invoke(cli, ["synth", str(map_gpkg), "-o", str(out), "--density", "5"])
    assert result.exit_code == 0, result.output
    las = laspy.read(out)
    assert las.header.global_encoding.wkt
    assert len(las.points) and np.asarray(las.synthetic).all()
    assert set(np.asarray(las.return_number).tolist()) == {1}
    assert set(np.asarray(las.number_of_returns).tolist()) == {1}
    lookup = next(v for v in las.header.vlrs if isinstance(v, laspy.vlrs.known.ClassificationLookupVlr))
    assert lookup[2] == "shoulder" and lookup[11] == "driving"


def test_las_crs_is_written_with_its_epsg_code(tmp_path):
    import pyproj

    from hdgis.lasio import PointCloud

    # sample_data/town.xodr's <geoReference>: a bound CRS named "unknown" as PROJ parses it
    bound = pyproj.CRS("+proj=utm +zone=32 +ellps=GRS80 +towgs84=0,0,0,0,0,0,0 +units=m +no_defs")
    assert bound.to_epsg() is None
    path = write_cloud(tmp_path / "c.las", PointCloud(np.full((3, 3), 500_000.0), {}, bound))
    las = laspy.read(path)
    wkt = next(v for v in las.header.vlrs if isinstance(v, laspy.vlrs.known.WktCoordinateSystemVlr))
    assert 'ID["EPSG",25832]' in wkt.string and las.header.parse_crs().to_epsg() == 25832
    # no CRS: the WKT bit is set all the same (LAS 1.4, point format 6)
    bare = laspy.read(write_cloud(tmp_path / "bare.las", PointCloud(np.zeros((1, 3)))))
    assert bare.header.global_encoding.wkt


def test_copc_output_is_refused_before_the_work(map_gpkg, tmp_path):
    out = tmp_path / "x.copc.laz"
    result = CliRunner().invoke(cli, ["synth", str(map_gpkg), "-o", str(out)])
    assert result.exit_code == 2 and not out.exists()
    assert "cannot write COPC" in result.output and "x.laz" in result.output
    assert len(result.output.strip().splitlines()) == 1
