"""Open styled GeoPackages in real QGIS (Debian's PyQGIS, headless) and render them.

tools/qgis_render.py runs under the system python that has PyQGIS; these tests
drive it in a subprocess and check what QGIS itself reports: every layer loads
with the expected feature count, the default style stored in the file is the one
applied, each feature is drawn in the colour of the class the catalog gives it,
and the rendered PNG is a real map.
"""

from __future__ import annotations

import collections
import functools
import json
import os
import shutil
import subprocess
from pathlib import Path

import geopandas as gpd
import matplotlib.image
import numpy as np
import pyogrio
import pytest
import shapely
import shapely.affinity

from hdgis.catalog import UNKNOWN, UNMAPPED, load_catalog
from hdgis.xodr.styles import STYLED_LAYERS, embed_styles, layer_categories

from conftest import IN_CI, REFERENCE_XODR, REPO, SHARED

pytestmark = pytest.mark.qgis

SCRIPT = REPO / "tools" / "qgis_render.py"
SYSTEM_PYTHON = "/usr/bin/python3"
VALIDATOR = Path("/usr/lib/python3/dist-packages/osgeo_utils/samples/validate_gpkg.py")
CATEGORISED = ("Lane", "RoadMark", "RoadObject", "RoadSignal")


def qgis_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env["QT_QPA_PLATFORM"] = "offscreen"
    env.setdefault("XDG_RUNTIME_DIR", "/tmp")
    return env


