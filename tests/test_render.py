"""Renders: z-buffered rasters, catalog colours and legends, the CLI."""

from __future__ import annotations

import os

import matplotlib.image
import numpy as np
import pytest
from click.testing import CliRunner

from hdgis.catalog import load_catalog
from hdgis.cli.main import cli
from hdgis.errors import InputError, OutputError
from hdgis.lasio import PointCloud, write_cloud
from hdgis.render import colour_points, rasterise, render_cloud, render_side_by_side


def _two_layers(n: int = 20000) -> PointCloud:
    """A ground plane (driving) with a raised block (building) above part of it."""
    rng = np.random.default_rng(0)
    ground = np.column_stack([rng.uniform(0, 20, n), rng.uniform(0, 10, n), np.zeros(n)])
    roof = np.column_stack([rng.uniform(5, 10, n // 4), rng.uniform(2, 6, n // 4), np.full(n // 4, 3.0)])
    xyz = np.concatenate([ground, roof])
    catalog = load_catalog()
    class_id = np.concatenate([np.full(n, catalog.by_name["driving"].id),
                               np.full(n // 4, catalog.by_name["building"].id)]).astype(np.int16)
    intensity = np.concatenate([np.full(n, 1000), np.full(n // 4, 30000)]).astype(np.uint16)
    return PointCloud(xyz, {"class_id": class_id, "intensity": intensity,
                            "classification": catalog.asprs(class_id).astype(np.uint8)})


def test_top_view_shows_the_highest_point_per_pixel():
    cloud = _two_layers()
    catalog = load_catalog()
    colouring = colour_points(cloud, "class", catalog)
    image = rasterise(cloud.xyz, colouring.rgb, "top", width=200, shade=False)
    assert image.shape == (101, 200, 3)
    building = np.array(catalog.by_name["building"].rgb, np.uint8)
    driving = np.array(catalog.by_name["driving"].rgb, np.uint8)
    # Pixel centre of the roof (x 7.5, y 4) and of open ground (x 15, y 8); v grows upward.
    assert (image[60, 75] == building).all()
    assert (image[20, 150] == driving).all()


def test_legend_lists_only_classes_present():
    colouring = colour_points(_two_layers(), "class")
    assert [name for name, _ in colouring.legend] == ["building", "driving"]
    by_asprs = colour_points(_two_layers(), "classification")
    assert [name for name, _ in by_asprs.legend] == ["building", "driving"]


def test_intensity_is_a_grey_ramp_and_unknown_dims_are_input_errors():
    colouring = colour_points(_two_layers(), "intensity")
    rgb = colouring.rgb
    assert (rgb[:, 0] == rgb[:, 1]).all() and (rgb[:, 1] == rgb[:, 2]).all()
    assert rgb[-1, 0] > rgb[0, 0]
    with pytest.raises(InputError, match="nosuchdim"):
        colour_points(_two_layers(), "nosuchdim")
    with pytest.raises(InputError, match="truth"):
        colour_points(_two_layers(), "truth")


def test_render_cloud_writes_a_png_with_both_views(tmp_path):
    out = render_cloud(_two_layers(), tmp_path / "view.png", width=300)
    image = matplotlib.image.imread(out)
    assert image.shape[1] >= 2 * 300 * 0.9  # two panels side by side
    with pytest.raises(OutputError, match="--overwrite"):
        render_cloud(_two_layers(), out, width=300)
    assert render_cloud(_two_layers(), out, color_by="z", views=("oblique",), overwrite=True).exists()


def test_side_by_side_shares_one_frame(tmp_path):
    a, b = _two_layers(), _two_layers(5000)
    out = render_side_by_side([a, b], ["scan", "synthetic twin"], tmp_path / "twins.png", width=250)
    assert matplotlib.image.imread(out).shape[1] >= 500 * 0.9
    with pytest.raises(InputError):
        render_side_by_side([a], ["one", "two"], tmp_path / "bad.png")


def test_cli_render(tmp_path):
    cloud_path = write_cloud(tmp_path / "c.laz", _two_layers())
    out = tmp_path / "v.png"
    result = CliRunner().invoke(cli, ["render", str(cloud_path), "-o", str(out), "--width", "200"])
    assert result.exit_code == 0, result.output
    assert out.exists()
    result = CliRunner().invoke(cli, ["render", str(cloud_path), "-o", str(out), "--by", "intensity"])
    assert result.exit_code == 1 and "--overwrite" in result.output
    result = CliRunner().invoke(cli, ["render", str(cloud_path), "-o", str(tmp_path / "w.png"),
                                      "--by", "nosuchdim"])
    assert result.exit_code == 2 and "nosuchdim" in result.output
    assert sorted(os.listdir(tmp_path)) == ["c.laz", "v.png"]
