"""hdgis rasterize: per-cell class, heights, ground, intensity and counts as COGs."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pyproj
import pytest
import rasterio
from click.testing import CliRunner

from hdgis.catalog import load_catalog
from hdgis.cli.main import cli
from hdgis.errors import InputError
from hdgis.lasio import PointCloud, write_cloud
from hdgis.rasterize import grid_cloud, output_paths, write_rasters
from test_qgis import SYSTEM_PYTHON, pyqgis, qgis_env  # noqa: F401 - the fixture

UTM32 = pyproj.CRS.from_epsg(25832)


def _cloud() -> PointCloud:
    """Three 1 m cells in a row at (500000, 5400000): road, a tie road/building, empty, tree."""
    catalog = load_catalog()
    ids = {n: catalog.by_name[n].id for n in ("driving", "building", "tree", "sidewalk")}
    x = np.array([0.2, 0.4, 0.6, 1.2, 1.5, 3.5, 3.6])
    z = np.array([1.0, 2.0, 4.0, 1.5, 9.0, 12.0, 0.5])
    cls = [ids["driving"], ids["driving"], ids["building"], ids["driving"], ids["building"],
           ids["tree"], ids["sidewalk"]]
    return PointCloud(np.column_stack([x + 500_000, np.full(7, 5_400_000.5), z]),
                      {"class_id": np.array(cls, np.int16), "intensity": np.arange(7, dtype=np.uint16) * 10},
                      UTM32)


def test_grid_statistics_per_cell():
    grids = grid_cloud(_cloud(), cell=1.0)
    assert grids.shape == (1, 4) and (grids.left, grids.top) == (500_000.0, 5_400_001.0)
    assert grids.classes.tolist() == [[11, 6, 0, 5]]  # majority; a tie gives the lower code (6 < 11)
    nan = float("nan")
    np.testing.assert_allclose(grids.dsm[:, 0], [[1.0, 1.5, nan, 0.5], [4.0, 9.0, nan, 12.0],
                                                 [7 / 3, 5.25, nan, 6.25]], rtol=1e-6)  # float32
    # ground: driving and sidewalk points only (not the building's, not the tree's)
    np.testing.assert_array_equal(grids.dtm, [[1.5, 1.5, nan, 0.5]])
    np.testing.assert_array_equal(grids.intensity, [[10.0, 35.0, nan, 55.0]])
    assert grids.count.tolist() == [[3, 2, 0, 2]] and grids.count.dtype == np.uint32


def test_classification_alone_is_used_without_class_id():
    cloud = _cloud()
    cloud.dims["classification"] = load_catalog().asprs(cloud.dims.pop("class_id")).astype(np.uint8)
    grids = grid_cloud(cloud, cell=1.0)
    assert grids.classes.tolist() == [[11, 6, 0, 5]]
    np.testing.assert_array_equal(grids.dtm, [[1.5, 1.5, np.nan, 0.5]])


def test_refuses_what_cannot_be_gridded():
    with pytest.raises(InputError, match="no points"):
        grid_cloud(PointCloud(np.zeros((0, 3))))
    with pytest.raises(InputError, match="neither class_id nor Classification"):
        grid_cloud(PointCloud(np.zeros((2, 3))))
    with pytest.raises(InputError, match="cell size"):
        grid_cloud(_cloud(), cell=0.0)


def test_cli_writes_cogs_with_the_catalog_palette_in_the_clouds_crs(tmp_path):
    catalog = load_catalog()
    las = write_cloud(tmp_path / "c.laz", _cloud())
    out = tmp_path / "c.tif"
    result = CliRunner().invoke(cli, ["rasterize", str(las), "-o", str(out), "--cell", "1"])
    assert result.exit_code == 0, result.output
    paths = output_paths(out)
    assert all(p.is_file() for p in paths.values())
    with rasterio.open(out) as raster:
        assert raster.tags(ns="IMAGE_STRUCTURE")["LAYOUT"] == "COG"
        assert raster.crs.to_epsg() == 25832 and raster.nodata == 0 and raster.dtypes == ("uint8",)
        assert raster.transform.a == 1.0 and (raster.transform.c, raster.transform.f) == (500_000.0, 5_400_001.0)
        assert raster.read(1).tolist() == [[11, 6, 0, 5]]
        colours = raster.colormap(1)
        for cls in catalog.classes:
            assert colours[cls.asprs][:3] == cls.rgb, cls.name
        assert raster.tags(1)["11"] == "driving"
    with rasterio.open(paths["dsm"]) as dsm:
        assert dsm.descriptions == ("z min", "z max", "z mean") and dsm.crs.to_epsg() == 25832
        np.testing.assert_allclose(dsm.read(2), [[4.0, 9.0, np.nan, 12.0]], atol=1e-3)  # 1 mm LAS scale
    with rasterio.open(paths["count"]) as count:
        assert count.read(1).tolist() == [[3, 2, 0, 2]]
    again = CliRunner().invoke(cli, ["rasterize", str(las), "-o", str(out)])
    assert again.exit_code == 1 and "--overwrite" in again.output


QGIS_OPEN = """
import json, sys
from qgis.core import QgsApplication, QgsRasterLayer, QgsPalettedRasterRenderer
app = QgsApplication([], False); app.initQgis()
layer = QgsRasterLayer(sys.argv[1], "classes")
table = QgsPalettedRasterRenderer.colorTableToClassData(layer.dataProvider().colorTable(1))
renderer = layer.renderer()
print(json.dumps({"valid": layer.isValid(), "crs": layer.crs().authid(), "renderer": renderer.type(),
                  "styled": [[c.value, c.color.name(), c.label] for c in renderer.classes()],
                  "table": {int(c.value): c.color.name() for c in table}}))
"""


@pytest.mark.qgis
def test_qgis_shows_the_class_raster_in_the_catalog_colours(pyqgis, tmp_path):
    catalog = load_catalog()
    out = tmp_path / "c.tif"
    write_rasters(grid_cloud(_cloud(), cell=1.0), out, catalog)
    done = subprocess.run([SYSTEM_PYTHON, "-c", QGIS_OPEN, str(out)], env=qgis_env(),
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    opened = json.loads(done.stdout.strip().splitlines()[-1])
    assert opened["valid"] and opened["crs"] == "EPSG:25832" and opened["renderer"] == "paletted"
    # the GeoTIFF's own colour table, as QGIS reads it
    for cls in catalog.classes:
        assert opened["table"][str(cls.asprs)] == cls.color, cls.name
    # the sidecar style QGIS loads with it: one entry per class, named
    assert opened["styled"] == [[float(c.asprs), c.color, c.name]
                                for c in sorted(catalog.classes, key=lambda c: c.asprs)]
