"""The annotate chain and the register / transfer / annotate CLIs, on a programmatic street."""

from __future__ import annotations

import json
from dataclasses import replace
from functools import lru_cache

import numpy as np
import pyogrio
import pytest
from click.testing import CliRunner

from hdgis.annotate import AnnotateConfig, annotate, write_report
from hdgis.annotate.scene import rigid_transform, sample_synthetic, simulate_scan, street_scene
from hdgis.cli.main import cli
from hdgis.lasio import PointCloud, read_cloud, write_cloud
from hdgis.register import RegistrationConfig, Stage, read_transform

FAST = (Stage(1.0, 3.0, 30), Stage(0.5, 1.0, 30), Stage(0.25, 0.3, 30), Stage(0.15, 0.1, 60))


@lru_cache(maxsize=1)
def _data():
    scene = street_scene(length=40.0, seed=7)
    truth = rigid_transform(0.8, (1.2, -0.9, 0.2), centre=scene.origin + [20, 0, 0])
    scan = simulate_scan(scene, density=100, noise=0.02, transform=truth, seed=2)
    synthetic = sample_synthetic(scene, density=40, seed=1)
    return scene, scan, synthetic, truth


def _error(scene, estimate, truth) -> float:
    """Largest displacement (m) the estimate's error causes over the scene."""
    from hdgis.register import apply_transform

    corners = scene.origin + np.array([[x, y, z] for x in (0, 40) for y in (-18, 20) for z in (0, 15)])
    return float(np.abs(apply_transform(corners, np.linalg.inv(truth) @ estimate) - corners).max())