@functools.lru_cache(maxsize=1)
def pyqgis_missing() -> str | None:
    """Why PyQGIS cannot be used here, or None."""
    if not Path(SYSTEM_PYTHON).exists():
        return f"{SYSTEM_PYTHON} is absent"
    try:
        probe = subprocess.run([SYSTEM_PYTHON, "-c", "import qgis.core"], env=qgis_env(),
                               capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        return f"importing qgis.core with {SYSTEM_PYTHON} timed out"
    if probe.returncode != 0:
        return (f"PyQGIS not importable by {SYSTEM_PYTHON}: install Debian packages qgis "
                f"python3-qgis ({(probe.stderr.strip().splitlines() or ['no message'])[-1]})")
    return None


@pytest.fixture
def pyqgis():
    reason = pyqgis_missing()
    if reason and IN_CI:  # .ci/run installs PyQGIS: its absence there is a failure
        pytest.fail(f"CI=true: {reason}")
    if reason:
        pytest.skip(reason)


def reference_copy(tmp_path: Path, stem: str) -> Path:
    source = REFERENCE_XODR / f"{stem}.gpkg"
    if not source.is_file():
        pytest.skip(f"{source} is absent")
    target = tmp_path / source.name
    shutil.copy(source, target)
    return target


def render(gpkg: Path, png: Path, expect: dict[str, int],
           extra: tuple[str, ...] = ()) -> tuple[subprocess.CompletedProcess, dict]:
    command = [SYSTEM_PYTHON, str(SCRIPT), str(gpkg), str(png), *extra]
    command += [f"--expect={name}={count}" for name, count in expect.items()]
    done = subprocess.run(command, env=qgis_env(), capture_output=True, text=True, timeout=300)
    try:
        summary = json.loads(done.stdout)
    except json.JSONDecodeError:
        pytest.fail(f"qgis_render.py printed no JSON (exit {done.returncode}):\n"
                    f"{done.stdout}\n{done.stderr[-3000:]}")
    return done, summary


def expected_colours(gpkg: Path, layer: str) -> dict[str, int]:
    """Feature count per colour, as the catalog classifies the layer (read by GDAL)."""
    catalog = load_catalog()
    frame = pyogrio.read_dataframe(gpkg, layer=layer, read_geometry=False)
    if not len(frame):
        return {}
    ids = catalog.classify(layer, frame["Type"].fillna("").to_numpy(),
                           names=frame["Name"].fillna("").to_numpy() if "Name" in frame else None,
                           dynamic=frame["Dynamic"].fillna(False).to_numpy() if "Dynamic" in frame
                           else None)
    ids = np.where(ids == UNMAPPED, UNKNOWN, ids)
    return dict(collections.Counter(catalog.by_id[int(i)].color for i in ids))


def image_colours(png: Path) -> set[str]:
    pixels = (matplotlib.image.imread(png)[..., :3] * 255).round().astype(np.int64)
    packed = np.unique(pixels[..., 0] << 16 | pixels[..., 1] << 8 | pixels[..., 2])
    return {f"#{int(v):06x}" for v in packed}


def check_styled_map(gpkg: Path, png: Path, extra: tuple[str, ...] = ()) -> dict:
    counts = {name: pyogrio.read_info(gpkg, layer=name)["features"]
              for name, _ in pyogrio.list_layers(gpkg) if name in STYLED_LAYERS}
    done, summary = render(gpkg, png, counts, extra)
    assert done.returncode == 0 and summary["ok"], summary.get("failures") or done.stderr[-3000:]
    assert summary["qgis"].startswith("3.")
    assert summary["draw_order"] == [n for n in
                                     ("Lane", "RoadMark", "LaneBorder", "ReferenceLine",
                                      "RoadObject", "RoadSignal") if n in counts]
    for name, count in counts.items():
        layer = summary["layers"][name]
        assert layer["valid"] and layer["features"] == count, name
        assert layer["stored_style"] == "hdgis", name
        if name in CATEGORISED:
            assert layer["renderer"] == "categorizedSymbol", name
            assert layer["categories"] == {c.value: c.color for c in layer_categories(name)}, name
            # QGIS draws each feature in the colour of the class the catalog gives it
            assert layer["colors"] == expected_colours(gpkg, name), name
        else:
            assert layer["renderer"] == "singleSymbol", name
    assert png.is_file() and summary["png"]["width"] == 1600
    return summary


def test_qgis_styles_a_small_generated_map(pyqgis, tmp_path):
    """No shared data needed: lanes as meshes, signals as points (dissolved), odd types."""
    gpkg = tmp_path / "small.gpkg"
    square = [shapely.Polygon([(0, 0, 0), (10, 0, 0), (10, 4, 0)]),
              shapely.Polygon([(0, 0, 0), (10, 4, 0), (0, 4, 0)])]
    lanes = gpd.GeoDataFrame(
        {"LaneID": [1, 2, 3, 4], "RoadID": ["1"] * 4,
         "Type": ["driving", "OnRamp", "parking", "no-such-type"],  # case and catch-all
         "Predecessor": [0] * 4, "Successor": [0] * 4},
        geometry=[shapely.MultiPolygon([shapely.affinity.translate(p, 0, 5 * k) for p in square])
                  for k in range(4)], crs="EPSG:25832")
    lanes.to_file(gpkg, layer="Lane", engine="pyogrio")
    signals = gpd.GeoDataFrame(
        {"SignalID": ["1", "2", "3"], "Type": ["206", "1000001", "274"], "Name": ["", "", ""],
         "Dynamic": [False, False, True]},
        geometry=[shapely.Point(2, 1, 0), shapely.Point(5, 6, 0), shapely.Point(8, 11, 0)],
        crs="EPSG:25832")
    signals.to_file(gpkg, layer="RoadSignal", engine="pyogrio")
    embed_styles(gpkg)
    summary = check_styled_map(gpkg, tmp_path / "small.png")
    catalog = load_catalog()
    lane = summary["layers"]["Lane"]["colors"]
    assert lane[catalog.by_name["driving"].color] == 2  # "OnRamp" matched case-insensitively
    assert lane[catalog.by_name["otherLane"].color] == 1  # the catch-all category
    assert summary["layers"]["RoadSignal"]["colors"] == {catalog.by_name["trafficSign"].color: 1,
                                                         catalog.by_name["trafficLight"].color: 2}
    colours = image_colours(tmp_path / "small.png")
    assert {catalog.by_name[n].color for n in ("driving", "parking", "trafficLight")} <= colours


@pytest.mark.shared
@pytest.mark.parametrize("stem", ["esmini__parking_demo", "esmini__multi_intersections"])
def test_qgis_loads_the_embedded_styles_of_a_reference_geopackage(pyqgis, tmp_path, stem):
    gpkg = reference_copy(tmp_path, stem)
    embed_styles(gpkg)
    png = tmp_path / "map.png"
    summary = check_styled_map(gpkg, png, ("--legend", "bottom-left", "--title", stem))
    colours = image_colours(png)
    assert len(colours) > 20  # a map, not a blank or one-colour image
    catalog = load_catalog()
    # the style's colours reach the image: driving lanes, marks, sidewalks
    for name in ("driving", "roadmark", "sidewalk"):
        assert catalog.by_name[name].color in colours, name
    if stem == "esmini__parking_demo":
        for name in ("parking", "tree", "biking"):
            assert catalog.by_name[name].color in colours, name
        # the legend names the classes drawn, by their catalog names
        assert {"parking", "crosswalk", "tree", "driving", "sidewalk", "roadmark",
                "reference line", "lane border"} <= set(summary["legend"])
    else:
        assert catalog.by_name["trafficLight"].color in colours


@pytest.mark.shared
def test_qgis_render_fails_on_a_wrong_count_and_on_a_missing_style(pyqgis, tmp_path):
    gpkg = reference_copy(tmp_path, "esmini__parking_demo")
    done, summary = render(gpkg, tmp_path / "unstyled.png", {"Lane": 32})
    assert done.returncode == 1 and not summary["ok"]
    assert "Lane: no style stored in layer_styles" in summary["failures"]
    assert "Lane: renderer singleSymbol, expected categorizedSymbol" in summary["failures"]
    embed_styles(gpkg)
    done, summary = render(gpkg, tmp_path / "styled.png", {"Lane": 31, "Nope": 1})
    assert done.returncode == 1
    assert sorted(summary["failures"]) == ["Lane: 32 features, expected 31",
                                           "Nope: expected in the file, absent"]


def test_qgis_on_hdgis_own_conversion(pyqgis, tmp_path):
    """The engine's own GeoPackage (styles embedded by convert) opens styled in QGIS."""
    from hdgis.xodr import convert

    source = next((p for p in (REPO / "sample_data" / "town.xodr",
                               SHARED / "data" / "xodr" / "esmini__parking_demo.xodr")
                   if p.is_file()), None)
    if source is None:
        pytest.skip("no OpenDRIVE sample (sample_data/town.xodr or ../shared) to convert")
    gpkg = tmp_path / "converted.gpkg"
    convert(source, gpkg)
    check_styled_map(gpkg, tmp_path / "converted.png")


@pytest.mark.shared
def test_gdal_validator_accepts_the_embedded_styles(tmp_path):
    """GDAL's GeoPackage validator passes on a file before and after embedding."""
    ogr2ogr = shutil.which("ogr2ogr")
    if ogr2ogr is None or not VALIDATOR.is_file():
        pytest.skip("system GDAL (ogr2ogr, osgeo_utils validate_gpkg.py) is absent")
    source = REFERENCE_XODR / "esmini__parking_demo.gpkg"
    if not source.is_file():
        pytest.skip(f"{source} is absent")
    # Written by the system GDAL, whose validator knows its own R-tree triggers
    gpkg = tmp_path / "small.gpkg"
    subprocess.run([ogr2ogr, "-f", "GPKG", str(gpkg), str(source), "Lane", "ReferenceLine"],
                   check=True, capture_output=True, env=qgis_env(), timeout=120)

    def validate() -> subprocess.CompletedProcess:
        return subprocess.run([SYSTEM_PYTHON, str(VALIDATOR), str(gpkg)], capture_output=True,
                              text=True, env=qgis_env(), timeout=120)

    before = validate()
    if before.returncode != 0:
        pytest.skip(f"validator refuses the unstyled file already: {before.stderr[-300:]}")
    assert embed_styles(gpkg) == ["Lane", "ReferenceLine"]
    after = validate()
    assert after.returncode == 0, after.stderr[-2000:]
