"""``hdgis xodr2gpkg``: options, the summary, and what bad input does to the user.

Bad input must give a clear message (FILE:LINE:COLUMN for XML errors, the road
id and element for invalid geometry), a non-zero exit, no output left behind,
and never destroy a file the user already had.
"""

from __future__ import annotations

import os
import re
import subprocess
import warnings
from pathlib import Path

import pyogrio
import pytest
from click.testing import CliRunner

from hdgis.cli.main import cli
from hdgis.errors import XodrWarning

from conftest import REPO, SHARED_XODR

HDGIS = REPO / ".venv" / "bin" / "hdgis"
LAYERS = ["ReferenceLine", "LaneBorder", "RoadMark", "RoadObject", "Lane", "RoadSignal"]
#: and, by default, the triangles of the four mesh layers after them
WRITTEN = LAYERS + [f"{name}Triangles" for name in ("RoadMark", "RoadObject", "Lane", "RoadSignal")]
GEO = "<geoReference><![CDATA[+proj=utm +zone=32 +ellps=GRS80 +units=m +no_defs]]></geoReference>"


def make_map(*, geometry: str = '<line/>', length: str = "20", width: str = "3.5",
             georeference: str | None = GEO, extra_road: str = "", extra_lane: str = "",
             road_id: str = "17") -> str:
    """A small valid map: one straight road, a driving lane each side, marks, an object, a signal."""
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<OpenDRIVE>
  <header revMajor="1" revMinor="4" name="test">
    {georeference or ''}
  </header>
  <road id="{road_id}" length="20" junction="-1">
    <planView>
      <geometry s="0" x="500000" y="5400000" hdg="0.3" length="{length}">{geometry}</geometry>
    </planView>
    <lanes>
      <laneSection s="0">
        <left>
          <lane id="1" type="driving" level="false">
            <width sOffset="0" a="{width}" b="0" c="0" d="0"/>
            <roadMark sOffset="0" type="solid" weight="standard" color="white" width="0.12"/>
            {extra_lane}
          </lane>
        </left>
        <center>
          <lane id="0" type="none" level="false">
            <roadMark sOffset="0" type="broken" weight="standard" color="white" width="0.12"/>
          </lane>
        </center>
        <right>
          <lane id="-1" type="driving" level="false">
            <width sOffset="0" a="3.5" b="0" c="0" d="0"/>
            <roadMark sOffset="0" type="solid" weight="standard" color="white" width="0.12"/>
          </lane>
        </right>
      </laneSection>
    </lanes>
    <objects>
      <object id="o1" s="5" t="-6" zOffset="0" type="pole" name="lamp" radius="0.1" height="4" hdg="0"/>
    </objects>
    <signals>
      <signal id="s1" s="8" t="-6" zOffset="2" dynamic="no" orientation="+" type="274" subtype="50"
              country="DE" width="0.6" height="0.6" name="speed"/>
    </signals>
    {extra_road}
  </road>
</OpenDRIVE>
"""


def write(tmp_path: Path, text: str | bytes, name: str = "map.xodr") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode() if isinstance(text, str) else text)
    return path


def invoke(*args) -> object:
    return CliRunner().invoke(cli, ["xodr2gpkg", *map(str, args)])


def leftovers(folder: Path) -> list[str]:
    """Files in ``folder`` other than inputs and the kept outputs: temporaries a failed run left."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


# ------------------------------------------------------------------ options (no engine needed)

@pytest.mark.parametrize("epsilon", ["0", "-1", "nan", "inf"])
def test_epsilon_must_be_positive_and_finite(tmp_path: Path, epsilon: str) -> None:
    result = invoke(write(tmp_path, make_map()), tmp_path / "o.gpkg", "--epsilon", epsilon)
    assert result.exit_code == 2
    assert "--epsilon" in result.output and "> 0" in result.output
    assert not (tmp_path / "o.gpkg").exists()


def test_unknown_layer_is_refused_with_the_choices(tmp_path: Path) -> None:
    result = invoke(write(tmp_path, make_map()), "-o", tmp_path / "o.gpkg", "--layers", "Lane,Lanes")
    assert result.exit_code == 2
    assert "Lanes" in result.output and "RoadSignal" in result.output


def test_bad_crs_is_refused(tmp_path: Path) -> None:
    result = invoke(write(tmp_path, make_map()), "-o", tmp_path / "o.gpkg", "--crs", "EPSG:999999")
    assert result.exit_code == 2
    assert "--crs" in result.output and "not a CRS" in result.output