#: EPSG:25832 -> EPSG:4647 (the same ETRS89 / UTM 32N with the zone number before the easting).
_SHIFT_4647 = np.array([[1.0, 0, 0, 32e6], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def _in_epsg_4647(xyz: np.ndarray) -> np.ndarray:
    import pyproj

    return np.column_stack(pyproj.Transformer.from_crs(25832, 4647, always_xy=True).transform(*xyz.T))


def _transfer_cli(folder, scan_name: str, transform_name: str):
    """``hdgis transfer`` of ``scan_name`` with the map, its synthetic cloud and a transform."""
    out = folder / "labelled.laz"
    result = CliRunner().invoke(cli, ["transfer", str(folder / "synth.laz"), str(folder / scan_name),
                                      "--map", str(folder / "map.gpkg"), "--transform",
                                      str(folder / transform_name), "-o", str(out)])
    assert result.exit_code == 0, result.output
    return read_cloud(out)


@pytest.fixture()
def files(tmp_path):
    scene, scan, synthetic, truth = _data()
    gpkg = tmp_path / "map.gpkg"
    for name, layer in scene.layers.items():
        pyogrio.write_dataframe(layer, gpkg, layer=name)
    write_cloud(tmp_path / "scan.laz", scan)
    write_cloud(tmp_path / "synth.laz", synthetic)
    return tmp_path, truth


def _config(**registration) -> AnnotateConfig:
    from hdgis.synth import SynthConfig

    return AnnotateConfig(synth=SynthConfig(density=40.0, volume_density=0.0),
                          registration=RegistrationConfig(schedule=FAST, **registration),
                          decimate_voxel=0.1, progress=False)


def test_annotate_library_and_report(tmp_path):
    scene, scan, _, truth = _data()
    result = annotate(scene.layers, scan, _config())
    assert _error(scene, result.registration.transform, truth) < 0.03
    assert result.evaluation is not None and result.evaluation.accuracy > 0.95
    assert set(result.timings) >= {"map", "synthesize", "decimate", "register", "transfer", "evaluate"}
    index = write_report(result, tmp_path / "report", truth_transform=truth)
    assert index.name == "index.html"
    for name in ("figures.json", "confusion.png", "rmse_heatmap.png", "before.png", "after.png", "labelled.png",
                 "labels.tif", "labels.qml"):
        assert (tmp_path / "report" / name).stat().st_size > 0, name
    figures = json.loads((tmp_path / "report" / "figures.json").read_text())
    assert figures["registration"]["fitness"] == pytest.approx(result.registration.fitness)
    text = index.read_text()
    assert "after.png" in text and "labels.tif" in text


def test_report_has_provenance_readable_registration_gates_counts_and_truth_error(tmp_path):
    """The figures an analyst needs to trust (or not) the labels, in figures.json and index.html."""
    import rasterio

    from hdgis import __version__
    from hdgis.annotate.report import at_centre
    from hdgis.rasterize import grid_cloud

    scene, scan, _, truth = _data()
    result = annotate(scene.layers, scan, _config())
    index = write_report(result, tmp_path / "report", truth_transform=truth)
    figures = json.loads((tmp_path / "report" / "figures.json").read_text())
    text = index.read_text()
    provenance = figures["provenance"]
    assert provenance["hdgis_version"] == __version__ and provenance["crs"]["epsg"] == scan.crs.to_epsg()
    assert provenance["parameters"]["registration"]["min_fitness"] == 0.15
    assert provenance["parameters"]["decimate_voxel"] == 0.1 and "Provenance" in text
    # the registration where the scan is: the simulated 1.2/-0.9/0.2 m and 0.8 degrees about its centre
    at = figures["registration_at_centre"]
    centre = np.median(result.labelled.xyz, axis=0)
    # the report reads the estimate exactly ...
    own = at_centre(result.registration.transform, centre)
    np.testing.assert_allclose(at["shift_m"], own["shift_m"], atol=1e-9)
    assert at["yaw_deg"] == pytest.approx(own["yaw_deg"], abs=1e-9)
    # ... and the estimate is the simulated error, to this small scene's registration accuracy
    # (3 cm; 0.03 degrees: its few objects are weighted by their own misplacement now)
    expected = at_centre(truth, centre)
    np.testing.assert_allclose(at["shift_m"], expected["shift_m"], atol=0.03)
    assert at["yaw_deg"] == pytest.approx(expected["yaw_deg"], abs=0.03)
    assert abs(at["yaw_deg"]) > 0.5 and "At the scan" in text
    gate = next(g for g in figures["gates"] if g["gate"].startswith("fitness"))
    assert gate["value"] == pytest.approx(result.registration.overlap_fitness) and gate["threshold"] == 0.15
    assert gate["passed"] and "Gates" in text
    # the confusion matrix in points, whose total is every scored point
    confusion = np.array(figures["evaluation"]["confusion"])
    assert confusion.sum() == figures["evaluation"]["points"] and f"{confusion.max():,}" in text
    error = figures["truth_error"]
    assert error["max_over_extent_m"] == pytest.approx(_error(scene, result.registration.transform, truth), abs=0.02)
    assert error["at_centre_norm_m"] < 0.03 and "Error against the true transform" in text
    # the class raster: the majority code per 0.5 m cell, a COG
    with rasterio.open(tmp_path / "report" / "labels.tif") as raster:
        assert raster.tags(ns="IMAGE_STRUCTURE")["LAYOUT"] == "COG"
        labels = PointCloud(result.labelled.xyz, {"class_id": result.labelled.dims["class_id"]})
        np.testing.assert_array_equal(raster.read(1), grid_cloud(labels, cell=0.5).classes)


def test_annotate_brings_a_map_in_another_crs_to_the_scan():
    import pyproj

    from hdgis.lasio import PointCloud

    scene, scan, _, truth = _data()
    moved = _in_epsg_4647(scan.xyz)
    assert np.abs(moved[:, 0] - scan.xyz[:, 0] - 32e6).max() < 1e-3
    other = PointCloud(moved, scan.dims, pyproj.CRS.from_epsg(4647))
    with pytest.warns(match="reprojecting the map"):
        result = annotate(scene.layers, other, _config())
    assert result.labelled.crs.to_epsg() == 4647
    np.testing.assert_array_equal(result.labelled.xyz, moved)  # the user's coordinates, untouched
    assert result.evaluation.accuracy > 0.95
    assert _error(scene, np.linalg.inv(_SHIFT_4647) @ result.registration.transform @ _SHIFT_4647, truth) < 0.03


def test_annotate_cli_needs_assume_crs_for_a_scan_without_crs(files):
    folder, _ = files
    scan = read_cloud(folder / "scan.laz")
    scan.crs = None
    write_cloud(folder / "nocrs.laz", scan)
    out = folder / "labelled.laz"
    args = ["annotate", str(folder / "map.gpkg"), str(folder / "nocrs.laz"), "-o", str(out),
            "--density", "40", "--no-progress"]
    refused = CliRunner().invoke(cli, args)
    assert refused.exit_code == 2 and "--assume-crs" in refused.output and "the scan has no CRS" in refused.output
    assert not out.exists()
    accepted = CliRunner().invoke(cli, args + ["--assume-crs", "EPSG:25832"])
    assert accepted.exit_code == 0, accepted.output
    assert read_cloud(out).crs.to_epsg() == 25832


def test_annotate_refuses_a_scan_off_the_map_and_writes_nothing(files):
    folder, _ = files
    scan = read_cloud(folder / "scan.laz")
    scan.xyz = scan.xyz + [5000.0, 0.0, 0.0]
    write_cloud(folder / "far.laz", scan)
    out = folder / "labelled.laz"
    result = CliRunner().invoke(cli, ["annotate", str(folder / "map.gpkg"), str(folder / "far.laz"),
                                      "-o", str(out), "--no-progress", "--report", str(folder / "report")])
    assert result.exit_code == 3, result.output
    assert "do not overlap" in result.output
    assert not out.exists() and not (folder / "report").exists()


def test_register_cli_writes_the_transform_and_refuses_clouds_that_do_not_overlap(files):
    folder, truth = files
    runner = CliRunner()
    args = ["register", str(folder / "synth.laz"), str(folder / "scan.laz")]
    result = runner.invoke(cli, args + ["-o", str(folder / "T.json"), "--apply-to", str(folder / "moved.laz")])
    assert result.exit_code == 0, result.output
    assert "fitness" in result.output and "composed:" in result.output and "building" in result.output
    matrix = read_transform(folder / "T.json")
    assert _error(_data()[0], matrix, truth) < 0.03
    doc = json.loads((folder / "T.json").read_text())
    assert doc["per_class"] and len(doc["composed"].split()) == 16
    assert len(read_cloud(folder / "moved.laz")) > 0
    scan = read_cloud(folder / "scan.laz")
    scan.xyz = scan.xyz + [0.0, 3000.0, 0.0]
    write_cloud(folder / "far.laz", scan)
    bad = runner.invoke(cli, ["register", str(folder / "synth.laz"), str(folder / "far.laz"),
                              "-o", str(folder / "T2.json")])
    assert bad.exit_code == 3 and "do not overlap" in bad.output
    assert not (folder / "T2.json").exists()


def test_register_cli_refuses_a_cloud_without_crs_against_one_with(files):
    folder, _ = files
    scan = read_cloud(folder / "scan.laz")
    scan.crs = None
    write_cloud(folder / "nocrs.laz", scan)
    result = CliRunner().invoke(cli, ["register", str(folder / "synth.laz"), str(folder / "nocrs.laz"),
                                      "-o", str(folder / "T.json")])
    assert result.exit_code == 2 and "--assume-crs" in result.output
    assert not (folder / "T.json").exists()


def test_transfer_cli_with_map_and_transform(files):
    folder, truth = files
    from hdgis.register import write_transform

    write_transform(folder / "true.json", truth)
    labelled = _transfer_cli(folder, "scan.laz", "true.json")
    out = folder / "labelled.laz"
    assert {"class_id", "confidence", "distance", "truth"} <= set(labelled.dims)
    assert (labelled.dims["class_id"] == labelled.dims["truth"]).mean() > 0.95
    evaluation = CliRunner().invoke(cli, ["evaluate", str(out), "--truth", "truth"])
    assert evaluation.exit_code == 0 and "mIoU" in evaluation.output


def test_transfer_cli_brings_the_map_to_a_scan_in_another_crs(files):
    import pyproj

    from hdgis.register import write_transform

    folder, truth = files
    scan = read_cloud(folder / "scan.laz")
    scan.xyz, scan.crs = _in_epsg_4647(scan.xyz), pyproj.CRS.from_epsg(4647)
    write_cloud(folder / "scan_4647.laz", scan)
    write_transform(folder / "true_4647.json", _SHIFT_4647 @ truth @ np.linalg.inv(_SHIFT_4647))
    labelled = _transfer_cli(folder, "scan_4647.laz", "true_4647.json")
    assert labelled.crs.to_epsg() == 4647
    assert (labelled.dims["class_id"] == labelled.dims["truth"]).mean() > 0.95


def test_annotate_cli_end_to_end(files):
    folder, truth = files
    out = folder / "labelled.laz"
    (folder / "truth.json").write_text(json.dumps({"matrix": truth.tolist()}))
    result = CliRunner().invoke(cli, ["annotate", str(folder / "map.gpkg"), str(folder / "scan.laz"),
                                      "-o", str(out), "--report", str(folder / "report"),
                                      "--density", "40", "--transform", str(folder / "T.json"),
                                      "--truth-transform", str(folder / "truth.json"), "--no-progress"])
    assert result.exit_code == 0, result.output
    assert "overall accuracy" in result.output
    assert read_cloud(out).dims["class_id"].dtype == np.int16
    assert (folder / "report" / "index.html").exists() and (folder / "T.json").exists()
    figures = json.loads((folder / "report" / "figures.json").read_text())
    assert figures["truth_error"]["max_over_extent_m"] < 0.05
    assert figures["provenance"]["inputs"]["scan"] == str(folder / "scan.laz")
    # a true transform without a report is refused before the work
    alone = CliRunner().invoke(cli, ["annotate", str(folder / "map.gpkg"), str(folder / "scan.laz"),
                                     "-o", str(folder / "x.laz"), "--truth-transform", str(folder / "truth.json")])
    assert alone.exit_code == 2 and "--report" in alone.output and not (folder / "x.laz").exists()


def _renumbered_catalog(path):
    """The shipped catalog with every class but unknown given another id (reversed order)."""
    import re
    from importlib import resources

    text = resources.files("hdgis.data").joinpath("classes.toml").read_text("utf-8")
    renumbered = re.sub(r"(?m)^id = (\d+)$", lambda m: f"id = {40 - int(m.group(1))}", text)
    assert renumbered != text
    path.write_text(renumbered, "utf-8")
    return path


def test_a_renumbered_catalog_gives_the_same_labels_by_name(tmp_path):
    """register and transfer name their classes: other ids in --classes change only the numbers."""
    from hdgis.catalog import load_catalog

    scene, scan, _, truth = _data()
    path = _renumbered_catalog(tmp_path / "renumbered.toml")
    shipped, other = load_catalog(), load_catalog(path)
    assert shipped.by_name["roadmark"].id != other.by_name["roadmark"].id
    a, b = (annotate(scene.layers, scan, replace(_config(), catalog=catalog)) for catalog in (None, str(path)))
    np.testing.assert_allclose(b.registration.transform, a.registration.transform, rtol=0, atol=1e-9)
    assert _error(scene, a.registration.transform, truth) < 0.03
    def names(catalog, ids):
        known, where = np.unique(ids, return_inverse=True)
        return np.array([catalog.by_id[int(c)].name for c in known])[where]

    names_a, names_b = names(shipped, a.labelled.dims["class_id"]), names(other, b.labelled.dims["class_id"])
    assert len(set(names_a)) > 4  # roads, marks, poles, buildings and unknown at least
    np.testing.assert_array_equal(names_b, names_a)


def test_register_and_transfer_take_synth_then_scan_and_refuse_the_old_order(files):
    folder, _ = files
    runner = CliRunner()
    for command, out in (("register", folder / "T.json"), ("transfer", folder / "l.laz")):
        swapped = runner.invoke(cli, [command, str(folder / "scan.laz"), str(folder / "synth.laz"), "-o", str(out)])
        assert swapped.exit_code == 2, swapped.output
        assert f"{command} takes SYNTH SCAN" in swapped.output and "swap them" in swapped.output
        assert not out.exists()


def test_register_writes_the_transform_to_stdout(files):
    folder, truth = files
    result = CliRunner().invoke(cli, ["register", str(folder / "synth.laz"), str(folder / "scan.laz"), "-o", "-"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)  # nothing else on stdout
    assert _error(_data()[0], np.array(doc["transform"]), truth) < 0.03
    assert "fitness" in result.stderr and not (folder / "-").exists()
