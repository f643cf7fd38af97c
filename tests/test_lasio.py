"""hdgis.lasio: the one place LAS/LAZ files are opened, and the errors every reader shares."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyproj
import pytest

from hdgis.errors import InputError
from hdgis.info import describe_las
from hdgis.lasio import PointCloud, read_cloud, write_cloud
from hdgis.layers import check_layer_names
from hdgis.mapio import read_layers
from hdgis.pdal.las import header_info, read_las

UTM32 = pyproj.CRS.from_epsg(25832)


def _cloud(n: int = 50) -> PointCloud:
    rng = np.random.default_rng(3)
    xyz = rng.uniform(0, 10, (n, 3)) + [500_000.0, 5_700_000.0, 100.0]
    return PointCloud(xyz, {"classification": np.full(n, 11, np.uint8),
                            "class_id": rng.integers(-1, 20, n).astype(np.int16)}, UTM32)


def test_round_trip_keeps_points_dims_and_crs(tmp_path: Path) -> None:
    path = write_cloud(tmp_path / "c.laz", _cloud())
    back = read_cloud(path)
    np.testing.assert_allclose(back.xyz, _cloud().xyz, atol=5e-4)  # 1 mm scale
    np.testing.assert_array_equal(back.dims["class_id"], _cloud().dims["class_id"])
    assert back.crs == UTM32


# Every reader of LAS files says the same thing about the same bad file.
READERS = {
    "read_cloud": read_cloud,
    "readers.las": read_las,
    "header_info": header_info,
    "describe_las": describe_las,
}


@pytest.mark.parametrize("reader", READERS.values(), ids=READERS.keys())
def test_missing_file_is_named(tmp_path: Path, reader) -> None:
    path = tmp_path / "absent.las"
    with pytest.raises(InputError, match=r"absent\.las: no such file"):
        reader(path)


@pytest.mark.parametrize("reader", READERS.values(), ids=READERS.keys())
def test_corrupt_file_is_named(tmp_path: Path, reader) -> None:
    path = tmp_path / "junk.las"
    path.write_bytes(b"this is not a LAS file" * 20)
    with pytest.raises(InputError, match=r"junk\.las: not a readable LAS/LAZ file"):
        reader(path)


def test_malformed_crs_leaves_the_points_readable(tmp_path: Path, monkeypatch) -> None:
    import laspy

    path = write_cloud(tmp_path / "c.las", _cloud())

    def broken(self):
        raise ValueError("corrupt WKT VLR")

    monkeypatch.setattr(laspy.LasHeader, "parse_crs", broken)
    cloud = read_cloud(path)
    assert len(cloud) == 50 and cloud.crs is None
    view, metadata = read_las(path)
    assert view.cloud.crs is None and metadata["srs"]["wkt"] == ""


def test_layer_names_checked_once_for_every_entry_point(tmp_path: Path) -> None:
    assert check_layer_names(None)[0] == "ReferenceLine" and len(check_layer_names(None)) == 6
    assert check_layer_names(("Lane",)) == ["Lane"]
    with pytest.raises(InputError, match="unknown layer.*Lanes; layers are ReferenceLine"):
        check_layer_names(["Lane", "Lanes"])
    # read_layers refuses an unknown layer before it even looks for the file
    with pytest.raises(InputError, match="unknown layer.*Nope"):
        read_layers(tmp_path / "absent.gpkg", layers=["Nope"])


def test_a_map_must_be_opendrive_or_geopackage(tmp_path):
    notes = tmp_path / "notes.md"
    notes.write_text("# not a map")
    with pytest.raises(InputError, match=r"notes\.md: expected a map: OpenDRIVE \(\.xodr\) or GeoPackage"):
        read_layers(notes)