def test_gdal_engine_unavailable_is_a_clear_error(tmp_path: Path) -> None:
    result = invoke(write(tmp_path, make_map()), "-o", tmp_path / "o.gpkg", "--engine", "gdal")
    assert result.exit_code == 2
    assert "XODR driver is not available" in result.output and "--engine native" in result.output


def test_output_must_be_given_once_and_be_gpkg(tmp_path: Path) -> None:
    src = write(tmp_path, make_map())
    assert invoke(src).exit_code == 2
    result = invoke(src, tmp_path / "a.gpkg", "-o", tmp_path / "b.gpkg")
    assert result.exit_code == 2 and "two outputs" in result.output
    result = invoke(src, tmp_path / "a.shp")
    assert result.exit_code == 2 and "GeoPackage" in result.output


def test_existing_output_without_overwrite_exits_1_and_keeps_it(tmp_path: Path) -> None:
    out = tmp_path / "o.gpkg"
    out.write_bytes(b"precious")
    result = invoke(write(tmp_path, make_map()), out)
    assert result.exit_code == 1
    assert "exists" in result.stderr and "--overwrite" in result.stderr
    assert out.read_bytes() == b"precious"


def test_help_explains_the_epsilon_default() -> None:
    result = CliRunner().invoke(cli, ["xodr2gpkg", "--help"])
    assert result.exit_code == 0
    text = " ".join(result.output.split())
    assert "1.0" in text and "0.1" in text and "10 m" in text


# ------------------------------------------------------------------ bad XML (engine entry point)

NOT_XML = b"road,length\n1,20\n"
TRUNCATED = make_map().encode()[:900]
WRONG_ROOT = b'<?xml version="1.0"?>\n<osm version="0.6">\n  <node id="1"/>\n</osm>\n'
XXE = (b'<?xml version="1.0"?>\n<!DOCTYPE OpenDRIVE [\n <!ENTITY xxe SYSTEM "file:///etc/passwd">\n]>\n'
       b'<OpenDRIVE><header name="&xxe;"/></OpenDRIVE>\n')
BOMB = (b'<?xml version="1.0"?>\n<!DOCTYPE lolz [\n <!ENTITY lol "lol">\n'
        + b"".join(b' <!ENTITY lol%d "%s">\n' % (i, (b"&lol%d;" % (i - 1) if i > 1 else b"&lol;") * 10)
                   for i in range(1, 10))
        + b']>\n<OpenDRIVE><header name="&lol9;"/></OpenDRIVE>\n')

BAD_XML = {
    "not-xml": (NOT_XML, r":1:1: not XML"),
    "truncated": (TRUNCATED, r":\d+:\d+: truncated"),
    "wrong-root": (WRONG_ROOT, r":2:1: root element is <osm>, expected <OpenDRIVE>"),
    "external-entity": (XXE, r":3:2: DOCTYPE declares an entity"),
    "billion-laughs": (BOMB, r":3:2: DOCTYPE declares an entity"),
}


@pytest.mark.parametrize("case", list(BAD_XML))
def test_bad_xml_is_refused_and_nothing_is_written(tmp_path: Path, case: str) -> None:
    data, pattern = BAD_XML[case]
    src = write(tmp_path, data, f"{case}.xodr")
    out = tmp_path / "out.gpkg"
    result = invoke(src, "-o", out)
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith(f"hdgis: error: {src}:")
    assert re.search(re.escape(str(src)) + pattern, result.stderr), result.stderr
    assert "Traceback" not in result.output
    assert "root:x:0" not in result.output  # the external entity was never read
    assert not out.exists()
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("case", ["truncated", "wrong-root"])
def test_bad_input_never_destroys_an_existing_output(tmp_path: Path, case: str) -> None:
    src = write(tmp_path, BAD_XML[case][0])
    out = tmp_path / "out.gpkg"
    out.write_bytes(b"the user's earlier result")
    result = invoke(src, "-o", out, "--overwrite")
    assert result.exit_code == 2
    assert out.read_bytes() == b"the user's earlier result"
    assert leftovers(tmp_path) == []


def test_missing_input(tmp_path: Path) -> None:
    result = invoke(tmp_path / "nope.xodr", tmp_path / "o.gpkg")
    assert result.exit_code == 2
    assert "nope.xodr" in result.stderr and "no such file" in result.stderr
    assert not (tmp_path / "o.gpkg").exists()


