"""Class names and colours for point-cloud viewers: QGIS point-cloud style, CloudCompare scale."""

from __future__ import annotations

import json
import shutil
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from hdgis.catalog import load_catalog, parse_catalog
from hdgis.lasstyle import CLOUDCOMPARE_NAME, QML_NAME, cloudcompare_scale, pointcloud_qml, write_class_styles
from test_qgis import SYSTEM_PYTHON, pyqgis, qgis_env  # noqa: F401 - the fixture

from conftest import REPO

STYLES = REPO / "styles"


def expected() -> dict[int, tuple[str, str]]:
    return {c.asprs: (c.name, "{},{},{},255".format(*c.rgb)) for c in load_catalog().classes}


def test_committed_files_are_what_the_catalog_makes(tmp_path):
    for name, text in ((QML_NAME, pointcloud_qml()), (CLOUDCOMPARE_NAME, cloudcompare_scale())):
        assert (STYLES / name).read_text("utf-8") == text, f"run python -m hdgis.lasstyle styles"
    assert sorted(p.name for p in write_class_styles(tmp_path)) == sorted([QML_NAME, CLOUDCOMPARE_NAME])


def test_qml_has_one_category_per_code_with_the_catalog_name_and_colour():
    root = ET.fromstring(pointcloud_qml().split("\n", 1)[1])
    renderer = root.find("renderer")
    assert renderer.get("type") == "classified" and renderer.get("attribute") == "Classification"
    got = {int(c.get("value")): (c.get("label"), c.get("color")) for c in renderer.iter("category")}
    assert got == expected() and got[2] == ("shoulder", "140,140,120,255")


def test_cloudcompare_scale_gives_each_code_its_class_colour():
    root = ET.fromstring(cloudcompare_scale().encode())
    scale = root.find("ColorScale")
    assert root.tag == "CloudCompare" and scale.get("version") == "1"
    props = {e.tag: e.text for e in scale.find("Properties")}
    assert props["absolute"] == "1" and float(props["minValue"]) == 0 and float(props["range"]) == 255
    steps = scale.find("Data").findall("step")
    pos = np.array([float(s.get("pos")) for s in steps]) * 255
    rgb = np.array([[int(s.get(k)) for k in "rgb"] for s in steps])
    assert np.all(np.diff(pos) > 0)
    for code, (_, colour) in expected().items():  # CloudCompare interpolates between steps
        for value in (code - 0.3, code, code + 0.3):
            got = [round(float(np.interp(value, pos, rgb[:, k]))) for k in range(3)]
            assert ",".join(map(str, got)) + ",255" == colour, (code, value)
    assert sorted(int(e.get("val")) for e in scale.find("Data").findall("label")) == sorted(expected())


def test_styles_follow_another_catalog():
    text = (REPO / "hdgis" / "data" / "classes.toml").read_text("utf-8").replace(
        'name = "driving"\nasprs = 11\ncolor = "#505050"', 'name = "driving"\nasprs = 11\ncolor = "#010203"')
    catalog = parse_catalog(text, "mine.toml")
    assert 'value="11" label="driving" color="1,2,3,255"' in pointcloud_qml(catalog)
    assert '<step r="1" g="2" b="3"' in cloudcompare_scale(catalog) and "mine.toml" in cloudcompare_scale(catalog)


PARSE_IN_QGIS = """
import json, sys
from qgis.core import QgsApplication, QgsPointCloudClassifiedRenderer, QgsReadWriteContext
from qgis.PyQt.QtXml import QDomDocument
app = QgsApplication([], False); app.initQgis()
doc = QDomDocument(); doc.setContent(open(sys.argv[1], encoding="utf-8").read())
renderer = QgsPointCloudClassifiedRenderer.create(doc.documentElement().firstChildElement("renderer"),
                                                  QgsReadWriteContext())
print(json.dumps({"attribute": renderer.attribute(), "categories": [
    [c.value(), c.label(), c.color().name(), c.renderState()] for c in renderer.categories()]}))
"""


@pytest.mark.qgis
def test_qgis_reads_the_point_cloud_style(pyqgis):
    """Debian's QGIS 3.22 has no point-cloud provider, but it parses the renderer itself."""
    done = subprocess.run([SYSTEM_PYTHON, "-c", PARSE_IN_QGIS, str(STYLES / QML_NAME)], env=qgis_env(),
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    parsed = json.loads(done.stdout.strip().splitlines()[-1])
    assert parsed["attribute"] == "Classification"
    colours = {c.asprs: (c.name, "#" + c.color[1:]) for c in load_catalog().classes}
    assert {v: (label, colour) for v, label, colour, shown in parsed["categories"] if shown} == colours


CLOUDCOMPARE = shutil.which("CloudCompare")


@pytest.mark.skipif(CLOUDCOMPARE is None, reason="CloudCompare is not installed (Debian: apt install cloudcompare)")
def test_cloudcompare_colours_every_code_with_the_scale(tmp_path):
    """CloudCompare's own command line loads the scale and colours each code in its class colour."""
    colours = {c.asprs: c.rgb for c in load_catalog().classes}
    points = tmp_path / "codes.txt"
    points.write_text("".join(f"{i} 0 0 {code}\n" for i, code in enumerate(sorted(colours))))
    out = tmp_path / "coloured.txt"
    done = subprocess.run([CLOUDCOMPARE, "-SILENT", "-AUTO_SAVE", "OFF", "-O", str(points), "-SET_ACTIVE_SF", "0",
                           "-SF_COLOR_SCALE", str(STYLES / CLOUDCOMPARE_NAME), "-SF_CONVERT_TO_RGB", "FALSE",
                           "-C_EXPORT_FMT", "ASC", "-SAVE_CLOUDS", "FILE", str(out)],
                          env=qgis_env(), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "invalid" not in done.stdout, done.stdout[-2000:]
    got = {int(float(row.split()[6])): tuple(int(v) for v in row.split()[3:6])
           for row in out.read_text().splitlines()}
    assert got == colours
