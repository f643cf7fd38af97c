"""Parity of the native engine (compat="gdal", EPSILON 0.1) with GDAL 3.13 / libOpenDRIVE 0.6.

For every public map of ../shared/data/xodr and every layer: equal feature counts,
equal attributes and a per-feature symmetric 3-D Hausdorff distance <= 1e-6 m (the README's claim) against
the reference GeoPackages written by GDAL's XODR driver (../shared/reference/xodr).
Where the spec says parity is not expected, the documented deviation is asserted
instead. Findings: build/xodr_parity.md.
"""

from __future__ import annotations

import warnings
from functools import lru_cache

import numpy as np
import pytest
import shapely

from hdgis.errors import XodrWarning
from hdgis.layers import TRIANGLE_LAYERS
from hdgis.xodr import LAYER_ORDER, parse_xodr, read_xodr
from hdgis.xodr.parity import compare_layer

from conftest import REFERENCE_XODR as REFERENCE
from conftest import SHARED
from conftest import SHARED_XODR as DATA

FILES = sorted(p.stem for p in DATA.glob("*.xodr")) if DATA.is_dir() else []
TOL = 1e-6  # the README's claim: every vertex within 1e-6 m of GDAL's

POLY3_FILE = "commonroad-scenario-designer__poly3_and_border_record"
SCENIC = "Scenic__Issue189"  # roads 16-19 use planView <poly3>, which GDAL does not evaluate

#: Cases that do not reach parity, with the measured reason (strict: they must keep failing).
#: None left: the two RoadObject gaps (FourWaySignal's 89-corner "OilPath" outlines, Marcel's
#: gantry 4069152) came from earcut versions; compat mode now caps outlines with the classic
#: earcut that libOpenDRIVE 0.6 bundles (``earcut`` package) and matches GDAL to 1e-12 m.
KNOWN_GAPS: dict[tuple[str, str], str] = {}

pytestmark = pytest.mark.skipif(not FILES or not REFERENCE.is_dir(), reason=f"{SHARED} absent")


@lru_cache(maxsize=None)
def ours(stem: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)
        return read_xodr(DATA / f"{stem}.xodr", epsilon=0.1, compat="gdal", engine="native")


@lru_cache(maxsize=None)
def reference(stem: str, layer: str):
    import pyogrio

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # NaN vertices of the poly3 file
        return pyogrio.read_dataframe(REFERENCE / f"{stem}.gpkg", layer=layer)


@pytest.mark.parametrize("stem", FILES)
def test_every_file_converts_in_default_mode(stem):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)
        layers = read_xodr(DATA / f"{stem}.xodr", engine="native")
    assert list(layers) == [*LAYER_ORDER, *TRIANGLE_LAYERS.values()]
    assert len(layers["Lane"]) > 0
    for name, frame in layers.items():  # OGC-valid by default, the footprints included
        geoms = np.array(list(frame.geometry), dtype=object).reshape(-1)
        assert shapely.is_valid(geoms).all(), (name, np.flatnonzero(~shapely.is_valid(geoms))[:5])


def _cases():
    for stem in FILES:
        if stem == POLY3_FILE:
            continue
        for layer in LAYER_ORDER:
            marks = []
            if (stem, layer) in KNOWN_GAPS:
                marks.append(pytest.mark.xfail(strict=True, reason=KNOWN_GAPS[(stem, layer)]))
            yield pytest.param(stem, layer, marks=marks, id=f"{stem}-{layer}")


@pytest.mark.parametrize("stem,layer", list(_cases()))
def test_layer_parity_with_gdal(stem, layer):
    mine, ref = ours(stem)[layer], reference(stem, layer)
    result = compare_layer(mine, ref, layer, TOL)
    assert result.n_ours == result.n_ref
    assert result.attributes_equal
    assert list(mine.columns) == list(ref.columns)
    over = result.over
    if stem == SCENIC and "RoadID" in ref.columns or stem == SCENIC and layer == "ReferenceLine":
        # documented deviation: GDAL leaves planView <poly3> unevaluated (roads 16-19)
        ids = ref["RoadID" if "RoadID" in ref.columns else "ID"].values
        poly3_roads = {"16", "17", "18", "19"}
        assert set(ids[over]) <= poly3_roads
        if np.isin(ids, list(poly3_roads)).any():
            assert len(over) > 0  # and they do differ: ours follow the cubic
        return
    assert len(over) == 0, f"{len(over)} features over {TOL} m, max {result.max_hausdorff:.3g} m"


def test_poly3_file_is_evaluated_where_gdal_gives_nothing():
    """Spec: GDAL gives an empty reference line and NaN borders; ours must be right."""
    if POLY3_FILE not in FILES:
        pytest.skip(f"{DATA / POLY3_FILE}.xodr absent")
    mine = ours(POLY3_FILE)
    ref_line = reference(POLY3_FILE, "ReferenceLine").geometry.iloc[0]
    assert ref_line is None or ref_line.is_empty or not np.isfinite(np.array(ref_line.coords)).all()
    line = mine["ReferenceLine"].geometry.iloc[0]
    coords = np.array(line.coords)
    assert np.isfinite(coords).all() and len(coords) > 10
    assert line.length == pytest.approx(mine["ReferenceLine"].Length.iloc[0], rel=0.01)
    borders = mine["LaneBorder"].geometry.values
    assert all(np.isfinite(np.array(g.coords)).all() for g in borders)
    # same features and attributes as GDAL, only the geometry differs
    for layer in ("LaneBorder", "Lane", "RoadMark"):
        result = compare_layer(mine[layer], reference(POLY3_FILE, layer), layer)
        assert result.n_ours == result.n_ref and result.attributes_equal
    # and its "epsg:25833" geoReference gives a CRS (GDAL: none)
    assert mine["Lane"].crs is not None and mine["Lane"].crs.to_epsg() == 25833
    assert reference(POLY3_FILE, "Lane").crs is None


def test_duplicate_signal_ids_dropped_in_compat_kept_by_default():
    stem = "esmini__multi_intersections"
    if stem not in FILES:
        pytest.skip(f"{DATA / stem}.xodr absent")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)
        n_all = sum(len(r.signals) for r in parse_xodr(DATA / f"{stem}.xodr").roads)
    assert len(ours(stem)["RoadSignal"]) == len(reference(stem, "RoadSignal")) == 121
    assert n_all == 127  # every <signal> of the file, as the default mode keeps them


def test_crs_matches_the_reference_where_gdal_has_one():
    for stem in FILES:
        ref_crs = reference(stem, "Lane").crs
        if ref_crs is None or stem == POLY3_FILE:
            continue
        mine = ours(stem)["Lane"].crs
        assert mine is not None, stem
        # GDAL writes PROJ.4-derived WKT ("unknown" names): compare as PROJ strings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            same = mine.equals(ref_crs, ignore_axis_order=True) or \
                sorted(mine.to_proj4().split()) == sorted(ref_crs.to_proj4().split())
        assert same, stem
