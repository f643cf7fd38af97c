"""Valid geometry in every layer of the default GeoPackage, nothing of the meshes lost.

Validity is checked three ways: shapely's ``is_valid`` (GEOS, the check QGIS applies), GDAL's
own ``ST_IsValid`` in SQL through pyogrio, and QGIS Processing itself (Debian's PyQGIS) with
its default "stop on invalid geometry".
"""

from __future__ import annotations

import json
import subprocess
import warnings

import numpy as np
import pyogrio
import pytest
import shapely
from click.testing import CliRunner

from hdgis.cli.main import cli
from hdgis.errors import InputError
from hdgis.layers import LAYER_ORDER, MESH_LAYERS, TRIANGLE_LAYERS, triangles
from hdgis.mapio import read_layers
from hdgis.xodr import convert, read_xodr
from hdgis.xodr.footprint import MIN_FOOTPRINT
from test_qgis import SYSTEM_PYTHON, pyqgis, qgis_env  # noqa: F401 (pyqgis is a fixture)

from conftest import REPO, SAMPLE_DATA, SHARED_XODR

TOWN = SAMPLE_DATA / "town.xodr"
MARCEL = "MarcelBruckner-OpenDRIVE__test_map_opendrive_1_6"
SHARED_MAPS = ("commonroad-scenario-designer__FourWaySignal", MARCEL, "esmini__parking_demo")