# ------------------------------------------------------------------ conversions (need the engine)

def test_converts_a_small_map_and_prints_one_line_per_layer(tmp_path: Path) -> None:
    out = tmp_path / "o.gpkg"
    result = invoke(write(tmp_path, make_map()), out)
    assert result.exit_code == 0, result.output
    names = [name for name, _ in pyogrio.list_layers(out) if name != "layer_styles"]
    assert names == WRITTEN
    lines = result.stdout.strip().splitlines()
    assert [line.split()[0] for line in lines] == WRITTEN
    by_name = {line.split()[0]: line for line in lines}
    assert "LineString Z" in by_name["ReferenceLine"]
    assert " 1 features" in by_name["ReferenceLine"]
    assert "MultiPolygon Z" in by_name["Lane"] and " 2 features" in by_name["Lane"]
    assert " 1 features" in by_name["RoadSignal"]
    crs = pyogrio.read_info(out, layer="Lane")["crs"]
    assert crs is not None and "25832" in crs  # UTM 32 on GRS80 = ETRS89 / UTM 32N
    assert leftovers(tmp_path) == []


def test_layers_crs_and_overwrite(tmp_path: Path) -> None:
    src = write(tmp_path, make_map())
    out = tmp_path / "o.gpkg"
    out.write_bytes(b"old")
    result = invoke(src, "-o", out, "--layers", "lane,ReferenceLine", "--crs", "EPSG:32632",
                    "--overwrite", "--no-styles")
    assert result.exit_code == 0, result.output
    assert [name for name, _ in pyogrio.list_layers(out)] == ["ReferenceLine", "Lane", "LaneTriangles"]  # no styles
    assert "32632" in pyogrio.read_info(out, layer="Lane")["crs"]  # not the map's 25832


def test_dissolve_tin_and_compat_gdal(tmp_path: Path) -> None:
    out = tmp_path / "d.gpkg"
    result = invoke(write(tmp_path, make_map()), out, "--dissolve-tin", "--compat", "gdal",
                    "--layers", "Lane,RoadSignal,RoadObject", "--no-styles")
    assert result.exit_code == 0, result.output
    kinds = dict(pyogrio.list_layers(out))
    assert kinds == {"RoadObject": "MultiPolygon Z", "Lane": "Polygon Z", "RoadSignal": "Point Z"}
    assert "Polygon Z" in result.stdout and "Point Z" in result.stdout


def test_no_georeference_warns_and_writes_no_crs(tmp_path: Path) -> None:
    out = tmp_path / "o.gpkg"
    result = invoke(write(tmp_path, make_map(georeference=None)), out)
    assert result.exit_code == 0, result.output
    assert "hdgis: warning:" in result.stderr and "geoReference" in result.stderr
    assert pyogrio.read_info(out, layer="ReferenceLine")["crs"] is None
    # ... and --crs supplies one, without the warning being an error.
    out2 = tmp_path / "o2.gpkg"
    result = invoke(write(tmp_path, make_map(georeference=None), "m2.xodr"), out2, "--crs", "EPSG:25832")
    assert result.exit_code == 0, result.output
    assert "25832" in pyogrio.read_info(out2, layer="Lane")["crs"]


def _read_native(path: Path, **options):
    from hdgis.xodr import read_xodr

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        frames = read_xodr(path, engine="native", **options)
    return frames, [w for w in caught if issubclass(w.category, XodrWarning)]


def test_unknown_element_warns_exactly_once_per_kind(tmp_path: Path) -> None:
    # Three <fancyThing> and two <otherThing> in the road: one warning for each kind.
    extra = "<fancyThing a='1'/><fancyThing a='2'/><otherThing/><fancyThing/><otherThing/>"
    src = write(tmp_path, make_map(extra_road=extra))
    frames, caught = _read_native(src)
    fancy = [w for w in caught if "fancyThing" in str(w.message)]
    other = [w for w in caught if "otherThing" in str(w.message)]
    assert len(fancy) == 1 and len(other) == 1, [str(w.message) for w in caught]
    assert len(frames["Lane"]) == 2  # the map itself is still read
    # Through the CLI: the same single line per kind on stderr.
    result = invoke(src, tmp_path / "o.gpkg")
    assert result.exit_code == 0, result.output
    assert result.stderr.count("fancyThing") == 1 and result.stderr.count("otherThing") == 1