def _convert(xodr, out, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return convert(xodr, out, overwrite=True, styles=False, **options)


@pytest.fixture(scope="module")
def town(tmp_path_factory):
    return _convert(TOWN, tmp_path_factory.mktemp("valid") / "town.gpkg")


@pytest.fixture(scope="module")
def town_inline(tmp_path_factory):
    return _convert(TOWN, tmp_path_factory.mktemp("valid") / "inline.gpkg", mesh="inline")


def _invalid(gpkg) -> dict[str, tuple[int, int, int, int]]:
    """Per layer: (features, shapely-invalid, empty, GDAL ST_IsValid not true)."""
    out = {}
    for name, _ in pyogrio.list_layers(gpkg):
        geoms = np.array(list(pyogrio.read_dataframe(gpkg, layer=name).geometry), dtype=object).reshape(-1)
        gdal = pyogrio.read_dataframe(gpkg, sql=f'SELECT count(*) AS n FROM "{name}" '
                                      "WHERE ST_IsValid(geom) IS NOT 1")["n"].iloc[0]
        out[name] = (len(geoms), int((~shapely.is_valid(geoms)).sum()), int(shapely.is_empty(geoms).sum()),
                     int(gdal))
    return out


def test_every_feature_of_the_default_town_output_is_valid(town):
    counts = _invalid(town)
    assert list(counts) == [*LAYER_ORDER, *TRIANGLE_LAYERS.values()]
    assert all(n > 0 for n, *_ in counts.values()), counts
    assert {name: c[1:] for name, c in counts.items()} == {name: (0, 0, 0) for name in counts}


def test_gdals_layout_is_invalid_and_kept_under_compat_gdal(town_inline, tmp_path):
    counts = _invalid(town_inline)
    assert list(counts) == list(LAYER_ORDER)
    for name in MESH_LAYERS:  # every triangle mesh of more than one triangle shares edges
        n, bad, empty, gdal = counts[name]
        assert bad == gdal == n and empty == 0, name
    gdal = _convert(TOWN, tmp_path / "gdal.gpkg", compat="gdal")
    assert [name for name, _ in pyogrio.list_layers(gdal)] == list(LAYER_ORDER)
    lane = pyogrio.read_dataframe(gdal, layer="Lane")
    parts = shapely.get_parts(np.asarray(lane.geometry.values))
    assert (shapely.get_num_coordinates(parts) == 4).all()  # one triangle per polygon, as GDAL


@pytest.mark.parametrize("stem", SHARED_MAPS)
def test_every_feature_of_a_shared_maps_default_output_is_valid(shared_dir, tmp_path, stem):
    counts = _invalid(_convert(SHARED_XODR / f"{stem}.xodr", tmp_path / "map.gpkg"))
    assert {name: c[1:] for name, c in counts.items()} == {name: (0, 0, 0) for name in counts}
    assert counts["Lane"][0] > 0


def test_the_triangles_travel_unchanged(town):
    from_gpkg, from_xodr = read_layers(town), read_layers(TOWN)
    for name in MESH_LAYERS:
        (tri_a, row_a), (tri_b, row_b) = triangles(from_gpkg[name]), triangles(from_xodr[name])
        assert len(tri_a) > 0 and np.array_equal(tri_a, tri_b) and np.array_equal(row_a, row_b), name
        fields = [c for c in from_xodr[name].columns if c != "geometry"]
        assert {c: from_gpkg[name][c].tolist() for c in fields} == {c: from_xodr[name][c].tolist() for c in fields}


def test_a_footprint_is_the_union_of_its_triangles_at_the_meshs_heights(town):
    mesh = read_layers(TOWN, layers=["Lane", "RoadObject"])
    for name in ("Lane", "RoadObject"):
        footprint = pyogrio.read_dataframe(town, layer=name).geometry.values
        tri, row = triangles(mesh[name])
        plan = shapely.polygons(tri[:, :, :2])
        for i in np.unique(row)[::5].tolist():
            union = shapely.union_all(shapely.make_valid(plan[row == i]))
            assert footprint[i].area == pytest.approx(union.area, rel=1e-9, abs=1e-9), (name, i)
            assert shapely.symmetric_difference(footprint[i], union).area < 1e-6 * max(union.area, 1e-6)
            # an outline vertex on a mesh vertex carries the lowest height of the mesh there
            verts = tri[row == i].reshape(-1, 3)
            xyz = shapely.get_coordinates(footprint[i], include_z=True)
            d = np.abs(xyz[:, None, :2] - verts[None, :, :2]).max(axis=2)
            on = d.min(axis=1) < 1e-9
            lowest = np.where(d < 1e-9, verts[None, :, 2], np.inf).min(axis=1)
            assert np.allclose(xyz[on, 2], lowest[on], atol=1e-9), (name, i)
            assert name != "Lane" or on.mean() > 0.9, i  # objects: their overlapping faces add nodes
            assert verts[:, 2].min() - 1e-9 <= xyz[:, 2].min() and xyz[:, 2].max() <= verts[:, 2].max() + 1e-9


def _box(x0, y0, x1, y1, z0, z1) -> np.ndarray:
    """A closed box as 12 outward-facing triangles (top, bottom and four walls)."""
    c = np.array([[x, y, z] for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)], float)
    faces = [(4, 5, 7), (4, 7, 6), (0, 3, 1), (0, 2, 3), (0, 1, 5), (0, 5, 4),
             (2, 7, 3), (2, 6, 7), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5)]
    return c[np.array(faces)]


def test_footprints_of_overlapping_solids_are_their_plan_union_at_their_base():
    """The fast paths (each orientation as a coverage, then connected pieces, top = bottom)
    give the overlay's union: a strip, one box, three overlapping boxes (a repeated object),
    and a box whose top folds over its bottom's edge."""
    from hdgis.xodr.footprint import footprints

    xs = np.linspace(0, 10, 11)
    strip = np.array([[[a, 0, 1], [b, 0, 1], [b, 3, 1.5]] for a, b in zip(xs, xs[1:])] +
                     [[[a, 0, 1], [b, 3, 1.5], [a, 3, 1.5]] for a, b in zip(xs, xs[1:])])
    chain = np.concatenate([_box(x, 0, x + 2.5, 1, 0.5, 2) for x in (0.0, 2.0, 4.0)])
    folded = np.concatenate([_box(0, 0, 1, 1, 0, 1), [[[0.5, 0.5, 2], [1.5, 0.5, 2], [0.5, 1.5, 2]]]])
    meshes = [strip, _box(0, 0, 1, 2, 3, 4), chain, folded]
    tris = np.concatenate(meshes)
    owner = np.repeat(np.arange(len(meshes)), [len(m) for m in meshes])
    got = footprints(tris, owner, len(meshes))
    base = [1.0, 3.0, 0.5, 0.0]
    for i, mesh in enumerate(meshes):
        plan = shapely.polygons(mesh[:, :, :2])
        union = shapely.union_all(plan[shapely.area(plan) > 0])
        assert shapely.is_valid(got[i]) and got[i].geom_type == "MultiPolygon", i
        assert shapely.symmetric_difference(got[i], union).area < 1e-9, i
        z = shapely.get_coordinates(got[i], include_z=True)[:, 2]
        assert z.min() == pytest.approx(base[i], abs=1e-9), i
        assert i not in (1, 2) or np.allclose(z, base[i]), i  # a solid's footprint: its base height
    outside = shapely.get_coordinates(got[3], include_z=True)
    assert set(outside[outside[:, 0] > 1 + 1e-9, 2].tolist()) == {2.0}  # only the fold is under them
    assert got[2].area == pytest.approx(6.5) and len(shapely.get_parts(got[2])) == 1


def test_zero_size_signals_keep_their_position_in_a_tiny_valid_footprint(shared_dir, tmp_path):
    xodr = SHARED_XODR / f"{MARCEL}.xodr"
    gpkg = _convert(xodr, tmp_path / "marcel.gpkg", layers=["RoadSignal"])
    footprint = pyogrio.read_dataframe(gpkg, layer="RoadSignal")
    inline = read_layers(xodr, layers=["RoadSignal"])["RoadSignal"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        points = read_xodr(xodr, layers=["RoadSignal"], dissolve_tin=True)["RoadSignal"].geometry.values
    zero = np.flatnonzero(shapely.is_empty(np.asarray(inline.geometry.values)))
    assert len(zero) == 5  # the five zero-size signals: no triangle with any area
    companion = pyogrio.read_dataframe(gpkg, layer="RoadSignalTriangles")
    assert not set(zero + 1) & set(companion["FeatureID"])  # no triangles travel for them
    for i in zero.tolist():
        g = footprint.geometry.iloc[i]
        assert g.is_valid and not g.is_empty and g.has_z
        assert g.area <= (0.2 + 2 * MIN_FOOTPRINT) * 0.2 + 1e-9  # at most the 0.2 m thick box's plan
        assert g.centroid.distance(shapely.Point(points[i].x, points[i].y)) < 0.11
        assert abs(shapely.get_coordinates(g, include_z=True)[:, 2].mean() - points[i].z) < 0.01


def test_qgis_processing_dissolves_the_default_output_and_refuses_gdals_layout(pyqgis, town, town_inline):
    def run(gpkg, layers):
        done = subprocess.run([SYSTEM_PYTHON, str(REPO / "tools" / "qgis_processing.py"), str(gpkg),
                               ",".join(layers)], capture_output=True, text=True, env=qgis_env(), timeout=300)
        assert done.returncode == 0, done.stderr[-2000:]
        return json.loads(done.stdout.strip().splitlines()[-1])

    ours = run(town, ["Lane", "RoadObject", "RoadSignal", "LaneTriangles", "RoadObjectTriangles"])
    assert all(r["ok"] and r["check"] == 2 and r["features"] > 0 for r in ours.values()), ours
    gdal = run(town_inline, ["Lane"])["Lane"]
    assert gdal["check"] == 2 and not gdal["ok"] and "invalid geometry" in gdal["log"], gdal


def test_mesh_option_is_checked_and_the_cli_writes_gdals_layout_when_asked(tmp_path):
    with pytest.raises(InputError, match="mesh must be one of footprint, inline"):
        read_xodr(TOWN, mesh="tin")
    with pytest.raises(InputError, match="mesh='inline'"):
        read_xodr(TOWN, engine="gdal", compat="gdal", mesh="footprint")
    out = tmp_path / "inline.gpkg"
    result = CliRunner().invoke(cli, ["xodr2gpkg", str(TOWN), "-o", str(out), "--mesh", "inline", "--no-styles",
                                      "--layers", "Lane"])
    assert result.exit_code == 0, result.output
    assert [name for name, _ in pyogrio.list_layers(out)] == ["Lane"]