def _warning_names(tmp_path: Path, text: str, road_id: str, element: str) -> None:
    """The map is converted (exit 0) with a warning naming the road and the element at
    fault (what the README promises for these flaws: the road is dropped or the flaw
    reported, never a traceback)."""
    src = write(tmp_path, text)
    out = tmp_path / "o.gpkg"
    result = invoke(src, out)
    assert "Traceback" not in result.output
    assert result.exit_code == 0, result.output
    message = result.stderr
    assert message.startswith("hdgis: warning:") and out.exists(), message
    assert road_id in message and element in message, message


@pytest.mark.parametrize("length", ["-5", "nan", "NaN"])
def test_negative_or_nan_geometry_length(tmp_path: Path, length: str) -> None:
    _warning_names(tmp_path, make_map(length=length, road_id="r42"), "r42", "geometry")


def test_huge_geometry_length_does_not_hang_or_crash(tmp_path: Path) -> None:
    # A geometry far longer than its road: clamped to the road's end, with a warning.
    out = tmp_path / "o.gpkg"
    result = invoke(write(tmp_path, make_map(length="1e300", road_id="r43")), out)
    assert "Traceback" not in result.output
    assert result.exit_code == 0, result.output
    assert "r43" in result.stderr and "clamped to the road's end" in result.stderr
    line = pyogrio.read_dataframe(out, layer="ReferenceLine").geometry.iloc[0]
    assert line.length <= 20 + 1e-6


def test_unknown_geometry_element(tmp_path: Path) -> None:
    _warning_names(tmp_path, make_map(geometry="<hyperbola k='1'/>", road_id="r7"),
                            "r7", "hyperbola")


def test_lane_width_making_borders_cross(tmp_path: Path) -> None:
    # Width from +3.5 to -3.5 over the road: the left lane's outer border crosses the centre.
    text = make_map(road_id="r9", width="3.5").replace(
        'a="3.5" b="0" c="0" d="0"/>\n            <roadMark sOffset="0" type="solid"',
        'a="3.5" b="-0.35" c="0" d="0"/>\n            <roadMark sOffset="0" type="solid"', 1)
    assert 'b="-0.35"' in text
    _warning_names(tmp_path, text, "r9", "width")


# ------------------------------------------------------------------ the real executable

def _subprocess(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST")}
    return subprocess.run([str(HDGIS), "xodr2gpkg", *args], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=120)


@pytest.mark.skipif(not HDGIS.exists(), reason=".venv/bin/hdgis not installed")
def test_subprocess_bad_input_exit_code_and_message(tmp_path: Path) -> None:
    write(tmp_path, TRUNCATED, "cut.xodr")
    (tmp_path / "keep.gpkg").write_bytes(b"keep me")
    done = _subprocess("cut.xodr", "keep.gpkg", "--overwrite", cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert done.stdout == ""
    first = done.stderr.strip().splitlines()
    assert len(first) == 1 and first[0].startswith("hdgis: error: cut.xodr:")
    assert "truncated" in first[0]
    assert (tmp_path / "keep.gpkg").read_bytes() == b"keep me"
    assert leftovers(tmp_path) == []
    done = _subprocess("cut.xodr", "keep.gpkg", cwd=tmp_path)
    assert done.returncode == 1 and "exists" in done.stderr


@pytest.mark.skipif(not HDGIS.exists(), reason=".venv/bin/hdgis not installed")
def test_subprocess_converts(tmp_path: Path) -> None:
    write(tmp_path, make_map(), "m.xodr")
    done = _subprocess("m.xodr", "-o", "m.gpkg", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert [line.split()[0] for line in done.stdout.splitlines()] == WRITTEN
    assert (tmp_path / "m.gpkg").exists()


@pytest.mark.skipif(not (SHARED_XODR / "esmini__crest-curve.xodr").exists(), reason="../shared absent")
def test_public_file_converts_with_gdal_counts(tmp_path: Path) -> None:
    out = tmp_path / "crest.gpkg"
    result = invoke(SHARED_XODR / "esmini__crest-curve.xodr", out)
    assert result.exit_code == 0, result.output
    counts = {line.split()[0]: int(line.split()[-2]) for line in result.stdout.splitlines()}
    # As GDAL's driver gives for this file (../shared/reference/xodr/esmini__crest-curve.gpkg).
    assert counts["ReferenceLine"] == 1 and counts["LaneBorder"] == 5 and counts["Lane"] == 4

